//! The kind of mobile base a manipulator sits on.

use serde::{Deserialize, Serialize};

/// How the base can move in the plane (REP 103: x forward, y left, yaw about z).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BaseKind {
    /// A fixed base: the arm alone moves.
    None,
    /// Holonomic (mecanum/omni wheels): `ẋ`, `ẏ` and `θ̇` are free (MBot).
    #[default]
    Omnidirectional,
    /// Differential drive: `ẋ` and `θ̇` are free, `ẏ ≡ 0`.
    Differential,
}

impl BaseKind {
    /// Number of base velocity components the controller decides:
    /// 0, 3 (`ẋ, ẏ, θ̇`) or 2 (`ẋ, θ̇`).
    pub fn dof(self) -> usize {
        match self {
            Self::None => 0,
            Self::Omnidirectional => 3,
            Self::Differential => 2,
        }
    }

    /// The spelling used in config files.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Omnidirectional => "omnidirectional",
            Self::Differential => "differential",
        }
    }
}

impl std::str::FromStr for BaseKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "none" => Ok(Self::None),
            "omnidirectional" | "omni" | "holonomic" => Ok(Self::Omnidirectional),
            "differential" | "diff" => Ok(Self::Differential),
            other => Err(format!(
                "unknown base kind '{other}' (expected none, omnidirectional or differential)"
            )),
        }
    }
}

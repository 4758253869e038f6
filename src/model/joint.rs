//! Movable joints of a [`crate::model::Chain`].

use nalgebra::{IsometryMatrix3, Unit, Vector3};

/// The motion a movable joint allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis within position limits (radians).
    Revolute,
    /// Rotation about the axis without position limits (radians).
    Continuous,
    /// Translation along the axis within position limits (metres).
    Prismatic,
}

impl JointKind {
    /// Whether the joint rotates (revolute or continuous): its positions are in rad, its
    /// velocities in rad/s and accelerations in rad/s²; a prismatic joint's are in m,
    /// m/s and m/s².
    pub fn is_rotational(self) -> bool {
        self != Self::Prismatic
    }

    /// The unit of a position of this joint (`rad` or `m`), for messages.
    pub fn position_unit(self) -> &'static str {
        if self.is_rotational() { "rad" } else { "m" }
    }

    /// The URDF spelling of the type.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Revolute => "revolute",
            Self::Continuous => "continuous",
            Self::Prismatic => "prismatic",
        }
    }
}

/// `angle` (rad) wrapped into `(−π, π]`: the same orientation (of a continuous joint,
/// a base heading).
pub fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = (angle + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// Position limits of a joint: radians for revolute, metres for prismatic joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionLimits {
    /// Lowest allowed position.
    pub lower: f64,
    /// Highest allowed position.
    pub upper: f64,
}

impl PositionLimits {
    /// Whether `q` lies inside `[lower, upper]`.
    pub fn contains(&self, q: f64) -> bool {
        q >= self.lower && q <= self.upper
    }

    /// `q` clamped into `[lower, upper]`.
    pub fn clamp(&self, q: f64) -> f64 {
        q.clamp(self.lower, self.upper)
    }

    /// The middle of the range, or 0 when a limit is infinite (continuous joints).
    pub fn middle_or_zero(&self) -> f64 {
        if self.lower.is_finite() && self.upper.is_finite() {
            0.5 * (self.lower + self.upper)
        } else {
            0.0
        }
    }
}

/// One movable joint of a chain, in chain order.
///
/// `placement` is the fixed transform from the frame of the previous movable
/// joint (after its motion), or from the chain root for the first joint, to this
/// joint's frame; fixed joints in between are already merged into it.
#[derive(Debug, Clone)]
pub struct Joint {
    pub(crate) name: String,
    pub(crate) kind: JointKind,
    pub(crate) axis: Unit<Vector3<f64>>,
    pub(crate) placement: IsometryMatrix3<f64>,
    pub(crate) position_limits: Option<PositionLimits>,
    pub(crate) velocity_limit: Option<f64>,
    pub(crate) effort_limit: Option<f64>,
}

impl Joint {
    /// The joint's URDF name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Revolute, continuous or prismatic.
    pub fn kind(&self) -> JointKind {
        self.kind
    }

    /// Unit axis of motion, in the joint's own frame.
    pub fn axis(&self) -> &Unit<Vector3<f64>> {
        &self.axis
    }

    /// Fixed transform from the previous movable joint's frame (or the root) to this joint's frame.
    pub fn placement(&self) -> &IsometryMatrix3<f64> {
        &self.placement
    }

    /// Position limits (rad or m); `None` for continuous joints.
    pub fn position_limits(&self) -> Option<PositionLimits> {
        self.position_limits
    }

    /// Velocity limit (rad/s or m/s) from the URDF `<limit velocity>`, if it is positive.
    pub fn velocity_limit(&self) -> Option<f64> {
        self.velocity_limit
    }

    /// `a − b` (rad or m) as the joint moves between them: for a continuous joint the
    /// shorter way round, in `(−π, π]`, since positions a whole turn apart are the same.
    pub fn position_difference(&self, a: f64, b: f64) -> f64 {
        if self.kind == JointKind::Continuous {
            wrap_angle(a - b)
        } else {
            a - b
        }
    }

    /// Effort limit (N·m or N) from the URDF, if it is positive.
    pub fn effort_limit(&self) -> Option<f64> {
        self.effort_limit
    }
}

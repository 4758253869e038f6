//! MoveIt-style `joint_limits.yaml` (the `joint_limits_file` parameter): velocity and
//! acceleration limits per joint, which the URDF cannot hold (acceleration) or holds
//! looser than the robot's drivers allow.
//!
//! ```yaml
//! joint_limits:
//!   arm_1_joint:
//!     has_velocity_limits: true
//!     max_velocity: 1.25           # rad/s (m/s for a prismatic joint)
//!     has_acceleration_limits: true
//!     max_acceleration: 1.5        # rad/s² (m/s²)
//! ```
//!
//! A joint's velocity limit there bounds the URDF's (the tighter wins); its
//! acceleration limit becomes the default of `joint_acceleration_limits`. Entries
//! with `has_…_limits: false` (or without it) are not used, nor are position, jerk or
//! effort limits (the URDF's position limits hold; see [`JointLimitsFile::position_limits`]).
//! Joints not in the controlled chain are ignored: the file usually covers the robot.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::ControlError;

/// One joint's entry, as MoveIt writes it. Jerk, effort and wrap-around are accepted
/// (so that a MoveIt file loads) and not used.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Entry {
    has_velocity_limits: Option<bool>,
    max_velocity: Option<f64>,
    has_acceleration_limits: Option<bool>,
    max_acceleration: Option<f64>,
    has_position_limits: Option<bool>,
    min_position: Option<f64>,
    max_position: Option<f64>,
    has_jerk_limits: Option<bool>,
    max_jerk: Option<f64>,
    has_effort_limits: Option<bool>,
    max_effort: Option<f64>,
    angle_wraparound: Option<bool>,
}

/// The file as written: MoveIt's top-level keys (the scaling factors and Cartesian
/// limits are MoveIt's planning settings: accepted, not used).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct RawFile {
    joint_limits: BTreeMap<String, Entry>,
    #[serde(default)]
    default_velocity_scaling_factor: Option<f64>,
    #[serde(default)]
    default_acceleration_scaling_factor: Option<f64>,
    #[serde(default)]
    cartesian_limits: Option<serde_norway::Value>,
}

/// The limits of one joint that the file sets.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FileLimits {
    /// `max_velocity` when `has_velocity_limits` (rad/s or m/s, > 0).
    pub velocity: Option<f64>,
    /// `max_acceleration` when `has_acceleration_limits` (rad/s² or m/s², > 0).
    pub acceleration: Option<f64>,
    /// `[min_position, max_position]` when `has_position_limits` (rad or m): not
    /// applied (the URDF's limits hold), reported when they differ.
    pub position: Option<(f64, f64)>,
}

/// A loaded `joint_limits.yaml`.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimitsFile {
    path: PathBuf,
    joints: BTreeMap<String, FileLimits>,
}

impl JointLimitsFile {
    /// Reads and checks the file.
    ///
    /// # Errors
    /// [`ControlError::JointLimitsFile`] naming the file and, for a bad value, the joint
    /// and key.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ControlError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ControlError::JointLimitsFile {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Self::from_yaml_str(&text, path)
    }

    /// Parses the file's text (`path` names it in errors).
    ///
    /// # Errors
    /// As [`Self::from_file`].
    pub fn from_yaml_str(text: &str, path: &Path) -> Result<Self, ControlError> {
        let err = |reason: String| ControlError::JointLimitsFile {
            path: path.to_path_buf(),
            reason,
        };
        let raw: RawFile = serde_norway::from_str(text).map_err(|e| err(e.to_string()))?;
        let mut joints = BTreeMap::new();
        for (name, e) in raw.joint_limits {
            let positive = |key: &str, v: Option<f64>| match v {
                Some(v) if v.is_finite() && v > 0.0 => Ok(v),
                other => Err(err(format!(
                    "joint '{name}': {key} is {} (with has_{}_limits: true it must be a finite number > 0)",
                    other.map_or_else(|| "missing".to_owned(), |v| v.to_string()),
                    key.trim_start_matches("max_"),
                ))),
            };
            let velocity = match e.has_velocity_limits {
                Some(true) => Some(positive("max_velocity", e.max_velocity)?),
                _ => None,
            };
            let acceleration = match e.has_acceleration_limits {
                Some(true) => Some(positive("max_acceleration", e.max_acceleration)?),
                _ => None,
            };
            let position = match (e.has_position_limits, e.min_position, e.max_position) {
                (Some(true), Some(lo), Some(hi)) => Some((lo, hi)),
                _ => None,
            };
            joints.insert(
                name,
                FileLimits {
                    velocity,
                    acceleration,
                    position,
                },
            );
        }
        Ok(Self {
            path: path.to_path_buf(),
            joints,
        })
    }

    /// The file it was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The limits the file sets for `joint` (all `None` when it has no entry).
    pub fn limits(&self, joint: &str) -> FileLimits {
        self.joints.get(joint).copied().unwrap_or_default()
    }

    /// The position limits the file gives for `joint` (not applied: the URDF's hold).
    pub fn position_limits(&self, joint: &str) -> Option<(f64, f64)> {
        self.limits(joint).position
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MOVEIT: &str = "\
joint_limits:
  a:
    has_velocity_limits: true
    max_velocity: 1.5
    has_acceleration_limits: false
    max_acceleration: 0
  b:
    has_velocity_limits: false
    max_velocity: 0
    has_acceleration_limits: true
    max_acceleration: 3.0
    has_position_limits: true
    min_position: -1
    max_position: 1
default_velocity_scaling_factor: 0.1
";

    #[test]
    fn moveit_entries_are_read_where_their_flags_say() {
        let f = JointLimitsFile::from_yaml_str(MOVEIT, Path::new("j.yaml")).unwrap();
        assert_eq!(f.limits("a").velocity, Some(1.5));
        assert_eq!(f.limits("a").acceleration, None);
        assert_eq!(f.limits("b").velocity, None);
        assert_eq!(f.limits("b").acceleration, Some(3.0));
        assert_eq!(f.position_limits("b"), Some((-1.0, 1.0)));
        assert_eq!(f.limits("c"), FileLimits::default());
    }

    #[test]
    fn bad_entries_name_the_file_the_joint_and_the_key() {
        let text = MOVEIT.replace("max_velocity: 1.5", "max_velocity: -2");
        let e = JointLimitsFile::from_yaml_str(&text, Path::new("j.yaml")).unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("j.yaml") && m.contains("'a'") && m.contains("max_velocity"),
            "{m}"
        );
        let text = MOVEIT.replace("max_acceleration: 3.0", "max_acceleraton: 3.0");
        let m = JointLimitsFile::from_yaml_str(&text, Path::new("j.yaml"))
            .unwrap_err()
            .to_string();
        assert!(m.contains("max_acceleraton"), "{m}");
        let m = JointLimitsFile::from_file("/nonexistent/joint_limits.yaml")
            .unwrap_err()
            .to_string();
        assert!(m.contains("/nonexistent/joint_limits.yaml"), "{m}");
    }
}

//! Parameter files: flat YAML whose keys are the ROS parameter names (`~rate`, …).
//!
//! ```yaml
//! rate: 20                      # Hz
//! mode: arm_base                # arm | arm_base
//! base_kind: omnidirectional    # omnidirectional | differential
//! velocity_weights: [0, 0, 0, 0, 0, 0, 0, 0.001, 0.001, 0.001]
//! urdf_file: ../robots/mbot.urdf   # relative to this file
//! ```
//!
//! Every key of [`ControlParams`] may appear (missing keys keep
//! [`ControlParams::default_for`]'s value); the keys of the other layers that share the
//! file ([`OTHER_LAYER_KEYS`]) are accepted and ignored here; any other key is an error
//! ([`ControlError::UnknownKey`]), so that a typo does not silently leave a default.
//! `velocity_weights` may have n + 3 entries (arm joints, ḃx, ḃy, ḃθ) or, in arm
//! mode, n. `joint_repulsion_low/high`, when absent, follow `joint_limit_margin`.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::{ControlError, ControlParams, Mode, OrientationErrorKind, PostureMode, SolverKind};
use crate::model::{BaseKind, Chain, RobotModel};

/// Keys of the other layers (ROS node, perception, servo bus) that may share a
/// controller parameter file; the controller accepts and ignores them.
pub const OTHER_LAYER_KEYS: &[&str] = &[
    "robot_config",
    "goal_frame",
    "goal_offset",
    "goal_pose_topic",
    "ee_source",
    "ee_marker_frame",
    "ee_marker_offset",
    "ee_marker_filter_time",
    "joint_command",
    "joint_group_command_topic",
    "joint_trajectory_topic",
    "trajectory_time_from_start",
    "position_reseed_threshold",
    "autostart",
    "follow",
    "joint_state_timeout",
    "goal_hold_timeout",
    "goal_filter",
    "goal_filter_time",
    "goal_outlier_distance",
    "fixed_frame",
    "error_timeout",
    "success_hold_time",
    "success_at_rest",
    "trigger",
    "static_obstacles",
    "obstacle_tf_timeout",
    "jog_enabled",
    "jog_timeout",
    "jog_max_linear_speed",
    "jog_max_angular_speed",
    "gaze_enabled",
    "head_joints",
    "head_command_topics",
    "gaze_camera_frame",
];

/// The controller keys, as in [`ControlParams`]'s fields.
pub const CONTROL_KEYS: &[&str] = &[
    "rate",
    "mode",
    "base_kind",
    "velocity_weights",
    "position_error_weights",
    "orientation_error_weights",
    "orientation_error",
    "max_linear_speed",
    "max_angular_speed",
    "damping",
    "posture_weight",
    "posture",
    "posture_mode",
    "ik_posture_weight",
    "twist_tracking_weight",
    "ik_replan_distance",
    "ik_replan_angle",
    "ik_stall_time",
    "ik_limit_margin",
    "ik_move_base",
    "ik_look_ahead",
    "ik_partial_gain",
    "joint_limit_lambda",
    "joint_limit_beta",
    "joint_limit_barrier_smooth",
    "joint_limit_margin",
    "joint_repulsion_low",
    "joint_repulsion_high",
    "barrier_inactive_lambda",
    "heading_lambda",
    "heading_beta",
    "heading_min_distance",
    "joint_velocity_min",
    "joint_velocity_max",
    "base_velocity_min",
    "base_velocity_max",
    "joint_acceleration_limits",
    "base_acceleration_limits",
    "max_linear_acceleration",
    "max_angular_acceleration",
    "singularity_threshold",
    "singularity_damping",
    "joint_braking_margin",
    "self_collision",
    "collision_safety_distance",
    "collision_detection_distance",
    "collision_damper_gain",
    "collision_max_pairs",
    "position_tolerance",
    "orientation_tolerance",
    "timeout",
    "solver",
    "solver_max_iter",
    "solver_time_limit",
    "solver_tolerance",
    "solver_equilibrate",
    "solver_reuse",
    "solver_fixed_structure",
    "urdf_file",
    "base_frame",
    "ee_frame",
];

/// A parameter file as written: every key optional.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParams {
    rate: Option<f64>,
    mode: Option<Mode>,
    base_kind: Option<BaseKind>,
    velocity_weights: Option<Vec<f64>>,
    position_error_weights: Option<[f64; 3]>,
    orientation_error_weights: Option<[f64; 3]>,
    orientation_error: Option<OrientationErrorKind>,
    max_linear_speed: Option<f64>,
    max_angular_speed: Option<f64>,
    damping: Option<f64>,
    posture_weight: Option<f64>,
    posture: Option<Vec<f64>>,
    posture_mode: Option<PostureMode>,
    ik_posture_weight: Option<f64>,
    twist_tracking_weight: Option<f64>,
    ik_replan_distance: Option<f64>,
    ik_replan_angle: Option<f64>,
    ik_stall_time: Option<f64>,
    ik_limit_margin: Option<f64>,
    ik_move_base: Option<bool>,
    ik_look_ahead: Option<bool>,
    ik_partial_gain: Option<f64>,
    joint_limit_lambda: Option<f64>,
    joint_limit_beta: Option<f64>,
    joint_limit_barrier_smooth: Option<bool>,
    joint_limit_margin: Option<f64>,
    joint_repulsion_low: Option<Vec<f64>>,
    joint_repulsion_high: Option<Vec<f64>>,
    barrier_inactive_lambda: Option<f64>,
    heading_lambda: Option<f64>,
    heading_beta: Option<f64>,
    heading_min_distance: Option<f64>,
    joint_velocity_min: Option<Vec<f64>>,
    joint_velocity_max: Option<Vec<f64>>,
    base_velocity_min: Option<[f64; 3]>,
    base_velocity_max: Option<[f64; 3]>,
    joint_acceleration_limits: Option<Vec<f64>>,
    base_acceleration_limits: Option<[f64; 3]>,
    max_linear_acceleration: Option<f64>,
    max_angular_acceleration: Option<f64>,
    singularity_threshold: Option<f64>,
    singularity_damping: Option<f64>,
    joint_braking_margin: Option<f64>,
    self_collision: Option<bool>,
    collision_safety_distance: Option<f64>,
    collision_detection_distance: Option<f64>,
    collision_damper_gain: Option<f64>,
    collision_max_pairs: Option<usize>,
    position_tolerance: Option<f64>,
    orientation_tolerance: Option<f64>,
    timeout: Option<f64>,
    solver_max_iter: Option<u32>,
    solver_time_limit: Option<f64>,
    solver_tolerance: Option<f64>,
    solver: Option<SolverKind>,
    solver_equilibrate: Option<bool>,
    solver_reuse: Option<bool>,
    solver_fixed_structure: Option<bool>,
    urdf_file: Option<PathBuf>,
    base_frame: Option<String>,
    ee_frame: Option<String>,
}

/// A loaded controller parameter file, before it is applied to a chain.
///
/// The robot description it names (`urdf_file`, `base_frame`, `ee_frame`) can be
/// loaded with [`ControlConfig::load_chain`]; [`ControlConfig::params`] then fills the
/// chain-dependent defaults and validates.
#[derive(Debug, Clone)]
pub struct ControlConfig {
    raw: RawParams,
    path: Option<PathBuf>,
}

impl ControlConfig {
    /// Parses YAML text; relative `urdf_file` paths stay relative to the current directory.
    pub fn from_yaml_str(text: &str) -> Result<Self, ControlError> {
        Self::parse(text, None)
    }

    /// Reads a YAML file; a relative `urdf_file` is resolved against the file's folder.
    pub fn from_yaml_file(path: impl AsRef<Path>) -> Result<Self, ControlError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ControlError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut cfg = Self::parse(&text, Some(path.to_path_buf()))?;
        if let Some(urdf) = cfg.raw.urdf_file.as_mut() {
            if urdf.is_relative() {
                if let Some(dir) = path.parent() {
                    *urdf = dir.join(&*urdf);
                }
            }
        }
        Ok(cfg)
    }

    fn parse(text: &str, path: Option<PathBuf>) -> Result<Self, ControlError> {
        let yaml_err = |reason: String| ControlError::Yaml {
            path: path.clone(),
            reason,
        };
        let value: serde_norway::Value =
            serde_norway::from_str(text).map_err(|e| yaml_err(e.to_string()))?;
        let mut map = match value {
            serde_norway::Value::Mapping(m) => m,
            serde_norway::Value::Null => serde_norway::Mapping::new(),
            other => {
                return Err(yaml_err(format!(
                    "expected a mapping of parameter keys, found {other:?}"
                )));
            }
        };
        let mut unknown = None;
        map.retain(|k, _| {
            let Some(key) = k.as_str() else {
                unknown.get_or_insert_with(|| format!("{k:?}"));
                return false;
            };
            if OTHER_LAYER_KEYS.contains(&key) {
                return false;
            }
            if !CONTROL_KEYS.contains(&key) {
                unknown.get_or_insert_with(|| key.to_owned());
            }
            true
        });
        if let Some(key) = unknown {
            let hint = closest_key(&key)
                .map(|k| format!(", did you mean '{k}'?"))
                .unwrap_or_default();
            return Err(ControlError::UnknownKey { key, hint });
        }
        let raw: RawParams = serde_norway::from_value(serde_norway::Value::Mapping(map))
            .map_err(|e| yaml_err(e.to_string()))?;
        Ok(Self { raw, path })
    }

    /// The URDF file named by `urdf_file` (resolved), if any.
    pub fn urdf_file(&self) -> Option<&Path> {
        self.raw.urdf_file.as_deref()
    }

    /// `base_frame`, default `base_link`.
    pub fn base_frame(&self) -> &str {
        self.raw.base_frame.as_deref().unwrap_or("base_link")
    }

    /// `ee_frame`, default `left_arm_virtual_endeffector`.
    pub fn ee_frame(&self) -> &str {
        self.raw
            .ee_frame
            .as_deref()
            .unwrap_or("left_arm_virtual_endeffector")
    }

    /// Loads `urdf_file` and extracts the `base_frame → ee_frame` chain.
    pub fn load_chain(&self) -> Result<(RobotModel, Chain), ControlError> {
        let urdf = self.urdf_file().ok_or_else(|| {
            ControlError::invalid("urdf_file", "not given (needed to load the robot model)")
        })?;
        let model = RobotModel::from_urdf_file(urdf)?;
        let chain = model.chain(self.base_frame(), self.ee_frame())?;
        Ok((model, chain))
    }

    /// The file this was read from, if any.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// The parameters for `chain`: file values over [`ControlParams::default_for`], validated.
    pub fn params(&self, chain: &Chain) -> Result<ControlParams, ControlError> {
        let r = &self.raw;
        let mode = r.mode.unwrap_or_default();
        let base = r.base_kind.unwrap_or_default();
        let mut p = ControlParams::default_for(chain, mode, base);
        let n = chain.dof();
        macro_rules! take {
            ($($field:ident),*) => {$( if let Some(v) = r.$field.clone() { p.$field = v; } )*};
        }
        take!(
            rate,
            position_error_weights,
            orientation_error_weights,
            orientation_error,
            max_linear_speed,
            max_angular_speed,
            damping,
            posture_weight,
            posture,
            posture_mode,
            ik_posture_weight,
            twist_tracking_weight,
            ik_replan_distance,
            ik_replan_angle,
            ik_stall_time,
            ik_limit_margin,
            ik_move_base,
            ik_look_ahead,
            ik_partial_gain,
            joint_limit_lambda,
            joint_limit_beta,
            joint_limit_barrier_smooth,
            barrier_inactive_lambda,
            heading_lambda,
            heading_beta,
            heading_min_distance,
            joint_velocity_min,
            joint_velocity_max,
            base_velocity_min,
            base_velocity_max,
            joint_acceleration_limits,
            base_acceleration_limits,
            max_linear_acceleration,
            max_angular_acceleration,
            singularity_threshold,
            singularity_damping,
            joint_braking_margin,
            self_collision,
            collision_safety_distance,
            collision_detection_distance,
            collision_damper_gain,
            collision_max_pairs,
            position_tolerance,
            orientation_tolerance,
            timeout,
            solver,
            solver_max_iter,
            solver_time_limit,
            solver_tolerance,
            solver_equilibrate,
            solver_reuse,
            solver_fixed_structure
        );
        if let Some(base_kind) = r.base_kind {
            p.base_kind = base_kind;
        }
        if let Some(w) = &r.velocity_weights {
            if w.len() == n && mode == Mode::Arm {
                p.velocity_weights[..n].copy_from_slice(w);
            } else {
                p.velocity_weights = w.clone();
            }
        }
        if let Some(m) = r.joint_limit_margin {
            if !m.is_finite() || m < 0.0 {
                return Err(ControlError::invalid(
                    "joint_limit_margin",
                    format!("{m} must be a finite number ≥ 0"),
                ));
            }
            p.set_joint_limit_margin(chain, m);
        }
        take!(joint_repulsion_low, joint_repulsion_high);
        p.urdf_file = r.urdf_file.clone();
        p.base_frame = self.base_frame().to_owned();
        p.ee_frame = self.ee_frame().to_owned();
        p.validate(chain)?;
        Ok(p)
    }
}

impl ControlParams {
    /// Parses a YAML parameter text for `chain` (see [`ControlConfig`]) and validates it.
    pub fn from_yaml_str(text: &str, chain: &Chain) -> Result<Self, ControlError> {
        ControlConfig::from_yaml_str(text)?.params(chain)
    }

    /// Reads a YAML parameter file for `chain` and validates it.
    pub fn from_yaml_file(path: impl AsRef<Path>, chain: &Chain) -> Result<Self, ControlError> {
        ControlConfig::from_yaml_file(path)?.params(chain)
    }
}

/// The known key nearest to a misspelt one (edit distance ≤ 3).
fn closest_key(key: &str) -> Option<&'static str> {
    CONTROL_KEYS
        .iter()
        .chain(OTHER_LAYER_KEYS)
        .map(|k| (edit_distance(key, k), *k))
        .filter(|(d, _)| *d <= 3)
        .min()
        .map(|(_, k)| k)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

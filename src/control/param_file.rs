//! Parameter files: flat YAML whose keys are the ROS parameter names (`~rate`, …).
//!
//! ```yaml
//! rate: 20                      # Hz
//! mode: arm_base                # arm | arm_base
//! base_kind: omnidirectional    # omnidirectional | differential (as the robot's base)
//! base_velocity_weights: [3.0e-4, 3.0e-4, 1.0e-3]   # ḃx, ḃy, ḃθ
//! joint_velocity_max: {torso_lift_joint: 0.05}      # by name; other joints: URDF
//! joint_limits_file: joint_limits.yaml              # MoveIt-style; relative to this file
//! urdf_file: ../robots/mbot.urdf                    # relative to this file
//! ```
//!
//! Every key of [`ControlParams`] may appear (missing keys keep their defaults); the
//! keys of the other layers that share the file ([`OTHER_LAYER_KEYS`]) are accepted
//! and ignored here; any other key is an error ([`ControlError::UnknownKey`], with the
//! closest key), so that a typo does not silently leave a default.
//!
//! # Per-joint parameters
//!
//! `joint_velocity_min`, `joint_velocity_max`, `joint_acceleration_limits`,
//! `joint_repulsion_low`, `joint_repulsion_high`, `posture`, `velocity_weights`,
//! `joint_braking_margin` and `joint_limit_margin` take either a list with one value
//! per chain joint in chain order, or a map by joint name (`{arm_1_joint: 1.5}`; the
//! joints not named keep their defaults; a name not in the chain is an error listing
//! the chain's joints and the closest one). `joint_braking_margin` and
//! `joint_limit_margin` also take one number for every joint. Values are in each
//! joint's units: rad, rad/s, rad/s² for revolute and continuous joints; m, m/s, m/s²
//! for prismatic ones.
//!
//! * `joint_limit_margin` as a number is the revolute joints' margin (rad, default
//!   0.2); the prismatic joints' is `prismatic_joint_limit_margin` (m, default 0.02);
//!   as a map it sets the named joints' own margins. A margin that leaves a joint less
//!   than half its range outside the repulsion zones is accepted with a warning naming
//!   the joint ([`ControlConfig::params_with_warnings`]). `joint_repulsion_low/high`,
//!   where given, override the margins joint by joint.
//! * `velocity_weights` holds the joints' L1 weights; the base's are
//!   `base_velocity_weights: [x, y, θ]`. A list of n + 3 entries (the joints, then
//!   ḃx, ḃy, ḃθ) is read as both, as older files wrote it.
//!
//! # Where the joint limits come from
//!
//! For each joint velocity bound and acceleration limit, the first that gives one:
//! the explicit parameter (`joint_velocity_min/max`, `joint_acceleration_limits`) >
//! the MoveIt-style `joint_limits.yaml` named by `joint_limits_file` (its velocity
//! limit bounds the URDF's: the tighter wins) > the URDF's `<limit velocity>` > the
//! defaults ([`super::DEFAULT_JOINT_VELOCITY_LIMIT`] for the velocity; twice the
//! velocity bound per second for the acceleration). Position limits are always the
//! URDF's.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde_norway::Value;

use super::joint_limits_file::JointLimitsFile;
use super::params::margin_warnings;
use super::per_joint::{PerJoint, joint_index};
use super::{
    ControlError, ControlParams, Mode, OrientationErrorKind, ParamWarning, PostureMode, Problem,
    SolverKind,
};
use crate::kinematics::GoalAxes;
use crate::model::closest_name::did_you_mean;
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

/// The controller keys, as in [`ControlParams`]'s fields (`joint_limits_file` names
/// the MoveIt-style limits file the defaults are read from).
pub const CONTROL_KEYS: &[&str] = &[
    "rate",
    "mode",
    "base_kind",
    "velocity_weights",
    "base_velocity_weights",
    "goal_axes",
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
    "prismatic_joint_limit_margin",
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
    "joint_limits_file",
    "base_frame",
    "ee_frame",
];

/// A parameter file as written: every key optional; the per-joint keys as YAML (a
/// list, a map by joint name, or a number), read against the chain by
/// [`ControlConfig::params`].
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParams {
    rate: Option<f64>,
    mode: Option<Mode>,
    base_kind: Option<BaseKind>,
    velocity_weights: Option<Value>,
    base_velocity_weights: Option<[f64; 3]>,
    goal_axes: Option<GoalAxes>,
    position_error_weights: Option<[f64; 3]>,
    orientation_error_weights: Option<[f64; 3]>,
    orientation_error: Option<OrientationErrorKind>,
    max_linear_speed: Option<f64>,
    max_angular_speed: Option<f64>,
    damping: Option<f64>,
    posture_weight: Option<f64>,
    posture: Option<Value>,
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
    joint_limit_margin: Option<Value>,
    prismatic_joint_limit_margin: Option<f64>,
    joint_repulsion_low: Option<Value>,
    joint_repulsion_high: Option<Value>,
    barrier_inactive_lambda: Option<f64>,
    heading_lambda: Option<f64>,
    heading_beta: Option<f64>,
    heading_min_distance: Option<f64>,
    joint_velocity_min: Option<Value>,
    joint_velocity_max: Option<Value>,
    base_velocity_min: Option<[f64; 3]>,
    base_velocity_max: Option<[f64; 3]>,
    joint_acceleration_limits: Option<Value>,
    base_acceleration_limits: Option<[f64; 3]>,
    max_linear_acceleration: Option<f64>,
    max_angular_acceleration: Option<f64>,
    singularity_threshold: Option<f64>,
    singularity_damping: Option<f64>,
    joint_braking_margin: Option<Value>,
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
    joint_limits_file: Option<PathBuf>,
    base_frame: Option<String>,
    ee_frame: Option<String>,
}

/// A key-level problem found while reading a file (kept so that
/// [`ControlConfig::check`] can list every one).
#[derive(Debug, Clone)]
enum ReadProblem {
    /// A key no layer knows, with ", did you mean …?" or nothing.
    UnknownKey { key: String, hint: String },
    /// A value of the wrong type (the parser's message, naming the key).
    Value { reason: String },
}

/// A loaded controller parameter file, before it is applied to a chain.
///
/// The robot description it names (`urdf_file`, `base_frame`, `ee_frame`) can be
/// loaded with [`ControlConfig::load_chain`]; [`ControlConfig::params`] then fills the
/// chain-dependent defaults and validates; [`ControlConfig::check`] lists every
/// problem and warning at once.
#[derive(Debug, Clone)]
pub struct ControlConfig {
    raw: RawParams,
    path: Option<PathBuf>,
    /// Key-level problems of the text (empty when read by [`Self::from_yaml_str`] or
    /// [`Self::from_yaml_file`], which refuse them).
    read: Vec<ReadProblem>,
}

/// `value` as one line of YAML (for messages).
pub fn yaml_text(value: &Value) -> String {
    serde_norway::to_string(value)
        .map(|s| s.trim().to_owned())
        .unwrap_or_else(|_| format!("{value:?}"))
}

impl ControlConfig {
    /// Parses YAML text; relative `urdf_file` and `joint_limits_file` paths stay
    /// relative to the current directory.
    ///
    /// # Errors
    /// The first problem of the text: not YAML, not a mapping, an unknown key, a value
    /// of the wrong type.
    pub fn from_yaml_str(text: &str) -> Result<Self, ControlError> {
        Self::read_yaml_str(text)?.refuse_read_problems()
    }

    /// Reads a YAML file; relative `urdf_file` and `joint_limits_file` paths are
    /// resolved against the file's folder.
    ///
    /// # Errors
    /// As [`Self::from_yaml_str`], and the file's I/O error.
    pub fn from_yaml_file(path: impl AsRef<Path>) -> Result<Self, ControlError> {
        Self::read_yaml_file(path)?.refuse_read_problems()
    }

    /// [`Self::from_yaml_str`] keeping the key-level problems (unknown keys, values of
    /// the wrong type) for [`Self::check`] instead of failing on the first (those keys
    /// are left out). [`Self::params`] still refuses them.
    ///
    /// # Errors
    /// Text that is not YAML, or not a mapping of keys.
    pub fn read_yaml_str(text: &str) -> Result<Self, ControlError> {
        Self::parse(text, None)
    }

    /// [`Self::from_yaml_file`] keeping the key-level problems, as [`Self::read_yaml_str`].
    ///
    /// # Errors
    /// The file's I/O error, text that is not YAML or not a mapping.
    pub fn read_yaml_file(path: impl AsRef<Path>) -> Result<Self, ControlError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ControlError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut cfg = Self::parse(&text, Some(path.to_path_buf()))?;
        if let Some(dir) = path.parent() {
            cfg.resolve_paths_from(dir);
        }
        Ok(cfg)
    }

    /// Resolves relative `urdf_file` and `joint_limits_file` paths against `dir` (the
    /// folder of the file the parameters came from).
    pub fn resolve_paths_from(&mut self, dir: &Path) {
        for file in [
            self.raw.urdf_file.as_mut(),
            self.raw.joint_limits_file.as_mut(),
        ]
        .into_iter()
        .flatten()
        {
            if file.is_relative() {
                *file = dir.join(&*file);
            }
        }
    }

    fn refuse_read_problems(self) -> Result<Self, ControlError> {
        match self.read.first() {
            Some(p) => Err(self.read_error(p)),
            None => Ok(self),
        }
    }

    fn read_error(&self, problem: &ReadProblem) -> ControlError {
        match problem {
            ReadProblem::UnknownKey { key, hint } => ControlError::UnknownKey {
                key: key.clone(),
                hint: hint.clone(),
            },
            ReadProblem::Value { reason } => ControlError::Yaml {
                path: self.path.clone(),
                reason: reason.clone(),
            },
        }
    }

    fn parse(text: &str, path: Option<PathBuf>) -> Result<Self, ControlError> {
        let yaml_err = |reason: String| ControlError::Yaml {
            path: path.clone(),
            reason,
        };
        let value: Value = serde_norway::from_str(text).map_err(|e| yaml_err(e.to_string()))?;
        let map = match value {
            Value::Mapping(m) => m,
            Value::Null => serde_norway::Mapping::new(),
            other => {
                return Err(yaml_err(format!(
                    "expected a mapping of parameter keys, found {other:?}"
                )));
            }
        };
        let mut read = Vec::new();
        let mut good = serde_norway::Mapping::new();
        for (k, v) in map {
            let Some(key) = k.as_str() else {
                read.push(ReadProblem::UnknownKey {
                    key: yaml_text(&k),
                    hint: String::new(),
                });
                continue;
            };
            if OTHER_LAYER_KEYS.contains(&key) {
                continue;
            }
            if !CONTROL_KEYS.contains(&key) {
                read.push(ReadProblem::UnknownKey {
                    key: key.to_owned(),
                    hint: did_you_mean(key, CONTROL_KEYS.iter().chain(OTHER_LAYER_KEYS).copied()),
                });
                continue;
            }
            // Each key on its own, so that every bad value is reported, not the first.
            let mut one = serde_norway::Mapping::new();
            one.insert(k.clone(), v.clone());
            match serde_norway::from_value::<RawParams>(Value::Mapping(one)) {
                Ok(_) => {
                    good.insert(k, v);
                }
                Err(e) => read.push(ReadProblem::Value {
                    reason: format!("{key}: {e} (value {})", yaml_text(&v)),
                }),
            }
        }
        let raw: RawParams =
            serde_norway::from_value(Value::Mapping(good)).map_err(|e| yaml_err(e.to_string()))?;
        Ok(Self { raw, path, read })
    }

    /// The URDF file named by `urdf_file` (resolved), if any.
    pub fn urdf_file(&self) -> Option<&Path> {
        self.raw.urdf_file.as_deref()
    }

    /// The MoveIt-style limits file named by `joint_limits_file` (resolved), if any.
    pub fn joint_limits_file(&self) -> Option<&Path> {
        self.raw.joint_limits_file.as_deref()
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

    /// The `base_frame → ee_frame` chain of `model` (an unknown link is named as
    /// `base_frame` or `ee_frame`, with the closest link of the model).
    ///
    /// # Errors
    /// [`ControlError::Model`] with the model's error.
    pub fn chain_in(&self, model: &RobotModel) -> Result<Chain, ControlError> {
        Ok(model.chain_named(
            self.base_frame(),
            self.ee_frame(),
            ["base_frame", "ee_frame"],
        )?)
    }

    /// Loads `urdf_file` and extracts the `base_frame → ee_frame` chain.
    ///
    /// # Errors
    /// No `urdf_file`, or the model's error.
    pub fn load_chain(&self) -> Result<(RobotModel, Chain), ControlError> {
        let urdf = self.urdf_file().ok_or_else(|| {
            ControlError::invalid("urdf_file", "not given (needed to load the robot model)")
        })?;
        let model = RobotModel::from_urdf_file(urdf)?;
        let chain = self.chain_in(&model)?;
        Ok((model, chain))
    }

    /// The file this was read from, if any.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// The parameters for `chain`: file values over the defaults, validated.
    ///
    /// # Errors
    /// The first problem [`Self::check`] would list.
    pub fn params(&self, chain: &Chain) -> Result<ControlParams, ControlError> {
        self.params_with_warnings(chain).map(|(p, _)| p)
    }

    /// [`Self::params`], and the warnings about values that are used but probably not
    /// as meant (a caller reports them: the node logs them).
    ///
    /// # Errors
    /// As [`Self::params`].
    pub fn params_with_warnings(
        &self,
        chain: &Chain,
    ) -> Result<(ControlParams, Vec<ParamWarning>), ControlError> {
        let (params, problems) = self.resolve(chain);
        let mut warnings = Vec::new();
        for p in problems {
            match p {
                Problem::Error(e) => return Err(e),
                Problem::Warning(w) => warnings.push(w),
            }
        }
        Ok((params, warnings))
    }

    /// Every problem of these parameters for `chain`, errors and warnings, in the
    /// order of the file's keys and then the parameters' rules: empty when the
    /// parameters are fine.
    pub fn check(&self, chain: &Chain) -> Vec<Problem> {
        self.resolve(chain).1
    }

    /// The parameters (file values over the defaults; keys whose values could not be
    /// used keep their defaults) and every problem found: what `check` reports beside
    /// the checks that need the parameters as far as they could be read.
    pub fn resolve(&self, chain: &Chain) -> (ControlParams, Vec<Problem>) {
        let mut errors: Vec<ControlError> = self.read.iter().map(|p| self.read_error(p)).collect();
        let r = &self.raw;
        let mode = r.mode.unwrap_or_default();
        let base = r.base_kind.unwrap_or_default();
        let joint_limits = match r
            .joint_limits_file
            .as_deref()
            .map(JointLimitsFile::from_file)
        {
            Some(Ok(f)) => Some(f),
            Some(Err(e)) => {
                errors.push(e);
                None
            }
            None => None,
        };
        let mut p =
            ControlParams::default_with_joint_limits(chain, mode, base, joint_limits.as_ref());
        let n = chain.dof();
        macro_rules! take {
            ($($field:ident),*) => {$( if let Some(v) = r.$field.clone() { p.$field = v; } )*};
        }
        take!(
            rate,
            base_velocity_weights,
            goal_axes,
            position_error_weights,
            orientation_error_weights,
            orientation_error,
            max_linear_speed,
            max_angular_speed,
            damping,
            posture_weight,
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
            base_velocity_min,
            base_velocity_max,
            base_acceleration_limits,
            max_linear_acceleration,
            max_angular_acceleration,
            singularity_threshold,
            singularity_damping,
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
        // Per-joint values: list, map or (where allowed) number over the defaults.
        let per_joint = |key: &str,
                         value: &Option<Value>,
                         scalar: bool,
                         out: &mut [f64],
                         errors: &mut Vec<ControlError>| {
            let value = value.as_ref()?;
            let parsed = PerJoint::from_value(key, value, scalar)
                .and_then(|v| v.apply(key, chain, out).map(|()| v));
            parsed.map_err(|e| errors.push(e)).ok()
        };
        for (key, value, out) in [
            ("posture", &r.posture, &mut p.posture),
            (
                "joint_velocity_min",
                &r.joint_velocity_min,
                &mut p.joint_velocity_min,
            ),
            (
                "joint_velocity_max",
                &r.joint_velocity_max,
                &mut p.joint_velocity_max,
            ),
            (
                "joint_acceleration_limits",
                &r.joint_acceleration_limits,
                &mut p.joint_acceleration_limits,
            ),
        ] {
            per_joint(key, value, false, out, &mut errors);
        }
        per_joint(
            "joint_braking_margin",
            &r.joint_braking_margin,
            true,
            &mut p.joint_braking_margin,
            &mut errors,
        );
        // velocity_weights: the joints' (list or map), or n + 3 entries with the base's.
        match r
            .velocity_weights
            .as_ref()
            .map(|v| PerJoint::from_value("velocity_weights", v, false))
        {
            Some(Ok(PerJoint::List(w))) if w.len() == n + 3 => {
                p.velocity_weights.copy_from_slice(&w[..n]);
                if r.base_velocity_weights.is_some() {
                    errors.push(ControlError::invalid(
                        "velocity_weights",
                        format!(
                            "{} entries hold the base's weights too, and base_velocity_weights \
                             gives them again: list the {n} joints' weights only",
                            n + 3
                        ),
                    ));
                } else {
                    p.base_velocity_weights = [w[n], w[n + 1], w[n + 2]];
                }
            }
            Some(Ok(v)) => {
                if let Err(e) = v.apply("velocity_weights", chain, &mut p.velocity_weights) {
                    errors.push(match e {
                        ControlError::WrongLength {
                            given,
                            required,
                            what,
                            ..
                        } => ControlError::WrongLength {
                            name: "velocity_weights".into(),
                            given,
                            required,
                            what: format!(
                                "{what}; or {} with the base's ḃx, ḃy, ḃθ after them",
                                required + 3
                            ),
                        },
                        other => other,
                    });
                }
            }
            Some(Err(e)) => errors.push(e),
            None => {}
        }
        // Repulsion zones: margins by joint type, per joint by name, then explicit points.
        let mut keys: Vec<&str> = chain
            .joints()
            .iter()
            .map(|j| {
                if j.kind().is_rotational() {
                    "joint_limit_margin"
                } else {
                    "prismatic_joint_limit_margin"
                }
            })
            .collect();
        let margin_ok = |key: &str, m: f64| {
            if m.is_finite() && m >= 0.0 {
                Ok(())
            } else {
                Err(ControlError::invalid(
                    key,
                    format!("{m} must be a finite number ≥ 0"),
                ))
            }
        };
        if let Some(m) = r.prismatic_joint_limit_margin {
            match margin_ok("prismatic_joint_limit_margin", m) {
                Ok(()) => p.prismatic_joint_limit_margin = m,
                Err(e) => errors.push(e),
            }
        }
        let mut by_name = Vec::new();
        match r
            .joint_limit_margin
            .as_ref()
            .map(|v| PerJoint::from_value("joint_limit_margin", v, true))
        {
            Some(Ok(PerJoint::Scalar(m))) => match margin_ok("joint_limit_margin", m) {
                Ok(()) => p.joint_limit_margin = m,
                Err(e) => errors.push(e),
            },
            Some(Ok(PerJoint::List(_))) => errors.push(ControlError::invalid(
                "joint_limit_margin",
                "is a number (rad, the revolute joints') or a map by joint name, not a list",
            )),
            Some(Ok(PerJoint::Map(entries))) => by_name = entries,
            Some(Err(e)) => errors.push(e),
            None => {}
        }
        let mut margins = p.joint_limit_margins(chain);
        for (name, m) in &by_name {
            let key = format!("joint_limit_margin.{name}");
            match joint_index("joint_limit_margin", chain, name)
                .and_then(|i| margin_ok(&key, *m).map(|()| i))
            {
                Ok(i) => {
                    margins[i] = *m;
                    keys[i] = "joint_limit_margin";
                }
                Err(e) => errors.push(e),
            }
        }
        p.set_joint_limit_margins(chain, &margins);
        let mut warnings = margin_warnings(chain, &margins, &keys);
        for (key, value, out) in [
            (
                "joint_repulsion_low",
                &r.joint_repulsion_low,
                &mut p.joint_repulsion_low,
            ),
            (
                "joint_repulsion_high",
                &r.joint_repulsion_high,
                &mut p.joint_repulsion_high,
            ),
        ] {
            if let Some(v) = per_joint(key, value, false, out, &mut errors) {
                // Explicit points replace the margin's: its warning no longer applies.
                let named: Vec<usize> = match v {
                    PerJoint::Map(entries) => entries
                        .iter()
                        .filter_map(|(name, _)| chain.joint_index(name))
                        .collect(),
                    _ => (0..n).collect(),
                };
                warnings.retain(|(joint, _)| !named.contains(joint));
            }
        }
        let mut warnings: Vec<ParamWarning> = warnings.into_iter().map(|(_, w)| w).collect();
        if let Some(f) = &joint_limits {
            for j in chain.joints() {
                let (Some((lo, hi)), Some(l)) = (f.position_limits(j.name()), j.position_limits())
                else {
                    continue;
                };
                if (lo - l.lower).abs() > 1e-9 || (hi - l.upper).abs() > 1e-9 {
                    warnings.push(ParamWarning {
                        parameter: "joint_limits_file".into(),
                        message: format!(
                            "{}: the position limits [{lo}, {hi}] of joint '{}' are not \
                             applied (the URDF's [{}, {}] hold)",
                            f.path().display(),
                            j.name(),
                            l.lower,
                            l.upper
                        ),
                    });
                }
            }
        }
        p.urdf_file = r.urdf_file.clone();
        p.base_frame = self.base_frame().to_owned();
        p.ee_frame = self.ee_frame().to_owned();
        errors.extend(p.problems(chain));
        let problems = errors
            .into_iter()
            .map(Problem::Error)
            .chain(warnings.into_iter().map(Problem::Warning))
            .collect();
        (p, problems)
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

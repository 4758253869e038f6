//! [`NodeSettings`]: the node's own private parameters (goal, end-effector source,
//! command topics, safety timeouts), split from the controller's keys, which go to
//! [`crate::control::ControlConfig`] and are validated there.
//!
//! Plain Rust on a YAML mapping (what `ros::params::private_params_as_yaml`
//! returns), so it is tested without a ROS master.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use serde::Deserialize;

use crate::control::ControlConfig;
use crate::control::param_file::yaml_text;

/// Where the end-effector pose comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum EeSourceSetting {
    /// Forward kinematics on `/joint_states`.
    #[default]
    Fk,
    /// FK corrected by a marker fixed to the end effector, seen by the goal's camera.
    Marker,
}

/// How the arm's command is published (see [`super::position_output`] for the
/// position outputs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum JointCommand {
    /// Velocities: one `std_msgs/Float64` per joint on `<joint>_velocity_controller/command`
    /// (a ros_control `JointVelocityController` each).
    #[default]
    PerJoint,
    /// Velocities: one `std_msgs/Float64MultiArray` (chain order) on
    /// `~joint_group_command_topic` (a `JointGroupVelocityController`).
    Group,
    /// One `trajectory_msgs/JointTrajectory` point (positions and velocities, chain
    /// order) on `~joint_trajectory_topic` (a `JointTrajectoryController`).
    Trajectory,
    /// Positions: one `std_msgs/Float64MultiArray` (chain order) on
    /// `~joint_group_command_topic` (a `JointGroupPositionController`).
    PositionGroup,
}

impl JointCommand {
    /// Whether the output is joint positions (`trajectory`, `position_group`).
    #[must_use]
    pub fn is_position(self) -> bool {
        matches!(self, Self::Trajectory | Self::PositionGroup)
    }

    /// snake_case name (the parameter's value).
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::PerJoint => "per_joint",
            Self::Group => "group",
            Self::Trajectory => "trajectory",
            Self::PositionGroup => "position_group",
        }
    }
}

/// `~position_reseed_threshold`: how far (rad for revolute and continuous joints, m for
/// prismatic ones) a joint's measured position may be from its commanded position
/// before the position outputs re-seed the commanded positions from the measured ones
/// (see [`super::position_output`]).
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(untagged)]
pub enum ReseedThreshold {
    /// [`DEFAULT_RESEED_THRESHOLD_ROTATIONAL`] rad, [`DEFAULT_RESEED_THRESHOLD_PRISMATIC`] m.
    #[default]
    ByJointType,
    /// One value for every joint, in each joint's unit.
    All(f64),
    /// One value per joint, chain order (an empty list: [`Self::ByJointType`]).
    PerJoint(Vec<f64>),
}

/// The default `~position_reseed_threshold` of revolute and continuous joints (rad): above
/// the lag of a trajectory controller that follows within a few control periods at
/// speed (1 rad/s × 0.15 s), far below a motion that could hurt when a blocked arm is
/// released.
pub const DEFAULT_RESEED_THRESHOLD_ROTATIONAL: f64 = 0.2;

/// The default `~position_reseed_threshold` of prismatic joints (m): a torso lift's lag
/// at its speed (0.1 m/s × 0.15 s) with margin.
pub const DEFAULT_RESEED_THRESHOLD_PRISMATIC: f64 = 0.05;

/// What starts a control tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Trigger {
    /// A timer at `~rate`.
    #[default]
    Timer,
    /// Each `/joint_states` message (lowest latency); a tick also runs when none came
    /// for one period, so that stale inputs still give a zero command.
    JointStates,
}

/// The default `~ee_marker_filter_time` (s): at a 15 Hz detector each detection moves
/// the correction by 12 %, which cuts the noise of a still marker to about a quarter
/// while following a changing offset within a second or two.
pub const DEFAULT_EE_MARKER_FILTER_TIME: f64 = 0.5;

/// The default `~success_hold_time` (s): a few ticks at the paper's 20 Hz, enough that
/// a single noisy detection under the tolerance does not end the run.
pub const DEFAULT_SUCCESS_HOLD_TIME: f64 = 0.3;

/// The default `~joint_trajectory_topic`: a `JointTrajectoryController` named
/// `arm_controller` (as most ROS 1 arm configurations call it).
pub const DEFAULT_JOINT_TRAJECTORY_TOPIC: &str = "arm_controller/command";

/// Longest timeout accepted (`joint_state_timeout`, `goal_hold_timeout`,
/// `error_timeout`): a day, in seconds.
pub const MAX_TIMEOUT: f64 = 86_400.0;

/// The node's parameters that are not controller parameters. Durations in seconds,
/// offsets `[x, y, z (m), roll, pitch, yaw (rad)]` (fixed-axis roll-pitch-yaw, as URDF).
#[derive(Debug, Clone, PartialEq)]
pub struct NodeSettings {
    /// `~goal_frame`: tf frame of the goal marker.
    pub goal_frame: String,
    /// `~goal_offset`: the goal in the marker frame (`marker_T_goal`).
    pub goal_offset: Isometry3<f64>,
    /// `~goal_pose_topic`: the optional `geometry_msgs/PoseStamped` goal topic.
    pub goal_pose_topic: String,
    /// `~fixed_frame`: a world-fixed frame (odometry) through which a held goal is
    /// carried while the base moves; unused when not in the tf tree.
    pub fixed_frame: String,
    /// `~ee_source`.
    pub ee_source: EeSourceSetting,
    /// `~ee_marker_frame`: tf frame of the end-effector marker.
    pub ee_marker_frame: String,
    /// `~ee_marker_offset`: the end effector in the marker frame (`marker_T_ee`).
    pub ee_marker_offset: Isometry3<f64>,
    /// `~ee_marker_filter_time`: time constant (s) of the low-pass on the end-effector
    /// marker's correction (see [`super::ee_marker`]); 0: the latest measurement; in
    /// `[0, MAX_TIMEOUT]`.
    pub ee_marker_filter_time: f64,
    /// `~joint_command`.
    pub joint_command: JointCommand,
    /// `~joint_group_command_topic`; `None` (absent or empty): see
    /// [`Self::group_command_topic`].
    pub joint_group_command_topic: Option<String>,
    /// `~joint_trajectory_topic`: where `joint_command: trajectory` publishes.
    pub joint_trajectory_topic: String,
    /// `~trajectory_time_from_start` (s): the trajectory point's `time_from_start`; 0:
    /// one control period (see [`Self::trajectory_duration`]); in `[0, MAX_TIMEOUT]`.
    pub trajectory_time_from_start: f64,
    /// `~position_reseed_threshold`.
    pub position_reseed_threshold: ReseedThreshold,
    /// `~autostart`: run at once instead of waiting for `e_start`.
    pub autostart: bool,
    /// `~follow`: after reaching the goal, say `e_success` once and keep servoing it
    /// (a moving object, a handover) until `e_stop`, instead of going idle.
    pub follow: bool,
    /// `~joint_state_timeout`: joint positions older than this give a zero command (s);
    /// in `(0, MAX_TIMEOUT]`.
    pub joint_state_timeout: f64,
    /// `~goal_hold_timeout`: how long the last goal is kept while it is not seen (s);
    /// in `[0, MAX_TIMEOUT]`.
    pub goal_hold_timeout: f64,
    /// `~goal_filter`, `~goal_filter_time` (s, in `[0, MAX_TIMEOUT]`),
    /// `~goal_outlier_distance` (m, ≥ 0 and finite): the goal estimated from its
    /// detections (see [`super::goal_filter`]); the latest detection by default.
    pub goal_filter: super::goal_filter::GoalFilterSettings,
    /// `~error_timeout`: how long zero commands from stale joints or failed solves are
    /// tolerated before the run fails with `e_failure` (s); in `[0, MAX_TIMEOUT]`.
    pub error_timeout: f64,
    /// `~success_hold_time`: how long the error must stay within the tolerances, on
    /// every tick with a good solve, before `e_success` (s); in `[0, MAX_TIMEOUT]`; 0:
    /// the first tick within them (the original node).
    pub success_hold_time: f64,
    /// `~success_at_rest`: `e_success` only on a tick where the pose the robot would
    /// come to rest at, braking now within the acceleration limits, is within the
    /// tolerances too (see [`crate::control::TickOutput::rest_within_tolerance`]), so
    /// the robot stops where it was judged; `false`: the error now alone (the original
    /// node, which zeroed its command at once). On by default.
    pub success_at_rest: bool,
    /// `~trigger`.
    pub trigger: Trigger,
    /// `~urdf_file`: the robot model file; `None` (absent or empty) means the URDF
    /// text of `/robot_description`.
    pub urdf_file: Option<String>,
    /// `~robot_config`: a robot config file (`robots/*.yaml`) whose collision settings
    /// (`disabled_collision_pairs`, `collision_replacements`, `srdf`) complete the URDF's
    /// `<collision>` geometry; `None` (absent or empty): the URDF's geometry alone, every
    /// pair of links not joined directly checked.
    pub robot_config: Option<String>,
    /// `~static_obstacles`: scene obstacles for the node's lifetime, each fixed in a
    /// tf frame of its own (see [`crate::model::ObstacleSpec`]; e.g. a table in `odom`
    /// or `map`); empty by default.
    pub static_obstacles: Vec<crate::model::ObstacleSpec>,
    /// `~obstacle_tf_timeout` (s): an obstacle whose frame's newest transform to the
    /// base frame is older than this cannot be placed, and the tick is an input fault
    /// (zero command) — the robot never moves beside an obstacle it cannot place.
    pub obstacle_tf_timeout: f64,
    /// `~jog_enabled`, `~jog_timeout` (s), `~jog_max_linear_speed` (m/s),
    /// `~jog_max_angular_speed` (rad/s): the `~delta_twist_cmds` input.
    pub jog: super::jog::JogSettings,
    /// `~gaze_enabled`, `~head_joints`, `~head_command_topics`, `~gaze_camera_frame`:
    /// the head controller (see [`super::gaze`]); off by default.
    pub gaze: super::gaze::GazeSettings,
}

impl Default for NodeSettings {
    fn default() -> Self {
        Self {
            goal_frame: "ar_marker_0".into(),
            goal_offset: Isometry3::identity(),
            goal_pose_topic: "~goal_pose".into(),
            fixed_frame: "odom".into(),
            ee_source: EeSourceSetting::Fk,
            ee_marker_frame: "ee_marker".into(),
            ee_marker_offset: Isometry3::identity(),
            ee_marker_filter_time: DEFAULT_EE_MARKER_FILTER_TIME,
            joint_command: JointCommand::PerJoint,
            joint_group_command_topic: None,
            joint_trajectory_topic: DEFAULT_JOINT_TRAJECTORY_TOPIC.into(),
            trajectory_time_from_start: 0.0,
            position_reseed_threshold: ReseedThreshold::ByJointType,
            autostart: false,
            follow: false,
            joint_state_timeout: 0.25,
            goal_hold_timeout: 1.0,
            goal_filter: super::goal_filter::GoalFilterSettings::default(),
            error_timeout: 1.0,
            success_hold_time: DEFAULT_SUCCESS_HOLD_TIME,
            success_at_rest: true,
            trigger: Trigger::Timer,
            urdf_file: None,
            robot_config: None,
            static_obstacles: Vec::new(),
            obstacle_tf_timeout: 0.5,
            jog: super::jog::JogSettings::default(),
            gaze: super::gaze::GazeSettings::default(),
        }
    }
}

/// The node's keys (as in [`RawNodeSettings`]); every other key is the controller's.
pub const NODE_KEYS: &[&str] = &[
    "robot_config",
    "goal_frame",
    "goal_offset",
    "goal_pose_topic",
    "fixed_frame",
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
    "error_timeout",
    "success_hold_time",
    "success_at_rest",
    "trigger",
    "urdf_file",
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

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNodeSettings {
    goal_frame: Option<String>,
    goal_offset: Option<[f64; 6]>,
    goal_pose_topic: Option<String>,
    fixed_frame: Option<String>,
    ee_source: Option<EeSourceSetting>,
    ee_marker_frame: Option<String>,
    ee_marker_offset: Option<[f64; 6]>,
    ee_marker_filter_time: Option<f64>,
    joint_command: Option<JointCommand>,
    joint_group_command_topic: Option<String>,
    joint_trajectory_topic: Option<String>,
    trajectory_time_from_start: Option<f64>,
    position_reseed_threshold: Option<ReseedThreshold>,
    autostart: Option<bool>,
    follow: Option<bool>,
    joint_state_timeout: Option<f64>,
    goal_hold_timeout: Option<f64>,
    goal_filter: Option<super::goal_filter::GoalFilterKind>,
    goal_filter_time: Option<f64>,
    goal_outlier_distance: Option<f64>,
    error_timeout: Option<f64>,
    success_hold_time: Option<f64>,
    success_at_rest: Option<bool>,
    trigger: Option<Trigger>,
    urdf_file: Option<String>,
    robot_config: Option<String>,
    static_obstacles: Option<Vec<crate::model::ObstacleSpec>>,
    obstacle_tf_timeout: Option<f64>,
    jog_enabled: Option<bool>,
    jog_timeout: Option<f64>,
    jog_max_linear_speed: Option<f64>,
    jog_max_angular_speed: Option<f64>,
    gaze_enabled: Option<bool>,
    head_joints: Option<Vec<String>>,
    head_command_topics: Option<Vec<String>>,
    gaze_camera_frame: Option<String>,
}

/// A bad node parameter, or a bad controller parameter found while splitting.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SettingsError {
    /// The private namespace is not a mapping.
    #[error("the private parameters are not a mapping of names to values: {0}")]
    NotAMapping(String),
    /// A node parameter has the wrong type or an unknown value.
    #[error("parameter '~{key}': {reason}")]
    Invalid {
        /// The key.
        key: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// A controller parameter was rejected by the controller's loader.
    #[error(transparent)]
    Control(#[from] crate::control::ControlError),
}

/// `[x, y, z, roll, pitch, yaw]` → `Isometry3` (R = Rz(yaw)·Ry(pitch)·Rx(roll)).
#[must_use]
pub fn isometry_from_xyz_rpy(v: &[f64; 6]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(v[0], v[1], v[2]),
        UnitQuaternion::from_euler_angles(v[3], v[4], v[5]),
    )
}

impl NodeSettings {
    /// Splits the private parameters into node settings (validated) and the
    /// controller's [`ControlConfig`] (parsed by the controller's loader; its values are
    /// validated against the chain by [`ControlConfig::params`]).
    ///
    /// # Errors
    /// [`SettingsError`] naming the first bad key.
    pub fn from_private_params(
        params: &serde_norway::Value,
    ) -> Result<(NodeSettings, ControlConfig), SettingsError> {
        let map = match params {
            serde_norway::Value::Mapping(m) => m.clone(),
            serde_norway::Value::Null => serde_norway::Mapping::new(),
            other => return Err(SettingsError::NotAMapping(format!("{other:?}"))),
        };
        let mut node = serde_norway::Mapping::new();
        let mut control = serde_norway::Mapping::new();
        for (key, value) in map {
            if key.as_str().is_some_and(|k| NODE_KEYS.contains(&k)) {
                node.insert(key, value);
            } else {
                control.insert(key, value);
            }
        }
        let mut settings = NodeSettings::default();
        for (key, value) in node {
            let key = key.as_str().unwrap_or_default().to_owned();
            let mut one = serde_norway::Mapping::new();
            one.insert(serde_norway::Value::String(key.clone()), value.clone());
            let raw: RawNodeSettings = serde_norway::from_value(serde_norway::Value::Mapping(one))
                .map_err(|e| SettingsError::Invalid {
                    key: key.clone(),
                    reason: format!("{e} (value {})", yaml_text(&value)),
                })?;
            settings.apply(raw);
        }
        settings.validate()?;
        let control_text = serde_norway::to_string(&serde_norway::Value::Mapping(control))
            .map_err(|e| SettingsError::NotAMapping(e.to_string()))?;
        let config = ControlConfig::from_yaml_str(&control_text)?;
        Ok((settings, config))
    }

    fn apply(&mut self, raw: RawNodeSettings) {
        macro_rules! take {
            ($($field:ident),*) => {$( if let Some(v) = raw.$field { self.$field = v; } )*};
        }
        take!(
            goal_frame,
            goal_pose_topic,
            fixed_frame,
            ee_source,
            ee_marker_frame,
            ee_marker_filter_time,
            joint_command,
            joint_trajectory_topic,
            trajectory_time_from_start,
            position_reseed_threshold,
            autostart,
            follow,
            joint_state_timeout,
            goal_hold_timeout,
            error_timeout,
            success_hold_time,
            success_at_rest,
            trigger,
            static_obstacles,
            obstacle_tf_timeout
        );
        if let Some(v) = raw.goal_offset {
            self.goal_offset = isometry_from_xyz_rpy(&v);
        }
        if let Some(v) = raw.ee_marker_offset {
            self.ee_marker_offset = isometry_from_xyz_rpy(&v);
        }
        if let Some(v) = raw.goal_filter {
            self.goal_filter.kind = v;
        }
        if let Some(v) = raw.goal_filter_time {
            self.goal_filter.time = v;
        }
        if let Some(v) = raw.goal_outlier_distance {
            self.goal_filter.outlier_distance = v;
        }
        if let Some(v) = raw.jog_enabled {
            self.jog.enabled = v;
        }
        if let Some(v) = raw.jog_timeout {
            self.jog.timeout = v;
        }
        if let Some(v) = raw.jog_max_linear_speed {
            self.jog.max_linear_speed = v;
        }
        if let Some(v) = raw.jog_max_angular_speed {
            self.jog.max_angular_speed = v;
        }
        if let Some(v) = raw.gaze_enabled {
            self.gaze.enabled = v;
        }
        if let Some(v) = raw.head_joints {
            self.gaze.head_joints = v;
        }
        if let Some(v) = raw.head_command_topics {
            self.gaze.head_command_topics = v;
        }
        if let Some(v) = raw.gaze_camera_frame {
            self.gaze.camera_frame = v;
        }
        if let Some(v) = raw.urdf_file {
            self.urdf_file = (!v.is_empty()).then_some(v);
        }
        if let Some(v) = raw.robot_config {
            self.robot_config = (!v.is_empty()).then_some(v);
        }
        if let Some(v) = raw.joint_group_command_topic {
            self.joint_group_command_topic = (!v.trim().is_empty()).then_some(v);
        }
    }

    /// Where `joint_command: group` and `position_group` publish: `~joint_group_command_topic`,
    /// or by default `joint_group_velocity_controller/command` (velocities) and
    /// `joint_group_position_controller/command` (positions).
    #[must_use]
    pub fn group_command_topic(&self) -> &str {
        match (&self.joint_group_command_topic, self.joint_command) {
            (Some(topic), _) => topic,
            (None, JointCommand::PositionGroup) => "joint_group_position_controller/command",
            (None, _) => "joint_group_velocity_controller/command",
        }
    }

    /// The trajectory point's `time_from_start` (s): `~trajectory_time_from_start`, or
    /// `dt` (one control period) when that is 0.
    #[must_use]
    pub fn trajectory_duration(&self, dt: f64) -> f64 {
        if self.trajectory_time_from_start > 0.0 {
            self.trajectory_time_from_start
        } else {
            dt
        }
    }

    /// Checks ranges and names: the timeouts are in `[0, MAX_TIMEOUT]` s
    /// (`joint_state_timeout` > 0).
    ///
    /// # Errors
    /// [`SettingsError::Invalid`] for the first bad value.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let invalid = |key: &str, reason: String| {
            Err(SettingsError::Invalid {
                key: key.to_owned(),
                reason,
            })
        };
        for (key, value) in [
            ("joint_state_timeout", self.joint_state_timeout),
            ("goal_hold_timeout", self.goal_hold_timeout),
            ("error_timeout", self.error_timeout),
            ("success_hold_time", self.success_hold_time),
            ("ee_marker_filter_time", self.ee_marker_filter_time),
            ("goal_filter_time", self.goal_filter.time),
            ("obstacle_tf_timeout", self.obstacle_tf_timeout),
            ("jog_timeout", self.jog.timeout),
            (
                "trajectory_time_from_start",
                self.trajectory_time_from_start,
            ),
        ] {
            // Bounded above so that every timeout converts to a `Duration`.
            if !(0.0..=MAX_TIMEOUT).contains(&value)
                || (key == "joint_state_timeout" && value == 0.0)
            {
                let allowed = if key == "joint_state_timeout" {
                    "> 0"
                } else {
                    "≥ 0"
                };
                return invalid(
                    key,
                    format!(
                        "{value} s must be a finite number {allowed} and ≤ {MAX_TIMEOUT} (a day)"
                    ),
                );
            }
        }
        if let Err((key, reason)) = self.gaze.validate() {
            return invalid(key, reason);
        }
        let gate = self.goal_filter.outlier_distance;
        if !(gate.is_finite() && gate >= 0.0) {
            return invalid(
                "goal_outlier_distance",
                format!("{gate} m must be a finite distance ≥ 0 (0: no outlier rejection)"),
            );
        }
        for (key, value) in [
            ("goal_frame", &self.goal_frame),
            ("goal_pose_topic", &self.goal_pose_topic),
            ("ee_marker_frame", &self.ee_marker_frame),
            ("joint_trajectory_topic", &self.joint_trajectory_topic),
        ] {
            if value.trim().is_empty() {
                return invalid(key, "must not be empty".into());
            }
        }
        for (key, value) in [
            ("jog_max_linear_speed", self.jog.max_linear_speed),
            ("jog_max_angular_speed", self.jog.max_angular_speed),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return invalid(key, format!("{value} must be a finite number > 0"));
            }
        }
        let thresholds: &[f64] = match &self.position_reseed_threshold {
            ReseedThreshold::ByJointType => &[],
            ReseedThreshold::All(value) => std::slice::from_ref(value),
            ReseedThreshold::PerJoint(values) => values,
        };
        if let Some(bad) = thresholds.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return invalid(
                "position_reseed_threshold",
                format!("{bad} must be a finite number > 0 (rad or m by joint type)"),
            );
        }
        for spec in &self.static_obstacles {
            spec.validate().map_err(|e| SettingsError::Invalid {
                key: "static_obstacles".into(),
                reason: e.to_string(),
            })?;
        }
        for (key, pose) in [
            ("goal_offset", &self.goal_offset),
            ("ee_marker_offset", &self.ee_marker_offset),
        ] {
            let finite = pose.translation.vector.iter().all(|v| v.is_finite())
                && pose.rotation.coords.iter().all(|v| v.is_finite());
            if !finite {
                return invalid(key, "values must be finite numbers".into());
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn yaml(text: &str) -> serde_norway::Value {
        serde_norway::from_str(text).unwrap()
    }

    #[test]
    fn node_and_controller_keys_are_split() {
        let (s, cfg) = NodeSettings::from_private_params(&yaml(
            "{goal_frame: box, goal_offset: [0, 0, 0.1, 0, 0, 0], rate: 50, mode: arm, \
             ee_source: marker, joint_command: group, autostart: true, urdf_file: '', \
             base_frame: base_link, trigger: joint_states}",
        ))
        .unwrap();
        assert_eq!(s.goal_frame, "box");
        assert!((s.goal_offset.translation.z - 0.1).abs() < 1e-15);
        assert_eq!(s.ee_source, EeSourceSetting::Marker);
        assert_eq!(s.joint_command, JointCommand::Group);
        assert_eq!(s.trigger, Trigger::JointStates);
        assert!(s.autostart);
        assert_eq!(s.urdf_file, None);
        assert_eq!(cfg.base_frame(), "base_link");
        // Defaults.
        let (d, _) = NodeSettings::from_private_params(&yaml("{}")).unwrap();
        assert_eq!(d, NodeSettings::default());
        assert_eq!(d.goal_frame, "ar_marker_0");
        assert!((d.joint_state_timeout - 0.25).abs() < 1e-15);
    }

    #[test]
    fn bad_values_name_the_key() {
        let e = NodeSettings::from_private_params(&yaml("{ee_source: camera}")).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("'~ee_source'"), "{text}");
        assert!(text.contains("camera"), "{text}");
        let e = NodeSettings::from_private_params(&yaml("{joint_state_timeout: -1}")).unwrap_err();
        assert!(e.to_string().contains("joint_state_timeout"), "{e}");
        let e = NodeSettings::from_private_params(&yaml("{goal_offset: [1, 2]}")).unwrap_err();
        assert!(e.to_string().contains("goal_offset"), "{e}");
        let e = NodeSettings::from_private_params(&yaml("{goal_frame: ''}")).unwrap_err();
        assert!(e.to_string().contains("must not be empty"), "{e}");
        // Controller keys go through the controller's loader: typos are caught there.
        let e = NodeSettings::from_private_params(&yaml("{rat: 20}")).unwrap_err();
        assert!(e.to_string().contains("'rat'"), "{e}");
    }

    #[test]
    fn position_outputs_and_their_topics() {
        let (d, _) = NodeSettings::from_private_params(&yaml("{}")).unwrap();
        assert_eq!(
            d.group_command_topic(),
            "joint_group_velocity_controller/command"
        );
        assert_eq!(d.joint_trajectory_topic, "arm_controller/command");
        assert!((d.trajectory_duration(0.05) - 0.05).abs() < 1e-15);
        assert_eq!(d.position_reseed_threshold, ReseedThreshold::ByJointType);
        let (t, _) = NodeSettings::from_private_params(&yaml(
            "{joint_command: trajectory, joint_trajectory_topic: /scaled_pos_traj_controller/command, \
             trajectory_time_from_start: 0.1, position_reseed_threshold: 0.3}",
        ))
        .unwrap();
        assert_eq!(t.joint_command, JointCommand::Trajectory);
        assert!(t.joint_command.is_position());
        assert_eq!(
            t.joint_trajectory_topic,
            "/scaled_pos_traj_controller/command"
        );
        assert!((t.trajectory_duration(0.05) - 0.1).abs() < 1e-15);
        assert_eq!(t.position_reseed_threshold, ReseedThreshold::All(0.3));
        let (g, _) = NodeSettings::from_private_params(&yaml(
            "{joint_command: position_group, joint_group_command_topic: '', \
             position_reseed_threshold: [0.1, 0.02]}",
        ))
        .unwrap();
        assert_eq!(
            g.group_command_topic(),
            "joint_group_position_controller/command"
        );
        assert_eq!(
            g.position_reseed_threshold,
            ReseedThreshold::PerJoint(vec![0.1, 0.02])
        );
        let (named, _) = NodeSettings::from_private_params(&yaml(
            "{joint_command: position_group, joint_group_command_topic: arm/positions}",
        ))
        .unwrap();
        assert_eq!(named.group_command_topic(), "arm/positions");
        for (text, key) in [
            (
                "{position_reseed_threshold: -0.1}",
                "position_reseed_threshold",
            ),
            (
                "{position_reseed_threshold: [0.1, .nan]}",
                "position_reseed_threshold",
            ),
            (
                "{position_reseed_threshold: fast}",
                "position_reseed_threshold",
            ),
            (
                "{trajectory_time_from_start: -1}",
                "trajectory_time_from_start",
            ),
            ("{joint_trajectory_topic: ' '}", "joint_trajectory_topic"),
            ("{joint_command: positions}", "joint_command"),
        ] {
            let e = NodeSettings::from_private_params(&yaml(text)).unwrap_err();
            assert!(e.to_string().contains(key), "{text}: {e}");
        }
    }

    #[test]
    fn rpy_offsets_follow_the_urdf_convention() {
        let iso = isometry_from_xyz_rpy(&[1.0, 2.0, 3.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let p = iso * nalgebra::Point3::new(1.0, 0.0, 0.0);
        assert!(
            (p - nalgebra::Point3::new(1.0, 3.0, 3.0)).norm() < 1e-12,
            "{p}"
        );
    }
}

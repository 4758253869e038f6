//! [`Gaze`]: active gaze — a head controller that points the head camera at what the
//! run needs to see, within the head joints' position and velocity limits, so that the
//! goal marker (and the end-effector marker when it is used) stays in view. The paper's
//! operators turned MBot's head by hand to do this (§VIII-E).
//!
//! The head is any chain from the base frame to the camera's optical frame (REP 103:
//! z forward, x right, y down): its movable joints named in `~head_joints` are aimed,
//! any other movable joint on the way (a torso lift) is taken at its measured position.
//! Aiming minimises the pointing error `e = (atan2(x, z), atan2(y, z))` of the target
//! point `(x, y, z)` in the camera frame by damped Gauss–Newton steps within the joint
//! limits (a pan-only head zeroes the horizontal part; the vertical one is what its
//! fixed tilt leaves), then the command moves toward that aim by at most each joint's
//! velocity limit times the tick period, from the last command (or the measured
//! position at the first tick).
//!
//! The aim point is the goal's position in the base frame; with the end-effector
//! marker in use, the midpoint of the goal and the end effector, so that the camera
//! keeps both markers in view as the gripper closes in. Without a goal (not seen yet)
//! the head holds its command. Middleware-free: [`super::NodeCore`] runs it; the ROS
//! adapter publishes its commands as `std_msgs/Float64` on `~head_command_topics`.
//! Pre-allocated: aiming allocates nothing.

use nalgebra::{Point3, Vector3};

use crate::kinematics::{ChainWorkspace, compute_forward_kinematics};
use crate::model::{Chain, PositionLimits, RobotModel};

/// Gauss–Newton steps per aim (warm-started from the last aim, so a target that moved
/// little converges in one or two).
const AIM_ITERATIONS: usize = 8;
/// Damping of the Gauss–Newton steps (rad², on the pointing error).
const AIM_DAMPING: f64 = 1e-4;
/// Finite-difference step of the pointing error's Jacobian (rad).
const JACOBIAN_STEP: f64 = 1e-6;
/// Stop once the step is below this (rad).
const AIM_TOLERANCE: f64 = 1e-7;
/// Velocity limit (rad/s or m/s) of a head joint whose URDF gives none.
const DEFAULT_HEAD_SPEED: f64 = 1.0;
/// Most head joints aimed (the pointing error has two components; a third joint is
/// redundant, more than four is not a head).
pub const MAX_HEAD_JOINTS: usize = 4;

/// The default position command topic of a head joint,
/// `<joint>_position_controller/command` (a ros_control `JointPositionController`): where
/// the node publishes and the `sim` node listens.
#[must_use]
pub fn position_command_topic(joint: &str) -> String {
    format!("{joint}_position_controller/command")
}

/// The gaze parameters (`~gaze_enabled`, `~head_joints`, `~head_command_topics`,
/// `~gaze_camera_frame`).
#[derive(Debug, Clone, PartialEq)]
pub struct GazeSettings {
    /// `~gaze_enabled`: run the head controller (off by default: the head is left to
    /// whoever moves it today).
    pub enabled: bool,
    /// `~head_joints`: the head joints to aim, in any order.
    pub head_joints: Vec<String>,
    /// `~head_command_topics`: one `std_msgs/Float64` position command topic per head
    /// joint (same order); empty: `<joint>_position_controller/command`.
    pub head_command_topics: Vec<String>,
    /// `~gaze_camera_frame`: the camera's optical frame (z forward), the tip of the
    /// head chain.
    pub camera_frame: String,
}

impl Default for GazeSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            head_joints: vec!["head_pan_joint".into()],
            head_command_topics: Vec::new(),
            camera_frame: "head_camera_optical_frame".into(),
        }
    }
}

impl GazeSettings {
    /// The command topic of each head joint (`~head_command_topics`, or
    /// [`position_command_topic`] of each).
    #[must_use]
    pub fn command_topics(&self) -> Vec<String> {
        if self.head_command_topics.is_empty() {
            self.head_joints
                .iter()
                .map(|j| position_command_topic(j))
                .collect()
        } else {
            self.head_command_topics.clone()
        }
    }

    /// Checks what does not need the robot model: at least one and at most
    /// [`MAX_HEAD_JOINTS`] head joints, no repeats, one topic per joint.
    ///
    /// # Errors
    /// `(key, reason)` of the first bad parameter.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if !self.enabled {
            return Ok(());
        }
        let n = self.head_joints.len();
        if n == 0 || n > MAX_HEAD_JOINTS {
            return Err((
                "head_joints",
                format!("gaze needs 1 to {MAX_HEAD_JOINTS} head joints, got {n}"),
            ));
        }
        if let Some(j) = self
            .head_joints
            .iter()
            .enumerate()
            .find(|(i, j)| self.head_joints[..*i].contains(j))
        {
            return Err(("head_joints", format!("'{}' is listed twice", j.1)));
        }
        if !self.head_command_topics.is_empty() && self.head_command_topics.len() != n {
            return Err((
                "head_command_topics",
                format!(
                    "{} topics for {n} head joints (one per joint, same order, or none for \
                     <joint>_position_controller/command)",
                    self.head_command_topics.len()
                ),
            ));
        }
        if let Some(t) = self.head_command_topics.iter().find(|t| t.is_empty()) {
            return Err((
                "head_command_topics",
                format!("an empty topic name ({t:?})"),
            ));
        }
        if self.camera_frame.is_empty() {
            return Err(("gaze_camera_frame", "an empty frame name".into()));
        }
        Ok(())
    }
}

/// Why the head chain cannot be aimed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GazeError {
    /// No chain from the base frame to the camera frame.
    #[error("gaze: no chain from '{base}' to the camera frame '{camera}': {reason}")]
    NoChain {
        /// The base frame.
        base: String,
        /// `~gaze_camera_frame`.
        camera: String,
        /// The model's error.
        reason: String,
    },
    /// Not 1 to [`MAX_HEAD_JOINTS`] head joints.
    #[error("gaze: head_joints names {0} joints, 1 to {MAX_HEAD_JOINTS} are aimed")]
    HeadJointCount(usize),
    /// A head joint is not a movable joint of that chain.
    #[error(
        "gaze: head joint '{joint}'{hint} is not a movable joint between '{base}' and \
         '{camera}'; the movable joints there:{found}"
    )]
    NotOnChain {
        /// The joint.
        joint: String,
        /// " (did you mean '...'?)" with the closest joint there, or empty.
        hint: String,
        /// The base frame.
        base: String,
        /// The camera frame.
        camera: String,
        /// The chain's movable joints.
        found: String,
    },
}

/// The head controller: its chain, limits and last command (see the module docs).
#[derive(Debug, Clone)]
pub struct Gaze {
    chain: Chain,
    ws: ChainWorkspace,
    /// Chain index of each head joint (`~head_joints` order).
    head: Vec<usize>,
    limits: Vec<PositionLimits>,
    speeds: Vec<f64>,
    names: Vec<String>,
    /// Chain configuration being aimed (other joints: measured).
    q: Vec<f64>,
    /// The aim (head joints, `~head_joints` order), warm start of the next.
    aim: Vec<f64>,
    /// The last command (head joints), valid when `commanded`.
    command: Vec<f64>,
    /// Whether a command was given since the start or the last [`Self::reset`].
    commanded: bool,
    jac: [[f64; MAX_HEAD_JOINTS]; 2],
}

impl Gaze {
    /// The head chain from `base_frame` to the settings' camera frame in `model`.
    ///
    /// # Errors
    /// [`GazeError`] when there is no such chain or a head joint is not on it.
    pub fn new(
        model: &RobotModel,
        base_frame: &str,
        settings: &GazeSettings,
    ) -> Result<Self, GazeError> {
        let chain = model
            .chain_named(
                base_frame,
                &settings.camera_frame,
                ["base_frame", "gaze_camera_frame"],
            )
            .map_err(|e| GazeError::NoChain {
                base: base_frame.into(),
                camera: settings.camera_frame.clone(),
                reason: e.to_string(),
            })?;
        Self::from_chain(chain, &settings.head_joints)
    }

    /// The head controller of `chain` (base frame → camera optical frame) aiming the
    /// movable joints named `head_joints`.
    ///
    /// # Errors
    /// [`GazeError::NotOnChain`] when a head joint is not a movable joint of `chain`,
    /// [`GazeError::HeadJointCount`] for none or more than [`MAX_HEAD_JOINTS`].
    pub fn from_chain(chain: Chain, head_joints: &[String]) -> Result<Self, GazeError> {
        if head_joints.is_empty() || head_joints.len() > MAX_HEAD_JOINTS {
            return Err(GazeError::HeadJointCount(head_joints.len()));
        }
        let mut head = Vec::with_capacity(head_joints.len());
        for joint in head_joints {
            let Some(i) = chain.joint_index(joint) else {
                return Err(GazeError::NotOnChain {
                    joint: joint.clone(),
                    hint: crate::model::closest_name::did_you_mean(joint, chain.joint_names()),
                    base: chain.root().into(),
                    camera: chain.tip().into(),
                    found: crate::model::closest_name::name_list(chain.joint_names()),
                });
            };
            head.push(i);
        }
        let joints = chain.joints();
        let limits = head
            .iter()
            .map(|&i| {
                joints[i].position_limits().unwrap_or(PositionLimits {
                    lower: -std::f64::consts::PI,
                    upper: std::f64::consts::PI,
                })
            })
            .collect();
        let speeds = head
            .iter()
            .map(|&i| {
                joints[i]
                    .velocity_limit()
                    .filter(|v| *v > 0.0)
                    .unwrap_or(DEFAULT_HEAD_SPEED)
            })
            .collect();
        let n = head.len();
        Ok(Self {
            ws: ChainWorkspace::new(&chain),
            q: vec![0.0; chain.dof()],
            names: head_joints.to_vec(),
            head,
            limits,
            speeds,
            aim: vec![0.0; n],
            command: vec![0.0; n],
            commanded: false,
            jac: [[0.0; MAX_HEAD_JOINTS]; 2],
            chain,
        })
    }

    /// The head chain (`base → camera optical frame`).
    #[must_use]
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The head joints' names (`~head_joints` order).
    #[must_use]
    pub fn head_joints(&self) -> &[String] {
        &self.names
    }

    /// The last command (head joints, rad or m), `None` before the first aim.
    #[must_use]
    pub fn command(&self) -> Option<&[f64]> {
        self.commanded.then_some(self.command.as_slice())
    }

    /// Forgets the last command (the next aim starts from the measured head).
    pub fn reset(&mut self) {
        self.commanded = false;
    }

    /// One tick: aims at `base_p_target` (base frame, m) and returns the head command
    /// (`~head_joints` order), moved from the last command (or from `measured` at the
    /// first tick) by at most each joint's velocity limit × `dt` (s). `measured(name)`
    /// gives a joint's measured position (rad or m) when known: the head joints' start
    /// and the other movable joints of the chain (0 when unknown). Without a target the
    /// command holds (`None` before any command and without a measurement).
    pub fn update(
        &mut self,
        base_p_target: Option<&Vector3<f64>>,
        measured: impl Fn(&str) -> Option<f64>,
        dt: f64,
    ) -> Option<&[f64]> {
        for (i, joint) in self.chain.joints().iter().enumerate() {
            if !self.head.contains(&i) {
                self.q[i] = measured(joint.name())
                    .filter(|v| v.is_finite())
                    .unwrap_or(0.0);
            }
        }
        if !self.commanded {
            let mut known = true;
            for (c, name) in self.command.iter_mut().zip(&self.names) {
                match measured(name).filter(|v| v.is_finite()) {
                    Some(v) => *c = v,
                    None => known = false,
                }
            }
            if known {
                self.aim.copy_from_slice(&self.command);
            } else {
                // No head position known: aim at once (the first command is the aim).
                let target = base_p_target?;
                self.aim_at(target);
                self.command.copy_from_slice(&self.aim);
                self.commanded = true;
                return Some(&self.command);
            }
            self.commanded = true;
        }
        if let Some(target) = base_p_target.filter(|p| p.iter().all(|v| v.is_finite())) {
            self.aim_at(target);
            for (k, c) in self.command.iter_mut().enumerate() {
                let step = self.speeds[k] * dt.max(0.0);
                *c += (self.aim[k] - *c).clamp(-step, step);
            }
        }
        Some(&self.command)
    }

    /// The head joints (`~head_joints` order, rad or m) pointing the camera at
    /// `base_p_target` (base frame, m), at once: no velocity limit, no command kept
    /// (warm-started from the last aim). `measured(name)` gives the other movable
    /// joints' positions (0 when unknown). What a head moved by hand would be set to.
    pub fn aim(
        &mut self,
        base_p_target: &Vector3<f64>,
        measured: impl Fn(&str) -> Option<f64>,
    ) -> &[f64] {
        for (i, joint) in self.chain.joints().iter().enumerate() {
            if !self.head.contains(&i) {
                self.q[i] = measured(joint.name())
                    .filter(|v| v.is_finite())
                    .unwrap_or(0.0);
            }
        }
        if base_p_target.iter().all(|v| v.is_finite()) {
            self.aim_at(base_p_target);
        }
        &self.aim
    }

    /// Sets `self.aim` to the head joints minimising the pointing error at `target`,
    /// starting from the last aim.
    fn aim_at(&mut self, target: &Vector3<f64>) {
        let n = self.head.len();
        let target = Point3::from(*target);
        for _ in 0..AIM_ITERATIONS {
            let Some(e) = self.pointing_error(&target) else {
                return;
            };
            for k in 0..n {
                let saved = self.aim[k];
                self.aim[k] = saved + JACOBIAN_STEP;
                let Some(e_k) = self.pointing_error(&target) else {
                    self.aim[k] = saved;
                    return;
                };
                self.aim[k] = saved;
                self.jac[0][k] = (e_k[0] - e[0]) / JACOBIAN_STEP;
                self.jac[1][k] = (e_k[1] - e[1]) / JACOBIAN_STEP;
            }
            // Δ = −Jᵀ (J Jᵀ + δ I)⁻¹ e: a 2 × 2 solve for any number of joints.
            let j = &self.jac;
            let dot = |a: usize, b: usize| (0..n).map(|k| j[a][k] * j[b][k]).sum::<f64>();
            let (a, b, d) = (dot(0, 0) + AIM_DAMPING, dot(0, 1), dot(1, 1) + AIM_DAMPING);
            let det = a * d - b * b;
            if det.is_nan() || det <= 0.0 {
                return;
            }
            let y = [(d * e[0] - b * e[1]) / det, (a * e[1] - b * e[0]) / det];
            let mut largest = 0.0_f64;
            let columns = j[0][..n].iter().zip(&j[1][..n]);
            for ((aim, limits), (jx, jy)) in self.aim.iter_mut().zip(&self.limits).zip(columns) {
                let next = limits.clamp(*aim - (jx * y[0] + jy * y[1]));
                largest = largest.max((next - *aim).abs());
                *aim = next;
            }
            if largest < AIM_TOLERANCE {
                return;
            }
        }
    }

    /// `(atan2(x, z), atan2(y, z))` of `target` in the camera frame with the head at
    /// `self.aim`; `None` when the chain's FK fails (non-finite positions).
    fn pointing_error(&mut self, target: &Point3<f64>) -> Option<[f64; 2]> {
        for (k, &i) in self.head.iter().enumerate() {
            self.q[i] = self.aim[k];
        }
        let camera = compute_forward_kinematics(&self.chain, &mut self.ws, &self.q).ok()?;
        let p = camera.inverse_transform_point(target);
        Some([p.x.atan2(p.z), p.y.atan2(p.z)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RobotConfig;

    fn mbot() -> RobotModel {
        let cfg = RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml"))
            .unwrap();
        cfg.load_chain().unwrap().0
    }

    fn enabled() -> GazeSettings {
        GazeSettings {
            enabled: true,
            ..GazeSettings::default()
        }
    }

    /// The target's horizontal angle off the optical axis at head command `q`.
    fn horizontal_error(gaze: &mut Gaze, q: &[f64], target: &Vector3<f64>) -> f64 {
        gaze.aim.copy_from_slice(q);
        gaze.pointing_error(&Point3::from(*target)).unwrap()[0]
    }

    #[test]
    fn the_pan_joint_turns_the_camera_onto_the_target_within_its_speed() {
        let mut gaze = Gaze::new(&mbot(), "base_link", &enabled()).unwrap();
        let target = Vector3::new(0.3, 0.6, 0.7);
        let measured = |name: &str| (name == "head_pan_joint").then_some(0.0);
        // 1 rad/s (the URDF's) at 20 Hz: 0.05 rad a tick.
        let first = gaze.update(Some(&target), measured, 0.05).unwrap()[0];
        assert!((first - 0.05).abs() < 1e-12, "{first}");
        let mut q = first;
        for _ in 0..60 {
            q = gaze.update(Some(&target), measured, 0.05).unwrap()[0];
        }
        assert!(horizontal_error(&mut gaze, &[q], &target).abs() < 1e-6);
        // The aim matches the pan angle of the target about the pan axis (the camera
        // sits on the axis' plane, so it is the bearing from the joint).
        let bearing = (0.6_f64).atan2(0.3 - 0.05);
        assert!((q - bearing).abs() < 1e-3, "{q} vs {bearing}");
    }

    #[test]
    fn a_target_beyond_the_pan_limit_stops_the_head_at_the_limit() {
        let mut gaze = Gaze::new(&mbot(), "base_link", &enabled()).unwrap();
        let behind_left = Vector3::new(-0.5, 0.2, 0.7);
        let mut q = 0.0;
        for _ in 0..200 {
            q = gaze
                .update(Some(&behind_left), |_| Some(0.0), 0.05)
                .unwrap()[0];
        }
        assert!((q - std::f64::consts::FRAC_PI_2).abs() < 1e-12, "{q}");
    }

    #[test]
    fn without_a_target_the_command_holds() {
        let mut gaze = Gaze::new(&mbot(), "base_link", &enabled()).unwrap();
        assert_eq!(gaze.update(None, |_| None, 0.05), None);
        assert_eq!(gaze.update(None, |_| Some(0.3), 0.05), Some(&[0.3][..]));
        let target = Vector3::new(0.5, 0.0, 0.7);
        let moved = gaze.update(Some(&target), |_| Some(0.3), 0.05).unwrap()[0];
        assert!((moved - 0.25).abs() < 1e-12, "{moved}");
        assert_eq!(gaze.update(None, |_| Some(0.3), 0.05), Some(&[moved][..]));
        // A non-finite target is no target.
        let nan = Vector3::new(f64::NAN, 0.0, 0.7);
        assert_eq!(
            gaze.update(Some(&nan), |_| Some(0.3), 0.05),
            Some(&[moved][..])
        );
    }

    #[test]
    fn bad_head_settings_name_the_parameter() {
        let model = mbot();
        let not_on_chain = GazeSettings {
            head_joints: vec!["left_arm_joint1".into()],
            ..enabled()
        };
        let err = Gaze::new(&model, "base_link", &not_on_chain).unwrap_err();
        assert!(err.to_string().contains("left_arm_joint1"), "{err}");
        let no_frame = GazeSettings {
            camera_frame: "no_such_camera".into(),
            ..enabled()
        };
        let err = Gaze::new(&model, "base_link", &no_frame).unwrap_err();
        assert!(err.to_string().contains("no_such_camera"), "{err}");
        let topics = GazeSettings {
            head_command_topics: vec!["a".into(), "b".into()],
            ..enabled()
        };
        assert_eq!(topics.validate().unwrap_err().0, "head_command_topics");
        let twice = GazeSettings {
            head_joints: vec!["head_pan_joint".into(), "head_pan_joint".into()],
            ..enabled()
        };
        assert_eq!(twice.validate().unwrap_err().0, "head_joints");
        assert_eq!(
            enabled().command_topics(),
            vec!["head_pan_joint_position_controller/command".to_string()]
        );
    }
}

//! [`SimWorld`]: the kinematic robot ([`SimRobot`]) driven by velocity commands as
//! MBot's Gazebo controllers take them (per-joint velocities, base twist, each
//! zeroed when older than the command timeout), the object, and what the head camera
//! sees of the object marker and of the end-effector marker: `camera_T_marker` at the
//! image time, through the experiments' detector model ([`crate::sim::detector`]: field
//! of view, range, arm occlusion, rate, latency, noise, drop-outs) and calibration
//! error. Plain Rust on simulated seconds since start.

use nalgebra::{Isometry3, Translation3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::kinematics::{ChainWorkspace, compute_joint_frames, to_isometry};
use crate::model::{BaseKind, Chain};
use crate::sim::camera::{Camera, CameraJoints};
use crate::sim::detector::{Detector, DetectorConfig, Scene};
use crate::sim::faults::{CalibrationFaults, PerceptionFaults};
use crate::sim::{BasePose, SimError, SimRobot};

/// What limits the camera's view (all off: it sees everything).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewLimits {
    /// Full horizontal and vertical field of view (rad); `None`: unlimited.
    pub field_of_view: Option<[f64; 2]>,
    /// Largest camera-to-marker distance (m); `f64::INFINITY`: unlimited.
    pub max_range: f64,
    /// Capsule radius of the arm links blocking the line of sight (m); 0: no occlusion.
    pub occlusion_radius: f64,
}

impl Default for ViewLimits {
    fn default() -> Self {
        Self {
            field_of_view: None,
            max_range: f64::INFINITY,
            occlusion_radius: 0.0,
        }
    }
}

/// How the simulated world is set up (units SI, poses in odom).
#[derive(Debug, Clone)]
pub struct WorldConfig {
    /// Base kinematics.
    pub base_kind: BaseKind,
    /// Start joint positions (rad, chain order; clamped into the limits).
    pub start: Vec<f64>,
    /// `odom_T_object` at start: the object marker's pose.
    pub object: Isometry3<f64>,
    /// Linear velocity of the object in odom (m/s).
    pub object_velocity: Vector3<f64>,
    /// Commands older than this count as zero (s).
    pub command_timeout: f64,
    /// Detector faults of both markers: noise (camera frame), rate, jitter, latency,
    /// random drop-outs (`occlusion: Dropout`, object marker only); the field of view
    /// is taken from [`Self::view`].
    pub perception: PerceptionFaults,
    /// Field of view, range and arm occlusion of the camera.
    pub view: ViewLimits,
    /// Arm parts within this distance of a marker do not hide it (m): the hand at
    /// the object, the hand carrying the end-effector marker.
    pub occlusion_clearance: f64,
    /// `marker_T_ee` of the end-effector marker; `None`: no end-effector marker.
    pub ee_marker: Option<Isometry3<f64>>,
    /// Calibration error magnitudes, drawn once from `seed`: the true arm's joint zero
    /// offsets and the true camera mount differ from the model (URDF) by them.
    pub calibration: CalibrationFaults,
    /// Seed of the perception noise and the calibration draw.
    pub seed: u64,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            base_kind: BaseKind::Omnidirectional,
            start: Vec::new(),
            object: Isometry3::identity(),
            object_velocity: Vector3::zeros(),
            command_timeout: 0.25,
            perception: PerceptionFaults::default(),
            view: ViewLimits::default(),
            occlusion_clearance: 0.1,
            ee_marker: None,
            calibration: CalibrationFaults::default(),
            seed: 0,
        }
    }
}

/// A marker detection to publish: image time (s since start) and `camera_T_marker`
/// (the head camera's frame as the model has it).
pub type MarkerSighting = (f64, Isometry3<f64>);

/// What the camera delivers at one step: each marker's newest detection not yet
/// returned.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sightings {
    /// The object marker.
    pub object: Option<MarkerSighting>,
    /// The end-effector marker.
    pub ee_marker: Option<MarkerSighting>,
}

/// The simulated world.
#[derive(Debug, Clone)]
pub struct SimWorld {
    robot: SimRobot,
    true_chain: Chain,
    ws: ChainWorkspace,
    arm_points: Vec<Vector3<f64>>,
    detector: Detector,
    /// The head joints' position command (the controller's gaze), once one came.
    head_command: Option<Vec<f64>>,
    /// Where the camera chain's other joints come from.
    camera_joints: CameraJoints,
    joint_commands: Vec<(f64, f64)>,
    base_command: ([f64; 3], f64),
    command_timeout: f64,
    object: Isometry3<f64>,
    object_velocity: Vector3<f64>,
    ee_marker: Option<Isometry3<f64>>,
    rng: ChaCha8Rng,
}

impl SimWorld {
    /// The robot of `chain` (the model: what `/joint_states` report is its joint
    /// positions) with its base at the odom origin, its other movable joints
    /// (`other_joints`: name and position, rad or m; a head, fingers) held where given
    /// but for the head's, and the head `camera` (its chain `base → camera frame` of the
    /// same model, its head joints aimed), set up by `config`.
    ///
    /// # Errors
    /// [`SimError`] for a non-finite start position (`config.start` is padded with
    /// zeros or cut to the chain's joints).
    pub fn new(
        chain: &Chain,
        camera: Camera,
        other_joints: Vec<(String, f64)>,
        config: &WorldConfig,
    ) -> Result<Self, SimError> {
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let calib = config.calibration.draw(chain.dof(), &mut rng);
        let true_chain = chain
            .with_joint_offsets(&calib.joint_offsets)
            .unwrap_or_else(|| chain.clone());
        let mut start = config.start.clone();
        start.resize(chain.dof(), 0.0);
        let detector = DetectorConfig {
            faults: PerceptionFaults {
                field_of_view: config.view.field_of_view,
                ..config.perception
            },
            max_range: config.view.max_range,
            occlusion_radius: config.view.occlusion_radius,
            occlusion_clearance: config.occlusion_clearance,
            occlude_ee_marker: true,
            pan_limits: None,
        };
        let (names, positions) = other_joints.into_iter().unzip();
        let robot = SimRobot::new(chain.position_limits(), config.base_kind, &start, 0.0)?
            .with_passive_joints(names, positions)?;
        let camera_joints = CameraJoints::new(&camera, chain, robot.passive_joint_names());
        Ok(Self {
            robot,
            head_command: None,
            camera_joints,
            ws: ChainWorkspace::new(&true_chain),
            true_chain,
            arm_points: Vec::with_capacity(chain.dof() + 1),
            detector: Detector::new(camera, calib.camera_offset, detector),
            joint_commands: vec![(0.0, f64::NEG_INFINITY); chain.dof()],
            base_command: ([0.0; 3], f64::NEG_INFINITY),
            command_timeout: config.command_timeout,
            object: config.object,
            object_velocity: config.object_velocity,
            ee_marker: config.ee_marker,
            rng,
        })
    }

    /// A velocity command (rad/s) for joint `index` received at `t`; non-finite → 0.
    pub fn command_joint(&mut self, index: usize, velocity: f64, t: f64) {
        if let Some(slot) = self.joint_commands.get_mut(index) {
            *slot = (if velocity.is_finite() { velocity } else { 0.0 }, t);
        }
    }

    /// A base twist `[ẋ, ẏ, θ̇]` (base frame) received at `t`.
    pub fn command_base(&mut self, twist: [f64; 3], t: f64) {
        self.base_command = (twist.map(|v| if v.is_finite() { v } else { 0.0 }), t);
    }

    /// Moves the object to `odom_t_object` (at rest unless a velocity is set again).
    pub fn set_object(&mut self, odom_t_object: Isometry3<f64>, velocity: Vector3<f64>) {
        self.object = odom_t_object;
        self.object_velocity = velocity;
    }

    /// Integrates `dt` seconds ending at time `t` with the commands in force.
    pub fn step(&mut self, t: f64, dt: f64) {
        let fresh = |stamp: f64| t - stamp <= self.command_timeout;
        let joints: Vec<f64> = self
            .joint_commands
            .iter()
            .map(|&(v, s)| if fresh(s) { v } else { 0.0 })
            .collect();
        let base = if fresh(self.base_command.1) {
            self.base_command.0
        } else {
            [0.0; 3]
        };
        self.robot.apply(&joints, base, dt);
        let v = self.object_velocity * dt;
        self.object.translation = Translation3::from(self.object.translation.vector + v);
    }

    /// Joint positions (rad, chain order): what the encoders read.
    #[must_use]
    pub fn joint_positions(&self) -> &[f64] {
        self.robot.joint_positions()
    }

    /// A position command for head joint `joint` (rad or m; the controller's gaze, on
    /// `<joint>_position_controller/command`): from the next camera step the head holds
    /// it, within its limits, as a position controller would, instead of being aimed by
    /// the operator (a head joint not commanded yet holds where it is). A non-finite
    /// command or another joint is ignored.
    pub fn command_head(&mut self, joint: &str, q: f64) {
        let head: Vec<(&str, f64)> = self.detector.camera().head_joint_states().collect();
        let Some(k) = head.iter().position(|(n, _)| *n == joint) else {
            return;
        };
        if !q.is_finite() {
            return;
        }
        let command = self
            .head_command
            .get_or_insert_with(|| head.iter().map(|(_, q)| *q).collect());
        command[k] = q;
        self.detector.command_head(Some(command));
    }

    /// The head joints (the ones `command_head` moves), in the camera's order.
    pub fn head_joints(&self) -> impl Iterator<Item = &str> {
        self.detector.camera().head_joint_states().map(|(n, _)| n)
    }

    /// Every movable joint outside the chain and its position (rad or m; the head's as
    /// the camera is turned), to publish with the chain's.
    pub fn other_joint_states(&self) -> impl Iterator<Item = (&str, f64)> {
        self.robot
            .passive_joint_names()
            .iter()
            .map(String::as_str)
            .zip(self.robot.passive_positions().iter().copied())
    }

    /// `base_T_camera` as the model (URDF, tf) has it at the current joint positions.
    pub fn base_t_camera_model(&mut self) -> Isometry3<f64> {
        self.detector.base_t_camera_model()
    }

    /// The base pose in odom.
    #[must_use]
    pub fn base(&self) -> BasePose {
        self.robot.base()
    }

    /// The true object pose in odom.
    #[must_use]
    pub fn object(&self) -> Isometry3<f64> {
        self.object
    }

    /// The true end-effector pose in the base frame (the arm with its calibration error).
    #[must_use]
    pub fn true_end_effector(&mut self) -> Isometry3<f64> {
        self.update_arm().unwrap_or_else(Isometry3::identity)
    }

    /// True FK: refreshes the arm polyline (base frame) and returns `base_T_ee`.
    fn update_arm(&mut self) -> Option<Isometry3<f64>> {
        let (tip, frames) =
            compute_joint_frames(&self.true_chain, &mut self.ws, self.robot.joint_positions())
                .ok()?;
        self.arm_points.clear();
        self.arm_points
            .extend(frames.iter().skip(1).map(|f| f.translation.vector));
        self.arm_points.push(tip.translation.vector);
        Some(to_isometry(tip))
    }

    /// One camera step at time `t` (call after [`Self::step`]): the detector model of
    /// the experiments ([`Detector::perceive`]) on the true arm, object and
    /// end-effector marker; returns the detections that became available.
    pub fn perceive(&mut self, t: f64) -> Sightings {
        let odom_t_base = self.robot.base().odom_t_base();
        let base_t_object = odom_t_base.inverse() * self.object;
        let base_t_marker = self
            .update_arm()
            .zip(self.ee_marker)
            .map(|(base_t_ee, marker_t_ee)| base_t_ee * marker_t_ee.inverse());
        let scene = Scene {
            odom_t_base: &odom_t_base,
            base_t_goal: &base_t_object,
            base_t_ee_marker: base_t_marker.as_ref(),
            arm: &self.arm_points,
            occluders: &[],
        };
        self.detector.place_camera_joints(
            &self.camera_joints,
            self.robot.joint_positions(),
            self.robot.passive_positions(),
        );
        let seen = self.detector.perceive(t, &scene, &mut self.rng);
        for (name, q) in self.detector.camera().head_joint_states() {
            self.robot.set_passive_position(name, q);
        }
        Sightings {
            object: seen.goal,
            ee_marker: seen.ee_marker,
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::UnitQuaternion;

    use super::*;
    use crate::kinematics::compute_forward_kinematics;
    use crate::model::RobotConfig;

    const CAMERA: &str = "head_camera_optical_frame";

    /// The arm chain, the camera chain and the pregrasp configuration of MBot.
    fn mbot() -> (Chain, Chain, Vec<f64>) {
        let cfg = RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml"))
            .unwrap();
        let (model, chain) = cfg.load_chain().unwrap();
        let camera = model.chain("base_link", CAMERA).unwrap();
        let pregrasp = cfg.configuration("pregrasp", &chain).unwrap();
        (chain, camera, pregrasp)
    }

    fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(0.0, -std::f64::consts::FRAC_PI_2, 0.0),
        )
    }

    fn world(object: Isometry3<f64>, tweak: impl FnOnce(&mut WorldConfig)) -> (SimWorld, Chain) {
        let (chain, camera, pregrasp) = mbot();
        let mut config = WorldConfig {
            start: pregrasp,
            object,
            ee_marker: Some(Isometry3::identity()),
            ..WorldConfig::default()
        };
        tweak(&mut config);
        let head = Camera::new(camera.clone(), &["head_pan_joint".to_owned()]).unwrap();
        let others = vec![("head_pan_joint".to_owned(), 0.0)];
        (
            SimWorld::new(&chain, head, others, &config).unwrap(),
            camera,
        )
    }

    /// The pan angle the world publishes on `/joint_states`.
    fn pan(w: &SimWorld) -> f64 {
        w.other_joint_states()
            .find(|(n, _)| *n == "head_pan_joint")
            .unwrap()
            .1
    }

    /// `base_T_camera` composed independently: FK of the camera chain at the joint
    /// positions the world publishes on `/joint_states`.
    fn base_t_camera_from_joint_states(w: &SimWorld, camera: &Chain) -> Isometry3<f64> {
        let q: Vec<f64> = camera
            .joint_names()
            .map(|n| w.other_joint_states().find(|(o, _)| *o == n).unwrap().1)
            .collect();
        assert_eq!(q.len(), camera.dof());
        let mut ws = ChainWorkspace::new(camera);
        to_isometry(compute_forward_kinematics(camera, &mut ws, &q).unwrap())
    }

    fn assert_close(a: &Isometry3<f64>, b: &Isometry3<f64>, what: &str) {
        let (p, r) = crate::sim::pose_distance(a, b);
        assert!(p < 1e-9 && r < 1e-9, "{what}: {p} m, {r} rad\n{a}\n{b}");
    }

    #[test]
    fn commands_move_the_robot_until_they_time_out() {
        let (mut w, _) = world(at(1.0, 0.0, 0.7), |c| {
            c.object_velocity = Vector3::new(0.1, 0.0, 0.0);
        });
        let q0 = w.joint_positions()[0];
        w.command_joint(0, 0.5, 0.0);
        w.command_base([0.2, 0.0, 0.0], 0.0);
        w.step(0.1, 0.1);
        assert!((w.joint_positions()[0] - q0 - 0.05).abs() < 1e-12);
        assert!((w.base().x - 0.02).abs() < 1e-12);
        // 0.3 s after the last command: stale, no motion.
        w.step(0.3, 0.1);
        assert!((w.joint_positions()[0] - q0 - 0.05).abs() < 1e-12);
        assert!((w.object().translation.x - 1.02).abs() < 1e-12);
        assert_eq!(w.perceive(0.3).object.map(|s| s.0), Some(0.3));
    }

    #[test]
    fn the_markers_in_the_camera_frame_are_the_fk_composed_truth() {
        let object = at(0.6, 0.25, 0.72);
        let (mut w, camera) = world(object, |_| {});
        // Move the base (forward, turning) and an arm joint, then look.
        w.command_base([0.1, 0.05, 0.2], 0.0);
        w.command_joint(2, 0.3, 0.0);
        for k in 1..=10 {
            w.step(f64::from(k) * 0.01, 0.01);
        }
        let seen = w.perceive(0.1);
        let odom_t_base = w.base().odom_t_base();
        let base_t_cam = base_t_camera_from_joint_states(&w, &camera);
        // The pan turned toward the object (it is on the left).
        let pan = pan(&w);
        assert!(pan > 0.1, "pan {pan}");
        let (stamp, cam_t_object) = seen.object.expect("object in view");
        assert_eq!(stamp, 0.1);
        assert_close(
            &(odom_t_base * base_t_cam * cam_t_object),
            &w.object(),
            "object",
        );
        let (chain, _, _) = mbot();
        let mut ws = ChainWorkspace::new(&chain);
        let fk =
            to_isometry(compute_forward_kinematics(&chain, &mut ws, w.joint_positions()).unwrap());
        let (_, cam_t_ee) = seen.ee_marker.expect("end-effector marker in view");
        assert_close(&(base_t_cam * cam_t_ee), &fk, "end-effector marker");
        // Published once per image.
        assert_eq!(w.perceive(0.1), Sightings::default());
    }

    #[test]
    fn the_field_of_view_and_range_cut_the_object_marker() {
        let fov = |c: &mut WorldConfig| {
            c.view.field_of_view = Some([1.012, 0.785]);
        };
        // Behind the robot: the pan stops at its limit (π/2), 90° away from the object.
        let (mut w, _) = world(at(-1.0, 0.0, 0.7), fov);
        assert_eq!(w.perceive(0.0).object, None);
        assert!((pan(&w) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // Unlimited field of view: seen.
        let (mut w, _) = world(at(-1.0, 0.0, 0.7), |_| {});
        assert!(w.perceive(0.0).object.is_some());
        // Above the camera (pitched 35° down, 22.5° half angle): not seen; in front: seen.
        let (mut w, _) = world(at(0.6, 0.0, 1.6), fov);
        assert_eq!(w.perceive(0.0).object, None);
        let (mut w, _) = world(at(0.6, 0.1, 0.75), fov);
        assert!(w.perceive(0.0).object.is_some());
        // Farther than the range.
        let (mut w, _) = world(at(0.6, 0.1, 0.75), |c| c.view.max_range = 0.3);
        assert_eq!(w.perceive(0.0).object, None);
        let (mut w, _) = world(at(-1.0, 0.0, 0.7), |c| c.view.max_range = 3.0);
        assert!(w.perceive(0.0).object.is_some());
    }

    #[test]
    fn the_arm_between_camera_and_object_hides_the_marker_not_the_hand_its_own() {
        // The object behind the end effector on the camera's line of sight.
        let (mut w, _) = world(at(0.6, 0.1, 0.75), |_| {});
        let ee = w.true_end_effector().translation.vector;
        let pan_origin = Vector3::new(0.05, 0.0, 0.0);
        let mut d = ee - pan_origin;
        d.z = 0.0;
        // Aim first in the end effector's direction, then read the camera position.
        w.set_object(at(ee.x + d.x, ee.y + d.y, ee.z), Vector3::zeros());
        assert!(w.perceive(0.0).object.is_some());
        let eye = w.base_t_camera_model().translation.vector;
        let behind = eye + (ee - eye) * 2.0;
        for (radius, visible) in [(0.0, true), (0.04, false)] {
            let (mut w, _) = world(at(behind.x, behind.y, behind.z), |c| {
                c.view.occlusion_radius = radius;
            });
            let seen = w.perceive(0.0);
            assert_eq!(seen.object.is_some(), visible, "radius {radius}");
            // The end-effector marker is on the hand: the hand does not hide it.
            assert!(seen.ee_marker.is_some(), "radius {radius}");
        }
    }

    #[test]
    fn faulty_marker_comes_at_its_rate_with_latency() {
        let object = at(0.6, 0.1, 0.75);
        let (mut w, _) = world(object, |c| {
            c.perception = PerceptionFaults {
                detection_rate: 10.0,
                latency: 0.05,
                position_noise: 0.001,
                ..PerceptionFaults::default()
            };
            c.seed = 7;
        });
        let mut seen = Vec::new();
        for k in 0..100 {
            let t = f64::from(k) * 0.01;
            if let Some((stamp, cam_t_object)) = w.perceive(t).object {
                assert!(t - stamp >= 0.05 - 1e-9, "latency");
                let base_t_object = w.base_t_camera_model() * cam_t_object;
                let e = (base_t_object.translation.vector - object.translation.vector).norm();
                assert!(e < 0.01 && e > 0.0, "noise {e}");
                seen.push(stamp);
            }
        }
        assert!((9..=11).contains(&seen.len()), "{seen:?}");
    }

    #[test]
    fn calibration_error_shows_in_the_end_effector_marker_not_in_fk() {
        let (mut w, camera) = world(at(0.6, 0.1, 0.75), |c| {
            c.calibration.joint_offset = 0.05;
            c.seed = 3;
        });
        let seen = w.perceive(0.0);
        let base_t_cam = base_t_camera_from_joint_states(&w, &camera);
        let (_, cam_t_ee) = seen.ee_marker.unwrap();
        let truth = w.true_end_effector();
        assert_close(&(base_t_cam * cam_t_ee), &truth, "true end effector");
        let (chain, _, _) = mbot();
        let mut ws = ChainWorkspace::new(&chain);
        let fk =
            to_isometry(compute_forward_kinematics(&chain, &mut ws, w.joint_positions()).unwrap());
        let (p, _) = crate::sim::pose_distance(&fk, &truth);
        assert!(
            p > 0.005,
            "the model's FK is off the true end effector by {p} m"
        );
        // A camera-mount error moves both markers alike (tf uses the model's camera).
        let (mut w, camera) = world(at(0.6, 0.1, 0.75), |c| {
            c.calibration.camera_position = 0.02;
            c.seed = 3;
        });
        let seen = w.perceive(0.0);
        let base_t_cam = base_t_camera_from_joint_states(&w, &camera);
        let object = base_t_cam * seen.object.unwrap().1;
        let (p, _) = crate::sim::pose_distance(&object, &w.object());
        assert!(p > 0.005, "object seen {p} m off");
        let ee = base_t_cam * seen.ee_marker.unwrap().1;
        let (po, _) = crate::sim::pose_distance(
            &(ee.inverse() * object),
            &(w.true_end_effector().inverse() * w.object()),
        );
        assert!(po < 1e-3, "relative pose off by {po} m");
    }
}

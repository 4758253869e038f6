//! [`Detector`]: the head camera's marker detector — one model for the experiment
//! trials ([`super::run_trial`]) and the `sim` node's world.
//!
//! Each step the pan joint is aimed at where the goal marker was last reported (as the
//! robot believes it: through the model's camera frame), or at the true goal before the
//! first report (the operator points the head at the object) — unless the node's gaze
//! commands it ([`Detector::command_head`]): then it follows those commands, within its
//! limits, as a head position controller would. When the detector is due
//! (rate and jitter, [`MarkerTracker::due`]) and no drop-out hides the goal marker, a
//! marker is seen when its origin is in the field of view and range of the *true*
//! camera and nothing solid crosses the line of sight before the last
//! `occlusion_clearance` metres of it (the surface the marker lies on): neither an arm
//! link as a capsule of the occlusion radius (except within the clearance of the
//! marker: its own support, the hand at the object or carrying the end-effector
//! marker) nor any of the scene's [`Occluder`]s — the robot's own collision primitives
//! (gripper, arm links, torso, base) as the simulator places them on the true robot;
//! the end-effector marker is not hidden by the hand that carries it. The pan joint
//! turns within its limits (the URDF's, narrowed by [`DetectorConfig::pan_limits`]):
//! a goal beyond them can leave the field of view. Why the goal marker was last
//! missed is kept ([`Detector::goal_miss`]). The measurement is `camera_T_marker` of
//! the true camera with noise, reported in the *model's* camera frame (what
//! robot_state_publisher gives tf), after the latency: a camera-mount error shifts
//! what tf makes of it.
//!
//! Frames: `base` the robot's base frame, the camera frame REP 103 optical (z forward,
//! x right, y down); poses in metres and radians; times in seconds of simulated time.

use nalgebra::{Isometry3, IsometryMatrix3, Point3, Vector3};
use rand::RngExt;
use serde::Serialize;

use super::camera::{
    Camera, CameraJoints, in_field_of_view, line_of_sight_blocked, segment_hits_shape,
};
use super::faults::{Occlusion, PerceptionFaults, noisy_pose};
use super::marker_tracker::MarkerTracker;
use crate::model::{Attachment, CollisionModel, CollisionShape};
use crate::servo::gaze::MAX_HEAD_JOINTS;

/// What the detector model needs beyond the camera chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorConfig {
    /// Noise (camera frame), rate, jitter, latency and field of view of both markers;
    /// `occlusion: Dropout` gives the goal marker random drop-outs, `ArmBetween` is
    /// read as [`Self::occlusion_radius`] (the larger of the two counts).
    pub faults: PerceptionFaults,
    /// Largest camera-to-marker distance (m); `f64::INFINITY`: unlimited.
    pub max_range: f64,
    /// Capsule radius of the arm links hiding a marker behind them (m); 0: none.
    pub occlusion_radius: f64,
    /// Arm parts within this distance of a marker do not hide it, and the last metres
    /// of the line of sight this long are not tested (m).
    pub occlusion_clearance: f64,
    /// Whether the arm can hide the end-effector marker (beyond the clearance); `false`:
    /// the marker faces the camera whenever it is in view.
    pub occlude_ee_marker: bool,
    /// Pan joint limits `[lower, upper]` (rad) narrower than the URDF's; `None`: the
    /// URDF's.
    pub pan_limits: Option<[f64; 2]>,
}

impl DetectorConfig {
    /// A detector with `faults` and nothing else limiting it (range unlimited, the
    /// arm occlusion from `faults.occlusion`, no clearance, the end-effector marker
    /// never hidden by the arm).
    #[must_use]
    pub fn from_faults(faults: PerceptionFaults) -> Self {
        Self {
            faults,
            max_range: f64::INFINITY,
            occlusion_radius: 0.0,
            occlusion_clearance: 0.0,
            occlude_ee_marker: false,
            pan_limits: None,
        }
    }

    fn arm_radius(&self) -> f64 {
        match self.faults.occlusion {
            Occlusion::ArmBetween { link_radius } => link_radius.max(self.occlusion_radius),
            _ => self.occlusion_radius,
        }
    }
}

/// A marker report: image time (s) and `camera_T_marker` (the model's camera frame).
pub type Sighting = (f64, Isometry3<f64>);

/// What reached the robot at one step: each marker's newest report not yet returned.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sightings {
    /// The goal (object) marker.
    pub goal: Option<Sighting>,
    /// The end-effector marker.
    pub ee_marker: Option<Sighting>,
}

/// Which part of the robot a solid [`Occluder`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RobotPart {
    /// The hand (gripper), which carries the end-effector marker.
    Gripper,
    /// Another link of the arm.
    Arm,
    /// A part fixed to the base: base, torso, the arm's mount.
    Body,
}

/// A solid primitive that can hide a marker: `shape` (its own frame as in
/// [`CollisionShape`]) at `base_t_shape`.
#[derive(Debug, Clone, PartialEq)]
pub struct Occluder {
    /// The primitive.
    pub shape: CollisionShape,
    /// `base_T_shape` on the true robot (m).
    pub base_t_shape: IsometryMatrix3<f64>,
    /// What it is.
    pub part: RobotPart,
}

/// The collision bodies of a [`CollisionModel`] that hide markers: those of the named
/// links, each as a [`RobotPart`] (on the chain root: body; on the last chain joint,
/// the hand: gripper; other chain joints: arm).
#[derive(Debug, Clone, PartialEq)]
pub struct OccluderSet {
    /// `(body index, part, shape shrunk by the margin)`.
    bodies: Vec<(usize, RobotPart, CollisionShape)>,
}

impl OccluderSet {
    /// The bodies of `model` whose link is one of `links` (unknown names select nothing:
    /// check them with [`Self::unknown_links`]), each primitive shrunk by `margin` (m)
    /// on every side ([`shrunk`]): collision primitives are envelopes around the parts.
    #[must_use]
    pub fn new(model: &CollisionModel, links: &[String], margin: f64) -> Self {
        let last = model.chain().dof().checked_sub(1);
        let bodies = model
            .bodies()
            .iter()
            .enumerate()
            .filter(|(_, b)| links.iter().any(|l| l == b.link()))
            .map(|(i, b)| {
                let part = match b.attachment() {
                    Attachment::Root => RobotPart::Body,
                    Attachment::Segment(k) if Some(k) == last => RobotPart::Gripper,
                    Attachment::Segment(_) => RobotPart::Arm,
                };
                (i, part, shrunk(b.shape(), margin))
            })
            .collect();
        Self { bodies }
    }

    /// The names in `links` that no collision body of `model` belongs to.
    #[must_use]
    pub fn unknown_links<'a>(model: &CollisionModel, links: &'a [String]) -> Vec<&'a str> {
        links
            .iter()
            .filter(|l| !model.bodies().iter().any(|b| b.link() == l.as_str()))
            .map(String::as_str)
            .collect()
    }

    /// Fills `out` with the selected bodies at `body_poses` (`base_T_shape` of every
    /// body of `model`, e.g. [`crate::kinematics::CollisionWorkspace::body_poses`]).
    pub fn place(
        &self,
        model: &CollisionModel,
        body_poses: &[IsometryMatrix3<f64>],
        out: &mut Vec<Occluder>,
    ) {
        out.clear();
        out.extend(self.bodies.iter().filter_map(|(i, part, shape)| {
            let (i, part) = (*i, *part);
            model.bodies().get(i)?;
            Some(Occluder {
                shape: shape.clone(),
                base_t_shape: *body_poses.get(i)?,
                part,
            })
        }));
    }
}

/// `shape` with `margin` (m) taken off every side (each extent kept ≥ 1 mm; a plane and
/// a mesh unchanged).
#[must_use]
pub fn shrunk(shape: &CollisionShape, margin: f64) -> CollisionShape {
    let m = margin.max(0.0);
    let cut = |extent: f64, by: f64| (extent - by).max(1e-3);
    match *shape {
        CollisionShape::Box { size } => CollisionShape::Box {
            size: size.map(|e| cut(e, 2.0 * m)),
        },
        CollisionShape::Cylinder { radius, length } => CollisionShape::Cylinder {
            radius: cut(radius, m),
            length: cut(length, 2.0 * m),
        },
        CollisionShape::Sphere { radius } => CollisionShape::Sphere {
            radius: cut(radius, m),
        },
        // A mesh is its part's own surface: kept as it is.
        CollisionShape::Plane | CollisionShape::ConvexMesh(_) | CollisionShape::ExactMesh(_) => {
            shape.clone()
        }
    }
}

/// Why an image did not show a marker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Miss {
    /// Outside the field of view (the head at its pan limit, or not yet turned).
    OutOfView,
    /// Farther than the detector's range.
    OutOfRange,
    /// A random drop-out (blur, glare: [`Occlusion::Dropout`]).
    Dropout,
    /// Behind a part of the robot (the arm capsules count as [`RobotPart::Arm`]).
    Hidden(RobotPart),
}

impl Miss {
    /// The snake_case name used in tables and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::OutOfView => "out_of_view",
            Self::OutOfRange => "out_of_range",
            Self::Dropout => "dropout",
            Self::Hidden(RobotPart::Gripper) => "gripper",
            Self::Hidden(RobotPart::Arm) => "arm",
            Self::Hidden(RobotPart::Body) => "body",
        }
    }
}

/// The truth at one camera step, in the base frame (m, rad).
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    /// `odom_T_base`.
    pub odom_t_base: &'a Isometry3<f64>,
    /// `base_T_goal_marker`.
    pub base_t_goal: &'a Isometry3<f64>,
    /// `base_T_ee_marker`; `None`: no end-effector marker.
    pub base_t_ee_marker: Option<&'a Isometry3<f64>>,
    /// The arm as a polyline (joint origins and the tip) for the capsule occlusion test.
    pub arm: &'a [Vector3<f64>],
    /// Solid parts of the robot that hide what is behind them.
    pub occluders: &'a [Occluder],
}

/// The head camera's marker detector.
#[derive(Debug, Clone)]
pub struct Detector {
    camera: Camera,
    /// `camera_model_T_camera_true`: the mount error.
    mount_error: Isometry3<f64>,
    config: DetectorConfig,
    /// Goal reports: `(odom_p_marker as believed, camera_T_marker)`.
    goal: MarkerTracker<(Vector3<f64>, Isometry3<f64>)>,
    ee: MarkerTracker,
    goal_returned: Option<f64>,
    ee_returned: Option<f64>,
    goal_miss: Option<Miss>,
    /// The head joints' position command (the node's gaze), when `commanded`; otherwise
    /// the operator aims.
    head_command: Vec<f64>,
    commanded: bool,
}

impl Detector {
    /// A detector on `camera` (the model's camera, its head joints aimed), whose true
    /// camera sits at `mount_error` (`camera_model_T_camera_true`) in the model's camera
    /// frame.
    #[must_use]
    pub fn new(camera: Camera, mount_error: Isometry3<f64>, config: DetectorConfig) -> Self {
        let camera = match config.pan_limits {
            Some(l) => camera.with_pan_limits(l),
            None => camera,
        };
        Self {
            camera,
            mount_error,
            goal: MarkerTracker::new(config.faults),
            ee: MarkerTracker::new(PerceptionFaults {
                occlusion: Occlusion::None,
                ..config.faults
            }),
            config,
            goal_returned: None,
            ee_returned: None,
            goal_miss: None,
            head_command: Vec::with_capacity(MAX_HEAD_JOINTS),
            commanded: false,
        }
    }

    /// The head joints follow `command` (rad or m, the camera's head-joint order; the
    /// node's `head_command`, as position controllers would) from the next step instead
    /// of being aimed by the operator; `None` (or an empty command) hands them back to
    /// the operator.
    pub fn command_head(&mut self, command: Option<&[f64]>) {
        self.head_command.clear();
        if let Some(c) = command {
            self.head_command.extend(c.iter().take(MAX_HEAD_JOINTS));
        }
        self.commanded = !self.head_command.is_empty();
    }

    /// The camera (its chain, head joints and their positions).
    #[must_use]
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// Sets a joint on the camera's chain that is not a head joint (e.g. a torso lift)
    /// to where the robot has it (rad or m); see [`Camera::set_joint_position`].
    pub fn set_joint_position(&mut self, joint: &str, q: f64) -> bool {
        self.camera.set_joint_position(joint, q)
    }

    /// Sets the camera chain's non-head joints from the robot's chain positions `q` and
    /// passive positions `passive` (rad or m), as `joints` maps them.
    pub fn place_camera_joints(&mut self, joints: &CameraJoints, q: &[f64], passive: &[f64]) {
        joints.apply(&mut self.camera, q, passive);
    }

    /// Why the latest image that did not show the goal marker missed it; `None` before
    /// such an image.
    #[must_use]
    pub fn goal_miss(&self) -> Option<Miss> {
        self.goal_miss
    }

    /// The pan angle (rad; 0 without a pan joint).
    #[must_use]
    pub fn pan(&self) -> f64 {
        self.camera.pan()
    }

    /// `base_T_camera` of the model (what tf says) at the current pan.
    pub fn base_t_camera_model(&mut self) -> Isometry3<f64> {
        self.camera.base_t_camera()
    }

    /// One camera step at `t`: aims the head, takes an image when due and returns the
    /// reports that reached the robot by `t` and were not returned before.
    pub fn perceive(&mut self, t: f64, scene: &Scene<'_>, rng: &mut impl RngExt) -> Sightings {
        let aim = self
            .goal
            .latest(t)
            .map(|d| {
                scene
                    .odom_t_base
                    .inverse_transform_point(&Point3::from(d.pose.0))
                    .coords
            })
            .unwrap_or(scene.base_t_goal.translation.vector);
        if self.commanded {
            self.camera.set_head(&self.head_command);
        } else {
            self.camera.aim_at(&aim);
        }
        let base_t_model = self.camera.base_t_camera();
        let base_t_true = base_t_model * self.mount_error;
        let p = self.config.faults;

        let goal_p = scene.base_t_goal.translation.vector;
        let seen = if self.goal.due(t, rng) {
            let seen = if self.goal.dropout_allows(t, rng) {
                self.sees(&base_t_true, &goal_p, scene, Target::Goal)
            } else {
                Err(Miss::Dropout)
            };
            if let Err(miss) = seen {
                self.goal_miss = Some(miss);
            }
            seen.is_ok()
        } else {
            false
        };
        if seen {
            let measured = noisy_pose(
                &(base_t_true.inverse() * scene.base_t_goal),
                p.position_noise,
                p.orientation_noise,
                rng,
            );
            let odom_p = (scene.odom_t_base * base_t_model * measured)
                .translation
                .vector;
            self.goal.record(t, (odom_p, measured));
        }
        let goal = match self.goal.latest(t) {
            Some(d) if self.goal_returned != Some(d.stamp) => {
                self.goal_returned = Some(d.stamp);
                Some((d.stamp, d.pose.1))
            }
            _ => None,
        };

        let ee_marker = scene.base_t_ee_marker.and_then(|base_t_marker| {
            let marker_p = base_t_marker.translation.vector;
            let target = if self.config.occlude_ee_marker {
                Target::EeMarker
            } else {
                Target::Unoccluded
            };
            if self.ee.due(t, rng) && self.sees(&base_t_true, &marker_p, scene, target).is_ok() {
                let measured = noisy_pose(
                    &(base_t_true.inverse() * base_t_marker),
                    p.position_noise,
                    p.orientation_noise,
                    rng,
                );
                self.ee.record(t, measured);
            }
            match self.ee.latest(t) {
                Some(d) if self.ee_returned != Some(d.stamp) => {
                    self.ee_returned = Some(d.stamp);
                    Some((d.stamp, d.pose))
                }
                _ => None,
            }
        });
        Sightings { goal, ee_marker }
    }

    /// Whether the camera at `base_t_camera` sees the point `base_p_target`: in the
    /// field of view and range and, as `target` says, not behind a part of the robot.
    fn sees(
        &self,
        base_t_camera: &Isometry3<f64>,
        base_p_target: &Vector3<f64>,
        scene: &Scene<'_>,
        target: Target,
    ) -> Result<(), Miss> {
        let cam_p = base_t_camera.inverse_transform_point(&Point3::from(*base_p_target));
        if !in_field_of_view(&cam_p.coords, self.config.faults.field_of_view) {
            return Err(Miss::OutOfView);
        }
        if cam_p.coords.norm() > self.config.max_range {
            return Err(Miss::OutOfRange);
        }
        if target == Target::Unoccluded {
            return Ok(());
        }
        let eye = base_t_camera.translation.vector;
        let clearance = self.config.occlusion_clearance;
        let radius = self.config.arm_radius();
        if radius > 0.0 {
            // Arm points within the clearance belong to the marker's support: the
            // polyline stops before the first of them.
            let arm = scene.arm;
            let kept = arm
                .iter()
                .position(|p| (p - base_p_target).norm() <= clearance)
                .unwrap_or(arm.len());
            if line_of_sight_blocked(&eye, base_p_target, &arm[..kept], radius, clearance) {
                return Err(Miss::Hidden(RobotPart::Arm));
            }
        }
        let sight = base_p_target - eye;
        let len = sight.norm();
        if scene.occluders.is_empty() || len <= clearance {
            return Ok(());
        }
        let end = eye + sight * ((len - clearance) / len);
        match scene.occluders.iter().find(|o| {
            !(target == Target::EeMarker && o.part == RobotPart::Gripper)
                && segment_hits_shape(&eye, &end, &o.shape, &o.base_t_shape)
        }) {
            Some(o) => Err(Miss::Hidden(o.part)),
            None => Ok(()),
        }
    }
}

/// Which marker a visibility test is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Target {
    /// The goal marker: every part of the robot can hide it.
    Goal,
    /// The end-effector marker: hidden by the arm but not by the hand carrying it.
    EeMarker,
    /// A marker that faces the camera whenever it is in view.
    Unoccluded,
}

#[cfg(test)]
mod tests {
    use nalgebra::{Translation3, UnitQuaternion};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::model::RobotConfig;
    use crate::sim::camera::Camera;

    /// MBot's head camera (`base_link → head_camera_optical_frame`, its pan joint aimed).
    fn camera_chain() -> Camera {
        let cfg = RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml"))
            .unwrap();
        let (model, _) = cfg.load_chain().unwrap();
        let chain = model
            .chain("base_link", "head_camera_optical_frame")
            .unwrap();
        Camera::new(chain, &["head_pan_joint".to_owned()]).unwrap()
    }

    /// A scene with both markers at `goal` and nothing in the way.
    fn both_markers_at<'a>(odom_t_base: &'a Isometry3<f64>, goal: &'a Isometry3<f64>) -> Scene<'a> {
        Scene {
            odom_t_base,
            base_t_goal: goal,
            base_t_ee_marker: Some(goal),
            arm: &[],
            occluders: &[],
        }
    }

    /// Where the camera of `chain` is when its head is aimed at `scene`'s goal.
    fn camera_eye(chain: &Camera, scene: &Scene<'_>) -> Vector3<f64> {
        let mut probe = Detector::new(
            chain.clone(),
            Isometry3::identity(),
            DetectorConfig::from_faults(PerceptionFaults::default()),
        );
        probe.perceive(0.0, scene, &mut ChaCha8Rng::seed_from_u64(0));
        probe.base_t_camera_model().translation.vector
    }

    fn goal_at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(0.0, -std::f64::consts::FRAC_PI_2, 0.0),
        )
    }

    fn close(a: &Isometry3<f64>, b: &Isometry3<f64>) -> bool {
        let (p, r) = crate::sim::pose_distance(a, b);
        p < 1e-12 && r < 1e-12
    }

    /// A two-point arm polyline crossing the line of sight from `eye` to `target` at
    /// `fraction` of its length, `half` m to either side (perpendicular, horizontal).
    fn crossing(
        eye: &Vector3<f64>,
        target: &Vector3<f64>,
        fraction: f64,
        half: f64,
    ) -> Vec<Vector3<f64>> {
        let sight = target - eye;
        let side = sight.cross(&Vector3::z()).normalize() * half;
        let at = eye + sight * fraction;
        vec![at - side, at + side]
    }

    #[test]
    fn reports_are_in_the_model_camera_frame_after_the_latency() {
        let mount_error = Isometry3::from_parts(
            Translation3::new(0.01, -0.005, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.01, 0.0),
        );
        let config = DetectorConfig::from_faults(PerceptionFaults {
            latency: 0.1,
            ..PerceptionFaults::default()
        });
        let mut det = Detector::new(camera_chain(), mount_error, config);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let odom_t_base = Isometry3::translation(0.3, 0.0, 0.0);
        let goal = goal_at(0.7, 0.2, 0.75);
        let scene = Scene {
            base_t_ee_marker: None,
            ..both_markers_at(&odom_t_base, &goal)
        };
        assert_eq!(det.perceive(0.0, &scene, &mut rng), Sightings::default());
        // The camera the image of t = 0 was taken with (aimed at the true goal).
        let model = det.base_t_camera_model();
        assert_eq!(det.perceive(0.05, &scene, &mut rng), Sightings::default());
        let (stamp, camera_t_goal) = det.perceive(0.1, &scene, &mut rng).goal.unwrap();
        assert!(stamp.abs() < 1e-12, "the image of t = 0: {stamp}");
        // Measured by the true camera, read in the model's frame: tf (the model) puts
        // the goal off by the mount error.
        assert!(close(
            &camera_t_goal,
            &((model * mount_error).inverse() * goal)
        ));
        assert!(!close(&(model * camera_t_goal), &goal));
        // Each report is returned once.
        let again = det.perceive(0.1, &scene, &mut rng).goal;
        assert!(again.is_none_or(|(s, _)| s > stamp));
        // The pan joint turned toward the goal (it is 0.2 m to the left).
        assert!(det.pan() > 0.05, "pan {}", det.pan());
    }

    #[test]
    fn the_head_follows_the_reports_not_the_truth() {
        let config = DetectorConfig::from_faults(PerceptionFaults {
            field_of_view: Some([1.012, 0.785]),
            ..PerceptionFaults::default()
        });
        let mut det = Detector::new(camera_chain(), Isometry3::identity(), config);
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let odom_t_base = Isometry3::identity();
        let left = goal_at(0.7, 0.3, 0.75);
        let scene = |goal| Scene {
            odom_t_base: &odom_t_base,
            base_t_goal: goal,
            base_t_ee_marker: None,
            arm: &[],
            occluders: &[],
        };
        assert!(det.perceive(0.0, &scene(&left), &mut rng).goal.is_some());
        let pan_left = det.pan();
        // The object jumps far to the right, out of the view of a head still aimed
        // left: it is not seen, so the head does not follow it.
        let right = goal_at(0.3, -1.5, 0.75);
        for k in 1..5 {
            assert_eq!(
                det.perceive(f64::from(k) * 0.1, &scene(&right), &mut rng)
                    .goal,
                None
            );
            assert!((det.pan() - pan_left).abs() < 1e-12);
        }
    }

    #[test]
    fn the_arm_hides_a_marker_except_within_the_clearance_and_as_configured() {
        let chain = camera_chain();
        let goal = goal_at(0.7, 0.0, 0.75);
        let odom_t_base = Isometry3::identity();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let open = both_markers_at(&odom_t_base, &goal);
        let eye = camera_eye(&chain, &open);
        let target = goal.translation.vector;
        let detector = |clearance, occlude_ee_marker| {
            Detector::new(
                chain.clone(),
                Isometry3::identity(),
                DetectorConfig {
                    occlusion_radius: 0.04,
                    occlusion_clearance: clearance,
                    occlude_ee_marker,
                    ..DetectorConfig::from_faults(PerceptionFaults::default())
                },
            )
        };
        let seen = |det: &mut Detector, arm: &[Vector3<f64>], rng: &mut ChaCha8Rng| {
            let scene = Scene { arm, ..open };
            det.perceive(0.0, &scene, rng)
        };
        // A link across the middle of the line of sight hides both markers.
        let middle = crossing(&eye, &target, 0.5, 0.2);
        let s = seen(&mut detector(0.1, true), &middle, &mut rng);
        assert_eq!((s.goal, s.ee_marker), (None, None));
        // The same link 5 cm before the marker is its support when the clearance is
        // 10 cm, and blocks with no clearance.
        let near = crossing(&eye, &target, 1.0 - 0.05 / (target - eye).norm(), 0.03);
        let s = seen(&mut detector(0.1, true), &near, &mut rng);
        assert!(s.goal.is_some() && s.ee_marker.is_some());
        assert_eq!(seen(&mut detector(0.0, true), &near, &mut rng).goal, None);
        // An end-effector marker that faces the camera is not hidden by the arm.
        let s = seen(&mut detector(0.1, false), &middle, &mut rng);
        assert_eq!(s.goal, None);
        assert!(s.ee_marker.is_some());
        // `ArmBetween` in the faults is the same occlusion radius.
        let mut from_faults = Detector::new(
            chain.clone(),
            Isometry3::identity(),
            DetectorConfig::from_faults(PerceptionFaults {
                occlusion: Occlusion::ArmBetween { link_radius: 0.04 },
                ..PerceptionFaults::default()
            }),
        );
        assert_eq!(seen(&mut from_faults, &middle, &mut rng).goal, None);
    }

    #[test]
    fn range_and_field_of_view_cut_the_view() {
        let odom_t_base = Isometry3::identity();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut seen = |det: &mut Detector, goal: Isometry3<f64>| {
            let scene = Scene {
                odom_t_base: &odom_t_base,
                base_t_goal: &goal,
                base_t_ee_marker: None,
                arm: &[],
                occluders: &[],
            };
            det.perceive(0.0, &scene, &mut rng).goal.is_some()
        };
        let ranged = DetectorConfig {
            max_range: 1.0,
            ..DetectorConfig::from_faults(PerceptionFaults::default())
        };
        let mut det = Detector::new(camera_chain(), Isometry3::identity(), ranged);
        assert!(seen(&mut det, goal_at(0.7, 0.0, 0.75)));
        assert!(!seen(&mut det, goal_at(3.0, 0.0, 0.75)), "beyond the range");
        let narrow = DetectorConfig::from_faults(PerceptionFaults {
            field_of_view: Some([1.012, 0.785]),
            ..PerceptionFaults::default()
        });
        let mut det = Detector::new(camera_chain(), Isometry3::identity(), narrow);
        assert!(seen(&mut det, goal_at(0.7, 0.0, 0.75)));
        // Behind the head: the pan joint cannot turn that far, the view does not reach.
        assert!(!seen(&mut det, goal_at(-1.0, 0.0, 0.75)), "behind the head");
    }

    #[test]
    fn the_head_stops_at_its_pan_limit_and_a_goal_beyond_leaves_the_view() {
        let odom_t_base = Isometry3::identity();
        // 1.2 rad to the left of the head, within the URDF's ±π/2.
        let goal = goal_at(0.35, 0.9, 0.6);
        let scene = Scene {
            base_t_ee_marker: None,
            ..both_markers_at(&odom_t_base, &goal)
        };
        let fov = PerceptionFaults {
            field_of_view: Some([1.012, 0.785]),
            ..PerceptionFaults::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut free = Detector::new(
            camera_chain(),
            Isometry3::identity(),
            DetectorConfig::from_faults(fov),
        );
        assert!(free.perceive(0.0, &scene, &mut rng).goal.is_some());
        assert!((free.pan() - 0.9_f64.atan2(0.3)).abs() < 1e-9);
        // Limited to ±0.5 rad: the head stops there, the goal is 0.7 rad off its axis,
        // beyond the half field of view (0.506 rad).
        let mut limited = Detector::new(
            camera_chain(),
            Isometry3::identity(),
            DetectorConfig {
                pan_limits: Some([-0.5, 0.5]),
                ..DetectorConfig::from_faults(fov)
            },
        );
        assert_eq!(limited.perceive(0.0, &scene, &mut rng).goal, None);
        assert!((limited.pan() - 0.5).abs() < 1e-12);
        assert_eq!(limited.goal_miss(), Some(Miss::OutOfView));
        // Limits wider than the URDF's do not widen them.
        let wide = camera_chain().with_pan_limits([-3.0, 3.0]);
        let l = wide.pan_limits().unwrap();
        assert!((l.upper - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }

    #[test]
    fn the_robots_parts_hide_a_marker_only_across_the_line_of_sight() {
        let chain = camera_chain();
        let odom_t_base = Isometry3::identity();
        let goal = goal_at(0.7, 0.0, 0.6);
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let open = both_markers_at(&odom_t_base, &goal);
        let eye = camera_eye(&chain, &open);
        let middle = eye + (goal.translation.vector - eye) * 0.5;
        let cube = |at: Vector3<f64>, part| Occluder {
            shape: CollisionShape::Box {
                size: [0.05, 0.05, 0.05],
            },
            base_t_shape: IsometryMatrix3::translation(at.x, at.y, at.z),
            part,
        };
        let seen = |occluders: &[Occluder], rng: &mut ChaCha8Rng| {
            let mut det = Detector::new(
                chain.clone(),
                Isometry3::identity(),
                DetectorConfig {
                    occlude_ee_marker: true,
                    ..DetectorConfig::from_faults(PerceptionFaults::default())
                },
            );
            let s = det.perceive(0.0, &Scene { occluders, ..open }, rng);
            (s.goal.is_some(), s.ee_marker.is_some(), det.goal_miss())
        };
        // A body part across the middle of the line of sight hides both markers.
        assert_eq!(
            seen(&[cube(middle, RobotPart::Body)], &mut rng),
            (false, false, Some(Miss::Hidden(RobotPart::Body)))
        );
        // 10 cm beside it, it hides nothing.
        let beside = middle + Vector3::new(0.0, 0.1, 0.0);
        assert_eq!(
            seen(&[cube(beside, RobotPart::Body)], &mut rng),
            (true, true, None)
        );
        // The gripper hides the object marker but not the marker it carries.
        assert_eq!(
            seen(&[cube(middle, RobotPart::Gripper)], &mut rng),
            (false, true, Some(Miss::Hidden(RobotPart::Gripper)))
        );
        assert_eq!(
            seen(&[cube(middle, RobotPart::Arm)], &mut rng),
            (false, false, Some(Miss::Hidden(RobotPart::Arm)))
        );
    }

    #[test]
    fn mbot_occluders_are_classified_by_what_carries_them_and_shrunk() {
        let cfg = RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml"))
            .unwrap();
        let (model, chain) = cfg.load_chain().unwrap();
        let collision =
            CollisionModel::new(&model, &chain, &cfg.collision_options().unwrap()).unwrap();
        let links: Vec<String> = ["left_arm_wrist_roll", "left_arm_elbow_pitch", "torso_link"]
            .map(str::to_owned)
            .to_vec();
        let set = OccluderSet::new(&collision, &links, 0.01);
        let mut ws =
            crate::kinematics::CollisionWorkspace::new(&collision, crate::model::BaseKind::None, 0);
        ws.compute_proximities(&collision, &vec![0.0; chain.dof()], &[], 0.0)
            .unwrap();
        let mut out = Vec::new();
        set.place(&collision, ws.body_poses(), &mut out);
        let parts: Vec<RobotPart> = out.iter().map(|o| o.part).collect();
        // The wrist_roll link has two boxes (wrist servo and fingers): the gripper.
        assert_eq!(
            parts.iter().filter(|p| **p == RobotPart::Gripper).count(),
            2
        );
        assert!(parts.contains(&RobotPart::Arm) && parts.contains(&RobotPart::Body));
        let torso = out.iter().find(|o| o.part == RobotPart::Body).unwrap();
        let CollisionShape::Box { size } = torso.shape else {
            panic!("the torso is a box: {:?}", torso.shape)
        };
        // 0.28 × 0.2 × 0.265 m, 1 cm off every side.
        for (got, want) in size.iter().zip([0.26, 0.18, 0.245]) {
            assert!((got - want).abs() < 1e-12, "{size:?}");
        }
        let bad = ["torso_link".to_owned(), "no_such_link".to_owned()];
        assert_eq!(
            OccluderSet::unknown_links(&collision, &bad),
            ["no_such_link"]
        );
    }
}

//! One simulated trial: the node's logic ([`NodeCore`]: goal look-up and hold,
//! end-effector marker correction, supervisor, controller) runs at its own rate on
//! simulated time against the kinematic robot, fed through simulated joint states and
//! tf ([`NodeInputs`]), optionally through the perception and actuation faults, until
//! the node reports success or failure (timeout, lost goal, error spell) or the truth
//! shows a stall or a contact.

use nalgebra::{Isometry3, IsometryMatrix3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::camera::{Camera, CameraJoints};
use super::detector::{Detector, DetectorConfig, Miss, Occluder, OccluderSet, Scene};
use super::error::SimError;
use super::faults::{CalibrationFaults, CameraView, JointFaults, PerceptionFaults, gaussian};
use super::node_inputs::{EE_MARKER_FRAME, FIXED_FRAME, GOAL_FRAME, NodeInputs, stamp_at};
use super::robot_state::{BasePose, SimRobot};
use crate::control::{ControlParams, Controller};
use crate::kinematics::{ChainWorkspace, CollisionWorkspace, compute_joint_frames, to_isometry};
use crate::model::{Chain, CollisionModel, Obstacle};
use crate::servo::goal_filter::{GoalFilterKind, GoalFilterSettings};
use crate::servo::obstacles::ObstacleUpdate;
use crate::servo::settings::EeSourceSetting;
use crate::servo::supervisor::{CommandKind, Phase, RunFailure};
use crate::servo::{NodeCore, NodeSettings};

/// Where the controller's end-effector pose comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EeSource {
    /// Forward kinematics of the (possibly miscalibrated) model on the encoder readings.
    Fk,
    /// A marker on the end effector seen by the head camera: the FK pose corrected
    /// by the latest marker measurement (the paper's calibration bypass). Between
    /// detections, and while the marker is hidden, the correction is kept.
    Marker,
}

/// Everything that differs between the simulated world and an ideal one.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Faults {
    /// Marker detector faults; `None` means the goal is known exactly at every tick.
    pub perception: Option<PerceptionFaults>,
    /// Range, pan limits and occluding parts of the camera (with `perception` only).
    pub view: CameraView,
    /// Encoder noise and backlash.
    pub joints: JointFaults,
    /// Calibration error magnitudes.
    pub calibration: CalibrationFaults,
}

/// Why a trial failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureCause {
    /// The timeout passed while the error was still shrinking.
    Timeout,
    /// The error stopped shrinking away from the goal, no joint at a limit.
    LocalMinimum,
    /// The error stopped shrinking with a joint at a position limit.
    JointLimit,
    /// The goal was not seen for longer than the hold timeout.
    LostGoal,
    /// The controller reported the goal reached, but the true end effector did not pass
    /// the trial's [`SuccessJudge`] (not within tolerance; for the rows compared with the
    /// paper, beyond it by more than an observer sees).
    Calibration,
    /// The controller returned errors (zero commands) for longer than a second.
    ControllerError,
    /// Two bodies of the robot, or the robot and a scene obstacle, touched or overlapped
    /// (exact distance ≤ 0 in the simulator's check): the trial stops there.
    Collision,
}

impl FailureCause {
    /// The snake_case name used in tables and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Timeout => "timeout",
            Self::LocalMinimum => "local_minimum",
            Self::JointLimit => "joint_limit",
            Self::LostGoal => "lost_goal",
            Self::Calibration => "calibration",
            Self::ControllerError => "controller_error",
            Self::Collision => "collision",
        }
    }
}

/// How a trial judges the goal the node says it reached against the true end effector.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SuccessJudge {
    /// The true errors within the run's tolerances (m, rad), to the millimetre.
    #[default]
    Truth,
    /// As the paper's experimenters judged by eye: the true errors within the
    /// tolerances plus what an observer can see (a shift smaller than that cannot be
    /// told from one just inside the tolerance).
    Observer {
        /// The smallest position shift seen (m).
        position_resolution: f64,
        /// The smallest orientation shift seen (rad).
        orientation_resolution: f64,
    },
}

impl SuccessJudge {
    /// Whether true errors `position` (m) and `orientation` (rad) pass against the
    /// tolerances `position_tolerance` (m) and `orientation_tolerance` (rad).
    #[must_use]
    pub fn accepts(
        self,
        position: f64,
        orientation: f64,
        position_tolerance: f64,
        orientation_tolerance: f64,
    ) -> bool {
        let (dp, dr) = match self {
            Self::Truth => (0.0, 0.0),
            Self::Observer {
                position_resolution,
                orientation_resolution,
            } => (position_resolution, orientation_resolution),
        };
        position <= position_tolerance + dp && orientation <= orientation_tolerance + dr
    }
}

/// The set-up of one trial.
#[derive(Debug, Clone)]
pub struct TrialSpec {
    /// Start joint positions (rad, chain order).
    pub start: Vec<f64>,
    /// Start positions of the collision model's passive joints (rad or m,
    /// [`CollisionModel::passive_joints`] order), where the simulator holds them (the
    /// head's joints follow the camera's aim); empty: each at its default.
    pub passive_start: Vec<f64>,
    /// The goal in the odometry frame (= the base frame at the start), m.
    pub goal: Isometry3<f64>,
    /// Linear velocity of the goal in odom (m/s): a moving object.
    pub goal_velocity: Vector3<f64>,
    /// Controller parameters (mode, rate, tolerances, timeout…).
    pub params: ControlParams,
    /// Faults of the simulated world.
    pub faults: Faults,
    /// Where the controller's end-effector pose comes from.
    pub ee_source: EeSource,
    /// The node's `goal_hold_timeout` (s): the goal is kept while its newest image is at
    /// most this old, and the run waits this long from `e_start` for the first one.
    pub goal_hold_timeout: f64,
    /// The node's `success_hold_time` (s): the error must stay within the tolerances
    /// this long (0: the first tick within them counts).
    pub success_hold_time: f64,
    /// The node's `success_at_rest`; with it the truth is judged once the robot has
    /// braked to rest after `e_success`, without it on the `e_success` tick (the original
    /// node zeroed its command at once).
    pub success_at_rest: bool,
    /// The node's `goal_filter` (its time constant and outlier gate: the node's
    /// defaults).
    pub goal_filter: GoalFilterKind,
    /// The node's `gaze_enabled`: the node's head controller aims the head camera (its
    /// pan joint follows the node's commands) instead of the operator.
    pub gaze: bool,
    /// Follow mode (the node's `~follow`): once the goal is reached the node keeps
    /// servoing it, and the trial goes on for this long (s), measuring the true
    /// following error; `None`: the trial ends when the goal is reached.
    pub follow_time: Option<f64>,
    /// Seed of this trial's noise.
    pub seed: u64,
    /// Keep a per-tick trace (for plots).
    pub record_trace: bool,
    /// Scene obstacles, posed in the odometry frame (fixed in the world). The controller
    /// sees them in its base frame each tick; the simulator checks true collisions
    /// against them (with a collision model, see [`run_trial_with_collision`]).
    pub obstacles: Vec<Obstacle>,
    /// How a goal the node says it reached is judged against the true end effector.
    pub judge: SuccessJudge,
}

/// One tick of a trace: true errors and planar positions in odom.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TraceSample {
    /// Simulated time (s).
    pub t: f64,
    /// True position error (m).
    pub position_error: f64,
    /// True orientation error (rad).
    pub orientation_error: f64,
    /// Base pose in odom.
    pub base: BasePose,
    /// End-effector position in odom (m).
    pub ee: [f64; 3],
    /// The smallest exact distance over the checked pairs at this step (m; `+∞`: none).
    pub clearance: f64,
    /// The same over the robot and the solid obstacles only — planes such as the floor,
    /// which the base stands on at a constant distance, aside (m; `+∞`: none).
    pub obstacle_clearance: f64,
    /// The largest `|Δv| / (a·Δt)` of this step's command (0 when none was applied).
    pub acceleration_ratio: f64,
}

/// The outcome of a trial.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialResult {
    /// Whether the true end effector reached the goal within tolerance.
    pub success: bool,
    /// Simulated time at the end (s): the time to goal on success.
    pub time: f64,
    /// Why it failed, if it did.
    pub failure: Option<FailureCause>,
    /// True position error at the end (m).
    pub final_position_error: f64,
    /// True orientation error at the end (rad).
    pub final_orientation_error: f64,
    /// The smallest exact distance (m) over every checked pair (self-collision pairs and
    /// robot–obstacle pairs) and every step of the trial; `+∞` without a collision model.
    pub min_clearance: f64,
    /// Whether any pair touched or overlapped (`min_clearance ≤ 0`).
    pub collided: bool,
    /// Controller ticks run.
    pub ticks: usize,
    /// The largest `|v − v_prev| / (a·Δt)` over the commands of the trial (arm joints and
    /// base axes with a finite acceleration limit; `v_prev` the command applied before,
    /// zero after a fault); ≤ 1 means within the limits. Ticks with a zero command from a
    /// fault do not count (they stop at once by design).
    pub max_acceleration_ratio: f64,
    /// Ticks whose command needed more than the acceleration limits (a safety row won).
    pub acceleration_conflicts: usize,
    /// With [`FailureCause::LostGoal`]: why the last image did not show the goal
    /// marker (behind the gripper, out of view…).
    pub lost_goal_reason: Option<Miss>,
    /// With [`TrialSpec::follow_time`]: the true position errors (m) of the ticks after
    /// the goal was first reached (every one while following), empty otherwise.
    pub following_errors: Vec<f64>,
    /// Per-tick trace, if asked for.
    pub trace: Vec<TraceSample>,
}

/// Position distance (m) and rotation angle (rad) between two poses.
pub fn pose_distance(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    crate::kinematics::GoalAxes::ALL.distance(a, b)
}

fn to_matrix(p: &Isometry3<f64>) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(p.translation, p.rotation.to_rotation_matrix())
}

/// How long the error may fail to improve before the trial is called stalled (s).
const STALL_WINDOW: f64 = 15.0;
/// How long the robot may brake after e_success before the truth is judged anyway (s):
/// far beyond any stop within the acceleration limits (the slowest, the base turning at
/// 1 rad/s² from its 1 rad/s cap, takes 1 s).
const MAX_BRAKING_TIME: f64 = 5.0;
/// Improvements smaller than these do not count as progress (m, rad).
const PROGRESS_POSITION: f64 = 1e-3;
const PROGRESS_ORIENTATION: f64 = 5e-3;
/// A joint closer than this to a limit counts as "at the limit" (rad).
const AT_LIMIT: f64 = 0.02;

/// Runs one trial. `chain` is the nominal model (the controller's); `camera` the
/// head camera, needed only with perception faults.
///
/// # Errors
/// [`SimError`] when `spec.start` does not fit the chain (length, non-finite value).
pub fn run_trial(
    chain: &Chain,
    camera: Option<&Camera>,
    spec: &TrialSpec,
) -> Result<TrialResult, SimError> {
    run_trial_with_collision(chain, camera, None, spec)
}

/// [`run_trial`] with the robot's collision geometry: the controller avoids
/// self-collisions and the spec's obstacles with its damper rows, and the simulator
/// checks the true distances of every pair at every step (exact: the same bodies on the
/// true joint positions, with meshes as their exact triangles,
/// [`CollisionModel::with_exact_meshes`]); a contact ends the trial with
/// [`FailureCause::Collision`]. The passive joints (head, fingers) are held at
/// [`TrialSpec::passive_start`], the head's following the camera, and published on the
/// simulated `joint_states` as the robot would.
///
/// # Errors
/// As [`run_trial`].
pub fn run_trial_with_collision(
    chain: &Chain,
    camera: Option<&Camera>,
    collision: Option<&CollisionModel>,
    spec: &TrialSpec,
) -> Result<TrialResult, SimError> {
    run_trial_observed(chain, camera, collision, spec, &mut |_| {})
}

/// [`run_trial_with_collision`], calling `observe` with the controller after each of
/// its ticks, braking ticks included (for checks of the controller's state along a
/// closed loop, e.g. the solver agreement test; the observer must not change what the
/// controller commands).
///
/// # Errors
/// As [`run_trial`].
pub fn run_trial_observed(
    chain: &Chain,
    camera: Option<&Camera>,
    collision: Option<&CollisionModel>,
    spec: &TrialSpec,
    observe: &mut dyn FnMut(&mut Controller),
) -> Result<TrialResult, SimError> {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let dt = spec.params.dt();
    let calib = spec.faults.calibration.draw(chain.dof(), &mut rng);
    // The true robot: the model with the joint zero offsets applied.
    let true_chain = chain
        .with_joint_offsets(&calib.joint_offsets)
        .unwrap_or_else(|| chain.clone());
    let mut true_ws = ChainWorkspace::new(&true_chain);
    // The ground truth: the controller's bodies with meshes as their exact triangles.
    let exact = match collision {
        Some(m) => Some(
            m.with_exact_meshes()
                .map_err(|e| SimError::ExactMeshes(e.to_string()))?,
        ),
        None => None,
    };
    let exact = exact.as_ref();
    let passive_joints = collision.map_or(&[][..], CollisionModel::passive_joints);
    let passive_start = if spec.passive_start.len() == passive_joints.len() {
        spec.passive_start.clone()
    } else {
        collision.map_or_else(Vec::new, CollisionModel::default_passive_positions)
    };
    let mut robot = SimRobot::new(
        chain.position_limits(),
        spec.params.base_kind,
        &spec.start,
        spec.faults.joints.backlash,
    )?
    .with_passive_joints(
        passive_joints.iter().map(|j| j.name().to_owned()).collect(),
        passive_start,
    )?;
    // The head camera's detector (the `sim` node's model): only with perception faults.
    let mut detector = match (spec.faults.perception, camera) {
        (Some(p), Some(c)) => Some(Detector::new(
            c.clone(),
            calib.camera_offset,
            detector_config(p, &spec.faults.view),
        )),
        _ => None,
    };
    // The robot's parts that hide the marker, placed on the true robot each step (with
    // the collision model only).
    let occluder_set = exact.map(|m| {
        let view = &spec.faults.view;
        OccluderSet::new(m, &view.occluding_links, view.occluder_margin)
    });
    let mut occluders: Vec<Occluder> = Vec::new();
    let truth_base = if spec.params.mode == crate::control::Mode::Arm {
        crate::model::BaseKind::None
    } else {
        spec.params.base_kind
    };
    // The node's logic, as the ROS node runs it: goal look-up and hold, end-effector
    // marker correction, run supervision (success, timeout, error spells).
    let built = NodeCore::with_collision_model(
        chain.clone(),
        spec.params.clone(),
        node_settings(spec),
        stamp_at(0.0),
        collision.cloned(),
    );
    let mut core = match built {
        Ok(c) => c,
        Err(_) => {
            return Ok(TrialResult {
                success: false,
                time: 0.0,
                failure: Some(FailureCause::ControllerError),
                final_position_error: f64::NAN,
                final_orientation_error: f64::NAN,
                min_clearance: f64::INFINITY,
                collided: false,
                ticks: 0,
                max_acceleration_ratio: 0.0,
                acceleration_conflicts: 0,
                lost_goal_reason: None,
                following_errors: Vec::new(),
                trace: Vec::new(),
            });
        }
    };
    // The node's head controller (`gaze_enabled`), on the detector's camera chain: the
    // detector's pan joint then follows its commands.
    let head_names: Vec<String> = camera
        .map(|c| c.head_joint_states().map(|(n, _)| n.to_owned()).collect())
        .unwrap_or_default();
    let gaze_on = match (spec.gaze, camera, &detector) {
        (true, Some(c), Some(_)) if !head_names.is_empty() => {
            core.set_gaze(
                crate::servo::gaze::Gaze::from_chain(c.chain().clone(), &head_names).ok(),
            );
            true
        }
        _ => false,
    };
    // The camera chain's other joints (a torso lift), where the robot has them.
    let camera_joints = camera
        .map(|c| CameraJoints::new(c, chain, robot.passive_joint_names()))
        .unwrap_or_default();
    let mut inputs = NodeInputs::new(
        &spec.params.base_frame,
        chain.joint_names().map(str::to_owned).collect(),
    );
    // The scene, fixed in the world: the node places it in its base frame each tick
    // through odometry (without collision geometry it is refused, as by the node).
    core.update_obstacles(
        spec.obstacles.iter().map(|o| ObstacleUpdate::Add {
            name: o.name().to_owned(),
            frame: FIXED_FRAME.to_owned(),
            shape: o.shape().clone(),
            frame_t_obstacle: *o.pose(),
            lifetime: None,
        }),
        std::iter::empty(),
        stamp_at(0.0),
    );
    // An unknown event is impossible here: "e_start" is the node's own.
    let _ = core.handle_event("e_start", stamp_at(0.0));

    let mut q_meas = vec![0.0; chain.dof()];
    let mut arm_points: Vec<Vector3<f64>> = Vec::with_capacity(chain.dof() + 1);
    let mut trace = Vec::new();
    let (mut best_p, mut best_r, mut best_at) = (f64::INFINITY, f64::INFINITY, 0.0);
    let mut t = 0.0;
    let mut ticks = 0;
    let mut accel = AccelerationMeter::new(&spec.params);
    // The truth check: the same geometry at the true joint positions (the model's
    // chain at q + the calibration offsets is the true chain at q).
    let mut truth = exact.map(|m| {
        (
            m,
            CollisionWorkspace::new(m, truth_base, spec.obstacles.len()),
        )
    });
    let mut q_true = vec![0.0; chain.dof()];
    let mut base_obstacles = spec.obstacles.clone();
    let mut min_clearance = f64::INFINITY;
    let mut collided = false;
    let mut lost_goal_reason = None;
    // Follow mode: when the goal was first reached (s), and the true errors since.
    let mut reached_at: Option<f64> = None;
    // When the node said e_success (s): the robot then brakes to rest.
    let mut succeeded_at: Option<f64> = None;
    let mut following_errors = Vec::new();
    // Whether the true errors (m, rad) pass the trial's judge against the run's
    // tolerances: the judge of a goal the node says it reached.
    let within_tolerance = |p: f64, r: f64| {
        spec.judge.accepts(
            p,
            r,
            spec.params.position_tolerance,
            spec.params.orientation_tolerance,
        )
    };

    let (failure, p_err, r_err, success) = loop {
        // Truth.
        let odom_t_base = robot.base().odom_t_base();
        let odom_t_goal = Isometry3::from_parts(
            (spec.goal.translation.vector + spec.goal_velocity * t).into(),
            spec.goal.rotation,
        );
        let base_t_goal = odom_t_base.inverse() * odom_t_goal;
        let base_t_ee =
            match compute_joint_frames(&true_chain, &mut true_ws, robot.joint_positions()) {
                Ok((tip, frames)) => {
                    arm_points.clear();
                    arm_points.extend(frames.iter().skip(1).map(|f| f.translation.vector));
                    arm_points.push(tip.translation.vector);
                    to_isometry(tip)
                }
                Err(_) => {
                    break (
                        Some(FailureCause::ControllerError),
                        f64::NAN,
                        f64::NAN,
                        false,
                    );
                }
            };
        // Judged on the components the controller tracks (`goal_axes`; all six by default).
        let (p_err, r_err) = spec.params.goal_axes.distance(&base_t_goal, &base_t_ee);
        // Obstacles fixed in the world, seen from the base; true collisions.
        let base_t_odom = to_matrix(&odom_t_base.inverse());
        for (b, o) in base_obstacles.iter_mut().zip(&spec.obstacles) {
            let _ = b.set_pose(base_t_odom * o.pose());
        }
        let mut clearance = f64::INFINITY;
        let mut obstacle_clearance = f64::INFINITY;
        if let Some((model, ws)) = truth.as_mut() {
            for ((t, q), off) in q_true
                .iter_mut()
                .zip(robot.joint_positions())
                .zip(&calib.joint_offsets)
            {
                *t = q + off;
            }
            let _ = ws.set_passive_positions(model, robot.passive_positions());
            if let Ok(c) = ws.compute_clearance(model, &q_true, &base_obstacles) {
                if let Some(set) = &occluder_set {
                    set.place(model, ws.body_poses(), &mut occluders);
                }
                clearance = c.min_distance;
                min_clearance = min_clearance.min(clearance);
                collided |= c.is_colliding();
                obstacle_clearance = ws
                    .proximities()
                    .iter()
                    .filter(|p| match p.pair {
                        crate::kinematics::PairKind::Obstacle { obstacle, .. } => !matches!(
                            base_obstacles[obstacle].shape(),
                            crate::model::CollisionShape::Plane
                        ),
                        crate::kinematics::PairKind::SelfCollision { .. } => false,
                    })
                    .map(|p| p.distance)
                    .fold(f64::INFINITY, f64::min);
            }
        }
        if spec.record_trace {
            let ee = odom_t_base * base_t_ee;
            trace.push(TraceSample {
                t,
                position_error: p_err,
                orientation_error: r_err,
                base: robot.base(),
                ee: [ee.translation.x, ee.translation.y, ee.translation.z],
                clearance,
                obstacle_clearance,
                acceleration_ratio: accel.last_ratio,
            });
        }

        if collided {
            break (Some(FailureCause::Collision), p_err, r_err, false);
        }
        if let (Some(at), Some(follow)) = (reached_at, spec.follow_time) {
            following_errors.push(p_err);
            if t - at >= follow {
                break (None, p_err, r_err, true);
            }
        }
        // Progress bookkeeping (on the truth: the simulator's privilege). The run
        // timeout is the node's.
        if p_err < best_p - PROGRESS_POSITION || r_err < best_r - PROGRESS_ORIENTATION {
            best_at = t;
        }
        best_p = best_p.min(p_err);
        best_r = best_r.min(r_err);
        // (A followed object moves on: its error need not shrink once reached.)
        if reached_at.is_none() && succeeded_at.is_none() && t - best_at > STALL_WINDOW {
            let cause = if robot.joint_at_limit(AT_LIMIT).is_some() {
                FailureCause::JointLimit
            } else {
                FailureCause::LocalMinimum
            };
            break (Some(cause), p_err, r_err, false);
        }

        // Sensing: encoders and odometry.
        for (m, e) in q_meas.iter_mut().zip(robot.encoder_positions()) {
            *m = e + gaussian(&mut rng, spec.faults.joints.encoder_noise);
        }
        inputs.publish_joints(t, &q_meas);
        inputs.publish_odometry(t, &odom_t_base);

        // Sensing: the goal (and the end-effector marker) through the camera, reported
        // on tf as `camera_T_marker` at the image time; without perception the exact goal.
        match &mut detector {
            Some(det) => {
                let base_t_marker = (spec.ee_source == EeSource::Marker).then_some(base_t_ee);
                let scene = Scene {
                    odom_t_base: &odom_t_base,
                    base_t_goal: &base_t_goal,
                    base_t_ee_marker: base_t_marker.as_ref(),
                    arm: &arm_points,
                    occluders: &occluders,
                };
                det.place_camera_joints(
                    &camera_joints,
                    robot.joint_positions(),
                    robot.passive_positions(),
                );
                let seen = det.perceive(t, &scene, &mut rng);
                for (name, q) in det.camera().head_joint_states() {
                    robot.set_passive_position(name, q);
                }
                inputs.publish_camera(t, &det.base_t_camera_model());
                if let Some((stamp, camera_t_marker)) = seen.goal {
                    inputs.publish_detection(GOAL_FRAME, stamp, &camera_t_marker);
                }
                if let Some((stamp, camera_t_marker)) = seen.ee_marker {
                    inputs.publish_detection(EE_MARKER_FRAME, stamp, &camera_t_marker);
                }
            }
            None => inputs.publish_exact_goal(t, &base_t_goal),
        }

        // The passive joints (the head where the camera turned), as a joint state
        // publisher would send them.
        if !robot.passive_joint_names().is_empty() {
            inputs.publish_other_joints(t, robot.passive_joint_names(), robot.passive_positions());
        }

        // The node's tick.
        let report = core.tick(stamp_at(t), inputs.joints(), inputs.tf());
        if let (Some(det), true) = (detector.as_mut(), gaze_on) {
            det.command_head(Some(&report.head_command));
        }
        let moved = report.command == CommandKind::Move;
        let (ok, conflict) = report.controller.as_ref().map_or((false, false), |o| {
            (o.status.is_ok(), o.acceleration_conflict)
        });
        // Every tick the controller solved — tracking, and braking to rest after
        // e_success or e_stop (`tick_stop`, a program of its own).
        if report.controller.is_some() {
            observe(core.controller_mut());
        }
        match core.phase() {
            // The node said e_success and brakes to rest within the acceleration limits
            // (its safety rows active); the truth is judged once the robot stands still,
            // as the paper's experimenters judged a grasp, and the time to goal is the
            // e_success tick's.
            Phase::Succeeded => {
                let succeeded = *succeeded_at.get_or_insert(t);
                if !spec.success_at_rest || !moved || t - succeeded >= MAX_BRAKING_TIME {
                    let tol_ok = within_tolerance(p_err, r_err);
                    let failure = (!tol_ok).then_some(FailureCause::Calibration);
                    t = succeeded;
                    break (failure, p_err, r_err, tol_ok);
                }
            }
            Phase::Failed | Phase::Stopped | Phase::Idle => {
                let cause = match core.run_failure() {
                    Some(RunFailure::Timeout) => {
                        if robot.joint_at_limit(AT_LIMIT).is_some() && t - best_at > STALL_WINDOW {
                            FailureCause::JointLimit
                        } else {
                            FailureCause::Timeout
                        }
                    }
                    Some(RunFailure::GoalLost) => {
                        lost_goal_reason = detector.as_ref().and_then(Detector::goal_miss);
                        FailureCause::LostGoal
                    }
                    Some(RunFailure::Errors) | None => FailureCause::ControllerError,
                };
                break (Some(cause), p_err, r_err, false);
            }
            Phase::Running => {
                if reached_at.is_none() && core.reached() {
                    // Follow mode: reached (the supervisor said e_success once). As for
                    // a run that ends there, the truth must agree.
                    if !within_tolerance(p_err, r_err) {
                        break (Some(FailureCause::Calibration), p_err, r_err, false);
                    }
                    reached_at = Some(t);
                }
            }
        }
        let report = core.report();
        accel.record(
            &report.joint_velocities,
            report.base_velocity,
            moved && ok,
            conflict,
        );
        robot.apply(&report.joint_velocities, report.base_velocity, dt);
        t += dt;
        ticks += 1;
    };
    Ok(TrialResult {
        success,
        time: t,
        failure,
        final_position_error: p_err,
        final_orientation_error: r_err,
        min_clearance,
        collided,
        ticks,
        max_acceleration_ratio: accel.max_ratio,
        acceleration_conflicts: accel.conflicts,
        lost_goal_reason,
        following_errors,
        trace,
    })
}

/// The detector of a trial with `perception` faults seen through `view`.
pub(crate) fn detector_config(perception: PerceptionFaults, view: &CameraView) -> DetectorConfig {
    DetectorConfig {
        max_range: view.max_range,
        occlusion_clearance: view.marker_clearance,
        occlude_ee_marker: view.occlude_ee_marker,
        pan_limits: view.pan_limits,
        ..DetectorConfig::from_faults(perception)
    }
}

/// The node settings of a trial: the simulated robot's frames ([`super::node_inputs`]),
/// the spec's goal hold and end-effector source; everything else the node's defaults
/// (error timeout 1 s, joint states stale after 0.25 s).
fn node_settings(spec: &TrialSpec) -> NodeSettings {
    NodeSettings {
        goal_frame: GOAL_FRAME.to_owned(),
        fixed_frame: FIXED_FRAME.to_owned(),
        ee_source: match spec.ee_source {
            EeSource::Fk => EeSourceSetting::Fk,
            EeSource::Marker => EeSourceSetting::Marker,
        },
        ee_marker_frame: EE_MARKER_FRAME.to_owned(),
        goal_hold_timeout: spec.goal_hold_timeout,
        success_hold_time: spec.success_hold_time,
        success_at_rest: spec.success_at_rest,
        follow: spec.follow_time.is_some(),
        goal_filter: GoalFilterSettings {
            kind: spec.goal_filter,
            ..GoalFilterSettings::default()
        },
        ..NodeSettings::default()
    }
}

/// Measures how far each applied command differs from the one before, against the
/// acceleration limits (independently of the controller's own bookkeeping).
#[derive(Debug, Clone)]
pub struct AccelerationMeter {
    /// Per-tick velocity change allowed per arm joint, then base x, y, θ: `a·Δt`.
    allowed: Vec<f64>,
    prev: Vec<f64>,
    cur: Vec<f64>,
    /// The largest `|Δv| / (a·Δt)` so far.
    pub max_ratio: f64,
    /// That of the last command recorded.
    pub last_ratio: f64,
    /// Commands the controller flagged as needing more than the limits.
    pub conflicts: usize,
}

impl AccelerationMeter {
    /// A meter for `params`' limits (base axes only in arm_base mode), starting at rest.
    pub fn new(params: &ControlParams) -> Self {
        let dt = params.dt();
        let mut allowed: Vec<f64> = params
            .joint_acceleration_limits
            .iter()
            .map(|a| a * dt)
            .collect();
        let base_moves = params.mode == crate::control::Mode::ArmBase;
        allowed.extend(
            params
                .base_acceleration_limits
                .iter()
                .map(|a| if base_moves { a * dt } else { f64::INFINITY }),
        );
        let n = allowed.len();
        Self {
            allowed,
            prev: vec![0.0; n],
            cur: vec![0.0; n],
            max_ratio: 0.0,
            last_ratio: 0.0,
            conflicts: 0,
        }
    }

    /// Records one applied command; `ok`: it came from a solution (a fault's zero
    /// command resets to rest without counting).
    pub fn record(&mut self, joints: &[f64], base: [f64; 3], ok: bool, conflict: bool) {
        let n = self.allowed.len() - 3;
        for (i, c) in self.cur[..n].iter_mut().enumerate() {
            *c = joints.get(i).copied().unwrap_or(0.0);
        }
        self.cur[n..].copy_from_slice(&base);
        self.last_ratio = 0.0;
        if ok {
            for ((c, p), a) in self.cur.iter().zip(&self.prev).zip(&self.allowed) {
                if a.is_finite() {
                    self.last_ratio = self.last_ratio.max((c - p).abs() / a);
                }
            }
            self.max_ratio = self.max_ratio.max(self.last_ratio);
            self.conflicts += usize::from(conflict);
        }
        self.prev.copy_from_slice(&self.cur);
    }
}

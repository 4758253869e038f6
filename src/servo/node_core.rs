//! [`NodeCore`]: one node tick without ROS — joint positions from the
//! [`JointStateCache`], the goal and the end-effector marker from the [`TfBuffer`],
//! the [`Controller`], and the [`Supervisor`]'s verdict — into a [`TickReport`] that
//! the ROS adapter only has to publish.

use nalgebra::Isometry3;

use super::ee_marker::EeMarkerCorrection;
use super::goal::{GoalTracker, GoalUnavailable, PoseGoal, ResolvedGoal};
use super::jog::{JogCommand, JogInput};
use super::obstacles::{ObstacleUpdate, SceneObstacles};
use super::position_output::{PositionCommand, PositionOutput};
use super::settings::{EeSourceSetting, NodeSettings};
use super::supervisor::{CommandKind, EventOut, Phase, Supervisor, UnknownEvent};
use crate::control::{ControlParams, Controller, TickOutput};
use crate::kinematics::{ChainWorkspace, compute_forward_kinematics, to_isometry};
use crate::model::{Chain, Obstacle};
use crate::servo::Stamp;
use crate::servo::joint_state_cache::JointStateCache;
use crate::servo::tf::TfBuffer;

/// Everything one tick decided and used (inputs with their stamps, for diagnostics
/// and exact replay).
#[derive(Debug, Clone, PartialEq)]
pub struct TickReport {
    /// The tick's time (ROS clock).
    pub now: Stamp,
    /// Phase after the tick.
    pub phase: Phase,
    /// What to publish.
    pub command: CommandKind,
    /// Arm joint velocities to publish (rad/s, chain order; zeros unless `Move`).
    pub joint_velocities: Vec<f64>,
    /// Base twist `[ẋ, ẏ, θ̇]` in the base frame (m/s, rad/s; zeros unless `Move`).
    pub base_velocity: [f64; 3],
    /// What the position output (`joint_command: trajectory | position_group`)
    /// publishes (see [`super::position_output`]); `Nothing` for velocity outputs.
    pub position_command: PositionCommand,
    /// The positions of `position_command` (chain order, rad or m): the point's, or
    /// the positions `position_group` holds; empty otherwise.
    pub joint_positions: Vec<f64>,
    /// The measured joint positions of the tick when the controller ran on the
    /// commanded ones instead (position outputs; `q` then holds the commanded
    /// positions); empty otherwise.
    pub q_measured: Vec<f64>,
    /// The position output's largest `|commanded − measured|` this tick (rad or m).
    pub position_lag: f64,
    /// Ticks since start on which a measured position was beyond its
    /// `~position_reseed_threshold` and the commanded positions were re-seeded.
    pub position_reseeds: u64,
    /// The event to publish on `~event_out`.
    pub event: Option<EventOut>,
    /// Why the command is zero / the run ended; empty otherwise.
    pub reason: String,
    /// Joint positions used (chain order), when they were fresh.
    pub q: Option<Vec<f64>>,
    /// Oldest and newest `/joint_states` stamps of the chain's joints.
    pub joint_stamps: Option<(Stamp, Stamp)>,
    /// The goal used.
    pub goal: Option<ResolvedGoal>,
    /// The end-effector pose used (base frame), FK or marker-corrected.
    pub end_effector: Option<Isometry3<f64>>,
    /// Stamp of the end-effector marker detection in use (`ee_source: marker`).
    pub ee_marker_stamp: Option<Stamp>,
    /// The filtered marker correction's spread: RMS distance (m) and angle (rad) of the
    /// detections from it (zeros without a filter); `None` without a correction.
    pub ee_marker_spread: Option<[f64; 2]>,
    /// The controller's output, when it ran this tick.
    pub controller: Option<TickOutput>,
    /// How the tick's inputs were judged (diagnostics `input_status`).
    pub input_status: InputStatus,
    /// Why the inputs could not be used, before the supervisor's wording
    /// (diagnostics `input_reason`; empty when used or not looked at).
    pub input_reason: String,
    /// Whether `end_effector` came from the end-effector marker (`true`) or from
    /// forward kinematics on `q` (`false`).
    pub end_effector_from_marker: bool,
    /// The `~event_in` texts handled since the previous tick, with the ROS time each
    /// was handled at (diagnostics `events_in`).
    pub events_in: Vec<(String, Stamp)>,
    /// The scene obstacles the controller avoided this tick, in the base frame
    /// (diagnostics `obstacles`, for exact replay); empty when it did not run.
    pub obstacles: Vec<Obstacle>,
    /// `~obstacles` markers rejected since the node started (diagnostics
    /// `obstacles_rejected`).
    pub obstacles_rejected: u64,
    /// The last rejected marker and why (diagnostics `obstacles_last_error`).
    pub obstacles_last_error: String,
    /// The closest pair of the tick, `link|link` or `link|obstacle` (diagnostics
    /// `closest_pair`; empty without a controller output or collision geometry).
    pub closest_pair: String,
    /// Input messages rejected since the node started, by kind (diagnostics
    /// `rejected_joint_states`, `rejected_tf`).
    pub rejected: RejectedInputs,
    /// Times the clock went backwards since the node started (diagnostics
    /// `time_jumps`), and the last jump's size (s).
    pub time_jumps: u64,
    /// How far the clock went back at the last jump (s).
    pub last_time_jump: f64,
    /// The twist jogged this tick (base frame, `[v; ω]`, m/s and rad/s, after scaling;
    /// diagnostics `jog_twist`).
    pub jog_twist: Option<[f64; 6]>,
    /// Whether this tick's twist was scaled down to the jog limits (`jog_scaled`).
    pub jog_scaled: bool,
    /// Twist commands rejected since start (`jog_rejected`: NaN or infinite).
    pub jog_rejected: u64,
    /// What kept the end effector from the commanded twist this tick, empty when it
    /// followed (`jog_limited_by`: `acceleration`, `joint_limit <joint>`,
    /// `collision <a>|<b>`, `other`).
    pub jog_limited_by: String,
    /// The head joints' position commands this tick (`~head_joints` order, rad or m),
    /// published on `~head_command_topics`; empty when the gaze is off, the run is not
    /// running or no head position is known yet (see [`super::gaze`]).
    pub head_command: Vec<f64>,
    /// The passive joints' positions the collision bodies were placed at this tick (rad
    /// or m, [`crate::control::Controller::passive_joints`] order; diagnostics
    /// `passive_q`, for exact replay); empty without passive joints.
    pub passive_q: Vec<f64>,
    /// How many passive joints (not mimics) `joint_states` has not given a finite
    /// position yet: they are at their default (0 clamped into the limits). Not a fault:
    /// the robot still has those links, and until a first position arrives the default
    /// is the best estimate — as a held last position is after one (diagnostics
    /// `passive_joints_unknown`).
    pub passive_joints_unknown: usize,
    /// The collision model's bodies by kind (diagnostics `collision_bodies`); `None`
    /// without collision geometry.
    pub collision_bodies: Option<crate::model::BodyCounts>,
}

/// Counts of rejected input messages, with the last reason (each names what was wrong).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RejectedInputs {
    /// `/joint_states` messages (mismatched array lengths, empty or duplicate names).
    pub joint_states: u64,
    /// `/tf` and `/tf_static` transforms (NaN, unnormalised quaternion, a loop, a second
    /// parent, a static/dynamic conflict, data older than the cache).
    pub tf: u64,
    /// The last rejection's message (diagnostics `last_rejected_input`).
    pub last: String,
}

/// The kind of an input message, for [`NodeCore::input_rejected`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    /// `/joint_states`.
    JointStates,
    /// `/tf` or `/tf_static`.
    Tf,
}

/// How a tick's inputs were judged: which branch of the supervisor they took. With
/// the recorded values this is all [`NodeCore::tick_recorded`] needs to replay a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputStatus {
    /// Not looked at: not running, or the run timed out before.
    NotUsed,
    /// The chain's joint states were missing, stale or not finite.
    JointsUnavailable,
    /// The goal was not seen yet (within its hold timeout): zero, wait.
    GoalWaiting,
    /// The goal was lost beyond its hold timeout: the run fails.
    GoalLost,
    /// Forward kinematics failed on the joint positions.
    KinematicsFailed,
    /// Joint positions, goal and end effector went to the controller.
    Used,
    /// No goal tracked (the run ended or was stopped) and the robot was still moving:
    /// the joint positions went to the controller's braking tick.
    Braking,
    /// A scene obstacle could not be placed in the base frame (its tf frame unknown,
    /// not connected or stale): a fault, zero command.
    ObstaclesUnavailable,
    /// No goal run: a fresh `~delta_twist_cmds` twist went to the controller.
    Jogging,
    /// The twist's frame could not be related to the base frame: a fault, zero.
    JogUnavailable,
}

impl InputStatus {
    /// snake_case name (diagnostics `input_status`).
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::NotUsed => "not_used",
            Self::JointsUnavailable => "joints_unavailable",
            Self::GoalWaiting => "goal_waiting",
            Self::GoalLost => "goal_lost",
            Self::KinematicsFailed => "kinematics_failed",
            Self::Used => "used",
            Self::Braking => "braking",
            Self::ObstaclesUnavailable => "obstacles_unavailable",
            Self::Jogging => "jogging",
            Self::JogUnavailable => "jog_unavailable",
        }
    }

    /// The status named `text` (the inverse of [`Self::as_str`]).
    #[must_use]
    pub fn parse(text: &str) -> Option<Self> {
        [
            Self::NotUsed,
            Self::JointsUnavailable,
            Self::GoalWaiting,
            Self::GoalLost,
            Self::KinematicsFailed,
            Self::Used,
            Self::Braking,
            Self::ObstaclesUnavailable,
            Self::Jogging,
            Self::JogUnavailable,
        ]
        .into_iter()
        .find(|s| s.as_str() == text)
    }
}

/// One tick's inputs as the live node recorded them on `~diagnostics`: what
/// [`NodeCore::tick_recorded`] feeds to the supervisor and the controller instead of
/// looking them up in a joint-state cache and a tf buffer.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedInputs {
    /// The branch the live tick took.
    pub status: InputStatus,
    /// The live tick's `input_reason` (for the error branches).
    pub reason: String,
    /// Joint positions (chain order, rad); used when `status` is `Used`, `GoalWaiting`,
    /// `GoalLost` or `Braking` (and for a braking tick after any of them).
    pub q: Vec<f64>,
    /// The goal (base frame) for `Used`.
    pub goal: Option<ResolvedGoal>,
    /// The end-effector pose (base frame) when it came from the marker, else `None`
    /// (forward kinematics on `q`).
    pub end_effector_override: Option<Isometry3<f64>>,
    /// The scene obstacles (base frame) the live controller avoided; `None` for a
    /// recording without the key (no scene then).
    pub obstacles: Option<Vec<Obstacle>>,
    /// The jogged twist (base frame) for `Jogging`.
    pub jog_twist: Option<[f64; 6]>,
    /// The passive joints' positions the live tick used (see [`TickReport::passive_q`]);
    /// `None` for a recording without them (each joint at its default then).
    pub passive_q: Option<Vec<f64>>,
}

/// The node's decision logic and controller.
#[derive(Debug)]
pub struct NodeCore {
    settings: NodeSettings,
    controller: Controller,
    chain: Chain,
    ws: ChainWorkspace,
    joint_names: Vec<String>,
    supervisor: Supervisor,
    goal: GoalTracker,
    ee_marker: EeMarkerCorrection,
    pose_goal: Option<PoseGoal>,
    q: Vec<f64>,
    /// Whether `q` holds fresh joint positions this tick (usable for braking).
    q_fresh: bool,
    /// The command published last, in the controller's decision order.
    v_published: Vec<f64>,
    events_in: Vec<(String, Stamp)>,
    /// The scene (parameter and topic obstacles, each in its tf frame).
    scene: SceneObstacles,
    /// The scene generation the controller's obstacle list was built from.
    placed_generation: u64,
    /// The scene could not be placed this tick (the reason), checked before the goal.
    placement_error: Option<String>,
    /// The latest `~delta_twist_cmds` command.
    jog: JogInput,
    /// The head controller (`~gaze_enabled`).
    gaze: Option<super::gaze::Gaze>,
    /// The commanded positions of a position output (`~joint_command`).
    positions: Option<PositionOutput>,
    /// The passive joints' names, whether each is a mimic (not read), and their
    /// defaults (see [`TickReport::passive_q`]).
    passive_names: Vec<String>,
    passive_mimic: Vec<bool>,
    passive_defaults: Vec<f64>,
    report: TickReport,
}

/// `dst = src`, reusing `dst`'s allocations when the scene kept its size (every tick
/// but those where it changed).
fn copy_obstacles(dst: &mut Vec<Obstacle>, src: &[Obstacle]) {
    if dst.len() == src.len() {
        dst.clone_from_slice(src);
    } else {
        dst.clear();
        dst.extend_from_slice(src);
    }
}

impl NodeCore {
    /// Builds the controller for `chain` with `params` (validated) and the node logic
    /// with `settings`; starts idle (or running at `now` with `autostart`).
    ///
    /// # Errors
    /// The controller's validation error.
    pub fn new(
        chain: Chain,
        params: ControlParams,
        settings: NodeSettings,
        now: Stamp,
    ) -> Result<Self, crate::control::ControlError> {
        Self::build(chain, params, settings, now, None)
    }

    /// As [`Self::new`], with collision geometry already built (`None`: none), e.g. the
    /// simulator's, which builds it once for many trials.
    ///
    /// # Errors
    /// The controller's validation error.
    pub fn with_collision_model(
        chain: Chain,
        params: ControlParams,
        settings: NodeSettings,
        now: Stamp,
        collision: Option<crate::model::CollisionModel>,
    ) -> Result<Self, crate::control::ControlError> {
        Self::build(chain, params, settings, now, collision)
    }

    /// As [`Self::new`], with the robot's collision geometry from `model` (the URDF
    /// `chain` came from) and the collision settings of `~robot_config`: with
    /// `self_collision` the controller keeps the arm out of the robot's own body.
    /// Without `<collision>` elements in the URDF (or with `self_collision: false`) it
    /// is [`Self::new`].
    ///
    /// # Errors
    /// The controller's validation error, the collision geometry's (named), or — in
    /// `arm_base` mode — a `base_kind` that contradicts the robot config's `base`.
    pub fn with_robot_model(
        model: &crate::model::RobotModel,
        chain: Chain,
        mut params: ControlParams,
        settings: NodeSettings,
        now: Stamp,
    ) -> Result<Self, crate::control::ControlError> {
        // Without the robot config's disabled pairs, links that always touch (e.g. a
        // wrist and its gripper) would block the arm: self-collision needs them (as
        // MoveIt needs an SRDF).
        if settings.robot_config.is_none() {
            params.self_collision = false;
        }
        // The geometry is needed for self-collision and for scene obstacles alike
        // (with `self_collision: false` only the robot-obstacle pairs are checked).
        let collision = {
            let options = match &settings.robot_config {
                Some(path) => {
                    let config = crate::model::RobotConfig::from_file(path).map_err(|e| {
                        crate::control::ControlError::invalid("robot_config", e.to_string())
                    })?;
                    // A base driven as another kind than the robot's does not move as
                    // commanded (a differential base asked to strafe stands still).
                    params.check_robot_base(config.base, std::path::Path::new(path))?;
                    config.collision_options().map_err(|e| {
                        crate::control::ControlError::invalid("robot_config", e.to_string())
                    })?
                }
                None => crate::model::CollisionOptions::default(),
            };
            let collision =
                crate::model::CollisionModel::new(model, &chain, &options).map_err(|e| {
                    crate::control::ControlError::invalid("collision geometry", e.to_string())
                })?;
            (!collision.bodies().is_empty()).then_some(collision)
        };
        let gaze = if settings.gaze.enabled {
            let gaze =
                super::gaze::Gaze::new(model, &params.base_frame, &settings.gaze).map_err(|e| {
                    let key = match e {
                        super::gaze::GazeError::NotOnChain { .. }
                        | super::gaze::GazeError::HeadJointCount(_) => "head_joints",
                        _ => "gaze_camera_frame",
                    };
                    crate::control::ControlError::invalid(key, e.to_string())
                })?;
            Some(gaze)
        } else {
            None
        };
        let mut core = Self::build(chain, params, settings, now, collision)?;
        core.gaze = gaze;
        Ok(core)
    }

    fn build(
        chain: Chain,
        mut params: ControlParams,
        settings: NodeSettings,
        now: Stamp,
        collision: Option<crate::model::CollisionModel>,
    ) -> Result<Self, crate::control::ControlError> {
        if params.mode == crate::control::Mode::Arm {
            params.base_kind = crate::model::BaseKind::None;
        }
        let positions = if settings.joint_command.is_position() {
            let output = PositionOutput::new(
                &chain,
                settings.joint_command,
                &settings.position_reseed_threshold,
                params.dt(),
            )
            .map_err(|e| {
                crate::control::ControlError::invalid("position_reseed_threshold", e.to_string())
            })?;
            Some(output)
        } else {
            None
        };
        let supervisor = Supervisor::new(params.timeout, settings.error_timeout)
            .following(settings.follow)
            .success_hold(settings.success_hold_time)
            .success_at_rest(settings.success_at_rest);
        let goal = GoalTracker::new(
            &params.base_frame,
            &settings.goal_frame,
            settings.goal_offset,
            &settings.fixed_frame,
            settings.goal_hold_timeout,
        )
        .with_filter(settings.goal_filter);
        let ee_marker = EeMarkerCorrection::new(
            &params.base_frame,
            &settings.ee_marker_frame,
            settings.ee_marker_offset,
        )
        .with_filter_time(settings.ee_marker_filter_time);
        let controller = match collision {
            Some(model) => Controller::with_collision_model(chain.clone(), params, model)?,
            None => Controller::new(chain.clone(), params)?,
        };
        let scene = SceneObstacles::new(
            &settings.static_obstacles,
            crate::servo::saturating_duration(settings.obstacle_tf_timeout),
        )
        .map_err(|e| crate::control::ControlError::invalid("static_obstacles", e.to_string()))?;
        if !scene.is_empty() && controller.collision_model().is_none() {
            return Err(crate::control::ControlError::invalid(
                "static_obstacles",
                "the robot model has no collision geometry (URDF <collision> elements) to \
                 keep away from them"
                    .to_owned(),
            ));
        }
        let n = chain.dof();
        let nv = controller.decision_dof();
        let joint_names = chain.joint_names().map(str::to_owned).collect();
        let passive = controller.passive_joints();
        let passive_names = passive.iter().map(|j| j.name().to_owned()).collect();
        let passive_mimic = passive.iter().map(|j| j.mimic().is_some()).collect();
        let passive_defaults: Vec<f64> = passive
            .iter()
            .map(crate::model::PassiveJoint::default_position)
            .collect();
        let collision_bodies = controller.collision_model().map(|m| m.summary().counts);
        let mut core = Self {
            ws: ChainWorkspace::new(&chain),
            chain,
            controller,
            joint_names,
            supervisor,
            goal,
            ee_marker,
            pose_goal: None,
            q: vec![0.0; n],
            q_fresh: false,
            v_published: vec![0.0; nv],
            events_in: Vec::new(),
            scene,
            placed_generation: 0,
            placement_error: None,
            jog: JogInput::default(),
            gaze: None,
            positions,
            passive_names,
            passive_mimic,
            report: TickReport {
                now,
                phase: Phase::Idle,
                command: CommandKind::Nothing,
                joint_velocities: vec![0.0; n],
                base_velocity: [0.0; 3],
                position_command: PositionCommand::Nothing,
                joint_positions: Vec::with_capacity(n),
                q_measured: Vec::with_capacity(n),
                position_lag: 0.0,
                position_reseeds: 0,
                event: None,
                reason: String::new(),
                q: None,
                joint_stamps: None,
                goal: None,
                end_effector: None,
                ee_marker_stamp: None,
                ee_marker_spread: None,
                controller: None,
                input_status: InputStatus::NotUsed,
                input_reason: String::new(),
                end_effector_from_marker: false,
                events_in: Vec::new(),
                obstacles: Vec::new(),
                obstacles_rejected: 0,
                obstacles_last_error: String::new(),
                closest_pair: String::new(),
                rejected: RejectedInputs::default(),
                time_jumps: 0,
                last_time_jump: 0.0,
                jog_twist: None,
                jog_scaled: false,
                jog_rejected: 0,
                jog_limited_by: String::new(),
                head_command: Vec::new(),
                passive_q: passive_defaults.clone(),
                passive_joints_unknown: 0,
                collision_bodies,
            },
            passive_defaults,
            settings,
        };
        if core.settings.autostart {
            core.start(now);
        }
        Ok(core)
    }

    /// The chain's joint names (chain order): the arm command topics.
    #[must_use]
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// The node settings.
    #[must_use]
    pub fn settings(&self) -> &NodeSettings {
        &self.settings
    }

    /// The controller parameters.
    #[must_use]
    pub fn params(&self) -> &ControlParams {
        self.controller.params()
    }

    /// The current phase.
    #[must_use]
    pub fn phase(&self) -> Phase {
        self.supervisor.phase()
    }

    /// Whether the current (or last) run has reached its goal (with `follow`, the run
    /// goes on after that).
    #[must_use]
    pub fn reached(&self) -> bool {
        self.supervisor.reached()
    }

    /// The last tick's report.
    #[must_use]
    pub fn report(&self) -> &TickReport {
        &self.report
    }

    /// Why the last run failed (`None` while running, after a success or a stop).
    #[must_use]
    pub fn run_failure(&self) -> Option<super::supervisor::RunFailure> {
        self.supervisor.failure()
    }

    /// The controller, for checks and benchmarks that look into its solves after a tick
    /// (e.g. the solver agreement test); what they change is not the node's business.
    pub fn controller_mut(&mut self) -> &mut Controller {
        &mut self.controller
    }

    /// The scene (parameter and topic obstacles).
    #[must_use]
    pub fn scene(&self) -> &SceneObstacles {
        &self.scene
    }

    /// The controller's collision model, if the robot has collision geometry.
    #[must_use]
    pub fn collision_model(&self) -> Option<&crate::model::CollisionModel> {
        self.controller.collision_model()
    }

    /// Whether the controller avoids collisions (the robot model has collision
    /// geometry): scene obstacles need it.
    #[must_use]
    pub fn avoids_collisions(&self) -> bool {
        self.controller.collision_model().is_some()
    }

    /// One message's worth of `~obstacles` updates received at `now`, with the
    /// markers the adapter could not read (`errors`, each naming its marker): both
    /// counted in the report (`obstacles_rejected`). Without collision geometry every
    /// addition is rejected.
    pub fn update_obstacles(
        &mut self,
        updates: impl IntoIterator<Item = ObstacleUpdate>,
        errors: impl IntoIterator<Item = String>,
        now: Stamp,
    ) {
        let mut rejected = Vec::new();
        rejected.extend(errors);
        for update in updates {
            let result = match &update {
                ObstacleUpdate::Add { name, .. } if !self.avoids_collisions() => Err(format!(
                    "marker '{name}': the robot model has no collision geometry (URDF \
                     <collision> elements): scene obstacles are not avoided"
                )),
                _ => self.scene.apply(update, now),
            };
            if let Err(e) = result {
                rejected.push(e);
            }
        }
        if let Some(last) = rejected.last() {
            self.report.obstacles_last_error.clone_from(last);
        }
        self.report.obstacles_rejected += rejected.len() as u64;
    }

    /// A `~delta_twist_cmds` command; a non-finite twist is rejected and counted
    /// (`Err` says why) and never commanded.
    ///
    /// # Errors
    /// The rejection's reason.
    pub fn receive_twist(&mut self, command: JogCommand) -> Result<(), String> {
        let result = self.jog.receive(command);
        self.report.jog_rejected = self.jog.rejected;
        result
    }

    /// An input message the adapter rejected (`reason` names what was wrong): counted
    /// in the report's [`TickReport::rejected`].
    pub fn input_rejected(&mut self, kind: InputKind, reason: &str) {
        let r = &mut self.report.rejected;
        match kind {
            InputKind::JointStates => r.joint_states += 1,
            InputKind::Tf => r.tf += 1,
        }
        r.last.clear();
        r.last.push_str(reason);
    }

    /// The clock went back from `old_now` to `new_now` (`rosbag play --loop`, a
    /// simulator restart, a wall clock stepped back). The caller has cleared the tf
    /// buffer and the joint-state cache; here the held goal, the end-effector marker
    /// history and the last command are forgotten and the run's clock re-based, so the
    /// commands are zero until fresh inputs arrive and then the run goes on.
    pub fn time_jumped(&mut self, old_now: Stamp, new_now: Stamp) {
        self.goal.reset();
        self.ee_marker.reset();
        self.jog.clear();
        self.supervisor.rebase(old_now, new_now);
        self.controller.reset_motion();
        self.v_published.iter_mut().for_each(|v| *v = 0.0);
        if let Some(positions) = self.positions.as_mut() {
            positions.reset();
        }
        self.report.time_jumps += 1;
        self.report.last_time_jump = old_now
            .checked_since(new_now)
            .unwrap_or_default()
            .as_secs_f64();
    }

    /// The zero command to publish at shutdown (SIGINT/SIGTERM, the master lost), in
    /// the report's command fields: `command` zero, zero velocities, and for a position
    /// output the stop of a zero tick (see [`super::position_output`]). The report's
    /// other fields keep the last tick's values.
    pub fn shutdown_command(&mut self) -> &TickReport {
        let r = &mut self.report;
        r.command = CommandKind::Zero;
        r.joint_velocities.iter_mut().for_each(|v| *v = 0.0);
        r.base_velocity = [0.0; 3];
        r.position_command = match self.positions.as_mut() {
            Some(positions) => positions.stop(&mut r.joint_positions),
            None => {
                r.joint_positions.clear();
                PositionCommand::Nothing
            }
        };
        &self.report
    }

    /// Places the scene in the base frame for this tick's controller.
    fn place_obstacles(&mut self, now: Stamp, tf: &TfBuffer) {
        self.placement_error = None;
        self.scene.expire(now);
        let base_frame = self.controller.params().base_frame.clone();
        let (scene, generation) = (&self.scene, &mut self.placed_generation);
        if let Some(out) = self.controller.obstacles_mut() {
            if let Err(e) = scene.place_into(&base_frame, tf, now, out, generation) {
                self.placement_error = Some(e.to_string());
            }
        }
    }

    fn start(&mut self, now: Stamp) {
        self.supervisor.start(now);
        self.goal.reset();
    }

    /// A `~goal_pose` message: used instead of the goal frame until the run ends or
    /// `e_stop`.
    pub fn set_pose_goal(&mut self, goal: PoseGoal) {
        self.pose_goal = Some(goal);
    }

    /// An `~event_in` text. `e_stop` returns `Some(e_stopped)`: publish the event at once
    /// and tick (the robot brakes to rest within its acceleration limits).
    ///
    /// # Errors
    /// [`UnknownEvent`].
    pub fn handle_event(
        &mut self,
        text: &str,
        now: Stamp,
    ) -> Result<Option<EventOut>, UnknownEvent> {
        self.events_in.push((text.to_owned(), now));
        let event = self.supervisor.handle_event(text, now)?;
        // A goal run takes precedence over jogging and e_stop stops both: either way
        // jogging resumes only with a new twist.
        self.jog.clear();
        match self.supervisor.phase() {
            Phase::Running => self.goal.reset(),
            Phase::Stopped => self.pose_goal = None,
            _ => {}
        }
        Ok(event)
    }

    fn begin_tick(&mut self, now: Stamp) {
        let r = &mut self.report;
        r.now = now;
        r.event = None;
        r.reason.clear();
        r.q = None;
        r.joint_stamps = None;
        r.goal = None;
        r.end_effector = None;
        r.controller = None;
        r.ee_marker_stamp = None;
        r.ee_marker_spread = None;
        r.input_status = InputStatus::NotUsed;
        r.input_reason.clear();
        r.end_effector_from_marker = false;
        r.events_in.clear();
        r.events_in.append(&mut self.events_in);
        r.jog_twist = None;
        r.jog_scaled = false;
        r.jog_limited_by.clear();
        r.head_command.clear();
        r.joint_velocities.iter_mut().for_each(|v| *v = 0.0);
        r.base_velocity = [0.0; 3];
        r.position_command = PositionCommand::Nothing;
        r.joint_positions.clear();
        r.q_measured.clear();
        r.position_lag = 0.0;
        self.q_fresh = false;
    }

    /// One tick at `now`.
    pub fn tick(&mut self, now: Stamp, joints: &JointStateCache, tf: &TfBuffer) -> &TickReport {
        self.begin_tick(now);

        // Joint positions (always recorded for the marker history when fresh).
        let max_age = crate::servo::saturating_duration(self.settings.joint_state_timeout);
        let joint_result = joints.positions_into(&self.joint_names, now, max_age, &mut self.q);
        let stamps = self
            .joint_names
            .iter()
            .filter_map(|name| joints.get(name).map(|s| s.stamp))
            .fold(None, |acc: Option<(Stamp, Stamp)>, s| {
                Some(acc.map_or((s, s), |(lo, hi)| (lo.min(s), hi.max(s))))
            });
        self.report.joint_stamps = stamps;
        self.q_fresh = joint_result.is_ok();
        if joint_result.is_ok() {
            if let Some((_, newest)) = stamps {
                self.ee_marker.record_joints(newest, &self.q);
            }
            // A position output: the controller runs on the commanded positions while
            // the measured ones are within the re-seed thresholds of them.
            if let Some(positions) = self.positions.as_mut() {
                self.report.q_measured.extend_from_slice(&self.q);
                positions.observe(&mut self.q);
                self.report.position_lag = positions.lag();
                self.report.position_reseeds = positions.reseeds();
            }
        }

        self.place_passive_joints(joints);
        self.place_obstacles(now, tf);
        let decision = match self.supervisor.check_running(now) {
            Some(decision) if self.jogging(now, &decision) => {
                self.decide_jog(now, tf, joint_result.map_err(|e| e.to_string()))
            }
            Some(decision) => {
                if let Some(reason) = self.placement_error.clone() {
                    self.input_failed(InputStatus::ObstaclesUnavailable, reason);
                }
                decision
            }
            None => self.decide(now, tf, joint_result.map_err(|e| e.to_string())),
        };
        self.aim_head(joints);
        self.finish_tick(decision)
    }

    /// The passive joints' positions from `joints` by name (see
    /// [`TickReport::passive_q`]): the newest finite position whatever its age, else the
    /// default (counted in [`TickReport::passive_joints_unknown`]).
    fn place_passive_joints(&mut self, joints: &JointStateCache) {
        let r = &mut self.report;
        r.passive_joints_unknown = 0;
        for (((q, name), mimic), default) in r
            .passive_q
            .iter_mut()
            .zip(&self.passive_names)
            .zip(&self.passive_mimic)
            .zip(&self.passive_defaults)
        {
            match joints.get(name).map(|s| s.position) {
                Some(p) if p.is_finite() => *q = p,
                _ => {
                    *q = *default;
                    r.passive_joints_unknown += usize::from(!mimic);
                }
            }
        }
        // Finite by construction: the length is the controller's own.
        let _ = self.controller.set_passive_positions(&r.passive_q);
    }

    /// The head controller, if any (`~gaze_enabled`).
    #[must_use]
    pub fn gaze(&self) -> Option<&super::gaze::Gaze> {
        self.gaze.as_ref()
    }

    /// Installs the head controller (what [`Self::with_robot_model`] does with
    /// `~gaze_enabled`; the simulator passes its own head chain). `None` removes it.
    pub fn set_gaze(&mut self, gaze: Option<super::gaze::Gaze>) {
        self.gaze = gaze;
    }

    /// The gaze's head command for this tick (see [`super::gaze`]): while a run is
    /// running, at the goal in use (held through occlusion), or at the midpoint of the
    /// goal and the end effector when its marker corrects FK.
    fn aim_head(&mut self, joints: &JointStateCache) {
        let Some(gaze) = self.gaze.as_mut() else {
            return;
        };
        if self.supervisor.phase() != Phase::Running {
            gaze.reset();
            return;
        }
        let r = &mut self.report;
        let goal = r.goal.as_ref().map(|g| g.base_t_goal.translation.vector);
        let target = match (goal, &r.end_effector) {
            (Some(goal), Some(ee)) if self.settings.ee_source == EeSourceSetting::Marker => {
                Some(0.5 * (goal + ee.translation.vector))
            }
            (goal, _) => goal,
        };
        let measured = |name: &str| joints.get(name).map(|s| s.position);
        let dt = self.controller.params().dt();
        if let Some(command) = gaze.update(target.as_ref(), measured, dt) {
            r.head_command.extend_from_slice(command);
        }
    }

    /// One tick at `now` on inputs recorded by a live node (its `~diagnostics`),
    /// instead of looking them up: the same supervisor, the same controller, so the
    /// same sequence of recorded ticks gives the same commands (offline exact replay).
    /// A recorded tick that did not use its inputs while this core is running counts
    /// as an input error (the replay has diverged from the recording).
    pub fn tick_recorded(&mut self, now: Stamp, inputs: &RecordedInputs) -> &TickReport {
        self.begin_tick(now);
        self.placement_error = None;
        let r = &mut self.report;
        match &inputs.passive_q {
            Some(q) if q.len() == r.passive_q.len() => r.passive_q.copy_from_slice(q),
            _ => r.passive_q.copy_from_slice(&self.passive_defaults),
        }
        r.passive_joints_unknown = 0;
        if self.controller.set_passive_positions(&r.passive_q).is_err() {
            r.passive_q.copy_from_slice(&self.passive_defaults);
            let _ = self.controller.set_passive_positions(&r.passive_q);
        }
        if let Some(recorded) = &inputs.obstacles {
            match self.controller.obstacles_mut() {
                Some(obstacles) => obstacles.clone_from(recorded),
                None if !recorded.is_empty() => {
                    self.placement_error = Some(format!(
                        "replay: the recording avoided {} obstacles, the replay's robot model \
                         has no collision geometry",
                        recorded.len()
                    ));
                }
                None => {}
            }
        }
        let decision = match self.supervisor.check_running(now) {
            Some(_)
                if inputs.status == InputStatus::Jogging
                    && inputs.q.len() == self.q.len()
                    && inputs.jog_twist.is_some() =>
            {
                self.q.copy_from_slice(&inputs.q);
                self.q_fresh = true;
                self.report.q = Some(self.q.clone());
                let twist = inputs.jog_twist.unwrap_or([0.0; 6]);
                self.run_jog(twist, false)
            }
            Some(decision) => {
                if inputs.status == InputStatus::Braking && inputs.q.len() == self.q.len() {
                    self.q.copy_from_slice(&inputs.q);
                    self.q_fresh = true;
                }
                decision
            }
            None => self.decide_recorded(now, inputs),
        };
        self.finish_tick(decision)
    }

    fn finish_tick(&mut self, decision: super::supervisor::Decision) -> &TickReport {
        self.report.phase = self.supervisor.phase();
        self.report.command = decision.command;
        self.report.event = decision.event;
        self.report.reason = decision.reason;
        self.brake_or_zero();
        let r = &mut self.report;
        if r.command == CommandKind::Move {
            if let Some(out) = &r.controller {
                r.joint_velocities.copy_from_slice(&out.joint_velocities);
                r.base_velocity = out.base_velocity;
            }
            let finite = r
                .joint_velocities
                .iter()
                .chain(&r.base_velocity)
                .all(|v| v.is_finite());
            if !finite {
                r.command = CommandKind::Zero;
                r.joint_velocities.iter_mut().for_each(|v| *v = 0.0);
                r.base_velocity = [0.0; 3];
                r.reason = "non-finite command suppressed".into();
            }
        }
        if let Some(positions) = self.positions.as_mut() {
            r.position_command = positions.command(
                r.command,
                &self.q,
                &r.joint_velocities,
                self.q_fresh,
                &mut r.joint_positions,
            );
        }
        if matches!(r.phase, Phase::Succeeded | Phase::Failed) {
            self.pose_goal = None;
        }
        if r.controller.is_none() {
            r.obstacles.clear();
        }
        r.closest_pair.clear();
        if let Some((a, b)) = r
            .controller
            .as_ref()
            .and_then(|o| o.closest_pair)
            .and_then(|pair| self.controller.pair_names(pair))
        {
            r.closest_pair.push_str(a);
            r.closest_pair.push('|');
            r.closest_pair.push_str(b);
        }
        // What the next tick's acceleration rows start from.
        if r.command == CommandKind::Zero {
            self.controller.reset_motion();
        }
        if r.command != CommandKind::Nothing {
            self.v_published
                .copy_from_slice(self.controller.previous_command());
        }
        &self.report
    }

    /// A zero (or no) command while the robot still moves: a fault (stale or invalid
    /// inputs, a failed solve) zeroes it at once; anything else — the goal reached, the
    /// run stopped, timed out or its goal lost — brakes to rest within the acceleration
    /// limits over the next ticks, every safety row active.
    fn brake_or_zero(&mut self) {
        let moving = self.v_published.iter().any(|v| *v != 0.0);
        let r = &mut self.report;
        if r.command == CommandKind::Move || !moving {
            return;
        }
        let fault = matches!(
            r.input_status,
            InputStatus::JointsUnavailable
                | InputStatus::KinematicsFailed
                | InputStatus::ObstaclesUnavailable
                | InputStatus::JogUnavailable
        ) || r.controller.as_ref().is_some_and(|o| !o.status.is_ok());
        if fault || !self.q_fresh {
            // Stale joints are a fault too: zero at once.
            r.command = CommandKind::Zero;
            return;
        }
        self.controller.set_previous_command(&self.v_published);
        let out = self.controller.tick_stop(&self.q);
        if !out.status.is_ok() {
            r.command = CommandKind::Zero;
            r.controller = Some(out.clone());
            return;
        }
        r.command = if out.at_rest {
            CommandKind::Zero
        } else {
            CommandKind::Move
        };
        r.controller = Some(out.clone());
        copy_obstacles(&mut r.obstacles, self.controller.obstacles());
        if r.input_status == InputStatus::NotUsed {
            r.input_status = InputStatus::Braking;
            r.q = Some(self.q.clone());
        }
        if r.reason.is_empty() {
            r.reason = "braking to rest".into();
        }
    }

    /// Whether this tick jogs: no goal run (the supervisor publishes nothing) and a
    /// fresh twist.
    fn jogging(&self, now: Stamp, decision: &super::supervisor::Decision) -> bool {
        self.settings.jog.enabled
            && decision.command == CommandKind::Nothing
            && decision.event.is_none()
            && self.supervisor.phase() != Phase::Running
            && self
                .jog
                .fresh(
                    now,
                    crate::servo::saturating_duration(self.settings.jog.timeout),
                )
                .is_some()
    }

    /// A jogging tick on the live inputs: the twist in the base frame, then
    /// [`Self::run_jog`]. Input faults zero the command at once.
    fn decide_jog(
        &mut self,
        now: Stamp,
        tf: &TfBuffer,
        joints: Result<(), String>,
    ) -> super::supervisor::Decision {
        use super::supervisor::Decision;
        if let Err(reason) = joints {
            let reason = self.input_failed(InputStatus::JointsUnavailable, reason);
            return Decision::jog(CommandKind::Zero, reason);
        }
        self.report.q = Some(self.q.clone());
        if let Some(reason) = self.placement_error.clone() {
            let reason = self.input_failed(InputStatus::ObstaclesUnavailable, reason);
            return Decision::jog(CommandKind::Zero, reason);
        }
        let ee = match compute_forward_kinematics(&self.chain, &mut self.ws, &self.q) {
            Ok(p) => to_isometry(p),
            Err(e) => {
                let reason = self.input_failed(InputStatus::KinematicsFailed, e.to_string());
                return Decision::jog(CommandKind::Zero, reason);
            }
        };
        let Some(command) = self
            .jog
            .fresh(
                now,
                crate::servo::saturating_duration(self.settings.jog.timeout),
            )
            .cloned()
        else {
            return Decision::jog(CommandKind::Nothing, "");
        };
        let base_frame = self.controller.params().base_frame.clone();
        let ee_frame = self.controller.params().ee_frame.clone();
        match super::jog::resolve(
            &command,
            &self.settings.jog,
            &base_frame,
            (&ee_frame, &ee.rotation),
            tf,
        ) {
            Ok(resolved) => {
                self.report.end_effector = Some(ee);
                self.run_jog(resolved.twist, resolved.scaled)
            }
            Err(e) => {
                let reason = self.input_failed(InputStatus::JogUnavailable, e.to_string());
                Decision::jog(CommandKind::Zero, reason)
            }
        }
    }

    /// The controller's velocity-target tick toward `twist` (base frame), and what
    /// limited it.
    fn run_jog(&mut self, twist: [f64; 6], scaled: bool) -> super::supervisor::Decision {
        use super::supervisor::Decision;
        self.report.input_status = InputStatus::Jogging;
        self.report.jog_twist = Some(twist);
        self.report.jog_scaled = scaled;
        let out = self.controller.tick_twist(&self.q, &twist);
        let status = out.status;
        self.report.controller = Some(out.clone());
        copy_obstacles(&mut self.report.obstacles, self.controller.obstacles());
        if !status.is_ok() {
            return Decision::jog(CommandKind::Zero, format!("solver: {}", status.as_str()));
        }
        self.report.jog_limited_by = self.jog_limit(&twist);
        Decision::jog(CommandKind::Move, "")
    }

    /// What kept the end effector from `twist` (see [`TickReport::jog_limited_by`]):
    /// the achieved linear velocity `J_ext·v` more than 5 % (or 0.1 mm/s) off the
    /// command.
    fn jog_limit(&self, twist: &[f64; 6]) -> String {
        let v = self.controller.previous_command();
        let j = self.controller.extended_jacobian();
        let mut err2 = 0.0;
        let mut cmd2 = 0.0;
        for row in 0..3 {
            let achieved: f64 = (0..v.len()).map(|c| j[(row, c)] * v[c]).sum();
            err2 += (achieved - twist[row]).powi(2);
            cmd2 += twist[row].powi(2);
        }
        if err2.sqrt() <= 0.05 * cmd2.sqrt() + 1e-4 {
            return String::new();
        }
        let out = self.report.controller.as_ref();
        if let Some((a, b)) = out
            .and_then(|o| o.limiting_pair)
            .and_then(|p| self.controller.pair_names(p))
        {
            return format!("collision {a}|{b}");
        }
        let p = self.controller.params();
        let n = self.chain.dof();
        for (i, (lo, hi)) in self
            .controller
            .velocity_bounds()
            .into_iter()
            .enumerate()
            .take(n)
        {
            let at_hi = (v[i] - hi).abs() < 1e-6 && hi < p.joint_velocity_max[i] - 1e-9;
            let at_lo = (v[i] - lo).abs() < 1e-6 && lo > p.joint_velocity_min[i] + 1e-9;
            if at_hi || at_lo {
                return format!("joint_limit {}", self.joint_names[i]);
            }
        }
        let accel = self
            .controller
            .acceleration_bounds()
            .into_iter()
            .enumerate()
            .any(|(i, b)| {
                b.is_some_and(|(l, u)| (v[i] - u).abs() < 1e-6 || (v[i] - l).abs() < 1e-6)
            });
        if accel {
            return "acceleration".into();
        }
        "other".into()
    }

    /// Records why the inputs were unusable; returns the reason for the supervisor.
    fn input_failed(&mut self, status: InputStatus, reason: String) -> String {
        self.report.input_status = status;
        self.report.input_reason.clone_from(&reason);
        reason
    }

    fn decide_recorded(
        &mut self,
        now: Stamp,
        inputs: &RecordedInputs,
    ) -> super::supervisor::Decision {
        let reason = inputs.reason.clone();
        match inputs.status {
            InputStatus::NotUsed => {
                let reason = self.input_failed(
                    InputStatus::JointsUnavailable,
                    "replay: the recorded tick did not use its inputs".into(),
                );
                return self.supervisor.input_error(now, reason);
            }
            InputStatus::JointsUnavailable | InputStatus::ObstaclesUnavailable => {
                let reason = self.input_failed(inputs.status, reason);
                return self.supervisor.input_error(now, reason);
            }
            _ => {}
        }
        if let Some(reason) = self.placement_error.clone() {
            let reason = self.input_failed(InputStatus::ObstaclesUnavailable, reason);
            return self.supervisor.input_error(now, reason);
        }
        if inputs.q.len() != self.q.len() {
            let reason = self.input_failed(
                InputStatus::JointsUnavailable,
                format!(
                    "replay: {} recorded joint positions for a chain of {}",
                    inputs.q.len(),
                    self.q.len()
                ),
            );
            return self.supervisor.input_error(now, reason);
        }
        self.q.copy_from_slice(&inputs.q);
        self.q_fresh = true;
        self.report.q = Some(self.q.clone());
        match (inputs.status, inputs.goal) {
            (InputStatus::GoalWaiting, _) => {
                let reason = self.input_failed(inputs.status, reason);
                self.supervisor.wait(reason)
            }
            (InputStatus::GoalLost, _) => {
                let reason = self.input_failed(inputs.status, reason);
                self.supervisor.goal_lost(reason)
            }
            (InputStatus::KinematicsFailed, _) => {
                let reason = self.input_failed(inputs.status, reason);
                self.supervisor.input_error(now, reason)
            }
            (_, None) => {
                let reason = self.input_failed(
                    InputStatus::GoalWaiting,
                    "replay: the recorded tick has no goal".into(),
                );
                self.supervisor.wait(reason)
            }
            (_, Some(goal)) => {
                self.report.goal = Some(goal);
                self.run_controller(now, goal, inputs.end_effector_override)
            }
        }
    }

    fn decide(
        &mut self,
        now: Stamp,
        tf: &TfBuffer,
        joints: Result<(), String>,
    ) -> super::supervisor::Decision {
        if let Err(reason) = joints {
            let reason = self.input_failed(InputStatus::JointsUnavailable, reason);
            return self.supervisor.input_error(now, reason);
        }
        self.report.q = Some(self.q.clone());
        if let Some(reason) = self.placement_error.clone() {
            let reason = self.input_failed(InputStatus::ObstaclesUnavailable, reason);
            return self.supervisor.input_error(now, reason);
        }
        let goal = match self.goal.resolve(
            tf,
            now,
            self.supervisor.run_started(),
            self.pose_goal.as_ref(),
        ) {
            Ok(goal) => goal,
            Err(GoalUnavailable::Waiting(reason)) => {
                let reason = self.input_failed(InputStatus::GoalWaiting, reason);
                return self.supervisor.wait(reason);
            }
            Err(GoalUnavailable::Lost(reason)) => {
                let reason = self.input_failed(InputStatus::GoalLost, reason);
                return self.supervisor.goal_lost(reason);
            }
        };
        self.report.goal = Some(goal);
        let ee_override = if self.settings.ee_source == EeSourceSetting::Marker {
            let fk_now = match compute_forward_kinematics(&self.chain, &mut self.ws, &self.q) {
                Ok(p) => to_isometry(p),
                Err(e) => {
                    let reason = self.input_failed(InputStatus::KinematicsFailed, e.to_string());
                    return self.supervisor.input_error(now, reason);
                }
            };
            let (chain, ws) = (&self.chain, &mut self.ws);
            self.ee_marker.update(tf, |q| {
                compute_forward_kinematics(chain, ws, q)
                    .ok()
                    .map(to_isometry)
            });
            self.report.ee_marker_stamp = self.ee_marker.last_detection();
            self.report.ee_marker_spread = self
                .ee_marker
                .last_detection()
                .map(|_| self.ee_marker.spread());
            self.ee_marker.end_effector(&fk_now)
        } else {
            None
        };
        self.run_controller(now, goal, ee_override)
    }

    /// Forward kinematics for the report (unless the marker gives the end effector),
    /// then the controller and the supervisor's verdict on its output.
    fn run_controller(
        &mut self,
        now: Stamp,
        goal: ResolvedGoal,
        ee_override: Option<Isometry3<f64>>,
    ) -> super::supervisor::Decision {
        let end_effector = match ee_override {
            Some(ee) => ee,
            None => match compute_forward_kinematics(&self.chain, &mut self.ws, &self.q) {
                Ok(p) => to_isometry(p),
                Err(e) => {
                    let reason = self.input_failed(InputStatus::KinematicsFailed, e.to_string());
                    return self.supervisor.input_error(now, reason);
                }
            },
        };
        self.report.end_effector = Some(end_effector);
        self.report.end_effector_from_marker = ee_override.is_some();
        self.report.input_status = InputStatus::Used;
        let out = self
            .controller
            .tick(&self.q, &goal.base_t_goal, ee_override.as_ref());
        let (within, settled) = (out.within_tolerance, out.rest_within_tolerance);
        let status = out.status;
        self.report.controller = Some(out.clone());
        copy_obstacles(&mut self.report.obstacles, self.controller.obstacles());
        if status.is_ok() {
            self.supervisor.solved(within, settled, now)
        } else {
            self.supervisor
                .input_error(now, format!("solver: {}", status.as_str()))
        }
    }
}

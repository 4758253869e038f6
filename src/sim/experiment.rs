//! Runs scenarios: draws the goals (seeded per trial, so results do not depend
//! on thread scheduling), runs the trials in parallel with rayon and summarises
//! them as the paper's table.

use std::collections::BTreeMap;
use std::path::PathBuf;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use super::camera::Camera;
use super::detector::{Detector, Miss, OccluderSet, Scene};
use super::error::SimError;
use super::faults::{Occlusion, PerceptionFaults};
use super::goal_sampling::{OrientationRule, sample_goal};
use super::scenario::{OrientationSpec, Scenario, paper_side_from_front};
use super::trial::{
    FailureCause, Faults, TrialResult, TrialSpec, detector_config, run_trial_with_collision,
};
use crate::control::{ControlConfig, ControlError, ControlParams, Mode};
use crate::kinematics::{
    ChainWorkspace, CollisionWorkspace, IkSettings, IkSolver, PairKind, compute_forward_kinematics,
    compute_joint_frames,
};
use crate::model::{
    BaseKind, Chain, CollisionModel, ModelError, Obstacle, RobotConfig, RobotModel,
};

/// What can stop an experiment before it runs.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// The robot config or its URDF.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The controller parameter file.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// A trial's set-up (start configuration) does not fit the chain.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A scenario name that does not exist.
    #[error("unknown scenario '{0}' (known: {1})")]
    UnknownScenario(String, String),
    /// A real-robot-like model names occluding links the robot has no collision body for.
    #[error(
        "scenario {scenario}: occluding links without collision geometry: {links} (occlusion.links of the real-like config)"
    )]
    UnknownOccluder {
        /// The scenario.
        scenario: String,
        /// The unknown names, comma-separated.
        links: String,
    },
    /// No reachable goal could be drawn.
    #[error("scenario {scenario}: no reachable goal found in {attempts} draws")]
    NoReachableGoal {
        /// The scenario.
        scenario: String,
        /// How many goals were tried.
        attempts: usize,
    },
}

/// The robot and controller set-up shared by all trials.
#[derive(Debug, Clone)]
pub struct ExperimentSetup {
    /// Robot config (start configurations).
    pub robot: RobotConfig,
    /// The controller's chain, `base_link → end effector`.
    pub chain: Chain,
    /// The head camera (`base_link → optical frame`, aimed by the robot config's
    /// `head_joints`), for perception faults; `None` when the URDF has no camera frame.
    pub camera: Option<Camera>,
    /// Controller parameters from the config file (mode, tolerances and timeout are set per scenario).
    pub params: ControlParams,
    /// The nominal grasp orientation: the end effector's orientation at `pregrasp`
    /// (approach axis, −z of the end-effector frame, along base +x).
    pub nominal_orientation: UnitQuaternion<f64>,
    /// The robot's collision geometry (URDF `<collision>` + the robot config's
    /// collision settings), for the controller's dampers and the true-collision check;
    /// `None` when the URDF has none.
    pub collision: Option<CollisionModel>,
    /// The same with meshes as their exact triangles (the simulator's view of the
    /// robot's parts, [`CollisionModel::with_exact_meshes`]).
    pub exact_collision: Option<CollisionModel>,
}

/// The camera frame the simulator looks through when the robot config names none.
pub const CAMERA_FRAME: &str = "head_camera_optical_frame";

/// The head camera of `robot`: its `camera_frame` (or [`CAMERA_FRAME`] when the URDF has
/// it) aimed by its `head_joints`. Errors when the named frame is not a link (the
/// closest link named) or a head joint is not on the way to it.
fn head_camera(robot: &RobotConfig, model: &RobotModel) -> Result<Option<Camera>, ExperimentError> {
    let frame = match &robot.camera_frame {
        Some(frame) => frame.as_str(),
        None if model.has_link(CAMERA_FRAME) => CAMERA_FRAME,
        None => return Ok(None),
    };
    if !model.has_link(frame) {
        return Err(SimError::UnknownCameraFrame {
            frame: frame.to_owned(),
            hint: model
                .closest_link(frame)
                .map(|c| format!(" (did you mean '{c}'?)"))
                .unwrap_or_default(),
        }
        .into());
    }
    let chain = model.chain(&robot.base_link, frame)?;
    Ok(Some(Camera::new(chain, &robot.head_joints)?))
}

impl ExperimentSetup {
    /// Loads the robot config (`robots/mbot.yaml`) and the controller parameters
    /// (`config/mbot.yaml`).
    ///
    /// # Errors
    /// Either file's error; parameters whose base contradicts the robot config's
    /// ([`ControlParams::check_robot_base`]).
    pub fn load(
        robot_config: impl Into<PathBuf>,
        control_config: impl Into<PathBuf>,
    ) -> Result<Self, ExperimentError> {
        let robot_config = robot_config.into();
        let robot = RobotConfig::from_file(&robot_config)?;
        let (model, chain) = robot.load_chain()?;
        let camera = head_camera(&robot, &model)?;
        let params = ControlConfig::from_yaml_file(control_config.into())?.params(&chain)?;
        params.check_robot_base(robot.base, &robot_config)?;
        let pregrasp = robot.configuration("pregrasp", &chain)?;
        let mut ws = ChainWorkspace::new(&chain);
        let pose = compute_forward_kinematics(&chain, &mut ws, &pregrasp)
            .map_err(|e| ModelError::Malformed(e.to_string()))?;
        let nominal_orientation = UnitQuaternion::from_rotation_matrix(&pose.rotation);
        let collision = CollisionModel::new(&model, &chain, &robot.collision_options()?)?;
        let collision = (!collision.bodies().is_empty()).then_some(collision);
        let exact_collision = match &collision {
            Some(m) => Some(
                m.with_exact_meshes()
                    .map_err(|e| SimError::ExactMeshes(e.to_string()))?,
            ),
            None => None,
        };
        Ok(Self {
            robot,
            chain,
            camera,
            params,
            nominal_orientation,
            collision,
            exact_collision,
        })
    }

    /// The robot's collision geometry, if any.
    #[must_use]
    pub fn collision_model(&self) -> Option<&CollisionModel> {
        self.collision.as_ref()
    }

    fn orientation_rule(&self, spec: OrientationSpec) -> OrientationRule {
        match spec {
            OrientationSpec::Random => OrientationRule::Random,
            OrientationSpec::Realistic => {
                OrientationRule::paper_realistic(self.nominal_orientation)
            }
            OrientationSpec::Fixed => OrientationRule::Fixed(self.nominal_orientation),
            OrientationSpec::FixedSide => {
                OrientationRule::Fixed(paper_side_from_front() * self.nominal_orientation)
            }
        }
    }
}

/// Options of a run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Trials per scenario; `None`: each scenario's default.
    pub trials: Option<usize>,
    /// Master seed.
    pub seed: u64,
    /// Trials per scenario whose per-tick trace is kept (for plots).
    pub traced_trials: usize,
}

/// The summary of one scenario (the JSON and table row).
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioSummary {
    /// Scenario name.
    pub name: String,
    /// Trials run.
    pub trials: usize,
    /// Successful trials.
    pub successes: usize,
    /// `successes / trials`.
    pub success_rate: f64,
    /// The paper's rate, if any.
    pub paper_success_rate: Option<f64>,
    /// Median time to goal over the successes (s), `null` without success.
    pub median_time_s: Option<f64>,
    /// 95th percentile of the time to goal over the successes (s).
    pub p95_time_s: Option<f64>,
    /// Failure cause → count.
    pub failures: BTreeMap<String, usize>,
    /// The `lost_goal` failures by why the last image missed the goal marker
    /// (`gripper`, `arm`, `body`: hidden behind that part; `out_of_view`,
    /// `out_of_range`, `dropout`) → count.
    pub lost_goal_reasons: BTreeMap<String, usize>,
    /// The largest `|Δv| / (a·Δt)` over every command of every trial, joints and base
    /// (≤ 1: within the acceleration limits).
    pub max_acceleration_ratio: f64,
    /// Commands over all trials for which a safety row overrode the acceleration limits.
    pub acceleration_conflicts: usize,
    /// Trials in which any checked pair touched or overlapped (exact distance ≤ 0).
    pub collisions: usize,
    /// The smallest exact distance (m) over all trials, steps and checked pairs
    /// (self-collision and robot–obstacle); `null` without collision geometry.
    pub min_clearance_m: Option<f64>,
    /// The moving object's speed (m/s; 0: a still object).
    pub object_speed_m_s: f64,
    /// Follow mode: the true end-effector position error while following, over every
    /// tick after each trial first reached its goal (m): RMS, 95th percentile and
    /// largest; `null` without follow mode or when no trial reached its goal.
    pub following_error_m: Option<FollowingError>,
}

/// The true position error of the end effector while following a moving object (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FollowingError {
    /// Root mean square.
    pub rms: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest.
    pub max: f64,
    /// Ticks it is taken over.
    pub ticks: usize,
}

/// A scenario's results: its summary and the traces kept.
#[derive(Debug, Clone)]
pub struct ScenarioOutcome {
    /// The scenario as run.
    pub scenario: Scenario,
    /// Table row.
    pub summary: ScenarioSummary,
    /// Every trial's result, in trial order (traces only for the first few).
    pub results: Vec<TrialResult>,
}

/// Looks up scenarios by name (`all` for every one).
pub fn select_scenarios(
    all: Vec<Scenario>,
    names: &[String],
) -> Result<Vec<Scenario>, ExperimentError> {
    if names.is_empty() || names.iter().any(|n| n == "all") {
        return Ok(all);
    }
    let known = all.iter().map(|s| s.name).collect::<Vec<_>>().join(", ");
    names
        .iter()
        .map(|n| {
            all.iter()
                .find(|s| s.name == n)
                .cloned()
                .ok_or_else(|| ExperimentError::UnknownScenario(n.clone(), known.clone()))
        })
        .collect()
}

/// A seed for trial `index` of scenario `name`, independent of the order trials run in.
pub fn trial_seed(master: u64, name: &str, index: usize) -> u64 {
    // FNV-1a over the name, mixed with the master seed and the index (splitmix64 finaliser).
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    let mut z = h ^ master.rotate_left(17) ^ (index as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Goals drawn before a trial gives up. The real-arm-front box is the tightest: of
/// its goals the head camera sees from `pregrasp`, about one in five has an IK
/// solution and few of those keep the arm 3 cm clear of the base's cylinder (top at
/// 0.5 m), so a trial can need over 2000 draws (trial 91 of seed 1 did).
const MAX_GOAL_DRAWS: usize = 6000;
/// The clearance (m) a goal's IK solution keeps from the scene and the robot's body:
/// `collision_safety_distance` (2 cm) plus 1 cm, so the dampers can let it be reached.
const GOAL_CLEARANCE: f64 = 0.03;

/// Further IK starts (random) that look for a solution with [`GOAL_CLEARANCE`] when the
/// first solution found has less.
const GOAL_CLEARANCE_STARTS: usize = 24;

/// Checks a goal's IK solution for [`GOAL_CLEARANCE`].
struct GoalClearance<'a> {
    model: &'a CollisionModel,
    ws: CollisionWorkspace,
    obstacles: &'a [Obstacle],
    /// Whether the robot's own pairs count (the controller avoids self-collisions).
    self_pairs: bool,
}

impl GoalClearance<'_> {
    fn clears(&mut self, q: &[f64]) -> bool {
        if self
            .ws
            .compute_clearance(self.model, q, self.obstacles)
            .is_err()
        {
            return false;
        }
        self.ws.proximities().iter().all(|p| {
            (!self.self_pairs && matches!(p.pair, PairKind::SelfCollision { .. }))
                || p.distance >= GOAL_CLEARANCE
        })
    }
}

/// A trial's noise seed is its goal seed with these bits flipped.
const NOISE_SEED_SALT: u64 = 0x5eed;
/// And the seed of its object's direction of motion with these.
const OBJECT_SEED_SALT: u64 = 0x0b7ec7;

/// Draws trial `index`'s goal (in the start base frame).
pub fn draw_goal(
    setup: &ExperimentSetup,
    scenario: &Scenario,
    start: &[f64],
    seed: u64,
) -> Result<Isometry3<f64>, ExperimentError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let rule = setup.orientation_rule(scenario.orientation);
    let start_view = StartView::new(setup, start, &scenario.faults, seed ^ NOISE_SEED_SALT);
    let settings = IkSettings {
        goal_axes: setup.params.goal_axes,
        ..IkSettings::default()
    };
    let mut ik = scenario
        .require_reachable
        .then(|| IkSolver::new(&setup.chain, settings));
    let self_pairs = setup.params.self_collision;
    let mut clearance = setup
        .collision
        .as_ref()
        .filter(|_| self_pairs || !scenario.obstacles.is_empty())
        .map(|model| GoalClearance {
            model,
            ws: CollisionWorkspace::new(model, BaseKind::None, scenario.obstacles.len()),
            obstacles: &scenario.obstacles,
            self_pairs,
        });
    for _ in 0..MAX_GOAL_DRAWS {
        let goal = sample_goal(&scenario.boxes, &rule, &mut rng);
        // With a camera in the loop a trial starts from a detection, as on the real
        // robot: the marker must be in view and not behind the arm at the start.
        if start_view.as_ref().is_some_and(|v| !v.sees(&goal)) {
            continue;
        }
        match ik.as_mut() {
            None => return Ok(goal),
            Some(ik) => {
                let Some(q) = ik.solve(&goal, start, &mut rng) else {
                    continue;
                };
                // The goal must be reachable without contact: some IK solution keeps
                // every checked pair (the scene's obstacles, and the robot's own bodies
                // when the controller avoids self-collisions) GOAL_CLEARANCE apart. The
                // first solution is tried first, then up to GOAL_CLEARANCE_STARTS more.
                let Some(check) = clearance.as_mut() else {
                    return Ok(goal);
                };
                if check.clears(&q) {
                    return Ok(goal);
                }

                let clear = (0..GOAL_CLEARANCE_STARTS).any(|_| {
                    ik.solve_once(&goal, &[], &mut rng)
                        .is_some_and(|q| check.clears(&q))
                });
                if clear {
                    return Ok(goal);
                }
            }
        }
    }
    Err(ExperimentError::NoReachableGoal {
        scenario: scenario.name.to_owned(),
        attempts: MAX_GOAL_DRAWS,
    })
}

/// What the head camera sees at a trial's start: the trials' detector ([`Detector`])
/// at its first image, without noise or drop-outs, with the scenario's field of view,
/// range, pan limits and occluders, on the *true* robot of the trial (its calibration
/// error drawn as the trial draws it): the operator puts the object where the real
/// camera sees it.
struct StartView {
    camera: Camera,
    /// The chain's joints at the start, for the camera's chain (a torso lift).
    start: Vec<(String, f64)>,
    mount_error: Isometry3<f64>,
    config: super::detector::DetectorConfig,
    arm: Vec<Vector3<f64>>,
    occluders: Vec<super::detector::Occluder>,
}

impl StartView {
    /// `None` without perception faults or a camera (every goal counts as seen).
    fn new(
        setup: &ExperimentSetup,
        start: &[f64],
        faults: &Faults,
        trial_seed: u64,
    ) -> Option<Self> {
        let p = faults.perception?;
        let camera = setup.camera.clone()?;
        let chain = &setup.chain;
        let mut rng = ChaCha8Rng::seed_from_u64(trial_seed);
        let calib = faults.calibration.draw(chain.dof(), &mut rng);
        let exact = PerceptionFaults {
            field_of_view: p.field_of_view,
            occlusion: match p.occlusion {
                Occlusion::ArmBetween { link_radius } => Occlusion::ArmBetween { link_radius },
                _ => Occlusion::None,
            },
            ..PerceptionFaults::default()
        };
        let true_chain = chain
            .with_joint_offsets(&calib.joint_offsets)
            .unwrap_or_else(|| chain.clone());
        let mut ws = ChainWorkspace::new(&true_chain);
        let mut arm = Vec::new();
        if let Ok((tip, frames)) = compute_joint_frames(&true_chain, &mut ws, start) {
            arm.extend(frames.iter().skip(1).map(|f| f.translation.vector));
            arm.push(tip.translation.vector);
        }
        let mut occluders = Vec::new();
        if let Some(model) = setup.exact_collision.as_ref() {
            // The model's chain at q + offsets is the true robot at q.
            let q_true: Vec<f64> = start
                .iter()
                .zip(&calib.joint_offsets)
                .map(|(q, o)| q + o)
                .collect();
            let mut cws = CollisionWorkspace::new(model, BaseKind::None, 0);
            if cws.compute_proximities(model, &q_true, &[], 0.0).is_ok() {
                let view = &faults.view;
                OccluderSet::new(model, &view.occluding_links, view.occluder_margin).place(
                    model,
                    cws.body_poses(),
                    &mut occluders,
                );
            }
        }
        Some(Self {
            camera,
            start: chain
                .joint_names()
                .zip(start)
                .map(|(n, q)| (n.to_owned(), *q))
                .collect(),
            mount_error: calib.camera_offset,
            config: detector_config(exact, &faults.view),
            arm,
            occluders,
        })
    }

    /// Whether the camera, aimed at `goal`, sees it.
    fn sees(&self, goal: &Isometry3<f64>) -> bool {
        let mut detector = Detector::new(self.camera.clone(), self.mount_error, self.config);
        for (name, q) in &self.start {
            detector.set_joint_position(name, *q);
        }
        let odom_t_base = Isometry3::identity();
        let scene = Scene {
            odom_t_base: &odom_t_base,
            base_t_goal: goal,
            base_t_ee_marker: None,
            arm: &self.arm,
            occluders: &self.occluders,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        detector.perceive(0.0, &scene, &mut rng).goal.is_some()
    }
}

/// The trial specification of trial `index`.
pub fn trial_spec(
    setup: &ExperimentSetup,
    scenario: &Scenario,
    index: usize,
    options: &RunOptions,
) -> Result<TrialSpec, ExperimentError> {
    let seed = trial_seed(options.seed, scenario.name, index);
    let start = setup.robot.configuration(scenario.start, &setup.chain)?;
    let goal = draw_goal(setup, scenario, &start, seed)?;
    let mut params = setup.params.clone();
    params.mode = scenario.mode;
    if scenario.mode == Mode::ArmBase && params.base_kind == BaseKind::None {
        params.base_kind = setup.robot.base;
    }
    if let Some(path) = setup.robot.path() {
        params.check_robot_base(setup.robot.base, path)?;
    }
    params.position_tolerance = scenario.position_tolerance;
    params.orientation_tolerance = scenario.orientation_tolerance;
    params.timeout = scenario.timeout;
    // Simulated time: a wall-clock limit per solve would make results depend on the
    // machine's load, so it is set far beyond any solve (an hour).
    params.solver_time_limit = 3600.0;
    params.validate(&setup.chain)?;
    // A moving object, slid across in front of the robot: to its left or right, its
    // heading drawn from the trial's seed within ±30° of the base's ±y axis (toward the
    // robot it would soon leave the head camera's cone, below it).
    let goal_velocity = if scenario.object_speed > 0.0 {
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI};
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ OBJECT_SEED_SALT);
        let side = if rng.random_bool(0.5) { 0.0 } else { PI };
        let heading = FRAC_PI_2 + side + rng.random_range(-FRAC_PI_6..FRAC_PI_6);
        scenario.object_speed * Vector3::new(heading.cos(), heading.sin(), 0.0)
    } else {
        Vector3::zeros()
    };
    let passive_start = match &setup.collision {
        Some(m) => setup.robot.passive_configuration(scenario.start, m)?,
        None => Vec::new(),
    };
    Ok(TrialSpec {
        start,
        passive_start,
        goal,
        goal_velocity,
        follow_time: scenario.follow_time,
        params,
        faults: scenario.faults.clone(),
        ee_source: scenario.ee_source,
        goal_hold_timeout: scenario.goal_hold_timeout,
        success_hold_time: scenario.success_hold_time,
        success_at_rest: scenario.success_at_rest,
        goal_filter: scenario.goal_filter,
        gaze: scenario.gaze,
        seed: seed ^ NOISE_SEED_SALT,
        record_trace: index < options.traced_trials,
        obstacles: scenario.obstacles.clone(),
        judge: scenario.judge,
    })
}

/// Runs the scenarios' trials in parallel; `progress` is called once per finished trial.
pub fn run_experiment(
    setup: &ExperimentSetup,
    scenarios: &[Scenario],
    options: &RunOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<ScenarioOutcome>, ExperimentError> {
    if let Some(model) = setup.collision.as_ref() {
        for sc in scenarios {
            let unknown = OccluderSet::unknown_links(model, &sc.faults.view.occluding_links);
            if !unknown.is_empty() {
                return Err(ExperimentError::UnknownOccluder {
                    scenario: sc.name.to_owned(),
                    links: unknown.join(", "),
                });
            }
        }
    }
    let jobs: Vec<(usize, usize)> = scenarios
        .iter()
        .enumerate()
        .flat_map(|(s, sc)| (0..options.trials.unwrap_or(sc.trials)).map(move |i| (s, i)))
        .collect();
    let results: Vec<Result<TrialResult, ExperimentError>> = jobs
        .par_iter()
        .map(|&(s, i)| {
            let spec = trial_spec(setup, &scenarios[s], i, options)?;
            let r = run_trial_with_collision(
                &setup.chain,
                setup.camera.as_ref(),
                setup.collision.as_ref(),
                &spec,
            );
            progress();
            Ok(r?)
        })
        .collect();
    let mut per: Vec<Vec<TrialResult>> = vec![Vec::new(); scenarios.len()];
    for (&(s, _), r) in jobs.iter().zip(results) {
        per[s].push(r?);
    }
    Ok(scenarios
        .iter()
        .zip(per)
        .map(|(sc, results)| ScenarioOutcome {
            summary: summarise(sc, &results),
            scenario: sc.clone(),
            results,
        })
        .collect())
}

/// The `q`-quantile (0–1) of sorted values, linearly interpolated.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    Some(sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64))
}

/// The table row of a scenario's results.
pub fn summarise(scenario: &Scenario, results: &[TrialResult]) -> ScenarioSummary {
    let mut times: Vec<f64> = results
        .iter()
        .filter(|r| r.success)
        .map(|r| r.time)
        .collect();
    times.sort_by(f64::total_cmp);
    let mut failures = BTreeMap::new();
    for cause in results.iter().filter_map(|r| r.failure) {
        *failures
            .entry(FailureCause::as_str(cause).to_owned())
            .or_insert(0) += 1;
    }
    let mut lost_goal_reasons = BTreeMap::new();
    for r in results
        .iter()
        .filter(|r| r.failure == Some(FailureCause::LostGoal))
    {
        let why = r.lost_goal_reason.map_or("unknown", Miss::as_str);
        *lost_goal_reasons.entry(why.to_owned()).or_insert(0) += 1;
    }
    let successes = times.len();
    ScenarioSummary {
        name: scenario.name.to_owned(),
        trials: results.len(),
        successes,
        success_rate: if results.is_empty() {
            0.0
        } else {
            successes as f64 / results.len() as f64
        },
        paper_success_rate: scenario.paper_success_rate,
        median_time_s: quantile(&times, 0.5),
        p95_time_s: quantile(&times, 0.95),
        failures,
        lost_goal_reasons,
        max_acceleration_ratio: results
            .iter()
            .map(|r| r.max_acceleration_ratio)
            .fold(0.0, f64::max),
        acceleration_conflicts: results.iter().map(|r| r.acceleration_conflicts).sum(),
        collisions: results.iter().filter(|r| r.collided).count(),
        min_clearance_m: Some(
            results
                .iter()
                .map(|r| r.min_clearance)
                .fold(f64::INFINITY, f64::min),
        )
        .filter(|c| c.is_finite()),
        object_speed_m_s: scenario.object_speed,
        following_error_m: following_error(results),
    }
}

/// [`FollowingError`] over the following ticks of `results`.
fn following_error(results: &[TrialResult]) -> Option<FollowingError> {
    let mut errors: Vec<f64> = results
        .iter()
        .flat_map(|r| r.following_errors.iter().copied())
        .collect();
    if errors.is_empty() {
        return None;
    }
    errors.sort_by(f64::total_cmp);
    let n = errors.len();
    Some(FollowingError {
        rms: (errors.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt(),
        p95: quantile(&errors, 0.95)?,
        max: errors[n - 1],
        ticks: n,
    })
}

//! The paper's experiments (§VIII, DESIGN §6) and the real-robot-like variants,
//! as data: goal volumes, orientation rule, start configuration, tolerances, faults.

use serde::Serialize;

use super::goal_sampling::GoalBox;
use super::real_like::RealLikeConfig;
use super::trial::{EeSource, Faults, SuccessJudge};
use crate::control::Mode;
use crate::model::{CollisionShape, Obstacle};
use crate::servo::goal_filter::GoalFilterKind;
use crate::servo::settings::DEFAULT_SUCCESS_HOLD_TIME;
use nalgebra::{IsometryMatrix3, UnitQuaternion};

/// How goal orientations are drawn, relative to the robot's nominal grasp orientation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OrientationSpec {
    /// Uniform over SO(3).
    Random,
    /// Roll 0°, pitch ±3°, yaw ±90° about the nominal grasp orientation.
    Realistic,
    /// The nominal grasp orientation itself (the paper's fixed real-robot orientation
    /// of its front grasps).
    Fixed,
    /// The paper's fixed side-grasp orientation: the nominal one turned as the paper's
    /// side orientation is turned from its front one ([`paper_side_from_front`]).
    FixedSide,
}

/// The rotation (base frame) from the paper's fixed front-grasp orientation, roll −79°,
/// pitch 0°, yaw −79°, to its side-grasp one, roll −90°, pitch 0°, yaw 0° (§VIII-B,
/// §VIII-E: "we fixed the goal pose orientation with a new orientation suitable for
/// this type of grasping"): about 80° to the left about a nearly vertical axis, so the
/// hand approaches a goal on the robot's left pointing left instead of forward. Both
/// triples are the paper's roll–pitch–yaw about the base frame's axes.
#[must_use]
pub fn paper_side_from_front() -> UnitQuaternion<f64> {
    let deg = std::f64::consts::PI / 180.0;
    let front = UnitQuaternion::from_euler_angles(-79.0 * deg, 0.0, -79.0 * deg);
    let side = UnitQuaternion::from_euler_angles(-90.0 * deg, 0.0, 0.0);
    side * front.inverse()
}

/// One experiment: how its goals are drawn and how its trials run.
#[derive(Debug, Clone, Serialize)]
pub struct Scenario {
    /// Name used on the command line (`--scenario`).
    pub name: &'static str,
    /// One line saying what it shows.
    pub description: &'static str,
    /// Arm only or arm + base.
    pub mode: Mode,
    /// Goal position volumes in the base frame (one is picked uniformly per trial).
    pub boxes: Vec<GoalBox>,
    /// Goal orientation rule.
    pub orientation: OrientationSpec,
    /// Named start configuration from the robot config.
    pub start: &'static str,
    /// Default number of trials.
    pub trials: usize,
    /// The paper's success rate for the same experiment (0–1), if it has one.
    pub paper_success_rate: Option<f64>,
    /// Success position tolerance (m).
    pub position_tolerance: f64,
    /// Success orientation tolerance (rad).
    pub orientation_tolerance: f64,
    /// Timeout (s, simulated).
    pub timeout: f64,
    /// Reject goals the arm alone cannot reach (numerical IK), as the paper did for arm-only runs.
    pub require_reachable: bool,
    /// Faults of the simulated world.
    pub faults: Faults,
    /// End-effector pose source.
    pub ee_source: EeSource,
    /// How long the last seen goal is kept through missed detections (s).
    pub goal_hold_timeout: f64,
    /// The node's `success_hold_time` (s): how long the error must stay within the
    /// tolerances before the trial counts as reached (0: the original node).
    pub success_hold_time: f64,
    /// The node's `success_at_rest`: `e_success` only where braking ends within the
    /// tolerances, judged once the robot rests (false: the original node, which zeroed
    /// its command at once and was judged there).
    pub success_at_rest: bool,
    /// The node's `goal_filter`: how the goal is estimated from its detections.
    pub goal_filter: GoalFilterKind,
    /// The node's `gaze_enabled`: its head controller points the head camera (the pan
    /// joint follows its commands) instead of the operator, who aims the head at where
    /// the goal was last reported.
    pub gaze: bool,
    /// Scene obstacles, fixed in the world (odometry frame = the start base frame).
    #[serde(skip)]
    pub obstacles: Vec<Obstacle>,
    /// Speed of the object carrying the goal marker (m/s; 0: still), along a horizontal
    /// direction drawn per trial.
    pub object_speed: f64,
    /// The node's follow mode: after the goal is reached the trial goes on this long
    /// (s), measuring the true following error; `None`: it ends at the goal.
    pub follow_time: Option<f64>,
    /// How a goal the node says it reached is judged against the true end effector:
    /// the truth, or (the rows compared with the paper) the paper's experimenters' eye.
    pub judge: SuccessJudge,
}

const FRONT: GoalBox = GoalBox {
    x: [0.35, 0.60],
    y: [-0.4, 0.4],
    z: [0.30, 0.65],
};
const SIDE: GoalBox = GoalBox {
    x: [-0.4, 0.4],
    y: [0.45, 0.80],
    z: [0.35, 0.75],
};
/// The reduced front volume of paper Fig. 8 (its numbers are not printed; this is
/// the part of the front box in front of the arm's shoulder, at table height).
const FRONT_REDUCED: GoalBox = GoalBox {
    x: [0.35, 0.55],
    y: [-0.1, 0.4],
    z: [0.40, 0.65],
};
const BASE_FRONT: GoalBox = GoalBox {
    x: [0.8, 1.3],
    y: [-0.5, 0.5],
    z: [0.35, 0.60],
};
const BASE_SIDE: GoalBox = GoalBox {
    x: [-1.0, 1.0],
    y: [1.0, 1.5],
    z: [0.35, 0.70],
};

/// The original node dropped the goal as soon as the marker was not seen; we
/// model that as a hold of a few detection periods.
pub const ORIGINAL_HOLD: f64 = 0.3;
/// Our fixes keep the last goal (a still object's averaged estimate) for up to 10 s of
/// occlusion: long enough for the IK posture planner to take an arm stalled in front of
/// the camera (the marker hidden behind it) out of its local minimum. Measured on
/// `real-arm-front-robust`, 100 trials, seeds 1–3: 5 s gave 89 / 90 / 92 %, 10 s
/// 97 / 94 / 94 %, 15 s the same as 10 s.
pub const HOLD: f64 = 10.0;

/// Start configuration (robot config) of the real-robot-like front rows, arm and arm +
/// base, and of the moving-object rows: the arm folded low at the robot's left, the
/// hand out of the head camera's view of the front goals. The project's `pregrasp` (the simulation rows' start)
/// holds the hand 27 cm in front of the camera, on the line of sight to every front
/// goal: from there the marker went behind the gripper within the first second of
/// every trial (real-arm-front 0 % with the original behaviour), which the paper's
/// real runs — 80 % and 90 %, the marker covered on the final approach (§VIII-C,
/// §VIII-F) — cannot have had. The side rows start from `candle`, as the paper's did.
pub const REAL_FRONT_START: &str = "pregrasp_low";

/// Default trials of the `-robust` rows (every fix on), judged against #12's 95 %.
pub const ROBUST_TRIALS: usize = 100;

/// Default trials of the three rows calibrated against the paper's real robot
/// (`real-arm-front`, `real-base-front`, `real-base-side`; the paper ran 20 each).
pub const CALIBRATION_TRIALS: usize = 100;

#[allow(clippy::too_many_arguments)]
fn scenario(
    name: &'static str,
    description: &'static str,
    mode: Mode,
    boxes: &[GoalBox],
    orientation: OrientationSpec,
    start: &'static str,
    trials: usize,
    paper: Option<f64>,
) -> Scenario {
    Scenario {
        name,
        description,
        mode,
        boxes: boxes.to_vec(),
        orientation,
        start,
        trials,
        paper_success_rate: paper,
        position_tolerance: 0.01,
        orientation_tolerance: 0.05,
        timeout: 120.0,
        require_reachable: mode == Mode::Arm,
        faults: Faults::default(),
        ee_source: EeSource::Fk,
        goal_hold_timeout: HOLD,
        success_hold_time: DEFAULT_SUCCESS_HOLD_TIME,
        success_at_rest: true,
        goal_filter: GoalFilterKind::Latest,
        gaze: false,
        obstacles: Vec::new(),
        object_speed: 0.0,
        follow_time: None,
        judge: SuccessJudge::Truth,
    }
}

/// `s` with the node's active gaze on, named `name`.
fn with_gaze(mut s: Scenario, name: &'static str, description: &'static str) -> Scenario {
    s.name = name;
    s.description = description;
    s.gaze = true;
    s
}

/// Height (m) of the top of the table of the table scenarios (a small table, as the
/// paper's "small table or chair", Fig. 9).
pub const TABLE_HEIGHT: f64 = 0.40;

/// A table as a solid box from the floor to [`TABLE_HEIGHT`], its near edge `near` (m)
/// in front of the robot's start, 0.6 m deep and 0.9 m wide, centred on y = 0.
pub fn table(near: f64) -> Obstacle {
    let (depth, width) = (0.6, 0.9);
    Obstacle::new(
        "table",
        CollisionShape::Box {
            size: [depth, width, TABLE_HEIGHT],
        },
        IsometryMatrix3::translation(near + depth / 2.0, 0.0, TABLE_HEIGHT / 2.0),
    )
    .expect("a valid table")
}

/// The floor: the half-space z ≤ 0.
pub fn floor() -> Obstacle {
    Obstacle::new("floor", CollisionShape::Plane, IsometryMatrix3::identity()).expect("a floor")
}

fn with_obstacles(mut s: Scenario, obstacles: Vec<Obstacle>) -> Scenario {
    s.obstacles = obstacles;
    s
}

/// Goal volumes of the table scenarios (base frame at the start).
const TABLE_ABOVE: GoalBox = GoalBox {
    x: [0.42, 0.60],
    y: [-0.2, 0.35],
    z: [0.50, 0.65],
};
const TABLE_ON: GoalBox = GoalBox {
    x: [0.42, 0.60],
    y: [-0.2, 0.35],
    z: [0.44, 0.50],
};
const TABLE_FLOOR: GoalBox = GoalBox {
    x: [0.0, 0.30],
    y: [0.50, 0.70],
    z: [0.22, 0.40],
};
const TABLE_BASE_ON: GoalBox = GoalBox {
    x: [1.05, 1.20],
    y: [-0.2, 0.3],
    z: [0.46, 0.55],
};

/// A real-robot-like scenario. The original node's behaviour (`hold` =
/// [`ORIGINAL_HOLD`]) also said `e_success` on the first tick within the tolerances
/// and used the latest detection; our fixes keep the node's default success hold and
/// average the detections of the (still) object.
fn real(mut s: Scenario, real_like: &RealLikeConfig, hold: f64, ee_source: EeSource) -> Scenario {
    s.position_tolerance = 0.05;
    s.orientation_tolerance = 0.1;
    s.faults = real_like.faults();
    s.goal_hold_timeout = hold;
    s.ee_source = ee_source;
    if hold == ORIGINAL_HOLD {
        s.success_hold_time = 0.0;
        s.success_at_rest = false;
        if s.paper_success_rate.is_some() {
            s.judge = real_like.observer_judge();
        }
    } else {
        s.goal_filter = GoalFilterKind::Average;
    }
    s
}

/// All scenarios, in the order of the table, with the repository's real-robot-like
/// model (`config/real_like.yaml`): see [`all_scenarios_with`].
pub fn all_scenarios() -> Vec<Scenario> {
    all_scenarios_with(&RealLikeConfig::repo_default())
}

/// All scenarios, in the order of the table: the paper's four simulation
/// experiments, then the real-robot-like ones through the model `real_like` (original
/// behaviour, then with our fixes), then the table scenarios.
pub fn all_scenarios_with(real_like: &RealLikeConfig) -> Vec<Scenario> {
    use Mode::{Arm, ArmBase};
    use OrientationSpec::{Fixed, Random, Realistic};
    let real_arm = |name, description, trials, hold, ee, paper| {
        real(
            scenario(
                name,
                description,
                Arm,
                &[FRONT_REDUCED],
                Fixed,
                REAL_FRONT_START,
                trials,
                paper,
            ),
            real_like,
            hold,
            ee,
        )
    };
    // Arm + base grasps as on the real robot: goals in front from the real front start
    // in the front orientation, or to the left from candle (as the paper's) in the
    // paper's side orientation.
    #[derive(Clone, Copy)]
    enum Grasp {
        Front,
        Side,
    }
    let real_base = |name, description, grasp, trials, hold, ee, paper| {
        let (boxes, start, orientation): (&[GoalBox], _, _) = match grasp {
            Grasp::Front => (&[BASE_FRONT], REAL_FRONT_START, Fixed),
            Grasp::Side => (&[BASE_SIDE], "candle", OrientationSpec::FixedSide),
        };
        real(
            scenario(
                name,
                description,
                ArmBase,
                boxes,
                orientation,
                start,
                trials,
                paper,
            ),
            real_like,
            hold,
            ee,
        )
    };
    let mut all = vec![
        scenario(
            "arm-random",
            "arm only, random orientations in the front and side volumes, from candle",
            Arm,
            &[FRONT, SIDE],
            Random,
            "candle",
            100,
            Some(0.78),
        ),
        scenario(
            "arm-realistic",
            "arm only, realistic orientations in the reduced front volume, from pregrasp",
            Arm,
            &[FRONT_REDUCED],
            Realistic,
            "pregrasp",
            50,
            Some(0.98),
        ),
        scenario(
            "base-front",
            "arm + base, realistic orientations 0.8-1.3 m in front, from pregrasp",
            ArmBase,
            &[BASE_FRONT],
            Realistic,
            "pregrasp",
            50,
            Some(1.0),
        ),
        scenario(
            "base-side",
            "arm + base, realistic orientations 1-1.5 m to the left, from candle",
            ArmBase,
            &[BASE_SIDE],
            Realistic,
            "candle",
            50,
            Some(1.0),
        ),
        real_arm(
            "real-arm-front",
            "as on the real robot: noise, latency, occlusion, calibration error; goal dropped when unseen",
            CALIBRATION_TRIALS,
            ORIGINAL_HOLD,
            EeSource::Fk,
            Some(0.80),
        ),
        real_arm(
            "real-arm-front-hold",
            "real-arm-front, keeping the last goal through occlusions",
            20,
            HOLD,
            EeSource::Fk,
            None,
        ),
        real_arm(
            "real-arm-front-hold-marker",
            "real-arm-front, keeping the goal and measuring the end effector by its marker",
            20,
            HOLD,
            EeSource::Marker,
            None,
        ),
        real_base(
            "real-base-front",
            "arm + base as on the real robot, goal in front; goal dropped when unseen",
            Grasp::Front,
            CALIBRATION_TRIALS,
            ORIGINAL_HOLD,
            EeSource::Fk,
            Some(0.90),
        ),
        real_base(
            "real-base-front-hold-marker",
            "real-base-front, keeping the goal and measuring the end effector by its marker",
            Grasp::Front,
            20,
            HOLD,
            EeSource::Marker,
            None,
        ),
        real_base(
            "real-base-side",
            "arm + base as on the real robot, goal to the left; goal dropped when unseen",
            Grasp::Side,
            CALIBRATION_TRIALS,
            ORIGINAL_HOLD,
            EeSource::Fk,
            Some(0.75),
        ),
        real_base(
            "real-base-side-hold-marker",
            "real-base-side, keeping the goal and measuring the end effector by its marker",
            Grasp::Side,
            20,
            HOLD,
            EeSource::Marker,
            None,
        ),
        with_obstacles(
            scenario(
                "table-above",
                "arm only, a table in front (top 0.40 m, near edge 0.38 m): goals above it, from pregrasp",
                Arm,
                &[TABLE_ABOVE],
                Realistic,
                "pregrasp",
                100,
                None,
            ),
            vec![table(0.38), floor()],
        ),
        with_obstacles(
            scenario(
                "table-on",
                "arm only, the table in front: goals on its top (gripper just above it), from pregrasp",
                Arm,
                &[TABLE_ON],
                Fixed,
                "pregrasp",
                100,
                None,
            ),
            vec![table(0.38), floor()],
        ),
        with_obstacles(
            scenario(
                "table-floor",
                "arm only, the table in front: goals low near the floor beside it, from pregrasp",
                Arm,
                &[TABLE_FLOOR],
                Random,
                "pregrasp",
                100,
                None,
            ),
            vec![table(0.38), floor()],
        ),
        with_obstacles(
            scenario(
                "table-base-on",
                "arm + base from 1 m before the table, gripper below its top: goals on the table",
                ArmBase,
                &[TABLE_BASE_ON],
                Fixed,
                "low",
                50,
                None,
            ),
            vec![table(1.0), floor()],
        ),
    ];
    // Every fix at once, the head aimed by the node: each after its -hold-marker row.
    for (after, name) in [
        ("real-arm-front-hold-marker", "real-arm-front-robust"),
        ("real-base-front-hold-marker", "real-base-front-robust"),
        ("real-base-side-hold-marker", "real-base-side-robust"),
    ] {
        if let Some(i) = all.iter().position(|s| s.name == after) {
            let mut robust = with_gaze(all[i].clone(), name, ROBUST_DESCRIPTION);
            robust.trials = ROBUST_TRIALS;
            all.insert(i + 1, robust);
        }
    }
    // A moving object under the real-robot-like detector, then without the
    // constant-velocity filter (ablation).
    let cv = GoalFilterKind::ConstantVelocity;
    all.extend([
        real_follow(
            "real-follow-2",
            "an object moving at 2 cm/s, reached and followed for 10 s (real-like, every fix, constant-velocity goal filter)",
            real_like,
            0.02,
            cv,
        ),
        real_follow(
            "real-follow-5",
            "real-follow-2 at 5 cm/s",
            real_like,
            0.05,
            cv,
        ),
        real_follow(
            "real-follow-10",
            "real-follow-2 at 10 cm/s",
            real_like,
            0.10,
            cv,
        ),
        real_follow(
            "real-follow-10-latest",
            "real-follow-10 with the latest detection as the goal (no goal filter)",
            real_like,
            0.10,
            GoalFilterKind::Latest,
        ),
    ]);
    all
}

/// Goal volume of the moving-object rows at the start (base frame): in front, 0.6–0.85 m
/// out (the base closes in), at table height.
const FOLLOW_START: GoalBox = GoalBox {
    x: [0.60, 0.85],
    y: [-0.3, 0.3],
    z: [0.50, 0.70],
};

/// How long the moving-object rows follow their object once reached (s).
pub const FOLLOW_TIME: f64 = 10.0;

/// The moving-object rows: the real-robot-like model, arm + base, every fix on (goal
/// held and filtered, end effector by its marker, success held, head aimed by the
/// node), the object moving at `speed` (m/s) along a horizontal direction drawn per
/// trial; the node reaches it and follows it for [`FOLLOW_TIME`] (its `~follow`).
/// With `filter` [`GoalFilterKind::Latest`] instead of the constant-velocity filter:
/// that filter's contribution.
fn real_follow(
    name: &'static str,
    description: &'static str,
    real_like: &RealLikeConfig,
    speed: f64,
    filter: GoalFilterKind,
) -> Scenario {
    let mut s = real(
        scenario(
            name,
            description,
            Mode::ArmBase,
            &[FOLLOW_START],
            OrientationSpec::Fixed,
            REAL_FRONT_START,
            20,
            None,
        ),
        real_like,
        HOLD,
        EeSource::Marker,
    );
    s.goal_filter = filter;
    s.gaze = true;
    s.object_speed = speed;
    s.follow_time = Some(FOLLOW_TIME);
    s
}

/// What the `-robust` rows add to their `-hold-marker` row.
const ROBUST_DESCRIPTION: &str = "the -hold-marker row with the head aimed by the node (gaze): \
     every fix on (goal held and averaged, end effector by its marker, success held)";

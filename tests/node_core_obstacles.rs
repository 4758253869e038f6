//! The node's scene: a table fixed in the world (`odom`), given by `static_obstacles`
//! (config/scenes/table.yaml) or by `~obstacles` markers, placed in the base frame by
//! tf on every tick while the base drives. Judged on a simulated robot whose true
//! clearance (exact distances of the same geometry, at the true joint positions) is
//! computed independently of the controller's own figures.
#![cfg(feature = "ros")]

use nalgebra::{Isometry3, IsometryMatrix3, Translation3, UnitQuaternion};
use whole_body_servo::bag::recorded_ticks::RecordedTick;
use whole_body_servo::control::{ControlConfig, ControlParams};
use whole_body_servo::kinematics::{
    ChainWorkspace, CollisionWorkspace, PairKind, compute_forward_kinematics,
};
use whole_body_servo::model::{BaseKind, Chain, CollisionModel, Obstacle, RobotConfig, RobotModel};
use whole_body_servo::ros::node::messages::diagnostics;
use whole_body_servo::servo::Stamp;
use whole_body_servo::servo::joint_state_cache::JointStateCache;
use whole_body_servo::servo::obstacles::ObstacleUpdate;
use whole_body_servo::servo::supervisor::{CommandKind, EventOut, Phase};
use whole_body_servo::servo::tf::TfBuffer;
use whole_body_servo::servo::{InputStatus, NodeCore, NodeSettings, TickReport};
use whole_body_servo::sim::SimRobot;

const DT: f64 = 0.05;

fn repo(path: &str) -> String {
    format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))
}

fn at(k: usize) -> Stamp {
    Stamp::from_secs_f64(1000.0 + k as f64 * DT).unwrap()
}

fn to_iso(p: &IsometryMatrix3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        p.translation,
        UnitQuaternion::from_rotation_matrix(&p.rotation),
    )
}

fn to_matrix(p: &Isometry3<f64>) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(p.translation, p.rotation.to_rotation_matrix())
}

struct Robot {
    model: RobotModel,
    chain: Chain,
    low: Vec<f64>,
    nominal: UnitQuaternion<f64>,
    collision: CollisionModel,
}

fn robot() -> Robot {
    let cfg = RobotConfig::from_file(repo("robots/mbot.yaml")).unwrap();
    let (model, chain) = cfg.load_chain().unwrap();
    let low = cfg.configuration("low", &chain).unwrap();
    let pregrasp = cfg.configuration("pregrasp", &chain).unwrap();
    let mut ws = ChainWorkspace::new(&chain);
    let nominal = to_iso(compute_forward_kinematics(&chain, &mut ws, &pregrasp).unwrap()).rotation;
    let collision = CollisionModel::new(&model, &chain, &cfg.collision_options().unwrap()).unwrap();
    Robot {
        model,
        chain,
        low,
        nominal,
        collision,
    }
}

impl Robot {
    /// A node core on this robot's model at t = 0, with a goal timeout (s) and the
    /// node settings of [`settings`].
    fn core(&self, timeout: f64, extra: &str) -> NodeCore {
        NodeCore::with_robot_model(
            &self.model,
            self.chain.clone(),
            params(&self.chain, timeout),
            settings(extra),
            at(0),
        )
        .unwrap()
    }
}

fn params(chain: &Chain, timeout: f64) -> ControlParams {
    let mut p = ControlConfig::from_yaml_file(repo("config/mbot.yaml"))
        .unwrap()
        .params(chain)
        .unwrap();
    p.solver_time_limit = 2.0;
    p.timeout = timeout;
    p
}

/// Node settings from the private parameters a launch file would set.
fn settings(extra: &str) -> NodeSettings {
    let text = format!(
        "{{autostart: true, robot_config: '{}'{extra}}}",
        repo("robots/mbot.yaml")
    );
    NodeSettings::from_private_params(&serde_norway::from_str(&text).unwrap())
        .unwrap()
        .0
}

/// The table of the tests: config/scenes/table.yaml's table (0.6 m deep, 0.9 m wide,
/// solid from the floor to its top at 0.40 m), fixed in odom with its near edge at
/// `NEAR`: 15 cm ahead of the gripper of `low` (x ≈ 0.40 m, z ≈ 0.35 m, below the top),
/// so that the straight way up to a goal on the table goes through its edge.
const NEAR: f64 = 0.55;

fn table_spec() -> serde_norway::Value {
    let text = std::fs::read_to_string(repo("config/scenes/table.yaml")).unwrap();
    let value: serde_norway::Value = serde_norway::from_str(&text).unwrap();
    let mut table = value["static_obstacles"][0].clone();
    table["pose"]["xyz"][0] = serde_norway::Value::from(NEAR + 0.3);
    table
}

fn table_scene() -> String {
    let list = serde_json::to_string(&[table_spec()]).unwrap();
    format!(", static_obstacles: {list}")
}

/// The table, in odom.
fn world_table() -> Obstacle {
    let spec: whole_body_servo::model::ObstacleSpec =
        serde_norway::from_value(table_spec()).unwrap();
    spec.to_obstacle(&IsometryMatrix3::identity()).unwrap()
}

struct Run {
    events: Vec<(usize, EventOut)>,
    /// Smallest true distance over every tick and every pair (self and table), m.
    min_clearance: f64,
    /// Smallest true distance between the robot and the table, m.
    min_table_distance: f64,
    /// Ticks whose controller avoided the table (diagnostics `obstacles` had it).
    ticks_with_table: usize,
    closest_pairs: Vec<String>,
    statuses: Vec<InputStatus>,
    commands: Vec<Vec<f64>>,
    final_phase: Phase,
    reasons: Vec<String>,
}

/// Closed loop from `low` toward `world_goal` (odom), the base starting at the odom
/// origin; `each_tick` may change the core before the tick (markers, events).
fn run(
    r: &Robot,
    mut core: NodeCore,
    world_goal: Isometry3<f64>,
    ticks: usize,
    mut each_tick: impl FnMut(usize, &mut NodeCore, &mut TfBuffer),
    mut after_tick: impl FnMut(usize, &TickReport),
) -> Run {
    let names: Vec<String> = r.chain.joint_names().map(str::to_owned).collect();
    let mut robot = SimRobot::new(
        r.chain.position_limits(),
        BaseKind::Omnidirectional,
        &r.low,
        0.0,
    )
    .unwrap();
    let mut truth = CollisionWorkspace::new(&r.collision, BaseKind::Omnidirectional, 1);
    let table = world_table();
    let mut placed = vec![table.clone()];
    let (mut tf, mut cache) = (TfBuffer::default(), JointStateCache::new());
    let mut out = Run {
        events: Vec::new(),
        min_clearance: f64::INFINITY,
        min_table_distance: f64::INFINITY,
        ticks_with_table: 0,
        closest_pairs: Vec::new(),
        statuses: Vec::new(),
        commands: Vec::new(),
        final_phase: Phase::Idle,
        reasons: Vec::new(),
    };
    for k in 0..ticks {
        cache
            .update(&names, robot.joint_positions(), &[], at(k))
            .unwrap();
        let odom_t_base = robot.base().odom_t_base();
        tf.insert_dynamic("odom", "base_link", at(k), &odom_t_base)
            .unwrap();
        tf.insert_dynamic("odom", "ar_marker_0", at(k), &world_goal)
            .unwrap();
        each_tick(k, &mut core, &mut tf);
        let report = core.tick(at(k), &cache, &tf).clone();
        after_tick(k, &report);
        if let Some(e) = report.event {
            out.events.push((k, e));
        }
        out.statuses.push(report.input_status);
        out.reasons.push(report.reason.clone());
        if report.obstacles.iter().any(|o| o.name() == "table") {
            out.ticks_with_table += 1;
        }
        if !report.closest_pair.is_empty() {
            out.closest_pairs.push(report.closest_pair.clone());
        }
        let (qd, base) = match report.command {
            CommandKind::Nothing => (vec![0.0; 7], [0.0; 3]),
            CommandKind::Zero | CommandKind::Move => {
                let mut c = report.joint_velocities.clone();
                c.extend(report.base_velocity);
                out.commands.push(c);
                (report.joint_velocities.clone(), report.base_velocity)
            }
        };
        robot.apply(&qd, base, DT);
        // The truth: the table where it really is, in the new base frame.
        let base_t_odom = to_matrix(&robot.base().odom_t_base().inverse());
        placed[0].set_pose(base_t_odom * table.pose()).unwrap();
        let c = truth
            .compute_clearance(&r.collision, robot.joint_positions(), &placed)
            .unwrap();
        out.min_clearance = out.min_clearance.min(c.min_distance);
        for p in truth.proximities() {
            if matches!(p.pair, PairKind::Obstacle { .. }) {
                out.min_table_distance = out.min_table_distance.min(p.distance);
            }
        }
        out.final_phase = report.phase;
        let at_rest = out
            .commands
            .last()
            .is_some_and(|c| c.iter().all(|v| *v == 0.0));
        if report.phase != Phase::Running && at_rest && out.commands.len() > 2 {
            break;
        }
    }
    out
}

fn goal_on_the_table(r: &Robot) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(NEAR + 0.3, 0.05, 0.47), r.nominal)
}

fn event_names(run: &Run) -> Vec<(usize, &'static str)> {
    run.events.iter().map(|(k, e)| (*k, e.as_str())).collect()
}

#[test]
fn a_world_fixed_table_from_static_obstacles_is_reached_over_without_contact() {
    let r = robot();
    let core = r.core(60.0, &table_scene());
    assert_eq!(core.scene().len(), 1);
    let run = run(
        &r,
        core,
        goal_on_the_table(&r),
        1400,
        |_, _, _| {},
        |_, _| {},
    );
    assert!(
        run.events.iter().any(|(_, e)| *e == EventOut::Success),
        "{:?} {:?}",
        event_names(&run),
        run.reasons.last()
    );
    assert!(run.min_clearance > 0.0, "contact: {} m", run.min_clearance);
    assert!(
        run.ticks_with_table > 10,
        "the table was not in the program"
    );
    // The table limited the motion: the arm came within the dampers' reach of it.
    assert!(
        run.min_table_distance < 0.1,
        "the arm never came near the table: {} m",
        run.min_table_distance
    );
}

#[test]
fn without_the_scene_the_same_goal_goes_through_the_table_edge() {
    // The control for the test above: the scene is what keeps the arm out of it.
    let r = robot();
    let core = r.core(60.0, "");
    let run = run(
        &r,
        core,
        goal_on_the_table(&r),
        1400,
        |_, _, _| {},
        |_, _| {},
    );
    assert!(
        run.min_table_distance < 0.0,
        "the scenario does not test the scene: {} m from the table without it",
        run.min_table_distance
    );
}

#[test]
fn a_goal_inside_the_table_ends_in_e_failure_at_rest_without_contact() {
    let r = robot();
    let core = r.core(15.0, &table_scene());
    // 15 cm below the table top, over its middle: only reachable through it.
    let goal = Isometry3::from_parts(Translation3::new(NEAR + 0.25, 0.0, 0.25), r.nominal);
    let run = run(&r, core, goal, 1000, |_, _, _| {}, |_, _| {});
    assert!(
        run.events.iter().any(|(_, e)| *e == EventOut::Failure),
        "{:?}",
        event_names(&run)
    );
    assert!(run.min_clearance > 0.0, "contact: {} m", run.min_clearance);
    assert_eq!(run.final_phase, Phase::Failed);
    assert!(
        run.commands.last().unwrap().iter().all(|v| *v == 0.0),
        "not at rest"
    );
}

#[test]
fn markers_add_and_delete_obstacles_an_unplaceable_frame_is_a_fault_and_replay_is_exact() {
    let r = robot();
    let mut replay = r.core(60.0, "");
    let core = r.core(60.0, "");
    let table = world_table();
    let add = |name: &str, frame: &str| ObstacleUpdate::Add {
        name: name.into(),
        frame: frame.into(),
        shape: table.shape().clone(),
        frame_t_obstacle: *table.pose(),
        lifetime: None,
    };
    let run = run(
        &r,
        core,
        goal_on_the_table(&r),
        1400,
        |k, core, _| match k {
            0 => core.update_obstacles([add("table", "odom")], [], at(k)),
            // A marker in a frame nobody publishes: the scene cannot be placed.
            20 => core.update_obstacles(
                [add("ghost/0", "camera_that_is_off")],
                ["marker 'x/1': type 0 is not CUBE (1), SPHERE (2) or CYLINDER (3)".into()],
                at(k),
            ),
            25 => core.update_obstacles(
                [ObstacleUpdate::Delete {
                    name: "ghost/0".into(),
                }],
                [],
                at(k),
            ),
            _ => {}
        },
        |k, report| {
            // Exact replay of the recorded diagnostics, scene included.
            let message = diagnostics(report, "/whole_body_servo");
            let tick = RecordedTick::parse(at(k), &message).unwrap();
            let again = replay.tick_recorded(tick.stamp, &tick.inputs);
            assert_eq!(again.input_status, report.input_status, "tick {k}");
            assert_eq!(again.command, report.command, "tick {k}");
            assert_eq!(again.joint_velocities, report.joint_velocities, "tick {k}");
            assert_eq!(again.base_velocity, report.base_velocity, "tick {k}");
            assert_eq!(again.obstacles, report.obstacles, "tick {k}");
        },
    );
    let faults: Vec<usize> = run
        .statuses
        .iter()
        .enumerate()
        .filter(|(_, s)| **s == InputStatus::ObstaclesUnavailable)
        .map(|(k, _)| k)
        .collect();
    assert_eq!(faults, (20..25).collect::<Vec<_>>());
    assert!(
        run.reasons[20].contains("ghost/0") && run.reasons[20].contains("camera_that_is_off"),
        "{}",
        run.reasons[20]
    );
    // A fault zeroes the command at once, and the run resumes after the delete.
    assert!(run.commands[20].iter().all(|v| *v == 0.0));
    assert!(
        run.events.iter().any(|(_, e)| *e == EventOut::Success),
        "{:?}",
        event_names(&run)
    );
    assert!(run.min_clearance > 0.0, "contact: {} m", run.min_clearance);
}

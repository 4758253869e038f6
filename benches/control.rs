//! Criterion benchmarks of one controller tick (FK + Jacobian + problem data + Clarabel solve)
//! on the MBot model at pregrasp with a goal 0.3 m away; `tick/arm_base_collision` adds
//! the collision dampers: self-collision on (the URDF's geometry, robots/mbot.yaml's
//! disabled pairs) and a table whose top is 10 cm below the gripper. `tick_dense/*` are
//! the same ticks with `solver: dense` (`src/control/dense_solver/`).
//!
//! These ticks repeat one frozen state: the program is the same every tick, so the dense
//! solver's warm start is at its best. The error never falls: in `arm` mode the posture
//! planner runs a stall search every `ik_stall_time` (the goal is out of the arm's reach,
//! none is found); in `arm_base` mode the goal, fixed in the base frame while the base is
//! commanded but does not move, drifts in the world at the commanded base speed, and the
//! planner takes it for a followed object (no search). `tick_loop/*` and `tick_loop_dense/*` time the ticks of a closed loop instead
//! (MBot on the ideal kinematic robot, arm + base, a new seeded goal in front of it every
//! 10 s, as `examples/tick_latency.rs`): each tick's program differs from the last, as in
//! the node. Only the tick is timed, not the simulator's step.
//!
//! `tick/tiago_collision` is such a closed loop on TIAGo (example-robot-data: every
//! collision mesh a convex hull, the head and hand passive), arm + differential base with
//! the default solver (dense), self-collision on (the pairs touching at the zero
//! configuration and those touching in none of 2000 seeded samples disabled: MoveIt's
//! sampled matrix, as a robot config would hold it) and a table within reach fixed in
//! the world; a new seeded goal every 10 s, the tool's pose at a configuration drawn
//! around the start.
//!
//! `cargo bench --bench control` (TIAGo's files: `scripts/robot-data.sh`)

use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::IsometryMatrix3;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::control::{ControlParams, Controller, Mode, SolverKind};
use whole_body_servo::kinematics::{ChainWorkspace, compute_forward_kinematics};
use whole_body_servo::model::{BaseKind, CollisionModel, CollisionShape, Obstacle, RobotConfig};
use whole_body_servo::sim::robot_state::SimRobot;

#[path = "../tests/collision_support/mod.rs"]
mod collision_support;

fn setup(
    mode: Mode,
    reuse: bool,
    fixed: bool,
    solver: SolverKind,
) -> (Controller, Vec<f64>, Isometry3<f64>) {
    let cfg =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (_, chain) = cfg.load_chain().unwrap();
    let q = cfg.configuration("pregrasp", &chain).unwrap();
    let mut ws = ChainWorkspace::new(&chain);
    let pose = *compute_forward_kinematics(&chain, &mut ws, &q).unwrap();
    let mut params = ControlParams::from_yaml_file(
        concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml"),
        &chain,
    )
    .unwrap();
    params.mode = mode;
    params.solver_reuse = reuse;
    params.solver_fixed_structure = fixed;
    params.solver = solver;
    let goal = Isometry3::from_parts(
        Translation3::from(pose.translation.vector + Vector3::new(0.1, -0.25, -0.13)),
        UnitQuaternion::from_rotation_matrix(&pose.rotation),
    );
    (Controller::new(chain, params).unwrap(), q, goal)
}

/// `setup(ArmBase)` with the collision model and a table in reach.
fn setup_collision(solver: SolverKind) -> (Controller, Vec<f64>, Isometry3<f64>) {
    let (ctl, q, goal) = setup(Mode::ArmBase, true, false, solver);
    let cfg =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (model, chain) = cfg.load_chain().unwrap();
    let collision = CollisionModel::new(&model, &chain, &cfg.collision_options().unwrap()).unwrap();
    let mut ctl = Controller::with_collision_model(chain, ctl.params().clone(), collision).unwrap();
    let table = Obstacle::new(
        "table",
        CollisionShape::Box {
            size: [0.6, 0.9, 0.65],
        },
        IsometryMatrix3::translation(0.68, 0.0, 0.325),
    )
    .unwrap();
    ctl.obstacles_mut().unwrap().push(table);
    (ctl, q, goal)
}

/// Draws the next goal (in the odometry frame, where the robot started).
type GoalDraw = Box<dyn FnMut(&mut ChaCha8Rng) -> Isometry3<f64>>;

/// A closed loop of `ctl` on the ideal kinematic robot from `q0`, toward a new goal
/// every 10 s: in the base frame (MBot's ids), or fixed in the world with the
/// controller's obstacles (given to it in its base frame each tick).
struct ClosedLoop {
    ctl: Controller,
    robot: SimRobot,
    q: Vec<f64>,
    /// The goal in the base frame, or `odom_T_goal` with `world_obstacles`.
    goal: Isometry3<f64>,
    draw: GoalDraw,
    /// The obstacles' poses in odom, when the goal and they are fixed in the world.
    world_obstacles: Option<Vec<IsometryMatrix3<f64>>>,
    rng: ChaCha8Rng,
    tick: usize,
}

impl ClosedLoop {
    /// MBot's loop: goals in front of the robot.
    fn new(ctl: Controller, q0: Vec<f64>) -> Self {
        let draw: GoalDraw = Box::new(|rng| {
            Isometry3::from_parts(
                Translation3::new(
                    rng.random_range(0.45..0.75),
                    rng.random_range(-0.3..0.3),
                    rng.random_range(0.75..1.0),
                ),
                UnitQuaternion::from_euler_angles(0.0, 1.4, 0.0),
            )
        });
        Self::with_goals(ctl, q0, draw, false)
    }

    /// The loop with goals from `draw`, fixed in the world with the obstacles when `world`.
    fn with_goals(ctl: Controller, q0: Vec<f64>, draw: GoalDraw, world: bool) -> Self {
        let params = ctl.params();
        let robot = SimRobot::new(ctl.chain().position_limits(), params.base_kind, &q0, 0.0)
            .expect("simulated robot");
        let world_obstacles = world.then(|| ctl.obstacles().iter().map(|o| *o.pose()).collect());
        Self {
            ctl,
            robot,
            q: q0,
            goal: Isometry3::identity(),
            draw,
            world_obstacles,
            rng: ChaCha8Rng::seed_from_u64(1),
            tick: 0,
        }
    }

    /// One tick of the loop; returns the controller tick's wall time.
    fn step(&mut self) -> Duration {
        let dt = self.ctl.params().dt();
        if self.tick % (10.0 / dt) as usize == 0 {
            self.goal = (self.draw)(&mut self.rng);
        }
        self.tick += 1;
        self.q.copy_from_slice(self.robot.joint_positions());
        let goal = match (&self.world_obstacles, self.ctl.obstacles_mut()) {
            (Some(world), obstacles) => {
                let base_t_odom = self.robot.base().odom_t_base().inverse();
                let matrix = IsometryMatrix3::from_parts(
                    base_t_odom.translation,
                    base_t_odom.rotation.to_rotation_matrix(),
                );
                for (o, w) in obstacles.into_iter().flatten().zip(world) {
                    let _ = o.set_pose(matrix * w);
                }
                base_t_odom * self.goal
            }
            (None, _) => self.goal,
        };
        let start = Instant::now();
        let out = self.ctl.tick(std::hint::black_box(&self.q), &goal, None);
        let time = start.elapsed();
        self.robot
            .apply(&out.joint_velocities, out.base_velocity, dt);
        time
    }
}

/// TIAGo's loop (see the module docs): arm + differential base, dense solver,
/// self-collision on, a table 0.72 m high in front.
fn tiago_loop() -> ClosedLoop {
    let collision = collision_support::tiago_collision_sampled(2000, 3);
    let chain = collision.chain().clone();
    let params = ControlParams::default_for(&chain, Mode::ArmBase, BaseKind::Differential);
    assert_eq!(params.solver, SolverKind::Dense);
    assert!(params.self_collision);
    // TIAGo's arm bent in front of it (torso 20 cm up), 6 cm from its body.
    let q0 = vec![0.2, 0.6, -0.8, -0.3, 1.8, -1.4, 0.8, 0.0];
    let mut ctl = Controller::with_collision_model(chain.clone(), params, collision).unwrap();
    let table = Obstacle::new(
        "table",
        CollisionShape::Box {
            size: [0.8, 1.2, 0.04],
        },
        IsometryMatrix3::translation(0.85, 0.0, 0.7),
    )
    .unwrap();
    ctl.obstacles_mut().unwrap().push(table);
    let limits = chain.position_limits();
    let start = q0.clone();
    let mut ws = ChainWorkspace::new(&chain);
    let draw: GoalDraw = Box::new(move |rng| {
        let q: Vec<f64> = start
            .iter()
            .zip(&limits)
            .map(|(q, l)| l.clamp(q + rng.random_range(-0.5..0.5)))
            .collect();
        let pose = *compute_forward_kinematics(&chain, &mut ws, &q).unwrap();
        Isometry3::from_parts(
            pose.translation,
            UnitQuaternion::from_rotation_matrix(&pose.rotation),
        )
    });
    let mut closed_loop = ClosedLoop::with_goals(ctl, q0, draw, true);
    let out = closed_loop
        .ctl
        .tick(&closed_loop.q, &Isometry3::identity(), None);
    assert!(out.status.is_ok(), "{out:?}");
    closed_loop
}

fn bench_tick(c: &mut Criterion) {
    use SolverKind::{Clarabel, Dense};
    for (id, mode, reuse, fixed, solver) in [
        ("tick/arm", Mode::Arm, true, false, Clarabel),
        ("tick/arm_base", Mode::ArmBase, true, false, Clarabel),
        (
            "tick_rebuild/arm_base",
            Mode::ArmBase,
            false,
            false,
            Clarabel,
        ),
        (
            "tick_fixed_structure/arm_base",
            Mode::ArmBase,
            true,
            true,
            Clarabel,
        ),
        ("tick_dense/arm", Mode::Arm, true, false, Dense),
        ("tick_dense/arm_base", Mode::ArmBase, true, false, Dense),
    ] {
        let (mut ctl, q, goal) = setup(mode, reuse, fixed, solver);
        assert!(ctl.tick(&q, &goal, None).status.is_ok());
        c.bench_function(id, |b| {
            b.iter(|| ctl.tick(std::hint::black_box(&q), &goal, None).status)
        });
    }
    for (id, solver) in [
        ("tick/arm_base_collision", Clarabel),
        ("tick_dense/arm_base_collision", Dense),
    ] {
        let (mut ctl, q, goal) = setup_collision(solver);
        let out = ctl.tick(&q, &goal, None);
        assert!(out.status.is_ok() && out.collision_rows > 0, "{out:?}");
        c.bench_function(id, |b| {
            b.iter(|| ctl.tick(std::hint::black_box(&q), &goal, None).status)
        });
    }
}

fn bench_closed_loop(c: &mut Criterion) {
    use SolverKind::{Clarabel, Dense};
    for (id, collision, solver) in [
        ("tick_loop/arm_base", false, Clarabel),
        ("tick_loop_dense/arm_base", false, Dense),
        ("tick_loop/arm_base_collision", true, Clarabel),
        ("tick_loop_dense/arm_base_collision", true, Dense),
    ] {
        let (ctl, q, _) = if collision {
            setup_collision(solver)
        } else {
            setup(Mode::ArmBase, true, false, solver)
        };
        let mut closed_loop = ClosedLoop::new(ctl, q);
        c.bench_function(id, |b| {
            b.iter_custom(|iters| (0..iters).map(|_| closed_loop.step()).sum())
        });
    }
    let mut tiago = tiago_loop();
    c.bench_function("tick/tiago_collision", |b| {
        b.iter_custom(|iters| (0..iters).map(|_| tiago.step()).sum())
    });
}

criterion_group!(benches, bench_tick, bench_closed_loop);
criterion_main!(benches);

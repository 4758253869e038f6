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
//! `cargo bench --bench control`

use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::IsometryMatrix3;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::control::{ControlParams, Controller, Mode, SolverKind};
use whole_body_servo::kinematics::{ChainWorkspace, compute_forward_kinematics};
use whole_body_servo::model::{CollisionModel, CollisionShape, Obstacle, RobotConfig};
use whole_body_servo::sim::robot_state::SimRobot;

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

/// A closed loop of `ctl` on the ideal kinematic robot from pregrasp, toward a new goal
/// in front of the robot (base frame) every 10 s.
struct ClosedLoop {
    ctl: Controller,
    robot: SimRobot,
    q: Vec<f64>,
    goal: Isometry3<f64>,
    rng: ChaCha8Rng,
    tick: usize,
}

impl ClosedLoop {
    fn new(ctl: Controller, q0: Vec<f64>) -> Self {
        let params = ctl.params();
        let robot = SimRobot::new(ctl.chain().position_limits(), params.base_kind, &q0, 0.0)
            .expect("simulated robot");
        Self {
            ctl,
            robot,
            q: q0,
            goal: Isometry3::identity(),
            rng: ChaCha8Rng::seed_from_u64(1),
            tick: 0,
        }
    }

    /// One tick of the loop; returns the controller tick's wall time.
    fn step(&mut self) -> Duration {
        let dt = self.ctl.params().dt();
        if self.tick % (10.0 / dt) as usize == 0 {
            self.goal = Isometry3::from_parts(
                Translation3::new(
                    self.rng.random_range(0.45..0.75),
                    self.rng.random_range(-0.3..0.3),
                    self.rng.random_range(0.75..1.0),
                ),
                UnitQuaternion::from_euler_angles(0.0, 1.4, 0.0),
            );
        }
        self.tick += 1;
        self.q.copy_from_slice(self.robot.joint_positions());
        let start = Instant::now();
        let out = self
            .ctl
            .tick(std::hint::black_box(&self.q), &self.goal, None);
        let time = start.elapsed();
        self.robot
            .apply(&out.joint_velocities, out.base_velocity, dt);
        time
    }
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
}

criterion_group!(benches, bench_tick, bench_closed_loop);
criterion_main!(benches);

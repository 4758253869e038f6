//! Tick time of the controller over a long closed loop (the worst case beside the
//! median, which the criterion benches do not give): MBot, arm + omnidirectional base,
//! on the ideal kinematic robot, toward a new goal in front of it every 10 s (seed 1),
//! 10⁵ ticks. With `--collision`: self-collision on and a table in reach (as
//! `tick/arm_base_collision`). The solver is `config/mbot.yaml`'s (`solver: dense`);
//! `--clarabel` runs the reference solver instead. Prints p50, p99, p99.9
//! and max of `TickOutput::tick_time`, the p50 of the solver's share (`solve_time`), and
//! the ticks on which the dense solver fell back to Clarabel.
//!
//! `cargo run --release --example tick_latency [-- --collision] [--clarabel]`

use nalgebra::{Isometry3, IsometryMatrix3, Translation3, UnitQuaternion};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::control::{ControlParams, Controller, Mode, SolverKind};
use whole_body_servo::model::{CollisionModel, CollisionShape, Obstacle, RobotConfig};
use whole_body_servo::sim::robot_state::SimRobot;

const TICKS: usize = 100_000;

fn main() {
    let repo = env!("CARGO_MANIFEST_DIR");
    let cfg = RobotConfig::from_file(format!("{repo}/robots/mbot.yaml")).expect("robot config");
    let (model, chain) = cfg.load_chain().expect("chain");
    let q0 = cfg.configuration("pregrasp", &chain).expect("pregrasp");
    let mut params =
        ControlParams::from_yaml_file(format!("{repo}/config/mbot.yaml"), &chain).expect("params");
    params.mode = Mode::ArmBase;
    if std::env::args().any(|a| a == "--clarabel") {
        params.solver = SolverKind::Clarabel;
    }
    let collision = std::env::args().any(|a| a == "--collision");
    let mut ctl = if collision {
        let geometry = CollisionModel::new(&model, &chain, &cfg.collision_options().unwrap())
            .expect("collision model");
        let mut c = Controller::with_collision_model(chain.clone(), params.clone(), geometry)
            .expect("controller");
        let table = Obstacle::new(
            "table",
            CollisionShape::Box {
                size: [0.6, 0.9, 0.65],
            },
            IsometryMatrix3::translation(0.68, 0.0, 0.325),
        )
        .expect("table");
        c.obstacles_mut().expect("collision model").push(table);
        c
    } else {
        Controller::new(chain.clone(), params.clone()).expect("controller")
    };
    let mut robot =
        SimRobot::new(chain.position_limits(), params.base_kind, &q0, 0.0).expect("robot");
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let dt = params.dt();
    let goal_ticks = (10.0 / dt) as usize;
    let mut goal = Isometry3::identity();
    let mut q = q0.clone();
    let mut times = Vec::with_capacity(TICKS);
    let mut solve_times = Vec::with_capacity(TICKS);
    let mut fallbacks = 0;
    let mut iterations = 0u64;
    let mut search_times = Vec::new();
    for k in 0..TICKS {
        if k % goal_ticks == 0 {
            // In the base frame (the table moves with the base here).
            goal = Isometry3::from_parts(
                Translation3::new(
                    rng.random_range(0.45..0.75),
                    rng.random_range(-0.3..0.3),
                    rng.random_range(0.75..1.0),
                ),
                UnitQuaternion::from_euler_angles(0.0, 1.4, 0.0),
            );
        }
        q.copy_from_slice(robot.joint_positions());
        let out = ctl.tick(&q, &goal, None);
        times.push(out.tick_time.as_secs_f64() * 1e6);
        if out.ik_searching || out.ik_plan_held {
            search_times.push((out.ik_searching, out.tick_time.as_secs_f64() * 1e6));
        }
        solve_times.push(out.solve_time.as_secs_f64() * 1e6);
        fallbacks += usize::from(out.solver_fallbacks > 0);
        iterations += u64::from(out.iterations);
        robot.apply(&out.joint_velocities, out.base_velocity, dt);
    }
    let searching: Vec<f64> = search_times.iter().filter(|s| s.0).map(|s| s.1).collect();
    println!(
        "searching ticks {}, max {:.0} µs; plan-held ticks {}",
        searching.len(),
        searching.iter().fold(0.0_f64, |m, x| m.max(*x)),
        search_times.len() - searching.len()
    );
    times.sort_by(f64::total_cmp);
    solve_times.sort_by(f64::total_cmp);
    let at = |f: f64| times[((times.len() - 1) as f64 * f) as usize];
    println!(
        "collision {collision}, solver {:?}: {TICKS} ticks, p50 {:.0} µs, p99 {:.0} µs, \
         p99.9 {:.0} µs, max {:.0} µs; solve p50 {:.0} µs, {:.1} iterations a tick; \
         {fallbacks} ticks fell back",
        ctl.params().solver,
        at(0.5),
        at(0.99),
        at(0.999),
        times[times.len() - 1],
        solve_times[solve_times.len() / 2],
        iterations as f64 / TICKS as f64,
    );
}

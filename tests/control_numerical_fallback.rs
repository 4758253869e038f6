//! Near-degenerate barrier cones (a joint a hair from its limit while an IK plan pulls
//! it along the limit) made Clarabel stop on a numerical error, and the robot froze
//! with zero commands. The controller now rebuilds the solver once and, if the full
//! program still fails, solves it without its barrier cones (`solved_without_barriers`).
//! These two trials of the experiments (ideal loop) hit that case: the first needs the
//! barrier-free program for one tick, the second is cured by the rebuild.

use whole_body_servo::control::{Controller, TickStatus};
use whole_body_servo::sim::experiment::{ExperimentSetup, RunOptions, trial_spec};
use whole_body_servo::sim::scenario::all_scenarios;

fn statuses(scenario: &str, seed: u64, trials: usize, index: usize) -> (Vec<TickStatus>, bool) {
    let setup = ExperimentSetup::load(
        concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml"),
        concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml"),
    )
    .unwrap();
    let sc = all_scenarios()
        .into_iter()
        .find(|s| s.name == scenario)
        .unwrap();
    let opts = RunOptions {
        trials: Some(trials),
        seed,
        traced_trials: 0,
    };
    let spec = trial_spec(&setup, &sc, index, &opts).unwrap();
    let limits = setup.chain.position_limits();
    let mut ctl = Controller::new(setup.chain.clone(), spec.params.clone()).unwrap();
    let dt = spec.params.dt();
    let mut q = spec.start.clone();
    let mut seen = Vec::new();
    for _ in 0..(60.0 / dt) as usize {
        // Reached: the true pose by FK of the integrated joints, not the controller's flag.
        let mut ws = whole_body_servo::kinematics::ChainWorkspace::new(&setup.chain);
        let ee =
            whole_body_servo::kinematics::compute_forward_kinematics(&setup.chain, &mut ws, &q)
                .unwrap();
        let p_err = (ee.translation.vector - spec.goal.translation.vector).norm();
        let r_err = nalgebra::UnitQuaternion::from_rotation_matrix(&ee.rotation)
            .angle_to(&spec.goal.rotation);
        if p_err <= spec.params.position_tolerance && r_err <= spec.params.orientation_tolerance {
            return (seen, true);
        }
        let out = ctl.tick(&q, &spec.goal, None);
        seen.push(out.status);
        for (i, qi) in q.iter_mut().enumerate() {
            let next = *qi + out.joint_velocities[i] * dt;
            assert!(
                limits[i].contains(next),
                "joint {i} commanded out of its limits ({next}) after {:?}",
                out.status
            );
            *qi = next;
        }
    }
    (seen, false)
}

#[test]
fn a_numerical_failure_of_the_barrier_program_does_not_freeze_the_arm() {
    for (scenario, seed, trials, index) in
        [("arm-realistic", 2, 50, 33), ("arm-random", 1, 100, 99)]
    {
        let (seen, reached) = statuses(scenario, seed, trials, index);
        let bad: Vec<_> = seen.iter().filter(|s| !s.is_ok()).collect();
        assert!(
            bad.is_empty(),
            "{scenario} #{index}: {} failed ticks: {:?}",
            bad.len(),
            bad.first()
        );
        assert!(reached, "{scenario} #{index}: goal not reached in 60 s");
        let fallbacks = seen
            .iter()
            .filter(|s| **s == TickStatus::SolvedWithoutBarriers)
            .count();
        println!(
            "{scenario} #{index}: {} ticks, {fallbacks} without barriers",
            seen.len()
        );
    }
}

/// The fallback itself, forced: a joint inside its repulsion zone (exponential cones in
/// the program) and an iteration cap that the full program cannot meet but the
/// barrier-free one can. The tick then reports `solved_without_barriers`, and its
/// command still keeps every joint inside its limits (the bounds hold without the cones).
#[test]
fn an_iteration_limit_of_the_barrier_program_falls_back_to_the_bounds() {
    let setup = ExperimentSetup::load(
        concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml"),
        concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml"),
    )
    .unwrap();
    let chain = setup.chain.clone();
    let limits = chain.position_limits();
    let mut q = setup.robot.configuration("pregrasp", &chain).unwrap();
    q[1] = limits[1].lower + 0.02;
    q[3] = limits[3].upper - 0.01;
    let mut ws = whole_body_servo::kinematics::ChainWorkspace::new(&chain);
    let ee = whole_body_servo::kinematics::compute_forward_kinematics(&chain, &mut ws, &q).unwrap();
    let ee = nalgebra::Isometry3::from_parts(
        ee.translation,
        nalgebra::UnitQuaternion::from_rotation_matrix(&ee.rotation),
    );
    let goal = nalgebra::Translation3::new(0.15, -0.1, -0.1) * ee;
    let mut fell_back = None;
    for max_iter in 1..40 {
        let mut params = setup.params.clone();
        params.mode = whole_body_servo::control::Mode::Arm;
        params.base_kind = whole_body_servo::model::BaseKind::None;
        params.solver_max_iter = max_iter;
        params.solver_time_limit = 10.0;
        let mut ctl = Controller::new(chain.clone(), params).unwrap();
        let out = ctl.tick(&q, &goal, None).clone();
        if out.status == TickStatus::SolvedWithoutBarriers {
            for (i, v) in out.joint_velocities.iter().enumerate() {
                let next = q[i] + v * ctl.params().dt();
                assert!(
                    limits[i].contains(next),
                    "joint {i} commanded to {next}, outside its limits, by the fallback"
                );
            }
            assert!(out.joint_velocities.iter().any(|v| v.abs() > 1e-4));
            fell_back = Some(max_iter);
            break;
        }
    }
    let max_iter = fell_back.expect("no iteration cap made the barrier program fall back");
    println!("fallback at solver_max_iter = {max_iter}");
}

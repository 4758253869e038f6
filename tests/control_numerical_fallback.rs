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
        let out = ctl.tick(&q, &spec.goal, None);
        seen.push(out.status);
        if out.within_tolerance {
            return (seen, true);
        }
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

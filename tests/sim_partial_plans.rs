//! The posture planner's partial plans (`ik_partial_gain`, arm mode): a stall search
//! that finds no IK solution of the goal clear of collisions plans for the nearest start
//! that ended short of it, and tracking finishes from there.

mod sim_support;

use sim_support::{CONFIG, ROBOT, spec};
use whole_body_servo::control::Mode;
use whole_body_servo::sim::experiment::ExperimentSetup;
use whole_body_servo::sim::{FailureCause, TrialResult, TrialSpec, run_trial_with_collision};

fn run(setup: &ExperimentSetup, spec: &TrialSpec) -> TrialResult {
    run_trial_with_collision(
        &setup.chain,
        setup.camera.as_ref(),
        setup.collision.as_ref(),
        spec,
    )
    .unwrap()
}

#[test]
fn a_goal_at_the_edge_of_reach_as_perceived_is_reached_through_a_partial_plan() {
    // real-arm-front-robust, seed 6, trial 1 (seeded: exact for this code): the goal as
    // perceived — shifted by the trial's calibration error — has no IK solution 2 cm
    // clear of the body, the measured error hovers at 15 cm, and without partial plans
    // every stall search comes back empty until the 15 s stall check.
    let setup = ExperimentSetup::load(ROBOT, CONFIG).unwrap();
    assert_eq!(setup.params.ik_partial_gain, 0.5, "the default");
    let with = spec(&setup, "real-arm-front-robust", 6, 1);
    assert_eq!(with.params.mode, Mode::Arm);
    let mut without = with.clone();
    without.params.ik_partial_gain = 0.0;
    let (on, off) = (run(&setup, &with), run(&setup, &without));
    assert!(on.success, "{on:?}");
    assert!(!on.collided && on.min_clearance > 0.0, "{on:?}");
    assert_eq!(off.failure, Some(FailureCause::LocalMinimum), "{off:?}");
    assert!(off.final_position_error > 0.10, "{off:?}");
}

#[test]
fn goals_the_search_solves_and_arm_base_trials_do_not_change() {
    // Partial plans are only a fallback: where a search finds an IK solution (every
    // arm-realistic goal here) and in arm + base mode (the whole-body IK is the
    // fallback there) a trial is the same, tick for tick, with them on and off.
    let setup = ExperimentSetup::load(ROBOT, CONFIG).unwrap();
    for (name, trials) in [("arm-realistic", 0..6), ("real-base-front-robust", 0..3)] {
        for index in trials {
            let with = spec(&setup, name, 1, index);
            let mut without = with.clone();
            without.params.ik_partial_gain = 0.0;
            let (on, off) = (run(&setup, &with), run(&setup, &without));
            assert_eq!(on, off, "{name} #{index}");
        }
    }
}

//! The posture planner's look-ahead (`ik_look_ahead`, arm mode): each new goal is
//! searched at once, and where the configuration Cartesian tracking would lead to
//! collides, the arm is pulled toward a clear IK solution from the first ticks instead
//! of creeping along the self-collision dampers into a stall. Where the way is open
//! the look-ahead changes nothing at all.
//!
//! The trials are the experiments' own (MBot, self-collision avoidance on, from
//! `pregrasp`) on the ideal simulator: the goal exact on tf, no joint faults.

mod sim_support;

use sim_support::{CONFIG, ROBOT, idealise};
use whole_body_servo::sim::experiment::ExperimentSetup;
use whole_body_servo::sim::{TrialResult, TrialSpec, run_trial_observed};

/// Trial `index` of scenario `name` (seed 1) on the ideal simulator ([`idealise`]).
fn ideal_spec(setup: &ExperimentSetup, name: &str, index: usize) -> TrialSpec {
    let mut spec = sim_support::spec(setup, name, 1, index);
    idealise(&mut spec.faults, &mut spec.ee_source, &mut spec.gaze);
    spec
}

/// What a trial did, and from which tick an IK plan was held (none: `None`), and
/// whether its first tick searched.
fn run(setup: &ExperimentSetup, spec: &TrialSpec) -> (TrialResult, Option<usize>, bool) {
    let (mut tick, mut first_plan, mut first_searched) = (0, None, None);
    let result = run_trial_observed(
        &setup.chain,
        setup.camera.as_ref(),
        setup.collision.as_ref(),
        spec,
        &mut |ctl| {
            let out = ctl.output();
            first_searched.get_or_insert(out.ik_searching);
            if out.ik_plan_held && first_plan.is_none() {
                first_plan = Some(tick);
            }
            tick += 1;
        },
    )
    .unwrap();
    (result, first_plan, first_searched == Some(true))
}

#[test]
fn a_goal_low_on_the_arms_side_is_planned_for_at_once_instead_of_after_a_stall() {
    let setup = ExperimentSetup::load(ROBOT, CONFIG).unwrap();
    let rate = setup.params.rate;
    // A goal low on the arm's side, in the camera's view from pregrasp (gripper at
    // about (0.52, 0.34, 0.44) m): tracking folds the wrist into the elbow, whose
    // damper holds it ~20 cm short until a stall calls for the other IK branch.
    // The first such goal of real-arm-front-robust (seed 1), from the project's
    // pregrasp (the real-like rows start lower, out of the camera's view).
    let mut with = (0..20)
        .map(|i| ideal_spec(&setup, "real-arm-front-robust", i))
        .find(|s| s.goal.translation.z < 0.5 && s.goal.translation.y > 0.3)
        .expect("a low goal on the arm's side");
    with.start = setup.robot.configuration("pregrasp", &setup.chain).unwrap();
    let g = with.goal.translation.vector;
    assert!(g.z < 0.5 && g.y > 0.3, "the low left goal: {g}");
    with.params.ik_look_ahead = true;
    let mut without = with.clone();
    without.params.ik_look_ahead = false;

    let (fast, fast_plan, searched) = run(&setup, &with);
    let (slow, slow_plan, _) = run(&setup, &without);
    assert!(fast.success && slow.success, "{fast:?}\n{slow:?}");
    assert!(searched, "the look-ahead search begins on the first tick");
    // The plan is taken within the first second (the search runs over a few ticks),
    // not after tracking stalled.
    let fast_plan = fast_plan.expect("a plan");
    assert!(
        (fast_plan as f64) < rate,
        "planned at tick {fast_plan} with the look-ahead"
    );
    let slow_plan = slow_plan.expect("a plan after the stall");
    assert!(
        slow_plan as f64 > 2.0 * rate,
        "without it the plan came at tick {slow_plan}"
    );
    assert!(
        fast.time < 0.7 * slow.time,
        "{} s with the look-ahead, {} s without",
        fast.time,
        slow.time
    );
    assert_eq!((fast.collided, slow.collided), (false, false));
}

#[test]
fn where_the_way_is_open_the_look_ahead_changes_nothing() {
    let setup = ExperimentSetup::load(ROBOT, CONFIG).unwrap();
    let rate = setup.params.rate;
    // arm-realistic goals that tracking reaches directly (trial 2 of these is one where
    // the look-ahead takes the other IK branch; in trial 14 tracking stalls at a joint
    // limit later, and the stall's search must draw the same random starts as without
    // the look-ahead): the look-ahead searches, finds the way open, and the trial is
    // what it is without it, to the tick.
    for index in [0, 1, 3, 4, 14] {
        let mut with = ideal_spec(&setup, "arm-realistic", index);
        with.params.ik_look_ahead = true;
        let mut without = with.clone();
        without.params.ik_look_ahead = false;
        let (a, plan, searched) = run(&setup, &with);
        let (b, _, _) = run(&setup, &without);
        assert!(searched, "trial {index}: the look-ahead ran");
        assert!(
            plan.is_none_or(|tick| tick as f64 > rate),
            "trial {index}: no plan from the look-ahead"
        );
        assert!(a.success, "trial {index}: {a:?}");
        assert_eq!(a, b, "trial {index}");
    }
}

#[test]
fn in_arm_base_mode_there_is_no_look_ahead() {
    let setup = ExperimentSetup::load(ROBOT, CONFIG).unwrap();
    let spec = ideal_spec(&setup, "base-front", 0);
    let (result, _, searched) = run(&setup, &spec);
    assert!(result.success, "{result:?}");
    assert!(!searched, "arm_base: the base opens other ways");
}

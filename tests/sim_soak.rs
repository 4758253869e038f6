//! The soak in the test command: 10⁵ closed-loop ticks of the controller on the
//! simulator (random goals in and beyond reach that jump, starts at the joint limits,
//! encoder noise beyond them, marker noise, goal drop-outs), judged on the applied
//! commands and the simulated state — `whole_body_servo soak` with its defaults but
//! for the length (the README gives the 10⁶-tick figures).

mod common;

use whole_body_servo::control::Mode;
use whole_body_servo::sim::experiment::ExperimentSetup;
use whole_body_servo::sim::soak::{SoakOptions, soak};

#[test]
fn a_hundred_thousand_ticks_without_a_violation_and_with_bounded_memory() {
    let setup = ExperimentSetup::load(
        concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml"),
        concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml"),
    )
    .unwrap();
    let ticks: u64 = std::env::var("SOAK_TICKS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000);
    let options = SoakOptions {
        ticks,
        seed: 7,
        mode: Mode::ArmBase,
        ..SoakOptions::default()
    };
    let r = soak(&setup, &options, &|_| {}).unwrap();
    eprintln!("{}", serde_json::to_string_pretty(&r).unwrap());
    assert_eq!(r.ticks, ticks);
    assert!(
        r.goals_reached > 10,
        "the episodes reached {} goals",
        r.goals_reached
    );
    assert_eq!(r.non_finite_commands, 0);
    assert_eq!(r.bound_violations, 0);
    assert_eq!(r.limit_violations, 0);
    assert_eq!(r.solver_failures, 0);
    // No command beyond a·Δt, not even one a collision row needed: 3 here and 96 in 10⁶
    // ticks (seed 1) before the damper rows yielded at a conflict only as far as the
    // clamped command needs and the rows of the features the last command turns toward
    // came in (`DamperRows::push_lookahead`); 0 in 10⁶ ticks since (seeds 1 and 2).
    assert_eq!(
        r.acceleration_violations,
        0,
        "{} commands beyond a·Δt in {} ticks ({} reported as a conflict; largest ratio {:.2})",
        r.acceleration_violations,
        r.ticks,
        r.acceleration_conflicts_reported,
        r.max_acceleration_ratio
    );
    // Bounded memory: what the first tenth of the episodes used is all the rest needs.
    let growth = r
        .rss_end_bytes
        .saturating_sub(r.rss_after_first_tenth_bytes);
    assert!(growth < 16 << 20, "resident memory grew by {growth} bytes");
}

/// A robot with continuous joints in the chain (PR2's right arm: the forearm and wrist
/// rolls) soaks too: its starts put those joints anywhere within two turns (random
/// starts drew from (−∞, ∞) and panicked), and `config/mbot.yaml` copied to it loads.
#[test]
fn a_robot_with_continuous_joints_soaks_from_starts_beyond_a_turn() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = common::test_model("pr2.urdf");
    let robot = dir.path().join("pr2.yaml");
    std::fs::write(
        &robot,
        format!(
            "robot: pr2\nurdf: {urdf}\nbase_link: base_footprint\n\
             tip_link: r_gripper_tool_frame\nbase: omnidirectional\n\
             configurations:\n  pregrasp: {{torso_lift_joint: 0.1, r_shoulder_pan_joint: -0.5, \
             r_shoulder_lift_joint: 0.2, r_upper_arm_roll_joint: -1.0, r_elbow_flex_joint: -1.5, \
             r_forearm_roll_joint: 7.0, r_wrist_flex_joint: -0.5, r_wrist_roll_joint: -6.5}}\n"
        ),
    )
    .unwrap();
    let control = dir.path().join("pr2_control.yaml");
    std::fs::write(
        &control,
        common::mbot_config_for(
            &urdf,
            "base_footprint",
            "r_gripper_tool_frame",
            &["self_collision: false"],
        ),
    )
    .unwrap();
    let setup = ExperimentSetup::load(&robot, &control).unwrap();
    for mode in [Mode::Arm, Mode::ArmBase] {
        let options = SoakOptions {
            ticks: 6_000,
            seed: 3,
            mode,
            episode_ticks: 600,
        };
        let r = soak(&setup, &options, &|_| {}).unwrap();
        assert_eq!(r.ticks, 6_000);
        assert_eq!(r.non_finite_commands, 0, "{mode:?}");
        assert_eq!(r.bound_violations, 0, "{mode:?}");
        assert_eq!(r.limit_violations, 0, "{mode:?}");
        assert_eq!(
            r.solver_failures, 0,
            "{mode:?}: {:?}",
            r.solver_failure_statuses
        );
        assert!(r.goals_reached > 0, "{mode:?}: no goal reached");
    }
}

//! The soak in the test command: 10⁵ closed-loop ticks of the controller on the
//! simulator (random goals in and beyond reach that jump, starts at the joint limits,
//! encoder noise beyond them, marker noise, goal drop-outs), judged on the applied
//! commands and the simulated state — `whole_body_servo soak` with its defaults but
//! for the length (the README gives the 10⁶-tick figures).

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
    // Commands beyond a·Δt: only where a collision row had to win over the
    // acceleration limits (reported by the tick, `acceleration_conflict`), and rare —
    // measured 3 in the 10⁵ ticks here and 96 in 10⁶ (seed 1; before the damper rows'
    // yielding at a conflict and the heading domain's yielding, 848 in 10⁶): pairs about
    // d_safe/2 apart, held or pushed apart, that no command within the limits keeps there
    // as the links turn. Issue #11 is open for them.
    assert_eq!(
        r.acceleration_violations, r.acceleration_conflicts_reported,
        "commands beyond a·Δt that the controller did not report as a conflict"
    );
    assert!(
        r.acceleration_violations * 10_000 <= r.ticks,
        "{} commands beyond a·Δt in {} ticks (largest ratio {:.2})",
        r.acceleration_violations,
        r.ticks,
        r.max_acceleration_ratio
    );
    // Bounded memory: what the first tenth of the episodes used is all the rest needs.
    let growth = r
        .rss_end_bytes
        .saturating_sub(r.rss_after_first_tenth_bytes);
    assert!(growth < 16 << 20, "resident memory grew by {growth} bytes");
}

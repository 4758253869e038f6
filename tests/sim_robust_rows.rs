//! #12 item 6: with every fix on, the `-robust` rows reach ≥ 95 % over 100 trials on
//! each of three seeds, and their median time to goal is no worse than the matching
//! simulation row's (same start, same mode, ideal simulator) by more than 50 %.
//! Seeded, so the counts are exact for this code.

mod sim_support;

use sim_support::run_rows;
use whole_body_servo::sim::experiment::ScenarioOutcome;

/// Each robust row and the simulation row it is timed against.
const ROWS: [(&str, &str); 3] = [
    ("real-arm-front-robust", "arm-realistic"),
    ("real-base-front-robust", "base-front"),
    ("real-base-side-robust", "base-side"),
];

fn run(seed: u64) -> Vec<ScenarioOutcome> {
    let names: Vec<&str> = ROWS.iter().flat_map(|&(r, s)| [r, s]).collect();
    run_rows(&names, None, seed)
}

fn check(seed: u64) {
    let out = run(seed);
    let row = |name: &str| {
        out.iter()
            .find(|o| o.summary.name == name)
            .unwrap_or_else(|| panic!("{name} ran"))
    };
    for (robust, simulated) in ROWS {
        let r = &row(robust).summary;
        let s = &row(simulated).summary;
        assert_eq!(r.trials, 100, "{robust}");
        assert!(
            r.success_rate >= 0.95,
            "seed {seed}: {robust} {}/{} ({:?})",
            r.successes,
            r.trials,
            r.failures
        );
        let (rt, st) = (r.median_time_s.unwrap(), s.median_time_s.unwrap());
        assert!(
            rt <= 1.5 * st,
            "seed {seed}: {robust} median {rt} s against {simulated}'s {st} s"
        );
        assert_eq!(r.collisions, 0, "{robust}");
    }
}

#[test]
fn the_robust_rows_on_seed_1() {
    check(1);
}

#[test]
fn the_robust_rows_on_seed_2() {
    check(2);
}

#[test]
fn the_robust_rows_on_seed_3() {
    check(3);
}

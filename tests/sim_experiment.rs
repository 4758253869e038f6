//! The experiment harness: seeded determinism, small seeded runs of the paper's
//! scenarios with their success counts, the JSON and the CLI's errors.

use std::process::Command;

use whole_body_servo::sim::experiment::{
    ExperimentSetup, RunOptions, run_experiment, select_scenarios, trial_spec,
};
use whole_body_servo::sim::scenario::all_scenarios;

const ROBOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml");
const CONFIG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml");
const BIN: &str = env!("CARGO_BIN_EXE_whole_body_servo");

fn run(
    names: &[&str],
    trials: usize,
    seed: u64,
) -> Vec<whole_body_servo::sim::experiment::ScenarioOutcome> {
    let setup = ExperimentSetup::load(ROBOT, CONFIG).unwrap();
    let names: Vec<String> = names.iter().map(|s| s.to_string()).collect();
    let scenarios = select_scenarios(all_scenarios(), &names).unwrap();
    let options = RunOptions {
        trials: Some(trials),
        seed,
        traced_trials: 1,
    };
    run_experiment(&setup, &scenarios, &options, &|| {}).unwrap()
}

#[test]
fn same_seed_same_results_different_seed_different_goals() {
    let a = run(&["arm-realistic", "real-base-front-hold-marker"], 3, 42);
    let b = run(&["arm-realistic", "real-base-front-hold-marker"], 3, 42);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(
            serde_json::to_string(&x.results).unwrap(),
            serde_json::to_string(&y.results).unwrap(),
            "{}",
            x.scenario.name
        );
        assert_eq!(
            serde_json::to_string(&x.summary).unwrap(),
            serde_json::to_string(&y.summary).unwrap()
        );
    }
    let c = run(&["arm-realistic"], 3, 43);
    assert_ne!(a[0].results, c[0].results);
}

#[test]
fn unknown_scenario_is_a_usage_error() {
    let out = Command::new(BIN)
        .args(["experiment", "--scenario", "arm-nope", "--trials", "1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("arm-nope") && err.contains("arm-random"),
        "{err}"
    );
    let out = Command::new(BIN)
        .args(["experiment", "--trials", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = Command::new(BIN)
        .args([
            "experiment",
            "--config",
            "/nonexistent.yaml",
            "--trials",
            "1",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn cli_writes_the_table_json_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("summary.json");
    let plots = dir.path().join("plots");
    let out = Command::new(BIN)
        .args([
            "experiment",
            "--scenario",
            "base-front",
            "--scenario",
            "arm-realistic",
            "--trials",
            "2",
            "--seed",
            "5",
        ])
        .arg("--json")
        .arg(&json)
        .arg("--out")
        .arg(&plots)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("base-front") && table.contains("paper"),
        "{table}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let scenarios = v["scenarios"].as_array().unwrap();
    assert_eq!(scenarios.len(), 2);
    for s in scenarios {
        for key in [
            "name",
            "trials",
            "successes",
            "success_rate",
            "paper_success_rate",
            "median_time_s",
            "p95_time_s",
            "failures",
        ] {
            assert!(s.get(key).is_some(), "missing {key} in {s}");
        }
        assert_eq!(s["trials"], 2);
    }
    for name in [
        "success_rate",
        "time_to_goal",
        "convergence",
        "top_view",
        "safety",
    ] {
        for ext in ["png", "svg"] {
            let f = plots.join(format!("{name}.{ext}"));
            let len = std::fs::metadata(&f).map(|m| m.len()).unwrap_or(0);
            assert!(len > 1000, "{} is {len} bytes", f.display());
        }
    }
    let png = std::fs::read(plots.join("success_rate.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn small_seeded_runs_reach_the_paper_scenarios_goals() {
    // Seeded, so the counts are exact for this code; the bounds leave one failure of
    // slack per scenario so that a harmless numerical change does not fail the test,
    // while a broken controller, simulator or goal sampler does.
    let outcomes = run(
        &["arm-random", "arm-realistic", "base-front", "base-side"],
        10,
        1,
    );
    // Minimum successes per scenario out of 10. With self-collision avoidance, goals
    // drawn reachable without contact and the IK posture planner pulling around the
    // body: measured 10, 10, 10, 10 on this seed; one failure of slack each. No trial may
    // touch anything.
    let minimum = [
        ("arm-random", 9),
        ("arm-realistic", 9),
        ("base-front", 9),
        ("base-side", 9),
    ];
    for o in &outcomes {
        println!(
            "{}: {}/{} {:?}",
            o.summary.name, o.summary.successes, o.summary.trials, o.summary.failures
        );
    }
    for o in &outcomes {
        let s = &o.summary;
        let need = minimum
            .iter()
            .find(|(n, _)| *n == s.name)
            .map_or(9, |m| m.1);
        assert!(
            s.successes >= need,
            "{}: only {}/{} ({:?})",
            s.name,
            s.successes,
            s.trials,
            s.failures
        );
        assert_eq!(s.collisions, 0, "{}: contacts", s.name);
        assert!(s.min_clearance_m.is_some_and(|c| c > 0.0), "{s:?}");
        // A traced successful trial ends at its goal, recomputed here from the goal the
        // trial was given and the end effector the simulator traced (odom = the start's
        // base frame), not from the trial's own success figures.
        let setup = ExperimentSetup::load(ROBOT, CONFIG).unwrap();
        let options = RunOptions {
            trials: Some(10),
            seed: 1,
            traced_trials: 1,
        };
        for (index, r) in o.results.iter().enumerate() {
            let Some(last) = r.trace.last().filter(|_| r.success) else {
                continue;
            };
            let spec = trial_spec(&setup, &o.scenario, index, &options).unwrap();
            let goal = spec.goal.translation.vector;
            let gap = (nalgebra::Vector3::from(last.ee) - goal).norm();
            assert!(
                gap <= 0.01 + 1e-9,
                "{} #{index}: {gap} m from the goal",
                s.name
            );
        }
    }
    // The original node's behaviour (goal dropped when unseen) loses to holding it where
    // the arm hides the marker on its way (the side goals, from candle).
    let real = run(&["real-base-side", "real-base-side-hold-marker"], 10, 1);
    assert!(
        real[1].summary.successes > real[0].summary.successes,
        "hold + marker {} vs original {}",
        real[1].summary.successes,
        real[0].summary.successes
    );
}

#[test]
fn commands_near_the_body_stay_within_the_acceleration_limits() {
    // Judged by the simulator's own meter on the applied commands (not the controller's
    // flags): the arm folds away from pregrasp past its own body, swings between random
    // goals and reaches over, onto and beside a table, the base drives up to the table
    // and turns to goals at the side. Measured 1.00 (a ratio of 1 is a joint accelerating
    // at its limit) and no conflict on every trial of these scenarios with seed 1 — before
    // the damper rows' second stage at a conflict (`yield_at_conflict`), arm-random,
    // base-side, table-on and table-floor had conflicts with ratios up to 3.05.
    let outcomes = run(
        &[
            "arm-realistic",
            "table-base-on",
            "arm-random",
            "base-side",
            "table-on",
            "table-floor",
        ],
        10,
        1,
    );
    outcomes.iter().for_each(assert_safe);
}

/// Every command of the scenario within the acceleration limits, no conflict, no contact.
fn assert_safe(o: &whole_body_servo::sim::experiment::ScenarioOutcome) {
    let s = &o.summary;
    assert!(
        s.max_acceleration_ratio <= 1.0 + 1e-6,
        "{}: ratio {}",
        s.name,
        s.max_acceleration_ratio
    );
    assert_eq!(s.acceleration_conflicts, 0, "{}", s.name);
    assert_eq!(s.collisions, 0, "{}: contacts", s.name);
}

#[test]
fn joints_braking_to_their_limits_under_encoder_noise_keep_the_acceleration_limits() {
    // The real-robot-like model measures the joints with encoder noise (3 mrad) through
    // backlash (a 5.8 mrad dead band): the measured position can come nearer a limit
    // than the braking curve left the joint, and the hard position bound then asks for
    // more than aΔt. `joint_braking_margin` (8 mrad by default: about 2σ of the noise
    // plus half the backlash) leaves the room. With the goal's latest detection (its
    // jitter keeps these arms braking onto limits; the rows' averaged goal moves their
    // paths away from them), seeds 2 and 3 broke the limits with no margin (up to 1.73)
    // and with the former 5 mrad default (up to 1.33); without a margin they still do,
    // so the test sees what the margin is for.
    let names: Vec<String> = [
        "real-arm-front-hold",
        "real-arm-front-hold-marker",
        "real-base-front-hold-marker",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut scenarios = select_scenarios(all_scenarios(), &names).unwrap();
    for s in &mut scenarios {
        s.goal_filter = whole_body_servo::servo::goal_filter::GoalFilterKind::Latest;
    }
    let setup = ExperimentSetup::load(ROBOT, CONFIG).unwrap();
    assert!(
        setup
            .params
            .joint_braking_margin
            .iter()
            .all(|m| *m >= 0.008)
    );
    let mut no_margin = setup.clone();
    no_margin.params.joint_braking_margin.fill(0.0);
    let mut worst_without: f64 = 0.0;
    for seed in [2, 3] {
        let options = RunOptions {
            trials: Some(20),
            seed,
            traced_trials: 0,
        };
        run_experiment(&setup, &scenarios, &options, &|| {})
            .unwrap()
            .iter()
            .for_each(assert_safe);
        worst_without = run_experiment(&no_margin, &scenarios, &options, &|| {})
            .unwrap()
            .iter()
            .map(|o| o.summary.max_acceleration_ratio)
            .fold(worst_without, f64::max);
    }
    assert!(
        worst_without > 1.0 + 1e-6,
        "without the margin the noise no longer breaks the limits (ratio {worst_without}): the test would not see the margin work"
    );
}

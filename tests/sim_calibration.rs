//! The real-robot-like rows (#12 items 1 and 7): the model comes from
//! `config/real_like.yaml`, every `lost_goal` failure says what hid the marker, and a
//! bad file is a usage error naming its key. (The rows do not yet come within ±10
//! points of the paper's 80 / 90 / 75 %: see the README, "Calibration against the
//! paper", for what keeps them below; that test is added with the calibration.)

use std::process::Command;

use whole_body_servo::sim::experiment::{
    ExperimentSetup, RunOptions, ScenarioOutcome, run_experiment, select_scenarios,
};
use whole_body_servo::sim::real_like::{DEFAULT_REAL_LIKE_YAML, RealLikeConfig};
use whole_body_servo::sim::scenario::{all_scenarios, all_scenarios_with};

const ROBOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml");
const CONFIG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml");
const REPO_FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/config/real_like.yaml");
const BIN: &str = env!("CARGO_BIN_EXE_whole_body_servo");
const CALIBRATED: [&str; 3] = ["real-arm-front", "real-base-front", "real-base-side"];

fn run(trials: usize, seed: u64) -> Vec<ScenarioOutcome> {
    let setup = ExperimentSetup::load(ROBOT, CONFIG).unwrap();
    let names: Vec<String> = CALIBRATED.iter().map(|s| s.to_string()).collect();
    let scenarios = select_scenarios(all_scenarios(), &names).unwrap();
    let options = RunOptions {
        trials: Some(trials),
        seed,
        traced_trials: 0,
    };
    run_experiment(&setup, &scenarios, &options, &|| {}).unwrap()
}

#[test]
fn every_real_row_reads_the_repository_file() {
    let file = RealLikeConfig::from_file(REPO_FILE).unwrap();
    assert_eq!(
        file,
        RealLikeConfig::from_yaml_str(DEFAULT_REAL_LIKE_YAML, "built-in").unwrap()
    );
    let faults = file.faults();
    let real: Vec<_> = all_scenarios_with(&file)
        .into_iter()
        .filter(|s| s.name.starts_with("real-"))
        .collect();
    // The calibrated rows, their -hold, -hold-marker and -robust variants, the
    // moving-object rows.
    assert_eq!(real.len(), 14);
    for s in &real {
        assert_eq!(s.faults, faults, "{}", s.name);
    }
    for s in real.iter().filter(|s| CALIBRATED.contains(&s.name)) {
        assert_eq!(s.trials, 100, "{}", s.name);
        assert!(s.paper_success_rate.is_some(), "{}", s.name);
    }
}

#[test]
fn every_lost_goal_failure_says_what_hid_the_marker() {
    // Seeded: the counts are exact for this code. 10 trials a row keep it short in
    // debug builds; every lost goal must have a cause the detector saw (no `unknown`).
    for o in run(10, 1) {
        let s = &o.summary;
        let lost = s.failures.get("lost_goal").copied().unwrap_or(0);
        assert_eq!(
            s.lost_goal_reasons.values().sum::<usize>(),
            lost,
            "{}: {:?} {:?}",
            s.name,
            s.failures,
            s.lost_goal_reasons
        );
        assert!(
            !s.lost_goal_reasons.contains_key("unknown"),
            "{}: {:?}",
            s.name,
            s.lost_goal_reasons
        );
    }
}

#[test]
fn a_bad_real_like_config_is_a_usage_error_naming_the_key() {
    let dir = std::env::temp_dir().join(format!("wbs_real_like_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("real_like.yaml");
    let text = DEFAULT_REAL_LIKE_YAML.replace("latency: 0.1", "latency: -0.1");
    assert_ne!(text, DEFAULT_REAL_LIKE_YAML);
    std::fs::write(&bad, text).unwrap();
    let out = Command::new(BIN)
        .args(["experiment", "--list", "--real-like-config"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("detector.latency"), "{err}");
    let out = Command::new(BIN)
        .args(["experiment", "--list", "--real-like-config", REPO_FILE])
        .output()
        .unwrap();
    assert!(out.status.success());
    std::fs::remove_dir_all(&dir).unwrap();
}

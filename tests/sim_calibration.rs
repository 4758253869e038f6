//! The real-robot-like rows (#12 items 1 and 7): the model comes from
//! `config/real_like.yaml`, every `lost_goal` failure says what hid the marker, a bad
//! file is a usage error naming its key, the two front rows come within ±10 points of
//! the paper's 80 / 90 % (seeded), and only the rows compared with the paper are judged
//! as its experimenters judged. (The side row does not yet come near the paper's 75 %:
//! see the README, "Calibration against the paper".)

mod sim_support;

use std::process::Command;

use sim_support::run_rows;
use whole_body_servo::sim::SuccessJudge;
use whole_body_servo::sim::experiment::ScenarioOutcome;
use whole_body_servo::sim::real_like::{DEFAULT_REAL_LIKE_YAML, RealLikeConfig};
use whole_body_servo::sim::scenario::{
    OrientationSpec, REAL_FRONT_START, all_scenarios, all_scenarios_with, paper_side_from_front,
};

const REPO_FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/config/real_like.yaml");
const BIN: &str = env!("CARGO_BIN_EXE_whole_body_servo");
const CALIBRATED: [&str; 3] = ["real-arm-front", "real-base-front", "real-base-side"];

fn run(trials: usize, seed: u64) -> Vec<ScenarioOutcome> {
    run_rows(&CALIBRATED, Some(trials), seed)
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

#[test]
fn the_front_rows_come_within_ten_points_of_the_paper() {
    // #12 item 7, seeded (the counts are exact for this code): 100 trials each, the
    // paper's 80 % (arm) and 90 % (arm + base) ± 10 points, failing only for the
    // paper's reasons (calibration, the marker lost, the arm caught) and never by a
    // collision or a controller error.
    for o in run_rows(&["real-arm-front", "real-base-front"], Some(100), 1) {
        let s = &o.summary;
        let paper = s.paper_success_rate.unwrap();
        assert_eq!(s.trials, 100);
        assert!(
            (s.success_rate - paper).abs() <= 0.10 + 1e-9,
            "{}: {} % against the paper's {} %: {:?}",
            s.name,
            100.0 * s.success_rate,
            100.0 * paper,
            s.failures
        );
        for cause in s.failures.keys() {
            assert!(
                ["calibration", "lost_goal", "local_minimum", "joint_limit"]
                    .contains(&cause.as_str()),
                "{}: {cause} {:?}",
                s.name,
                s.failures
            );
        }
        assert_eq!(s.collisions, 0, "{}", s.name);
    }
}

#[test]
fn only_the_rows_compared_with_the_paper_are_judged_by_eye() {
    let model = RealLikeConfig::repo_default();
    let observer = model.observer_judge();
    assert_eq!(
        observer,
        SuccessJudge::Observer {
            position_resolution: model.observer.position_resolution,
            orientation_resolution: model.observer.orientation_resolution,
        }
    );
    for s in all_scenarios() {
        let expected = if CALIBRATED.contains(&s.name) {
            observer
        } else {
            SuccessJudge::Truth
        };
        assert_eq!(s.judge, expected, "{}", s.name);
    }
    // The real-like front rows, original and fixed, and the moving-object rows start
    // with the hand out of the camera's view; the side rows from candle, as the
    // paper's; the simulation rows keep the project's pregrasp.
    for s in all_scenarios() {
        let real_front = ["real-arm-front", "real-base-front", "real-follow"]
            .iter()
            .any(|p| s.name.starts_with(p));
        if real_front {
            assert_eq!(s.start, REAL_FRONT_START, "{}", s.name);
            assert_eq!(s.orientation, OrientationSpec::Fixed, "{}", s.name);
        } else if s.name.starts_with("real-base-side") {
            assert_eq!(s.start, "candle", "{}", s.name);
            assert_eq!(s.orientation, OrientationSpec::FixedSide, "{}", s.name);
        } else {
            assert_ne!(s.start, REAL_FRONT_START, "{}", s.name);
        }
    }
}

#[test]
fn the_observer_passes_what_it_cannot_see_and_no_more() {
    let judge = RealLikeConfig::repo_default().observer_judge();
    let SuccessJudge::Observer {
        position_resolution: dp,
        orientation_resolution: dr,
    } = judge
    else {
        panic!("{judge:?}");
    };
    assert!(dp > 0.0 && dr > 0.0);
    // Tolerances of the real rows: 5 cm, 0.1 rad.
    assert!(judge.accepts(0.05 + dp, 0.1 + dr, 0.05, 0.1));
    assert!(!judge.accepts(0.05 + dp + 1e-4, 0.0, 0.05, 0.1));
    assert!(!judge.accepts(0.0, 0.1 + dr + 1e-4, 0.05, 0.1));
    assert!(SuccessJudge::Truth.accepts(0.05, 0.1, 0.05, 0.1));
    assert!(!SuccessJudge::Truth.accepts(0.0501, 0.0, 0.05, 0.1));
    assert!(!SuccessJudge::Truth.accepts(0.0, 0.1001, 0.05, 0.1));
}

#[test]
fn the_side_orientation_turns_the_front_one_as_the_papers_does() {
    // The paper's front grasp, roll −79° / yaw −79°, and side grasp, roll −90°: the
    // side one is the front one turned ~79.6° about a nearly vertical axis, so an
    // approach along base +x becomes one along +y (to the robot's left).
    let turn = paper_side_from_front();
    assert!(
        (turn.angle().to_degrees() - 79.64).abs() < 0.05,
        "{}",
        turn.angle()
    );
    let axis = turn.axis().unwrap();
    assert!(axis.z > 0.98, "{axis:?}");
    let approach = turn * nalgebra::Vector3::x();
    assert!(approach.y > 0.96 && approach.x.abs() < 0.2, "{approach:?}");
}

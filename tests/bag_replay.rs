//! Offline replay of the fixture bags (`tests/fixtures/bags/record.sh` recorded them
//! from live `sim.launch` runs): exact replay reproduces the live node's commands,
//! time-aligned replay reports its figures, and bad bags (truncated, flipped bytes,
//! missing topics, wrong message type) give clear errors, never a panic.
#![cfg(feature = "ros")]

use std::path::PathBuf;
use std::process::Command;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::bag::{
    BagError, BagFile, ReplayOptions, Summary, Timing, replay, replay_bag,
};

/// The fixtures and the launch arguments they were recorded with (record.sh).
const BAGS: [(&str, f64); 3] = [("front", 0.01), ("side", 0.01), ("moving", 0.01)];

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn bag(name: &str) -> PathBuf {
    repo(&format!("tests/fixtures/bags/{name}.bag"))
}

/// The parameters of the live run: config/mbot.yaml (the default `solver: dense`) plus
/// sim.launch's arguments.
fn options(position_tolerance: f64, timing: Timing) -> ReplayOptions {
    ReplayOptions {
        config: Some(repo("config/mbot.yaml")),
        // As mbot.launch: the robot config beside the parameter file.
        robot_config: Some(repo("robots/mbot.yaml")),
        set: vec![
            ("position_tolerance".into(), position_tolerance.to_string()),
            ("solver_time_limit".into(), "0.5".into()),
        ],
        timing,
        ..ReplayOptions::default()
    }
}

#[test]
fn fixture_bags_are_small_and_use_every_chunk_codec() {
    for (name, _) in BAGS {
        let len = std::fs::metadata(bag(name)).unwrap().len();
        assert!(len <= 1_000_000, "{name}.bag has {len} bytes");
    }
    let compression = |name: &str| {
        let bytes = std::fs::read(bag(name)).unwrap();
        ["compression=none", "compression=lz4", "compression=bz2"]
            .into_iter()
            .filter(|c| bytes.windows(c.len()).any(|w| w == c.as_bytes()))
            .collect::<Vec<_>>()
    };
    assert_eq!(compression("front"), ["compression=none"]);
    assert_eq!(compression("side"), ["compression=bz2"]);
    assert_eq!(compression("moving"), ["compression=lz4"]);
}

#[test]
fn the_parameters_the_live_node_published_are_replayed_by_default() {
    // No --config: the node's latched ~parameters in the bag (config/mbot.yaml and
    // sim.launch's overrides, as the live node read them) give an exact replay.
    for (name, _) in BAGS {
        let r = replay(bag(name), &ReplayOptions::default()).unwrap();
        assert_eq!(
            r.parameters_source,
            "the bag's /whole_body_servo/parameters"
        );
        assert_eq!(r.max_recorded_diff, Some(0.0), "{name}");
        assert_eq!(r.mismatched_ticks, 0, "{name}");
    }
    // An explicit --config wins over them (here: without sim.launch's
    // solver_time_limit override, which does not change these solves) …
    let o = ReplayOptions {
        config: Some(repo("config/mbot.yaml")),
        ..ReplayOptions::default()
    };
    let r = replay(bag("side"), &o).unwrap();
    assert!(
        r.parameters_source.ends_with("config/mbot.yaml"),
        "{}",
        r.parameters_source
    );
    // … and --set applies on top of the bag's: other weights, other commands.
    let o = ReplayOptions {
        set: vec![("damping".into(), "0.5".into())],
        ..ReplayOptions::default()
    };
    let r = replay(bag("side"), &o).unwrap();
    assert!(
        r.max_recorded_diff.unwrap() > 1e-3,
        "{:?}",
        r.max_recorded_diff
    );
}

#[test]
fn exact_replay_reproduces_the_live_commands() {
    for (name, tolerance) in BAGS {
        let mut o = options(tolerance, Timing::Exact);
        o.compare_topic = Some("/cmd_vel".into());
        let r = replay(bag(name), &o).unwrap();
        let s = Summary::of(&r);
        assert!(r.exact);
        assert!(s.ticks > 20, "{name}: {s:?}");
        let diff = r.max_recorded_diff.unwrap();
        assert!(
            diff <= 1e-9,
            "{name}: max difference to the diagnostics {diff}"
        );
        assert_eq!(r.mismatched_ticks, 0, "{name}");
        assert_eq!(r.time_limited_ticks, 0, "{name}");
        assert!(s.goal_reached, "{name}: {s:?}");
        assert!(
            s.final_position_error.unwrap() <= tolerance,
            "{name}: {s:?}"
        );
        assert_eq!(s.events.iter().filter(|(e, _)| e == "e_success").count(), 1);
        let c = s.comparison.unwrap();
        assert!(c.matched > 10, "{name}: {c:?}");
        assert!(c.max_abs_diff <= 1e-9, "{name}: /cmd_vel {c:?}");
        // A per-joint command topic too.
        o.compare_topic = Some("/left_arm_joint3_velocity_controller/command".into());
        let c = replay(bag(name), &o).unwrap().comparison.unwrap();
        assert!(c.matched > 10 && c.max_abs_diff <= 1e-9, "{name}: {c:?}");
    }
}

#[test]
fn other_weights_change_the_commands_of_an_exact_replay() {
    // Regression-testing new weights: the same recorded inputs, another config.
    let mut o = options(0.01, Timing::Exact);
    o.set.push(("damping".into(), "0.5".into()));
    let r = replay(bag("front"), &o).unwrap();
    assert!(
        r.max_recorded_diff.unwrap() > 1e-3,
        "{:?}",
        r.max_recorded_diff
    );
}

#[test]
fn aligned_replay_reports_figures_against_the_recorded_commands() {
    for (name, tolerance) in BAGS {
        let mut o = options(tolerance, Timing::Aligned);
        o.compare_topic = Some("/cmd_vel".into());
        let r = replay(bag(name), &o).unwrap();
        assert!(!r.exact);
        let s = Summary::of(&r);
        let c = s.comparison.clone().unwrap();
        assert!(c.matched > 10, "{name}: {c:?}");
        assert!(
            c.max_abs_diff.is_finite() && c.rms_diff <= c.max_abs_diff,
            "{name}: {c:?}"
        );
        // Open loop on the recorded joint states, which did reach the goal.
        assert!(s.goal_reached, "{name}: {s:?}");
        assert!(s.max_recorded_diff.is_none());
    }
}

#[test]
fn a_bag_recorded_with_the_filters_on_replays_exactly() {
    // filtered.bag (record.sh): a front grasp through a late, noisy 15 Hz detector with
    // calibration error, the goal averaged (`goal_filter: average`) and the end effector
    // from its low-passed marker correction (`ee_source: marker`).
    let exact = ReplayOptions {
        timing: Timing::Exact,
        compare_topic: Some("/cmd_vel".into()),
        ..ReplayOptions::default()
    };
    let r = replay(bag("filtered"), &exact).unwrap();
    assert_eq!(
        r.parameters_source,
        "the bag's /whole_body_servo/parameters"
    );
    assert_eq!(r.max_recorded_diff, Some(0.0));
    assert_eq!(r.mismatched_ticks, 0);
    let s = Summary::of(&r);
    assert!(s.goal_reached, "{s:?}");
    assert_eq!(s.events.iter().filter(|(e, _)| e == "e_success").count(), 1);
    let c = s.comparison.unwrap();
    assert!(c.matched > 10 && c.max_abs_diff <= 1e-9, "{c:?}");
    // Offline from the recorded tf and joint states, the filters run again: with the
    // bag's parameters the open-loop replay reaches the goal; with the latest detection
    // instead of the average it sees other goals.
    let aligned = |set: Vec<(String, String)>| {
        let o = ReplayOptions {
            timing: Timing::Aligned,
            set,
            ..ReplayOptions::default()
        };
        replay(bag("filtered"), &o).unwrap()
    };
    let averaged = aligned(Vec::new());
    assert!(Summary::of(&averaged).goal_reached);
    let latest = aligned(vec![("goal_filter".into(), "latest".into())]);
    let moved = averaged
        .ticks
        .iter()
        .zip(&latest.ticks)
        .filter_map(|(a, b)| Some((a.pose_error?, b.pose_error?)))
        .map(|(a, b)| {
            a.iter()
                .zip(&b)
                .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        })
        .fold(0.0_f64, f64::max);
    assert!(
        moved > 1e-3,
        "the goal filter changed nothing offline ({moved})"
    );
}

/// `whole_body_servo replay` with the arguments `args` adds, which must succeed: its
/// standard output.
fn cli_replay(args: impl FnOnce(&mut Command) -> &mut Command) -> String {
    let mut command = Command::new(env!("CARGO_BIN_EXE_whole_body_servo"));
    command
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("replay");
    let out = args(&mut command).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

#[test]
fn cli_writes_csv_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, json) = (
        dir.path().join("ticks.csv"),
        dir.path().join("summary.json"),
    );
    let stdout = cli_replay(|c| {
        c.args([
            "tests/fixtures/bags/side.bag",
            "--compare-topic",
            "/cmd_vel",
        ])
        .args(["--set", "solver_time_limit=0.5", "--out"])
        .arg(&csv)
        .arg("--json")
        .arg(&json)
    });
    assert!(
        stdout.contains("exact replay") && stdout.contains("goal reached"),
        "{stdout}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time");
    assert!(header.contains(&"left_arm_joint6") && header.contains(&"base_wz"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(summary["ticks"].as_u64().unwrap() as usize, rows.len());
    assert_eq!(summary["goal_reached"], true);
    assert!(summary["comparison"]["max_abs_diff"].as_f64().unwrap() <= 1e-9);
}

fn cli_error(bag: &std::path::Path) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_whole_body_servo"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("replay")
        .arg(bag)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{stderr}");
    (out.status.code().unwrap_or(-1), stderr)
}

#[test]
fn a_truncated_bag_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(bag("front")).unwrap();
    let cut = dir.path().join("cut.bag");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = replay(&cut, &options(0.01, Timing::Auto)).unwrap_err();
    assert!(matches!(e, BagError::Truncated { .. }), "{e}");
    assert!(e.to_string().contains("cut.bag: truncated bag"), "{e}");
    let (code, stderr) = cli_error(&cut);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("truncated bag"), "{stderr}");
    // Not a bag at all.
    let text = dir.path().join("text.bag");
    std::fs::write(&text, "hello").unwrap();
    let e = BagFile::open(&text).unwrap_err();
    assert!(e.to_string().contains("not a ROS bag"), "{e}");
}

/// The bags of tests/scripts/make_bad_bags.py, in a temporary folder.
fn bad_bags() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let made = Command::new("/usr/bin/python3")
        .arg(repo("tests/scripts/make_bad_bags.py"))
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    dir
}

#[test]
fn bags_without_the_inputs_or_with_a_wrong_type_are_clear_errors() {
    let dir = bad_bags();
    let e = replay(
        dir.path().join("no_inputs.bag"),
        &options(0.01, Timing::Auto),
    )
    .unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, BagError::MissingTopics { .. }), "{text}");
    assert!(
        text.contains("/joint_states") && text.contains("/chatter (std_msgs/String)"),
        "{text}"
    );
    let e = replay(
        dir.path().join("wrong_type.bag"),
        &options(0.01, Timing::Auto),
    )
    .unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, BagError::WrongType { .. }), "{text}");
    assert!(
        text.contains("topic /joint_states: expected message type sensor_msgs/JointState")
            && text.contains("found std_msgs/String"),
        "{text}"
    );
    for name in ["no_inputs.bag", "wrong_type.bag"] {
        let (code, stderr) = cli_error(&dir.path().join(name));
        assert_eq!(code, 1, "{name}: {stderr}");
    }
    // Exact timing demanded of a bag without diagnostics.
    let e = replay(
        dir.path().join("wrong_type.bag"),
        &options(0.01, Timing::Exact),
    )
    .unwrap_err();
    assert!(e.to_string().contains("diagnostics"), "{e}");
}

#[test]
fn flipped_bytes_never_panic() {
    // Seeded: each case flips 1–4 random bytes of a fixture (uncompressed and
    // compressed) and reads and decodes every topic the replay reads; a few cases
    // run the whole replay. Errors are fine, panics are not.
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let o = options(0.01, Timing::Auto);
    let (mut errors, mut oks) = (0, 0);
    for (name, _) in BAGS {
        let original = std::fs::read(bag(name)).unwrap();
        let dir = tempfile::tempdir().unwrap();
        for case in 0..40 {
            let mut bytes = original.clone();
            for _ in 0..rng.random_range(1..=4) {
                let i = rng.random_range(0..bytes.len());
                bytes[i] ^= 1 << rng.random_range(0..8);
            }
            let path = dir.path().join(format!("{name}-{case}.bag"));
            std::fs::write(&path, &bytes).unwrap();
            let result = std::panic::catch_unwind(|| match BagFile::open(&path) {
                Ok(b) if case % 10 == 0 => replay_bag(&b, &o).map(|_| ()),
                Ok(b) => {
                    let mut a = o.clone();
                    a.timing = Timing::Aligned;
                    // Decoding only (no ticks): every input topic and the diagnostics.
                    whole_body_servo::bag::input_timeline::InputTimeline::from_bag(
                        &b,
                        &whole_body_servo::bag::input_timeline::InputTopics::for_node(
                            "/whole_body_servo",
                            "~goal_pose",
                        ),
                    )
                    .and_then(|_| {
                        b.decode_topic::<whole_body_servo::msgs::diagnostic_msgs::DiagnosticArray>(
                            "/whole_body_servo/diagnostics",
                        )
                    })
                    .map(|_| ())
                }
                Err(e) => Err(e),
            });
            match result {
                Ok(Ok(())) => oks += 1,
                Ok(Err(e)) => {
                    assert!(e.to_string().contains(&format!("{name}-{case}.bag")), "{e}");
                    errors += 1;
                }
                Err(_) => panic!("{name} case {case} panicked"),
            }
        }
    }
    assert!(errors > 0 && oks > 0, "errors {errors}, ok {oks}");
}

#[test]
fn bad_options_exit_with_code_2() {
    for args in [
        &["--set", "damping=-1"][..],
        &["--set", "no_such_parameter=1"],
        &["--config", "no/such/config.yaml"],
        &["--urdf", "no/such/robot.urdf"],
        &["--compare-topic", "/whole_body_servo/event_in"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_whole_body_servo"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(["replay", "tests/fixtures/bags/front.bag"])
            .args(args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.starts_with("error: ") && !stderr.contains("panicked"),
            "{stderr}"
        );
    }
}

#[test]
fn a_wrong_goal_frame_never_reaches_the_goal() {
    // Aligned replay looks the goal up in the recorded tf: an unknown frame waits,
    // then fails after the goal hold timeout.
    let mut o = options(0.01, Timing::Aligned);
    o.goal_frame = Some("no_such_marker".into());
    let s = Summary::of(&replay(bag("front"), &o).unwrap());
    assert!(!s.goal_reached, "{s:?}");
    assert!(s.events.iter().any(|(e, _)| e == "e_failure"), "{s:?}");
    assert_eq!(s.max_joint_velocity, 0.0, "{s:?}");
}

#[test]
fn outlier_record_times_are_reported_and_the_ticks_stay_bounded() {
    // Regression: front.bag plus a /joint_states message recorded at t = 0 (before
    // /clock under /use_sim_time) and a /tf an hour after the end. The aligned replay
    // ticked from 0 to the end (~3.6e10 ticks, `k: u32` overflowed); now it ticks the
    // dense span only, exactly as for front.bag itself, and reports both outliers.
    let dir = bad_bags();
    let outlier_bag = dir.path().join("outlier.bag");
    let o = options(0.01, Timing::Aligned);
    let clean = replay(bag("front"), &o).unwrap();
    assert!(clean.outliers.is_empty(), "{:?}", clean.outliers);
    let r = replay(&outlier_bag, &o).unwrap();
    assert_eq!(r.ticks.len(), clean.ticks.len());
    assert!(r.ticks.len() < 200, "{} ticks", r.ticks.len());
    assert_eq!(
        r.ticks.first().unwrap().time,
        clean.ticks.first().unwrap().time
    );
    // The early /joint_states message is fed before the first tick; when the bag's first
    // tick falls before that message's own stamp (front.bag's does, by 3 ms) the outlier
    // replay sees it one tick early. That is the only difference: the first tick's
    // joint stamp, on a tick that does not move.
    let mut first = r.ticks[0].clone();
    first.joint_stamp = clean.ticks[0].joint_stamp;
    assert_eq!(first, clean.ticks[0]);
    assert_eq!(r.ticks[1..], clean.ticks[1..]);
    let found: Vec<(&str, f64, bool)> = r
        .outliers
        .iter()
        .map(|o| (o.topic.as_str(), o.time.as_secs_f64(), o.fed))
        .collect();
    let end = clean.ticks.last().unwrap().time.as_secs_f64();
    assert_eq!(found.len(), 2, "{found:?}");
    assert_eq!(found[0], ("/joint_states", 0.0, true));
    assert_eq!((found[1].0, found[1].2), ("/tf", false));
    assert!((found[1].1 - end - 3600.0).abs() < 1.0, "{found:?} {end}");
    assert!(Summary::of(&r).goal_reached);

    // The CLI says what it skipped, in its output and in the JSON.
    let json = dir.path().join("outlier.json");
    let stdout = cli_replay(|c| {
        c.arg(&outlier_bag)
            .args(["--timing", "aligned", "--json"])
            .arg(&json)
    });
    assert!(
        stdout.contains("warning: 2 input messages recorded far")
            && stdout.contains(
                "outlier: /joint_states recorded at 0.000000000 s (fed before the first tick)"
            )
            && stdout.contains("outlier: /tf recorded at")
            && stdout.contains("(not replayed)"),
        "{stdout}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(summary["outliers"][0]["topic"], "/joint_states");
    assert_eq!(summary["outliers"][0]["time"], 0.0);
    assert_eq!(summary["outliers"][1]["fed"], false);

    // A gap allowance that keeps the outlier in: the span is refused, not ticked.
    let mut wide = o.clone();
    wide.max_input_gap = std::time::Duration::from_secs(10_000_000_000);
    let e = replay(&outlier_bag, &wide).unwrap_err();
    assert!(matches!(e, BagError::TooLong { .. }), "{e}");
    assert!(e.to_string().contains("more than the 2000000"), "{e}");
}

//! `launch/sim.launch` on a private roscore: the simulator, Debian's
//! `robot_state_publisher` and the controller, found by roslaunch through
//! `package.xml` (ROS_PACKAGE_PATH = this repository) and the `nodes/` wrappers, which
//! run this build's binary (`WBS_BINARY`). `e_start` → `e_success` for a front and a
//! side goal; a moving object is reached and then followed (`follow`); the end-effector marker bypasses a
//! calibration error that FK cannot; an object outside the camera's field of view is
//! not seen (the run fails after the hold timeout without motion). Then
//! `launch/servo.launch` for a robot that is not MBot (a UR5 from `tests/models/` with
//! `tests/fixtures/ur5_servo.yaml`) driving a lagging trajectory-controller stand-in to a
//! goal, and a configuration error under roslaunch's `respawn`: reported once, one
//! process, no command, until the parameter is fixed.
#![cfg(feature = "ros")]

mod support;

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde_json::Value;
use support::position_loop::{PositionLoop, package_path};
use support::ros_harness::{Peer, Roscore, first_echoed_message};

const TIMEOUT: Duration = Duration::from_secs(60);
/// The controller's success tolerances in sim.launch (its defaults, the paper's
/// simulation values), m and rad.
const POSITION_TOLERANCE: f64 = 0.01;
const ORIENTATION_TOLERANCE: f64 = 0.05;
/// Simulated runs go at wall-clock speed; a goal takes some 10–40 s.
const RUN_TIMEOUT: Duration = Duration::from_secs(150);
const JOINTS: [&str; 7] = [
    "left_arm_joint0",
    "left_arm_joint1",
    "left_arm_joint2",
    "left_arm_joint3",
    "left_arm_joint4",
    "left_arm_joint5",
    "left_arm_joint6",
];

/// The tests of this file run one at a time: each drives a whole `sim.launch` (the
/// controller, the simulator, robot_state_publisher, a recorder) in real time, and two
/// at once on a 2-core machine delay each other's loops enough to move the timing-
/// sensitive figures (the following error of a moving object).
fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn repo(path: &str) -> String {
    format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))
}

fn launch(core: &Roscore, args: &[&str]) -> Peer {
    let mut command = core.command("roslaunch");
    command
        .args(["whole_body_servo", "sim.launch", "solver_time_limit:=0.5"])
        .args(args)
        .env("ROS_PACKAGE_PATH", env!("CARGO_MANIFEST_DIR"))
        .env("WBS_BINARY", env!("CARGO_BIN_EXE_whole_body_servo"));
    let peer = core.spawn("roslaunch sim.launch", command);
    for (topic, node) in [
        ("/whole_body_servo/event_in", "/whole_body_servo"),
        ("/cmd_vel", "/sim"),
        ("/joint_states", "/robot_state_publisher"),
    ] {
        assert!(
            core.wait_for_subscriber(topic, node, TIMEOUT),
            "{node} not subscribed to {topic}:\n{}",
            peer.output()
        );
    }
    peer
}

fn recorder(core: &Roscore) -> Peer {
    let mut command = core.python(repo("tests/scripts/node_recorder.py"));
    command.args(["/whole_body_servo", "/cmd_vel"]).args(JOINTS);
    let peer = core.spawn("recorder", command);
    let deadline = Instant::now() + TIMEOUT;
    while !peer.stdout().contains("\"ready\"") {
        assert!(Instant::now() < deadline, "recorder:\n{}", peer.output());
        std::thread::sleep(Duration::from_millis(50));
    }
    peer
}

fn records(peer: &Peer) -> Vec<Value> {
    peer.stdout()
        .lines()
        .filter_map(|line| serde_json::from_str(line).ok())
        .collect()
}

fn count_events(all: &[Value], event: &str) -> usize {
    all.iter()
        .filter(|r| r["topic"] == "event" && r["data"] == event)
        .count()
}

/// Sends e_start and waits for the `n`-th e_success (or fails on e_failure).
fn run_to_success(core: &Roscore, rec: &Peer, sim: &Peer, n: usize) -> Vec<Value> {
    core.publish_once(
        "/whole_body_servo/event_in",
        "std_msgs/String",
        "data: e_start",
    );
    let before = count_events(&records(rec), "e_failure");
    wait_for_success(rec, sim, n, before)
}

/// The last running ticks' errors, for failure messages.
fn error_summary(all: &[Value]) -> String {
    let running: Vec<&Value> = all
        .iter()
        .filter(|r| r["topic"] == "diagnostics" && !diag(r, "position_error").is_empty())
        .collect();
    running
        .iter()
        .skip(running.len().saturating_sub(12))
        .map(|r| {
            format!(
                "{:.2} {} p {} r {} reason '{}'\n",
                r["stamp"].as_f64().unwrap_or(0.0),
                diag(r, "phase"),
                diag(r, "position_error"),
                diag(r, "orientation_error"),
                diag(r, "reason")
            )
        })
        .collect()
}

/// Waits for the `n`-th e_success (fails on a new e_failure after the `failures`
/// already seen, or after [`RUN_TIMEOUT`]).
fn wait_for_success(rec: &Peer, sim: &Peer, n: usize, failures: usize) -> Vec<Value> {
    let deadline = Instant::now() + RUN_TIMEOUT;
    loop {
        let all = records(rec);
        assert_eq!(
            count_events(&all, "e_failure"),
            failures,
            "failed:\n{}\n{}",
            error_summary(&all),
            sim.output()
        );
        if count_events(&all, "e_success") >= n {
            return all;
        }
        assert!(
            Instant::now() < deadline,
            "no e_success:\n{}\n{}",
            error_summary(&all),
            sim.output()
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn diag<'a>(r: &'a Value, key: &str) -> &'a str {
    r["values"][key].as_str().unwrap_or("")
}

fn numbers(text: &str) -> Vec<f64> {
    text.split(',')
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect()
}

/// Launches with the object at `object_pose`, optionally moves it on `~object_pose`
/// (PoseStamped in odom) before `e_start`, and runs to `e_success`.
fn reaches(
    object_pose: &str,
    start: &str,
    moved_to: Option<&Isometry3<f64>>,
) -> (Roscore, Peer, Peer, Vec<Value>) {
    let core = Roscore::start();
    let rec = recorder(&core);
    let sim = launch(
        &core,
        &[
            &format!("object_pose:={object_pose}"),
            &format!("start_configuration:={start}"),
        ],
    );
    if let Some(pose) = moved_to {
        let (t, q) = (pose.translation.vector, pose.rotation.coords);
        let message = format!(
            "{{header: {{frame_id: odom}}, pose: {{position: {{x: {}, y: {}, z: {}}}, \
             orientation: {{x: {}, y: {}, z: {}, w: {}}}}}}}",
            t.x, t.y, t.z, q.x, q.y, q.z, q.w
        );
        core.publish_once("/sim/object_pose", "geometry_msgs/PoseStamped", &message);
    }
    let all = run_to_success(&core, &rec, &sim, 1);
    let at = all
        .iter()
        .position(|r| r["topic"] == "diagnostics" && diag(r, "event") == "e_success")
        .unwrap();
    let success = &all[at];
    // Judged by the simulator's ground truth (/sim/true_error, the true end effector's
    // distance to the true object), not by the node's own figures: the last truth
    // before e_success, and the robot at rest after its braking.
    let truth_before = all[..at]
        .iter()
        .rev()
        .find(|r| r["topic"] == "true_error")
        .expect("no /sim/true_error before e_success");
    let (p, r) = (
        truth_before["p"].as_f64().unwrap(),
        truth_before["r"].as_f64().unwrap(),
    );
    eprintln!(
        "e_success: true error {p:.4} m, {r:.4} rad (node: {} m, {} rad)",
        diag(success, "position_error"),
        diag(success, "orientation_error")
    );
    // One sim step (10 ms) between the truth and the node's tick, at the last speeds.
    assert!(
        p <= POSITION_TOLERANCE + 0.002,
        "true position error {p} m at e_success"
    );
    assert!(
        r <= ORIENTATION_TOLERANCE + 0.01,
        "true orientation error {r} rad at e_success"
    );
    assert_eq!(diag(success, "goal_source"), "tf");
    (core, rec, sim, all)
}

#[test]
fn sim_launch_reaches_a_front_goal_set_on_the_object_topic() {
    let _one_at_a_time = one_at_a_time();
    // Launched with the object far away; ~object_pose moves it in front of the robot.
    // The node's default tolerance, 1 cm / 0.05 rad. (The 2 cm this test once used
    // dated from the controller's earlier tuning — damping 1e-4, no posture term, base
    // L1 weights 1e-3: near the goal the QP became ill-conditioned, Clarabel returned
    // numerical_error and the commands were zero just above 1 cm; with that tuning
    // restored the side goal below still fails that way at 1.01 cm.)
    let front = Isometry3::from_parts(
        Translation3::new(0.6, 0.1, 0.75),
        UnitQuaternion::from_euler_angles(0.0, -std::f64::consts::FRAC_PI_2, 0.0),
    );
    let (_core, _rec, _sim, all) = reaches(
        "[2.0, -1.5, 0.75, 0.0, -1.5708, 0.0]",
        "pregrasp",
        Some(&front),
    );
    let success = all
        .iter()
        .find(|r| r["topic"] == "diagnostics" && diag(r, "event") == "e_success")
        .unwrap();
    let goal = numbers(diag(success, "goal"));
    assert!(
        goal[1] > -0.5 && goal[0] < 1.0,
        "goal {goal:?} is not the moved object"
    );
}

#[test]
fn sim_launch_reaches_a_side_goal_with_the_base() {
    let _one_at_a_time = one_at_a_time();
    // The object on the robot's left, approached along +y, from the candle pose (as
    // the paper's base-side scenario): the base has to move.
    let (_core, _rec, _sim, all) =
        reaches("[0.0, 1.1, 0.65, 0.0, -1.5708, 1.5708]", "candle", None);
    let odom = all.iter().rev().find(|r| r["topic"] == "odom").unwrap();
    let moved = odom["x"]
        .as_f64()
        .unwrap()
        .hypot(odom["y"].as_f64().unwrap());
    let turned = 2.0
        * odom["qz"]
            .as_f64()
            .unwrap()
            .atan2(odom["qw"].as_f64().unwrap());
    assert!(moved > 0.05 || turned.abs() > 0.1, "base at {odom}");
}

#[test]
fn a_moving_object_is_followed() {
    let _one_at_a_time = one_at_a_time();
    let core = Roscore::start();
    let rec = recorder(&core);
    // Running from start-up (autostart) toward an object some 60 cm from the end
    // effector on the right that moves left at 4 cm/s (the base has to help); success
    // within the node's default 1 cm: the controller corrects the whole error each
    // tick (up to its speed limits), so once it has caught up it lags the object by
    // about its speed × (Δt + the loop's delays), some 4 cm/s × 0.1–0.25 s ≈ 4–10 mm
    // (measured: 1.0 cm on an idle machine, debug binaries). With
    // `follow` it says e_success once and keeps following the object.
    let sim = launch(
        &core,
        &[
            "object_pose:=[0.75, -0.25, 0.75, 0.0, -1.5708, 0.0]",
            "object_velocity:=[0.0, 0.04, 0.0]",
            "autostart:=true",
            "follow:=true",
        ],
    );
    let deadline = Instant::now() + RUN_TIMEOUT;
    let all = loop {
        let all = records(&rec);
        assert_eq!(
            count_events(&all, "e_failure"),
            0,
            "failed:\n{}",
            sim.output()
        );
        if count_events(&all, "e_success") >= 1 {
            break all;
        }
        assert!(Instant::now() < deadline, "no e_success:\n{}", sim.output());
        std::thread::sleep(Duration::from_millis(200));
    };
    // Following: for FOLLOW_TIME after e_success (the object moves another 12 cm) the
    // node keeps running and commanding, the true end effector stays on the object,
    // and there is no second e_success and no e_failure.
    const FOLLOW_TIME: f64 = 3.0;
    let reached_at = all
        .iter()
        .find(|r| r["topic"] == "event" && r["data"] == "e_success")
        .and_then(|r| r["t"].as_f64())
        .unwrap();
    let followed = loop {
        let all = records(&rec);
        let last = all
            .iter()
            .filter_map(|r| r["t"].as_f64())
            .fold(0.0, f64::max);
        if last > reached_at + FOLLOW_TIME + 0.5 {
            break all;
        }
        assert!(
            Instant::now() < deadline,
            "records stopped:\n{}",
            sim.output()
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    assert_eq!(count_events(&followed, "e_success"), 1, "{}", sim.output());
    assert_eq!(count_events(&followed, "e_failure"), 0, "{}", sim.output());
    let window = |r: &&Value| {
        r["t"]
            .as_f64()
            .is_some_and(|t| t > reached_at + 0.5 && t <= reached_at + FOLLOW_TIME)
    };
    let truths: Vec<(f64, f64)> = followed
        .iter()
        .filter(window)
        .filter(|r| r["topic"] == "true_error")
        .map(|r| (r["p"].as_f64().unwrap(), r["r"].as_f64().unwrap()))
        .collect();
    assert!(truths.len() > 10, "{} true-error samples", truths.len());
    let worst = truths
        .iter()
        .fold((0.0_f64, 0.0_f64), |(p, r), t| (p.max(t.0), r.max(t.1)));
    // The 95th percentile of each: a live run on a loaded 2-core machine (debug
    // binaries, the other tests' nodes beside it) has the odd late tick — 0.1 s late at
    // 4 cm/s is 4 mm — which one sample's maximum would count (1.55 cm once in CI
    // against 1.0 cm alone).
    let p95 = |f: fn(&(f64, f64)) -> f64| {
        let mut v: Vec<f64> = truths.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v[(v.len() * 95).div_ceil(100) - 1]
    };
    let typical = (p95(|t| t.0), p95(|t| t.1));
    eprintln!(
        "following for {FOLLOW_TIME} s: true error p95 {typical:?}, worst {worst:?} (m, rad)"
    );
    assert!(
        typical.0 <= POSITION_TOLERANCE + 0.005 && typical.1 <= ORIENTATION_TOLERANCE,
        "not following: true error p95 {typical:?}, worst {worst:?}"
    );
    assert!(
        worst.0 <= 2.0 * POSITION_TOLERANCE && worst.1 <= 2.0 * ORIENTATION_TOLERANCE,
        "lost the object while following: worst true error {worst:?}"
    );
    let phases: Vec<&str> = followed
        .iter()
        .filter(window)
        .filter(|r| r["topic"] == "diagnostics")
        .map(|r| diag(r, "phase"))
        .collect();
    assert!(
        !phases.is_empty() && phases.iter().all(|p| *p == "running"),
        "{phases:?}"
    );
    let moving = followed
        .iter()
        .filter(window)
        .filter(|r| r["topic"] == "cmd_vel" || r["topic"] == "joint")
        .count();
    assert!(moving > 10, "{moving} commands while following");
    let running: Vec<&Value> = all
        .iter()
        .filter(|r| {
            r["topic"] == "diagnostics"
                && diag(r, "phase") == "running"
                && !diag(r, "goal").is_empty()
        })
        .collect();
    let t0 = running[0]["stamp"].as_f64().unwrap();
    // The goal reached is where the object had moved to, in odom.
    let goal_odom = |r: &Value| {
        // The base pose at the tick: the /odom message stamped nearest to it (the
        // receive times lag by the recorder's own scheduling on a loaded machine).
        let stamp = r["stamp"].as_f64().unwrap();
        let gap = |o: &Value| (o["stamp"].as_f64().unwrap() - stamp).abs();
        let odom = all
            .iter()
            .filter(|o| o["topic"] == "odom")
            .min_by(|a, b| gap(a).total_cmp(&gap(b)))
            .unwrap();
        let base = Isometry3::from_parts(
            Translation3::new(
                odom["x"].as_f64().unwrap(),
                odom["y"].as_f64().unwrap(),
                0.0,
            ),
            UnitQuaternion::from_axis_angle(
                &Vector3::z_axis(),
                2.0 * odom["qz"]
                    .as_f64()
                    .unwrap()
                    .atan2(odom["qw"].as_f64().unwrap()),
            ),
        );
        let g = numbers(diag(r, "goal"));
        base * nalgebra::Point3::new(g[0], g[1], g[2])
    };
    // The true end effector is at the moving object (the simulator's ground truth).
    let event = all
        .iter()
        .find(|r| r["topic"] == "event" && r["data"] == "e_success")
        .unwrap();
    // The tick that said e_success; its diagnostics can be dropped by the node's
    // 10-message publisher queue while the recorder lags on a loaded machine (seen in
    // CI): then the last running tick received before the event, one tick earlier.
    let event_t = event["t"].as_f64().unwrap();
    let success = all
        .iter()
        .find(|r| r["topic"] == "diagnostics" && diag(r, "event") == "e_success")
        .or_else(|| {
            running
                .iter()
                .copied()
                .rfind(|r| r["t"].as_f64().unwrap() <= event_t)
        })
        .expect("no running diagnostics before e_success");
    let truth = true_error_before(&all, event_t);
    eprintln!(
        "e_success: measured {} m, true {truth:?} (m, rad)",
        diag(success, "position_error")
    );
    assert!(
        truth.0 <= POSITION_TOLERANCE + 0.003 && truth.1 <= ORIENTATION_TOLERANCE,
        "true error {truth:?}"
    );
    // At every tick the goal used is where the object has moved to since the first.
    let v = Vector3::new(0.0, 0.04, 0.0);
    for r in &running {
        let dt = r["stamp"].as_f64().unwrap() - t0;
        let off = (goal_odom(r) - goal_odom(running[0]) - v * dt).norm();
        assert!(off < 0.01, "goal {off} m off the object at {dt} s");
    }
    let travelled = goal_odom(success) - goal_odom(running[0]);
    let elapsed = success["stamp"].as_f64().unwrap() - t0;
    let expected = v * elapsed;
    assert!(
        travelled.norm() > 0.05,
        "goal moved {travelled} in {elapsed} s"
    );
    // The goal's travel against the object's, within 1 cm: the goal is put in odom
    // with the /odom pose stamped nearest the tick (the sim steps at its own rate), and
    // the elapsed time comes from the tick stamps, not the goal's tf stamps (measured:
    // 1–2 mm).
    eprintln!(
        "goal travelled {:?}, the object {:?}: {} m apart",
        travelled.as_slice(),
        expected.as_slice(),
        (travelled - expected).norm()
    );
    assert!(
        (travelled - expected).norm() < 0.01,
        "goal moved {travelled} in {elapsed} s, the object {expected}"
    );
}

/// The simulator's true end-effector error (m, rad) last recorded before receive time `t`.
fn true_error_before(all: &[Value], t: f64) -> (f64, f64) {
    let r = all
        .iter()
        .rev()
        .find(|r| r["topic"] == "true_error" && r["t"].as_f64().unwrap() <= t)
        .expect("no /sim/true_error");
    (r["p"].as_f64().unwrap(), r["r"].as_f64().unwrap())
}

/// Runs the front goal from pregrasp with `ee_source` on an arm whose joint zeros are
/// off (σ 0.05 rad, seeded) and the camera with the experiments' field of view and arm
/// occlusion; returns the true error (m, rad) at `e_success` and the success record.
fn front_goal_with_calibration_error(ee_source: &str) -> ((f64, f64), Value) {
    let core = Roscore::start();
    let rec = recorder(&core);
    let sim = launch(
        &core,
        &[
            "object_pose:=[0.6, 0.1, 0.75, 0.0, -1.5708, 0.0]",
            &format!("ee_source:={ee_source}"),
            "calibration_joint_offset:=0.05",
            "seed:=5",
            "camera_fov:=[1.012, 0.785]",
            "occlusion_radius:=0.04",
        ],
    );
    let all = run_to_success(&core, &rec, &sim, 1);
    let success = all
        .iter()
        .find(|r| r["topic"] == "event" && r["data"] == "e_success")
        .unwrap();
    let report = all
        .iter()
        .find(|r| r["topic"] == "diagnostics" && diag(r, "event") == "e_success")
        .unwrap()
        .clone();
    let truth = true_error_before(&all, success["t"].as_f64().unwrap());
    eprintln!(
        "ee_source {ee_source}: measured {} m, true {:?} (m, rad)",
        diag(&report, "position_error"),
        truth
    );
    (truth, report)
}

#[test]
fn the_end_effector_marker_bypasses_a_calibration_error_fk_cannot() {
    let _one_at_a_time = one_at_a_time();
    // FK on the miscalibrated model: the controller reports success where the model
    // believes the goal is; the true end effector is centimetres off.
    let (fk_truth, fk_report) = front_goal_with_calibration_error("fk");
    assert!(diag(&fk_report, "ee_marker_stamp").is_empty());
    assert!(diag(&fk_report, "ee_marker_spread").is_empty());
    assert!(fk_truth.0 > 0.015, "true error with fk {fk_truth:?}");
    // The end-effector marker seen by the same camera: the true error is the measured
    // one (within the 1 cm tolerance) up to the joint motion between the marker's
    // image and the tick (a millimetre allowed).
    let (marker_truth, marker_report) = front_goal_with_calibration_error("marker");
    assert!(!diag(&marker_report, "ee_marker_stamp").is_empty());
    // The filtered correction's spread: distance (m) and angle (rad) of the detections
    // from it, small but present (the correction changes with the posture).
    let spread = numbers(diag(&marker_report, "ee_marker_spread"));
    assert!(
        spread.len() == 2
            && spread
                .iter()
                .all(|v| v.is_finite() && (0.0..0.05).contains(v)),
        "{spread:?}"
    );
    assert!(
        marker_truth.0 <= POSITION_TOLERANCE + 0.001 && marker_truth.1 <= ORIENTATION_TOLERANCE,
        "true error with the marker {marker_truth:?}"
    );
    assert!(marker_truth.0 < fk_truth.0);
}

#[test]
fn an_object_outside_the_field_of_view_is_not_seen() {
    let _one_at_a_time = one_at_a_time();
    let core = Roscore::start();
    let rec = recorder(&core);
    // Behind the robot: the head pans to its limit (90°) and still does not see it.
    let sim = launch(
        &core,
        &[
            "object_pose:=[-1.0, 0.0, 0.7, 0.0, -1.5708, 0.0]",
            "camera_fov:=[1.012, 0.785]",
        ],
    );
    core.publish_once(
        "/whole_body_servo/event_in",
        "std_msgs/String",
        "data: e_start",
    );
    let deadline = Instant::now() + TIMEOUT;
    let all = loop {
        let all = records(&rec);
        assert_eq!(count_events(&all, "e_success"), 0, "{}", sim.output());
        if count_events(&all, "e_failure") >= 1 {
            break all;
        }
        assert!(Instant::now() < deadline, "no e_failure:\n{}", sim.output());
        std::thread::sleep(Duration::from_millis(200));
    };
    let reports: Vec<&Value> = all
        .iter()
        .filter(|r| r["topic"] == "diagnostics" && diag(r, "phase") != "idle")
        .collect();
    let failure = reports
        .iter()
        .find(|r| diag(r, "event") == "e_failure")
        .unwrap();
    assert!(
        diag(failure, "reason").contains("goal frame 'ar_marker_0'"),
        "{failure}"
    );
    // After the goal hold timeout (1 s), never seen: no goal was ever used.
    let started = reports[0]["stamp"].as_f64().unwrap();
    assert!(failure["stamp"].as_f64().unwrap() - started >= 1.0 - 0.06);
    assert!(reports.iter().all(|r| diag(r, "goal").is_empty()));
    // No motion: every command published was zero, the base did not move.
    for r in &all {
        match r["topic"].as_str() {
            Some("joint") => assert_eq!(r["v"].as_f64(), Some(0.0), "{r}"),
            Some("cmd_vel") => {
                assert_eq!((r["x"].as_f64(), r["wz"].as_f64()), (Some(0.0), Some(0.0)));
            }
            _ => {}
        }
    }
    let odom = all.iter().rev().find(|r| r["topic"] == "odom").unwrap();
    assert_eq!(
        (odom["x"].as_f64(), odom["y"].as_f64()),
        (Some(0.0), Some(0.0))
    );
    // The same object moved into view is seen and reached.
    core.publish_once(
        "/sim/object_pose",
        "geometry_msgs/PoseStamped",
        "{header: {frame_id: odom}, pose: {position: {x: 0.6, y: 0.1, z: 0.75}, \
         orientation: {x: 0.0, y: -0.7071068, z: 0.0, w: 0.7071068}}}",
    );
    run_to_success(&core, &rec, &sim, 1);
}

/// `sim.launch scene:=…` with a table fixed in odom, its near edge 15 cm ahead of the
/// gripper of `low` (below the table top): the simulator publishes the table on
/// `/whole_body_servo/obstacles`, the controller avoids it, and the simulator's true
/// clearance (`/sim/clearance`, exact distances of the same geometry) never reaches
/// zero on the way to a goal on the table. A one-shot rospy peer's arrow marker on the
/// same topic is rejected and counted, never an obstacle.
#[test]
fn sim_launch_reaches_over_a_table_from_the_obstacles_topic_without_contact() {
    let _one_at_a_time = one_at_a_time();
    use whole_body_servo::kinematics::{ChainWorkspace, compute_forward_kinematics};
    use whole_body_servo::model::RobotConfig;
    let cfg = RobotConfig::from_file(repo("robots/mbot.yaml")).unwrap();
    let (_, chain) = cfg.load_chain().unwrap();
    let pregrasp = cfg.configuration("pregrasp", &chain).unwrap();
    let mut ws = ChainWorkspace::new(&chain);
    let nominal = compute_forward_kinematics(&chain, &mut ws, &pregrasp)
        .unwrap()
        .rotation;
    let (roll, pitch, yaw) = UnitQuaternion::from_rotation_matrix(&nominal).euler_angles();

    let core = Roscore::start();
    let scene = core.home().join("table_scene.yaml");
    std::fs::write(
        &scene,
        "static_obstacles:\n  - {name: table, frame: odom, shape: box, size: [0.6, 0.9, 0.40], \
         pose: {xyz: [0.85, 0.0, 0.20]}}\n",
    )
    .unwrap();
    let rec = recorder(&core);
    let sim = launch(
        &core,
        &[
            &format!("scene:={}", scene.display()),
            "start_configuration:=low",
            &format!("object_pose:=[0.85, 0.05, 0.47, {roll}, {pitch}, {yaw}]"),
        ],
    );
    core.publish_once(
        "/whole_body_servo/obstacles",
        "visualization_msgs/MarkerArray",
        "{markers: [{header: {frame_id: odom}, ns: probe, id: 7, type: 0, action: 0, \
         scale: {x: 0.1, y: 0.1, z: 0.1}, pose: {orientation: {w: 1.0}}}]}",
    );
    let all = run_to_success(&core, &rec, &sim, 1);
    let clearances: Vec<f64> = all
        .iter()
        .filter(|r| r["topic"] == "clearance")
        .map(|r| r["d"].as_f64().unwrap())
        .collect();
    assert!(
        clearances.len() > 20,
        "no /sim/clearance:\n{}",
        sim.output()
    );
    let min = clearances.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(min > 0.0, "contact: true clearance {min} m");
    let running: Vec<&Value> = all
        .iter()
        .filter(|r| r["topic"] == "diagnostics" && diag(r, "phase") == "running")
        .collect();
    assert!(
        running
            .iter()
            .any(|r| diag(r, "obstacles").contains("sim_obstacles/")),
        "the table never reached the controller:\n{}",
        sim.output()
    );
    assert!(
        running
            .iter()
            .all(|r| !diag(r, "obstacles").contains("probe")),
        "the arrow marker became an obstacle"
    );
    let rejected = all
        .iter()
        .rev()
        .find(|r| r["topic"] == "diagnostics")
        .map(|r| diag(r, "obstacles_rejected").parse::<u64>().unwrap())
        .unwrap();
    assert!(rejected >= 1, "the arrow marker was not counted");
    let last_error = all
        .iter()
        .rev()
        .find(|r| r["topic"] == "diagnostics")
        .map(|r| diag(r, "obstacles_last_error").to_owned())
        .unwrap();
    assert!(last_error.contains("probe/7"), "{last_error}");
}

#[test]
fn with_gaze_the_controller_aims_the_simulated_head() {
    let _one_at_a_time = one_at_a_time();
    // `gaze:=true`: the node commands the head's pan joint on
    // /head_pan_joint_position_controller/command and the simulated head follows. With
    // the end-effector marker the aim is the midpoint of goal and gripper; the simulated
    // operator would aim at the goal's report instead (a milliradian apart at the end).
    let core = Roscore::start();
    let rec = recorder(&core);
    let sim = launch(
        &core,
        &[
            "gaze:=true",
            "ee_source:=marker",
            "object_pose:=[0.45, 0.3, 0.75, 0.0, -1.5708, 0.0]",
            "start_configuration:=pregrasp",
        ],
    );
    let all = run_to_success(&core, &rec, &sim, 1);
    let ticks: Vec<&Value> = all
        .iter()
        .filter(|r| r["topic"] == "diagnostics" && !diag(r, "head_command").is_empty())
        .collect();
    assert!(ticks.len() > 5, "{} ticks with a head command", ticks.len());
    let pans: Vec<f64> = ticks
        .iter()
        .map(|r| numbers(diag(r, "head_command"))[0])
        .collect();
    // At most the URDF's 1 rad/s at the node's 20 Hz.
    for w in pans.windows(2) {
        assert!((w[1] - w[0]).abs() <= 0.05 + 1e-9, "{} → {}", w[0], w[1]);
    }
    // Aimed between goal and end effector (base frame) about the pan axis at (0.05, 0).
    let last = ticks[ticks.len() - 1];
    let (goal, ee) = (
        numbers(diag(last, "goal")),
        numbers(diag(last, "end_effector")),
    );
    let bearing = |x: f64, y: f64| y.atan2(x - 0.05);
    let aim = bearing(0.5 * (goal[0] + ee[0]), 0.5 * (goal[1] + ee[1]));
    let pan = pans[pans.len() - 1];
    assert!(
        (pan - aim).abs() < 0.03,
        "head command {pan} rad, the aim's bearing {aim} rad"
    );
    // The simulated head holds the last command (the run is over: no more commands).
    let mut echo = core.command("rostopic");
    echo.args(["echo", "-n", "1", "/joint_states"]);
    let echoed = core.run(echo, TIMEOUT);
    echoed.assert_success("rostopic echo /joint_states");
    let text = &echoed.stdout;
    let names: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("name:"))
        .skip(1)
        .take_while(|l| l.trim_start().starts_with("- "))
        .map(|l| l.trim_start().trim_start_matches("- ").trim_matches('"'))
        .collect();
    let positions = text
        .lines()
        .find_map(|l| l.strip_prefix("position: "))
        .map(|l| numbers(&l.replace(['[', ']', ' '], "")))
        .unwrap_or_default();
    let head = names
        .iter()
        .position(|n| *n == "head_pan_joint")
        .unwrap_or_else(|| panic!("no head_pan_joint in /joint_states:\n{text}"));
    let measured = positions[head];
    assert!(
        (measured - pan).abs() < 1e-6,
        "the simulated head at {measured} rad, commanded {pan} rad"
    );
}

/// The UR5 of `tests/models/` in its usual "up" pose (rad, chain order).
const UR5_START: [f64; 6] = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0];

/// `roslaunch whole_body_servo servo.launch` with the UR5 and `args` (the debug
/// binary's solver time), the robot descriptions on `ROS_PACKAGE_PATH`.
fn launch_ur5(core: &Roscore, args: &[&str]) -> Peer {
    let mut command = core.command("roslaunch");
    command
        .args([
            "whole_body_servo",
            "servo.launch",
            &format!("urdf:={}", repo("tests/models/ur5_robot.urdf")),
            &format!("config:={}", repo("tests/fixtures/ur5_servo.yaml")),
            "solver_time_limit:=0.5",
        ])
        .args(args)
        .env("ROS_PACKAGE_PATH", package_path())
        .env("WBS_BINARY", env!("CARGO_BIN_EXE_whole_body_servo"));
    let peer = core.spawn("roslaunch servo.launch", command);
    assert!(
        core.wait_for_subscriber("/whole_body_servo/event_in", "/whole_body_servo", TIMEOUT),
        "the node did not come up:\n{}",
        peer.output()
    );
    peer
}

#[test]
fn servo_launch_drives_a_ur5_through_its_trajectory_controller() {
    let _one_at_a_time = one_at_a_time();
    use whole_body_servo::model::RobotModel;
    let model = RobotModel::from_urdf_file(repo("tests/models/ur5_robot.urdf")).unwrap();
    let chain = model.chain("base_link", "tool0").unwrap();
    let names: Vec<String> = chain.joint_names().map(str::to_owned).collect();
    assert!(names.iter().all(|n| !n.contains("left_arm")), "{names:?}");
    let target: Vec<f64> = UR5_START
        .iter()
        .zip([0.3, -0.2, 0.3, -0.2, 0.3, 0.2])
        .map(|(q, d)| q + d)
        .collect();
    let goal = support::node_peers::ee_pose(&chain, &target);
    let core = Roscore::start();
    let topic = "/scaled_pos_joint_traj_controller/command";
    let joints: Vec<(String, f64)> = names.iter().cloned().zip(UR5_START).collect();
    let mut arm = PositionLoop::start(
        &core,
        "trajectory",
        topic,
        &repo("tests/models/ur5_robot.urdf"),
        &joints,
        ("base_link", "tool0"),
        &goal,
    );
    let rec = support::node_peers::recorder(&core, "/whole_body_servo", "/cmd_vel", &chain);
    let node = launch_ur5(&core, &[]);
    arm.start_robot_state_publisher(&core);
    let deadline = Instant::now() + TIMEOUT;
    while arm.error().is_none() {
        assert!(Instant::now() < deadline, "{}", arm.judge.output());
        std::thread::sleep(Duration::from_millis(100));
    }
    let start = arm.error().unwrap();
    assert!(start.0 > 0.1, "the goal is {start:?} away at the start");
    core.publish_once(
        "/whole_body_servo/event_in",
        "std_msgs/String",
        "data: e_start",
    );
    support::position_loop::wait_for_success(&rec, &node);
    let error = arm.assert_settled_at_goal(Duration::from_secs(2), (0.01, 0.05));
    eprintln!("UR5 through servo.launch: from {start:?} to {error:?} (m, rad) by tf");
    // The UR5's joints, in chain order, one point a tick of one control period.
    let points: Vec<Value> = arm
        .commands()
        .into_iter()
        .filter(|c| c["points"] == 1)
        .collect();
    assert!(
        points.len() > 5,
        "{} points:\n{}",
        points.len(),
        node.output()
    );
    // Nothing MBot's on the way: the node's parameters and topics are the UR5's.
    let state = core.system_state().unwrap();
    let published = state.published_by("/whole_body_servo");
    assert!(published.contains(&topic), "{published:?}");
    assert!(
        !published
            .iter()
            .any(|t| t.contains("cmd_vel") || t.contains("left_arm") || t.contains("velocity")),
        "{published:?}"
    );
    let mut echo = core.command("rostopic");
    echo.args(["echo", "-n", "1", "/whole_body_servo/parameters"]);
    let echoed = core.run(echo, TIMEOUT);
    echoed.assert_success("rostopic echo ~parameters");
    let message = first_echoed_message(&echoed.stdout);
    let parameters = message["data"].as_str().unwrap();
    assert!(
        !parameters.contains("mbot") && !parameters.contains("left_arm"),
        "{parameters}"
    );
}

#[test]
fn a_configuration_error_is_reported_once_and_not_respawned_into_a_loop() {
    let _one_at_a_time = one_at_a_time();
    let core = Roscore::start();
    // An end-effector frame the URDF does not have; respawn is on (servo.launch's
    // default, for the lost master).
    let node = launch_ur5(&core, &["ee_frame:=tool9"]);
    let reported = |text: &str| text.matches("not commanding").count();
    let deadline = Instant::now() + TIMEOUT;
    while reported(&node.output()) == 0 {
        assert!(Instant::now() < deadline, "no error:\n{}", node.output());
        std::thread::sleep(Duration::from_millis(100));
    }
    // Several seconds later: still one report, one process, no restart, no command.
    std::thread::sleep(Duration::from_secs(5));
    let output = node.output();
    assert_eq!(reported(&output), 1, "{output}");
    assert!(
        output.contains("tool9") && output.contains("tool0"),
        "{output}"
    );
    assert_eq!(
        output.matches("process[whole_body_servo-").count(),
        1,
        "{output}"
    );
    assert!(!output.contains("restarting process"), "{output}");
    let state = core.system_state().unwrap();
    let published = state.published_by("/whole_body_servo");
    assert!(
        !published
            .iter()
            .any(|t| t.contains("command") || t.contains("cmd_vel")),
        "{published:?}"
    );
    // The error on ~diagnostics at level ERROR; e_start is answered with e_failure.
    let mut echo = core.command("rostopic");
    echo.args(["echo", "-n", "1", "/whole_body_servo/diagnostics"]);
    let echoed = core.run(echo, TIMEOUT);
    echoed.assert_success("rostopic echo ~diagnostics");
    let status = &first_echoed_message(&echoed.stdout)["status"][0];
    assert_eq!(status["level"].as_i64(), Some(2), "{status:?}");
    assert!(
        status["message"]
            .as_str()
            .unwrap_or_default()
            .contains("tool9"),
        "{status:?}"
    );
    let mut event_out = core.command("rostopic");
    event_out.args(["echo", "-n", "1", "/whole_body_servo/event_out"]);
    let event_out = core.spawn("rostopic echo event_out", event_out);
    assert!(
        core.wait_for(TIMEOUT, |state| state.subscribers.iter().any(
            |(t, nodes)| {
                t == "/whole_body_servo/event_out"
                    && nodes.iter().any(|n| n.starts_with("/rostopic"))
            }
        )),
        "{}",
        event_out.output()
    );
    core.publish_once(
        "/whole_body_servo/event_in",
        "std_msgs/String",
        "data: e_start",
    );
    let echoed = event_out.wait_finished(TIMEOUT);
    assert!(echoed.stdout.contains("e_failure"), "{echoed:?}");
    // Fixed on the parameter server: the same process configures itself and serves.
    let mut set = core.command("rosparam");
    set.args(["set", "/whole_body_servo/ee_frame", "tool0"]);
    core.run(set, TIMEOUT).assert_success("rosparam set");
    assert!(
        core.wait_for_publisher(
            "/scaled_pos_joint_traj_controller/command",
            "/whole_body_servo",
            TIMEOUT
        ),
        "not configured after the fix:\n{}",
        node.output()
    );
    let output = node.output();
    assert!(output.contains("configuring again"), "{output}");
    assert_eq!(reported(&output), 1, "{output}");
    assert_eq!(
        output.matches("process[whole_body_servo-").count(),
        1,
        "{output}"
    );
}

//! `launch/sim.launch` on a private roscore: the simulator, Debian's
//! `robot_state_publisher` and the controller, found by roslaunch through
//! `package.xml` (ROS_PACKAGE_PATH = this repository) and the `nodes/` wrappers, which
//! run this build's binary (`WBS_BINARY`). `e_start` → `e_success` for a front and a
//! side goal; a moving object is followed.
#![cfg(feature = "ros")]

mod support;

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde_json::Value;
use support::ros_harness::{Peer, Roscore};

const TIMEOUT: Duration = Duration::from_secs(60);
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

fn pub_once(core: &Roscore, topic: &str, kind: &str, message: &str) {
    let mut command = core.command("rostopic");
    command.args(["pub", "-1", topic, kind, message]);
    core.run(command, TIMEOUT).assert_success("rostopic pub");
}

fn count_events(all: &[Value], event: &str) -> usize {
    all.iter()
        .filter(|r| r["topic"] == "event" && r["data"] == event)
        .count()
}

/// Sends e_start and waits for the `n`-th e_success (or fails on e_failure).
fn run_to_success(core: &Roscore, rec: &Peer, sim: &Peer, n: usize) -> Vec<Value> {
    pub_once(
        core,
        "/whole_body_servo/event_in",
        "std_msgs/String",
        "data: e_start",
    );
    wait_for_success(rec, sim, n)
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

/// Waits for the `n`-th e_success (fails on e_failure or after [`RUN_TIMEOUT`]).
fn wait_for_success(rec: &Peer, sim: &Peer, n: usize) -> Vec<Value> {
    let deadline = Instant::now() + RUN_TIMEOUT;
    loop {
        let all = records(rec);
        assert_eq!(
            count_events(&all, "e_failure"),
            0,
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
    position_tolerance: f64,
) -> (Roscore, Peer, Peer, Vec<Value>) {
    let core = Roscore::start();
    let rec = recorder(&core);
    let sim = launch(
        &core,
        &[
            &format!("object_pose:={object_pose}"),
            &format!("start_configuration:={start}"),
            &format!("position_tolerance:={position_tolerance}"),
        ],
    );
    if let Some(pose) = moved_to {
        let (t, q) = (pose.translation.vector, pose.rotation.coords);
        let message = format!(
            "{{header: {{frame_id: odom}}, pose: {{position: {{x: {}, y: {}, z: {}}}, \
             orientation: {{x: {}, y: {}, z: {}, w: {}}}}}}}",
            t.x, t.y, t.z, q.x, q.y, q.z, q.w
        );
        pub_once(
            &core,
            "/sim/object_pose",
            "geometry_msgs/PoseStamped",
            &message,
        );
    }
    let all = run_to_success(&core, &rec, &sim, 1);
    let success = all
        .iter()
        .find(|r| r["topic"] == "diagnostics" && diag(r, "event") == "e_success")
        .unwrap();
    eprintln!(
        "e_success: position error {} m, orientation error {} rad",
        diag(success, "position_error"),
        diag(success, "orientation_error")
    );
    assert!(
        numbers(diag(success, "position_error"))[0] <= position_tolerance,
        "{success}"
    );
    assert!(
        numbers(diag(success, "orientation_error"))[0] <= 0.05,
        "{success}"
    );
    assert_eq!(diag(success, "goal_source"), "tf");
    (core, rec, sim, all)
}

#[test]
fn sim_launch_reaches_a_front_goal_set_on_the_object_topic() {
    // Launched with the object far away; ~object_pose moves it in front of the robot.
    // Tolerance 2 cm: from pregrasp the current controller tuning sometimes settles
    // just above 1 cm from this goal (seen in the closed-loop tests too).
    let front = Isometry3::from_parts(
        Translation3::new(0.6, 0.1, 0.75),
        UnitQuaternion::from_euler_angles(0.0, -std::f64::consts::FRAC_PI_2, 0.0),
    );
    let (_core, _rec, _sim, all) = reaches(
        "[2.0, -1.5, 0.75, 0.0, -1.5708, 0.0]",
        "pregrasp",
        Some(&front),
        0.01,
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
    // The object on the robot's left, approached along +y, from the candle pose (as
    // the paper's base-side scenario): the base has to move.
    let (_core, _rec, _sim, all) = reaches(
        "[0.0, 1.1, 0.65, 0.0, -1.5708, 1.5708]",
        "candle",
        None,
        0.01,
    );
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
    let core = Roscore::start();
    let rec = recorder(&core);
    // Running from start-up (autostart) while the object moves at 1.4 cm/s; success
    // within 2 cm (the controller tracks with a lag of a few millimetres per tick).
    let sim = launch(
        &core,
        &[
            "object_pose:=[0.6, 0.1, 0.75, 0.0, -1.5708, 0.0]",
            "object_velocity:=[0.01, 0.01, 0.0]",
            "position_tolerance:=0.01",
            "autostart:=true",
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
    let running: Vec<&Value> = all
        .iter()
        .filter(|r| {
            r["topic"] == "diagnostics"
                && diag(r, "phase") == "running"
                && !diag(r, "goal").is_empty()
        })
        .collect();
    let t0 = running[0]["stamp"].as_f64().unwrap();
    for r in running
        .iter()
        .filter(|r| r["stamp"].as_f64().unwrap() > t0 + 5.0)
    {
        let e = numbers(diag(r, "position_error"))[0];
        assert!(e < 0.1, "error {e} m at {}", r["stamp"]);
    }
    // The goal reached is where the object had moved to, in odom.
    let goal_odom = |r: &Value| {
        let stamp = r["stamp"].as_f64().unwrap();
        let odom = all
            .iter()
            .rev()
            .find(|o| o["topic"] == "odom" && o["t"].as_f64().unwrap() <= stamp + 0.05)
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
    let success = all
        .iter()
        .find(|r| r["topic"] == "diagnostics" && diag(r, "event") == "e_success")
        .unwrap();
    let travelled = goal_odom(success) - goal_odom(running[0]);
    let elapsed = success["stamp"].as_f64().unwrap() - t0;
    let expected = Vector3::new(0.01, 0.01, 0.0) * elapsed;
    assert!(
        travelled.norm() > 0.01,
        "goal moved {travelled} in {elapsed} s"
    );
    assert!(
        (travelled - expected).norm() < 0.02,
        "goal moved {travelled} in {elapsed} s, the object {expected}"
    );
}

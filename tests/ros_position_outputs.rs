//! The position outputs on a real roscore through `launch/mbot.launch` (which is
//! `servo.launch` with MBot's files): `joint_command:=trajectory` to a rospy stand-in
//! for a `JointTrajectoryController`, and `joint_command:=position_group` to one for a
//! `JointGroupPositionController`, each moving MBot's arm (`robots/mbot.urdf`) toward
//! the commands with a lag and publishing `/joint_states`; Debian's
//! robot_state_publisher and a tf2 judge measure the gripper against the goal (see
//! `tests/support/position_loop.rs`). The gripper reaches the goal within the
//! tolerances, no joint limit is exceeded, every message fits the controller's
//! interface (zero stamp, the chain's joints in order, one point with positions and
//! velocities, `time_from_start` one control period), and the run ends with a stop.
#![cfg(feature = "ros")]

mod common;
mod support;

use std::time::Duration;

use nalgebra::Isometry3;
use serde_json::Value;
use support::node_peers::{
    TIMEOUT, diag, is_diag, pregrasp, recorder, records, repo, send_event, wait_subscribed,
};
use support::position_loop::{PositionLoop, wait_for_success};
use support::ros_harness::{Peer, Roscore};
use whole_body_servo::model::Chain;

/// Tolerances given to the node (m, rad): the simulation values.
const TOLERANCE: (f64, f64) = (0.01, 0.05);

/// The gripper with every joint a third of the way from pregrasp to the middle of its
/// range (35 cm, 1 rad away): reachable by the arm alone, out of the limit zones.
fn goal(chain: &Chain, q0: &[f64]) -> Isometry3<f64> {
    common::fk(chain, &common::toward_middle(chain, q0, 1.0 / 3.0))
}

/// `roslaunch whole_body_servo mbot.launch` in arm mode with the simulation tolerances
/// and `args`, the debug binary's solver time; waits until the node is up.
fn launch(core: &Roscore, args: &[&str]) -> Peer {
    let mut command = core.command("roslaunch");
    command
        .args([
            "whole_body_servo",
            "mbot.launch",
            "mode:=arm",
            "solver_time_limit:=0.5",
            &format!("position_tolerance:={}", TOLERANCE.0),
            &format!("orientation_tolerance:={}", TOLERANCE.1),
        ])
        .args(args)
        .env("ROS_PACKAGE_PATH", env!("CARGO_MANIFEST_DIR"))
        .env("WBS_BINARY", env!("CARGO_BIN_EXE_whole_body_servo"));
    let node = core.spawn("roslaunch mbot.launch", command);
    wait_subscribed(core, "/whole_body_servo", &node);
    node
}

/// Runs the loop with the stand-in in `mode` on `topic` and the node launched with
/// `args`; returns the peers (the roslaunch and the recorder last) once e_success came.
fn reach(mode: &str, topic: &str, args: &[&str]) -> (Roscore, PositionLoop, Peer, Peer) {
    let core = Roscore::start();
    let (chain, q0) = pregrasp();
    let joints: Vec<(String, f64)> = chain
        .joint_names()
        .map(str::to_owned)
        .zip(q0.iter().copied())
        .collect();
    let mut arm = PositionLoop::start(
        &core,
        mode,
        topic,
        &repo("robots/mbot.urdf"),
        &joints,
        ("base_link", "left_arm_virtual_endeffector"),
        &goal(&chain, &q0),
    );
    let rec = recorder(&core, "/whole_body_servo", "/cmd_vel", &chain);
    let node = launch(&core, args);
    arm.start_robot_state_publisher(&core);
    // The judge sees the arm before the run starts.
    let deadline = std::time::Instant::now() + TIMEOUT;
    while arm.error().is_none() {
        assert!(
            std::time::Instant::now() < deadline,
            "{}",
            arm.judge.output()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let start = arm.error().unwrap();
    assert!(start.0 > 0.3, "the goal is {start:?} away at the start");
    send_event(&core, "/whole_body_servo", "e_start");
    wait_for_success(&rec, &node);
    eprintln!(
        "{mode}: e_success, the gripper {:?} (m, rad) from the goal by tf",
        arm.error()
    );
    // The node published positions, never per-joint velocities.
    let state = core.system_state().unwrap();
    let published = state.published_by("/whole_body_servo");
    assert!(published.contains(&topic), "{published:?}");
    assert!(
        !published.iter().any(|t| t.contains("_velocity_controller")),
        "{published:?}"
    );
    (core, arm, node, rec)
}

/// Stops the node (SIGINT to roslaunch) and returns the commands the stand-in got from
/// its shutdown: the three zero commands.
fn shutdown_commands(arm: &PositionLoop, mut node: Peer) -> Vec<Value> {
    let before = arm.commands().len();
    node.stop();
    std::thread::sleep(Duration::from_millis(500));
    arm.commands()[before..].to_vec()
}

/// Checks the diagnostics of the moving ticks: positions published, no re-seed.
fn check_diagnostics(all: &[Value]) {
    let moving: Vec<&Value> = all
        .iter()
        .filter(|r| is_diag(r) && diag(r, "position_command") == "point")
        .collect();
    assert!(moving.len() > 5, "{} moving ticks", moving.len());
    for r in &moving {
        assert_eq!(diag(r, "joint_positions").split(',').count(), 7, "{r}");
        assert_eq!(diag(r, "q_measured").split(',').count(), 7, "{r}");
        assert_eq!(diag(r, "position_reseeds"), "0", "{r}");
    }
}

#[test]
fn the_trajectory_output_drives_a_lagging_trajectory_controller_to_the_goal() {
    let (_core, arm, node, rec) = reach(
        "trajectory",
        "/arm_controller/command",
        &[
            "joint_command:=trajectory",
            "joint_trajectory_topic:=/arm_controller/command",
        ],
    );
    let error = arm.assert_settled_at_goal(Duration::from_secs(2), TOLERANCE);
    eprintln!("trajectory: settled {error:?} (m, rad) from the goal");
    check_diagnostics(&records(&rec));
    let commands = arm.commands();
    let points: Vec<&Value> = commands.iter().filter(|c| c["points"] == 1).collect();
    assert!(
        points.len() > 5,
        "{} points:\n{}",
        points.len(),
        node.output()
    );
    for p in &points {
        let t = p["time_from_start"].as_f64().unwrap();
        assert!((t - 0.05).abs() < 1e-9, "time_from_start {t} s: {p}");
    }
    // Braking ends with a stop: an empty trajectory after the last point.
    let last_point = commands.iter().rposition(|c| c["points"] == 1).unwrap();
    assert!(
        commands[last_point..].iter().any(|c| c["points"] == 0),
        "no empty trajectory after the last point: {:?}",
        &commands[last_point..]
    );
    // Shutdown stops the same way.
    let at_shutdown = shutdown_commands(&arm, node);
    assert!(
        !at_shutdown.is_empty() && at_shutdown.iter().all(|c| c["points"] == 0),
        "{at_shutdown:?}"
    );
}

#[test]
fn the_position_group_output_drives_a_lagging_position_controller_to_the_goal() {
    let (_core, arm, node, rec) = reach(
        "group",
        "/arm_position_controller/command",
        &[
            "joint_command:=position_group",
            "joint_group_command_topic:=/arm_position_controller/command",
        ],
    );
    let error = arm.assert_settled_at_goal(Duration::from_secs(2), TOLERANCE);
    eprintln!("position_group: settled {error:?} (m, rad) from the goal");
    let all = records(&rec);
    check_diagnostics(&all);
    // The last command holds the last commanded positions.
    let commands = arm.commands();
    let last = commands.last().unwrap();
    let last_point = all
        .iter()
        .rev()
        .find(|r| is_diag(r) && diag(r, "position_command") == "point")
        .unwrap();
    let held: Vec<f64> = last["positions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let commanded: Vec<f64> = diag(last_point, "joint_positions")
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(held, commanded);
    // The run is over: shutdown publishes no position (one from the last run could
    // move an arm that another node has moved since).
    let at_shutdown = shutdown_commands(&arm, node);
    assert!(at_shutdown.is_empty(), "{at_shutdown:?}");
}

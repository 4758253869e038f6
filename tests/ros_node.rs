//! `whole_body_servo node` on a real roscore (Debian `ros-core`), with `rostopic pub`
//! publishing `/joint_states`, a rospy peer publishing the goal on `/tf`, and a rospy
//! recorder of everything the node publishes (`tests/scripts/node_*.py`); events go out
//! through `tests/scripts/publish_once.py`. Each test has its own roscore; every
//! process is stopped by PID.
#![cfg(feature = "ros")]

mod support;

use std::process::Command;
use std::time::Duration;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use serde_json::Value;
use support::node_peers::*;
use support::ros_harness::{Peer, Roscore, SystemState, first_echoed_message};

#[test]
fn e_start_moves_toward_the_goal_and_stale_joint_states_give_zero() {
    let core = Roscore::start();
    let (chain, q) = pregrasp();
    let ee = ee_pose(&chain, &q);
    let goal = Isometry3::from_parts(
        Translation3::new(0.1, -0.05, 0.03),
        UnitQuaternion::identity(),
    ) * ee;
    let _goal = publish_goal(&core, &goal);
    let mut joints = publish_joint_states(&core, &chain, &q);
    let rec = recorder(&core, "/whole_body_servo", "/cmd_vel", &chain);
    let node = start_node(&core, &[]);
    wait_subscribed(&core, "/whole_body_servo", &node);
    // Idle: diagnostics but no command.
    let idle = wait_for(&rec, "idle diagnostics", &node, |all| {
        all.iter().filter(|r| is_diag(r)).count() >= 3
    });
    assert!(
        idle.iter()
            .all(|r| r["topic"] != "cmd_vel" && r["topic"] != "joint"),
        "commands while idle"
    );
    assert!(
        idle.iter()
            .filter(|r| is_diag(r))
            .all(|r| diag(r, "phase") == "idle")
    );

    send_event(&core, "/whole_body_servo", "e_start");
    let all = wait_for(&rec, "moving commands", &node, |all| {
        all.iter()
            .filter(|r| is_diag(r) && diag(r, "command") == "move")
            .count()
            >= 5
            && all.iter().any(|r| r["topic"] == "cmd_vel")
    });
    let moving: Vec<&Value> = all
        .iter()
        .filter(|r| is_diag(r) && diag(r, "command") == "move")
        .collect();
    for r in &moving {
        let qd = numbers(diag(r, "joint_velocities"));
        let base = numbers(diag(r, "base_velocity"));
        assert_eq!(qd.len(), 7);
        assert!(qd.iter().chain(&base).all(|v| v.is_finite()));
        assert!(qd.iter().chain(&base).any(|v| v.abs() > 1e-4), "{r}");
        assert_eq!(numbers(diag(r, "q")), q, "the positions published");
        let v = ee_velocity(&chain, &q, &qd, &base);
        let toward = goal.translation.vector - ee.translation.vector;
        assert!(
            v.dot(&toward) > 0.5 * v.norm() * toward.norm(),
            "end effector moves at {v} while the goal is at {toward}"
        );
        assert_eq!(diag(r, "goal_source"), "tf");
        assert!(!diag(r, "goal_stamp").is_empty() && !diag(r, "joint_states_stamp").is_empty());
    }
    let commands: Vec<&Value> = all.iter().filter(|r| r["topic"] == "joint").collect();
    assert!(
        commands
            .iter()
            .any(|r| r["v"].as_f64().unwrap().abs() > 1e-4)
    );
    assert!(
        commands
            .iter()
            .all(|r| r["v"].as_f64().unwrap().is_finite())
    );

    // Kill the joint_states publisher: zero commands once they are older than 0.25 s.
    joints.stop();
    let all = wait_for(
        &rec,
        "zero command after stale joint_states",
        &node,
        |all| {
            all.iter()
                .filter(|r| is_diag(r) && diag(r, "reason").contains("stale"))
                .count()
                >= 3
        },
    );
    let mut first_zero_age = None;
    for r in all
        .iter()
        .filter(|r| is_diag(r) && diag(r, "phase") == "running")
    {
        let age = r["stamp"].as_f64().unwrap() - secs(diag(r, "joint_states_stamp_newest"));
        if diag(r, "command") == "move" {
            assert!(age <= 0.25 + 1e-6, "moved on joint_states {age} s old");
        } else if first_zero_age.is_none() && diag(r, "reason").contains("stale") {
            first_zero_age = Some(age);
        }
    }
    let first_zero_age = first_zero_age.unwrap();
    // One 50 ms period after the 0.25 s timeout, plus scheduling slack on a loaded machine.
    assert!(
        first_zero_age <= 0.35,
        "first zero command {first_zero_age} s after the last joint_states"
    );
    let last_cmd = all.iter().rev().find(|r| r["topic"] == "cmd_vel").unwrap();
    assert_eq!(last_cmd["x"], 0.0);
    assert_eq!(last_cmd["wz"], 0.0);
    eprintln!("first zero command {first_zero_age:.3} s after the last joint_states message");
}

#[test]
fn e_stop_gives_zero_and_e_stopped_and_remapping_works() {
    let core = Roscore::start();
    let (chain, q) = pregrasp();
    let goal = Isometry3::from_parts(Translation3::new(0.2, 0.0, 0.0), UnitQuaternion::identity())
        * ee_pose(&chain, &q);
    let _goal = publish_goal(&core, &goal);
    let _joints = publish_joint_states(&core, &chain, &q);
    let rec = recorder(&core, "/servo", "/other", &chain);
    let node = start_node(
        &core,
        &["__name:=servo", "/cmd_vel:=/other", "_autostart:=true"],
    );
    wait_subscribed(&core, "/servo", &node);
    assert!(core.wait_for_publisher("/other", "/servo", TIMEOUT));
    let state = core.system_state().unwrap();
    assert!(
        !state.publishers.iter().any(|(t, _)| t == "/cmd_vel"),
        "{:?}",
        state.publishers
    );
    // Autostart: moving without e_start, on the remapped topic.
    wait_for(&rec, "commands on /other", &node, |all| {
        all.iter().any(|r| r["topic"] == "cmd_vel")
            && all
                .iter()
                .any(|r| r["topic"] == "joint" && r["v"].as_f64().unwrap().abs() > 1e-4)
    });
    send_event(&core, "/servo", "e_stop");
    let all = wait_for(&rec, "e_stopped", &node, |all| {
        events(all).contains(&"e_stopped".to_owned())
            && all
                .iter()
                .filter(|r| is_diag(r) && diag(r, "phase") == "stopped")
                .count()
                >= 3
    });
    assert_eq!(events(&all), vec!["e_stopped"]);
    let last_twist = all.iter().rev().find(|r| r["topic"] == "cmd_vel").unwrap();
    assert_eq!(
        (last_twist["x"].as_f64(), last_twist["y"].as_f64()),
        (Some(0.0), Some(0.0))
    );
    for joint in chain.joint_names() {
        let last = all
            .iter()
            .rev()
            .find(|r| r["topic"] == "joint" && r["joint"] == joint)
            .unwrap();
        assert_eq!(last["v"].as_f64(), Some(0.0), "{joint}");
    }
    // After e_stop the node brakes to rest within the acceleration limits ("move"
    // ticks with input_status braking, then one "zero"), and publishes nothing after.
    let stopped: Vec<String> = all
        .iter()
        .filter(|r| is_diag(r) && diag(r, "phase") == "stopped")
        .map(|r| diag(r, "command").to_owned())
        .collect();
    let first_nothing = stopped.iter().position(|c| c == "nothing").unwrap();
    assert!(
        stopped[..first_nothing]
            .iter()
            .all(|c| c == "move" || c == "zero"),
        "{stopped:?}"
    );
    assert!(
        stopped[first_nothing..].iter().all(|c| c == "nothing"),
        "{stopped:?}"
    );
}

#[test]
fn missing_goal_frame_fails_after_the_hold_timeout_without_motion() {
    let core = Roscore::start();
    let (chain, q) = pregrasp();
    let _joints = publish_joint_states(&core, &chain, &q);
    let rec = recorder(&core, "/whole_body_servo", "/cmd_vel", &chain);
    let node = start_node(
        &core,
        &["_goal_hold_timeout:=0.5", "_goal_frame:=no_such_marker"],
    );
    wait_subscribed(&core, "/whole_body_servo", &node);
    send_event(&core, "/whole_body_servo", "e_start");
    let all = wait_for(&rec, "e_failure", &node, |all| {
        events(all).contains(&"e_failure".to_owned())
    });
    assert_eq!(events(&all), vec!["e_failure"]);
    assert!(
        all.iter()
            .filter(|r| r["topic"] == "cmd_vel")
            .all(|r| r["x"] == 0.0 && r["y"] == 0.0 && r["wz"] == 0.0)
    );
    assert!(
        all.iter()
            .filter(|r| r["topic"] == "joint")
            .all(|r| r["v"] == 0.0)
    );
    let running: Vec<&Value> = all
        .iter()
        .filter(|r| is_diag(r) && diag(r, "phase") == "running")
        .collect();
    assert!(!running.is_empty());
    assert!(
        running
            .iter()
            .all(|r| diag(r, "command") == "zero" && diag(r, "reason").contains("waiting"))
    );
    let failed = all
        .iter()
        .find(|r| is_diag(r) && diag(r, "event") == "e_failure")
        .unwrap();
    assert!(
        diag(failed, "reason").contains("no_such_marker"),
        "{failed}"
    );
    let waited = failed["stamp"].as_f64().unwrap() - running[0]["stamp"].as_f64().unwrap();
    assert!(waited >= 0.4, "failed after {waited} s");
}

/// Starts the node with `args` (and MBot's URDF unless given), for a configuration error.
fn start_expecting_error(core: &Roscore, args: &[&str]) -> Peer {
    let mut command: Command = core.command(NODE);
    command.arg("node");
    if !args.iter().any(|a| a.starts_with("_urdf_file:=")) {
        command.arg(format!("_urdf_file:={}", repo("robots/mbot.urdf")));
    }
    command.args(args);
    core.spawn(&format!("node {args:?}"), command)
}

/// Waits until `node` reported its configuration error, then checks it reported it once,
/// naming each of `expected`, and is still up a second later.
fn assert_reported_once_and_up(node: &mut Peer, expected: &[&str]) {
    let deadline = std::time::Instant::now() + TIMEOUT;
    while !node.stderr().contains("not commanding") {
        assert!(
            std::time::Instant::now() < deadline,
            "no configuration error:\n{}",
            node.output()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    std::thread::sleep(Duration::from_secs(1));
    assert!(
        node.wait_timeout(Duration::ZERO).is_none(),
        "exited:\n{}",
        node.output()
    );
    let stderr = node.stderr();
    assert_eq!(
        stderr.matches("not commanding").count(),
        1,
        "not reported once:\n{stderr}"
    );
    for text in expected {
        assert!(stderr.contains(text), "'{text}' not in:\n{stderr}");
    }
}

#[test]
fn bad_parameters_are_reported_once_and_the_node_waits_without_commanding() {
    let core = Roscore::start();
    let cases: [(&[&str], &[&str]); 6] = [
        (&["__name:=a", "_rate:=-1"], &["'rate'"]),
        (
            &["__name:=b", "_ee_source:=camera"],
            &["'~ee_source'", "camera"],
        ),
        (
            &["__name:=c", "_joint_state_timeout:=0"],
            &["joint_state_timeout"],
        ),
        (
            &["__name:=d", "_rat:=20"],
            &["'rat'", "did you mean 'rate'"],
        ),
        (
            &["__name:=e", "_urdf_file:=/nonexistent.urdf"],
            &["/nonexistent.urdf"],
        ),
        // Without ~urdf_file and /robot_description: a clear message too.
        (
            &["__name:=f", "_urdf_file:=''"],
            &["/robot_description is not readable"],
        ),
    ];
    // All at once (each takes a few seconds to start), then each checked.
    let mut nodes: Vec<(Peer, &[&str])> = cases
        .iter()
        .map(|(args, expected)| (start_expecting_error(&core, args), *expected))
        .collect();
    for (node, expected) in &mut nodes {
        assert_reported_once_and_up(node, expected);
    }
    // None of them advertised a command topic.
    let state = core.system_state().unwrap();
    assert!(
        !state
            .publishers
            .iter()
            .any(|(t, _)| t.contains("command") || t == "/cmd_vel"),
        "{:?}",
        state.publishers
    );
    // SIGINT: exit code 2, the configuration's.
    for (mut node, _) in nodes {
        assert_eq!(node.stop(), "exit status: 2", "{}", node.output());
    }
}

#[test]
fn namespace_group_command_and_arm_mode_shape_the_interface() {
    let core = Roscore::start();
    let node = start_node(
        &core,
        &["__ns:=/robot", "_joint_command:=group", "_mode:=arm"],
    );
    let name = "/robot/whole_body_servo";
    assert!(
        core.wait_for_subscriber("/robot/joint_states", name, TIMEOUT),
        "{}",
        node.output()
    );
    assert!(core.wait_for_publisher(
        "/robot/joint_group_velocity_controller/command",
        name,
        TIMEOUT
    ));
    // The node registers its topics one after the other: wait for all of them.
    let interface = |state: &SystemState| {
        state.has_subscriber("/tf", name)
            && state.has_subscriber("/tf_static", name)
            && state.has_subscriber("/robot/whole_body_servo/event_in", name)
            && state.has_subscriber("/robot/whole_body_servo/goal_pose", name)
            && state.has_publisher("/robot/whole_body_servo/diagnostics", name)
            && state.has_publisher("/robot/whole_body_servo/parameters", name)
    };
    assert!(
        core.wait_for(TIMEOUT, interface),
        "{:?}\n{}",
        core.system_state(),
        node.output()
    );
    let state = core.system_state().unwrap();
    // The parameters it runs with, latched, as YAML (what `replay` takes from a bag).
    let mut echo = core.command("rostopic");
    echo.args(["echo", "-n", "1", "/robot/whole_body_servo/parameters"]);
    let echoed = core.run(echo, TIMEOUT);
    echoed.assert_success("rostopic echo ~parameters");
    let parameters = echoed_parameters(&echoed.stdout);
    assert_eq!(
        parameters["joint_command"].as_str(),
        Some("group"),
        "{parameters:?}"
    );
    assert_eq!(parameters["mode"].as_str(), Some("arm"), "{parameters:?}");
    // Arm mode: no base command; group mode: no per-joint topics.
    let published: Vec<&String> = state
        .publishers
        .iter()
        .filter(|(_, nodes)| nodes.iter().any(|n| n == name))
        .map(|(t, _)| t)
        .collect();
    assert!(
        !published.iter().any(|t| t.ends_with("cmd_vel")),
        "{published:?}"
    );
    assert!(
        !published
            .iter()
            .any(|t| t.ends_with("_velocity_controller/command") && !t.contains("group")),
        "{published:?}"
    );
}

/// The parameters YAML inside the first `std_msgs/String` that `rostopic echo` printed.
/// rostopic prints the message as YAML and folds a long `data` string over lines (where
/// depends on the paths and key order inside), so it is parsed, never matched as text.
fn echoed_parameters(stdout: &str) -> serde_norway::Value {
    let message = first_echoed_message(stdout);
    let data = message["data"]
        .as_str()
        .unwrap_or_else(|| panic!("no data: {message:?}"));
    serde_norway::from_str(data).unwrap_or_else(|e| panic!("~parameters is not YAML ({e}): {data}"))
}

#[test]
fn echoed_parameters_survive_rostopic_line_folding() {
    // Verbatim from a CI run where the fold fell inside `joint_command: group`.
    let stdout = "data: \"urdf_file: /check/work/main/robots/mbot.urdf\\nsolver_time_limit: 0.5\\njoint_command:\\\n  \\ group\\nmode: arm\\n\"\n---\n";
    let parameters = echoed_parameters(stdout);
    assert_eq!(parameters["joint_command"].as_str(), Some("group"));
    assert_eq!(parameters["mode"].as_str(), Some("arm"));
    assert_eq!(parameters["solver_time_limit"].as_f64(), Some(0.5));
}

#[test]
fn sigint_while_moving_ends_with_a_zero_command_and_exit_0() {
    let core = Roscore::start();
    let (chain, q) = pregrasp();
    let goal = Isometry3::from_parts(Translation3::new(0.1, 0.0, 0.0), UnitQuaternion::identity())
        * ee_pose(&chain, &q);
    let _goal = publish_goal(&core, &goal);
    let _joints = publish_joint_states(&core, &chain, &q);
    let rec = recorder(&core, "/whole_body_servo", "/cmd_vel", &chain);
    let mut node = start_node(&core, &["_autostart:=true"]);
    wait_for(&rec, "moving commands", &node, |all| {
        all.iter()
            .any(|r| r["topic"] == "joint" && r["v"].as_f64().unwrap().abs() > 1e-4)
    });
    assert_eq!(node.stop(), "exit status: 0", "{}", node.output());
    std::thread::sleep(Duration::from_millis(500));
    let all = records(&rec);
    for joint in chain.joint_names() {
        let last = all
            .iter()
            .rev()
            .find(|r| r["topic"] == "joint" && r["joint"] == joint)
            .unwrap();
        assert_eq!(last["v"].as_f64(), Some(0.0), "{joint}");
    }
    let last = all.iter().rev().find(|r| r["topic"] == "cmd_vel").unwrap();
    assert_eq!(
        (last["x"].as_f64(), last["wz"].as_f64()),
        (Some(0.0), Some(0.0))
    );
}

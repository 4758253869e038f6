//! Faults real ROS 1 stacks produce, each on its own roscore with Debian peers
//! (`rosbag play`, `rostopic pub`, rospy scripts in `tests/scripts/`): time going
//! backwards (`rosbag play --loop --clock`), `/joint_states` floods from two publishers,
//! broken and contradicting transforms on `/tf`, malformed `/joint_states`, and a
//! master that dies and comes back. Judged on what the node publishes and how it
//! exits, recorded by a rospy peer.
#![cfg(feature = "ros")]

mod support;

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use serde_json::Value;
use support::node_peers::*;
use support::ros_harness::Roscore;

/// The diagnostics records (in arrival order).
fn diagnostics(all: &[Value]) -> Vec<&Value> {
    all.iter().filter(|r| is_diag(r)).collect()
}

fn count(r: &Value, key: &str) -> u64 {
    diag(r, key).parse().unwrap_or(0)
}

#[test]
fn time_going_backwards_clears_tf_and_joint_states_and_the_node_resumes() {
    let core = Roscore::start();
    let mut set = core.command("rosparam");
    set.args(["set", "/use_sim_time", "true"]);
    core.run(set, TIMEOUT).assert_success("rosparam set");
    let (chain, _) = pregrasp();
    let rec = recorder(&core, "/whole_body_servo", "/cmd_vel", &chain);
    let node = start_node(&core, &[]);
    wait_subscribed(&core, "/whole_body_servo", &node);
    // The front fixture bag's inputs (with its e_start), looped: at each loop /clock
    // jumps back by the bag's length.
    let mut play = core.command("rosbag");
    play.args(["play", "--clock", "--loop", "-q", "-d", "1"])
        .arg(repo("tests/fixtures/bags/front.bag"))
        .args(["--topics", "/joint_states", "/tf", "/tf_static"])
        .arg("/whole_body_servo/event_in");
    let mut player = core.spawn("rosbag play --loop", play);
    let all = wait_for(
        &rec,
        "a run resumed after the clock jumped back",
        &node,
        |all| {
            let d = diagnostics(all);
            d.iter().any(|r| count(r, "time_jumps") >= 1)
                && d.iter()
                    .skip_while(|r| count(r, "time_jumps") == 0)
                    .filter(|r| diag(r, "command") == "move")
                    .count()
                    >= 10
        },
    );
    player.stop();
    let d = diagnostics(&all);
    let jump = d.iter().position(|r| count(r, "time_jumps") >= 1).unwrap();
    let back: f64 = diag(d[jump], "last_time_jump").parse().unwrap();
    assert!(back > 1.0, "jumped back by {back} s");
    // The tick that saw the jump and those until fresh inputs: zero, never a command
    // from the stale tf or joint states.
    assert_ne!(diag(d[jump], "command"), "move", "{}", d[jump]);
    for r in &d[jump..] {
        if diag(r, "command") != "move" {
            continue;
        }
        let now = secs(diag(r, "stamp"));
        let goal_stamp = secs(diag(r, "goal_stamp"));
        let joints_stamp = secs(diag(r, "joint_states_stamp_newest"));
        // Inputs from before the jump are stamped up to the bag's length (5 s) after
        // the new clock; rosbag play's own stamps run ahead of /clock by a few ms.
        assert!(
            goal_stamp <= now + 0.5 && joints_stamp <= now + 0.5,
            "a command at {now} from inputs stamped {goal_stamp} / {joints_stamp} (before the jump)"
        );
    }
    let output = node.output();
    assert!(
        output.contains("time went backwards"),
        "no log line:\n{output}"
    );
}

#[test]
fn broken_and_contradicting_transforms_are_rejected_counted_and_the_goal_kept() {
    let core = Roscore::start();
    let (chain, q) = pregrasp();
    let goal = Isometry3::from_parts(
        Translation3::new(0.1, -0.05, 0.03),
        UnitQuaternion::identity(),
    ) * ee_pose(&chain, &q);
    let _goal = publish_goal(&core, &goal);
    let _joints = publish_joint_states(&core, &chain, &q);
    let rec = recorder(&core, "/whole_body_servo", "/cmd_vel", &chain);
    let node = start_node(&core, &["_autostart:=true"]);
    wait_subscribed(&core, "/whole_body_servo", &node);
    wait_for(&rec, "the goal in use", &node, |all| {
        diagnostics(all)
            .iter()
            .any(|r| diag(r, "input_status") == "used")
    });
    let mut bad = core.python(repo("tests/scripts/publish_bad_tf.py"));
    bad.args(["base_link", "ar_marker_0", "odom"]);
    let mut bad = core.spawn("bad tf", bad);
    let kinds = [
        "NaN or infinite",
        "not normalised",
        "already has parent",
        "a loop",
    ];
    let all = wait_for(&rec, "every kind of transform rejected", &node, |all| {
        let d = diagnostics(all);
        kinds.iter().all(|kind| {
            d.iter()
                .any(|r| diag(r, "last_rejected_input").contains(kind))
        })
    });
    bad.stop();
    let d = diagnostics(&all);
    let rejected = d.iter().map(|r| count(r, "rejected_tf")).max().unwrap_or(0);
    // Ten of each kind per cycle, at 20 Hz: every one is counted.
    assert!(rejected >= 30, "{rejected} transforms counted");
    // Every tick kept the true goal.
    let expected = goal.translation.vector;
    let used: Vec<&&Value> = d
        .iter()
        .filter(|r| diag(r, "input_status") == "used")
        .collect();
    assert!(used.len() > 5);
    for r in used {
        let g = numbers(diag(r, "goal"));
        let err = (g[0] - expected.x)
            .abs()
            .max((g[1] - expected.y).abs())
            .max((g[2] - expected.z).abs());
        assert!(err < 1e-9, "goal corrupted: {g:?}");
    }
}

#[test]
fn malformed_joint_states_are_rejected_by_message_and_named() {
    let core = Roscore::start();
    let (chain, q) = pregrasp();
    let _joints = publish_joint_states(&core, &chain, &q);
    let rec = recorder(&core, "/whole_body_servo", "/cmd_vel", &chain);
    let node = start_node(&core, &[]);
    wait_subscribed(&core, "/whole_body_servo", &node);
    for message in [
        "{name: [left_arm_joint0, left_arm_joint1], position: [0.1]}",
        "{name: [left_arm_joint2, left_arm_joint2], position: [0.1, 0.2]}",
    ] {
        let mut command = core.command("rostopic");
        command.args([
            "pub",
            "-r",
            "5",
            "/joint_states",
            "sensor_msgs/JointState",
            message,
        ]);
        let mut peer = core.spawn("bad joint_states", command);
        let all = wait_for(&rec, "a rejected joint_states", &node, |all| {
            diagnostics(all).iter().any(|r| {
                count(r, "rejected_joint_states") >= 1
                    && diag(r, "last_rejected_input").contains(if message.contains("[0.1]}") {
                        "position"
                    } else {
                        "left_arm_joint2"
                    })
            })
        });
        peer.stop();
        // The good publisher's positions are what the node used, never the bad ones.
        for r in diagnostics(&all) {
            let used = numbers(diag(r, "q"));
            if !used.is_empty() {
                assert_eq!(used, q, "positions from a rejected message");
            }
        }
    }
}

#[test]
fn a_joint_states_flood_from_two_publishers_keeps_the_rate_and_the_tick_bounded() {
    let core = Roscore::start();
    let (chain, q) = pregrasp();
    let ee = ee_pose(&chain, &q);
    let goal = Isometry3::from_parts(
        Translation3::new(0.15, 0.0, 0.0),
        UnitQuaternion::identity(),
    ) * ee;
    let _goal = publish_goal(&core, &goal);
    let names: Vec<String> = chain
        .joint_names()
        .zip(&q)
        .map(|(n, v)| format!("{n}={v}"))
        .collect();
    // Two publishers with different joint subsets, 1 kHz each.
    let (first, second) = names.split_at(4);
    let mut floods = [first, second].map(|subset| {
        let mut command = core.python(repo("tests/scripts/flood_joint_states.py"));
        command.arg("1000").args(
            subset
                .iter()
                .chain(["head_pan_joint=0.0".to_owned()].iter()),
        );
        core.spawn("joint_states flood", command)
    });
    let rec = recorder(&core, "/whole_body_servo", "/cmd_vel", &chain);
    let node = start_node(&core, &["_autostart:=true"]);
    wait_subscribed(&core, "/whole_body_servo", &node);
    wait_for(&rec, "moving", &node, |all| {
        diagnostics(all)
            .iter()
            .any(|r| diag(r, "command") == "move")
    });
    let window = Duration::from_secs(4);
    let start = Instant::now();
    let before = diagnostics(&records(&rec)).len();
    std::thread::sleep(window);
    let all = records(&rec);
    let elapsed = start.elapsed().as_secs_f64();
    let ticks = diagnostics(&all).len() - before;
    for f in &mut floods {
        let sent: Vec<u64> = f
            .stdout()
            .lines()
            .filter_map(|l| serde_json::from_str::<Value>(l).ok())
            .filter_map(|v| v["sent"].as_u64())
            .collect();
        f.stop();
        // The flood really was one: at least 300 messages a second from each peer.
        let rate = sent.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0);
        assert!(rate >= 300, "flood of only {rate} messages a second");
    }
    // 20 Hz nominal: at least 80 % of the ticks came, and no tick took long.
    let expected = 20.0 * elapsed;
    assert!(
        ticks as f64 >= 0.8 * expected,
        "{ticks} ticks in {elapsed:.1} s under the flood"
    );
    let worst = diagnostics(&all)
        .iter()
        .filter_map(|r| diag(r, "tick_time").parse::<f64>().ok())
        .fold(0.0, f64::max);
    assert!(worst < 0.05, "a tick took {worst} s under the flood");
    // Both subsets were merged: the node used every joint.
    let last = diagnostics(&all)
        .into_iter()
        .rev()
        .find(|r| diag(r, "command") == "move")
        .unwrap();
    assert_eq!(numbers(diag(last, "q")).len(), 7);
}

/// How soon after the master dies the node has said so: its watchdog (a check every
/// 0.25 s, 1 s without an answer), roscore's own shutdown and roslaunch's relay of the
/// log (measured 1.7–1.9 s on the 2-core machine, loaded and not).
const MASTER_LOST_WITHIN: f64 = 3.0;

#[test]
fn a_dead_master_gives_zero_and_an_exit_and_roslaunch_respawns_the_node() {
    let mut core = Roscore::start();
    let (chain, q) = pregrasp();
    let goal = Isometry3::from_parts(Translation3::new(0.3, 0.0, 0.0), UnitQuaternion::identity())
        * ee_pose(&chain, &q);
    let _goal = publish_goal(&core, &goal);
    let _joints = publish_joint_states(&core, &chain, &q);
    let rec = recorder(&core, "/whole_body_servo", "/cmd_vel", &chain);
    let mut launch = core.command("roslaunch");
    launch
        .args([
            "whole_body_servo",
            "mbot.launch",
            "solver_time_limit:=0.5",
            "autostart:=true",
        ])
        .env("ROS_PACKAGE_PATH", env!("CARGO_MANIFEST_DIR"))
        .env("WBS_BINARY", env!("CARGO_BIN_EXE_whole_body_servo"));
    let node = core.spawn("roslaunch mbot.launch", launch);
    wait_subscribed(&core, "/whole_body_servo", &node);
    wait_for(&rec, "moving", &node, |all| {
        all.iter()
            .any(|r| r["topic"] == "cmd_vel" && r["x"].as_f64().unwrap().abs() > 1e-3)
    });
    let dump = core.home().join("parameters.yaml");
    let mut save = core.command("rosparam");
    save.args(["dump"]).arg(&dump);
    core.run(save, TIMEOUT).assert_success("rosparam dump");
    let killed = Instant::now();
    core.stop();
    // The node says why it stops, commands zero and exits; roslaunch reports the exit
    // (with its code) before it respawns the node.
    let deadline = killed + Duration::from_secs(10);
    let mut waited = None;
    let (output, exit) = loop {
        let output = node.output();
        if output.contains("stopped answering") {
            waited.get_or_insert_with(|| killed.elapsed().as_secs_f64());
        }
        if let Some(line) = output.lines().find(|l| l.contains("process has died")) {
            if waited.is_some() {
                break (output.clone(), line.to_owned());
            }
        }
        assert!(Instant::now() < deadline, "no master-lost exit:\n{output}");
        std::thread::sleep(Duration::from_millis(100));
    };
    let waited = waited.unwrap_or_default();
    let all = records(&rec);
    eprintln!("master killed: the node said so after {waited:.2} s; {exit}");
    // The watchdog asks the master every 0.25 s and gives up after 1 s without an
    // answer; the log line reaches this test through roslaunch within a poll or two.
    assert!(waited < MASTER_LOST_WITHIN, "noticed after {waited:.2} s");
    assert!(
        exit.contains("exit code 1"),
        "exit not reported as code 1:\n{output}"
    );
    // The recorder keeps its peer-to-peer connections: the node's last commands, the
    // base twist and every joint's, are zero.
    let last_twist = all.iter().rev().find(|r| r["topic"] == "cmd_vel").unwrap();
    for axis in ["x", "y", "wz"] {
        assert_eq!(
            last_twist[axis].as_f64(),
            Some(0.0),
            "cmd_vel {axis}: {last_twist}"
        );
    }
    for joint in chain.joint_names() {
        let last = all
            .iter()
            .rev()
            .find(|r| r["topic"] == "joint" && r["joint"] == joint)
            .unwrap_or_else(|| panic!("no command for {joint}"));
        assert_eq!(last["v"].as_f64(), Some(0.0), "{joint}: {last}");
    }
    assert!(output.contains("respawn"), "{output}");
    // The master comes back. Its parameter server is empty (roslaunch does not upload
    // the parameters again): a bring-up restores them, as `rosparam load` of a dump
    // taken before; roslaunch's respawn has kept restarting the node, which now
    // finds its parameters and registers.
    core.restart();
    let mut load = core.command("rosparam");
    load.args(["load"]).arg(&dump);
    core.run(load, TIMEOUT).assert_success("rosparam load");
    assert!(
        core.wait_for_subscriber(
            "/whole_body_servo/event_in",
            "/whole_body_servo",
            Duration::from_secs(60)
        ),
        "the node did not come back:\n{}",
        node.output()
    );
}

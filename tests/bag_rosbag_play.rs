//! `rosbag play` of a fixture bag's inputs only (/joint_states, /tf, /tf_static,
//! ~event_in; not the recorded commands) with `--clock` into a fresh controller node
//! (`launch/mbot.launch`: the controller alone, no simulator) on a private roscore with
//! `/use_sim_time`; `rosbag record` of what the fresh node publishes. Its commands
//! match the live run's recorded ones within the tolerances below, and it reports
//! `e_success`.
#![cfg(feature = "ros")]

mod support;

use std::path::PathBuf;
use std::time::Duration;

use support::ros_harness::Roscore;
use whole_body_servo::bag::BagFile;
use whole_body_servo::ros::Stamp;
use whole_body_servo::ros::msgs::{geometry_msgs, std_msgs};

const TIMEOUT: Duration = Duration::from_secs(60);

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// `(max, RMS)` of the differences between each recorded live command and the fresh
/// node's latest command at or before it (the fresh node ticks on its own 20 Hz
/// timer, not in step with the live one).
fn differences(live: &[(Stamp, Vec<f64>)], fresh: &[(Stamp, Vec<f64>)]) -> (f64, f64, usize) {
    let (mut max, mut sum, mut n, mut k) = (0.0_f64, 0.0, 0_usize, 0);
    let mut compared = 0;
    for (t, values) in live {
        while k < fresh.len() && fresh[k].0 <= *t {
            k += 1;
        }
        let Some((_, ours)) = k.checked_sub(1).map(|i| &fresh[i]) else {
            continue;
        };
        compared += 1;
        for (a, b) in values.iter().zip(ours) {
            max = max.max((a - b).abs());
            sum += (a - b) * (a - b);
            n += 1;
        }
    }
    (max, (sum / n.max(1) as f64).sqrt(), compared)
}

fn twists(bag: &BagFile) -> Vec<(Stamp, Vec<f64>)> {
    bag.decode_topic::<geometry_msgs::Twist>("/cmd_vel")
        .unwrap()
        .into_iter()
        .map(|(t, m)| (t, vec![m.linear.x, m.linear.y, m.angular.z]))
        .collect()
}

fn joint(bag: &BagFile, j: usize) -> Vec<(Stamp, Vec<f64>)> {
    bag.decode_topic::<std_msgs::Float64>(&format!(
        "/left_arm_joint{j}_velocity_controller/command"
    ))
    .unwrap()
    .into_iter()
    .map(|(t, m)| (t, vec![m.data]))
    .collect()
}

#[test]
fn rosbag_play_of_the_inputs_into_a_fresh_node_reproduces_the_commands() {
    let fixture = repo("tests/fixtures/bags/side.bag");
    let core = Roscore::start();
    let mut set = core.command("rosparam");
    set.args(["set", "/use_sim_time", "true"]);
    core.run(set, TIMEOUT)
        .assert_success("rosparam set /use_sim_time");
    // The controller as sim.launch configures it, without the simulator.
    let mut launch = core.command("roslaunch");
    launch
        .args(["whole_body_servo", "mbot.launch", "solver_time_limit:=0.5"])
        .args(["position_tolerance:=0.01", "orientation_tolerance:=0.05"])
        .env("ROS_PACKAGE_PATH", env!("CARGO_MANIFEST_DIR"))
        .env("WBS_BINARY", env!("CARGO_BIN_EXE_whole_body_servo"));
    let node = core.spawn("roslaunch mbot.launch", launch);
    for topic in ["/whole_body_servo/event_in", "/joint_states", "/tf"] {
        assert!(
            core.wait_for_subscriber(topic, "/whole_body_servo", TIMEOUT),
            "node not subscribed to {topic}:\n{}",
            node.output()
        );
    }
    let out = core.home().join("fresh.bag");
    let mut topics = vec![
        "/cmd_vel".to_owned(),
        "/whole_body_servo/event_out".to_owned(),
    ];
    topics.extend((0..7).map(|j| format!("/left_arm_joint{j}_velocity_controller/command")));
    let mut record = core.command("rosbag");
    record.args(["record", "-O"]).arg(&out).args(&topics);
    let mut recorder = core.spawn("rosbag record", record);
    assert!(
        core.wait_for(TIMEOUT, |s| topics.iter().all(|t| s
            .subscribers
            .iter()
            .any(
                |(topic, nodes)| topic == t && nodes.iter().any(|n| n.starts_with("/record_"))
            ))),
        "rosbag record did not subscribe:\n{}",
        recorder.output()
    );
    let mut play = core.command("rosbag");
    play.args(["play", "--clock", "-d", "2", "-q"])
        .arg(&fixture)
        .args(["--topics", "/joint_states", "/tf", "/tf_static"])
        .arg("/whole_body_servo/event_in");
    core.run(play, TIMEOUT).assert_success("rosbag play");
    std::thread::sleep(Duration::from_secs(1));
    recorder.stop();
    drop(node);

    let fresh = BagFile::open(&out).unwrap();
    let live = BagFile::open(&fixture).unwrap();
    let events: Vec<String> = fresh
        .decode_topic::<std_msgs::String>("/whole_body_servo/event_out")
        .unwrap()
        .into_iter()
        .map(|(_, m)| m.data)
        .collect();
    assert_eq!(events, ["e_success"], "fresh node's events");
    let (max, rms, n) = differences(&twists(&live), &twists(&fresh));
    eprintln!("cmd_vel: {n} compared, max {max:.4}, RMS {rms:.4}");
    assert!(n > 30, "{n} cmd_vel messages compared");
    // Measured: max 0.05 m/s, RMS 0.01 m/s (one tick of lag at most).
    assert!(rms <= 0.03 && max <= 0.15, "cmd_vel: max {max}, RMS {rms}");
    for j in 0..7 {
        let (max, rms, n) = differences(&joint(&live, j), &joint(&fresh, j));
        eprintln!("joint{j}: {n} compared, max {max:.4}, RMS {rms:.4}");
        assert!(rms <= 0.15, "joint{j}: max {max}, RMS {rms}");
    }
}

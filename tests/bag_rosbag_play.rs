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
use whole_body_servo::msgs::{geometry_msgs, std_msgs};
use whole_body_servo::servo::Stamp;

const TIMEOUT: Duration = Duration::from_secs(60);

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// Lines each recorded live command up with the fresh node's latest command at or
/// before it (the fresh node ticks on its own 20 Hz timer, out of step with the live
/// one, on the 100 Hz `/clock` of `rosbag play`). Returns the RMS difference, the
/// number compared, and how many fresh values lie outside the range the live command
/// took over the surrounding ticks ([`BEFORE`] before to [`AFTER`] after) widened by
/// `MARGIN`: a fresh node lagging or leading by a few ticks stays inside it. (With the
/// acceleration limits a command also depends on the previous one, so where the fresh
/// node's ticks fall at other instants its ramps run shifted, measured up to 3 ticks.)
/// Also returns the largest distance of a fresh value beyond that widened range.
fn differences(
    live: &[(Stamp, Vec<f64>)],
    fresh: &[(Stamp, Vec<f64>)],
) -> (f64, usize, usize, f64) {
    let (mut sum, mut n, mut k, mut compared, mut outside) = (0.0, 0_usize, 0, 0, 0);
    let mut excess: f64 = 0.0;
    for (i, (t, values)) in live.iter().enumerate() {
        while k < fresh.len() && fresh[k].0 <= *t {
            k += 1;
        }
        let Some((_, ours)) = k.checked_sub(1).map(|j| &fresh[j]) else {
            continue;
        };
        compared += 1;
        let around = &live[i.saturating_sub(BEFORE)..(i + AFTER + 1).min(live.len())];
        let mut inside = true;
        for (c, (a, b)) in values.iter().zip(ours).enumerate() {
            sum += (a - b) * (a - b);
            n += 1;
            let lo = around
                .iter()
                .map(|(_, v)| v[c])
                .fold(f64::INFINITY, f64::min);
            let hi = around
                .iter()
                .map(|(_, v)| v[c])
                .fold(f64::NEG_INFINITY, f64::max);
            inside &= *b >= lo - MARGIN && *b <= hi + MARGIN;
            excess = excess.max(lo - MARGIN - b).max(b - hi - MARGIN);
        }
        if !inside {
            outside += 1;
        }
    }
    ((sum / n.max(1) as f64).sqrt(), compared, outside, excess)
}

/// Widening of the surrounding ticks' range (rad/s, m/s).
const MARGIN: f64 = 0.02;
/// The live ticks before and after a command whose range it is compared with.
const BEFORE: usize = 4;
/// See [`BEFORE`].
const AFTER: usize = 3;
/// The share of a bag's fresh commands (over the eight command series) allowed outside
/// that range: measured 1–4 % on a quiet 2-core machine and up to 15 % with another
/// build beside the test.
const OUTSIDE_SHARE: f64 = 0.25;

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

/// Plays `name`'s inputs into a fresh node launched with the live run's tolerance.
fn play_into_a_fresh_node(name: &str, position_tolerance: f64) {
    let fixture = repo(&format!("tests/fixtures/bags/{name}.bag"));
    let core = Roscore::start();
    let mut set = core.command("rosparam");
    set.args(["set", "/use_sim_time", "true"]);
    core.run(set, TIMEOUT)
        .assert_success("rosparam set /use_sim_time");
    // The controller as sim.launch configures it, without the simulator.
    let mut launch = core.command("roslaunch");
    launch
        .args(["whole_body_servo", "mbot.launch", "solver_time_limit:=0.5"])
        .arg(format!("position_tolerance:={position_tolerance}"))
        .arg("orientation_tolerance:=0.05")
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
    assert_eq!(events, ["e_success"], "{name}: fresh node's events");
    // Replayed open loop, the fresh node sees the live robot's joint states but its own
    // previous commands: with the acceleration limits a command depends on the previous
    // one, so its ramps drift from the live ones (measured: up to 8 of 31 commands of
    // one series outside the surrounding live range, by up to 0.19 rad/s). Checked: no
    // fresh command further than two acceleration steps 2·a·Δt beyond the range of the
    // surrounding live ticks (widened by MARGIN), at most OUTSIDE_SHARE of a bag's
    // commands outside that range, the RMS difference bounded, and —
    // independent of the live run — every fresh command within the acceleration limits
    // of the one before (config/mbot.yaml: 2 rad/s² per joint, 2.5 m/s² for the base,
    // at 20 Hz).
    let mut series = vec![("cmd_vel".to_owned(), twists(&live), twists(&fresh))];
    series.extend((0..7).map(|j| (format!("joint{j}"), joint(&live, j), joint(&fresh, j))));
    for (label, _, fresh) in &series {
        // Per tick: a·Δt (ẋ, ẏ 2.5 m/s², θ̇ 1.0 rad/s²; joints 2 rad/s²).
        let steps: &[f64] = if label == "cmd_vel" {
            &[0.125, 0.125, 0.05]
        } else {
            &[0.1]
        };
        for w in fresh.windows(2) {
            for ((a, b), step) in w[0].1.iter().zip(&w[1].1).zip(steps) {
                assert!(
                    (b - a).abs() <= step + 1e-6,
                    "{name} {label}: a step of {} between commands",
                    (b - a).abs()
                );
            }
        }
    }
    let (mut all_compared, mut all_outside) = (0, 0);
    for (label, live, fresh) in series {
        let (rms, n, outside, excess) = differences(&live, &fresh);
        eprintln!(
            "{name} {label}: {n} compared, {outside} outside the surrounding ticks' range (at \
             most {excess:.4} beyond it), RMS {rms:.4}"
        );
        assert!(n > 10, "{name} {label}: {n} commands compared");
        all_compared += n;
        all_outside += outside;
        // A fresh command is never more than two acceleration steps (2·a·Δt: a ramp up
        // to two ticks early or late; measured up to 1.9 steps) beyond what the live
        // node commanded around that time…
        let step = if label == "cmd_vel" { 0.125 } else { 0.1 };
        assert!(
            excess <= 2.0 * step + 1e-6,
            "{name} {label}: a command {excess} beyond the live range ({outside} of {n} outside)"
        );
        // …and the two runs stay close overall (measured RMS up to 0.23 rad/s).
        assert!(
            rms <= 0.3,
            "{name} {label}: RMS {rms} ({outside} of {n} outside)"
        );
    }
    // Most fresh commands lie within the range the live ones took around them.
    let share = all_outside as f64 / all_compared as f64;
    eprintln!(
        "{name}: {all_outside} of {all_compared} commands outside ({:.1} %)",
        100.0 * share
    );
    assert!(
        share <= OUTSIDE_SHARE,
        "{name}: {all_outside} of {all_compared} commands outside the surrounding live range"
    );
}

/// One test, the bags in turn: three roscores at once would load the machine enough
/// to change the fresh node's timing.
#[test]
fn rosbag_play_of_the_inputs_into_a_fresh_node_reproduces_the_commands() {
    play_into_a_fresh_node("front", 0.01);
    play_into_a_fresh_node("side", 0.01);
    play_into_a_fresh_node("moving", 0.01);
}

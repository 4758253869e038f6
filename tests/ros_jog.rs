//! Whole-body jogging on ROS: `launch/sim.launch` (simulator + controller), Debian's
//! `rostopic pub` sending `geometry_msgs/TwistStamped` on
//! `/whole_body_servo/delta_twist_cmds` (MoveIt Servo's topic) in `base_link`, `odom`
//! and the end-effector frame. The end effector's velocity is measured from the
//! simulator's own outputs — the joint positions the node received (diagnostics `q`)
//! and the base pose on `/odom`, through forward kinematics — not from the node's
//! figures.
#![cfg(feature = "ros")]

mod support;

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde_json::Value;
use support::node_peers::{diag, ee_pose, numbers, pregrasp, recorder, records};
use support::ros_harness::{Peer, Roscore};
use whole_body_servo::model::Chain;

const TIMEOUT: Duration = Duration::from_secs(60);
const TOPIC: &str = "/whole_body_servo/delta_twist_cmds";

fn launch(core: &Roscore) -> Peer {
    let mut command = core.command("roslaunch");
    command
        .args(["whole_body_servo", "sim.launch", "solver_time_limit:=0.5"])
        .env("ROS_PACKAGE_PATH", env!("CARGO_MANIFEST_DIR"))
        .env("WBS_BINARY", env!("CARGO_BIN_EXE_whole_body_servo"));
    let peer = core.spawn("roslaunch sim.launch", command);
    for (topic, node) in [
        (TOPIC, "/whole_body_servo"),
        ("/cmd_vel", "/sim"),
        ("/joint_states", "/whole_body_servo"),
    ] {
        assert!(
            core.wait_for_subscriber(topic, node, TIMEOUT),
            "{node} not subscribed to {topic}:\n{}",
            peer.output()
        );
    }
    peer
}

/// `rostopic pub -r 50` of one twist in `frame` for `secs` seconds.
fn jog(core: &Roscore, frame: &str, twist: [f64; 6], secs: f64) {
    let message = format!(
        "{{header: {{frame_id: '{frame}'}}, twist: {{linear: {{x: {}, y: {}, z: {}}}, \
         angular: {{x: {}, y: {}, z: {}}}}}}}",
        twist[0], twist[1], twist[2], twist[3], twist[4], twist[5]
    );
    let mut command = core.command("rostopic");
    command.args([
        "pub",
        "-r",
        "50",
        TOPIC,
        "geometry_msgs/TwistStamped",
        &message,
    ]);
    let mut peer = core.spawn("rostopic pub twist", command);
    std::thread::sleep(Duration::from_secs_f64(secs));
    peer.stop();
}

/// The true end effector in odom at each diagnostics tick that carried joint
/// positions: `odom_T_base` from the `/odom` record nearest in stamp, FK of `q`.
fn ee_track(chain: &Chain, all: &[Value]) -> Vec<(f64, Vector3<f64>, Value)> {
    let odom: Vec<(f64, Isometry3<f64>)> = all
        .iter()
        .filter(|r| r["topic"] == "odom")
        .map(|r| {
            let yaw = 2.0 * r["qz"].as_f64().unwrap().atan2(r["qw"].as_f64().unwrap());
            (
                r["stamp"].as_f64().unwrap(),
                Isometry3::from_parts(
                    Translation3::new(r["x"].as_f64().unwrap(), r["y"].as_f64().unwrap(), 0.0),
                    UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
                ),
            )
        })
        .collect();
    all.iter()
        .filter(|r| r["topic"] == "diagnostics" && !diag(r, "q").is_empty())
        .filter_map(|r| {
            let stamp: f64 = diag(r, "joint_states_stamp_newest").parse().ok()?;
            let (_, base) = odom
                .iter()
                .min_by(|a, b| (a.0 - stamp).abs().total_cmp(&(b.0 - stamp).abs()))?;
            let q = numbers(diag(r, "q"));
            let p = (base * ee_pose(chain, &q)).translation.vector;
            Some((stamp, p, r.clone()))
        })
        .collect()
}

/// The mean end-effector velocity (odom) over the jogging ticks of `track` from
/// `skip` s after the first one (the acceleration ramp) to the last.
fn mean_velocity(track: &[(f64, Vector3<f64>, Value)], skip: f64) -> (Vector3<f64>, f64) {
    let jogging: Vec<&(f64, Vector3<f64>, Value)> = track
        .iter()
        .filter(|(_, _, r)| diag(r, "input_status") == "jogging")
        .collect();
    assert!(jogging.len() > 20, "{} jogging ticks", jogging.len());
    let t0 = jogging[0].0 + skip;
    let from = jogging.iter().find(|(t, _, _)| *t >= t0).unwrap();
    let to = jogging.last().unwrap();
    let span = to.0 - from.0;
    ((to.1 - from.1) / span, span)
}

/// How closely a twist is followed after the ramp: the achieved speed within this share
/// of the commanded one, and its direction within [`DIRECTION_DEG`] (measured over
/// runs on the 2-core machine, loaded and not: within 1.2 % and 0.9°).
const SPEED_SHARE: f64 = 0.03;
/// See [`SPEED_SHARE`].
const DIRECTION_DEG: f64 = 2.0;

fn check_follows(label: &str, achieved: &Vector3<f64>, commanded: &Vector3<f64>) {
    let ratio = achieved.norm() / commanded.norm();
    let angle = achieved.angle(commanded).to_degrees();
    eprintln!(
        "{label}: {:.4} m/s for {:.4} m/s ({ratio:.3}), {angle:.1}° off",
        achieved.norm(),
        commanded.norm()
    );
    assert!(
        (ratio - 1.0).abs() <= SPEED_SHARE,
        "{label}: speed ratio {ratio} ({achieved} for {commanded})"
    );
    assert!(
        angle <= DIRECTION_DEG,
        "{label}: direction {angle}° off ({achieved} for {commanded})"
    );
}

#[test]
fn twists_in_base_odom_and_end_effector_frames_are_followed_and_stop_when_they_stop() {
    let core = Roscore::start();
    let (chain, _) = pregrasp();
    let rec = recorder(&core, "/whole_body_servo", "/cmd_vel", &chain);
    let sim = launch(&core);

    // base_link: 8 cm/s up and to the left.
    let before = records(&rec).len();
    jog(&core, "base_link", [0.0, 0.06, 0.05, 0.0, 0.0, 0.0], 3.0);
    std::thread::sleep(Duration::from_millis(300));
    let all = records(&rec);
    let track = ee_track(&chain, &all[before..]);
    let (v, _) = mean_velocity(&track, 0.5);
    check_follows("base_link", &v, &Vector3::new(0.0, 0.06, 0.05));

    // The twists stopped: the command ramps to zero within jog_timeout (0.2 s) plus
    // the braking ramp.
    let stop = Instant::now();
    let at_rest = loop {
        let all = records(&rec);
        let last = all
            .iter()
            .rev()
            .find(|r| r["topic"] == "diagnostics")
            .cloned();
        if let Some(r) = last.filter(|r| diag(r, "command") != "move") {
            break r;
        }
        assert!(
            stop.elapsed() < Duration::from_secs(5),
            "still moving:\n{}",
            sim.output()
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    let all = records(&rec);
    let last_move = all
        .iter()
        .rev()
        .find(|r| r["topic"] == "diagnostics" && diag(r, "command") == "move")
        .unwrap();
    let last_jog = all
        .iter()
        .rev()
        .find(|r| r["topic"] == "diagnostics" && diag(r, "input_status") == "jogging")
        .unwrap();
    let stopping = diag(last_move, "stamp").parse::<f64>().unwrap()
        - diag(last_jog, "stamp").parse::<f64>().unwrap();
    assert!(
        stopping <= 0.2 + 1.0,
        "braked for {stopping} s after the last twist: {at_rest}"
    );

    // odom: 5 cm/s along the world's x.
    let before = records(&rec).len();
    jog(&core, "odom", [0.05, 0.0, 0.0, 0.0, 0.0, 0.0], 3.0);
    std::thread::sleep(Duration::from_millis(300));
    let all = records(&rec);
    let track = ee_track(&chain, &all[before..]);
    let (v, _) = mean_velocity(&track, 0.5);
    check_follows("odom", &v, &Vector3::new(0.05, 0.0, 0.0));

    // The end-effector frame: 5 cm/s along its own z, whose direction in odom is fixed
    // while the orientation is held (zero angular twist).
    let before = records(&rec).len();
    let start_q = numbers(diag(
        records(&rec)
            .iter()
            .rev()
            .find(|r| r["topic"] == "diagnostics" && !diag(r, "q").is_empty())
            .unwrap(),
        "q",
    ));
    let axis = ee_pose(&chain, &start_q).rotation * Vector3::z();
    jog(
        &core,
        "left_arm_virtual_endeffector",
        [0.0, 0.0, 0.05, 0.0, 0.0, 0.0],
        3.0,
    );
    std::thread::sleep(Duration::from_millis(300));
    let all = records(&rec);
    let track = ee_track(&chain, &all[before..]);
    let (v, _) = mean_velocity(&track, 0.5);
    // The base did not turn in the runs above (its heading stays 0 within a degree).
    check_follows("end-effector frame", &v, &(axis * 0.05));
}

#[test]
fn a_push_past_the_arms_reach_moves_the_base_and_a_nan_twist_is_never_commanded() {
    let core = Roscore::start();
    let (chain, _) = pregrasp();
    let rec = recorder(&core, "/whole_body_servo", "/cmd_vel", &chain);
    let _sim = launch(&core);
    // NaN first: rejected and counted, no motion.
    let mut command = core.command("rostopic");
    command.args([
        "pub",
        "-r",
        "20",
        TOPIC,
        "geometry_msgs/TwistStamped",
        "{header: {frame_id: base_link}, twist: {linear: {x: .nan}}}",
    ]);
    let mut nan = core.spawn("rostopic pub nan", command);
    let deadline = Instant::now() + TIMEOUT;
    loop {
        let all = records(&rec);
        if all.iter().any(|r| {
            r["topic"] == "diagnostics" && diag(r, "jog_rejected").parse::<u64>().unwrap_or(0) >= 3
        }) {
            break;
        }
        assert!(Instant::now() < deadline, "NaN twists not counted");
        std::thread::sleep(Duration::from_millis(50));
    }
    nan.stop();
    assert!(
        records(&rec)
            .iter()
            .filter(|r| r["topic"] == "diagnostics")
            .all(|r| diag(r, "command") != "move"),
        "a NaN twist moved the robot"
    );
    // 1.2 m straight ahead at 0.2 m/s: the arm alone reaches some 0.3 m further.
    let before = records(&rec).len();
    jog(&core, "base_link", [0.2, 0.0, 0.0, 0.0, 0.0, 0.0], 6.0);
    std::thread::sleep(Duration::from_millis(1500));
    let all = records(&rec);
    let track = ee_track(&chain, &all[before..]);
    let first = track
        .iter()
        .find(|(_, _, r)| diag(r, "input_status") == "jogging")
        .unwrap();
    let last = track.last().unwrap();
    let travel = last.1 - first.1;
    let odom = all.iter().rev().find(|r| r["topic"] == "odom").unwrap();
    let base_x = odom["x"].as_f64().unwrap();
    eprintln!("push: end effector {travel}, base at x = {base_x:.3} m");
    assert!(
        travel.x > 0.9,
        "the end effector went {travel} for a 1.2 m push"
    );
    assert!(base_x > 0.5, "the base stayed at x = {base_x} m");
    let (v, _) = mean_velocity(&track, 0.8);
    check_follows("push", &v, &Vector3::new(0.2, 0.0, 0.0));
}

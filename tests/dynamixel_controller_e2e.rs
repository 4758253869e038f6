//! End to end on a private roscore: the controller node (`whole_body_servo node`, arm
//! mode) → per-joint Float64 commands → the driver node (`whole_body_servo dynamixel`)
//! → the emulated Cyton Gamma 1500 servos (pty, real time) → `/joint_states` back to
//! the controller, until it reports `e_success` for a reachable goal (a static tf
//! `base_link → ar_marker_0` at the forward kinematics of a configuration).
#![cfg(feature = "ros")]

mod dynamixel_node_support;
mod support;

use std::time::Duration;

use dynamixel_node_support::{BINARY, Emulator, Recorder, start_driver, test_table};
use nalgebra::{UnitQuaternion, Vector3};
use support::ros_harness::Roscore;
use whole_body_servo::kinematics::{ChainWorkspace, compute_forward_kinematics};
use whole_body_servo::model::RobotModel;

const TIMEOUT: Duration = Duration::from_secs(60);
/// Real-time budget for the reach (the controller's own timeout is 120 s).
const REACH_TIMEOUT: Duration = Duration::from_secs(100);
const EVENT_OUT: &str = "/whole_body_servo/event_out";

/// Start: a bent arm (away from the stretched singularity at q = 0).
const Q_START: [f64; 7] = [0.2, 0.3, 0.0, 0.5, 0.0, 0.3, 0.0];
/// Goal: the end effector where it is at this configuration.
const Q_GOAL: [f64; 7] = [0.45, 0.55, 0.15, 0.8, -0.1, 0.5, 0.2];

fn manifest(path: &str) -> String {
    format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))
}

/// `base_link → left_arm_virtual_endeffector` at `q`: position (m) and orientation.
fn end_effector(q: &[f64]) -> (Vector3<f64>, UnitQuaternion<f64>) {
    let model = RobotModel::from_urdf_file(manifest("robots/mbot.urdf")).unwrap();
    let chain = model
        .chain("base_link", "left_arm_virtual_endeffector")
        .unwrap();
    let mut ws = ChainWorkspace::new(&chain);
    let pose = compute_forward_kinematics(&chain, &mut ws, q).unwrap();
    (
        pose.translation.vector,
        UnitQuaternion::from_rotation_matrix(&pose.rotation),
    )
}

#[test]
fn controller_drives_the_emulated_arm_through_the_driver_to_e_success() {
    let core = Roscore::start();
    let dir = tempfile::tempdir().unwrap();
    let table = test_table(dir.path());
    let mut emulator = Emulator::start(&table, &dir.path().join("ttyCyton"));
    // The shipped table maps servo angle = joint angle (zero offsets 0, directions +1).
    for (joint, q) in Q_START.iter().enumerate() {
        emulator.command(&format!("position {} {q}", joint + 1));
    }
    let recorder = Recorder::start(
        &core,
        &[
            "/joint_states:JointState",
            "/dynamixel/status:String",
            &format!("{EVENT_OUT}:String"),
        ],
    );
    let port = format!("_port:={}", emulator.link.display());
    let driver = start_driver(&core, &["--config", table.to_str().unwrap(), &port]);
    recorder.wait_joint_states("/joint_states", TIMEOUT, "the start configuration", |s| {
        s.last().is_some_and(|m| {
            (0..7).all(|j| (m.position_of(&format!("left_arm_joint{j}")) - Q_START[j]).abs() < 2e-3)
        })
    });

    let (goal_p, goal_r) = end_effector(&Q_GOAL);
    let (start_p, _) = end_effector(&Q_START);
    assert!(
        (goal_p - start_p).norm() > 0.05,
        "goal too close to the start"
    );
    let mut tf = core.python(manifest("tests/scripts/static_goal_tf.py"));
    tf.arg("base_link").arg("ar_marker_0");
    for v in [
        goal_p.x, goal_p.y, goal_p.z, goal_r.i, goal_r.j, goal_r.k, goal_r.w,
    ] {
        tf.arg(format!("{v:.17}"));
    }
    let _tf = core.spawn("static goal tf", tf);

    // The controller's parameters: config/mbot.yaml, arm-only, started at once.
    let mut load = core.command("rosparam");
    load.args(["load", &manifest("config/mbot.yaml"), "/whole_body_servo"]);
    core.run(load, TIMEOUT).assert_success("rosparam load");
    let urdf = format!("_urdf_file:={}", manifest("robots/mbot.urdf"));
    let mut controller = core.spawn_node(
        BINARY,
        [
            "node",
            "_mode:=arm",
            "_autostart:=true",
            "_goal_frame:=ar_marker_0",
            "_base_frame:=base_link",
            urdf.as_str(),
            // A debug build: Clarabel is ~10× slower than in release (as tests/ros_node.rs).
            "_solver_time_limit:=0.5",
        ],
    );

    let deadline = std::time::Instant::now() + REACH_TIMEOUT;
    let outcome = loop {
        let events = recorder.strings(EVENT_OUT);
        if let Some(event) = events
            .iter()
            .find(|e| e.as_str() == "e_success" || e.as_str() == "e_failure")
        {
            break event.clone();
        }
        if let Some(status) = controller.wait_timeout(Duration::ZERO) {
            panic!("the controller exited ({status}):\n{}", controller.output());
        }
        assert!(
            std::time::Instant::now() < deadline,
            "no e_success within {REACH_TIMEOUT:?}; last joint_states {:?}\n{}\n{}",
            recorder.joint_states("/joint_states").last(),
            controller.output(),
            driver.output()
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert_eq!(
        outcome,
        "e_success",
        "{}\n{}",
        controller.output(),
        driver.output()
    );

    // After e_success the node brakes to rest within its acceleration limits, then
    // sends zero: wait until every servo stands still.
    let still_by = std::time::Instant::now() + Duration::from_secs(5);
    loop {
        if (1..=7).all(|id| emulator.state(id).velocity == 0.0) {
            break;
        }
        assert!(
            std::time::Instant::now() < still_by,
            "servos still moving 5 s after e_success: {:?}",
            (1..=7)
                .map(|id| emulator.state(id).velocity)
                .collect::<Vec<_>>()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // The arm really is at the goal, at rest: FK of the emulated servos' angles.
    let q: Vec<f64> = (1..=7).map(|id| emulator.state(id).angle).collect();
    let (p, r) = end_effector(&q);
    assert!(
        (p - goal_p).norm() < 0.02,
        "end effector at {p:?}, goal {goal_p:?}, q {q:?}"
    );
    assert!(
        r.angle_to(&goal_r) < 0.1,
        "orientation error {} rad",
        r.angle_to(&goal_r)
    );
    // The driver reported the motion the controller commanded.
    let states = recorder.joint_states("/joint_states");
    assert!(
        states
            .iter()
            .any(|m| m.velocity.iter().any(|v| v.abs() > 0.05)),
        "joint_states never showed motion"
    );
}

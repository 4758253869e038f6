//! Active gaze in the node's logic (`servo::NodeCore` with `~gaze_enabled`), without a
//! master: the real joint-state cache, tf buffer and controller, MBot's URDF head (one
//! pan joint, ±π/2, 1 rad/s). The head follows its own commands here, as a position
//! controller would.
#![cfg(feature = "ros")]

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use whole_body_servo::control::ControlConfig;
use whole_body_servo::model::RobotConfig;
use whole_body_servo::servo::Stamp;
use whole_body_servo::servo::joint_state_cache::JointStateCache;
use whole_body_servo::servo::settings::EeSourceSetting;
use whole_body_servo::servo::supervisor::Phase;
use whole_body_servo::servo::tf::TfBuffer;
use whole_body_servo::servo::{NodeCore, NodeSettings};

const DT: f64 = 0.05;
const HEAD_ORIGIN: [f64; 2] = [0.05, 0.0];

fn at(k: usize) -> Stamp {
    Stamp::from_secs_f64(100.0 + k as f64 * DT).unwrap()
}

/// A node with the gaze on, its arm at pregrasp, and `ticks` ticks with the goal marker
/// at `goal` (base frame) on tf; returns the head commands of every tick.
fn run(settings: NodeSettings, goal: Vector3<f64>, ticks: usize) -> (NodeCore, Vec<Vec<f64>>) {
    let cfg =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (model, chain) = cfg.load_chain().unwrap();
    let q = cfg.configuration("pregrasp", &chain).unwrap();
    let names: Vec<String> = chain.joint_names().map(str::to_owned).collect();
    let params = ControlConfig::from_yaml_str("{mode: arm, rate: 20, solver_time_limit: 2.0}")
        .unwrap()
        .params(&chain)
        .unwrap();
    let mut core = NodeCore::with_robot_model(&model, chain, params, settings, at(0)).unwrap();
    let mut tf = TfBuffer::default();
    let marker = Isometry3::from_parts(Translation3::from(goal), UnitQuaternion::identity());
    tf.insert_static("base_link", "ar_marker_0", &marker)
        .unwrap();
    let mut cache = JointStateCache::new();
    let mut head = 0.0;
    let mut commands = Vec::new();
    for k in 0..ticks {
        cache.update(&names, &q, &[], at(k)).unwrap();
        cache
            .update(&["head_pan_joint".to_owned()], &[head], &[], at(k))
            .unwrap();
        let report = core.tick(at(k), &cache, &tf);
        if let Some(&h) = report.head_command.first() {
            head = h;
        }
        commands.push(report.head_command.clone());
    }
    (core, commands)
}

fn gaze_on() -> NodeSettings {
    let mut settings = NodeSettings {
        autostart: true,
        ..NodeSettings::default()
    };
    settings.gaze.enabled = true;
    settings
}

fn bearing(p: &Vector3<f64>) -> f64 {
    (p.y - HEAD_ORIGIN[1]).atan2(p.x - HEAD_ORIGIN[0])
}

#[test]
fn the_head_turns_to_the_goal_within_its_velocity_limit() {
    let goal = Vector3::new(0.35, 0.45, 0.7);
    let (core, commands) = run(gaze_on(), goal, 60);
    assert_eq!(core.phase(), Phase::Running);
    let pans: Vec<f64> = commands.iter().map(|c| c[0]).collect();
    let mut previous = 0.0;
    for (k, p) in pans.iter().enumerate() {
        assert!(
            (p - previous).abs() <= 1.0 * DT + 1e-12,
            "tick {k}: {previous} → {p} is faster than 1 rad/s"
        );
        previous = *p;
    }
    let last = pans[pans.len() - 1];
    assert!(
        (last - bearing(&goal)).abs() < 2e-3,
        "{last} vs the goal's bearing {}",
        bearing(&goal)
    );
}

#[test]
fn with_the_end_effector_marker_it_looks_between_goal_and_gripper() {
    let goal = Vector3::new(0.3, 0.6, 0.7);
    let fk_only = run(gaze_on(), goal, 60).1;
    let mut marker = gaze_on();
    marker.ee_source = EeSourceSetting::Marker;
    // No end-effector marker on tf: the end effector is FK's, and the aim is the midpoint.
    let (core, between) = run(marker, goal, 60);
    let ee = core.gaze().map(|g| g.head_joints().to_vec());
    assert_eq!(ee, Some(vec!["head_pan_joint".to_owned()]));
    let (a, b) = (fk_only[59][0], between[59][0]);
    assert!((a - bearing(&goal)).abs() < 2e-3, "{a}");
    // The gripper at pregrasp is in front of the robot: the midpoint lies right of the goal.
    assert!(b < a - 0.05, "midpoint aim {b} vs goal aim {a}");
}

#[test]
fn no_head_command_while_not_running_or_with_the_gaze_off() {
    let goal = Vector3::new(0.5, 0.2, 0.7);
    let idle = NodeSettings {
        autostart: false,
        ..gaze_on()
    };
    let (_, commands) = run(idle, goal, 5);
    assert!(commands.iter().all(Vec::is_empty), "{commands:?}");
    let off = NodeSettings {
        autostart: true,
        ..NodeSettings::default()
    };
    let (core, commands) = run(off, goal, 5);
    assert!(core.gaze().is_none());
    assert!(commands.iter().all(Vec::is_empty), "{commands:?}");
}

#[test]
fn bad_gaze_parameters_are_named() {
    let parse = |yaml: &str| {
        NodeSettings::from_private_params(&serde_norway::from_str(yaml).unwrap()).map(|_| ())
    };
    assert!(parse("{gaze_enabled: true}").is_ok());
    let err = parse("{gaze_enabled: true, head_joints: []}").unwrap_err();
    assert!(err.to_string().contains("head_joints"), "{err}");
    let err = parse("{gaze_enabled: true, head_command_topics: [a, b]}").unwrap_err();
    assert!(err.to_string().contains("head_command_topics"), "{err}");
    let err = parse("{gaze_enabled: yes please}").unwrap_err();
    assert!(err.to_string().contains("gaze_enabled"), "{err}");

    // A head joint that does not move the camera is named when the node is built.
    let cfg =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (model, chain) = cfg.load_chain().unwrap();
    let params = ControlConfig::from_yaml_str("{mode: arm}")
        .unwrap()
        .params(&chain)
        .unwrap();
    let mut settings = gaze_on();
    settings.gaze.head_joints = vec!["left_arm_joint1".into()];
    let err = NodeCore::with_robot_model(&model, chain.clone(), params.clone(), settings, at(0))
        .unwrap_err();
    assert!(err.to_string().contains("left_arm_joint1"), "{err}");
    let mut settings = gaze_on();
    settings.gaze.camera_frame = "no_camera".into();
    let err = NodeCore::with_robot_model(&model, chain, params, settings, at(0)).unwrap_err();
    assert!(err.to_string().contains("no_camera"), "{err}");
}

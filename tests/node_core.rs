//! The node's tick logic (`servo::NodeCore`) in closed loop with the kinematic
//! robot, without a master: joint states into the real `JointStateCache`, the goal and
//! the end-effector marker into the real `TfBuffer`, the real controller. Checks
//! success, the end-effector-marker calibration bypass, and a never-seen goal.
#![cfg(feature = "ros")]

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use whole_body_servo::control::ControlConfig;
use whole_body_servo::kinematics::{ChainWorkspace, compute_forward_kinematics};
use whole_body_servo::model::{BaseKind, Chain, RobotConfig};
use whole_body_servo::servo::Stamp;
use whole_body_servo::servo::joint_state_cache::JointStateCache;
use whole_body_servo::servo::settings::EeSourceSetting;
use whole_body_servo::servo::supervisor::{CommandKind, EventOut, Phase};
use whole_body_servo::servo::tf::TfBuffer;
use whole_body_servo::servo::{NodeCore, NodeSettings};
use whole_body_servo::sim::{SimRobot, pose_distance};

const DT: f64 = 0.05;

fn setup() -> (Chain, Vec<f64>) {
    let cfg =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (_, chain) = cfg.load_chain().unwrap();
    let q = cfg.configuration("pregrasp", &chain).unwrap();
    (chain, q)
}

fn fk(chain: &Chain, q: &[f64]) -> Isometry3<f64> {
    let mut ws = ChainWorkspace::new(chain);
    let p = compute_forward_kinematics(chain, &mut ws, q).unwrap();
    Isometry3::from_parts(
        p.translation,
        UnitQuaternion::from_rotation_matrix(&p.rotation),
    )
}

fn at(k: usize) -> Stamp {
    Stamp::from_secs_f64(1000.0 + k as f64 * DT).unwrap()
}

struct Outcome {
    event: Option<EventOut>,
    true_error: (f64, f64),
    ticks: usize,
}

/// Runs arm-only servoing to a goal 6 cm away from the pregrasp end effector. The true
/// arm has joint zero offsets `offset` (the model does not know them); with
/// `ee_source: marker` an end-effector marker shows the true pose 0.1 s late.
fn run(ee_source: EeSourceSetting, offset: f64, publish_goal: bool, tolerance: f64) -> Outcome {
    let (chain, q0) = setup();
    let true_chain = chain.with_joint_offsets(&[offset; 7]).unwrap();
    let names: Vec<String> = chain.joint_names().map(str::to_owned).collect();
    // Debug builds of Clarabel are slow on a loaded machine: no per-tick time limit here.
    let params = ControlConfig::from_yaml_str(&format!(
        "{{mode: arm, rate: 20, solver_time_limit: 2.0, position_tolerance: {tolerance}}}"
    ))
    .unwrap()
    .params(&chain)
    .unwrap();
    let settings = NodeSettings {
        autostart: true,
        ee_source,
        ..NodeSettings::default()
    };
    let mut core = NodeCore::new(chain.clone(), params, settings, at(0)).unwrap();
    assert_eq!(core.phase(), Phase::Running);
    let goal = Isometry3::from_parts(
        Translation3::new(0.06, -0.03, 0.02),
        UnitQuaternion::identity(),
    ) * fk(&true_chain, &q0);
    let mut tf = TfBuffer::default();
    if publish_goal {
        tf.insert_static("base_link", "ar_marker_0", &goal).unwrap();
    }
    let mut cache = JointStateCache::new();
    let mut robot = SimRobot::new(chain.position_limits(), BaseKind::None, &q0, 0.0).unwrap();
    let mut history: Vec<Vec<f64>> = Vec::new();
    for k in 0..1200 {
        let q = robot.joint_positions().to_vec();
        cache.update(&names, &q, &[], at(k)).unwrap();
        history.push(q.clone());
        if k >= 2 {
            // The marker image of two ticks ago, seen now.
            let seen = fk(&true_chain, &history[k - 2]);
            tf.insert_dynamic("base_link", "ee_marker", at(k - 2), &seen)
                .unwrap();
        }
        let report = core.tick(at(k), &cache, &tf);
        assert!(report.joint_velocities.iter().all(|v| v.is_finite()));
        if report.event.is_some() {
            return Outcome {
                event: report.event,
                true_error: pose_distance(&goal, &fk(&true_chain, &q)),
                ticks: k,
            };
        }
        if report.command == CommandKind::Move {
            let v = report.joint_velocities.clone();
            robot.apply(&v, [0.0; 3], DT);
        }
    }
    Outcome {
        event: None,
        true_error: (f64::NAN, f64::NAN),
        ticks: 1200,
    }
}

#[test]
fn reaches_the_goal_in_closed_loop() {
    let out = run(EeSourceSetting::Fk, 0.0, true, 0.01);
    assert_eq!(
        out.event,
        Some(EventOut::Success),
        "after {} ticks",
        out.ticks
    );
    assert!(
        out.true_error.0 <= 0.01 && out.true_error.1 <= 0.05,
        "{:?}",
        out.true_error
    );
}

#[test]
fn end_effector_marker_bypasses_calibration_error() {
    // The node's default 1 cm tolerance. FK on a miscalibrated model stops where the
    // model believes the goal is (measured: 4.9 cm / 0.11 rad from the true goal) …
    let fk_only = run(EeSourceSetting::Fk, 0.05, true, 0.01);
    assert_eq!(fk_only.event, Some(EventOut::Success));
    eprintln!("true error with FK: {:?}", fk_only.true_error);
    assert!(fk_only.true_error.0 > 0.02, "{:?}", fk_only.true_error);
    // … the marker-corrected end effector reaches the true goal, despite its latency.
    // (At the tick it stops the correction is two ticks old, so the true error may
    // differ from the measured one by a millimetre or so; measured 0.92 cm.)
    let marker = run(EeSourceSetting::Marker, 0.05, true, 0.01);
    assert_eq!(
        marker.event,
        Some(EventOut::Success),
        "after {} ticks",
        marker.ticks
    );
    // (1.01 cm measured since the Cartesian ramp and braking: the last ticks of the
    // approach still move a few millimetres while the correction is two ticks old; the
    // bound allows that latency × the arrival speed, 1 mm.)
    assert!(
        marker.true_error.0 <= 0.011 && marker.true_error.1 <= 0.05,
        "{:?}",
        marker.true_error
    );
}

#[test]
fn never_seen_goal_fails_after_the_hold_timeout_without_motion() {
    let out = run(EeSourceSetting::Fk, 0.0, false, 0.01);
    assert_eq!(out.event, Some(EventOut::Failure));
    // goal_hold_timeout 1 s at 20 Hz: fails at the first tick after 1 s.
    assert_eq!(out.ticks, 21);
    // No motion: the end effector is still where it started, 7 cm from the goal.
    let start_distance = (0.06f64 * 0.06 + 0.03 * 0.03 + 0.02 * 0.02).sqrt();
    assert!(
        (out.true_error.0 - start_distance).abs() < 1e-9,
        "{:?}",
        out.true_error
    );
}

//! Exact replay without a bag or a master: a live `NodeCore` in closed loop with the
//! kinematic robot (goal seen late, end-effector marker, `e_start`, `e_stop`, a second
//! `e_start`), each tick's report written as the `~diagnostics` message the node
//! publishes, parsed back (`bag::recorded_ticks`) and fed to a second `NodeCore` with
//! `tick_recorded`: the same phases, events and bit-identical commands.
#![cfg(feature = "ros")]

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use whole_body_servo::bag::recorded_ticks::RecordedTick;
use whole_body_servo::control::ControlConfig;
use whole_body_servo::kinematics::{ChainWorkspace, compute_forward_kinematics};
use whole_body_servo::model::{BaseKind, RobotConfig};
use whole_body_servo::ros::node::messages::diagnostics;
use whole_body_servo::servo::Stamp;
use whole_body_servo::servo::joint_state_cache::JointStateCache;
use whole_body_servo::servo::settings::EeSourceSetting;
use whole_body_servo::servo::supervisor::{CommandKind, EventOut, Phase};
use whole_body_servo::servo::tf::TfBuffer;
use whole_body_servo::servo::{InputStatus, NodeCore, NodeSettings};
use whole_body_servo::sim::SimRobot;

const DT: f64 = 0.05;

fn at(k: usize) -> Stamp {
    Stamp::from_secs_f64(1000.0 + k as f64 * DT).unwrap()
}

#[test]
fn recorded_diagnostics_replay_the_node_exactly() {
    let cfg =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (_, chain) = cfg.load_chain().unwrap();
    let q0 = cfg.configuration("pregrasp", &chain).unwrap();
    let true_chain = chain.with_joint_offsets(&[0.03; 7]).unwrap();
    let names: Vec<String> = chain.joint_names().map(str::to_owned).collect();
    let params = ControlConfig::from_yaml_str(
        "{mode: arm, rate: 20, solver_time_limit: 2.0, position_tolerance: 0.015}",
    )
    .unwrap()
    .params(&chain)
    .unwrap();
    let settings = NodeSettings {
        ee_source: EeSourceSetting::Marker,
        ..NodeSettings::default()
    };
    let mut live = NodeCore::new(chain.clone(), params.clone(), settings.clone(), at(0)).unwrap();
    let mut replay = NodeCore::new(chain.clone(), params, settings, at(0)).unwrap();
    let fk = |c: &whole_body_servo::model::Chain, q: &[f64]| {
        let mut ws = ChainWorkspace::new(c);
        let p = compute_forward_kinematics(c, &mut ws, q).unwrap();
        Isometry3::from_parts(
            p.translation,
            UnitQuaternion::from_rotation_matrix(&p.rotation),
        )
    };
    let goal = Isometry3::from_parts(
        Translation3::new(0.05, -0.03, 0.02),
        UnitQuaternion::identity(),
    ) * fk(&true_chain, &q0);
    let (mut tf, mut cache) = (TfBuffer::default(), JointStateCache::new());
    let mut robot = SimRobot::new(chain.position_limits(), BaseKind::None, &q0, 0.0).unwrap();
    let mut history = Vec::new();
    let (mut statuses, mut events) = (Vec::new(), Vec::new());
    for k in 0..1500 {
        let q = robot.joint_positions().to_vec();
        cache.update(&names, &q, &[], at(k)).unwrap();
        history.push(q.clone());
        if k >= 2 {
            let seen = fk(&true_chain, &history[k - 2]);
            tf.insert_dynamic("base_link", "ee_marker", at(k - 2), &seen)
                .unwrap();
        }
        if k == 8 {
            tf.insert_static("base_link", "ar_marker_0", &goal).unwrap();
        }
        // Events between ticks, as the adapter handles them.
        let between = Stamp::from_nanos(at(k).as_nanos() - 7_000_000);
        match k {
            3 | 60 => {
                live.handle_event("e_start", between).unwrap();
            }
            40 => {
                live.handle_event("e_stop", between).unwrap();
            }
            _ => {}
        }
        let report = live.tick(at(k), &cache, &tf).clone();
        let message = diagnostics(&report, "/whole_body_servo");
        let tick = RecordedTick::parse(at(k), &message).unwrap();
        for (text, stamp) in &tick.events_in {
            let _ = replay.handle_event(text, *stamp);
        }
        let again = replay.tick_recorded(tick.stamp, &tick.inputs);
        assert_eq!(again.phase, report.phase, "tick {k}");
        assert_eq!(again.command, report.command, "tick {k}");
        assert_eq!(again.event, report.event, "tick {k}");
        assert_eq!(again.joint_velocities, report.joint_velocities, "tick {k}");
        assert_eq!(again.base_velocity, report.base_velocity, "tick {k}");
        assert_eq!(again.input_status, report.input_status, "tick {k}");
        statuses.push(report.input_status);
        if let Some(e) = report.event {
            events.push(e);
        }
        if report.command == CommandKind::Move {
            robot.apply(&report.joint_velocities, [0.0; 3], DT);
        }
        if report.event == Some(EventOut::Success) {
            break;
        }
    }
    // The scenario went through every branch it was meant to.
    assert_eq!(events, [EventOut::Success], "{events:?}");
    assert_eq!(live.phase(), Phase::Succeeded);
    for s in [
        InputStatus::NotUsed,
        InputStatus::GoalWaiting,
        InputStatus::Used,
    ] {
        assert!(statuses.contains(&s), "{s:?} never seen");
    }
}

//! The node's commands respect the acceleration limits through the whole run: while
//! servoing, at `e_success` and at `e_stop` (ramped to rest, every safety row active),
//! while a fault (stale joint states) still zeroes the command at once. Judged on the
//! published commands and the simulated robot, not on the node's own flags.
#![cfg(feature = "ros")]

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use whole_body_servo::control::{ControlConfig, ControlParams};
use whole_body_servo::kinematics::{ChainWorkspace, compute_forward_kinematics};
use whole_body_servo::model::{BaseKind, Chain, RobotConfig};
use whole_body_servo::servo::Stamp;
use whole_body_servo::servo::joint_state_cache::JointStateCache;
use whole_body_servo::servo::supervisor::{CommandKind, EventOut, Phase};
use whole_body_servo::servo::tf::TfBuffer;
use whole_body_servo::servo::{NodeCore, NodeSettings};
use whole_body_servo::sim::{BasePose, SimRobot};

const DT: f64 = 0.05;

fn at(k: usize) -> Stamp {
    Stamp::from_secs_f64(1000.0 + k as f64 * DT).unwrap()
}

fn fk(chain: &Chain, q: &[f64]) -> Isometry3<f64> {
    let mut ws = ChainWorkspace::new(chain);
    let p = compute_forward_kinematics(chain, &mut ws, q).unwrap();
    Isometry3::from_parts(
        p.translation,
        UnitQuaternion::from_rotation_matrix(&p.rotation),
    )
}

/// What happens to the run at tick `k` (besides servoing).
#[derive(Clone, Copy, PartialEq)]
enum Script {
    /// Servo until the goal is reached.
    ToSuccess,
    /// Send `e_stop` at this tick.
    StopAt(usize),
    /// Stop publishing joint states from this tick on.
    StaleFrom(usize),
}

struct Log {
    /// Published commands `[arm…, base x, y, θ]`, one per tick that published.
    commands: Vec<Vec<f64>>,
    /// Whether that tick's command followed a fault (stale joints).
    events: Vec<(usize, EventOut)>,
    phases: Vec<Phase>,
    /// The true end effector's position (m) and rotation (rad) errors at the end.
    final_error: (f64, f64),
}

fn run(script: Script) -> (Log, ControlParams) {
    let cfg =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (_, chain) = cfg.load_chain().unwrap();
    let q0 = cfg.configuration("pregrasp", &chain).unwrap();
    let names: Vec<String> = chain.joint_names().map(str::to_owned).collect();
    let params =
        ControlConfig::from_yaml_file(concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml"))
            .unwrap()
            .params(&chain)
            .map(|mut p| {
                p.solver_time_limit = 2.0;
                p
            })
            .unwrap();
    let settings = NodeSettings {
        autostart: true,
        ..NodeSettings::default()
    };
    let mut core = NodeCore::new(chain.clone(), params.clone(), settings, at(0)).unwrap();
    // A goal 0.9 m ahead: the base drives toward it at speed.
    let world_goal = Isometry3::from_parts(
        Translation3::new(0.9, -0.1, 0.0),
        UnitQuaternion::identity(),
    ) * fk(&chain, &q0);
    let mut tf = TfBuffer::default();
    let mut cache = JointStateCache::new();
    let mut robot =
        SimRobot::new(chain.position_limits(), BaseKind::Omnidirectional, &q0, 0.0).unwrap();
    let mut log = Log {
        commands: Vec::new(),
        events: Vec::new(),
        phases: Vec::new(),
        final_error: (f64::NAN, f64::NAN),
    };
    for k in 0..1500 {
        let stale = matches!(script, Script::StaleFrom(s) if k >= s);
        if !stale {
            cache
                .update(&names, robot.joint_positions(), &[], at(k))
                .unwrap();
        }
        let base: BasePose = robot.base();
        let base_t_goal = base.odom_t_base().inverse() * world_goal;
        tf.insert_dynamic("base_link", "ar_marker_0", at(k), &base_t_goal)
            .unwrap();
        if script == Script::StopAt(k) {
            assert_eq!(
                core.handle_event("e_stop", at(k)).unwrap(),
                Some(EventOut::Stopped)
            );
            log.events.push((k, EventOut::Stopped));
        }
        let report = core.tick(at(k), &cache, &tf).clone();
        if let Some(e) = report.event {
            log.events.push((k, e));
        }
        log.phases.push(report.phase);
        match report.command {
            CommandKind::Nothing => robot.apply(&[0.0; 7], [0.0; 3], DT),
            CommandKind::Zero | CommandKind::Move => {
                let mut c = report.joint_velocities.clone();
                c.extend(report.base_velocity);
                robot.apply(&report.joint_velocities, report.base_velocity, DT);
                log.commands.push(c);
            }
        }
        let done = log.commands.len() > 2
            && log.commands.last().unwrap().iter().all(|v| *v == 0.0)
            && report.phase != Phase::Running;
        if done {
            break;
        }
    }
    let base_t_goal = robot.base().odom_t_base().inverse() * world_goal;
    let ee = fk(&chain, robot.joint_positions());
    log.final_error = (
        (ee.translation.vector - base_t_goal.translation.vector).norm(),
        ee.rotation.angle_to(&base_t_goal.rotation),
    );
    (log, params)
}

fn allowed(p: &ControlParams) -> Vec<f64> {
    let dt = p.dt();
    let mut v: Vec<f64> = p.joint_acceleration_limits.iter().map(|a| a * dt).collect();
    v.extend(p.base_acceleration_limits.iter().map(|a| a * dt));
    v
}

/// The largest |Δv|/(aΔt) between consecutive published commands (from rest).
fn worst_ratio(commands: &[Vec<f64>], allowed: &[f64]) -> f64 {
    let mut prev = vec![0.0; allowed.len()];
    let mut worst: f64 = 0.0;
    for c in commands {
        for ((p, v), a) in prev.iter().zip(c).zip(allowed) {
            worst = worst.max((v - p).abs() / a);
        }
        prev.clone_from(c);
    }
    worst
}

fn peak_base_speed(commands: &[Vec<f64>]) -> f64 {
    commands
        .iter()
        .map(|c| c[7].hypot(c[8]))
        .fold(0.0, f64::max)
}

#[test]
fn success_ramps_down_within_the_limits() {
    let (log, params) = run(Script::ToSuccess);
    assert!(
        log.events.iter().any(|(_, e)| *e == EventOut::Success),
        "{:?}",
        log.events
            .iter()
            .map(|(k, e)| (k, e.as_str()))
            .collect::<Vec<_>>()
    );
    assert!(peak_base_speed(&log.commands) > 0.1, "the base never drove");
    let worst = worst_ratio(&log.commands, &allowed(&params));
    assert!(worst <= 1.0 + 1e-9, "|Δv|/(aΔt) = {worst}");
    assert!(log.commands.last().unwrap().iter().all(|v| *v == 0.0));
    // e_success said where the robot, braking, comes to rest within the tolerances.
    let (p, r) = log.final_error;
    assert!(
        p <= params.position_tolerance && r <= params.orientation_tolerance,
        "at rest {p} m, {r} rad from the goal"
    );
}

#[test]
fn e_stop_mid_motion_brakes_within_the_limits() {
    let (log, params) = run(Script::StopAt(25));
    let stop = log.events.iter().find(|(_, e)| *e == EventOut::Stopped);
    assert_eq!(stop.map(|s| s.0), Some(25));
    // It was moving fast when stopped, and more than one tick of braking followed.
    let at_stop = &log.commands[24];
    assert!(at_stop.iter().any(|v| v.abs() > 0.2), "{at_stop:?}");
    let after: Vec<_> = log.commands[25..].to_vec();
    assert!(after.len() > 2, "stopped at once: {after:?}");
    let worst = worst_ratio(&log.commands, &allowed(&params));
    assert!(worst <= 1.0 + 1e-9, "|Δv|/(aΔt) = {worst}");
    assert!(log.commands.last().unwrap().iter().all(|v| *v == 0.0));
    assert!(log.phases.iter().skip(26).all(|p| *p == Phase::Stopped));
    // Braked together: every command after the stop is a share of the last one before
    // it, and every variable reaches rest on the same tick.
    let v0 = &log.commands[24];
    let norm2: f64 = v0.iter().map(|x| x * x).sum();
    let mut last_share = 1.0;
    for c in &after {
        let s = c.iter().zip(v0).map(|(x, y)| x * y).sum::<f64>() / norm2;
        let off = c
            .iter()
            .zip(v0)
            .map(|(x, y)| (x - s * y).abs())
            .fold(0.0, f64::max);
        assert!(off <= 2e-3, "{c:?} is not {s} × {v0:?}");
        assert!(s <= last_share + 1e-9, "share rose {last_share} → {s}");
        last_share = s;
    }
}

#[test]
fn stale_joint_states_zero_the_command_at_once() {
    let (log, _) = run(Script::StaleFrom(25));
    // Default joint_state_timeout 0.5 s: the first tick with stale joints zeroes the
    // command at once, however fast the robot was moving.
    let moving = log.commands[24].iter().any(|v| v.abs() > 0.05);
    assert!(moving, "{:?}", log.commands[24]);
    let first_zero = log
        .commands
        .iter()
        .enumerate()
        .skip(25)
        .find(|(_, c)| c.iter().all(|v| *v == 0.0))
        .map(|(k, _)| k)
        .unwrap();
    // Between tick 25 and the first zero the joints were still within the timeout.
    assert!(first_zero <= 25 + 11, "zero only at tick {first_zero}");
    // No ramp: the command before the zero was still moving.
    assert!(log.commands[first_zero - 1].iter().any(|v| v.abs() > 0.01));
}

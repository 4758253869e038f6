//! The driver core against emulated servos through a real pseudo-terminal, with the
//! clock passed in (deterministic motion: see the emulator's module docs).

use std::time::Duration;
use whole_body_servo::dynamixel::emulator::{EmulatedBus, EmulatedServo, ServoFaults};
use whole_body_servo::dynamixel::{
    Driver, DriverConfig, DriverEvent, DriverState, Fault, HardwareFaults, ServoModel,
};

const DT: f64 = 0.02;

struct Rig {
    _dir: tempfile::TempDir,
    emulator: EmulatedBus,
    driver: Driver,
    tick: u32,
}

/// Joint `shoulder`: MX-64 (protocol 1.0) id 1, mounted reversed with a 0.1 rad offset;
/// joint `wrist`: XM430-W350 (protocol 2.0) id 2.
fn rig(extra: &str) -> Rig {
    let dir = tempfile::tempdir().unwrap();
    let servos = [
        EmulatedServo {
            id: 1,
            model: ServoModel::Mx64,
            position: 0.1, // joint at 0
        },
        EmulatedServo {
            id: 2,
            model: ServoModel::Xm430W350,
            position: 0.0,
        },
    ];
    let emulator = EmulatedBus::start(dir.path().join("ttyDXL"), &servos).unwrap();
    let yaml = format!(
        "port: {}\nbaud_rate: 1000000\nreply_timeout: 0.1\nmax_retries: 2\n{extra}\njoints:\n\
         - {{ name: shoulder, id: 1, model: MX-64, direction: -1, zero_offset: 0.1, \
              position_limits: [-1.0, 1.0], velocity_limit: 1.0 }}\n\
         - {{ name: wrist, id: 2, model: XM430-W350, position_limits: [-2.0, 0.3], \
              velocity_limit: 1.0 }}\n",
        emulator.port_path().display()
    );
    let config = DriverConfig::from_yaml_str(&yaml).unwrap();
    Rig {
        _dir: dir,
        emulator,
        driver: Driver::new(config),
        tick: 0,
    }
}

impl Rig {
    fn now(&self) -> Duration {
        Duration::from_secs_f64(f64::from(self.tick) * DT)
    }

    /// Advance the clock one tick and run a cycle, commanding `v` (rad/s per joint,
    /// `None` = no new command).
    fn step(&mut self, v: [Option<f64>; 2]) -> whole_body_servo::dynamixel::CycleReport {
        self.tick += 1;
        let now = self.now();
        self.emulator.set_time(now);
        for (i, v) in v.iter().enumerate() {
            if let Some(v) = v {
                self.driver.set_velocity_at(i, *v, now).unwrap();
            }
        }
        self.driver.cycle(now)
    }

    fn servo(&self, id: u8) -> whole_body_servo::dynamixel::emulator::ServoSnapshot {
        self.emulator.snapshot(id).unwrap()
    }
}

fn quantised(model: ServoModel, v: f64) -> f64 {
    let s = model.spec();
    s.units_to_rad_s(f64::from(s.rad_s_to_units(v)))
}

#[test]
fn velocity_commands_move_the_joints() {
    let mut r = rig("");
    let first = r.step([None, None]);
    assert_eq!(first.state, DriverState::Running, "{first:?}");
    assert!(first.events.contains(&DriverEvent::Connected));
    assert!(r.servo(1).torque_enabled && r.servo(2).torque_enabled);
    // Per cycle: protocol 1.0 servo one read + one sync write; protocol 2.0 servo one
    // sync read + one sync write.
    let (a, b) = (r.servo(1), r.servo(2));
    r.step([None, None]);
    assert_eq!(r.servo(1).requests - a.requests, 2);
    assert_eq!(r.servo(1).sync_reads, 0);
    assert_eq!(r.servo(2).requests - b.requests, 2);
    assert_eq!(r.servo(2).sync_reads - b.sync_reads, 1);
    for _ in 0..50 {
        let report = r.step([Some(0.5), Some(-0.4)]);
        assert_eq!(report.state, DriverState::Running);
        assert_eq!(report.commanded, Some(vec![0.5, -0.4]));
    }
    // 50 commands, the last one not yet integrated: 49 intervals of motion.
    let t = 49.0 * DT;
    assert_eq!(r.tick, 52);
    let shoulder = quantised(ServoModel::Mx64, 0.5) * t; // joint rad
    let wrist = quantised(ServoModel::Xm430W350, -0.4) * t;
    assert!((r.servo(1).position - (0.1 - shoulder)).abs() < 1e-9);
    assert!((r.servo(2).position - wrist).abs() < 1e-9);
    // Joint states: ticks resolution (2π/4096) after one more read.
    r.step([Some(0.0), Some(0.0)]);
    let states = r.driver.joint_states().clone();
    assert_eq!(states.names, vec!["shoulder", "wrist"]);
    let tick = 2.0 * std::f64::consts::PI / 4096.0;
    let t = 50.0 * DT;
    assert!((states.position[0] - quantised(ServoModel::Mx64, 0.5) * t).abs() <= tick);
    assert!((states.position[1] - quantised(ServoModel::Xm430W350, -0.4) * t).abs() <= tick);
    assert!((states.velocity[0] - 0.5).abs() < 0.02, "{states:?}");
    assert!((states.velocity[1] + 0.4).abs() < 0.03, "{states:?}");
    assert_eq!(states.stamp, Some(r.now()));
    // Zero velocity holds: protocol 1.0 goal at the present position, 2.0 velocity 0.
    r.step([Some(0.0), Some(0.0)]);
    assert_eq!(r.servo(1).commanded_velocity, 0.0);
    assert_eq!(r.servo(2).commanded_velocity, 0.0);
    let held = r.servo(1).position;
    for _ in 0..5 {
        r.step([Some(0.0), Some(0.0)]);
    }
    assert!((r.servo(1).position - held).abs() < 1e-3);
}

#[test]
fn commands_are_clamped_and_non_finite_ones_refused() {
    let mut r = rig("");
    r.step([None, None]);
    let report = r.step([Some(5.0), Some(-5.0)]);
    assert_eq!(report.commanded, Some(vec![1.0, -1.0]));
    let now = r.now();
    let e = r.driver.set_velocity("wrist", f64::NAN, now).unwrap_err();
    assert_eq!(e.to_string(), "joint wrist: velocity NaN is not finite");
    assert!(r.driver.set_velocity("elbow", 0.1, now).is_err());
    let report = r.step([None, None]);
    assert_eq!(report.commanded, Some(vec![1.0, 0.0]));
}

#[test]
fn a_stale_command_stops_its_joint() {
    let mut r = rig("command_timeout: 0.1\n");
    r.step([None, None]);
    r.step([Some(0.5), Some(0.2)]); // t = 0.04
    let mut timed_out = Vec::new();
    for _ in 0..4 {
        let report = r.step([None, Some(0.2)]); // shoulder never refreshed
        timed_out.extend(report.events);
    }
    // t = 0.12: 0.08 s old, still valid; at t = 0.16 (0.12 s) it is stale.
    assert!(timed_out.is_empty(), "{timed_out:?}");
    assert!(r.servo(1).commanded_velocity < 0.0); // direction -1
    for _ in 0..3 {
        let report = r.step([None, Some(0.2)]);
        timed_out.extend(report.events);
    }
    let stops: Vec<_> = timed_out
        .iter()
        .filter(|e| matches!(e, DriverEvent::CommandTimedOut { .. }))
        .collect();
    assert_eq!(
        stops,
        vec![&DriverEvent::CommandTimedOut {
            joint: "shoulder".into()
        }]
    );
    assert_eq!(r.servo(1).commanded_velocity, 0.0);
    assert!(r.servo(2).commanded_velocity > 0.0);
    // The shoulder moved for 0.1 s of valid command at most, plus one cycle.
    let moved = (r.servo(1).position - 0.1).abs();
    assert!(moved > 0.04 && moved < 0.5 * 0.14, "{moved}");
}

#[test]
fn a_joint_at_its_limit_stops_and_may_come_back() {
    let mut r = rig("");
    r.emulator.set_position(2, 0.25); // wrist upper limit is 0.3
    r.step([None, None]);
    let mut events = Vec::new();
    for _ in 0..20 {
        events.extend(r.step([None, Some(1.0)]).events);
    }
    assert!(events.iter().any(|e| matches!(
        e,
        DriverEvent::LimitStop { joint, limit, .. } if joint == "wrist" && *limit == 0.3
    )));
    let p = r.servo(2).position;
    assert!(
        (0.3..0.3 + quantised(ServoModel::Xm430W350, 1.0) * DT + 1e-9).contains(&p),
        "{p}"
    );
    assert_eq!(r.servo(2).commanded_velocity, 0.0);
    // Back inside is allowed.
    r.step([None, Some(-0.5)]);
    assert!(r.servo(2).commanded_velocity < 0.0);
    r.step([None, Some(-0.5)]);
    assert!(r.servo(2).position < p);
    // Protocol 1.0 joint mode: the goal is the limit itself, so the servo never passes it.
    r.emulator.set_position(1, 0.1 - 0.95);
    for _ in 0..20 {
        r.step([Some(1.0), None]);
    }
    let shoulder = r.driver.joint_states().position[0];
    assert!((shoulder - 1.0).abs() < 2e-3, "{shoulder}");
    assert_eq!(r.servo(1).commanded_velocity, 0.0);
}

fn fault_of(report: &whole_body_servo::dynamixel::CycleReport) -> Fault {
    match &report.state {
        DriverState::Faulted(f) => f.clone(),
        other => panic!("not faulted: {other:?}"),
    }
}

#[test]
fn hardware_error_faults_the_driver_and_stops_the_arm() {
    let mut r = rig("");
    r.step([None, None]);
    r.step([Some(0.5), Some(0.5)]);
    assert!(r.servo(2).commanded_velocity != 0.0);
    r.emulator.set_faults(
        1,
        ServoFaults {
            hardware: HardwareFaults::OVERLOAD,
            ..Default::default()
        },
    );
    let before = r.servo(1).requests;
    let report = r.step([Some(0.5), Some(0.5)]);
    let fault = fault_of(&report);
    assert_eq!(
        fault.to_string(),
        "joint shoulder (servo 1): hardware error: overload (after 3 attempts)"
    );
    // One read + two retries, then the zero command.
    assert_eq!(r.servo(1).requests - before, 3 + 1);
    assert_eq!(r.servo(2).commanded_velocity, 0.0);
    // Stays faulted and keeps commanding 0 even when asked to move.
    let report = r.step([Some(0.5), Some(0.5)]);
    assert!(matches!(report.state, DriverState::Faulted(_)));
    assert_eq!(report.commanded, None);
    assert_eq!(r.servo(2).commanded_velocity, 0.0);
    // Reset after the cause is gone: running again.
    r.emulator.set_faults(1, ServoFaults::default());
    r.driver.reset();
    let report = r.step([None, None]);
    assert_eq!(report.state, DriverState::Running, "{report:?}");
}

#[test]
fn protocol_2_hardware_error_register_is_read_and_named() {
    let mut r = rig("");
    r.step([None, None]);
    r.emulator.set_faults(
        2,
        ServoFaults {
            hardware: HardwareFaults::OVERHEATING | HardwareFaults::INPUT_VOLTAGE,
            ..Default::default()
        },
    );
    let report = r.step([Some(0.5), Some(0.5)]);
    assert_eq!(
        fault_of(&report).to_string(),
        "joint wrist (servo 2): hardware error: input voltage, overheating (after 3 attempts)"
    );
    assert_eq!(r.servo(1).commanded_velocity, 0.0);
}

#[test]
fn no_reply_is_retried_then_the_arm_is_stopped() {
    let mut r = rig("");
    r.step([None, None]);
    r.step([Some(0.5), Some(0.5)]);
    assert!(r.servo(1).commanded_velocity != 0.0);
    r.emulator.set_faults(
        2,
        ServoFaults {
            silent: true,
            ..Default::default()
        },
    );
    let report = r.step([Some(0.5), Some(0.5)]);
    let retries = report
        .events
        .iter()
        .filter(|e| matches!(e, DriverEvent::Retried { id: 2, joint, .. } if joint == "wrist"))
        .count();
    assert_eq!(retries, 2);
    assert_eq!(
        fault_of(&report),
        Fault::Communication {
            joint: "wrist".into(),
            id: 2,
            error: "servo 2: no reply within 100ms".into(),
            attempts: 3
        }
    );
    assert_eq!(r.servo(1).commanded_velocity, 0.0);
}

#[test]
fn bad_checksum_and_wrong_id_fault_after_retries() {
    for (faults, start) in [
        (
            ServoFaults {
                corrupt_checksum: true,
                ..Default::default()
            },
            "servo 1: bad checksum",
        ),
        (
            ServoFaults {
                reply_as_id: Some(7),
                ..Default::default()
            },
            "expected a reply from servo 1, got one from servo 7",
        ),
    ] {
        let mut r = rig("");
        r.step([None, None]);
        r.emulator.set_faults(1, faults);
        let report = r.step([Some(0.2), Some(0.2)]);
        let Fault::Communication {
            joint, id, error, ..
        } = fault_of(&report)
        else {
            panic!("{report:?}");
        };
        assert_eq!((joint.as_str(), id), ("shoulder", 1));
        assert!(error.starts_with(start), "{error}");
    }
}

#[test]
fn a_transient_fault_is_retried_and_the_driver_runs_on() {
    let mut r = rig("");
    r.step([None, None]);
    r.emulator.set_faults(
        2,
        ServoFaults {
            corrupt_checksum: true,
            only_next: Some(1),
            ..Default::default()
        },
    );
    let report = r.step([Some(0.2), Some(0.2)]);
    assert_eq!(report.state, DriverState::Running);
    assert!(report.events.iter().any(|e| matches!(e,
        DriverEvent::Retried { id: 2, error, .. } if error.contains("bad CRC"))));
    assert_eq!(report.commanded, Some(vec![0.2, 0.2]));
}

#[test]
fn a_slow_reply_is_retried_and_the_driver_runs_on() {
    let mut r = rig("");
    r.step([None, None]);
    // One reply 150 ms late with a 100 ms reply timeout: the first attempt times out,
    // the retry gets an answer.
    r.emulator.set_faults(
        1,
        ServoFaults {
            reply_delay: Duration::from_millis(150),
            only_next: Some(1),
            ..Default::default()
        },
    );
    let report = r.step([Some(0.2), Some(0.2)]);
    assert_eq!(report.state, DriverState::Running, "{report:?}");
    assert!(report.events.iter().any(|e| matches!(e,
        DriverEvent::Retried { id: 1, error, .. } if error.contains("no reply within 100ms"))));
    let report = r.step([Some(0.2), Some(0.2)]);
    assert_eq!(report.state, DriverState::Running, "{report:?}");
    assert!(report.events.is_empty(), "{report:?}");
}

#[test]
fn a_wrong_model_is_refused_at_setup() {
    let dir = tempfile::tempdir().unwrap();
    let emulator = EmulatedBus::start(
        dir.path().join("tty"),
        &[EmulatedServo {
            id: 1,
            model: ServoModel::Mx28,
            position: 0.0,
        }],
    )
    .unwrap();
    let yaml = format!(
        "port: {}\nbaud_rate: 57600\njoints:\n - {{ name: j, id: 1, model: MX-64, \
         position_limits: [-1, 1], velocity_limit: 1 }}\n",
        emulator.port_path().display()
    );
    let mut driver = Driver::new(DriverConfig::from_yaml_str(&yaml).unwrap());
    let report = driver.cycle(Duration::ZERO);
    assert_eq!(
        fault_of(&report).to_string(),
        "joint j (servo 1): reports model number 29 (MX-28), the joint table says MX-64"
    );
    assert!(!emulator.snapshot(1).unwrap().torque_enabled);
}

#[test]
fn the_port_vanishing_and_coming_back_is_survived() {
    let mut r = rig("reopen_backoff_initial: 0.05\nreopen_backoff_max: 0.15\n");
    r.step([None, None]);
    r.step([Some(0.5), Some(0.5)]);
    r.emulator.disconnect();
    let report = r.step([Some(0.5), Some(0.5)]);
    let DriverState::PortLost { retry_at, .. } = report.state else {
        panic!("{report:?}");
    };
    assert!(matches!(report.events[..], [DriverEvent::PortLost { .. }]));
    assert_eq!(retry_at, r.now() + Duration::from_millis(50));
    // Reopen attempts while unplugged, with the back-off doubling up to its maximum.
    let mut delays = Vec::new();
    for _ in 0..30 {
        let report = r.step([None, None]);
        for e in report.events {
            if let DriverEvent::ReopenFailed { retry_in, .. } = e {
                delays.push(retry_in.as_millis());
            }
        }
    }
    assert_eq!(delays[..3], [100, 150, 150], "{delays:?}");
    // Plugged back in: the next attempt reconnects and sets the servos up again. While
    // unplugged the protocol 2.0 wrist kept its last velocity (as a real X servo does)
    // and ran past its upper limit; the protocol 1.0 shoulder ran towards its goal, the
    // joint limit, and no further.
    r.emulator.reconnect().unwrap();
    let mut connected = false;
    for _ in 0..10 {
        let report = r.step([Some(0.3), Some(-0.3)]);
        if report.events.contains(&DriverEvent::Connected) {
            connected = true;
            assert!(r.driver.joint_states().position[1] > 0.3);
        }
        if connected {
            assert_eq!(report.state, DriverState::Running);
        }
    }
    assert!(connected);
    assert!(r.servo(1).commanded_velocity < 0.0); // direction -1
    assert!(r.servo(2).commanded_velocity < 0.0); // back inside its limits
}

#[test]
fn a_port_missing_at_start_is_waited_for() {
    let mut r = rig("reopen_backoff_initial: 0.04\nreopen_backoff_max: 0.04\n");
    r.emulator.disconnect();
    let report = r.step([Some(0.2), Some(0.2)]);
    let DriverState::PortLost { error, .. } = &report.state else {
        panic!("{report:?}");
    };
    assert!(error.starts_with("cannot open serial port"), "{error}");
    assert_eq!(report.commanded, None);
    r.emulator.reconnect().unwrap();
    let mut reports = Vec::new();
    for _ in 0..3 {
        reports.push(r.step([Some(0.2), Some(0.2)]));
    }
    assert_eq!(reports[0].state.to_string().split(' ').next(), Some("port"));
    assert!(reports[1].events.contains(&DriverEvent::Connected));
    assert_eq!(reports[2].state, DriverState::Running);
    assert_eq!(reports[2].commanded, Some(vec![0.2, 0.2]));
}

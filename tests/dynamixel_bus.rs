//! The servo bus against the emulated servos through a real pseudo-terminal.

use std::time::Duration;
use whole_body_servo::dynamixel::emulator::{EmulatedBus, EmulatedServo, ServoFaults};
use whole_body_servo::dynamixel::{BusError, Protocol, ServoBus, ServoModel};

const TIMEOUT: Duration = Duration::from_millis(100);

struct Rig {
    _dir: tempfile::TempDir,
    emulator: EmulatedBus,
    bus: ServoBus,
}

fn rig() -> Rig {
    let dir = tempfile::tempdir().unwrap();
    let servos = [
        EmulatedServo {
            id: 1,
            model: ServoModel::Mx64,
            position: 0.5,
        },
        EmulatedServo {
            id: 2,
            model: ServoModel::Xm430W350,
            position: -0.25,
        },
        EmulatedServo {
            id: 3,
            model: ServoModel::Xl430W250,
            position: 1.0,
        },
    ];
    let emulator = EmulatedBus::start(dir.path().join("ttyDXL"), &servos).unwrap();
    let bus = ServoBus::open(emulator.port_path().to_str().unwrap(), 1_000_000, TIMEOUT).unwrap();
    Rig {
        _dir: dir,
        emulator,
        bus,
    }
}

#[test]
fn ping_read_write_in_both_protocols() {
    let mut r = rig();
    let s = r.bus.ping(Protocol::V1, 1).unwrap();
    assert_eq!((s.id, s.error, s.data.len()), (1, 0, 0));
    let s = r.bus.ping(Protocol::V2, 2).unwrap();
    assert_eq!(u16::from_le_bytes([s.data[0], s.data[1]]), 1020);
    let model = r.bus.read(Protocol::V1, 1, 0, 2).unwrap();
    assert_eq!(u16::from_le_bytes([model.data[0], model.data[1]]), 310);
    let pos = r.bus.read(Protocol::V1, 1, 36, 2).unwrap();
    let spec = ServoModel::Mx64.spec();
    assert_eq!(
        i32::from(u16::from_le_bytes([pos.data[0], pos.data[1]])),
        spec.rad_to_ticks(0.5)
    );
    r.bus.write(Protocol::V2, 2, 11, &[1]).unwrap();
    assert_eq!(r.bus.read(Protocol::V2, 2, 11, 1).unwrap().data, vec![1]);
    // A protocol 1.0 request is not answered by a protocol 2.0 servo.
    assert!(matches!(
        r.bus.ping(Protocol::V1, 2),
        Err(BusError::NoReply { id: 2, .. })
    ));
}

#[test]
fn servo_rejections_are_typed() {
    let mut r = rig();
    r.bus.write(Protocol::V2, 2, 64, &[1]).unwrap(); // torque on
    let e = r.bus.write(Protocol::V2, 2, 11, &[1]).unwrap_err(); // EEPROM locked
    assert_eq!(
        e.to_string(),
        "servo 2 rejected the instruction: access error (0x07)"
    );
    let e = r.bus.read(Protocol::V1, 1, 250, 10).unwrap_err();
    assert!(matches!(e, BusError::Rejected { id: 1, .. }), "{e}");
}

#[test]
fn sync_read_and_sync_write() {
    let mut r = rig();
    r.bus
        .sync_write(Protocol::V2, 11, 1, &[(2, vec![1]), (3, vec![1])])
        .unwrap();
    let results = r.bus.sync_read(&[2, 3], 11, 1).unwrap();
    let modes: Vec<u8> = results.into_iter().map(|s| s.unwrap().data[0]).collect();
    assert_eq!(modes, vec![1, 1]);
    let results = r.bus.sync_read(&[2, 3], 132, 4).unwrap();
    let spec = ServoModel::Xl430W250.spec();
    let s3 = results[1].as_ref().unwrap();
    assert_eq!(
        i32::from_le_bytes(s3.data[..4].try_into().unwrap()),
        spec.rad_to_ticks(1.0)
    );
    // A silent servo in the middle of a sync read: the others still answer.
    r.emulator.set_faults(
        2,
        ServoFaults {
            silent: true,
            ..Default::default()
        },
    );
    let results = r.bus.sync_read(&[2, 3], 132, 4).unwrap();
    assert!(matches!(results[0], Err(BusError::NoReply { id: 2, .. })));
    assert!(results[1].is_ok());
    assert!(r.bus.sync_read(&[2], 132, 4).unwrap()[0].is_err());
    // Protocol 1.0 sync write of goal position + moving speed.
    r.bus
        .sync_write(Protocol::V1, 30, 4, &[(1, vec![0, 8, 10, 0])])
        .unwrap();
    assert_eq!(
        r.bus.read(Protocol::V1, 1, 30, 4).unwrap().data,
        vec![0, 8, 10, 0]
    );
    assert!(
        r.bus
            .sync_write(Protocol::V1, 30, 4, &[(1, vec![0])])
            .is_err()
    );
}

#[test]
fn injected_faults_become_typed_errors_naming_the_servo() {
    let mut r = rig();
    let cases: [(ServoFaults, &str); 5] = [
        (
            ServoFaults {
                silent: true,
                ..Default::default()
            },
            "servo 1: no reply within 100ms",
        ),
        (
            ServoFaults {
                corrupt_checksum: true,
                ..Default::default()
            },
            "servo 1: bad checksum in reply",
        ),
        (
            ServoFaults {
                reply_as_id: Some(9),
                ..Default::default()
            },
            "expected a reply from servo 1, got one from servo 9",
        ),
        (
            ServoFaults {
                truncate: true,
                ..Default::default()
            },
            "servo 1: truncated reply",
        ),
        (
            ServoFaults {
                reply_delay: Duration::from_millis(300),
                ..Default::default()
            },
            "servo 1: no reply within 100ms",
        ),
    ];
    for (faults, message) in cases {
        r.emulator.set_faults(1, faults.clone());
        let e = r.bus.read(Protocol::V1, 1, 36, 6).unwrap_err();
        assert!(e.to_string().starts_with(message), "{faults:?}: {e}");
        assert_eq!(e.servo_id(), Some(1));
        assert!(!e.is_port_lost());
        r.emulator.set_faults(1, ServoFaults::default());
        // Let a slow reply land, then check the next exchange is not confused by it.
        if !faults.reply_delay.is_zero() {
            std::thread::sleep(faults.reply_delay + TIMEOUT);
        }
        assert!(r.bus.read(Protocol::V1, 1, 36, 6).is_ok(), "{faults:?}");
    }
    // Protocol 2.0: corrupt CRC.
    r.emulator.set_faults(
        3,
        ServoFaults {
            corrupt_checksum: true,
            ..Default::default()
        },
    );
    let e = r.bus.read(Protocol::V2, 3, 132, 4).unwrap_err();
    assert!(
        e.to_string().starts_with("servo 3: bad CRC in reply"),
        "{e}"
    );
}

#[test]
fn garbage_and_slow_replies_within_the_timeout_are_survived() {
    let mut r = rig();
    for id in [1, 2] {
        r.emulator.set_faults(
            id,
            ServoFaults {
                garbage_before: true,
                reply_delay: Duration::from_millis(5),
                ..Default::default()
            },
        );
    }
    assert!(r.bus.read(Protocol::V1, 1, 36, 6).is_ok());
    assert!(r.bus.read(Protocol::V2, 2, 126, 10).is_ok());
    assert!(
        r.bus
            .sync_read(&[2, 3], 126, 10)
            .unwrap()
            .iter()
            .all(Result::is_ok)
    );
}

#[test]
fn hardware_errors_arrive_with_the_data() {
    let mut r = rig();
    r.emulator.set_faults(
        1,
        ServoFaults {
            hardware: 0x20,
            ..Default::default()
        },
    );
    let s = r.bus.read(Protocol::V1, 1, 36, 6).unwrap();
    assert_eq!(s.error, 0x20);
    r.emulator.set_faults(
        2,
        ServoFaults {
            hardware: 0x04,
            ..Default::default()
        },
    );
    let s = r.bus.read(Protocol::V2, 2, 126, 10).unwrap();
    assert_eq!(s.error, 0x80); // alert bit
    assert_eq!(r.bus.read(Protocol::V2, 2, 70, 1).unwrap().data, vec![0x04]);
}

#[test]
fn a_vanished_port_is_an_io_error() {
    let mut r = rig();
    r.emulator.disconnect();
    let e = r.bus.read(Protocol::V1, 1, 36, 6).unwrap_err();
    assert!(e.is_port_lost(), "{e}");
    let e =
        ServoBus::open(r.emulator.port_path().to_str().unwrap(), 1_000_000, TIMEOUT).unwrap_err();
    assert!(e.to_string().starts_with("cannot open serial port"), "{e}");
    r.emulator.reconnect().unwrap();
    let mut bus =
        ServoBus::open(r.emulator.port_path().to_str().unwrap(), 1_000_000, TIMEOUT).unwrap();
    assert!(bus.ping(Protocol::V1, 1).is_ok());
}

#[test]
fn emulated_protocol_1_servo_follows_wheel_and_joint_mode() {
    let mut r = rig();
    let spec = ServoModel::Mx64.spec();
    r.bus.write(Protocol::V1, 1, 24, &[1]).unwrap(); // torque on
    // Wheel mode: both angle limits 0; speed 100 units clockwise (bit 10).
    r.bus.write(Protocol::V1, 1, 6, &[0, 0, 0, 0]).unwrap();
    let cw: u16 = 100 | 0x400;
    r.bus.write(Protocol::V1, 1, 32, &cw.to_le_bytes()).unwrap();
    let v = r.emulator.snapshot(1).unwrap().commanded_velocity;
    assert!((v + spec.units_to_rad_s(100.0)).abs() < 1e-12, "{v}");
    // Joint mode: moves towards the goal at the moving speed, stops there.
    r.bus
        .write(Protocol::V1, 1, 6, &[0, 0, 0xFF, 0x0F])
        .unwrap();
    let goal = spec.rad_to_ticks(0.6) as u16;
    let mut data = goal.to_le_bytes().to_vec();
    data.extend_from_slice(&200u16.to_le_bytes());
    r.bus.write(Protocol::V1, 1, 30, &data).unwrap();
    let v = r.emulator.snapshot(1).unwrap().commanded_velocity;
    assert!((v - spec.units_to_rad_s(200.0)).abs() < 1e-12, "{v}");
    r.emulator.set_time(Duration::from_secs(10));
    r.bus.ping(Protocol::V1, 1).unwrap(); // integrates up to t = 10 s
    let s = r.emulator.snapshot(1).unwrap();
    assert!((s.position - spec.ticks_to_rad(i32::from(goal))).abs() < 1e-12);
    assert_eq!(s.commanded_velocity, 0.0);
}

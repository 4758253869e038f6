//! Model tables and unit conversions.

use std::f64::consts::PI;
use whole_body_servo::dynamixel::{HardwareFaults, Protocol, ServoModel};

#[test]
fn position_ticks_to_radians() {
    let mx = ServoModel::Mx64.spec();
    assert_eq!(mx.ticks_to_rad(2048), 0.0);
    assert!((mx.ticks_to_rad(3072) - PI / 2.0).abs() < 1e-12);
    assert!((mx.ticks_to_rad(0) + PI).abs() < 1e-12);
    assert_eq!(mx.rad_to_ticks(-PI / 2.0), 1024);
    let ax = ServoModel::Ax12a.spec();
    assert_eq!(ax.ticks_to_rad(512), 0.0);
    // 1024 ticks over 300°: 0.29297° per tick.
    assert!((ax.ticks_to_rad(513).to_degrees() - 300.0 / 1024.0).abs() < 1e-12);
    let (lo, hi) = ax.angle_range();
    assert!((lo.to_degrees() + 150.0).abs() < 1e-9);
    assert!((hi.to_degrees() - (1023.0 - 512.0) * 300.0 / 1024.0).abs() < 1e-9);
    let xm = ServoModel::Xm430W350.spec();
    assert!((xm.ticks_to_rad(2048 + 4096) - 2.0 * PI).abs() < 1e-12); // multi-turn
}

#[test]
fn velocity_units_to_radians_per_second() {
    let rpm = 2.0 * PI / 60.0;
    let x = ServoModel::Xl430W250.spec();
    assert!((x.units_to_rad_s(100.0) - 22.9 * rpm).abs() < 1e-12);
    assert_eq!(x.rad_s_to_units(22.9 * rpm), 100);
    assert_eq!(x.rad_s_to_units(-1e9), -265); // clamped to the velocity limit
    let mx = ServoModel::Mx28.spec();
    assert!((mx.units_to_rad_s(1.0) - 0.114 * rpm).abs() < 1e-15);
    let ax = ServoModel::Ax12a.spec();
    assert!((ax.units_to_rad_s(1.0) - 0.111 * rpm).abs() < 1e-15);
    assert_eq!(ax.rad_s_to_units(1e9), 1023);
}

#[test]
fn present_block_of_protocol_1() {
    let mx = ServoModel::Mx64.spec();
    // position 3072, speed 100 units CW (bit 10), load 500 = 50 % CCW.
    let speed: u16 = 100 | 0x400;
    let mut data = 3072u16.to_le_bytes().to_vec();
    data.extend_from_slice(&speed.to_le_bytes());
    data.extend_from_slice(&500u16.to_le_bytes());
    let (p, v, e) = mx.decode_present(&data).unwrap();
    assert!((p - PI / 2.0).abs() < 1e-12);
    assert!((v + 100.0 * 0.114 * 2.0 * PI / 60.0).abs() < 1e-12);
    assert!((e - 0.5 * 6.0).abs() < 1e-12);
    assert!(mx.decode_present(&data[..5]).is_none());
}

#[test]
fn present_block_of_protocol_2() {
    let xm = ServoModel::Xm430W350.spec();
    let mut data = (-100i16).to_le_bytes().to_vec(); // current, 2.69 mA units
    data.extend_from_slice(&(-50i32).to_le_bytes());
    data.extend_from_slice(&1024i32.to_le_bytes());
    let (p, v, e) = xm.decode_present(&data).unwrap();
    assert!((p + PI / 2.0).abs() < 1e-12);
    assert!((v + 50.0 * 0.229 * 2.0 * PI / 60.0).abs() < 1e-12);
    assert!((e + 0.269 * 4.1 / 2.3).abs() < 1e-12);
}

#[test]
fn model_lookup_by_name_and_number() {
    assert_eq!(ServoModel::from_name("mx-64"), Some(ServoModel::Mx64));
    assert_eq!(ServoModel::from_name("AX12A"), Some(ServoModel::Ax12a));
    assert_eq!(
        ServoModel::from_name("XM430-W350"),
        Some(ServoModel::Xm430W350)
    );
    assert_eq!(ServoModel::from_name("MX-65"), None);
    assert_eq!(
        ServoModel::from_number(Protocol::V1, 310),
        Some(ServoModel::Mx64)
    );
    assert_eq!(
        ServoModel::from_number(Protocol::V1, 29),
        Some(ServoModel::Mx28)
    );
    assert_eq!(
        ServoModel::from_number(Protocol::V2, 1060),
        Some(ServoModel::Xl430W250)
    );
    assert_eq!(ServoModel::from_number(Protocol::V2, 310), None);
    for m in ServoModel::ALL {
        let s = m.spec();
        let table = s.table;
        match s.protocol {
            Protocol::V1 => assert_eq!((table.goal, table.present), (30, 36)),
            Protocol::V2 => assert_eq!(
                (table.goal, table.present, table.hardware_error),
                (104, 126, 70)
            ),
        }
    }
}

#[test]
fn hardware_fault_bits_of_both_protocols() {
    // 1.0: overload (bit 5) + overheating (bit 2); instruction (6), checksum (4),
    // range (3) and angle limit (1) are not hardware faults.
    let f = HardwareFaults::from_v1_error(0x24 | 0x40 | 0x10 | 0x08 | 0x02);
    assert_eq!(
        f,
        HardwareFaults(HardwareFaults::OVERLOAD | HardwareFaults::OVERHEATING)
    );
    assert_eq!(f.to_string(), "overheating, overload");
    // 2.0 register 70: voltage (0), encoder (3), shock (4).
    let f = HardwareFaults::from_v2_register(0x19);
    assert_eq!(
        f.to_string(),
        "input voltage, motor encoder, electrical shock"
    );
    assert!(HardwareFaults::from_v2_register(0).is_empty());
}

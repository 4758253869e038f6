//! Dynamixel packet layer and one driver cycle against the emulated Cyton Gamma 1500
//! (7 protocol-1.0 servos on a pty: 7 reads + 1 sync write per cycle).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;
use whole_body_servo::dynamixel::packet::{Protocol, decode, encode, instruction};
use whole_body_servo::dynamixel::{Driver, DriverConfig, EmulatedBus, crc16};

fn packets(c: &mut Criterion) {
    let params: Vec<u8> = (0..60u8).collect();
    c.bench_function("crc16_60_bytes", |b| {
        b.iter(|| crc16(black_box(&params[..])))
    });
    let v2 = encode(Protocol::V2, 1, instruction::STATUS, &params).unwrap();
    c.bench_function("decode_v2_status_60_params", |b| {
        b.iter(|| decode(Protocol::V2, black_box(&v2)))
    });
    c.bench_function("encode_v2_sync_write_7_servos", |b| {
        b.iter(|| {
            encode(
                Protocol::V2,
                0xFE,
                instruction::SYNC_WRITE,
                black_box(&params[..39]),
            )
        })
    });
}

fn driver_cycle(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let mut config = DriverConfig::from_file("config/cyton_gamma_1500_dynamixel.yaml").unwrap();
    let link = dir.path().join("tty");
    config.port = link.display().to_string();
    config.reply_timeout = Duration::from_millis(100);
    let emulator = EmulatedBus::for_config(&config, &link).unwrap();
    emulator.use_wall_clock();
    let mut driver = Driver::new(config);
    let mut t = Duration::ZERO;
    c.bench_function("driver_cycle_cyton_7_servos_pty", |b| {
        b.iter(|| {
            t += Duration::from_millis(1);
            driver.set_velocity_at(0, 0.01, t).unwrap();
            driver.cycle(t)
        })
    });
}

criterion_group!(benches, packets, driver_cycle);
criterion_main!(benches);

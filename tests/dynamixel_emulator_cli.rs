//! The hidden `dynamixel-emulator` subcommand (the ROS end-to-end tests' servo bus):
//! the driver runs against it in real time with the shipped Cyton Gamma 1500 table.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use whole_body_servo::dynamixel::{Driver, DriverConfig, DriverState};

const TABLE: &str = "config/cyton_gamma_1500_dynamixel.yaml";

#[test]
fn driver_moves_the_emulated_cyton_arm_in_real_time() {
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("ttyCyton");
    let mut child = Command::new(env!("CARGO_BIN_EXE_whole_body_servo"))
        .args(["dynamixel-emulator", "--config", TABLE, "--link"])
        .arg(&link)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut ready = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut ready)
        .unwrap();
    assert_eq!(ready.trim(), format!("ready {}", link.display()));

    let mut config = DriverConfig::from_file(TABLE).unwrap();
    config.port = link.display().to_string();
    config.reply_timeout = Duration::from_millis(100);
    let mut driver = Driver::new(config);
    let start = Instant::now();
    let mut last = None;
    while start.elapsed() < Duration::from_millis(600) {
        let now = start.elapsed();
        driver.set_velocity("left_arm_joint0", 0.5, now).unwrap();
        driver.set_velocity("left_arm_joint3", -0.5, now).unwrap();
        let report = driver.cycle(now);
        assert_eq!(report.state, DriverState::Running, "{report:?}");
        last = Some(report);
        std::thread::sleep(Duration::from_millis(20));
    }
    let last = last.unwrap();
    assert_eq!(last.commanded.unwrap()[0], 0.5);
    let states = driver.joint_states();
    assert_eq!(states.names.len(), 7);
    // Moved the right way by a plausible amount (real time: loose bounds).
    assert!(
        states.position[0] > 0.1 && states.position[0] < 0.5,
        "{states:?}"
    );
    assert!(
        states.position[3] < -0.1 && states.position[3] > -0.5,
        "{states:?}"
    );
    assert!(states.position[1].abs() < 2e-3, "{states:?}");

    driver.stop_all();
    drop(child.stdin.take()); // end of input: the emulator exits
    let status = child.wait().unwrap();
    assert!(status.success());
    assert!(!link.exists());
}

#[test]
fn a_bad_table_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.yaml");
    std::fs::write(&bad, "port: x\nbaud_rate: 1\njoints: []\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_whole_body_servo"))
        .args(["dynamixel-emulator", "--config"])
        .arg(&bad)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("the joint table lists no joints"));
}

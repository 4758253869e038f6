//! Rates and timeouts that validation used to accept but `Duration::from_secs_f64`
//! panicked on (a tiny `rate`, a huge `joint_state_timeout`, a near-zero Dynamixel
//! `rate`): each is now a validation error naming the parameter, and the node's logic
//! does not panic even when validation is bypassed.
#![cfg(feature = "ros")]

use std::path::PathBuf;

use whole_body_servo::bag::{ReplayOptions, Timing, replay};
use whole_body_servo::control::{ControlConfig, ControlParams, MAX_RATE, MIN_RATE};
use whole_body_servo::dynamixel::DriverConfig;
use whole_body_servo::model::RobotConfig;
use whole_body_servo::servo::Stamp;
use whole_body_servo::servo::joint_state_cache::JointStateCache;
use whole_body_servo::servo::tf::TfBuffer;
use whole_body_servo::servo::{NodeCore, NodeSettings};

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn mbot() -> whole_body_servo::model::Chain {
    let cfg = RobotConfig::from_file(repo("robots/mbot.yaml")).unwrap();
    cfg.load_chain().unwrap().1
}

#[test]
fn control_rates_outside_the_documented_range_are_named_errors() {
    let chain = mbot();
    for rate in ["1e-300", "1e-20", "0.01", "10001", "1e300"] {
        let e = ControlParams::from_yaml_str(&format!("rate: {rate}"), &chain).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("rate") && text.contains("outside"),
            "{rate}: {text}"
        );
    }
    // The bounds themselves are accepted (at 0.1 Hz the collision dampers need a gain
    // that cannot cross their band in one 10 s tick).
    for rate in [MIN_RATE, 20.0, MAX_RATE] {
        let text = format!("rate: {rate}\ncollision_damper_gain: 0.001");
        let p = ControlParams::from_yaml_str(&text, &chain).unwrap();
        assert!(p.dt() > 0.0);
    }
}

#[test]
fn node_timeouts_beyond_a_day_are_named_errors() {
    for key in [
        "joint_state_timeout",
        "goal_hold_timeout",
        "error_timeout",
        "success_hold_time",
        "ee_marker_filter_time",
        "goal_filter_time",
    ] {
        for value in ["1e300", "86401", ".inf"] {
            let yaml = serde_norway::from_str(&format!("{{{key}: {value}}}")).unwrap();
            let e = NodeSettings::from_private_params(&yaml).unwrap_err();
            let text = e.to_string();
            assert!(text.contains(key), "{key}: {value}: {text}");
        }
        let yaml = serde_norway::from_str(&format!("{{{key}: 86400}}")).unwrap();
        NodeSettings::from_private_params(&yaml).unwrap();
    }
}

#[test]
fn success_hold_and_marker_filter_are_durations_with_documented_defaults() {
    let yaml = serde_norway::from_str("{}").unwrap();
    let (settings, _) = NodeSettings::from_private_params(&yaml).unwrap();
    assert_eq!(settings.success_hold_time, 0.3);
    assert_eq!(settings.ee_marker_filter_time, 0.5);
    for key in ["success_hold_time", "ee_marker_filter_time"] {
        for value in ["-0.1", ".nan", "'soon'"] {
            let yaml = serde_norway::from_str(&format!("{{{key}: {value}}}")).unwrap();
            let e = NodeSettings::from_private_params(&yaml).unwrap_err();
            assert!(e.to_string().contains(key), "{key}: {value}: {e}");
        }
    }
    for (key, value) in [
        ("goal_outlier_distance", "-0.01"),
        ("goal_outlier_distance", ".inf"),
        ("goal_filter", "kalman"),
    ] {
        let yaml = serde_norway::from_str(&format!("{{{key}: {value}}}")).unwrap();
        let e = NodeSettings::from_private_params(&yaml).unwrap_err();
        assert!(e.to_string().contains(key), "{key}: {value}: {e}");
    }
    let yaml = serde_norway::from_str("{goal_filter: constant_velocity, goal_outlier_distance: 0}")
        .unwrap();
    let (settings, _) = NodeSettings::from_private_params(&yaml).unwrap();
    assert_eq!(
        settings.goal_filter.kind,
        whole_body_servo::servo::goal_filter::GoalFilterKind::ConstantVelocity
    );
    assert_eq!(settings.goal_filter.outlier_distance, 0.0);
    let yaml = serde_norway::from_str("{success_hold_time: 0, ee_marker_filter_time: 0}").unwrap();
    let (settings, _) = NodeSettings::from_private_params(&yaml).unwrap();
    assert_eq!(settings.success_hold_time, 0.0);
    assert_eq!(settings.ee_marker_filter_time, 0.0);
}

#[test]
fn a_near_zero_dynamixel_rate_is_a_named_error() {
    let table = |rate: &str| {
        format!(
            "port: /dev/ttyUSB0\nbaud_rate: 1000000\nrate: {rate}\njoints:\n  - {{ name: a, id: 1, \
             model: MX-28, position_limits: [-1.0, 1.0], velocity_limit: 1.0 }}\n"
        )
    };
    for rate in ["1e-300", "1e-19", "0.05", "20000"] {
        let e = DriverConfig::from_yaml_str(&table(rate)).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("rate") && text.contains("[0.1, 10000] Hz"),
            "{rate}: {text}"
        );
    }
    assert_eq!(
        DriverConfig::from_yaml_str(&table("0.1")).unwrap().rate,
        0.1
    );
}

#[test]
fn a_tiny_rate_given_to_replay_is_a_config_error_not_a_panic() {
    let options = ReplayOptions {
        config: Some(repo("config/mbot.yaml")),
        set: vec![("rate".into(), "1e-300".into())],
        timing: Timing::Aligned,
        ..ReplayOptions::default()
    };
    let e = replay(repo("tests/fixtures/bags/front.bag"), &options).unwrap_err();
    assert!(e.is_usage_error() && e.to_string().contains("rate"), "{e}");
}

#[test]
fn a_huge_joint_state_timeout_that_bypasses_validation_does_not_panic_the_tick() {
    let chain = mbot();
    let params = ControlConfig::from_yaml_str("{mode: arm}")
        .unwrap()
        .params(&chain)
        .unwrap();
    for timeout in [1e300, f64::INFINITY, f64::NAN, -1.0] {
        let settings = NodeSettings {
            autostart: true,
            joint_state_timeout: timeout,
            ..NodeSettings::default()
        };
        let now = Stamp::from_secs_f64(1000.0).unwrap();
        let mut core = NodeCore::new(chain.clone(), params.clone(), settings, now).unwrap();
        let report = core.tick(now, &JointStateCache::new(), &TfBuffer::default());
        assert!(
            report.joint_velocities.iter().all(|v| *v == 0.0),
            "{timeout}"
        );
    }
}

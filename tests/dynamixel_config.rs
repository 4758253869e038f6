//! Joint table: the shipped Cyton Gamma 1500 table and validation errors.

use whole_body_servo::dynamixel::{ConfigError, DriverConfig, Protocol, ServoModel};
use whole_body_servo::model::RobotModel;

const MINIMAL: &str = "
port: /dev/ttyUSB0
baud_rate: 1000000
joints:
  - { name: a, id: 1, model: MX-28, position_limits: [-1.0, 1.0], velocity_limit: 1.0 }
  - { name: b, id: 2, model: XM430-W350, position_limits: [-1.0, 1.0], velocity_limit: 1.0 }
";

fn with(replace: &str, by: &str) -> Result<DriverConfig, ConfigError> {
    assert!(MINIMAL.contains(replace), "{replace}");
    DriverConfig::from_yaml_str(&MINIMAL.replacen(replace, by, 1))
}

#[test]
fn shipped_table_matches_the_urdf() {
    let config = DriverConfig::from_file("config/cyton_gamma_1500_dynamixel.yaml").unwrap();
    let urdf = RobotModel::from_urdf_file("robots/mbot.urdf").unwrap();
    let chain = urdf
        .chain("base_link", "left_arm_virtual_endeffector")
        .unwrap();
    assert_eq!(config.joints.len(), 7);
    assert_eq!(config.command_timeout.as_secs_f64(), 0.25);
    for (joint, urdf_joint) in config.joints.iter().zip(chain.joints()) {
        assert_eq!(joint.name, urdf_joint.name());
        let limits = urdf_joint.position_limits().unwrap();
        assert_eq!(
            joint.position_limits,
            (limits.lower, limits.upper),
            "{}",
            joint.name
        );
        assert_eq!(joint.velocity_limit, urdf_joint.velocity_limit().unwrap());
        assert_eq!(joint.protocol, Protocol::V1);
        assert!(matches!(joint.model, ServoModel::Mx64 | ServoModel::Mx28));
    }
}

#[test]
fn defaults_and_mixed_protocols() {
    let c = DriverConfig::from_yaml_str(MINIMAL).unwrap();
    assert_eq!(c.rate, 50.0);
    assert_eq!(c.max_retries, 2);
    assert_eq!(c.reply_timeout.as_secs_f64(), 0.02);
    assert_eq!(c.joints[0].protocol, Protocol::V1);
    assert_eq!(c.joints[1].protocol, Protocol::V2);
    assert_eq!(c.joints[0].direction, 1.0);
    assert_eq!(c.joint_index("b"), Some(1));
}

#[test]
fn direction_and_offset_map_joint_to_servo() {
    let c = with(
        "model: MX-28,",
        "model: MX-28, direction: -1, zero_offset: 0.5,",
    )
    .unwrap();
    let j = &c.joints[0];
    assert_eq!(j.servo_angle(0.0), 0.5);
    assert_eq!(j.servo_angle(0.25), 0.25);
    assert_eq!(j.joint_position(j.servo_angle(-0.7)), -0.7);
}

fn err(replace: &str, by: &str) -> String {
    with(replace, by).unwrap_err().to_string()
}

#[test]
fn invalid_tables_are_rejected_with_clear_errors() {
    assert_eq!(
        err("name: b, id: 2", "name: b, id: 1"),
        "servo id 1 is used by both a and b"
    );
    assert_eq!(err("name: b,", "name: a,"), "joint a is listed twice");
    let e = err("model: MX-28", "model: MX-29");
    assert!(
        e.starts_with("joint a: unknown servo model \"MX-29\" (known: AX-12A, MX-28"),
        "{e}"
    );
    assert_eq!(
        err(
            "[-1.0, 1.0], velocity_limit: 1.0 }\n  - { name: b",
            "[1.0, -1.0], velocity_limit: 1.0 }\n  - { name: b"
        ),
        "joint a: position limits reversed (lower 1 ≥ upper -1)"
    );
    assert!(
        err("model: MX-28,", "model: MX-28, direction: 2,")
            .contains("direction = 2: must be 1 or -1")
    );
    assert!(
        err(
            "velocity_limit: 1.0 }\n  - { name: b",
            "velocity_limit: 0.0 }\n  - { name: b"
        )
        .contains("velocity_limit = 0")
    );
    assert!(
        err(
            "velocity_limit: 1.0 }\n  - { name: b",
            "velocity_limit: 50.0 }\n  - { name: b"
        )
        .contains("top speed")
    );
    assert!(
        err("model: MX-28,", "model: MX-28, protocol: 2,")
            .contains("model MX-28 speaks protocol 1.0, the table says protocol 2.0")
    );
    assert!(
        err("baud_rate: 1000000", "baud_rate: 1000000\nprotocol: 1")
            .contains("joint b: model XM430-W350 speaks protocol 2.0")
    );
    assert!(
        err("baud_rate: 1000000", "baud_rate: 1000000\nprotocol: 3")
            .contains("protocol must be 1 or 2")
    );
    assert!(
        err(
            "baud_rate: 1000000",
            "baud_rate: 1000000\ncommand_timeout: -1"
        )
        .contains("command_timeout = -1")
    );
    assert!(err("baud_rate: 1000000", "baud_rate: 1000000\nrate: .nan").contains("rate = NaN"));
    assert!(err("name: a, id: 1", "name: a, id: 253").contains("id = 253"));
    assert!(
        err(
            "[-1.0, 1.0], velocity_limit: 1.0 }\n  - { name: b",
            "[-1.0, .inf], velocity_limit: 1.0 }\n  - { name: b"
        )
        .contains("must be finite")
    );
    // AX-12A covers ±150°: a ±3 rad joint does not fit its joint mode.
    let e = err(
        "model: MX-28, position_limits: [-1.0, 1.0]",
        "model: AX-12A, position_limits: [-3.0, 1.0]",
    );
    assert!(
        e.contains("position limit -3 rad is servo angle -3.0000 rad, outside the AX-12A's range"),
        "{e}"
    );
    assert!(
        err("baud_rate: 1000000", "baud_rate: 1000000\nbaud: 57600")
            .contains("unknown field `baud`")
    );
    assert!(err("port: /dev/ttyUSB0\n", "").contains("missing field `port`"));
    let none = DriverConfig::from_yaml_str("port: x\nbaud_rate: 1\njoints: []\n").unwrap_err();
    assert_eq!(none.to_string(), "the joint table lists no joints");
    let missing = DriverConfig::from_file("config/does_not_exist.yaml").unwrap_err();
    assert!(
        missing
            .to_string()
            .starts_with("cannot read config/does_not_exist.yaml")
    );
}

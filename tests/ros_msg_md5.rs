//! The generated message types must be wire-compatible with Debian's ROS 1: every
//! type's MD5 sum (what publishers and subscribers compare on connection) and type name
//! must equal those of Debian's Python message classes (`python3-*-msgs`).
#![cfg(feature = "ros")]

use std::collections::BTreeMap;
use std::process::Command;

use rosrust::Message;
use whole_body_servo::msgs::{
    diagnostic_msgs, geometry_msgs, nav_msgs, sensor_msgs, std_msgs, tf2_msgs, trajectory_msgs,
    visualization_msgs,
};

/// `(type name, md5 sum)` of one generated type.
fn entry<T: Message>() -> (String, String) {
    (T::msg_type(), T::md5sum())
}

fn generated() -> Vec<(String, String)> {
    vec![
        entry::<std_msgs::Header>(),
        entry::<std_msgs::String>(),
        entry::<std_msgs::Float64>(),
        entry::<std_msgs::Float64MultiArray>(),
        entry::<std_msgs::MultiArrayLayout>(),
        entry::<std_msgs::MultiArrayDimension>(),
        entry::<std_msgs::ColorRGBA>(),
        entry::<geometry_msgs::Twist>(),
        entry::<geometry_msgs::Vector3>(),
        entry::<geometry_msgs::Pose>(),
        entry::<geometry_msgs::PoseStamped>(),
        entry::<geometry_msgs::Point>(),
        entry::<geometry_msgs::Quaternion>(),
        entry::<geometry_msgs::Transform>(),
        entry::<geometry_msgs::TransformStamped>(),
        entry::<geometry_msgs::TwistWithCovariance>(),
        entry::<geometry_msgs::TwistStamped>(),
        entry::<geometry_msgs::PoseWithCovariance>(),
        entry::<sensor_msgs::JointState>(),
        entry::<tf2_msgs::TFMessage>(),
        entry::<trajectory_msgs::JointTrajectory>(),
        entry::<trajectory_msgs::JointTrajectoryPoint>(),
        entry::<visualization_msgs::Marker>(),
        entry::<visualization_msgs::MarkerArray>(),
        entry::<nav_msgs::Odometry>(),
        entry::<diagnostic_msgs::DiagnosticArray>(),
        entry::<diagnostic_msgs::DiagnosticStatus>(),
        entry::<diagnostic_msgs::KeyValue>(),
    ]
}

/// Asks Debian's Python message classes for the MD5 sums of `types` (`pkg/Type`).
fn debian_md5sums(types: &[String]) -> BTreeMap<String, String> {
    let script = r#"
import importlib, sys
for name in sys.argv[1:]:
    pkg, typ = name.split("/")
    cls = getattr(importlib.import_module(pkg + ".msg"), typ)
    print(cls._type, cls._md5sum)
"#;
    let output = Command::new("/usr/bin/python3")
        .arg("-c")
        .arg(script)
        .args(types)
        .output()
        .expect("run /usr/bin/python3 (Debian python3 with python3-*-msgs)");
    assert!(
        output.status.success(),
        "python message import failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout)
        .expect("utf-8")
        .lines()
        .map(|line| {
            let (name, md5) = line.split_once(' ').expect("'type md5' line");
            (name.to_owned(), md5.to_owned())
        })
        .collect()
}

#[test]
fn generated_md5sums_equal_debian_python_messages() {
    let ours = generated();
    let names: Vec<String> = ours.iter().map(|(name, _)| name.clone()).collect();
    let debian = debian_md5sums(&names);
    assert_eq!(debian.len(), ours.len(), "python answered for every type");
    for (name, md5) in &ours {
        assert_eq!(md5.len(), 32, "{name}: md5 {md5}");
        assert_eq!(
            debian.get(name),
            Some(md5),
            "{name}: generated md5 differs from Debian's"
        );
    }
}

#[test]
fn generated_definitions_name_their_dependencies() {
    // The full definition travels in the connection header; rospy/rostopic parse it.
    let definition = visualization_msgs::MarkerArray::msg_definition();
    for dependency in [
        "MSG: visualization_msgs/Marker",
        "MSG: std_msgs/Header",
        "MSG: geometry_msgs/Pose",
        "MSG: std_msgs/ColorRGBA",
    ] {
        assert!(
            definition.contains(dependency),
            "MarkerArray definition lacks {dependency}"
        );
    }
}

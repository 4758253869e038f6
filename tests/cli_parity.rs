//! `whole_body_servo parity` end to end: exit codes 0 (within tolerance),
//! 1 (a difference above it) and 2 (bad URDF, link or argument).
#![cfg(feature = "kdl")]

use std::process::{Command, Output};

fn parity(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_whole_body_servo"))
        .arg("parity")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run whole_body_servo")
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

const MBOT: [&str; 6] = [
    "--urdf",
    "robots/mbot.urdf",
    "--root",
    "base_link",
    "--tip",
    "left_arm_virtual_endeffector",
];

#[test]
fn mbot_passes_and_reports_the_maxima() {
    let out = parity(&[&MBOT[..], &["--samples", "200", "--seed", "3"]].concat());
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}{}",
        stdout(&out),
        stderr(&out)
    );
    let text = stdout(&out);
    assert!(text.contains("result PASS"), "{text}");
    for key in [
        "max_position_diff_m",
        "max_rotation_diff",
        "max_jacobian_diff",
    ] {
        let value: f64 = text
            .lines()
            .find_map(|l| l.strip_prefix(key))
            .unwrap_or_else(|| panic!("no {key} in {text}"))
            .trim()
            .parse()
            .unwrap();
        assert!((0.0..=1e-12).contains(&value), "{key} {value}");
    }
}

#[test]
fn json_output_has_the_same_keys() {
    let out = parity(&[
        "--urdf",
        "tests/models/pr2.urdf",
        "--root",
        "base_footprint",
        "--tip",
        "r_gripper_tool_frame",
        "--samples",
        "100",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(v["result"], "PASS");
    assert_eq!(v["samples"], 100);
    assert_eq!(v["joints"].as_array().unwrap().len(), 8);
    assert!(v["max_jacobian_diff"].as_f64().unwrap() <= 1e-12);
}

#[test]
fn a_difference_above_the_tolerance_exits_1() {
    // Rounding differences (≈ 1e-16) exist, so a zero tolerance must fail.
    let out = parity(&[&MBOT[..], &["--samples", "50", "--tolerance", "0"]].concat());
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}{}",
        stdout(&out),
        stderr(&out)
    );
    assert!(stdout(&out).contains("result FAIL"));
}

#[test]
fn unknown_link_exits_2() {
    let out = parity(&[
        "--urdf",
        "robots/mbot.urdf",
        "--root",
        "base_link",
        "--tip",
        "no_such_link",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("no_such_link"), "{}", stderr(&out));
}

#[test]
fn malformed_or_missing_urdf_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.urdf");
    std::fs::write(&bad, "<robot name='r'><link name='a'>").unwrap();
    let out = parity(&["--urdf", bad.to_str().unwrap(), "--root", "a", "--tip", "a"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("malformed URDF"), "{}", stderr(&out));

    let out = parity(&["--urdf", "/nonexistent.urdf", "--root", "a", "--tip", "b"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("/nonexistent.urdf"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn zero_samples_exits_2() {
    let out = parity(&[&MBOT[..], &["--samples", "0"]].concat());
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--samples"), "{}", stderr(&out));
}

/// A URDF with one revolute joint `j` whose `<limit>` has `lower`, `upper`.
fn one_joint_urdf(dir: &std::path::Path, lower: &str, upper: &str) -> std::path::PathBuf {
    let path = dir.join(format!("limits_{lower}_{upper}.urdf"));
    std::fs::write(
        &path,
        format!(
            r#"<robot name="r"><link name="a"/><link name="b"/>
<joint name="j" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0.1 0 0"/>
<axis xyz="0 0 1"/><limit lower="{lower}" upper="{upper}" velocity="1" effort="1"/></joint></robot>"#
        ),
    )
    .unwrap();
    path
}

#[test]
fn infinite_limits_exit_2_and_huge_ones_run() {
    // Regression: `lower="-inf"` (urdf-rs reads it) made the random configurations
    // panic; now it is a URDF error naming the joint (exit 2). Huge finite limits,
    // whose width overflows, are sampled in a bounded range and the check runs.
    let dir = tempfile::tempdir().unwrap();
    let args = |urdf: &std::path::Path| {
        let urdf = urdf.to_str().unwrap().to_owned();
        let out = parity(&[
            "--urdf",
            &urdf,
            "--root",
            "a",
            "--tip",
            "b",
            "--samples",
            "50",
        ]);
        assert!(!stderr(&out).contains("panicked"), "{}", stderr(&out));
        out
    };
    let out = args(&one_joint_urdf(dir.path(), "-inf", "1"));
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}{}",
        stdout(&out),
        stderr(&out)
    );
    let text = stderr(&out);
    assert!(
        text.contains("joint 'j'") && text.contains("must be finite"),
        "{text}"
    );
    let out = args(&one_joint_urdf(dir.path(), "-1e308", "1e308"));
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}{}",
        stdout(&out),
        stderr(&out)
    );
    assert!(stdout(&out).contains("samples 50"), "{}", stdout(&out));
}

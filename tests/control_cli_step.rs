//! `whole_body_servo step`: one tick as JSON from the built binary; bad arguments exit 2.
#![allow(clippy::needless_range_loop)] // index loops over joints read like the maths

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_whole_body_servo");
const CONFIG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml");
const PREGRASP: &str = "0.3843,-1.5306,1.5536,-1.359,1.2844,0.8519,-1.2076";

fn step(args: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .arg("step")
        .args(args)
        .output()
        .expect("run binary")
}

/// `config/mbot.yaml` without the end effector's Cartesian ramp (a deadbeat first tick).
fn deadbeat_config(dir: &tempfile::TempDir) -> String {
    let text = std::fs::read_to_string(CONFIG)
        .unwrap()
        .replace(
            "urdf_file: ../robots/mbot.urdf",
            &format!("urdf_file: {}/robots/mbot.urdf", env!("CARGO_MANIFEST_DIR")),
        )
        .replace(
            "max_linear_acceleration: 0.5",
            "max_linear_acceleration: .inf",
        )
        .replace(
            "max_angular_acceleration: 1.5",
            "max_angular_acceleration: .inf",
        );
    let path = dir.path().join("deadbeat.yaml");
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn a_tick_from_rest_starts_with_the_arm() {
    // From rest the Cartesian ramp asks for 0.5 m/s² × Δt of end-effector speed: the arm
    // alone gives it, the base (L1 weights) stays still even for a far goal.
    let out = step(&[
        "--config",
        CONFIG,
        "--q",
        PREGRASP,
        "--goal",
        "1.2,0.0,0.5,0,0.7071068,0,0.7071068",
        "--mode",
        "arm_base",
    ]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let b = v["base_velocity"].as_array().unwrap();
    assert!(b.iter().all(|x| x.as_f64().unwrap().abs() < 1e-6), "{b:?}");
    let jv = v["joint_velocities"].as_array().unwrap();
    let dt = 1.0 / 20.0;
    // No joint changes by more than its acceleration limit (2 rad/s²) × Δt from rest.
    assert!(
        jv.iter()
            .all(|x| x.as_f64().unwrap().abs() <= 2.0 * dt + 1e-9)
    );
    assert!(jv.iter().any(|x| x.as_f64().unwrap().abs() > 1e-3));
}

#[test]
fn step_prints_one_json_tick() {
    let dir = tempfile::tempdir().unwrap();
    let config = deadbeat_config(&dir);
    for (mode, goal) in [
        ("arm", "0.45,0.1,0.6,0,0.7071068,0,0.7071068"),
        ("arm_base", "1.2,0.0,0.5,0,0.7071068,0,0.7071068"),
    ] {
        let out = step(&[
            "--config", &config, "--q", PREGRASP, "--goal", goal, "--mode", mode,
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["status"], "solved");
        let jv = v["joint_velocities"].as_array().unwrap();
        assert_eq!(jv.len(), 7);
        assert!(jv.iter().any(|x| x.as_f64().unwrap().abs() > 1e-3));
        let b = v["base_velocity"].as_array().unwrap();
        assert_eq!(b.len(), 3);
        if mode == "arm" {
            assert!(b.iter().all(|x| x.as_f64().unwrap() == 0.0));
        } else {
            assert!(
                b[0].as_f64().unwrap() > 0.0,
                "far goal ahead: base forwards, got {b:?}"
            );
        }
        assert_eq!(v["pose_error"].as_array().unwrap().len(), 6);
        for key in [
            "tracking",
            "velocity_weights",
            "joint_limits",
            "heading",
            "total",
        ] {
            assert!(v["cost_terms"][key].is_f64(), "{key}");
        }
        assert!(v["solve_time_us"].as_f64().unwrap() > 0.0);
        assert!(v["iterations"].as_u64().unwrap() > 0);
    }
}

#[test]
fn bad_arguments_exit_with_code_2() {
    for args in [
        vec![
            "--config",
            CONFIG,
            "--q",
            "0,0,0",
            "--goal",
            "0.5,0,0.5,0,0,0,1",
        ],
        vec!["--config", CONFIG, "--q", PREGRASP, "--goal", "0.5,0,0.5"],
        vec![
            "--config",
            CONFIG,
            "--q",
            PREGRASP,
            "--goal",
            "0.5,0,nan,0,0,0,1",
        ],
        vec![
            "--config",
            CONFIG,
            "--q",
            PREGRASP,
            "--goal",
            "0.5,0,0.5,0,0,0,0",
        ],
        vec![
            "--config",
            CONFIG,
            "--q",
            PREGRASP,
            "--goal",
            "0.5,0,0.5,0,0,0,1",
            "--mode",
            "fly",
        ],
        vec![
            "--config",
            "/nonexistent.yaml",
            "--q",
            PREGRASP,
            "--goal",
            "0.5,0,0.5,0,0,0,1",
        ],
    ] {
        let out = step(&args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!out.stderr.is_empty());
    }
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.yaml");
    std::fs::write(&bad, "rat: 20\n").unwrap();
    let out = step(&[
        "--config",
        bad.to_str().unwrap(),
        "--q",
        PREGRASP,
        "--goal",
        "0.5,0,0.5,0,0,0,1",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("rat"));
}

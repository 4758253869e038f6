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

/// `config/mbot.yaml` without acceleration limits or the end effector's Cartesian ramp
/// (a deadbeat first tick).
fn deadbeat_config(dir: &tempfile::TempDir) -> String {
    let mut text: Vec<String> = std::fs::read_to_string(CONFIG)
        .unwrap()
        .lines()
        .map(|line| {
            let key = line.split(':').next().unwrap_or_default();
            match key {
                "urdf_file" => {
                    format!("urdf_file: {}/robots/mbot.urdf", env!("CARGO_MANIFEST_DIR"))
                }
                "max_linear_acceleration" | "max_angular_acceleration" => format!("{key}: .inf"),
                "base_acceleration_limits" => format!("{key}: [.inf, .inf, .inf]"),
                _ => line.to_owned(),
            }
        })
        .collect();
    // The joints' limits default from the URDF (config/mbot.yaml does not list them).
    text.push("joint_acceleration_limits: [.inf, .inf, .inf, .inf, .inf, .inf, .inf]".into());
    assert!(
        text.iter().any(|l| l == "max_linear_acceleration: .inf"),
        "config/mbot.yaml changed"
    );
    let path = dir.path().join("deadbeat.yaml");
    std::fs::write(&path, text.join("\n")).unwrap();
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

#[test]
fn a_twist_is_followed_by_the_end_effector() {
    use whole_body_servo::kinematics::{ChainWorkspace, compute_jacobian};
    use whole_body_servo::model::RobotConfig;
    let cfg =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (_, chain) = cfg.load_chain().unwrap();
    // Every joint outside its repulsion zone (at pregrasp joint 1 is inside it, and the
    // barrier's push outweighs a twist of a few cm/s: 35 % off for the second twist).
    const MID: &str = "0.2,-0.8,0.5,-1.2,0.5,0.6,0.0";
    let q: Vec<f64> = MID.split(',').map(|v| v.parse().unwrap()).collect();
    let mut ws = ChainWorkspace::new(&chain);
    let (_, jac) = compute_jacobian(&chain, &mut ws, &q).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let config = deadbeat_config(&dir);
    for twist in [[0.05, 0.0, 0.0], [0.0, -0.04, 0.02]] {
        let text = format!("{},{},{},0,0,0", twist[0], twist[1], twist[2]);
        let out = step(&[
            "--config", &config, "--q", MID, "--twist", &text, "--mode", "arm",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let qd: Vec<f64> = v["joint_velocities"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        // The end effector's velocity from the joint velocities (independent FK
        // Jacobian): within 10 % of the command (damping and posture terms take a
        // little, measured 5.5 %).
        let achieved: Vec<f64> = (0..3)
            .map(|row| (0..7).map(|c| jac[(row, c)] * qd[c]).sum())
            .collect();
        let error: f64 = (0..3)
            .map(|k| (achieved[k] - twist[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        let speed = twist.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(error < 0.1 * speed, "{achieved:?} m/s for {twist:?} m/s");
    }
    let out = step(&[
        "--config", &config, "--q", PREGRASP, "--twist", "0.1,0,0", "--mode", "arm",
    ]);
    assert_eq!(out.status.code(), Some(2), "a 3-value twist");
    let out = step(&[
        "--config",
        &config,
        "--q",
        PREGRASP,
        "--twist",
        "0.1,0,0,0,0,0",
        "--goal",
        "0.4,0,0.6,0,0,0,1",
    ]);
    assert_eq!(out.status.code(), Some(2), "--twist with --goal");
}

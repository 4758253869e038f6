//! `whole_body_servo setup` and `check` from the built binary: setup writes a robot
//! config and controller parameters that the loaders read back and `check` passes;
//! `check` lists every problem of broken files at once; bad arguments exit 2.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use whole_body_servo::control::ControlConfig;
use whole_body_servo::model::{DisableReason, RobotConfig};
use whole_body_servo::servo::NodeSettings;

const BIN: &str = env!("CARGO_BIN_EXE_whole_body_servo");
const MBOT_URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.urdf");
const UR5_URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/models/ur5_robot.urdf");

/// The binary with `args`, the example robots' meshes on `ROS_PACKAGE_PATH`.
fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .env("ROS_PACKAGE_PATH", robot_data_path())
        .output()
        .expect("run binary")
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// `setup` of MBot into `dir`, 2000 samples.
fn setup_mbot(dir: &Path) -> Output {
    run(&[
        "setup",
        "--urdf",
        MBOT_URDF,
        "--tip",
        "left_arm_virtual_endeffector",
        "--base",
        "omnidirectional",
        "--name",
        "mbot",
        "--samples",
        "2000",
        "--out",
        dir.to_str().unwrap(),
    ])
}

fn check(dir: &Path) -> Output {
    run(&[
        "check",
        "--config",
        dir.join("controller.yaml").to_str().unwrap(),
        "--robot-config",
        dir.join("robot.yaml").to_str().unwrap(),
    ])
}

#[test]
fn setup_writes_files_the_loaders_read_and_check_passes() {
    let dir = tempfile::tempdir().unwrap();
    let out = setup_mbot(dir.path());
    let printed = text(&out);
    assert!(out.status.success(), "{printed}");
    // The summary: joints with types and limits, decision variables, base, bodies, head.
    for line in [
        "chain base_link -> left_arm_virtual_endeffector",
        "left_arm_joint0              revolute   [-2.5509, 2.5585] rad, 1 rad/s",
        "decision variables (10):",
        "base: omnidirectional",
        "collision bodies: 12 (10 box, 1 cylinder, 1 sphere)",
        "head joints: head_pan_joint",
        "camera frames: head_camera_optical_frame",
        "self-collision matrix: 2000 samples",
    ] {
        assert!(printed.contains(line), "missing {line:?} in\n{printed}");
    }

    // The robot config: its URDF resolves, home is a full configuration, every disabled
    // pair has a reason, adjacent ones first.
    let robot = RobotConfig::from_file(dir.path().join("robot.yaml")).unwrap();
    let (_, chain) = robot.load_chain().unwrap();
    let home = robot.configuration("home", &chain).unwrap();
    assert_eq!(home, vec![0.0; 7]);
    assert_eq!(
        robot.camera_frame.as_deref(),
        Some("head_camera_optical_frame")
    );
    assert_eq!(robot.head_joints, ["head_pan_joint"]);
    let reasons: Vec<DisableReason> = robot
        .disabled_collision_pairs
        .iter()
        .map(|p| p.reason)
        .collect();
    assert!(reasons.contains(&DisableReason::Adjacent), "{reasons:?}");
    assert!(reasons.contains(&DisableReason::Never), "{reasons:?}");
    // The elbow-yaw box overlaps the wrist box across the short wrist-pitch link.
    assert!(
        robot
            .disabled_collision_pairs
            .iter()
            .any(|p| p.reason == DisableReason::Always
                && p.links == ["left_arm_elbow_yaw", "left_arm_wrist_roll"]),
        "{:?}",
        robot.disabled_collision_pairs
    );
    assert!(
        reasons
            .windows(2)
            .all(|w| w[0] == DisableReason::Adjacent || w[1] != DisableReason::Adjacent),
        "{reasons:?}"
    );

    // The controller parameters load for the chain as the node splits them.
    let value: serde_norway::Value = serde_norway::from_str(
        &std::fs::read_to_string(dir.path().join("controller.yaml")).unwrap(),
    )
    .unwrap();
    let (settings, config) = NodeSettings::from_private_params(&value).unwrap();
    let params = config.params(&chain).unwrap();
    assert_eq!(params.base_kind, robot.base);
    assert_eq!(settings.gaze.head_joints, ["head_pan_joint"]);
    assert_eq!(
        settings.joint_command,
        whole_body_servo::servo::settings::JointCommand::Trajectory
    );
    // Nothing MBot-sized: only what differs from the defaults (no per-joint list).
    let written = std::fs::read_to_string(dir.path().join("controller.yaml")).unwrap();
    assert!(!written.contains("joint_velocity_max"), "{written}");
    assert!(written.contains("REVIEW"), "{written}");

    let out = check(dir.path());
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("ok: "), "{}", text(&out));

    // A second setup into the same folder refuses to overwrite.
    let out = setup_mbot(dir.path());
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("--force"), "{}", text(&out));
}

#[test]
fn setup_guesses_no_base_for_a_fixed_arm_and_writes_arm_mode() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(&[
        "setup",
        "--urdf",
        UR5_URDF,
        "--tip",
        "tool0",
        "--samples",
        "500",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let printed = text(&out);
    assert!(printed.contains("chain world -> tool0"), "{printed}");
    assert!(printed.contains("base: none"), "{printed}");
    let written = std::fs::read_to_string(dir.path().join("controller.yaml")).unwrap();
    assert!(written.contains("mode: arm "), "{written}");
    assert!(!written.contains("base_kind"), "{written}");
    let robot = std::fs::read_to_string(dir.path().join("robot.yaml")).unwrap();
    assert!(robot.contains("REVIEW: guessed"), "{robot}");
    let out = check(dir.path());
    assert!(out.status.success(), "{}", text(&out));
}

#[test]
fn setup_names_an_unknown_tip_with_the_closest_link() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(&[
        "setup",
        "--urdf",
        MBOT_URDF,
        "--tip",
        "left_arm_virtual_endefector",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let printed = text(&out);
    assert!(printed.contains("left_arm_virtual_endefector"), "{printed}");
    assert!(
        printed.contains("left_arm_virtual_endeffector"),
        "{printed}"
    );
    assert!(!dir.path().join("robot.yaml").exists());
}

/// `path` with `from` replaced by `to` (each must occur).
fn edit(path: &PathBuf, edits: &[(&str, &str)]) {
    let mut text = std::fs::read_to_string(path).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{from:?} not in {}", path.display());
        text = text.replacen(from, to, 1);
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn check_lists_every_problem_of_both_files_at_once() {
    let dir = tempfile::tempdir().unwrap();
    assert!(setup_mbot(dir.path()).status.success());
    let controller = dir.path().join("controller.yaml");
    let robot = dir.path().join("robot.yaml");
    edit(
        &controller,
        &[
            ("base_kind: omnidirectional", "base_kind: differential"),
            ("goal_frame:", "damping: -1.0\ngoal_frame:"),
            (
                "mode: arm_base",
                "mode: arm_base\njoint_velocity_max: {left_arm_jiont3: 0.5}",
            ),
        ],
    );
    edit(
        &robot,
        &[
            ("    left_arm_joint6: 0.0\n", ""),
            ("head_joints: [head_pan_joint]", "head_joints: [head_pan]"),
            (
                "disabled_collision_pairs:\n",
                "disabled_collision_pairs:\n  - [left_arm_elbow, torso_link]\n",
            ),
        ],
    );
    let out = check(dir.path());
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let printed = text(&out);
    for needle in [
        "base_kind is differential, but the robot config says base: omnidirectional",
        "damping",
        "left_arm_jiont3",
        "left_arm_joint3",
        "lacks joint 'left_arm_joint6'",
        "head_joints: no movable joint 'head_pan'",
        "no link 'left_arm_elbow'",
    ] {
        assert!(printed.contains(needle), "missing {needle:?} in\n{printed}");
    }
    let count: usize = printed
        .lines()
        .find_map(|l| l.strip_suffix(" problem(s):").and_then(|n| n.parse().ok()))
        .expect("a problem count");
    assert!(count >= 6, "{printed}");
}

/// The controller parameters and robot configs the repository ships, each pair as a
/// launch file loads them.
const SHIPPED: &[(&str, &str)] = &[
    ("config/mbot.yaml", "robots/mbot.yaml"),
    ("robots/tiago/controller.yaml", "robots/tiago/robot.yaml"),
    (
        "robots/mobile_ur5/controller.yaml",
        "robots/mobile_ur5/robot.yaml",
    ),
];

/// `ROS_PACKAGE_PATH` with the robot data of `scripts/robot-data.sh` (TIAGo's URDF and
/// the UR5's meshes): the environment's when it has them, else the repository's
/// `.cache/robot-data/share`; a test that needs them fails naming the script.
fn robot_data_path() -> String {
    let env = std::env::var("ROS_PACKAGE_PATH").unwrap_or_default();
    let cache = concat!(env!("CARGO_MANIFEST_DIR"), "/.cache/robot-data/share");
    let has = |dir: &str| {
        Path::new(dir)
            .join("example-robot-data/package.xml")
            .is_file()
    };
    if env.split(':').any(has) {
        return env;
    }
    assert!(
        has(cache),
        "the example robots' descriptions are missing: run scripts/robot-data.sh"
    );
    format!("{cache}:{env}")
}

#[test]
fn the_repository_configs_pass_check() {
    for (config, robot) in SHIPPED {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let out = run(&[
            "check",
            "--config",
            root.join(config).to_str().unwrap(),
            "--robot-config",
            root.join(robot).to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{config} + {robot}: {}", text(&out));
    }
    // The loader the node uses reads the same file.
    let cfg =
        ControlConfig::from_yaml_file(concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml"));
    assert!(cfg.is_ok());
}

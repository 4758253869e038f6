//! Per-joint parameters that fit any robot: defaults from the URDF (and a MoveIt-style
//! joint_limits.yaml), values as a list in chain order or a map by joint name, units by
//! joint type, margins that leave a joint little room reported, every problem of a file
//! listed at once. On PR2's right arm (a prismatic torso, five revolute and two
//! continuous joints) and MBot.

mod common;

use common::{PR2_JOINTS, mbot, mbot_config_for, pr2, test_model};
use whole_body_servo::control::{ControlConfig, ControlError, ControlParams, Problem};
use whole_body_servo::model::Chain;

fn pr2_config(extra: &[&str]) -> ControlConfig {
    ControlConfig::from_yaml_str(&mbot_config_for(
        &test_model("pr2.urdf"),
        "base_footprint",
        "r_gripper_tool_frame",
        extra,
    ))
    .unwrap()
}

fn index(chain: &Chain, joint: &str) -> usize {
    chain.joint_index(joint).unwrap()
}

#[test]
fn config_mbot_yaml_copied_to_other_robots_loads_with_their_own_limits() {
    let chain = pr2();
    let cfg = pr2_config(&[]);
    let (p, warnings) = cfg.params_with_warnings(&chain).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert!(cfg.check(&chain).is_empty());
    let (_, loaded) = cfg.load_chain().unwrap();
    assert_eq!(loaded.dof(), 8);
    // Every per-joint value from PR2's URDF, in its joint's units.
    for (i, j) in chain.joints().iter().enumerate() {
        let v = j.velocity_limit().unwrap();
        assert_eq!(p.joint_velocity_max[i], v, "{}", j.name());
        assert_eq!(p.joint_velocity_min[i], -v, "{}", j.name());
        assert_eq!(p.joint_acceleration_limits[i], 2.0 * v, "{}", j.name());
        assert_eq!(p.velocity_weights[i], 0.0);
    }
    assert_eq!(p.joint_velocity_max[0], 0.013, "torso m/s");
    // The torso (prismatic, 0.31 m) gets the prismatic margin in metres, the revolute
    // joints MBot's 0.2 rad; continuous joints have no zones.
    let t = index(&chain, "torso_lift_joint");
    assert!((p.joint_repulsion_low[t] - 0.02).abs() < 1e-12);
    assert!((p.joint_repulsion_high[t] - (0.31 - 0.02)).abs() < 1e-12);
    let pan = index(&chain, "r_shoulder_pan_joint");
    assert!((p.joint_repulsion_low[pan] - (-2.2853981634 + 0.2)).abs() < 1e-12);
    let roll = index(&chain, "r_forearm_roll_joint");
    assert_eq!(p.joint_repulsion_low[roll], f64::NEG_INFINITY);
    assert_eq!(p.posture[roll], 0.0);
    // UR5 (6 revolute joints) too.
    let cfg = ControlConfig::from_yaml_str(&mbot_config_for(
        &test_model("ur5_robot.urdf"),
        "base_link",
        "tool0",
        &[],
    ))
    .unwrap();
    let (_, ur5) = cfg.load_chain().unwrap();
    let p = cfg.params(&ur5).unwrap();
    assert_eq!(p.joint_velocity_max, [3.15, 3.15, 3.15, 3.2, 3.2, 3.2]);
}

#[test]
fn values_by_joint_name_keep_the_other_joints_defaults() {
    let chain = pr2();
    let defaults = pr2_config(&[]).params(&chain).unwrap();
    let p = pr2_config(&[
        "joint_velocity_max: {torso_lift_joint: 0.01, r_wrist_roll_joint: 2.0}",
        "joint_velocity_min: {torso_lift_joint: -0.005}",
        "joint_acceleration_limits: {r_shoulder_pan_joint: 1.5, r_wrist_flex_joint: .inf}",
        "posture: {r_forearm_roll_joint: 0.5}",
        "velocity_weights: {torso_lift_joint: 0.01}",
        "joint_braking_margin: {torso_lift_joint: 0.001}",
        "joint_repulsion_high: {r_elbow_flex_joint: -0.3}",
    ])
    .params(&chain)
    .unwrap();
    let changed = |name: &str| index(&chain, name);
    for (i, name) in PR2_JOINTS.iter().enumerate() {
        let expect = |field: &[f64], default: &[f64], named: &[(&str, f64)]| {
            let want = named
                .iter()
                .find(|(n, _)| n == name)
                .map_or(default[i], |(_, v)| *v);
            assert_eq!(field[i], want, "{name}");
        };
        expect(
            &p.joint_velocity_max,
            &defaults.joint_velocity_max,
            &[("torso_lift_joint", 0.01), ("r_wrist_roll_joint", 2.0)],
        );
        expect(
            &p.joint_velocity_min,
            &defaults.joint_velocity_min,
            &[("torso_lift_joint", -0.005)],
        );
        expect(
            &p.joint_acceleration_limits,
            &defaults.joint_acceleration_limits,
            &[
                ("r_shoulder_pan_joint", 1.5),
                ("r_wrist_flex_joint", f64::INFINITY),
            ],
        );
        expect(
            &p.posture,
            &defaults.posture,
            &[("r_forearm_roll_joint", 0.5)],
        );
        expect(
            &p.velocity_weights,
            &defaults.velocity_weights,
            &[("torso_lift_joint", 0.01)],
        );
        expect(
            &p.joint_braking_margin,
            &defaults.joint_braking_margin,
            &[("torso_lift_joint", 0.001)],
        );
        expect(
            &p.joint_repulsion_high,
            &defaults.joint_repulsion_high,
            &[("r_elbow_flex_joint", -0.3)],
        );
    }
    assert_eq!(p.joint_repulsion_low, defaults.joint_repulsion_low);
    assert_eq!(changed("torso_lift_joint"), 0);
    // A list is in chain order, one value per joint.
    let p = pr2_config(&["joint_velocity_max: [0.01, 1, 1, 1, 1, 1, 1, 1]"])
        .params(&chain)
        .unwrap();
    assert_eq!(
        p.joint_velocity_max,
        [0.01, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    );
}

#[test]
fn an_unknown_joint_name_lists_the_chain_and_suggests_the_closest() {
    let chain = pr2();
    let e = pr2_config(&["joint_acceleration_limits: {r_wrist_rol_joint: 2.0}"])
        .params(&chain)
        .unwrap_err();
    assert!(matches!(e, ControlError::UnknownJoint { .. }), "{e:?}");
    let m = e.to_string();
    assert!(m.contains("joint_acceleration_limits"), "{m}");
    assert!(m.contains("did you mean 'r_wrist_roll_joint'"), "{m}");
    for joint in PR2_JOINTS {
        assert!(m.contains(joint), "{joint} missing from: {m}");
    }
    // A list of the wrong length names the joints it must follow.
    let m = pr2_config(&["joint_velocity_max: [1, 1, 1]"])
        .params(&chain)
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("joint_velocity_max") && m.contains("has 3 values, 8 are needed"),
        "{m}"
    );
    assert!(m.contains("torso_lift_joint, r_shoulder_pan_joint"), "{m}");
    // Not a number.
    let m = pr2_config(&["posture: {r_forearm_roll_joint: up}"])
        .params(&chain)
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("posture.r_forearm_roll_joint") && m.contains("not a number"),
        "{m}"
    );
}

#[test]
fn margins_are_in_each_joints_units_and_one_that_leaves_little_room_is_reported() {
    let chain = pr2();
    let t = index(&chain, "torso_lift_joint");
    // A larger revolute margin does not touch the torso.
    let p = pr2_config(&["joint_limit_margin: 0.3"])
        .params(&chain)
        .unwrap();
    assert!((p.joint_repulsion_low[t] - 0.02).abs() < 1e-12);
    // The prismatic margin alone: 0.1 m of the torso's 0.31 m leaves 0.11 m free.
    let cfg = pr2_config(&["prismatic_joint_limit_margin: 0.1"]);
    let (p, warnings) = cfg.params_with_warnings(&chain).unwrap();
    assert!((p.joint_repulsion_low[t] - 0.1).abs() < 1e-12);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    let w = warnings[0].to_string();
    assert!(
        w.contains("prismatic_joint_limit_margin") && w.contains("'torso_lift_joint'"),
        "{w}"
    );
    assert!(w.contains(" m ") && w.contains("prismatic"), "{w}");
    // The revolute default given to the torso by name: both zones start at its middle,
    // said as a warning (by params_with_warnings and by check), not capped silently.
    let cfg = pr2_config(&["joint_limit_margin: {torso_lift_joint: 0.2}"]);
    let (p, warnings) = cfg.params_with_warnings(&chain).unwrap();
    assert!((p.joint_repulsion_low[t] - 0.155).abs() < 1e-12);
    assert!((p.joint_repulsion_high[t] - 0.155).abs() < 1e-12);
    assert_eq!(warnings.len(), 1);
    assert!(
        warnings[0].to_string().contains("half or more"),
        "{:?}",
        warnings
    );
    let problems = cfg.check(&chain);
    assert!(
        matches!(problems.as_slice(), [Problem::Warning(w)] if w.parameter == "joint_limit_margin"),
        "{problems:?}"
    );
    // Explicit repulsion points replace the margin: no warning for that joint.
    let cfg = pr2_config(&[
        "joint_limit_margin: {torso_lift_joint: 0.2}",
        "joint_repulsion_low: {torso_lift_joint: 0.05}",
        "joint_repulsion_high: {torso_lift_joint: 0.26}",
    ]);
    let (p, warnings) = cfg.params_with_warnings(&chain).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(p.joint_repulsion_low[t], 0.05);
    // Bad margins are errors naming the key.
    for (line, key) in [
        ("joint_limit_margin: -0.1", "joint_limit_margin"),
        ("joint_limit_margin: [0.1, 0.2]", "joint_limit_margin"),
        (
            "joint_limit_margin: {torso_lift_joint: .nan}",
            "joint_limit_margin.torso_lift_joint",
        ),
        (
            "prismatic_joint_limit_margin: -1",
            "prismatic_joint_limit_margin",
        ),
        ("joint_braking_margin: 0.5", "joint_braking_margin"),
    ] {
        let m = pr2_config(&[line]).params(&chain).unwrap_err().to_string();
        assert!(m.contains(key), "{line}: {m}");
    }
}

#[test]
fn base_weights_have_their_own_key_and_the_old_list_form_still_loads() {
    let (chain, _) = mbot();
    let base = "mode: arm_base\nbase_kind: omnidirectional\n";
    let old = ControlParams::from_yaml_str(
        &format!("{base}velocity_weights: [0, 0, 0, 0, 0, 0, 0.5, 3.0e-4, 2.0e-4, 1.0e-3]"),
        &chain,
    )
    .unwrap();
    let new = ControlParams::from_yaml_str(
        &format!(
            "{base}velocity_weights: {{left_arm_joint6: 0.5}}\n\
             base_velocity_weights: [3.0e-4, 2.0e-4, 1.0e-3]"
        ),
        &chain,
    )
    .unwrap();
    assert_eq!(old, new);
    assert_eq!(new.velocity_weights, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5]);
    assert_eq!(new.base_velocity_weights, [3.0e-4, 2.0e-4, 1.0e-3]);
    let e = ControlParams::from_yaml_str(
        &format!(
            "{base}velocity_weights: [0, 0, 0, 0, 0, 0, 0, 1, 1, 1]\n\
             base_velocity_weights: [1, 1, 1]"
        ),
        &chain,
    )
    .unwrap_err();
    assert!(e.to_string().contains("base_velocity_weights"), "{e}");
    let e = ControlParams::from_yaml_str("base_velocity_weights: [1, -1, 1]", &chain).unwrap_err();
    assert!(e.to_string().contains("base_velocity_weights[1]"), "{e}");
}

#[test]
fn joint_limits_yaml_tightens_the_urdf_and_explicit_parameters_win() {
    let chain = pr2();
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("joint_limits.yaml"),
        "joint_limits:\n\
         \x20 r_shoulder_pan_joint: {has_velocity_limits: true, max_velocity: 1.0, \
         has_acceleration_limits: false, max_acceleration: 0}\n\
         \x20 r_forearm_roll_joint: {has_velocity_limits: true, max_velocity: 10.0}\n\
         \x20 r_elbow_flex_joint: {has_acceleration_limits: true, max_acceleration: 4.0}\n\
         \x20 r_wrist_flex_joint: {has_acceleration_limits: true, max_acceleration: 5.0, \
         has_position_limits: true, min_position: -1.5, max_position: 0.0}\n\
         \x20 l_shoulder_pan_joint: {has_velocity_limits: true, max_velocity: 0.1}\n\
         default_velocity_scaling_factor: 0.1\n",
    )
    .unwrap();
    let write = |name: &str, extra: &[&str]| {
        let path = dir.path().join(name);
        let text = mbot_config_for(
            &test_model("pr2.urdf"),
            "base_footprint",
            "r_gripper_tool_frame",
            extra,
        );
        std::fs::write(&path, text).unwrap();
        ControlConfig::from_yaml_file(&path).unwrap()
    };
    // The file is relative to the parameter file.
    let cfg = write("params.yaml", &["joint_limits_file: joint_limits.yaml"]);
    let (p, warnings) = cfg.params_with_warnings(&chain).unwrap();
    assert_eq!(
        p.joint_limits_file.as_deref(),
        Some(dir.path().join("joint_limits.yaml").as_path())
    );
    let pan = index(&chain, "r_shoulder_pan_joint");
    let roll = index(&chain, "r_forearm_roll_joint");
    let elbow = index(&chain, "r_elbow_flex_joint");
    let wrist = index(&chain, "r_wrist_flex_joint");
    // The tighter velocity limit wins: the file's for the shoulder, the URDF's for the roll.
    assert_eq!(p.joint_velocity_max[pan], 1.0);
    assert_eq!(p.joint_velocity_min[pan], -1.0);
    assert_eq!(p.joint_velocity_max[roll], 3.6);
    // Accelerations: the file's, else twice the velocity bound.
    assert_eq!(p.joint_acceleration_limits[pan], 2.0);
    assert_eq!(p.joint_acceleration_limits[elbow], 4.0);
    assert_eq!(p.joint_acceleration_limits[wrist], 5.0);
    assert_eq!(p.joint_acceleration_limits[roll], 7.2);
    // Position limits are the URDF's: the file's differing ones are reported.
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    let w = warnings[0].to_string();
    assert!(
        w.contains("joint_limits_file")
            && w.contains("r_wrist_flex_joint")
            && w.contains("not applied"),
        "{w}"
    );
    // An explicit parameter wins over the file.
    let cfg = write(
        "explicit.yaml",
        &[
            "joint_limits_file: joint_limits.yaml",
            "joint_acceleration_limits: {r_elbow_flex_joint: 1.0}",
            "joint_velocity_max: {r_shoulder_pan_joint: 2.0}",
        ],
    );
    let p = cfg.params(&chain).unwrap();
    assert_eq!(p.joint_acceleration_limits[elbow], 1.0);
    assert_eq!(p.joint_velocity_max[pan], 2.0);
    assert_eq!(p.joint_velocity_min[pan], -1.0);
    // A missing or malformed file is an error naming the key and the file.
    let cfg = write("missing.yaml", &["joint_limits_file: nowhere.yaml"]);
    let m = cfg.params(&chain).unwrap_err().to_string();
    assert!(
        m.contains("joint_limits_file") && m.contains("nowhere.yaml"),
        "{m}"
    );
    std::fs::write(
        dir.path().join("bad_limits.yaml"),
        "joint_limits:\n  r_shoulder_pan_joint: {has_velocity_limits: true, max_velocity: -1}\n",
    )
    .unwrap();
    let cfg = write("bad.yaml", &["joint_limits_file: bad_limits.yaml"]);
    let m = cfg.params(&chain).unwrap_err().to_string();
    assert!(
        m.contains("bad_limits.yaml")
            && m.contains("r_shoulder_pan_joint")
            && m.contains("max_velocity"),
        "{m}"
    );
}

#[test]
fn check_lists_every_problem_of_a_file_at_once() {
    let chain = pr2();
    let text = mbot_config_for(
        &test_model("pr2.urdf"),
        "base_footprint",
        "r_gripper_tool_frame",
        &[
            "joint_limit_lamda: 1.0e-4",
            "rate: fast",
            "joint_velocity_max: [1, 1]",
            "joint_acceleration_limits: {r_elbow_flx_joint: 2.0}",
            "damping: -1",
            "posture_weight: -1",
            "prismatic_joint_limit_margin: 0.2",
        ],
    );
    // from_yaml_str refuses the first key-level problem ...
    let e = ControlConfig::from_yaml_str(&text).unwrap_err();
    assert!(e.to_string().contains("joint_limit_lamda"), "{e}");
    // ... read_yaml_str keeps them for check, which lists every one.
    let cfg = ControlConfig::read_yaml_str(&text).unwrap();
    let problems = cfg.check(&chain);
    let errors: Vec<String> = problems
        .iter()
        .filter(|p| p.is_error())
        .map(ToString::to_string)
        .collect();
    for key in [
        "joint_limit_lamda",
        "rate",
        "joint_velocity_max",
        "r_elbow_flx_joint",
        "damping",
        "posture_weight",
    ] {
        assert!(
            errors.iter().any(|e| e.contains(key)),
            "{key} missing from {errors:#?}"
        );
    }
    assert!(
        problems
            .iter()
            .any(|p| !p.is_error() && p.to_string().contains("torso_lift_joint")),
        "{problems:#?}"
    );
    let parameters: Vec<&str> = problems
        .iter()
        .filter_map(|p| match p {
            Problem::Error(e) => e.parameter(),
            Problem::Warning(w) => Some(w.parameter.as_str()),
        })
        .collect();
    assert!(
        parameters.contains(&"joint_acceleration_limits"),
        "{parameters:?}"
    );
    // params() gives the first of them.
    let first = cfg.params(&chain).unwrap_err().to_string();
    assert!(first.contains("joint_limit_lamda"), "{first}");
}

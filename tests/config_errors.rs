//! Bad configuration gets an error naming the parameter, and for a name the closest
//! known one and every name it could have been: unknown links (`ee_frame`, `tip_link`,
//! `gaze_camera_frame`), unknown joints (`head_joints`), a missing configuration (the
//! robot config file named), and a base the controller cannot drive (a `base_kind` that
//! contradicts the robot config's `base`, a base without velocity bounds).

mod common;

use common::{mbot, mbot_config_for, test_model};
use whole_body_servo::control::{ControlConfig, ControlError, ControlParams};
use whole_body_servo::model::{ModelError, RobotConfig, RobotModel};
use whole_body_servo::servo::{NodeCore, NodeSettings, Stamp};
use whole_body_servo::sim::experiment::ExperimentSetup;

const MBOT_ROBOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml");
const MBOT_URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.urdf");

#[test]
fn an_unknown_link_names_the_parameter_every_link_and_the_closest() {
    // PR2 has 88 links: all listed, none cut off.
    let model = RobotModel::from_urdf_file(test_model("pr2.urdf")).unwrap();
    let cfg = ControlConfig::from_yaml_str(&mbot_config_for(
        &test_model("pr2.urdf"),
        "base_footprint",
        "r_gripper_tool_frme",
        &[],
    ))
    .unwrap();
    let e = cfg.load_chain().unwrap_err();
    let m = e.to_string();
    assert!(
        m.starts_with("ee_frame: unknown link 'r_gripper_tool_frme'"),
        "{m}"
    );
    assert!(m.contains("did you mean 'r_gripper_tool_frame'"), "{m}");
    assert!(
        m.contains(&format!("the model has {} links", model.link_names().len())),
        "{m}"
    );
    for link in model.link_names() {
        assert!(m.contains(link.as_str()), "{link} missing");
    }
    assert!(model.link_names().len() > 60);
    // The same through the node's path (`chain_in`) and the robot config's (`tip_link`).
    let m = cfg.chain_in(&model).unwrap_err().to_string();
    assert!(
        m.contains("ee_frame") && m.contains("r_gripper_tool_frame"),
        "{m}"
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("pr2.yaml");
    std::fs::write(
        &path,
        format!(
            "robot: pr2\nurdf: {}\nbase_link: base_footprnt\ntip_link: r_gripper_tool_frame\n",
            test_model("pr2.urdf")
        ),
    )
    .unwrap();
    let e = RobotConfig::from_file(&path)
        .unwrap()
        .load_chain()
        .unwrap_err();
    assert!(matches!(e, ModelError::UnknownLink { .. }), "{e:?}");
    let m = e.to_string();
    assert!(
        m.starts_with("base_link: unknown link 'base_footprnt' (did you mean 'base_footprint'?)"),
        "{m}"
    );
    // A tip not below the root names both settings and the path above the tip.
    let m = model
        .chain_named(
            "r_gripper_tool_frame",
            "base_footprint",
            ["base_frame", "ee_frame"],
        )
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("ee_frame: link 'base_footprint' is not below base_frame link"),
        "{m}"
    );
}

#[test]
fn a_missing_configuration_names_the_robot_config_file() {
    let (chain, cfg) = mbot();
    let e = cfg.configuration("pregasp", &chain).unwrap_err();
    let m = e.to_string();
    assert!(m.contains("robots/mbot.yaml"), "{m}");
    assert!(!m.contains("mbot.urdf"), "{m}");
    assert!(m.contains("did you mean 'pregrasp'"), "{m}");
    assert!(m.contains("candle"), "{m}");
    assert_eq!(cfg.path(), Some(std::path::Path::new(MBOT_ROBOT)));
}

/// `robots/mbot.yaml` with its `base` replaced, in `dir`.
fn mbot_robot_with_base(dir: &tempfile::TempDir, base: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(MBOT_ROBOT)
        .unwrap()
        .replace("urdf: mbot.urdf", &format!("urdf: {MBOT_URDF}"))
        .replace("base: omnidirectional", &format!("base: {base}"));
    let path = dir.path().join(format!("mbot_{base}.yaml"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_base_kind_that_contradicts_the_robot_config_is_an_error_where_both_are_loaded() {
    let dir = tempfile::tempdir().unwrap();
    let control = concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml");
    // The experiments: robots/*.yaml and config/*.yaml together.
    let differential = mbot_robot_with_base(&dir, "differential");
    let e = ExperimentSetup::load(&differential, control).unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("base_kind") && m.contains("omnidirectional") && m.contains("differential"),
        "{m}"
    );
    assert!(m.contains(&differential.display().to_string()), "{m}");
    let none = mbot_robot_with_base(&dir, "none");
    let m = ExperimentSetup::load(&none, control)
        .unwrap_err()
        .to_string();
    assert!(m.contains("'mode'") && m.contains("base: none"), "{m}");
    assert!(ExperimentSetup::load(MBOT_ROBOT, control).is_ok());
    // The node: ~robot_config beside the controller's parameters.
    let model = RobotModel::from_urdf_file(MBOT_URDF).unwrap();
    let (chain, _) = mbot();
    let params = ControlParams::from_yaml_file(control, &chain).unwrap();
    let settings = |robot: &std::path::Path| NodeSettings {
        robot_config: Some(robot.display().to_string()),
        ..NodeSettings::default()
    };
    let now = Stamp::from_secs_f64(1.0).unwrap();
    let e = NodeCore::with_robot_model(
        &model,
        chain.clone(),
        params.clone(),
        settings(&differential),
        now,
    )
    .unwrap_err();
    assert!(
        matches!(e, ControlError::RobotConfigConflict { ref name, .. } if name == "base_kind"),
        "{e}"
    );
    // Arm mode drives no base: any robot base goes.
    let mut arm = params.clone();
    arm.mode = whole_body_servo::control::Mode::Arm;
    NodeCore::with_robot_model(&model, chain.clone(), arm, settings(&differential), now).unwrap();
    NodeCore::with_robot_model(
        &model,
        chain,
        params,
        settings(std::path::Path::new(MBOT_ROBOT)),
        now,
    )
    .unwrap();
}

#[test]
fn a_base_that_cannot_move_is_an_error_naming_the_parameter() {
    let (chain, _) = mbot();
    for (text, key) in [
        ("mode: arm_base\nbase_kind: none", "base_kind"),
        (
            "mode: arm_base\nbase_velocity_min: [0, -1, -1]\nbase_velocity_max: [0, 1, 1]",
            "base_velocity_min/max[0]",
        ),
        (
            "mode: arm_base\nbase_kind: differential\nbase_velocity_min: [-1, 0, 0]\nbase_velocity_max: [1, 0, 0]",
            "base_velocity_min/max[2]",
        ),
    ] {
        let m = ControlParams::from_yaml_str(text, &chain)
            .unwrap_err()
            .to_string();
        assert!(m.contains(key), "{text}: {m}");
    }
    // A differential base has no ḃy: its bounds may be zero; in arm mode no base moves.
    ControlParams::from_yaml_str(
        "mode: arm_base\nbase_kind: differential\nbase_velocity_min: [-1, 0, -1]\nbase_velocity_max: [1, 0, 1]",
        &chain,
    )
    .unwrap();
    ControlParams::from_yaml_str(
        "mode: arm\nbase_velocity_min: [0, 0, 0]\nbase_velocity_max: [0, 0, 0]",
        &chain,
    )
    .unwrap();
}

#[test]
fn an_unknown_head_joint_names_head_joints_and_the_closest() {
    let model = RobotModel::from_urdf_file(MBOT_URDF).unwrap();
    let (chain, _) = mbot();
    let params = ControlParams::from_yaml_str("mode: arm", &chain).unwrap();
    let yaml: serde_norway::Value =
        serde_norway::from_str("{gaze_enabled: true, head_joints: [head_pan_jont]}").unwrap();
    let (settings, _) = NodeSettings::from_private_params(&yaml).unwrap();
    let e = NodeCore::with_robot_model(
        &model,
        chain.clone(),
        params.clone(),
        settings,
        Stamp::from_secs_f64(1.0).unwrap(),
    )
    .unwrap_err();
    let m = e.to_string();
    assert!(m.contains("head_joints"), "{m}");
    assert!(m.contains("did you mean 'head_pan_joint'"), "{m}");
    // An unknown camera frame: the model's closest link.
    let yaml: serde_norway::Value =
        serde_norway::from_str("{gaze_enabled: true, gaze_camera_frame: head_camera_optcal_frame}")
            .unwrap();
    let (settings, _) = NodeSettings::from_private_params(&yaml).unwrap();
    let m = NodeCore::with_robot_model(
        &model,
        chain,
        params,
        settings,
        Stamp::from_secs_f64(1.0).unwrap(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        m.contains("gaze_camera_frame") && m.contains("did you mean 'head_camera_optical_frame'"),
        "{m}"
    );
}

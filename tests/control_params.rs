//! Parameter files: config/mbot.yaml holds the defaults; bad values and typos are clear errors.
#![allow(clippy::needless_range_loop)] // index loops over joints read like the maths

mod common;
use common::*;
use whole_body_servo::control::{
    ControlConfig, ControlError, ControlParams, Mode, OTHER_LAYER_KEYS,
};
use whole_body_servo::model::BaseKind;

const MBOT_YAML: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/config/mbot.yaml");

#[test]
fn mbot_yaml_equals_the_documented_defaults() {
    let (chain, _) = mbot();
    let cfg = ControlConfig::from_yaml_file(MBOT_YAML).unwrap();
    let p = cfg.params(&chain).unwrap();
    let mut d = ControlParams::default_for(&chain, Mode::ArmBase, BaseKind::Omnidirectional);
    d.urdf_file = p.urdf_file.clone();
    assert_eq!(p, d);
    // urdf_file is resolved against the config file's folder and loads.
    assert!(
        cfg.urdf_file()
            .unwrap()
            .ends_with("config/../robots/mbot.urdf")
    );
    let (_, chain2) = cfg.load_chain().unwrap();
    assert_eq!(chain2.dof(), 7);
    assert_eq!(p.dt(), 0.05);
}

fn err(text: &str) -> ControlError {
    let (chain, _) = mbot();
    ControlParams::from_yaml_str(text, &chain).expect_err(text)
}

#[test]
fn invalid_values_are_named_errors() {
    for (text, key) in [
        ("rate: 0", "rate"),
        ("rate: -20", "rate"),
        ("rate: .nan", "rate"),
        ("damping: .nan", "damping"),
        ("joint_limit_lambda: -1", "joint_limit_lambda"),
        ("velocity_weights: [1, 2, 3]", "velocity_weights"),
        ("joint_velocity_max: [1, 1, 1]", "joint_velocity_max"),
        (
            "joint_velocity_min: [-1, -1, -1, -1, -1, -1, 2]\njoint_velocity_max: [1, 1, 1, 1, 1, 1, 1]",
            "joint_velocity_min/max[6]",
        ),
        (
            "base_velocity_min: [1, -1, -1]\nbase_velocity_max: [0.5, 1, 1]",
            "base_velocity_min/max[0]",
        ),
        (
            "joint_repulsion_low: [-9, 0, 0, 0, 0, 0, 0]",
            "joint_repulsion_low[0]",
        ),
        (
            "joint_repulsion_high: [0, 0, 0, 0, 0, 0, 5]",
            "joint_repulsion_high[6]",
        ),
        ("joint_limit_margin: -0.1", "joint_limit_margin"),
        ("mode: arm_base\nbase_kind: none", "base_kind"),
        ("position_tolerance: 0", "position_tolerance"),
        ("solver_max_iter: 0", "solver_max_iter"),
        ("ik_partial_gain: 1.0", "ik_partial_gain"),
        ("ik_partial_gain: -0.1", "ik_partial_gain"),
        ("ik_partial_gain: .nan", "ik_partial_gain"),
    ] {
        let e = err(text);
        let msg = e.to_string();
        assert!(msg.contains(key), "{text}: {msg}");
    }
}

#[test]
fn typos_are_rejected_other_layer_keys_accepted() {
    let e = err("joint_limit_lamda: 1e-4");
    assert!(matches!(e, ControlError::UnknownKey { .. }));
    assert!(
        e.to_string().contains("did you mean 'joint_limit_lambda'"),
        "{e}"
    );
    let e = err("rate: fast");
    assert!(matches!(e, ControlError::Yaml { .. }), "{e}");
    let e = err("- 1\n- 2");
    assert!(matches!(e, ControlError::Yaml { .. }), "{e}");
    let mut text = String::from("rate: 30\n");
    for k in OTHER_LAYER_KEYS {
        text.push_str(&format!("{k}: 1\n"));
    }
    let (chain, _) = mbot();
    let p = ControlParams::from_yaml_str(&text, &chain).unwrap();
    assert_eq!(p.rate, 30.0);
    // velocity_weights holds the joints' weights in either mode; the base's keep theirs.
    for mode in ["arm", "arm_base"] {
        let p = ControlParams::from_yaml_str(
            &format!("mode: {mode}\nvelocity_weights: [1, 2, 3, 4, 5, 6, 7]"),
            &chain,
        )
        .unwrap();
        assert_eq!(p.velocity_weights, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(p.base_velocity_weights, ControlParams::DEFAULT_BASE_WEIGHTS);
    }
    let e = err("velocity_weights: [1, 2, 3, 4, 5, 6, 7, 8]");
    assert!(e.to_string().contains("or 10 with the base's"), "{e}");
    // A missing file names the file.
    let e = ControlConfig::from_yaml_file("/nonexistent/x.yaml").unwrap_err();
    assert!(e.to_string().contains("/nonexistent/x.yaml"));
}

#[test]
fn margin_moves_the_repulsion_points() {
    let (chain, _) = mbot();
    let p = ControlParams::from_yaml_str("joint_limit_margin: 0.3", &chain).unwrap();
    let l = chain.position_limits();
    for i in 0..7 {
        assert!((p.joint_repulsion_low[i] - (l[i].lower + 0.3)).abs() < 1e-12);
        assert!((p.joint_repulsion_high[i] - (l[i].upper - 0.3)).abs() < 1e-12);
    }
}

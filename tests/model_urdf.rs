//! URDF → chain: joint types, defaults, limits, and every error a user can hit.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use whole_body_servo::model::{
    JointKind, LimitRegion, ModelError, RobotConfig, RobotModel, SAMPLE_BOUND,
    fill_random_configuration,
};

const MBOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.urdf");

fn robot(joints: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="t">
  <link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  {joints}
</robot>"#
    )
}

fn err(text: &str, root: &str, tip: &str) -> ModelError {
    match RobotModel::from_urdf_str(text).and_then(|m| m.chain(root, tip)) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e,
    }
}

#[test]
fn mbot_chains_have_the_documented_joints_and_limits() {
    let model = RobotModel::from_urdf_file(MBOT).unwrap();
    let chain = model
        .chain("base_link", "left_arm_virtual_endeffector")
        .unwrap();
    let names: Vec<_> = chain.joint_names().collect();
    assert_eq!(
        names,
        (0..7)
            .map(|i| format!("left_arm_joint{i}"))
            .collect::<Vec<_>>()
    );
    // 7 movable + mount + end-effector fixed joints.
    assert_eq!(chain.segment_count(), 9);
    let l = chain.joints()[6].position_limits().unwrap();
    assert_eq!((l.lower, l.upper), (-2.5279, 2.5355));
    assert!(
        chain
            .joints()
            .iter()
            .all(|j| j.velocity_limit() == Some(1.0))
    );
    assert!(
        chain
            .joints()
            .iter()
            .all(|j| j.kind() == JointKind::Revolute)
    );
    // The transmission's <joint> reference is not a second definition of joint0.
    let head = model
        .chain("base_link", "head_camera_optical_frame")
        .unwrap();
    assert_eq!(head.joint_names().collect::<Vec<_>>(), ["head_pan_joint"]);
}

#[test]
fn defaults_are_the_urdf_ones() {
    // No origin → identity; no axis → x; continuous needs no limit.
    let text = robot(
        r#"<joint name="j1" type="continuous"><parent link="a"/><child link="b"/></joint>
           <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/>
             <origin xyz="0 0 1"/><axis xyz="0 0 2e0"/>
             <limit lower="-0.1" upper="0.2" velocity="0.5" effort="1"/></joint>"#,
    );
    // An axis of norm 2 is rejected...
    assert!(matches!(
        err(&text, "a", "c"),
        ModelError::InvalidAxis { .. }
    ));
    // ...one within rounding of 1 is normalised.
    let text = text.replace("0 0 2e0", "0 0.70711 0.70711");
    let chain = RobotModel::from_urdf_str(&text)
        .unwrap()
        .chain("a", "c")
        .unwrap();
    let j = &chain.joints()[0];
    assert_eq!(j.kind(), JointKind::Continuous);
    assert_eq!(j.axis().into_inner(), nalgebra::Vector3::x());
    assert!(j.position_limits().is_none());
    assert_eq!(*j.placement(), nalgebra::IsometryMatrix3::identity());
    let p = &chain.joints()[1];
    assert_eq!(p.kind(), JointKind::Prismatic);
    assert!((p.axis().norm() - 1.0).abs() < 1e-15);
    assert_eq!(p.velocity_limit(), Some(0.5));
    let l = p.position_limits().unwrap();
    assert_eq!((l.lower, l.upper), (-0.1, 0.2));
}

#[test]
fn a_sub_chain_can_start_below_the_urdf_root() {
    let model = RobotModel::from_urdf_file(MBOT).unwrap();
    let chain = model
        .chain("left_arm_shoulder_pitch", "left_arm_wrist_pitch")
        .unwrap();
    assert_eq!(chain.dof(), 4);
    assert_eq!(chain.joint_names().next(), Some("left_arm_joint2"));
    // Root == tip is an empty chain, not an error.
    assert_eq!(model.chain("base_link", "base_link").unwrap().dof(), 0);
}

#[test]
fn errors_name_what_is_wrong() {
    let model = RobotModel::from_urdf_file(MBOT).unwrap();
    let e = model.chain("base_link", "no_such_link").unwrap_err();
    assert!(matches!(&e, ModelError::UnknownLink { link, .. } if link == "no_such_link"));
    assert!(e.to_string().contains("no_such_link") && e.to_string().contains("base_link"));

    let e = model
        .chain("left_arm_virtual_endeffector", "base_link")
        .unwrap_err();
    assert!(matches!(e, ModelError::TipNotBelowRoot { .. }), "{e}");
    let e = model.chain("head_link", "left_arm_wrist_roll").unwrap_err();
    assert!(e.to_string().contains("not below"), "{e}");

    let e = RobotModel::from_urdf_file("/nonexistent/robot.urdf").unwrap_err();
    assert!(
        matches!(e, ModelError::Io { .. }) && e.to_string().contains("/nonexistent/robot.urdf")
    );

    for bad in [
        "<robot name='x'><link name='a'>",
        "not xml at all",
        "<robt/>",
        "",
    ] {
        assert!(
            matches!(
                RobotModel::from_urdf_str(bad),
                Err(ModelError::Malformed(_))
            ),
            "{bad:?}"
        );
    }
}

#[test]
fn joints_the_chain_cannot_use_are_rejected() {
    let revolute_without_limit = robot(
        r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint>"#,
    );
    let e = err(&revolute_without_limit, "a", "b");
    assert!(
        matches!(&e, ModelError::MissingLimit { joint, .. } if joint == "j"),
        "{e}"
    );

    let prismatic_without_limit =
        robot(r#"<joint name="p" type="prismatic"><parent link="a"/><child link="b"/></joint>"#);
    assert!(matches!(
        err(&prismatic_without_limit, "a", "b"),
        ModelError::MissingLimit { .. }
    ));

    let zero_axis = robot(
        r#"<joint name="z" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/></joint>"#,
    );
    let e = err(&zero_axis, "a", "b");
    assert!(
        matches!(&e, ModelError::InvalidAxis { joint, .. } if joint == "z"),
        "{e}"
    );

    let nan_axis = zero_axis.replace("0 0 0", "nan 0 1");
    assert!(matches!(
        err(&nan_axis, "a", "b"),
        ModelError::InvalidAxis { .. } | ModelError::Malformed(_)
    ));

    let reversed = robot(
        r#"<joint name="r" type="revolute"><parent link="a"/><child link="b"/>
           <limit lower="1" upper="-1" velocity="1" effort="1"/></joint>"#,
    );
    assert!(matches!(
        err(&reversed, "a", "b"),
        ModelError::InvalidLimit { .. }
    ));

    let floating =
        robot(r#"<joint name="f" type="floating"><parent link="a"/><child link="b"/></joint>"#);
    assert!(matches!(
        err(&floating, "a", "b"),
        ModelError::UnsupportedJoint { .. }
    ));

    let dangling =
        robot(r#"<joint name="d" type="fixed"><parent link="a"/><child link="zz"/></joint>"#);
    assert!(matches!(
        RobotModel::from_urdf_str(&dangling),
        Err(ModelError::DanglingJoint { .. })
    ));

    let two_parents = robot(
        r#"<joint name="j1" type="fixed"><parent link="a"/><child link="c"/></joint>
           <joint name="j2" type="fixed"><parent link="b"/><child link="c"/></joint>"#,
    );
    assert!(matches!(
        RobotModel::from_urdf_str(&two_parents),
        Err(ModelError::TwoParents { .. })
    ));

    // A joint elsewhere in the tree that the chain does not cross is not checked.
    let unrelated = robot(
        r#"<joint name="ok" type="fixed"><parent link="a"/><child link="b"/></joint>
           <joint name="bad" type="revolute"><parent link="a"/><child link="c"/></joint>"#,
    );
    assert_eq!(
        RobotModel::from_urdf_str(&unrelated)
            .unwrap()
            .chain("a", "b")
            .unwrap()
            .dof(),
        0
    );
}

#[test]
fn robot_config_gives_named_configurations_in_chain_order() {
    let cfg =
        RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
    let (_, chain) = cfg.load_chain().unwrap();
    for name in ["candle", "pregrasp"] {
        let q = cfg.configuration(name, &chain).unwrap();
        assert_eq!(q.len(), 7);
    }
    assert!(
        cfg.configuration("nope", &chain)
            .unwrap_err()
            .to_string()
            .contains("candle")
    );

    let mut broken = cfg.clone();
    broken
        .configurations
        .get_mut("candle")
        .unwrap()
        .remove("left_arm_joint3");
    let e = broken.configuration("candle", &chain).unwrap_err();
    assert!(e.to_string().contains("left_arm_joint3"), "{e}");

    let mut outside = cfg.clone();
    outside
        .configurations
        .get_mut("candle")
        .unwrap()
        .insert("left_arm_joint1".into(), 3.0);
    let e = outside.configuration("candle", &chain).unwrap_err();
    assert!(e.to_string().contains("outside"), "{e}");
}

#[test]
fn infinite_limits_are_rejected_naming_the_joint() {
    // Regression: urdf-rs reads `lower="-inf"`; random configurations then panicked
    // (`random_range` of an infinite range), e.g. in `parity`.
    let revolute = robot(
        r#"<joint name="r" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
           <limit lower="-inf" upper="1" velocity="1" effort="1"/></joint>"#,
    );
    let e = err(&revolute, "a", "b");
    assert!(
        matches!(&e, ModelError::InvalidLimit { joint, .. } if joint == "r"),
        "{e}"
    );
    let text = e.to_string();
    assert!(
        text.contains("lower -inf")
            && text.contains("must be finite")
            && text.contains("continuous"),
        "{text}"
    );
    let prismatic = robot(
        r#"<joint name="p" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="1 0 0"/>
           <limit lower="0" upper="inf" velocity="1" effort="1"/></joint>"#,
    );
    let e = err(&prismatic, "a", "b");
    assert!(
        e.to_string().contains("joint 'p'") && e.to_string().contains("upper inf"),
        "{e}"
    );
}

#[test]
fn huge_finite_limits_give_finite_random_configurations() {
    // Regression: `±1e308` is finite, but the range's width overflows to infinity and
    // `random_range` panicked; such limits are sampled as `±SAMPLE_BOUND`.
    let text = robot(
        r#"<joint name="r" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
           <limit lower="-1e308" upper="1e308" velocity="1" effort="1"/></joint>
           <joint name="p" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="1 0 0"/>
           <limit lower="-1.7976931348623157e308" upper="-1e300" velocity="1" effort="1"/></joint>
           <joint name="c" type="continuous"><parent link="c"/><child link="d"/><axis xyz="0 1 0"/></joint>"#,
    );
    let chain = RobotModel::from_urdf_str(&text)
        .unwrap()
        .chain("a", "d")
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut q = [0.0; 3];
    for region in [LimitRegion::Inside, LimitRegion::Outside] {
        for _ in 0..1000 {
            fill_random_configuration(&chain, region, &mut rng, &mut q);
            assert!(
                q.iter()
                    .all(|v| v.is_finite() && v.abs() <= 2.0 * SAMPLE_BOUND),
                "{region:?} {q:?}"
            );
            if region == LimitRegion::Inside {
                assert!(q[1] == -SAMPLE_BOUND, "{q:?}");
            }
        }
    }
}

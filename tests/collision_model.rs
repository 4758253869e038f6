//! Collision geometry from the URDF and the robot config: shapes, where each body
//! is carried, mesh replacement, errors naming what is wrong, self-collision pairs,
//! SRDF disables, obstacle specs, and MBot's primitives.

mod collision_support;

use std::collections::BTreeMap;

use collision_support::{mbot, message, rig, rig_collision, rig_urdf};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3};
use whole_body_servo::kinematics::{
    ChainWorkspace, CollisionWorkspace, compute_forward_kinematics,
};
use whole_body_servo::model::{
    Attachment, BaseKind, CollisionModel, CollisionOptions, CollisionReplacement, CollisionShape,
    ModelError, ObstacleSpec, PoseSpec, RobotModel, ShapeKind,
};

fn body<'a>(model: &'a CollisionModel, link: &str) -> &'a whole_body_servo::model::CollisionBody {
    model
        .bodies()
        .iter()
        .find(|b| b.link() == link)
        .unwrap_or_else(|| panic!("no body on {link}"))
}

fn close(a: &IsometryMatrix3<f64>, b: &IsometryMatrix3<f64>) -> bool {
    (a.translation.vector - b.translation.vector).norm() < 1e-12
        && (a.rotation.matrix() - b.rotation.matrix()).norm() < 1e-12
}

fn pair_names(model: &CollisionModel) -> Vec<(String, String)> {
    model
        .self_collision_pairs()
        .iter()
        .map(|&[a, b]| {
            (
                model.bodies()[a].link().to_owned(),
                model.bodies()[b].link().to_owned(),
            )
        })
        .collect()
}

#[test]
fn every_primitive_is_read_with_its_origin_and_attachment() {
    let collision = rig_collision(&CollisionOptions::default()).unwrap();
    let links: Vec<_> = collision.bodies().iter().map(|b| b.link()).collect();
    // Every link has one body, in URDF order (the camera's is its mesh's hull).
    assert_eq!(
        links,
        [
            "world",
            "base",
            "lift_link",
            "lift_cover",
            "upper",
            "fore",
            "tool",
            "sensor",
            "camera"
        ]
    );
    let t = |x, y, z| IsometryMatrix3::from_parts(Translation3::new(x, y, z), Default::default());

    // Above the chain root: fixed to it through the inverse of world_joint.
    let world = body(&collision, "world");
    assert_eq!(world.attachment(), Attachment::Root);
    assert_eq!(
        world.shape().clone(),
        CollisionShape::Box {
            size: [1.0, 1.0, 0.1]
        }
    );
    assert!(close(world.placement(), &t(0.0, 0.0, -0.5)));

    let base = body(&collision, "base");
    assert_eq!(base.attachment(), Attachment::Root);
    assert_eq!(
        base.shape().clone(),
        CollisionShape::Cylinder {
            radius: 0.2,
            length: 0.2
        }
    );
    assert!(close(base.placement(), &t(0.0, 0.0, 0.1)));

    // The child of chain joint k, and the links fixed to it, ride on segment k.
    assert_eq!(
        body(&collision, "lift_link").attachment(),
        Attachment::Segment(0)
    );
    assert_eq!(
        body(&collision, "lift_link").shape().clone(),
        CollisionShape::Sphere { radius: 0.05 }
    );
    let cover = body(&collision, "lift_cover");
    assert_eq!(cover.attachment(), Attachment::Segment(0));
    assert!(close(cover.placement(), &t(0.1, 0.0, 0.0)));
    assert_eq!(
        body(&collision, "upper").attachment(),
        Attachment::Segment(1)
    );
    let fore = body(&collision, "fore");
    assert_eq!(fore.attachment(), Attachment::Segment(2));
    let rpy = Rotation3::from_euler_angles(0.0, 0.0, 0.3);
    assert!(close(
        fore.placement(),
        &IsometryMatrix3::from_parts(Translation3::new(0.0, 0.0, 0.15), rpy)
    ));
    // Below the tip's parent through a fixed joint: the last segment.
    let tool = body(&collision, "tool");
    assert_eq!(tool.attachment(), Attachment::Segment(2));
    assert!(close(tool.placement(), &t(0.0, 0.0, 0.3)));

    // Below a joint that is not in the chain: on the root, moved by that passive
    // joint (its placement is the one at 0).
    let sensor = body(&collision, "sensor");
    assert_eq!(sensor.attachment(), Attachment::Root);
    assert!(sensor.below_passive_joint());
    assert!(close(sensor.placement(), &t(0.2, 0.0, 0.2)));
    let passive: Vec<_> = collision
        .passive_joints()
        .iter()
        .map(|j| j.name())
        .collect();
    assert_eq!(passive, ["sensor_pan"]);
    assert!(
        collision.warnings().is_empty(),
        "{:?}",
        collision.warnings()
    );
    let camera = body(&collision, "camera");
    assert_eq!(camera.attachment(), Attachment::Segment(2));
    assert!(matches!(camera.shape(), CollisionShape::ConvexMesh(_)));
    assert!(close(camera.placement(), &t(0.03, 0.0, 0.2)));
}

#[test]
fn a_missing_mesh_is_an_error_or_with_the_flag_a_warning_naming_its_link() {
    let missing =
        r#"<collision><geometry><mesh filename="meshes/nowhere.stl"/></geometry></collision>"#;
    let mut model = RobotModel::from_urdf_str(&rig_urdf(missing)).unwrap();
    model.set_source_dir(Some("/robots/rig".into()));
    let chain = model.chain("base", "tool").unwrap();
    let err = CollisionModel::new(&model, &chain, &CollisionOptions::default()).unwrap_err();
    assert!(matches!(&err, ModelError::Mesh { link, uri, .. }
        if link == "camera" && uri == "meshes/nowhere.stl"));
    let msg = err.to_string();
    // The resolved path (relative to the URDF's folder) and the ways out.
    assert!(msg.contains("/robots/rig/meshes/nowhere.stl"), "{msg}");
    assert!(msg.contains("collision_skip_missing_meshes"), "{msg}");
    assert!(msg.contains("collision_replacements"), "{msg}");

    let options = CollisionOptions {
        skip_missing_meshes: true,
        ..Default::default()
    };
    let collision = CollisionModel::new(&model, &chain, &options).unwrap();
    assert!(collision.bodies().iter().all(|b| b.link() != "camera"));
    assert_eq!(collision.summary().skipped_links, ["camera"]);
    let warning = collision
        .warnings()
        .iter()
        .find(|w| w.contains("mesh"))
        .expect("a warning about the mesh");
    assert!(warning.contains("link 'camera'"), "{warning}");
    assert!(warning.contains("meshes/nowhere.stl"), "{warning}");
}

fn camera_replacement(shape: ShapeKind, size: Vec<f64>) -> CollisionOptions {
    CollisionOptions {
        replacements: BTreeMap::from([(
            "camera".to_owned(),
            CollisionReplacement {
                shape,
                size,
                origin: PoseSpec {
                    xyz: [0.0, 0.01, 0.02],
                    rpy: [0.0, 0.0, 0.0],
                },
            },
        )]),
        ..Default::default()
    }
}

fn sphere(radius: f64) -> CollisionReplacement {
    CollisionReplacement {
        shape: ShapeKind::Sphere,
        size: vec![radius],
        origin: PoseSpec::default(),
    }
}

#[test]
fn a_mesh_is_replaced_by_the_configured_primitive_in_the_link_frame() {
    let options = camera_replacement(ShapeKind::Box, vec![0.02, 0.08, 0.03]);
    let collision = rig_collision(&options).unwrap();
    let camera = body(&collision, "camera");
    assert_eq!(
        camera.shape().clone(),
        CollisionShape::Box {
            size: [0.02, 0.08, 0.03]
        }
    );
    assert_eq!(camera.attachment(), Attachment::Segment(2));
    // fore_T_camera (0.03, 0, 0.2), then the replacement's origin in the camera frame.
    let expected =
        IsometryMatrix3::from_parts(Translation3::new(0.03, 0.01, 0.22), Default::default());
    assert!(close(camera.placement(), &expected));
    assert!(collision.warnings().iter().all(|w| !w.contains("mesh")));
    // The replacement wins over the (readable) mesh file.
    assert_eq!(collision.summary().replaced_links, ["camera"]);
    assert_eq!(collision.summary().counts.mesh_hulls, 0);

    // A replacement for a link without a mesh is reported as unused.
    let mut options = options;
    options.replacements.insert("tool".into(), sphere(0.1));
    let collision = rig_collision(&options).unwrap();
    assert!(
        collision
            .warnings()
            .iter()
            .any(|w| w.contains("link 'tool'") && w.contains("unused"))
    );
}

/// The error of building the rig's collision model with `camera` as the camera's collision.
fn camera_error(camera: &str) -> String {
    let model = RobotModel::from_urdf_str(&rig_urdf(camera)).unwrap();
    let chain = model.chain("base", "tool").unwrap();
    message(CollisionModel::new(
        &model,
        &chain,
        &CollisionOptions::default(),
    ))
}

#[test]
fn bad_sizes_are_rejected_with_the_link_and_field_named() {
    for (geometry, needle) in [
        (r#"<box size="0.1 -0.2 0.1"/>"#, "size y is -0.2"),
        (r#"<box size="0.1 0.2 0"/>"#, "size z is 0"),
        (r#"<cylinder radius="0.1" length="NaN"/>"#, "length is NaN"),
        (r#"<sphere radius="-1"/>"#, "radius is -1"),
    ] {
        let msg = camera_error(&format!(
            "<collision><geometry>{geometry}</geometry></collision>"
        ));
        assert!(msg.contains("link 'camera'"), "{msg}");
        assert!(msg.contains("invalid size"), "{msg}");
        assert!(msg.contains(needle), "{msg}");
    }
    let msg = camera_error(
        r#"<collision><origin xyz="0 nan 0"/><geometry><sphere radius="0.1"/></geometry></collision>"#,
    );
    assert!(
        msg.contains("link 'camera'") && msg.contains("invalid origin"),
        "{msg}"
    );

    // Replacements: wrong count, bad value, a plane.
    let msg = message(rig_collision(&camera_replacement(
        ShapeKind::Cylinder,
        vec![0.1],
    )));
    assert!(
        msg.contains("collision_replacements: link 'camera'"),
        "{msg}"
    );
    assert!(msg.contains("takes 2 values [radius, length]"), "{msg}");
    let msg = message(rig_collision(&camera_replacement(
        ShapeKind::Sphere,
        vec![f64::NAN],
    )));
    assert!(msg.contains("radius is NaN"), "{msg}");
    let msg = message(rig_collision(&camera_replacement(ShapeKind::Plane, vec![])));
    assert!(
        msg.contains("invalid shape") && msg.contains("plane"),
        "{msg}"
    );
}

#[test]
fn unknown_links_in_the_settings_are_rejected_by_name() {
    let mut options = camera_replacement(ShapeKind::Sphere, vec![0.1]);
    options.replacements.insert("camra".into(), sphere(0.1));
    let err = rig_collision(&options).unwrap_err();
    assert!(matches!(&err, ModelError::UnknownCollisionLink { link, .. } if link == "camra"));
    assert!(err.to_string().contains("collision_replacements"), "{err}");

    let options = CollisionOptions {
        disabled_pairs: vec![
            ["world".into(), "tool".into()],
            ["upper".into(), "elbo".into()],
        ],
        ..Default::default()
    };
    let msg = message(rig_collision(&options));
    assert!(
        msg.contains("disabled_collision_pairs[1]") && msg.contains("'elbo'"),
        "{msg}"
    );

    let options = CollisionOptions {
        srdf: Some(
            r#"<robot name="rig"><disable_collisions link1="tool" link2="nowhere"/></robot>"#
                .into(),
        ),
        ..Default::default()
    };
    let msg = message(rig_collision(&options));
    assert!(msg.contains("SRDF") && msg.contains("'nowhere'"), "{msg}");
}

#[test]
fn pairs_are_all_relatively_moving_bodies_minus_adjacent_and_disabled() {
    let all = [
        ("world", "lift_link"),
        ("world", "lift_cover"),
        ("world", "upper"),
        ("world", "fore"),
        ("world", "tool"),
        ("base", "lift_cover"),
        ("base", "upper"),
        ("base", "fore"),
        ("base", "tool"),
        ("lift_link", "fore"),
        ("lift_link", "tool"),
        ("lift_link", "sensor"),
        ("lift_cover", "upper"),
        ("lift_cover", "fore"),
        ("lift_cover", "tool"),
        ("lift_cover", "sensor"),
        ("upper", "tool"),
        ("upper", "sensor"),
        ("fore", "sensor"),
        ("tool", "sensor"),
        ("world", "camera"),
        ("base", "camera"),
        ("lift_link", "camera"),
        ("lift_cover", "camera"),
        ("upper", "camera"),
        ("sensor", "camera"),
    ];
    let owned = |pairs: &[(&str, &str)]| -> Vec<(String, String)> {
        pairs
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect()
    };
    // Excluded: root–root (world/base/sensor), same segment (lift_link/lift_cover,
    // fore/tool/camera), adjacent links (base–lift_link, lift_link–upper, upper–fore,
    // fore–camera).
    let mut expected = owned(&all);
    let mut found = pair_names(&rig_collision(&CollisionOptions::default()).unwrap());
    expected.sort();
    found.sort();
    assert_eq!(found, expected);

    // Disabled in either order, from the config and from an SRDF.
    let options = CollisionOptions {
        disabled_pairs: vec![["tool".into(), "world".into()]],
        srdf: Some(
            r#"<?xml version="1.0"?>
<robot name="rig">
  <group name="arm"><chain base_link="base" tip_link="tool"/></group>
  <disable_collisions link1="lift_cover" link2="sensor" reason="Never"/>
  <disable_collisions link1="upper" link2="lift_cover" reason="Never"/>
</robot>"#
                .into(),
        ),
        ..Default::default()
    };
    let kept: Vec<_> = all
        .iter()
        .copied()
        .filter(|p| {
            ![
                ("world", "tool"),
                ("lift_cover", "sensor"),
                ("lift_cover", "upper"),
            ]
            .contains(p)
        })
        .collect();
    let mut expected = owned(&kept);
    let mut found = pair_names(&rig_collision(&options).unwrap());
    expected.sort();
    found.sort();
    assert_eq!(found, expected);
}

#[test]
fn a_malformed_srdf_is_an_error() {
    for (srdf, needle) in [
        ("<robot><disable_collisions link1=", "SRDF"),
        ("<semantic/>", "expected <robot>"),
        (
            r#"<robot><disable_collisions link1="tool"/></robot>"#,
            "no link2 attribute",
        ),
    ] {
        let options = CollisionOptions {
            srdf: Some(srdf.into()),
            ..Default::default()
        };
        let msg = message(rig_collision(&options));
        assert!(msg.contains(needle), "{msg}");
    }
}

#[test]
fn a_chain_from_another_model_is_rejected() {
    let (_, chain) = rig();
    let (_, mbot_model, _, _) = mbot();
    let err = CollisionModel::new(&mbot_model, &chain, &CollisionOptions::default()).unwrap_err();
    assert!(err.to_string().contains("does not belong"), "{err}");
}

/// Every body's pose from the collision workspace equals FK of a chain to its
/// own link times the `<collision>` origin as urdf-rs reads it: the tree walk and
/// the segment frames agree with the kinematics, on MBot and on the rig (whose
/// `world` link lies above the chain root).
#[test]
fn body_poses_match_forward_kinematics_to_each_link() {
    let (_, mbot_model, mbot_chain, mbot_collision) = mbot();
    let mbot_urdf = urdf_rs::read_file(collision_support::MBOT_URDF).unwrap();
    let (rig_model, rig_chain) = rig();
    // The camera's element as the rig has it (its mesh's hull sits at the element's origin).
    let camera = format!(
        r#"<collision><geometry><mesh filename="file://{}"/></geometry></collision>"#,
        collision_support::RIG_CAMERA_STL
    );
    let rig_urdf = urdf_rs::read_from_string(&rig_urdf(&camera)).unwrap();
    let rig_collision =
        CollisionModel::new(&rig_model, &rig_chain, &CollisionOptions::default()).unwrap();
    let cases = [
        (
            &mbot_model,
            &mbot_urdf,
            &mbot_chain,
            &mbot_collision,
            vec![0.3, -0.7, 1.1, 0.4, -0.9, 0.5, 2.0],
        ),
        (
            &rig_model,
            &rig_urdf,
            &rig_chain,
            &rig_collision,
            vec![0.12, 0.8, -1.3],
        ),
    ];
    for (model, urdf, chain, collision, q) in cases {
        let mut ws = CollisionWorkspace::new(collision, BaseKind::None, 0);
        ws.compute_clearance(collision, &q, &[]).unwrap();
        let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
        for (i, b) in collision.bodies().iter().enumerate() {
            let link = b.link();
            let element = seen.entry(link).or_insert(0);
            let c = &urdf
                .links
                .iter()
                .find(|l| l.name == link)
                .unwrap()
                .collision[*element];
            *element += 1;
            let [x, y, z] = c.origin.xyz.0;
            let [r, p, w] = c.origin.rpy.0;
            let link_t_shape = IsometryMatrix3::from_parts(
                Translation3::new(x, y, z),
                Rotation3::from_euler_angles(r, p, w),
            );
            let base_t_link = match model.chain(chain.root(), link) {
                Ok(sub) => {
                    // Joints of the main chain at q, any other (head pan) at 0.
                    let q_sub: Vec<f64> = sub
                        .joint_names()
                        .map(|n| chain.joint_index(n).map_or(0.0, |k| q[k]))
                        .collect();
                    let mut sub_ws = ChainWorkspace::new(&sub);
                    *compute_forward_kinematics(&sub, &mut sub_ws, &q_sub).unwrap()
                }
                // The rig's world link, above the root: base_T_world = world_joint⁻¹.
                Err(_) => IsometryMatrix3::from_parts(
                    Translation3::new(0.0, 0.0, -0.5),
                    Rotation3::identity(),
                ),
            };
            assert!(
                close(&ws.body_poses()[i], &(base_t_link * link_t_shape)),
                "{link}: {} vs {}",
                ws.body_poses()[i],
                base_t_link * link_t_shape
            );
        }
    }
}

#[test]
fn mbot_has_primitives_for_base_torso_head_and_every_arm_link() {
    let (_, model, _, collision) = mbot();
    for link in ["base_link", "torso_link", "head_link"] {
        assert_eq!(
            body(&collision, link).attachment(),
            Attachment::Root,
            "{link}"
        );
    }
    let arm = model
        .link_names()
        .iter()
        .filter(|l| l.starts_with("left_arm_") && *l != "left_arm_virtual_endeffector");
    for link in arm {
        body(&collision, link);
    }
    // Nothing skipped; the head pan joint is the one passive joint (the head's sphere
    // sits on the pan axis, so its turn does not move it).
    assert!(
        collision.warnings().is_empty(),
        "{:?}",
        collision.warnings()
    );
    let passive: Vec<_> = collision
        .passive_joints()
        .iter()
        .map(|j| j.name())
        .collect();
    assert_eq!(passive, ["head_pan_joint"]);
    assert!(body(&collision, "head_link").below_passive_joint());
    let head = body(&collision, "head_link");
    assert!(matches!(head.shape(), CollisionShape::Sphere { .. }));
    assert!(head.placement().translation.x == 0.05 && head.placement().translation.y == 0.0);
}

#[test]
fn obstacle_specs_parse_and_validate_naming_the_obstacle_and_field() {
    let yaml = r#"
- {name: table, frame: base_link, shape: box, size: [0.8, 1.2, 0.04], pose: {xyz: [0.9, 0, 0.72], rpy: [0, 0, 0.1]}}
- {name: pole, frame: map, shape: cylinder, size: [0.05, 2.0], pose: {xyz: [2, 1, 1]}}
- {name: ball, frame: odom, shape: sphere, size: [0.1]}
- {name: floor, frame: base_link, shape: plane}
"#;
    let specs: Vec<ObstacleSpec> = serde_norway::from_str(yaml).unwrap();
    for s in &specs {
        s.validate().unwrap();
    }
    let base_t_map = IsometryMatrix3::from_parts(
        Translation3::new(-1.0, 0.5, 0.0),
        Rotation3::from_euler_angles(0.0, 0.0, 0.5),
    );
    let pole = specs[1].to_obstacle(&base_t_map).unwrap();
    assert_eq!(pole.name(), "pole");
    assert_eq!(
        pole.shape().clone(),
        CollisionShape::Cylinder {
            radius: 0.05,
            length: 2.0
        }
    );
    let expected = (base_t_map * nalgebra::Point3::new(2.0, 1.0, 1.0)).coords;
    assert!((pole.pose().translation.vector - expected).norm() < 1e-12);
    assert_eq!(
        *specs[3]
            .to_obstacle(&IsometryMatrix3::identity())
            .unwrap()
            .shape(),
        CollisionShape::Plane
    );

    let bad = |yaml: &str| -> String {
        let spec: ObstacleSpec = serde_norway::from_str(yaml).unwrap();
        message(spec.validate())
    };
    let msg = bad("{name: table, frame: base_link, shape: box, size: [0.8, 1.2]}");
    assert!(
        msg.contains("obstacle 'table'")
            && msg.contains("invalid size")
            && msg.contains("takes 3 values"),
        "{msg}"
    );
    let msg = bad("{name: ball, frame: base_link, shape: sphere, size: [-0.1]}");
    assert!(
        msg.contains("obstacle 'ball'") && msg.contains("radius is -0.1"),
        "{msg}"
    );
    let msg = bad("{name: floor, frame: base_link, shape: plane, size: [1]}");
    assert!(
        msg.contains("obstacle 'floor'") && msg.contains("size"),
        "{msg}"
    );
    let msg = bad("{name: ball, frame: '', shape: sphere, size: [0.1]}");
    assert!(
        msg.contains("obstacle 'ball'") && msg.contains("invalid frame"),
        "{msg}"
    );
    let msg = bad(
        "{name: ball, frame: base_link, shape: sphere, size: [0.1], pose: {xyz: [.nan, 0, 0]}}",
    );
    assert!(
        msg.contains("obstacle 'ball'") && msg.contains("invalid pose"),
        "{msg}"
    );
    let msg = bad("{name: ' ', frame: base_link, shape: sphere, size: [0.1]}");
    assert!(msg.contains("invalid name"), "{msg}");
    // Unknown shapes and fields are YAML errors.
    assert!(
        serde_norway::from_str::<ObstacleSpec>("{name: a, frame: b, shape: cone, size: []}")
            .is_err()
    );
    assert!(
        serde_norway::from_str::<ObstacleSpec>("{name: a, frame: b, shape: plane, colour: red}")
            .is_err()
    );
}

#[test]
fn obstacles_refuse_bad_shapes_and_poses() {
    use whole_body_servo::model::Obstacle;
    let msg = message(Obstacle::new(
        "box",
        CollisionShape::Box {
            size: [0.1, 0.0, 0.1],
        },
        IsometryMatrix3::identity(),
    ));
    assert!(
        msg.contains("obstacle 'box'") && msg.contains("size y is 0"),
        "{msg}"
    );
    let mut ball = Obstacle::new(
        "ball",
        CollisionShape::Sphere { radius: 0.1 },
        IsometryMatrix3::identity(),
    )
    .unwrap();
    let nan =
        IsometryMatrix3::from_parts(Translation3::new(f64::NAN, 0.0, 0.0), Rotation3::identity());
    let msg = message(ball.set_pose(nan));
    assert!(
        msg.contains("obstacle 'ball'") && msg.contains("invalid pose"),
        "{msg}"
    );
    assert_eq!(*ball.pose(), IsometryMatrix3::identity());
}

#[test]
fn robot_configs_read_the_collision_keys() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("rig.urdf"), rig_urdf("")).unwrap();
    std::fs::write(
        dir.path().join("rig.srdf"),
        r#"<robot name="rig"><disable_collisions link1="lift_cover" link2="sensor"/></robot>"#,
    )
    .unwrap();
    let config = dir.path().join("rig.yaml");
    std::fs::write(
        &config,
        r#"
robot: rig
urdf: rig.urdf
base_link: base
tip_link: tool
collision_replacements:
  camera: {shape: sphere, size: [0.02]}
disabled_collision_pairs:
  - [world, tool]
srdf: rig.srdf
"#,
    )
    .unwrap();
    let config = whole_body_servo::model::RobotConfig::from_file(&config).unwrap();
    assert_eq!(
        config.srdf.as_deref(),
        Some(dir.path().join("rig.srdf").as_path())
    );
    let options = config.collision_options().unwrap();
    assert_eq!(options.replacements["camera"].shape, ShapeKind::Sphere);
    assert_eq!(
        options.disabled_pairs,
        [["world".to_owned(), "tool".to_owned()]]
    );
    let (model, chain) = config.load_chain().unwrap();
    let collision = CollisionModel::new(&model, &chain, &options).unwrap();
    let pairs = pair_names(&collision);
    assert!(!pairs.contains(&("world".into(), "tool".into())));
    assert!(!pairs.contains(&("lift_cover".into(), "sensor".into())));
    assert!(pairs.contains(&("world".into(), "lift_link".into())));

    // A missing SRDF file is an I/O error naming it.
    std::fs::remove_file(dir.path().join("rig.srdf")).unwrap();
    let msg = message(config.collision_options());
    assert!(msg.contains("rig.srdf"), "{msg}");
}

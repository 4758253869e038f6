//! TIAGo (example-robot-data) as the controller and the simulator see it: every
//! collision mesh (STL and COLLADA through `package://example-robot-data/`) a convex
//! hull, the head's and the hand's joints passive, every body where forward kinematics
//! of the whole tree puts it, hull distances a lower bound of the exact meshes', and the
//! node reading the passive joints from `joint_states`.

mod collision_support;

use std::collections::BTreeMap;

use collision_support::{tiago, tiago_collision, tiago_options, tiago_urdf};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::control::{ControlParams, Mode};
use whole_body_servo::kinematics::{
    ChainWorkspace, CollisionWorkspace, PairKind, compute_forward_kinematics,
};
use whole_body_servo::model::{
    BaseKind, CollisionModel, CollisionShape, JointKind, Obstacle, RobotModel,
};
use whole_body_servo::servo::joint_state_cache::JointStateCache;
use whole_body_servo::servo::tf::TfBuffer;
use whole_body_servo::servo::{InputStatus, NodeCore, NodeSettings, RecordedInputs, Stamp};

#[test]
fn every_mesh_is_a_hull_and_the_head_and_hand_are_passive() {
    let (model, chain) = tiago();
    let joints: Vec<_> = chain.joint_names().collect();
    assert_eq!(
        joints,
        [
            "torso_lift_joint",
            "arm_1_joint",
            "arm_2_joint",
            "arm_3_joint",
            "arm_4_joint",
            "arm_5_joint",
            "arm_6_joint",
            "arm_7_joint"
        ]
    );
    assert_eq!(chain.joints()[0].kind(), JointKind::Prismatic);
    let collision = CollisionModel::new(&model, &chain, &tiago_options()).unwrap();
    assert!(
        collision.warnings().is_empty(),
        "{:?}",
        collision.warnings()
    );
    let summary = collision.summary();
    // 32 mesh elements (13 COLLADA, 19 STL), the rest primitives.
    let urdf = urdf_rs::read_file(tiago_urdf()).unwrap();
    let meshes = urdf
        .links
        .iter()
        .flat_map(|l| &l.collision)
        .filter(|c| matches!(c.geometry, urdf_rs::Geometry::Mesh { .. }))
        .count();
    assert_eq!(meshes, 32);
    assert_eq!(summary.counts.mesh_hulls, meshes);
    assert_eq!(summary.counts.decomposition_parts, 0);
    assert_eq!(
        summary.counts.total(),
        urdf.links.iter().map(|l| l.collision.len()).sum::<usize>()
    );
    assert!(summary.skipped_links.is_empty() && summary.replaced_links.is_empty());
    for b in collision.bodies() {
        if let CollisionShape::ConvexMesh(m) = b.shape() {
            assert!(m.points().len() >= 4, "{}", b.link());
            let file = m.source().to_string_lossy();
            assert!(file.ends_with(".stl") || file.ends_with(".dae"), "{file}");
        }
    }
    let passive: Vec<_> = collision
        .passive_joints()
        .iter()
        .map(|j| j.name())
        .collect();
    for j in [
        "head_1_joint",
        "head_2_joint",
        "hand_index_flex_1_joint",
        "hand_thumb_abd_joint",
    ] {
        assert!(passive.contains(&j), "{j} not among {passive:?}");
    }
    // example-robot-data's TIAGo has no <mimic>: its fingers are separate joints.
    assert!(
        collision
            .passive_joints()
            .iter()
            .all(|j| j.mimic().is_none())
    );
    assert!(passive.iter().all(|j| !joints.contains(j)));
}

/// `base_T_link` by forward kinematics of the chain from the base to `link` with each
/// movable joint at `position(name)`.
fn fk_to(model: &RobotModel, link: &str, position: &dyn Fn(&str) -> f64) -> IsometryMatrix3<f64> {
    let sub = model.chain("base_footprint", link).unwrap();
    let q: Vec<f64> = sub.joint_names().map(position).collect();
    let mut ws = ChainWorkspace::new(&sub);
    *compute_forward_kinematics(&sub, &mut ws, &q).unwrap()
}

#[test]
fn passive_joints_move_their_bodies_where_forward_kinematics_puts_the_links() {
    let (model, chain) = tiago();
    let collision = tiago_collision();
    let urdf = urdf_rs::read_file(tiago_urdf()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut ws = CollisionWorkspace::new(&collision, BaseKind::Differential, 0);
    let poses = |ws: &mut CollisionWorkspace, q: &[f64], passive: &[f64]| {
        ws.set_passive_positions(&collision, passive).unwrap();
        ws.compute_clearance(&collision, q, &[]).unwrap();
        ws.body_poses().to_vec()
    };
    for trial in 0..5 {
        let q: Vec<f64> = chain
            .position_limits()
            .iter()
            .map(|l| rng.random_range(l.lower..l.upper))
            .collect();
        let passive: Vec<f64> = collision
            .passive_joints()
            .iter()
            .map(|j| {
                let l = j.joint().position_limits().unwrap_or(
                    whole_body_servo::model::PositionLimits {
                        lower: -3.0,
                        upper: 3.0,
                    },
                );
                rng.random_range(l.lower..l.upper)
            })
            .collect();
        let got = poses(&mut ws, &q, &passive);
        let position = |name: &str| {
            chain
                .joint_index(name)
                .map(|k| q[k])
                .or_else(|| {
                    collision
                        .passive_joints()
                        .iter()
                        .position(|j| j.name() == name)
                        .map(|i| passive[i])
                })
                .unwrap_or(0.0)
        };
        let mut element: BTreeMap<&str, usize> = BTreeMap::new();
        for (b, pose) in collision.bodies().iter().zip(&got) {
            let k = element.entry(b.link()).or_insert(0);
            let c = &urdf
                .links
                .iter()
                .find(|l| l.name == b.link())
                .unwrap()
                .collision[*k];
            *k += 1;
            let link_t_shape = IsometryMatrix3::from_parts(
                Translation3::from(nalgebra::Vector3::from(c.origin.xyz.0)),
                Rotation3::from_euler_angles(
                    c.origin.rpy.0[0],
                    c.origin.rpy.0[1],
                    c.origin.rpy.0[2],
                ),
            );
            let expected = fk_to(&model, b.link(), &position) * link_t_shape;
            let (dp, dr) = (
                (pose.translation.vector - expected.translation.vector).norm(),
                (pose.rotation.matrix() - expected.rotation.matrix()).norm(),
            );
            assert!(
                dp < 1e-12 && dr < 1e-12,
                "trial {trial}: {}: {dp} m, {dr}",
                b.link()
            );
        }
    }
    // The head turned: the head bodies move, the torso's do not; a finger closed: its
    // body moves.
    let q = vec![0.1, 0.2, -0.3, 0.4, 1.0, 0.2, 0.3, 0.1];
    let index = |name: &str| {
        collision
            .passive_joints()
            .iter()
            .position(|j| j.name() == name)
            .unwrap()
    };
    let body = |link: &str| {
        collision
            .bodies()
            .iter()
            .position(|b| b.link() == link)
            .unwrap()
    };
    let rest = collision.default_passive_positions();
    let at_rest = poses(&mut ws, &q, &rest);
    let mut turned = rest.clone();
    turned[index("head_1_joint")] = 0.8;
    turned[index("hand_index_flex_1_joint")] = 0.7;
    let moved = poses(&mut ws, &q, &turned);
    let shift = |link: &str| {
        (moved[body(link)].translation.vector - at_rest[body(link)].translation.vector).norm()
            + (moved[body(link)].rotation.matrix() - at_rest[body(link)].rotation.matrix()).norm()
    };
    assert!(shift("head_2_link") > 0.1, "{}", shift("head_2_link"));
    assert!(shift("hand_index_flex_1_link") > 0.1);
    assert_eq!(shift("torso_lift_link"), 0.0);
    assert_eq!(shift("hand_palm_link"), 0.0);
    // Beyond its limits (±1.31 rad) the head stops there.
    turned[index("head_1_joint")] = 5.0;
    ws.set_passive_positions(&collision, &turned).unwrap();
    let limit = collision.passive_joints()[index("head_1_joint")]
        .joint()
        .position_limits()
        .unwrap()
        .upper;
    assert_eq!(ws.passive_positions()[index("head_1_joint")], limit);
}

#[test]
fn hull_distances_bound_the_exact_meshes_and_are_close_for_convex_parts() {
    let (_, chain) = tiago();
    let hull = tiago_collision();
    let exact = hull.with_exact_meshes().unwrap();
    assert_eq!(exact.summary().counts.exact_meshes, 32);
    assert_eq!(exact.bodies().len(), hull.bodies().len());
    let table = Obstacle::new(
        "table",
        CollisionShape::Box {
            size: [0.8, 1.2, 0.04],
        },
        IsometryMatrix3::translation(0.75, 0.0, 0.7),
    )
    .unwrap();
    let obstacles = [table];
    let mut hull_ws = CollisionWorkspace::new(&hull, BaseKind::Differential, 1);
    let mut exact_ws = CollisionWorkspace::new(&exact, BaseKind::Differential, 1);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    // Per link: the largest gap exact − hull seen (m).
    let mut gap: BTreeMap<String, f64> = BTreeMap::new();
    let mut pairs = 0;
    for _ in 0..20 {
        let q: Vec<f64> = chain
            .position_limits()
            .iter()
            .map(|l| rng.random_range(l.lower..l.upper))
            .collect();
        hull_ws.compute_clearance(&hull, &q, &obstacles).unwrap();
        exact_ws.compute_clearance(&exact, &q, &obstacles).unwrap();
        for e in exact_ws.proximities() {
            let PairKind::Obstacle { body, .. } = e.pair else {
                continue;
            };
            let b = &exact.bodies()[body];
            if !matches!(b.shape(), CollisionShape::ExactMesh(_)) {
                continue;
            }
            // Without a decomposition each mesh is one body: the same index in both.
            let h = hull_ws
                .proximities()
                .iter()
                .find(|p| p.pair == e.pair)
                .unwrap()
                .distance;
            assert!(
                h <= e.distance + 1e-9,
                "{}: hull {h} > exact {}",
                b.link(),
                e.distance
            );
            let g = gap.entry(b.link().to_owned()).or_insert(0.0);
            *g = g.max(e.distance - h);
            pairs += 1;
        }
    }
    assert!(pairs > 500, "{pairs} mesh–table pairs");
    println!("largest exact − hull gap per link (m): {gap:?}");
    // Convex collision meshes (the first arm links, the base, the head, the fingers):
    // their hulls are the meshes, to rounding. The elbow and wrist meshes are concave,
    // their hulls up to ~5 cm looser (a case for `collision_decomposition_links`).
    for link in [
        "arm_1_link",
        "arm_2_link",
        "base_link",
        "head_1_link",
        "head_2_link",
        "hand_index_flex_1_link",
    ] {
        assert!(
            gap[link] < 1e-6,
            "{link}: hull {} m below the mesh",
            gap[link]
        );
    }
    assert!(gap["arm_4_link"] > 0.01, "{}", gap["arm_4_link"]);
}

#[test]
fn the_node_reads_the_passive_joints_from_joint_states_by_name() {
    let (_, chain) = tiago();
    let collision = tiago_collision();
    let n_passive = collision.passive_joints().len();
    let params = ControlParams::default_for(&chain, Mode::Arm, BaseKind::None);
    let mut core = NodeCore::with_collision_model(
        chain.clone(),
        params,
        NodeSettings::default(),
        Stamp::from_nanos(1_000_000_000),
        Some(collision.clone()),
    )
    .unwrap();
    let names: Vec<String> = chain.joint_names().map(str::to_owned).collect();
    let mut cache = JointStateCache::new();
    let now = Stamp::from_nanos(2_000_000_000);
    cache
        .update(&names, &vec![0.1; names.len()], &[], now)
        .unwrap();
    let tf = TfBuffer::default();
    let report = core.tick(now, &cache, &tf);
    // None received yet: each at its default, counted, not a fault.
    assert_eq!(report.passive_joints_unknown, n_passive);
    assert_eq!(report.passive_q, collision.default_passive_positions());
    assert_eq!(report.collision_bodies, Some(collision.summary().counts));
    let head = collision
        .passive_joints()
        .iter()
        .position(|j| j.name() == "head_1_joint")
        .unwrap();
    // The head's position arrives (from another publisher); a stale one still counts.
    cache
        .update(&["head_1_joint".to_owned()], &[0.4], &[], now)
        .unwrap();
    let later = Stamp::from_nanos(9_000_000_000);
    let report = core.tick(later, &cache, &tf);
    assert_eq!(report.passive_joints_unknown, n_passive - 1);
    assert_eq!(report.passive_q[head], 0.4);
    // Beyond the limits: clamped where the bodies are placed, the report says what came.
    assert_eq!(report.passive_q.len(), n_passive);
    // Replay: the recorded positions when the recording has them, else the defaults.
    let mut recorded = RecordedInputs {
        status: InputStatus::NotUsed,
        reason: String::new(),
        q: vec![0.1; names.len()],
        goal: None,
        end_effector_override: None,
        obstacles: None,
        jog_twist: None,
        passive_q: Some(vec![0.2; n_passive]),
    };
    let report = core.tick_recorded(later, &recorded);
    assert_eq!(report.passive_q, vec![0.2; n_passive]);
    assert_eq!(core.controller_mut().passive_positions()[head], 0.2);
    recorded.passive_q = None;
    let report = core.tick_recorded(later, &recorded);
    assert_eq!(report.passive_q, collision.default_passive_positions());
    // The controller refuses a wrong length and a NaN.
    let ctl = core.controller_mut();
    assert!(ctl.set_passive_positions(&[0.0; 3]).is_err());
    let mut bad = collision.default_passive_positions();
    bad[head] = f64::NAN;
    assert!(ctl.set_passive_positions(&bad).is_err());
}

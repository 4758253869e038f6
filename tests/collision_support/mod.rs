//! Shared by the collision tests: a small rig URDF exercising every case of the
//! collision model, and MBot loaded through its robot config.

#![allow(dead_code)]

use whole_body_servo::model::{
    Chain, CollisionModel, CollisionOptions, ModelError, RobotConfig, RobotModel,
};

pub const MBOT_URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.urdf");
pub const MBOT_CONFIG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml");

/// A rig whose chain root (`base`) is not the URDF root (`world`): a prismatic
/// lift, then a shoulder and an elbow about y; a tool fixed below the chain tip's
/// parent; a sensor on a pan joint that is not in the chain (a passive joint); a
/// camera whose collision is a mesh. `{camera}` is replaced by the camera's collision element.
pub fn rig_urdf(camera: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="rig">
  <link name="world"><collision><geometry><box size="1 1 0.1"/></geometry></collision></link>
  <link name="base"><collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.2" length="0.2"/></geometry></collision></link>
  <link name="lift_link"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="lift_cover"><collision><geometry><box size="0.05 0.05 0.05"/></geometry></collision></link>
  <link name="upper"><collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.04" length="0.3"/></geometry></collision></link>
  <link name="fore"><collision><origin xyz="0 0 0.15" rpy="0 0 0.3"/><geometry><box size="0.05 0.06 0.3"/></geometry></collision></link>
  <link name="tool"><collision><geometry><sphere radius="0.03"/></geometry></collision></link>
  <link name="sensor"><collision><origin xyz="0.05 0 0"/><geometry><box size="0.04 0.04 0.04"/></geometry></collision></link>
  <link name="camera">{camera}</link>
  <joint name="world_joint" type="fixed"><parent link="world"/><child link="base"/><origin xyz="0 0 0.5"/></joint>
  <joint name="lift" type="prismatic"><parent link="base"/><child link="lift_link"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-0.1" upper="0.2" effort="1" velocity="0.5"/></joint>
  <joint name="lift_cover_joint" type="fixed"><parent link="lift_link"/><child link="lift_cover"/><origin xyz="0.1 0 0"/></joint>
  <joint name="shoulder" type="revolute"><parent link="lift_link"/><child link="upper"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/><origin xyz="0 0 0.3" rpy="0.2 0 0"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="fore"/><child link="tool"/><origin xyz="0 0 0.3"/></joint>
  <joint name="sensor_pan" type="revolute"><parent link="base"/><child link="sensor"/><origin xyz="0.15 0 0.2"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="camera_joint" type="fixed"><parent link="fore"/><child link="camera"/><origin xyz="0.03 0 0.2"/></joint>
</robot>"#
    )
}

/// The rig camera's mesh: a box 0.02 × 0.08 × 0.03 m centred on its origin (ASCII STL).
pub const RIG_CAMERA_STL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/collision_support/rig_camera.stl"
);

/// The rig with a mesh camera (a box-shaped STL by `file://`), its `base → tool` chain.
pub fn rig() -> (RobotModel, Chain) {
    let text = rig_urdf(&format!(
        r#"<collision><geometry><mesh filename="file://{RIG_CAMERA_STL}"/></geometry></collision>"#
    ));
    let model = RobotModel::from_urdf_str(&text).unwrap();
    let chain = model.chain("base", "tool").unwrap();
    (model, chain)
}

/// The rig's collision model with `options`.
pub fn rig_collision(options: &CollisionOptions) -> Result<CollisionModel, ModelError> {
    let (model, chain) = rig();
    CollisionModel::new(&model, &chain, options)
}

/// MBot's config, model, chain and collision model (self-collision settings of robots/mbot.yaml).
pub fn mbot() -> (RobotConfig, RobotModel, Chain, CollisionModel) {
    let config = RobotConfig::from_file(MBOT_CONFIG).unwrap();
    let (model, chain) = config.load_chain().unwrap();
    let collision =
        CollisionModel::new(&model, &chain, &config.collision_options().unwrap()).unwrap();
    (config, model, chain, collision)
}

/// The error's message, or a panic naming what succeeded unexpectedly.
pub fn message<T: std::fmt::Debug>(result: Result<T, ModelError>) -> String {
    match result {
        Ok(v) => panic!("expected an error, got {v:?}"),
        Err(e) => e.to_string(),
    }
}

/// The folder holding example-robot-data's `package.xml` parent (a `ROS_PACKAGE_PATH`
/// entry): the environment's `ROS_PACKAGE_PATH` entry that has it, or the worktree's
/// `.cache/robot-data/share`. Panics, naming the script that installs it, when neither
/// has it.
pub fn robot_data_share() -> String {
    let has_it = |dir: &str| {
        std::path::Path::new(dir)
            .join("example-robot-data/robots/tiago_description")
            .is_dir()
    };
    let from_env = std::env::var("ROS_PACKAGE_PATH").unwrap_or_default();
    if let Some(dir) = from_env.split(':').find(|d| !d.is_empty() && has_it(d)) {
        return dir.to_owned();
    }
    let local = concat!(env!("CARGO_MANIFEST_DIR"), "/.cache/robot-data/share");
    assert!(
        has_it(local),
        "example-robot-data (TIAGo's URDF and meshes) is not installed: run \
         scripts/robot-data.sh (it fills {local}), or put its share folder on ROS_PACKAGE_PATH"
    );
    local.to_owned()
}

/// TIAGo's URDF file (example-robot-data).
pub fn tiago_urdf() -> String {
    format!(
        "{}/example-robot-data/robots/tiago_description/robots/tiago.urdf",
        robot_data_share()
    )
}

/// TIAGo's model and its `base_footprint → arm_tool_link` chain (torso lift and 7 arm joints).
pub fn tiago() -> (RobotModel, Chain) {
    let model = RobotModel::from_urdf_file(tiago_urdf()).unwrap();
    let chain = model.chain("base_footprint", "arm_tool_link").unwrap();
    (model, chain)
}

/// Collision options finding TIAGo's `package://example-robot-data/` meshes.
pub fn tiago_options() -> CollisionOptions {
    CollisionOptions {
        package_path: Some(robot_data_share()),
        ..Default::default()
    }
}

/// TIAGo's collision model (mesh hulls) with the pairs closer than 1 cm at the zero
/// configuration disabled: links mounted on each other (the torso's column in its
/// lift, the wrist's sensor in its flange), which touch by construction — what a robot
/// config's disabled pairs would hold.
pub fn tiago_collision() -> CollisionModel {
    use whole_body_servo::kinematics::{CollisionWorkspace, PairKind};
    use whole_body_servo::model::BaseKind;
    let (model, chain) = tiago();
    let all = CollisionModel::new(&model, &chain, &tiago_options()).unwrap();
    let mut ws = CollisionWorkspace::new(&all, BaseKind::None, 0);
    ws.compute_proximities(&all, &vec![0.0; chain.dof()], &[], 0.01)
        .unwrap();
    let disabled_pairs = ws
        .proximities()
        .iter()
        .filter_map(|p| match p.pair {
            PairKind::SelfCollision { body_a, body_b } => Some([
                all.bodies()[body_a].link().to_owned(),
                all.bodies()[body_b].link().to_owned(),
            ]),
            PairKind::Obstacle { .. } => None,
        })
        .collect();
    let options = CollisionOptions {
        disabled_pairs,
        ..tiago_options()
    };
    CollisionModel::new(&model, &chain, &options).unwrap()
}

/// [`tiago_collision`] with MoveIt's "never in collision" pairs disabled too: the pairs
/// that touch in none of `samples` seeded configurations (chain and passive joints drawn
/// uniformly within their limits, continuous ones within ±π) — what a sampled
/// self-collision matrix would hold (MoveIt's setup assistant samples the same way).
pub fn tiago_collision_sampled(samples: usize, seed: u64) -> CollisionModel {
    use rand::{RngExt, SeedableRng};
    use whole_body_servo::kinematics::{CollisionWorkspace, PairKind};
    use whole_body_servo::model::BaseKind;
    let touching = tiago_collision();
    let (model, chain) = tiago();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut ws = CollisionWorkspace::new(&touching, BaseKind::None, 0);
    let mut ever = vec![false; touching.self_collision_pairs().len()];
    let range = |l: Option<whole_body_servo::model::PositionLimits>| {
        l.map_or((-std::f64::consts::PI, std::f64::consts::PI), |l| {
            (l.lower, l.upper)
        })
    };
    for _ in 0..samples {
        let q: Vec<f64> = chain
            .joints()
            .iter()
            .map(|j| {
                let (lo, hi) = range(j.position_limits());
                rng.random_range(lo..=hi)
            })
            .collect();
        let passive: Vec<f64> = touching
            .passive_joints()
            .iter()
            .map(|j| {
                let (lo, hi) = range(j.joint().position_limits());
                rng.random_range(lo..=hi)
            })
            .collect();
        ws.set_passive_positions(&touching, &passive).unwrap();
        ws.compute_proximities(&touching, &q, &[], 0.0).unwrap();
        for p in ws.proximities() {
            if let PairKind::SelfCollision { body_a, body_b } = p.pair {
                if let Some(k) = touching
                    .self_collision_pairs()
                    .iter()
                    .position(|&pair| pair == [body_a, body_b])
                {
                    ever[k] = true;
                }
            }
        }
    }
    let bodies = touching.bodies();
    let mut disabled_pairs: Vec<[String; 2]> = Vec::new();
    // The pairs of links none of whose bodies ever touched.
    let link_pair = |[a, b]: [usize; 2]| [bodies[a].link().to_owned(), bodies[b].link().to_owned()];
    let touched: std::collections::HashSet<[String; 2]> = touching
        .self_collision_pairs()
        .iter()
        .zip(&ever)
        .filter(|(_, e)| **e)
        .map(|(p, _)| link_pair(*p))
        .collect();
    for &p in touching.self_collision_pairs() {
        let names = link_pair(p);
        if !touched.contains(&names) && !disabled_pairs.contains(&names) {
            disabled_pairs.push(names);
        }
    }
    // And those disabled already (touching at zero).
    let zero = CollisionModel::new(&model, &chain, &tiago_options()).unwrap();
    for &[a, b] in zero.self_collision_pairs() {
        let names = [
            zero.bodies()[a].link().to_owned(),
            zero.bodies()[b].link().to_owned(),
        ];
        let kept = touching
            .self_collision_pairs()
            .iter()
            .any(|&p| link_pair(p) == names);
        if !kept && !disabled_pairs.contains(&names) {
            disabled_pairs.push(names);
        }
    }
    let options = CollisionOptions {
        disabled_pairs,
        ..tiago_options()
    };
    CollisionModel::new(&model, &chain, &options).unwrap()
}

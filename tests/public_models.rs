//! The vendored public robot models (tests/models/README.md) load with our
//! URDF code, and a chain from the root to every link can be extracted.

use whole_body_servo::model::{JointKind, RobotModel};

fn model(file: &str) -> RobotModel {
    let path = format!("{}/tests/models/{file}", env!("CARGO_MANIFEST_DIR"));
    RobotModel::from_urdf_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Movable joints of every root → link chain, counted once per joint.
fn joint_kinds(model: &RobotModel, root: &str) -> (usize, usize, usize) {
    let mut seen = std::collections::BTreeMap::new();
    for link in model.link_names() {
        let chain = model
            .chain(root, link)
            .unwrap_or_else(|e| panic!("{} {root} → {link}: {e}", model.name()));
        for j in chain.joints() {
            seen.insert(j.name().to_owned(), j.kind());
        }
    }
    let count = |k: JointKind| seen.values().filter(|&&v| v == k).count();
    (
        count(JointKind::Revolute),
        count(JointKind::Continuous),
        count(JointKind::Prismatic),
    )
}

#[test]
fn ur5_loads_with_all_its_joints() {
    let m = model("ur5_robot.urdf");
    assert_eq!(m.name(), "ur5");
    assert_eq!(joint_kinds(&m, "world"), (6, 0, 0));
}

#[test]
fn panda_loads_with_all_its_joints() {
    let m = model("panda.urdf");
    // Seven arm joints and the two prismatic fingers.
    assert_eq!(joint_kinds(&m, "panda_link0"), (7, 0, 2));
}

#[test]
fn pr2_loads_with_all_its_joints() {
    let m = model("pr2.urdf");
    // 25 revolute, 4 continuous (forearm and wrist rolls), 1 prismatic (torso lift).
    assert_eq!(joint_kinds(&m, "base_footprint"), (25, 4, 1));
}

#[test]
fn oblique_loads() {
    let m = model("oblique.urdf");
    assert_eq!(joint_kinds(&m, "base"), (5, 1, 2));
}

//! A synthetic chain with many decision variables (20 in arm mode) and a scene that
//! puts two collision rows against the acceleration limits at once: a sphere on two
//! prismatic joints (x, y) driven into the corner of two walls, followed by 18
//! revolute joints about the sphere's own vertical axis (which turn it in place: they
//! add decision variables, not motion of its surface toward the walls).
#![allow(dead_code)]

use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};
use whole_body_servo::control::{ControlParams, Controller, Mode, SolverKind};
use whole_body_servo::model::{
    Chain, CollisionModel, CollisionOptions, CollisionShape, Obstacle, RobotModel,
};

/// Revolute joints after the two prismatic ones.
pub const SPINS: usize = 18;
/// Radius of the sphere (m).
pub const RADIUS: f64 = 0.05;
/// Height of the sphere's centre (m).
pub const HEIGHT: f64 = 0.5;
/// The speed (m/s) along x the sphere is moving at when the scene starts.
pub const SPEED: f64 = 0.4;
/// The x and y joints' acceleration limit (m/s²).
pub const ACCELERATION: f64 = 1.0;
/// The gap (m) between the sphere and each wall at the start.
pub const GAP: f64 = 0.08;

/// The URDF: `base → x (prismatic) → y (prismatic) → s1..s18 (revolute about z) → tip`,
/// the tip link a sphere.
pub fn urdf() -> String {
    let mut links = String::from("<link name=\"base\"/><link name=\"lx\"/><link name=\"ly\"/>");
    let mut joints = format!(
        "<joint name=\"x\" type=\"prismatic\"><parent link=\"base\"/><child link=\"lx\"/>\
         <origin xyz=\"0 0 {HEIGHT}\"/><axis xyz=\"1 0 0\"/>\
         <limit lower=\"-1\" upper=\"1\" velocity=\"1\" effort=\"10\"/></joint>\
         <joint name=\"y\" type=\"prismatic\"><parent link=\"lx\"/><child link=\"ly\"/>\
         <axis xyz=\"0 1 0\"/><limit lower=\"-1\" upper=\"1\" velocity=\"1\" effort=\"10\"/></joint>"
    );
    let mut parent = "ly".to_owned();
    for k in 1..=SPINS {
        let child = if k == SPINS {
            "tip".to_owned()
        } else {
            format!("s{k}")
        };
        if k == SPINS {
            links.push_str(&format!(
                "<link name=\"tip\"><collision><geometry><sphere radius=\"{RADIUS}\"/>\
                 </geometry></collision></link>"
            ));
        } else {
            links.push_str(&format!("<link name=\"{child}\"/>"));
        }
        joints.push_str(&format!(
            "<joint name=\"spin{k}\" type=\"revolute\"><parent link=\"{parent}\"/>\
             <child link=\"{child}\"/><axis xyz=\"0 0 1\"/>\
             <limit lower=\"-3\" upper=\"3\" velocity=\"1\" effort=\"10\"/></joint>"
        ));
        parent = child;
    }
    format!("<robot name=\"long\">{links}{joints}</robot>")
}

/// The model and its `base → tip` chain (20 joints).
pub fn model_and_chain() -> (RobotModel, Chain) {
    let model = RobotModel::from_urdf_str(&urdf()).unwrap();
    let chain = model.chain("base", "tip").unwrap();
    assert_eq!(chain.dof(), SPINS + 2);
    (model, chain)
}

/// Arm mode, the x and y joints' acceleration limits given by name, no posture pull,
/// no self-collision (one body).
pub fn params(chain: &Chain, solver: SolverKind) -> ControlParams {
    let text = format!(
        "mode: arm\nposture_mode: fixed\nposture_weight: 0\nself_collision: false\n\
         solver: {}\nsolver_time_limit: 1.0\n\
         joint_acceleration_limits: {{x: {ACCELERATION}, y: {ACCELERATION}}}\n",
        match solver {
            SolverKind::Dense => "dense",
            SolverKind::Clarabel => "clarabel",
        }
    );
    let p = ControlParams::from_yaml_str(&text, chain).unwrap();
    assert_eq!(p.mode, Mode::Arm);
    assert_eq!(p.joint_acceleration_limits[0], ACCELERATION);
    p
}

/// A wall (a half-space) whose free side faces the sphere at `q = 0` along `-normal`,
/// `GAP` beyond the sphere's surface: `normal` points from the sphere into the wall.
fn wall(name: &str, normal: Vector3<f64>) -> Obstacle {
    let n = normal.normalize();
    let centre = Vector3::new(0.0, 0.0, HEIGHT);
    let origin = centre + n * (RADIUS + GAP);
    // The half-space is z ≤ 0 of its frame: its +z (the free side) points back at the sphere.
    let rotation = Rotation3::rotation_between(&Vector3::z(), &(-n)).unwrap();
    Obstacle::new(
        name,
        CollisionShape::Plane,
        IsometryMatrix3::from_parts(Translation3::from(origin), rotation),
    )
    .unwrap()
}

/// The two walls of the corner ahead of the sphere, at ±45° from +x.
pub fn corner() -> [Obstacle; 2] {
    [
        wall("left", Vector3::new(1.0, 1.0, 0.0)),
        wall("right", Vector3::new(1.0, -1.0, 0.0)),
    ]
}

/// The controller at `q = 0` with the corner in its scene and the sphere moving at
/// `SPEED` along x (the previous command).
pub fn controller(solver: SolverKind) -> (Chain, Controller) {
    let (model, chain) = model_and_chain();
    let collision = CollisionModel::new(&model, &chain, &CollisionOptions::default()).unwrap();
    assert_eq!(collision.bodies().len(), 1);
    let mut ctl =
        Controller::with_collision_model(chain.clone(), params(&chain, solver), collision).unwrap();
    ctl.obstacles_mut().unwrap().extend(corner());
    let mut v_prev = vec![0.0; ctl.decision_dof()];
    v_prev[0] = SPEED;
    assert!(ctl.set_previous_command(&v_prev));
    (chain, ctl)
}

/// The sphere's centre for joint positions `q` (m, base frame).
pub fn centre(q: &[f64]) -> Vector3<f64> {
    Vector3::new(q[0], q[1], HEIGHT)
}

/// The sphere's surface distance to each wall (m).
pub fn gaps(q: &[f64]) -> [f64; 2] {
    let c = centre(q) - Vector3::new(0.0, 0.0, HEIGHT);
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let along = |n: Vector3<f64>| RADIUS + GAP - c.dot(&n) - RADIUS;
    [
        along(Vector3::new(s, s, 0.0)),
        along(Vector3::new(s, -s, 0.0)),
    ]
}

//! Distances, witness points and damper rows: analytic values, the detection
//! cut-off, rows against finite differences of the distance (arm and base, self
//! and obstacle pairs, omnidirectional, differential and arm-only), MBot's named
//! configurations collision-free, and the arm folded into the torso detected.

mod collision_support;

use collision_support::{mbot, rig};
use nalgebra::{IsometryMatrix3, Point3, Rotation3, Translation3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::kinematics::{CollisionWorkspace, KinematicsError, PairKind};
use whole_body_servo::model::{
    BaseKind, CollisionModel, CollisionOptions, CollisionShape, Obstacle, RobotModel,
};

fn pose(x: f64, y: f64, z: f64, roll: f64, pitch: f64, yaw: f64) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::new(x, y, z),
        Rotation3::from_euler_angles(roll, pitch, yaw),
    )
}

/// A robot whose root link has one primitive (`geometry` at `origin`) and an arm
/// of one bare link.
fn one_body(geometry: &str, origin: &str) -> CollisionModel {
    let text = format!(
        r#"<robot name="one">
  <link name="base"><collision><origin {origin}/><geometry>{geometry}</geometry></collision></link>
  <link name="tip"/>
  <joint name="j" type="revolute"><parent link="base"/><child link="tip"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#
    );
    let model = RobotModel::from_urdf_str(&text).unwrap();
    let chain = model.chain("base", "tip").unwrap();
    CollisionModel::new(&model, &chain, &CollisionOptions::default()).unwrap()
}

fn obstacle(shape: CollisionShape, pose: IsometryMatrix3<f64>) -> Obstacle {
    Obstacle::new("o", shape, pose).unwrap()
}

/// The single (body, obstacle) pair's distance, witness points and normal.
fn measure(
    model: &CollisionModel,
    obstacle: &Obstacle,
) -> (f64, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let mut ws = CollisionWorkspace::new(model, BaseKind::Omnidirectional, 1);
    let c = ws
        .compute_clearance(model, &[0.0], std::slice::from_ref(obstacle))
        .unwrap();
    let p = ws.proximities()[0];
    assert_eq!(
        p.pair,
        PairKind::Obstacle {
            body: 0,
            obstacle: 0
        }
    );
    assert_eq!(c.min_distance, p.distance);
    assert!((p.normal.norm() - 1.0).abs() < 1e-12);
    assert!((p.point_b - p.point_a - p.distance * p.normal).norm() < 1e-9);
    (p.distance, p.point_a, p.point_b, p.normal)
}

#[test]
fn sphere_sphere_distance_points_and_normal_are_analytic() {
    let model = one_body(r#"<sphere radius="0.1"/>"#, r#"xyz="0 0 1""#);
    let ball = |x, y| {
        obstacle(
            CollisionShape::Sphere { radius: 0.2 },
            pose(x, y, 1.0, 0.0, 0.0, 0.0),
        )
    };
    let (d, pa, pb, n) = measure(&model, &ball(1.0, 0.0));
    assert!((d - 0.7).abs() < 1e-12);
    assert!((pa - Vector3::new(0.1, 0.0, 1.0)).norm() < 1e-12);
    assert!((pb - Vector3::new(0.8, 0.0, 1.0)).norm() < 1e-12);
    assert!((n - Vector3::x()).norm() < 1e-12);
    // Diagonal, and overlapping: a negative distance, minus the depth.
    let (d, _, _, n) = measure(&model, &ball(0.3, 0.4));
    assert!((d - 0.2).abs() < 1e-12 && (n - Vector3::new(0.6, 0.8, 0.0)).norm() < 1e-12);
    let (d, _, _, n) = measure(&model, &ball(0.25, 0.0));
    assert!((d + 0.05).abs() < 1e-12, "{d}");
    assert!((n - Vector3::x()).norm() < 1e-12);
}

#[test]
fn box_plane_distance_is_the_lowest_corner_height() {
    let pitch: f64 = 0.4;
    let model = one_body(
        r#"<box size="0.2 0.4 0.6"/>"#,
        &format!(r#"xyz="0 0 1" rpy="0 {pitch} 0""#),
    );
    let floor = |z| obstacle(CollisionShape::Plane, pose(0.3, -0.2, z, 0.0, 0.0, 0.0));
    let lowest = 1.0 - (0.1 * pitch.sin() + 0.3 * pitch.cos());
    let (d, pa, pb, n) = measure(&model, &floor(0.2));
    assert!((d - (lowest - 0.2)).abs() < 1e-12, "{d}");
    assert!((pa.z - lowest).abs() < 1e-12 && (pb.z - 0.2).abs() < 1e-12);
    assert!((n + Vector3::z()).norm() < 1e-12);
    // A plane above the box's bottom: penetration.
    let (d, _, _, _) = measure(&model, &floor(lowest + 0.03));
    assert!((d + 0.03).abs() < 1e-12, "{d}");
    // A tilted plane (free side +z of its pose): normal 45° in x–z, through (1, 0, 0).
    let wall = obstacle(
        CollisionShape::Plane,
        pose(1.0, 0.0, 0.0, 0.0, -std::f64::consts::FRAC_PI_4, 0.0),
    );
    let (d, _, _, _) = measure(&model, &wall);
    let normal = Vector3::new(-1.0, 0.0, 1.0) / 2f64.sqrt();
    let box_pose = pose(0.0, 0.0, 1.0, 0.0, pitch, 0.0);
    let lowest = [-1.0, 1.0]
        .iter()
        .flat_map(|&sx| {
            [-1.0, 1.0]
                .iter()
                .flat_map(move |&sy| [-1.0, 1.0].map(move |sz| (sx, sy, sz)))
        })
        .map(|(sx, sy, sz)| {
            let corner = box_pose * Point3::new(0.1 * sx, 0.2 * sy, 0.3 * sz);
            normal.dot(&(corner.coords - Vector3::new(1.0, 0.0, 0.0)))
        })
        .fold(f64::INFINITY, f64::min);
    assert!((d - lowest).abs() < 1e-9, "{d} vs {lowest}");
}

#[test]
fn cylinder_box_distance_follows_the_urdf_axis() {
    let cube = |x, y, z| {
        obstacle(
            CollisionShape::Box {
                size: [0.2, 0.2, 0.2],
            },
            pose(x, y, z, 0.0, 0.0, 0.0),
        )
    };
    // URDF cylinder: radius 0.1, length 0.4 along its z.
    let upright = one_body(r#"<cylinder radius="0.1" length="0.4"/>"#, r#"xyz="0 0 1""#);
    for (o, expected) in [
        (cube(0.5, 0.0, 1.0), 0.3),
        (cube(0.0, 0.0, 1.5), 0.2),
        (cube(0.0, 0.4, 1.0), 0.2),
    ] {
        let (d, ..) = measure(&upright, &o);
        assert!((d - expected).abs() < 1e-9, "{d} vs {expected}");
    }
    // Rolled by 90°: the axis along y.
    let lying = one_body(
        r#"<cylinder radius="0.1" length="0.4"/>"#,
        r#"xyz="0 0 1" rpy="1.5707963267948966 0 0""#,
    );
    for (o, expected) in [
        (cube(0.0, 0.5, 1.0), 0.2),
        (cube(0.0, 0.0, 1.5), 0.3),
        (cube(0.5, 0.0, 1.0), 0.3),
    ] {
        let (d, ..) = measure(&lying, &o);
        assert!((d - expected).abs() < 1e-9, "{d} vs {expected}");
    }
}

#[test]
fn only_pairs_within_the_detection_distance_are_reported() {
    let model = one_body(r#"<sphere radius="0.1"/>"#, r#"xyz="0 0 1""#);
    let near = obstacle(
        CollisionShape::Sphere { radius: 0.2 },
        pose(1.0, 0.0, 1.0, 0.0, 0.0, 0.0),
    );
    let inside = obstacle(
        CollisionShape::Sphere { radius: 0.2 },
        pose(0.0, 0.25, 1.0, 0.0, 0.0, 0.0),
    );
    let mut ws = CollisionWorkspace::new(&model, BaseKind::Omnidirectional, 2);
    assert!(
        ws.compute_proximities(&model, &[0.0], std::slice::from_ref(&near), 0.69)
            .unwrap()
            .is_empty()
    );
    let found = ws
        .compute_proximities(&model, &[0.0], std::slice::from_ref(&near), 0.71)
        .unwrap();
    assert_eq!(found.len(), 1);
    // An overlap is reported at any detection distance, even zero.
    let found = ws
        .compute_proximities(&model, &[0.0], &[near, inside], 0.0)
        .unwrap();
    assert_eq!(found.len(), 1);
    assert_eq!(
        found[0].pair,
        PairKind::Obstacle {
            body: 0,
            obstacle: 1
        }
    );
    assert!(found[0].distance < 0.0);
    assert_eq!(ws.damper_row(0).len(), 1 + 3);
    assert!(ws.damper_row(1).is_empty());
}

#[test]
fn bad_arguments_are_errors() {
    let (_, _, _, collision) = mbot();
    let other = collision_support::rig_collision(&CollisionOptions::default()).unwrap();
    let mut ws = CollisionWorkspace::new(&collision, BaseKind::Omnidirectional, 0);
    assert!(matches!(
        ws.compute_proximities(&collision, &[0.0; 6], &[], 0.1),
        Err(KinematicsError::SizeMismatch {
            given: 6,
            required: 7,
            ..
        })
    ));
    assert!(matches!(
        ws.compute_proximities(&collision, &[f64::NAN; 7], &[], 0.1),
        Err(KinematicsError::NonFinite { .. })
    ));
    for d in [-0.1, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            ws.compute_proximities(&collision, &[0.0; 7], &[], d),
            Err(KinematicsError::InvalidDistance { .. })
        ));
    }
    assert!(matches!(
        ws.compute_clearance(&other, &[0.0; 3], &[]),
        Err(KinematicsError::CollisionModelMismatch { .. })
    ));
}

/// `base'_T_obstacle` after the base moved by `h · [vx, vy, ω]` (base frame).
fn moved_by_base(o: &Obstacle, h: f64, base_velocity: [f64; 3]) -> Obstacle {
    let [vx, vy, w] = base_velocity;
    let step = pose(h * vx, h * vy, 0.0, 0.0, 0.0, h * w);
    let mut moved = o.clone();
    moved.set_pose(step.inverse() * o.pose()).unwrap();
    moved
}

/// Step and tolerance (m of distance rate per unit norm of `v`) when neither
/// shape is a cylinder: GJK ends exactly on polytopes and parry's ball and plane
/// queries are closed-form, so the distance is exact to rounding and the central
/// difference to O(step²).
const FLAT_STEP: f64 = 1e-5;
const FLAT_TOLERANCE: f64 = 1e-6;
/// With a cylinder, parry's GJK stops once the distance is within ~1e-7 of its
/// bound, relative: on a curved rim the distance then wobbles by ~1e-8 m from one
/// configuration to the next, and the witness points are off by ~1e-5 m (the
/// normal by ~1e-4 rad). The step is larger to keep the wobble out of the
/// difference (1e-8 / 1e-3 = 1e-5). Rows are good to ~1e-4 m/s per unit speed
/// there; where a box edge lies nearly along a cylinder's side the witness points
/// slide along the edge with little change of distance, so GJK fixes them less
/// well and a few rows are off by up to ~1.5e-3 — still far inside what a velocity
/// damper needs. Every curved row must be within the tolerance, and 95 % of them
/// within a tenth of it.
const CURVED_STEP: f64 = 1e-3;
const CURVED_TOLERANCE: f64 = 3e-3;

fn curved_pair(collision: &CollisionModel, obstacles: &[Obstacle], pair: PairKind) -> bool {
    let cylinder = |s: &CollisionShape| matches!(s, CollisionShape::Cylinder { .. });
    let body = |i: usize| cylinder(collision.bodies()[i].shape());
    match pair {
        PairKind::SelfCollision { body_a, body_b } => body(body_a) || body(body_b),
        PairKind::Obstacle { body: b, obstacle } => {
            body(b) || cylinder(obstacles[obstacle].shape())
        }
    }
}

/// Checks every damper row against a central difference of the signed distance
/// along a random direction of the decision velocities; returns how many rows
/// were checked (self, obstacle) and the largest error relative to the step.
fn check_rows_by_finite_differences(
    collision: &CollisionModel,
    base: BaseKind,
    obstacles: &[Obstacle],
    configurations: usize,
    seed: u64,
) -> (usize, usize) {
    let chain = collision.chain();
    let n = chain.dof();
    let limits = chain.position_limits();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut ws = CollisionWorkspace::new(collision, base, obstacles.len());
    let mut probe = CollisionWorkspace::new(collision, base, obstacles.len());
    let (mut self_rows, mut obstacle_rows) = (0, 0);
    let (mut worst_flat, mut worst_curved): (f64, f64) = (0.0, 0.0);
    let mut curved_errors = Vec::new();
    let mut tried = 0;
    let mut attempts = 0;
    while tried < configurations {
        attempts += 1;
        assert!(
            attempts < 100 * configurations,
            "too few collision-free configurations"
        );
        let q: Vec<f64> = limits
            .iter()
            .map(|l| rng.random_range(l.lower.max(-3.0)..l.upper.min(3.0)))
            .collect();
        // Keep clear of contact: the rows are for separated pairs.
        if ws
            .compute_clearance(collision, &q, obstacles)
            .unwrap()
            .min_distance
            < 0.005
        {
            continue;
        }
        tried += 1;
        let found = ws
            .compute_proximities(collision, &q, obstacles, 0.3)
            .unwrap()
            .to_vec();
        for (i, p) in found.iter().enumerate() {
            let row = ws.damper_row(i).to_vec();
            assert_eq!(row.len(), ws.columns());
            let v: Vec<f64> = (0..row.len())
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            let base_velocity = match base {
                BaseKind::None => [0.0; 3],
                BaseKind::Omnidirectional => [v[n], v[n + 1], v[n + 2]],
                BaseKind::Differential => [v[n], 0.0, v[n + 1]],
            };
            let distance_at = |probe: &mut CollisionWorkspace, s: f64| {
                let qs: Vec<f64> = q.iter().zip(&v).map(|(qi, vi)| qi + s * vi).collect();
                let moved: Vec<Obstacle> = obstacles
                    .iter()
                    .map(|o| moved_by_base(o, s, base_velocity))
                    .collect();
                probe.compute_clearance(collision, &qs, &moved).unwrap();
                probe
                    .proximities()
                    .iter()
                    .find(|x| x.pair == p.pair)
                    .unwrap()
                    .distance
            };
            let curved = curved_pair(collision, obstacles, p.pair);
            let (h, bound, worst) = if curved {
                (CURVED_STEP, CURVED_TOLERANCE, &mut worst_curved)
            } else {
                (FLAT_STEP, FLAT_TOLERANCE, &mut worst_flat)
            };
            let rate = (distance_at(&mut probe, h) - distance_at(&mut probe, -h)) / (2.0 * h);
            let predicted: f64 = row.iter().zip(&v).map(|(r, vi)| r * vi).sum();
            let speed = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            let error = (rate - predicted).abs() / speed;
            *worst = worst.max(error);
            if curved {
                curved_errors.push(error);
            }
            assert!(
                error <= bound,
                "{:?} {:?}: finite difference {rate} vs row {predicted} (error {error:.1e} m per unit speed) at q = {q:?}",
                base,
                p.names(collision, obstacles),
            );
            match p.pair {
                PairKind::SelfCollision { .. } => {
                    self_rows += 1;
                    assert!(
                        row[n..].iter().all(|&c| c == 0.0),
                        "base columns of a self row"
                    );
                }
                PairKind::Obstacle { .. } => obstacle_rows += 1,
            }
        }
    }
    curved_errors.sort_by(f64::total_cmp);
    let p95 = curved_errors
        .get(curved_errors.len() * 95 / 100)
        .copied()
        .unwrap_or(0.0);
    assert!(
        p95 <= 0.1 * CURVED_TOLERANCE,
        "{base:?}: 95th percentile of curved-row errors {p95:.1e}"
    );
    println!(
        "{base:?}: {self_rows} self and {obstacle_rows} obstacle rows; 95th percentile {p95:.1e} (a cylinder); worst error {worst_flat:.1e} (no cylinder), {worst_curved:.1e} (a cylinder) m/s per unit speed"
    );
    (self_rows, obstacle_rows)
}

fn table_scene() -> Vec<Obstacle> {
    vec![
        Obstacle::new(
            "table",
            CollisionShape::Box {
                size: [0.6, 1.0, 0.04],
            },
            pose(0.55, 0.3, 0.62, 0.0, 0.0, 0.2),
        )
        .unwrap(),
        Obstacle::new(
            "bottle",
            CollisionShape::Cylinder {
                radius: 0.04,
                length: 0.25,
            },
            pose(0.4, 0.45, 0.8, 0.1, 0.0, 0.0),
        )
        .unwrap(),
        Obstacle::new(
            "ball",
            CollisionShape::Sphere { radius: 0.06 },
            pose(0.1, 0.6, 1.0, 0.0, 0.0, 0.0),
        )
        .unwrap(),
        Obstacle::new(
            "wall",
            CollisionShape::Plane,
            pose(0.0, 0.95, 0.0, 1.5, 0.0, 0.0),
        )
        .unwrap(),
    ]
}

#[test]
fn mbot_damper_rows_match_finite_differences_omnidirectional() {
    let (_, _, _, collision) = mbot();
    let (self_rows, obstacle_rows) = check_rows_by_finite_differences(
        &collision,
        BaseKind::Omnidirectional,
        &table_scene(),
        60,
        1,
    );
    assert!(
        self_rows > 100 && obstacle_rows > 100,
        "{self_rows} self, {obstacle_rows} obstacle rows"
    );
}

#[test]
fn mbot_damper_rows_match_finite_differences_differential_and_arm_only() {
    let (_, _, _, collision) = mbot();
    for (base, seed) in [(BaseKind::Differential, 2), (BaseKind::None, 3)] {
        let (self_rows, obstacle_rows) =
            check_rows_by_finite_differences(&collision, base, &table_scene(), 30, seed);
        assert!(
            self_rows > 50 && obstacle_rows > 50,
            "{base:?}: {self_rows} self, {obstacle_rows} obstacle rows"
        );
    }
}

/// TIAGo: mesh hulls (STL and COLLADA) and primitives, the prismatic torso lift, a
/// differential base, against a table and a post.
#[test]
fn tiago_hull_damper_rows_match_finite_differences() {
    let collision = collision_support::tiago_collision();
    let scene = vec![
        Obstacle::new(
            "table",
            CollisionShape::Box {
                size: [0.8, 1.2, 0.04],
            },
            pose(0.75, 0.0, 0.7, 0.0, 0.0, 0.1),
        )
        .unwrap(),
        Obstacle::new(
            "post",
            CollisionShape::Box {
                size: [0.1, 0.1, 1.5],
            },
            pose(0.3, -0.5, 0.75, 0.0, 0.0, 0.4),
        )
        .unwrap(),
    ];
    let (self_rows, obstacle_rows) =
        check_rows_by_finite_differences(&collision, BaseKind::Differential, &scene, 20, 4);
    assert!(
        self_rows > 20 && obstacle_rows > 20,
        "{self_rows} self, {obstacle_rows} obstacle rows"
    );
}

/// The rig: a prismatic joint, cylinders and spheres on the arm, a body above the root.
#[test]
fn rig_damper_rows_match_finite_differences() {
    let (model, chain) = rig();
    let collision = CollisionModel::new(&model, &chain, &CollisionOptions::default()).unwrap();
    let scene = vec![
        Obstacle::new(
            "post",
            CollisionShape::Cylinder {
                radius: 0.05,
                length: 1.0,
            },
            pose(0.35, 0.1, 0.6, 0.0, 0.0, 0.0),
        )
        .unwrap(),
        Obstacle::new(
            "ball",
            CollisionShape::Sphere { radius: 0.1 },
            pose(-0.3, 0.0, 0.7, 0.0, 0.0, 0.0),
        )
        .unwrap(),
    ];
    for (base, seed) in [
        (BaseKind::Omnidirectional, 4),
        (BaseKind::Differential, 5),
        (BaseKind::None, 6),
    ] {
        let (self_rows, obstacle_rows) =
            check_rows_by_finite_differences(&collision, base, &scene, 40, seed);
        assert!(
            self_rows > 20 && obstacle_rows > 20,
            "{base:?}: {self_rows} self, {obstacle_rows} obstacle rows"
        );
    }
}

#[test]
fn root_bodies_get_only_base_columns_against_obstacles() {
    let (_, _, _, collision) = mbot();
    let wall = Obstacle::new(
        "wall",
        CollisionShape::Box {
            size: [0.1, 2.0, 2.0],
        },
        pose(0.4, 0.0, 0.5, 0.0, 0.0, 0.0),
    )
    .unwrap();
    let mut ws = CollisionWorkspace::new(&collision, BaseKind::Omnidirectional, 1);
    ws.compute_proximities(&collision, &[0.0; 7], std::slice::from_ref(&wall), 0.1)
        .unwrap();
    let (p, row) = ws
        .damper_rows()
        .find(|(p, _)| {
            p.pair
                == PairKind::Obstacle {
                    body: 0,
                    obstacle: 0,
                }
        })
        .expect("the base is 5 cm from the wall");
    assert_eq!(collision.bodies()[0].link(), "base_link");
    assert!((p.distance - 0.05).abs() < 1e-9, "{}", p.distance);
    // Driving forward (+x) closes the gap at 1 m/s per m/s; the arm cannot.
    assert!(row[..7].iter().all(|&c| c == 0.0));
    assert!(
        (row[7] + 1.0).abs() < 1e-9 && row[8].abs() < 1e-9,
        "{row:?}"
    );
}

fn clearance_of(collision: &CollisionModel, q: &[f64]) -> (f64, String) {
    let mut ws = CollisionWorkspace::new(collision, BaseKind::Omnidirectional, 0);
    let c = ws.compute_clearance(collision, q, &[]).unwrap();
    let closest = ws
        .proximities()
        .iter()
        .find(|p| Some(p.pair) == c.closest)
        .map(|p| format!("{:?}", p.names(collision, &[])))
        .unwrap_or_default();
    assert_eq!(c.is_colliding(), c.min_distance <= 0.0);
    (c.min_distance, closest)
}

#[test]
fn mbot_candle_pregrasp_and_zero_keep_two_centimetres_on_every_pair() {
    let (config, _, chain, collision) = mbot();
    for name in ["candle", "pregrasp", "pregrasp_low", "low"] {
        let q = config.configuration(name, &chain).unwrap();
        let (d, pair) = clearance_of(&collision, &q);
        assert!(d >= 0.02, "{name}: {pair} at {d} m");
    }
    let (d, pair) = clearance_of(&collision, &[0.0; 7]);
    assert!(d >= 0.02, "q = 0: {pair} at {d} m");
}

#[test]
fn mbot_arm_folded_into_the_torso_is_colliding() {
    let (_, _, _, collision) = mbot();
    // Arm raised (joint1), elbow folded back over the shoulder toward the torso.
    let q = [0.0, -1.5, 0.0, -1.25, 0.0, -1.25, 1.25];
    let mut ws = CollisionWorkspace::new(&collision, BaseKind::Omnidirectional, 0);
    let c = ws.compute_clearance(&collision, &q, &[]).unwrap();
    assert!(c.is_colliding());
    let torso = ws
        .proximities()
        .iter()
        .filter(|p| p.names(&collision, &[]).0 == "torso_link")
        .map(|p| p.distance)
        .fold(f64::INFINITY, f64::min);
    assert!(torso < -0.05, "deepest torso contact {torso}");
    // The dampers see it at any detection distance.
    assert!(
        ws.compute_proximities(&collision, &q, &[], 0.0)
            .unwrap()
            .iter()
            .any(|p| p.distance < 0.0)
    );
}

/// The pairs robots/mbot.yaml disables either never come within 5 mm inside the
/// joint limits or touch in most configurations (checked on a model without them).
#[test]
fn mbot_disabled_pairs_never_collide_or_always_touch() {
    let (config, model, chain, _) = mbot();
    let everything = CollisionModel::new(&model, &chain, &CollisionOptions::default()).unwrap();
    let bodies = everything.bodies();
    let disabled: Vec<usize> = everything
        .self_collision_pairs()
        .iter()
        .enumerate()
        .filter(|(_, [a, b])| {
            config.disabled_collision_pairs.iter().any(|p| {
                let [x, y] = &p.links;
                (bodies[*a].link() == x && bodies[*b].link() == y)
                    || (bodies[*a].link() == y && bodies[*b].link() == x)
            })
        })
        .map(|(i, _)| i)
        .collect();
    assert_eq!(config.disabled_collision_pairs.len(), 9);
    // elbow_yaw–wrist_roll covers two bodies on the wrist (wrist and gripper).
    assert_eq!(disabled.len(), 10);
    let limits = chain.position_limits();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let samples = 4000;
    let mut min = vec![f64::INFINITY; disabled.len()];
    let mut touching = vec![0usize; disabled.len()];
    let mut ws = CollisionWorkspace::new(&everything, BaseKind::None, 0);
    for _ in 0..samples {
        let q: Vec<f64> = limits
            .iter()
            .map(|l| rng.random_range(l.lower..l.upper))
            .collect();
        ws.compute_clearance(&everything, &q, &[]).unwrap();
        for (k, &i) in disabled.iter().enumerate() {
            let [a, b] = everything.self_collision_pairs()[i];
            let d = ws
                .proximities()
                .iter()
                .find(|p| {
                    p.pair
                        == PairKind::SelfCollision {
                            body_a: a,
                            body_b: b,
                        }
                })
                .unwrap()
                .distance;
            min[k] = min[k].min(d);
            touching[k] += usize::from(d <= 0.0);
        }
    }
    for (k, &i) in disabled.iter().enumerate() {
        let [a, b] = everything.self_collision_pairs()[i];
        let names = (bodies[a].link(), bodies[b].link());
        let always = touching[k] as f64 / samples as f64 > 0.9;
        assert!(
            min[k] > 0.005 || always,
            "{names:?}: min {} m, touching {}/{samples}",
            min[k],
            touching[k]
        );
    }
}

/// The planner's check `is_clear(q, clearance)` says what the exact pass says: every
/// pair at least `clearance` apart (self pairs only when asked), on random MBot
/// configurations in the table scene — many of them overlapping — and with the scene
/// seen from a displaced base, as the moved obstacles of the exact pass.
#[test]
fn is_clear_agrees_with_the_exact_clearance_pass() {
    let (_, _, chain, collision) = mbot();
    let scene = table_scene();
    let mut ws = CollisionWorkspace::new(&collision, BaseKind::Omnidirectional, scene.len());
    let mut exact = CollisionWorkspace::new(&collision, BaseKind::Omnidirectional, scene.len());
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let limits = chain.position_limits();
    let (mut clear, mut blocked) = (0, 0);
    for k in 0..400 {
        let q: Vec<f64> = limits
            .iter()
            .map(|l| rng.random_range(l.lower..l.upper))
            .collect();
        let moved_t_base = if k % 2 == 0 {
            IsometryMatrix3::identity()
        } else {
            pose(
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                0.0,
                0.0,
                0.0,
                rng.random_range(-0.5..0.5),
            )
        };
        let moved: Vec<Obstacle> = scene
            .iter()
            .map(|o| Obstacle::new(o.name(), o.shape().clone(), moved_t_base * o.pose()).unwrap())
            .collect();
        let clearance = [0.0, 0.01, 0.05][k % 3];
        let self_pairs = k % 5 != 0;
        exact.compute_clearance(&collision, &q, &moved).unwrap();
        let expected = exact.proximities().iter().all(|p| {
            (!self_pairs && matches!(p.pair, PairKind::SelfCollision { .. }))
                || (p.distance > 0.0 && p.distance >= clearance)
        });
        let got = ws
            .is_clear(&collision, &q, &scene, &moved_t_base, clearance, self_pairs)
            .unwrap();
        // Within parry's GJK tolerance of the boundary either answer is right.
        let margin = exact
            .proximities()
            .iter()
            .filter(|p| self_pairs || !matches!(p.pair, PairKind::SelfCollision { .. }))
            .map(|p| (p.distance - clearance).abs().min(p.distance.abs()))
            .fold(f64::INFINITY, f64::min);
        if margin > 1e-9 {
            assert_eq!(got, expected, "configuration {k}: {q:?}");
        }
        if expected {
            clear += 1;
        } else {
            blocked += 1;
        }
    }
    assert!(clear > 40 && blocked > 40, "{clear} clear, {blocked} not");
    assert!(
        ws.is_clear(
            &collision,
            &[0.0; 2],
            &scene,
            &IsometryMatrix3::identity(),
            0.0,
            true
        )
        .is_err()
    );
    assert!(
        ws.is_clear(
            &collision,
            &vec![0.0; chain.dof()],
            &scene,
            &IsometryMatrix3::identity(),
            f64::NAN,
            true
        )
        .is_err()
    );
}

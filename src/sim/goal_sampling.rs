//! Goal poses of the paper's protocol (§VIII): positions uniform in boxes of the
//! base frame, orientations uniformly random or "realistic" around a nominal grasp.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::RngExt;

/// An axis-aligned box in the base frame (m): `[x] × [y] × [z]`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GoalBox {
    /// x range (forward), m.
    pub x: [f64; 2],
    /// y range (left), m.
    pub y: [f64; 2],
    /// z range (up, from the floor), m.
    pub z: [f64; 2],
}

impl GoalBox {
    /// A point drawn uniformly inside the box.
    pub fn sample(&self, rng: &mut impl RngExt) -> Vector3<f64> {
        let u = |rng: &mut dyn FnMut() -> f64, [a, b]: [f64; 2]| a + (b - a) * rng();
        let mut draw = || rng.random::<f64>();
        Vector3::new(
            u(&mut draw, self.x),
            u(&mut draw, self.y),
            u(&mut draw, self.z),
        )
    }

    /// Whether `p` lies inside the box.
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        let within = |v: f64, [a, b]: [f64; 2]| v >= a && v <= b;
        within(p.x, self.x) && within(p.y, self.y) && within(p.z, self.z)
    }
}

/// How goal orientations are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OrientationRule {
    /// Uniformly distributed over SO(3) (Shoemake's method).
    Random,
    /// `Rz(yaw)·Ry(pitch)·Rx(roll)·nominal`, with roll, pitch and yaw uniform in
    /// the given ranges (radians), the rotations about the base frame's axes: the
    /// paper's "realistic" orientations (roll 0°, pitch ±3°, yaw ±90°).
    Realistic {
        /// The nominal grasp orientation, base frame.
        nominal: UnitQuaternion<f64>,
        /// Roll range (rad).
        roll: [f64; 2],
        /// Pitch range (rad).
        pitch: [f64; 2],
        /// Yaw range (rad).
        yaw: [f64; 2],
    },
    /// Always the same orientation (the paper's real-robot runs).
    Fixed(UnitQuaternion<f64>),
}

impl OrientationRule {
    /// The paper's realistic rule around `nominal`: roll 0°, pitch ±3°, yaw ±90°.
    pub fn paper_realistic(nominal: UnitQuaternion<f64>) -> Self {
        let deg = std::f64::consts::PI / 180.0;
        Self::Realistic {
            nominal,
            roll: [0.0, 0.0],
            pitch: [-3.0 * deg, 3.0 * deg],
            yaw: [-90.0 * deg, 90.0 * deg],
        }
    }

    /// One orientation drawn by the rule.
    pub fn sample(&self, rng: &mut impl RngExt) -> UnitQuaternion<f64> {
        match *self {
            Self::Random => uniform_rotation(rng),
            Self::Realistic {
                nominal,
                roll,
                pitch,
                yaw,
            } => {
                let mut u = |[a, b]: [f64; 2]| a + (b - a) * rng.random::<f64>();
                let (r, p, y) = (u(roll), u(pitch), u(yaw));
                UnitQuaternion::from_euler_angles(r, p, y) * nominal
            }
            Self::Fixed(q) => q,
        }
    }
}

/// A rotation drawn uniformly over SO(3) (K. Shoemake, "Uniform random rotations", 1992).
pub fn uniform_rotation(rng: &mut impl RngExt) -> UnitQuaternion<f64> {
    use std::f64::consts::TAU;
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let q = nalgebra::Quaternion::new(
        b * (TAU * u3).cos(),
        a * (TAU * u2).sin(),
        a * (TAU * u2).cos(),
        b * (TAU * u3).sin(),
    );
    UnitQuaternion::new_normalize(q)
}

/// A goal pose from a box and an orientation rule.
pub fn sample_goal(
    boxes: &[GoalBox],
    rule: &OrientationRule,
    rng: &mut impl RngExt,
) -> Isometry3<f64> {
    let b = &boxes[rng.random_range(0..boxes.len())];
    Isometry3::from_parts(Translation3::from(b.sample(rng)), rule.sample(rng))
}

//! Our primitives as parry shapes, and nalgebra ↔ glam conversions at the boundary.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{IsometryMatrix3, Rotation3, Vector3};
use parry3d_f64::math::{Matrix, Pose, Rotation, Vector};
use parry3d_f64::query::{self, Contact};
use parry3d_f64::shape::{Ball, Cuboid, Cylinder, HalfSpace, Shape};

use crate::model::CollisionShape;

/// A [`CollisionShape`] as the parry shape that measures it (no allocation).
#[derive(Debug, Clone, Copy)]
pub(super) enum Primitive {
    Ball(Ball),
    Cuboid(Cuboid),
    /// Parry's cylinder axis is its local `y`; see [`Primitive::needs_axis_turn`].
    Cylinder(Cylinder),
    HalfSpace(HalfSpace),
}

impl Primitive {
    pub(super) fn of(shape: &CollisionShape) -> Self {
        match *shape {
            CollisionShape::Box { size: [x, y, z] } => {
                Self::Cuboid(Cuboid::new(Vector::new(0.5 * x, 0.5 * y, 0.5 * z)))
            }
            CollisionShape::Cylinder { radius, length } => {
                Self::Cylinder(Cylinder::new(0.5 * length, radius))
            }
            CollisionShape::Sphere { radius } => Self::Ball(Ball::new(radius)),
            CollisionShape::Plane => Self::HalfSpace(HalfSpace::new(Vector::Z)),
        }
    }

    pub(super) fn as_shape(&self) -> &dyn Shape {
        match self {
            Self::Ball(s) => s,
            Self::Cuboid(s) => s,
            Self::Cylinder(s) => s,
            Self::HalfSpace(s) => s,
        }
    }

    /// The parry pose of a primitive whose own (URDF-convention) frame is at
    /// `base_t_shape`: cylinders turn by +90° about x so that parry's `y` axis
    /// lies along the URDF cylinder's `z`.
    pub(super) fn parry_pose(&self, base_t_shape: &IsometryMatrix3<f64>) -> Pose {
        match self {
            Self::Cylinder(_) => {
                let turn = Rotation3::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2);
                to_pose(
                    &base_t_shape.translation.vector,
                    &(base_t_shape.rotation * turn),
                )
            }
            _ => to_pose(&base_t_shape.translation.vector, &base_t_shape.rotation),
        }
    }
}

/// The contact between `a` at `pose_a` and `b` at `pose_b` when their distance is
/// at most `prediction` (m): parry's `contact`, with the points, normal and
/// signed distance of a toward b.
///
/// A half-space is always passed to parry first: parry3d-f64 0.31's dispatch of
/// (support map, half-space) applies the relative pose the wrong way round (a box
/// 0.5 m above a floor comes back 1.1 m deep), while (half-space, support map) is
/// right; the result is flipped back.
pub(super) fn contact(
    pose_a: &Pose,
    a: &Primitive,
    pose_b: &Pose,
    b: &Primitive,
    prediction: f64,
) -> Option<Contact> {
    let found = match b {
        Primitive::HalfSpace(_) => {
            query::contact(pose_b, b.as_shape(), pose_a, a.as_shape(), prediction)
                .map(|c| c.map(Contact::flipped))
        }
        _ => query::contact(pose_a, a.as_shape(), pose_b, b.as_shape(), prediction),
    };
    // Every pair of our primitives is supported; `Err` cannot happen.
    found.ok().flatten()
}

/// Whether `a` at `pose_a` and `b` at `pose_b` are farther apart than `clearance` (m,
/// ≥ 0): parry's `closest_points` with `clearance` as its margin, whose GJK stops as
/// soon as it has shown the gap wider than that — a clearance test costs a fraction
/// of parry's exact `distance`. A half-space is passed first, as in [`contact`].
pub(super) fn farther_than(
    pose_a: &Pose,
    a: &Primitive,
    pose_b: &Pose,
    b: &Primitive,
    clearance: f64,
) -> bool {
    let found = match b {
        Primitive::HalfSpace(_) => {
            query::closest_points(pose_b, b.as_shape(), pose_a, a.as_shape(), clearance)
        }
        _ => query::closest_points(pose_a, a.as_shape(), pose_b, b.as_shape(), clearance),
    };
    // Every pair of our primitives is supported; `Err` cannot happen (and would not pass).
    matches!(found, Ok(query::ClosestPoints::Disjoint))
}

fn to_pose(t: &Vector3<f64>, r: &Rotation3<f64>) -> Pose {
    let m = r.matrix();
    let column = |c: usize| Vector::new(m[(0, c)], m[(1, c)], m[(2, c)]);
    let rotation = Rotation::from_mat3(&Matrix::from_cols(column(0), column(1), column(2)));
    Pose::from_parts(Vector::new(t.x, t.y, t.z), rotation)
}

pub(super) fn to_vector3(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

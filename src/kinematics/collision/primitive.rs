//! Our shapes as parry shapes, and nalgebra ↔ glam conversions at the boundary.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{IsometryMatrix3, Point3, Rotation3, Vector3};
use parry3d_f64::math::{Matrix, Pose, Rotation, Vector};
use parry3d_f64::query::{self, Contact};
use parry3d_f64::shape::{Ball, Cuboid, Cylinder, HalfSpace, Shape};

use crate::model::{CollisionShape, ConvexMesh, ExactMesh};

/// A [`CollisionShape`] as the parry shape that measures it (cloning one allocates
/// nothing: a mesh's data are shared).
#[derive(Debug, Clone)]
pub(super) enum Primitive {
    Ball(Ball),
    Cuboid(Cuboid),
    /// Parry's cylinder axis is its local `y`; see [`Primitive::parry_pose`].
    Cylinder(Cylinder),
    HalfSpace(HalfSpace),
    /// A mesh's convex hull (parry's `ConvexPolyhedron`, a support map: GJK as the
    /// primitives).
    Hull(ConvexMesh),
    /// An exact triangle mesh (a composite shape: a tree walk over its triangles).
    Exact(ExactMesh),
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
            CollisionShape::ConvexMesh(ref m) => Self::Hull(m.clone()),
            CollisionShape::ExactMesh(ref m) => Self::Exact(m.clone()),
        }
    }

    pub(super) fn as_shape(&self) -> &dyn Shape {
        match self {
            Self::Ball(s) => s,
            Self::Cuboid(s) => s,
            Self::Cylinder(s) => s,
            Self::HalfSpace(s) => s,
            Self::Hull(m) => m.parry(),
            Self::Exact(m) => m.parry(),
        }
    }

    /// The half-diagonal of its local box (m; infinite for a half-space): which of two
    /// meshes is the larger.
    fn extent(&self) -> f64 {
        match self {
            Self::Exact(m) => {
                let [x, y, z] = m.local_bounds().half_extents;
                (x * x + y * y + z * z).sqrt()
            }
            Self::HalfSpace(_) => f64::INFINITY,
            other => other.as_shape().compute_local_bounding_sphere().radius,
        }
    }

    /// A point inside the solid (world frame) for the containment test of exact meshes:
    /// a primitive's centre, a mesh's first vertex; `None` for a half-space.
    fn inner_point(&self, pose: &Pose) -> Option<Vector> {
        match self {
            Self::HalfSpace(_) => None,
            Self::Hull(m) => m.parry().points().first().map(|p| pose.transform_point(*p)),
            Self::Exact(m) => m
                .parry()
                .vertices()
                .first()
                .map(|p| pose.transform_point(*p)),
            _ => Some(pose.translation),
        }
    }

    /// Whether the closed exact mesh `self` at `pose` holds the point `p` (world frame).
    fn holds(&self, pose: &Pose, p: Vector) -> bool {
        match self {
            Self::Exact(m) => {
                let local = pose.inverse_transform_point(p);
                m.contains_local_point(&Point3::new(local.x, local.y, local.z))
            }
            _ => false,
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
    if matches!(a, Primitive::Exact(_)) || matches!(b, Primitive::Exact(_)) {
        return exact_contact(pose_a, a, pose_b, b, prediction);
    }
    let found = match b {
        Primitive::HalfSpace(_) => {
            query::contact(pose_b, b.as_shape(), pose_a, a.as_shape(), prediction)
                .map(|c| c.map(Contact::flipped))
        }
        _ => query::contact(pose_a, a.as_shape(), pose_b, b.as_shape(), prediction),
    };
    // Every pair of our shapes is supported; `Err` cannot happen.
    found.ok().flatten()
}

/// [`contact`] of a pair with an exact mesh: parry's `closest_points`, whose search of
/// the mesh's triangle tree is best-first (its `contact` with an unbounded prediction
/// measures every triangle), then, only for a pair whose surfaces meet, its `contact`
/// for the depth; then the containment test. A half-space is passed first, as in
/// [`contact`].
fn exact_contact(
    pose_a: &Pose,
    a: &Primitive,
    pose_b: &Pose,
    b: &Primitive,
    prediction: f64,
) -> Option<Contact> {
    // The mesh with the larger box first: the triangle tree searched best-first is then
    // bounded against the smaller box of the other, which prunes far more of it.
    let flip = matches!(b, Primitive::HalfSpace(_))
        || (matches!(a, Primitive::Exact(_)) && b.extent() > a.extent());
    let ((p1, s1), (p2, s2)) = if flip {
        ((pose_b, b), (pose_a, a))
    } else {
        ((pose_a, a), (pose_b, b))
    };
    let found = query::closest_points(p1, s1.as_shape(), p2, s2.as_shape(), prediction).ok()?;
    let c = match found {
        query::ClosestPoints::Disjoint => return None,
        query::ClosestPoints::WithinMargin(w1, w2) => {
            let gap = w2 - w1;
            let dist = gap.length();
            let normal = if dist > 0.0 { gap / dist } else { Vector::Z };
            Contact::new(w1, w2, normal, -normal, dist)
        }
        query::ClosestPoints::Intersecting => {
            query::contact(p1, s1.as_shape(), p2, s2.as_shape(), 0.0)
                .ok()
                .flatten()?
        }
    };
    let mut c = if flip { c.flipped() } else { c };
    if c.dist > 0.0 && inside(pose_a, a, pose_b, b) {
        // One solid inside a closed exact mesh: the surfaces are apart, the solids
        // overlap at least that deep.
        c.dist = -c.dist;
    }
    Some(c)
}

/// Whether `b` lies inside the closed exact mesh `a` or `a` inside `b` (tested at one
/// inner point: when the surfaces do not meet, one point inside means all inside).
fn inside(pose_a: &Pose, a: &Primitive, pose_b: &Pose, b: &Primitive) -> bool {
    let inner = |s: &Primitive, pose: &Pose| s.inner_point(pose);
    inner(b, pose_b).is_some_and(|p| a.holds(pose_a, p))
        || inner(a, pose_a).is_some_and(|p| b.holds(pose_b, p))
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
    // Every pair of our shapes is supported; `Err` cannot happen (and would not pass).
    matches!(found, Ok(query::ClosestPoints::Disjoint)) && !inside(pose_a, a, pose_b, b)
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

//! Oriented bounding boxes of the collision primitives, and the separating-axis lower
//! bound on the distance between two of them: a pair shown farther apart than a pass
//! needs is skipped without parry's GJK.
//!
//! The bounding-sphere test before it is loose for the arm's long, thin links (a
//! forearm box 5 cm thick has a sphere 15 cm in radius): of the ~80 pairs a tick that
//! passed it beside a table, about a third were farther apart than the detection
//! distance, and each cost a full GJK run to say so. The box test is written here
//! rather than taken from parry: parry's `Aabb` is axis-aligned (in the base frame a
//! link's box is turned), and its SAT helpers return penetration axes, not a distance
//! bound.

use nalgebra::{IsometryMatrix3, Vector3};

use crate::model::CollisionShape;

/// A box that contains a primitive: its centre and unit axes in the base frame, and its
/// half-extents along them (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct OrientedBox {
    centre: Vector3<f64>,
    axes: [Vector3<f64>; 3],
    half: [f64; 3],
}

impl OrientedBox {
    /// The box around `shape` whose own (URDF-convention) frame is at `base_t_shape`:
    /// the box itself, a cylinder's box (its axis along the frame's `z`), a sphere's
    /// cube, a mesh's box along its frame's axes. `None` for a plane (unbounded).
    pub(super) fn around(
        shape: &CollisionShape,
        base_t_shape: &IsometryMatrix3<f64>,
    ) -> Option<Self> {
        let (half, offset) = match *shape {
            CollisionShape::Box { size: [x, y, z] } => ([0.5 * x, 0.5 * y, 0.5 * z], None),
            CollisionShape::Cylinder { radius, length } => ([radius, radius, 0.5 * length], None),
            CollisionShape::Sphere { radius } => ([radius; 3], None),
            CollisionShape::Plane => return None,
            // A mesh's box in its own frame, computed once when it was loaded.
            CollisionShape::ConvexMesh(ref m) => {
                let b = m.local_bounds();
                (b.half_extents, Some(b.centre))
            }
            CollisionShape::ExactMesh(ref m) => {
                let b = m.local_bounds();
                (b.half_extents, Some(b.centre))
            }
        };
        let r = base_t_shape.rotation.matrix();
        let centre = match offset {
            Some(c) => base_t_shape.translation.vector + base_t_shape.rotation * c,
            None => base_t_shape.translation.vector,
        };
        Some(Self {
            centre,
            axes: [
                r.column(0).into_owned(),
                r.column(1).into_owned(),
                r.column(2).into_owned(),
            ],
            half,
        })
    }

    /// A lower bound (m) on the distance between any two sets inside `self` and
    /// `other`: the widest gap between their projections on the six face normals (the
    /// separating-axis test; ≤ 0 when the projections overlap on all of them). The
    /// projections of two sets are never farther apart than the sets themselves.
    pub(super) fn gap_to(&self, other: &Self) -> f64 {
        let d = other.centre - self.centre;
        // |a_i · b_j|: how much of each box's extent shows along the other's axes.
        let mut cross = [[0.0; 3]; 3];
        for (i, a) in self.axes.iter().enumerate() {
            for (j, b) in other.axes.iter().enumerate() {
                cross[i][j] = a.dot(b).abs();
            }
        }
        let mut gap = f64::NEG_INFINITY;
        for ((axis, half), row) in self.axes.iter().zip(self.half).zip(&cross) {
            let reach_b: f64 = other.half.iter().zip(row).map(|(h, c)| h * c).sum();
            gap = gap.max(axis.dot(&d).abs() - half - reach_b);
        }
        for (j, (axis, half)) in other.axes.iter().zip(other.half).enumerate() {
            let reach_a: f64 = self
                .half
                .iter()
                .zip(&cross)
                .map(|(h, row)| h * row[j])
                .sum();
            gap = gap.max(axis.dot(&d).abs() - half - reach_a);
        }
        gap
    }
}

/// How far (m) beyond a pass's reach a box gap must be before the pair is skipped:
/// parry's GJK measures a distance to ~1e-10 m, so a pair this far out could never
/// have been reported (the skip changes no result, only the work).
pub(super) const SKIP_MARGIN: f64 = 1e-6;

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Translation3};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_shape(rng: &mut ChaCha8Rng) -> CollisionShape {
        match rng.random_range(0..3) {
            0 => CollisionShape::Box {
                size: [
                    rng.random_range(0.01..0.5),
                    rng.random_range(0.01..0.5),
                    rng.random_range(0.01..0.5),
                ],
            },
            1 => CollisionShape::Cylinder {
                radius: rng.random_range(0.01..0.2),
                length: rng.random_range(0.01..0.6),
            },
            _ => CollisionShape::Sphere {
                radius: rng.random_range(0.01..0.3),
            },
        }
    }

    fn random_pose(rng: &mut ChaCha8Rng) -> IsometryMatrix3<f64> {
        IsometryMatrix3::from_parts(
            Translation3::new(
                rng.random_range(-0.6..0.6),
                rng.random_range(-0.6..0.6),
                rng.random_range(-0.6..0.6),
            ),
            Rotation3::from_euler_angles(
                rng.random_range(-3.2..3.2),
                rng.random_range(-1.6..1.6),
                rng.random_range(-3.2..3.2),
            ),
        )
    }

    #[test]
    fn the_gap_never_exceeds_the_exact_distance_and_is_tight_for_aligned_boxes() {
        use super::super::primitive::{Primitive, contact};
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut skipped, mut far) = (0, 0);
        for _ in 0..5000 {
            let (sa, sb) = (random_shape(&mut rng), random_shape(&mut rng));
            let (ta, tb) = (random_pose(&mut rng), random_pose(&mut rng));
            let (pa, pb) = (Primitive::of(&sa), Primitive::of(&sb));
            let exact = contact(&pa.parry_pose(&ta), &pa, &pb.parry_pose(&tb), &pb, 10.0)
                .expect("within 10 m")
                .dist;
            let gap = OrientedBox::around(&sa, &ta)
                .unwrap()
                .gap_to(&OrientedBox::around(&sb, &tb).unwrap());
            assert!(
                gap <= exact.max(0.0) + 1e-9,
                "gap {gap} > distance {exact}: {sa:?} {ta} {sb:?} {tb}"
            );
            if exact > 0.05 {
                far += 1;
                skipped += usize::from(gap > 0.05);
            }
        }
        // Not vacuous: the bound skips most of the pairs it may.
        assert!(far > 1000 && skipped * 2 > far, "{skipped} of {far}");
        // Two boxes side by side along x, 0.1 m apart: the bound is the distance.
        let a = CollisionShape::Box {
            size: [0.2, 0.2, 0.2],
        };
        let ta = IsometryMatrix3::identity();
        let tb = IsometryMatrix3::translation(0.3, 0.05, 0.0);
        let gap = OrientedBox::around(&a, &ta)
            .unwrap()
            .gap_to(&OrientedBox::around(&a, &tb).unwrap());
        assert!((gap - 0.1).abs() < 1e-12, "{gap}");
        assert!(OrientedBox::around(&CollisionShape::Plane, &ta).is_none());
    }
}

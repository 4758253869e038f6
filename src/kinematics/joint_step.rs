//! How each joint of a chain moves the running frame during FK, precomputed
//! once per chain so that the per-call work skips what is known to be trivial.
//!
//! Most URDF joints have an axis along ±x, ±y or ±z of their frame and a
//! placement without rotation (`rpy="0 0 0"`). For those, multiplying the
//! running rotation by the joint's rotation only mixes two of its columns, and
//! the placement only moves the origin. Other joints take the general path.
//! Every path is the same rigid-body formula as KDL's, so results agree with it
//! to rounding (≈ 1e-16).

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Unit, Vector3};

use crate::model::{Joint, JointKind};

/// One of the frame's coordinate axes, with a sign.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AlignedAxis {
    /// 0, 1 or 2 for x, y, z.
    index: usize,
    /// +1.0 or −1.0.
    sign: f64,
}

impl AlignedAxis {
    /// The axis if `axis` is exactly ±x, ±y or ±z.
    fn of(axis: &Vector3<f64>) -> Option<Self> {
        let index = axis.iamax();
        let others_zero = (0..3).all(|i| i == index || axis[i] == 0.0);
        (others_zero && axis[index].abs() == 1.0).then(|| Self {
            index,
            sign: axis[index].signum(),
        })
    }
}

/// The joint's own motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Motion {
    /// Rotation about ±x, ±y or ±z.
    RotateAligned(AlignedAxis),
    /// Rotation about a unit axis.
    Rotate(Vector3<f64>),
    /// Translation along ±x, ±y or ±z.
    TranslateAligned(AlignedAxis),
    /// Translation along a unit axis.
    Translate(Vector3<f64>),
}

/// The precomputed FK step of one movable joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct JointStep {
    placement_translation: Vector3<f64>,
    /// `None` when the placement has no rotation.
    placement_rotation: Option<Matrix3<f64>>,
    motion: Motion,
}

/// Rotates columns `i` and `j` of `m` by the angle whose cosine and sine are
/// `c`, `s`: `m_i ← c·m_i + s·m_j`, `m_j ← −s·m_i + c·m_j`. This is `m · R`
/// for a rotation `R` about the third axis `k` with (i, j, k) cyclic.
#[inline(always)]
fn rotate_columns(m: &mut Matrix3<f64>, i: usize, j: usize, c: f64, s: f64) {
    for r in 0..3 {
        let a = m[(r, i)];
        let b = m[(r, j)];
        m[(r, i)] = c * a + s * b;
        m[(r, j)] = c * b - s * a;
    }
}

impl JointStep {
    /// The step of `joint`.
    pub(crate) fn new(joint: &Joint) -> Self {
        let placement = joint.placement();
        let rotation = *placement.rotation.matrix();
        let axis = joint.axis().into_inner();
        let aligned = AlignedAxis::of(&axis);
        let motion = match (joint.kind(), aligned) {
            (JointKind::Revolute | JointKind::Continuous, Some(a)) => Motion::RotateAligned(a),
            (JointKind::Revolute | JointKind::Continuous, None) => Motion::Rotate(axis),
            (JointKind::Prismatic, Some(a)) => Motion::TranslateAligned(a),
            (JointKind::Prismatic, None) => Motion::Translate(axis),
        };
        Self {
            placement_translation: placement.translation.vector,
            placement_rotation: (rotation != Matrix3::identity()).then_some(rotation),
            motion,
        }
    }

    /// Moves `frame` (root_T_previous) through this joint's placement; returns
    /// the joint axis in the root frame. `frame` is then root_T_joint before
    /// the joint's motion.
    #[inline(always)]
    pub(crate) fn apply_placement(&self, frame: &mut IsometryMatrix3<f64>) -> Vector3<f64> {
        frame.translation.vector += frame.rotation.matrix() * self.placement_translation;
        if let Some(p) = &self.placement_rotation {
            // The product of two rotations is a rotation.
            let m = frame.rotation.matrix() * p;
            *frame.rotation.matrix_mut_unchecked() = m;
        }
        let m = frame.rotation.matrix();
        match self.motion {
            Motion::RotateAligned(a) | Motion::TranslateAligned(a) => m.column(a.index) * a.sign,
            Motion::Rotate(axis) | Motion::Translate(axis) => m * axis,
        }
    }

    /// Moves `frame` through the joint's own motion at position `q` (rad or m);
    /// `world_axis` is what [`JointStep::apply_placement`] returned.
    #[inline(always)]
    pub(crate) fn apply_motion(
        &self,
        frame: &mut IsometryMatrix3<f64>,
        world_axis: &Vector3<f64>,
        q: f64,
    ) {
        match self.motion {
            Motion::RotateAligned(a) => {
                let (s, c) = (a.sign * q).sin_cos();
                let (i, j) = ((a.index + 1) % 3, (a.index + 2) % 3);
                rotate_columns(frame.rotation.matrix_mut_unchecked(), i, j, c, s);
            }
            Motion::Rotate(axis) => {
                frame.rotation *= Rotation3::from_axis_angle(&Unit::new_unchecked(axis), q);
            }
            Motion::TranslateAligned(_) | Motion::Translate(_) => {
                frame.translation.vector += world_axis * q;
            }
        }
    }
}

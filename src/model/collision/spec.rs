//! YAML forms of collision geometry: a pose and the mesh replacements of a robot config.

use nalgebra::IsometryMatrix3;
use serde::Deserialize;

use super::shape::{CollisionShape, ShapeKind};
use crate::model::error::ModelError;
use crate::model::urdf::isometry_from_xyz_rpy;

/// A pose as written in YAML, like a URDF `<origin>`: `xyz` (m) and fixed-axis
/// `rpy` (rad: roll about x, then pitch about y, then yaw about z). Both default to zeros.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Translation (m).
    #[serde(default)]
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw (rad).
    #[serde(default)]
    pub rpy: [f64; 3],
}

impl PoseSpec {
    /// The transform, or `None` when a number is not finite.
    pub fn to_isometry(&self) -> Option<IsometryMatrix3<f64>> {
        isometry_from_xyz_rpy(self.xyz, self.rpy)
    }
}

/// A primitive that replaces a link's `<mesh>` collision geometry (robot config
/// key `collision_replacements`, by link name):
///
/// ```yaml
/// collision_replacements:
///   left_arm_wrist_roll: {shape: box, size: [0.06, 0.09, 0.1], origin: {xyz: [0, 0, 0.036]}}
/// ```
///
/// `origin` places the primitive in the link's frame (not relative to the mesh's
/// own `<origin>`). A plane is not allowed on a robot link.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionReplacement {
    /// `box`, `cylinder` or `sphere`.
    pub shape: ShapeKind,
    /// `[x, y, z]` full box extents, `[radius, length]` cylinder, `[radius]` sphere (m).
    pub size: Vec<f64>,
    /// Placement in the link frame.
    #[serde(default)]
    pub origin: PoseSpec,
}

impl CollisionReplacement {
    /// The shape and its `link_T_shape`; `owner` names the setting in errors.
    pub(super) fn resolve(
        &self,
        owner: &str,
    ) -> Result<(CollisionShape, IsometryMatrix3<f64>), ModelError> {
        let invalid = |field, reason| ModelError::InvalidShape {
            owner: owner.to_owned(),
            field,
            reason,
        };
        if self.shape == ShapeKind::Plane {
            return Err(invalid(
                "shape",
                "a plane cannot be a robot link's geometry (use box, cylinder or sphere)".into(),
            ));
        }
        shape_and_pose(self.shape, &self.size, &self.origin, "origin", invalid)
    }
}

/// The shape of a YAML `size` list and the transform of a [`PoseSpec`], with
/// `invalid(field, reason)` building the error for `size` or `pose_field`.
pub(super) fn shape_and_pose(
    kind: ShapeKind,
    size: &[f64],
    pose: &PoseSpec,
    pose_field: &'static str,
    invalid: impl Fn(&'static str, String) -> ModelError,
) -> Result<(CollisionShape, IsometryMatrix3<f64>), ModelError> {
    let shape = CollisionShape::from_size(kind, size).map_err(|r| invalid("size", r))?;
    let pose = pose
        .to_isometry()
        .ok_or_else(|| invalid(pose_field, "contains a non-finite number".into()))?;
    Ok((shape, pose))
}

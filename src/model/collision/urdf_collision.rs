//! A URDF's `<collision>` elements → primitives in their links' frames.

use std::collections::BTreeMap;

use nalgebra::IsometryMatrix3;

use super::shape::CollisionShape;
use super::spec::CollisionReplacement;
use crate::model::error::ModelError;
use crate::model::urdf::{RobotModel, isometry_from_xyz_rpy};

/// One primitive of a link, placed in the link's frame.
#[derive(Debug, Clone)]
pub(super) struct LinkGeometry {
    /// Index into [`RobotModel::link_names`].
    pub(super) link: usize,
    pub(super) shape: CollisionShape,
    /// `link_T_shape`.
    pub(super) link_t_shape: IsometryMatrix3<f64>,
}

/// Reads every link's boxes, cylinders and spheres. A link's `<mesh>` elements
/// are replaced (all together) by its entry in `replacements`, or skipped with a
/// warning naming the link; capsules are skipped with a warning too.
pub(super) fn read_link_geometry(
    model: &RobotModel,
    replacements: &BTreeMap<String, CollisionReplacement>,
    warnings: &mut Vec<String>,
) -> Result<Vec<LinkGeometry>, ModelError> {
    if let Some(unknown) = replacements.keys().find(|l| !model.has_link(l)) {
        return Err(ModelError::UnknownCollisionLink {
            setting: "collision_replacements".into(),
            link: unknown.clone(),
        });
    }
    let mut out = Vec::new();
    for (index, name) in model.link_names().iter().enumerate() {
        let replacement = replacements.get(name);
        let mut replaced = false;
        for (k, c) in model.link_collisions(index).iter().enumerate() {
            let owner = format!("link '{name}' <collision> {}", k + 1);
            let invalid = |field, reason| ModelError::InvalidShape {
                owner: owner.clone(),
                field,
                reason,
            };
            let shape = match c.geometry {
                urdf_rs::Geometry::Box { ref size } => CollisionShape::Box { size: size.0 },
                urdf_rs::Geometry::Cylinder { radius, length } => {
                    CollisionShape::Cylinder { radius, length }
                }
                urdf_rs::Geometry::Sphere { radius } => CollisionShape::Sphere { radius },
                urdf_rs::Geometry::Capsule { .. } => {
                    warnings.push(format!(
                        "link '{name}': <collision> {} is a capsule, which is not supported; skipped",
                        k + 1
                    ));
                    continue;
                }
                urdf_rs::Geometry::Mesh { ref filename, .. } => {
                    match replacement {
                        Some(r) if !replaced => {
                            let (shape, link_t_shape) =
                                r.resolve(&format!("collision_replacements: link '{name}'"))?;
                            out.push(LinkGeometry {
                                link: index,
                                shape,
                                link_t_shape,
                            });
                            replaced = true;
                        }
                        Some(_) => {}
                        None => warnings.push(format!(
                            "link '{name}': <collision> {} is a mesh ({filename}) with no primitive \
                             in collision_replacements; skipped (the link has no collision geometry there)",
                            k + 1
                        )),
                    }
                    continue;
                }
            };
            shape.check().map_err(|r| invalid("size", r))?;
            let link_t_shape = isometry_from_xyz_rpy(c.origin.xyz.0, c.origin.rpy.0)
                .ok_or_else(|| invalid("origin", "contains a non-finite number".into()))?;
            out.push(LinkGeometry {
                link: index,
                shape,
                link_t_shape,
            });
        }
        if replacement.is_some() && !replaced {
            warnings.push(format!(
                "collision_replacements: link '{name}' has no <mesh> collision; its replacement is unused"
            ));
        }
    }
    Ok(out)
}

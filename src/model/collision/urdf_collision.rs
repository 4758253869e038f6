//! A URDF's `<collision>` elements → shapes in their links' frames: primitives as
//! written, `<mesh>` elements as convex hulls (or decomposition parts), or the
//! primitives of the robot config's `collision_replacements`.

use std::collections::BTreeSet;

use nalgebra::IsometryMatrix3;

use super::collision_model::CollisionOptions;
use super::mesh::{MeshMode, convex_parts};
use super::shape::CollisionShape;
use crate::model::error::ModelError;
use crate::model::resource_uri::resolve_uri;
use crate::model::urdf::{RobotModel, isometry_from_xyz_rpy};

/// One shape of a link, placed in the link's frame.
#[derive(Debug, Clone)]
pub(super) struct LinkGeometry {
    /// Index into [`RobotModel::link_names`].
    pub(super) link: usize,
    /// Index of the `<collision>` element within the link (the parts of one mesh share it).
    pub(super) element: usize,
    pub(super) shape: CollisionShape,
    /// `link_T_shape`.
    pub(super) link_t_shape: IsometryMatrix3<f64>,
}

/// The links' geometry and what became of their meshes.
#[derive(Debug, Default)]
pub(super) struct ReadGeometry {
    pub(super) shapes: Vec<LinkGeometry>,
    /// Links with a mesh skipped (`skip_missing_meshes`).
    pub(super) skipped_links: BTreeSet<String>,
    /// Links whose meshes a `collision_replacements` primitive replaced.
    pub(super) replaced_links: BTreeSet<String>,
}

/// Reads every link's collision geometry. A link's `<mesh>` elements are replaced (all
/// together) by its entry in `collision_replacements`; otherwise each is loaded (see
/// [`CollisionOptions`]) — a mesh that cannot be is an error, or with
/// `skip_missing_meshes` a warning naming the link. Capsules are skipped with a warning.
pub(super) fn read_link_geometry(
    model: &RobotModel,
    options: &CollisionOptions,
    warnings: &mut Vec<String>,
) -> Result<ReadGeometry, ModelError> {
    let replacements = &options.replacements;
    let unknown = replacements
        .keys()
        .map(|l| ("collision_replacements", l))
        .chain(
            options
                .decomposition_links
                .iter()
                .map(|l| ("collision_decomposition_links", l)),
        )
        .find(|(_, l)| !model.has_link(l));
    if let Some((setting, link)) = unknown {
        return Err(ModelError::UnknownCollisionLink {
            setting: setting.into(),
            link: link.clone(),
        });
    }
    let env_path;
    let package_path = match &options.package_path {
        Some(p) => Some(p.as_str()),
        None => {
            env_path = std::env::var("ROS_PACKAGE_PATH").ok();
            env_path.as_deref()
        }
    };
    let mut out = ReadGeometry::default();
    for (index, name) in model.link_names().iter().enumerate() {
        let replacement = replacements.get(name);
        let mode = if options.decomposition_links.contains(name) {
            MeshMode::Decomposition
        } else {
            options.mesh_mode
        };
        let mut replaced = false;
        for (k, c) in model.link_collisions(index).iter().enumerate() {
            let owner = format!("link '{name}' <collision> {}", k + 1);
            let invalid = |field, reason| ModelError::InvalidShape {
                owner: owner.clone(),
                field,
                reason,
            };
            let link_t_shape = || {
                isometry_from_xyz_rpy(c.origin.xyz.0, c.origin.rpy.0)
                    .ok_or_else(|| invalid("origin", "contains a non-finite number".into()))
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
                urdf_rs::Geometry::Mesh {
                    ref filename,
                    scale,
                } => {
                    if let Some(r) = replacement {
                        if !replaced {
                            let (shape, link_t_shape) =
                                r.resolve(&format!("collision_replacements: link '{name}'"))?;
                            out.shapes.push(LinkGeometry {
                                link: index,
                                element: k,
                                shape,
                                link_t_shape,
                            });
                            out.replaced_links.insert(name.clone());
                            replaced = true;
                        }
                        continue;
                    }
                    let scale = scale.map_or([1.0; 3], |s| s.0);
                    let parts = resolve_uri(filename, model.source_dir(), package_path)
                        .and_then(|path| convex_parts(&path, scale, mode));
                    match parts {
                        Ok(parts) => {
                            let placement = link_t_shape()?;
                            out.shapes.extend(parts.iter().map(|p| LinkGeometry {
                                link: index,
                                element: k,
                                shape: CollisionShape::ConvexMesh(p.clone()),
                                link_t_shape: placement,
                            }));
                        }
                        Err(reason) if options.skip_missing_meshes => {
                            warnings.push(format!(
                                "link '{name}': collision mesh '{filename}' skipped \
                                 (collision_skip_missing_meshes): {reason}"
                            ));
                            out.skipped_links.insert(name.clone());
                        }
                        Err(reason) => {
                            return Err(ModelError::Mesh {
                                link: name.clone(),
                                uri: filename.clone(),
                                reason,
                            });
                        }
                    }
                    continue;
                }
            };
            shape.check().map_err(|r| invalid("size", r))?;
            out.shapes.push(LinkGeometry {
                link: index,
                element: k,
                shape,
                link_t_shape: link_t_shape()?,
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

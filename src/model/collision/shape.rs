//! Collision shapes, each in its own frame (metres): convex primitives, mesh hulls, and
//! (for the simulator's ground truth) exact triangle meshes.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::mesh::{ConvexMesh, ExactMesh, LocalBounds};

/// A collision shape in its own frame: a convex primitive centred on the origin, a
/// mesh's convex hull, or an exact triangle mesh.
///
/// Sizes are in metres. The frame is the one URDF uses for the same geometry:
/// a box's edges and a cylinder's axis are along the frame's axes, the
/// cylinder's axis is its local `z`; a mesh's frame is its `<collision><origin>`.
/// Cheap to clone (a mesh's data are shared).
#[derive(Debug, Clone, PartialEq)]
pub enum CollisionShape {
    /// A box with full extents `size = [x, y, z]` (m), centred on the origin.
    Box {
        /// Full extents along x, y and z (m), each positive.
        size: [f64; 3],
    },
    /// A cylinder with its axis along local `z`, centred on the origin
    /// (it spans `z ∈ [−length/2, length/2]`).
    Cylinder {
        /// Radius (m), positive.
        radius: f64,
        /// Length along the axis (m), positive.
        length: f64,
    },
    /// A sphere centred on the origin.
    Sphere {
        /// Radius (m), positive.
        radius: f64,
    },
    /// A half-space (obstacles only, e.g. a floor): the solid is `z ≤ 0` of its
    /// frame and the free side is above it, along the frame's `+z`.
    Plane,
    /// The convex hull of a URDF `<mesh>`, or one part of its convex decomposition
    /// (robot bodies only).
    ConvexMesh(ConvexMesh),
    /// The exact triangle mesh of a URDF `<mesh>` (robot bodies of an exact model only,
    /// [`crate::model::CollisionModel::with_exact_meshes`]: the simulator's ground truth).
    ExactMesh(ExactMesh),
}

/// The shape kinds, as spelled in YAML (`box`, `cylinder`, `sphere`, `plane`; `mesh`
/// names the two mesh shapes, which come from URDF `<mesh>` elements and have no YAML
/// size).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeKind {
    /// See [`CollisionShape::Box`]; size `[x, y, z]`, full extents (m).
    Box,
    /// See [`CollisionShape::Cylinder`]; size `[radius, length]` (m).
    Cylinder,
    /// See [`CollisionShape::Sphere`]; size `[radius]` (m).
    Sphere,
    /// See [`CollisionShape::Plane`]; size `[]`.
    Plane,
    /// [`CollisionShape::ConvexMesh`] or [`CollisionShape::ExactMesh`]; no YAML form.
    Mesh,
}

impl ShapeKind {
    /// The YAML spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Box => "box",
            Self::Cylinder => "cylinder",
            Self::Sphere => "sphere",
            Self::Plane => "plane",
            Self::Mesh => "mesh",
        }
    }

    /// What its `size` list holds, for error messages.
    fn size_layout(self) -> &'static str {
        match self {
            Self::Box => "[x, y, z] (full extents, m)",
            Self::Cylinder => "[radius, length] (m)",
            Self::Sphere => "[radius] (m)",
            Self::Plane => "[] (a plane has no size)",
            Self::Mesh => "nothing: meshes come from URDF <mesh> elements",
        }
    }
}

impl CollisionShape {
    /// The shape of `kind` from a YAML `size` list: `[x, y, z]` full box extents,
    /// `[radius, length]` for a cylinder, `[radius]` for a sphere, `[]` for a plane
    /// (metres). Errors (a sentence for the `size` field) when the count is wrong or
    /// a value is not a positive finite number.
    pub(crate) fn from_size(kind: ShapeKind, size: &[f64]) -> Result<Self, String> {
        let expected = match kind {
            ShapeKind::Box => 3,
            ShapeKind::Cylinder => 2,
            ShapeKind::Sphere => 1,
            ShapeKind::Plane => 0,
            ShapeKind::Mesh => {
                return Err(format!("a mesh takes {}", kind.size_layout()));
            }
        };
        if size.len() != expected {
            return Err(format!(
                "a {} takes {} values {}, got {}",
                kind.as_str(),
                expected,
                kind.size_layout(),
                size.len()
            ));
        }
        let shape = match kind {
            ShapeKind::Box => Self::Box {
                size: [size[0], size[1], size[2]],
            },
            ShapeKind::Cylinder => Self::Cylinder {
                radius: size[0],
                length: size[1],
            },
            ShapeKind::Sphere => Self::Sphere { radius: size[0] },
            ShapeKind::Plane | ShapeKind::Mesh => Self::Plane,
        };
        shape.check()?;
        Ok(shape)
    }

    /// The kind of primitive.
    pub fn kind(&self) -> ShapeKind {
        match self {
            Self::Box { .. } => ShapeKind::Box,
            Self::Cylinder { .. } => ShapeKind::Cylinder,
            Self::Sphere { .. } => ShapeKind::Sphere,
            Self::Plane => ShapeKind::Plane,
            Self::ConvexMesh(_) | Self::ExactMesh(_) => ShapeKind::Mesh,
        }
    }

    /// Checks that every size is a positive finite number; the error is a
    /// sentence naming the value (for the `size` field of an error).
    pub(crate) fn check(&self) -> Result<(), String> {
        let bad = |what: &str, v: f64| {
            (!(v.is_finite() && v > 0.0)).then(|| {
                format!(
                    "{} {what} is {v}; it must be a positive number (m)",
                    self.kind().as_str()
                )
            })
        };
        let problem = match *self {
            Self::Box { size: [x, y, z] } => bad("size x", x)
                .or_else(|| bad("size y", y))
                .or_else(|| bad("size z", z)),
            Self::Cylinder { radius, length } => {
                bad("radius", radius).or_else(|| bad("length", length))
            }
            Self::Sphere { radius } => bad("radius", radius),
            Self::Plane | Self::ConvexMesh(_) | Self::ExactMesh(_) => None,
        };
        problem.map_or(Ok(()), Err)
    }

    /// Radius (m) of the smallest sphere about the frame's origin that holds the
    /// shape; infinite for a plane.
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Self::Box { size: [x, y, z] } => 0.5 * (x * x + y * y + z * z).sqrt(),
            Self::Cylinder { radius, length } => radius.hypot(0.5 * length),
            Self::Sphere { radius } => radius,
            Self::Plane => f64::INFINITY,
            Self::ConvexMesh(ref m) => bound_about_origin(m.local_bounds()),
            Self::ExactMesh(ref m) => bound_about_origin(m.local_bounds()),
        }
    }

    /// A sphere holding the shape: its centre in the shape's frame and its radius (m).
    /// The origin and [`Self::bounding_radius`] for the primitives; for a mesh, the
    /// centre of its box (tighter for a mesh whose vertices lie away from its origin).
    pub fn bounding_sphere(&self) -> (Vector3<f64>, f64) {
        match self {
            Self::ConvexMesh(m) => (m.local_bounds().centre, m.local_bounds().radius),
            Self::ExactMesh(m) => (m.local_bounds().centre, m.local_bounds().radius),
            _ => (Vector3::zeros(), self.bounding_radius()),
        }
    }

    /// Whether it is a mesh shape ([`Self::ConvexMesh`], [`Self::ExactMesh`]).
    pub fn is_mesh(&self) -> bool {
        matches!(self, Self::ConvexMesh(_) | Self::ExactMesh(_))
    }
}

/// The radius about the frame's origin of a sphere holding `b`'s sphere.
fn bound_about_origin(b: &LocalBounds) -> f64 {
    b.centre.norm() + b.radius
}

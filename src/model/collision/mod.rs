//! Collision geometry: primitives and meshes from the URDF's `<collision>` elements
//! (and the robot config), what carries each one (chain segments, passive joints), the
//! self-collision pairs, and scene obstacles. Distances and damper rows are in [`crate::kinematics::CollisionWorkspace`].

mod collision_model;
pub mod mesh;
mod obstacle;
mod passive;
mod shape;
mod spec;
mod srdf;
mod urdf_collision;

pub use collision_model::{
    Attachment, BodyCounts, CollisionBody, CollisionModel, CollisionOptions, CollisionSummary,
};
pub use mesh::{ConvexMesh, ExactMesh, LocalBounds, MeshMode};
pub use obstacle::{Obstacle, ObstacleSpec};
pub(crate) use passive::{FrameParent, MimicSource};
pub use passive::{Mimic, PassiveJoint};
pub use shape::{CollisionShape, ShapeKind};
pub use spec::{CollisionReplacement, PoseSpec};

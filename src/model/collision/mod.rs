//! Collision geometry: primitives from the URDF's `<collision>` elements (and the
//! robot config), what carries each one, the self-collision pairs, and scene
//! obstacles. Distances and damper rows are in [`crate::kinematics::CollisionWorkspace`].

mod collision_model;
mod obstacle;
mod shape;
mod spec;
mod srdf;
mod urdf_collision;

pub use collision_model::{Attachment, CollisionBody, CollisionModel, CollisionOptions};
pub use obstacle::{Obstacle, ObstacleSpec};
pub use shape::{CollisionShape, ShapeKind};
pub use spec::{CollisionReplacement, PoseSpec};

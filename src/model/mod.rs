//! The immutable robot model: URDF parsing, serial chains, joint limits,
//! collision geometry and named configurations. Nothing here changes after loading; per-call data lives
//! in [`crate::kinematics::ChainWorkspace`].

mod base;
mod chain;
pub mod closest_name;
mod collision;
mod error;
mod joint;
pub mod resource_uri;
mod robot_config;
mod sampling;
mod urdf;

pub use base::BaseKind;
pub use chain::Chain;
/// Mesh loading and its limits (see [`collision::mesh`]).
pub use collision::mesh;
pub use collision::{
    Attachment, BodyCounts, CollisionBody, CollisionModel, CollisionOptions, CollisionReplacement,
    CollisionShape, CollisionSummary, ConvexMesh, ExactMesh, LocalBounds, MeshMode, Mimic,
    Obstacle, ObstacleSpec, PassiveJoint, PoseSpec, ShapeKind,
};
pub(crate) use collision::{FrameParent, MimicSource};
pub use error::ModelError;
pub use joint::{Joint, JointKind, PositionLimits, wrap_angle};
pub use robot_config::{DisableReason, DisabledPair, RobotConfig};
pub use sampling::{LimitRegion, SAMPLE_BOUND, fill_random_configuration};
pub use urdf::RobotModel;

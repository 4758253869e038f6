//! Distances between collision bodies and obstacles, and their damper rows.

mod primitive;
mod proximity;
mod workspace;

pub use proximity::{Clearance, PairKind, Proximity};
pub use workspace::CollisionWorkspace;

//! ROS 1 integration (feature `ros`): generated message types, a tf buffer and
//! joint-state merging. Everything except [`msgs`] and the conversions is plain Rust,
//! testable without a ROS master.

pub mod msgs;
pub mod tf;

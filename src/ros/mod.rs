//! ROS 1 integration (feature `ros`): generated message types ([`msgs`]), a tf buffer
//! ([`tf`]), joint-state merging ([`joint_state_cache`]) and private parameters as YAML
//! ([`params`]). Apart from the conversions from messages and [`params`], everything
//! here is plain Rust, testable without a ROS master.

pub mod joint_state_cache;
pub mod msgs;
pub mod params;
mod stamp;
pub mod tf;

pub use stamp::Stamp;

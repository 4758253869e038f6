//! The controller as a ROS 1 node (`whole_body_servo node`), a drop-in for MBot's
//! Python controller. The node's decisions are middleware-free, in [`crate::servo`]
//! ([`crate::servo::NodeCore`]); here are only [`adapter`] (the rosrust layer: topics,
//! parameters, timer), `failed_state` (the node held without commanding after a
//! configuration error) and [`messages`] (report → ROS messages); message decoding is in
//! [`crate::msgs`].

pub mod adapter;
mod failed_state;
pub mod messages;

pub use adapter::{NodeError, run};

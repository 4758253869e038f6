//! The controller as a ROS 1 node (`whole_body_servo node`), a drop-in for MBot's
//! Python controller. The node's decisions are middleware-free, in [`crate::servo`]
//! ([`crate::servo::NodeCore`]); here are only [`adapter`] (the rosrust layer: topics,
//! parameters, timer), [`messages`] (report → ROS messages) and [`obstacle_markers`]
//! (`visualization_msgs/MarkerArray` ⇄ obstacles).

pub mod adapter;
pub mod messages;
pub mod obstacle_markers;

pub use adapter::{NodeError, run};

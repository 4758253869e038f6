//! The controller as a ROS 1 node (`whole_body_servo node`), a drop-in for MBot's
//! Python controller. The decision logic is plain Rust, testable without a master:
//! [`settings`] (private parameters), [`state`] (idle / running / succeeded / failed /
//! stopped), [`goal`] (goal frame, offset, hold), [`ee_marker`] (end-effector marker
//! correction), [`core`] (one tick), [`messages`] (report → ROS messages); [`adapter`]
//! is the thin rosrust layer.

pub mod adapter;
pub mod core;
pub mod ee_marker;
pub mod goal;
pub mod jog;
pub mod messages;
pub mod obstacle_markers;
pub mod obstacles;
pub mod settings;
pub mod state;

pub use adapter::{NodeError, run};
pub use core::{InputStatus, NodeCore, RecordedInputs, TickReport};
pub use settings::NodeSettings;

//! The node's logic without middleware: what the controller decides between its inputs
//! (joint states, tf, detections, events, obstacles, jog commands) and its command, in
//! one implementation that the ROS node (`ros::node`), bag replay (`bag`) and tests
//! run. Nothing here knows rosrust; the `ros` module only converts messages.
//!
//! * [`node_core`]: one tick ([`NodeCore`]): inputs → [`TickReport`] (command, events,
//!   diagnostics);
//! * [`supervisor`]: the phases (idle / running / succeeded / failed / stopped) and the
//!   `e_start` / `e_stop` events;
//! * [`goal`]: the goal frame, its offset and the hold through occlusion;
//!   [`goal_filter`]: the goal estimated from its detections (average, constant velocity);
//! * [`ee_marker`]: the end-effector marker correction of FK;
//! * [`gaze`]: active gaze, the head camera pointed at the goal (and the gripper);
//! * [`jog`]: MoveIt Servo's teleoperation input, whole-body;
//! * [`obstacles`]: scene obstacles (static and from markers) in the base frame;
//! * [`position_output`]: joint position commands (a trajectory point, a position
//!   group) integrated from the commanded positions;
//! * [`settings`]: the node's parameters ([`NodeSettings`]);
//! * [`tf`]: a tf buffer with tf2's semantics; [`joint_state_cache`]: joint states
//!   merged per joint from several publishers; [`Stamp`]: ROS time as nanoseconds.

pub mod ee_marker;
pub mod gaze;
pub mod goal;
pub mod goal_filter;
pub mod jog;
pub mod joint_state_cache;
pub mod node_core;
pub mod obstacles;
pub mod position_output;
pub mod settings;
mod stamp;
pub mod supervisor;
pub mod tf;

pub use node_core::{InputStatus, NodeCore, RecordedInputs, TickReport};
pub use settings::NodeSettings;
pub use stamp::{Stamp, saturating_duration};

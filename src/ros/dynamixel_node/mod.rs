//! The ROS node of the Dynamixel velocity driver (`whole_body_servo dynamixel`): a thin
//! adapter around [`crate::dynamixel::Driver`], which holds all the safety logic.
//!
//! ## Interface (names relative to the node's namespace; `~` = private)
//! * in: `<joint>_velocity_controller/command` (std_msgs/Float64, rad/s) for every joint
//!   of the table, the topics a ros_control `JointVelocityController` per joint would
//!   take (what the controller publishes for MBot);
//! * in: `~event_in` (std_msgs/String): `e_reset` leaves the faulted state (the servos
//!   are set up again, all commands are dropped: every joint stays at 0 until it gets a
//!   new command);
//! * out: `joint_states` (sensor_msgs/JointState, table order): position (rad),
//!   velocity (rad/s) and effort (N·m, from the servo's present load; approximate),
//!   once per cycle in which every servo was read;
//! * out: `~status` (std_msgs/String, latched): the driver state (`running`,
//!   `faulted: joint … (servo ID): …`, …) whenever it changes, and every driver event
//!   (command timeouts, limit stops, retries, port loss), each naming the joint and,
//!   for bus problems, the servo id. Faults and port loss are also logged with
//!   `ros_err!`, the other events with `ros_warn!`/`ros_info!`.
//!
//! ## Parameters
//! * `~config` (string): joint table file (when `--config` is not given on the command
//!   line; default `config/cyton_gamma_1500_dynamixel.yaml`, relative to the working
//!   directory);
//! * `~port` (string), `~baud_rate` (int, bit/s): override the table's.
//!
//! ## Timing and shutdown
//! The driver cycles at the table's `rate` on the wall clock (servo hardware does not
//! follow `/use_sim_time`); command ages are measured on the monotonic clock from the
//! moment a message arrives. On SIGINT/SIGTERM (rosrust's handler) the node sends
//! velocity 0 to every servo before it exits.

mod node;
mod report;
mod settings;

pub use node::run;
pub use report::{Severity, event_report, state_report};
pub use settings::{
    DEFAULT_CONFIG, DynamixelNodeError, NodeParams, TableOverrides, TableSource, load_table,
};

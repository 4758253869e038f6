//! # whole_body_servo
//!
//! A real-time, optimisation-based Cartesian velocity controller for mobile
//! manipulators: each tick one small convex program moves the arm and the base
//! together so the end effector reaches a target pose.
//!
//! The core knows nothing of ROS:
//! * [`model`]: URDF → immutable [`model::Chain`], limits, named configurations;
//! * [`kinematics`]: FK, geometric and whole-body Jacobians into a pre-allocated workspace;
//! * [`control`]: the whole-body controller, one Clarabel conic program per tick;
//! * [`servo`]: the node's logic without middleware ([`servo::NodeCore`]: supervisor,
//!   goal hold, end-effector marker correction, jog, obstacles), a tf2-compatible tf
//!   buffer and joint-state merging — the one copy the ROS node and bag replay run;
//! * [`setup`]: from a URDF to a robot config and controller parameters (the
//!   `setup` / `check` commands: sampled self-collision matrix, home configuration);
//! * [`sim`]: kinematic simulator, real-robot faults and the paper's experiments;
//! * [`dynamixel`]: servo velocity driver (Dynamixel protocol 1.0/2.0 bus, joint table,
//!   safety rules) and an emulated servo bus on a pty;
//! * `ros` (feature `ros`, on by default): the rosrust adapters — message types, the
//!   node, sim node and Dynamixel node, messages into the tf buffer and the joint-state
//!   cache, private parameters as YAML;
//! * `bag` (feature `ros`): offline replay of recorded runs through the node's logic.
//!
//! Units follow REP 103: metres, radians, seconds, right-handed frames;
//! 6-D vectors are `[linear; angular]`.

#![warn(missing_docs)]

#[cfg(feature = "ros")]
pub mod bag;
pub mod control;
pub mod dynamixel;
pub mod kinematics;
pub mod model;
#[cfg(feature = "ros")]
pub mod msgs;
#[cfg(feature = "ros")]
pub mod ros;
pub mod servo;
pub mod setup;
pub mod sim;

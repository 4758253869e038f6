//! Robot setup (`whole_body_servo setup` / `check`): from a URDF to the files the node
//! and the simulator run with, as MoveIt Setup Assistant does for MoveIt.
//!
//! * [`inspect`]: what the controller sees of a robot (chain joints, decision
//!   variables, base, collision bodies, head joints and cameras);
//! * [`self_collision`]: the self-collision matrix by sampling, each disabled pair
//!   with its reason;
//! * [`home`]: the `home` configuration, clear of the robot's own body;
//! * [`files`]: the robot config and controller parameter files, commented, with
//!   what a user must review marked.

pub mod files;
pub mod home;
pub mod inspect;
pub mod self_collision;

pub use self_collision::SetupError;

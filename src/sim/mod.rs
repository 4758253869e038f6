//! Kinematic simulator and the paper's experiments.
//!
//! An ideal-velocity model of the robot ([`SimRobot`]: joints integrated and
//! clamped, base pose integrated in odom), the node's logic ([`crate::servo::NodeCore`],
//! the copy the ROS node and `replay` run) ticking at its own rate on simulated time
//! and fed through simulated joint states and tf ([`node_inputs`], [`run_trial`]),
//! optional real-robot faults ([`Faults`]), goal
//! generation by the paper's protocol ([`goal_sampling`], with
//! [`crate::kinematics::IkSolver`] for reachability) and the
//! scenarios and their runner ([`scenario`], [`experiment`]).

pub mod camera;
pub mod detector;
mod error;
pub mod experiment;
pub mod faults;
pub mod goal_sampling;
pub mod jog;
pub mod marker_tracker;
pub mod node_inputs;
pub mod plots;
pub mod real_like;
pub mod robot_state;
pub mod scenario;
pub mod soak;
mod trial;

pub use camera::{Camera, CameraJoints};
pub use error::SimError;
pub use robot_state::{BasePose, SimRobot, wrap_angle};
pub use trial::{
    AccelerationMeter, EeSource, FailureCause, Faults, SuccessJudge, TraceSample, TrialResult,
    TrialSpec, pose_distance, run_trial, run_trial_observed, run_trial_with_collision,
};

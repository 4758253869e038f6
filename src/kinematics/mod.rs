//! Forward kinematics, geometric Jacobians, the whole-body Jacobian, and
//! collision distances with their damper rows.
//!
//! Functions take the immutable [`crate::model::Chain`] and a mutable
//! [`ChainWorkspace`] allocated once from it (Pinocchio's model/data split):
//!
//! ```
//! use whole_body_servo::model::RobotModel;
//! use whole_body_servo::kinematics::{ChainWorkspace, compute_jacobian};
//! let model = RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.urdf")).unwrap();
//! let chain = model.chain("base_link", "left_arm_virtual_endeffector").unwrap();
//! let mut ws = ChainWorkspace::new(&chain);
//! let (base_t_tip, jacobian) = compute_jacobian(&chain, &mut ws, &[0.0; 7]).unwrap();
//! assert!((base_t_tip.translation.z - 0.62790).abs() < 1e-4);
//! assert_eq!(jacobian.shape(), (6, 7));
//! // A wrong-sized q is an error, not a panic.
//! assert!(compute_jacobian(&chain, &mut ws, &[0.0; 6]).is_err());
//! ```
//!
//! 6-D vectors (twists, Jacobian columns) are `[linear; angular]` everywhere.

mod collision;
mod error;
mod extended_jacobian;
mod forward;
mod goal_axes;
mod ik;
mod jacobian;
mod joint_step;
mod whole_body_ik;
mod workspace;

pub use collision::{Clearance, CollisionWorkspace, PairKind, Proximity};
pub use error::KinematicsError;
pub use extended_jacobian::ExtendedJacobian;
pub use forward::{compute_forward_kinematics, compute_joint_frames, joint_motion, to_isometry};
pub use goal_axes::{AXIS_NAMES, AxisError, GoalAxes};
pub use ik::{IkAttempt, IkProgress, IkSettings, IkSolver};
pub use jacobian::compute_jacobian;
pub use whole_body_ik::{BaseMotion, WholeBodyIk, WholeBodySolution, planar_pose};
pub use workspace::ChainWorkspace;

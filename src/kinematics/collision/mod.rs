//! Distances between collision bodies and obstacles, and their damper rows.
//!
//! ```
//! use nalgebra::IsometryMatrix3;
//! use whole_body_servo::kinematics::{CollisionWorkspace, PairKind};
//! use whole_body_servo::model::{BaseKind, CollisionModel, CollisionShape, Obstacle, RobotConfig};
//! let config = RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
//! let (model, chain) = config.load_chain().unwrap();
//! let collision = CollisionModel::new(&model, &chain, &config.collision_options().unwrap()).unwrap();
//! // A table top 0.70 m high in front of the robot (base frame).
//! let table = Obstacle::new(
//!     "table",
//!     CollisionShape::Box { size: [0.8, 1.2, 0.04] },
//!     IsometryMatrix3::translation(0.75, 0.2, 0.68),
//! )
//! .unwrap();
//! let mut ws = CollisionWorkspace::new(&collision, BaseKind::Omnidirectional, 1);
//! let q = config.configuration("pregrasp", &chain).unwrap();
//! let obstacles = [table];
//! ws.compute_proximities(&collision, &q, &obstacles, 0.1).unwrap();
//! for (p, row) in ws.damper_rows() {
//!     // 7 arm joints + [ḃx, ḃy, ḃθ]; ḋ = row · v.
//!     assert_eq!(row.len(), 10);
//!     assert!(p.distance > 0.0 && p.distance <= 0.1);
//! }
//! // The closest body to the table is the gripper, 1.7 cm above its top.
//! let closest = ws
//!     .proximities()
//!     .iter()
//!     .filter(|p| matches!(p.pair, PairKind::Obstacle { .. }))
//!     .min_by(|a, b| a.distance.total_cmp(&b.distance))
//!     .unwrap();
//! assert_eq!(closest.names(&collision, &obstacles), ("left_arm_wrist_roll", "table"));
//! assert!((closest.distance - 0.017).abs() < 0.001);
//! // The simulator's exact check of every pair:
//! assert!(!ws.compute_clearance(&collision, &q, &obstacles).unwrap().is_colliding());
//! // A wrong-sized q is an error, not a panic.
//! assert!(ws.compute_proximities(&collision, &q[..6], &obstacles, 0.1).is_err());
//! ```

mod bounding_box;
mod primitive;
mod proximity;
mod workspace;

pub use proximity::{Clearance, PairKind, Proximity};
pub use workspace::CollisionWorkspace;

//! `whole_body_servo sim`: the kinematic simulator ([`crate::sim::SimRobot`]) as a ROS
//! node that stands in for MBot's Gazebo set-up: [`world`] is the plain-Rust world
//! (commands with timeouts, moving object, what the head camera sees of the object
//! and end-effector markers, through the experiments' detector model), [`adapter`] the
//! rosrust layer.

pub mod adapter;
pub mod world;

pub use adapter::{SimSettings, run};
pub use world::{Sightings, SimWorld, ViewLimits, WorldConfig};

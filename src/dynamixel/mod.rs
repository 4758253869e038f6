//! Dynamixel servo velocity driver, ROS-free: the bus (Protocol 1.0 and 2.0 over a
//! serial port), model tables and unit conversions, the joint table from YAML, the
//! driver core with its safety rules, and an emulated servo bus on a pseudo-terminal
//! for tests.
//!
//! Joint quantities are in rad, rad/s and N·m (REP 103); servo quantities are in the
//! servo's own units (ticks, velocity units) only inside [`models`].

pub mod bus;
pub mod config;
mod crc16;
pub mod driver;
pub mod emulator;
pub mod error;
pub mod models;
pub mod packet;

pub use bus::{ServoBus, Status};
pub use config::{ConfigError, DriverConfig, JointConfig};
pub use crc16::crc16;
pub use driver::{CommandError, CycleReport, Driver, DriverEvent, DriverState, Fault, JointStates};
pub use emulator::{EmulatedBus, EmulatedServo, ServoFaults};
pub use error::BusError;
pub use models::{HardwareFaults, ModelSpec, ServoModel};
pub use packet::Protocol;

//! Shared support for integration tests (`mod support;` in a test file).
//!
//! Not every test file uses every item.
#![allow(dead_code)]

pub mod node_peers;
pub mod position_loop;
pub mod ros_harness;

//! ROS 1 integration (feature `ros`): the rosrust nodes around [`crate::servo`] — the
//! controller ([`node`]), the simulator ([`sim_node`]), the Dynamixel driver
//! ([`dynamixel_node`]) — and private parameters as YAML ([`params`]). Message types and
//! their decoding are in [`crate::msgs`] (shared with the bag replay); the decisions
//! between inputs and command are not here: they live once in [`crate::servo`].
//!
//! ## rosrust 0.9 facts a node must respect (checked in `tests/ros_smoke.rs` where noted)
//! * `rosrust::init` is once per process (a second call fails) and panics if the
//!   master is unreachable: use `rosrust::try_init` and report the error (it gives up
//!   after about 7 s without a master). rosrust's error type (error_chain) is `Send` but
//!   not `Sync`, so `?` into `anyhow::Error` does not compile: format it instead.
//! * Command-line arguments are read from `std::env::args()` at init: `__name:=`,
//!   `__ns:=` (or `ROS_NAMESPACE`), `__master:=`, `__ip:=`/`__hostname:=`, remappings
//!   `from:=to`, and `_param:=yaml` (set on the master as `~param` during init, and left
//!   there after the node exits). `rosrust::args()` returns the arguments without any
//!   `:=` one: parse the CLI from that (roslaunch appends `__name:=… __log:=…`). (tested)
//! * init installs a SIGINT/SIGTERM handler (crate `ctrlc`): the signal only sets a flag,
//!   `rosrust::is_ok()` turns false and `rosrust::spin()` returns; publishers keep
//!   working, so the node can send a zero command before leaving (give the sender
//!   threads ~100 ms before the process exits). The process must not install its own
//!   `ctrlc` handler (only one is allowed). (tested)
//! * `Publisher::send` of a message with a top-level `header` (PoseStamped, JointState,
//!   Odometry, DiagnosticArray, Marker) fills `header.seq` and, when it is zero,
//!   `header.stamp = now`. Markers inside a MarkerArray are not touched. Publishers are
//!   not latched unless `set_latching(true)`; messages sent before a subscriber has
//!   connected are lost (`wait_for_subscribers` exists).
//! * Subscription callbacks run on rosrust's threads, one per subscription: share state
//!   through a `Mutex` or a channel.
//! * Clock: with `/use_sim_time` true at init, time comes from `/clock`; `rosrust::now()`
//!   is 0 until the first message and `rosrust::rate`/`delay` block until then.
//! * Parameters: `rosrust::param("~")?.get::<serde_norway::Value>()` returns the whole
//!   private namespace ([`params::private_params_as_yaml`]). (tested)

pub mod dynamixel_node;
mod lock;
pub mod node;
pub mod params;
pub mod sim_node;

//! Offline replay of recorded runs (feature `ros`, no ROS master needed): a ROS 1 bag
//! of the node's inputs (and, ideally, its `~diagnostics`) goes through the same
//! [`NodeCore`](crate::servo::NodeCore) the live node runs.
//!
//! * [`reader`]: the bag's messages (uncompressed, lz4, bz2 chunks) and typed decoding
//!   with checked type and md5sum; [`error`]: what went wrong, named;
//! * [`recorded_ticks`]: the live node's ticks from its `~diagnostics`;
//! * [`input_timeline`]: the input topics in record-time order, their dense span and
//!   the outliers outside it;
//! * [`replay`]: the driver (exact or time-aligned);
//! * [`command_comparison`]: replayed vs recorded command topics (max, RMS);
//! * [`summary`]: the JSON summary and the per-tick CSV.

pub mod command_comparison;
pub mod error;
pub mod input_timeline;
pub mod reader;
pub mod recorded_ticks;
pub mod replay;
pub mod summary;
mod wire_check;

pub use error::BagError;
pub use input_timeline::OutlierInput;
pub use reader::BagFile;
pub use replay::{
    DEFAULT_MAX_INPUT_GAP, MAX_ALIGNED_TICKS, Replay, ReplayOptions, ReplayedTick, Timing, replay,
    replay_bag,
};
pub use summary::{Summary, write_csv};

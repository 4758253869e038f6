//! A tf buffer with tf2's semantics (time-stamped and static transforms, interpolation,
//! lookups across the tree at a time or at the latest common time). Filling it from
//! `/tf` / `/tf_static` messages is the ROS messages' part (`msgs::tf`).
//!
//! Lookups return `target_T_source` as `Isometry3<f64>`: the pose of the source frame in
//! the target frame (metres, unit quaternion; REP 103).

mod buffer;
mod error;
mod frame_cache;

pub use crate::servo::Stamp;
#[cfg(feature = "ros")]
pub(crate) use buffer::check_normalized;
pub use buffer::{DEFAULT_CACHE_DURATION, DEFAULT_FUTURE_TOLERANCE, StampedTransform, TfBuffer};
pub use error::{ExtrapolationDirection, TfInsertError, TfLookupError};

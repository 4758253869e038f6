//! A tf buffer with tf2's semantics (time-stamped and static transforms, interpolation,
//! lookups across the tree at a time or at the latest common time), plus filling it
//! from `/tf` / `/tf_static` messages.
//!
//! Lookups return `target_T_source` as `Isometry3<f64>`: the pose of the source frame in
//! the target frame (metres, unit quaternion; REP 103).

mod buffer;
mod error;
mod frame_cache;
mod from_msg;

pub use crate::ros::Stamp;
pub use buffer::{DEFAULT_CACHE_DURATION, DEFAULT_FUTURE_TOLERANCE, StampedTransform, TfBuffer};
pub use error::{ExtrapolationDirection, TfInsertError, TfLookupError};
pub use from_msg::{
    isometry_from_pose_msg, isometry_from_transform_msg, transform_msg_from_isometry,
};

//! Errors of the tf buffer: rejected transforms ([`TfInsertError`]) and failed lookups
//! ([`TfLookupError`]). They mirror tf2's `TF_*` warnings and its
//! `LookupException` / `ConnectivityException` / `ExtrapolationException`.

use super::Stamp;

/// A transform the buffer refused to store (tf2 logs these and drops the transform).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TfInsertError {
    /// The parent (`header.frame_id`) or child (`child_frame_id`) name is empty.
    #[error("transform with parent '{parent}' and child '{child}': frame ids must not be empty")]
    EmptyFrameId {
        /// Parent frame as given.
        parent: String,
        /// Child frame as given.
        child: String,
    },
    /// Parent and child are the same frame.
    #[error("transform from frame '{frame}' to itself")]
    SelfTransform {
        /// The frame.
        frame: String,
    },
    /// A translation or rotation component is NaN or infinite.
    #[error("transform {parent} -> {child} contains NaN or infinite values")]
    NonFinite {
        /// Parent frame.
        parent: String,
        /// Child frame.
        child: String,
    },
    /// The rotation quaternion is not normalised (`|‖q‖² − 1| > 1e-5`, tf2's test).
    #[error("transform {parent} -> {child}: quaternion not normalised (norm {norm})")]
    DenormalizedQuaternion {
        /// Parent frame.
        parent: String,
        /// Child frame.
        child: String,
        /// The quaternion's norm.
        norm: f64,
    },
    /// A sample for this child frame already exists at this stamp (tf2: `TF_REPEATED_DATA`);
    /// the first one is kept.
    #[error("repeated transform for frame '{child}' at time {stamp}; the first one is kept")]
    RepeatedData {
        /// Child frame.
        child: String,
        /// The repeated stamp.
        stamp: Stamp,
    },
    /// The sample is older than the cache keeps (tf2: `TF_OLD_DATA`).
    #[error(
        "transform for frame '{child}' at time {stamp} is older than the cache keeps \
         (newest {newest}, cache {cache_secs} s)"
    )]
    OldData {
        /// Child frame.
        child: String,
        /// The rejected stamp.
        stamp: Stamp,
        /// The newest stamp stored for that frame.
        newest: Stamp,
        /// The cache duration in seconds.
        cache_secs: f64,
    },
    /// The child frame was first stored as static and now comes as dynamic, or the other
    /// way round (a frame published on both `/tf` and `/tf_static`).
    #[error(
        "frame '{child}' was first received as {first}, now as {now}: publish it on /tf or on \
         /tf_static, not both"
    )]
    StaticDynamicConflict {
        /// Child frame.
        child: String,
        /// `"static"` or `"dynamic"`: how it was first stored.
        first: &'static str,
        /// How it came now.
        now: &'static str,
    },
    /// The child frame already has another parent in the buffer: two publishers disagree
    /// about the tree (the first parent is kept while the frame has data).
    #[error(
        "transform {parent} -> {child} rejected: frame '{child}' already has parent '{stored}'"
    )]
    Reparent {
        /// Child frame.
        child: String,
        /// The parent it has.
        stored: String,
        /// The parent this transform gave it.
        parent: String,
    },
    /// The transform would close a loop: its parent is already below the child.
    #[error(
        "transform {parent} -> {child} rejected: '{parent}' is already below '{child}' (a loop)"
    )]
    Loop {
        /// Child frame.
        child: String,
        /// Parent frame.
        parent: String,
    },
}

/// Which end of a frame's cache a lookup time fell outside.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExtrapolationDirection {
    /// Requested time earlier than the oldest sample.
    Past,
    /// Requested time later than the newest sample (beyond the future tolerance).
    Future,
}

/// Why a lookup failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TfLookupError {
    /// A frame named in the lookup is not in the buffer (tf2: `LookupException`).
    #[error("frame '{frame}' ({argument} of the lookup) does not exist in the tf buffer")]
    UnknownFrame {
        /// The unknown frame (leading '/' stripped).
        frame: String,
        /// `"target_frame"` or `"source_frame"`.
        argument: &'static str,
    },
    /// The transforms on the path, each finite, compose or interpolate to NaN or
    /// infinite values (translations near ±1e308 m).
    #[error(
        "lookup of {target} <- {source_frame}: the transforms on the path compose to \
         non-finite values (translations too large)"
    )]
    NonFinite {
        /// Target frame.
        target: String,
        /// Source frame.
        source_frame: String,
    },
    /// The frames are in different trees (tf2: `ConnectivityException`).
    #[error("frames '{target}' and '{source_frame}' are not connected in the tf tree")]
    NotConnected {
        /// Target frame.
        target: String,
        /// Source frame.
        source_frame: String,
    },
    /// The lookup time is outside the samples of a transform on the path
    /// (tf2: `ExtrapolationException`).
    #[error(
        "lookup of {target} <- {source_frame} would extrapolate {direction_text} on the \
         transform {parent} -> {child}: requested time {requested}, but its {bound_text} data \
         is at time {available}",
        direction_text = match direction { ExtrapolationDirection::Past => "into the past", ExtrapolationDirection::Future => "into the future" },
        bound_text = match direction { ExtrapolationDirection::Past => "earliest", ExtrapolationDirection::Future => "latest" },
    )]
    Extrapolation {
        /// Target frame of the lookup.
        target: String,
        /// Source frame of the lookup.
        source_frame: String,
        /// Child frame of the transform that could not be evaluated.
        child: String,
        /// Its parent frame (at the nearest sample).
        parent: String,
        /// Past or future.
        direction: ExtrapolationDirection,
        /// The requested time.
        requested: Stamp,
        /// The earliest (past) or latest (future) sample stamp of that transform.
        available: Stamp,
    },
    /// Walking up the tree did not reach a root within 1000 steps: the frames form a loop.
    #[error("the tf tree contains a loop (walking up from frame '{frame}')")]
    Loop {
        /// The frame the walk started from.
        frame: String,
    },
}

//! [`TfBuffer`]: the tf tree with time-stamped (dynamic) and static transforms, and
//! lookups across it, with tf2's semantics.
//!
//! Written here rather than taken from a crate: `tf_rosrust` 0.1 brings its own
//! rosrust message types (generated from a system ROS install at build time) and
//! nalgebra 0.29; `transforms` 2.3 is a good tf2-like core but differs from tf2 where
//! the node must behave like tf2 (time 0 is an ordinary time there, a frame's parent is
//! fixed at its first sample, no future tolerance, own geometry types). This module
//! follows tf2's `BufferCore` algorithm (`walkToTopParent`, `getLatestCommonTime`,
//! `TimeCache`) and is checked against Debian's tf2 by `tests/tf_parity.rs`.

use std::collections::HashMap;
use std::time::Duration;

use nalgebra::Isometry3;

use super::frame_cache::{Dropped, FrameCache, FrameId, OutOfRange, Sample};
use super::{Stamp, TfInsertError, TfLookupError};

/// How long a dynamic frame's history reaches back from its newest sample (tf2's default).
pub const DEFAULT_CACHE_DURATION: Duration = Duration::from_secs(10);

/// Default [`TfBuffer::future_tolerance`]: 10 ms.
pub const DEFAULT_FUTURE_TOLERANCE: Duration = Duration::from_millis(10);

/// tf2's `MAX_GRAPH_DEPTH`: a longer walk up the tree means a loop.
const MAX_GRAPH_DEPTH: usize = 1000;

/// A lookup result: `target_T_source` (maps coordinates in the source frame to the
/// target frame) and the time it holds for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StampedTransform {
    /// Pose of the source frame in the target frame.
    pub target_t_source: Isometry3<f64>,
    /// The time the transform was evaluated at: the requested time, or for a request at
    /// [`Stamp::ZERO`] the latest common time of the path (ZERO if all of it is static).
    pub stamp: Stamp,
}

/// The tf tree: per child frame, a history of `parent_T_child` samples (dynamic,
/// `/tf`) or one value valid at all times (static, `/tf_static`).
///
/// Semantics of tf2's `BufferCore`:
/// * frame names lose one leading '/' (ROS 1 tf2 strips it on insertion);
/// * a dynamic history keeps samples back to [`Self::cache_duration`] before its newest
///   one; a repeated stamp keeps the first sample;
/// * a lookup at a time between two samples interpolates (linear translation,
///   shortest-path slerp); a time outside the history is an extrapolation error, except
///   that a time at most [`Self::future_tolerance`] after the newest sample uses that
///   sample (tf2 has no such tolerance: it lets a lookup at "now" succeed when the
///   newest `/tf` message is a few milliseconds old; set it to zero for tf2's behaviour);
/// * a lookup at [`Stamp::ZERO`] uses the latest time that all dynamic transforms on the
///   path have in common;
/// * a frame's parent is stored per sample, so a frame may move to another parent;
/// * a lookup from a frame to itself is the identity, even for an unknown frame.
#[derive(Debug, Clone)]
pub struct TfBuffer {
    names: Vec<String>,
    ids: HashMap<String, FrameId>,
    /// Indexed by child `FrameId`; `None` for frames known only as a parent.
    caches: Vec<Option<FrameCache>>,
    cache_duration: Duration,
    future_tolerance: Duration,
}

impl Default for TfBuffer {
    fn default() -> Self {
        TfBuffer::new(DEFAULT_CACHE_DURATION, DEFAULT_FUTURE_TOLERANCE)
    }
}

/// `name` without one leading '/'.
fn strip_slash(name: &str) -> &str {
    name.strip_prefix('/').unwrap_or(name)
}

impl TfBuffer {
    /// An empty buffer keeping `cache_duration` of history per dynamic frame and
    /// answering lookups up to `future_tolerance` after the newest sample.
    #[must_use]
    pub fn new(cache_duration: Duration, future_tolerance: Duration) -> TfBuffer {
        TfBuffer {
            names: Vec::new(),
            ids: HashMap::new(),
            caches: Vec::new(),
            cache_duration,
            future_tolerance,
        }
    }

    /// History kept per dynamic frame, back from its newest sample.
    #[must_use]
    pub fn cache_duration(&self) -> Duration {
        self.cache_duration
    }

    /// How far after a transform's newest sample a lookup still uses that sample.
    #[must_use]
    pub fn future_tolerance(&self) -> Duration {
        self.future_tolerance
    }

    /// Forgets all transforms and frames.
    pub fn clear(&mut self) {
        self.names.clear();
        self.ids.clear();
        self.caches.clear();
    }

    /// Forgets every dynamic (`/tf`) transform and keeps the static ones, as tf2's
    /// listener does when time jumps back: a `/tf_static` publisher latched its
    /// transforms once and will not send them again. Frames stay known.
    pub fn clear_dynamic(&mut self) {
        for cache in &mut self.caches {
            if matches!(cache, Some(FrameCache::Dynamic(_))) {
                *cache = None;
            }
        }
    }

    /// Whether `frame` (leading '/' ignored) has been seen as a parent or child.
    #[must_use]
    pub fn has_frame(&self, frame: &str) -> bool {
        self.ids.contains_key(strip_slash(frame))
    }

    /// The names of all known frames, sorted.
    #[must_use]
    pub fn frame_names(&self) -> Vec<&str> {
        let mut names: Vec<&str> = self.names.iter().map(String::as_str).collect();
        names.sort_unstable();
        names
    }

    /// Stores `parent_T_child` (pose of `child` in `parent`) at `stamp`, as received on
    /// `/tf`.
    ///
    /// # Errors
    /// [`TfInsertError`] for an empty or equal frame name, NaN, a quaternion that is not
    /// normalised, a repeated or too old stamp, a frame already stored as static, a
    /// frame that already has another parent (unlike tf2, which stores a parent per
    /// sample: two publishers that disagree about the tree are refused) or a transform
    /// that would close a loop; the buffer is then unchanged.
    pub fn insert_dynamic(
        &mut self,
        parent: &str,
        child: &str,
        stamp: Stamp,
        parent_t_child: &Isometry3<f64>,
    ) -> Result<(), TfInsertError> {
        self.insert(parent, child, stamp, parent_t_child, false)
    }

    /// Stores `parent_T_child`, valid at all times, as received on `/tf_static`; a later
    /// static transform for the same child replaces it.
    ///
    /// # Errors
    /// As [`Self::insert_dynamic`] (stamps are not checked).
    pub fn insert_static(
        &mut self,
        parent: &str,
        child: &str,
        parent_t_child: &Isometry3<f64>,
    ) -> Result<(), TfInsertError> {
        self.insert(parent, child, Stamp::ZERO, parent_t_child, true)
    }

    fn insert(
        &mut self,
        parent: &str,
        child: &str,
        stamp: Stamp,
        parent_t_child: &Isometry3<f64>,
        is_static: bool,
    ) -> Result<(), TfInsertError> {
        let (parent, child) = (strip_slash(parent), strip_slash(child));
        validate(parent, child, parent_t_child)?;
        let parent_id = self.intern(parent);
        let child_id = self.intern(child);
        if let Some(cache) = &self.caches[child_id] {
            let (_, stored) = cache.latest();
            if stored != parent_id {
                return Err(TfInsertError::Reparent {
                    child: child.to_owned(),
                    stored: self.names[stored].clone(),
                    parent: parent.to_owned(),
                });
            }
        } else {
            // Walk up from the new parent (newest parents, bounded like lookups): reaching
            // the child means the tree would get a loop.
            let mut frame = parent_id;
            for _ in 0..MAX_GRAPH_DEPTH {
                if frame == child_id {
                    return Err(TfInsertError::Loop {
                        child: child.to_owned(),
                        parent: parent.to_owned(),
                    });
                }
                match &self.caches[frame] {
                    Some(cache) => frame = cache.latest().1,
                    None => break,
                }
            }
        }
        let sample = Sample {
            stamp,
            parent: parent_id,
            parent_t_child: *parent_t_child,
        };
        let kind = |s: bool| if s { "static" } else { "dynamic" };
        match (&mut self.caches[child_id], is_static) {
            (slot @ None, true) => *slot = Some(FrameCache::Static(sample)),
            (slot @ None, false) => *slot = Some(FrameCache::Dynamic(vec![sample])),
            (Some(FrameCache::Static(stored)), true) => *stored = sample,
            (Some(FrameCache::Dynamic(history)), false) => {
                FrameCache::insert_dynamic(history, sample, self.cache_duration).map_err(
                    |dropped| match dropped {
                        Dropped::Repeated => TfInsertError::RepeatedData {
                            child: child.to_owned(),
                            stamp,
                        },
                        Dropped::Old { newest } => TfInsertError::OldData {
                            child: child.to_owned(),
                            stamp,
                            newest,
                            cache_secs: self.cache_duration.as_secs_f64(),
                        },
                    },
                )?;
            }
            (Some(FrameCache::Static(_)), false) | (Some(FrameCache::Dynamic(_)), true) => {
                return Err(TfInsertError::StaticDynamicConflict {
                    child: child.to_owned(),
                    first: kind(!is_static),
                    now: kind(is_static),
                });
            }
        }
        Ok(())
    }

    fn intern(&mut self, name: &str) -> FrameId {
        if let Some(&id) = self.ids.get(name) {
            return id;
        }
        let id = self.names.len();
        self.names.push(name.to_owned());
        self.ids.insert(name.to_owned(), id);
        self.caches.push(None);
        id
    }

    fn frame_id(&self, frame: &str, argument: &'static str) -> Result<FrameId, TfLookupError> {
        let frame = strip_slash(frame);
        self.ids
            .get(frame)
            .copied()
            .ok_or_else(|| TfLookupError::UnknownFrame {
                frame: frame.to_owned(),
                argument,
            })
    }

    /// `target_T_source` at `time`: the pose of `source_frame` in `target_frame`, which
    /// maps coordinates in the source frame into the target frame. `time` =
    /// [`Stamp::ZERO`] means the latest common time (see [`Self::lookup_stamped`]).
    ///
    /// # Errors
    /// [`TfLookupError`]: unknown frame, frames not connected, extrapolation (naming the
    /// transform and the times), loop in the tree.
    pub fn lookup(
        &self,
        target_frame: &str,
        source_frame: &str,
        time: Stamp,
    ) -> Result<Isometry3<f64>, TfLookupError> {
        self.lookup_stamped(target_frame, source_frame, time)
            .map(|found| found.target_t_source)
    }

    /// As [`Self::lookup`], with the time the answer holds for (for `time` = ZERO the
    /// latest common time, so the caller can tell how old it is).
    ///
    /// # Errors
    /// As [`Self::lookup`].
    pub fn lookup_stamped(
        &self,
        target_frame: &str,
        source_frame: &str,
        time: Stamp,
    ) -> Result<StampedTransform, TfLookupError> {
        if strip_slash(target_frame) == strip_slash(source_frame) {
            // tf2 answers identity before checking that the frame exists; at time 0 the
            // stamp is the frame's newest (ZERO for static or unknown frames).
            let stamp = match (time.is_zero(), self.ids.get(strip_slash(source_frame))) {
                (true, Some(&id)) => self.caches[id]
                    .as_ref()
                    .map_or(Stamp::ZERO, |cache| cache.latest().0),
                _ => time,
            };
            return Ok(StampedTransform {
                target_t_source: Isometry3::identity(),
                stamp,
            });
        }
        let target = self.frame_id(target_frame, "target_frame")?;
        let source = self.frame_id(source_frame, "source_frame")?;
        let time = if time.is_zero() {
            self.latest_common_time_ids(target, source)?
        } else {
            time
        };
        let target_t_source = self.walk(target, source, time)?;
        // Finite samples can still compose (or interpolate) to infinities: ±1e308 m.
        let t = &target_t_source;
        if !(t.translation.vector.iter().all(|v| v.is_finite())
            && t.rotation.coords.iter().all(|v| v.is_finite()))
        {
            return Err(TfLookupError::NonFinite {
                target: self.names[target].clone(),
                source_frame: self.names[source].clone(),
            });
        }
        Ok(StampedTransform {
            target_t_source,
            stamp: time,
        })
    }

    /// The latest time at which all dynamic transforms on the path between the frames
    /// have data (the minimum of their newest stamps; ZERO if the path is static).
    ///
    /// # Errors
    /// Unknown frame, not connected, loop.
    pub fn latest_common_time(
        &self,
        target_frame: &str,
        source_frame: &str,
    ) -> Result<Stamp, TfLookupError> {
        let target = self.frame_id(target_frame, "target_frame")?;
        let source = self.frame_id(source_frame, "source_frame")?;
        if target == source {
            return Ok(self.caches[source]
                .as_ref()
                .map_or(Stamp::ZERO, |cache| cache.latest().0));
        }
        self.latest_common_time_ids(target, source)
    }

    /// tf2's `getLatestCommonTime`, on the tree as given by each frame's newest sample.
    fn latest_common_time_ids(
        &self,
        target: FrameId,
        source: FrameId,
    ) -> Result<Stamp, TfLookupError> {
        let or_zero = |t: Stamp| if t == Stamp::MAX { Stamp::ZERO } else { t };
        let min_dynamic = |acc: Stamp, t: Stamp| if t.is_zero() { acc } else { acc.min(t) };
        // Up from the source, remembering (newest stamp, parent) per step.
        let mut source_path: Vec<(Stamp, FrameId)> = Vec::new();
        let mut common = Stamp::MAX;
        let mut frame = source;
        while let Some(cache) = &self.caches[frame] {
            let (stamp, parent) = cache.latest();
            common = min_dynamic(common, stamp);
            source_path.push((stamp, parent));
            frame = parent;
            if frame == target {
                return Ok(or_zero(common));
            }
            if source_path.len() > MAX_GRAPH_DEPTH {
                return Err(self.loop_error(source));
            }
        }
        // Up from the target until a parent on the source's path.
        let mut common = Stamp::MAX;
        let mut frame = target;
        let mut depth = 0;
        let common_parent = loop {
            let Some(cache) = &self.caches[frame] else {
                break None;
            };
            let (stamp, parent) = cache.latest();
            common = min_dynamic(common, stamp);
            if source_path.iter().any(|&(_, p)| p == parent) {
                break Some(parent);
            }
            frame = parent;
            if frame == source {
                return Ok(or_zero(common));
            }
            depth += 1;
            if depth > MAX_GRAPH_DEPTH {
                return Err(self.loop_error(target));
            }
        };
        let Some(common_parent) = common_parent else {
            return Err(self.not_connected(target, source));
        };
        for &(stamp, parent) in &source_path {
            common = min_dynamic(common, stamp);
            if parent == common_parent {
                break;
            }
        }
        Ok(or_zero(common))
    }

    /// tf2's `walkToTopParent`: up from the source (to the target, a root or a transform
    /// that cannot be evaluated at `time`), then up from the target to that top frame.
    fn walk(
        &self,
        target: FrameId,
        source: FrameId,
        time: Stamp,
    ) -> Result<Isometry3<f64>, TfLookupError> {
        let mut top_t_source = Isometry3::identity();
        let mut frame = source;
        let mut source_failure = None;
        let mut depth = 0;
        let top = loop {
            if frame == target {
                return Ok(top_t_source);
            }
            let Some(cache) = &self.caches[frame] else {
                break frame;
            };
            match cache.sample_at(time, self.future_tolerance) {
                Ok(sample) => {
                    top_t_source = sample.parent_t_child * top_t_source;
                    frame = sample.parent;
                }
                Err(out_of_range) => {
                    source_failure = Some((frame, out_of_range));
                    break frame;
                }
            }
            depth += 1;
            if depth > MAX_GRAPH_DEPTH {
                return Err(self.loop_error(source));
            }
        };

        let mut top_t_target = Isometry3::identity();
        let mut frame = target;
        let mut depth = 0;
        while frame != top {
            if frame == source {
                // The source is an ancestor of the target: target_T_source = (source_T_target)⁻¹.
                return Ok(top_t_target.inverse());
            }
            let Some(cache) = &self.caches[frame] else {
                break;
            };
            match cache.sample_at(time, self.future_tolerance) {
                Ok(sample) => {
                    top_t_target = sample.parent_t_child * top_t_target;
                    frame = sample.parent;
                }
                Err(out_of_range) => {
                    return Err(self.extrapolation(target, source, frame, time, out_of_range));
                }
            }
            depth += 1;
            if depth > MAX_GRAPH_DEPTH {
                return Err(self.loop_error(target));
            }
        }
        if frame != top {
            return Err(match source_failure {
                Some((child, out_of_range)) => {
                    self.extrapolation(target, source, child, time, out_of_range)
                }
                None => self.not_connected(target, source),
            });
        }
        Ok(top_t_target.inverse() * top_t_source)
    }

    fn extrapolation(
        &self,
        target: FrameId,
        source: FrameId,
        child: FrameId,
        requested: Stamp,
        out_of_range: OutOfRange,
    ) -> TfLookupError {
        TfLookupError::Extrapolation {
            target: self.names[target].clone(),
            source_frame: self.names[source].clone(),
            child: self.names[child].clone(),
            parent: self.names[out_of_range.parent].clone(),
            direction: out_of_range.direction,
            requested,
            available: out_of_range.available,
        }
    }

    fn not_connected(&self, target: FrameId, source: FrameId) -> TfLookupError {
        TfLookupError::NotConnected {
            target: self.names[target].clone(),
            source_frame: self.names[source].clone(),
        }
    }

    fn loop_error(&self, frame: FrameId) -> TfLookupError {
        TfLookupError::Loop {
            frame: self.names[frame].clone(),
        }
    }
}

/// tf2's `setTransform` checks (after stripping '/').
fn validate(
    parent: &str,
    child: &str,
    parent_t_child: &Isometry3<f64>,
) -> Result<(), TfInsertError> {
    if parent.is_empty() || child.is_empty() {
        return Err(TfInsertError::EmptyFrameId {
            parent: parent.to_owned(),
            child: child.to_owned(),
        });
    }
    if parent == child {
        return Err(TfInsertError::SelfTransform {
            frame: child.to_owned(),
        });
    }
    let rotation = parent_t_child.rotation.quaternion();
    let finite = parent_t_child
        .translation
        .vector
        .iter()
        .all(|v| v.is_finite())
        && rotation.coords.iter().all(|v| v.is_finite());
    if !finite {
        return Err(TfInsertError::NonFinite {
            parent: parent.to_owned(),
            child: child.to_owned(),
        });
    }
    check_normalized(parent, child, rotation.norm_squared())
}

/// tf2's test `|‖q‖² − 1| > 1e-5` → [`TfInsertError::DenormalizedQuaternion`].
pub(crate) fn check_normalized(
    parent: &str,
    child: &str,
    norm_squared: f64,
) -> Result<(), TfInsertError> {
    if (norm_squared - 1.0).abs() > 1e-5 {
        return Err(TfInsertError::DenormalizedQuaternion {
            parent: parent.to_owned(),
            child: child.to_owned(),
            norm: norm_squared.sqrt(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::servo::tf::ExtrapolationDirection;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    fn secs(s: f64) -> Stamp {
        Stamp::from_secs_f64(s).unwrap()
    }

    fn shift(x: f64, y: f64, z: f64) -> Isometry3<f64> {
        Isometry3::translation(x, y, z)
    }

    /// map → odom (dynamic, x = t) → base_link (static, z = 0.1) → camera (static,
    /// rotated 90° about z); marker under camera (dynamic).
    fn robot() -> TfBuffer {
        let mut tf = TfBuffer::new(DEFAULT_CACHE_DURATION, Duration::ZERO);
        for t in [1.0, 2.0, 3.0] {
            tf.insert_dynamic("map", "odom", secs(t), &shift(t, 0.0, 0.0))
                .unwrap();
        }
        tf.insert_static("/odom", "/base_link", &shift(0.0, 0.0, 0.1))
            .unwrap();
        let camera = Isometry3::from_parts(
            Translation3::new(0.2, 0.0, 1.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        );
        tf.insert_static("base_link", "camera", &camera).unwrap();
        tf.insert_dynamic("camera", "marker", secs(2.5), &shift(1.0, 0.0, 0.0))
            .unwrap();
        tf.insert_dynamic("camera", "marker", secs(2.9), &shift(1.0, 0.0, 0.0))
            .unwrap();
        tf
    }

    #[test]
    fn chains_compose_and_invert() {
        let tf = robot();
        let map_t_marker = tf.lookup("map", "marker", secs(2.75)).unwrap();
        // odom at x = 2.75; camera at (0.2, 0, 1.1) rotated +90°: marker's x is map's y.
        let expected = Vector3::new(2.75 + 0.2, 1.0, 1.1);
        assert!((map_t_marker.translation.vector - expected).norm() < 1e-12);
        let marker_t_map = tf.lookup("marker", "map", secs(2.75)).unwrap();
        assert!((marker_t_map * map_t_marker).translation.vector.norm() < 1e-12);
        // Source above target: the target walk meets the source.
        let camera_t_odom = tf.lookup("camera", "odom", secs(100.0)).unwrap();
        let odom_t_camera = tf.lookup("odom", "camera", secs(0.0)).unwrap();
        assert!((camera_t_odom * odom_t_camera).translation.vector.norm() < 1e-12);
    }

    #[test]
    fn time_zero_is_the_latest_common_time() {
        let tf = robot();
        let found = tf.lookup_stamped("map", "marker", Stamp::ZERO).unwrap();
        assert_eq!(
            found.stamp,
            secs(2.9),
            "marker's newest (2.9) < odom's newest (3.0)"
        );
        assert!((found.target_t_source.translation.x - (2.9 + 0.2)).abs() < 1e-12);
        assert_eq!(
            tf.latest_common_time("base_link", "camera").unwrap(),
            Stamp::ZERO
        );
        assert_eq!(tf.latest_common_time("map", "odom").unwrap(), secs(3.0));
    }

    #[test]
    fn static_transforms_hold_at_all_times() {
        let tf = robot();
        for t in [0.001, 1.0, 1e6] {
            let found = tf.lookup_stamped("odom", "camera", secs(t)).unwrap();
            assert!((found.target_t_source.translation.z - 1.1).abs() < 1e-12);
            assert_eq!(found.stamp, secs(t));
        }
    }

    #[test]
    fn errors_name_frames_and_times() {
        let mut tf = robot();
        tf.insert_static("elsewhere", "lonely", &shift(0.0, 0.0, 0.0))
            .unwrap();
        let unknown = tf.lookup("map", "ar_marker_0", secs(2.0)).unwrap_err();
        assert!(
            unknown.to_string().contains("'ar_marker_0' (source_frame"),
            "{unknown}"
        );
        let apart = tf.lookup("lonely", "camera", secs(2.0)).unwrap_err();
        assert!(
            matches!(apart, TfLookupError::NotConnected { .. }),
            "{apart}"
        );
        let future = tf.lookup("map", "camera", secs(3.5)).unwrap_err();
        assert_eq!(
            future,
            TfLookupError::Extrapolation {
                target: "map".into(),
                source_frame: "camera".into(),
                child: "odom".into(),
                parent: "map".into(),
                direction: ExtrapolationDirection::Future,
                requested: secs(3.5),
                available: secs(3.0),
            }
        );
        assert!(future.to_string().contains("into the future"), "{future}");
        assert!(future.to_string().contains("3.500000000"), "{future}");
        let past = tf.lookup("camera", "marker", secs(2.0)).unwrap_err();
        assert!(past.to_string().contains("into the past"), "{past}");
        assert!(
            past.to_string()
                .contains("earliest data is at time 2.500000000"),
            "{past}"
        );
    }

    #[test]
    fn future_tolerance_uses_the_newest_sample() {
        let mut tf = TfBuffer::new(DEFAULT_CACHE_DURATION, Duration::from_millis(50));
        tf.insert_dynamic("map", "odom", secs(1.0), &shift(1.0, 0.0, 0.0))
            .unwrap();
        tf.insert_dynamic("map", "odom", secs(2.0), &shift(2.0, 0.0, 0.0))
            .unwrap();
        let held = tf.lookup("map", "odom", secs(2.04)).unwrap();
        assert_eq!(held.translation.x, 2.0);
        assert!(tf.lookup("map", "odom", secs(2.06)).is_err());
        assert_eq!(
            TfBuffer::default().future_tolerance(),
            DEFAULT_FUTURE_TOLERANCE
        );
    }

    #[test]
    fn bad_transforms_are_rejected_and_leave_the_buffer_unchanged() {
        let mut tf = TfBuffer::default();
        let nan = shift(f64::NAN, 0.0, 0.0);
        assert!(matches!(
            tf.insert_dynamic("a", "b", secs(1.0), &nan),
            Err(TfInsertError::NonFinite { .. })
        ));
        assert!(!tf.has_frame("b"));
        assert!(matches!(
            tf.insert_static("a", "/a", &shift(0.0, 0.0, 0.0)),
            Err(TfInsertError::SelfTransform { .. })
        ));
        assert!(matches!(
            tf.insert_static("", "a", &shift(0.0, 0.0, 0.0)),
            Err(TfInsertError::EmptyFrameId { .. })
        ));
        let squashed = Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(0.9, 0.0, 0.0, 0.0)),
        );
        assert!(matches!(
            tf.insert_static("a", "b", &squashed),
            Err(TfInsertError::DenormalizedQuaternion { .. })
        ));
        tf.insert_static("a", "b", &shift(1.0, 0.0, 0.0)).unwrap();
        let conflict = tf
            .insert_dynamic("a", "b", secs(1.0), &shift(1.0, 0.0, 0.0))
            .unwrap_err();
        assert!(
            conflict.to_string().contains("first received as static"),
            "{conflict}"
        );
        assert_eq!(tf.frame_names(), vec!["a", "b"]);
        tf.clear();
        assert!(tf.frame_names().is_empty());
    }

    #[test]
    fn a_loop_or_a_second_parent_is_rejected_and_the_tree_kept() {
        let mut tf = TfBuffer::default();
        tf.insert_static("a", "b", &shift(1.0, 0.0, 0.0)).unwrap();
        tf.insert_static("b", "c", &shift(1.0, 0.0, 0.0)).unwrap();
        let error = tf
            .insert_static("c", "a", &shift(1.0, 0.0, 0.0))
            .unwrap_err();
        assert!(matches!(error, TfInsertError::Loop { .. }), "{error}");
        let error = tf
            .insert_static("x", "c", &shift(5.0, 0.0, 0.0))
            .unwrap_err();
        assert!(
            matches!(&error, TfInsertError::Reparent { stored, .. } if stored == "b"),
            "{error}"
        );
        tf.insert_dynamic("a", "d", secs(1.0), &shift(0.0, 1.0, 0.0))
            .unwrap();
        let error = tf
            .insert_dynamic("c", "d", secs(2.0), &shift(0.0, 1.0, 0.0))
            .unwrap_err();
        assert!(matches!(error, TfInsertError::Reparent { .. }), "{error}");
        // The tree is as it was: a → b → c, a → d.
        let t = tf.lookup("a", "c", Stamp::ZERO).unwrap();
        assert!((t.translation.x - 2.0).abs() < 1e-12);
        let t = tf.lookup("a", "d", Stamp::ZERO).unwrap();
        assert!((t.translation.y - 1.0).abs() < 1e-12);
        // Time went back: dynamic transforms go, static ones stay.
        tf.clear_dynamic();
        assert!(tf.lookup("a", "d", Stamp::ZERO).is_err());
        assert!(tf.lookup("a", "c", Stamp::ZERO).is_ok());
        // After a clear the frame may have another parent.
        tf.clear();
        tf.insert_static("x", "c", &shift(5.0, 0.0, 0.0)).unwrap();
    }
}

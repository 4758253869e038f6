//! The samples of one child frame: a time-sorted history (dynamic, `/tf`) or one value
//! valid at all times (static, `/tf_static`); nearest-sample search and interpolation
//! as in tf2's `TimeCache` / `StaticCache`.

use std::time::Duration;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use super::ExtrapolationDirection;
use crate::servo::Stamp;

/// Index of a frame name in the buffer's name table.
pub(crate) type FrameId = usize;

/// One stored transform: `parent_T_child` at `stamp`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sample {
    pub(crate) stamp: Stamp,
    pub(crate) parent: FrameId,
    pub(crate) parent_t_child: Isometry3<f64>,
}

/// Why [`FrameCache::sample_at`] found no sample.
#[derive(Debug, Clone, Copy)]
pub(crate) struct OutOfRange {
    pub(crate) direction: ExtrapolationDirection,
    /// The nearest sample's stamp (earliest for the past, latest for the future).
    pub(crate) available: Stamp,
    /// The parent frame at that sample.
    pub(crate) parent: FrameId,
}

/// Why [`FrameCache::insert`] dropped a sample.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Dropped {
    Repeated,
    Old { newest: Stamp },
}

#[derive(Debug, Clone)]
pub(crate) enum FrameCache {
    /// Valid at all times.
    Static(Sample),
    /// Sorted by ascending stamp, no two equal stamps, never empty.
    Dynamic(Vec<Sample>),
}

impl FrameCache {
    /// Stores `sample` into a dynamic history: a repeated stamp keeps the first sample;
    /// a sample more than `max_age` older than the newest is dropped; afterwards samples
    /// more than `max_age` older than the newest are pruned (tf2's `insertData`).
    pub(crate) fn insert_dynamic(
        history: &mut Vec<Sample>,
        sample: Sample,
        max_age: Duration,
    ) -> Result<(), Dropped> {
        if let Some(newest) = history.last() {
            if newest.stamp > sample.stamp.saturating_add(max_age) {
                return Err(Dropped::Old {
                    newest: newest.stamp,
                });
            }
        }
        let index = match history.binary_search_by_key(&sample.stamp, |s| s.stamp) {
            Ok(_) => return Err(Dropped::Repeated),
            Err(index) => index,
        };
        history.insert(index, sample);
        let newest = history[history.len() - 1].stamp;
        let keep_from = history.partition_point(|s| s.stamp.saturating_add(max_age) < newest);
        history.drain(..keep_from);
        Ok(())
    }

    /// The newest stamp (ZERO for a static frame) and the parent there.
    pub(crate) fn latest(&self) -> (Stamp, FrameId) {
        match self {
            FrameCache::Static(sample) => (Stamp::ZERO, sample.parent),
            FrameCache::Dynamic(history) => {
                let newest = &history[history.len() - 1];
                (newest.stamp, newest.parent)
            }
        }
    }

    /// The transform at `time` (`ZERO` = newest): exact sample, interpolation between the
    /// two neighbours (linear translation, shortest-path slerp; tf2 takes the older one
    /// when their parents differ), the newest sample when `time` is at most
    /// `future_tolerance` past it, or which end `time` is outside.
    pub(crate) fn sample_at(
        &self,
        time: Stamp,
        future_tolerance: Duration,
    ) -> Result<Sample, OutOfRange> {
        let history = match self {
            FrameCache::Static(sample) => return Ok(*sample),
            FrameCache::Dynamic(history) => history,
        };
        let newest = history[history.len() - 1];
        let oldest = history[0];
        if time.is_zero() || time == newest.stamp {
            return Ok(newest);
        }
        if time > newest.stamp {
            return if time <= newest.stamp.saturating_add(future_tolerance) {
                Ok(newest)
            } else {
                Err(OutOfRange {
                    direction: ExtrapolationDirection::Future,
                    available: newest.stamp,
                    parent: newest.parent,
                })
            };
        }
        if time < oldest.stamp {
            return Err(OutOfRange {
                direction: ExtrapolationDirection::Past,
                available: oldest.stamp,
                parent: oldest.parent,
            });
        }
        // oldest.stamp <= time < newest.stamp, at least two samples.
        let newer_index = history.partition_point(|s| s.stamp <= time);
        let older = history[newer_index - 1];
        let newer = history[newer_index];
        if older.parent != newer.parent {
            return Ok(older);
        }
        let span = newer.stamp.as_nanos() - older.stamp.as_nanos();
        let ratio = (time.as_nanos() - older.stamp.as_nanos()) as f64 / span as f64;
        Ok(Sample {
            stamp: time,
            parent: older.parent,
            parent_t_child: interpolate(&older.parent_t_child, &newer.parent_t_child, ratio),
        })
    }
}

/// `(1 − ratio)·a + ratio·b` for the translation, tf2's slerp for the rotation.
fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, ratio: f64) -> Isometry3<f64> {
    let translation = a.translation.vector * (1.0 - ratio) + b.translation.vector * ratio;
    Isometry3::from_parts(
        Translation3::from(translation),
        slerp(&a.rotation, &b.rotation, ratio),
    )
}

/// Shortest-path spherical interpolation exactly as tf2's `Quaternion::slerp`
/// (Bullet): `θ = acos(|a·b|)` (clamped), `(sin((1−t)θ)·a ± sin(tθ)·b) / sin θ`,
/// `a` when `θ = 0`. Never panics (nalgebra's `slerp` may, for opposite quaternions).
fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, t: f64) -> UnitQuaternion<f64> {
    let (qa, qb) = (a.quaternion(), b.quaternion());
    let dot = qa.coords.dot(&qb.coords);
    let scale = (qa.norm_squared() * qb.norm_squared()).sqrt();
    let theta = (dot.abs() / scale).clamp(-1.0, 1.0).acos();
    if theta == 0.0 {
        return *a;
    }
    let inv_sin = 1.0 / theta.sin();
    let s0 = ((1.0 - t) * theta).sin() * inv_sin;
    let s1 = (t * theta).sin() * inv_sin * if dot < 0.0 { -1.0 } else { 1.0 };
    let coords = qa.coords * s0 + qb.coords * s1;
    UnitQuaternion::new_normalize(Quaternion::from(coords))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn sample(secs: u64, x: f64, yaw: f64) -> Sample {
        Sample {
            stamp: Stamp::from_nanos(secs * 1_000_000_000),
            parent: 0,
            parent_t_child: Isometry3::new(Vector3::new(x, 0.0, 0.0), Vector3::z() * yaw),
        }
    }

    fn dynamic(samples: &[Sample]) -> FrameCache {
        let mut history = Vec::new();
        for s in samples {
            FrameCache::insert_dynamic(&mut history, *s, Duration::from_secs(10)).unwrap();
        }
        FrameCache::Dynamic(history)
    }

    #[test]
    fn interpolates_translation_linearly_and_rotation_by_slerp() {
        let cache = dynamic(&[sample(2, 2.0, 0.8), sample(1, 1.0, 0.2)]);
        let mid = cache
            .sample_at(Stamp::from_nanos(1_250_000_000), Duration::ZERO)
            .unwrap();
        assert!((mid.parent_t_child.translation.x - 1.25).abs() < 1e-12);
        assert!((mid.parent_t_child.rotation.angle() - 0.35).abs() < 1e-12);
    }

    #[test]
    fn slerp_takes_the_short_way_for_sign_flipped_quaternions() {
        let a = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.1);
        let b = UnitQuaternion::new_unchecked(
            -UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3).into_inner(),
        );
        let mid = slerp(&a, &b, 0.5);
        assert!(mid.angle_to(&UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.2)) < 1e-12);
        let same = slerp(&a, &a, 0.3);
        assert_eq!(same, a);
    }

    #[test]
    fn outside_the_history_names_the_nearest_stamp() {
        let cache = dynamic(&[sample(1, 1.0, 0.0), sample(2, 2.0, 0.0)]);
        let past = cache
            .sample_at(Stamp::from_nanos(500_000_000), Duration::ZERO)
            .unwrap_err();
        assert_eq!(past.direction, ExtrapolationDirection::Past);
        assert_eq!(past.available, Stamp::from_nanos(1_000_000_000));
        let future = cache
            .sample_at(Stamp::from_nanos(2_000_000_001), Duration::ZERO)
            .unwrap_err();
        assert_eq!(future.direction, ExtrapolationDirection::Future);
        assert_eq!(future.available, Stamp::from_nanos(2_000_000_000));
    }

    #[test]
    fn future_tolerance_holds_the_newest_sample() {
        let cache = dynamic(&[sample(1, 1.0, 0.0), sample(2, 2.0, 0.0)]);
        let tolerance = Duration::from_millis(10);
        let held = cache
            .sample_at(Stamp::from_nanos(2_010_000_000), tolerance)
            .unwrap();
        assert_eq!(held.parent_t_child.translation.x, 2.0);
        assert!(
            cache
                .sample_at(Stamp::from_nanos(2_010_000_001), tolerance)
                .is_err()
        );
        let single = dynamic(&[sample(1, 1.0, 0.0)]);
        assert!(
            single
                .sample_at(Stamp::from_nanos(1_005_000_000), tolerance)
                .is_ok()
        );
        assert!(
            single
                .sample_at(Stamp::from_nanos(999_999_999), tolerance)
                .is_err()
        );
    }

    #[test]
    fn repeated_and_old_samples_are_dropped_and_history_is_pruned() {
        let max_age = Duration::from_secs(10);
        let mut history = Vec::new();
        FrameCache::insert_dynamic(&mut history, sample(1, 1.0, 0.0), max_age).unwrap();
        assert!(matches!(
            FrameCache::insert_dynamic(&mut history, sample(1, 5.0, 0.0), max_age),
            Err(Dropped::Repeated)
        ));
        FrameCache::insert_dynamic(&mut history, sample(11, 1.0, 0.0), max_age).unwrap();
        assert_eq!(history.len(), 2, "exactly max_age old is kept");
        FrameCache::insert_dynamic(&mut history, sample(12, 1.0, 0.0), max_age).unwrap();
        assert_eq!(history.len(), 2, "older than max_age is pruned");
        assert!(matches!(
            FrameCache::insert_dynamic(&mut history, sample(1, 1.0, 0.0), max_age),
            Err(Dropped::Old { .. })
        ));
        assert_eq!(history[0].parent_t_child.translation.x, 1.0);
    }
}

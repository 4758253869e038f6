//! [`EeMarkerCorrection`]: the end-effector pose from a marker fixed to the end
//! effector and seen by the goal's camera (the paper's calibration bypass), as in the
//! simulator's `EeSource::Marker`:
//!
//! ```text
//!   C  = base_T_ee(marker at stamp s) · FK(q(s))⁻¹      updated at each new detection
//!   ee = C · FK(q now)                                   every tick
//! ```
//!
//! `q(s)` is interpolated from the joint positions of recent ticks, so the camera's
//! latency is compensated; while the marker is hidden the last correction is kept.
//!
//! With a filter time τ > 0 (the node's `~ee_marker_filter_time`) `C` is a filtered
//! estimate of the calibration offset instead of the latest measurement: each new
//! measurement `C_k` moves it by the fraction `α = 1 − exp(−Δt/τ)` of the way (Δt: the
//! time since the previous detection; translation linearly, rotation by slerp), a
//! first-order low-pass on the detections, so one noisy detection moves the arm by
//! only `α` of its error (at 15 Hz and τ = 0.5 s: 12 %). The first detection is taken
//! as it is. The RMS of the measurements' distance from the estimate (m and rad, same
//! low-pass) is its spread, for diagnostics. The filter is the goal's
//! ([`super::goal_filter`], `average` without an outlier gate).

use std::collections::VecDeque;

use nalgebra::Isometry3;

use crate::servo::Stamp;
use crate::servo::goal_filter::{GoalFilter, GoalFilterKind, GoalFilterSettings};
use crate::servo::tf::TfBuffer;

/// How many past joint samples are kept for `q(s)` (at 100 Hz: 2 s).
const HISTORY: usize = 200;

/// The marker-based correction of FK and the joint history it needs.
#[derive(Debug, Clone)]
pub struct EeMarkerCorrection {
    base_frame: String,
    marker_frame: String,
    marker_t_ee: Isometry3<f64>,
    history: VecDeque<(Stamp, Vec<f64>)>,
    /// The correction `C` over the detections: the goal filter's low-pass (`average`,
    /// no outlier gate); with time constant 0 the latest measurement.
    correction: GoalFilter,
    last_detection: Option<Stamp>,
}

impl EeMarkerCorrection {
    /// A correction from `marker_frame` (looked up in `base_frame`), with the end
    /// effector at `marker_t_ee` in the marker frame.
    #[must_use]
    pub fn new(base_frame: &str, marker_frame: &str, marker_t_ee: Isometry3<f64>) -> Self {
        Self {
            base_frame: base_frame.to_owned(),
            marker_frame: marker_frame.to_owned(),
            marker_t_ee,
            history: VecDeque::with_capacity(HISTORY),
            correction: Self::filter(0.0),
            last_detection: None,
        }
    }

    /// Filters the correction with time constant `secs` (0: the latest measurement);
    /// see the module docs.
    #[must_use]
    pub fn with_filter_time(mut self, secs: f64) -> Self {
        self.correction = Self::filter(secs.max(0.0));
        self
    }

    fn filter(time: f64) -> GoalFilter {
        GoalFilter::new(GoalFilterSettings {
            kind: GoalFilterKind::Average,
            time,
            outlier_distance: 0.0,
        })
    }

    /// Forgets the joint history, the correction and the last detection (time went
    /// backwards: their stamps no longer order with the new ones).
    pub fn reset(&mut self) {
        self.history.clear();
        self.correction.reset();
        self.last_detection = None;
    }

    /// Records the joint positions `q` measured at `stamp` (call once per tick).
    pub fn record_joints(&mut self, stamp: Stamp, q: &[f64]) {
        if self.history.back().is_some_and(|(s, _)| *s >= stamp) {
            return;
        }
        let mut entry = if self.history.len() >= HISTORY {
            self.history.pop_front().map(|(_, v)| v).unwrap_or_default()
        } else {
            Vec::with_capacity(q.len())
        };
        entry.clear();
        entry.extend_from_slice(q);
        self.history.push_back((stamp, entry));
    }

    /// Joint positions at `stamp`, linearly interpolated between recorded samples (the
    /// newest for a later stamp); `None` when older than the history.
    #[must_use]
    pub fn joints_at(&self, stamp: Stamp) -> Option<Vec<f64>> {
        let (newest_stamp, newest) = self.history.back()?;
        if stamp >= *newest_stamp {
            return Some(newest.clone());
        }
        let after = self.history.iter().position(|(s, _)| *s >= stamp)?;
        let (s1, q1) = &self.history[after];
        if after == 0 {
            return (*s1 == stamp).then(|| q1.clone());
        }
        let (s0, q0) = &self.history[after - 1];
        let span = s1.checked_since(*s0).unwrap_or_default().as_secs_f64();
        let part = stamp.checked_since(*s0).unwrap_or_default().as_secs_f64();
        let w = if span > 0.0 { part / span } else { 1.0 };
        Some(q0.iter().zip(q1).map(|(a, b)| a + w * (b - a)).collect())
    }

    /// Looks the marker up; at a new detection recomputes the correction with `fk`
    /// (`base_T_ee` from FK at given joint positions). Returns whether it changed.
    pub fn update(
        &mut self,
        tf: &TfBuffer,
        mut fk: impl FnMut(&[f64]) -> Option<Isometry3<f64>>,
    ) -> bool {
        let Ok(found) = tf.lookup_stamped(&self.base_frame, &self.marker_frame, Stamp::ZERO) else {
            return false;
        };
        // Static data (stamp 0) counts as a detection at the newest joint sample.
        let stamp = if found.stamp.is_zero() {
            match self.history.back() {
                Some((s, _)) => *s,
                None => return false,
            }
        } else {
            found.stamp
        };
        if self.last_detection == Some(stamp) {
            return false;
        }
        let Some(q) = self.joints_at(stamp) else {
            return false;
        };
        let Some(fk_then) = fk(&q) else {
            return false;
        };
        let measured = found.target_t_source * self.marker_t_ee * fk_then.inverse();
        self.last_detection = Some(stamp);
        self.correction.update(&measured, stamp)
    }

    /// The spread of the measurements about the filtered correction: RMS distance (m)
    /// and angle (rad), low-passed like the estimate; zeros without a filter.
    #[must_use]
    pub fn spread(&self) -> [f64; 2] {
        self.correction.distance_and_angle_spread()
    }

    /// `C · fk_now`, once a detection has been seen.
    #[must_use]
    pub fn end_effector(&self, fk_now: &Isometry3<f64>) -> Option<Isometry3<f64>> {
        self.correction.estimate().map(|c| c * fk_now)
    }

    /// The stamp of the detection the correction comes from.
    #[must_use]
    pub fn last_detection(&self) -> Option<Stamp> {
        self.last_detection
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    use super::*;

    fn at(secs: f64) -> Stamp {
        Stamp::from_secs_f64(secs).unwrap()
    }

    /// A one-joint "arm": the end effector at x = q.
    fn fk(q: &[f64]) -> Option<Isometry3<f64>> {
        Some(Isometry3::from_parts(
            Translation3::new(q[0], 0.0, 0.5),
            UnitQuaternion::identity(),
        ))
    }

    #[test]
    fn correction_uses_the_joints_at_the_marker_stamp() {
        let mut c = EeMarkerCorrection::new("base_link", "ee_marker", Isometry3::identity());
        for k in 0..=10 {
            c.record_joints(at(1.0 + 0.1 * f64::from(k)), &[0.1 * f64::from(k)]);
        }
        assert_eq!(c.joints_at(at(1.25)).unwrap().len(), 1);
        assert!((c.joints_at(at(1.25)).unwrap()[0] - 0.25).abs() < 1e-9);
        assert!(c.joints_at(at(0.5)).is_none());
        // The true end effector is 0.02 m higher than the model says (calibration
        // error); the marker image is from t = 1.3 s (q = 0.3), seen with latency.
        let mut tf = TfBuffer::default();
        let truth = |x: f64| {
            Isometry3::from_parts(Translation3::new(x, 0.0, 0.52), UnitQuaternion::identity())
        };
        tf.insert_dynamic("base_link", "ee_marker", at(1.3), &truth(0.3))
            .unwrap();
        assert!(c.update(&tf, fk));
        assert!(!c.update(&tf, fk), "same detection: no change");
        assert_eq!(c.last_detection(), Some(at(1.3)));
        // Now (q = 1.0) the corrected pose is the truth, not the stale marker pose.
        let ee = c.end_effector(&fk(&[1.0]).unwrap()).unwrap();
        assert!(
            (ee.translation.vector - Vector3::new(1.0, 0.0, 0.52)).norm() < 1e-9,
            "{ee}"
        );
    }

    #[test]
    fn no_detection_no_correction() {
        let mut c = EeMarkerCorrection::new("base_link", "ee_marker", Isometry3::identity());
        c.record_joints(at(1.0), &[0.0]);
        assert!(!c.update(&TfBuffer::default(), fk));
        assert!(c.end_effector(&Isometry3::identity()).is_none());
    }

    #[test]
    fn the_filter_averages_noisy_detections_and_follows_a_changed_offset() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        // A fixed arm (q = 0.4) whose true end effector is 2 cm above FK; detections at
        // 15 Hz with 5 mm noise per axis.
        let sigma = 0.005;
        let noise = Normal::new(0.0, sigma).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let run = |filter_time: f64,
                   rng: &mut rand_chacha::ChaCha8Rng,
                   true_z: &dyn Fn(f64) -> f64| {
            let mut c = EeMarkerCorrection::new("base_link", "ee_marker", Isometry3::identity())
                .with_filter_time(filter_time);
            let mut tf = TfBuffer::default();
            let mut errors = Vec::new();
            for k in 0..150 {
                let t = 1.0 + f64::from(k) / 15.0;
                c.record_joints(at(t), &[0.4]);
                let n = Vector3::from_fn(|_, _| noise.sample(rng));
                let seen = Translation3::from(Vector3::new(0.4, 0.0, true_z(t)) + n);
                tf.insert_dynamic(
                    "base_link",
                    "ee_marker",
                    at(t),
                    &Isometry3::from_parts(seen, UnitQuaternion::identity()),
                )
                .unwrap();
                assert!(c.update(&tf, fk));
                let ee = c.end_effector(&fk(&[0.4]).unwrap()).unwrap();
                errors.push((
                    t,
                    (ee.translation.vector - Vector3::new(0.4, 0.0, true_z(t))).norm(),
                ));
            }
            (errors, c.spread())
        };
        let rms = |e: &[(f64, f64)], from: f64, to: f64| {
            let v: Vec<f64> = e
                .iter()
                .filter(|(t, _)| *t >= from && *t < to)
                .map(|(_, x)| x * x)
                .collect();
            (v.iter().sum::<f64>() / v.len() as f64).sqrt()
        };
        let still = |_: f64| 0.52;
        let (raw, raw_spread) = run(0.0, &mut rng, &still);
        let (filtered, spread) = run(0.5, &mut rng, &still);
        // Raw: the noise itself (σ√3 ≈ 8.7 mm); filtered after 2 s: a fraction of it.
        let (raw_rms, filtered_rms) = (rms(&raw, 3.0, 11.0), rms(&filtered, 3.0, 11.0));
        eprintln!(
            "end-effector error RMS: raw {:.2} mm, filtered {:.2} mm; spread {:.2} mm",
            raw_rms * 1e3,
            filtered_rms * 1e3,
            spread[0] * 1e3
        );
        assert!(raw_rms > 0.006, "{raw_rms}");
        assert!(
            filtered_rms < 0.4 * raw_rms,
            "filtered {filtered_rms} m vs raw {raw_rms} m"
        );
        assert_eq!(raw_spread, [0.0, 0.0]);
        // The spread estimates the measurements' scatter (σ√3 in position).
        assert!(
            (spread[0] - sigma * 3f64.sqrt()).abs() < 0.4 * sigma * 3f64.sqrt(),
            "{spread:?}"
        );
        // The offset changes by 3 cm at t = 5 s (the arm moved to a posture with another
        // calibration error): the estimate follows within a few τ.
        let step = |t: f64| if t < 5.0 { 0.52 } else { 0.55 };
        let (moved, _) = run(0.5, &mut rng, &step);
        assert!(
            rms(&moved, 5.0, 5.1) > 0.02,
            "the step is not followed at once"
        );
        assert!(
            rms(&moved, 7.5, 11.0) < 0.4 * raw_rms,
            "{}",
            rms(&moved, 7.5, 11.0)
        );
    }
}

//! [`GoalFilter`]: the goal's pose estimated from its detections instead of the latest
//! one (the node's `~goal_filter`), in the frame the goal is anchored in (the fixed
//! frame, else the base frame):
//!
//! * `latest` — the newest detection as it is (the original node);
//! * `average` — a still object: a first-order low-pass over the detections (each
//!   moves the estimate by `α = 1 − exp(−Δt/τ)` of its distance, Δt the time since
//!   the previous one, τ = `~goal_filter_time`), so the noise of a 15 Hz detector is
//!   cut to about a quarter at τ = 0.5 s;
//! * `constant_velocity` — a moving object (follow mode): an α-β filter on the position
//!   (the same α, β = α²/(2 − α), the Benedict–Bordner pair), predicted to the tick's
//!   time, which also makes up for the detector's latency; orientation low-passed.
//!
//! With `~goal_outlier_distance` > 0 a detection farther than that from the estimate
//! (predicted to its stamp) is rejected; [`REJECTIONS_TO_RESET`] rejections in a row mean
//! the object was moved, and the estimate restarts from the newest detection. The
//! spread (per-axis RMS of the residuals, low-passed like the estimate; m) is its
//! uncertainty, in diagnostics.
//!
//! The end-effector marker's correction ([`super::ee_marker`]) is the same low-pass:
//! an `average` filter without an outlier gate.
//!
//! Poses in metres and radians; times are tf stamps.

use nalgebra::{Isometry3, Translation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::servo::Stamp;

/// How many outliers in a row restart the estimate from the newest detection.
pub const REJECTIONS_TO_RESET: u32 = 3;

/// Which estimator (`~goal_filter`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GoalFilterKind {
    /// The newest detection.
    #[default]
    Latest,
    /// Low-pass over the detections (a still object).
    Average,
    /// α-β filter, predicted to the tick (a moving object).
    ConstantVelocity,
}

impl GoalFilterKind {
    /// snake_case name (parameters, diagnostics).
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Latest => "latest",
            Self::Average => "average",
            Self::ConstantVelocity => "constant_velocity",
        }
    }
}

/// The filter's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalFilterSettings {
    /// `~goal_filter`.
    pub kind: GoalFilterKind,
    /// `~goal_filter_time`: the time constant τ (s); 0 makes every filter the latest
    /// detection.
    pub time: f64,
    /// `~goal_outlier_distance` (m): detections this far from the estimate are
    /// rejected; 0: none is.
    pub outlier_distance: f64,
}

impl Default for GoalFilterSettings {
    fn default() -> Self {
        Self {
            kind: GoalFilterKind::Latest,
            time: 0.5,
            outlier_distance: 0.05,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct State {
    /// The estimate at `stamp`.
    pose: Isometry3<f64>,
    /// Linear velocity (m/s; zero unless `constant_velocity`).
    velocity: Vector3<f64>,
    stamp: Stamp,
    /// Low-passed squared residuals per axis (m²).
    residual_sq: Vector3<f64>,
    /// Low-passed squared angle between the detections and the estimate (rad²).
    angle_sq: f64,
}

/// The goal estimator; one per goal tracker.
#[derive(Debug, Clone)]
pub struct GoalFilter {
    settings: GoalFilterSettings,
    state: Option<State>,
    rejected_in_a_row: u32,
    rejected: u64,
}

fn secs_between(later: Stamp, earlier: Stamp) -> f64 {
    later
        .checked_since(earlier)
        .unwrap_or_default()
        .as_secs_f64()
}

impl GoalFilter {
    /// A filter with `settings`, empty.
    #[must_use]
    pub fn new(settings: GoalFilterSettings) -> Self {
        Self {
            settings,
            state: None,
            rejected_in_a_row: 0,
            rejected: 0,
        }
    }

    /// Whether the filter passes the newest detection through unchanged.
    #[must_use]
    pub fn is_latest(&self) -> bool {
        self.settings.kind == GoalFilterKind::Latest || self.settings.time <= 0.0
    }

    /// Forgets the estimate (a new run, or time went backwards).
    pub fn reset(&mut self) {
        self.state = None;
        self.rejected_in_a_row = 0;
    }

    /// Feeds the detection `measured` (`frame_T_goal`) of an image taken at `stamp`. A
    /// stamp not newer than the estimate's is ignored. Returns whether it was used.
    pub fn update(&mut self, measured: &Isometry3<f64>, stamp: Stamp) -> bool {
        let restart = State {
            pose: *measured,
            velocity: Vector3::zeros(),
            stamp,
            residual_sq: Vector3::zeros(),
            angle_sq: 0.0,
        };
        let Some(state) = self.state.as_mut() else {
            self.state = Some(restart);
            return true;
        };
        if stamp <= state.stamp {
            return false;
        }
        if self.settings.kind == GoalFilterKind::Latest || self.settings.time <= 0.0 {
            *state = restart;
            return true;
        }
        let dt = secs_between(stamp, state.stamp);
        let predicted = state.pose.translation.vector + state.velocity * dt;
        let residual = measured.translation.vector - predicted;
        let gate = self.settings.outlier_distance;
        if gate > 0.0 && residual.norm() > gate {
            self.rejected += 1;
            self.rejected_in_a_row += 1;
            if self.rejected_in_a_row >= REJECTIONS_TO_RESET {
                self.rejected_in_a_row = 0;
                *state = restart;
                return true;
            }
            return false;
        }
        self.rejected_in_a_row = 0;
        let alpha = 1.0 - (-dt / self.settings.time).exp();
        let angle = state.pose.rotation.angle_to(&measured.rotation);
        state.angle_sq += alpha * (angle * angle - state.angle_sq);
        if self.settings.kind == GoalFilterKind::ConstantVelocity {
            let beta = alpha * alpha / (2.0 - alpha);
            state.velocity += residual * (beta / dt);
        }
        let rotation = state
            .pose
            .rotation
            .try_slerp(&measured.rotation, alpha, 1e-9)
            // Half a turn apart (no unique path): take the detection's.
            .unwrap_or(measured.rotation);
        state.pose =
            Isometry3::from_parts(Translation3::from(predicted + residual * alpha), rotation);
        state.stamp = stamp;
        state.residual_sq += (residual.component_mul(&residual) - state.residual_sq) * alpha;
        true
    }

    /// The estimate at the stamp of the last detection it took; `None` before the first.
    #[must_use]
    pub fn estimate(&self) -> Option<Isometry3<f64>> {
        self.state.map(|s| s.pose)
    }

    /// The estimate at `now`: with `constant_velocity` predicted from its stamp at its
    /// velocity, else as it is; `None` before the first detection.
    #[must_use]
    pub fn estimate_at(&self, now: Stamp) -> Option<Isometry3<f64>> {
        let s = self.state.as_ref()?;
        let ahead = if self.settings.kind == GoalFilterKind::ConstantVelocity {
            // Never back in time, and never beyond a second of extrapolation.
            secs_between(now, s.stamp).min(1.0)
        } else {
            0.0
        };
        Some(Isometry3::from_parts(
            Translation3::from(s.pose.translation.vector + s.velocity * ahead),
            s.pose.rotation,
        ))
    }

    /// The estimate's spread: per-axis RMS of the residuals (m); zeros for `latest`.
    #[must_use]
    pub fn spread(&self) -> [f64; 3] {
        self.state.map_or([0.0; 3], |s| {
            [
                s.residual_sq.x.sqrt(),
                s.residual_sq.y.sqrt(),
                s.residual_sq.z.sqrt(),
            ]
        })
    }

    /// The spread as a distance and an angle: RMS distance (m) and RMS angle (rad) of
    /// the detections from the estimate, low-passed like it; zeros for `latest`.
    #[must_use]
    pub fn distance_and_angle_spread(&self) -> [f64; 2] {
        self.state.map_or([0.0; 2], |s| {
            [s.residual_sq.sum().sqrt(), s.angle_sq.sqrt()]
        })
    }

    /// The estimated velocity (m/s; zero unless `constant_velocity`).
    #[must_use]
    pub fn velocity(&self) -> Vector3<f64> {
        self.state.map_or_else(Vector3::zeros, |s| s.velocity)
    }

    /// Detections rejected as outliers since the node started.
    #[must_use]
    pub fn rejected(&self) -> u64 {
        self.rejected
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::UnitQuaternion;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    use super::*;

    fn at(secs: f64) -> Stamp {
        Stamp::from_secs_f64(secs).unwrap()
    }

    fn filter(kind: GoalFilterKind) -> GoalFilter {
        GoalFilter::new(GoalFilterSettings {
            kind,
            ..GoalFilterSettings::default()
        })
    }

    /// Feeds 15 Hz detections of `truth(t)` with `sigma` noise per axis for 10 s;
    /// returns the RMS error of the estimate at each detection's time plus `lag` (the
    /// tick that uses it), over the last 7 s.
    fn run(
        f: &mut GoalFilter,
        truth: impl Fn(f64) -> Vector3<f64>,
        sigma: f64,
        lag: f64,
        seed: u64,
    ) -> f64 {
        let noise = Normal::new(0.0, sigma).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut sq = Vec::new();
        for k in 0..150 {
            let t = 10.0 + f64::from(k) / 15.0;
            let z = truth(t) + Vector3::from_fn(|_, _| noise.sample(&mut rng));
            f.update(
                &Isometry3::from_parts(Translation3::from(z), UnitQuaternion::identity()),
                at(t),
            );
            if t >= 13.0 {
                let e = f.estimate_at(at(t + lag)).unwrap();
                sq.push((e.translation.vector - truth(t + lag)).norm_squared());
            }
        }
        (sq.iter().sum::<f64>() / sq.len() as f64).sqrt()
    }

    #[test]
    fn averaging_cuts_the_noise_of_a_still_object() {
        let still = |_: f64| Vector3::new(0.6, 0.1, 0.75);
        let sigma = 0.005;
        let latest = run(&mut filter(GoalFilterKind::Latest), still, sigma, 0.0, 1);
        let mut avg = filter(GoalFilterKind::Average);
        let averaged = run(&mut avg, still, sigma, 0.0, 1);
        // The latest detection: σ√3 ≈ 8.7 mm; averaged, a fraction of it.
        assert!(latest > 0.006, "{latest}");
        assert!(
            averaged < 0.4 * latest,
            "averaged {averaged} m vs latest {latest} m"
        );
        // The spread estimates σ per axis.
        for s in avg.spread() {
            assert!((s - sigma).abs() < 0.4 * sigma, "{:?}", avg.spread());
        }
        assert_eq!(filter(GoalFilterKind::Latest).spread(), [0.0; 3]);
    }

    #[test]
    fn constant_velocity_follows_a_moving_object_without_lag() {
        // 5 cm/s along y; each estimate used a tick later at 0.1 s latency.
        let moving = |t: f64| Vector3::new(0.6, 0.05 * (t - 10.0), 0.75);
        let sigma = 0.003;
        let lag = 0.1;
        let avg = run(&mut filter(GoalFilterKind::Average), moving, sigma, lag, 2);
        let mut cv = filter(GoalFilterKind::ConstantVelocity);
        let followed = run(&mut cv, moving, sigma, lag, 2);
        let latest = run(&mut filter(GoalFilterKind::Latest), moving, sigma, lag, 2);
        // The low-pass lags by about τ·v + the latency (3 cm); the α-β filter predicts.
        assert!(avg > 0.02, "{avg}");
        assert!(
            followed < 0.6 * latest,
            "cv {followed} m vs latest {latest} m"
        );
        assert!((cv.velocity().y - 0.05).abs() < 0.01, "{}", cv.velocity());
    }

    #[test]
    fn outliers_are_rejected_and_a_moved_object_restarts_the_estimate() {
        let mut f = filter(GoalFilterKind::Average);
        let pose = |x: f64| Isometry3::translation(x, 0.0, 0.7);
        for k in 0..10 {
            assert!(f.update(&pose(0.6), at(1.0 + 0.1 * f64::from(k))));
        }
        // One wild detection (a misread marker) does not move the estimate.
        assert!(!f.update(&pose(0.9), at(2.0)));
        assert_eq!(f.rejected(), 1);
        let e = f.estimate_at(at(2.0)).unwrap();
        assert!((e.translation.x - 0.6).abs() < 1e-12);
        // Older stamps are ignored.
        assert!(!f.update(&pose(0.6), at(1.5)));
        // The object was moved: three detections in a row there restart the estimate.
        assert!(!f.update(&pose(0.9), at(2.1)));
        assert!(f.update(&pose(0.9), at(2.2)));
        let e = f.estimate_at(at(2.2)).unwrap();
        assert!((e.translation.x - 0.9).abs() < 1e-12);
        f.reset();
        assert!(f.estimate_at(at(3.0)).is_none());
    }
}

//! The simulated marker detector's timeline: detections at a jittered rate,
//! delivered after a latency, kept as the latest available measurement.

use std::collections::VecDeque;

use nalgebra::Isometry3;
use rand::RngExt;

use super::faults::{Occlusion, PerceptionFaults};

/// One marker detection: what the detector measured (by default the marker's pose, in
/// the frame the caller records it in), stamped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection<T = Isometry3<f64>> {
    /// When the image was taken (s, simulated).
    pub stamp: f64,
    /// When the detection reached the controller (s).
    pub available_at: f64,
    /// The measurement.
    pub pose: T,
}

/// Detection schedule, latency queue and drop-out state of one marker.
#[derive(Debug, Clone)]
pub struct MarkerTracker<T = Isometry3<f64>> {
    faults: PerceptionFaults,
    next_detection: f64,
    pending: VecDeque<Detection<T>>,
    latest: Option<Detection<T>>,
    dropout_visible: bool,
    dropout_switch_at: f64,
}

impl<T> MarkerTracker<T> {
    /// A tracker whose first detection happens at time 0.
    pub fn new(faults: PerceptionFaults) -> Self {
        Self {
            faults,
            next_detection: 0.0,
            pending: VecDeque::new(),
            latest: None,
            dropout_visible: true,
            dropout_switch_at: f64::INFINITY,
        }
    }

    /// Whether the detector takes an image at time `t` (schedules the next one).
    pub fn due(&mut self, t: f64, rng: &mut impl RngExt) -> bool {
        if self.faults.detection_rate <= 0.0 {
            return true;
        }
        if t + 1e-12 < self.next_detection {
            return false;
        }
        let period = 1.0 / self.faults.detection_rate;
        let j = self.faults.rate_jitter.clamp(0.0, 0.99);
        let factor = if j > 0.0 {
            rng.random_range(1.0 - j..1.0 + j)
        } else {
            1.0
        };
        self.next_detection = t.max(self.next_detection) + period * factor;
        true
    }

    /// Whether the random drop-out model lets the marker be seen at `t`.
    pub fn dropout_allows(&mut self, t: f64, rng: &mut impl RngExt) -> bool {
        let Occlusion::Dropout {
            mean_visible,
            mean_hidden,
        } = self.faults.occlusion
        else {
            return true;
        };
        let exp = |rng: &mut dyn FnMut() -> f64, mean: f64| -mean * (1.0 - rng()).ln();
        if self.dropout_switch_at.is_infinite() {
            self.dropout_switch_at = exp(&mut || rng.random::<f64>(), mean_visible);
        }
        while t >= self.dropout_switch_at {
            self.dropout_visible = !self.dropout_visible;
            let mean = if self.dropout_visible {
                mean_visible
            } else {
                mean_hidden
            };
            self.dropout_switch_at += exp(&mut || rng.random::<f64>(), mean).max(1e-3);
        }
        self.dropout_visible
    }

    /// Records a detection of an image taken at `stamp`.
    pub fn record(&mut self, stamp: f64, pose: T) {
        self.pending.push_back(Detection {
            stamp,
            available_at: stamp + self.faults.latency.max(0.0),
            pose,
        });
    }

    /// The newest detection that has reached the controller by time `t`.
    pub fn latest(&mut self, t: f64) -> Option<&Detection<T>> {
        while self
            .pending
            .front()
            .is_some_and(|d| d.available_at <= t + 1e-12)
        {
            self.latest = self.pending.pop_front();
        }
        self.latest.as_ref()
    }
}

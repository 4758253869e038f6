//! Collision avoidance as velocity dampers (Faverjon–Tournassoud; mink's
//! `CollisionAvoidanceLimit`): for a pair of bodies at distance `d` whose distance rate
//! is `ḋ = rowᵀ v` (`row = nᵀ (J_b(p_b) − J_a(p_a))` over the decision velocities, from
//! the witness points and the unit normal `n` from body a to body b), once
//! `d < d_detect` the program gets the linear row
//!
//! ```text
//!   rowᵀ v ≥ −ξ · max(d − d_safe, 0) / (d_detect − d_safe)
//! ```
//!
//! (`ξ` = `collision_damper_gain`, m/s: the approach speed allowed at `d_detect`, falling
//! linearly to 0 at `d_safe`). `v = 0` always satisfies it, so the rows never make the
//! program infeasible; inside `d_safe` the pair may not get closer. The rows live in a
//! buffer of fixed capacity ([`DamperRows`]); when more pairs are close than it holds, the
//! nearest are kept and the rest counted as dropped.

use super::ControlParams;

/// The damper rows of one tick, pre-allocated (`capacity × nv` coefficients).
#[derive(Debug, Clone)]
pub struct DamperRows {
    nv: usize,
    capacity: usize,
    coeffs: Vec<f64>,
    /// Allowed approach rate (m/s, ≥ 0) of each row.
    allowed: Vec<f64>,
    /// Distance (m) of each row's pair.
    distance: Vec<f64>,
    /// Caller's tag of each row's pair (e.g. an index into its pair list).
    tag: Vec<usize>,
    len: usize,
    dropped: usize,
}

impl DamperRows {
    /// Room for `capacity` rows over `nv` decision velocities.
    pub fn new(nv: usize, capacity: usize) -> Self {
        Self {
            nv,
            capacity,
            coeffs: vec![0.0; nv * capacity],
            allowed: vec![0.0; capacity],
            distance: vec![0.0; capacity],
            tag: vec![0; capacity],
            len: 0,
            dropped: 0,
        }
    }

    /// Removes every row.
    pub fn clear(&mut self) {
        self.len = 0;
        self.dropped = 0;
    }

    /// The allowed approach rate `ξ·max(d − d_safe, 0)/(d_detect − d_safe)` (m/s) at distance `d`.
    pub fn allowed_approach(params: &ControlParams, d: f64) -> f64 {
        let span = params.collision_detection_distance - params.collision_safety_distance;
        params.collision_damper_gain * (d - params.collision_safety_distance).max(0.0) / span
    }

    /// Adds the row `rowᵀ v ≥ −allowed(d)` for a pair at distance `d` (m) with distance-rate
    /// coefficients `row` (nv entries). When the buffer is full the farthest row is
    /// replaced if `d` is nearer (else this one is dropped). Pairs at or beyond
    /// `collision_detection_distance` are ignored. Returns whether the row was kept.
    pub fn push(&mut self, params: &ControlParams, row: &[f64], d: f64, tag: usize) -> bool {
        if d.is_nan() || d >= params.collision_detection_distance || row.len() != self.nv {
            return false;
        }
        let slot = if self.len < self.capacity {
            self.len += 1;
            self.len - 1
        } else {
            let farthest =
                (0..self.len).max_by(|&a, &b| self.distance[a].total_cmp(&self.distance[b]));
            match farthest {
                Some(k) if self.distance[k] > d => {
                    self.dropped += 1;
                    k
                }
                _ => {
                    self.dropped += 1;
                    return false;
                }
            }
        };
        self.coeffs[slot * self.nv..(slot + 1) * self.nv].copy_from_slice(row);
        self.allowed[slot] = Self::allowed_approach(params, d);
        self.distance[slot] = d;
        self.tag[slot] = tag;
        true
    }

    /// Row `k`: its coefficients and allowed approach rate, if present.
    pub fn row(&self, k: usize) -> Option<(&[f64], f64)> {
        (k < self.len).then(|| {
            (
                &self.coeffs[k * self.nv..(k + 1) * self.nv],
                self.allowed[k],
            )
        })
    }

    /// The caller's tag and the distance (m) of row `k`.
    pub fn pair(&self, k: usize) -> Option<(usize, f64)> {
        (k < self.len).then(|| (self.tag[k], self.distance[k]))
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Pairs within the detection distance that did not fit (nearest kept).
    pub fn dropped(&self) -> usize {
        self.dropped
    }

    /// The capacity (rows).
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The index of a row whose constraint holds with equality at `v` (within `tol`,
    /// m/s): the row limiting the motion, if any.
    pub fn active_at(&self, v: &[f64], tol: f64) -> Option<usize> {
        (0..self.len).find(|&k| {
            let (c, allowed) = self.row(k).unwrap_or((&[], 0.0));
            let rate: f64 = c.iter().zip(v).map(|(a, b)| a * b).sum();
            rate <= -allowed + tol
        })
    }
}

//! Per-variable bounds of one tick: the hard velocity/position box and the
//! acceleration box `|v − v_prev| ≤ a·Δt`, with the safety rule between them.
//!
//! * Hard box `[lo, hi]` (always holds): the velocity bounds, tightened so that the next
//!   position stays [`LIMIT_CLEARANCE`] inside the position limits, and — for a joint
//!   with a finite acceleration limit — so that the joint can still brake to a stop
//!   before the limit: `q̇ ≤ (−aΔt + √(a²Δt² + 8a·d))/2` with `d` the distance left
//!   (the discrete form of `√(2ad)`: one tick at `q̇`, then `aΔt` less per tick; `d` less
//!   `aΔt²/8`, the most by which the formula under-counts the discrete travel), drawn for
//!   `BRAKING_FRACTION·a` and yielding to `v_prev ∓ aΔt` (encoder noise must not make a
//!   joint riding the curve brake harder than `a`). `[lo, hi]` always contains 0.
//! * Acceleration box `[l, u]` = `[v_prev − aΔt, v_prev + aΔt]` projected onto `[lo, hi]`:
//!   where the two do not overlap (a joint that must brake harder than `a` to stay
//!   inside its limits) the position limit wins and the tick reports a conflict. In the
//!   conic program the acceleration rows may additionally be relaxed by the variable
//!   `r ≥ 0` (`v − aΔt·r ≤ u`, `−v − aΔt·r ≤ −l`, cost `κ·ACCELERATION_RELAXATION_WEIGHT·r`),
//!   so a collision row can never make the program infeasible: `v = 0`, `r` large is
//!   always feasible. A base held still by the posture planner brakes to zero within the
//!   box rather than stopping dead.

use super::problem::{LIMIT_CLEARANCE, Layout};
use super::{ControlParams, Mode};
use crate::model::PositionLimits;

/// Weight (cost units per unit of `r`, unscaled) of relaxing the acceleration rows.
/// Exact-penalty size: far above any other term's slope per `aΔt` of velocity
/// (tracking ~1e-4, barriers ~1e-2), so `r = 0` whenever the rows are satisfiable.
pub(crate) const ACCELERATION_RELAXATION_WEIGHT: f64 = 10.0;

/// The braking curve toward a position limit is drawn for this fraction of the joint's
/// acceleration limit: a joint riding the curve (pulled toward its limit) needs `0.5·a`
/// to follow it; where encoder noise or backlash moves the curve by more than the rest,
/// the joint brakes at `a` (the curve yields to the acceleration limit) and still stops
/// in time, with the curve's margin (the distance a stop at `a` needs is half the curve's).
pub(crate) const BRAKING_FRACTION: f64 = 0.5;

/// The bounds of one decision variable this tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct VariableBounds {
    /// Hard lower bound (rad/s or m/s), ≤ 0.
    pub lo: f64,
    /// Hard upper bound, ≥ 0.
    pub hi: f64,
    /// The acceleration box `(l, u)` inside `[lo, hi]` and its half-width `aΔt`, when the
    /// variable has a finite acceleration limit.
    pub accel: Option<(f64, f64, f64)>,
    /// The acceleration box had to be moved to stay inside the hard box.
    pub conflict: bool,
}

impl VariableBounds {
    /// Clamps `v` to the hard box and to the acceleration box widened by `relax·aΔt`.
    pub fn clamp(&self, v: f64, relax: f64) -> f64 {
        let v = match self.accel {
            Some((l, u, c)) => v.clamp(l - c * relax, u + c * relax),
            None => v,
        };
        v.clamp(self.lo, self.hi)
    }
}

/// The acceleration limit (per s²) of decision variable `i`, `+∞` when it has none.
pub(crate) fn acceleration_limit(layout: &Layout, params: &ControlParams, i: usize) -> f64 {
    if i < layout.n {
        params.joint_acceleration_limits[i]
    } else if params.mode == Mode::Arm {
        f64::INFINITY
    } else {
        layout
            .base_axis(i)
            .map_or(f64::INFINITY, |k| params.base_acceleration_limits[k])
    }
}

/// The highest speed (≥ 0) from which a joint with acceleration limit `a` can still stop
/// within `distance` (one tick at that speed, then `aΔt` slower each tick).
pub(crate) fn braking_speed(distance: f64, a: f64, dt: f64) -> f64 {
    if !a.is_finite() {
        return f64::INFINITY;
    }
    let ad = a * dt;
    // The continuous-sum formula below under-counts the discrete travel by up to aΔt²/8.
    let d = (distance - ad * dt / 8.0).max(0.0);
    0.5 * (-ad + (ad * ad + 8.0 * a * d).sqrt())
}

/// Fills `out[i]` for every decision variable.
///
/// * `q`: joint positions; `v_prev`: the last command in decision order;
/// * `base_locked`: the base is to come to rest (an arm-only IK plan is followed);
/// * `joint_speed_cap`: an IK plan is followed: a further bound (rad/s or m/s) on every
///   arm joint's speed, and the plan's target positions — each joint's bound toward its
///   target also brakes into it (at `BRAKING_FRACTION·a`), so that the arm arrives slow
///   enough to stop there when the plan is dropped instead of coasting past it (away
///   from it the plain bound holds); both yield to `v_prev ∓ aΔt` as the braking curve
///   does.
#[allow(clippy::too_many_arguments)]
pub(crate) fn compute_bounds(
    layout: &Layout,
    params: &ControlParams,
    limits: &[PositionLimits],
    q: &[f64],
    v_prev: &[f64],
    base_locked: bool,
    joint_speed_cap: Option<(f64, &[f64])>,
    out: &mut [VariableBounds],
) {
    let dt = params.dt();
    for (i, b) in out.iter_mut().enumerate().take(layout.nv) {
        let a = acceleration_limit(layout, params, i);
        let (mut lo, mut hi) = nominal_bounds(layout, params, i);
        if let (Some((cap, target)), true) = (joint_speed_cap, i < layout.n) {
            // A joint faster than the cap slows to it within the acceleration limit.
            // Toward its planned position it also brakes into it; away from it (a
            // damper making way for another link) it keeps the plain cap.
            let c = a * dt;
            let left = target[i] - q[i];
            let into = cap.min(braking_speed(left.abs(), BRAKING_FRACTION * a, dt));
            let (up, down) = if left >= 0.0 {
                (into, cap)
            } else {
                (cap, into)
            };
            hi = hi.min(up.max(v_prev[i] - c)).max(0.0);
            lo = lo.max((-down).min(v_prev[i] + c)).min(0.0);
        }
        if i < layout.n {
            let l = limits[i];
            // The next position stays at least LIMIT_CLEARANCE inside the limits; a joint
            // already closer (or outside) may only move inwards.
            lo = lo.max((l.lower + LIMIT_CLEARANCE - q[i]) / dt).min(0.0);
            hi = hi.min((l.upper - LIMIT_CLEARANCE - q[i]) / dt).max(0.0);
            if a.is_finite() {
                // The braking curve yields to the acceleration limit (a joint noisily
                // above it brakes at `a`, with the curve's margin to spare); only the
                // position term above is hard.
                let a_brake = BRAKING_FRACTION * a;
                let c = a * dt;
                let room = LIMIT_CLEARANCE + params.joint_braking_margin[i];
                let up = braking_speed(l.upper - room - q[i], a_brake, dt);
                let down = braking_speed(q[i] - l.lower - room, a_brake, dt);
                hi = hi.min(up.max(v_prev[i] - c)).max(0.0);
                lo = lo.max((-down).min(v_prev[i] + c)).min(0.0);
            }
        }
        let locked = base_locked && i >= layout.n;
        *b = if a.is_finite() {
            let c = a * dt;
            let prev = v_prev[i];
            let (mut l0, mut u0) = (prev - c, prev + c);
            if locked {
                let toward_rest = 0.0_f64.clamp(l0, u0);
                (l0, u0) = (toward_rest, toward_rest);
            }
            VariableBounds {
                lo,
                hi,
                accel: Some((l0.clamp(lo, hi), u0.clamp(lo, hi), c)),
                conflict: u0 < lo || l0 > hi,
            }
        } else if locked {
            VariableBounds {
                lo: 0.0,
                hi: 0.0,
                accel: None,
                conflict: false,
            }
        } else {
            VariableBounds {
                lo,
                hi,
                accel: None,
                conflict: false,
            }
        };
    }
}

/// The nominal velocity bounds of variable `i` (no limit adjustment): `(lo, hi)`.
pub(crate) fn nominal_bounds(layout: &Layout, params: &ControlParams, i: usize) -> (f64, f64) {
    if i < layout.n {
        (params.joint_velocity_min[i], params.joint_velocity_max[i])
    } else {
        let k = layout.base_axis(i).unwrap_or(0);
        (params.base_velocity_min[k], params.base_velocity_max[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn braking_speed_stops_within_the_distance() {
        let (a, dt) = (2.0, 0.05);
        for d in [0.0, 1e-4, 0.01, 0.1, 0.5, 2.0] {
            let mut v = braking_speed(d, a, dt);
            let mut travelled = 0.0;
            while v > 0.0 {
                travelled += v * dt;
                v -= a * dt;
            }
            assert!(travelled <= d + 1e-12, "d {d}: travelled {travelled}");
        }
        assert_eq!(braking_speed(0.3, f64::INFINITY, dt), f64::INFINITY);
        // Large distances: √(2ad) to first order.
        let v = braking_speed(1.0, a, dt);
        assert!((v - (2.0 * a).sqrt()).abs() < a * dt);
    }
}

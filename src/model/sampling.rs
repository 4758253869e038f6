//! Random joint configurations for checks (parity against KDL, finite differences,
//! reachable goals): inside the joint limits, or deliberately outside them.

use std::f64::consts::PI;

use rand::RngExt;

use super::chain::Chain;

/// Where [`fill_random_configuration`] draws joint positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitRegion {
    /// Uniform inside `[lower, upper]`; continuous joints in `[−π, π]`.
    Inside,
    /// Every joint beyond a limit by up to half its range (either side at random);
    /// continuous joints in `[−2π, 2π]`.
    Outside,
}

/// Limits are sampled as if clamped to `±SAMPLE_BOUND` (rad or m): far beyond any
/// real joint, and small enough that the range's width never overflows (URDF loading
/// refuses infinite limits; a huge finite pair such as `±1e308` would overflow).
pub const SAMPLE_BOUND: f64 = 1e6;

/// Fills `q` (one value per chain joint, rad or m) with a random configuration.
/// Extra entries of `q` beyond the chain's joints are left alone. Never panics:
/// limits beyond [`SAMPLE_BOUND`] are sampled as that bound.
pub fn fill_random_configuration(
    chain: &Chain,
    region: LimitRegion,
    rng: &mut impl RngExt,
    q: &mut [f64],
) {
    let inside = region == LimitRegion::Inside;
    for (qi, joint) in q.iter_mut().zip(chain.joints()) {
        let (lower, upper) = match joint.position_limits() {
            None => (-PI, PI),
            Some(l) => (bounded(l.lower), bounded(l.upper)),
        };
        let (lower, upper) = (lower.min(upper), lower.max(upper));
        *qi = match (joint.position_limits(), inside) {
            (_, true) => rng.random_range(lower..=upper),
            (None, false) => rng.random_range(2.0 * lower..=2.0 * upper),
            (Some(_), false) => {
                let band = 0.5 * (upper - lower);
                let offset = rng.random_range(1e-9..=band.max(1e-9));
                if rng.random_bool(0.5) {
                    lower - offset
                } else {
                    upper + offset
                }
            }
        };
    }
}

/// `v` clamped to `±SAMPLE_BOUND`; NaN (which a loaded chain never has) as 0.
fn bounded(v: f64) -> f64 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(-SAMPLE_BOUND, SAMPLE_BOUND)
    }
}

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

/// Fills `q` (one value per chain joint, rad or m) with a random configuration.
/// Extra entries of `q` beyond the chain's joints are left alone.
pub fn fill_random_configuration(
    chain: &Chain,
    region: LimitRegion,
    rng: &mut impl RngExt,
    q: &mut [f64],
) {
    let inside = region == LimitRegion::Inside;
    for (qi, joint) in q.iter_mut().zip(chain.joints()) {
        *qi = match joint.position_limits() {
            None => {
                let bound = if inside { PI } else { 2.0 * PI };
                rng.random_range(-bound..=bound)
            }
            Some(l) if inside => rng.random_range(l.lower..=l.upper),
            Some(l) => {
                let band = 0.5 * (l.upper - l.lower);
                let offset = rng.random_range(1e-9..=band.max(1e-9));
                if rng.random_bool(0.5) {
                    l.lower - offset
                } else {
                    l.upper + offset
                }
            }
        };
    }
}

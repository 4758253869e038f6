//! The `home` configuration `setup` writes: where the robot starts in the simulator and
//! the experiments, and MoveIt's "default" pose of the self-collision matrix.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::self_collision::{PairSampling, SetupError};
use crate::model::Chain;

/// Random configurations tried around the zero pose before giving up on a clear home.
const SEARCH_SAMPLES: usize = 4000;

/// The home configuration and how clear of the robot's own body it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Home {
    /// One position per chain joint (rad or m), chain order.
    pub q: Vec<f64>,
    /// The smallest distance (m) between link pairs that stay checked (∞ without any).
    pub clearance: f64,
    /// Whether it is the zero pose (each joint at 0 clamped into its limits).
    pub is_zero_pose: bool,
}

/// Each joint at 0 clamped into its limits (continuous joints at 0).
#[must_use]
pub fn zero_pose(chain: &Chain) -> Vec<f64> {
    chain
        .joints()
        .iter()
        .map(|j| j.position_limits().map_or(0.0, |l| l.clamp(0.0)))
        .collect()
}

/// The zero pose if every link pair that stays checked (not in `ignored`, the pairs
/// always in collision) is at least `clearance` (m) apart there; else the seeded random
/// configuration nearest to it (in the joints' ranges, normalised) that is, searching
/// outward from the zero pose. Without any such configuration among the samples the
/// zero pose is returned with its (too small) clearance, for the caller to report.
///
/// # Errors
/// A distance pass failing on the chain (not on a valid configuration).
pub fn find_home(
    sampling: &PairSampling<'_>,
    chain: &Chain,
    ignored: &[[String; 2]],
    clearance: f64,
    seed: u64,
) -> Result<Home, SetupError> {
    let checked: Vec<bool> = sampling
        .link_pairs()
        .map(|[a, b]| {
            !ignored
                .iter()
                .any(|[x, y]| (x == a && y == b) || (x == b && y == a))
        })
        .collect();
    let clearance_at = |q: &[f64]| -> Result<f64, SetupError> {
        Ok(sampling
            .distances_at(q)?
            .iter()
            .zip(&checked)
            .filter(|(_, c)| **c)
            .fold(f64::INFINITY, |m, (d, _)| m.min(*d)))
    };
    let zero = zero_pose(chain);
    let zero_clearance = clearance_at(&zero)?;
    if zero_clearance >= clearance {
        return Ok(Home {
            q: zero,
            clearance: zero_clearance,
            is_zero_pose: true,
        });
    }
    // Search outward: radius growing from 2 % to the whole range of each joint.
    let spans: Vec<f64> = chain
        .joints()
        .iter()
        .map(|j| {
            j.position_limits()
                .map_or(std::f64::consts::TAU, |l| l.upper - l.lower)
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut q = zero.clone();
    for k in 0..SEARCH_SAMPLES {
        let radius = 0.02 + 0.98 * (k as f64 / SEARCH_SAMPLES as f64);
        for (i, j) in chain.joints().iter().enumerate() {
            let step = radius * spans[i] * rng.random_range(-0.5..=0.5);
            q[i] = match j.position_limits() {
                Some(l) => l.clamp(zero[i] + step),
                None => zero[i] + step,
            };
        }
        let c = clearance_at(&q)?;
        if c >= clearance {
            return Ok(Home {
                q,
                clearance: c,
                is_zero_pose: false,
            });
        }
    }
    Ok(Home {
        q: zero,
        clearance: zero_clearance,
        is_zero_pose: true,
    })
}

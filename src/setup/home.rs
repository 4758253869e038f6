//! The `home` configuration `setup` writes: where the robot starts in the simulator and
//! the experiments, and MoveIt's "default" pose of the self-collision matrix.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::self_collision::{PairSampling, SetupError};
use crate::model::Chain;

/// Steps of the search for a clear home before giving up.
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
/// always in collision) is at least `clearance` (m) apart there; else the first pose
/// that is, found by a seeded hill climb from the zero pose on the smallest clearance.
/// Without one within the search's steps, the zero pose is returned with its (too
/// small) clearance, for the caller to report.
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
    // A seeded hill climb on the smallest clearance from the zero pose: a random step of
    // one joint at a time (up to a tenth of its range, shrinking as steps fail) is kept
    // when it leaves the robot no less clear, so the pose found stays near zero. A uniform
    // search rarely finds a clear pose of a many-jointed arm beside its torso.
    let spans: Vec<f64> = chain
        .joints()
        .iter()
        .map(|j| {
            j.position_limits()
                .map_or(std::f64::consts::TAU, |l| l.upper - l.lower)
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut best, mut best_clearance) = (zero.clone(), zero_clearance);
    let mut q = zero.clone();
    let mut radius = 0.1;
    let joints = chain.joints();
    for _ in 0..SEARCH_SAMPLES {
        q.copy_from_slice(&best);
        let i = rng.random_range(0..joints.len());
        let step = radius * spans[i] * rng.random_range(-1.0..=1.0);
        q[i] = match joints[i].position_limits() {
            Some(l) => l.clamp(best[i] + step),
            None => best[i] + step,
        };
        let c = clearance_at(&q)?;
        // Steps that keep the clearance are taken too: a penetration that rising does
        // not change (an arm beside a column) is a plateau to walk across.
        if c >= best_clearance {
            best.copy_from_slice(&q);
            best_clearance = c;
            if c >= clearance {
                return Ok(Home {
                    q: best,
                    clearance: c,
                    is_zero_pose: false,
                });
            }
        } else {
            radius = (radius * 0.995).max(0.01);
        }
    }
    Ok(Home {
        q: zero,
        clearance: zero_clearance,
        is_zero_pose: true,
    })
}

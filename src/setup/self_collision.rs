//! The self-collision matrix by sampling, as MoveIt Setup Assistant builds it: which
//! link pairs never need a damper row, each with its reason.
//!
//! Every movable joint — the chain's and the passive ones outside it (head, fingers,
//! a torso not in the chain; mimic joints follow theirs) — is drawn uniformly inside its
//! limits (continuous joints in `[−π, π]`) in `samples` seeded configurations, and the distance of every pair of
//! collision bodies the controller checks is measured on the controller's own geometry
//! (primitives and mesh hulls). A link pair is disabled when it is
//!
//! * `adjacent`: its links are joined by one joint (the controller never checks those);
//! * `always`: closer than the controller's safety distance (`collision_safety_distance`,
//!   in collision included) in at least [`ALWAYS_SHARE`] of the samples — parts that
//!   overlap or sit that close by construction (a wrist's links two joints apart), which
//!   a damper could only fight;
//! * `default`: in collision at the default configuration (the robot config's `home`),
//!   where the robot starts: a pair touching there would hold the arm still;
//! * `never`: never closer than `margin` in any sample, so its row could never bind.
//!
//! Each verdict keeps what it was judged by (smallest distance, share of samples in
//! collision), written beside the pair into the robot config so a reviewer can see why.
//! Seeded per block of samples, the result does not depend on the thread count.

use std::collections::BTreeMap;

use std::f64::consts::PI;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use crate::kinematics::{CollisionWorkspace, KinematicsError, PairKind};
use crate::model::{BaseKind, CollisionModel, DisableReason, DisabledPair, RobotModel};

/// Share of samples closer than the safety distance from which a pair counts as always
/// in collision.
pub const ALWAYS_SHARE: f64 = 0.95;

/// Samples drawn with one generator (the unit of parallel work and of seeding).
const BLOCK: usize = 64;

/// How the matrix is sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SamplingOptions {
    /// Random configurations (MoveIt's default density: 10 000).
    pub samples: usize,
    /// Seed of the draws.
    pub seed: u64,
    /// A pair never closer than this (m) in any sample is disabled as `never`.
    pub margin: f64,
    /// The controller's `collision_safety_distance` (m): a pair closer than this in
    /// almost every sample is disabled as `always`.
    pub safety_distance: f64,
}

impl Default for SamplingOptions {
    fn default() -> Self {
        Self {
            samples: 10_000,
            seed: 1,
            margin: DEFAULT_NEVER_MARGIN,
            safety_distance: 0.02,
        }
    }
}

/// The default `never` margin (m): two and a half times the default
/// `collision_safety_distance` (2 cm). Sampled minima overestimate the true smallest
/// distance of a pair (the closest configuration is rarely drawn), and a disabled pair
/// is never checked again: only pairs that stay this far apart in every sample are
/// trusted never to come within the safety distance.
pub const DEFAULT_NEVER_MARGIN: f64 = 0.05;

/// What the sampling measured for one link pair the controller checks.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairStatistics {
    /// The two links, in URDF link order.
    pub links: [String; 2],
    /// Smallest signed distance over every sample (m; negative: penetration).
    pub min_distance: f64,
    /// Samples closer than the safety distance (in collision included).
    pub close: usize,
    /// Signed distance at the default configuration (m).
    pub at_default: f64,
}

/// The sampled matrix: the statistics of every checked pair and the disabled pairs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SelfCollisionMatrix {
    /// How it was sampled.
    #[serde(skip)]
    pub options: SamplingOptions,
    /// Every link pair the controller checks, with what the samples showed.
    pub pairs: Vec<PairStatistics>,
    /// The pairs to disable, with their reasons (adjacent pairs first).
    pub disabled: Vec<DisabledPair>,
}

impl SelfCollisionMatrix {
    /// How many pairs are disabled for `reason`.
    #[must_use]
    pub fn count(&self, reason: DisableReason) -> usize {
        self.disabled.iter().filter(|p| p.reason == reason).count()
    }

    /// Link pairs that stay checked.
    #[must_use]
    pub fn checked(&self) -> usize {
        self.pairs
            .iter()
            .filter(|p| {
                !self.disabled.iter().any(|d| {
                    (d.links[0] == p.links[0] && d.links[1] == p.links[1])
                        || (d.links[0] == p.links[1] && d.links[1] == p.links[0])
                })
            })
            .count()
    }
}

/// The link pairs of a collision model and what sampling measured on them.
#[derive(Debug, Clone)]
pub struct PairSampling<'a> {
    model: &'a RobotModel,
    collision: &'a CollisionModel,
    /// Link pair (indices into the URDF's links, min first) of each group.
    groups: Vec<(usize, usize)>,
    /// Group of each of the collision model's self-collision pairs.
    pair_group: Vec<usize>,
    options: SamplingOptions,
    min: Vec<f64>,
    hits: Vec<usize>,
}

impl<'a> PairSampling<'a> {
    /// Samples every self-collision pair of `collision` (build it WITHOUT disabled
    /// pairs, so that every pair is measured) in `options.samples` random
    /// configurations.
    ///
    /// # Errors
    /// A margin that is not a finite number ≥ 0, or zero samples.
    pub fn new(
        model: &'a RobotModel,
        collision: &'a CollisionModel,
        options: &SamplingOptions,
    ) -> Result<Self, SetupError> {
        if !(options.margin.is_finite() && options.margin >= 0.0) {
            return Err(SetupError::Invalid(format!(
                "the never-in-collision margin {} m must be a finite number ≥ 0",
                options.margin
            )));
        }
        if !(options.safety_distance.is_finite() && options.safety_distance >= 0.0) {
            return Err(SetupError::Invalid(format!(
                "the safety distance {} m must be a finite number ≥ 0",
                options.safety_distance
            )));
        }
        if options.samples == 0 {
            return Err(SetupError::Invalid("at least one sample is needed".into()));
        }
        let bodies = collision.bodies();
        let link_index = |name: &str| {
            model
                .link_names()
                .iter()
                .position(|l| l == name)
                .unwrap_or(usize::MAX)
        };
        let mut index: BTreeMap<(usize, usize), usize> = BTreeMap::new();
        let mut groups = Vec::new();
        let mut pair_group = Vec::with_capacity(collision.self_collision_pairs().len());
        for &[a, b] in collision.self_collision_pairs() {
            let (la, lb) = (link_index(bodies[a].link()), link_index(bodies[b].link()));
            let key = (la.min(lb), la.max(lb));
            let g = *index.entry(key).or_insert_with(|| {
                groups.push(key);
                groups.len() - 1
            });
            pair_group.push(g);
        }
        let mut sampling = Self {
            model,
            collision,
            groups,
            pair_group,
            options: *options,
            min: Vec::new(),
            hits: Vec::new(),
        };
        sampling.sample();
        Ok(sampling)
    }

    fn sample(&mut self) {
        let n_groups = self.groups.len();
        let chain = self.collision.chain();
        let ws = CollisionWorkspace::new(self.collision, BaseKind::None, 0);
        let options = self.options;
        let blocks = options.samples.div_ceil(BLOCK);
        let this = &*self;
        let passive = self.collision.passive_joints();
        let partial: Vec<(Vec<f64>, Vec<usize>)> = (0..blocks)
            .into_par_iter()
            .map_init(
                || {
                    (
                        ws.clone(),
                        vec![0.0; chain.dof()],
                        vec![0.0; passive.len()],
                        vec![0.0; n_groups],
                    )
                },
                |(ws, q, p, d), block| {
                    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
                    rng.set_stream(block as u64);
                    let mut min = vec![f64::INFINITY; n_groups];
                    let mut hits = vec![0_usize; n_groups];
                    let n = BLOCK.min(options.samples - block * BLOCK);
                    for _ in 0..n {
                        crate::model::fill_random_configuration(
                            chain,
                            crate::model::LimitRegion::Inside,
                            &mut rng,
                            q,
                        );
                        // Every movable joint outside the chain too (mimic joints follow
                        // theirs in the workspace): a head turned, fingers closed.
                        for (pi, j) in p.iter_mut().zip(passive) {
                            *pi = match j.joint().position_limits() {
                                Some(l) => rng.random_range(l.lower..=l.upper),
                                None => rng.random_range(-PI..=PI),
                            };
                        }
                        // A sampled configuration is inside the limits and finite: the
                        // pass cannot fail on it.
                        if ws.set_passive_positions(this.collision, p).is_err()
                            || this.fill_distances(ws, q, d).is_err()
                        {
                            continue;
                        }
                        for g in 0..n_groups {
                            min[g] = min[g].min(d[g]);
                            hits[g] += usize::from(d[g] <= options.safety_distance);
                        }
                    }
                    (min, hits)
                },
            )
            .collect();
        let mut min = vec![f64::INFINITY; n_groups];
        let mut hits = vec![0_usize; n_groups];
        for (m, h) in partial {
            for g in 0..n_groups {
                min[g] = min[g].min(m[g]);
                hits[g] += h[g];
            }
        }
        self.min = min;
        self.hits = hits;
    }

    /// The smallest signed distance (m) of each link pair at `q` into `out`.
    fn fill_distances(
        &self,
        ws: &mut CollisionWorkspace,
        q: &[f64],
        out: &mut [f64],
    ) -> Result<(), KinematicsError> {
        out.iter_mut().for_each(|d| *d = f64::INFINITY);
        ws.compute_clearance(self.collision, q, &[])?;
        let pairs = self.collision.self_collision_pairs();
        for p in ws.proximities() {
            if let PairKind::SelfCollision { body_a, body_b } = p.pair {
                // Pairs are in lexicographic order of (a, b), a < b.
                if let Ok(k) = pairs.binary_search(&[body_a.min(body_b), body_a.max(body_b)]) {
                    let g = self.pair_group[k];
                    out[g] = out[g].min(p.distance);
                }
            }
        }
        Ok(())
    }

    /// The smallest signed distance (m) of each link pair at `q`, in the order of
    /// [`Self::link_pairs`].
    ///
    /// # Errors
    /// `q` does not fit the chain.
    pub fn distances_at(&self, q: &[f64]) -> Result<Vec<f64>, SetupError> {
        // The passive joints at their defaults (0 clamped into their limits).
        let mut ws = CollisionWorkspace::new(self.collision, BaseKind::None, 0);
        let mut out = vec![0.0; self.groups.len()];
        self.fill_distances(&mut ws, q, &mut out)?;
        Ok(out)
    }

    /// The link pairs measured, as names.
    pub fn link_pairs(&self) -> impl ExactSizeIterator<Item = [&str; 2]> + '_ {
        let links = self.model.link_names();
        self.groups
            .iter()
            .map(|&(a, b)| [links[a].as_str(), links[b].as_str()])
    }

    /// The pairs closer than the safety distance in at least [`ALWAYS_SHARE`] of the
    /// samples.
    #[must_use]
    pub fn always_in_collision(&self) -> Vec<[String; 2]> {
        self.link_pairs()
            .zip(&self.hits)
            .filter(|(_, h)| self.share(**h) >= ALWAYS_SHARE)
            .map(|([a, b], _)| [a.to_owned(), b.to_owned()])
            .collect()
    }

    fn share(&self, hits: usize) -> f64 {
        hits as f64 / self.options.samples as f64
    }

    /// The matrix with `default_q` as the default configuration.
    ///
    /// # Errors
    /// `default_q` does not fit the chain.
    pub fn matrix(&self, default_q: &[f64]) -> Result<SelfCollisionMatrix, SetupError> {
        let at_default = self.distances_at(default_q)?;
        let mut pairs = Vec::with_capacity(self.groups.len());
        let mut disabled = adjacent_pairs(self.model, self.collision);
        for (g, [a, b]) in self.link_pairs().enumerate() {
            let stats = PairStatistics {
                links: [a.to_owned(), b.to_owned()],
                min_distance: self.min[g],
                close: self.hits[g],
                at_default: at_default[g],
            };
            let share = self.share(stats.close);
            let reason = if share >= ALWAYS_SHARE {
                Some(DisableReason::Always)
            } else if stats.at_default <= 0.0 {
                Some(DisableReason::Default)
            } else if stats.min_distance >= self.options.margin {
                Some(DisableReason::Never)
            } else {
                None
            };
            let adjacent = disabled.iter().any(|p| {
                p.reason == DisableReason::Adjacent
                    && ((p.links[0] == a && p.links[1] == b)
                        || (p.links[0] == b && p.links[1] == a))
            });
            if let (Some(reason), false) = (reason, adjacent) {
                disabled.push(DisabledPair {
                    links: stats.links.clone(),
                    reason,
                    min_distance: Some(round_mm(stats.min_distance)),
                    close_share: Some((share * 1000.0).round() / 1000.0),
                });
            }
            pairs.push(stats);
        }
        Ok(SelfCollisionMatrix {
            options: self.options,
            pairs,
            disabled,
        })
    }
}

/// Pairs of links with collision geometry that are adjacent as MoveIt counts them:
/// joined by one joint, or by a path of joints through links without geometry (a
/// fixed frame between a wrist and its gripper).
fn adjacent_pairs(model: &RobotModel, collision: &CollisionModel) -> Vec<DisabledPair> {
    let has_geometry: std::collections::BTreeSet<&str> =
        collision.bodies().iter().map(|b| b.link()).collect();
    let parent: BTreeMap<&str, &str> = model.joint_links().map(|(p, c)| (c, p)).collect();
    let mut pairs = Vec::new();
    for link in model.link_names() {
        if !has_geometry.contains(link.as_str()) {
            continue;
        }
        // The nearest ancestor with geometry.
        let mut up = parent.get(link.as_str()).copied();
        while let Some(p) = up {
            if has_geometry.contains(p) {
                pairs.push(DisabledPair {
                    links: [p.to_owned(), link.clone()],
                    reason: DisableReason::Adjacent,
                    min_distance: None,
                    close_share: None,
                });
                break;
            }
            up = parent.get(p).copied();
        }
    }
    pairs
}

/// `d` rounded to the millimetre (m), infinities kept.
fn round_mm(d: f64) -> f64 {
    if d.is_finite() {
        (d * 1000.0).round() / 1000.0
    } else {
        d
    }
}

/// What `setup` and `check` can fail on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// The robot model, its chain or its collision geometry.
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// A distance pass.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// An option or a value that cannot be used.
    #[error("{0}")]
    Invalid(String),
}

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
//! program infeasible; inside `d_safe` the pair may not get closer — and is pushed apart
//! at `ξ·(d_safe − d)/(d_detect − d_safe)` as far as the acceleration box allows
//! (`DamperRows::yield_to`, so the box always holds a command satisfying each row).
//!
//! With acceleration limits ([`DamperRows::with_acceleration_limits`]) the allowed
//! approach speed is also capped by a braking curve, so that the acceleration box can
//! always follow the row down to 0 at `d_safe`:
//!
//! ```text
//!   rowᵀ v ≥ −min(ξ · max(d − d_safe, 0) / (d_detect − d_safe), √(2·a_row·(d − d_safe)))
//! ```
//!
//! (in the discrete form of the joint-limit braking curve, `src/control/bounds.rs`), drawn for
//! `a_row = BRAKING_FRACTION · Σ_i |row_i|·a_i`: the fastest the box `|v − v_prev| ≤ aΔt`
//! can change this pair's distance rate, halved. The linear profile alone asks for a
//! deceleration of `(ξ/(d_detect − d_safe))²·(d − d_safe)` — up to 0.9 m/s² with the
//! defaults — which a pair moved by a few short links (the gripper and the forearm:
//! three wrist joints, 0.1 m levers, ~0.6 m/s²) cannot give within the limits; the other
//! half of the box is left for the row itself changing from tick to tick (the witness
//! points move, the links turn).
//!
//! Rows can also conflict with each other inside the acceleration box where each alone
//! fits it; the controller then lets the rows that the conflicting solution, clamped into
//! the box, breaks yield just as far as that clamped command needs (never beyond what
//! still stops the pair), step by step ([`ConflictYield`],
//! [`DamperRows::yield_at_conflict`]), and solves again, keeping that solution only if it
//! needs no relaxation. Between boxes the nearest features switch as links turn (a
//! gripper's corner rolling toward the forearm), and the new feature's row can approach
//! faster than one tick of the box can brake: near a contact the controller also takes
//! the pairs at the configuration the last command leads to in [`LOOKAHEAD_TIME`], and a
//! pair whose row there differs from its row now gets that row too
//! ([`DamperRows::push_lookahead`]). The rows live in a
//! buffer of fixed capacity ([`DamperRows`]); when more pairs are close than it holds, the
//! nearest are kept and the rest counted as dropped.

use super::ControlParams;
use super::bounds::{BRAKING_FRACTION, VariableBounds, braking_speed};

/// The damper rows of one tick, pre-allocated (`capacity × nv` coefficients).
#[derive(Debug, Clone)]
pub struct DamperRows {
    nv: usize,
    capacity: usize,
    coeffs: Vec<f64>,
    /// Allowed approach rate (m/s; ≥ 0, but < 0 — a separation asked for — inside
    /// `d_safe` after [`Self::yield_to`]) of each row.
    allowed: Vec<f64>,
    /// Distance (m) of each row's pair.
    distance: Vec<f64>,
    /// Rank of each row for the capacity (smaller kept): the distance the pair would
    /// have after [`URGENCY_HORIZON`] at the reference command's approach rate.
    rank: Vec<f64>,
    /// The command the ranks are taken at (decision order; the last command).
    reference: Vec<f64>,
    /// Caller's tag of each row's pair (e.g. an index into its pair list).
    tag: Vec<usize>,
    /// Acceleration limit (per s²) of each decision velocity (`+∞`: none).
    acceleration_limits: Vec<f64>,
    /// The rows pushed since the last [`Self::clear`] (not carried over), before it:
    /// coefficients and distances, `prev_len` of them.
    prev_coeffs: Vec<f64>,
    prev_distance: Vec<f64>,
    prev_len: usize,
    /// The allowed rates before [`Self::yield_at_conflict`] (restored by
    /// [`Self::undo_conflict_yield`]).
    saved_allowed: Vec<f64>,
    /// Rows `[0, program_len)` go into the program; the rest are parked
    /// ([`Self::park_redundant`]).
    program_len: usize,
    len: usize,
    dropped: usize,
}

/// A row yields to the acceleration limits only as far as braking at the full limits
/// still stops the pair this fraction of `collision_safety_distance` apart.
const YIELD_STOP_FRACTION: f64 = 0.5;

/// How far the rows binding at an acceleration conflict yield
/// ([`DamperRows::yield_at_conflict`]), tried in this order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ConflictYield {
    /// As far as braking at the full limits still stops the pair `d_safe/2` apart; a pair
    /// already inside `d_safe` is held (`ḋ ≥ 0`) rather than pushed apart.
    HoldInside,
    /// As far as braking at the full limits still stops the pair `d_safe/2` apart, also
    /// inside `d_safe`.
    StopAtHalf,
}

impl ConflictYield {
    /// Every step, in the order tried.
    pub(crate) const STEPS: [ConflictYield; 2] =
        [ConflictYield::HoldInside, ConflictYield::StopAtHalf];
}

/// How much (m/s) beyond the approach rate of the clamped conflicting command a row
/// yields at a conflict ([`DamperRows::yield_at_conflict`]): the clamped command sits at
/// a corner of the acceleration box, and a row through that very corner would leave the
/// program a sliver of a feasible set (a degenerate optimum, hard for an interior-point
/// method). 1 mm/s lets the pair come 0.05 mm nearer in a tick at 20 Hz.
const CONFLICT_YIELD_MARGIN: f64 = 1e-3;

/// A row whose fastest approach over the acceleration box is within this (m/s) of its
/// allowed rate is kept in the program ([`DamperRows::park_redundant`]).
const REDUNDANCY_MARGIN: f64 = 1e-6;

/// Lookahead (s) of the rows' rank for the capacity: 5 ticks at 20 Hz.
const URGENCY_HORIZON: f64 = 0.25;

/// The fastest (m/s²) the acceleration limits `a` (per decision velocity) let a pair's
/// distance rate `rowᵀv` change: `Σ_i |row_i|·a_i` (`+∞` when an unlimited velocity
/// moves the pair).
fn deceleration_capacity(row: &[f64], a: &[f64]) -> f64 {
    row.iter()
        .zip(a)
        .filter(|(c, _)| **c != 0.0)
        .map(|(c, a)| c.abs() * a)
        .sum()
}

/// The distance rate `rowᵀv` (m/s) of a row at the command `v` (decision order).
fn rate_at(row: &[f64], v: &[f64]) -> f64 {
    row.iter().zip(v).map(|(a, b)| a * b).sum()
}

/// The smallest and largest distance rate `rowᵀv` (m/s) over the acceleration box of
/// `bounds` (the hard box for a variable without acceleration limit): separable, so
/// `Σ min(c_i l_i, c_i u_i)` and `Σ max(…)`.
fn rate_range(row: &[f64], bounds: &[VariableBounds]) -> (f64, f64) {
    row.iter()
        .zip(bounds)
        .fold((0.0, 0.0), |(lo, hi), (ci, b)| {
            let (l, u) = b.accel.map_or((b.lo, b.hi), |(l, u, _)| (l, u));
            (lo + (ci * l).min(ci * u), hi + (ci * l).max(ci * u))
        })
}

/// Tag of a row carried over from the last tick ([`DamperRows::carry_over`]).
pub const CARRIED_OVER: usize = usize::MAX;

/// Tag of a row taken from the configuration the last command leads to
/// ([`DamperRows::push_lookahead`]).
pub const LOOKAHEAD: usize = usize::MAX - 1;

/// How far ahead (s) [`DamperRows::push_lookahead`]'s configuration is: 5 ticks at 20 Hz.
pub const LOOKAHEAD_TIME: f64 = URGENCY_HORIZON;

/// Pairs within `collision_safety_distance` plus this (m) make the controller look
/// ahead ([`DamperRows::push_lookahead`]); farther pairs have the damper's room to
/// follow a feature change.
pub const LOOKAHEAD_RANGE: f64 = 0.03;

impl DamperRows {
    /// Room for `capacity` rows over `nv` decision velocities (no acceleration limits:
    /// the linear damper profile alone).
    pub fn new(nv: usize, capacity: usize) -> Self {
        Self::with_acceleration_limits(capacity, &vec![f64::INFINITY; nv])
    }

    /// Room for `capacity` rows over the decision velocities whose acceleration limits
    /// (per s², `+∞` for none) are `acceleration_limits`: the allowed approach speed is
    /// capped by the braking curve of the module docs.
    pub fn with_acceleration_limits(capacity: usize, acceleration_limits: &[f64]) -> Self {
        let nv = acceleration_limits.len();
        Self {
            nv,
            capacity,
            coeffs: vec![0.0; nv * capacity],
            allowed: vec![0.0; capacity],
            distance: vec![0.0; capacity],
            rank: vec![0.0; capacity],
            reference: vec![0.0; nv],
            tag: vec![0; capacity],
            acceleration_limits: acceleration_limits.to_vec(),
            prev_coeffs: vec![0.0; nv * capacity],
            prev_distance: vec![0.0; capacity],
            prev_len: 0,
            saved_allowed: vec![0.0; capacity],
            program_len: 0,
            len: 0,
            dropped: 0,
        }
    }

    /// Removes every row (keeping the pushed ones for [`Self::carry_over`]), ranking the
    /// rows pushed next at the command `reference` (decision order): when more pairs are
    /// close than the capacity holds, a far pair approaching fast is kept before a near
    /// one at rest. A wrong length ranks by distance alone.
    pub fn clear_at(&mut self, reference: &[f64]) {
        self.clear();
        if reference.len() == self.nv {
            self.reference.copy_from_slice(reference);
        } else {
            self.reference.iter_mut().for_each(|v| *v = 0.0);
        }
    }

    /// Removes every row (keeping the pushed ones for [`Self::carry_over`]).
    pub fn clear(&mut self) {
        self.prev_len = 0;
        for k in 0..self.len {
            if self.tag[k] == CARRIED_OVER || self.tag[k] == LOOKAHEAD {
                continue;
            }
            let (src, dst) = (k * self.nv, self.prev_len * self.nv);
            self.prev_coeffs[dst..dst + self.nv].copy_from_slice(&self.coeffs[src..src + self.nv]);
            self.prev_distance[self.prev_len] = self.distance[k];
            self.prev_len += 1;
        }
        self.len = 0;
        self.program_len = 0;
        self.dropped = 0;
    }

    /// Adds the rows pushed before the last [`Self::clear`] again (tag [`CARRIED_OVER`]),
    /// each at the distance predicted for it after the command `v_prev` (decision order):
    /// `d + Δt·rowᵀv_prev`. Between two boxes whose nearest faces are almost parallel the
    /// witness points jump across the contact patch from tick to tick, and with them the
    /// row (the distance rate is the least over the patch, and the rotation terms change
    /// sign from one end to the other); a command on one tick's row then breaks the next
    /// tick's by more than the acceleration box can correct. Keeping both ends' rows for
    /// a tick holds the pair at both. Call after this tick's pushes (nearest kept).
    pub fn carry_over(&mut self, params: &ControlParams, v_prev: &[f64]) {
        if v_prev.len() != self.nv {
            return;
        }
        let dt = params.dt();
        for k in 0..self.prev_len {
            let c = k * self.nv;
            let rate = rate_at(&self.prev_coeffs[c..c + self.nv], v_prev);
            let d = self.prev_distance[k] + dt * rate;
            let row = std::mem::take(&mut self.prev_coeffs);
            self.push(params, &row[c..c + self.nv], d, CARRIED_OVER);
            self.prev_coeffs = row;
        }
    }

    /// Adds the row of a pair found at the configuration the last command `v_prev`
    /// (decision order) leads to in [`LOOKAHEAD_TIME`] (`row_ahead`, at distance
    /// `d_ahead` there), when it differs from the pair's row now (`row_now`, `None`:
    /// the pair is not close now) by more than one tick of the acceleration box can
    /// change its rate at `v_prev`. Between boxes the nearest features switch (a
    /// gripper's corner turning toward the forearm as the wrist rolls): the row of the
    /// pair jumps, and where the new feature approaches faster than the box can brake
    /// within a tick no command within the limits keeps it. Constraining the coming
    /// feature now — at the distance it has now to first order,
    /// `d_ahead − LOOKAHEAD_TIME·row_aheadᵀv_prev` — gives the box the ticks it needs.
    /// Returns whether a row was added (tag [`LOOKAHEAD`]).
    pub fn push_lookahead(
        &mut self,
        params: &ControlParams,
        v_prev: &[f64],
        row_ahead: &[f64],
        d_ahead: f64,
        row_now: Option<&[f64]>,
    ) -> bool {
        if v_prev.len() != self.nv || row_ahead.len() != self.nv {
            return false;
        }
        let rate_ahead = rate_at(row_ahead, v_prev);
        if let Some(now) = row_now {
            let one_tick = params.dt() * deceleration_capacity(now, &self.acceleration_limits);
            if now.len() != self.nv || (rate_ahead - rate_at(now, v_prev)).abs() <= one_tick {
                return false;
            }
        }
        let d_now = d_ahead - LOOKAHEAD_TIME * rate_ahead;
        self.push(params, row_ahead, d_now, LOOKAHEAD)
    }

    /// The allowed approach rate `ξ·max(d − d_safe, 0)/(d_detect − d_safe)` (m/s) at distance `d`.
    pub fn allowed_approach(params: &ControlParams, d: f64) -> f64 {
        let span = params.collision_detection_distance - params.collision_safety_distance;
        params.collision_damper_gain * (d - params.collision_safety_distance).max(0.0) / span
    }

    /// The allowed approach rate (m/s) of a row with coefficients `row` at distance `d`:
    /// [`Self::allowed_approach`], capped by the braking curve of the module docs.
    pub fn allowed_approach_braking(&self, params: &ControlParams, row: &[f64], d: f64) -> f64 {
        let linear = Self::allowed_approach(params, d);
        let a_row = deceleration_capacity(row, &self.acceleration_limits);
        let gap = (d - params.collision_safety_distance).max(0.0);
        linear.min(braking_speed(gap, BRAKING_FRACTION * a_row, params.dt()))
    }

    /// Adds the row `rowᵀ v ≥ −allowed(d)` for a pair at distance `d` (m) with distance-rate
    /// coefficients `row` (nv entries). When the buffer is full a row carried over is
    /// replaced, else the one of the worst rank ([`Self::clear_at`]; the distance when
    /// no reference command was given) if this one ranks better (else this one is
    /// dropped). Pairs at or beyond
    /// `collision_detection_distance` are ignored. Returns whether the row was kept.
    pub fn push(&mut self, params: &ControlParams, row: &[f64], d: f64, tag: usize) -> bool {
        if d.is_nan() || d >= params.collision_detection_distance || row.len() != self.nv {
            return false;
        }
        // A pair no decision velocity moves (the base and the floor in arm mode): no
        // command changes its distance, and its row would only take a slot.
        if row.iter().all(|c| c.abs() < 1e-12) {
            return false;
        }
        let carried = tag == CARRIED_OVER;
        let rate = rate_at(row, &self.reference);
        let rank = d + URGENCY_HORIZON * rate.min(0.0);
        let slot = if self.len < self.capacity {
            self.len += 1;
            self.len - 1
        } else {
            // A row carried over gives way first (this tick's rows are the ones that
            // count), and only to another one carried over; then the farthest row.
            let victim = (0..self.len)
                .filter(|&k| !carried || self.tag[k] == CARRIED_OVER)
                .max_by(|&a, &b| {
                    let key = |k: usize| (self.tag[k] == CARRIED_OVER, self.rank[k]);
                    let (ca, da) = key(a);
                    let (cb, db) = key(b);
                    ca.cmp(&cb).then(da.total_cmp(&db))
                });
            let evictable =
                |k: usize| (self.tag[k] == CARRIED_OVER && !carried) || self.rank[k] > rank;
            match victim {
                Some(k) if evictable(k) => {
                    self.dropped += usize::from(!carried && self.tag[k] != CARRIED_OVER);
                    k
                }
                _ => {
                    self.dropped += usize::from(!carried);
                    return false;
                }
            }
        };
        self.coeffs[slot * self.nv..(slot + 1) * self.nv].copy_from_slice(row);
        self.allowed[slot] = self.allowed_approach_braking(params, row, d);
        self.distance[slot] = d;
        self.rank[slot] = rank;
        self.tag[slot] = tag;
        self.program_len = self.len;
        true
    }

    /// Parks every row that cannot bind inside the acceleration box of `bounds` (its
    /// fastest approach over the box, `min rowᵀv = Σ min(c_i l_i, c_i u_i)`, already
    /// meets its allowed rate), so that the program gets only the rows that can: most
    /// pairs within `collision_detection_distance` are far enough that no command the
    /// acceleration limits allow this tick can break their row. The optimum is the same
    /// as with every row as long as the acceleration rows are not relaxed (a conflict):
    /// the caller then puts the parked rows back ([`Self::restore_parked`]) and solves
    /// again. (The interior-point solution moves within the solver's tolerance: the
    /// parked rows no longer shape its central path.) Returns how many rows were parked;
    /// the rows keep their tags and data, in a new order (the program's rows first).
    pub(crate) fn park_redundant(&mut self, bounds: &[VariableBounds]) -> usize {
        let mut kept = 0;
        for k in 0..self.len {
            let c = &self.coeffs[k * self.nv..(k + 1) * self.nv];
            let (fastest, _) = rate_range(c, bounds);
            // (A margin for the solver's tolerance: a row this close to binding stays.)
            if bounds.len() < self.nv || fastest < -self.allowed[k] + REDUNDANCY_MARGIN {
                self.swap_rows(k, kept);
                kept += 1;
            }
        }
        self.program_len = kept;
        self.len - kept
    }

    /// Puts the rows parked by [`Self::park_redundant`] back into the program.
    pub(crate) fn restore_parked(&mut self) {
        self.program_len = self.len;
    }

    /// Rows that go into the program (the first ones; see [`Self::park_redundant`]).
    pub fn program_len(&self) -> usize {
        self.program_len
    }

    /// Row `k` of the program: as [`Self::row`], `None` for a parked row.
    pub fn program_row(&self, k: usize) -> Option<(&[f64], f64)> {
        if k < self.program_len {
            self.row(k)
        } else {
            None
        }
    }

    fn swap_rows(&mut self, a: usize, b: usize) {
        if a == b {
            return;
        }
        for i in 0..self.nv {
            self.coeffs.swap(a * self.nv + i, b * self.nv + i);
        }
        self.allowed.swap(a, b);
        self.distance.swap(a, b);
        self.rank.swap(a, b);
        self.tag.swap(a, b);
    }

    /// Lets every row yield to the acceleration limits, as the joint-limit braking curve
    /// does: where even the slowest approach the acceleration box allows
    /// (`max rowᵀv` over `v ∈ [l, u]`, the box of `bounds`) is faster than the row's
    /// allowed rate, the row asks for that slowest approach instead — the pair brakes as
    /// hard as the limits allow (the profile was drawn for `BRAKING_FRACTION` of that, so
    /// it stops short of where the profile would have) — as far as braking at the full
    /// limits still stops it `YIELD_STOP_FRACTION·d_safe` apart; beyond that the row
    /// does not yield (a genuine conflict). The rows' cause is the discrete
    /// tick: the row itself moves between ticks (the links turn, the witness points
    /// slide), and a command on last tick's row can break this tick's by more than the
    /// box corrects. Returns how many rows yielded. Rows can then still conflict with
    /// each other or with a position limit: the acceleration rows' relaxation settles it
    /// (a safety row wins, reported as an acceleration conflict).
    pub(crate) fn yield_to(&mut self, params: &ControlParams, bounds: &[VariableBounds]) -> usize {
        let mut yielded = 0;
        let dt = params.dt();
        let d_min = YIELD_STOP_FRACTION * params.collision_safety_distance;
        for k in 0..self.len {
            let c = &self.coeffs[k * self.nv..(k + 1) * self.nv];
            let a_row = deceleration_capacity(c, &self.acceleration_limits);
            // The fastest approach from which braking at the full limits still stops
            // YIELD_STOP_FRACTION·d_safe apart: beyond it the row does not yield.
            let stoppable = braking_speed((self.distance[k] - d_min).max(0.0), a_row, dt);
            // (The distance rate: the largest one over the box is the slowest approach.)
            let (_, slowest) = rate_range(c, bounds);
            if slowest < -self.allowed[k] {
                let allowed = (-slowest).min(stoppable);
                if allowed > self.allowed[k] {
                    self.allowed[k] = allowed;
                    yielded += 1;
                }
            } else if self.distance[k] < params.collision_safety_distance && slowest > 0.0 {
                // Inside d_safe the pair is pushed apart along the damper's slope, as
                // fast as the acceleration box allows: "not closer" alone lets the
                // second-order terms (a turning link, a command that chatters between
                // two rows) creep it toward contact.
                let span = params.collision_detection_distance - params.collision_safety_distance;
                let repel = params.collision_damper_gain
                    * (params.collision_safety_distance - self.distance[k])
                    / span;
                self.allowed[k] = -repel.min(slowest);
            }
        }
        yielded
    }

    /// The second stage of an acceleration conflict (the program needed the acceleration
    /// rows' relaxation with the rows of [`Self::yield_to`]): rows can conflict with each
    /// other inside the acceleration box even where each alone fits it (two faces of a
    /// patch, the gripper at the forearm and at the torso), which the one-row test of
    /// [`Self::yield_to`] cannot see. Every row that the conflicting solution `v`
    /// (decision order) clamped into the acceleration box of `bounds` (the command the
    /// limits allow that is nearest the conflicting one) breaks yields just enough for
    /// that clamped command to meet it, plus [`CONFLICT_YIELD_MARGIN`], and never beyond the speed from which
    /// braking at the full limits still stops its pair `YIELD_STOP_FRACTION·d_safe` apart
    /// (with `hold_inside`, a pair inside `d_safe` is held instead: the caller tries that
    /// first, and lets such pairs yield too only when it is not enough). A row let approach
    /// as fast as it could still stop would take the room the next ticks need: its link
    /// keeps turning toward the pair while the solver uses the freedom, and a few ticks
    /// later no command within the limits holds it. The caller solves again and keeps
    /// that solution only if it needs no relaxation ([`Self::save_allowed`] before,
    /// [`Self::undo_conflict_yield`] otherwise). Returns how many rows yielded.
    pub(crate) fn yield_at_conflict(
        &mut self,
        params: &ControlParams,
        v: &[f64],
        bounds: &[VariableBounds],
        step: ConflictYield,
    ) -> usize {
        if v.len() != self.nv || bounds.len() < self.nv {
            return 0;
        }
        let dt = params.dt();
        let hold_inside = step == ConflictYield::HoldInside;
        let d_min = YIELD_STOP_FRACTION * params.collision_safety_distance;
        let mut yielded = 0;
        for k in 0..self.len {
            let c = &self.coeffs[k * self.nv..(k + 1) * self.nv];
            // Inside d_safe a pair is held, not let closer: the next ticks' rows would
            // have even less room there.
            let cap = if hold_inside && self.distance[k] < params.collision_safety_distance {
                0.0
            } else {
                let a_row = deceleration_capacity(c, &self.acceleration_limits);
                braking_speed((self.distance[k] - d_min).max(0.0), a_row, dt)
            };
            // The approach rate of `v` clamped into the acceleration box.
            let clamped: f64 = c
                .iter()
                .zip(v)
                .zip(bounds)
                .map(|((ci, vi), b)| ci * b.clamp(*vi, 0.0))
                .sum();
            let allowed = cap.min(-clamped + CONFLICT_YIELD_MARGIN);
            if allowed > self.allowed[k] {
                self.allowed[k] = allowed;
                yielded += 1;
            }
        }
        yielded
    }

    /// Keeps the allowed rates for [`Self::undo_conflict_yield`].
    pub(crate) fn save_allowed(&mut self) {
        self.saved_allowed[..self.len].copy_from_slice(&self.allowed[..self.len]);
    }

    /// Restores the allowed rates kept by [`Self::save_allowed`].
    pub(crate) fn undo_conflict_yield(&mut self) {
        self.allowed[..self.len].copy_from_slice(&self.saved_allowed[..self.len]);
    }

    /// Whether some row pushes its pair apart (asks for a positive distance rate).
    pub(crate) fn pushes_apart(&self) -> bool {
        self.allowed[..self.len].iter().any(|a| *a < 0.0)
    }

    /// Turns every push apart into a hold (`ḋ ≥ 0`): rows that rest satisfies, so that
    /// the program is feasible whatever the bounds (see the controller's infeasibility
    /// fallback).
    pub(crate) fn hold_instead_of_push(&mut self) {
        for a in &mut self.allowed[..self.len] {
            *a = a.max(0.0);
        }
    }

    /// Whether some row involves decision velocity `i` (a coefficient above 1e-9 m).
    pub(crate) fn involves(&self, i: usize) -> bool {
        i < self.nv && (0..self.len).any(|k| self.coeffs[k * self.nv + i].abs() > 1e-9)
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
            rate_at(c, v) <= -allowed + tol
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Mode;
    use crate::model::{BaseKind, RobotConfig};

    fn params() -> ControlParams {
        let cfg = RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml"))
            .unwrap();
        let (_, chain) = cfg.load_chain().unwrap();
        let mut p = ControlParams::default_for(&chain, Mode::Arm, BaseKind::Omnidirectional);
        p.collision_safety_distance = 0.02;
        p.collision_detection_distance = 0.2;
        p.collision_damper_gain = 0.4;
        p
    }

    fn rate(rows: &DamperRows, k: usize, v: &[f64]) -> f64 {
        rate_at(rows.row(k).unwrap().0, v)
    }

    #[test]
    fn rows_yield_at_a_conflict_only_as_far_as_the_clamped_command_needs() {
        let p = params();
        let (dt, d_safe) = (p.dt(), p.collision_safety_distance);
        let d_min = YIELD_STOP_FRACTION * d_safe;
        let a = [2.0, 2.0, 2.0, 2.0];
        let mut rows = DamperRows::with_acceleration_limits(4, &a);
        rows.clear();
        // Outside d_safe twice (one that the cap stops), inside d_safe, and a far row.
        assert!(rows.push(&p, &[1.0, 0.0, 0.0, 0.0], 0.05, 0));
        assert!(rows.push(&p, &[0.0, 1.0, 0.0, 0.0], 0.03, 1));
        assert!(rows.push(&p, &[0.0, 0.0, 1.0, 0.0], 0.015, 2));
        assert!(rows.push(&p, &[0.0, 0.0, 0.0, 1.0], 0.15, 3));
        let before: Vec<f64> = (0..4).map(|k| rows.row(k).unwrap().1).collect();
        // The acceleration boxes (aΔt = 0.1 around the last command): variable 0 can
        // slow to an approach of 0.15 m/s, variable 1 only to 0.6 m/s, variable 2 to
        // 0.1 m/s; variable 3 is at rest.
        let a_dt = 2.0 * dt;
        let boxed = |v_prev: f64| VariableBounds {
            lo: -1.0,
            hi: 1.0,
            accel: Some((v_prev - a_dt, v_prev + a_dt, a_dt)),
            conflict: false,
        };
        let bounds = [boxed(-0.25), boxed(-0.7), boxed(-0.2), boxed(0.0)];
        // The conflicting (relaxed) solution: on the first three rows, well inside the
        // fourth's.
        let v = [-before[0], -before[1], -before[2], 0.0];
        for k in 0..3 {
            assert!(
                bounds[k].clamp(v[k], 0.0) < v[k] - 1e-3,
                "row {k} conflicts"
            );
        }
        rows.save_allowed();
        // Holding inside d_safe: the two outer pairs yield, the inner one is held.
        assert_eq!(
            rows.yield_at_conflict(&p, &v, &bounds, ConflictYield::HoldInside),
            2
        );
        // Row 0 yields to the clamped command's approach (0.15 m/s), not to the speed
        // from which its pair could still stop (much more).
        let stop0 = braking_speed(0.05 - d_min, 2.0, dt);
        let yielded0 = rows.row(0).unwrap().1;
        assert!((yielded0 - (0.15 + CONFLICT_YIELD_MARGIN)).abs() < 1e-12);
        assert!(stop0 > yielded0 + 0.1);
        // Row 1's clamped command (0.6 m/s) is faster than its pair can stop from: it
        // yields only to that stopping speed.
        let stop1 = braking_speed(0.03 - d_min, 2.0, dt);
        assert!(stop1 < 0.6);
        assert!((rows.row(1).unwrap().1 - stop1).abs() < 1e-12);
        assert_eq!(rows.row(2).unwrap().1, before[2]);
        assert_eq!(rows.row(3).unwrap().1, before[3]);
        // Not holding: the inner pair yields too, to the clamped command (0.1 m/s) or
        // its stopping speed, whichever is less.
        assert_eq!(
            rows.yield_at_conflict(&p, &v, &bounds, ConflictYield::StopAtHalf),
            1
        );
        let stop2 = braking_speed(0.015 - d_min, 2.0, dt);
        let want2 = stop2.min(0.1 + CONFLICT_YIELD_MARGIN);
        assert!((rows.row(2).unwrap().1 - want2).abs() < 1e-12);
        // Where no cap bound, the clamped command now meets the row.
        let clamped: Vec<f64> = v
            .iter()
            .zip(&bounds)
            .map(|(x, b)| b.clamp(*x, 0.0))
            .collect();
        assert!(rate(&rows, 0, &clamped) >= -rows.row(0).unwrap().1);
        // Braking at the full limits from every yielded speed stops short of d_min.
        for (k, d) in [(0, 0.05), (1, 0.03), (2, 0.015)] {
            let mut s = rows.row(k).unwrap().1;
            let mut travelled = 0.0;
            while s > 0.0 {
                travelled += s * dt;
                s -= 2.0 * dt;
            }
            assert!(
                d - travelled >= d_min - 1e-12,
                "row {k}: stops at {}",
                d - travelled
            );
        }
        // A row the clamped command meets never yields; undo restores every row.
        assert_eq!(rows.row(3).unwrap().1, before[3]);
        rows.undo_conflict_yield();
        for (k, b) in before.iter().enumerate() {
            assert_eq!(rows.row(k).unwrap().1, *b);
        }
        // A wrong-length command or too few bounds yields nothing.
        assert_eq!(
            rows.yield_at_conflict(&p, &[0.0], &bounds, ConflictYield::StopAtHalf),
            0
        );
        assert_eq!(
            rows.yield_at_conflict(&p, &v, &bounds[..2], ConflictYield::StopAtHalf),
            0
        );
    }

    #[test]
    fn a_feature_the_last_command_turns_toward_is_constrained_ahead_of_time() {
        let p = params();
        let dt = p.dt();
        let a = [2.0, 2.0, 2.0];
        let mut rows = DamperRows::with_acceleration_limits(4, &a);
        rows.clear();
        let v_prev = [0.0, 0.5, 0.0];
        // The row now: the pair separates slowly at v_prev.
        let now = [0.0, 0.02, 0.0];
        // The same feature ahead (its rate within one tick of the box): nothing added.
        let same = [0.001, 0.021, 0.0];
        assert!(!rows.push_lookahead(&p, &v_prev, &same, 0.022, Some(&now)));
        assert_eq!(rows.len(), 0);
        // Another feature ahead (a corner turning in: −0.05 m/s at v_prev against
        // +0.01 now, more than the 0.002 m/s one tick of the box can change it): its
        // row comes in now, at the distance it has now to first order.
        let corner = [0.0, -0.1, 0.0];
        let one_tick = dt * 2.0 * 0.02;
        assert!((-0.05_f64 - 0.01).abs() > one_tick);
        assert!(rows.push_lookahead(&p, &v_prev, &corner, 0.021, Some(&now)));
        let (row, allowed) = rows.row(0).unwrap();
        assert_eq!(row, &corner);
        let (tag, d) = rows.pair(0).unwrap();
        assert_eq!(tag, LOOKAHEAD);
        assert!((d - (0.021 + LOOKAHEAD_TIME * 0.05)).abs() < 1e-12);
        assert!((allowed - rows.allowed_approach_braking(&p, &corner, d)).abs() < 1e-12);
        // A pair that is not close now comes in too; lookahead rows are not carried over.
        assert!(rows.push_lookahead(&p, &v_prev, &[0.0, 0.0, -0.1], 0.05, None));
        rows.clear();
        rows.carry_over(&p, &v_prev);
        assert_eq!(rows.len(), 0);
        // Wrong lengths add nothing.
        assert!(!rows.push_lookahead(&p, &[0.0], &corner, 0.02, None));
        assert!(!rows.push_lookahead(&p, &v_prev, &[0.0], 0.02, None));
    }

    #[test]
    fn rows_that_cannot_bind_inside_the_acceleration_box_are_parked() {
        let p = params();
        let a = [2.0, 2.0, 2.0];
        let mut rows = DamperRows::with_acceleration_limits(4, &a);
        rows.clear();
        // Box: v_0 ∈ [0.2, 0.3] (moving toward the first pair), v_1, v_2 ∈ [−0.1, 0.1].
        let bound = |l: f64, u: f64| VariableBounds {
            lo: -1.0,
            hi: 1.0,
            accel: Some((l, u, 0.5 * (u - l))),
            conflict: false,
        };
        let bounds = [bound(0.2, 0.3), bound(-0.1, 0.1), bound(-0.1, 0.1)];
        // A far pair closing along v_0 (slowest approach 0.3 m/s, allowed ~0.29: can bind),
        // a far pair along v_2 (slowest 0.1 m/s: cannot), a near pair along v_1 (can).
        assert!(rows.push(&p, &[-1.0, 0.0, 0.0], 0.15, 7));
        assert!(rows.push(&p, &[0.0, 0.0, 1.0], 0.15, 8));
        assert!(rows.push(&p, &[0.0, 1.0, 0.0], 0.03, 9));
        assert_eq!(rows.program_len(), 3);
        let parked = rows.park_redundant(&bounds);
        assert_eq!(parked, 1);
        assert_eq!(rows.program_len(), 2);
        assert_eq!(rows.len(), 3);
        let mut tags: Vec<usize> = (0..2).map(|k| rows.pair(k).unwrap().0).collect();
        tags.sort();
        assert_eq!(tags, [7, 9]);
        assert_eq!(rows.pair(2).unwrap().0, 8);
        assert!(rows.program_row(2).is_none() && rows.row(2).is_some());
        // Every parked row holds at every command of the box (its corners suffice).
        let (c, allowed) = rows.row(2).unwrap();
        for corner in 0..8 {
            let v: Vec<f64> = (0..3)
                .map(|i| {
                    let (l, u, _) = bounds[i].accel.unwrap();
                    if (corner >> i) & 1 == 0 { l } else { u }
                })
                .collect();
            let rate = rate_at(c, &v);
            assert!(rate >= -allowed, "corner {v:?}: {rate} < {}", -allowed);
        }
        rows.restore_parked();
        assert_eq!(rows.program_len(), 3);
        assert!(rows.program_row(2).is_some());
        // A new push or a clear brings every row back into the program.
        rows.park_redundant(&bounds);
        assert!(rows.push(&p, &[0.0, 0.0, -1.0], 0.1, 10));
        assert_eq!(rows.program_len(), rows.len());
        rows.clear();
        assert_eq!(rows.program_len(), 0);
    }
}

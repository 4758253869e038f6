//! The optimisation-based whole-body controller (paper eq. 1–10), solved exactly
//! with Clarabel as one conic program per tick.
//!
//! # The program
//!
//! Decision velocities `v = [q̇₁..q̇ₙ, ḃx, ḃy, ḃθ]` (n arm joints in chain order; the
//! base part is absent in [`Mode::Arm`]; a differential base has `[ḃx, ḃθ]`, ḃy ≡ 0).
//! Each tick minimises eq. (4),
//!
//! ```text
//!   Σₖ W_k (e_k − (J_ext v Δt)_k)²            tracking (W: position/orientation_error_weights)
//! + ρ ‖v Δt‖²                                 damping (regularisation, `damping`)
//! + μ ‖q + q̇ Δt − q_posture‖²                 posture (optional, `posture_weight`; not in the paper)
//! + Σᵢ wᵢ |vᵢ|                                W(v), eq. 8 (`velocity_weights`)
//! + Σ_{i: qᵢ < q_Lᵢ} −λ ln(qᵢ + q̇ᵢΔt − q_minᵢ) + β      P, eq. 2 (low zone)
//! + Σ_{i: qᵢ > q_Hᵢ} −λ ln(q_maxᵢ − qᵢ − q̇ᵢΔt) + β      P, eq. 2 (high zone)
//! + −λ_b ln(180 − |γ₀ + gᵀ ḃ|) + β_b            B(γ), eq. 6–7, arm_base mode only
//! subject to  v_min ≤ v ≤ v_max,  q_min + c ≤ q + q̇ Δt ≤ q_max − c,
//!             |v − v_prev| ≤ a·Δt (1 + r), r ≥ 0       acceleration rows (+ κ·M·r in the cost)
//!             rₖᵀ v ≥ −ξ·max(dₖ − d_safe, 0)/(d_detect − d_safe)   collision dampers
//! ```
//!
//! The safety rows (beyond the paper; all linear, so the program stays one conic solve):
//!
//! * **acceleration** (`src/control/bounds.rs`): `v_prev` is the last
//!   command; the acceleration box is moved inside the hard velocity/position box when
//!   they do not overlap (the position limit wins), and the hard box also keeps every
//!   joint able to brake before its limit. The relaxation `r` (exact penalty, weight
//!   `M`) lets a collision row win over the acceleration limits, so the program is never
//!   infeasible (`v = 0` always satisfies the hard rows); a tick that needed either says
//!   so in [`TickOutput::acceleration_conflict`];
//! * **collision** (`src/control/collision_rows.rs`): velocity dampers on the distance
//!   rate of each close pair of bodies ([`DamperRows`]);
//! * **singularity** (`src/control/singularity.rs`): the damping ρ grows smoothly as the
//!   arm Jacobian's smallest singular value falls below `singularity_threshold`.
//!
//! The tracked error is also clamped to the approach-braking profile `√(2·a_dec·‖e‖)·Δt`
//! (`max_linear_acceleration`, `max_angular_acceleration`), so the command slows down
//! over the last centimetres within the acceleration limits. [`Controller::tick_twist`]
//! tracks an end-effector velocity instead of a pose, and [`Controller::tick_stop`]
//! brakes to rest with every safety row active.
//!
//! where `e` is the pose error of the goal against the current end effector, both in the
//! current base frame ([`pose_error`]), clamped per tick to `max_linear_speed·Δt` (m) and
//! `max_angular_speed·Δt` (rad) — with `goal_axes` on a subset of the six components, `e`
//! holds the constrained ones ([`crate::kinematics::GoalAxes`]: the free ones get
//! `W_k = 0`, and with one or two rotation axes free the rotation part and the angular
//! rows of `J_ext` are about the goal frame's axes); `J_ext` is the extended Jacobian of eq. (3)
//! ([`crate::kinematics::ExtendedJacobian`]); `γ₀ = atan2(y_g, x_g)` (degrees) is the
//! bearing of the goal position from the robot's front and
//! `g = (180/π)·Δt·[y_g/r², −x_g/r², −1]` its derivative with respect to `[ḃx, ḃy, ḃθ]`
//! (robot-local frame, `b = 0`; `r ≥ heading_min_distance`, `|γ₀| ≤ 179°`);
//! `c` = [`LIMIT_CLEARANCE`]. The position-limit constraint is folded into the
//! velocity bounds (a joint at or beyond a limit — a bad encoder — may only move inwards).
//!
//! In Clarabel's standard form
//!
//! ```text
//!   min ½ xᵀ P x + qᵀ x   s.t.  A x + s = b,  s ∈ K = R₊^{m_lin} × K_exp × … × K_exp
//! ```
//!
//! with `x = [v (nv), a (one per vᵢ with wᵢ > 0), t (one per barrier cone), h, t_b, r̃]`
//! (`h, t_b` only in arm_base mode, `r̃ = κM·r` only with acceleration limits), the
//! objective multiplied by `κ = 1/Δt²` (same minimiser, data near unit size for the
//! absolute tolerances) and constants dropped:
//!
//! * `P = 2 (J_extᵀ W J_ext + ρ I + μ I_arm)` on the v-block, 0 elsewhere;
//! * `q_v = −(2/Δt) J_extᵀ W e + (2μ/Δt)(q − q_posture)`, `q_a = κ w`, `q_t = κ λ`,
//!   `q_h = 0`, `q_tb = κ λ_b`, `q_r̃ = 1` (the relaxation's cost `κM·r` is `r̃`: a
//!   coefficient of κM, 4000 at 20 Hz, would set the scale of the whole objective);
//! * nonnegative rows: `v ≤ v_max`, `−v ≤ −v_min` (both tightened by the limits), per
//!   weighted variable `v − a ≤ 0`, `−v − a ≤ 0` (so `a ≥ |v|`) and `a ≤ max|v_bound|`,
//!   `(gᵀḃ + γ₀)/180 − h ≤ 0`, `−(gᵀḃ + γ₀)/180 − h ≤ 0` (`h ≥ |γ|/180`: the heading in
//!   half-turns keeps the data near unit size), per variable with an acceleration
//!   limit `v − aΔt·r ≤ u`, `−v − aΔt·r ≤ −l` (`[l, u]` the acceleration box,
//!   `r = r̃/κM`), `−r̃ ≤ 0`,
//!   and per damper row `−rₖᵀv ≤ ξ·max(dₖ − d_safe, 0)/(d_detect − d_safe)` (a fixed
//!   number of rows, `collision_max_pairs`; unused ones are `0ᵀv ≤ 1`);
//! * exponential cones `K_exp = cl{(x, y, z): y e^{x/y} ≤ z, y > 0}`:
//!   `(−t, 1, q − q_min + Δt q̇) ∈ K_exp` ⇔ `t ≥ −ln(q − q_min + Δt q̇)` for a joint in its
//!   low zone, `(−t, 1, q_max − q − Δt q̇) ∈ K_exp` in its high zone, and
//!   `(−t_b, 1, 1 − h) ∈ K_exp` (`t_b ≥ −ln(180 − |γ|) + ln 180`). A joint at or
//!   beyond a limit has its barrier argument formed from its position clamped `c`
//!   inside, so the cone's domain is never empty.
//!
//! # Structure and data updates
//!
//! By default (`solver_fixed_structure: false`) only the joints inside a repulsion zone
//! get a barrier cone. While that set stays the same (most ticks) the structure of
//! `P, A, K` is unchanged and a tick only refills `P, q, A (heading row), b` in place
//! and hands them to Clarabel's `update_P/q/A/b`, which reuse the solver, its KKT
//! pattern and symbolic factorisation (presolve is disabled, as data updates require;
//! equilibration is computed once at set-up and re-applied to each update). When the set
//! changes, the program is rebuilt (allocating) on that tick; a cone leaves the program
//! only once its joint is 10 % of the zone's width outside the zone (hysteresis: a joint
//! hovering at the zone's edge does not rebuild the program on every crossing).
//! `solver_fixed_structure: true` instead keeps every barrier cone always present
//! (inactive ones with slope `barrier_inactive_lambda`), so no tick ever rebuilds; with
//! Clarabel it was measured slower (benches: MBot arm ≈ 2× the iterations' cost), hence
//! not the default. `solver: dense` always keeps the fixed structure: its log terms cost
//! little (≈ 10 % of a tick), and no tick then rebuilds or allocates.
//!
//! ```
//! use nalgebra::{Isometry3, Translation3};
//! use whole_body_servo::control::{Controller, ControlParams, Mode, TickStatus};
//! use whole_body_servo::kinematics::{ChainWorkspace, compute_forward_kinematics};
//! use whole_body_servo::model::{BaseKind, RobotConfig};
//! let cfg = RobotConfig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/mbot.yaml")).unwrap();
//! let (_, chain) = cfg.load_chain().unwrap();
//! let q = cfg.configuration("pregrasp", &chain).unwrap();
//! let params = ControlParams::default_for(&chain, Mode::ArmBase, BaseKind::Omnidirectional);
//! let mut ctl = Controller::new(chain, params).unwrap();
//! let goal = Isometry3::from_parts(Translation3::new(0.45, 0.1, 0.7), Default::default());
//! let out = ctl.tick(&q, &goal, None);
//! assert!(out.status.is_ok());
//! // Bad input: zero command and an error status, never NaN.
//! let out = ctl.tick(&[f64::NAN; 7], &goal, None);
//! assert!(matches!(out.status, TickStatus::NonFiniteInput { .. }));
//! assert!(out.joint_velocities.iter().all(|v| *v == 0.0));
//! ```

mod bounds;
mod collision_rows;
mod controller;
mod dense_solver;
mod error;
pub mod joint_limits_file;
mod output;
pub mod param_file;
mod params;
mod per_joint;
mod pose_error;
mod posture;
mod problem;
mod singularity;

pub use collision_rows::DamperRows;
pub use controller::{ConicSnapshot, Controller};
pub use error::{ControlError, ParamWarning, Problem};
pub use joint_limits_file::JointLimitsFile;
pub use output::{CostTerms, TickInput, TickOutput, TickStatus};
pub use param_file::{CONTROL_KEYS, ControlConfig, OTHER_LAYER_KEYS};
pub use params::{
    ControlParams, DEFAULT_JOINT_VELOCITY_LIMIT, MAX_RATE, MIN_RATE, Mode, OrientationErrorKind,
    PostureMode, SolverKind,
};
pub use pose_error::pose_error;
pub use problem::{LIMIT_CLEARANCE, SolverComparison};

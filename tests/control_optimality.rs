//! Optimality checked outside Clarabel: eq. (4) evaluated directly in Rust is no lower
//! at random feasible perturbations of the returned solution, and the conic program's
//! KKT conditions hold at Clarabel's primal-dual pair.
#![allow(clippy::needless_range_loop)] // index loops over joints read like the maths

mod common;
use common::*;
use nalgebra::{Isometry3, Translation3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use whole_body_servo::control::{ConicSnapshot, Controller, Mode};
use whole_body_servo::kinematics::{ChainWorkspace, ExtendedJacobian, compute_jacobian};
use whole_body_servo::model::BaseKind;

/// Eq. (4) written out from the parameters, the kinematics and the tracked error,
/// without the controller's own cost code. `None` outside a barrier's domain.
fn cost(ctl: &Controller, q: &[f64], goal: &Isometry3<f64>, v: &[f64]) -> Option<f64> {
    let p = ctl.params();
    let chain = ctl.chain();
    let n = chain.dof();
    let dt = 1.0 / p.rate;
    let base = if p.mode == Mode::Arm {
        BaseKind::None
    } else {
        p.base_kind
    };
    let mut ws = ChainWorkspace::new(chain);
    let (pose, jac) = compute_jacobian(chain, &mut ws, q).unwrap();
    let tip = pose.translation.vector;
    let mut ext = ExtendedJacobian::new(n, base);
    let j = ext.update(jac, &tip).unwrap().clone();
    let e = ctl.tracked_error();
    let w6 = [
        p.position_error_weights[0],
        p.position_error_weights[1],
        p.position_error_weights[2],
        p.orientation_error_weights[0],
        p.orientation_error_weights[1],
        p.orientation_error_weights[2],
    ];
    let mut f = 0.0;
    for k in 0..6 {
        let jv: f64 = (0..v.len()).map(|c| j[(k, c)] * v[c]).sum();
        f += w6[k] * (e[k] - jv * dt).powi(2);
    }
    // The damping of the tick: `damping`, raised near singularities by the schedule of
    // `singularity_threshold` / `singularity_damping` (recomputed from the reported σ_min).
    let out = ctl.output();
    let eps = p.singularity_threshold;
    let rho = if out.sigma_min < eps {
        p.damping + p.singularity_damping * (1.0 - (out.sigma_min / eps).powi(2))
    } else {
        p.damping
    };
    assert!((rho - out.damping).abs() <= 1e-15 * rho.max(1.0));
    // The singularity's extra damping is on the arm joints only.
    f += dt
        * dt
        * v.iter()
            .enumerate()
            .map(|(i, x)| if i < n { rho } else { p.damping } * x * x)
            .sum::<f64>();
    f += p.posture_weight
        * (0..n)
            .map(|i| (q[i] + v[i] * dt - p.posture[i]).powi(2))
            .sum::<f64>();
    // L1 weights: arm joints, then the base components present.
    let base_w: Vec<f64> = match base {
        BaseKind::None => vec![],
        BaseKind::Omnidirectional => p.base_velocity_weights.to_vec(),
        BaseKind::Differential => vec![p.base_velocity_weights[0], p.base_velocity_weights[2]],
    };
    for (i, x) in v.iter().enumerate() {
        let w = if i < n {
            p.velocity_weights[i]
        } else {
            base_w[i - n]
        };
        f += w * x.abs();
    }
    for (i, l) in chain.position_limits().iter().enumerate() {
        // Next position must stay strictly inside the limits (always-present barrier).
        let next = q[i] + dt * v[i];
        if next <= l.lower || next >= l.upper {
            return None;
        }
        // The C¹ barrier (`joint_limit_barrier_smooth`): −λ ln s + λ s/s_L + β.
        let smooth = |s: f64, width: f64| {
            if p.joint_limit_barrier_smooth {
                p.joint_limit_lambda * s / width
            } else {
                0.0
            }
        };
        if q[i] < p.joint_repulsion_low[i] {
            let s = next - l.lower;
            f += -p.joint_limit_lambda * s.ln()
                + smooth(s, p.joint_repulsion_low[i] - l.lower)
                + p.joint_limit_beta;
        }
        if q[i] > p.joint_repulsion_high[i] {
            let s = l.upper - next;
            f += -p.joint_limit_lambda * s.ln()
                + smooth(s, l.upper - p.joint_repulsion_high[i])
                + p.joint_limit_beta;
        }
    }
    if p.mode == Mode::ArmBase {
        let (x, y) = (goal.translation.x, goal.translation.y);
        let r2 = (x * x + y * y).max(p.heading_min_distance.powi(2));
        let deg = 180.0 / std::f64::consts::PI;
        let gamma0 = (y.atan2(x) * deg).clamp(-179.0, 179.0);
        let (bx, by, bt) = match base {
            BaseKind::Differential => (v[n], 0.0, v[n + 1]),
            _ => (v[n], v[n + 1], v[n + 2]),
        };
        let gamma = gamma0 + deg * dt * (y / r2 * bx - x / r2 * by - bt);
        if gamma.abs() >= 180.0 {
            return None;
        }
        f += -p.heading_lambda * (180.0 - gamma.abs()).ln() + p.heading_beta;
    }
    Some(f)
}

fn solution_vector(ctl: &Controller) -> Vec<f64> {
    let out = ctl.output();
    let mut v = out.joint_velocities.clone();
    match (ctl.params().mode, ctl.params().base_kind) {
        (Mode::Arm, _) => {}
        (_, BaseKind::Differential) => v.extend([out.base_velocity[0], out.base_velocity[2]]),
        _ => v.extend(out.base_velocity),
    }
    v
}

#[test]
fn no_random_feasible_perturbation_has_lower_cost() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for (mode, base) in [
        (Mode::Arm, BaseKind::None),
        (Mode::ArmBase, BaseKind::Omnidirectional),
        (Mode::ArmBase, BaseKind::Differential),
    ] {
        let (chain, cfg) = mbot();
        let mut p = mbot_params(&chain, mode);
        p.base_kind = if base == BaseKind::None {
            p.base_kind
        } else {
            base
        };
        let mut ctl = Controller::new(chain.clone(), p).unwrap();
        for trial in 0..12 {
            // States near the limits too, so that barriers are active.
            let q = if trial == 0 {
                cfg.configuration("pregrasp", &chain).unwrap()
            } else {
                random_q(&chain, &mut rng, if trial % 3 == 0 { 0.005 } else { 0.05 })
            };
            let goal = if trial % 2 == 0 {
                reachable_goal(&chain, &mut rng, FRONT_BOX)
            } else {
                let t = random_in_box(&mut rng, BASE_SIDE_BOX);
                Isometry3::from_parts(Translation3::from(t), fk(&chain, &q).rotation)
            };
            let out = ctl.tick(&q, &goal, None).clone();
            assert!(out.status.is_ok(), "{:?}", out.status);
            let v = solution_vector(&ctl);
            let f0 = cost(&ctl, &q, &goal, &v).expect("solution inside the barrier domains");
            // The controller's reported total is the same eq. (4).
            assert!(
                (f0 - out.cost_terms.total).abs() <= 1e-12 + 1e-9 * f0.abs(),
                "{f0} vs {:?}",
                out.cost_terms
            );
            // The feasible box: velocity/position bounds ∩ the acceleration box.
            let bounds: Vec<(f64, f64)> = ctl
                .velocity_bounds()
                .into_iter()
                .zip(ctl.acceleration_bounds())
                .map(|((lo, hi), acc)| acc.map_or((lo, hi), |(l, u)| (l.max(lo), u.min(hi))))
                .collect();
            let mut tried = 0;
            for k in 0..400 {
                let scale = [1e-1, 1e-2, 1e-3, 1e-4][k % 4];
                let vp: Vec<f64> = v
                    .iter()
                    .zip(&bounds)
                    .map(|(x, (lo, hi))| (x + scale * rng.random_range(-1.0..1.0)).clamp(*lo, *hi))
                    .collect();
                let Some(f) = cost(&ctl, &q, &goal, &vp) else {
                    continue;
                };
                tried += 1;
                assert!(
                    f0 <= f + 1e-9 + 1e-6 * f.abs(),
                    "{mode:?} trial {trial}: perturbation (scale {scale}) lowers the cost {f0} -> {f}"
                );
            }
            assert!(tried > 300);
        }
    }
}

fn in_exp_cone(x: f64, y: f64, z: f64, tol: f64) -> bool {
    (y > 0.0 && z > 0.0 && y * (x / y).exp() <= z * (1.0 + tol) + tol)
        || (x <= tol && y.abs() <= tol && z >= -tol)
}

fn in_dual_exp_cone(u: f64, v: f64, w: f64, tol: f64) -> bool {
    (u < 0.0 && -u * (v / u).exp() <= std::f64::consts::E * w * (1.0 + tol) + tol)
        || (u.abs() <= tol && v >= -tol && w >= -tol)
}

fn check_kkt(s: &ConicSnapshot) {
    let (nx, m) = (s.nx, s.m);
    // Stationarity: P x + q + Aᵀ z = 0 (P symmetric, stored upper).
    let mut r = s.q.clone();
    for &(i, j, v) in &s.p {
        r[i] += v * s.x[j];
        if i != j {
            r[j] += v * s.x[i];
        }
    }
    for &(i, j, v) in &s.a {
        r[j] += v * s.z[i];
    }
    let scale = 1.0 + s.q.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let dual_res = r.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(dual_res <= 1e-5 * scale, "dual residual {dual_res}");
    // Primal: A x + s = b.
    let mut ax = vec![0.0; m];
    for &(i, j, v) in &s.a {
        ax[i] += v * s.x[j];
    }
    let bscale = 1.0 + s.b.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    for i in 0..m {
        assert!(
            (ax[i] + s.s[i] - s.b[i]).abs() <= 1e-6 * bscale,
            "primal row {i}"
        );
    }
    // Cones and complementarity.
    for i in 0..s.n_nonneg {
        assert!(
            s.s[i] >= -1e-9 && s.z[i] >= -1e-9,
            "row {i}: s {} z {}",
            s.s[i],
            s.z[i]
        );
    }
    for k in 0..s.n_exp {
        let r = s.n_nonneg + 3 * k;
        assert!(
            in_exp_cone(s.s[r], s.s[r + 1], s.s[r + 2], 1e-6),
            "exp cone {k}: {:?}",
            &s.s[r..r + 3]
        );
        assert!(
            in_dual_exp_cone(s.z[r], s.z[r + 1], s.z[r + 2], 1e-6),
            "dual exp cone {k}: {:?}",
            &s.z[r..r + 3]
        );
    }
    let gap: f64 = s.s.iter().zip(&s.z).map(|(a, b)| a * b).sum();
    let obj: f64 = 0.5
        * s.p
            .iter()
            .map(|&(i, j, v)| {
                if i == j {
                    v * s.x[i] * s.x[i]
                } else {
                    2.0 * v * s.x[i] * s.x[j]
                }
            })
            .sum::<f64>()
        + s.q.iter().zip(&s.x).map(|(a, b)| a * b).sum::<f64>();
    assert!(
        gap.abs() <= 1e-5 * (1.0 + obj.abs()),
        "complementarity sᵀz = {gap} (objective {obj})"
    );
    assert_eq!(s.x.len(), nx);
}

#[test]
fn kkt_conditions_hold_at_the_solution() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for mode in [Mode::Arm, Mode::ArmBase] {
        let (mut ctl, cfg) = controller(mode);
        let chain = ctl.chain().clone();
        for trial in 0..10 {
            let q = if trial == 0 {
                cfg.configuration("candle", &chain).unwrap()
            } else {
                random_q(&chain, &mut rng, 0.01)
            };
            let goal = reachable_goal(&chain, &mut rng, SIDE_BOX);
            assert!(ctl.tick(&q, &goal, None).status.is_ok());
            check_kkt(&ctl.conic_snapshot().unwrap());
        }
    }
}

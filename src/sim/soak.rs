//! [`soak`]: a long closed-loop run of the controller on the kinematic simulator that
//! looks for what short tests miss — a non-finite command, a command outside its
//! velocity bounds or beyond the acceleration limits, a joint pushed past its limit,
//! a solver failure, memory that grows — over random episodes: goals in and beyond
//! reach that jump while the robot moves, starts at the joint limits, encoder noise
//! that puts the measured joints beyond them, marker noise and goal drop-outs (the
//! robot brakes while the goal is unseen), self-collision avoidance on.
//!
//! Each check is made on the applied command and the simulated state, not on the
//! controller's own flags (those are only reported beside them).

use std::f64::consts::PI;
use std::time::Instant;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use super::experiment::ExperimentSetup;
use super::robot_state::SimRobot;
use super::trial::AccelerationMeter;
use crate::control::{Controller, Mode};
use crate::model::BaseKind;

/// What to soak.
#[derive(Debug, Clone)]
pub struct SoakOptions {
    /// Closed-loop ticks in all (split into episodes).
    pub ticks: u64,
    /// Seed of every random draw (the same seed gives the same report, but for the
    /// wall time and memory).
    pub seed: u64,
    /// `arm` or `arm_base`.
    pub mode: Mode,
    /// Ticks per episode (a fresh start and controller).
    pub episode_ticks: u64,
}

impl Default for SoakOptions {
    fn default() -> Self {
        Self {
            ticks: 1_000_000,
            seed: 1,
            mode: Mode::ArmBase,
            episode_ticks: 600,
        }
    }
}

/// The figures of a soak (the JSON of `whole_body_servo soak --json`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SoakReport {
    /// Closed-loop ticks run.
    pub ticks: u64,
    /// Episodes run.
    pub episodes: u64,
    /// Ticks whose command would move a joint beyond its position limit by more than
    /// the measurement noise (the clearance, [`ENCODER_NOISE`]) in one tick.
    pub limit_violations: u64,
    /// Ticks with a NaN or infinite command.
    pub non_finite_commands: u64,
    /// Ticks with a command outside the parameters' velocity bounds.
    pub bound_violations: u64,
    /// Ticks whose command differs from the previous applied one by more than `a·Δt`
    /// on some joint or base axis (a fault's zero command and the tick after it are
    /// exempt: faults zero at once).
    pub acceleration_violations: u64,
    /// Of those, ticks the controller reported as a safety row's conflict.
    pub acceleration_conflicts_reported: u64,
    /// Of those, ticks where a collision row needed the acceleration rows relaxed
    /// (`acceleration_relaxation > 0`); the others were a position limit's braking.
    pub acceleration_conflicts_collision: u64,
    /// Ticks whose solve failed (zero command).
    pub solver_failures: u64,
    /// Those failures by status.
    pub solver_failure_statuses: std::collections::BTreeMap<String, u64>,
    /// Goals reached (within tolerance, true pose).
    pub goals_reached: u64,
    /// Largest `|Δv|/(a·Δt)` seen.
    pub max_acceleration_ratio: f64,
    /// Peak resident memory of the process (bytes, `VmHWM`; 0 where unknown).
    pub peak_rss_bytes: u64,
    /// Resident memory after the first tenth of the episodes and at the end (bytes):
    /// bounded memory means these stay close.
    pub rss_after_first_tenth_bytes: u64,
    /// Resident memory at the end (bytes, `VmRSS`).
    pub rss_end_bytes: u64,
    /// Wall time (s).
    pub wall_time_s: f64,
}

/// Half-width of the uniform encoder noise (rad): the measured joints can be this far
/// beyond a limit the true joint is at, so a limit violation is counted only beyond it.
pub const ENCODER_NOISE: f64 = 1e-3;

/// How far (m) beyond `collision_safety_distance` the robot's bodies are apart at an
/// episode's start.
const START_CLEARANCE: f64 = 0.01;

/// Relative slack on the velocity and acceleration checks (numerical noise of the
/// interior-point solution).
const SLACK: f64 = 1e-6;

#[derive(Debug, Default, Clone, PartialEq)]
struct Counts {
    ticks: u64,
    limit: u64,
    non_finite: u64,
    bounds: u64,
    accel: u64,
    conflicts: u64,
    collision_conflicts: u64,
    failures: u64,
    statuses: std::collections::BTreeMap<String, u64>,
    reached: u64,
    max_ratio: f64,
}

impl Counts {
    fn add(mut self, o: Self) -> Self {
        self.ticks += o.ticks;
        self.limit += o.limit;
        self.non_finite += o.non_finite;
        self.bounds += o.bounds;
        self.accel += o.accel;
        self.conflicts += o.conflicts;
        self.collision_conflicts += o.collision_conflicts;
        self.failures += o.failures;
        for (k, v) in o.statuses {
            *self.statuses.entry(k).or_default() += v;
        }
        self.reached += o.reached;
        self.max_ratio = self.max_ratio.max(o.max_ratio);
        self
    }
}

/// Why a soak could not run.
#[derive(Debug, thiserror::Error)]
#[error("soak: {0}")]
pub struct SoakError(String);

/// Runs the soak (episodes in parallel on rayon's pool); `progress` is called with the
/// number of ticks done after each episode.
///
/// # Errors
/// [`SoakError`] for zero ticks or a controller that cannot be built.
pub fn soak(
    setup: &ExperimentSetup,
    options: &SoakOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<SoakReport, SoakError> {
    if options.ticks == 0 || options.episode_ticks == 0 {
        return Err(SoakError("ticks and episode ticks must be > 0".into()));
    }
    let started = Instant::now();
    let episodes = options.ticks.div_ceil(options.episode_ticks);
    let mut params = setup.params.clone();
    params.mode = options.mode;
    if options.mode == Mode::Arm {
        params.base_kind = BaseKind::None;
    }
    // A solve must not be cut short by a busy machine: the soak judges the program.
    params.solver_time_limit = 1.0;
    params.position_tolerance = 0.01;
    params.orientation_tolerance = 0.05;
    // Checked once, so that an episode's build cannot fail differently.
    Controller::new(setup.chain.clone(), params.clone()).map_err(|e| SoakError(e.to_string()))?;
    let tenth = (episodes / 10).max(1);
    let run = |episode: u64| -> Counts {
        let ticks = options
            .episode_ticks
            .min(options.ticks - episode * options.episode_ticks);
        let counts = run_episode(setup, &params, options.seed, episode, ticks);
        progress(ticks);
        counts
    };
    let first: Counts = (0..tenth.min(episodes))
        .into_par_iter()
        .map(run)
        .reduce(Counts::default, Counts::add);
    let rss_first = memory("VmRSS:");
    let rest: Counts = (tenth.min(episodes)..episodes)
        .into_par_iter()
        .map(run)
        .reduce(Counts::default, Counts::add);
    let c = first.add(rest);
    Ok(SoakReport {
        ticks: c.ticks,
        episodes,
        limit_violations: c.limit,
        non_finite_commands: c.non_finite,
        bound_violations: c.bounds,
        acceleration_violations: c.accel,
        acceleration_conflicts_reported: c.conflicts,
        acceleration_conflicts_collision: c.collision_conflicts,
        solver_failures: c.failures,
        solver_failure_statuses: c.statuses,
        goals_reached: c.reached,
        max_acceleration_ratio: c.max_ratio,
        peak_rss_bytes: memory("VmHWM:"),
        rss_after_first_tenth_bytes: rss_first,
        rss_end_bytes: memory("VmRSS:"),
        wall_time_s: started.elapsed().as_secs_f64(),
    })
}

/// A `/proc/self/status` figure in bytes (0 where there is none).
fn memory(key: &str) -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with(key)).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|kb| kb.parse::<u64>().ok())
            })
        })
        .map_or(0, |kb| kb * 1024)
}

/// A random goal around the robot (base frame of the start): within reach or up to
/// 2 m away, any orientation.
fn random_goal(rng: &mut ChaCha8Rng) -> Isometry3<f64> {
    let far = rng.random_bool(0.3);
    let r = if far {
        rng.random_range(0.8..2.0)
    } else {
        rng.random_range(0.3..0.75)
    };
    let azimuth = rng.random_range(-2.0..2.0_f64);
    let z = rng.random_range(0.1..1.3);
    let rotation = UnitQuaternion::from_euler_angles(
        rng.random_range(-3.1..3.1),
        rng.random_range(-1.5..1.5),
        rng.random_range(-3.1..3.1),
    );
    Isometry3::from_parts(
        Translation3::new(r * azimuth.cos(), r * azimuth.sin(), z),
        rotation,
    )
}

fn run_episode(
    setup: &ExperimentSetup,
    params: &crate::control::ControlParams,
    seed: u64,
    episode: u64,
    ticks: u64,
) -> Counts {
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ episode);
    let chain = &setup.chain;
    let limits = chain.position_limits();
    let n = chain.dof();
    // Start: random in the limits, some joints exactly at one of them, the robot clear
    // of itself (a robot at rest is not in self-contact; up to 200 draws). A continuous
    // joint (no limits) starts anywhere within two turns: measured beyond ±π, it must
    // not unwind.
    let draw = |rng: &mut ChaCha8Rng| -> Vec<f64> {
        limits
            .iter()
            .map(|l| {
                if !(l.lower.is_finite() && l.upper.is_finite()) {
                    return rng.random_range(-2.0 * PI..=2.0 * PI);
                }
                match rng.random_range(0..4) {
                    0 => l.lower,
                    1 => l.upper,
                    _ => rng.random_range(l.lower..=l.upper),
                }
            })
            .collect()
    };
    let mut q0 = draw(&mut rng);
    if let Some(model) = &setup.collision {
        let mut ws = crate::kinematics::CollisionWorkspace::new(model, params.base_kind, 0);
        let clear = START_CLEARANCE + params.collision_safety_distance;
        for _ in 0..200 {
            let ok = ws
                .compute_clearance(model, &q0, &[])
                .is_ok_and(|c| c.min_distance >= clear);
            if ok {
                break;
            }
            q0 = draw(&mut rng);
        }
    }
    let mut c = Counts::default();
    let controller = match &setup.collision {
        Some(model) => {
            Controller::with_collision_model(chain.clone(), params.clone(), model.clone())
        }
        None => Controller::new(chain.clone(), params.clone()),
    };
    let Ok(mut controller) = controller else {
        c.failures += ticks;
        return c;
    };
    let Ok(mut robot) = SimRobot::new(limits.clone(), params.base_kind, &q0, 0.0) else {
        c.failures += ticks;
        return c;
    };
    let dt = params.dt();
    // The change of each applied command against `a·Δt` (the trials' meter).
    let mut meter = AccelerationMeter::new(params);
    let mut bounds: Vec<(f64, f64)> = params
        .joint_velocity_min
        .iter()
        .zip(&params.joint_velocity_max)
        .map(|(lo, hi)| (*lo, *hi))
        .collect();
    bounds.extend(
        params
            .base_velocity_min
            .iter()
            .zip(&params.base_velocity_max)
            .map(|(lo, hi)| (*lo, *hi)),
    );
    let mut goal_world = random_goal(&mut rng);
    let mut next_jump = rng.random_range(50..400_u64);
    let mut dropout_until = 0_u64;
    let mut cur = vec![0.0; n + 3];
    // Whether the previous applied command was a fault's zero (exempt from the check).
    let mut after_fault = false;
    let mut q_meas = vec![0.0; n];
    for k in 0..ticks {
        if k == next_jump {
            goal_world = random_goal(&mut rng);
            next_jump = k + rng.random_range(50..400_u64);
        }
        if dropout_until <= k && rng.random_bool(0.004) {
            dropout_until = k + rng.random_range(5..40_u64);
        }
        for (m, q) in q_meas.iter_mut().zip(robot.joint_positions()) {
            *m = q + rng.random_range(-ENCODER_NOISE..=ENCODER_NOISE);
        }
        let odom_t_base = robot.base().odom_t_base();
        let noise = Isometry3::from_parts(
            Translation3::from(Vector3::from_fn(|_, _| rng.random_range(-0.005..0.005))),
            UnitQuaternion::from_scaled_axis(Vector3::from_fn(|_, _| {
                rng.random_range(-0.01..0.01)
            })),
        );
        let base_t_goal = odom_t_base.inverse() * goal_world * noise;
        let out = if k < dropout_until {
            controller.tick_stop(&q_meas)
        } else {
            controller.tick(&q_meas, &base_t_goal, None)
        };
        c.ticks += 1;
        let ok = out.status.is_ok();
        if !ok {
            c.failures += 1;
            *c.statuses
                .entry(out.status.as_str().to_owned())
                .or_default() += 1;
        }
        cur[..n].copy_from_slice(&out.joint_velocities);
        cur[n..].copy_from_slice(&out.base_velocity);
        if params.mode == Mode::Arm {
            cur[n..].iter_mut().for_each(|v| *v = 0.0);
        }
        if cur.iter().any(|v| !v.is_finite()) {
            c.non_finite += 1;
        }
        if cur.iter().zip(&bounds).any(|(v, (lo, hi))| {
            *v < lo - SLACK * (1.0 + lo.abs()) || *v > hi + SLACK * (1.0 + hi.abs())
        }) {
            c.bounds += 1;
        }
        let base = [cur[n], cur[n + 1], cur[n + 2]];
        let judged = ok && !after_fault;
        meter.record(&cur[..n], base, judged, out.acceleration_conflict);
        if judged {
            c.max_ratio = meter.max_ratio;
            if meter.last_ratio > 1.0 + SLACK {
                c.accel += 1;
                if out.acceleration_conflict {
                    c.conflicts += 1;
                }
                if out.acceleration_relaxation > 0.0 {
                    c.collision_conflicts += 1;
                }
            }
        }
        // A joint pushed past its limit (the true state, before the simulator clamps).
        let pushed = robot
            .joint_positions()
            .iter()
            .zip(&cur[..n])
            .zip(&limits)
            .any(|((q, v), l)| {
                let next = q + v * dt;
                next > l.upper + ENCODER_NOISE + 1e-9 || next < l.lower - ENCODER_NOISE - 1e-9
            });
        if pushed {
            c.limit += 1;
        }
        if ok && out.within_tolerance && k >= dropout_until {
            c.reached += 1;
            goal_world = random_goal(&mut rng);
            next_jump = k + rng.random_range(50..400_u64);
        }
        after_fault = !ok;
        robot.apply(&cur[..n], base, dt);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_figures_are_read_on_linux() {
        assert!(memory("VmHWM:") > 0);
        assert!(memory("VmRSS:") > 0);
        assert_eq!(memory("NoSuchKey:"), 0);
    }

    #[test]
    fn goals_cover_near_and_far() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let distances: Vec<f64> = (0..200)
            .map(|_| random_goal(&mut rng).translation.vector.xy().norm())
            .collect();
        assert!(distances.iter().any(|d| *d < 0.75));
        assert!(distances.iter().any(|d| *d > 1.0));
    }
}

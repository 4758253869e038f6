//! Jog scenarios: the end effector driven by a commanded twist
//! ([`Controller::tick_twist`], what the node does with `~delta_twist_cmds`) on the
//! kinematic simulator, judged by the true end effector's velocity — a straight push
//! past the arm's reach, a push into a table, a circle.
//!
//! The twist is given in the world (odom) frame and re-expressed in the base frame at
//! every tick, as the node does for a twist in `odom`. The achieved velocity is the
//! finite difference of the true end effector (forward kinematics of the simulated
//! joints, composed with the simulated base pose).

use nalgebra::{IsometryMatrix3, UnitQuaternion, Vector3};
use serde::Serialize;

use super::experiment::ExperimentSetup;
use super::robot_state::SimRobot;
use super::scenario::table;
use super::trial::AccelerationMeter;
use crate::control::{Controller, Mode};
use crate::kinematics::{ChainWorkspace, CollisionWorkspace, PairKind, compute_forward_kinematics};
use crate::model::{BaseKind, Obstacle};

/// One jog scenario.
#[derive(Debug, Clone)]
pub struct JogScenario {
    /// Name (`jog-…`).
    pub name: &'static str,
    /// What it shows.
    pub description: &'static str,
    /// `arm` or `arm_base`.
    pub mode: Mode,
    /// Named start configuration (robot config).
    pub start: &'static str,
    /// How long the twist is commanded (s).
    pub duration: f64,
    /// Obstacles fixed in the world (odom = the base frame at the start).
    pub obstacles: Vec<Obstacle>,
    /// The commanded end-effector twist `[v; ω]` (m/s, rad/s) in the world at time `t`.
    pub twist: fn(f64) -> [f64; 6],
}

/// The jog scenarios of `experiment` (`--scenario jog-…`).
#[must_use]
pub fn jog_scenarios() -> Vec<JogScenario> {
    vec![
        JogScenario {
            name: "jog-push",
            description: "1.2 m straight ahead at 0.2 m/s, further than the arm reaches",
            mode: Mode::ArmBase,
            start: "pregrasp",
            duration: 6.0,
            obstacles: Vec::new(),
            twist: |_| [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
        },
        JogScenario {
            name: "jog-table",
            description: "pushed forward and down into a table at 0.14 m/s: stops on it",
            mode: Mode::ArmBase,
            start: "pregrasp",
            duration: 5.0,
            obstacles: vec![table(0.5)],
            twist: |_| [0.1, 0.0, -0.1, 0.0, 0.0, 0.0],
        },
        JogScenario {
            name: "jog-circle",
            description: "a 0.1 m circle in the y-z plane at 0.1 m/s",
            mode: Mode::ArmBase,
            start: "pregrasp",
            duration: std::f64::consts::TAU,
            obstacles: Vec::new(),
            twist: |t| [0.0, -0.1 * t.sin(), 0.1 * t.cos(), 0.0, 0.0, 0.0],
        },
    ]
}

/// One tick of a jog trace (world frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JogSample {
    /// Time (s).
    pub t: f64,
    /// Commanded linear velocity (m/s).
    pub commanded: [f64; 3],
    /// Achieved linear velocity of the true end effector (m/s).
    pub achieved: [f64; 3],
}

/// The outcome of a jog scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JogResult {
    /// Scenario name.
    pub name: &'static str,
    /// RMS of achieved − commanded linear velocity after the acceleration ramp (m/s).
    pub rms_velocity_error: f64,
    /// Mean angle between achieved and commanded linear velocity after the ramp (°).
    pub mean_direction_error_deg: f64,
    /// Mean achieved over commanded speed after the ramp.
    pub speed_ratio: f64,
    /// Whether the base moved (more than 5 cm or 0.05 rad).
    pub base_joined: bool,
    /// How far the base travelled (m).
    pub base_travel_m: f64,
    /// The end effector's total displacement (m).
    pub ee_travel_m: f64,
    /// Smallest true distance between the robot and the scene or itself (m).
    pub min_clearance_m: f64,
    /// Smallest true distance between the robot and the scene (m; `+∞` without one).
    pub min_obstacle_clearance_m: f64,
    /// Whether any pair touched.
    pub collided: bool,
    /// Largest `|Δv|/(a·Δt)` of a command.
    pub max_acceleration_ratio: f64,
    /// Solver failures.
    pub failures: usize,
    /// Per tick (skipped in the JSON).
    #[serde(skip)]
    pub trace: Vec<JogSample>,
}

/// The acceleration ramp excluded from the figures (s).
pub const RAMP: f64 = 0.5;

/// Runs `scenario` on the ideal simulator (no faults).
///
/// # Errors
/// A message naming what could not be set up (start configuration, controller).
pub fn run_jog(setup: &ExperimentSetup, scenario: &JogScenario) -> Result<JogResult, String> {
    let chain = &setup.chain;
    let mut params = setup.params.clone();
    params.mode = scenario.mode;
    if scenario.mode == Mode::Arm {
        params.base_kind = BaseKind::None;
    }
    params.solver_time_limit = 1.0;
    let q0 = setup
        .robot
        .configuration(scenario.start, chain)
        .map_err(|e| e.to_string())?;
    let mut controller = match &setup.collision {
        Some(m) => Controller::with_collision_model(chain.clone(), params.clone(), m.clone()),
        None => Controller::new(chain.clone(), params.clone()),
    }
    .map_err(|e| e.to_string())?;
    let mut robot = SimRobot::new(chain.position_limits(), params.base_kind, &q0, 0.0)
        .map_err(|e| e.to_string())?;
    let mut truth = setup.collision.as_ref().map(|m| {
        (
            m,
            CollisionWorkspace::new(m, params.base_kind, scenario.obstacles.len()),
        )
    });
    let mut placed = scenario.obstacles.clone();
    let mut accel = AccelerationMeter::new(&params);
    let mut ws = ChainWorkspace::new(chain);
    let dt = params.dt();
    let ticks = (scenario.duration / dt).round() as usize;
    let ee_world = |ws: &mut ChainWorkspace, robot: &SimRobot| -> Vector3<f64> {
        let base = robot.base().odom_t_base();
        compute_forward_kinematics(chain, ws, robot.joint_positions())
            .map(|p| base * nalgebra::Point3::from(p.translation.vector))
            .map_or(Vector3::zeros(), |p| p.coords)
    };
    let start_ee = ee_world(&mut ws, &robot);
    let mut prev_ee = start_ee;
    let mut result = JogResult {
        name: scenario.name,
        rms_velocity_error: 0.0,
        mean_direction_error_deg: 0.0,
        speed_ratio: 0.0,
        base_joined: false,
        base_travel_m: 0.0,
        ee_travel_m: 0.0,
        min_clearance_m: f64::INFINITY,
        min_obstacle_clearance_m: f64::INFINITY,
        collided: false,
        max_acceleration_ratio: 0.0,
        failures: 0,
        trace: Vec::with_capacity(ticks),
    };
    for k in 0..ticks {
        let t = k as f64 * dt;
        let odom_t_base = robot.base().odom_t_base();
        let base_t_odom = odom_t_base.inverse();
        let base_t_odom_m = IsometryMatrix3::from_parts(
            base_t_odom.translation,
            base_t_odom.rotation.to_rotation_matrix(),
        );
        for (p, o) in placed.iter_mut().zip(&scenario.obstacles) {
            let _ = p.set_pose(base_t_odom_m * o.pose());
        }
        if let Some(obstacles) = controller.obstacles_mut() {
            obstacles.clone_from(&placed);
        }
        let w = (scenario.twist)(t);
        let r: UnitQuaternion<f64> = base_t_odom.rotation;
        let v = r * Vector3::new(w[0], w[1], w[2]);
        let om = r * Vector3::new(w[3], w[4], w[5]);
        let out =
            controller.tick_twist(robot.joint_positions(), &[v.x, v.y, v.z, om.x, om.y, om.z]);
        let ok = out.status.is_ok();
        if !ok {
            result.failures += 1;
        }
        let (qd, base) = (out.joint_velocities.clone(), out.base_velocity);
        accel.record(&qd, base, ok, out.acceleration_conflict);
        robot.apply(&qd, base, dt);
        let ee = ee_world(&mut ws, &robot);
        let achieved = (ee - prev_ee) / dt;
        prev_ee = ee;
        result.trace.push(JogSample {
            t,
            commanded: [w[0], w[1], w[2]],
            achieved: [achieved.x, achieved.y, achieved.z],
        });
        if let Some((model, cws)) = truth.as_mut() {
            let base_t_odom = robot.base().odom_t_base().inverse();
            let m = IsometryMatrix3::from_parts(
                base_t_odom.translation,
                base_t_odom.rotation.to_rotation_matrix(),
            );
            for (p, o) in placed.iter_mut().zip(&scenario.obstacles) {
                let _ = p.set_pose(m * o.pose());
            }
            if let Ok(c) = cws.compute_clearance(model, robot.joint_positions(), &placed) {
                result.min_clearance_m = result.min_clearance_m.min(c.min_distance);
                result.collided |= c.is_colliding();
                for p in cws.proximities() {
                    if matches!(p.pair, PairKind::Obstacle { .. }) {
                        result.min_obstacle_clearance_m =
                            result.min_obstacle_clearance_m.min(p.distance);
                    }
                }
            }
        }
    }
    result.max_acceleration_ratio = accel.max_ratio;
    let base = robot.base();
    result.base_travel_m = base.x.hypot(base.y);
    result.base_joined = result.base_travel_m > 0.05 || base.theta.abs() > 0.05;
    result.ee_travel_m = (prev_ee - start_ee).norm();
    let after: Vec<&JogSample> = result.trace.iter().filter(|s| s.t >= RAMP).collect();
    if !after.is_empty() {
        let n = after.len() as f64;
        let mut sq = 0.0;
        let (mut angles, mut counted, mut ratio) = (0.0, 0.0, 0.0);
        for s in &after {
            let c = Vector3::from(s.commanded);
            let a = Vector3::from(s.achieved);
            sq += (a - c).norm_squared();
            if c.norm() > 1e-3 {
                ratio += a.norm() / c.norm();
                if a.norm() > 1e-4 {
                    angles += a.angle(&c).to_degrees();
                } else {
                    angles += 90.0;
                }
                counted += 1.0;
            }
        }
        result.rms_velocity_error = (sq / n).sqrt();
        if counted > 0.0 {
            result.mean_direction_error_deg = angles / counted;
            result.speed_ratio = ratio / counted;
        }
    }
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenario_names_are_jog_and_unique() {
        let all = jog_scenarios();
        for s in &all {
            assert!(s.name.starts_with("jog-"));
        }
        let mut names: Vec<_> = all.iter().map(|s| s.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), all.len());
    }
}

//! The position outputs (`joint_command: trajectory | position_group`) of the node's
//! tick logic (`servo::NodeCore`) in closed loop, without a master, against a
//! position-controlled arm that lags: a trajectory controller that moves its desired
//! state linearly to each point over the point's `time_from_start` (or, for a position
//! group, jumps to each command), and joints that follow the desired state with a
//! first-order lag and a speed limit, simulated at 100 Hz; the node ticks at 20 Hz on
//! the arm's measured positions. Judged by the simulated arm's own positions: the goal
//! reached, no joint limit exceeded, and for the trajectory output faster than points
//! at `measured + v·Δt` on the same arm. Then the re-seed of a blocked arm, the hold of
//! stale joint states, and a chain with a prismatic torso lift and continuous joints
//! (PR2) in every output mode.
#![cfg(feature = "ros")]

mod common;

use common::fk;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use whole_body_servo::control::ControlConfig;
use whole_body_servo::model::{Chain, JointKind, RobotModel};
use whole_body_servo::servo::joint_state_cache::JointStateCache;
use whole_body_servo::servo::position_output::PositionCommand;
use whole_body_servo::servo::settings::JointCommand;
use whole_body_servo::servo::supervisor::{CommandKind, EventOut};
use whole_body_servo::servo::tf::TfBuffer;
use whole_body_servo::servo::{NodeCore, NodeSettings, Stamp, TickReport};
use whole_body_servo::sim::pose_distance;

/// The node's control period (20 Hz) and the arm's simulation step (100 Hz).
const DT: f64 = 0.05;
const SUBSTEPS: usize = 5;
/// The arm's lag behind its desired state (s).
const TAU: f64 = 0.1;

/// MBot's arm at `pregrasp`.
fn mbot() -> (Chain, Vec<f64>) {
    let (chain, cfg) = common::mbot();
    let q = cfg.configuration("pregrasp", &chain).unwrap();
    (chain, q)
}

/// PR2's right arm from `base_footprint`: the prismatic torso lift, five revolute and
/// two continuous joints.
fn pr2() -> (Chain, Vec<f64>) {
    let model = RobotModel::from_urdf_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/models/pr2.urdf"
    ))
    .unwrap();
    let chain = model
        .chain("base_footprint", "r_gripper_tool_frame")
        .unwrap();
    let kinds: Vec<JointKind> = chain.joints().iter().map(|j| j.kind()).collect();
    assert_eq!(kinds[0], JointKind::Prismatic, "{kinds:?}");
    assert!(kinds.contains(&JointKind::Continuous), "{kinds:?}");
    // Torso half up, the arm bent in front, the wrist roll just short of π.
    let q = vec![0.15, -0.3, 0.2, -0.5, -1.2, 0.5, -0.6, 3.0];
    (chain, q)
}

fn at(t: f64) -> Stamp {
    Stamp::from_secs_f64(1000.0 + t).unwrap()
}

/// A position-controlled arm behind a trajectory (or position group) controller.
struct LaggingArm {
    actual: Vec<f64>,
    /// The controller's segment: linear from `from` at `t0` to `to` at `t0 + duration`.
    from: Vec<f64>,
    to: Vec<f64>,
    t0: f64,
    duration: f64,
    desired: Vec<f64>,
    speed_limit: Vec<f64>,
    /// Joints that do not move (a blocked arm).
    blocked: bool,
    /// The widest excursion of desired and actual positions beyond the limits (rad or m).
    worst_excess: f64,
    /// The joint of `worst_excess`.
    worst_joint: usize,
    limits: Vec<(f64, f64)>,
    /// Continuous joints, reported in (−π, π] as many drivers do.
    continuous: Vec<bool>,
}

impl LaggingArm {
    fn new(chain: &Chain, q: &[f64]) -> Self {
        Self {
            actual: q.to_vec(),
            from: q.to_vec(),
            to: q.to_vec(),
            t0: 0.0,
            duration: 1.0,
            desired: q.to_vec(),
            speed_limit: chain
                .joints()
                .iter()
                .map(|j| j.velocity_limit().unwrap_or(1.0))
                .collect(),
            blocked: false,
            worst_excess: 0.0,
            worst_joint: 0,
            limits: chain
                .position_limits()
                .iter()
                .map(|l| (l.lower, l.upper))
                .collect(),
            continuous: chain
                .joints()
                .iter()
                .map(|j| j.kind() == JointKind::Continuous)
                .collect(),
        }
    }

    /// The positions the arm reports on `/joint_states`.
    fn measured(&self) -> Vec<f64> {
        self.actual
            .iter()
            .zip(&self.continuous)
            .map(|(q, c)| {
                if *c {
                    let w = q.rem_euclid(std::f64::consts::TAU);
                    if w > std::f64::consts::PI {
                        w - std::f64::consts::TAU
                    } else {
                        w
                    }
                } else {
                    *q
                }
            })
            .collect()
    }

    /// `positions` with each continuous joint's value moved by whole turns to the one
    /// nearest the desired state, as a `JointTrajectoryController` wraps continuous
    /// joints (`angle_wraparound`).
    fn nearest_turn(&self, positions: &[f64]) -> Vec<f64> {
        positions
            .iter()
            .zip(&self.desired)
            .zip(&self.continuous)
            .map(|((q, d), c)| {
                if *c {
                    q - std::f64::consts::TAU * ((q - d) / std::f64::consts::TAU).round()
                } else {
                    *q
                }
            })
            .collect()
    }

    /// A trajectory point reached `duration` s after `t`, from the desired state now.
    fn point(&mut self, t: f64, positions: &[f64], duration: f64) {
        self.from.clone_from(&self.desired);
        self.to = self.nearest_turn(positions);
        self.t0 = t;
        self.duration = duration;
        self.check(positions);
    }

    /// An empty trajectory: hold the actual position.
    fn stop(&mut self, t: f64) {
        self.from.clone_from(&self.actual);
        self.to.clone_from(&self.actual);
        self.t0 = t;
    }

    /// A position group command: the desired state jumps there.
    fn positions(&mut self, t: f64, positions: &[f64]) {
        self.to = self.nearest_turn(positions);
        self.from.clone_from(&self.to);
        self.t0 = t;
        self.check(positions);
    }

    fn check(&mut self, positions: &[f64]) {
        for (i, (q, (lo, hi))) in positions.iter().zip(&self.limits).enumerate() {
            let excess = (lo - q).max(q - hi);
            if excess > self.worst_excess {
                self.worst_excess = excess;
                self.worst_joint = i;
            }
        }
    }

    fn step(&mut self, t: f64, h: f64) {
        let s = ((t - self.t0) / self.duration).clamp(0.0, 1.0);
        for i in 0..self.actual.len() {
            self.desired[i] = self.from[i] + s * (self.to[i] - self.from[i]);
            if !self.blocked {
                let step = (self.desired[i] - self.actual[i]) * (1.0 - (-h / TAU).exp());
                let max = self.speed_limit[i] * h;
                self.actual[i] += step.clamp(-max, max);
            }
        }
        let actual = self.actual.clone();
        self.check(&actual);
    }
}

/// How a run publishes to the arm.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Output {
    /// The node's trajectory or position-group output.
    Node(JointCommand),
    /// A point at `measured + v·Δt` from the velocity output, formed here.
    MeasuredPlusVelocity,
    /// The velocities integrated exactly (no lag): the reference.
    Velocity,
}

struct Run {
    core: NodeCore,
    success_at: Option<f64>,
    /// The arm's true error (m, rad) 1.5 s after e_success (or at the end).
    settled_error: (f64, f64),
    worst_excess: f64,
    worst_joint: usize,
    reports: Vec<TickReport>,
}

/// Runs `output` toward `goal` from `q0` for at most `seconds`; `hook(t, arm)` may
/// change the arm before each tick (block it) and return false to leave the joint
/// states stale from then on.
fn run(
    chain: &Chain,
    q0: &[f64],
    goal: &Isometry3<f64>,
    output: Output,
    seconds: f64,
    mut hook: impl FnMut(f64, &mut LaggingArm) -> bool,
) -> Run {
    let names: Vec<String> = chain.joint_names().map(str::to_owned).collect();
    // Debug builds of the solvers are slow on a loaded machine: no per-tick time limit.
    let params = ControlConfig::from_yaml_str(&format!(
        "{{mode: arm, rate: 20, solver_time_limit: 2.0, position_tolerance: 0.01, \
         orientation_tolerance: 0.05, base_frame: {}, ee_frame: {}}}",
        chain.root(),
        chain.tip()
    ))
    .unwrap()
    .params(chain)
    .unwrap();
    let joint_command = match output {
        Output::Node(kind) => kind,
        Output::MeasuredPlusVelocity | Output::Velocity => JointCommand::PerJoint,
    };
    let settings = NodeSettings {
        autostart: true,
        joint_command,
        ..NodeSettings::default()
    };
    let mut core = NodeCore::new(chain.clone(), params, settings, at(0.0)).unwrap();
    let mut tf = TfBuffer::default();
    tf.insert_static(chain.root(), "ar_marker_0", goal).unwrap();
    let mut cache = JointStateCache::new();
    let mut arm = LaggingArm::new(chain, q0);
    let mut reports = Vec::new();
    let mut success_at = None;
    let mut fresh = true;
    let h = DT / SUBSTEPS as f64;
    let ticks = (seconds / DT) as usize;
    for k in 0..ticks {
        let t = k as f64 * DT;
        fresh &= hook(t, &mut arm);
        if fresh {
            cache.update(&names, &arm.measured(), &[], at(t)).unwrap();
        }
        let report = core.tick(at(t), &cache, &tf).clone();
        assert!(
            report.joint_positions.iter().all(|q| q.is_finite()),
            "{:?}",
            report.joint_positions
        );
        match output {
            Output::Node(JointCommand::Trajectory) => match report.position_command {
                PositionCommand::Point => arm.point(t, &report.joint_positions, DT),
                PositionCommand::Stop => arm.stop(t),
                PositionCommand::Nothing => {}
            },
            Output::Node(_) => {
                if report.position_command != PositionCommand::Nothing {
                    arm.positions(t, &report.joint_positions);
                }
            }
            Output::MeasuredPlusVelocity => match report.command {
                CommandKind::Move => {
                    let point: Vec<f64> = arm
                        .measured()
                        .iter()
                        .zip(&report.joint_velocities)
                        .map(|(q, v)| q + v * DT)
                        .collect();
                    arm.point(t, &point, DT);
                }
                CommandKind::Zero => arm.stop(t),
                CommandKind::Nothing => {}
            },
            Output::Velocity => {}
        }
        if report.event == Some(EventOut::Success) && success_at.is_none() {
            success_at = Some(t);
        }
        reports.push(report.clone());
        for s in 0..SUBSTEPS {
            let ts = t + (s + 1) as f64 * h;
            if output == Output::Velocity {
                if report.command == CommandKind::Move {
                    for (q, v) in arm.actual.iter_mut().zip(&report.joint_velocities) {
                        *q += v * h;
                    }
                    let actual = arm.actual.clone();
                    arm.check(&actual);
                }
            } else {
                arm.step(ts, h);
            }
        }
        if success_at.is_some_and(|s| t > s + 1.5) {
            break;
        }
    }
    Run {
        core,
        success_at,
        settled_error: pose_distance(goal, &fk(chain, &arm.actual)),
        worst_excess: arm.worst_excess,
        worst_joint: arm.worst_joint,
        reports,
    }
}

/// The gripper's pose with every joint a third of the way from pregrasp to the middle
/// of its range: reachable by the arm alone, out of the joint-limit zones, about
/// 20 cm and 0.5 rad away.
fn mbot_goal(chain: &Chain, q0: &[f64]) -> Isometry3<f64> {
    let goal = fk(chain, &common::toward_middle(chain, q0, 1.0 / 3.0));
    let (distance, angle) = pose_distance(&goal, &fk(chain, q0));
    eprintln!("goal {distance} m, {angle} rad away");
    assert!(distance > 0.1 && angle > 0.2, "{distance} m, {angle} rad");
    goal
}

/// [`run`] on MBot's arm from pregrasp to [`mbot_goal`].
fn run_mbot(output: Output, seconds: f64, hook: impl FnMut(f64, &mut LaggingArm) -> bool) -> Run {
    let (chain, q0) = mbot();
    let goal = mbot_goal(&chain, &q0);
    run(&chain, &q0, &goal, output, seconds, hook)
}

fn assert_reached(name: &str, r: &Run) {
    assert!(r.success_at.is_some(), "{name}: no e_success");
    assert!(
        r.settled_error.0 <= 0.01 && r.settled_error.1 <= 0.05,
        "{name}: the arm settled {:?} (m, rad) from the goal",
        r.settled_error
    );
    assert!(
        r.worst_excess <= 0.0,
        "{name}: joint {} {} beyond its limits",
        r.worst_joint,
        r.worst_excess
    );
}

#[test]
fn the_trajectory_output_reaches_the_goal_through_a_lagging_controller_without_creeping() {
    let reference = run_mbot(Output::Velocity, 30.0, |_, _| true);
    let ours = run_mbot(Output::Node(JointCommand::Trajectory), 30.0, |_, _| true);
    let naive = run_mbot(Output::MeasuredPlusVelocity, 30.0, |_, _| true);
    let times = (reference.success_at, ours.success_at, naive.success_at);
    eprintln!(
        "e_success at (velocities, integrated trajectory, measured + v·dt): {times:?} s; \
         settled {:?} / {:?}",
        ours.settled_error, naive.settled_error
    );
    assert_reached("velocities", &reference);
    assert_reached("trajectory", &ours);
    let (reference, ours_at, naive_at) = (
        reference.success_at.unwrap(),
        ours.success_at.unwrap(),
        naive.success_at.unwrap_or(30.0),
    );
    // The arm's lag adds about TAU + one period to the velocity output's time; points
    // at measured + v·Δt lose a share of each tick's motion to the lag and creep.
    assert!(
        ours_at <= reference + 1.0,
        "trajectory {ours_at} s against velocities {reference} s"
    );
    assert!(
        naive_at >= 1.3 * ours_at,
        "measured + v·Δt {naive_at} s against the integrated trajectory {ours_at} s"
    );
    // Every moving tick published one point from the commanded positions, which the
    // controller ran on; no re-seed on the way (the lag stays under 0.2 rad).
    let points = ours
        .reports
        .iter()
        .filter(|r| r.position_command == PositionCommand::Point)
        .count();
    assert!(points > 10, "{points} points");
    for pair in ours.reports.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        if a.position_command == PositionCommand::Point
            && b.position_reseeds == a.position_reseeds
            && !b.q_measured.is_empty()
            && b.q.is_some()
        {
            assert_eq!(
                Some(&a.joint_positions),
                b.q.as_ref(),
                "the tick after a point runs on that point's positions"
            );
        }
    }
    let last = ours.reports.last().unwrap();
    assert_eq!(last.position_reseeds, 0);
    let max_lag = ours
        .reports
        .iter()
        .map(|r| r.position_lag)
        .fold(0.0, f64::max);
    eprintln!("largest lag of the commanded positions: {max_lag:.4} rad");
    assert!(max_lag > 0.005, "the arm did lag: {max_lag} rad");
}

#[test]
fn the_position_group_output_reaches_the_goal_and_holds_after_it() {
    let r = run_mbot(Output::Node(JointCommand::PositionGroup), 30.0, |_, _| true);
    eprintln!(
        "position_group: e_success at {:?} s, settled {:?}",
        r.success_at, r.settled_error
    );
    assert_reached("position_group", &r);
    // After the braking the run is over: the last command held the last positions.
    let last_command = r
        .reports
        .iter()
        .rev()
        .find(|r| r.position_command != PositionCommand::Nothing)
        .unwrap();
    assert_eq!(last_command.position_command, PositionCommand::Stop);
    let last_point = r
        .reports
        .iter()
        .rev()
        .find(|r| r.position_command == PositionCommand::Point)
        .unwrap();
    assert_eq!(last_command.joint_positions, last_point.joint_positions);
}

#[test]
fn a_blocked_arm_reseeds_the_commanded_positions_and_then_reaches_the_goal() {
    // Blocked from 0.5 s to 2.5 s (a hand on the arm, a hardware stop).
    let r = run_mbot(Output::Node(JointCommand::Trajectory), 40.0, |t, arm| {
        arm.blocked = (0.5..2.5).contains(&t);
        true
    });
    assert_reached("blocked trajectory", &r);
    let reseeds = r.reports.last().unwrap().position_reseeds;
    assert!(reseeds >= 1, "no re-seed while blocked");
    // While blocked the commanded positions never ran further ahead of the arm than the
    // threshold (0.2 rad) plus one tick of motion (at most 1 rad/s × 0.05 s).
    for report in r.reports.iter().filter(|r| !r.q_measured.is_empty()) {
        if report.position_command != PositionCommand::Point {
            continue;
        }
        let ahead = report
            .joint_positions
            .iter()
            .zip(&report.q_measured)
            .map(|(c, m)| (c - m).abs())
            .fold(0.0, f64::max);
        assert!(
            ahead <= 0.2 + 0.05 + 1e-9,
            "{ahead} rad ahead at {}",
            report.now
        );
    }
    eprintln!(
        "blocked for 2 s: {reseeds} re-seeds, e_success at {:?} s",
        r.success_at
    );
}

#[test]
fn stale_joint_states_stop_the_trajectory_and_hold_the_position_group() {
    for kind in [JointCommand::Trajectory, JointCommand::PositionGroup] {
        // The joint states stop after 1 s of motion.
        let r = run_mbot(Output::Node(kind), 2.0, |t, _| t < 1.0);
        let moving = r
            .reports
            .iter()
            .rev()
            .find(|r| r.position_command == PositionCommand::Point)
            .unwrap();
        let stale: Vec<&TickReport> = r.reports.iter().filter(|r| r.now > moving.now).collect();
        assert!(
            stale.len() > 10,
            "{kind:?}: {} ticks after the last point",
            stale.len()
        );
        for report in &stale {
            assert_eq!(
                report.command,
                CommandKind::Zero,
                "{kind:?} at {}",
                report.now
            );
            assert_eq!(report.position_command, PositionCommand::Stop);
            match kind {
                // An empty trajectory: the controller stops where the arm is.
                JointCommand::Trajectory => assert!(report.joint_positions.is_empty()),
                // The last commanded positions, not extrapolated.
                _ => assert_eq!(report.joint_positions, moving.joint_positions),
            }
        }
        assert!(
            stale.iter().all(|r| r.reason.contains("stale")),
            "{kind:?}: {:?}",
            stale.iter().map(|r| &r.reason).collect::<Vec<_>>()
        );
    }
}

#[test]
fn a_prismatic_torso_lift_and_continuous_joints_work_in_every_output() {
    let (chain, q0) = pr2();
    // 10 cm up and 8 cm forward (the torso lift takes part), the gripper rolled 0.4 rad
    // about its axis (the wrist roll goes past π, where the arm reports −π).
    let ee = fk(&chain, &q0);
    let goal = Isometry3::from_parts(
        Translation3::from(ee.translation.vector + Vector3::new(0.08, 0.0, 0.10)),
        ee.rotation * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.4),
    );
    for output in [
        Output::Velocity,
        Output::Node(JointCommand::Trajectory),
        Output::Node(JointCommand::PositionGroup),
    ] {
        let r = run(&chain, &q0, &goal, output, 40.0, |_, _| true);
        eprintln!(
            "PR2 {output:?}: e_success at {:?} s, settled {:?}",
            r.success_at, r.settled_error
        );
        assert_reached(&format!("PR2 {output:?}"), &r);
        let last = r.reports.iter().rev().find(|r| r.q.is_some()).unwrap();
        let lift = last.q.as_ref().unwrap()[0] - q0[0];
        assert!(lift.abs() > 0.005, "{output:?}: the torso moved {lift} m");
        if let Output::Node(_) = output {
            // The wrist roll crossed π: its command stays within π of what the arm
            // reports (no 2π jump), and no re-seed.
            assert_eq!(last.position_reseeds, 0, "{output:?}");
            let crossed = r
                .reports
                .iter()
                .any(|r| r.q_measured.get(7).is_some_and(|q| *q < 0.0));
            assert!(crossed, "{output:?}: the wrist roll did not cross π");
            for report in r.reports.iter().filter(|r| !r.joint_positions.is_empty()) {
                let (commanded, measured) = (report.joint_positions[7], report.q_measured[7]);
                assert!(
                    (commanded - measured).abs() < 0.5,
                    "{output:?}: wrist roll commanded {commanded} rad, measured {measured} rad"
                );
            }
        }
    }
}

#[test]
fn shutdown_stops_the_trajectory_and_holds_the_position_group_of_a_run_in_progress() {
    let (chain, q0) = mbot();
    let goal = mbot_goal(&chain, &q0);
    for kind in [JointCommand::Trajectory, JointCommand::PositionGroup] {
        // Stopped 0.5 s into the motion: the joint states stop with the node.
        let mut r = run(&chain, &q0, &goal, Output::Node(kind), 0.5, |_, _| true);
        let last = r.reports.last().unwrap().clone();
        assert_eq!(last.position_command, PositionCommand::Point, "{kind:?}");
        let stop = r.core.shutdown_command();
        assert_eq!(stop.command, CommandKind::Zero);
        assert!(stop.joint_velocities.iter().all(|v| *v == 0.0));
        assert_eq!(stop.position_command, PositionCommand::Stop, "{kind:?}");
        match kind {
            JointCommand::Trajectory => assert!(stop.joint_positions.is_empty()),
            _ => assert_eq!(stop.joint_positions, last.joint_positions),
        }
    }
    // After a run: the trajectory output still stops; position_group has nothing of
    // this run to hold and publishes nothing.
    for (kind, expected) in [
        (JointCommand::Trajectory, PositionCommand::Stop),
        (JointCommand::PositionGroup, PositionCommand::Nothing),
    ] {
        let mut r = run(&chain, &q0, &goal, Output::Node(kind), 30.0, |_, _| true);
        assert!(r.success_at.is_some());
        assert_eq!(r.reports.last().unwrap().command, CommandKind::Nothing);
        assert_eq!(
            r.core.shutdown_command().position_command,
            expected,
            "{kind:?}"
        );
    }
}

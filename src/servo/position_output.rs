//! [`PositionOutput`]: joint *position* commands from the controller's velocities, for
//! the `trajectory` and `position_group` outputs (`~joint_command`): a ros_control
//! `JointTrajectoryController` or `JointGroupPositionController` behind them.
//!
//! ## How the positions are formed
//! The commanded positions are integrated from the last *commanded* positions,
//! `q_cmd ← q_cmd + v·Δt` (chain order; rad, or m for prismatic joints), not from the
//! measured ones: a point at `q_measured + v·Δt` asks a controller that lags behind its
//! command for less motion than commanded, and the arm creeps at a fraction of the
//! commanded speed. While the commanded positions are in use the controller also runs
//! on them ([`PositionOutput::observe`] puts them in place of the measured positions),
//! as MoveIt Servo computes each command from its last commanded state (moveit2,
//! `moveit_servo/src/servo_node.cpp`, `ServoNode::servoLoop`): the error, Jacobian,
//! limit and collision rows are those of where the arm is being sent, so the loop is
//! as fast as with velocity outputs. (Closing the loop on the measured positions while
//! integrating from the commanded ones puts the controller's lag inside a loop that
//! corrects the whole error each tick: the commanded positions overshoot the goal by
//! the lag.) The measured positions come back in three ways:
//! * seeding: the first moving tick after a stop (a run or a jog starting, a fault's
//!   zero command, braking that came to rest) starts from the measured positions;
//! * re-seeding: on a tick where a joint's measured position is more than its
//!   `~position_reseed_threshold` from the commanded one (rad or m by joint type;
//!   default [`DEFAULT_RESEED_THRESHOLD_ROTATIONAL`] rad,
//!   [`DEFAULT_RESEED_THRESHOLD_PRISMATIC`] m), the arm is blocked or far behind: the
//!   tick runs on the measured positions and integrates from them;
//! * stale joint states: the tick is a fault (zero command); nothing is extrapolated.
//!
//! Each commanded position is clamped into its joint's position limits. A continuous
//! joint's commanded position is kept on the measured value's turn (within π of it),
//! so a controller that compares them directly does not see a 2π error, and its lag is
//! the shortest angle between them.
//!
//! ## What is published ([`PositionCommand`])
//! * a moving tick: `Point` — the commanded positions and the tick's velocities;
//! * a zero command (a fault, the end of braking, waiting for the goal, shutdown):
//!   `Stop`. The `trajectory` output publishes an empty `JointTrajectory`, which a
//!   ros_controllers `JointTrajectoryController` takes as "stop and hold the current
//!   position" (`joint_trajectory_controller_impl.h`, `updateTrajectoryCommand`: an
//!   empty `points` calls `setHoldPosition`, which brings the joints from their actual
//!   position and velocity to rest in `stop_trajectory_duration`), the counterpart of
//!   a zero velocity; `position_group` publishes the hold positions: the last
//!   commanded positions, or, before any, the measured positions of the first zero
//!   tick (a position controller has no "stop": it is told where to stay). Without
//!   either, `position_group` publishes nothing (its controller holds its last
//!   command);
//! * no command (idle, a run over): `Nothing`, and the hold positions are forgotten:
//!   a later zero command (shutdown when idle, the next run waiting for its goal)
//!   never sends the arm back to where an earlier run left it, since another node may
//!   have moved it since.

use super::settings::{
    DEFAULT_RESEED_THRESHOLD_PRISMATIC, DEFAULT_RESEED_THRESHOLD_ROTATIONAL, JointCommand,
    ReseedThreshold,
};
use super::supervisor::CommandKind;
use crate::model::{Chain, JointKind, PositionLimits};

/// What a position output publishes after a tick (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PositionCommand {
    /// Nothing.
    Nothing,
    /// One point: the commanded positions and the tick's velocities.
    Point,
    /// Stop and hold: an empty trajectory, or the hold positions for `position_group`.
    Stop,
}

impl PositionCommand {
    /// snake_case name (diagnostics `position_command`).
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Nothing => "nothing",
            Self::Point => "point",
            Self::Stop => "stop",
        }
    }
}

/// A `~position_reseed_threshold` that does not fit the chain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PositionOutputError {
    /// A per-joint list of the wrong length.
    #[error("{given} values for a chain of {required} joints (one per joint, chain order)")]
    ThresholdCount {
        /// Values given.
        given: usize,
        /// Joints in the chain.
        required: usize,
    },
    /// A value that is not a finite number > 0.
    #[error("{0} must be a finite number > 0 (rad or m by joint type)")]
    BadThreshold(f64),
    /// `joint_command` is a velocity output.
    #[error("joint_command '{0}' is not a position output")]
    NotPositionOutput(&'static str),
}

/// The commanded positions of a position output, integrated from the controller's
/// velocities (see the module docs). Built once from the chain; a tick allocates
/// nothing.
#[derive(Debug, Clone)]
pub struct PositionOutput {
    group: bool,
    continuous: Vec<bool>,
    limits: Vec<PositionLimits>,
    threshold: Vec<f64>,
    dt: f64,
    /// The commanded positions (valid while `seeded`).
    q_cmd: Vec<f64>,
    seeded: bool,
    /// What `position_group` holds on a zero command (valid while `hold_valid`).
    hold: Vec<f64>,
    hold_valid: bool,
    reseeds: u64,
    lag: f64,
}

impl PositionOutput {
    /// The output `kind` (`trajectory` or `position_group`) for `chain` at `dt` s a tick.
    ///
    /// # Errors
    /// [`PositionOutputError`]: a threshold list that does not have one value per joint,
    /// a value that is not finite and > 0, or a velocity output.
    pub fn new(
        chain: &Chain,
        kind: JointCommand,
        threshold: &ReseedThreshold,
        dt: f64,
    ) -> Result<Self, PositionOutputError> {
        if !kind.is_position() {
            return Err(PositionOutputError::NotPositionOutput(kind.as_str()));
        }
        let n = chain.dof();
        let by_type = |k: JointKind| match k {
            JointKind::Prismatic => DEFAULT_RESEED_THRESHOLD_PRISMATIC,
            JointKind::Revolute | JointKind::Continuous => DEFAULT_RESEED_THRESHOLD_ROTATIONAL,
        };
        let threshold: Vec<f64> = match threshold {
            ReseedThreshold::All(value) => vec![*value; n],
            ReseedThreshold::PerJoint(values) if !values.is_empty() => {
                if values.len() != n {
                    return Err(PositionOutputError::ThresholdCount {
                        given: values.len(),
                        required: n,
                    });
                }
                values.clone()
            }
            ReseedThreshold::ByJointType | ReseedThreshold::PerJoint(_) => {
                chain.joints().iter().map(|j| by_type(j.kind())).collect()
            }
        };
        if let Some(bad) = threshold.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return Err(PositionOutputError::BadThreshold(*bad));
        }
        Ok(Self {
            group: kind == JointCommand::PositionGroup,
            continuous: chain
                .joints()
                .iter()
                .map(|j| j.kind() == JointKind::Continuous)
                .collect(),
            limits: chain.position_limits(),
            threshold,
            dt,
            q_cmd: vec![0.0; n],
            seeded: false,
            hold: vec![0.0; n],
            hold_valid: false,
            reseeds: 0,
            lag: 0.0,
        })
    }

    /// The re-seed threshold of each joint (rad or m, chain order).
    #[must_use]
    pub fn thresholds(&self) -> &[f64] {
        &self.threshold
    }

    /// A tick's fresh measured positions `q` (chain order): while commanded positions
    /// are in use and every joint is within its threshold of them, `q` is overwritten
    /// with them (the controller runs on the commanded state); otherwise `q` stays
    /// measured and, when a joint was beyond its threshold, the next moving tick
    /// integrates from it (a re-seed, counted in [`Self::reseeds`]).
    pub fn observe(&mut self, q: &mut [f64]) {
        self.lag = 0.0;
        if !self.seeded {
            return;
        }
        let mut beyond = false;
        for (i, &measured) in q.iter().enumerate() {
            let lag = self.lag_of(i, measured);
            self.lag = self.lag.max(lag.abs());
            beyond |= lag.abs() > self.threshold[i];
            if self.continuous[i] {
                // The command on the measured value's turn.
                self.q_cmd[i] = measured + lag;
            }
        }
        if beyond {
            self.seeded = false;
            self.reseeds += 1;
        } else {
            q.copy_from_slice(&self.q_cmd);
        }
    }

    /// `q_cmd[i] − measured`, the shortest angle for a continuous joint.
    fn lag_of(&self, i: usize, measured: f64) -> f64 {
        let d = self.q_cmd[i] - measured;
        if self.continuous[i] {
            // In (−π, π].
            let wrapped = d.rem_euclid(std::f64::consts::TAU);
            if wrapped > std::f64::consts::PI {
                wrapped - std::f64::consts::TAU
            } else {
                wrapped
            }
        } else {
            d
        }
    }

    /// After a tick's decision: `command` with the velocities `v` (rad/s or m/s, chain
    /// order; the published command) from the positions `q` the controller ran on
    /// (`fresh`: this tick's). Writes the positions to publish into `out` (the point's,
    /// or the hold positions; empty otherwise) and says what to publish.
    pub fn command(
        &mut self,
        command: CommandKind,
        q: &[f64],
        v: &[f64],
        fresh: bool,
        out: &mut Vec<f64>,
    ) -> PositionCommand {
        out.clear();
        match command {
            CommandKind::Move if fresh => {
                for i in 0..self.q_cmd.len() {
                    self.q_cmd[i] = self.limits[i].clamp(q[i] + v[i] * self.dt);
                }
                self.seeded = true;
                self.hold.copy_from_slice(&self.q_cmd);
                self.hold_valid = true;
                out.extend_from_slice(&self.q_cmd);
                PositionCommand::Point
            }
            CommandKind::Move | CommandKind::Zero => {
                if !self.hold_valid && fresh {
                    for ((hold, limits), q) in self.hold.iter_mut().zip(&self.limits).zip(q) {
                        *hold = limits.clamp(*q);
                    }
                    self.hold_valid = true;
                }
                self.stop(out)
            }
            CommandKind::Nothing => {
                self.seeded = false;
                self.hold_valid = false;
                PositionCommand::Nothing
            }
        }
    }

    /// A zero command without a tick (shutdown): stop and hold, as a zero tick does.
    pub fn stop(&mut self, out: &mut Vec<f64>) -> PositionCommand {
        out.clear();
        self.seeded = false;
        if !self.group {
            return PositionCommand::Stop;
        }
        if self.hold_valid {
            out.extend_from_slice(&self.hold);
            PositionCommand::Stop
        } else {
            PositionCommand::Nothing
        }
    }

    /// Forgets the commanded positions (the clock jumped): the next moving tick starts
    /// from the measured positions.
    pub fn reset(&mut self) {
        self.seeded = false;
    }

    /// Whether commanded positions are in use (the next tick runs on them if the
    /// measured ones are within the thresholds).
    #[must_use]
    pub fn is_seeded(&self) -> bool {
        self.seeded
    }

    /// Re-seeds since start: ticks on which a measured position was beyond its threshold.
    #[must_use]
    pub fn reseeds(&self) -> u64 {
        self.reseeds
    }

    /// The last observed tick's largest `|q_cmd − q_measured|` (rad or m; 0 when no
    /// commanded positions were in use).
    #[must_use]
    pub fn lag(&self) -> f64 {
        self.lag
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RobotModel;

    /// base → a revolute joint (±1 rad) → a prismatic lift (0..0.3 m) → a continuous
    /// wrist.
    fn chain() -> Chain {
        let urdf = r#"<robot name="t">
          <link name="base"/><link name="a"/><link name="b"/><link name="tip"/>
          <joint name="shoulder" type="revolute"><parent link="base"/><child link="a"/>
            <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
          <joint name="lift" type="prismatic"><parent link="a"/><child link="b"/>
            <axis xyz="0 0 1"/><limit lower="0" upper="0.3" velocity="0.1" effort="1"/></joint>
          <joint name="wrist" type="continuous"><parent link="b"/><child link="tip"/>
            <axis xyz="1 0 0"/><limit velocity="2" effort="1"/></joint>
        </robot>"#;
        RobotModel::from_urdf_str(urdf)
            .unwrap()
            .chain("base", "tip")
            .unwrap()
    }

    fn trajectory() -> PositionOutput {
        PositionOutput::new(
            &chain(),
            JointCommand::Trajectory,
            &ReseedThreshold::default(),
            0.1,
        )
        .unwrap()
    }

    /// One tick as NodeCore runs it: observe the measured `q`, then `command`.
    fn tick(
        out: &mut PositionOutput,
        measured: &[f64],
        kind: CommandKind,
        v: &[f64],
    ) -> (Vec<f64>, PositionCommand, Vec<f64>) {
        let mut q = measured.to_vec();
        out.observe(&mut q);
        let mut positions = Vec::new();
        let command = out.command(kind, &q, v, true, &mut positions);
        (q, command, positions)
    }

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn thresholds_default_by_joint_type_and_check_the_chain() {
        assert_eq!(trajectory().thresholds(), &[0.2, 0.05, 0.2]);
        let c = chain();
        let all = PositionOutput::new(
            &c,
            JointCommand::Trajectory,
            &ReseedThreshold::All(0.1),
            0.1,
        )
        .unwrap();
        assert_eq!(all.thresholds(), &[0.1; 3]);
        let list = ReseedThreshold::PerJoint(vec![0.3, 0.01, 0.4]);
        let per = PositionOutput::new(&c, JointCommand::PositionGroup, &list, 0.1).unwrap();
        assert_eq!(per.thresholds(), &[0.3, 0.01, 0.4]);
        let short = ReseedThreshold::PerJoint(vec![0.3, 0.01]);
        let e = PositionOutput::new(&c, JointCommand::Trajectory, &short, 0.1).unwrap_err();
        assert_eq!(
            e,
            PositionOutputError::ThresholdCount {
                given: 2,
                required: 3
            }
        );
        let e = PositionOutput::new(
            &c,
            JointCommand::Trajectory,
            &ReseedThreshold::All(0.0),
            0.1,
        )
        .unwrap_err();
        assert_eq!(e, PositionOutputError::BadThreshold(0.0));
        assert!(
            PositionOutput::new(&c, JointCommand::Group, &ReseedThreshold::default(), 0.1).is_err()
        );
    }

    #[test]
    fn the_first_moving_tick_is_seeded_from_the_measured_positions() {
        let mut out = trajectory();
        let measured = [0.5, 0.1, 3.0];
        let (q, command, p) = tick(&mut out, &measured, CommandKind::Move, &[1.0, 0.05, -2.0]);
        assert_eq!(
            q, measured,
            "nothing commanded yet: the controller runs on the measured"
        );
        assert_eq!(command, PositionCommand::Point);
        assert!(close(&p, &[0.6, 0.105, 2.8]), "{p:?}");
        assert!(out.is_seeded());
    }

    #[test]
    fn positions_integrate_from_the_commanded_ones_while_the_arm_lags() {
        // The arm follows at half the commanded speed: the commanded positions still
        // advance by v·Δt a tick, and the controller runs on them.
        let mut out = trajectory();
        let v = [0.5, 0.02, 1.0];
        let mut measured = vec![0.0, 0.1, 0.0];
        let mut commanded = measured.clone();
        for k in 0..3 {
            let (q, command, p) = tick(&mut out, &measured, CommandKind::Move, &v);
            assert_eq!(command, PositionCommand::Point);
            assert!(
                close(&q, &commanded),
                "tick {k}: ran on {q:?}, not {commanded:?}"
            );
            for i in 0..3 {
                commanded[i] += v[i] * 0.1;
                measured[i] += 0.5 * v[i] * 0.1;
            }
            assert!(
                close(&p, &commanded),
                "tick {k}: {p:?} against {commanded:?}"
            );
        }
        assert_eq!(out.reseeds(), 0);
        // Lag after three ticks: half of 0.15 on the continuous joint (the largest).
        let mut q = measured.clone();
        out.observe(&mut q);
        assert!((out.lag() - 0.15).abs() < 1e-12, "{}", out.lag());
    }

    #[test]
    fn a_prismatic_joint_reseeds_at_its_threshold_in_metres() {
        let mut out = trajectory();
        let measured = [0.0, 0.1, 0.0];
        // The lift commanded 4 cm, then 8 cm above where it stays (threshold 5 cm).
        let (_, _, p) = tick(&mut out, &measured, CommandKind::Move, &[0.0, 0.4, 0.0]);
        assert!(close(&p, &[0.0, 0.14, 0.0]), "{p:?}");
        let (q, _, p) = tick(&mut out, &measured, CommandKind::Move, &[0.0, 0.4, 0.0]);
        assert_eq!(out.reseeds(), 0, "4 cm behind");
        assert!(close(&q, &[0.0, 0.14, 0.0]) && close(&p, &[0.0, 0.18, 0.0]));
        let (q, _, p) = tick(&mut out, &measured, CommandKind::Move, &[0.0, 0.4, 0.0]);
        assert_eq!(out.reseeds(), 1, "8 cm behind");
        assert_eq!(q, measured);
        assert!(close(&p, &[0.0, 0.14, 0.0]), "{p:?}");
    }

    #[test]
    fn reseed_when_the_lag_exceeds_the_threshold() {
        let mut out = trajectory();
        let v = [1.0, 0.0, 0.0];
        // The shoulder blocked at 0: commanded 0.1, 0.2 (lag 0.2, not beyond), 0.3.
        let blocked = [0.0, 0.1, 0.0];
        for _ in 0..3 {
            tick(&mut out, &blocked, CommandKind::Move, &v);
        }
        assert_eq!(out.reseeds(), 0);
        // Lag 0.3 > 0.2: this tick runs on the measured positions and integrates from them.
        let (q, command, p) = tick(&mut out, &blocked, CommandKind::Move, &v);
        assert_eq!(out.reseeds(), 1);
        assert_eq!(q, blocked);
        assert_eq!(command, PositionCommand::Point);
        assert!(close(&p, &[0.1, 0.1, 0.0]), "{p:?}");
        assert!((out.lag() - 0.3).abs() < 1e-12);
    }

    #[test]
    fn commanded_positions_are_clamped_into_the_limits() {
        let mut out = trajectory();
        let (_, _, p) = tick(
            &mut out,
            &[0.95, 0.29, 0.0],
            CommandKind::Move,
            &[1.0, 0.5, 0.0],
        );
        assert!(close(&p, &[1.0, 0.3, 0.0]), "{p:?}");
        // And the next tick integrates from the clamped values.
        let (q, _, p) = tick(
            &mut out,
            &[0.97, 0.295, 0.0],
            CommandKind::Move,
            &[-1.0, -0.5, 0.0],
        );
        assert!(close(&q, &[1.0, 0.3, 0.0]), "{q:?}");
        assert!(close(&p, &[0.9, 0.25, 0.0]), "{p:?}");
    }

    #[test]
    fn a_continuous_joint_stays_on_the_measured_turn() {
        let mut out = trajectory();
        // Commanded past π; the driver reports the wrapped angle.
        tick(
            &mut out,
            &[0.0, 0.1, 3.1],
            CommandKind::Move,
            &[0.0, 0.0, 1.0],
        );
        let measured = [0.0, 0.1, 3.15 - std::f64::consts::TAU];
        let (q, _, p) = tick(&mut out, &measured, CommandKind::Move, &[0.0, 0.0, 1.0]);
        // Lag 3.2 − 3.15 = 0.05 rad, not 2π − 0.05: no re-seed, the command on −π's side.
        assert_eq!(out.reseeds(), 0);
        assert!((out.lag() - 0.05).abs() < 1e-9, "{}", out.lag());
        assert!((q[2] - (3.2 - std::f64::consts::TAU)).abs() < 1e-9, "{q:?}");
        assert!((p[2] - (3.3 - std::f64::consts::TAU)).abs() < 1e-9, "{p:?}");
    }

    #[test]
    fn a_fault_holds_and_never_extrapolates() {
        let mut out = trajectory();
        let v = [0.5, 0.02, 0.0];
        tick(&mut out, &[0.0, 0.1, 0.0], CommandKind::Move, &v);
        // Stale joint states: a zero command, nothing observed, nothing integrated.
        let mut p = Vec::new();
        let command = out.command(
            CommandKind::Zero,
            &[0.0, 0.1, 0.0],
            &[0.0; 3],
            false,
            &mut p,
        );
        assert_eq!(command, PositionCommand::Stop);
        assert!(
            p.is_empty(),
            "the trajectory output's stop is an empty trajectory"
        );
        assert!(!out.is_seeded());
        // The next motion starts from where the arm is, not from the old command.
        let (q, _, p) = tick(&mut out, &[0.02, 0.1, 0.0], CommandKind::Move, &v);
        assert_eq!(q, vec![0.02, 0.1, 0.0]);
        assert!(close(&p, &[0.07, 0.102, 0.0]), "{p:?}");
        // A move tick without fresh positions (defensive) also stops.
        let mut p = Vec::new();
        let command = out.command(CommandKind::Move, &[9.0, 9.0, 9.0], &v, false, &mut p);
        assert_eq!(command, PositionCommand::Stop);
    }

    #[test]
    fn position_group_holds_the_last_commanded_or_first_measured_positions() {
        let c = chain();
        let mut out = PositionOutput::new(
            &c,
            JointCommand::PositionGroup,
            &ReseedThreshold::default(),
            0.1,
        )
        .unwrap();
        // Before any motion, without fresh positions: nothing to hold.
        let mut p = Vec::new();
        assert_eq!(
            out.command(CommandKind::Zero, &[0.0; 3], &[0.0; 3], false, &mut p),
            PositionCommand::Nothing
        );
        // Waiting for the goal: hold the measured positions of the first zero tick, and
        // keep them while the arm sags.
        let (_, command, p) = tick(&mut out, &[0.1, 0.2, 0.3], CommandKind::Zero, &[0.0; 3]);
        assert_eq!((command, p), (PositionCommand::Stop, vec![0.1, 0.2, 0.3]));
        let (_, _, p) = tick(&mut out, &[0.09, 0.19, 0.3], CommandKind::Zero, &[0.0; 3]);
        assert_eq!(p, vec![0.1, 0.2, 0.3]);
        // Moving, then a fault: hold the last commanded positions.
        let (_, _, moved) = tick(
            &mut out,
            &[0.09, 0.19, 0.3],
            CommandKind::Move,
            &[1.0, 0.1, 0.0],
        );
        assert!(close(&moved, &[0.19, 0.2, 0.3]), "{moved:?}");
        let mut p = Vec::new();
        let command = out.command(
            CommandKind::Zero,
            &[0.1, 0.19, 0.3],
            &[0.0; 3],
            false,
            &mut p,
        );
        assert_eq!((command, p.clone()), (PositionCommand::Stop, moved.clone()));
        // Shutdown does the same.
        assert_eq!(out.stop(&mut p), PositionCommand::Stop);
        assert_eq!(p, moved);
        // A run over: nothing, and the hold is forgotten.
        let (_, command, p) = tick(&mut out, &[0.1, 0.19, 0.3], CommandKind::Nothing, &[0.0; 3]);
        assert_eq!((command, p.len()), (PositionCommand::Nothing, 0));
        let mut p = Vec::new();
        assert_eq!(out.stop(&mut p), PositionCommand::Nothing);
    }
}

//! [`Supervisor`]: the node's state machine (idle → running → succeeded / failed /
//! stopped), the run timeout and the error timer, fed with time stamps only. It decides
//! what is published after each tick; it knows neither ROS nor the controller.
//!
//! ```text
//!            e_start                within tolerance
//!   Idle ───────────────▶ Running ───────────────────▶ Succeeded   (zero once, e_success)
//!    ▲  (any phase)         │  timeout / goal lost / errors > error_timeout
//!    │                      └────────────────────────▶ Failed      (zero once, e_failure)
//!    │   e_stop (any phase) ─────────────────────────▶ Stopped     (zero, e_stopped)
//!    └── e_start from Succeeded / Failed / Stopped starts a new run.
//! ```
//!
//! With `follow` (the node's `~follow`), reaching the goal publishes `e_success` once and
//! the run goes on: the node keeps servoing the (moving) goal until `e_stop`, a lost
//! goal or persistent errors; the run timeout applies only until the goal is reached.

use std::fmt;
use std::time::Duration;

use crate::servo::Stamp;

/// Where the node is in its cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Waiting for `e_start`; publishes no command.
    Idle,
    /// Servoing toward the goal.
    Running,
    /// The last run reached the goal.
    Succeeded,
    /// The last run failed (timeout, lost goal, persistent errors).
    Failed,
    /// Stopped by `e_stop`.
    Stopped,
}

impl Phase {
    /// snake_case name (diagnostics).
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Idle => "idle",
            Self::Running => "running",
            Self::Succeeded => "succeeded",
            Self::Failed => "failed",
            Self::Stopped => "stopped",
        }
    }
}

/// A message for `~event_out`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventOut {
    /// `e_success`: the goal was reached within the tolerances.
    Success,
    /// `e_failure`: timeout, lost goal or persistent error.
    Failure,
    /// `e_stopped`: acknowledged `e_stop`.
    Stopped,
}

impl EventOut {
    /// The text published on `~event_out`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Success => "e_success",
            Self::Failure => "e_failure",
            Self::Stopped => "e_stopped",
        }
    }
}

impl fmt::Display for EventOut {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What to publish on the command topics after a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandKind {
    /// Nothing (not running: leave the robot to other nodes).
    Nothing,
    /// Zero velocities.
    Zero,
    /// The controller's velocities.
    Move,
}

/// The supervisor's verdict for one tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// What to publish.
    pub command: CommandKind,
    /// The event to publish, if any.
    pub event: Option<EventOut>,
    /// Why the command is zero or the run ended (empty when moving normally).
    pub reason: String,
}

impl Decision {
    /// What a jogging tick publishes (not part of a goal run: no event).
    #[must_use]
    pub fn jog(command: CommandKind, reason: impl Into<String>) -> Self {
        Self::new(command, None, reason)
    }

    fn new(command: CommandKind, event: Option<EventOut>, reason: impl Into<String>) -> Self {
        Self {
            command,
            event,
            reason: reason.into(),
        }
    }
}

/// Why a run failed (the reason text says more).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunFailure {
    /// The run timeout passed before the goal was reached.
    Timeout,
    /// The goal was not seen for longer than the hold timeout.
    GoalLost,
    /// Errors (stale or missing inputs, failed solves) lasted longer than the error
    /// timeout.
    Errors,
}

impl RunFailure {
    /// snake_case name (diagnostics).
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Timeout => "timeout",
            Self::GoalLost => "goal_lost",
            Self::Errors => "errors",
        }
    }
}

/// An unknown `~event_in` text.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown event '{0}' on ~event_in (expected e_start or e_stop)")]
pub struct UnknownEvent(pub String);

/// The state machine. Times are ROS stamps; durations in seconds.
#[derive(Debug, Clone)]
pub struct Supervisor {
    timeout: f64,
    error_timeout: f64,
    /// Keep servoing after the goal is reached (see the module docs).
    follow: bool,
    /// How long the error must stay within the tolerances before the goal counts as
    /// reached (s; 0: the first tick within them).
    success_hold: f64,
    /// A run ends with `e_success` only on a tick whose rest pose is within the
    /// tolerances too (the node's `~success_at_rest`).
    at_rest: bool,
    /// Since when the error has been within the tolerances (this run, unbroken).
    within_since: Option<Stamp>,
    /// The current run has reached its goal (and said `e_success`).
    reached: bool,
    phase: Phase,
    run_started: Stamp,
    error_since: Option<Stamp>,
    failure: Option<RunFailure>,
}

fn secs_between(later: Stamp, earlier: Stamp) -> f64 {
    later
        .checked_since(earlier)
        .unwrap_or(Duration::ZERO)
        .as_secs_f64()
}

impl Supervisor {
    /// Idle, with the run timeout and the tolerated length of error spells (s).
    #[must_use]
    pub fn new(timeout: f64, error_timeout: f64) -> Self {
        Self {
            timeout,
            error_timeout,
            follow: false,
            success_hold: 0.0,
            at_rest: false,
            within_since: None,
            reached: false,
            phase: Phase::Idle,
            run_started: Stamp::ZERO,
            error_since: None,
            failure: None,
        }
    }

    /// With `follow`, a run that reaches its goal says `e_success` once and keeps
    /// servoing it (see the module docs).
    #[must_use]
    pub fn following(mut self, follow: bool) -> Self {
        self.follow = follow;
        self
    }

    /// The goal counts as reached only once the error has stayed within the tolerances
    /// on every tick for `secs` (the node's `~success_hold_time`), so a noisy dip under
    /// the tolerance does not end a run; a tick outside them, or one without a good
    /// solve, starts the hold again.
    #[must_use]
    pub fn success_hold(mut self, secs: f64) -> Self {
        self.success_hold = secs;
        self
    }

    /// With `at_rest`, a run ends with `e_success` only on a tick that [`Self::solved`]
    /// is told is `settled` (the node's `~success_at_rest`): the robot, braking from
    /// there, comes to rest within the tolerances.
    #[must_use]
    pub fn success_at_rest(mut self, at_rest: bool) -> Self {
        self.at_rest = at_rest;
        self
    }

    /// The current phase.
    #[must_use]
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Whether the current (or last) run has reached its goal.
    #[must_use]
    pub fn reached(&self) -> bool {
        self.reached
    }

    /// Why the last run failed (`None` while running, after a success or a stop).
    #[must_use]
    pub fn failure(&self) -> Option<RunFailure> {
        self.failure
    }

    /// When the current (or last) run started.
    #[must_use]
    pub fn run_started(&self) -> Stamp {
        self.run_started
    }

    /// Seconds since the run started.
    #[must_use]
    pub fn run_time(&self, now: Stamp) -> f64 {
        secs_between(now, self.run_started)
    }

    /// Time went back from `old_now` to `new_now` (a `/clock` reset, a wall clock
    /// stepped back): the run keeps the time it has run (its start moves with the
    /// clock) and any error spell starts afresh.
    pub fn rebase(&mut self, old_now: Stamp, new_now: Stamp) {
        let elapsed = old_now
            .checked_since(self.run_started)
            .unwrap_or(Duration::ZERO);
        let nanos = u64::try_from(elapsed.as_nanos()).unwrap_or(u64::MAX);
        self.run_started = Stamp::from_nanos(new_now.as_nanos().saturating_sub(nanos));
        self.error_since = None;
        self.within_since = None;
    }

    /// Starts a run at `now` (from any phase; a running run restarts).
    pub fn start(&mut self, now: Stamp) {
        self.phase = Phase::Running;
        self.run_started = now;
        self.error_since = None;
        self.within_since = None;
        self.reached = false;
        self.failure = None;
    }

    /// Handles an `~event_in` text: `e_start` starts a run (no event out), `e_stop`
    /// stops (any phase) and answers `e_stopped`; the caller publishes a zero command
    /// for `e_stop`.
    ///
    /// # Errors
    /// [`UnknownEvent`] for any other text (the phase is unchanged).
    pub fn handle_event(
        &mut self,
        text: &str,
        now: Stamp,
    ) -> Result<Option<EventOut>, UnknownEvent> {
        match text.trim() {
            "e_start" => {
                self.start(now);
                Ok(None)
            }
            "e_stop" => {
                self.phase = Phase::Stopped;
                self.error_since = None;
                self.within_since = None;
                self.failure = None;
                Ok(Some(EventOut::Stopped))
            }
            other => Err(UnknownEvent(other.to_owned())),
        }
    }

    /// Before the inputs are looked at: `Some` ends the tick (not running: nothing to
    /// publish; running past the timeout: fail).
    pub fn check_running(&mut self, now: Stamp) -> Option<Decision> {
        if self.phase != Phase::Running {
            return Some(Decision::new(CommandKind::Nothing, None, ""));
        }
        let elapsed = self.run_time(now);
        if elapsed > self.timeout && !self.reached {
            return Some(self.fail(
                RunFailure::Timeout,
                format!("timeout: goal not reached within {} s", self.timeout),
            ));
        }
        None
    }

    /// The tick cannot produce a command (stale or missing joint states, failed
    /// solve, goal not yet seen): zero, and `e_failure` once such errors have lasted
    /// longer than the error timeout.
    pub fn input_error(&mut self, now: Stamp, reason: impl Into<String>) -> Decision {
        let reason = reason.into();
        self.within_since = None;
        let since = *self.error_since.get_or_insert(now);
        if secs_between(now, since) > self.error_timeout {
            return self.fail(
                RunFailure::Errors,
                format!(
                    "{reason} (for more than error_timeout = {} s)",
                    self.error_timeout
                ),
            );
        }
        Decision::new(CommandKind::Zero, None, reason)
    }

    /// Waiting for something that has its own deadline (the goal's hold timeout):
    /// zero command, the error timer untouched.
    #[must_use]
    pub fn wait(&self, reason: impl Into<String>) -> Decision {
        Decision::new(CommandKind::Zero, None, reason)
    }

    /// The goal is lost beyond its hold timeout: fail.
    pub fn goal_lost(&mut self, reason: impl Into<String>) -> Decision {
        self.fail(RunFailure::GoalLost, reason.into())
    }

    /// The controller produced a command at `now`; `within_tolerance` held for the
    /// success hold ends the run successfully (zero once, `e_success`) — with
    /// [`Self::success_at_rest`], on the first such tick that is also `settled` (braking
    /// from there ends within the tolerances, see
    /// [`crate::control::TickOutput::rest_within_tolerance`]); until then the robot keeps
    /// servoing. With `follow` the run goes on: `e_success` the first time (settled or
    /// not: the goal moves), and the command is published every tick.
    pub fn solved(&mut self, within_tolerance: bool, settled: bool, now: Stamp) -> Decision {
        self.error_since = None;
        if !within_tolerance {
            self.within_since = None;
        }
        let held = within_tolerance && {
            let since = *self.within_since.get_or_insert(now);
            secs_between(now, since) >= self.success_hold - 1e-9
        };
        if within_tolerance && !held {
            return Decision::new(CommandKind::Move, None, "");
        }
        if within_tolerance && self.follow {
            if !self.reached {
                self.reached = true;
                return Decision::new(
                    CommandKind::Move,
                    Some(EventOut::Success),
                    "goal reached; following it",
                );
            }
            return Decision::new(CommandKind::Move, None, "");
        }
        if within_tolerance && (settled || !self.at_rest) {
            self.reached = true;
            self.phase = Phase::Succeeded;
            return Decision::new(CommandKind::Zero, Some(EventOut::Success), "goal reached");
        }
        Decision::new(CommandKind::Move, None, "")
    }

    fn fail(&mut self, failure: RunFailure, reason: String) -> Decision {
        self.phase = Phase::Failed;
        self.failure = Some(failure);
        self.error_since = None;
        self.within_since = None;
        Decision::new(CommandKind::Zero, Some(EventOut::Failure), reason)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(secs: f64) -> Stamp {
        Stamp::from_secs_f64(secs).unwrap()
    }

    #[test]
    fn success_at_rest_waits_for_a_tick_whose_braking_ends_within_the_tolerances() {
        let mut s = Supervisor::new(120.0, 1.0)
            .success_hold(0.1)
            .success_at_rest(true);
        assert_eq!(s.handle_event("e_start", at(0.0)), Ok(None));
        // Within the tolerances for longer than the hold, but braking would carry the
        // robot out of them: it keeps servoing.
        for t in [0.1, 0.2, 0.3, 0.4] {
            let d = s.solved(true, false, at(t));
            assert_eq!((d.command, d.event), (CommandKind::Move, None), "{t}");
        }
        let done = s.solved(true, true, at(0.45));
        assert_eq!(done.event, Some(EventOut::Success));
        assert_eq!(s.phase(), Phase::Succeeded);
        // Without it (the original node) the error now alone counts.
        let mut s = Supervisor::new(120.0, 1.0).success_at_rest(false);
        assert_eq!(s.handle_event("e_start", at(0.0)), Ok(None));
        assert_eq!(
            s.solved(true, false, at(0.1)).event,
            Some(EventOut::Success)
        );
    }

    #[test]
    fn idle_until_started_then_success_goes_quiet() {
        let mut s = Supervisor::new(120.0, 1.0);
        assert_eq!(s.phase(), Phase::Idle);
        assert_eq!(
            s.check_running(at(1.0)).unwrap().command,
            CommandKind::Nothing
        );
        assert_eq!(s.handle_event("e_start", at(2.0)), Ok(None));
        assert!(s.check_running(at(2.1)).is_none());
        assert_eq!(s.solved(false, true, at(2.1)).command, CommandKind::Move);
        let done = s.solved(true, true, at(2.2));
        assert_eq!(done.command, CommandKind::Zero);
        assert_eq!(done.event, Some(EventOut::Success));
        assert_eq!(s.phase(), Phase::Succeeded);
        assert_eq!(
            s.check_running(at(2.3)).unwrap().command,
            CommandKind::Nothing
        );
    }

    #[test]
    fn following_says_success_once_keeps_moving_and_outlives_the_timeout() {
        let mut s = Supervisor::new(10.0, 1.0).following(true);
        s.start(at(0.0));
        assert_eq!(s.solved(false, true, at(0.1)).event, None);
        let reached = s.solved(true, true, at(0.2));
        assert_eq!(
            (reached.command, reached.event),
            (CommandKind::Move, Some(EventOut::Success))
        );
        assert_eq!(s.phase(), Phase::Running);
        assert!(s.reached());
        // Within or outside the tolerance afterwards: moving, no second e_success.
        for within in [true, false, true] {
            let d = s.solved(within, true, at(0.3));
            assert_eq!((d.command, d.event), (CommandKind::Move, None));
        }
        // The run timeout no longer applies; a lost goal and e_stop still end it.
        assert!(s.check_running(at(30.0)).is_none());
        assert_eq!(s.goal_lost("gone").event, Some(EventOut::Failure));
        assert_eq!(s.failure(), Some(RunFailure::GoalLost));
        s.start(at(40.0));
        assert!(!s.reached());
        assert_eq!(
            s.check_running(at(50.1)).unwrap().event,
            Some(EventOut::Failure)
        );
        s.start(at(60.0));
        s.solved(true, true, at(60.5));
        assert_eq!(
            s.handle_event("e_stop", at(61.0)),
            Ok(Some(EventOut::Stopped))
        );
        assert_eq!(s.phase(), Phase::Stopped);
    }

    #[test]
    fn timeout_fails_once() {
        let mut s = Supervisor::new(10.0, 1.0);
        s.start(at(100.0));
        assert!(s.check_running(at(110.0)).is_none());
        let d = s.check_running(at(110.01)).unwrap();
        assert_eq!(d.event, Some(EventOut::Failure));
        assert!(d.reason.contains("timeout"), "{}", d.reason);
        assert_eq!(s.phase(), Phase::Failed);
        assert_eq!(s.failure(), Some(RunFailure::Timeout));
        assert_eq!(s.check_running(at(111.0)).unwrap().event, None);
        s.start(at(112.0));
        assert_eq!(s.failure(), None);
    }

    #[test]
    fn error_spells_fail_only_when_longer_than_the_error_timeout() {
        let mut s = Supervisor::new(120.0, 1.0);
        s.start(at(0.0));
        assert_eq!(s.input_error(at(1.0), "stale").command, CommandKind::Zero);
        assert_eq!(s.input_error(at(1.9), "stale").event, None);
        // A good tick resets the spell.
        assert_eq!(s.solved(false, true, at(0.0)).command, CommandKind::Move);
        assert_eq!(s.input_error(at(2.5), "stale").event, None);
        assert_eq!(s.input_error(at(3.5), "stale").event, None);
        let d = s.input_error(at(3.51), "stale joints");
        assert_eq!(d.event, Some(EventOut::Failure));
        assert!(d.reason.contains("stale joints"), "{}", d.reason);
        assert_eq!(s.failure(), Some(RunFailure::Errors));
    }

    #[test]
    fn stop_from_any_phase_and_restart() {
        let mut s = Supervisor::new(120.0, 1.0);
        assert_eq!(
            s.handle_event("e_stop", at(0.0)),
            Ok(Some(EventOut::Stopped))
        );
        assert_eq!(s.phase(), Phase::Stopped);
        s.handle_event(" e_start\n", at(1.0)).unwrap();
        assert_eq!(s.phase(), Phase::Running);
        assert_eq!(s.run_started(), at(1.0));
        assert_eq!(
            s.handle_event("e_stop", at(2.0)),
            Ok(Some(EventOut::Stopped))
        );
        let e = s.handle_event("go", at(3.0)).unwrap_err();
        assert!(e.to_string().contains("'go'"));
        assert_eq!(s.phase(), Phase::Stopped);
        assert_eq!(s.goal_lost("gone").event, Some(EventOut::Failure));
        assert_eq!(s.failure(), Some(RunFailure::GoalLost));
        assert_eq!(EventOut::Stopped.to_string(), "e_stopped");
    }

    #[test]
    fn success_needs_the_error_within_the_tolerance_for_the_hold() {
        let mut s = Supervisor::new(120.0, 1.0).success_hold(0.3);
        s.start(at(0.0));
        // A dip under the tolerance shorter than the hold: still running, moving.
        for t in [1.0, 1.1, 1.2] {
            let d = s.solved(true, true, at(t));
            assert_eq!((d.command, d.event), (CommandKind::Move, None), "{t}");
        }
        assert_eq!(s.solved(false, true, at(1.25)).event, None);
        // The hold starts again at the next tick within the tolerance.
        for t in [1.3, 1.4, 1.5] {
            assert_eq!(s.solved(true, true, at(t)).event, None, "{t}");
        }
        // A failed solve also breaks it.
        let _ = s.input_error(at(1.55), "solver: max_iterations");
        assert_eq!(s.solved(true, true, at(1.6)).event, None);
        assert_eq!(s.solved(true, true, at(1.8)).event, None);
        let done = s.solved(true, true, at(1.9));
        assert_eq!(
            (done.command, done.event),
            (CommandKind::Zero, Some(EventOut::Success))
        );
        assert_eq!(s.phase(), Phase::Succeeded);
        // A new run starts without the old hold; with follow the hold applies too.
        let mut f = Supervisor::new(120.0, 1.0)
            .success_hold(0.3)
            .following(true);
        f.start(at(10.0));
        assert_eq!(f.solved(true, true, at(10.0)).event, None);
        assert_eq!(
            f.solved(true, true, at(10.3)).event,
            Some(EventOut::Success)
        );
        assert!(f.reached());
        f.start(at(20.0));
        assert_eq!(f.solved(true, true, at(20.1)).event, None);
    }
}

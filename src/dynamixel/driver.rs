//! The driver core: one [`Driver::cycle`] per control tick reads every servo, publishes
//! joint states, applies the safety rules and writes velocity commands.
//!
//! Time is passed in (`now`, a monotonic [`Duration`] since any fixed origin), so the
//! command timeout and the reopen back-off are deterministic under test. Only the
//! reply timeout of the serial exchanges is wall-clock time.
//!
//! # Velocity on protocol 1.0 servos
//! AX/MX servos with protocol 1.0 have no velocity mode. They are driven in *joint mode*
//! with the goal position at the joint limit in the direction of motion and the moving
//! speed set to |v|; zero velocity is the goal at the present position. Wheel mode
//! (both angle limits 0) was rejected: a wheel-mode servo whose host stops talking keeps
//! turning through the joint limits, and AX servos lose position feedback in their
//! 60° dead band; in joint mode the servo's own angle limits (set to the joint limits)
//! stay a hardware backstop, and the position reading stays valid. The cost is that a
//! moving speed of 0 means "full speed" in joint mode, so a speed that rounds to 0 is
//! sent as a hold (goal = present position, speed 1), never as 0.
//!
//! # Safety
//! * a joint whose last command is older than `command_timeout` (or that never got one)
//!   is commanded 0;
//! * a joint at or beyond a position limit is not driven further out (back inside is
//!   allowed);
//! * commands are clamped to the joint's velocity limit;
//! * a communication fault (no reply, bad checksum/CRC, wrong id, truncated or malformed
//!   reply, servo rejection) or a hardware error (overload, overheating, input voltage,
//!   encoder, electrical shock) is retried `max_retries` times; if it persists the driver
//!   sends velocity 0 to every servo it can reach and enters [`DriverState::Faulted`]
//!   naming the joint and servo id. It stays there (still sending 0 every cycle) until
//!   [`Driver::reset`]. Torque stays on so the arm holds its pose against gravity;
//! * when the port fails (unplugged adapter) the driver enters
//!   [`DriverState::PortLost`] and tries to reopen it with exponential back-off, then
//!   sets the servos up again; commands given before the loss are dropped.
//!
//! What the driver cannot do: while the host is gone (port lost, process dead), a
//! protocol 2.0 servo keeps its last goal velocity and a protocol 1.0 servo keeps moving
//! towards its goal, the joint limit in the direction of motion. The X series' bus
//! watchdog (control-table address 98) could stop those; it is not used yet.

use super::bus::{ServoBus, Status};
use super::config::{DriverConfig, JointConfig};
use super::error::BusError;
use super::models::HardwareFaults;
use super::packet::Protocol;
use std::time::Duration;

/// Joint states in table order (for `/joint_states`): rad, rad/s, N·m.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointStates {
    /// Joint names.
    pub names: Vec<String>,
    /// Joint positions, rad.
    pub position: Vec<f64>,
    /// Joint velocities, rad/s.
    pub velocity: Vec<f64>,
    /// Joint efforts, N·m (from load or current; approximate).
    pub effort: Vec<f64>,
    /// `now` of the cycle that read them; `None` before the first successful read.
    pub stamp: Option<Duration>,
}

/// Why the driver stopped the arm.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Fault {
    /// A servo reported hardware error bits on every attempt.
    #[error("joint {joint} (servo {id}): hardware error: {faults} (after {attempts} attempts)")]
    Hardware {
        /// Joint name.
        joint: String,
        /// Servo id.
        id: u8,
        /// The fault bits.
        faults: HardwareFaults,
        /// Attempts made.
        attempts: u32,
    },
    /// An exchange with a servo failed on every attempt.
    #[error("joint {joint} (servo {id}): {error} (after {attempts} attempts)")]
    Communication {
        /// Joint name.
        joint: String,
        /// Servo id.
        id: u8,
        /// The last error, in words.
        error: String,
        /// Attempts made.
        attempts: u32,
    },
    /// The servo does not match the joint table.
    #[error("joint {joint} (servo {id}): {reason}")]
    Setup {
        /// Joint name.
        joint: String,
        /// Servo id.
        id: u8,
        /// What does not match.
        reason: String,
    },
}

/// The driver's state.
#[derive(Debug, Clone, PartialEq)]
pub enum DriverState {
    /// The port is to be opened and the servos set up at the next cycle.
    Connecting,
    /// Reading and commanding the servos.
    Running,
    /// The port failed; reopening is attempted at `retry_at`.
    PortLost {
        /// The port error, in words.
        error: String,
        /// `now` of the next reopen attempt.
        retry_at: Duration,
    },
    /// The arm was stopped for the [`Fault`] held; see [`Driver::reset`].
    Faulted(Fault),
}

impl std::fmt::Display for DriverState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Connecting => f.write_str("connecting"),
            Self::Running => f.write_str("running"),
            Self::PortLost { error, retry_at } => {
                write!(
                    f,
                    "port lost ({error}); next reopen attempt at {retry_at:?}"
                )
            }
            Self::Faulted(fault) => write!(f, "faulted: {fault}"),
        }
    }
}

/// Something worth logging that happened during a cycle.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum DriverEvent {
    /// The joint's command went stale and it was stopped.
    CommandTimedOut {
        /// Joint name.
        joint: String,
    },
    /// The joint reached a position limit and was stopped in that direction.
    LimitStop {
        /// Joint name.
        joint: String,
        /// Joint position, rad.
        position: f64,
        /// The limit reached, rad.
        limit: f64,
    },
    /// An exchange failed and was retried.
    Retried {
        /// Joint name.
        joint: String,
        /// Servo id.
        id: u8,
        /// The error, in words.
        error: String,
    },
    /// The port failed.
    PortLost {
        /// The error, in words.
        error: String,
    },
    /// Reopening the port failed; next attempt after `retry_in`.
    ReopenFailed {
        /// The error, in words.
        error: String,
        /// Delay until the next attempt.
        retry_in: Duration,
    },
    /// The port was opened and all servos set up.
    Connected,
    /// The driver faulted.
    Faulted(Fault),
}

/// Outcome of one cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleReport {
    /// State after the cycle.
    pub state: DriverState,
    /// What happened.
    pub events: Vec<DriverEvent>,
    /// Joint velocities sent this cycle (rad/s, table order); `None` if nothing was sent.
    pub commanded: Option<Vec<f64>>,
}

/// A rejected velocity command.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CommandError {
    /// No joint of that name in the table.
    #[error("unknown joint {0:?}")]
    UnknownJoint(String),
    /// Joint index out of range.
    #[error("joint index {index} out of range ({count} joints)")]
    BadIndex {
        /// Index given.
        index: usize,
        /// Joints in the table.
        count: usize,
    },
    /// NaN or infinite velocity (the joint's command is cleared: it stops).
    #[error("joint {joint}: velocity {value} is not finite")]
    NotFinite {
        /// Joint name.
        joint: String,
        /// Value given.
        value: f64,
    },
}

enum Stop {
    PortLost(BusError),
    Fault(Fault),
}

/// The servo velocity driver (see the module docs).
///
/// ```
/// use std::time::Duration;
/// use whole_body_servo::dynamixel::{Driver, DriverConfig, DriverState, EmulatedBus};
///
/// let dir = tempfile::tempdir().unwrap();
/// let link = dir.path().join("ttyDXL");
/// let yaml = format!(
///     "port: {}\nbaud_rate: 1000000\njoints:\n  - {{ name: left_arm_joint0, id: 1, \
///      model: MX-64, position_limits: [-2.5509, 2.5585], velocity_limit: 1.0 }}\n",
///     link.display()
/// );
/// let config = DriverConfig::from_yaml_str(&yaml).unwrap();
/// let emulator = EmulatedBus::for_config(&config, &link).unwrap();
/// let mut driver = Driver::new(config);
///
/// let now = Duration::from_millis(20);
/// emulator.set_time(now);
/// driver.set_velocity("left_arm_joint0", 0.3, now).unwrap();
/// let report = driver.cycle(now);
/// assert_eq!(report.state, DriverState::Running);
/// assert_eq!(report.commanded, Some(vec![0.3]));
/// assert_eq!(driver.joint_states().names, ["left_arm_joint0"]);
///
/// // A NaN command is refused and stops the joint.
/// assert!(driver.set_velocity("left_arm_joint0", f64::NAN, now).is_err());
/// assert_eq!(driver.cycle(now).commanded, Some(vec![0.0]));
/// ```
#[derive(Debug)]
pub struct Driver {
    config: DriverConfig,
    bus: Option<ServoBus>,
    state: DriverState,
    commands: Vec<Option<(f64, Duration)>>,
    timed_out: Vec<bool>,
    limit_stopped: Vec<bool>,
    /// Last present position tick per servo (protocol 1.0 hold goal).
    ticks: Vec<Option<i32>>,
    states: JointStates,
    backoff: Duration,
}

impl Driver {
    /// A driver for `config`; the port is opened at the first [`Driver::cycle`].
    pub fn new(config: DriverConfig) -> Self {
        let n = config.joints.len();
        let states = JointStates {
            names: config.joints.iter().map(|j| j.name.clone()).collect(),
            position: vec![0.0; n],
            velocity: vec![0.0; n],
            effort: vec![0.0; n],
            stamp: None,
        };
        let backoff = config.reopen_backoff_initial;
        Self {
            config,
            bus: None,
            state: DriverState::Connecting,
            commands: vec![None; n],
            timed_out: vec![false; n],
            limit_stopped: vec![false; n],
            ticks: vec![None; n],
            states,
            backoff,
        }
    }

    /// The joint table.
    pub fn config(&self) -> &DriverConfig {
        &self.config
    }

    /// The current state.
    pub fn state(&self) -> &DriverState {
        &self.state
    }

    /// Joint states of the last successful read.
    pub fn joint_states(&self) -> &JointStates {
        &self.states
    }

    /// Command joint `name` to `velocity` rad/s, stamped `now`.
    pub fn set_velocity(
        &mut self,
        name: &str,
        velocity: f64,
        now: Duration,
    ) -> Result<(), CommandError> {
        let index = self
            .config
            .joint_index(name)
            .ok_or_else(|| CommandError::UnknownJoint(name.to_string()))?;
        self.set_velocity_at(index, velocity, now)
    }

    /// Command joint number `index` (table order) to `velocity` rad/s, stamped `now`.
    /// A non-finite velocity is refused and clears the joint's command (it stops).
    pub fn set_velocity_at(
        &mut self,
        index: usize,
        velocity: f64,
        now: Duration,
    ) -> Result<(), CommandError> {
        let count = self.commands.len();
        let slot = self
            .commands
            .get_mut(index)
            .ok_or(CommandError::BadIndex { index, count })?;
        if !velocity.is_finite() {
            *slot = None;
            return Err(CommandError::NotFinite {
                joint: self.config.joints[index].name.clone(),
                value: velocity,
            });
        }
        *slot = Some((velocity, now));
        Ok(())
    }

    /// Drop every command: all joints are commanded 0 from the next cycle on.
    pub fn clear_commands(&mut self) {
        self.commands.fill(None);
    }

    /// Leave [`DriverState::Faulted`]: the servos are set up again at the next cycle.
    /// Commands are cleared.
    pub fn reset(&mut self) {
        if matches!(self.state, DriverState::Faulted(_)) {
            self.clear_commands();
            self.state = DriverState::Connecting;
        }
    }

    /// Send velocity 0 to every reachable servo now (for shutdown) and clear commands.
    pub fn stop_all(&mut self) {
        self.clear_commands();
        self.send_zero();
    }

    /// Run one cycle at time `now`.
    pub fn cycle(&mut self, now: Duration) -> CycleReport {
        let mut events = Vec::new();
        let commanded = self.cycle_inner(now, &mut events);
        CycleReport {
            state: self.state.clone(),
            events,
            commanded,
        }
    }

    fn cycle_inner(&mut self, now: Duration, events: &mut Vec<DriverEvent>) -> Option<Vec<f64>> {
        match &self.state {
            DriverState::Faulted(_) => {
                self.send_zero();
                return None;
            }
            DriverState::PortLost { retry_at, .. } if now < *retry_at => return None,
            DriverState::Running => {}
            DriverState::Connecting | DriverState::PortLost { .. } => {
                if let Err(stop) = self.connect(events) {
                    self.handle_stop(stop, now, events);
                    return None;
                }
                self.state = DriverState::Running;
                events.push(DriverEvent::Connected);
            }
        }
        let result = self
            .read_all(now, events)
            .and_then(|()| self.write_commands(now, events));
        match result {
            Ok(sent) => Some(sent),
            Err(stop) => {
                self.handle_stop(stop, now, events);
                None
            }
        }
    }

    fn handle_stop(&mut self, stop: Stop, now: Duration, events: &mut Vec<DriverEvent>) {
        match stop {
            Stop::PortLost(error) => {
                let error = error.to_string();
                let opening = self.bus.is_none();
                self.bus = None;
                self.commands.fill(None);
                let retry_in = self.backoff;
                self.backoff = (self.backoff * 2).min(self.config.reopen_backoff_max);
                if opening && matches!(self.state, DriverState::PortLost { .. }) {
                    events.push(DriverEvent::ReopenFailed {
                        error: error.clone(),
                        retry_in,
                    });
                } else {
                    events.push(DriverEvent::PortLost {
                        error: error.clone(),
                    });
                }
                self.state = DriverState::PortLost {
                    error,
                    retry_at: now + retry_in,
                };
            }
            Stop::Fault(fault) => {
                self.send_zero();
                events.push(DriverEvent::Faulted(fault.clone()));
                self.state = DriverState::Faulted(fault);
            }
        }
    }

    /// Run `op` on the bus for joint `i`, retrying up to `max_retries` times.
    fn retry<T>(
        &mut self,
        i: usize,
        events: &mut Vec<DriverEvent>,
        mut op: impl FnMut(&mut ServoBus, &JointConfig) -> Result<T, BusError>,
    ) -> Result<T, Stop> {
        let joint = &self.config.joints[i];
        let Some(bus) = self.bus.as_mut() else {
            return Err(Stop::PortLost(BusError::InvalidRequest {
                reason: "port not open".into(),
            }));
        };
        let mut attempts = 0;
        loop {
            attempts += 1;
            match op(bus, joint) {
                Ok(v) => return Ok(v),
                Err(e) if e.is_port_lost() => return Err(Stop::PortLost(e)),
                Err(e) => {
                    if attempts > self.config.max_retries {
                        return Err(Stop::Fault(Fault::Communication {
                            joint: joint.name.clone(),
                            id: joint.id,
                            error: e.to_string(),
                            attempts,
                        }));
                    }
                    events.push(DriverEvent::Retried {
                        joint: joint.name.clone(),
                        id: joint.id,
                        error: e.to_string(),
                    });
                }
            }
        }
    }

    /// Open the port (if needed) and set every servo up for velocity control.
    fn connect(&mut self, events: &mut Vec<DriverEvent>) -> Result<(), Stop> {
        if self.bus.is_none() {
            let bus = ServoBus::open(
                &self.config.port,
                self.config.baud_rate,
                self.config.reply_timeout,
            )
            .map_err(Stop::PortLost)?;
            self.bus = Some(bus);
        }
        self.ticks.fill(None);
        self.timed_out.fill(false);
        self.limit_stopped.fill(false);
        for i in 0..self.config.joints.len() {
            self.setup_servo(i, events)?;
        }
        self.backoff = self.config.reopen_backoff_initial;
        Ok(())
    }

    fn setup_servo(&mut self, i: usize, events: &mut Vec<DriverEvent>) -> Result<(), Stop> {
        let joint = self.config.joints[i].clone();
        let spec = joint.model.spec();
        let table = spec.table;
        let p = joint.protocol;
        self.retry(i, events, |bus, j| bus.ping(p, j.id))?;
        let status = self.retry(i, events, |bus, j| bus.read(p, j.id, table.model_number, 2))?;
        let number = u16::from_le_bytes([status.data[0], status.data[1]]);
        if number != spec.model_number {
            let found = super::models::ServoModel::from_number(p, number)
                .map_or_else(|| "an unknown model".to_string(), |m| m.to_string());
            return Err(Stop::Fault(Fault::Setup {
                joint: joint.name,
                id: joint.id,
                reason: format!(
                    "reports model number {number} ({found}), the joint table says {}",
                    joint.model
                ),
            }));
        }
        match p {
            Protocol::V1 => {
                let (a, b) = (
                    joint.servo_angle(joint.position_limits.0),
                    joint.servo_angle(joint.position_limits.1),
                );
                let clamp = |t: i32| t.clamp(spec.tick_range.0, spec.tick_range.1) as u16;
                let cw = clamp(spec.rad_to_ticks(a.min(b)));
                let ccw = clamp(spec.rad_to_ticks(a.max(b)));
                let mut wanted = cw.to_le_bytes().to_vec();
                wanted.extend_from_slice(&ccw.to_le_bytes());
                let current = self.retry(i, events, |bus, j| bus.read(p, j.id, table.mode, 4))?;
                if current.data != wanted {
                    self.retry(i, events, |bus, j| bus.write(p, j.id, table.mode, &wanted))?;
                }
                // Hold where it is before torque comes on.
                let present =
                    self.retry(i, events, |bus, j| bus.read(p, j.id, table.present, 2))?;
                let tick = u16::from_le_bytes([present.data[0], present.data[1]]);
                let mut hold = tick.to_le_bytes().to_vec();
                hold.extend_from_slice(&1u16.to_le_bytes());
                self.retry(i, events, |bus, j| bus.write(p, j.id, table.goal, &hold))?;
                self.ticks[i] = Some(i32::from(tick));
            }
            Protocol::V2 => {
                let mode = self.retry(i, events, |bus, j| bus.read(p, j.id, table.mode, 1))?;
                if mode.data[0] != 1 {
                    self.retry(i, events, |bus, j| {
                        bus.write(p, j.id, table.torque_enable, &[0])
                    })?;
                    self.retry(i, events, |bus, j| bus.write(p, j.id, table.mode, &[1]))?;
                }
                self.retry(i, events, |bus, j| bus.write(p, j.id, table.goal, &[0; 4]))?;
            }
        }
        self.retry(i, events, |bus, j| {
            bus.write(p, j.id, table.torque_enable, &[1])
        })?;
        Ok(())
    }

    /// Read one servo's present block and its hardware faults.
    fn read_one(
        bus: &mut ServoBus,
        joint: &JointConfig,
    ) -> Result<(Status, HardwareFaults), BusError> {
        let table = joint.model.spec().table;
        let status = bus.read(joint.protocol, joint.id, table.present, table.present_len)?;
        let faults = Self::faults_of(bus, joint, &status)?;
        Ok((status, faults))
    }

    fn faults_of(
        bus: &mut ServoBus,
        joint: &JointConfig,
        status: &Status,
    ) -> Result<HardwareFaults, BusError> {
        Ok(match joint.protocol {
            Protocol::V1 => HardwareFaults::from_v1_error(status.error),
            Protocol::V2 if status.error & 0x80 != 0 => {
                let table = joint.model.spec().table;
                let reg = bus.read(Protocol::V2, joint.id, table.hardware_error, 1)?;
                HardwareFaults::from_v2_register(reg.data[0])
            }
            Protocol::V2 => HardwareFaults::default(),
        })
    }

    fn read_all(&mut self, now: Duration, events: &mut Vec<DriverEvent>) -> Result<(), Stop> {
        let n = self.config.joints.len();
        let mut first: Vec<Option<Result<(Status, HardwareFaults), BusError>>> = Vec::new();
        first.resize_with(n, || None);
        // Protocol 2.0: one sync read per present-block layout (all X series share one).
        let mut groups: Vec<((u16, u16), Vec<usize>)> = Vec::new();
        for (i, joint) in self.config.joints.iter().enumerate() {
            if joint.protocol != Protocol::V2 {
                continue;
            }
            let table = joint.model.spec().table;
            let key = (table.present, table.present_len);
            match groups.iter_mut().find(|(k, _)| *k == key) {
                Some((_, members)) => members.push(i),
                None => groups.push((key, vec![i])),
            }
        }
        for ((address, len), members) in groups {
            let ids: Vec<u8> = members.iter().map(|&i| self.config.joints[i].id).collect();
            let bus = self.bus.as_mut().ok_or_else(not_open)?;
            let results = bus.sync_read(&ids, address, len).map_err(Stop::PortLost)?;
            for (&i, result) in members.iter().zip(results) {
                let joint = &self.config.joints[i];
                let result = match result {
                    Ok(status) => Self::faults_of(bus, joint, &status).map(|f| (status, f)),
                    Err(e) => Err(e),
                };
                first[i] = Some(result);
            }
        }
        for (i, slot) in first.into_iter().enumerate() {
            let (status, _) = self.read_checked(i, slot, events)?;
            let joint = &self.config.joints[i];
            let spec = joint.model.spec();
            let Some((angle, velocity, effort)) = spec.decode_present(&status.data) else {
                return Err(Stop::Fault(Fault::Communication {
                    joint: joint.name.clone(),
                    id: joint.id,
                    error: "present block too short".into(),
                    attempts: 1,
                }));
            };
            if joint.protocol == Protocol::V1 {
                self.ticks[i] = Some(i32::from(u16::from_le_bytes([
                    status.data[0],
                    status.data[1],
                ])));
            }
            self.states.position[i] = joint.joint_position(angle);
            self.states.velocity[i] = joint.direction * velocity;
            self.states.effort[i] = joint.direction * effort;
        }
        self.states.stamp = Some(now);
        Ok(())
    }

    /// Retry the read of servo `i` until it succeeds without hardware faults.
    fn read_checked(
        &mut self,
        i: usize,
        first: Option<Result<(Status, HardwareFaults), BusError>>,
        events: &mut Vec<DriverEvent>,
    ) -> Result<(Status, HardwareFaults), Stop> {
        let joint = self.config.joints[i].clone();
        let mut result = first;
        let mut attempts = 0;
        loop {
            let outcome = match result.take() {
                Some(r) => r,
                None => {
                    let bus = self.bus.as_mut().ok_or_else(not_open)?;
                    Self::read_one(bus, &joint)
                }
            };
            attempts += 1;
            let failure = match outcome {
                Ok((status, faults)) if faults.is_empty() => return Ok((status, faults)),
                Ok((_, faults)) => Fault::Hardware {
                    joint: joint.name.clone(),
                    id: joint.id,
                    faults,
                    attempts,
                },
                Err(e) if e.is_port_lost() => return Err(Stop::PortLost(e)),
                Err(e) => Fault::Communication {
                    joint: joint.name.clone(),
                    id: joint.id,
                    error: e.to_string(),
                    attempts,
                },
            };
            if attempts > self.config.max_retries {
                return Err(Stop::Fault(failure));
            }
            events.push(DriverEvent::Retried {
                joint: joint.name.clone(),
                id: joint.id,
                error: failure.to_string(),
            });
        }
    }

    /// The safe joint velocity (rad/s) for joint `i` at `now`.
    fn safe_velocity(&mut self, i: usize, now: Duration, events: &mut Vec<DriverEvent>) -> f64 {
        let joint = &self.config.joints[i];
        let v = match self.commands[i] {
            Some((v, stamp)) if now.saturating_sub(stamp) <= self.config.command_timeout => {
                self.timed_out[i] = false;
                v
            }
            Some(_) => {
                if !self.timed_out[i] {
                    self.timed_out[i] = true;
                    events.push(DriverEvent::CommandTimedOut {
                        joint: joint.name.clone(),
                    });
                }
                0.0
            }
            None => 0.0,
        };
        let v = v.clamp(-joint.velocity_limit, joint.velocity_limit);
        let q = self.states.position[i];
        let (lower, upper) = joint.position_limits;
        let blocked = if q >= upper && v > 0.0 {
            Some(upper)
        } else if q <= lower && v < 0.0 {
            Some(lower)
        } else {
            None
        };
        match blocked {
            Some(limit) => {
                if !self.limit_stopped[i] {
                    self.limit_stopped[i] = true;
                    events.push(DriverEvent::LimitStop {
                        joint: joint.name.clone(),
                        position: q,
                        limit,
                    });
                }
                0.0
            }
            None => {
                self.limit_stopped[i] = false;
                v
            }
        }
    }

    /// Encode joint `i`'s velocity `v` (rad/s) as the bytes of its goal registers.
    /// Returns `None` for a protocol 1.0 servo whose position is unknown.
    fn goal_bytes(&self, i: usize, v: f64) -> Option<Vec<u8>> {
        let joint = &self.config.joints[i];
        let spec = joint.model.spec();
        let units = spec.rad_s_to_units(joint.direction * v);
        match joint.protocol {
            Protocol::V2 => Some(units.to_le_bytes().to_vec()),
            Protocol::V1 => {
                let (goal, speed) = if units == 0 {
                    (self.ticks[i]?, 1)
                } else {
                    let (a, b) = (
                        joint.servo_angle(joint.position_limits.0),
                        joint.servo_angle(joint.position_limits.1),
                    );
                    let target = if units > 0 { a.max(b) } else { a.min(b) };
                    (spec.rad_to_ticks(target), units.abs())
                };
                let goal = goal.clamp(spec.tick_range.0, spec.tick_range.1) as u16;
                let mut bytes = goal.to_le_bytes().to_vec();
                bytes.extend_from_slice(&(speed as u16).to_le_bytes());
                Some(bytes)
            }
        }
    }

    /// Sync-write velocities `v` (rad/s per joint) to every servo, one packet per protocol.
    fn write_velocities(&mut self, v: &[f64]) -> Result<(), BusError> {
        for protocol in [Protocol::V1, Protocol::V2] {
            let mut entries = Vec::new();
            let mut address = None;
            for (i, joint) in self.config.joints.iter().enumerate() {
                if joint.protocol != protocol {
                    continue;
                }
                if let Some(bytes) = self.goal_bytes(i, v[i]) {
                    address = Some(joint.model.spec().table.goal);
                    entries.push((joint.id, bytes));
                }
            }
            let Some(address) = address else { continue };
            let len = entries[0].1.len() as u16;
            let bus = self.bus.as_mut().ok_or(BusError::InvalidRequest {
                reason: "port not open".into(),
            })?;
            bus.sync_write(protocol, address, len, &entries)?;
        }
        Ok(())
    }

    fn write_commands(
        &mut self,
        now: Duration,
        events: &mut Vec<DriverEvent>,
    ) -> Result<Vec<f64>, Stop> {
        let v: Vec<f64> = (0..self.config.joints.len())
            .map(|i| self.safe_velocity(i, now, events))
            .collect();
        self.write_velocities(&v).map_err(Stop::PortLost)?;
        Ok(v)
    }

    /// Best effort: velocity 0 to every servo (errors ignored; the port may be gone).
    fn send_zero(&mut self) {
        if self.bus.is_some() {
            let zeros = vec![0.0; self.config.joints.len()];
            let _ = self.write_velocities(&zeros);
        }
    }
}

fn not_open() -> Stop {
    Stop::PortLost(BusError::InvalidRequest {
        reason: "port not open".into(),
    })
}

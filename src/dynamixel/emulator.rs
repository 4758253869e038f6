//! An emulated Dynamixel bus behind a pseudo-terminal, for tests and demos.
//!
//! Virtual servos keep a real control table and answer the real byte protocol (1.0 and
//! 2.0 on the same line) on the master side of a pty; the driver opens the slave side by
//! path (a symlink the emulator keeps pointing at the current pty, like a udev
//! `/dev/serial/by-id` link), so everything from `termios` up is the real code path.
//!
//! Motion: commanded velocities are integrated into positions lazily, when a request
//! that reports state (ping, read, sync read) is processed, up to the emulator's clock.
//! The clock is either set by the test ([`EmulatedBus::set_time`], deterministic: a
//! velocity written in cycle k acts over `[t_k, t_k+1]` whatever the thread timing) or
//! the wall clock ([`EmulatedBus::use_wall_clock`]).
//!
//! Faults ([`ServoFaults`]) are injected per servo: silence, corrupt checksum/CRC,
//! hardware error bits, slow replies, wrong id, truncated replies, garbage before a reply.

use super::models::{HardwareFaults, ModelSpec, ServoModel};
use super::packet::{BROADCAST_ID, Decoded, Frame, Protocol, decode, encode, instruction};
use serialport::{SerialPort, TTYPort};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// A virtual servo to put on the bus.
#[derive(Debug, Clone, PartialEq)]
pub struct EmulatedServo {
    /// Servo id.
    pub id: u8,
    /// Model (sets protocol, control table and units).
    pub model: ServoModel,
    /// Initial servo angle, rad from the centre tick.
    pub position: f64,
}

/// Faults to inject into one servo's replies.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ServoFaults {
    /// Never reply.
    pub silent: bool,
    /// Flip the checksum/CRC of every reply.
    pub corrupt_checksum: bool,
    /// Hardware fault bits ([`HardwareFaults`] layout) to report; a servo with any set
    /// turns its torque off, as the real ones do.
    pub hardware: u8,
    /// Wait this long before replying.
    pub reply_delay: Duration,
    /// Reply with this id instead of the servo's.
    pub reply_as_id: Option<u8>,
    /// Send only the first half of every reply.
    pub truncate: bool,
    /// Send garbage bytes before every reply.
    pub garbage_before: bool,
    /// Apply the reply faults above (not `hardware`) only to the next this many
    /// replies, then answer normally; `None`: to every reply.
    pub only_next: Option<u32>,
}

/// What a test can observe of a virtual servo.
#[derive(Debug, Clone, PartialEq)]
pub struct ServoSnapshot {
    /// Servo angle, rad from centre.
    pub position: f64,
    /// Velocity the servo is commanded to move at now, rad/s (0 if torque is off, or
    /// in joint mode at its goal).
    pub commanded_velocity: f64,
    /// Torque enable register.
    pub torque_enabled: bool,
    /// Instructions addressed to this servo (broadcasts with its entry included).
    pub requests: u64,
    /// Of those, sync reads.
    pub sync_reads: u64,
}

#[derive(Debug)]
struct ServoState {
    id: u8,
    spec: ModelSpec,
    table: [u8; 256],
    position: f64,
    faults: ServoFaults,
    requests: u64,
    sync_reads: u64,
}

#[derive(Debug)]
struct Shared {
    servos: Vec<ServoState>,
    manual_time: Duration,
    wall_start: Option<Instant>,
    integrated_to: Duration,
    /// Settle requests made by [`EmulatedBus::settle`] and the last one the worker
    /// answered (after finding the line empty).
    settle_requested: u64,
    settle_acked: u64,
}

struct Worker {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    _slave: TTYPort,
}

/// The emulated bus (see the module docs). Stops its thread and removes its link on drop.
pub struct EmulatedBus {
    shared: Arc<Mutex<Shared>>,
    link: PathBuf,
    worker: Option<Worker>,
}

impl std::fmt::Debug for EmulatedBus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EmulatedBus")
            .field("link", &self.link)
            .field("connected", &self.worker.is_some())
            .finish()
    }
}

fn rad_per_unit(spec: &ModelSpec) -> f64 {
    spec.rad_per_s_per_unit
}

impl ServoState {
    fn new(servo: &EmulatedServo) -> Self {
        let spec = servo.model.spec();
        let mut table = [0u8; 256];
        table[0..2].copy_from_slice(&spec.model_number.to_le_bytes());
        table[2] = 40; // firmware version
        match spec.protocol {
            Protocol::V1 => {
                table[3] = servo.id;
                table[6..8].copy_from_slice(&(spec.tick_range.0 as u16).to_le_bytes());
                table[8..10].copy_from_slice(&(spec.tick_range.1 as u16).to_le_bytes());
                let tick = spec.rad_to_ticks(servo.position) as u16;
                table[30..32].copy_from_slice(&tick.to_le_bytes());
            }
            Protocol::V2 => {
                table[7] = servo.id;
                table[11] = 3; // position control mode (factory default)
                table[44..48].copy_from_slice(&spec.max_velocity_units.to_le_bytes());
            }
        }
        Self {
            id: servo.id,
            spec,
            table,
            position: servo.position,
            faults: ServoFaults::default(),
            requests: 0,
            sync_reads: 0,
        }
    }

    fn u16_at(&self, a: usize) -> u16 {
        u16::from_le_bytes([self.table[a], self.table[a + 1]])
    }

    fn i32_at(&self, a: usize) -> i32 {
        i32::from_le_bytes([
            self.table[a],
            self.table[a + 1],
            self.table[a + 2],
            self.table[a + 3],
        ])
    }

    fn torque(&self) -> bool {
        self.table[self.spec.table.torque_enable as usize] != 0 && self.faults.hardware == 0
    }

    /// Velocity (rad/s) the registers command now, and the joint-mode target if any.
    fn command(&self) -> (f64, Option<f64>) {
        if !self.torque() {
            return (0.0, None);
        }
        let s = &self.spec;
        match s.protocol {
            Protocol::V1 => {
                let (cw, ccw) = (self.u16_at(6), self.u16_at(8));
                let speed = self.u16_at(32);
                if cw == 0 && ccw == 0 {
                    let magnitude = f64::from(speed & 0x3FF) * rad_per_unit(s);
                    let v = if speed & 0x400 != 0 {
                        -magnitude
                    } else {
                        magnitude
                    };
                    (v, None)
                } else {
                    let units = if speed & 0x3FF == 0 {
                        1023
                    } else {
                        speed & 0x3FF
                    };
                    let goal = i32::from(self.u16_at(30)).clamp(i32::from(cw), i32::from(ccw));
                    let target = s.ticks_to_rad(goal);
                    let magnitude = f64::from(units) * rad_per_unit(s);
                    let gap = target - self.position;
                    if gap.abs() < 0.5 / s.ticks_per_rad {
                        (0.0, Some(target))
                    } else {
                        (magnitude.copysign(gap), Some(target))
                    }
                }
            }
            Protocol::V2 => {
                if self.table[11] != 1 {
                    return (0.0, None);
                }
                let limit = self.i32_at(44);
                let units = self.i32_at(104).clamp(-limit, limit);
                (f64::from(units) * rad_per_unit(s), None)
            }
        }
    }

    fn integrate(&mut self, dt: f64) {
        let (v, target) = self.command();
        let next = self.position + v * dt;
        self.position = match target {
            Some(t) if (t - self.position) * (t - next) <= 0.0 => t,
            _ => next,
        };
    }

    /// Refresh the present registers from the physical state.
    fn refresh(&mut self) {
        let s = self.spec;
        let (v, _) = self.command();
        let units = (v / rad_per_unit(&s)).round() as i32;
        match s.protocol {
            Protocol::V1 => {
                let tick = s
                    .rad_to_ticks(self.position)
                    .clamp(s.tick_range.0, s.tick_range.1);
                self.table[36..38].copy_from_slice(&(tick as u16).to_le_bytes());
                let speed =
                    (units.unsigned_abs().min(1023) as u16) | if units < 0 { 0x400 } else { 0 };
                self.table[38..40].copy_from_slice(&speed.to_le_bytes());
                self.table[40..42].copy_from_slice(&0u16.to_le_bytes());
                self.table[24] = u8::from(self.table[24] != 0 && self.faults.hardware == 0);
            }
            Protocol::V2 => {
                let tick = s.rad_to_ticks(self.position);
                self.table[126..128].copy_from_slice(&0i16.to_le_bytes());
                self.table[128..132].copy_from_slice(&units.to_le_bytes());
                self.table[132..136].copy_from_slice(&tick.to_le_bytes());
                self.table[70] = self.faults.hardware & 0x3D;
                if self.faults.hardware != 0 {
                    self.table[64] = 0;
                }
            }
        }
    }

    /// Error byte (1.0) or error field (2.0) for a status packet, plus an error number.
    fn error_byte(&self, error_number: u8) -> u8 {
        match self.spec.protocol {
            Protocol::V1 => HardwareFaults::from_v1_error(self.faults.hardware).0 | error_number,
            Protocol::V2 => {
                let alert = if self.faults.hardware != 0 { 0x80 } else { 0 };
                alert | error_number
            }
        }
    }

    /// Whether the reply faults apply to this reply (counts down `only_next`).
    fn faulty_reply(&mut self) -> bool {
        match &mut self.faults.only_next {
            None => true,
            Some(0) => false,
            Some(n) => {
                *n -= 1;
                true
            }
        }
    }

    /// A status packet with the injected faults: (bytes, delay, silent).
    fn status(&mut self, error_number: u8, data: &[u8]) -> (Vec<u8>, Duration, bool) {
        if !self.faulty_reply() {
            return (
                self.status_bytes(error_number, data, false),
                Duration::ZERO,
                false,
            );
        }
        (
            self.status_bytes(error_number, data, true),
            self.faults.reply_delay,
            self.faults.silent,
        )
    }

    fn status_bytes(&self, error_number: u8, data: &[u8], faulty: bool) -> Vec<u8> {
        let (code, params) = match self.spec.protocol {
            Protocol::V1 => (self.error_byte(error_number), data.to_vec()),
            Protocol::V2 => {
                let mut p = vec![self.error_byte(error_number)];
                p.extend_from_slice(data);
                (instruction::STATUS, p)
            }
        };
        let id = match self.faults.reply_as_id {
            Some(other) if faulty => other,
            _ => self.id,
        };
        let mut bytes = encode(self.spec.protocol, id, code, &params).unwrap_or_default();
        if !faulty {
            return bytes;
        }
        if self.faults.corrupt_checksum {
            if let Some(last) = bytes.last_mut() {
                *last ^= 0x5A;
            }
        }
        if self.faults.truncate {
            bytes.truncate(bytes.len() / 2);
        }
        if self.faults.garbage_before {
            let mut g = vec![0x00, 0x13, 0xFF, 0x37, 0xFF];
            g.extend_from_slice(&bytes);
            bytes = g;
        }
        bytes
    }

    fn read(&mut self, address: usize, len: usize) -> (Vec<u8>, Duration, bool) {
        self.refresh();
        if address + len > self.table.len() {
            let number = match self.spec.protocol {
                Protocol::V1 => 0x08, // range error bit
                Protocol::V2 => 0x07, // access error
            };
            return self.status(number, &[]);
        }
        let data = self.table[address..address + len].to_vec();
        self.status(0, &data)
    }

    /// Apply a write; returns the error number (0 = accepted).
    fn write(&mut self, address: usize, data: &[u8]) -> u8 {
        if address + data.len() > self.table.len() {
            return match self.spec.protocol {
                Protocol::V1 => 0x08,
                Protocol::V2 => 0x07,
            };
        }
        if self.spec.protocol == Protocol::V2 {
            let eeprom = address < 64;
            if eeprom && self.table[64] != 0 {
                return 0x07; // access error: EEPROM is locked while torque is on
            }
            if address <= 11 && 11 < address + data.len() {
                let mode = data[11 - address];
                if ![0, 1, 3, 4, 5, 16].contains(&mode) {
                    return 0x04; // data range error
                }
            }
        }
        self.table[address..address + data.len()].copy_from_slice(data);
        0
    }
}

impl Shared {
    fn now(&self) -> Duration {
        match self.wall_start {
            Some(start) => start.elapsed(),
            None => self.manual_time,
        }
    }

    fn advance(&mut self) {
        let now = self.now();
        if now > self.integrated_to {
            let dt = (now - self.integrated_to).as_secs_f64();
            for s in &mut self.servos {
                s.integrate(dt);
            }
            self.integrated_to = now;
        }
    }

    /// Handle one instruction frame; returns the replies (bytes, delay) in bus order.
    fn handle(&mut self, frame: &Frame) -> Vec<(Vec<u8>, Duration, bool)> {
        let p = frame.protocol;
        let params = &frame.params;
        let mut replies = Vec::new();
        let addr_len = match p {
            Protocol::V1 => params.len() >= 2,
            Protocol::V2 => params.len() >= 4,
        };
        let head = |b: &[u8]| match p {
            Protocol::V1 => (usize::from(b[0]), usize::from(b[1]), 2usize),
            Protocol::V2 => (
                usize::from(u16::from_le_bytes([b[0], b[1]])),
                usize::from(u16::from_le_bytes([b[2], b[3]])),
                4usize,
            ),
        };
        match frame.code {
            instruction::PING | instruction::READ | instruction::SYNC_READ => self.advance(),
            _ => {}
        }
        match frame.code {
            instruction::PING => {
                for s in self.servos.iter_mut().filter(|s| s.spec.protocol == p) {
                    if s.id == frame.id || (frame.id == BROADCAST_ID && p == Protocol::V2) {
                        s.requests += 1;
                        let data = match p {
                            Protocol::V1 => vec![],
                            Protocol::V2 => {
                                let mut d = s.spec.model_number.to_le_bytes().to_vec();
                                d.push(s.table[2]);
                                d
                            }
                        };
                        replies.push(s.status(0, &data));
                    }
                }
            }
            instruction::READ if addr_len => {
                let (address, len, _) = head(params);
                if let Some(s) = self.servo_mut(p, frame.id) {
                    s.requests += 1;
                    replies.push(s.read(address, len));
                }
            }
            instruction::WRITE => {
                let split = match p {
                    Protocol::V1 => 1,
                    Protocol::V2 => 2,
                };
                if params.len() > split {
                    let address = match p {
                        Protocol::V1 => usize::from(params[0]),
                        Protocol::V2 => usize::from(u16::from_le_bytes([params[0], params[1]])),
                    };
                    if let Some(s) = self.servo_mut(p, frame.id) {
                        s.requests += 1;
                        let number = s.write(address, &params[split..]);
                        if frame.id != BROADCAST_ID {
                            replies.push(s.status(number, &[]));
                        }
                    }
                }
            }
            instruction::SYNC_WRITE if addr_len => {
                let (address, len, skip) = head(params);
                if len > 0 {
                    for entry in params[skip..].chunks_exact(len + 1) {
                        if let Some(s) = self.servo_mut(p, entry[0]) {
                            s.requests += 1;
                            s.write(address, &entry[1..]);
                        }
                    }
                }
            }
            instruction::SYNC_READ if addr_len && p == Protocol::V2 => {
                let (address, len, skip) = head(params);
                for &id in &params[skip..] {
                    if let Some(s) = self.servo_mut(p, id) {
                        s.requests += 1;
                        s.sync_reads += 1;
                        replies.push(s.read(address, len));
                    }
                }
            }
            _ => {}
        }
        replies
    }

    fn servo_mut(&mut self, p: Protocol, id: u8) -> Option<&mut ServoState> {
        self.servos
            .iter_mut()
            .find(|s| s.spec.protocol == p && (s.id == id || id == BROADCAST_ID))
    }
}

/// Decode the first instruction frame of `buf`, whichever protocol it is in.
fn decode_any(buf: &[u8]) -> Decoded {
    let Some(start) = buf.windows(2).position(|w| w == [0xFF, 0xFF]) else {
        let keep = usize::from(buf.last() == Some(&0xFF));
        return Decoded::NeedMore {
            skip: buf.len() - keep,
            partial: keep == 1,
        };
    };
    let rest = &buf[start..];
    if rest.len() < 4 {
        return Decoded::NeedMore {
            skip: start,
            partial: true,
        };
    }
    let protocol = if rest[2] == 0xFD && rest[3] == 0x00 {
        Protocol::V2
    } else {
        Protocol::V1
    };
    match decode(protocol, rest) {
        Decoded::NeedMore { skip, partial } => Decoded::NeedMore {
            skip: start + skip,
            partial,
        },
        Decoded::Frame { frame, consumed } => Decoded::Frame {
            frame,
            consumed: start + consumed,
        },
        Decoded::Corrupt {
            id,
            computed,
            received,
            what,
            consumed,
        } => Decoded::Corrupt {
            id,
            computed,
            received,
            what,
            consumed: start + consumed,
        },
    }
}

fn serve(mut master: TTYPort, shared: Arc<Mutex<Shared>>, stop: Arc<AtomicBool>) {
    let _ = master.set_timeout(Duration::from_millis(5));
    let mut buf = Vec::new();
    let mut chunk = [0u8; 512];
    while !stop.load(Ordering::Relaxed) {
        let generation = lock(&shared).settle_requested;
        match master.read(&mut chunk) {
            Ok(n) => buf.extend_from_slice(&chunk[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {
                // The line was empty for a whole timeout that began after request
                // `generation`: everything written before it has been handled.
                let mut s = lock(&shared);
                s.settle_acked = s.settle_acked.max(generation);
                continue;
            }
            Err(_) => {
                std::thread::sleep(Duration::from_millis(5));
                continue;
            }
        }
        loop {
            match decode_any(&buf) {
                Decoded::NeedMore { skip, .. } => {
                    buf.drain(..skip);
                    break;
                }
                Decoded::Corrupt { consumed, .. } => {
                    buf.drain(..consumed);
                }
                Decoded::Frame { frame, consumed } => {
                    buf.drain(..consumed);
                    let replies = lock(&shared).handle(&frame);
                    for (bytes, delay, silent) in replies {
                        if silent {
                            continue;
                        }
                        if !delay.is_zero() {
                            std::thread::sleep(delay);
                        }
                        let _ = master.write_all(&bytes);
                        let _ = master.flush();
                    }
                }
            }
        }
    }
}

fn lock(shared: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    shared
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl EmulatedBus {
    /// Start a bus with `servos`, reachable through the symlink `link` (created; an
    /// existing file there is replaced).
    pub fn start(link: impl AsRef<Path>, servos: &[EmulatedServo]) -> std::io::Result<Self> {
        let shared = Shared {
            servos: servos.iter().map(ServoState::new).collect(),
            manual_time: Duration::ZERO,
            wall_start: None,
            integrated_to: Duration::ZERO,
            settle_requested: 0,
            settle_acked: 0,
        };
        let mut bus = Self {
            shared: Arc::new(Mutex::new(shared)),
            link: link.as_ref().to_path_buf(),
            worker: None,
        };
        bus.reconnect()?;
        Ok(bus)
    }

    /// A bus with one servo per joint of `config` (id and model from the table, each
    /// joint at 0, or mid-range if 0 is outside its limits), reachable through `link`.
    pub fn for_config(
        config: &super::config::DriverConfig,
        link: impl AsRef<Path>,
    ) -> std::io::Result<Self> {
        let servos: Vec<EmulatedServo> = config
            .joints
            .iter()
            .map(|j| {
                let (lower, upper) = j.position_limits;
                let q = if (lower..=upper).contains(&0.0) {
                    0.0
                } else {
                    0.5 * (lower + upper)
                };
                EmulatedServo {
                    id: j.id,
                    model: j.model,
                    position: j.servo_angle(q),
                }
            })
            .collect();
        Self::start(link, &servos)
    }

    /// Path the driver should open (the symlink).
    pub fn port_path(&self) -> &Path {
        &self.link
    }

    /// Set the emulator's clock (manual mode). Motion up to `t` is integrated when the
    /// next state-reporting request is processed.
    pub fn set_time(&self, t: Duration) {
        let mut s = lock(&self.shared);
        s.manual_time = t;
    }

    /// Follow the wall clock from now on (for runs against a real-time node).
    pub fn use_wall_clock(&self) {
        let mut s = lock(&self.shared);
        let offset = s.integrated_to;
        s.wall_start = Some(Instant::now() - offset);
    }

    /// Replace the faults injected into servo `id`.
    pub fn set_faults(&self, id: u8, faults: ServoFaults) {
        let mut s = lock(&self.shared);
        for servo in s.servos.iter_mut().filter(|s| s.id == id) {
            servo.faults = faults.clone();
        }
    }

    /// Move servo `id` to servo angle `rad` (as if pushed by hand).
    pub fn set_position(&self, id: u8, rad: f64) {
        let mut s = lock(&self.shared);
        for servo in s.servos.iter_mut().filter(|s| s.id == id) {
            servo.position = rad;
        }
    }

    /// Wait until every byte written to the line so far has been handled (sync writes
    /// get no reply, so this is how a test knows one took effect). Returns `false` if
    /// the bus is disconnected or the worker did not answer within 2 s.
    pub fn settle(&self) -> bool {
        if self.worker.is_none() {
            return false;
        }
        let generation = {
            let mut s = lock(&self.shared);
            s.settle_requested += 1;
            s.settle_requested
        };
        let deadline = Instant::now() + Duration::from_secs(2);
        while Instant::now() < deadline {
            if lock(&self.shared).settle_acked >= generation {
                return true;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        false
    }

    /// Observe servo `id`, after [`EmulatedBus::settle`].
    pub fn snapshot(&self, id: u8) -> Option<ServoSnapshot> {
        self.settle();
        let s = lock(&self.shared);
        s.servos
            .iter()
            .find(|s| s.id == id)
            .map(|servo| ServoSnapshot {
                position: servo.position,
                commanded_velocity: servo.command().0,
                torque_enabled: servo.torque(),
                requests: servo.requests,
                sync_reads: servo.sync_reads,
            })
    }

    /// Unplug: close the pty and remove the link (the driver's port fails). Bytes
    /// already written are handled first ([`EmulatedBus::settle`]), so what the driver
    /// sent before the unplug deterministically took effect.
    pub fn disconnect(&mut self) {
        self.settle();
        if let Some(mut worker) = self.worker.take() {
            worker.stop.store(true, Ordering::Relaxed);
            if let Some(thread) = worker.thread.take() {
                let _ = thread.join();
            }
        }
        let _ = std::fs::remove_file(&self.link);
    }

    /// Plug back in: a new pty behind the same link. The servos keep their state.
    pub fn reconnect(&mut self) -> std::io::Result<()> {
        self.disconnect();
        let (master, slave) = TTYPort::pair().map_err(std::io::Error::other)?;
        let slave_path = slave
            .name()
            .ok_or_else(|| std::io::Error::other("pty slave has no name"))?;
        let _ = std::fs::remove_file(&self.link);
        std::os::unix::fs::symlink(&slave_path, &self.link)?;
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let shared = Arc::clone(&self.shared);
            let stop = Arc::clone(&stop);
            std::thread::Builder::new()
                .name("dynamixel-emulator".into())
                .spawn(move || serve(master, shared, stop))?
        };
        self.worker = Some(Worker {
            stop,
            thread: Some(thread),
            _slave: slave,
        });
        Ok(())
    }
}

impl Drop for EmulatedBus {
    fn drop(&mut self) {
        self.disconnect();
    }
}

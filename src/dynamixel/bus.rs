//! The servo bus: request/reply exchanges over a serial port, both protocols on one bus.
//!
//! Written here rather than taken from crates.io: `dynamixel2` speaks only Protocol 2.0
//! (and uses `serial2`), and `rustypot` (both protocols, `serialport`) reads a fixed-size
//! header without resynchronising on garbage and reports untyped `Box<dyn Error>`s that
//! do not name the servo. This bus resynchronises on garbage, keeps decoding after a
//! corrupt frame, and returns a [`BusError`] naming the servo for every failure.
//!
//! Every exchange first discards stale input, so a late reply to an earlier request
//! cannot be taken for the answer to this one.

use super::error::BusError;
use super::packet::{BROADCAST_ID, Decoded, Frame, Protocol, decode, encode, instruction};
use serialport::{ClearBuffer, SerialPort};
use std::io::{ErrorKind, Read, Write};
use std::time::{Duration, Instant};

/// A status packet: the servo's answer to a request.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Status {
    /// Servo id.
    pub id: u8,
    /// Error byte: Protocol 1.0 error bits, or the Protocol 2.0 error field
    /// (bit 7 = hardware alert, bits 0–6 = error number).
    pub error: u8,
    /// Data bytes (control-table bytes for a read, model/firmware for a 2.0 ping).
    pub data: Vec<u8>,
}

/// How a receive attempt ended without a frame.
enum Missing {
    /// Deadline passed; `partial` bytes of a started frame were buffered.
    Timeout { partial: usize },
    /// The port failed.
    Io(std::io::Error),
}

/// A Dynamixel bus on one serial port.
pub struct ServoBus {
    port: Box<dyn SerialPort>,
    name: String,
    reply_timeout: Duration,
    rx: Vec<u8>,
    corrupt: Option<BusError>,
}

impl std::fmt::Debug for ServoBus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ServoBus")
            .field("port", &self.name)
            .field("reply_timeout", &self.reply_timeout)
            .finish()
    }
}

impl ServoBus {
    /// Open the serial port at `path` (8N1, no flow control) with `baud_rate` bit/s;
    /// `reply_timeout` is how long to wait for a status packet.
    pub fn open(path: &str, baud_rate: u32, reply_timeout: Duration) -> Result<Self, BusError> {
        let port = serialport::new(path, baud_rate)
            .timeout(reply_timeout)
            .open()
            .map_err(|source| BusError::Open {
                port: path.to_string(),
                source,
            })?;
        Ok(Self::from_port(port, reply_timeout))
    }

    /// Use an already open port.
    pub fn from_port(port: Box<dyn SerialPort>, reply_timeout: Duration) -> Self {
        let name = port.name().unwrap_or_else(|| "<unnamed port>".into());
        Self {
            port,
            name,
            reply_timeout,
            rx: Vec::with_capacity(256),
            corrupt: None,
        }
    }

    /// The reply timeout.
    pub fn reply_timeout(&self) -> Duration {
        self.reply_timeout
    }

    fn io(&self, source: std::io::Error) -> BusError {
        BusError::Io {
            port: self.name.clone(),
            source,
        }
    }

    fn send(
        &mut self,
        protocol: Protocol,
        id: u8,
        code: u8,
        params: &[u8],
    ) -> Result<(), BusError> {
        let bytes = encode(protocol, id, code, params)
            .map_err(|reason| BusError::InvalidRequest { reason })?;
        self.port
            .clear(ClearBuffer::Input)
            .map_err(|e| self.io(e.into()))?;
        self.rx.clear();
        self.corrupt = None;
        self.port.write_all(&bytes).map_err(|e| self.io(e))?;
        self.port.flush().map_err(|e| self.io(e))
    }

    /// Wait for the next valid frame until `deadline`, resynchronising on garbage and
    /// remembering corrupt frames in `self.corrupt`.
    fn receive(&mut self, protocol: Protocol, deadline: Instant) -> Result<Frame, Missing> {
        let mut chunk = [0u8; 256];
        loop {
            match decode(protocol, &self.rx) {
                Decoded::Frame { frame, consumed } => {
                    self.rx.drain(..consumed);
                    return Ok(frame);
                }
                Decoded::Corrupt {
                    id,
                    computed,
                    received,
                    what,
                    consumed,
                } => {
                    self.rx.drain(..consumed);
                    self.corrupt = Some(if what == "length" {
                        BusError::Malformed {
                            id,
                            reason: "impossible length field".into(),
                        }
                    } else {
                        BusError::BadChecksum {
                            id,
                            what,
                            computed,
                            received,
                        }
                    });
                }
                Decoded::NeedMore { skip, partial } => {
                    self.rx.drain(..skip);
                    let now = Instant::now();
                    if now >= deadline {
                        let partial = if partial { self.rx.len() } else { 0 };
                        return Err(Missing::Timeout { partial });
                    }
                    let _ = self.port.set_timeout(deadline - now);
                    match self.port.read(&mut chunk) {
                        Ok(0) => {
                            return Err(Missing::Io(std::io::Error::new(
                                ErrorKind::UnexpectedEof,
                                "end of file on serial port",
                            )));
                        }
                        Ok(n) => self.rx.extend_from_slice(&chunk[..n]),
                        Err(e) if e.kind() == ErrorKind::TimedOut => {}
                        Err(e) if e.kind() == ErrorKind::Interrupted => {}
                        Err(e) => return Err(Missing::Io(e)),
                    }
                }
            }
        }
    }

    /// Turn a missing reply from `id` into the error that says best what happened.
    fn missing_error(&mut self, id: u8, missing: Missing) -> BusError {
        match missing {
            Missing::Io(e) => self.io(e),
            Missing::Timeout { partial } => {
                if let Some(corrupt) = self.corrupt.take() {
                    corrupt
                } else if partial > 0 {
                    BusError::Truncated {
                        id,
                        received: partial,
                    }
                } else {
                    BusError::NoReply {
                        id,
                        timeout: self.reply_timeout,
                    }
                }
            }
        }
    }

    /// Check that `frame` is a status packet from `id` and split off its error byte.
    fn status_from(frame: Frame, id: u8) -> Result<Status, BusError> {
        if frame.id != id {
            return Err(BusError::WrongId {
                expected: id,
                received: frame.id,
            });
        }
        let (error, data) = match frame.protocol {
            Protocol::V1 => (frame.code, frame.params),
            Protocol::V2 => {
                if frame.code != instruction::STATUS {
                    return Err(BusError::Malformed {
                        id,
                        reason: format!(
                            "instruction {:#04x} where a status packet (0x55) was expected",
                            frame.code
                        ),
                    });
                }
                let Some((&error, data)) = frame.params.split_first() else {
                    return Err(BusError::Malformed {
                        id,
                        reason: "status packet without error field".into(),
                    });
                };
                (error, data.to_vec())
            }
        };
        if let Some(reason) = rejection(frame.protocol, error) {
            return Err(BusError::Rejected { id, reason });
        }
        Ok(Status { id, error, data })
    }

    fn exchange(
        &mut self,
        protocol: Protocol,
        id: u8,
        code: u8,
        params: &[u8],
    ) -> Result<Status, BusError> {
        if id == BROADCAST_ID {
            return Err(BusError::InvalidRequest {
                reason: "a broadcast request gets no single reply".into(),
            });
        }
        self.send(protocol, id, code, params)?;
        let deadline = Instant::now() + self.reply_timeout;
        match self.receive(protocol, deadline) {
            Ok(frame) => Self::status_from(frame, id),
            Err(missing) => Err(self.missing_error(id, missing)),
        }
    }

    /// Ping servo `id`. Protocol 2.0 replies carry model number (u16) and firmware.
    pub fn ping(&mut self, protocol: Protocol, id: u8) -> Result<Status, BusError> {
        self.exchange(protocol, id, instruction::PING, &[])
    }

    /// Read `len` control-table bytes of servo `id` from `address`.
    pub fn read(
        &mut self,
        protocol: Protocol,
        id: u8,
        address: u16,
        len: u16,
    ) -> Result<Status, BusError> {
        let params = address_len(protocol, address, len)?;
        let status = self.exchange(protocol, id, instruction::READ, &params)?;
        if status.data.len() != len as usize {
            return Err(BusError::Malformed {
                id,
                reason: format!("{} data bytes, {len} requested", status.data.len()),
            });
        }
        Ok(status)
    }

    /// Write `data` to the control table of servo `id` from `address` (waits for the status).
    pub fn write(
        &mut self,
        protocol: Protocol,
        id: u8,
        address: u16,
        data: &[u8],
    ) -> Result<Status, BusError> {
        let mut params = match protocol {
            Protocol::V1 => vec![narrow(address, "address")?],
            Protocol::V2 => address.to_le_bytes().to_vec(),
        };
        params.extend_from_slice(data);
        self.exchange(protocol, id, instruction::WRITE, &params)
    }

    /// Write `len` bytes at `address` of several servos in one broadcast packet (no reply).
    /// Every entry's data must be `len` bytes long.
    pub fn sync_write(
        &mut self,
        protocol: Protocol,
        address: u16,
        len: u16,
        entries: &[(u8, Vec<u8>)],
    ) -> Result<(), BusError> {
        let mut params = address_len(protocol, address, len)?;
        for (id, data) in entries {
            if data.len() != len as usize {
                return Err(BusError::InvalidRequest {
                    reason: format!("sync write: servo {id} has {} bytes, not {len}", data.len()),
                });
            }
            params.push(*id);
            params.extend_from_slice(data);
        }
        self.send(protocol, BROADCAST_ID, instruction::SYNC_WRITE, &params)
    }

    /// Protocol 2.0 sync read of `len` bytes at `address` from each of `ids`, in one
    /// request. Returns one result per id (same order). `Err` only when the port fails.
    pub fn sync_read(
        &mut self,
        ids: &[u8],
        address: u16,
        len: u16,
    ) -> Result<Vec<Result<Status, BusError>>, BusError> {
        let mut params = address_len(Protocol::V2, address, len)?;
        params.extend_from_slice(ids);
        self.send(Protocol::V2, BROADCAST_ID, instruction::SYNC_READ, &params)?;
        let mut results: Vec<Option<Result<Status, BusError>>> =
            std::iter::repeat_with(|| None).take(ids.len()).collect();
        let mut deadline = Instant::now() + self.reply_timeout;
        while let Some(next) = results.iter().position(Option::is_none) {
            match self.receive(Protocol::V2, deadline) {
                Ok(frame) => {
                    deadline = Instant::now() + self.reply_timeout;
                    let from = frame.id;
                    let Some(slot) = ids.iter().position(|&i| i == from) else {
                        results[next] = Some(Err(BusError::WrongId {
                            expected: ids[next],
                            received: from,
                        }));
                        continue;
                    };
                    if results[slot].is_some() {
                        continue;
                    }
                    let result = Self::status_from(frame, from).and_then(|s| {
                        if s.data.len() == len as usize {
                            Ok(s)
                        } else {
                            Err(BusError::Malformed {
                                id: from,
                                reason: format!("{} data bytes, {len} requested", s.data.len()),
                            })
                        }
                    });
                    results[slot] = Some(result);
                }
                Err(missing) => {
                    if let Missing::Io(e) = missing {
                        return Err(self.io(e));
                    }
                    let first = self.missing_error(ids[next], missing);
                    results[next] = Some(Err(first));
                    for (slot, id) in results.iter_mut().zip(ids) {
                        if slot.is_none() {
                            *slot = Some(Err(BusError::NoReply {
                                id: *id,
                                timeout: self.reply_timeout,
                            }));
                        }
                    }
                }
            }
        }
        Ok(results.into_iter().flatten().collect())
    }
}

fn narrow(value: u16, what: &str) -> Result<u8, BusError> {
    u8::try_from(value).map_err(|_| BusError::InvalidRequest {
        reason: format!("{what} {value} does not fit protocol 1.0 (max 255)"),
    })
}

fn address_len(protocol: Protocol, address: u16, len: u16) -> Result<Vec<u8>, BusError> {
    Ok(match protocol {
        Protocol::V1 => vec![narrow(address, "address")?, narrow(len, "length")?],
        Protocol::V2 => {
            let mut v = address.to_le_bytes().to_vec();
            v.extend_from_slice(&len.to_le_bytes());
            v
        }
    })
}

/// The part of a status error byte that means "instruction not carried out", in words.
/// Hardware faults (overload, overheating, input voltage) are not rejections: the data
/// of such a status packet is valid and the caller inspects [`Status::error`].
pub fn rejection(protocol: Protocol, error: u8) -> Option<String> {
    match protocol {
        Protocol::V1 => {
            let mut reasons = Vec::new();
            if error & 0x40 != 0 {
                reasons.push("instruction error");
            }
            if error & 0x10 != 0 {
                reasons.push("checksum error (servo side)");
            }
            if error & 0x08 != 0 {
                reasons.push("range error");
            }
            (!reasons.is_empty()).then(|| reasons.join(", "))
        }
        Protocol::V2 => {
            let reason = match error & 0x7F {
                0 => return None,
                0x01 => "result fail",
                0x02 => "instruction error",
                0x03 => "CRC error (servo side)",
                0x04 => "data range error",
                0x05 => "data length error",
                0x06 => "data limit error",
                0x07 => "access error",
                _ => "unknown error number",
            };
            Some(format!("{reason} ({:#04x})", error & 0x7F))
        }
    }
}

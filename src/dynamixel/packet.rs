//! Dynamixel packet framing, Protocol 1.0 and 2.0, as the Robotis e-manual specifies it.
//!
//! * Protocol 1.0: `FF FF id len instr/err params… checksum`, `len` = params + 2,
//!   `checksum = !(id + len + instr + Σparams)` (low byte).
//! * Protocol 2.0: `FF FF FD 00 id len_l len_h instr params… crc_l crc_h`,
//!   `len` = stuffed(instr + params) + 2; CRC-16 ([`crc16`]) over all bytes before it;
//!   byte stuffing `FF FF FD → FF FF FD FD` inside instr + params. A status packet has
//!   instruction `0x55` and its first parameter is the error field.
//!
//! Decoding never panics: [`decode`] scans a receive buffer, drops garbage before a
//! header, and tells whether a complete frame, a corrupt one, or nothing yet is there.

use super::crc16::crc16;
use serde::{Deserialize, Serialize};

/// Dynamixel protocol version.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "u8", into = "u8")]
pub enum Protocol {
    /// Protocol 1.0 (AX, RX, MX series with 1.0 firmware).
    V1,
    /// Protocol 2.0 (X series, MX with 2.0 firmware).
    V2,
}

impl TryFrom<u8> for Protocol {
    type Error = String;
    fn try_from(value: u8) -> Result<Self, Self::Error> {
        match value {
            1 => Ok(Self::V1),
            2 => Ok(Self::V2),
            other => Err(format!("protocol must be 1 or 2, not {other}")),
        }
    }
}

impl From<Protocol> for u8 {
    fn from(p: Protocol) -> u8 {
        match p {
            Protocol::V1 => 1,
            Protocol::V2 => 2,
        }
    }
}

impl std::fmt::Display for Protocol {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::V1 => f.write_str("protocol 1.0"),
            Self::V2 => f.write_str("protocol 2.0"),
        }
    }
}

/// Instruction codes (both protocols use the same values for these).
pub mod instruction {
    /// Ping.
    pub const PING: u8 = 0x01;
    /// Read from the control table.
    pub const READ: u8 = 0x02;
    /// Write to the control table.
    pub const WRITE: u8 = 0x03;
    /// Status packet marker (Protocol 2.0 only).
    pub const STATUS: u8 = 0x55;
    /// Sync read (Protocol 2.0 only).
    pub const SYNC_READ: u8 = 0x82;
    /// Sync write.
    pub const SYNC_WRITE: u8 = 0x83;
}

/// Broadcast id: every servo executes, none answers (except ping/sync read in 2.0).
pub const BROADCAST_ID: u8 = 0xFE;

/// Longest frame accepted while decoding (larger lengths are taken for corruption).
pub const MAX_FRAME_LEN: usize = 1024;

/// One decoded frame (instruction or status packet), parameters already de-stuffed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// Protocol of the frame.
    pub protocol: Protocol,
    /// Servo id.
    pub id: u8,
    /// Instruction byte; in a Protocol 1.0 status packet this is the error byte,
    /// in a Protocol 2.0 status packet it is [`instruction::STATUS`].
    pub code: u8,
    /// Parameters (for a Protocol 2.0 status packet the first one is the error field).
    pub params: Vec<u8>,
}

/// What [`decode`] found at the start of a receive buffer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Decoded {
    /// No complete frame yet. The first `skip` bytes are garbage (no header can start
    /// there) and may be dropped; `partial` tells whether a header has been seen.
    NeedMore {
        /// Bytes that may be dropped.
        skip: usize,
        /// A frame header was found and its frame is incomplete.
        partial: bool,
    },
    /// A complete, valid frame ends at byte `consumed` of the buffer.
    Frame {
        /// The frame.
        frame: Frame,
        /// Bytes used (garbage before the frame included).
        consumed: usize,
    },
    /// A complete frame with a wrong checksum/CRC, or an impossible length. Dropping
    /// `consumed` bytes (up to and including the header's first byte) resynchronises.
    Corrupt {
        /// Id byte of the corrupt frame's header.
        id: u8,
        /// Computed checksum/CRC (0 for a bad length).
        computed: u16,
        /// Received checksum/CRC (0 for a bad length).
        received: u16,
        /// What was wrong: "checksum", "CRC" or "length".
        what: &'static str,
        /// Bytes to drop to resynchronise.
        consumed: usize,
    },
}

/// Protocol 1.0 checksum of `id len instr params…`.
pub fn checksum_v1(body: &[u8]) -> u8 {
    !body.iter().fold(0u8, |acc, &b| acc.wrapping_add(b))
}

/// Protocol 2.0 byte stuffing: every `FF FF FD` is followed by an extra `FD`.
pub fn stuff(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(data.len() + data.len() / 3);
    for &b in data {
        out.push(b);
        let n = out.len();
        if n >= 3 && out[n - 3..] == [0xFF, 0xFF, 0xFD] {
            out.push(0xFD);
        }
    }
    out
}

/// Undo [`stuff`]: `FF FF FD FD → FF FF FD`.
pub fn unstuff(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(data.len());
    let mut i = 0;
    while i < data.len() {
        out.push(data[i]);
        let n = out.len();
        if n >= 3 && out[n - 3..] == [0xFF, 0xFF, 0xFD] && data.get(i + 1) == Some(&0xFD) {
            i += 1; // skip the stuffing byte
        }
        i += 1;
    }
    out
}

/// Encode one packet. Errors when the parameters do not fit the length field.
pub fn encode(protocol: Protocol, id: u8, code: u8, params: &[u8]) -> Result<Vec<u8>, String> {
    match protocol {
        Protocol::V1 => {
            if params.len() > 253 {
                return Err(format!(
                    "{} parameter bytes do not fit a protocol 1.0 packet (max 253)",
                    params.len()
                ));
            }
            let mut out = vec![0xFF, 0xFF, id, (params.len() + 2) as u8, code];
            out.extend_from_slice(params);
            let sum = checksum_v1(&out[2..]);
            out.push(sum);
            Ok(out)
        }
        Protocol::V2 => {
            let mut body = Vec::with_capacity(params.len() + 1);
            body.push(code);
            body.extend_from_slice(params);
            let body = stuff(&body);
            let len = body.len() + 2;
            if len + 7 > MAX_FRAME_LEN {
                return Err(format!(
                    "{} parameter bytes do not fit a protocol 2.0 packet",
                    params.len()
                ));
            }
            let mut out = vec![0xFF, 0xFF, 0xFD, 0x00, id, len as u8, (len >> 8) as u8];
            out.extend_from_slice(&body);
            let crc = crc16(&out);
            out.extend_from_slice(&crc.to_le_bytes());
            Ok(out)
        }
    }
}

/// Position of the first possible header in `buf`, or where garbage ends.
///
/// Returns `(start, found)`: with `found` the header starts at `start`; otherwise the
/// bytes before `start` cannot begin a header (the tail may be a header prefix).
fn find_header(protocol: Protocol, buf: &[u8]) -> (usize, bool) {
    let header: &[u8] = match protocol {
        Protocol::V1 => &[0xFF, 0xFF],
        Protocol::V2 => &[0xFF, 0xFF, 0xFD, 0x00],
    };
    let mut i = 0;
    while i < buf.len() {
        let rest = &buf[i..];
        let n = rest.len().min(header.len());
        if rest[..n] == header[..n] {
            if n < header.len() {
                return (i, false);
            }
            // Protocol 1.0: `FF FF FF` — the header may start one byte later.
            if protocol == Protocol::V1 && rest.get(2) == Some(&0xFF) {
                i += 1;
                continue;
            }
            return (i, true);
        }
        i += 1;
    }
    (buf.len(), false)
}

/// Decode the first frame of `buf` (see [`Decoded`]).
pub fn decode(protocol: Protocol, buf: &[u8]) -> Decoded {
    let (start, found) = find_header(protocol, buf);
    if !found {
        return Decoded::NeedMore {
            skip: start,
            partial: start < buf.len(),
        };
    }
    let rest = &buf[start..];
    let need_more = Decoded::NeedMore {
        skip: start,
        partial: true,
    };
    match protocol {
        Protocol::V1 => {
            let (Some(&id), Some(&len)) = (rest.get(2), rest.get(3)) else {
                return need_more;
            };
            if len < 2 {
                return Decoded::Corrupt {
                    id,
                    computed: 0,
                    received: 0,
                    what: "length",
                    consumed: start + 1,
                };
            }
            let total = 4 + len as usize;
            if rest.len() < total {
                return need_more;
            }
            let computed = checksum_v1(&rest[2..total - 1]);
            let received = rest[total - 1];
            if computed != received {
                return Decoded::Corrupt {
                    id,
                    computed: computed.into(),
                    received: received.into(),
                    what: "checksum",
                    consumed: start + 1,
                };
            }
            Decoded::Frame {
                frame: Frame {
                    protocol,
                    id,
                    code: rest[4],
                    params: rest[5..total - 1].to_vec(),
                },
                consumed: start + total,
            }
        }
        Protocol::V2 => {
            let (Some(&id), Some(&lo), Some(&hi)) = (rest.get(4), rest.get(5), rest.get(6)) else {
                return need_more;
            };
            let len = u16::from_le_bytes([lo, hi]) as usize;
            if !(3..=MAX_FRAME_LEN - 7).contains(&len) || id == 0xFF || id == 0xFD {
                return Decoded::Corrupt {
                    id,
                    computed: 0,
                    received: 0,
                    what: "length",
                    consumed: start + 1,
                };
            }
            let total = 7 + len;
            if rest.len() < total {
                return need_more;
            }
            let computed = crc16(&rest[..total - 2]);
            let received = u16::from_le_bytes([rest[total - 2], rest[total - 1]]);
            if computed != received {
                return Decoded::Corrupt {
                    id,
                    computed,
                    received,
                    what: "CRC",
                    consumed: start + 1,
                };
            }
            let body = unstuff(&rest[7..total - 2]);
            Decoded::Frame {
                frame: Frame {
                    protocol,
                    id,
                    code: body[0],
                    params: body[1..].to_vec(),
                },
                consumed: start + total,
            }
        }
    }
}

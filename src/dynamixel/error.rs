//! Errors of the servo bus: every variant names the servo it concerns.

use std::time::Duration;

/// A failed exchange on the Dynamixel bus.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BusError {
    /// The serial port could not be opened.
    #[error("cannot open serial port {port}: {source}")]
    Open {
        /// Path of the port.
        port: String,
        /// The underlying error.
        source: serialport::Error,
    },
    /// Reading or writing the serial port failed (other than a timeout): the port is gone
    /// or broken and must be reopened.
    #[error("serial port {port} failed: {source}")]
    Io {
        /// Path of the port.
        port: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Not a byte of a status packet arrived before the reply timeout.
    #[error("servo {id}: no reply within {timeout:?}")]
    NoReply {
        /// Servo id that was asked.
        id: u8,
        /// The reply timeout that elapsed.
        timeout: Duration,
    },
    /// A status packet started but did not complete before the reply timeout.
    #[error("servo {id}: truncated reply ({received} bytes received before the timeout)")]
    Truncated {
        /// Servo id that was asked.
        id: u8,
        /// Bytes of the incomplete packet (from its header on).
        received: usize,
    },
    /// The checksum (Protocol 1.0) or CRC-16 (Protocol 2.0) of a status packet is wrong.
    #[error("servo {id}: bad {what} in reply (computed {computed:#06x}, received {received:#06x})")]
    BadChecksum {
        /// Id found in the corrupt packet's header.
        id: u8,
        /// "checksum" or "CRC".
        what: &'static str,
        /// Value computed over the received bytes.
        computed: u16,
        /// Value carried by the packet.
        received: u16,
    },
    /// A well-formed reply came from another servo than the one asked.
    #[error("expected a reply from servo {expected}, got one from servo {received}")]
    WrongId {
        /// Servo id that was asked.
        expected: u8,
        /// Servo id in the reply.
        received: u8,
    },
    /// A reply with a valid checksum whose content does not fit the request.
    #[error("servo {id}: malformed reply: {reason}")]
    Malformed {
        /// Servo id of the reply.
        id: u8,
        /// What was wrong.
        reason: String,
    },
    /// The servo answered that it could not carry out the instruction
    /// (Protocol 2.0 error number, or Protocol 1.0 instruction/range/checksum bits).
    #[error("servo {id} rejected the instruction: {reason}")]
    Rejected {
        /// Servo id.
        id: u8,
        /// The servo's error, in words.
        reason: String,
    },
    /// The request cannot be encoded (too long, or unsupported by the protocol).
    #[error("invalid request: {reason}")]
    InvalidRequest {
        /// What was wrong.
        reason: String,
    },
}

impl BusError {
    /// Whether this error means the port itself is lost (reopen needed), as opposed to
    /// a fault of one exchange with one servo.
    pub fn is_port_lost(&self) -> bool {
        matches!(self, Self::Io { .. } | Self::Open { .. })
    }

    /// The servo id this error concerns, if it concerns one servo.
    pub fn servo_id(&self) -> Option<u8> {
        match self {
            Self::NoReply { id, .. }
            | Self::Truncated { id, .. }
            | Self::BadChecksum { id, .. }
            | Self::Malformed { id, .. }
            | Self::Rejected { id, .. } => Some(*id),
            Self::WrongId { expected, .. } => Some(*expected),
            Self::Open { .. } | Self::Io { .. } | Self::InvalidRequest { .. } => None,
        }
    }
}

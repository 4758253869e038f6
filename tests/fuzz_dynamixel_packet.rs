//! Fuzz target: the Dynamixel packet parser (`dynamixel::packet::decode`). Inputs are
//! receive buffers built from valid packets of both protocols (random ids,
//! instructions and parameters, including `FF FF FD` runs that need stuffing),
//! garbage and partial headers, then mutated byte by byte (bit flips, length fields
//! set to nasty values, insertions, deletions, truncation), decoded with both
//! protocols. Properties beyond `fuzz_support`'s: every `consumed`/`skip` lies within
//! the buffer and a complete frame or a corrupt one consumes at least one byte, so a
//! receive loop always progresses; a decoded frame re-encodes to the bytes it came
//! from (protocol 1.0) or decodes again to itself (2.0); a corrupt frame says what
//! was wrong (`checksum`, `CRC` or `length`).

mod fuzz_support;

use fuzz_support::{Outcome, Target, mutate_bytes, run};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use whole_body_servo::dynamixel::packet::{Decoded, Protocol, decode, encode};

fn random_packet(rng: &mut ChaCha8Rng, protocol: Protocol) -> Vec<u8> {
    let n = match rng.random_range(0..4) {
        0 => 0,
        1 => rng.random_range(0..8),
        2 => rng.random_range(0..64),
        _ => rng.random_range(0..300),
    };
    let params: Vec<u8> = (0..n)
        .map(|_| {
            if rng.random_bool(0.3) {
                [0xFF, 0xFD, 0x00][rng.random_range(0..3)]
            } else {
                rng.random()
            }
        })
        .collect();
    encode(protocol, rng.random(), rng.random(), &params).unwrap_or_default()
}

#[derive(Debug)]
struct Case {
    buffer: Vec<u8>,
}

fn generate(rng: &mut ChaCha8Rng) -> Case {
    let mut buffer = Vec::new();
    for _ in 0..rng.random_range(0..4) {
        match rng.random_range(0..5) {
            0 => buffer.extend((0..rng.random_range(0..8)).map(|_| rng.random::<u8>())),
            1 => buffer.extend([0xFF, 0xFF, 0xFD, 0x00][..rng.random_range(1..=4)].iter()),
            2 => buffer.extend(random_packet(rng, Protocol::V1)),
            _ => buffer.extend(random_packet(rng, Protocol::V2)),
        }
    }
    if rng.random_bool(0.8) {
        mutate_bytes(rng, &mut buffer);
    }
    Case { buffer }
}

fn check_one(protocol: Protocol, buf: &[u8]) -> Result<Outcome, String> {
    match decode(protocol, buf) {
        Decoded::NeedMore { skip, .. } if skip <= buf.len() => Ok(Outcome::Accepted),
        Decoded::NeedMore { skip, .. } => Err(format!("skip {skip} beyond {} bytes", buf.len())),
        Decoded::Frame { frame, consumed } => {
            if consumed == 0 || consumed > buf.len() {
                return Err(format!("frame consumed {consumed} of {} bytes", buf.len()));
            }
            let again = encode(frame.protocol, frame.id, frame.code, &frame.params)
                .map_err(|e| format!("decoded frame does not encode: {e}"))?;
            match protocol {
                Protocol::V1 => {
                    if !buf[..consumed].ends_with(&again) {
                        return Err(format!("frame {frame:?} re-encodes to {again:02x?}"));
                    }
                }
                Protocol::V2 => match decode(protocol, &again) {
                    Decoded::Frame { frame: f, .. } if f == frame => {}
                    other => return Err(format!("frame {frame:?} re-decodes as {other:?}")),
                },
            }
            Ok(Outcome::Accepted)
        }
        Decoded::Corrupt { what, consumed, .. } => {
            if consumed == 0 || consumed > buf.len() {
                return Err(format!(
                    "corrupt frame consumed {consumed} of {}",
                    buf.len()
                ));
            }
            if !["checksum", "CRC", "length"].contains(&what) {
                return Err(format!("corrupt frame names {what:?}"));
            }
            Ok(Outcome::Rejected)
        }
    }
}

/// Decodes everything in `buf` as a receive loop would; `Err` if it stalls.
fn drain(protocol: Protocol, mut buf: &[u8]) -> Result<Outcome, String> {
    let mut outcome = Outcome::Accepted;
    for _ in 0..=buf.len() + 1 {
        if buf.is_empty() {
            return Ok(outcome);
        }
        if check_one(protocol, buf)? == Outcome::Rejected {
            outcome = Outcome::Rejected;
        }
        let used = match decode(protocol, buf) {
            Decoded::Frame { consumed, .. } | Decoded::Corrupt { consumed, .. } => consumed,
            Decoded::NeedMore { skip: 0, .. } => return Ok(outcome),
            Decoded::NeedMore { skip, .. } => skip,
        };
        buf = &buf[used..];
    }
    Err("the receive loop does not progress".into())
}

#[test]
fn fuzz_dynamixel_packets() {
    run(&Target::new("dynamixel_packet"), generate, |case| {
        let a = drain(Protocol::V1, &case.buffer)?;
        let b = drain(Protocol::V2, &case.buffer)?;
        Ok(if a == Outcome::Rejected || b == Outcome::Rejected {
            Outcome::Rejected
        } else {
            Outcome::Accepted
        })
    });
}

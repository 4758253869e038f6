//! Packet layer: e-manual vectors, byte stuffing, malformed and partial packets.

use proptest::prelude::*;
use whole_body_servo::dynamixel::crc16;
use whole_body_servo::dynamixel::packet::{
    Decoded, Frame, Protocol, checksum_v1, decode, encode, instruction, stuff, unstuff,
};

fn hex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).unwrap())
        .collect()
}

/// Packets from the Robotis e-manual (Protocol 2.0 page: ping, read, write, sync read
/// examples and their status packets).
const V2_EXAMPLES: [&str; 7] = [
    "FF FF FD 00 01 03 00 01 19 4E",                   // ping id 1
    "FF FF FD 00 01 07 00 55 00 06 04 26 65 5D",       // ping status: model 1030, fw 38
    "FF FF FD 00 FE 03 00 01 31 42",                   // broadcast ping
    "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15",       // read 4 bytes at 132
    "FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0",    // its status: 166
    "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89", // write 512 at 116
    "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA", // sync read ids 1, 2
];

#[test]
fn crc16_matches_the_e_manual_examples() {
    for example in V2_EXAMPLES {
        let bytes = hex(example);
        let n = bytes.len();
        let crc = crc16(&bytes[..n - 2]);
        assert_eq!(crc.to_le_bytes(), [bytes[n - 2], bytes[n - 1]], "{example}");
    }
}

#[test]
fn encode_v2_reproduces_the_e_manual_packets() {
    assert_eq!(
        encode(Protocol::V2, 1, instruction::PING, &[]).unwrap(),
        hex(V2_EXAMPLES[0])
    );
    assert_eq!(
        encode(Protocol::V2, 0xFE, instruction::PING, &[]).unwrap(),
        hex(V2_EXAMPLES[2])
    );
    assert_eq!(
        encode(
            Protocol::V2,
            1,
            instruction::READ,
            &[0x84, 0x00, 0x04, 0x00]
        )
        .unwrap(),
        hex(V2_EXAMPLES[3])
    );
    assert_eq!(
        encode(
            Protocol::V2,
            1,
            instruction::WRITE,
            &[0x74, 0x00, 0x00, 0x02, 0x00, 0x00]
        )
        .unwrap(),
        hex(V2_EXAMPLES[5])
    );
    assert_eq!(
        encode(
            Protocol::V2,
            0xFE,
            instruction::SYNC_READ,
            &[0x84, 0x00, 0x04, 0x00, 0x01, 0x02]
        )
        .unwrap(),
        hex(V2_EXAMPLES[6])
    );
}

#[test]
fn decode_v2_status_packets_from_the_e_manual() {
    let bytes = hex(V2_EXAMPLES[1]);
    let Decoded::Frame { frame, consumed } = decode(Protocol::V2, &bytes) else {
        panic!("not decoded");
    };
    assert_eq!(consumed, bytes.len());
    assert_eq!(frame.id, 1);
    assert_eq!(frame.code, instruction::STATUS);
    assert_eq!(frame.params, vec![0x00, 0x06, 0x04, 0x26]);
    let bytes = hex(V2_EXAMPLES[4]);
    let Decoded::Frame { frame, .. } = decode(Protocol::V2, &bytes) else {
        panic!("not decoded");
    };
    assert_eq!(frame.params, vec![0x00, 0xA6, 0x00, 0x00, 0x00]);
}

/// Protocol 1.0 examples of the e-manual (AX-12A page): ping id 1, read of the
/// temperature, and its status (error 0, 32 °C).
#[test]
fn checksum_v1_matches_the_e_manual_examples() {
    assert_eq!(
        encode(Protocol::V1, 1, instruction::PING, &[]).unwrap(),
        hex("FF FF 01 02 01 FB")
    );
    assert_eq!(
        encode(Protocol::V1, 1, instruction::READ, &[0x2B, 0x01]).unwrap(),
        hex("FF FF 01 04 02 2B 01 CC")
    );
    let status = hex("FF FF 01 03 00 20 DB");
    assert_eq!(checksum_v1(&status[2..6]), 0xDB);
    assert_eq!(
        decode(Protocol::V1, &status),
        Decoded::Frame {
            frame: Frame {
                protocol: Protocol::V1,
                id: 1,
                code: 0,
                params: vec![0x20]
            },
            consumed: 7
        }
    );
}

#[test]
fn stuffing_inserts_and_removes_the_fd_byte() {
    assert_eq!(stuff(&[0xFF, 0xFF, 0xFD]), vec![0xFF, 0xFF, 0xFD, 0xFD]);
    assert_eq!(
        stuff(&[1, 0xFF, 0xFF, 0xFD, 0xFF, 0xFF, 0xFD, 2]),
        vec![1, 0xFF, 0xFF, 0xFD, 0xFD, 0xFF, 0xFF, 0xFD, 0xFD, 2]
    );
    assert_eq!(
        unstuff(&[0xFF, 0xFF, 0xFD, 0xFD, 7]),
        vec![0xFF, 0xFF, 0xFD, 7]
    );
    // A packet whose parameters contain the header: the length counts the stuffed bytes.
    let packet = encode(
        Protocol::V2,
        3,
        instruction::WRITE,
        &[0xFF, 0xFF, 0xFD, 0x00],
    )
    .unwrap();
    assert_eq!(u16::from_le_bytes([packet[5], packet[6]]), 1 + 5 + 2);
    let Decoded::Frame { frame, .. } = decode(Protocol::V2, &packet) else {
        panic!("stuffed packet not decoded");
    };
    assert_eq!(frame.params, vec![0xFF, 0xFF, 0xFD, 0x00]);
}

proptest! {
    // Fixed seed: the same cases every run.
    #![proptest_config(ProptestConfig {
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x0D1A),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn stuffing_round_trips(data in proptest::collection::vec(
        prop_oneof![Just(0xFFu8), Just(0xFDu8), Just(0x00u8), any::<u8>()], 0..64)) {
        let stuffed = stuff(&data);
        prop_assert_eq!(unstuff(&stuffed), data.clone());
        // No unstuffed header sequence survives inside the stuffed data.
        for w in stuffed.windows(4) {
            if w[..3] == [0xFF, 0xFF, 0xFD] {
                prop_assert_eq!(w[3], 0xFD);
            }
        }
    }

    #[test]
    fn packets_round_trip_through_garbage(
        v2 in any::<bool>(),
        id in 0u8..=252,
        params in proptest::collection::vec(any::<u8>(), 0..40),
        garbage in proptest::collection::vec(0u8..0xF0, 0..10),
    ) {
        let protocol = if v2 { Protocol::V2 } else { Protocol::V1 };
        let packet = encode(protocol, id, instruction::WRITE, &params).unwrap();
        let mut buf = garbage.clone();
        buf.extend_from_slice(&packet);
        match decode(protocol, &buf) {
            Decoded::Frame { frame, consumed } => {
                prop_assert_eq!(consumed, buf.len());
                prop_assert_eq!(frame.id, id);
                prop_assert_eq!(frame.code, instruction::WRITE);
                prop_assert_eq!(frame.params, params.clone());
            }
            other => prop_assert!(false, "{other:?}"),
        }
        // Every strict prefix is incomplete, never a frame.
        for cut in 0..buf.len() {
            let prefix_is_frame = matches!(decode(protocol, &buf[..cut]), Decoded::Frame { .. });
            prop_assert!(!prefix_is_frame);
        }
    }

    #[test]
    fn decode_never_panics_on_noise(
        v2 in any::<bool>(),
        noise in proptest::collection::vec(
            prop_oneof![Just(0xFFu8), Just(0xFDu8), Just(0u8), any::<u8>()], 0..80),
    ) {
        let protocol = if v2 { Protocol::V2 } else { Protocol::V1 };
        let mut buf = noise;
        // Drain the buffer as a receiver would; it must always make progress.
        loop {
            match decode(protocol, &buf) {
                Decoded::NeedMore { skip, .. } => {
                    prop_assert!(skip <= buf.len());
                    buf.drain(..skip);
                    break;
                }
                Decoded::Frame { consumed, .. } | Decoded::Corrupt { consumed, .. } => {
                    prop_assert!(consumed > 0 && consumed <= buf.len());
                    buf.drain(..consumed);
                }
            }
        }
    }
}

#[test]
fn garbage_before_a_header_is_skipped() {
    let packet = hex("FF FF 01 03 00 20 DB");
    let mut buf = vec![0x00, 0x13, 0xFF, 0x37, 0xFF];
    buf.extend_from_slice(&packet);
    let Decoded::Frame { frame, consumed } = decode(Protocol::V1, &buf) else {
        panic!("not found after garbage");
    };
    assert_eq!((frame.id, consumed), (1, buf.len()));
    // Protocol 2.0: a stray FF before the header.
    let mut buf = vec![0xFF];
    buf.extend_from_slice(&hex(V2_EXAMPLES[1]));
    assert!(matches!(decode(Protocol::V2, &buf), Decoded::Frame { frame, .. } if frame.id == 1));
}

#[test]
fn pure_garbage_is_dropped_but_a_header_prefix_is_kept() {
    assert_eq!(
        decode(Protocol::V1, &[1, 2, 3, 0xFF]),
        Decoded::NeedMore {
            skip: 3,
            partial: true
        }
    );
    assert_eq!(
        decode(Protocol::V2, &[9, 9, 0xFF, 0xFF, 0xFD]),
        Decoded::NeedMore {
            skip: 2,
            partial: true
        }
    );
    assert_eq!(
        decode(Protocol::V2, &[9, 9, 9]),
        Decoded::NeedMore {
            skip: 3,
            partial: false
        }
    );
}

#[test]
fn truncated_packets_need_more() {
    let packet = hex(V2_EXAMPLES[4]);
    for cut in 0..packet.len() {
        assert!(
            matches!(
                decode(Protocol::V2, &packet[..cut]),
                Decoded::NeedMore { skip: 0, .. }
            ),
            "cut at {cut}"
        );
    }
}

#[test]
fn bad_checksum_and_crc_are_reported_with_the_id() {
    let mut v1 = hex("FF FF 05 03 00 20 D7");
    assert!(matches!(decode(Protocol::V1, &v1), Decoded::Frame { .. }));
    v1[6] ^= 1;
    assert_eq!(
        decode(Protocol::V1, &v1),
        Decoded::Corrupt {
            id: 5,
            computed: 0xD7,
            received: 0xD6,
            what: "checksum",
            consumed: 1
        }
    );
    let mut v2 = hex(V2_EXAMPLES[4]);
    v2[9] ^= 0x10; // a data byte
    assert!(matches!(
        decode(Protocol::V2, &v2),
        Decoded::Corrupt {
            id: 1,
            what: "CRC",
            consumed: 1,
            ..
        }
    ));
}

#[test]
fn impossible_lengths_are_corrupt_not_waited_for() {
    // Protocol 1.0 length 1 (< 2); protocol 2.0 length 0xFFFF.
    assert!(matches!(
        decode(Protocol::V1, &[0xFF, 0xFF, 3, 1, 0]),
        Decoded::Corrupt {
            id: 3,
            what: "length",
            ..
        }
    ));
    assert!(matches!(
        decode(Protocol::V2, &[0xFF, 0xFF, 0xFD, 0x00, 4, 0xFF, 0xFF]),
        Decoded::Corrupt {
            id: 4,
            what: "length",
            ..
        }
    ));
}

#[test]
fn oversized_requests_are_refused() {
    assert!(encode(Protocol::V1, 1, instruction::WRITE, &[0; 254]).is_err());
    assert!(encode(Protocol::V2, 1, instruction::WRITE, &[0; 2000]).is_err());
    assert!(Protocol::try_from(3).is_err());
}

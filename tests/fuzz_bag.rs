//! Fuzz target: the bag reader (`bag::reader`) and the typed decoding of the topics a
//! replay reads. Inputs are the seed bags `tests/fixtures/bags/fuzz_seed_{none,lz4,
//! bz2}.bag` (tests/scripts/make_fuzz_seed_bags.py) mutated record by record — header
//! fields (`op`, `size`, `compression`, `conn`, `count`, `index_pos`…) set to nasty
//! values, header and data lengths overridden, records dropped, duplicated and
//! swapped, the messages inside uncompressed chunks likewise — with `index_pos`
//! usually fixed up so that the reader gets past the header, and then often a few
//! raw byte mutations. See `fuzz_support` for the properties and `FUZZ_CASES`.
#![cfg(feature = "ros")]

mod fuzz_support;

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use fuzz_support::{Outcome, Target, mutate_bytes, names_one_of, nasty_u32, run};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use whole_body_servo::bag::input_timeline::{InputTimeline, InputTopics};
use whole_body_servo::bag::recorded_ticks::RecordedTick;
use whole_body_servo::bag::{BagError, BagFile, ReplayOptions, Timing, replay_bag};
use whole_body_servo::msgs::{diagnostic_msgs, geometry_msgs, std_msgs};

const VERSION_LINE: &[u8] = b"#ROSBAG V2.0\n";

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// One record: header fields and data, with optional raw length overrides.
#[derive(Debug, Clone)]
struct Record {
    fields: Vec<(Vec<u8>, Vec<u8>)>,
    data: Vec<u8>,
    header_len: Option<u32>,
    data_len: Option<u32>,
}

impl Record {
    fn field(&self, name: &[u8]) -> Option<&[u8]> {
        self.fields
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }

    fn op(&self) -> Option<u8> {
        self.field(b"op").and_then(|v| v.first().copied())
    }

    fn write(&self, out: &mut Vec<u8>) {
        let mut header = Vec::new();
        for (name, value) in &self.fields {
            let len = (name.len() + 1 + value.len()) as u32;
            header.extend(len.to_le_bytes());
            header.extend(name);
            header.push(b'=');
            header.extend(value);
        }
        out.extend(self.header_len.unwrap_or(header.len() as u32).to_le_bytes());
        out.extend(&header);
        out.extend(
            self.data_len
                .unwrap_or(self.data.len() as u32)
                .to_le_bytes(),
        );
        out.extend(&self.data);
    }
}

/// The records of `bytes`, up to the first that does not parse (earlier mutations may
/// have broken the data of a chunk).
fn parse_records(mut bytes: &[u8]) -> Vec<Record> {
    let mut records = Vec::new();
    let u32_at = |b: &[u8], at: usize| -> Option<usize> {
        Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?) as usize)
    };
    while let Some(record) = (|| {
        let header_len = u32_at(bytes, 0)?;
        let mut header = bytes.get(4..4 + header_len)?;
        let data_len = u32_at(bytes, 4 + header_len)?;
        let data = bytes
            .get(8 + header_len..8 + header_len + data_len)?
            .to_vec();
        let mut fields = Vec::new();
        while !header.is_empty() {
            let n = u32_at(header, 0)?;
            let field = header.get(4..4 + n)?;
            let eq = field.iter().position(|b| *b == b'=')?;
            fields.push((field[..eq].to_vec(), field[eq + 1..].to_vec()));
            header = &header[4 + n..];
        }
        Some((
            Record {
                fields,
                data,
                header_len: None,
                data_len: None,
            },
            8 + header_len + data_len,
        ))
    })() {
        records.push(record.0);
        bytes = &bytes[record.1..];
    }
    records
}

fn write_records(records: &[Record]) -> Vec<u8> {
    let mut out = Vec::new();
    for r in records {
        r.write(&mut out);
    }
    out
}

/// A seed bag as records: the bag header first.
#[derive(Debug, Clone)]
struct Seed {
    records: Vec<Record>,
}

fn seeds() -> Vec<Seed> {
    ["none", "lz4", "bz2"]
        .iter()
        .map(|codec| {
            let bytes =
                std::fs::read(repo(&format!("tests/fixtures/bags/fuzz_seed_{codec}.bag"))).unwrap();
            assert!(bytes.starts_with(VERSION_LINE));
            let records = parse_records(&bytes[VERSION_LINE.len()..]);
            // Round trip: the writer reproduces the file.
            let mut again = VERSION_LINE.to_vec();
            again.extend(write_records(&records));
            assert_eq!(again, bytes, "{codec}");
            Seed { records }
        })
        .collect()
}

fn nasty_field_value(rng: &mut ChaCha8Rng, name: &[u8], old: &[u8]) -> Vec<u8> {
    match name {
        b"op" => vec![[0u8, 1, 2, 3, 4, 5, 6, 7, 8, 0xff][rng.random_range(0..10)]],
        b"compression" => ["none", "lz4", "bz2", "zip", "", "NONE"][rng.random_range(0..6)]
            .as_bytes()
            .to_vec(),
        b"topic" | b"type" | b"md5sum" | b"callerid" => match rng.random_range(0..4) {
            0 => Vec::new(),
            1 => b"/joint_states".to_vec(),
            2 => b"sensor_msgs/JointState".to_vec(),
            _ => (0..rng.random_range(1..40)).map(|_| rng.random()).collect(),
        },
        _ => {
            // Numbers (u32, u64, time = 2 × u32): a nasty value of the same width,
            // sometimes another width.
            let width = if rng.random_bool(0.9) {
                old.len()
            } else {
                rng.random_range(0..12)
            };
            let mut v = Vec::new();
            while v.len() < width {
                v.extend(nasty_u32(rng, 1 << 20).to_le_bytes());
            }
            v.truncate(width);
            v
        }
    }
}

/// One header field of `record` set to a nasty value.
fn mutate_field(rng: &mut ChaCha8Rng, record: &mut Record) {
    if !record.fields.is_empty() {
        let f = rng.random_range(0..record.fields.len());
        let (name, old) = record.fields[f].clone();
        record.fields[f].1 = nasty_field_value(rng, &name, &old);
    }
}

/// One structure-aware mutation of `records` (the bag header is `records[0]`).
fn mutate_records(rng: &mut ChaCha8Rng, records: &mut Vec<Record>) {
    let n = records.len();
    let i = rng.random_range(0..n);
    match rng.random_range(0..9) {
        0 | 1 => mutate_field(rng, &mut records[i]),
        2 => {
            let r = &mut records[i];
            if !r.fields.is_empty() {
                let f = rng.random_range(0..r.fields.len());
                r.fields.remove(f);
            }
        }
        3 => records[i].header_len = Some(nasty_u32(rng, 64)),
        4 => records[i].data_len = Some(nasty_u32(rng, records[i].data.len())),
        5 if i > 0 => {
            records.remove(i);
        }
        6 => {
            let copy = records[i].clone();
            let to = rng.random_range(1..=records.len());
            records.insert(to, copy);
        }
        7 if n > 2 => {
            let j = rng.random_range(1..n);
            records.swap(i.max(1), j);
        }
        _ => {
            // Inside an uncompressed chunk: mutate its connection and message records.
            let chunks: Vec<usize> = (0..n)
                .filter(|&k| {
                    records[k].op() == Some(0x05)
                        && records[k].field(b"compression") == Some(b"none")
                })
                .collect();
            if chunks.is_empty() {
                mutate_bytes(rng, &mut records[i].data);
                return;
            }
            let k = chunks[rng.random_range(0..chunks.len())];
            let mut inner = parse_records(&records[k].data);
            if inner.is_empty() {
                return;
            }
            mutate_records_flat(rng, &mut inner);
            let data = write_records(&inner);
            // Keep the declared size right half the time, to get past that check.
            if rng.random_bool(0.5) {
                let size = (data.len() as u32).to_le_bytes().to_vec();
                if let Some(f) = records[k].fields.iter_mut().find(|(n, _)| n == b"size") {
                    f.1 = size;
                }
            }
            records[k].data = data;
        }
    }
}

/// Field, length, drop and duplicate mutations of the records in a chunk.
fn mutate_records_flat(rng: &mut ChaCha8Rng, records: &mut Vec<Record>) {
    let i = rng.random_range(0..records.len());
    match rng.random_range(0..6) {
        0 | 1 => mutate_field(rng, &mut records[i]),
        2 => records[i].data_len = Some(nasty_u32(rng, records[i].data.len())),
        3 => {
            records.remove(i);
        }
        4 => {
            let copy = records[i].clone();
            records.insert(rng.random_range(0..=records.len()), copy);
        }
        _ => mutate_bytes(rng, &mut records[i].data),
    }
}

/// Sets the bag header's `index_pos` to where the index section now starts (the first
/// connection or chunk-info record after the chunk section).
fn fix_index_pos(records: &mut [Record]) {
    let mut at = VERSION_LINE.len() as u64;
    let mut index_pos = None;
    for (k, r) in records.iter().enumerate() {
        if k > 0 && matches!(r.op(), Some(0x06 | 0x07)) && index_pos.is_none() {
            index_pos = Some(at);
        }
        let mut one = Vec::new();
        r.write(&mut one);
        at += one.len() as u64;
    }
    if let (Some(pos), Some(f)) = (
        index_pos,
        records[0]
            .fields
            .iter_mut()
            .find(|(n, _)| n == b"index_pos"),
    ) {
        f.1 = pos.to_le_bytes().to_vec();
    }
}

#[derive(Debug)]
struct Case {
    replay: bool,
    bytes: Vec<u8>,
}

thread_local! {
    static DIR: RefCell<Option<tempfile::TempDir>> = const { RefCell::new(None) };
}

fn case_path() -> PathBuf {
    DIR.with(|d| {
        d.borrow_mut()
            .get_or_insert_with(fuzz_support::scratch_dir)
            .path()
            .join("case.bag")
    })
}

fn check_error(e: &BagError, path: &Path) -> Result<Outcome, String> {
    let text = e.to_string();
    let name = path.display().to_string();
    if !text.contains(&name) || text.len() < name.len() + 10 {
        return Err(format!(
            "error does not name the bag and the problem: {text}"
        ));
    }
    names_one_of(
        &text,
        &[
            "record",
            "topic",
            "truncated",
            "not a ROS bag",
            "index",
            "chunk",
            "header",
            "type",
            "message",
        ],
    )
}

fn read_everything(path: &Path, replay: bool) -> Result<Outcome, String> {
    let bag = match BagFile::open(path) {
        Ok(b) => b,
        Err(e) => return check_error(&e, path),
    };
    let topics = InputTopics::for_node("/whole_body_servo", "~goal_pose");
    let decoded = InputTimeline::from_bag(&bag, &topics)
        .map(|_| ())
        .and_then(|()| {
            let diagnostics = bag.decode_topic::<diagnostic_msgs::DiagnosticArray>(
                "/whole_body_servo/diagnostics",
            )?;
            for (t, m) in &diagnostics {
                let _ = RecordedTick::parse(*t, m);
            }
            bag.decode_topic::<geometry_msgs::Twist>("/cmd_vel")?;
            bag.decode_topic::<std_msgs::String>("/whole_body_servo/parameters")?;
            Ok(())
        });
    if let Err(e) = decoded {
        return check_error(&e, path);
    }
    for m in bag.messages() {
        if bag.connection(m).is_none() {
            return Err(format!("message of unknown connection {}", m.connection));
        }
    }
    if replay {
        let options = ReplayOptions {
            config: Some(repo("config/mbot.yaml")),
            timing: Timing::Aligned,
            ..ReplayOptions::default()
        };
        if let Err(e) = replay_bag(&bag, &options) {
            if !matches!(e, BagError::Config(_)) {
                return check_error(&e, path);
            }
        }
    }
    Ok(Outcome::Accepted)
}

#[test]
fn fuzz_bag_reader() {
    let seeds = seeds();
    let target = Target::new("bag");
    run(
        &target,
        |rng| {
            let seed = rng.random_range(0..seeds.len());
            let mut records = seeds[seed].records.clone();
            for _ in 0..rng.random_range(1..=3) {
                mutate_records(rng, &mut records);
            }
            if rng.random_bool(0.8) {
                fix_index_pos(&mut records);
            }
            let mut bytes = VERSION_LINE.to_vec();
            bytes.extend(write_records(&records));
            if rng.random_bool(0.3) {
                mutate_bytes(rng, &mut bytes);
            }
            Case {
                replay: rng.random_ratio(1, 500),
                bytes,
            }
        },
        |case| {
            let path = case_path();
            std::fs::write(&path, &case.bytes).map_err(|e| e.to_string())?;
            read_everything(&path, case.replay)
        },
    );
}

#[test]
fn the_seed_bags_read_and_replay() {
    for seed in ["none", "lz4", "bz2"] {
        let path = repo(&format!("tests/fixtures/bags/fuzz_seed_{seed}.bag"));
        assert_eq!(
            read_everything(&path, true),
            Ok(Outcome::Accepted),
            "{seed}"
        );
        let bag = BagFile::open(&path).unwrap();
        assert!(bag.has_topic("/joint_states") && bag.has_topic("/tf_static"));
    }
}

/// `seed`'s records with `edit` applied, written to a file in `dir` (index_pos fixed).
fn edited_bag(dir: &Path, seed: &Seed, edit: impl FnOnce(&mut Vec<Record>)) -> PathBuf {
    let mut records = seed.records.clone();
    edit(&mut records);
    fix_index_pos(&mut records);
    let mut bytes = VERSION_LINE.to_vec();
    bytes.extend(write_records(&records));
    let path = dir.join("edited.bag");
    std::fs::write(&path, bytes).unwrap();
    path
}

fn set_size(record: &mut Record, size: u32) {
    let f = record
        .fields
        .iter_mut()
        .find(|(n, _)| n == b"size")
        .unwrap();
    f.1 = size.to_le_bytes().to_vec();
}

#[test]
fn regression_a_chunk_size_field_cannot_reserve_gigabytes() {
    // Found by the fuzzer (32 of 5000 cases of FUZZ_SEED=0 before the fix; minimised):
    // the rosbag crate reserves a compressed chunk's declared `size` (up to 4 GiB)
    // before decompressing. The reader now refuses sizes above MAX_CHUNK_SIZE and
    // 1000× the compressed bytes — in the chunk section, and in the index section,
    // where the crate decodes (and decompresses) a chunk record too (case 1502).
    let seeds = seeds();
    let dir = tempfile::tempdir().unwrap();
    for (codec, seed) in [("lz4", &seeds[1]), ("bz2", &seeds[2])] {
        let first_chunk =
            |records: &mut Vec<Record>| records.iter().position(|r| r.op() == Some(0x05)).unwrap();
        let path = edited_bag(dir.path(), seed, |records| {
            let k = first_chunk(records);
            set_size(&mut records[k], u32::MAX);
        });
        let e = BagFile::open(&path).unwrap_err();
        assert!(matches!(e, BagError::ChunkTooLarge { .. }), "{codec}: {e}");
        assert!(
            e.to_string()
                .contains("declare size 4294967295 uncompressed"),
            "{e}"
        );
        // A copy of that chunk after the index section starts.
        let path = edited_bag(dir.path(), seed, |records| {
            let k = first_chunk(records);
            let mut copy = records[k].clone();
            set_size(&mut copy, u32::MAX);
            let last = records.len();
            records.insert(last, copy);
        });
        let e = BagFile::open(&path).unwrap_err();
        assert!(matches!(e, BagError::ChunkTooLarge { .. }), "{codec}: {e}");
    }
    // The limit follows the compressed length: an honest chunk is far inside it.
    let bag = BagFile::open(repo("tests/fixtures/bags/fuzz_seed_bz2.bag")).unwrap();
    assert!(!bag.messages().is_empty());
}

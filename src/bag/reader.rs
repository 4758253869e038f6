//! [`BagFile`]: all messages of a ROS 1 bag (format 2.0; uncompressed, lz4 and bz2
//! chunks) read with the `rosbag` crate, with their connections, in record-time order;
//! [`BagFile::decode`] checks the connection's type and md5sum against the generated
//! message's and decodes the bytes with `T::decode` (bag records carry no length
//! prefix, so not `decode_slice`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rosbag::{ChunkRecord, MessageRecord, RosBag};

use super::error::BagError;
use super::wire_check;
use crate::servo::Stamp;

const VERSION_LINE: &[u8] = b"#ROSBAG V2.0\n";

/// The most bytes a compressed chunk may declare it holds uncompressed: 256 MiB,
/// and at most [`MAX_COMPRESSION_RATIO`] times its compressed size. The `rosbag`
/// crate reserves the declared size before decompressing, so a corrupt `size` field
/// (up to 4 GiB) would otherwise be one huge allocation. Recorders write chunks of
/// about 768 KiB (`--chunksize`), larger only for a single larger message.
pub const MAX_CHUNK_SIZE: u64 = 256 << 20;

/// See [`MAX_CHUNK_SIZE`]: lz4 cannot exceed 255:1; bz2 can (long runs), but not on
/// recorded messages.
pub const MAX_COMPRESSION_RATIO: u64 = 1000;

/// The `name=value` fields of a record header; `None` for a malformed one.
fn header_fields(header: &[u8]) -> Option<Vec<(&[u8], &[u8])>> {
    let mut fields = Vec::new();
    let mut rest = header;
    while !rest.is_empty() {
        let n = u32::from_le_bytes(rest.get(..4)?.try_into().ok()?) as usize;
        let field = rest.get(4..4 + n)?;
        let eq = field.iter().position(|b| *b == b'=')?;
        fields.push((&field[..eq], &field[eq + 1..]));
        rest = &rest[4 + n..];
    }
    Some(fields)
}

/// Little-endian `u32` at `at` of `bytes`, as `usize`.
fn u32_at(bytes: &[u8], at: usize) -> Option<usize> {
    let b: [u8; 4] = bytes.get(at..at.checked_add(4)?)?.try_into().ok()?;
    Some(u32::from_le_bytes(b) as usize)
}

/// Checks the `size` of every compressed chunk record in `bytes[start..end]` against
/// [`MAX_CHUNK_SIZE`], descending into uncompressed chunks (the `rosbag` crate decodes
/// — and decompresses — a chunk record wherever it finds one: in the chunk section,
/// in the index section and inside a chunk). Records that do not parse are left to
/// the reader, which names them. Not covered: a chunk record inside the data of a
/// compressed chunk, which only decompressing could show.
fn check_chunk_sizes(path: &Path, bytes: &[u8], start: usize, end: usize) -> Result<(), BagError> {
    let mut at = start;
    while at < end {
        let Some(header_len) = u32_at(bytes, at) else {
            return Ok(());
        };
        let header_end = at + 4 + header_len;
        let (Some(header), Some(data_len)) =
            (bytes.get(at + 4..header_end), u32_at(bytes, header_end))
        else {
            return Ok(());
        };
        let Some(fields) = header_fields(header) else {
            return Ok(());
        };
        let field = |name: &[u8]| fields.iter().find(|(n, _)| *n == name).map(|(_, v)| *v);
        let data_start = header_end + 4;
        let data_end = data_start + data_len;
        if field(b"op") == Some(&[0x05]) {
            let size = field(b"size")
                .and_then(|v| <[u8; 4]>::try_from(v).ok())
                .map(u32::from_le_bytes);
            match (field(b"compression"), size) {
                (Some(b"none"), _) => {
                    check_chunk_sizes(path, bytes, data_start, data_end.min(end))?
                }
                (_, Some(size)) => {
                    let limit = MAX_CHUNK_SIZE.min(MAX_COMPRESSION_RATIO * data_len as u64);
                    if u64::from(size) > limit {
                        return Err(BagError::ChunkTooLarge {
                            path: path.to_path_buf(),
                            offset: at,
                            compressed: data_len,
                            size,
                            limit,
                        });
                    }
                }
                _ => {}
            }
        }
        at = data_end;
    }
    Ok(())
}

/// A connection record: one topic with its message type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connection {
    /// The topic name.
    pub topic: String,
    /// The message type (`pkg/Name`).
    pub kind: String,
    /// The type's md5sum (32 hex digits).
    pub md5sum: String,
}

/// One message: its topic's connection, record time and serialised bytes.
#[derive(Debug, Clone)]
pub struct BagMessage {
    /// Connection id (key of [`BagFile::connections`]).
    pub connection: u32,
    /// The time the recorder received it (ROS clock of the recording).
    pub time: Stamp,
    /// The serialised message (ROS 1 wire format, no length prefix).
    pub data: Vec<u8>,
}

/// A bag read into memory.
#[derive(Debug, Clone)]
pub struct BagFile {
    path: PathBuf,
    connections: BTreeMap<u32, Connection>,
    messages: Vec<BagMessage>,
}

fn hex(md5: &[u8; 16]) -> String {
    md5.iter().map(|b| format!("{b:02x}")).collect()
}

/// `index_pos` from the bag header record, checked against the file's length; the
/// chunk section's sizes ([`check_chunk_sizes`]).
fn check_header(path: &Path, bytes: &[u8]) -> Result<(), BagError> {
    let not_a_bag = |reason: &str| BagError::NotABag {
        path: path.to_path_buf(),
        reason: reason.to_owned(),
    };
    if !bytes.starts_with(VERSION_LINE) {
        return Err(not_a_bag("the file does not start with '#ROSBAG V2.0'"));
    }
    let u32_at = |at: usize| u32_at(bytes, at);
    let truncated = |reason: String| BagError::Truncated {
        path: path.to_path_buf(),
        reason,
    };
    let start = VERSION_LINE.len();
    let header_len = u32_at(start).ok_or_else(|| truncated("no bag header record".into()))?;
    let header = bytes
        .get(start + 4..start + 4 + header_len)
        .ok_or_else(|| truncated("the bag header record is cut short".into()))?;
    let fields = header_fields(header).ok_or_else(|| not_a_bag("malformed bag header record"))?;
    let index_pos = fields
        .iter()
        .find(|(name, _)| *name == b"index_pos")
        .ok_or_else(|| not_a_bag("no index_pos in the bag header"))?
        .1;
    let index_pos = u64::from_le_bytes(
        index_pos
            .try_into()
            .map_err(|_| not_a_bag("malformed index_pos in the bag header"))?,
    );
    let data_len = u32_at(start + 4 + header_len)
        .ok_or_else(|| truncated("the bag header record is cut short".into()))?;
    let chunks_start = (start + 8 + header_len + data_len) as u64;
    if index_pos == 0 {
        return Err(BagError::NotABag {
            path: path.to_path_buf(),
            reason: "the bag is not indexed (its recorder did not close it): `rosbag reindex` it"
                .into(),
        });
    }
    let len = bytes.len() as u64;
    if index_pos > len || chunks_start > len {
        return Err(truncated(format!(
            "its index starts at byte {index_pos} but the file has {len} bytes"
        )));
    }
    if index_pos < chunks_start {
        return Err(not_a_bag("index_pos points into the bag header"));
    }
    // Both within the file's length, checked above. The sections are walked apart:
    // the reader starts the index section's records at `index_pos`.
    check_chunk_sizes(path, bytes, chunks_start as usize, index_pos as usize)?;
    check_chunk_sizes(path, bytes, index_pos as usize, bytes.len())
}

impl BagFile {
    /// Reads every message of the bag at `path`.
    ///
    /// # Errors
    /// [`BagError::Io`], [`BagError::NotABag`], [`BagError::Truncated`],
    /// [`BagError::Corrupt`] (a malformed record or chunk, e.g. bad compressed data),
    /// [`BagError::ChunkTooLarge`].
    pub fn open(path: impl AsRef<Path>) -> Result<Self, BagError> {
        let path = path.as_ref().to_path_buf();
        let bytes = std::fs::read(&path).map_err(|source| BagError::Io {
            path: path.clone(),
            source,
        })?;
        check_header(&path, &bytes)?;
        drop(bytes);
        let bag = RosBag::new(&path).map_err(|e| BagError::NotABag {
            path: path.clone(),
            reason: e.to_string(),
        })?;
        let corrupt = |record: usize, e: rosbag::Error| BagError::Corrupt {
            path: path.clone(),
            record,
            reason: e
                .to_string()
                .trim_start_matches("rosbag::Error: ")
                .to_owned(),
        };
        let mut connections = BTreeMap::new();
        let mut messages = Vec::new();
        for (record, item) in bag.chunk_records().enumerate() {
            let ChunkRecord::Chunk(chunk) = item.map_err(|e| corrupt(record, e))? else {
                continue;
            };
            for message in chunk.messages() {
                match message.map_err(|e| corrupt(record, e))? {
                    MessageRecord::Connection(c) => {
                        connections.insert(
                            c.id,
                            Connection {
                                topic: c.topic.to_owned(),
                                kind: c.tp.to_owned(),
                                md5sum: hex(&c.md5sum),
                            },
                        );
                    }
                    MessageRecord::MessageData(m) => {
                        if !connections.contains_key(&m.conn_id) {
                            return Err(BagError::Corrupt {
                                path: path.clone(),
                                record,
                                reason: format!(
                                    "message of connection {} before its connection record",
                                    m.conn_id
                                ),
                            });
                        }
                        messages.push(BagMessage {
                            connection: m.conn_id,
                            time: Stamp::from_nanos(m.time),
                            data: m.data.to_vec(),
                        });
                    }
                }
            }
        }
        if let Some(Err(e)) = bag.index_records().find(Result::is_err) {
            return Err(BagError::Truncated {
                path: path.clone(),
                reason: format!("the index section is unreadable: {e}"),
            });
        }
        // Recorders write in arrival order; a stable sort keeps it for equal times.
        messages.sort_by_key(|m| m.time);
        Ok(Self {
            path,
            connections,
            messages,
        })
    }

    /// The bag's path.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Connections by id.
    #[must_use]
    pub fn connections(&self) -> &BTreeMap<u32, Connection> {
        &self.connections
    }

    /// All messages in record-time order.
    #[must_use]
    pub fn messages(&self) -> &[BagMessage] {
        &self.messages
    }

    /// The connection of `message`.
    #[must_use]
    pub fn connection(&self, message: &BagMessage) -> Option<&Connection> {
        self.connections.get(&message.connection)
    }

    /// The topics in the bag with their types, sorted, as `topic (type)` text.
    #[must_use]
    pub fn topics_text(&self) -> String {
        let mut topics: Vec<String> = self
            .connections
            .values()
            .map(|c| format!("{} ({})", c.topic, c.kind))
            .collect();
        topics.sort();
        topics.dedup();
        if topics.is_empty() {
            "none".into()
        } else {
            topics.join(", ")
        }
    }

    /// Whether the bag has messages on `topic`.
    #[must_use]
    pub fn has_topic(&self, topic: &str) -> bool {
        let ids: Vec<u32> = self
            .connections
            .iter()
            .filter(|(_, c)| c.topic == topic)
            .map(|(id, _)| *id)
            .collect();
        self.messages.iter().any(|m| ids.contains(&m.connection))
    }

    /// Checks that every connection on `topic` carries `T`.
    ///
    /// # Errors
    /// [`BagError::WrongType`] naming the expected and found type and md5sum.
    pub fn check_type<T: rosrust::Message>(&self, topic: &str) -> Result<(), BagError> {
        for c in self.connections.values().filter(|c| c.topic == topic) {
            let (expected, expected_md5) = (T::msg_type(), T::md5sum());
            if c.kind != expected || (c.md5sum != expected_md5 && c.md5sum != "*") {
                return Err(BagError::WrongType {
                    path: self.path.clone(),
                    topic: topic.to_owned(),
                    expected: format!("{expected} (md5sum {expected_md5})"),
                    found: format!("{} (md5sum {})", c.kind, c.md5sum),
                });
            }
        }
        Ok(())
    }

    /// The messages on `topic` decoded as `T`, with their record times, after
    /// [`Self::check_type`].
    ///
    /// # Errors
    /// [`BagError::WrongType`]; [`BagError::Decode`] for bytes that are not a `T`.
    pub fn decode_topic<T: rosrust::Message>(
        &self,
        topic: &str,
    ) -> Result<Vec<(Stamp, T)>, BagError> {
        self.check_type::<T>(topic)?;
        let kind = T::msg_type();
        let mut out = Vec::new();
        for message in &self.messages {
            if self.connection(message).is_none_or(|c| c.topic != topic) {
                continue;
            }
            let index = out.len();
            let decoded = wire_check::check(&kind, &message.data)
                .and_then(|()| T::decode(message.data.as_slice()).map_err(|e| e.to_string()));
            match decoded {
                Ok(value) => out.push((message.time, value)),
                Err(reason) => {
                    return Err(BagError::Decode {
                        path: self.path.clone(),
                        topic: topic.to_owned(),
                        kind,
                        index,
                        time: message.time,
                        reason,
                    });
                }
            }
        }
        Ok(out)
    }
}

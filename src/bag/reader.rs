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
use crate::ros::Stamp;

const VERSION_LINE: &[u8] = b"#ROSBAG V2.0\n";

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

/// `index_pos` from the bag header record, checked against the file's length.
fn check_header(path: &Path, bytes: &[u8]) -> Result<(), BagError> {
    let not_a_bag = |reason: &str| BagError::NotABag {
        path: path.to_path_buf(),
        reason: reason.to_owned(),
    };
    if !bytes.starts_with(VERSION_LINE) {
        return Err(not_a_bag("the file does not start with '#ROSBAG V2.0'"));
    }
    let u32_at = |at: usize| -> Option<usize> {
        let b: [u8; 4] = bytes.get(at..at + 4)?.try_into().ok()?;
        Some(u32::from_le_bytes(b) as usize)
    };
    let truncated = |reason: String| BagError::Truncated {
        path: path.to_path_buf(),
        reason,
    };
    let start = VERSION_LINE.len();
    let header_len = u32_at(start).ok_or_else(|| truncated("no bag header record".into()))?;
    let header = bytes
        .get(start + 4..start + 4 + header_len)
        .ok_or_else(|| truncated("the bag header record is cut short".into()))?;
    let mut index_pos = None;
    let mut rest = header;
    while rest.len() >= 4 {
        let n = u32::from_le_bytes([rest[0], rest[1], rest[2], rest[3]]) as usize;
        let Some(field) = rest.get(4..4 + n) else {
            return Err(not_a_bag("malformed bag header record"));
        };
        if let Some(value) = field.strip_prefix(b"index_pos=") {
            let value: [u8; 8] = value
                .try_into()
                .map_err(|_| not_a_bag("malformed index_pos in the bag header"))?;
            index_pos = Some(u64::from_le_bytes(value));
        }
        rest = &rest[4 + n..];
    }
    let index_pos = index_pos.ok_or_else(|| not_a_bag("no index_pos in the bag header"))?;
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
    Ok(())
}

impl BagFile {
    /// Reads every message of the bag at `path`.
    ///
    /// # Errors
    /// [`BagError::Io`], [`BagError::NotABag`], [`BagError::Truncated`],
    /// [`BagError::Corrupt`] (a malformed record or chunk, e.g. bad compressed data).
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

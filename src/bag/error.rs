//! [`BagError`]: why a bag cannot be replayed, naming the bag, the topic, the message
//! type and the place in the file.

use std::path::PathBuf;

use crate::servo::Stamp;

/// Why a bag could not be read, decoded or replayed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BagError {
    /// The file could not be opened or read.
    #[error("{path}: cannot read the bag: {source}", path = path.display())]
    Io {
        /// The bag.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a ROS bag of format 2.0.
    #[error("{path}: not a ROS bag (format 2.0): {reason}", path = path.display())]
    NotABag {
        /// The bag.
        path: PathBuf,
        /// What was found.
        reason: String,
    },
    /// The file ends before its records do (a copy cut short, a recorder killed).
    #[error("{path}: truncated bag: {reason}", path = path.display())]
    Truncated {
        /// The bag.
        path: PathBuf,
        /// What is missing.
        reason: String,
    },
    /// A record of the chunk section is malformed (bad header, bad compressed data).
    #[error("{path}: corrupt bag, chunk section record {record}: {reason}", path = path.display())]
    Corrupt {
        /// The bag.
        path: PathBuf,
        /// Index of the chunk-section record (0-based).
        record: usize,
        /// The reader's error.
        reason: String,
    },
    /// A compressed chunk declares more uncompressed bytes than a chunk may hold
    /// ([`crate::bag::reader::MAX_CHUNK_SIZE`]): a corrupt `size` field, refused before
    /// anything is reserved for it.
    #[error(
        "{path}: corrupt bag, chunk record at byte {offset}: {compressed} compressed bytes \
         declare size {size} uncompressed, more than the {limit} bytes a chunk may hold",
        path = path.display()
    )]
    ChunkTooLarge {
        /// The bag.
        path: PathBuf,
        /// Byte offset of the chunk record in the file.
        offset: usize,
        /// Its compressed data length.
        compressed: usize,
        /// The uncompressed size it declares.
        size: u32,
        /// The most it may declare.
        limit: u64,
    },
    /// A topic the replay reads carries another message type than it expects.
    #[error(
        "{path}: topic {topic}: expected message type {expected}, found {found}",
        path = path.display()
    )]
    WrongType {
        /// The bag.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The type the replay decodes, with its md5sum: `pkg/Name (md5sum …)`.
        expected: String,
        /// The connection's `type` and `md5sum`, same layout.
        found: String,
    },
    /// A message's bytes do not decode as its type.
    #[error(
        "{path}: topic {topic} ({kind}), message {index} recorded at {time}: cannot decode: {reason}",
        path = path.display()
    )]
    Decode {
        /// The bag.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The message type.
        kind: String,
        /// Index of the message on its topic (0-based).
        index: usize,
        /// Its record time.
        time: Stamp,
        /// What is wrong.
        reason: String,
    },
    /// The bag lacks a topic the replay needs.
    #[error("{path}: {reason} (topics in the bag: {found})", path = path.display())]
    MissingTopics {
        /// The bag.
        path: PathBuf,
        /// What is missing.
        reason: String,
        /// The topics the bag has.
        found: String,
    },
    /// A `~diagnostics` message lacks a key exact replay needs, or has a bad value.
    #[error(
        "{path}: {topic} at {time}: {reason} (record with this version of the node, or use --timing aligned)",
        path = path.display()
    )]
    Diagnostics {
        /// The bag.
        path: PathBuf,
        /// The diagnostics topic.
        topic: String,
        /// The message's record time.
        time: Stamp,
        /// What is wrong.
        reason: String,
    },
    /// The inputs' dense span needs more ticks than a time-aligned replay runs.
    #[error(
        "{path}: the inputs span {span:.1} s, {ticks} ticks at the control rate, more than \
         the {max} a time-aligned replay runs (cut the bag with rosbag filter, or use a \
         lower --set rate=…)",
        path = path.display()
    )]
    TooLong {
        /// The bag.
        path: PathBuf,
        /// Seconds of the dense span.
        span: f64,
        /// Ticks it needs.
        ticks: u128,
        /// [`crate::bag::replay::MAX_ALIGNED_TICKS`].
        max: u32,
    },
    /// The replay's configuration (parameters, robot model, options) is invalid.
    #[error("{0}")]
    Config(String),
    /// The output (CSV, JSON) could not be written.
    #[error("{path}: cannot write: {reason}", path = path.display())]
    Output {
        /// The output file.
        path: PathBuf,
        /// The error.
        reason: String,
    },
}

impl BagError {
    /// Whether the user's input (options, configuration) is at fault: exit code 2.
    #[must_use]
    pub fn is_usage_error(&self) -> bool {
        matches!(self, Self::Config(_))
    }
}

//! Errors of the bag reader and writer.

use std::path::PathBuf;

/// What went wrong reading or writing a rosbag2 bag.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// A file could not be read, created or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The MCAP library refused a record while writing (or the file is not MCAP at all).
    #[error("{}: MCAP error: {source}", path.display())]
    Mcap {
        /// The `.mcap` file.
        path: PathBuf,
        /// The library's error.
        source: mcap::McapError,
    },
    /// `metadata.yaml` is not valid YAML or lacks a required key.
    #[error("{}: invalid rosbag2 metadata: {reason}", path.display())]
    Metadata {
        /// The `metadata.yaml` file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A bag directory holds no `.mcap` file.
    #[error("{}: no .mcap file in this bag directory", path.display())]
    NoMcapFile {
        /// The directory.
        path: PathBuf,
    },
    /// The path is neither a bag directory nor an `.mcap` file.
    #[error("{}: not a rosbag2 directory or .mcap file", path.display())]
    NotABag {
        /// The path.
        path: PathBuf,
    },
    /// The output bag already exists and overwriting was not requested.
    #[error("{}: already exists (refusing to overwrite)", path.display())]
    AlreadyExists {
        /// The existing file.
        path: PathBuf,
    },
    /// A topic was added twice.
    #[error("topic {topic} was already added to this bag")]
    DuplicateTopic {
        /// Topic name.
        topic: String,
    },
    /// A message was written to a topic id this writer never handed out.
    #[error("unknown topic id {0}")]
    UnknownTopic(usize),
    /// A message of one type was written to a topic of another.
    #[error("topic {topic} carries {expected}, not {got}")]
    TypeMismatch {
        /// Topic name.
        topic: String,
        /// The topic's type.
        expected: &'static str,
        /// The message's type.
        got: &'static str,
    },
    /// The topic name is not a valid ROS 2 topic name.
    #[error("invalid topic name {0:?} (must start with '/' and be non-empty)")]
    InvalidTopic(String),
}

//! rosbag2 MCAP bags: a writer ([`BagWriter`]) that produces what rosbag2 produces, a reader
//! ([`read_bag`]) that copes with what real recorders write (compressed or not, indexed or not,
//! truncated), pose extraction ([`poses`]) and a small `t,x,y,z` CSV reader/writer ([`csv`]).

pub mod csv;
pub mod error;
pub mod framing;
pub mod metadata;
pub mod poses;
pub mod qos;
pub mod reader;
pub mod writer;

pub use error::BagError;
pub use metadata::{BagMetadata, TopicMeta};
pub use poses::{extract_poses, PoseExtraction, PoseFilter, PoseKind, PoseRecord};
pub use qos::{Durability, History, Qos, Reliability};
pub use reader::{read_bag, read_mcap_bytes, Bag, Channel, McapContents, Message, MetadataRecord};
pub use writer::{BagWriter, ChunkCompression, TopicId, WriterOptions, WrittenBag};

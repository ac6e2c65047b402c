//! Writes rosbag2 bag directories: `metadata.yaml` plus one `.mcap` file laid out as rosbag2
//! writes it (profile `ros2`, `ros2msg` schemas with the full dependency text, `cdr` channels
//! with `offered_qos_profiles` and `topic_type_hash` metadata, zstd chunks with message
//! indexes and a summary, and a Metadata record `rosbag2` holding the metadata).
//!
//! ```no_run
//! use obstacle_forecaster::bag::{BagWriter, Qos, WriterOptions};
//! use obstacle_forecaster::msgs::geometry_msgs::PoseStamped;
//! let mut w = BagWriter::create("out_bag", &WriterOptions::default())?;
//! let pose = w.add_topic::<PoseStamped>("/uav/pose", &Qos::default())?;
//! w.write(pose, 1_000_000_000, &PoseStamped::default())?;
//! w.finish()?;
//! # Ok::<(), obstacle_forecaster::bag::BagError>(())
//! ```

use super::error::BagError;
use super::metadata::{BagMetadata, TopicMeta};
use super::qos::{qos_profiles_yaml, Qos};
use crate::msgs::{encode_cdr, RosMsg};
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Chunk compression.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChunkCompression {
    /// zstd (rosbag2's default for MCAP).
    Zstd,
    /// LZ4 frames.
    Lz4,
    /// Uncompressed chunks.
    None,
}

/// How to write a bag.
#[derive(Clone, Debug)]
pub struct WriterOptions {
    /// Chunk compression (default zstd).
    pub compression: ChunkCompression,
    /// Target uncompressed chunk size, bytes (default 768 KiB, libmcap's default in rosbag2).
    pub chunk_size: u64,
    /// Replace an existing `metadata.yaml` / `.mcap` in the directory (default: refuse).
    pub overwrite: bool,
    /// `ros_distro` written to the metadata (default `jazzy`).
    pub ros_distro: String,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            compression: ChunkCompression::Zstd,
            chunk_size: 768 * 1024,
            overwrite: false,
            ros_distro: "jazzy".into(),
        }
    }
}

/// A topic handle returned by [`BagWriter::add_topic`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TopicId(usize);

struct TopicState {
    name: String,
    type_name: &'static str,
    channel_id: u16,
    qos: String,
    hash: String,
    count: u64,
}

/// What [`BagWriter::finish`] wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct WrittenBag {
    /// The bag directory.
    pub dir: PathBuf,
    /// The `.mcap` file inside it.
    pub mcap: PathBuf,
    /// The metadata written to `metadata.yaml` and the `rosbag2` Metadata record.
    pub metadata: BagMetadata,
}

/// Writer of one rosbag2 bag directory. Call [`BagWriter::finish`] at the end: without it the
/// `.mcap` file is still closed properly when the writer is dropped, but `metadata.yaml` is not
/// written.
pub struct BagWriter {
    dir: PathBuf,
    mcap_path: PathBuf,
    file_name: String,
    ros_distro: String,
    writer: mcap::Writer<BufWriter<File>>,
    topics: Vec<TopicState>,
    schema_ids: HashMap<&'static str, u16>,
    first_ns: Option<u64>,
    last_ns: u64,
}

/// Checks a topic name the way rcl does, loosely: starts with `/`, then letters, digits, `_`
/// and `/`, no empty tokens, no token starting with a digit.
fn valid_topic(topic: &str) -> bool {
    let Some(rest) = topic.strip_prefix('/') else {
        return false;
    };
    !rest.is_empty()
        && rest.split('/').all(|tok| {
            !tok.is_empty()
                && !tok.starts_with(|c: char| c.is_ascii_digit())
                && tok.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        })
}

impl BagWriter {
    /// Creates the bag directory `dir` (and its parents) and the `.mcap` file
    /// `<dir name>_0.mcap` inside it, as `ros2 bag record -o dir` does.
    pub fn create(dir: impl AsRef<Path>, opts: &WriterOptions) -> Result<Self, BagError> {
        let dir = dir.as_ref().to_path_buf();
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| BagError::Io { path, source }
        };
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        let stem = dir
            .canonicalize()
            .ok()
            .and_then(|d| d.file_name().map(|n| n.to_string_lossy().into_owned()))
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| "bag".to_string());
        let file_name = format!("{stem}_0.mcap");
        let mcap_path = dir.join(&file_name);
        let yaml_path = dir.join("metadata.yaml");
        for p in [&mcap_path, &yaml_path] {
            if p.exists() {
                if opts.overwrite {
                    std::fs::remove_file(p).map_err(io(p))?;
                } else {
                    return Err(BagError::AlreadyExists { path: p.clone() });
                }
            }
        }
        let file = File::create(&mcap_path).map_err(io(&mcap_path))?;
        let compression = match opts.compression {
            ChunkCompression::Zstd => Some(mcap::Compression::Zstd),
            ChunkCompression::Lz4 => Some(mcap::Compression::Lz4),
            ChunkCompression::None => None,
        };
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(format!(
                "obstacle_forecaster {}; mcap-rs",
                env!("CARGO_PKG_VERSION")
            ))
            .compression(compression)
            .chunk_size(Some(opts.chunk_size))
            .compression_threads(0)
            .create(BufWriter::new(file))
            .map_err(|source| BagError::Mcap {
                path: mcap_path.clone(),
                source,
            })?;
        Ok(BagWriter {
            dir,
            mcap_path,
            file_name,
            ros_distro: opts.ros_distro.clone(),
            writer,
            topics: Vec::new(),
            schema_ids: HashMap::new(),
            first_ns: None,
            last_ns: 0,
        })
    }

    fn mcap_err(&self) -> impl Fn(mcap::McapError) -> BagError + '_ {
        move |source| BagError::Mcap {
            path: self.mcap_path.clone(),
            source,
        }
    }

    /// Adds a topic carrying `T` with one offered QoS profile. The schema is written once per
    /// type; the channel gets `offered_qos_profiles` and `topic_type_hash` metadata.
    pub fn add_topic<T: RosMsg>(&mut self, topic: &str, qos: &Qos) -> Result<TopicId, BagError> {
        if !valid_topic(topic) {
            return Err(BagError::InvalidTopic(topic.to_string()));
        }
        if self.topics.iter().any(|t| t.name == topic) {
            return Err(BagError::DuplicateTopic {
                topic: topic.to_string(),
            });
        }
        let type_name = T::type_name();
        let schema_id = match self.schema_ids.get(type_name) {
            Some(&id) => id,
            None => {
                let text = T::schema_text();
                let id = self
                    .writer
                    .add_schema(type_name, "ros2msg", text.as_bytes())
                    .map_err(|source| BagError::Mcap {
                        path: self.mcap_path.clone(),
                        source,
                    })?;
                self.schema_ids.insert(type_name, id);
                id
            }
        };
        let qos = qos_profiles_yaml(std::slice::from_ref(qos));
        let hash = T::type_hash();
        let mut meta = BTreeMap::new();
        meta.insert("offered_qos_profiles".to_string(), qos.clone());
        meta.insert("topic_type_hash".to_string(), hash.clone());
        let channel_id = self
            .writer
            .add_channel(schema_id, topic, "cdr", &meta)
            .map_err(|source| BagError::Mcap {
                path: self.mcap_path.clone(),
                source,
            })?;
        self.topics.push(TopicState {
            name: topic.to_string(),
            type_name,
            channel_id,
            qos,
            hash,
            count: 0,
        });
        Ok(TopicId(self.topics.len() - 1))
    }

    /// Writes `msg` on `topic` received at `log_time_ns` (ns since the epoch; publish time is the
    /// same). Messages may come in any order; readers sort by log time.
    pub fn write<T: RosMsg>(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        msg: &T,
    ) -> Result<(), BagError> {
        self.write_with_publish_time(topic, log_time_ns, log_time_ns, msg)
    }

    /// Like [`BagWriter::write`] with a separate publish time, ns.
    pub fn write_with_publish_time<T: RosMsg>(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        publish_time_ns: u64,
        msg: &T,
    ) -> Result<(), BagError> {
        let t = self
            .topics
            .get(topic.0)
            .ok_or(BagError::UnknownTopic(topic.0))?;
        if t.type_name != T::type_name() {
            return Err(BagError::TypeMismatch {
                topic: t.name.clone(),
                expected: t.type_name,
                got: T::type_name(),
            });
        }
        self.write_cdr(topic, log_time_ns, publish_time_ns, &encode_cdr(msg))
    }

    /// Writes an already serialized CDR payload (with its encapsulation header) on `topic`.
    pub fn write_cdr(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        publish_time_ns: u64,
        cdr: &[u8],
    ) -> Result<(), BagError> {
        let t = self
            .topics
            .get_mut(topic.0)
            .ok_or(BagError::UnknownTopic(topic.0))?;
        let header = mcap::records::MessageHeader {
            channel_id: t.channel_id,
            sequence: (t.count as u32).wrapping_add(1),
            log_time: log_time_ns,
            publish_time: publish_time_ns,
        };
        t.count += 1;
        self.first_ns = Some(self.first_ns.map_or(log_time_ns, |f| f.min(log_time_ns)));
        self.last_ns = self.last_ns.max(log_time_ns);
        let path = self.mcap_path.clone();
        self.writer
            .write_to_known_channel(&header, cdr)
            .map_err(|source| BagError::Mcap { path, source })
    }

    /// The metadata as it stands now.
    pub fn metadata(&self) -> BagMetadata {
        let first = self.first_ns.unwrap_or(0);
        BagMetadata {
            file: self.file_name.clone(),
            starting_time_ns: first,
            duration_ns: if self.first_ns.is_some() {
                self.last_ns - first
            } else {
                0
            },
            message_count: self.topics.iter().map(|t| t.count).sum(),
            topics: self
                .topics
                .iter()
                .map(|t| TopicMeta {
                    name: t.name.clone(),
                    type_name: t.type_name.to_string(),
                    offered_qos_profiles: t.qos.clone(),
                    type_description_hash: t.hash.clone(),
                    message_count: t.count,
                })
                .collect(),
            ros_distro: self.ros_distro.clone(),
        }
    }

    /// Writes the `rosbag2` Metadata record and the summary, closes the `.mcap` file and writes
    /// `metadata.yaml`.
    pub fn finish(mut self) -> Result<WrittenBag, BagError> {
        let metadata = self.metadata();
        let mut map = BTreeMap::new();
        map.insert("serialized_metadata".to_string(), metadata.body_yaml());
        let record = mcap::records::Metadata {
            name: "rosbag2".into(),
            metadata: map,
        };
        self.writer
            .write_metadata(&record)
            .map_err(self.mcap_err())?;
        self.writer.finish().map_err(self.mcap_err())?;
        let yaml_path = self.dir.join("metadata.yaml");
        std::fs::write(&yaml_path, metadata.file_yaml()).map_err(|source| BagError::Io {
            path: yaml_path.clone(),
            source,
        })?;
        Ok(WrittenBag {
            dir: self.dir.clone(),
            mcap: self.mcap_path.clone(),
            metadata,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn misuse_is_an_error() {
        use crate::msgs::geometry_msgs::{PointStamped, PoseStamped};
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("b");
        let mut w = BagWriter::create(&dir, &WriterOptions::default()).unwrap();
        let t = w.add_topic::<PoseStamped>("/p", &Qos::default()).unwrap();
        assert!(matches!(
            w.add_topic::<PoseStamped>("/p", &Qos::default()),
            Err(BagError::DuplicateTopic { .. })
        ));
        assert!(matches!(
            w.add_topic::<PoseStamped>("p", &Qos::default()),
            Err(BagError::InvalidTopic(_))
        ));
        let e = w.write(t, 0, &PointStamped::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "topic /p carries geometry_msgs/msg/PoseStamped, not geometry_msgs/msg/PointStamped"
        );
        assert!(matches!(
            w.write(TopicId(9), 0, &PoseStamped::default()),
            Err(BagError::UnknownTopic(9))
        ));
        w.finish().unwrap();
        assert!(matches!(
            BagWriter::create(&dir, &WriterOptions::default()),
            Err(BagError::AlreadyExists { .. })
        ));
        let opts = WriterOptions {
            overwrite: true,
            ..Default::default()
        };
        BagWriter::create(&dir, &opts).unwrap().finish().unwrap();
        let yaml = std::fs::read_to_string(dir.join("metadata.yaml")).unwrap();
        assert!(yaml.contains("message_count: 0"), "{yaml}");
    }

    #[test]
    fn topic_names() {
        assert!(valid_topic("/uav/pose"));
        assert!(valid_topic("/a_1"));
        assert!(!valid_topic("uav"));
        assert!(!valid_topic("/"));
        assert!(!valid_topic("/a//b"));
        assert!(!valid_topic("/1a"));
        assert!(!valid_topic("/a b"));
    }
}

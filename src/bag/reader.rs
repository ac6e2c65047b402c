//! Reads rosbag2 MCAP recordings the way real recorders leave them: a bag directory (with or
//! without `metadata.yaml`) or a bare `.mcap` file; zstd, lz4 or uncompressed chunks, or no
//! chunks at all; with or without index and summary; any number of Metadata records; Statistics
//! that disagree with the records; non-contiguous ids; truncated files.
//!
//! The file is read linearly from start to end (the summary and index are not needed), records
//! split and chunks decompressed by [`super::framing`] with every length checked, and each
//! record body parsed by the `mcap` crate. A file cut off by a crashed recorder yields every
//! message before the cut (including those in the complete zstd/lz4 blocks of a cut chunk),
//! plus a warning. Nothing in a file's *content* is fatal: problems become [`Bag::warnings`].
//! Only a path that cannot be read, or a file that is not MCAP at all, is an error. Each file is
//! read into memory whole.
//!
//! Allocation is bounded: a record is never larger than the bytes present, a decompressed chunk
//! is capped by [`MAX_RECORD_BYTES`] and by [`MAX_RECORD_PER_FILE_BYTE`] times the file size, all
//! the chunks of a file together by [`MAX_DECOMPRESSED_PER_FILE_BYTE`] times its size, and all
//! message payloads together by [`MAX_TOTAL_MESSAGE_BYTES`].

use super::error::BagError;
use super::framing::{
    chunk_parts, decompress, lengths_fit, next_record, wanted, ChunkTrouble, Framed, MAGIC,
    OP_CHUNK, OP_FOOTER,
};
use super::metadata::relative_file_paths;
use crate::lines::{clip, quoted, MAX_ECHO_BYTES};
use mcap::records::Record;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// Largest single record (also the largest record decompressed from a chunk) accepted, bytes.
pub const MAX_RECORD_BYTES: usize = 256 << 20;
/// A chunk may decompress to at most this many times the file size (at least 1 MiB, at most
/// [`MAX_RECORD_BYTES`]), so a corrupt size or a decompression bomb in a small file cannot take
/// hundreds of MiB. Real chunks compress ROS messages far less than this.
pub const MAX_RECORD_PER_FILE_BYTE: usize = 256;
/// Largest total of message payloads kept from one bag, bytes; reading stops there with a
/// warning.
pub const MAX_TOTAL_MESSAGE_BYTES: usize = 2 << 30;
/// All the chunks of one file together may decompress to at most this many times the file size
/// (at least 16 MiB): many small chunks that each stay under the per-chunk cap cannot add up to
/// gigabytes. Reading stops there with a warning. Recorded ROS bags compress a few times.
pub const MAX_DECOMPRESSED_PER_FILE_BYTE: usize = 64;

/// A channel (topic) of the bag.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Channel {
    /// Topic name.
    pub topic: String,
    /// Message encoding, `cdr` for ROS 2.
    pub message_encoding: String,
    /// Schema name, e.g. `geometry_msgs/msg/PoseStamped` (empty when the channel has none).
    pub schema_name: String,
    /// Schema encoding, `ros2msg` for rosbag2 (empty when none).
    pub schema_encoding: String,
    /// Schema text (lossy UTF-8; empty when none).
    pub schema_text: String,
    /// Channel metadata (`offered_qos_profiles`, `topic_type_hash`, ...).
    pub metadata: BTreeMap<String, String>,
}

/// One message, raw.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Message {
    /// Index into [`Bag::channels`].
    pub channel: usize,
    /// Sequence number as written.
    pub sequence: u32,
    /// Receive time, ns since the epoch.
    pub log_time: u64,
    /// Publish time, ns since the epoch.
    pub publish_time: u64,
    /// Payload (CDR with its 4-byte encapsulation header for ROS 2).
    pub data: Vec<u8>,
}

/// A Metadata record.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MetadataRecord {
    /// Record name (`rosbag2` for rosbag2's).
    pub name: String,
    /// Key/value pairs.
    pub metadata: BTreeMap<String, String>,
}

/// Everything read from a bag.
#[derive(Clone, Debug, Default)]
pub struct Bag {
    /// The `.mcap` files read, in order.
    pub files: Vec<PathBuf>,
    /// Header profile of the first file (`ros2` for rosbag2).
    pub profile: String,
    /// Header library of the first file.
    pub library: String,
    /// Channels of all files (channels with the same topic, schema and encoding are merged).
    pub channels: Vec<Channel>,
    /// All messages, sorted by log time (stable: equal times keep file order).
    pub messages: Vec<Message>,
    /// All Metadata records, in file order.
    pub metadata_records: Vec<MetadataRecord>,
    /// What was odd or lost (truncation, unknown ids, wrong statistics, ...).
    pub warnings: Vec<String>,
    /// True when a file ended before its data section was complete (messages after the cut
    /// are lost).
    pub truncated: bool,
}

impl Bag {
    /// Number of messages per topic.
    pub fn topic_counts(&self) -> BTreeMap<String, u64> {
        let mut counts: BTreeMap<String, u64> = BTreeMap::new();
        for c in &self.channels {
            counts.entry(c.topic.clone()).or_default();
        }
        for m in &self.messages {
            *counts
                .entry(self.channels[m.channel].topic.clone())
                .or_default() += 1;
        }
        counts
    }

    /// The messages of one topic, in log-time order.
    pub fn messages_on<'a>(&'a self, topic: &'a str) -> impl Iterator<Item = &'a Message> + 'a {
        self.messages
            .iter()
            .filter(move |m| self.channels[m.channel].topic == topic)
    }
}

/// Reads a bag directory (files from `metadata.yaml`'s `relative_file_paths`, or every `.mcap`
/// file in it when there is no `metadata.yaml`) or a single `.mcap` file.
pub fn read_bag(path: impl AsRef<Path>) -> Result<Bag, BagError> {
    let path = path.as_ref();
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| BagError::Io { path: p, source }
    };
    let meta = std::fs::metadata(path).map_err(io(path))?;
    let mut bag = Bag::default();
    let files: Vec<PathBuf> = if meta.is_dir() {
        let yaml = path.join("metadata.yaml");
        let listed = if yaml.is_file() {
            match relative_file_paths(&yaml) {
                Ok(names) => Some(names),
                Err(e) => {
                    bag.warnings
                        .push(format!("{e}; reading every .mcap file in the directory"));
                    None
                }
            }
        } else {
            None
        };
        let mcaps_here = || -> Result<Vec<PathBuf>, BagError> {
            let mut files: Vec<PathBuf> = std::fs::read_dir(path)
                .map_err(io(path))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "mcap") && p.is_file())
                .collect();
            files.sort();
            Ok(files)
        };
        if let Some(names) = listed {
            let mut files = Vec::new();
            let mut missing = Vec::new();
            for name in names {
                let f = path.join(&name);
                if !name.ends_with(".mcap") {
                    bag.warnings
                        .push(format!("{name}: not an .mcap file, skipped"));
                } else if !f.is_file() {
                    bag.warnings
                        .push(format!("{name}: listed in metadata.yaml but missing"));
                    missing.push(name);
                } else {
                    files.push(f);
                }
            }
            let others = mcaps_here()?;
            if files.is_empty() && !missing.is_empty() && !others.is_empty() {
                let names = |v: Vec<String>| v.join("`, `");
                let here = others
                    .iter()
                    .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                    .collect();
                return Err(BagError::Metadata {
                    path: yaml,
                    reason: format!(
                        "relative_file_paths lists `{}`, which is missing, while the directory holds `{}` (fix the list or remove metadata.yaml)",
                        names(missing),
                        names(here)
                    ),
                });
            }
            files
        } else {
            mcaps_here()?
        }
    } else {
        vec![path.to_path_buf()]
    };
    if files.is_empty() {
        return Err(BagError::NoMcapFile {
            path: path.to_path_buf(),
        });
    }
    let mut index: HashMap<(String, String, String), usize> = HashMap::new();
    for file in &files {
        let bytes = std::fs::read(file).map_err(io(file))?;
        if !bytes.starts_with(MAGIC) {
            return Err(BagError::NotABag { path: file.clone() });
        }
        let contents = read_mcap_bytes(&bytes);
        if bag.files.is_empty() {
            bag.profile = contents.profile.clone();
            bag.library = contents.library.clone();
        }
        let name = file
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        bag.warnings
            .extend(contents.warnings.iter().map(|w| format!("{name}: {w}")));
        bag.truncated |= contents.truncated;
        let mut remap = Vec::with_capacity(contents.channels.len());
        for c in contents.channels {
            let key = (
                c.topic.clone(),
                c.schema_name.clone(),
                c.message_encoding.clone(),
            );
            let id = *index.entry(key).or_insert_with(|| {
                bag.channels.push(c);
                bag.channels.len() - 1
            });
            remap.push(id);
        }
        bag.messages
            .extend(contents.messages.into_iter().map(|mut m| {
                m.channel = remap[m.channel];
                m
            }));
        bag.metadata_records.extend(contents.metadata_records);
        bag.files.push(file.clone());
    }
    bag.messages.sort_by_key(|m| m.log_time);
    Ok(bag)
}

/// What one `.mcap` file holds. Never fails: whatever cannot be read becomes a warning.
#[derive(Clone, Debug, Default)]
pub struct McapContents {
    /// Header profile.
    pub profile: String,
    /// Header library.
    pub library: String,
    /// Channels, in order of first appearance.
    pub channels: Vec<Channel>,
    /// Messages in file order; `channel` indexes `channels`.
    pub messages: Vec<Message>,
    /// Metadata records in file order.
    pub metadata_records: Vec<MetadataRecord>,
    /// Problems met.
    pub warnings: Vec<String>,
    /// True when the data section ended early.
    pub truncated: bool,
}

struct SchemaInfo {
    name: String,
    encoding: String,
    text: String,
}

/// Reading state of one file.
#[derive(Default)]
struct FileState {
    out: McapContents,
    schemas: HashMap<u16, SchemaInfo>,
    channel_ids: HashMap<u16, usize>,
    unknown_channel_msgs: BTreeMap<u16, u64>,
    stats: Option<mcap::records::Statistics>,
    data_end: bool,
    footer: bool,
    total_bytes: usize,
    /// Bytes decompressed from chunks so far, and the file's budget for them.
    decompressed: usize,
    budget: usize,
}

impl FileState {
    /// Handles one complete non-chunk record; false means "stop reading".
    fn record(&mut self, opcode: u8, body: &[u8], offset: usize) -> bool {
        if !wanted(opcode) {
            return true;
        }
        if !lengths_fit(opcode, body) {
            let what = format!("record {opcode:#04x} has a field longer than the record");
            stop(&mut self.out, self.data_end, offset, &what);
            return false;
        }
        let record = match mcap::parse_record(opcode, body) {
            Ok(r) => r,
            Err(e) => {
                stop(
                    &mut self.out,
                    self.data_end,
                    offset,
                    &format!("opcode {opcode:#04x}: {e}"),
                );
                return false;
            }
        };
        match record {
            Record::Header(h) => {
                self.out.profile = h.profile;
                self.out.library = h.library;
            }
            Record::Schema { header, data } => self.schema(header, &data),
            Record::Channel(ch) => self.channel(ch),
            Record::Message { header, data } => return self.message(header, data),
            Record::Metadata(m) => self.out.metadata_records.push(MetadataRecord {
                name: m.name,
                metadata: m.metadata,
            }),
            Record::Statistics(st) => self.stats = Some(st),
            Record::DataEnd(_) => self.data_end = true,
            Record::Footer(_) => self.footer = true,
            _ => {}
        }
        true
    }

    /// Keeps a schema by id (the first of a redefined id, with a warning; id 0 is invalid).
    fn schema(&mut self, header: mcap::records::SchemaHeader, data: &[u8]) {
        let out = &mut self.out;
        if header.id == 0 {
            out.warnings
                .push("schema with the invalid id 0 ignored".into());
            return;
        }
        let info = SchemaInfo {
            name: header.name,
            encoding: header.encoding,
            text: String::from_utf8_lossy(data).into_owned(),
        };
        match self.schemas.get(&header.id) {
            Some(old) if old.name != info.name || old.text != info.text => {
                out.warnings.push(format!(
                    "schema id {} redefined ({} then {}); first kept",
                    header.id,
                    clip(&old.name, MAX_ECHO_BYTES),
                    clip(&info.name, MAX_ECHO_BYTES)
                ));
            }
            Some(_) => {}
            None => {
                self.schemas.insert(header.id, info);
            }
        }
    }

    /// Keeps a channel with its schema's name, encoding and text (the first of a repeated or
    /// redefined id; a channel of an unknown schema is kept, with a warning, undecodable).
    fn channel(&mut self, ch: mcap::records::Channel) {
        if self.channel_ids.contains_key(&ch.id) {
            return; // repeated in the summary, or redefined: first kept
        }
        let out = &mut self.out;
        let schema = if ch.schema_id == 0 {
            None
        } else {
            let s = self.schemas.get(&ch.schema_id);
            if s.is_none() {
                out.warnings.push(format!(
                    "channel {} ({}) refers to unknown schema id {}; its messages are \
                     kept but cannot be decoded",
                    ch.id,
                    clip(&ch.topic, MAX_ECHO_BYTES),
                    ch.schema_id
                ));
            }
            s
        };
        out.channels.push(Channel {
            topic: ch.topic,
            message_encoding: ch.message_encoding,
            schema_name: schema.map(|s| s.name.clone()).unwrap_or_default(),
            schema_encoding: schema.map(|s| s.encoding.clone()).unwrap_or_default(),
            schema_text: schema.map(|s| s.text.clone()).unwrap_or_default(),
            metadata: ch.metadata,
        });
        self.channel_ids.insert(ch.id, out.channels.len() - 1);
    }

    /// Keeps a message of a known channel (counts one of an unknown channel); false, with the
    /// output marked truncated, once the payloads exceed [`MAX_TOTAL_MESSAGE_BYTES`].
    fn message(
        &mut self,
        header: mcap::records::MessageHeader,
        data: std::borrow::Cow<'_, [u8]>,
    ) -> bool {
        let Some(&channel) = self.channel_ids.get(&header.channel_id) else {
            *self
                .unknown_channel_msgs
                .entry(header.channel_id)
                .or_default() += 1;
            return true;
        };
        self.total_bytes = self.total_bytes.saturating_add(data.len());
        if self.total_bytes > MAX_TOTAL_MESSAGE_BYTES {
            self.out.warnings.push(format!(
                "message payloads exceed {MAX_TOTAL_MESSAGE_BYTES} bytes; the rest of \
                 the file is not read"
            ));
            self.out.truncated = true;
            return false;
        }
        self.out.messages.push(Message {
            channel,
            sequence: header.sequence,
            log_time: header.log_time,
            publish_time: header.publish_time,
            data: data.into_owned(),
        });
        true
    }

    /// Handles a Chunk record body (complete, or `cut` by the end of the file); false means
    /// "stop reading".
    fn chunk(&mut self, body: &[u8], cut: bool, offset: usize, cap: usize) -> bool {
        let Some(parts) = chunk_parts(body) else {
            if !cut {
                self.out.warnings.push(format!(
                    "chunk at byte {offset}: header unreadable, skipped"
                ));
            }
            return true;
        };
        let cut = cut || parts.cut;
        let left = self.budget.saturating_sub(self.decompressed);
        if parts.uncompressed_size > left as u64 {
            self.out.warnings.push(format!(
                "chunk at byte {offset}: the file's chunks decompress to more than {} bytes \
                 ({MAX_DECOMPRESSED_PER_FILE_BYTE} times its size); the rest of the file is not read",
                self.budget
            ));
            self.out.truncated = true;
            return false;
        }
        let (data, trouble) = decompress(&parts, cap.min(left));
        self.decompressed += data.len();
        match trouble {
            None => {}
            Some(ChunkTrouble::Decode(_)) if cut => {} // expected: the file ends inside it
            Some(t) => {
                let what = match t {
                    ChunkTrouble::Unsupported(c) => {
                        format!("unsupported compression {}", quoted(&c))
                    }
                    ChunkTrouble::TooLarge(n) => {
                        format!("claims {n} uncompressed bytes, more than the {cap} accepted")
                    }
                    ChunkTrouble::Decode(e) => format!("decompression failed ({e})"),
                };
                self.out.warnings.push(format!(
                    "chunk at byte {offset}: {what}; {} bytes of records recovered",
                    data.len()
                ));
            }
        }
        let mut pos = 0;
        loop {
            match next_record(&data, &mut pos) {
                Framed::End => return true,
                Framed::Record { opcode, body } => {
                    if !self.record(opcode, body, offset) {
                        return false;
                    }
                }
                Framed::Cut { .. } => {
                    if !cut {
                        self.out.warnings.push(format!(
                            "chunk at byte {offset}: its last record is incomplete, skipped"
                        ));
                    }
                    return true;
                }
            }
        }
    }
}

/// Reads one MCAP file held in memory, record by record from the start, to the footer or to
/// the first damaged top-level record. Never fails: whatever cannot be read becomes a warning.
pub fn read_mcap_bytes(bytes: &[u8]) -> McapContents {
    let mut st = FileState::default();
    if !bytes.starts_with(MAGIC) {
        st.out.truncated = true;
        st.out.warnings.push("not an MCAP file (no magic)".into());
        return st.out;
    }
    let cap = record_limit(bytes.len());
    st.budget = bytes
        .len()
        .saturating_mul(MAX_DECOMPRESSED_PER_FILE_BYTE)
        .clamp(16 << 20, MAX_TOTAL_MESSAGE_BYTES);
    let mut pos = MAGIC.len();
    loop {
        let offset = pos;
        match next_record(bytes, &mut pos) {
            Framed::End => break,
            Framed::Record {
                opcode: OP_CHUNK,
                body,
            } => {
                if !st.chunk(body, false, offset, cap) {
                    break;
                }
            }
            Framed::Record { opcode, body } => {
                if !st.record(opcode, body, offset) || opcode == OP_FOOTER {
                    break;
                }
            }
            Framed::Cut { opcode, partial } => {
                if opcode == Some(OP_CHUNK) && !st.data_end {
                    st.chunk(partial, true, offset, cap);
                }
                stop(
                    &mut st.out,
                    st.data_end,
                    offset,
                    "the file ends inside a record",
                );
                break;
            }
        }
    }
    let mut out = st.out;
    if !out.truncated && !st.data_end {
        out.truncated = true;
        out.warnings.push(format!(
            "file is truncated (no data end record; recording interrupted?): {} messages read",
            out.messages.len()
        ));
    } else if st.data_end && !st.footer && !out.warnings.iter().any(|w| w.contains("summary")) {
        out.warnings
            .push("file has no footer: summary section incomplete".into());
    }
    for (id, n) in st.unknown_channel_msgs {
        out.warnings
            .push(format!("{n} messages on unknown channel id {id} skipped"));
    }
    if let Some(s) = st.stats {
        let n = out.messages.len() as u64;
        if s.message_count != n {
            out.warnings.push(format!(
                "Statistics record says {} messages, the file holds {n}",
                s.message_count
            ));
        }
        if s.channel_count as usize != out.channels.len() {
            out.warnings.push(format!(
                "Statistics record says {} channels, the file holds {}",
                s.channel_count,
                out.channels.len()
            ));
        }
    }
    out
}

/// The record length limit for a file of `len` bytes.
fn record_limit(len: usize) -> usize {
    len.saturating_mul(MAX_RECORD_PER_FILE_BYTE)
        .clamp(1 << 20, MAX_RECORD_BYTES)
}

/// Records why reading stopped.
fn stop(out: &mut McapContents, data_end: bool, offset: usize, err: &str) {
    if data_end {
        out.warnings.push(format!(
            "summary section unreadable near byte {offset}: {err}"
        ));
    } else {
        out.truncated = true;
        out.warnings.push(format!(
            "file is truncated or corrupt near byte {offset} ({err}): kept the {} messages before \
             it",
            out.messages.len()
        ));
    }
}

//! `metadata.yaml` of a rosbag2 bag directory (format version 8, as rosbag2 Iron/Jazzy write
//! it; readable by rosbag2 and Python `rosbags`), and the few keys the reader needs from it.

use super::error::BagError;
use std::path::Path;

/// Per-topic entry of `topics_with_message_count`.
#[derive(Clone, Debug, PartialEq)]
pub struct TopicMeta {
    /// Topic name.
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: String,
    /// Offered QoS profiles, exactly the string in the MCAP channel metadata.
    pub offered_qos_profiles: String,
    /// REP-2011 hash `RIHS01_…` (empty when unknown).
    pub type_description_hash: String,
    /// Messages on this topic.
    pub message_count: u64,
}

/// What `metadata.yaml` says about a single-file MCAP bag.
#[derive(Clone, Debug, PartialEq)]
pub struct BagMetadata {
    /// Name of the `.mcap` file, relative to the bag directory.
    pub file: String,
    /// Earliest log time, ns since the epoch (0 when the bag is empty).
    pub starting_time_ns: u64,
    /// Latest minus earliest log time, ns.
    pub duration_ns: u64,
    /// Total number of messages.
    pub message_count: u64,
    /// Topics in the order they were added.
    pub topics: Vec<TopicMeta>,
    /// ROS distribution name written to `ros_distro`.
    pub ros_distro: String,
}

/// A YAML double-quoted scalar.
fn quoted(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if (c as u32) < 0x20 || c as u32 == 0x7f => {
                out.push_str(&format!("\\x{:02x}", c as u32))
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

impl BagMetadata {
    /// The body of `rosbag2_bagfile_information` (what rosbag2 stores in the MCAP Metadata record
    /// `rosbag2`, key `serialized_metadata`), without the root key.
    pub fn body_yaml(&self) -> String {
        let mut y = String::new();
        y.push_str("version: 8\nstorage_identifier: mcap\n");
        y.push_str(&format!("duration:\n  nanoseconds: {}\n", self.duration_ns));
        y.push_str(&format!(
            "starting_time:\n  nanoseconds_since_epoch: {}\n",
            self.starting_time_ns
        ));
        y.push_str(&format!("message_count: {}\n", self.message_count));
        if self.topics.is_empty() {
            y.push_str("topics_with_message_count:\n  []\n");
        } else {
            y.push_str("topics_with_message_count:\n");
            for t in &self.topics {
                y.push_str("  - topic_metadata:\n");
                y.push_str(&format!("      name: {}\n", quoted(&t.name)));
                y.push_str(&format!("      type: {}\n", quoted(&t.type_name)));
                y.push_str("      serialization_format: cdr\n");
                y.push_str(&format!(
                    "      offered_qos_profiles: {}\n",
                    quoted(&t.offered_qos_profiles)
                ));
                y.push_str(&format!(
                    "      type_description_hash: {}\n",
                    quoted(&t.type_description_hash)
                ));
                y.push_str(&format!("    message_count: {}\n", t.message_count));
            }
        }
        y.push_str("compression_format: \"\"\ncompression_mode: \"\"\n");
        y.push_str(&format!(
            "relative_file_paths:\n  - {}\n",
            quoted(&self.file)
        ));
        y.push_str(&format!(
            "files:\n  - path: {}\n    starting_time:\n      nanoseconds_since_epoch: {}\n    \
             duration:\n      nanoseconds: {}\n    message_count: {}\n",
            quoted(&self.file),
            self.starting_time_ns,
            self.duration_ns,
            self.message_count
        ));
        y.push_str("custom_data: ~\n");
        y.push_str(&format!("ros_distro: {}", quoted(&self.ros_distro)));
        y
    }

    /// The full `metadata.yaml` text (root key `rosbag2_bagfile_information`).
    pub fn file_yaml(&self) -> String {
        let mut out = String::from("rosbag2_bagfile_information:\n");
        for line in self.body_yaml().lines() {
            out.push_str("  ");
            out.push_str(line);
            out.push('\n');
        }
        out
    }
}

/// Largest `metadata.yaml` read, bytes (a bag of a thousand topics writes about 1 MB).
pub const MAX_METADATA_BYTES: u64 = 16 << 20;

/// The `relative_file_paths` listed in a `metadata.yaml` file (file names only, as rosbag2
/// resolves them against the bag directory).
pub fn relative_file_paths(path: &Path) -> Result<Vec<String>, BagError> {
    let bad = |reason: String| BagError::Metadata {
        path: path.to_path_buf(),
        reason,
    };
    let v = crate::yaml::read_file(path, MAX_METADATA_BYTES).map_err(|e| match e {
        crate::yaml::YamlError::Io(source) => BagError::Io {
            path: path.to_path_buf(),
            source,
        },
        other => bad(other.to_string()),
    })?;
    let info = v
        .get("rosbag2_bagfile_information")
        .ok_or_else(|| bad("no rosbag2_bagfile_information key".into()))?;
    let files = info
        .get("relative_file_paths")
        .and_then(|f| f.as_seq())
        .ok_or_else(|| bad("no relative_file_paths list".into()))?;
    files
        .iter()
        .map(|f| {
            f.as_str()
                .map(|s| s.rsplit('/').next().unwrap_or(s).to_string())
                .ok_or_else(|| bad("relative_file_paths entry is not a string".into()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_round_trips_through_a_yaml_parser() {
        let m = BagMetadata {
            file: "my bag_0.mcap".into(),
            starting_time_ns: 1_700_000_000_123_456_789,
            duration_ns: 42,
            message_count: 3,
            topics: vec![TopicMeta {
                name: "/uav/pose".into(),
                type_name: "geometry_msgs/msg/PoseStamped".into(),
                offered_qos_profiles: "- history: 1\n  depth: 10".into(),
                type_description_hash: "RIHS01_ab".into(),
                message_count: 3,
            }],
            ros_distro: "jazzy".into(),
        };
        let v = crate::yaml::parse(&m.file_yaml()).unwrap();
        let i = &v["rosbag2_bagfile_information"];
        assert_eq!(i["version"].as_u64(), Some(8));
        assert_eq!(
            i["starting_time"]["nanoseconds_since_epoch"].as_u64(),
            Some(1_700_000_000_123_456_789)
        );
        let t = &i["topics_with_message_count"][0];
        assert_eq!(
            t["topic_metadata"]["offered_qos_profiles"].as_str(),
            Some("- history: 1\n  depth: 10")
        );
        assert_eq!(t["message_count"].as_u64(), Some(3));
        assert_eq!(i["relative_file_paths"][0].as_str(), Some("my bag_0.mcap"));
        let body = crate::yaml::parse(&m.body_yaml()).unwrap();
        assert_eq!(&body, i);
    }
}

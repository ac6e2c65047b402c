//! Position samples from the pose-carrying messages of a bag: `geometry_msgs/PoseStamped`,
//! `PoseWithCovarianceStamped`, `PointStamped`, `nav_msgs/Odometry` and `tf2_msgs/TFMessage`
//! (one obstacle per `child_frame_id`: the motion-capture case).
//!
//! Time is `header.stamp` (the sensor's time, which may be simulation time), not the log time.
//! Messages that cannot be used are skipped and counted in [`PoseExtraction::notes`]: unknown
//! schemas, non-CDR encodings, undecodable payloads, non-finite coordinates.

use super::reader::Bag;
use crate::engine::Sample;
use crate::lines::{clip, quoted, MAX_ECHO_BYTES};
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::geometry_msgs::{PointStamped, PoseStamped, PoseWithCovarianceStamped};
use crate::msgs::nav_msgs::Odometry;
use crate::msgs::tf2_msgs::TFMessage;
use crate::msgs::{decode_cdr, CdrError};
use std::collections::BTreeMap;

/// The message types poses are taken from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PoseKind {
    /// `geometry_msgs/msg/PoseStamped`
    PoseStamped,
    /// `geometry_msgs/msg/PoseWithCovarianceStamped`
    PoseWithCovarianceStamped,
    /// `geometry_msgs/msg/PointStamped`
    PointStamped,
    /// `nav_msgs/msg/Odometry`
    Odometry,
    /// `tf2_msgs/msg/TFMessage`
    TfMessage,
}

impl PoseKind {
    /// The kind for a schema name (`pkg/msg/Type` or the ROS 1 style `pkg/Type`).
    pub fn from_schema_name(name: &str) -> Option<Self> {
        match name.replacen("/msg/", "/", 1).as_str() {
            "geometry_msgs/PoseStamped" => Some(PoseKind::PoseStamped),
            "geometry_msgs/PoseWithCovarianceStamped" => Some(PoseKind::PoseWithCovarianceStamped),
            "geometry_msgs/PointStamped" => Some(PoseKind::PointStamped),
            "nav_msgs/Odometry" => Some(PoseKind::Odometry),
            "tf2_msgs/TFMessage" => Some(PoseKind::TfMessage),
            _ => None,
        }
    }
}

/// One position sample with where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseRecord {
    /// Which obstacle: the topic, or for TF the `child_frame_id`.
    pub obstacle: String,
    /// The topic it was read from.
    pub topic: String,
    /// `header.frame_id` (the frame of the position).
    pub frame_id: String,
    /// `header.stamp` as integer nanoseconds (exact).
    pub stamp_ns: i64,
    /// Log (receive) time, ns.
    pub log_time_ns: u64,
    /// `t` = `header.stamp` in s, `p` = position in m in `frame_id`.
    pub sample: Sample,
}

/// Which poses to take.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PoseFilter {
    /// Only this topic (all pose topics when `None`).
    pub topic: Option<String>,
    /// Only TF transforms with this `child_frame_id` (all child frames when `None`). Has no
    /// effect on non-TF topics.
    pub child_frame: Option<String>,
}

/// The poses of a bag plus what was skipped.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PoseExtraction {
    /// Samples in log-time order (TF transforms of one message in message order).
    pub records: Vec<PoseRecord>,
    /// Human-readable notes about skipped topics and messages.
    pub notes: Vec<String>,
}

impl PoseExtraction {
    /// Samples grouped by obstacle, each in log-time order.
    pub fn by_obstacle(&self) -> BTreeMap<String, Vec<Sample>> {
        let mut out: BTreeMap<String, Vec<Sample>> = BTreeMap::new();
        for r in &self.records {
            out.entry(r.obstacle.clone()).or_default().push(r.sample);
        }
        out
    }
}

/// A stamp in ns as seconds: the correctly rounded `ns / 1e9` while `|ns| < 2^53` (about 104
/// days, e.g. simulation time), else `sec + nanosec / 1e9` (within one ulp; epoch stamps keep
/// about 0.2 µs resolution in `f64`; the exact value stays in [`PoseRecord::stamp_ns`]).
pub fn stamp_seconds(ns: i64) -> f64 {
    if ns.unsigned_abs() < (1u64 << 53) {
        ns as f64 / 1e9
    } else {
        ns.div_euclid(1_000_000_000) as f64 + ns.rem_euclid(1_000_000_000) as f64 / 1e9
    }
}

fn record(
    obstacle: &str,
    topic: &str,
    frame: &str,
    stamp: &Time,
    log: u64,
    p: [f64; 3],
) -> PoseRecord {
    let ns = stamp.to_nanos();
    PoseRecord {
        obstacle: obstacle.to_string(),
        topic: topic.to_string(),
        frame_id: frame.to_string(),
        stamp_ns: ns,
        log_time_ns: log,
        sample: Sample::new(stamp_seconds(ns), p),
    }
}

/// Decodes one message payload of `kind` into pose records (none for a TF message without
/// matching child frames).
fn decode_one(
    kind: PoseKind,
    topic: &str,
    log: u64,
    data: &[u8],
    child_frame: Option<&str>,
) -> Result<Vec<PoseRecord>, CdrError> {
    // One record on the topic's own obstacle, from a message's header and position.
    let own = |h: &crate::msgs::std_msgs::Header, p: [f64; 3]| {
        vec![record(topic, topic, &h.frame_id, &h.stamp, log, p)]
    };
    Ok(match kind {
        PoseKind::PoseStamped => {
            let m: PoseStamped = decode_cdr(data)?;
            own(&m.header, m.pose.position.to_array())
        }
        PoseKind::PoseWithCovarianceStamped => {
            let m: PoseWithCovarianceStamped = decode_cdr(data)?;
            own(&m.header, m.pose.pose.position.to_array())
        }
        PoseKind::PointStamped => {
            let m: PointStamped = decode_cdr(data)?;
            own(&m.header, m.point.to_array())
        }
        PoseKind::Odometry => {
            let m: Odometry = decode_cdr(data)?;
            own(&m.header, m.pose.pose.position.to_array())
        }
        PoseKind::TfMessage => {
            let m: TFMessage = decode_cdr(data)?;
            m.transforms
                .iter()
                .filter(|t| child_frame.map_or(true, |c| t.child_frame_id == c))
                .map(|t| {
                    let v = &t.transform.translation;
                    record(
                        &t.child_frame_id,
                        topic,
                        &t.header.frame_id,
                        &t.header.stamp,
                        log,
                        [v.x, v.y, v.z],
                    )
                })
                .collect()
        }
    })
}

/// Extracts position samples from every pose-carrying topic of `bag` that `filter` selects.
pub fn extract_poses(bag: &Bag, filter: &PoseFilter) -> PoseExtraction {
    let mut out = PoseExtraction::default();
    // Per channel: the kind, or why it is skipped.
    let mut kinds: Vec<Option<PoseKind>> = Vec::with_capacity(bag.channels.len());
    for c in &bag.channels {
        let selected = filter.topic.as_deref().map_or(true, |t| t == c.topic);
        let kind = PoseKind::from_schema_name(&c.schema_name);
        let usable = match (selected, kind) {
            (false, _) => None,
            (true, None) => {
                let what = if c.schema_name.is_empty() {
                    "no schema".to_string()
                } else {
                    clip(&c.schema_name, MAX_ECHO_BYTES)
                };
                out.notes.push(format!(
                    "{}: {what} carries no pose, skipped",
                    clip(&c.topic, MAX_ECHO_BYTES)
                ));
                None
            }
            (true, Some(_)) if c.message_encoding != "cdr" => {
                out.notes.push(format!(
                    "{}: message encoding {} is not cdr, skipped",
                    clip(&c.topic, MAX_ECHO_BYTES),
                    quoted(&c.message_encoding)
                ));
                None
            }
            (true, k) => k,
        };
        kinds.push(usable);
    }
    if let Some(t) = &filter.topic {
        if !bag.channels.iter().any(|c| &c.topic == t) {
            out.notes.push(format!(
                "{}: no such topic in the bag",
                clip(t, MAX_ECHO_BYTES)
            ));
        }
    }
    let mut failures: BTreeMap<usize, (u64, String)> = BTreeMap::new();
    let mut non_finite: BTreeMap<usize, u64> = BTreeMap::new();
    for m in &bag.messages {
        let Some(kind) = kinds[m.channel] else {
            continue;
        };
        let topic = &bag.channels[m.channel].topic;
        match decode_one(
            kind,
            topic,
            m.log_time,
            &m.data,
            filter.child_frame.as_deref(),
        ) {
            Ok(records) => {
                for r in records {
                    if r.sample.p.iter().all(|v| v.is_finite()) {
                        out.records.push(r);
                    } else {
                        *non_finite.entry(m.channel).or_default() += 1;
                    }
                }
            }
            Err(e) => {
                let entry = failures.entry(m.channel).or_insert((0, e.to_string()));
                entry.0 += 1;
            }
        }
    }
    for (ch, (n, first)) in failures {
        out.notes.push(format!(
            "{}: {n} messages could not be decoded (first: {}), skipped",
            clip(&bag.channels[ch].topic, MAX_ECHO_BYTES),
            clip(&first, MAX_ECHO_BYTES)
        ));
    }
    for (ch, n) in non_finite {
        out.notes.push(format!(
            "{}: {n} poses with non-finite coordinates skipped",
            clip(&bag.channels[ch].topic, MAX_ECHO_BYTES)
        ));
    }
    if filter.child_frame.is_some() && out.records.is_empty() {
        out.notes.push(format!(
            "no transform with child_frame_id {:?} found",
            clip(
                filter.child_frame.as_deref().unwrap_or_default(),
                MAX_ECHO_BYTES
            )
        ));
    }
    out
}

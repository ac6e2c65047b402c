//! The node's parameters: their names, types, units, defaults and validation.
//!
//! Every parameter is declared as a ROS 2 parameter (visible to `ros2 param list` and rclpy's
//! parameter client). Values come, in increasing priority, from the defaults below, the
//! `--params-file` files (see [`super::params_file`]) and `-p NAME:=VALUE` assignments.
//! [`NodeParams::from_values`] validates the whole set and names the offending key.
//!
//! Parameters marked *runtime* may be set while the node runs; the change takes effect at the
//! next refit. The others (topics, QoS) are fixed at start and a set request is refused.
//! The engine's tuning parameters sit beside these under their own flat names (`window_min_s`,
//! `ensemble_members`, …; see [`super::engine_params`]); a nested `engine:` map is refused.

use super::shard::{Shard, MAX_SHARDS};
pub use crate::input::InputType;
use crate::yaml::Value;
use ros2_client::parameters::ParameterValue;
use std::collections::BTreeMap;
use thiserror::Error;

/// A parameter problem, always naming the key.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ParamError {
    /// The key is not a parameter of this node.
    #[error("parameter `{0}`: unknown parameter (see docs/parameters.md)")]
    Unknown(String),
    /// The value has the wrong type.
    #[error("parameter `{key}`: expected {expected}, got {got}")]
    Type {
        key: String,
        expected: &'static str,
        got: String,
    },
    /// The value is of the right type but not allowed.
    #[error("parameter `{key}`: {why}")]
    Invalid { key: String, why: String },
    /// The parameter cannot change while the node runs.
    #[error("parameter `{0}` is fixed at start; restart the node to change it")]
    ReadOnly(String),
}

/// Reliability asked of the input subscriptions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reliability {
    /// Best effort: matches reliable and best-effort publishers (the default).
    BestEffort,
    /// Reliable: matches only reliable publishers.
    Reliable,
}

/// One obstacle input.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ObstacleSpec {
    /// Topic as given (resolved against the namespace and remapped later).
    pub topic: String,
    /// Obstacle id; outputs go to `<id>/predicted_path` and `<id>/forecast`.
    pub id: String,
    /// Message type on the topic.
    pub input_type: InputType,
}

/// Static description of one parameter.
#[derive(Clone, Debug)]
pub struct ParamSpec {
    /// Parameter name.
    pub name: &'static str,
    /// Default value (also fixes the type).
    pub default: ParameterValue,
    /// Unit, or `-`.
    pub unit: &'static str,
    /// May be set while running (takes effect at the next refit).
    pub runtime: bool,
    /// One-line description.
    pub doc: &'static str,
}

fn s(v: &str) -> ParameterValue {
    ParameterValue::String(v.to_string())
}

/// The node-level parameters (the engine's are declared by [`super::engine_params`]).
pub fn node_specs() -> Vec<ParamSpec> {
    use ParameterValue as P;
    let spec = |name, default, unit, runtime, doc| ParamSpec {
        name,
        default,
        unit,
        runtime,
        doc,
    };
    vec![
        spec("obstacle_topics", P::StringArray(vec![]), "-", false, "Pose topics, one per obstacle (at least one unless `obstacle_topic_pattern` is set; at most 256; names of at most 255 bytes)."),
        spec("obstacle_ids", P::StringArray(vec![]), "-", false, "Obstacle ids, one per topic; empty: the topic without a trailing `/pose` and leading `/`."),
        spec("obstacle_types", P::StringArray(vec![]), "-", false, "Message type per topic (PoseStamped, PoseWithCovarianceStamped, Odometry, PointStamped); empty: all PoseStamped; one entry: for all."),
        spec("obstacle_topic_pattern", s(""), "-", false, "When not empty, also track every topic of the graph that matches it and carries a pose type (`*`: any characters within one segment, a whole segment `**`: any number of segments; relative names are in the node's namespace); the id is the topic without a trailing `/pose`. Fixed list included, at most 256 obstacles."),
        spec("obstacle_forget_after", P::Double(10.0), "s", true, "A pattern-matched topic with no publisher in the graph for this long is forgotten: `stale` forecast if not yet sent, then unsubscribed and freed (host clock); 0 to 1 day."),
        spec("shard_count", P::Integer(1), "-", false, "Number of instances sharing the obstacles (1 to 1024): each handles the ids whose stable hash (docs/parameters.md) modulo `shard_count` is its `shard_index`; fixed list and pattern alike."),
        spec("shard_index", P::Integer(0), "-", false, "This instance's index, 0 to `shard_count` − 1."),
        spec("prediction_period", P::Double(0.1), "s", true, "Time between refits of one obstacle (a refit runs on the first sample after the period); 1 ms to 1 h."),
        spec("horizon", P::Double(2.0), "s", true, "How far ahead each forecast reaches; 1 ms to 600 s."),
        spec("time_step", P::Double(0.1), "s", true, "Step between forecast poses; at least 1 ms, at most `horizon`, and at most 200 steps over the horizon."),
        spec("stale_timeout", P::Double(1.0), "s", true, "An obstacle silent this long (on the node's clock: `/clock` with `use_sim_time`) publishes one `stale` forecast, then nothing until it reappears; 1 ms to 1 day."),
        spec("max_sample_rate", P::Double(200.0), "Hz", true, "Samples closer than 1/rate to the previous kept one are skipped (bounds the buffer and fit cost); 0.001 Hz to 100 kHz."),
        spec("input_reliability", s("best_effort"), "-", false, "`best_effort` (matches reliable and best-effort publishers) or `reliable`."),
        spec("input_depth", P::Integer(10), "messages", false, "KeepLast depth of the input subscriptions."),
        spec("output_depth", P::Integer(5), "messages", false, "KeepLast depth of the (reliable, volatile) output publishers."),
        spec("publish_markers", P::Boolean(true), "-", false, "Publish visualization_msgs/MarkerArray on `markers_topic`."),
        spec("markers_topic", s("~/markers"), "-", false, "MarkerArray topic (`~` is the node's private namespace)."),
        spec("publish_diagnostics", P::Boolean(true), "-", false, "Publish diagnostic_msgs/DiagnosticArray (fit time, latency, counters) on `diagnostics_topic`."),
        spec("diagnostics_topic", s("/diagnostics"), "-", false, "DiagnosticArray topic."),
        spec("diagnostics_period", P::Double(1.0), "s", true, "Time between diagnostics messages; 1 ms to 1 h."),
        spec("path_frame_override", s(""), "-", true, "When not empty, the frame_id written on outputs instead of the input's (no transform is applied); at most 256 bytes."),
        spec("marker_lifetime", P::Double(0.5), "s", true, "Lifetime of published markers (0: forever); at most 1 day."),
        spec("max_position", P::Double(1e6), "m", true, "Samples with a coordinate beyond ±this are dropped like NaN (counted, rate-limited warning); 1 m to 1e9 m."),
        spec("max_future", P::Double(1.0), "s", true, "Samples stamped more than this ahead of the node's clock are dropped (counted, rate-limited warning); 1 ms to 1 day."),
        spec("obstacle_radius", P::Double(0.5), "m", true, "Body radius of every obstacle not in `obstacle_radii` (`ObstacleForecast.radius`); 0 to 1000 m."),
        spec("obstacle_radii", P::StringArray(vec![]), "-", true, "Per-obstacle radii as `id=radius` entries (m), e.g. `['uav1=0.3', 'ped=0.25']`; ids may name obstacles that appear later."),
        spec("name_check_wait", P::Double(4.0), "s", false, "At start, how long the node listens to the ROS graph for a node of its own name; when one is there it refuses to start (exit 1). 0 skips the check; at most 60 s."),
    ]
}

/// The validated node-level parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeParams {
    /// Inputs, one per obstacle of the fixed list (every shard's; see [`Self::shard`]).
    pub obstacles: Vec<ObstacleSpec>,
    /// `obstacle_topic_pattern` as given (unresolved; empty: off).
    pub topic_pattern: String,
    /// Time without a publisher before a pattern-matched topic is forgotten, s.
    pub forget_after_s: f64,
    /// This instance's share of the obstacles.
    pub shard: Shard,
    /// s between refits.
    pub prediction_period_s: f64,
    /// Forecast horizon, s.
    pub horizon_s: f64,
    /// Forecast step, s.
    pub time_step_s: f64,
    /// Silence before `stale`, s.
    pub stale_timeout_s: f64,
    /// Input decimation limit, Hz.
    pub max_sample_rate_hz: f64,
    /// Input reliability.
    pub input_reliability: Reliability,
    /// Input KeepLast depth.
    pub input_depth: usize,
    /// Output KeepLast depth.
    pub output_depth: usize,
    /// Publish markers.
    pub publish_markers: bool,
    /// Marker topic (unresolved).
    pub markers_topic: String,
    /// Publish diagnostics.
    pub publish_diagnostics: bool,
    /// Diagnostics topic (unresolved).
    pub diagnostics_topic: String,
    /// s between diagnostics messages.
    pub diagnostics_period_s: f64,
    /// Output frame override (empty: input frame).
    pub path_frame_override: String,
    /// Marker lifetime, s.
    pub marker_lifetime_s: f64,
    /// Largest admitted |coordinate| of a sample, m.
    pub max_position_m: f64,
    /// Largest admitted lead of a sample's stamp over the node's clock, s.
    pub max_future_s: f64,
    /// Body radius of each obstacle, m.
    pub radii: super::radii::Radii,
    /// How long the start listens for a node of the same name, s (0: no check).
    pub name_check_wait_s: f64,
}

/// Most obstacle topics of one node (each has its own pipeline, subscriptions and publishers).
pub const MAX_OBSTACLES: usize = 256;
/// Longest topic name or obstacle id, bytes (a DDS topic name must stay below 256 bytes).
pub const MAX_NAME_BYTES: usize = 255;
/// Longest frame_id, bytes: a longer `path_frame_override` is refused, and a longer input
/// frame_id drops the sample (it would be copied into every published pose).
pub const MAX_FRAME_ID_BYTES: usize = 256;
/// Shortest period or time step, s (1 ms): finer schedules only burn CPU.
pub const MIN_PERIOD_S: f64 = 1e-3;
/// Longest refit / diagnostics period, s (1 h).
pub const MAX_PERIOD_S: f64 = 3600.0;
/// Longest forecast horizon, s.
pub const MAX_HORIZON_S: f64 = 600.0;
/// Longest timeout or lifetime, s (1 day).
pub const MAX_TIMEOUT_S: f64 = 86_400.0;

/// Converts a YAML value to a parameter value of the type of `like` (ints are accepted for
/// doubles, as users write `horizon: 2`).
pub fn yaml_to_param(
    key: &str,
    v: &Value,
    like: &ParameterValue,
) -> Result<ParameterValue, ParamError> {
    use ParameterValue as P;
    let got = || v.describe();
    let ty = |expected| ParamError::Type {
        key: key.to_string(),
        expected,
        got: got(),
    };
    let seq = |expected| v.as_seq().ok_or_else(|| ty(expected));
    Ok(match like {
        P::Boolean(_) => P::Boolean(v.as_bool().ok_or_else(|| ty("a bool"))?),
        P::Integer(_) => P::Integer(v.as_i64().ok_or_else(|| ty("an integer"))?),
        P::Double(_) => P::Double(v.as_f64().ok_or_else(|| ty("a number"))?),
        P::String(_) => P::String(v.as_str().ok_or_else(|| ty("a string"))?.to_string()),
        P::StringArray(_) => P::StringArray(
            seq("a list of strings")?
                .iter()
                .map(|x| {
                    x.as_str()
                        .map(str::to_string)
                        .ok_or_else(|| ty("a list of strings"))
                })
                .collect::<Result<_, _>>()?,
        ),
        P::DoubleArray(_) => P::DoubleArray(
            seq("a list of numbers")?
                .iter()
                .map(|x| x.as_f64().ok_or_else(|| ty("a list of numbers")))
                .collect::<Result<_, _>>()?,
        ),
        P::IntegerArray(_) => P::IntegerArray(
            seq("a list of integers")?
                .iter()
                .map(|x| x.as_i64().ok_or_else(|| ty("a list of integers")))
                .collect::<Result<_, _>>()?,
        ),
        P::BooleanArray(_) => P::BooleanArray(
            seq("a list of bools")?
                .iter()
                .map(|x| x.as_bool().ok_or_else(|| ty("a list of bools")))
                .collect::<Result<_, _>>()?,
        ),
        P::ByteArray(_) | P::NotSet => return Err(ty("a supported value")),
    })
}

/// Coerces a value set at run time (e.g. from rclpy) to the declared type: an integer for a
/// double is accepted; anything else must match.
pub fn coerce(
    key: &str,
    v: &ParameterValue,
    like: &ParameterValue,
) -> Result<ParameterValue, ParamError> {
    use ParameterValue as P;
    match (like, v) {
        (P::Double(_), P::Integer(i)) => Ok(P::Double(*i as f64)),
        (P::DoubleArray(_), P::IntegerArray(a)) => {
            Ok(P::DoubleArray(a.iter().map(|&i| i as f64).collect()))
        }
        // An empty array arrives typed however the client guessed.
        (P::StringArray(_), _) if is_empty_array(v) => Ok(P::StringArray(vec![])),
        (P::DoubleArray(_), _) if is_empty_array(v) => Ok(P::DoubleArray(vec![])),
        _ if std::mem::discriminant(like) == std::mem::discriminant(v) => Ok(v.clone()),
        _ => Err(ParamError::Type {
            key: key.to_string(),
            expected: type_name(like),
            got: type_name(v).to_string(),
        }),
    }
}

fn is_empty_array(v: &ParameterValue) -> bool {
    use ParameterValue as P;
    match v {
        P::IntegerArray(a) => a.is_empty(),
        P::DoubleArray(a) => a.is_empty(),
        P::BooleanArray(a) => a.is_empty(),
        P::StringArray(a) => a.is_empty(),
        _ => false,
    }
}

/// A short type name for messages.
pub fn type_name(v: &ParameterValue) -> &'static str {
    use ParameterValue as P;
    match v {
        P::NotSet => "not set",
        P::Boolean(_) => "a bool",
        P::Integer(_) => "an integer",
        P::Double(_) => "a double",
        P::String(_) => "a string",
        P::ByteArray(_) => "a byte array",
        P::BooleanArray(_) => "a bool array",
        P::IntegerArray(_) => "an integer array",
        P::DoubleArray(_) => "a double array",
        P::StringArray(_) => "a string array",
    }
}

/// Parameter values by name.
pub type Values = BTreeMap<String, ParameterValue>;

/// Longest string parameter and string-array entry, bytes (topic names, ids, types and
/// `path_frame_override`, which is copied into every published pose).
pub const MAX_STRING_PARAM_BYTES: usize = 256;

/// Refuses oversized strings and arrays before any per-entry work, naming the key.
fn check_sizes(v: &Values) -> Result<(), ParamError> {
    let too_long = |key: &str, len: usize| ParamError::Invalid {
        key: key.into(),
        why: format!("a string of {len} bytes; at most {MAX_STRING_PARAM_BYTES} are accepted"),
    };
    for (key, value) in v {
        match value {
            ParameterValue::String(s) if s.len() > MAX_STRING_PARAM_BYTES => {
                return Err(too_long(key, s.len()))
            }
            ParameterValue::StringArray(a) => {
                if key.starts_with("obstacle_") && a.len() > MAX_OBSTACLES {
                    return Err(ParamError::Invalid {
                        key: key.clone(),
                        why: format!(
                            "{} entries; one node serves at most {MAX_OBSTACLES} obstacles",
                            a.len()
                        ),
                    });
                }
                if let Some(s) = a.iter().find(|s| s.len() > MAX_STRING_PARAM_BYTES) {
                    return Err(too_long(key, s.len()));
                }
            }
            _ => {}
        }
    }
    Ok(())
}

fn get<'a>(v: &'a Values, key: &str) -> &'a ParameterValue {
    v.get(key).unwrap_or(&ParameterValue::NotSet)
}
fn f(v: &Values, key: &str) -> Result<f64, ParamError> {
    match get(v, key) {
        ParameterValue::Double(x) if x.is_finite() => Ok(*x),
        ParameterValue::Double(x) => Err(ParamError::Invalid {
            key: key.into(),
            why: format!("must be finite, got {x}"),
        }),
        other => Err(ParamError::Type {
            key: key.into(),
            expected: "a double",
            got: type_name(other).into(),
        }),
    }
}
fn invalid(key: &str, why: String) -> ParamError {
    ParamError::Invalid {
        key: key.into(),
        why,
    }
}
/// `x` for a message: scientific notation when plain digits would be long.
fn short(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e9).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}
/// A finite double in `[lo, hi]` (`unit` for the message).
fn within(v: &Values, key: &str, lo: f64, hi: f64, unit: &str) -> Result<f64, ParamError> {
    let x = f(v, key)?;
    if (lo..=hi).contains(&x) {
        Ok(x)
    } else {
        Err(ParamError::Invalid {
            key: key.into(),
            why: format!("must be in [{lo}, {hi}] {unit}, got {}", short(x)),
        })
    }
}
fn b(v: &Values, key: &str) -> Result<bool, ParamError> {
    match get(v, key) {
        ParameterValue::Boolean(x) => Ok(*x),
        other => Err(ParamError::Type {
            key: key.into(),
            expected: "a bool",
            got: type_name(other).into(),
        }),
    }
}
fn st(v: &Values, key: &str) -> Result<String, ParamError> {
    match get(v, key) {
        ParameterValue::String(x) => Ok(x.clone()),
        other => Err(ParamError::Type {
            key: key.into(),
            expected: "a string",
            got: type_name(other).into(),
        }),
    }
}
fn sa(v: &Values, key: &str) -> Result<Vec<String>, ParamError> {
    match get(v, key) {
        ParameterValue::StringArray(x) => Ok(x.clone()),
        other => Err(ParamError::Type {
            key: key.into(),
            expected: "a string array",
            got: type_name(other).into(),
        }),
    }
}
fn depth(v: &Values, key: &str) -> Result<usize, ParamError> {
    match get(v, key) {
        ParameterValue::Integer(x) if (1..=10_000).contains(x) => Ok(*x as usize),
        ParameterValue::Integer(x) => Err(ParamError::Invalid {
            key: key.into(),
            why: format!("must be in 1..=10000, got {x}"),
        }),
        other => Err(ParamError::Type {
            key: key.into(),
            expected: "an integer",
            got: type_name(other).into(),
        }),
    }
}

fn int(v: &Values, key: &str) -> Result<i64, ParamError> {
    match get(v, key) {
        ParameterValue::Integer(x) => Ok(*x),
        other => Err(ParamError::Type {
            key: key.into(),
            expected: "an integer",
            got: type_name(other).into(),
        }),
    }
}

/// `shard_count` in 1..=[`MAX_SHARDS`] and `shard_index` below it.
fn shard(v: &Values) -> Result<Shard, ParamError> {
    let count = int(v, "shard_count")?;
    if !(1..=MAX_SHARDS as i64).contains(&count) {
        return Err(invalid(
            "shard_count",
            format!("must be in 1..={MAX_SHARDS}, got {count}"),
        ));
    }
    let index = int(v, "shard_index")?;
    if !(0..count).contains(&index) {
        return Err(invalid(
            "shard_index",
            format!("must be in 0..{count} (shard_count = {count}), got {index}"),
        ));
    }
    Ok(Shard {
        count: count as u32,
        index: index as u32,
    })
}

/// The obstacle id a topic gets by default: `/uav1/pose` → `uav1`, `/mocap/a` → `mocap/a`.
pub fn default_id(topic: &str) -> String {
    let t = topic.trim_start_matches('~').trim_start_matches('/');
    t.strip_suffix("/pose").unwrap_or(t).to_string()
}

fn check_name_len(key: &str, name: &str) -> Result<(), ParamError> {
    if name.len() <= MAX_NAME_BYTES {
        return Ok(());
    }
    let shown = crate::pipeline::clip(name, crate::pipeline::MAX_ECHO_BYTES);
    let n = name.len();
    Err(invalid(
        key,
        format!("`{shown}` is {n} bytes long, at most {MAX_NAME_BYTES}"),
    ))
}

fn check_topic_syntax(key: &str, t: &str) -> Result<(), ParamError> {
    super::names::resolve(t, "/", "n")
        .map(|_| ())
        .map_err(|e| ParamError::Invalid {
            key: key.into(),
            why: e.to_string(),
        })
}

impl NodeParams {
    /// Validates a full set of node-level values (defaults merged in beforehand). Sizes are
    /// checked first ([`MAX_OBSTACLES`], [`MAX_STRING_PARAM_BYTES`]).
    pub fn from_values(v: &Values) -> Result<Self, ParamError> {
        check_sizes(v)?;
        let (obstacles, topic_pattern) = obstacles(v)?;
        let (horizon_s, time_step_s) = forecast_grid(v)?;
        let input_reliability = input_reliability(v)?;
        let (markers_topic, diagnostics_topic, path_frame_override) = output_names(v)?;
        let marker_lifetime_s = within(v, "marker_lifetime", 0.0, MAX_TIMEOUT_S, "s")?;
        let shard = shard(v)?;
        Ok(Self {
            obstacles,
            topic_pattern,
            forget_after_s: within(v, "obstacle_forget_after", 0.0, MAX_TIMEOUT_S, "s")?,
            shard,
            prediction_period_s: within(v, "prediction_period", MIN_PERIOD_S, MAX_PERIOD_S, "s")?,
            horizon_s,
            time_step_s,
            stale_timeout_s: within(v, "stale_timeout", MIN_PERIOD_S, MAX_TIMEOUT_S, "s")?,
            max_sample_rate_hz: within(v, "max_sample_rate", 1e-3, 1e5, "Hz")?,
            input_reliability,
            input_depth: depth(v, "input_depth")?,
            output_depth: depth(v, "output_depth")?,
            publish_markers: b(v, "publish_markers")?,
            markers_topic,
            publish_diagnostics: b(v, "publish_diagnostics")?,
            diagnostics_topic,
            diagnostics_period_s: within(v, "diagnostics_period", MIN_PERIOD_S, MAX_PERIOD_S, "s")?,
            path_frame_override,
            marker_lifetime_s,
            max_position_m: within(v, "max_position", 1.0, 1e9, "m")?,
            max_future_s: within(v, "max_future", MIN_PERIOD_S, MAX_TIMEOUT_S, "s")?,
            radii: super::radii::Radii::parse(
                "obstacle_radius",
                f(v, "obstacle_radius")?,
                "obstacle_radii",
                &sa(v, "obstacle_radii")?,
            )?,
            name_check_wait_s: within(v, "name_check_wait", 0.0, 60.0, "s")?,
        })
    }
}

/// The obstacles (`obstacle_topics` with their ids and input types) and the topic pattern.
fn obstacles(v: &Values) -> Result<(Vec<ObstacleSpec>, String), ParamError> {
    let topics = sa(v, "obstacle_topics")?;
    let topic_pattern = st(v, "obstacle_topic_pattern")?;
    if !topic_pattern.is_empty() {
        super::topics::TopicPattern::parse(&topic_pattern, "/", "/n")
            .map_err(|e| invalid("obstacle_topic_pattern", e.to_string()))?;
    }
    if topics.is_empty() && topic_pattern.is_empty() {
        return Err(ParamError::Invalid {
            key: "obstacle_topics".into(),
            why:
                "must list at least one pose topic, e.g. -p obstacle_topics:=\"['/uav/pose']\", or set obstacle_topic_pattern"
                    .into(),
        });
    }
    if topics.len() > MAX_OBSTACLES {
        let n = topics.len();
        return Err(invalid(
            "obstacle_topics",
            format!("lists {n} topics, at most {MAX_OBSTACLES} are supported"),
        ));
    }
    for t in &topics {
        check_name_len("obstacle_topics", t)?;
        check_topic_syntax("obstacle_topics", t)?;
    }
    let ids = sa(v, "obstacle_ids")?;
    if !ids.is_empty() && ids.len() != topics.len() {
        return Err(ParamError::Invalid {
            key: "obstacle_ids".into(),
            why: format!(
                "has {} entries for {} obstacle_topics (give one per topic or none)",
                ids.len(),
                topics.len()
            ),
        });
    }
    let types = sa(v, "obstacle_types")?;
    if types.len() > 1 && types.len() != topics.len() {
        return Err(ParamError::Invalid {
            key: "obstacle_types".into(),
            why: format!(
                "has {} entries for {} obstacle_topics (give one per topic, one for all, or none)",
                types.len(),
                topics.len()
            ),
        });
    }
    let mut obstacles = Vec::new();
    for (i, topic) in topics.iter().enumerate() {
        let id = if ids.is_empty() {
            default_id(topic)
        } else {
            ids[i].trim_matches('/').to_string()
        };
        check_name_len("obstacle_ids", &id)?;
        check_topic_syntax("obstacle_ids", &format!("/{id}/predicted_path"))?;
        if obstacles.iter().any(|o: &ObstacleSpec| o.id == id) {
            return Err(ParamError::Invalid {
                key: "obstacle_ids".into(),
                why: format!("obstacle id `{id}` occurs twice"),
            });
        }
        let ty = match types.len() {
            0 => "PoseStamped",
            1 => types[0].as_str(),
            _ => types[i].as_str(),
        };
        let input_type = InputType::parse(ty).ok_or_else(|| ParamError::Invalid {
            key: "obstacle_types".into(),
            why: format!("`{ty}` is not one of PoseStamped, PoseWithCovarianceStamped, Odometry, PointStamped"),
        })?;
        obstacles.push(ObstacleSpec {
            topic: topic.clone(),
            id,
            input_type,
        });
    }
    Ok((obstacles, topic_pattern))
}

/// `horizon` and `time_step`, s: each within bounds, the step at most the horizon and at most 200
/// steps.
fn forecast_grid(v: &Values) -> Result<(f64, f64), ParamError> {
    let horizon_s = within(v, "horizon", MIN_PERIOD_S, MAX_HORIZON_S, "s")?;
    let time_step_s = within(v, "time_step", MIN_PERIOD_S, MAX_HORIZON_S, "s")?;
    if time_step_s > horizon_s {
        return Err(ParamError::Invalid {
            key: "time_step".into(),
            why: format!("must be ≤ horizon ({horizon_s} s), got {time_step_s}"),
        });
    }
    let steps = (horizon_s / time_step_s - 1e-9).ceil();
    if steps > 200.0 {
        return Err(ParamError::Invalid {
            key: "time_step".into(),
            why: format!(
                "horizon / time_step = {steps} steps; at most 200 keep a forecast message well under 64 KiB"
            ),
        });
    }
    Ok((horizon_s, time_step_s))
}

/// `input_reliability`.
fn input_reliability(v: &Values) -> Result<Reliability, ParamError> {
    let r = match st(v, "input_reliability")?.as_str() {
        "best_effort" => Reliability::BestEffort,
        "reliable" => Reliability::Reliable,
        other => {
            return Err(ParamError::Invalid {
                key: "input_reliability".into(),
                why: format!("must be `best_effort` or `reliable`, got `{other}`"),
            })
        }
    };
    Ok(r)
}

/// `markers_topic`, `diagnostics_topic` (valid topic names) and `path_frame_override` (at most
/// [`MAX_FRAME_ID_BYTES`]).
fn output_names(v: &Values) -> Result<(String, String, String), ParamError> {
    let markers_topic = st(v, "markers_topic")?;
    check_topic_syntax("markers_topic", &markers_topic)?;
    let diagnostics_topic = st(v, "diagnostics_topic")?;
    check_topic_syntax("diagnostics_topic", &diagnostics_topic)?;
    let path_frame_override = st(v, "path_frame_override")?;
    if path_frame_override.len() > MAX_FRAME_ID_BYTES {
        let n = path_frame_override.len();
        return Err(invalid(
            "path_frame_override",
            format!("is {n} bytes long, at most {MAX_FRAME_ID_BYTES}"),
        ));
    }
    Ok((markers_topic, diagnostics_topic, path_frame_override))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn defaults() -> Values {
        node_specs()
            .into_iter()
            .map(|s| (s.name.to_string(), s.default))
            .collect()
    }

    #[test]
    fn derives_ids_and_types() {
        let mut v = defaults();
        v.insert(
            "obstacle_topics".into(),
            ParameterValue::StringArray(vec!["/uav1/pose".into(), "/mocap/a".into()]),
        );
        v.insert(
            "obstacle_types".into(),
            ParameterValue::StringArray(vec!["PoseStamped".into(), "nav_msgs/msg/Odometry".into()]),
        );
        let p = NodeParams::from_values(&v).unwrap();
        assert_eq!(p.obstacles[0].id, "uav1");
        assert_eq!(p.obstacles[1].id, "mocap/a");
        assert_eq!(p.obstacles[1].input_type, InputType::Odometry);
        assert_eq!(p.horizon_s, 2.0);
    }

    #[test]
    fn invalid_values_name_the_key() {
        let base = {
            let mut v = defaults();
            v.insert(
                "obstacle_topics".into(),
                ParameterValue::StringArray(vec!["/uav/pose".into()]),
            );
            v
        };
        let check = |key: &str, val: ParameterValue| {
            let mut v = base.clone();
            v.insert(key.into(), val);
            let e = NodeParams::from_values(&v).unwrap_err();
            assert!(e.to_string().contains(&format!("`{key}`")), "{e}");
        };
        check("obstacle_topics", ParameterValue::StringArray(vec![]));
        check(
            "obstacle_topics",
            ParameterValue::StringArray(vec!["/bad topic".into()]),
        );
        check(
            "obstacle_ids",
            ParameterValue::StringArray(vec!["a".into(), "b".into()]),
        );
        check(
            "obstacle_types",
            ParameterValue::StringArray(vec!["Twist".into()]),
        );
        check("horizon", ParameterValue::Double(-1.0));
        check("horizon", ParameterValue::Double(f64::NAN));
        check("time_step", ParameterValue::Double(5.0));
        check("time_step", ParameterValue::Double(0.0001));
        check(
            "input_reliability",
            ParameterValue::String("sometimes".into()),
        );
        check("input_depth", ParameterValue::Integer(0));
        check("prediction_period", ParameterValue::String("fast".into()));
        let long = "x".repeat(MAX_STRING_PARAM_BYTES + 1);
        check("path_frame_override", ParameterValue::String(long.clone()));
        check("obstacle_ids", ParameterValue::StringArray(vec![long]));
        let many: Vec<String> = (0..=MAX_OBSTACLES).map(|i| format!("/o{i}/pose")).collect();
        check("obstacle_topics", ParameterValue::StringArray(many.clone()));
        let mut v = base.clone();
        v.insert(
            "obstacle_topics".into(),
            ParameterValue::StringArray(many[..MAX_OBSTACLES].to_vec()),
        );
        assert_eq!(
            NodeParams::from_values(&v).unwrap().obstacles.len(),
            MAX_OBSTACLES
        );
        // Physical bounds and sizes, each refused naming its key.
        check("prediction_period", ParameterValue::Double(1e-300));
        check("prediction_period", ParameterValue::Double(1e6));
        check("horizon", ParameterValue::Double(1e300));
        check("stale_timeout", ParameterValue::Double(1e-6));
        check("max_sample_rate", ParameterValue::Double(1e9));
        check("marker_lifetime", ParameterValue::Double(1e300));
        check("max_position", ParameterValue::Double(0.0));
        check("max_future", ParameterValue::Double(-1.0));
        check("obstacle_radius", ParameterValue::Double(-0.5));
        check(
            "obstacle_radii",
            ParameterValue::StringArray(vec!["uav=big".into()]),
        );
        check(
            "path_frame_override",
            ParameterValue::String("f".repeat(MAX_FRAME_ID_BYTES + 1)),
        );
        check(
            "obstacle_topics",
            ParameterValue::StringArray(vec![format!("/{}", "a".repeat(MAX_NAME_BYTES))]),
        );
        check(
            "obstacle_topics",
            ParameterValue::StringArray(
                (0..=MAX_OBSTACLES).map(|i| format!("/o{i}/pose")).collect(),
            ),
        );
        check(
            "obstacle_ids",
            ParameterValue::StringArray(vec!["i".repeat(MAX_NAME_BYTES + 1)]),
        );
        let mut v = base.clone();
        v.insert(
            "obstacle_topics".into(),
            ParameterValue::StringArray(vec!["/a/pose".into(), "/a/pose".into()]),
        );
        assert!(NodeParams::from_values(&v)
            .unwrap_err()
            .to_string()
            .contains("twice"));
    }

    #[test]
    fn pattern_and_shards() {
        let mut v = defaults();
        let e = NodeParams::from_values(&v).unwrap_err().to_string();
        assert!(
            e.contains("`obstacle_topics`") && e.contains("obstacle_topic_pattern"),
            "{e}"
        );
        v.insert("obstacle_topic_pattern".into(), s("/*/pose"));
        let p = NodeParams::from_values(&v).unwrap();
        assert!(p.obstacles.is_empty());
        assert_eq!(p.topic_pattern, "/*/pose");
        assert_eq!(p.shard, Shard::default());
        assert_eq!(p.forget_after_s, 10.0);
        v.insert("shard_count".into(), ParameterValue::Integer(3));
        v.insert("shard_index".into(), ParameterValue::Integer(2));
        assert_eq!(
            NodeParams::from_values(&v).unwrap().shard,
            Shard { count: 3, index: 2 }
        );
        let check = |key: &str, val: ParameterValue, says: &str| {
            let mut v = v.clone();
            v.insert(key.into(), val);
            let e = NodeParams::from_values(&v).unwrap_err().to_string();
            assert!(e.contains(&format!("`{key}`")) && e.contains(says), "{e}");
        };
        check("shard_index", ParameterValue::Integer(3), "shard_count = 3");
        check("shard_index", ParameterValue::Integer(-1), "got -1");
        check("shard_count", ParameterValue::Integer(0), "1..=1024");
        check("shard_count", ParameterValue::Integer(5000), "1..=1024");
        check("shard_count", ParameterValue::Double(2.0), "integer");
        check("obstacle_topic_pattern", s("/a/**x"), "whole segment");
        check(
            "obstacle_topic_pattern",
            s("/a b"),
            "not a valid topic pattern",
        );
        check(
            "obstacle_forget_after",
            ParameterValue::Double(-1.0),
            "got -1",
        );
    }

    #[test]
    fn yaml_values_convert_by_declared_type() {
        let like = ParameterValue::Double(0.0);
        assert_eq!(
            yaml_to_param("horizon", &Value::Int(2), &like).unwrap(),
            ParameterValue::Double(2.0)
        );
        let e = yaml_to_param("horizon", &Value::String("x".into()), &like).unwrap_err();
        assert!(e.to_string().contains("`horizon`"));
        let seq = crate::yaml::parse("['/a/pose', '/b/pose']").unwrap();
        assert_eq!(
            yaml_to_param(
                "obstacle_topics",
                &seq,
                &ParameterValue::StringArray(vec![])
            )
            .unwrap(),
            ParameterValue::StringArray(vec!["/a/pose".into(), "/b/pose".into()])
        );
        assert_eq!(
            coerce("horizon", &ParameterValue::Integer(3), &like).unwrap(),
            ParameterValue::Double(3.0)
        );
        assert!(coerce("horizon", &ParameterValue::String("3".into()), &like).is_err());
    }
}

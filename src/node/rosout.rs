//! Log lines on `/rosout`: a `tracing` layer hands every log event of this crate at or above a
//! level (`--ros-args --log-level`, default info) to the running node, which publishes it as
//! `rcl_interfaces/msg/Log` (see `runner.rs`).
//!
//! The layer never blocks the code that logs: records go through a bounded channel and are
//! dropped (and counted) when it is full. Before the node runs, or after it stopped, records are
//! not kept. Log lines that are rate-limited on stderr are rate-limited here the same way (they
//! are one event each). `Log.function` is the Rust module path of the log call (`tracing`
//! records no function names); `Log.file` and `Log.line` are the call's source location.

use std::fmt::Write as _;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use tokio::sync::mpsc;
use tracing::field::{Field, Visit};
use tracing::{Event, Level, Subscriber};
use tracing_subscriber::layer::{Context, Layer};

/// One log line for `/rosout`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Record {
    /// When it was logged, ns since the Unix epoch (host clock).
    pub stamp_ns: i64,
    /// `rcl_interfaces/msg/Log` level: 10 debug, 20 info, 30 warn, 40 error.
    pub level: u8,
    /// The message, with any structured fields appended as `key=value`.
    pub msg: String,
    /// Source file of the log call.
    pub file: String,
    /// Module path of the log call.
    pub function: String,
    /// Source line of the log call.
    pub line: u32,
}

/// Where records go while a node runs.
static SINK: Mutex<Option<mpsc::Sender<Record>>> = Mutex::new(None);
/// Records dropped because the channel was full.
static DROPPED: AtomicU64 = AtomicU64::new(0);

/// Only events whose target starts with this are published (never DDS's own logs, which would
/// loop back through the `/rosout` writer).
const OUR_TARGET: &str = "obstacle_forecaster";

/// The `tracing` layer feeding `/rosout`.
pub struct RosoutLayer {
    min: Option<Level>,
}

impl RosoutLayer {
    /// Publishes events at `min` and above; `None` publishes nothing (`--disable-rosout-logs`).
    pub fn new(min: Option<Level>) -> Self {
        Self { min }
    }
}

/// The level of a ROS 2 `--log-level` value (`debug`, `info`, `warn`, `error`, `fatal`; fatal
/// is error here, unset or unknown is info).
pub fn level_from_ros(value: Option<&str>) -> Level {
    match value.map(|s| s.trim().to_ascii_lowercase()).as_deref() {
        Some("debug") | Some("trace") => Level::DEBUG,
        Some("warn") | Some("warning") => Level::WARN,
        Some("error") | Some("fatal") => Level::ERROR,
        _ => Level::INFO,
    }
}

/// `rcl_interfaces/msg/Log` level of a `tracing` level.
pub fn ros_level(l: Level) -> u8 {
    match l {
        Level::ERROR => 40,
        Level::WARN => 30,
        Level::INFO => 20,
        _ => 10,
    }
}

/// rcl's logger name of node `name` in `namespace`: the namespace's segments and the name
/// joined by dots (`/robot1` + `forecaster` → `robot1.forecaster`; `/` + `forecaster` →
/// `forecaster`), as rqt_console and `ros2 topic echo /rosout` show it.
pub fn logger_name(namespace: &str, name: &str) -> String {
    namespace
        .split('/')
        .filter(|s| !s.is_empty())
        .chain(std::iter::once(name))
        .collect::<Vec<_>>()
        .join(".")
}

/// Starts handing records to a new channel of `capacity`; returns its receiver. Replaces the
/// receiver of a previous call.
pub fn attach(capacity: usize) -> mpsc::Receiver<Record> {
    let (tx, rx) = mpsc::channel(capacity.max(1));
    *SINK.lock().unwrap_or_else(|e| e.into_inner()) = Some(tx);
    rx
}

/// Stops handing records over (the receiver then ends once drained).
pub fn detach() {
    *SINK.lock().unwrap_or_else(|e| e.into_inner()) = None;
}

/// Records dropped so far because the node fell behind publishing them.
pub fn dropped() -> u64 {
    DROPPED.load(Ordering::Relaxed)
}

/// Collects an event's message and fields.
struct Text(String);

impl Visit for Text {
    fn record_str(&mut self, field: &Field, value: &str) {
        if field.name() == "message" {
            self.0.insert_str(0, value);
        } else {
            let _ = write!(self.0, " {}={value}", field.name());
        }
    }

    fn record_debug(&mut self, field: &Field, value: &dyn std::fmt::Debug) {
        if field.name() == "message" {
            let s = format!("{value:?}");
            self.0.insert_str(0, &s);
        } else {
            let _ = write!(self.0, " {}={value:?}", field.name());
        }
    }
}

impl<S: Subscriber> Layer<S> for RosoutLayer {
    fn on_event(&self, event: &Event<'_>, _ctx: Context<'_, S>) {
        let meta = event.metadata();
        let Some(min) = self.min else { return };
        if *meta.level() > min || !meta.target().starts_with(OUR_TARGET) {
            return;
        }
        let guard = SINK.lock().unwrap_or_else(|e| e.into_inner());
        let Some(tx) = guard.as_ref() else { return };
        let mut text = Text(String::new());
        event.record(&mut text);
        let rec = Record {
            stamp_ns: super::clock::system_ns(),
            level: ros_level(*meta.level()),
            msg: text.0,
            file: meta.file().unwrap_or_default().to_string(),
            function: meta.module_path().unwrap_or_default().to_string(),
            line: meta.line().unwrap_or(0),
        };
        if tx.try_send(rec).is_err() {
            DROPPED.fetch_add(1, Ordering::Relaxed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tracing_subscriber::layer::SubscriberExt;

    #[test]
    fn names_and_levels_follow_ros() {
        assert_eq!(
            logger_name("/", "obstacle_forecaster"),
            "obstacle_forecaster"
        );
        assert_eq!(
            logger_name("/robot1/perception", "fc"),
            "robot1.perception.fc"
        );
        assert_eq!(level_from_ros(None), Level::INFO);
        assert_eq!(level_from_ros(Some("WARN")), Level::WARN);
        assert_eq!(level_from_ros(Some("fatal")), Level::ERROR);
        assert_eq!(level_from_ros(Some("debug")), Level::DEBUG);
        assert_eq!(ros_level(Level::WARN), 30);
        assert_eq!(ros_level(Level::TRACE), 10);
    }

    #[test]
    fn events_at_or_above_the_level_reach_the_sink_with_their_location_unless_disabled() {
        let sub = tracing_subscriber::registry().with(RosoutLayer::new(Some(Level::INFO)));
        let mut rx = attach(16);
        tracing::subscriber::with_default(sub, || {
            tracing::debug!("below the level");
            let line = line!() + 1;
            tracing::warn!(obstacle = "uav", "frame changed");
            tracing::info!("running");
            tracing::warn!(target: "rustdds::x", "not ours");
            let w = rx.try_recv().unwrap();
            assert_eq!(w.level, 30);
            assert_eq!(w.msg, "frame changed obstacle=uav");
            assert!(w.file.ends_with("rosout.rs"), "{}", w.file);
            assert_eq!(w.line, line);
            assert_eq!(w.function, "obstacle_forecaster::node::rosout::tests");
            assert_eq!(rx.try_recv().unwrap().msg, "running");
            assert!(rx.try_recv().is_err());
            detach();
            tracing::warn!("after detach");
            assert!(rx.try_recv().is_err());
        });
        // Disabled (`--disable-rosout-logs`): nothing, even while attached. One test, as the
        // sink is process-wide.
        let sub = tracing_subscriber::registry().with(RosoutLayer::new(None));
        let mut rx = attach(4);
        tracing::subscriber::with_default(sub, || tracing::error!("x"));
        assert!(rx.try_recv().is_err());
        detach();
    }
}

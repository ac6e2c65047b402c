//! Rate limits for the node's log lines on stderr and `/rosout`.
//!
//! - [`RateLimited`]: the warnings about one obstacle's input (dropped samples, resets, full
//!   queues, unreadable messages). At most one line per period per obstacle, whatever its kind;
//!   the line counts, by kind, what was held back since the previous one. A hostile input that
//!   trips every gate at once therefore writes one line per period, not one per kind.
//! - [`ThirdPartyLimit`]: the log lines of the DDS libraries (RustDDS, ros2-client) on stderr,
//!   which repeat without bound (e.g. one per discovery message): at most one per period per
//!   source line; a background thread reports what was held back once a minute.

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tracing::field::{Field, Visit};
use tracing::{warn, Event, Metadata};
use tracing_subscriber::layer::{Context, Filter};

/// Warns at most once per period per obstacle (one instance per obstacle and task); counts,
/// by kind, the warnings it held back and names them in the next line.
pub struct RateLimited {
    last: Option<Instant>,
    held: BTreeMap<&'static str, u64>,
    every: Duration,
}

impl RateLimited {
    /// A limiter letting one line through per `every`.
    pub fn new(every: Duration) -> Self {
        Self {
            last: None,
            held: BTreeMap::new(),
            every,
        }
    }

    /// The line to log now for a warning of `kind` about `id` (`None`: held back and counted).
    pub fn line(
        &mut self,
        kind: &'static str,
        id: &str,
        msg: impl FnOnce() -> String,
    ) -> Option<String> {
        let now = Instant::now();
        if self
            .last
            .is_some_and(|t| now.duration_since(t) < self.every)
        {
            *self.held.entry(kind).or_default() += 1;
            return None;
        }
        self.last = Some(now);
        let mut line = format!("{id}: {}", msg());
        if !self.held.is_empty() {
            let held: Vec<String> = self.held.iter().map(|(k, n)| format!("{k} ×{n}")).collect();
            let _ = write!(
                line,
                " (held back in the last {} s: {})",
                self.every.as_secs_f64(),
                held.join(", ")
            );
            self.held.clear();
        }
        Some(line)
    }
}

/// Logs a warning through a [`RateLimited`] when it is due:
/// `warn_limited!(limiter, kind, id, || message)`. A macro, so that the log line (and its
/// `/rosout` file, function and line) is the caller's.
#[macro_export]
macro_rules! warn_limited {
    ($limiter:expr, $kind:expr, $id:expr, $msg:expr) => {
        if let Some(line) = $limiter.line($kind, $id, $msg) {
            ::tracing::warn!("{line}");
        }
    };
}

/// Events whose target starts with this are the project's own (not limited here).
const OUR_TARGET: &str = "obstacle_forecaster";

/// A per-layer filter letting through at most one log line per `every` per source line of the
/// DDS libraries (events of other crates, including those bridged from the `log` crate, keyed
/// by their original target, file and line); the project's own events pass untouched.
#[derive(Clone)]
pub struct ThirdPartyLimit {
    every: Duration,
    last: Arc<Mutex<HashMap<String, Instant>>>,
    held: Arc<AtomicU64>,
}

/// The original source of a `log` record bridged into `tracing` (its `log.*` fields).
#[derive(Default)]
struct LogSource {
    target: Option<String>,
    file: Option<String>,
    line: Option<u64>,
}

impl Visit for LogSource {
    fn record_str(&mut self, field: &Field, value: &str) {
        match field.name() {
            "log.target" => self.target = Some(value.to_string()),
            "log.file" => self.file = Some(value.to_string()),
            _ => {}
        }
    }
    fn record_u64(&mut self, field: &Field, value: u64) {
        if field.name() == "log.line" {
            self.line = Some(value);
        }
    }
    fn record_debug(&mut self, _field: &Field, _value: &dyn std::fmt::Debug) {}
}

impl ThirdPartyLimit {
    /// A filter passing one line per source per `every`; when `report` is set, a background
    /// thread logs once per `report` how many lines were held back (nothing when none were).
    pub fn new(every: Duration, report: Option<Duration>) -> Self {
        let f = Self {
            every,
            last: Arc::new(Mutex::new(HashMap::new())),
            held: Arc::new(AtomicU64::new(0)),
        };
        if let Some(period) = report {
            let held = f.held.clone();
            let _ = std::thread::Builder::new()
                .name("log-limit".into())
                .spawn(move || loop {
                    std::thread::sleep(period);
                    let n = held.swap(0, Ordering::Relaxed);
                    if n > 0 {
                        warn!(
                            "{n} log lines of the DDS libraries held back in the last {} s (at most one per {} s per source line)",
                            period.as_secs(),
                            every.as_secs()
                        );
                    }
                });
        }
        f
    }

    /// Lines held back since the last report.
    pub fn held(&self) -> u64 {
        self.held.load(Ordering::Relaxed)
    }

    /// True when an event from `key` may be written now.
    fn admit(&self, key: String) -> bool {
        let now = Instant::now();
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        match last.get(&key) {
            Some(t) if now.duration_since(*t) < self.every => {
                self.held.fetch_add(1, Ordering::Relaxed);
                false
            }
            _ => {
                // Bounded: sources are source lines of the libraries, but never keep more
                // than a few thousand.
                if last.len() > 4096 {
                    last.clear();
                }
                last.insert(key, now);
                true
            }
        }
    }
}

impl<S> Filter<S> for ThirdPartyLimit {
    fn enabled(&self, _meta: &Metadata<'_>, _cx: &Context<'_, S>) -> bool {
        true
    }

    fn event_enabled(&self, event: &Event<'_>, _cx: &Context<'_, S>) -> bool {
        let meta = event.metadata();
        let mut src = LogSource::default();
        event.record(&mut src);
        let target = src.target.as_deref().unwrap_or(meta.target());
        if target.starts_with(OUR_TARGET) {
            return true;
        }
        let file = src.file.as_deref().or(meta.file()).unwrap_or("");
        let line = src.line.or(meta.line().map(u64::from)).unwrap_or(0);
        self.admit(format!("{target} {file}:{line}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_line_per_period_whatever_the_kind_with_the_held_back_counted() {
        let mut r = RateLimited::new(Duration::from_millis(200));
        assert_eq!(
            r.line("a", "o", || "first".into()).as_deref(),
            Some("o: first")
        );
        for _ in 0..3 {
            assert!(r.line("b", "o", || unreachable!()).is_none());
        }
        assert!(r.line("a", "o", || unreachable!()).is_none());
        std::thread::sleep(Duration::from_millis(250));
        assert_eq!(
            r.line("c", "o", || "later".into()).as_deref(),
            Some("o: later (held back in the last 0.2 s: a ×1, b ×3)")
        );
        assert!(r.line("c", "o", || unreachable!()).is_none());
    }

    #[test]
    fn third_party_lines_are_limited_per_source() {
        let f = ThirdPartyLimit::new(Duration::from_secs(60), None);
        assert!(f.admit("rustdds a.rs:1".into()));
        assert!(!f.admit("rustdds a.rs:1".into()));
        assert!(f.admit("rustdds a.rs:2".into()));
        assert!(!f.admit("rustdds a.rs:2".into()));
        assert_eq!(f.held(), 2);
    }
}

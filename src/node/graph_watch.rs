//! The graph watcher of `obstacle_topic_pattern`: scans the publications DDS discovery knows
//! (RustDDS's `discovered_writers`, other participants only) and feeds them to a
//! [`Tracker`], whose changes the node applies.
//!
//! When: at start, within [`EVENT_DELAY`] of a graph event from ros2-client's spinner (a remote
//! node's `ros_discovery_info` update, a writer matched or lost; several events make one scan),
//! and every [`SCAN_PERIOD`] whatever happens (events are best effort: ros2-client drops them
//! when its channel is full, and a node's entity update may arrive before the writer's own
//! discovery data). Discovery runs on the host's monotonic clock, not on `/clock`, and so do
//! these timers and `obstacle_forget_after`.

use super::topics::{input_type, ros_topic, Change, Counts, Discovered, Tracker};
use futures::{Stream, StreamExt};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::watch;

/// Longest time between two scans.
pub const SCAN_PERIOD: Duration = Duration::from_secs(1);
/// Delay of the scan after a graph event (events within it share the scan).
pub const EVENT_DELAY: Duration = Duration::from_millis(200);

/// The pose publications of other participants that discovery knows now.
pub fn snapshot(participant: &rustdds::DomainParticipant) -> Vec<Discovered> {
    participant
        .discovered_writers()
        .iter()
        .filter_map(|w| {
            let d = &w.publication_topic_data;
            Some(Discovered {
                topic: ros_topic(&d.topic_name)?,
                input_type: input_type(&d.type_name)?,
            })
        })
        .collect()
}

/// Runs the watcher until `shutdown`: scans with `scan`, passes each change to `apply` (in
/// order: forgets before adds) and stores the tracker's counts in `counts`.
/// `forget_after` is read at every scan (a run-time parameter).
pub async fn run<E: Stream + Unpin>(
    mut tracker: Tracker,
    scan: impl Fn() -> Vec<Discovered>,
    mut events: Option<E>,
    forget_after: impl Fn() -> Duration,
    mut apply: impl FnMut(Change),
    counts: Arc<Mutex<Counts>>,
    mut shutdown: watch::Receiver<bool>,
) {
    let mut tick = tokio::time::interval(EVENT_DELAY);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut dirty = true;
    let mut last: Option<Instant> = None;
    loop {
        tokio::select! {
            _ = shutdown.changed() => break,
            ev = next_event(&mut events) => {
                if ev.is_none() {
                    // The spinner stopped: keep scanning on the timer alone.
                    events = None;
                }
                dirty = true;
            }
            _ = tick.tick() => {
                let now = Instant::now();
                if !dirty && last.is_some_and(|t| now.duration_since(t) < SCAN_PERIOD) {
                    continue;
                }
                dirty = false;
                last = Some(now);
                for change in tracker.update(&scan(), now, forget_after()) {
                    apply(change);
                }
                *counts.lock().unwrap() = tracker.counts();
            }
        }
    }
}

async fn next_event<E: Stream + Unpin>(events: &mut Option<E>) -> Option<()> {
    match events {
        Some(e) => e.next().await.map(|_| ()),
        None => std::future::pending().await,
    }
}

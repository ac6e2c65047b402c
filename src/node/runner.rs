//! The live node on ros2-client and tokio.
//!
//! Tasks:
//! - the ros2-client spinner (graph events, parameter services);
//! - a rosout task publishing the log lines (see [`rosout`]) on `/rosout`;
//! - per obstacle, a **subscription task** that takes messages off DDS, converts them to
//!   [`InputSample`]s and hands them over a bounded channel (never blocking DDS);
//! - per obstacle, an **obstacle task**, a thin front on the obstacle's [`Driver`] (the
//!   I/O-free loop `replay` runs too, [`crate::driver`]): it pushes the samples with their
//!   arrival on the node's clock, the ticks of a timer and parameter updates, and carries out the
//!   driver's actions. The driver refits on the first sample at or after the obstacle's next
//!   refit slot (its own phase of `prediction_period`: the tracked obstacles' phases spread evenly
//!   in the order of a stable hash of their ids and re-spread as they come and go,
//!   [`super::schedule`]), or
//!   on a tick once the input paused for a period. The fit — a forecast from the models installed
//!   last — runs on tokio's blocking pool, at most one per CPU this process may use at a time
//!   (`available_parallelism`, i.e. its `sched_getaffinity` mask and cgroup quota), or, when it
//!   may use one CPU, in place on the runtime thread (`FitPlace`: there a second thread only
//!   time-sliced with the samples being taken off DDS), and at most one per obstacle (the task
//!   waits for its fit, then takes the samples that arrived meanwhile as one burst); the fit's
//!   thread publishes `<id>/predicted_path`, `<id>/forecast` and the `~/debug` entry as soon as
//!   it ends. The identifications the driver asks for between the
//!   fits run on as many threads under `SCHED_IDLE` ([`super::identify_pool`]), at most one out per
//!   obstacle; the task installs what they found when they come back.
//!   After `stale_timeout` without an accepted sample the driver asks for one `stale` forecast;
//! - a rounds task publishing every obstacle's newest forecast of each `prediction_period` on
//!   `~/forecasts` ([`super::outputs`]);
//! - a markers task publishing one MarkerArray per `prediction_period` with what changed;
//! - a diagnostics task publishing a DiagnosticArray every `diagnostics_period`;
//! - with `obstacle_topic_pattern`, the graph watcher ([`graph_watch`]) starting and forgetting
//!   obstacles as their topics come and go ([`super::topics`]). Only this instance's shard of
//!   the obstacles is tracked ([`super::shard`]).
//!
//! Every timer and timeout runs on the node's [`Clock`]: the host clock, or `/clock` with
//! `use_sim_time` (a task feeding it from the `/clock` subscription).
//!
//! Parameter changes arrive through ros2-client's parameter services, are validated as a whole
//! ([`Settings::with_change`]) and reach the obstacle tasks through a watch channel: they apply
//! at the next refit. SIGINT / SIGTERM (or `run_for`) stop every task, then the node.
//!
//! Latency, reported in diagnostics and in the exit summary: from the moment a sample is taken
//! off DDS to the return of the `publish` of the forecast that starts from it ("in-node"), and,
//! when the writer sent a source timestamp, from that timestamp ("pose-to-publish", same host
//! clock).

use super::clock::{system_ns, Clock};
use super::diag::{node_status, obstacle_status};
use super::discovery::Discovery;
use super::graph_watch;
use super::identify_pool::{Done, IdentifyPool};
use super::name_check;
use super::names::NameContext;
use super::outputs::{NodeOutputs, ObstaclePubs};
use super::params::{ObstacleSpec, Reliability};
use super::rosout;
use super::settings::Settings;
use super::topics::{Change, Counts, TopicPattern, Tracker};
use super::warn_limit::RateLimited;
use crate::driver::{Action, Driver, Event, Schedule};
use crate::engine::PredictorKind;
use crate::input::{InputSample, InputType};
use crate::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use crate::msgs::geometry_msgs::{PointStamped, PoseStamped, PoseWithCovarianceStamped};
use crate::msgs::nav_msgs::Odometry;
use crate::msgs::rosgraph_msgs::Clock as ClockMsg;
use crate::msgs::std_msgs::Header;
use crate::msgs::visualization_msgs::{Marker, MarkerArray};
use crate::msgs::RosMsg;
use crate::pipeline::{Pipeline, StaleOutputs};
use futures::StreamExt;
use ros2_client::log::Log;
use ros2_client::parameters::ParameterValue;
use ros2_client::qos::{Durability, History, QosProfile, Reliability as QosReliability, WhenFull};
use ros2_client::{Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::rc::Rc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use thiserror::Error;
use tokio::sync::{mpsc, oneshot, watch};
use tracing::{error, info, warn};

/// Why the node could not start or run.
#[derive(Debug, Error)]
pub enum NodeError {
    /// DDS / ros2-client refused to create something.
    #[error("cannot create {what}: {source}")]
    Create {
        /// What was being created.
        what: String,
        /// The library's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A topic name is invalid.
    #[error(transparent)]
    Name(#[from] super::names::NameError),
    /// Another node of the same fully qualified name is in the graph (see [`name_check`]).
    #[error("a node named `{name}` is already running on domain {domain} (participant {participant}); not starting a second one: give this one another name (`-r __node:=NAME` or `-r __ns:=/NS`) or stop the other")]
    NameTaken {
        /// The fully qualified node name.
        name: String,
        /// The DDS domain.
        domain: u16,
        /// The other participant's GID.
        participant: String,
    },
}

fn create_err(
    what: impl Into<String>,
    why: impl std::error::Error + Send + Sync + 'static,
) -> NodeError {
    NodeError::Create {
        what: what.into(),
        source: Box::new(why),
    }
}

/// Counts and latency percentiles of a run (printed as JSON at exit).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct RunSummary {
    /// Wall time the node ran, s.
    pub run_s: f64,
    /// Samples taken off DDS.
    pub received: u64,
    /// Samples dropped because an obstacle's queue was full (the obstacle fell behind).
    pub queue_drops: u64,
    /// Messages that could not be deserialized.
    pub receive_errors: u64,
    /// Forecasts published.
    pub published: u64,
    /// Stale notices published.
    pub stale: u64,
    /// Publish calls that failed.
    pub publish_errors: u64,
    /// In-node latency percentiles, ms (p50, p90, p99, max).
    pub in_node_ms: Option<[f64; 4]>,
    /// Pose-to-publish latency percentiles from the writer's source timestamp, ms.
    pub pose_to_publish_ms: Option<[f64; 4]>,
    /// Forecast time percentiles (from the installed models), ms.
    pub fit_ms: Option<[f64; 4]>,
    /// Identification time percentiles (on the identification threads), ms.
    pub identify_ms: Option<[f64; 4]>,
    /// Per-obstacle counters of the obstacles tracked at exit (a forgotten one's go with it).
    pub obstacles: BTreeMap<String, crate::pipeline::Counters>,
}

/// Reservoir of latencies, ms: the newest `cap` values, allocated and written once up front
/// (the resident size does not creep as it fills).
struct Lat {
    v: Vec<f64>,
    len: usize,
    next: usize,
}

impl Lat {
    /// The node-wide reservoirs' size (the exit summary's percentiles).
    const NODE: usize = 1 << 16;
    /// An obstacle's recent latencies (its diagnostics entry).
    const RECENT: usize = 1000;

    fn new(cap: usize) -> Self {
        Self {
            v: vec![f64::NAN; cap.max(1)],
            len: 0,
            next: 0,
        }
    }

    fn push(&mut self, x: f64) {
        self.v[self.next] = x;
        self.next = (self.next + 1) % self.v.len();
        self.len = (self.len + 1).min(self.v.len());
    }

    /// p50, p90, p99 and max of what it holds.
    fn pct(&self) -> Option<[f64; 4]> {
        if self.len == 0 {
            return None;
        }
        let mut s = self.v[..self.len].to_vec();
        s.sort_by(f64::total_cmp);
        let q =
            |p: f64| s[((p / 100.0 * s.len() as f64).ceil().max(1.0) as usize).min(s.len()) - 1];
        Some([q(50.0), q(90.0), q(99.0), *s.last().unwrap()])
    }
}

struct Stats {
    received: u64,
    queue_drops: u64,
    receive_errors: u64,
    published: u64,
    stale: u64,
    publish_errors: u64,
    in_node: Lat,
    e2e: Lat,
    fit: Lat,
    identify: Lat,
    counters: BTreeMap<String, crate::pipeline::Counters>,
}

impl Default for Stats {
    fn default() -> Self {
        Self {
            received: 0,
            queue_drops: 0,
            receive_errors: 0,
            published: 0,
            stale: 0,
            publish_errors: 0,
            in_node: Lat::new(Lat::NODE),
            e2e: Lat::new(Lat::NODE),
            fit: Lat::new(Lat::NODE),
            identify: Lat::new(Lat::NODE),
            counters: BTreeMap::new(),
        }
    }
}

/// One received sample with its arrival time.
struct Incoming {
    sample: InputSample,
    arrived: Instant,
    /// Arrival on the node's clock, ns (`None` while simulation time is unknown).
    arrived_ns: Option<i64>,
    /// Writer's source timestamp, ns since the epoch.
    source_ns: Option<i64>,
}

fn input_qos(s: &Settings) -> QosProfile {
    let rel = match s.node.input_reliability {
        Reliability::BestEffort => QosReliability::BestEffort,
        Reliability::Reliable => QosReliability::Reliable {
            when_full: WhenFull::DEFAULT,
        },
    };
    QosProfile::subscription_default()
        .reliability(rel)
        .durability(Durability::Volatile)
        .history(History::KeepLast {
            depth: s.node.input_depth,
        })
}

fn output_qos(s: &Settings) -> QosProfile {
    QosProfile::publisher_default()
        .reliability(QosReliability::Reliable {
            when_full: WhenFull::Wait(Duration::from_millis(5)),
        })
        .durability(Durability::Volatile)
        .history(History::KeepLast {
            depth: s.node.output_depth,
        })
}

fn type_name<M: RosMsg>() -> MessageTypeName {
    let mut parts = M::type_name().split('/');
    let pkg = parts.next().unwrap_or_default();
    let ty = parts.last().unwrap_or_default();
    MessageTypeName::new(pkg, ty)
}

/// A publisher of `M` on `topic` (resolved) with `qos`.
pub(super) fn publisher<M: RosMsg>(
    node: &mut Node,
    topic: &str,
    qos: &QosProfile,
) -> Result<Publisher<M>, NodeError> {
    let name = Name::parse(topic).map_err(|e| create_err(format!("topic {topic}"), e))?;
    let t = node
        .create_topic(&name, type_name::<M>(), qos)
        .map_err(|e| create_err(format!("topic {topic}"), e))?;
    node.create_publisher::<M>(&t, Some(qos.clone()))
        .map_err(|e| create_err(format!("publisher {topic}"), e))
}

/// Spawns the subscription task of one topic, generic over the input type.
fn spawn_subscription<M>(
    node: &mut Node,
    topic: &str,
    qos: &QosProfile,
    tx: mpsc::Sender<Incoming>,
    stats: Arc<Mutex<Stats>>,
    mut shutdown: watch::Receiver<bool>,
    id: String,
    clock: Clock,
) -> Result<tokio::task::JoinHandle<()>, NodeError>
where
    M: RosMsg + Send + 'static,
    for<'a> &'a M: Into<InputSample>,
{
    let name = Name::parse(topic).map_err(|e| create_err(format!("topic {topic}"), e))?;
    let t = node
        .create_topic(&name, type_name::<M>(), qos)
        .map_err(|e| create_err(format!("topic {topic}"), e))?;
    let sub = node
        .create_subscription::<M>(&t, Some(qos.clone()))
        .map_err(|e| create_err(format!("subscription {topic}"), e))?;
    Ok(tokio::task::spawn_local(async move {
        let mut log = RateLimited::new(Duration::from_secs(5));
        let stream = sub.async_stream();
        futures::pin_mut!(stream);
        loop {
            tokio::select! {
                _ = shutdown.changed() => break,
                item = stream.next() => match item {
                    Some(Ok((msg, info))) => {
                        let arrived = Instant::now();
                        let arrived_ns = clock.now_ns();
                        let source_ns = info.source_timestamp().map(|t| t.to_nanos());
                        let sample: InputSample = (&msg).into();
                        let full = tx.try_send(Incoming { sample, arrived, arrived_ns, source_ns }).is_err();
                        let mut st = stats.lock().unwrap();
                        st.received += 1;
                        if full {
                            st.queue_drops += 1;
                            drop(st);
                            crate::warn_limited!(log, "queue", &id, || "input queue full, sample dropped (the obstacle falls behind)".into());
                        }
                    }
                    Some(Err(e)) => {
                        stats.lock().unwrap().receive_errors += 1;
                        crate::warn_limited!(log, "recv", &id, || format!("cannot read a message: {e:?}"));
                    }
                    None => break,
                },
            }
        }
    }))
}

/// What a refit published (from the fit's thread).
struct Published {
    /// Both publishes succeeded.
    ok: bool,
    /// When the publishes returned (monotonic, and ns since the epoch).
    done: Instant,
    done_ns: i64,
    /// Fit time, ms.
    fit_ms: f64,
    /// Markers, for the markers task.
    markers: Vec<Marker>,
}

/// A sample's tag through the [`Driver`]: its arrival and the writer's source time, ns since
/// the epoch (latency).
type Tag = (Instant, Option<i64>);

/// Everything one obstacle task needs (its [`Driver`] travels beside it, to the fit's thread
/// and back).
struct ObstacleTask {
    rx: mpsc::Receiver<Incoming>,
    pubs: ObstaclePubs,
    markers_tx: Option<mpsc::Sender<Vec<Marker>>>,
    fits: FitPlace,
    identify: IdentifyPool,
    diag: Arc<Mutex<DiagnosticStatus>>,
    settings: watch::Receiver<Arc<Settings>>,
    kind: PredictorKind,
    stats: Arc<Mutex<Stats>>,
    shutdown: watch::Receiver<bool>,
    /// Set when the obstacle is forgotten (see [`super::topics`]): publish `stale` if not yet
    /// done, then end (the pipeline is dropped).
    retire: watch::Receiver<bool>,
    clock: Clock,
    /// The node's fully qualified name (diagnostics names).
    node_name: Arc<str>,
    /// This obstacle's rank among the tracked ones and their number ([`restagger`]).
    stagger: watch::Receiver<(usize, usize)>,
}

impl ObstacleTask {
    /// This obstacle's diagnostics entry now, with node-level values `extra`.
    fn status(&self, d: &Driver<Tag>, extra: Vec<KeyValue>, cur: &Settings) -> DiagnosticStatus {
        obstacle_status(
            d.pipeline().diagnostic(extra),
            &self.node_name,
            cur.engine.choice,
        )
    }

    /// Publishes the `stale` forecast and deletes the markers, warning `why`.
    async fn publish_stale(
        &mut self,
        d: &Driver<Tag>,
        st: StaleOutputs,
        why: &str,
        cur: &Settings,
    ) {
        warn!("{}: {why}: stale", d.pipeline().id());
        if !self.pubs.publish_stale(st.forecast, st.debug).await {
            self.stats.lock().unwrap().publish_errors += 1;
        }
        if let Some(tx) = &self.markers_tx {
            let _ = tx.try_send(st.markers);
        }
        self.stats.lock().unwrap().stale += 1;
        *self.diag.lock().unwrap() = self.status(d, vec![], cur);
    }

    /// The task: a thin front on the obstacle's [`Driver`]. It pushes the samples as they
    /// arrive (with everything queued behind them, so a burst that arrived during a fit is
    /// taken whole), the ticks of a timer on the node's clock and parameter updates, and carries
    /// out what the driver asks (refit and publish, go stale, warn).
    async fn run(mut self, mut d: Driver<Tag>) {
        let mut lp = Loop::new(d.pipeline().id(), self.settings.borrow().clone());
        let tick_ns = d.settings().tick_ns();
        let mut tick = self.clock.interval(Duration::from_nanos(tick_ns as u64));
        // the identification out on the pool, if any
        let mut found: Option<oneshot::Receiver<Done>> = None;
        loop {
            tokio::select! {
                done = async {
                    match found.as_mut() {
                        Some(rx) => rx.await,
                        None => std::future::pending().await,
                    }
                } => {
                    found = None;
                    match done {
                        Ok((f, ms)) => {
                            d.install(f);
                            self.stats.lock().unwrap().identify.push(ms);
                        }
                        Err(_) => d.identification_lost(),
                    }
                }
                _ = self.shutdown.changed() => break,
                _ = self.retire.changed() => break,
                changed = self.settings.changed() => {
                    if changed.is_err() { break; }
                    let new = self.settings.borrow_and_update().clone();
                    self.apply_settings(&mut d, &mut lp, new);
                }
                changed = self.stagger.changed() => {
                    if changed.is_err() { break; }
                    let (rank, of) = *self.stagger.borrow_and_update();
                    d.push(Event::Stagger { rank, of });
                }
                msg = self.rx.recv() => {
                    let Some(inc) = msg else { break };
                    if !d.refit_due_at(inc.arrived_ns) {
                        // not forecast on: the obstacles of the same burst that are go first
                        tokio::task::yield_now().await;
                    }
                    push_sample(&mut d, inc);
                    self.push_queued(&mut d);
                }
                _ = tick.tick() => {
                    self.push_queued(&mut d);
                    d.push(Event::Tick { now_ns: self.clock.now_ns() });
                }
            }
            match self.act(d, &mut lp, &mut found).await {
                Some(back) => d = back,
                None => return,
            }
        }
        self.finish(d, lp).await;
    }

    /// Carries out what the driver asks until it has nothing more; `None` when the node is
    /// shutting down or a fit's thread failed.
    async fn act(
        &mut self,
        mut d: Driver<Tag>,
        lp: &mut Loop,
        found: &mut Option<oneshot::Receiver<Done>>,
    ) -> Option<Driver<Tag>> {
        while let Some(a) = d.poll() {
            match a {
                Action::Accepted(tag) => lp.newest = Some(tag),
                Action::Warn { kind, message } => {
                    crate::warn_limited!(lp.log, kind, &lp.id, || message.clone())
                }
                Action::Receiving => info!("{}: receiving again", lp.id),
                Action::Stale { outputs, why } => {
                    let cur = lp.cur.clone();
                    self.publish_stale(&d, outputs, &why, &cur).await;
                }
                Action::Identify => {
                    if let Some(id) = d.identification() {
                        *found = Some(self.identify.submit(id));
                    }
                }
                Action::Fit => {
                    let (back, out) = match &self.fits {
                        FitPlace::InPlace => {
                            let out = fit_and_publish(&mut d, &self.pubs);
                            (d, out)
                        }
                        FitPlace::Pool(permits) => {
                            refit_off_thread(d, self.pubs.clone(), permits, &lp.id).await?
                        }
                    };
                    d = back;
                    if let Some(p) = out {
                        self.record(&d, lp, p);
                    }
                }
            }
        }
        Some(d)
    }

    /// Follows a parameter update: the engine (a new factory), the pipeline's settings and the
    /// refit period and phase (applied by the driver before its next event).
    fn apply_settings(&mut self, d: &mut Driver<Tag>, lp: &mut Loop, new: Arc<Settings>) {
        let factory = if new.engine != lp.cur.engine {
            match new.factory(self.kind) {
                Ok(f) => Some(f),
                // Parameter updates are validated before they are published.
                Err(e) => {
                    warn!(obstacle = %lp.id, "engine parameters not applied: {e}");
                    None
                }
            }
        } else {
            None
        };
        d.push(Event::Settings {
            settings: new.driver(),
            factory,
        });
        lp.cur = new;
    }

    /// Pushes every queued sample into the driver.
    fn push_queued(&mut self, d: &mut Driver<Tag>) {
        while let Ok(inc) = self.rx.try_recv() {
            push_sample(d, inc);
        }
    }

    /// Counts what a refit published, hands its markers on, and updates the diagnostics entry
    /// (fit time and the recent latency percentiles).
    fn record(&mut self, d: &Driver<Tag>, lp: &mut Loop, p: Published) {
        if let Some(tx) = &self.markers_tx {
            // Markers are best effort: dropped (never queued without bound) when behind.
            let _ = tx.try_send(p.markers);
        }
        let mut st = self.stats.lock().unwrap();
        if p.ok {
            st.published += 1;
        } else {
            st.publish_errors += 1;
        }
        st.fit.push(p.fit_ms);
        if let Some((arrived, src)) = lp.newest {
            let ms = p.done.duration_since(arrived).as_secs_f64() * 1e3;
            st.in_node.push(ms);
            lp.lat_recent.push(ms);
            if let Some(src) = src {
                st.e2e.push((p.done_ns - src) as f64 * 1e-6);
            }
        }
        st.counters.insert(lp.id.clone(), d.pipeline().counters());
        drop(st);
        // The entry is read once per `diagnostics_period`: refresh it at most every 0.25 s (the
        // percentiles sort the recent latencies) and after the first fit.
        if lp.diag_at.is_some_and(|t| t.elapsed() < DIAG_REFRESH) {
            return;
        }
        lp.diag_at = Some(Instant::now());
        let q = lp.lat_recent.pct().unwrap_or([0.0; 4]);
        let kv = |k: &str, v: String| KeyValue {
            key: k.into(),
            value: v,
        };
        *self.diag.lock().unwrap() = self.status(
            d,
            vec![
                kv("fit_ms", format!("{:.3}", p.fit_ms)),
                kv("latency_ms_p50", format!("{:.3}", q[0])),
                kv("latency_ms_p99", format!("{:.3}", q[2])),
                kv("latency_ms_max", format!("{:.3}", q[3])),
            ],
            &lp.cur,
        );
    }

    /// At the end: a forgotten obstacle publishes `stale` (unless it is) and takes its counters
    /// with it; otherwise its counters stay for the summary at exit.
    async fn finish(mut self, mut d: Driver<Tag>, lp: Loop) {
        if *self.retire.borrow() {
            if !d.is_stale() {
                if let Some(st) = d.pipeline_mut().stale() {
                    self.publish_stale(&d, st, "no publisher left", &lp.cur)
                        .await;
                }
            }
            self.stats.lock().unwrap().counters.remove(&lp.id);
            info!("{}: unsubscribed and freed", lp.id);
            return;
        }
        self.stats
            .lock()
            .unwrap()
            .counters
            .insert(lp.id, d.pipeline().counters());
    }
}

/// An obstacle task's state between events.
struct Loop {
    id: String,
    log: RateLimited,
    cur: Arc<Settings>,
    /// Newest accepted sample's arrival and source time (for latency).
    newest: Option<Tag>,
    lat_recent: Lat,
    /// When the diagnostics entry was last refreshed after a fit.
    diag_at: Option<Instant>,
}

/// How often a fit refreshes its obstacle's diagnostics entry at most.
const DIAG_REFRESH: Duration = Duration::from_millis(250);

impl Loop {
    fn new(id: &str, cur: Arc<Settings>) -> Self {
        Self {
            id: id.to_string(),
            log: RateLimited::new(Duration::from_secs(5)),
            cur,
            newest: None,
            lat_recent: Lat::new(Lat::RECENT),
            diag_at: None,
        }
    }
}

/// Where the fits (forecasts from the installed models) run.
#[derive(Clone)]
enum FitPlace {
    /// On the obstacle task's thread, the runtime's: the process may use one CPU, where a fit on
    /// another thread would only time-slice with the samples being taken off DDS, and so finish
    /// later (a forecast due is worth more than the samples of obstacles not due yet).
    InPlace,
    /// On tokio's blocking pool, at most this many at a time (one per CPU the process may use).
    Pool(Arc<tokio::sync::Semaphore>),
}

impl FitPlace {
    /// In place on one CPU, else a pool of one fit per CPU.
    fn for_cpus(cpus: usize) -> Self {
        if cpus <= 1 {
            FitPlace::InPlace
        } else {
            FitPlace::Pool(Arc::new(tokio::sync::Semaphore::new(cpus)))
        }
    }
}

/// Fits and publishes at once, on the calling thread.
fn fit_and_publish(d: &mut Driver<Tag>, pubs: &ObstaclePubs) -> Option<Published> {
    d.fit().map(|o| {
        let ok = pubs.publish(o.path, o.forecast, o.debug);
        Published {
            ok,
            done: Instant::now(),
            done_ns: system_ns(),
            fit_ms: o.fit_time_s * 1e3,
            markers: o.markers,
        }
    })
}

/// Refits on the blocking pool, at most one fit per core at a time (more would only
/// time-slice: longer fits, more threads and memory, none finishing sooner), and publishes from
/// the fit's thread as soon as it ends (no hop back to the DDS thread, which may be busy taking a
/// burst of samples off DDS). `None` when the node is shutting down or the fit's thread failed.
async fn refit_off_thread(
    mut d: Driver<Tag>,
    pubs: ObstaclePubs,
    permits: &Arc<tokio::sync::Semaphore>,
    id: &str,
) -> Option<(Driver<Tag>, Option<Published>)> {
    let permit = permits.clone().acquire_owned().await.ok()?;
    let joined = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        let out = fit_and_publish(&mut d, &pubs);
        (d, out)
    })
    .await;
    match joined {
        Ok(x) => Some(x),
        Err(e) => {
            // Cannot happen (the pipeline catches engine panics); end this obstacle only.
            error!("{id}: refit task failed: {e}; obstacle stopped");
            None
        }
    }
}

/// Pushes one received sample, on the node's clock at its arrival.
fn push_sample(d: &mut Driver<Tag>, inc: Incoming) {
    d.push(Event::Sample {
        sample: inc.sample,
        now_ns: inc.arrived_ns,
        tag: (inc.arrived, inc.source_ns),
    });
}

/// One tracked obstacle: its subscription and obstacle tasks, diagnostics entry and retire
/// signal.
struct Slot {
    id: String,
    diag: Arc<Mutex<DiagnosticStatus>>,
    retire: watch::Sender<bool>,
    /// Its rank among the tracked obstacles and their number ([`restagger`]).
    stagger: watch::Sender<(usize, usize)>,
    sub: tokio::task::JoinHandle<()>,
    task: tokio::task::JoinHandle<()>,
}

/// The tracked obstacles (fixed list and pattern), in the order they were added.
type Obstacles = Arc<Mutex<Vec<Slot>>>;

/// What every obstacle's tasks share.
struct ObstacleEnv {
    names: NameContext,
    in_qos: QosProfile,
    out_qos: QosProfile,
    stats: Arc<Mutex<Stats>>,
    shutdown: watch::Receiver<bool>,
    clock: Clock,
    markers_tx: Option<mpsc::Sender<Vec<Marker>>>,
    fits: FitPlace,
    identify: IdentifyPool,
    settings: watch::Receiver<Arc<Settings>>,
    /// The method every obstacle's predictor is built as.
    kind: PredictorKind,
    /// The node's fully qualified name (diagnostics names).
    node_name: Arc<str>,
    /// `~/debug`, `~/forecasts` and the per-obstacle publishers' factory.
    outputs: NodeOutputs,
}

/// Subscribes to `in_topic` (resolved) and starts the tasks of obstacle `ob` with the current
/// settings.
fn start_obstacle(
    node: &mut Node,
    env: &ObstacleEnv,
    ob: &ObstacleSpec,
    in_topic: String,
) -> Result<Slot, NodeError> {
    let settings = env.settings.borrow().clone();
    let path_topic = env.names.topic(&format!("{}/predicted_path", ob.id))?;
    let fc_topic = env.names.topic(&format!("{}/forecast", ob.id))?;
    let (tx, rx) = mpsc::channel::<Incoming>(4096);
    // One subscription task per obstacle, generic over the input message type.
    macro_rules! subscribe {
        ($msg:ty) => {
            spawn_subscription::<$msg>(
                node,
                &in_topic,
                &env.in_qos,
                tx,
                env.stats.clone(),
                env.shutdown.clone(),
                ob.id.clone(),
                env.clock.clone(),
            )?
        };
    }
    let sub = match ob.input_type {
        InputType::PoseStamped => subscribe!(PoseStamped),
        InputType::PoseWithCovarianceStamped => subscribe!(PoseWithCovarianceStamped),
        InputType::Odometry => subscribe!(Odometry),
        InputType::PointStamped => subscribe!(PointStamped),
    };
    let pubs = env
        .outputs
        .obstacle(node, &path_topic, &fc_topic, &env.out_qos)?;
    let pipeline = Pipeline::new(
        ob.id.clone(),
        settings.pipeline(),
        settings
            .factory(env.kind)
            .map_err(|e| create_err("predictor", e))?,
    );
    let driver = Driver::new(pipeline, settings.driver(), Schedule::Slots);
    let diag = Arc::new(Mutex::new(obstacle_status(
        driver.pipeline().diagnostic(vec![]),
        &env.node_name,
        settings.engine.choice,
    )));
    info!(
        "obstacle `{}`: {} ({}) -> {path_topic}, {fc_topic}",
        ob.id,
        in_topic,
        ob.input_type.ros_name()
    );
    let (retire, retire_rx) = watch::channel(false);
    // Never a real rank: the first `restagger` always reaches the task.
    let (stagger, stagger_rx) = watch::channel((usize::MAX, 0));
    let task = ObstacleTask {
        rx,
        pubs,
        markers_tx: env.markers_tx.clone(),
        fits: env.fits.clone(),
        identify: env.identify.clone(),
        diag: diag.clone(),
        settings: env.settings.clone(),
        kind: env.kind,
        stats: env.stats.clone(),
        shutdown: env.shutdown.clone(),
        retire: retire_rx,
        clock: env.clock.clone(),
        node_name: env.node_name.clone(),
        stagger: stagger_rx,
    };
    Ok(Slot {
        id: ob.id.clone(),
        diag,
        retire,
        stagger,
        sub,
        task: tokio::task::spawn_local(task.run(driver)),
    })
}

/// Applies one change of the pattern's topic set: starts an obstacle, or forgets one (its
/// diagnostics entry goes at once; its task publishes `stale` if needed and ends, dropping
/// the pipeline and the publishers; the subscription is dropped with its task).
fn apply_change(node: &RefCell<Node>, env: &ObstacleEnv, obstacles: &Obstacles, change: Change) {
    match change {
        Change::Add(ob) => {
            let topic = ob.topic.clone();
            match start_obstacle(&mut node.borrow_mut(), env, &ob, topic) {
                Ok(slot) => obstacles.lock().unwrap().push(slot),
                Err(e) => warn!("{}: cannot track it: {e}", ob.topic),
            }
        }
        Change::Forget(id) => {
            let mut obs = obstacles.lock().unwrap();
            if let Some(i) = obs.iter().position(|o| o.id == id) {
                let o = obs.remove(i);
                let _ = o.retire.send(true);
                o.sub.abort();
            }
        }
    }
    restagger(obstacles);
}

/// Spreads the refit phases of the tracked obstacles evenly over the period, in the order of
/// their ids' stable hash ([`super::schedule::ranks`]): sent to every obstacle task.
fn restagger(obstacles: &Obstacles) {
    let obs = obstacles.lock().unwrap();
    let ranks = super::schedule::ranks(&obs.iter().map(|o| o.id.as_str()).collect::<Vec<_>>());
    for (o, rank) in obs.iter().zip(ranks) {
        o.stagger.send_if_modified(|v| {
            let new = (rank, obs.len());
            std::mem::replace(v, new) != new
        });
    }
}

/// Publishes the log records of [`rosout`] on `/rosout` (rcl_interfaces/msg/Log as `name`;
/// reliable, transient local, depth 100, as rcl's rosout publisher but for its depth 1000).
fn spawn_rosout(
    node: &mut Node,
    context: &Context,
    name: String,
    mut shutdown: watch::Receiver<bool>,
) -> Result<tokio::task::JoinHandle<()>, NodeError> {
    let qos = QosProfile::publisher_default()
        .reliability(QosReliability::Reliable {
            when_full: WhenFull::Wait(Duration::from_millis(5)),
        })
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 100 });
    let pubr: Publisher<Log> = node
        .create_publisher(&context.get_rosout_topic(), Some(qos))
        .map_err(|e| create_err("publisher /rosout", e))?;
    let mut rx = rosout::attach(1024);
    Ok(tokio::task::spawn_local(async move {
        let publish = async |r: rosout::Record| {
            let _ = pubr
                .async_publish(Log {
                    stamp: ros2_client::builtin_interfaces::Time::from_nanos(r.stamp_ns),
                    level: r.level,
                    name: name.clone(),
                    msg: r.msg,
                    file: r.file,
                    function: r.function,
                    line: r.line,
                })
                .await;
        };
        loop {
            tokio::select! {
                _ = shutdown.changed() => break,
                r = rx.recv() => match r {
                    Some(r) => publish(r).await,
                    None => break,
                },
            }
        }
        rosout::detach();
        while let Ok(r) = rx.try_recv() {
            publish(r).await;
        }
    }))
}

/// Subscribes to `/clock` (rosgraph_msgs/Clock, best effort, depth 1 as ROS 2's clock QoS) and
/// returns the simulation clock it feeds, with the subscription's task.
fn spawn_sim_clock(
    node: &mut Node,
    mut shutdown: watch::Receiver<bool>,
) -> Result<(Clock, tokio::task::JoinHandle<()>), NodeError> {
    let qos = QosProfile::subscription_default()
        .reliability(QosReliability::BestEffort)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 1 });
    let name = Name::parse("/clock").map_err(|e| create_err("topic /clock", e))?;
    let t = node
        .create_topic(&name, type_name::<ClockMsg>(), &qos)
        .map_err(|e| create_err("topic /clock", e))?;
    let sub = node
        .create_subscription::<ClockMsg>(&t, Some(qos))
        .map_err(|e| create_err("subscription /clock", e))?;
    let (tx, rx) = watch::channel(None);
    let task = tokio::task::spawn_local(async move {
        let stream = sub.async_stream();
        futures::pin_mut!(stream);
        let mut log = RateLimited::new(Duration::from_secs(5));
        loop {
            tokio::select! {
                _ = shutdown.changed() => break,
                item = stream.next() => match item {
                    Some(Ok((msg, _))) => {
                        let ns = msg.clock.to_nanos();
                        if tx.borrow().is_none() {
                            info!("first /clock message: {:.3} s", ns as f64 * 1e-9);
                        }
                        tx.send_replace(Some(ns));
                    }
                    Some(Err(e)) => crate::warn_limited!(log, "recv", "/clock", || format!("cannot read a message: {e:?}")),
                    None => break,
                },
            }
        }
    });
    Ok((Clock::sim(rx), task))
}

/// Runs the node until SIGINT / SIGTERM or `run_for`; returns the run's summary.
///
/// Must run inside a [`tokio::task::LocalSet`] (ros2-client's streams are not `Send`): all
/// DDS I/O runs on that one thread, the fits on tokio's blocking pool. See [`run_blocking`].
pub async fn run(
    settings: Settings,
    names: NameContext,
    discovery: Discovery,
    kind: PredictorKind,
    run_for: Option<Duration>,
) -> Result<RunSummary, NodeError> {
    for w in &discovery.warnings {
        warn!("{w}");
    }
    let participant = discovery
        .builder()
        .build()
        .map_err(|e| create_err("DDS participant", e))?;
    let context =
        Context::from_domain_participant(participant).map_err(|e| create_err("ROS context", e))?;
    let (settings_tx, settings_rx) = watch::channel(Arc::new(settings.clone()));
    let node_name =
        NodeName::new(&names.namespace, &names.node).map_err(|e| create_err("node name", e))?;
    let mut node = context
        .new_node(node_name, node_options(&settings, settings_tx))
        .map_err(|e| create_err("node", e))?;
    let spinner = node.spinner().map_err(|e| create_err("spinner", e))?;
    let spin_task = tokio::task::spawn_local(spinner.spin());
    refuse_a_taken_name(&mut node, &context, &names, &settings, &discovery).await?;

    let (shutdown_tx, shutdown_rx) = watch::channel(false);
    let stats = Arc::new(Mutex::new(Stats::default()));
    let out_qos = output_qos(&settings);
    let mut tasks = Vec::new();
    tasks.push(spawn_rosout(
        &mut node,
        &context,
        rosout::logger_name(&names.namespace, &names.node),
        shutdown_rx.clone(),
    )?);
    let clock = if settings.use_sim_time {
        let (clock, task) = spawn_sim_clock(&mut node, shutdown_rx.clone())?;
        tasks.push(task);
        info!("use_sim_time: timers, timeouts and stamps follow /clock");
        clock
    } else {
        Clock::wall()
    };
    let front = Front {
        names: &names,
        settings: &settings,
        out_qos: &out_qos,
        stats: &stats,
        clock: &clock,
        shutdown: &shutdown_rx,
    };
    let markers_tx = match front.spawn_markers(&mut node)? {
        Some((tx, task)) => {
            tasks.push(task);
            Some(tx)
        }
        None => None,
    };
    let st = stats.clone();
    let (outputs, rounds_task) = NodeOutputs::spawn(
        &mut node,
        &names,
        &out_qos,
        clock.clone(),
        settings_rx.clone(),
        shutdown_rx.clone(),
        move || st.lock().unwrap().publish_errors += 1,
    )?;
    tasks.push(rounds_task);

    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    if cores <= 1 {
        info!(
            "forecasts run in place on the runtime thread, identifications on 1 thread \
             under SCHED_IDLE (this process may use 1 CPU)"
        );
    } else {
        info!(
            "forecasts run on up to {cores} threads at a time, identifications on {cores} \
             threads under SCHED_IDLE (the CPUs this process may use)"
        );
    }
    let identify =
        IdentifyPool::start(cores).map_err(|e| create_err("identification threads", e))?;
    let env = ObstacleEnv {
        names: names.clone(),
        in_qos: input_qos(&settings),
        out_qos: out_qos.clone(),
        stats: stats.clone(),
        shutdown: shutdown_rx.clone(),
        clock: clock.clone(),
        markers_tx,
        fits: FitPlace::for_cpus(cores),
        identify,
        settings: settings_rx.clone(),
        kind,
        node_name: names.fq_node_name().into(),
        outputs,
    };
    let obstacles: Obstacles = Default::default();
    let fixed = start_fixed_obstacles(&mut node, &env, &settings, &obstacles)?;
    let pattern = topic_pattern(&settings, &names)?;
    let pattern_counts = Arc::new(Mutex::new(Counts::default()));
    if settings.node.publish_diagnostics {
        let pattern_text = pattern.as_ref().map(|p| p.as_str().to_string());
        tasks.push(front.spawn_diagnostics(
            &mut node,
            env.node_name.clone(),
            &obstacles,
            &pattern_counts,
            pattern_text,
        )?);
    }
    let node = Rc::new(RefCell::new(node));
    let watcher = pattern.map(|p| {
        spawn_graph_watch(
            p,
            &node,
            &context,
            env,
            &obstacles,
            &fixed,
            pattern_counts,
            &settings_rx,
            &shutdown_rx,
        )
    });

    info!(
        "{} running with {} obstacle(s) on domain {}",
        names.fq_node_name(),
        obstacles.lock().unwrap().len(),
        discovery.domain_id
    );
    let started = Instant::now();
    wait_for_stop(run_for).await;
    info!("shutting down");
    let _ = shutdown_tx.send(true);
    stop_tasks(watcher, &obstacles, tasks).await;
    node.borrow().stop_spinner();
    if tokio::time::timeout(Duration::from_secs(1), spin_task)
        .await
        .is_err()
    {
        warn!("spinner did not stop within 1 s");
    }
    let summary = stats.lock().unwrap().summary(started.elapsed());
    Ok(summary)
}

/// The node's options: every parameter declared, and set requests validated against and applied
/// to the shared settings (published on `settings_tx` for the obstacles' next refit).
fn node_options(settings: &Settings, settings_tx: watch::Sender<Arc<Settings>>) -> NodeOptions {
    let shared = Arc::new(Mutex::new(Arc::new(settings.clone())));
    // /rosout is written by our own publisher (full logger name, source location, deeper
    // history than ros2-client's; see `spawn_rosout`).
    let mut opts = NodeOptions::new()
        .enable_rosout(false)
        .start_parameter_services(true);
    for (k, v) in &settings.values {
        opts = opts.declare_parameter(k, v.clone());
    }
    let check = shared.clone();
    opts = opts.parameter_validator(Box::new(move |name: &str, value: &ParameterValue| {
        let cur = check.lock().unwrap().clone();
        if cur.values.get(name) == Some(value) {
            return Ok(());
        }
        cur.with_change(name, value)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }));
    opts.parameter_set_action(Box::new(move |name: &str, value: &ParameterValue| {
        let mut guard = shared.lock().unwrap();
        if guard.values.get(name) == Some(value) {
            return Ok(());
        }
        let new = Arc::new(guard.with_change(name, value).map_err(|e| e.to_string())?);
        info!("parameter `{name}` set to {value:?}: applies at the next refit");
        *guard = new.clone();
        let _ = settings_tx.send(new);
        Ok(())
    }))
}

/// Waits `name_check_wait` for another node of the same fully qualified name in the graph and
/// refuses to start when one is there.
async fn refuse_a_taken_name(
    node: &mut Node,
    context: &Context,
    names: &NameContext,
    settings: &Settings,
    discovery: &Discovery,
) -> Result<(), NodeError> {
    let wait_s = settings.node.name_check_wait_s;
    if wait_s > 0.0 {
        info!(
            "checking the graph for another `{}` ({wait_s} s)",
            names.fq_node_name()
        );
    }
    let own = context.participant_entities_info().gid();
    let dup = name_check::find_duplicate(
        node,
        context,
        own,
        &names.namespace,
        &names.node,
        Duration::from_secs_f64(wait_s),
    )
    .await
    .map_err(|source| NodeError::Create {
        what: "ros_discovery_info reader".into(),
        source,
    })?;
    match dup {
        Some(other) => {
            node.stop_spinner();
            Err(NodeError::NameTaken {
                name: names.fq_node_name(),
                domain: discovery.domain_id,
                participant: format!("{other:?}"),
            })
        }
        None => Ok(()),
    }
}

/// What the node-level output tasks share.
struct Front<'a> {
    names: &'a NameContext,
    settings: &'a Settings,
    out_qos: &'a QosProfile,
    stats: &'a Arc<Mutex<Stats>>,
    clock: &'a Clock,
    shutdown: &'a watch::Receiver<bool>,
}

impl Front<'_> {
    /// The markers task (when `publish_markers`): the newest markers of every obstacle, one
    /// MarkerArray per `prediction_period`; returns the channel the obstacles send them on.
    fn spawn_markers(
        &self,
        node: &mut Node,
    ) -> Result<Option<(mpsc::Sender<Vec<Marker>>, tokio::task::JoinHandle<()>)>, NodeError> {
        if !self.settings.node.publish_markers {
            return Ok(None);
        }
        let topic = self.names.topic(&self.settings.node.markers_topic)?;
        let pubr: Publisher<MarkerArray> = publisher(node, &topic, self.out_qos)?;
        let (tx, mut rx) = mpsc::channel::<Vec<Marker>>(1024);
        let mut shutdown = self.shutdown.clone();
        let period = Duration::from_secs_f64(self.settings.node.prediction_period_s);
        let st = self.stats.clone();
        let clock = self.clock.clone();
        info!("markers on {topic}");
        let task = tokio::task::spawn_local(async move {
            let mut tick = clock.interval(period);
            // The newest marker per (namespace, id): bounded by obstacles × markers per obstacle.
            let mut pending: BTreeMap<(String, i32), Marker> = BTreeMap::new();
            loop {
                tokio::select! {
                    _ = shutdown.changed() => break,
                    m = rx.recv() => match m {
                        Some(m) => for mk in m { pending.insert((mk.ns.clone(), mk.id), mk); },
                        None => break,
                    },
                    _ = tick.tick() => {
                        if pending.is_empty() { continue; }
                        let markers: Vec<Marker> = std::mem::take(&mut pending).into_values().collect();
                        if pubr.async_publish(MarkerArray { markers }).await.is_err() {
                            st.lock().unwrap().publish_errors += 1;
                        }
                    }
                }
            }
        });
        Ok(Some((tx, task)))
    }

    /// The diagnostics task: every obstacle's status and the node's own, once per
    /// `diagnostics_period`.
    fn spawn_diagnostics(
        &self,
        node: &mut Node,
        node_name: Arc<str>,
        obstacles: &Obstacles,
        counts: &Arc<Mutex<Counts>>,
        pattern_text: Option<String>,
    ) -> Result<tokio::task::JoinHandle<()>, NodeError> {
        let topic = self.names.topic(&self.settings.node.diagnostics_topic)?;
        let pubr: Publisher<DiagnosticArray> = publisher(node, &topic, self.out_qos)?;
        let mut shutdown = self.shutdown.clone();
        let period = Duration::from_secs_f64(self.settings.node.diagnostics_period_s);
        let clock = self.clock.clone();
        let obstacles = obstacles.clone();
        let counts = counts.clone();
        let shard = self.settings.node.shard;
        Ok(tokio::task::spawn_local(async move {
            let mut tick = clock.interval(period);
            loop {
                tokio::select! {
                    _ = shutdown.changed() => break,
                    _ = tick.tick() => {
                        let mut status: Vec<DiagnosticStatus> = obstacles.lock().unwrap().iter().map(|o| o.diag.lock().unwrap().clone()).collect();
                        let counts = *counts.lock().unwrap();
                        status.push(node_status(&node_name, status.len(), shard, pattern_text.as_deref().map(|p| (p, counts))));
                        let stamp = crate::msgs::builtin_interfaces::Time::from_nanos(clock.stamp_ns());
                        let _ = pubr.async_publish(DiagnosticArray { header: Header::new(stamp, ""), status }).await;
                    }
                }
            }
        }))
    }
}

/// `obstacle_topics`' obstacles (those of this shard) started; returns every listed
/// `(resolved topic, id)` and how many of them this instance tracks.
fn start_fixed_obstacles(
    node: &mut Node,
    env: &ObstacleEnv,
    settings: &Settings,
    obstacles: &Obstacles,
) -> Result<(Vec<(String, String)>, usize), NodeError> {
    let shard = settings.node.shard;
    let mut fixed = Vec::new();
    for ob in &settings.node.obstacles {
        let in_topic = env.names.topic(&ob.topic)?;
        fixed.push((in_topic.clone(), ob.id.clone()));
        if shard.owns(&ob.id) {
            let slot = start_obstacle(node, env, ob, in_topic)?;
            obstacles.lock().unwrap().push(slot);
        }
    }
    restagger(obstacles);
    let tracked = obstacles.lock().unwrap().len();
    if shard.count > 1 {
        info!(
            "shard {}: {tracked} of {} obstacle(s) of obstacle_topics are this instance's",
            shard.label(),
            fixed.len()
        );
    }
    Ok((fixed, tracked))
}

/// `obstacle_topic_pattern`, parsed (`None` when empty).
fn topic_pattern(
    settings: &Settings,
    names: &NameContext,
) -> Result<Option<TopicPattern>, NodeError> {
    if settings.node.topic_pattern.is_empty() {
        return Ok(None);
    }
    let p = TopicPattern::parse(
        &settings.node.topic_pattern,
        &names.namespace,
        &names.fq_node_name(),
    )
    .map_err(|e| create_err("obstacle_topic_pattern", e))?;
    Ok(Some(p))
}

/// The graph watcher of `obstacle_topic_pattern`: starts and forgets obstacles as matching
/// topics come and go (see [`graph_watch`]).
#[allow(clippy::too_many_arguments)]
fn spawn_graph_watch(
    pattern: TopicPattern,
    node: &Rc<RefCell<Node>>,
    context: &Context,
    env: ObstacleEnv,
    obstacles: &Obstacles,
    (fixed, fixed_tracked): &(Vec<(String, String)>, usize),
    counts: Arc<Mutex<Counts>>,
    settings: &watch::Receiver<Arc<Settings>>,
    shutdown: &watch::Receiver<bool>,
) -> tokio::task::JoinHandle<()> {
    let shard = settings.borrow().node.shard;
    info!(
        "obstacle_topic_pattern `{}`: tracking the matching pose topics as they appear (shard {})",
        pattern.as_str(),
        shard.label()
    );
    let tracker = Tracker::new(pattern, shard, &env.names.namespace, fixed, *fixed_tracked);
    let participant = context.domain_participant();
    let events = node.borrow().status_receiver().map(Box::pin);
    let settings = settings.clone();
    let (node, obstacles) = (node.clone(), obstacles.clone());
    tokio::task::spawn_local(graph_watch::run(
        tracker,
        move || graph_watch::snapshot(&participant),
        events,
        move || Duration::from_secs_f64(settings.borrow().node.forget_after_s),
        move |change| apply_change(&node, &env, &obstacles, change),
        counts,
        shutdown.clone(),
    ))
}

/// Bounded shutdown: the tasks get 2 s together (an obstacle in the middle of a fit finishes
/// it first); whatever is still running then is aborted (a fit in flight is abandoned).
async fn stop_tasks(
    watcher: Option<tokio::task::JoinHandle<()>>,
    obstacles: &Obstacles,
    mut tasks: Vec<tokio::task::JoinHandle<()>>,
) {
    let deadline = tokio::time::Instant::now() + Duration::from_secs(2);
    if let Some(w) = watcher {
        // First, so that it adds no obstacle after the ones below are collected.
        let _ = tokio::time::timeout_at(deadline, w).await;
    }
    for o in std::mem::take(&mut *obstacles.lock().unwrap()) {
        tasks.push(o.sub);
        tasks.push(o.task);
    }
    for t in tasks {
        let abort = t.abort_handle();
        if tokio::time::timeout_at(deadline, t).await.is_err() {
            abort.abort();
        }
    }
}

impl Stats {
    /// The run's summary after `run` of running.
    fn summary(&self, run: Duration) -> RunSummary {
        RunSummary {
            run_s: run.as_secs_f64(),
            received: self.received,
            queue_drops: self.queue_drops,
            receive_errors: self.receive_errors,
            published: self.published,
            stale: self.stale,
            publish_errors: self.publish_errors,
            in_node_ms: self.in_node.pct(),
            pose_to_publish_ms: self.e2e.pct(),
            fit_ms: self.fit.pct(),
            identify_ms: self.identify.pct(),
            obstacles: self.counters.clone(),
        }
    }
}

async fn wait_for_stop(run_for: Option<Duration>) {
    let timer = async {
        match run_for {
            Some(d) => tokio::time::sleep(d).await,
            None => std::future::pending::<()>().await,
        }
    };
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        let (Ok(mut int), Ok(mut term)) = (
            signal(SignalKind::interrupt()),
            signal(SignalKind::terminate()),
        ) else {
            timer.await;
            return;
        };
        tokio::select! {
            _ = int.recv() => info!("SIGINT"),
            _ = term.recv() => info!("SIGTERM"),
            _ = timer => info!("run time elapsed"),
        }
    }
    #[cfg(not(unix))]
    {
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {},
            _ = timer => {},
        }
    }
}

/// Runs [`run`] on a current-thread tokio runtime with a `LocalSet` (the fits still run on
/// tokio's blocking pool).
pub fn run_blocking(
    settings: Settings,
    names: NameContext,
    discovery: Discovery,
    kind: PredictorKind,
    run_for: Option<Duration>,
) -> Result<RunSummary, NodeError> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| create_err("tokio runtime", e))?;
    let local = tokio::task::LocalSet::new();
    let result = local.block_on(&rt, run(settings, names, discovery, kind, run_for));
    drop(local);
    // Do not wait for an abandoned fit on the blocking pool.
    rt.shutdown_timeout(Duration::from_millis(500));
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_cpu_fits_in_place_more_on_a_pool_of_one_fit_per_cpu() {
        assert!(matches!(FitPlace::for_cpus(1), FitPlace::InPlace));
        assert!(matches!(FitPlace::for_cpus(0), FitPlace::InPlace));
        match FitPlace::for_cpus(3) {
            FitPlace::Pool(permits) => assert_eq!(permits.available_permits(), 3),
            FitPlace::InPlace => panic!("three CPUs: a pool"),
        }
    }
}

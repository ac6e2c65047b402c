//! Bag in → the node's per-obstacle [`Pipeline`] → bag out, on bag time.
//!
//! Every pose message of an obstacle topic (PoseStamped, PoseWithCovarianceStamped, Odometry,
//! PointStamped) is pushed, in log-time order, into that obstacle's [`Driver`] — the same
//! per-obstacle loop the live node runs — with the bag's log time as the clock (the node's clock
//! when a bag is played into it with `/clock`). The driver's timer ticks are simulated on log
//! time at `first log time + j·tick` (ticks that cannot matter, in a gap, are skipped), and
//! continue for `stale_timeout` after the last message, so refit slots, the refit of a paused
//! input and `stale` forecasts come out as the live node would publish them.
//! With [`ReplayOptions::eval_schedule`] (`replay --eval-schedule`) the driver refits on eval's
//! horizon instants instead: `t₀ + 1 s + j·prediction_period` on the header stamps (`t₀` = the
//! obstacle's first stamp), each with the samples stamped at or before it, skipped when no new
//! sample arrived — the instants of `eval --protocol horizon --every <prediction_period>`.
//!
//! Scoring uses `eval`'s own functions ([`crate::eval::protocol::truth_at`],
//! [`crate::eval::protocol::path_at`], [`crate::eval::metrics::summarize`]): each forecast from a
//! sample at or after `t₀ + 1 s` (the horizon protocol's warm-up) is scored at its own step times against
//! the truth — the `<topic>_truth` topic when the bag has one (and [`Truth::Auto`]), else the
//! obstacle's own later samples — interpolated linearly, skipping steps past the data or inside
//! gaps. With `time_step` = eval's grid (`min(0.05 s, horizon/10)`) and
//! [`ReplayOptions::eval_schedule`], the replayed error equals `eval`'s on the same samples;
//! without it, the forecasts of the first second (made, published, not scored) also feed the
//! engine's self-scoring, as in the live node.
//!
//! The output bag holds the node's topics: the inputs, `/<id>/predicted_path`, `/<id>/forecast`,
//! `/obstacle_forecaster/debug` (ForecastDebug), `/obstacle_forecaster/forecasts`
//! (ObstacleForecastArray: one per round of `prediction_period` of bag log time, from the bag's
//! first message, holding each obstacle's newest forecast of that round and stamped at its end —
//! the node's clock during a replay is the bag's log time), `markers_topic` (one MarkerArray per
//! round, the newest marker of each namespace and id, as the node's markers task merges them) and
//! `diagnostics_topic` (every `diagnostics_period`), with the node's output QoS depth.

use crate::bag::{read_bag, Bag, BagError, BagWriter, Qos, TopicId, WriterOptions};
use crate::driver::{Action, Driver, Event, Schedule};
use crate::engine::{Sample, Status};
use crate::eval::metrics::{summarize, Cycle, Summary};
use crate::eval::protocol::{is_static, score_steps, KeptForecast, HORIZON_WARMUP_S};
use crate::input::{decode, InputType};
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::geometry_msgs::{PointStamped, PoseStamped, PoseWithCovarianceStamped};
use crate::msgs::nav_msgs::{Odometry, Path};
use crate::msgs::obstacle_forecast::{ForecastDebug, ObstacleForecast, ObstacleForecastArray};
use crate::msgs::std_msgs::Header;
use crate::msgs::visualization_msgs::{Marker, MarkerArray};
use crate::node::diag::obstacle_status;
use crate::node::settings::Settings;
use crate::node::topics::{self, Discovered};
use crate::pipeline::{Outputs, Pipeline, PredictorFactory, StaleOutputs};
use crate::rounds::ForecastRound;
use std::collections::BTreeMap;
use std::path::{Path as FsPath, PathBuf};
use thiserror::Error;

/// The node name replay writes outputs as (the live node's default).
const REPLAY_NODE: &str = "/obstacle_forecaster";

/// What can go wrong in a replay.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// Reading or writing a bag failed.
    #[error(transparent)]
    Bag(#[from] BagError),
    /// No obstacle topic in the bag.
    #[error("{0}: no pose topic (PoseStamped, PoseWithCovarianceStamped, Odometry, PointStamped) to replay")]
    NoObstacles(String),
    /// A configured topic is missing or of another type.
    #[error("topic {topic}: {why}")]
    Topic { topic: String, why: String },
}

/// Which samples the forecasts are scored against.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Truth {
    /// `<topic>_truth` when the bag has it, else the obstacle's own samples.
    Auto,
    /// The obstacle's own (later) samples.
    Input,
}

/// How to pace the replay.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pace {
    /// As fast as possible.
    Fast,
    /// `rate` × real time on the bag's log-time axis.
    Rate(f64),
}

/// Options of a replay.
#[derive(Clone, Debug)]
pub struct ReplayOptions {
    /// Output bag directory (inputs + outputs), or none.
    pub out: Option<PathBuf>,
    /// Pace.
    pub pace: Pace,
    /// Truth used for scoring.
    pub truth: Truth,
    /// Show a progress bar (on a terminal, for bags with many messages).
    pub progress: bool,
    /// Refit on `eval --protocol horizon`'s instants on the header stamps, none before the 1 s
    /// warm-up (the engine scores its own forecasts, so earlier forecasts change its later
    /// state), and no staleness. Off: the live node's schedule on log time, from the first
    /// sample on (forecasts scored after 1 s).
    pub eval_schedule: bool,
    /// Keep every forecast path in the report (for plots).
    pub keep: bool,
}

/// An obstacle found in a bag.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BagObstacle {
    /// Topic.
    pub topic: String,
    /// Input type.
    pub input_type: InputType,
}

/// Pose topics of a bag that can be replayed, excluding `*_truth` topics.
pub fn pose_topics(bag: &crate::bag::Bag) -> Vec<BagObstacle> {
    let mut out: Vec<BagObstacle> = Vec::new();
    for c in &bag.channels {
        if c.topic.ends_with("_truth") || out.iter().any(|o| o.topic == c.topic) {
            continue;
        }
        if let Some(t) =
            InputType::parse(&c.schema_name).filter(|_| c.schema_name.contains("/msg/"))
        {
            out.push(BagObstacle {
                topic: c.topic.clone(),
                input_type: t,
            });
        }
    }
    out
}

/// The replay of one obstacle.
#[derive(Clone, Debug)]
pub struct ObstacleReplay {
    /// Obstacle id.
    pub id: String,
    /// Input topic.
    pub topic: String,
    /// Truth topic used, if any (else the input itself).
    pub truth_topic: Option<String>,
    /// Forecasts made.
    pub forecasts: usize,
    /// Forecasts by status name.
    pub statuses: BTreeMap<String, usize>,
    /// Every published number was finite.
    pub all_finite: bool,
    /// Messages on the topic that could not be decoded.
    pub undecodable: usize,
    /// The scored cycles.
    pub cycles: Vec<Cycle>,
    /// Scores (eval's metrics).
    pub summary: Summary,
    /// Pipeline counters.
    pub counters: crate::pipeline::Counters,
    /// Every forecast path from its latest sample (when [`ReplayOptions::keep`]).
    pub kept: Vec<KeptForecast>,
    /// The truth the forecasts were scored against (pipeline seconds).
    pub truth: Vec<Sample>,
}

/// The result of a replay.
#[derive(Clone, Debug)]
pub struct ReplayReport {
    /// The bag replayed.
    pub bag: PathBuf,
    /// One entry per obstacle.
    pub obstacles: Vec<ObstacleReplay>,
    /// The output bag directory, when written.
    pub out: Option<PathBuf>,
    /// Warnings of the bag reader.
    pub warnings: Vec<String>,
}

/// Scores one forecast against `truth` at its step times (eval's horizon rule).
fn score(out: &Outputs, truth: &[Sample], gap_s: f64) -> Cycle {
    let f = &out.raw;
    Cycle {
        steps: score_steps(f, out.last, &f.t, truth, gap_s),
        fallback: f.status != Status::Ok,
        static_path: is_static(f),
        refit_ms: out.fit_time_s * 1e3,
        model_weight: (f.model.is_some() || !f.hypotheses.is_empty()).then(|| f.model_weight()),
        age_s: 0.0,
    }
}

fn all_finite(o: &Outputs) -> bool {
    let d = &o.debug;
    let p3 = |p: &crate::msgs::geometry_msgs::Point| {
        p.x.is_finite() && p.y.is_finite() && p.z.is_finite()
    };
    o.raw.is_finite()
        && o.path.poses.iter().all(|p| p3(&p.pose.position))
        && crate::forecast_msgs::forecast_is_finite(&o.forecast)
        && [d.window_length, d.model_weight, d.tau, d.nu, d.fit_time]
            .iter()
            .all(|v| v.is_finite())
        && o.markers
            .iter()
            .all(|m| m.points.iter().all(p3) && p3(&m.pose.position))
}

struct Track {
    id: String,
    topic: String,
    ty: InputType,
    driver: Driver,
    /// The next simulated timer tick, ns of log time ([`Schedule::Slots`]).
    next_tick: i64,
    truth: Vec<Sample>,
    truth_topic: Option<String>,
    cycles: Vec<Cycle>,
    forecasts: usize,
    statuses: BTreeMap<String, usize>,
    finite: bool,
    undecodable: usize,
    kept: Option<Vec<KeptForecast>>,
    out_topics: Option<(TopicId, TopicId, TopicId)>,
}

/// The node-level output topics of a replay and its `~/forecasts` rounds: one per `period_ns`
/// of log time (see the module doc).
struct Rounds {
    /// `markers_topic`, unless `publish_markers` is off.
    markers: Option<TopicId>,
    /// The newest marker per (namespace, id) of the round in progress (the node's markers task).
    pending_markers: BTreeMap<(String, i32), Marker>,
    debug: TopicId,
    topic: TopicId,
    round: ForecastRound,
    /// End of the round in progress, ns of log time.
    end_ns: u64,
    period_ns: u64,
}

impl Rounds {
    /// Writes the rounds that ended at or before `log_time` (each at its end, when it holds a
    /// forecast) and moves on to the round holding `log_time` (empty rounds skipped in O(1)).
    fn close_until(&mut self, w: &mut BagWriter, log_time: u64) -> Result<(), ReplayError> {
        if log_time < self.end_ns {
            return Ok(());
        }
        self.write(w)?;
        let behind = (log_time - self.end_ns) / self.period_ns + 1;
        self.end_ns = self
            .end_ns
            .saturating_add(behind.saturating_mul(self.period_ns));
        Ok(())
    }

    /// Writes the round in progress at its end: its forecasts, if it holds one, and its markers
    /// merged into one MarkerArray, if any.
    fn write(&mut self, w: &mut BagWriter) -> Result<(), ReplayError> {
        let end = i64::try_from(self.end_ns).unwrap_or(i64::MAX);
        if let Some(m) = self.round.take(Time::from_nanos(end)) {
            w.write::<ObstacleForecastArray>(self.topic, self.end_ns, &m)?;
        }
        if let Some(id) = self.markers.filter(|_| !self.pending_markers.is_empty()) {
            let markers = std::mem::take(&mut self.pending_markers)
                .into_values()
                .collect();
            w.write(id, self.end_ns, &MarkerArray { markers })?;
        }
        Ok(())
    }

    /// Adds a refit's (or a stale notice's) markers to the round in progress.
    fn add_markers(&mut self, markers: Vec<Marker>) {
        for m in markers {
            self.pending_markers.insert((m.ns.clone(), m.id), m);
        }
    }
}

/// Where a refit's outputs go in the output bag.
struct Out<'a> {
    writer: &'a mut BagWriter,
    rounds: &'a mut Rounds,
}

/// Replays `bag_path` with `settings` (its `obstacle_topics` and the bag's topics that
/// `obstacle_topic_pattern` matches, of its shard, or every pose topic of the bag when
/// `auto_topics`), forecasting with predictors from `factory`.
pub fn replay(
    bag_path: &FsPath,
    settings: &Settings,
    auto_topics: bool,
    factory: PredictorFactory,
    opts: &ReplayOptions,
) -> Result<ReplayReport, ReplayError> {
    let bag = read_bag(bag_path)?;
    let wanted = wanted_obstacles(&bag, settings, auto_topics);
    if wanted.is_empty() {
        return Err(ReplayError::NoObstacles(bag_path.display().to_string()));
    }
    let mut writer = open_writer(opts)?;
    let mut tracks = Vec::with_capacity(wanted.len());
    for (id, topic, ty) in wanted {
        tracks.push(open_track(
            &bag,
            settings,
            &factory,
            opts,
            writer.as_mut(),
            (id, topic, ty),
        )?);
    }
    let mut player = Player::new(&bag, settings, opts, tracks, writer)?;
    player.load_truth();
    player.play_messages()?;
    player.play_to_the_end()?;
    player.finish(bag_path)
}

/// `(id, topic, type)` of each obstacle to replay.
type Wanted = (String, String, InputType);

/// The obstacles to replay: every pose topic of the bag (`auto_topics`), else those
/// `settings.node` selects among the bag's pose topics.
fn wanted_obstacles(bag: &Bag, settings: &Settings, auto_topics: bool) -> Vec<Wanted> {
    let found = pose_topics(bag);
    if auto_topics {
        return found
            .into_iter()
            .map(|o| {
                let id = crate::node::params::default_id(&o.topic);
                (id, o.topic, o.input_type)
            })
            .collect();
    }
    let available: Vec<Discovered> = found
        .into_iter()
        .map(|o| Discovered {
            topic: o.topic,
            input_type: o.input_type,
        })
        .collect();
    topics::select(&settings.node, &available)
        .into_iter()
        .map(|o| (o.id, o.topic, o.input_type))
        .collect()
}

/// The output bag writer, when `opts.out` asks for one.
fn open_writer(opts: &ReplayOptions) -> Result<Option<BagWriter>, ReplayError> {
    let Some(dir) = &opts.out else {
        return Ok(None);
    };
    let w = BagWriter::create(
        dir,
        &WriterOptions {
            overwrite: true,
            ..Default::default()
        },
    )?;
    Ok(Some(w))
}

/// QoS of every topic of the output bag: the node's output QoS (reliable, `output_depth`).
fn out_qos(settings: &Settings) -> Qos {
    Qos::reliable(u32::try_from(settings.node.output_depth).unwrap_or(u32::MAX))
}

/// A node-level topic parameter resolved as the node resolves it.
fn node_topic(name: &str) -> Result<String, ReplayError> {
    crate::node::names::resolve(name, "/", REPLAY_NODE.trim_start_matches('/')).map_err(|e| {
        ReplayError::Topic {
            topic: name.into(),
            why: e.to_string(),
        }
    })
}

/// Checks one wanted obstacle against the bag and makes its track (its output topics added to
/// `writer`).
fn open_track(
    bag: &Bag,
    settings: &Settings,
    factory: &PredictorFactory,
    opts: &ReplayOptions,
    writer: Option<&mut BagWriter>,
    (id, topic, ty): Wanted,
) -> Result<Track, ReplayError> {
    let Some(ch) = bag.channels.iter().find(|c| c.topic == topic) else {
        return Err(ReplayError::Topic {
            topic,
            why: "not in the bag".into(),
        });
    };
    if InputType::parse(&ch.schema_name) != Some(ty) {
        return Err(ReplayError::Topic {
            why: format!("holds {}, configured as {}", ch.schema_name, ty.ros_name()),
            topic,
        });
    }
    let truth_name = format!("{topic}_truth");
    let truth_topic = (opts.truth == Truth::Auto
        && bag.channels.iter().any(|c| c.topic == truth_name))
    .then_some(truth_name);
    let out_topics = match writer {
        Some(w) => Some(track_topics(w, &out_qos(settings), &id, &topic, ty)?),
        None => None,
    };
    let schedule = if opts.eval_schedule {
        Schedule::Instants
    } else {
        Schedule::Slots
    };
    let pipeline = Pipeline::new(id.clone(), settings.pipeline(), factory.clone());
    Ok(Track {
        driver: Driver::new(pipeline, settings.driver(), schedule),
        id,
        topic,
        ty,
        next_tick: 0,
        truth: Vec::new(),
        truth_topic,
        cycles: Vec::new(),
        forecasts: 0,
        statuses: BTreeMap::new(),
        finite: true,
        undecodable: 0,
        kept: opts.keep.then(Vec::new),
        out_topics,
    })
}

/// Adds an obstacle's topics to the output bag: `(path, forecast, input)`.
fn track_topics(
    w: &mut BagWriter,
    q: &Qos,
    id: &str,
    topic: &str,
    ty: InputType,
) -> Result<(TopicId, TopicId, TopicId), ReplayError> {
    let in_id = match ty {
        InputType::PoseStamped => w.add_topic::<PoseStamped>(topic, q)?,
        InputType::PoseWithCovarianceStamped => {
            w.add_topic::<PoseWithCovarianceStamped>(topic, q)?
        }
        InputType::Odometry => w.add_topic::<Odometry>(topic, q)?,
        InputType::PointStamped => w.add_topic::<PointStamped>(topic, q)?,
    };
    Ok((
        w.add_topic::<Path>(&format!("/{id}/predicted_path"), q)?,
        w.add_topic::<ObstacleForecast>(&format!("/{id}/forecast"), q)?,
        in_id,
    ))
}

/// The output bag: its writer, the node-level topics and rounds, and the truth topics copied.
struct OutBag {
    writer: BagWriter,
    rounds: Rounds,
    /// `diagnostics_topic`, unless `publish_diagnostics` is off.
    diagnostics: Option<TopicId>,
    /// Truth topic → its output topic.
    truth: BTreeMap<String, TopicId>,
}

impl OutBag {
    /// Adds the truth topics of `tracks` and the node-level topics `settings` name to `writer`.
    fn new(
        mut writer: BagWriter,
        tracks: &[Track],
        first_log: u64,
        settings: &Settings,
    ) -> Result<Self, ReplayError> {
        let q = out_qos(settings);
        let n = &settings.node;
        let period_ns = settings.driver().period_ns as u64;
        let mut truth = BTreeMap::new();
        for t in tracks {
            if let Some(tt) = &t.truth_topic {
                truth.insert(tt.clone(), writer.add_topic::<PoseStamped>(tt, &q)?);
            }
        }
        let rounds = Rounds {
            markers: match n.publish_markers {
                true => Some(writer.add_topic::<MarkerArray>(&node_topic(&n.markers_topic)?, &q)?),
                false => None,
            },
            debug: writer.add_topic::<ForecastDebug>(&format!("{REPLAY_NODE}/debug"), &q)?,
            topic: writer
                .add_topic::<ObstacleForecastArray>(&format!("{REPLAY_NODE}/forecasts"), &q)?,
            pending_markers: BTreeMap::new(),
            round: ForecastRound::default(),
            end_ns: first_log.saturating_add(period_ns),
            period_ns,
        };
        let diagnostics = match n.publish_diagnostics {
            true => {
                Some(writer.add_topic::<DiagnosticArray>(&node_topic(&n.diagnostics_topic)?, &q)?)
            }
            false => None,
        };
        Ok(Self {
            writer,
            rounds,
            diagnostics,
            truth,
        })
    }

    fn out(&mut self) -> Out<'_> {
        Out {
            writer: &mut self.writer,
            rounds: &mut self.rounds,
        }
    }
}

/// A replay in progress: the bag's messages offered in log-time order to the tracks.
struct Player<'a> {
    bag: &'a Bag,
    settings: &'a Settings,
    opts: &'a ReplayOptions,
    tracks: Vec<Track>,
    /// Input topic → its track.
    routes: BTreeMap<String, usize>,
    out: Option<OutBag>,
    first_log: u64,
    /// The simulated timer's period, ns.
    tick_ns: i64,
    last_diag_log: Option<u64>,
}

impl<'a> Player<'a> {
    fn new(
        bag: &'a Bag,
        settings: &'a Settings,
        opts: &'a ReplayOptions,
        tracks: Vec<Track>,
        writer: Option<BagWriter>,
    ) -> Result<Self, ReplayError> {
        let tick_ns = settings.driver().tick_ns();
        let first_log = bag.messages.first().map(|m| m.log_time).unwrap_or(0);
        let out = match writer {
            Some(w) => Some(OutBag::new(w, &tracks, first_log, settings)?),
            None => None,
        };
        let mut tracks = tracks;
        // The node spreads the refit phases of the obstacles it tracks together.
        let ranks =
            crate::node::schedule::ranks(&tracks.iter().map(|t| t.id.as_str()).collect::<Vec<_>>());
        let of = tracks.len();
        for (t, rank) in tracks.iter_mut().zip(ranks) {
            t.next_tick = i64::try_from(first_log).unwrap_or(i64::MAX);
            t.driver.push(Event::Stagger { rank, of });
        }
        let routes = tracks
            .iter()
            .enumerate()
            .map(|(i, t)| (t.topic.clone(), i))
            .collect();
        Ok(Self {
            bag,
            settings,
            opts,
            tracks,
            routes,
            out,
            first_log,
            tick_ns,
            last_diag_log: None,
        })
    }

    /// Each track's truth samples, in pipeline seconds (the origin set from its first input).
    fn load_truth(&mut self) {
        let bag = self.bag;
        for tr in self.tracks.iter_mut() {
            let first = bag
                .messages_on(&tr.topic)
                .find_map(|m| decode(tr.ty, &m.data));
            if let Some(f) = first {
                tr.driver.pipeline_mut().to_secs(f.stamp_ns);
            }
            let source = tr.truth_topic.clone().unwrap_or_else(|| tr.topic.clone());
            let ty = if tr.truth_topic.is_some() {
                bag.channels
                    .iter()
                    .find(|c| c.topic == source)
                    .and_then(|c| InputType::parse(&c.schema_name))
                    .unwrap_or(tr.ty)
            } else {
                tr.ty
            };
            let mut truth: Vec<Sample> = Vec::new();
            for m in bag.messages_on(&source) {
                if let Some(s) = decode(ty, &m.data) {
                    let t = tr.driver.pipeline_mut().to_secs(s.stamp_ns);
                    if s.p.iter().all(|v| v.is_finite()) && truth.last().is_none_or(|l| t > l.t) {
                        truth.push(Sample::new(t, s.p));
                    }
                }
            }
            tr.truth = truth;
        }
    }

    /// Every message of the bag, paced as `opts.pace` asks.
    fn play_messages(&mut self) -> Result<(), ReplayError> {
        let bag = self.bag;
        let bar = progress_bar(self.opts.progress, bag.messages.len() as u64);
        let started = std::time::Instant::now();
        for (i, m) in bag.messages.iter().enumerate() {
            if let Some(b) = &bar {
                if i % 1000 == 0 {
                    b.set_position(i as u64);
                }
            }
            if let Pace::Rate(r) = self.opts.pace {
                let due = std::time::Duration::from_secs_f64(
                    (m.log_time.saturating_sub(self.first_log)) as f64 * 1e-9 / r,
                );
                if let Some(wait) = due.checked_sub(started.elapsed()) {
                    std::thread::sleep(wait);
                }
            }
            self.play(m)?;
        }
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        Ok(())
    }

    /// One message: closes the rounds before it, copies it to the output, offers it to its
    /// track after the refits due before it, and writes the diagnostics once per second.
    fn play(&mut self, m: &crate::bag::Message) -> Result<(), ReplayError> {
        if let Some(o) = self.out.as_mut() {
            o.rounds.close_until(&mut o.writer, m.log_time)?;
        }
        let topic = &self.bag.channels[m.channel].topic;
        if let Some(o) = self.out.as_mut() {
            if let Some(&id) = o.truth.get(topic) {
                o.writer
                    .write_cdr(id, m.log_time, m.publish_time, &m.data)?;
                return Ok(());
            }
        }
        let Some(&ti) = self.routes.get(topic) else {
            return Ok(());
        };
        let tr = &mut self.tracks[ti];
        if let (Some(o), Some((_, _, in_id))) = (self.out.as_mut(), tr.out_topics) {
            o.writer
                .write_cdr(in_id, m.log_time, m.publish_time, &m.data)?;
        }
        let Some(s) = decode(tr.ty, &m.data) else {
            tr.undecodable += 1;
            return Ok(());
        };
        self.tick_until(m.log_time)?;
        let tr = &mut self.tracks[ti];
        tr.driver.push(Event::Sample {
            sample: s,
            now_ns: i64::try_from(m.log_time).ok(),
            tag: (),
        });
        let out = self.out.as_mut().map(OutBag::out);
        tr.drain(m.log_time, out)?;
        self.write_diagnostics(m.log_time)
    }

    /// Every track's simulated timer ticks before `log_time` (the ticks no driver needs
    /// skipped: work bounded by the messages, not by the length of a gap).
    fn tick_until(&mut self, log_time: u64) -> Result<(), ReplayError> {
        let until = i64::try_from(log_time).unwrap_or(i64::MAX);
        let (first, tick) = (i64::try_from(self.first_log).unwrap_or(0), self.tick_ns);
        // The first tick of the grid `first + j·tick` at or after `t`.
        let grid = |t: i64| {
            let (f, d) = (first as i128, tick.max(1) as i128);
            let j = ((t as i128 - f).max(0) + d - 1) / d;
            i64::try_from(f + j * d).unwrap_or(i64::MAX)
        };
        for tr in self.tracks.iter_mut() {
            while tr.next_tick < until {
                match tr.driver.next_wake_ns() {
                    None => {
                        tr.next_tick = grid(until);
                        break;
                    }
                    Some(w) if w > tr.next_tick => {
                        tr.next_tick = grid(w);
                        continue;
                    }
                    Some(_) => {}
                }
                let now = tr.next_tick;
                tr.next_tick = now.saturating_add(tick);
                tr.driver.push(Event::Tick { now_ns: Some(now) });
                let out = self.out.as_mut().map(OutBag::out);
                tr.drain(now as u64, out)?;
            }
        }
        Ok(())
    }

    /// Every obstacle's diagnostics, at most once per `diagnostics_period` of log time.
    fn write_diagnostics(&mut self, log_time: u64) -> Result<(), ReplayError> {
        let Some((o, topic)) = self
            .out
            .as_mut()
            .and_then(|o| o.diagnostics.map(|d| (o, d)))
        else {
            return Ok(());
        };
        let every = (self.settings.node.diagnostics_period_s * 1e9).round() as u64;
        if self
            .last_diag_log
            .is_some_and(|l| log_time < l.saturating_add(every))
        {
            return Ok(());
        }
        self.last_diag_log = Some(log_time);
        let choice = self.settings.engine.choice;
        let status = self
            .tracks
            .iter()
            .map(|t| obstacle_status(t.driver.pipeline().diagnostic(vec![]), REPLAY_NODE, choice))
            .collect();
        let header = Header::new(Time::from_nanos(log_time as i64), "");
        o.writer
            .write(topic, log_time, &DiagnosticArray { header, status })?;
        Ok(())
    }

    /// After the last message: the ticks of `stale_timeout` more log time (the last refit and
    /// the `stale` forecasts of the live node; [`Schedule::Instants`]: the instants up to each
    /// obstacle's last sample), then the last round.
    fn play_to_the_end(&mut self) -> Result<(), ReplayError> {
        let last_log = self.bag.messages.last().map(|m| m.log_time).unwrap_or(0);
        let mut end = last_log;
        for tr in self.tracks.iter_mut() {
            tr.driver.push(Event::End);
            let out = self.out.as_mut().map(OutBag::out);
            tr.drain(last_log, out)?;
            let after = tr.driver.settings().stale_timeout_ns + 2 * self.tick_ns;
            end = end.max(last_log.saturating_add(after.max(0) as u64));
        }
        self.tick_until(end)?;
        if let Some(o) = self.out.as_mut() {
            o.rounds.close_until(&mut o.writer, end)?;
            o.rounds.write(&mut o.writer)?;
        }
        Ok(())
    }

    /// Closes the output bag and reports each obstacle.
    fn finish(self, bag_path: &FsPath) -> Result<ReplayReport, ReplayError> {
        let out = match self.out {
            Some(o) => Some(o.writer.finish()?.dir),
            None => None,
        };
        let horizon_s = self.settings.node.horizon_s;
        let obstacles = self
            .tracks
            .into_iter()
            .map(|t| t.report(horizon_s))
            .collect();
        Ok(ReplayReport {
            bag: bag_path.to_path_buf(),
            obstacles,
            out,
            warnings: self.bag.warnings.clone(),
        })
    }
}

/// A progress bar on stderr for bags of more than 5000 messages, when `show`.
fn progress_bar(show: bool, n: u64) -> Option<indicatif::ProgressBar> {
    if !show || n <= 5000 {
        return None;
    }
    let b = indicatif::ProgressBar::new(n);
    b.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} messages ({eta} left)")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    Some(b)
}

impl Track {
    /// This obstacle's part of the report.
    fn report(self, horizon_s: f64) -> ObstacleReplay {
        ObstacleReplay {
            summary: summarize(&self.cycles, Some(horizon_s), false),
            id: self.id,
            topic: self.topic,
            truth_topic: self.truth_topic,
            forecasts: self.forecasts,
            statuses: self.statuses,
            all_finite: self.finite,
            undecodable: self.undecodable,
            cycles: self.cycles,
            counters: self.driver.pipeline().counters(),
            kept: self.kept.unwrap_or_default(),
            truth: self.truth,
        }
    }
}

impl Track {
    /// Acts on what the driver asks after an event at `log_time`: refits inline, writes the
    /// forecasts and stale notices.
    fn drain(&mut self, log_time: u64, mut out: Option<Out>) -> Result<(), ReplayError> {
        while let Some(a) = self.driver.poll() {
            match a {
                Action::Fit => {
                    if let Some(o) = self.driver.fit() {
                        self.record(o, log_time, out.as_mut())?;
                    }
                }
                // inline, before the next message: as the live node's identification threads
                // finish well within a sample's interval
                Action::Identify => {
                    if let Some(id) = self.driver.identification() {
                        self.driver.install(id.run());
                    }
                }
                Action::Stale { outputs, .. } => {
                    self.write_stale(outputs, log_time, out.as_mut())?
                }
                Action::Accepted(()) | Action::Warn { .. } | Action::Receiving => {}
            }
        }
        Ok(())
    }

    /// Counts, scores (after the warm-up), keeps and writes one forecast.
    fn record(
        &mut self,
        out: Outputs,
        log_time: u64,
        bag: Option<&mut Out>,
    ) -> Result<(), ReplayError> {
        self.forecasts += 1;
        *self
            .statuses
            .entry(out.forecast.status_text.clone())
            .or_default() += 1;
        self.finite &= all_finite(&out);
        let warm_until = self.driver.first_t().unwrap_or(0.0) + HORIZON_WARMUP_S - 1e-9;
        let instants = self.driver.schedule() == Schedule::Instants;
        if instants || out.last.t >= warm_until {
            let gap_s = self.driver.settings().pipeline.gap_s;
            self.cycles.push(score(&out, &self.truth, gap_s));
        }
        if let Some(k) = self.kept.as_mut() {
            let mut t = vec![out.last.t];
            t.extend(&out.raw.t);
            let mut p = vec![out.last.p];
            p.extend(&out.raw.median);
            k.push(KeptForecast { t, p });
        }
        if let (Some(o), Some((path_id, fc_id, _))) = (bag, self.out_topics) {
            o.writer.write(path_id, log_time, &out.path)?;
            o.writer.write(fc_id, log_time, &out.forecast)?;
            o.writer.write(o.rounds.debug, log_time, &out.debug)?;
            o.rounds.add_markers(out.markers);
            o.rounds.round.add(out.forecast);
        }
        Ok(())
    }

    /// Writes a `stale` notice as the node publishes it: the forecast, its debug entry, the
    /// DELETE markers, and its place in the round.
    fn write_stale(
        &mut self,
        st: StaleOutputs,
        log_time: u64,
        bag: Option<&mut Out>,
    ) -> Result<(), ReplayError> {
        *self
            .statuses
            .entry(st.forecast.status_text.clone())
            .or_default() += 1;
        if let (Some(o), Some((_, fc_id, _))) = (bag, self.out_topics) {
            o.writer.write(fc_id, log_time, &st.forecast)?;
            o.writer.write(o.rounds.debug, log_time, &st.debug)?;
            o.rounds.add_markers(st.markers);
            o.rounds.round.add(st.forecast);
        }
        Ok(())
    }
}

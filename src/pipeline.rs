//! The per-obstacle pipeline shared by the live node and bag replay: stamped samples in,
//! ROS output messages out.
//!
//! One [`Pipeline`] per obstacle. [`Pipeline::offer`] takes a sample with its header stamp
//! (integer ns) and frame_id: non-finite values are dropped and counted, a frame_id change resets
//! the history, samples closer than `1 / max_sample_rate` to the previous kept one are skipped,
//! and the rest go to the engine's [`Predictor`] (which drops duplicate / backwards stamps and
//! restarts after a gap).
//!
//! **Plausibility gates** ([`Gate`], each dropped sample counted): a coordinate beyond
//! ±`max_position_m`, a frame_id longer than [`MAX_FRAME_ID_BYTES`], a stamp more than
//! `max_future_s` ahead of the node's clock ([`Pipeline::offer_at`]), or a stamp whose forecast
//! would pass the largest `builtin_interfaces/Time` (sec = 2³¹ − 1). A jump from the previous
//! kept sample faster than `max_speed_mps` (plus [`TELEPORT_SLACK_M`] for noise) is a teleport:
//! the history restarts from the new sample instead of extrapolating across the jump. [`Pipeline::refit`] forecasts and builds the outputs: the median
//! `nav_msgs/Path` (poses stamped at their future times, in the input frame), our
//! `ObstacleForecast` (state, steps, radius, hypotheses: [`crate::forecast_msgs`]) and
//! `ForecastDebug`, RViz markers and the raw [`Forecast`] (for scoring).
//!
//! **Nothing non-finite leaves this module**: a forecast with a non-finite number (against the
//! engine's contract) or a panicking engine is replaced by holding the last position, counted,
//! and flagged (`diverged` / `fallback_hold`).
//!
//! Time inside the engine is seconds since an origin ([`origin_for`]: the first stamp rounded
//! down to a multiple of 1000 s), so that nanosecond epoch stamps keep their precision in `f64`;
//! simulation-time stamps (below 10⁶ s) keep their own times (origin 0), exactly as `eval` sees
//! their CSV.

use crate::engine::history::{History, HistoryLimits};
use crate::engine::state::StateEstimate;
use crate::engine::{
    FallbackKind, Forecast, ForecastRequest, Predictor, PushOutcome, Rejection, Sample, Status,
};
use crate::forecast_msgs::{self, MsgContext};
pub use crate::input::InputSample;
use crate::msgs::builtin_interfaces::{Duration, Time};
use crate::msgs::diagnostic_msgs::{DiagnosticStatus, KeyValue};
use crate::msgs::geometry_msgs::{Point, Pose, PoseStamped, Quaternion, Vector3};
use crate::msgs::nav_msgs::Path;
use crate::msgs::obstacle_forecast::{ForecastDebug, ObstacleForecast};
use crate::msgs::std_msgs::{ColorRGBA, Header};
use crate::msgs::visualization_msgs::Marker;
use crate::node::radii::Radii;
use std::sync::Arc;
use std::time::Instant;

/// The time origin for a first stamp (ns): 0 for simulation-time stamps below 10⁶ s (so bags
/// keep their own times, as `eval` sees their CSV), else the stamp rounded down to 1000 s.
pub fn origin_for(first_stamp_ns: i64) -> i64 {
    const K: i64 = 1_000_000_000_000;
    if (0..1_000_000 * 1_000_000_000).contains(&first_stamp_ns) {
        0
    } else {
        first_stamp_ns.div_euclid(K) * K
    }
}

/// Makes a fresh predictor (with the current engine configuration).
pub type PredictorFactory = Arc<dyn Fn() -> Box<dyn Predictor> + Send + Sync>;

/// The factory of fresh predictors of `spec`.
pub fn factory(spec: crate::engine::PredictorSpec) -> PredictorFactory {
    Arc::new(move || spec.build())
}

/// Settings of a pipeline that may change at run time (they apply at the next refit).
#[derive(Clone, Debug, PartialEq)]
pub struct PipelineSettings {
    /// Forecast horizon, s.
    pub horizon_s: f64,
    /// Forecast step, s.
    pub time_step_s: f64,
    /// Samples closer than `1 / max_sample_rate_hz` to the previous kept one are skipped.
    pub max_sample_rate_hz: f64,
    /// When not empty, the frame written on outputs instead of the input's.
    pub frame_override: String,
    /// Lifetime of markers, s (0: forever).
    pub marker_lifetime_s: f64,
    /// Samples kept for re-feeding a rebuilt predictor, s before the newest.
    pub keep_s: f64,
    /// A step longer than this, s, restarts the kept samples (as the engine's history does).
    pub gap_s: f64,
    /// Largest admitted |coordinate|, m.
    pub max_position_m: f64,
    /// Largest admitted lead of a stamp over the node's clock, s.
    pub max_future_s: f64,
    /// A jump faster than this, m/s, from the previous kept sample restarts the history.
    pub max_speed_mps: f64,
    /// Body radius of each obstacle, m (`ObstacleForecast.radius`).
    pub radii: Radii,
}

/// Longest frame_id accepted, bytes (it is copied into every published pose).
pub const MAX_FRAME_ID_BYTES: usize = crate::node::params::MAX_FRAME_ID_BYTES;
/// Distance a sample may jump beyond `max_speed_mps · dt` before it counts as a teleport, m
/// (measurement noise between close samples).
pub const TELEPORT_SLACK_M: f64 = 1.0;
/// Longest input string echoed in a log line, bytes (longer ones are cut, marked `…`).
pub const MAX_ECHO_BYTES: usize = 64;
/// The largest stamp a `builtin_interfaces/Time` holds, ns.
const MAX_TIME_NS: i64 = i32::MAX as i64 * 1_000_000_000 + 999_999_999;

impl Default for PipelineSettings {
    fn default() -> Self {
        Self {
            horizon_s: 2.0,
            time_step_s: 0.1,
            max_sample_rate_hz: 200.0,
            frame_override: String::new(),
            marker_lifetime_s: 0.5,
            keep_s: 10.0,
            gap_s: 1.0,
            max_position_m: 1e6,
            max_future_s: 1.0,
            max_speed_mps: 100.0,
            radii: Radii::default(),
        }
    }
}

/// What became of an offered sample.
#[derive(Clone, Debug, PartialEq)]
pub enum Offer {
    /// Used.
    Accepted,
    /// Used, after the history restarted (gap).
    AcceptedAfterGap,
    /// Used, after a frame_id change reset the history (old frame, new frame).
    AcceptedAfterFrameChange(String, String),
    /// Used, after a teleport (a jump faster than `max_speed_mps`) reset the history.
    AcceptedAfterTeleport,
    /// Skipped by the rate limit.
    Decimated,
    /// Dropped (counted).
    Rejected(Rejection),
    /// Dropped by a plausibility gate (counted).
    Dropped(Gate),
}

/// Why a plausibility gate dropped a sample (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gate {
    /// A coordinate beyond ±`max_position_m`.
    Implausible,
    /// frame_id longer than [`MAX_FRAME_ID_BYTES`].
    FrameIdTooLong,
    /// Stamp more than `max_future_s` ahead of the node's clock.
    FutureStamp,
    /// Stamp whose forecast would pass the largest `builtin_interfaces/Time`.
    StampOutOfRange,
}

impl Offer {
    /// True when the sample was used.
    pub fn accepted(&self) -> bool {
        matches!(
            self,
            Offer::Accepted
                | Offer::AcceptedAfterGap
                | Offer::AcceptedAfterFrameChange(..)
                | Offer::AcceptedAfterTeleport
        )
    }

    /// The warning this outcome deserves, as `(kind, message)` (`None`: nothing to say). `kind`
    /// is the key a rate limiter should use; echoed input is cut to [`MAX_ECHO_BYTES`].
    pub fn warning(&self, s: &InputSample) -> Option<(&'static str, String)> {
        let stamp = s.stamp_ns;
        Some(match self {
            Offer::Accepted | Offer::AcceptedAfterGap | Offer::Decimated => return None,
            Offer::AcceptedAfterFrameChange(a, b) => (
                "frame_change",
                format!(
                    "frame_id changed from `{}` to `{}`: history reset",
                    clip(a, MAX_ECHO_BYTES),
                    clip(b, MAX_ECHO_BYTES)
                ),
            ),
            Offer::AcceptedAfterTeleport => (
                "teleport",
                format!("sample at stamp {stamp} ns jumped faster than max_speed_mps: history reset"),
            ),
            Offer::Rejected(r) => {
                let kind = match r {
                    Rejection::NonFinite => "non_finite",
                    Rejection::DuplicateTime => "duplicate_time",
                    Rejection::BackwardsTime => "backwards_time",
                };
                (kind, format!("sample dropped: {r:?} (stamp {stamp} ns)"))
            }
            Offer::Dropped(g) => match g {
                Gate::Implausible => (
                    "implausible",
                    format!("sample dropped: a coordinate beyond max_position (stamp {stamp} ns)"),
                ),
                Gate::FrameIdTooLong => (
                    "frame_id_too_long",
                    format!(
                        "sample dropped: frame_id `{}` is {} bytes, at most {MAX_FRAME_ID_BYTES}",
                        clip(&s.frame_id, MAX_ECHO_BYTES),
                        s.frame_id.len()
                    ),
                ),
                Gate::FutureStamp => (
                    "future_stamp",
                    format!("sample dropped: stamp {stamp} ns is more than max_future ahead of the clock"),
                ),
                Gate::StampOutOfRange => (
                    "stamp_range",
                    format!("sample dropped: stamp {stamp} ns leaves no room for the forecast before 2038"),
                ),
            },
        })
    }
}

/// `s` cut to at most `max` bytes (at a character boundary), marked `…` when cut.
pub fn clip(s: &str, max: usize) -> String {
    if s.len() <= max {
        return s.to_string();
    }
    let mut out = truncate_str(s.to_string(), max);
    out.push('…');
    out
}

/// Counters of one obstacle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Counters {
    /// Samples used.
    pub accepted: u64,
    /// Samples with NaN/Inf dropped.
    pub non_finite: u64,
    /// Samples with a repeated stamp dropped.
    pub duplicate_time: u64,
    /// Samples going back in time dropped.
    pub backwards_time: u64,
    /// Samples skipped by the rate limit.
    pub decimated: u64,
    /// History restarts after a gap.
    pub gaps: u64,
    /// History resets after a frame_id change.
    pub frame_resets: u64,
    /// History resets after a teleport.
    pub teleports: u64,
    /// Samples dropped with a coordinate beyond `max_position_m`.
    pub implausible: u64,
    /// Samples dropped with a frame_id longer than [`MAX_FRAME_ID_BYTES`].
    pub long_frame_ids: u64,
    /// Samples dropped stamped beyond `max_future_s` ahead of the clock, or too late for a
    /// forecast's stamps to fit a `builtin_interfaces/Time`.
    pub bad_stamps: u64,
    /// Refits done.
    pub refits: u64,
    /// Engine panics caught (the obstacle continued with a fresh predictor).
    pub engine_panics: u64,
    /// Forecasts with non-finite numbers replaced (never published).
    pub non_finite_forecasts: u64,
}

/// The outputs of one refit.
#[derive(Clone, Debug)]
pub struct Outputs {
    /// Median path, stamped at future times.
    pub path: Path,
    /// Our forecast message.
    pub forecast: ObstacleForecast,
    /// How it was made (`~/debug`).
    pub debug: ForecastDebug,
    /// Markers of this obstacle (line + 90 % ellipsoids).
    pub markers: Vec<Marker>,
    /// The engine's forecast (times in pipeline seconds, see the module doc).
    pub raw: Forecast,
    /// The newest sample the forecast starts from (pipeline seconds).
    pub last: Sample,
    /// Its stamp, ns.
    pub last_stamp_ns: i64,
    /// Wall time of the refit, s.
    pub fit_time_s: f64,
}

/// Number of 90 % ellipsoids drawn per obstacle.
pub const MAX_ELLIPSOIDS: usize = 10;
/// χ²(3) quantile at 0.9: the 90 % ellipsoid of a 3-D Gaussian is `xᵀ Σ⁻¹ x ≤ 6.251`.
const CHI2_3_90: f64 = 6.251_388_631_170_325;

/// The per-obstacle pipeline (see the module doc).
pub struct Pipeline {
    id: String,
    settings: PipelineSettings,
    factory: PredictorFactory,
    predictor: Box<dyn Predictor>,
    recent: History,
    origin_ns: Option<i64>,
    frame_id: Option<String>,
    last_kept: Option<(i64, Sample)>,
    new_since_fit: bool,
    counters: Counters,
    markers_out: usize,
    last_status: Option<u8>,
    /// The state of the newest forecast and the stamp (ns) it is at.
    last_state: Option<(i64, StateEstimate)>,
    /// Counts the predictors built: an identification of an earlier one is not installed.
    generation: u64,
}

/// An identification taken from the pipeline's predictor ([`Pipeline::identification`]), to run
/// anywhere ([`Identification::run`]) and hand back with [`Pipeline::install`].
pub struct Identification {
    generation: u64,
    job: crate::engine::identify::Job,
}

impl Identification {
    /// Runs the identification; an engine panic is caught (and counted at install).
    pub fn run(self) -> Found {
        let job = self.job;
        let found = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| job.run())).ok();
        Found {
            generation: self.generation,
            found,
        }
    }
}

/// What an [`Identification`] found (`None`: the engine panicked).
pub struct Found {
    generation: u64,
    found: Option<crate::engine::identify::Identified>,
}

/// The outputs of an obstacle that fell silent (see [`Pipeline::stale`]).
#[derive(Clone, Debug)]
pub struct StaleOutputs {
    /// The `stale` forecast: no steps, the last known state.
    pub forecast: ObstacleForecast,
    /// Its `~/debug` entry.
    pub debug: ForecastDebug,
    /// DELETE markers for what the obstacle drew.
    pub markers: Vec<Marker>,
}

impl Pipeline {
    /// A pipeline for obstacle `id`.
    pub fn new(
        id: impl Into<String>,
        settings: PipelineSettings,
        factory: PredictorFactory,
    ) -> Self {
        let predictor = factory();
        let recent = History::new(Self::limits(&settings));
        Self {
            id: id.into(),
            settings,
            factory,
            predictor,
            recent,
            origin_ns: None,
            frame_id: None,
            last_kept: None,
            new_since_fit: false,
            counters: Counters::default(),
            markers_out: 0,
            last_status: None,
            last_state: None,
            generation: 0,
        }
    }

    fn limits(s: &PipelineSettings) -> HistoryLimits {
        let max_samples =
            ((s.keep_s * s.max_sample_rate_hz).ceil() as usize).clamp(16, 100_000) + 2;
        HistoryLimits {
            max_age_s: s.keep_s,
            max_samples,
            gap_s: s.gap_s,
        }
    }

    /// The obstacle id.
    pub fn id(&self) -> &str {
        &self.id
    }
    /// The counters.
    pub fn counters(&self) -> Counters {
        self.counters
    }
    /// The frame of the current history.
    pub fn frame_id(&self) -> Option<&str> {
        self.frame_id.as_deref()
    }
    /// True when a sample was accepted since the last refit.
    pub fn has_new_samples(&self) -> bool {
        self.new_since_fit
    }
    /// Samples currently held for re-feeding.
    pub fn held_samples(&self) -> usize {
        self.recent.len()
    }
    /// Converts a stamp (ns) to pipeline seconds (sets the origin on first use).
    pub fn to_secs(&mut self, stamp_ns: i64) -> f64 {
        let origin = *self.origin_ns.get_or_insert_with(|| origin_for(stamp_ns));
        (stamp_ns - origin) as f64 * 1e-9
    }
    fn to_ns(&self, t: f64) -> i64 {
        self.origin_ns.unwrap_or(0) + (t * 1e9).round() as i64
    }

    /// Changes the settings (the rate limit and kept span apply to the next samples).
    pub fn set_settings(&mut self, settings: PipelineSettings) {
        self.recent.set_limits(Self::limits(&settings));
        self.settings = settings;
    }

    /// Replaces the predictor factory (new engine configuration): builds a fresh predictor and
    /// re-feeds it the kept samples, so the next refit uses the new configuration without
    /// losing the history.
    pub fn set_factory(&mut self, factory: PredictorFactory) {
        self.factory = factory;
        self.rebuild();
    }

    fn rebuild(&mut self) {
        self.predictor = (self.factory)();
        self.generation += 1;
        for s in self.recent.iter() {
            self.predictor.push(*s);
        }
    }

    /// Offers one sample, without a clock (no future-stamp gate).
    pub fn offer(&mut self, s: &InputSample) -> Offer {
        self.offer_at(s, None)
    }

    /// The plausibility gate a sample fails, if any (see the module doc); `now_ns` is the
    /// node's clock.
    fn gate(&self, s: &InputSample, now_ns: Option<i64>) -> Option<Gate> {
        let lim = self.settings.max_position_m;
        let reach_ns = ((self.settings.horizon_s + self.settings.time_step_s) * 1e9) as i64;
        let future_ns = (self.settings.max_future_s * 1e9) as i64;
        if s.p.iter().any(|v| v.abs() > lim) {
            Some(Gate::Implausible)
        } else if s.frame_id.len() > MAX_FRAME_ID_BYTES {
            Some(Gate::FrameIdTooLong)
        } else if now_ns.is_some_and(|now| s.stamp_ns > now.saturating_add(future_ns)) {
            Some(Gate::FutureStamp)
        } else if s.stamp_ns > MAX_TIME_NS.saturating_sub(reach_ns) {
            Some(Gate::StampOutOfRange)
        } else {
            None
        }
    }

    /// True when `s` jumped from the previous kept sample faster than `max_speed_mps` allows.
    fn teleported(&self, s: &InputSample) -> bool {
        let Some((last_ns, last)) = self.last_kept else {
            return false;
        };
        if s.stamp_ns <= last_ns {
            return false;
        }
        let dt = (s.stamp_ns - last_ns) as f64 * 1e-9;
        let d2: f64 = (0..3).map(|a| (s.p[a] - last.p[a]).powi(2)).sum();
        d2.sqrt() > self.settings.max_speed_mps * dt + TELEPORT_SLACK_M
    }

    /// Offers one sample; `now_ns` (the node's clock, ns) enables the future-stamp gate.
    pub fn offer_at(&mut self, s: &InputSample, now_ns: Option<i64>) -> Offer {
        if !s.p.iter().all(|v| v.is_finite()) {
            self.counters.non_finite += 1;
            return Offer::Rejected(Rejection::NonFinite);
        }
        if let Some(g) = self.gate(s, now_ns) {
            match g {
                Gate::Implausible => self.counters.implausible += 1,
                Gate::FrameIdTooLong => self.counters.long_frame_ids += 1,
                Gate::FutureStamp | Gate::StampOutOfRange => self.counters.bad_stamps += 1,
            }
            return Offer::Dropped(g);
        }
        let mut frame_change = None;
        match &self.frame_id {
            Some(f) if *f != s.frame_id => {
                frame_change = Some((f.clone(), s.frame_id.clone()));
                self.predictor.reset();
                self.recent.clear();
                self.last_kept = None;
                self.counters.frame_resets += 1;
                self.frame_id = Some(s.frame_id.clone());
            }
            Some(_) => {}
            None => self.frame_id = Some(s.frame_id.clone()),
        }
        if let Some((last_ns, _)) = self.last_kept {
            let min_ns = (1e9 / self.settings.max_sample_rate_hz) as i64;
            if s.stamp_ns > last_ns && s.stamp_ns - last_ns < min_ns {
                self.counters.decimated += 1;
                return Offer::Decimated;
            }
        }
        let teleport = self.teleported(s);
        if teleport {
            self.predictor.reset();
            self.recent.clear();
            self.last_kept = None;
            self.counters.teleports += 1;
        }
        let sample = Sample::new(self.to_secs(s.stamp_ns), s.p);
        let outcome = self.predictor.push(sample);
        match outcome {
            PushOutcome::Rejected(r) => {
                match r {
                    Rejection::NonFinite => self.counters.non_finite += 1,
                    Rejection::DuplicateTime => self.counters.duplicate_time += 1,
                    Rejection::BackwardsTime => self.counters.backwards_time += 1,
                }
                return Offer::Rejected(r);
            }
            PushOutcome::Accepted | PushOutcome::AcceptedAfterGap => {}
        }
        self.recent.push(sample);
        self.last_kept = Some((s.stamp_ns, sample));
        self.counters.accepted += 1;
        self.new_since_fit = true;
        match (frame_change, outcome) {
            (Some((a, b)), _) => Offer::AcceptedAfterFrameChange(a, b),
            _ if teleport => Offer::AcceptedAfterTeleport,
            (None, PushOutcome::AcceptedAfterGap) => {
                self.counters.gaps += 1;
                Offer::AcceptedAfterGap
            }
            _ => Offer::Accepted,
        }
    }

    /// Forgets the history (stale obstacle); keeps counters and frame.
    pub fn reset(&mut self) {
        self.predictor.reset();
        self.recent.clear();
        self.last_kept = None;
        self.new_since_fit = false;
    }

    /// The number of forecast steps asked for (capped at [`ObstacleForecast::MAX_STEPS`]).
    pub fn steps(&self) -> usize {
        let n = (self.settings.horizon_s / self.settings.time_step_s - 1e-9).ceil();
        (n.max(1.0) as usize).min(ObstacleForecast::MAX_STEPS)
    }

    /// The identification of the history as it is now (see
    /// [`crate::engine::Predictor::identification`]); `None` for a method with nothing to
    /// identify, or when the engine panicked (counted; the predictor is rebuilt).
    pub fn identification(&mut self) -> Option<Identification> {
        let taken = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            self.predictor.identification()
        }));
        match taken {
            Ok(job) => job.map(|job| Identification {
                generation: self.generation,
                job,
            }),
            Err(_) => {
                self.counters.engine_panics += 1;
                self.rebuild();
                None
            }
        }
    }

    /// Installs what an identification found, unless the predictor was rebuilt since it was
    /// taken; an identification that panicked is counted and leaves the models as they were.
    pub fn install(&mut self, found: Found) {
        match found.found {
            _ if found.generation != self.generation => {}
            Some(id) => self.predictor.install(id),
            None => self.counters.engine_panics += 1,
        }
    }

    /// Forecasts from the newest sample with the models installed last
    /// ([`crate::engine::Predictor::forecast_installed`]; the first forecast of a history
    /// identifies first) and builds the outputs; `None` before any sample.
    pub fn refit(&mut self) -> Option<Outputs> {
        let (last_ns, last) = self.last_kept?;
        self.new_since_fit = false;
        let dt = self.settings.time_step_s;
        let req = ForecastRequest {
            horizon_s: self
                .settings
                .horizon_s
                .min(ObstacleForecast::MAX_STEPS as f64 * dt),
            dt_s: dt,
        };
        let t0 = Instant::now();
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            self.predictor.forecast_installed(&req)
        }));
        let fit_time_s = t0.elapsed().as_secs_f64();
        self.counters.refits += 1;
        let f = match result {
            Ok(f) if f.is_finite() && consistent(&f) => f,
            Ok(_) => {
                self.counters.non_finite_forecasts += 1;
                hold(last, &req, Status::Diverged)
            }
            Err(_) => {
                self.counters.engine_panics += 1;
                self.rebuild();
                hold(last, &req, Status::Fallback(FallbackKind::Hold))
            }
        };
        let f = truncate(f, ObstacleForecast::MAX_STEPS);
        Some(self.outputs(f, last, last_ns, fit_time_s))
    }

    fn out_frame(&self) -> String {
        if self.settings.frame_override.is_empty() {
            self.frame_id.clone().unwrap_or_default()
        } else {
            self.settings.frame_override.clone()
        }
    }

    fn outputs(&mut self, f: Forecast, last: Sample, last_ns: i64, fit_time_s: f64) -> Outputs {
        let frame = self.out_frame();
        let header = Header::new(Time::from_nanos(last_ns), frame.clone());
        let stamps: Vec<Time> =
            f.t.iter()
                .map(|&t| Time::from_nanos(self.to_ns(t)))
                .collect();
        let pose = |p: &[f64; 3]| Pose {
            position: Point::from_array(*p),
            orientation: Quaternion::default(),
        };
        let path = Path {
            header: header.clone(),
            poses: stamps
                .iter()
                .zip(&f.median)
                .map(|(st, p)| PoseStamped {
                    header: Header::new(*st, frame.clone()),
                    pose: pose(p),
                })
                .collect(),
        };
        let forecast = forecast_msgs::forecast_msg(
            &f,
            &MsgContext {
                header: &header,
                id: &self.id,
                radius: self.settings.radii.of(&self.id),
                time_step_s: self.settings.time_step_s,
                state_t: last.t,
                stamps: &stamps,
            },
        );
        let debug = forecast_msgs::debug_msg(&f, &header, &self.id, fit_time_s);
        let code = forecast.status;
        self.last_state = Some((last_ns, f.state));
        let markers = self.markers(&f, &last, &header, code);
        self.last_status = Some(code);
        Outputs {
            path,
            forecast,
            debug,
            markers,
            raw: f,
            last,
            last_stamp_ns: last_ns,
            fit_time_s,
        }
    }

    fn markers(&mut self, f: &Forecast, last: &Sample, header: &Header, code: u8) -> Vec<Marker> {
        let colour = status_colour(code);
        let lifetime = Duration::from_secs_f64(self.settings.marker_lifetime_s);
        let base = |id: i32, type_: i32| Marker {
            header: header.clone(),
            ns: self.id.clone(),
            id,
            type_,
            action: Marker::ADD,
            lifetime,
            pose: Pose::default(),
            ..Default::default()
        };
        let mut line = base(0, Marker::LINE_STRIP);
        line.scale = Vector3 {
            x: 0.05,
            y: 0.0,
            z: 0.0,
        };
        line.color = colour;
        line.points = std::iter::once(&last.p)
            .chain(f.median.iter())
            .map(|p| Point::from_array(*p))
            .collect();
        let mut out = vec![line];
        let n = f.len();
        let stride = n.div_ceil(MAX_ELLIPSOIDS).max(1);
        let mut id = 1;
        let mut k = stride - 1;
        while k < n && id as usize <= MAX_ELLIPSOIDS {
            let mut m = base(id, Marker::SPHERE);
            let (scale, q) = ellipsoid(&f.cov[k], f.band90[k]);
            m.pose = Pose {
                position: Point::from_array(f.median[k]),
                orientation: q,
            };
            m.scale = scale;
            m.color = ColorRGBA { a: 0.25, ..colour };
            out.push(m);
            id += 1;
            k += stride;
        }
        // Delete ellipsoids left from a longer earlier forecast.
        for old in out.len()..self.markers_out {
            let mut m = base(old as i32, Marker::SPHERE);
            m.action = Marker::DELETE;
            out.push(m);
        }
        self.markers_out = out.iter().filter(|m| m.action == Marker::ADD).count();
        out
    }

    /// The outputs of an obstacle that fell silent: an `ObstacleForecast` with status `stale`,
    /// no steps and the state of the newest forecast (the prior at the newest sample when that
    /// forecast does not start from it), its `ForecastDebug`, and DELETE markers for what it drew.
    /// Resets the history. `None` when nothing was ever received.
    pub fn stale(&mut self) -> Option<StaleOutputs> {
        let (last_ns, last) = self.last_kept?;
        let header = Header::new(Time::from_nanos(last_ns), self.out_frame());
        let state = match self.last_state {
            Some((ns, st)) if ns == last_ns => st,
            _ => StateEstimate::prior(last.p),
        };
        let (msg, debug) = forecast_msgs::stale_msgs(
            &header,
            &self.id,
            self.settings.radii.of(&self.id),
            self.settings.time_step_s,
            &state,
        );
        let markers = (0..self.markers_out.max(1))
            .map(|id| Marker {
                header: header.clone(),
                ns: self.id.clone(),
                id: id as i32,
                action: Marker::DELETE,
                ..Default::default()
            })
            .collect();
        self.markers_out = 0;
        self.last_status = Some(ObstacleForecast::STATUS_STALE);
        self.reset();
        Some(StaleOutputs {
            forecast: msg,
            debug,
            markers,
        })
    }

    /// A diagnostics entry for this obstacle; `extra` adds node-level values (latency, …).
    pub fn diagnostic(&self, extra: Vec<KeyValue>) -> DiagnosticStatus {
        let c = self.counters;
        let (level, message) = match self.last_status {
            None => (DiagnosticStatus::WARN, "no data yet".to_string()),
            Some(ObstacleForecast::STATUS_OK) => (DiagnosticStatus::OK, "ok".to_string()),
            Some(ObstacleForecast::STATUS_STALE) => (DiagnosticStatus::STALE, "stale".to_string()),
            Some(ObstacleForecast::STATUS_DIVERGED) => {
                (DiagnosticStatus::ERROR, "diverged".to_string())
            }
            Some(code) => (DiagnosticStatus::WARN, status_name(code).to_string()),
        };
        let kv = |k: &str, v: String| KeyValue {
            key: k.into(),
            value: v,
        };
        let mut values = vec![
            kv("frame_id", self.frame_id.clone().unwrap_or_default()),
            kv("accepted", c.accepted.to_string()),
            kv("non_finite", c.non_finite.to_string()),
            kv("duplicate_time", c.duplicate_time.to_string()),
            kv("backwards_time", c.backwards_time.to_string()),
            kv("decimated", c.decimated.to_string()),
            kv("gaps", c.gaps.to_string()),
            kv("frame_resets", c.frame_resets.to_string()),
            kv("teleports", c.teleports.to_string()),
            kv("implausible", c.implausible.to_string()),
            kv("long_frame_ids", c.long_frame_ids.to_string()),
            kv("bad_stamps", c.bad_stamps.to_string()),
            kv("refits", c.refits.to_string()),
            kv("engine_panics", c.engine_panics.to_string()),
            kv("non_finite_forecasts", c.non_finite_forecasts.to_string()),
            kv("held_samples", self.recent.len().to_string()),
        ];
        values.extend(extra);
        DiagnosticStatus {
            level,
            name: format!("obstacle_forecaster: {}", self.id),
            message,
            hardware_id: self.id.clone(),
            values,
        }
    }
}

/// `(STATUS_* code, name)` of an engine status.
pub fn status_code(s: Status) -> (u8, &'static str) {
    let code = match s {
        Status::Ok => ObstacleForecast::STATUS_OK,
        Status::Fallback(FallbackKind::Hold) => ObstacleForecast::STATUS_FALLBACK_HOLD,
        Status::Fallback(FallbackKind::ConstantVelocity) => {
            ObstacleForecast::STATUS_FALLBACK_CONSTANT_VELOCITY
        }
        Status::Fallback(FallbackKind::ConstantAcceleration) => {
            ObstacleForecast::STATUS_FALLBACK_CONSTANT_ACCELERATION
        }
        Status::Fallback(FallbackKind::Imm) => ObstacleForecast::STATUS_FALLBACK_IMM,
        Status::InsufficientData => ObstacleForecast::STATUS_INSUFFICIENT_DATA,
        Status::Diverged => ObstacleForecast::STATUS_DIVERGED,
    };
    (code, s.as_str())
}

/// The name of a `STATUS_*` code.
pub fn status_name(code: u8) -> &'static str {
    match code {
        ObstacleForecast::STATUS_OK => "ok",
        ObstacleForecast::STATUS_FALLBACK_HOLD => "fallback_hold",
        ObstacleForecast::STATUS_FALLBACK_CONSTANT_VELOCITY => "fallback_cv",
        ObstacleForecast::STATUS_FALLBACK_CONSTANT_ACCELERATION => "fallback_ca",
        ObstacleForecast::STATUS_FALLBACK_IMM => "fallback_imm",
        ObstacleForecast::STATUS_INSUFFICIENT_DATA => "insufficient_data",
        ObstacleForecast::STATUS_STALE => "stale",
        ObstacleForecast::STATUS_DIVERGED => "diverged",
        _ => "unknown",
    }
}

/// Marker colour by status: green ok, amber fallback, blue insufficient data, red diverged,
/// grey stale.
pub fn status_colour(code: u8) -> ColorRGBA {
    let (r, g, b) = match code {
        ObstacleForecast::STATUS_OK => (0.1, 0.8, 0.2),
        ObstacleForecast::STATUS_FALLBACK_HOLD
        | ObstacleForecast::STATUS_FALLBACK_CONSTANT_VELOCITY
        | ObstacleForecast::STATUS_FALLBACK_CONSTANT_ACCELERATION
        | ObstacleForecast::STATUS_FALLBACK_IMM => (1.0, 0.65, 0.0),
        ObstacleForecast::STATUS_INSUFFICIENT_DATA => (0.3, 0.5, 1.0),
        ObstacleForecast::STATUS_DIVERGED => (0.9, 0.1, 0.1),
        _ => (0.5, 0.5, 0.5),
    };
    ColorRGBA { r, g, b, a: 1.0 }
}

fn consistent(f: &Forecast) -> bool {
    let n = f.t.len();
    n > 0
        && f.median.len() == n
        && f.mean.len() == n
        && f.cov.len() == n
        && f.band50.len() == n
        && f.band90.len() == n
}

fn truncate(mut f: Forecast, n: usize) -> Forecast {
    f.t.truncate(n);
    f.median.truncate(n);
    f.mean.truncate(n);
    f.cov.truncate(n);
    f.band50.truncate(n);
    f.band90.truncate(n);
    for h in f.hypotheses.iter_mut() {
        h.path.truncate(n);
    }
    f
}

use crate::forecast_msgs::truncate_str;

/// Holding the last position over the request: the stand-in when the engine failed.
fn hold(last: Sample, req: &ForecastRequest, status: Status) -> Forecast {
    crate::engine::baselines::hold_forecast(last.t, last.p, req, status)
}

/// Scale (full axes, m) and orientation of the 90 % ellipsoid of covariance `c`; a sphere of
/// radius `band90` when the covariance is degenerate. Axes are at least 1 cm.
fn ellipsoid(c: &[[f64; 3]; 3], band90: f64) -> (Vector3, Quaternion) {
    use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
    let m = Matrix3::from_fn(|i, j| 0.5 * (c[i][j] + c[j][i]));
    let eig = m.symmetric_eigen();
    let ok =
        eig.eigenvalues.iter().all(|v| v.is_finite()) && eig.eigenvalues.iter().any(|&v| v > 1e-12);
    let min = 0.01;
    if !ok {
        let d = (2.0 * band90).max(min);
        return (Vector3 { x: d, y: d, z: d }, Quaternion::default());
    }
    let mut r = eig.eigenvectors;
    if r.determinant() < 0.0 {
        r.column_mut(2).neg_mut();
    }
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    let axis = |v: f64| (2.0 * (v.max(0.0) * CHI2_3_90).sqrt()).max(min);
    let e = eig.eigenvalues;
    let quat = Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    };
    let finite = [quat.x, quat.y, quat.z, quat.w]
        .iter()
        .all(|v| v.is_finite());
    (
        Vector3 {
            x: axis(e[0]),
            y: axis(e[1]),
            z: axis(e[2]),
        },
        if finite { quat } else { Quaternion::default() },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::baselines::{Hold, HoldConfig};
    use crate::engine::HistoryStats;

    fn hold_factory() -> PredictorFactory {
        Arc::new(|| Box::new(Hold::new(HoldConfig::default())) as Box<dyn Predictor>)
    }

    fn sample(t: f64, frame: &str, p: [f64; 3]) -> InputSample {
        InputSample {
            stamp_ns: (t * 1e9) as i64,
            frame_id: frame.into(),
            p,
        }
    }

    #[test]
    fn cleans_resets_on_frame_change_and_stamps_future_times() {
        let mut pl = Pipeline::new(
            "uav",
            PipelineSettings {
                max_sample_rate_hz: 100.0,
                ..Default::default()
            },
            hold_factory(),
        );
        assert!(pl.refit().is_none());
        assert_eq!(
            pl.offer(&sample(1.0, "map", [1.0, 2.0, 3.0])),
            Offer::Accepted
        );
        assert_eq!(
            pl.offer(&sample(1.001, "map", [1.0, 2.0, 3.0])),
            Offer::Decimated
        );
        assert_eq!(
            pl.offer(&sample(1.1, "map", [f64::NAN, 2.0, 3.0])),
            Offer::Rejected(Rejection::NonFinite)
        );
        assert_eq!(
            pl.offer(&sample(0.5, "map", [1.0, 2.0, 3.0])),
            Offer::Rejected(Rejection::BackwardsTime)
        );
        assert_eq!(
            pl.offer(&sample(1.1, "map", [1.5, 2.0, 3.0])),
            Offer::Accepted
        );
        let out = pl.refit().unwrap();
        assert_eq!(out.path.poses.len(), 20);
        assert_eq!(out.path.header.frame_id, "map");
        assert_eq!(out.path.header.stamp.to_nanos(), 1_100_000_000);
        assert_eq!(out.path.poses[0].header.stamp.to_nanos(), 1_200_000_000);
        assert_eq!(out.path.poses[19].header.stamp.to_nanos(), 3_100_000_000);
        let fc = &out.forecast;
        assert_eq!(fc.steps.len(), 20);
        assert_eq!(fc.steps[0].stamp.to_nanos(), 1_200_000_000);
        assert_eq!(fc.obstacle_id, "uav");
        assert_eq!(fc.radius, 0.5);
        // the state: the line through the two samples, at the newest one
        assert!((fc.position.x - 1.5).abs() < 1e-9 && (fc.velocity.x - 5.0).abs() < 1e-6);
        assert!((0..6).all(|i| fc.state_covariance[7 * i] > 0.0));
        assert!(fc.steps.iter().all(|s| s.position_covariance[0] > 0.0));
        assert_eq!(out.debug.header, fc.header);
        assert_eq!(out.debug.obstacle_id, "uav");
        assert_eq!(
            pl.offer(&sample(1.2, "odom", [0.0; 3])),
            Offer::AcceptedAfterFrameChange("map".into(), "odom".into())
        );
        assert_eq!(pl.held_samples(), 1);
        let c = pl.counters();
        assert_eq!(
            (
                c.accepted,
                c.non_finite,
                c.backwards_time,
                c.decimated,
                c.frame_resets
            ),
            (3, 1, 1, 1, 1)
        );
        let stale = pl.stale().unwrap();
        assert_eq!(stale.forecast.status, ObstacleForecast::STATUS_STALE);
        assert_eq!(stale.debug.status, ObstacleForecast::STATUS_STALE);
        assert!(stale.forecast.steps.is_empty());
        // no forecast started from the newest sample: its position with the prior covariance
        assert_eq!(stale.forecast.position, Point::default());
        assert_eq!(
            stale.forecast.state_covariance[0],
            crate::engine::state::PRIOR_SD_M.powi(2)
        );
        assert!(stale.markers.iter().all(|m| m.action == Marker::DELETE));
        assert!(pl.refit().is_none());
        // A publisher restarted with earlier stamps is picked up after the stale reset.
        assert_eq!(pl.offer(&sample(0.2, "odom", [0.0; 3])), Offer::Accepted);
        assert!(pl.refit().is_some());
    }

    #[test]
    fn plausibility_gates_drop_count_and_never_echo_long_input() {
        let mut pl = Pipeline::new("o", PipelineSettings::default(), hold_factory());
        assert_eq!(pl.offer(&sample(1.0, "map", [0.0; 3])), Offer::Accepted);
        let far = sample(1.1, "map", [1e300, 0.0, 0.0]);
        assert_eq!(pl.offer(&far), Offer::Dropped(Gate::Implausible));
        let long = sample(1.1, &"f".repeat(65_536), [0.0; 3]);
        let o = pl.offer(&long);
        assert_eq!(o, Offer::Dropped(Gate::FrameIdTooLong));
        let (kind, msg) = o.warning(&long).unwrap();
        assert_eq!(kind, "frame_id_too_long");
        assert!(msg.len() < 200, "{}", msg.len());
        let ahead = sample(5.0, "map", [0.0; 3]);
        assert_eq!(
            pl.offer_at(&ahead, Some(2_000_000_000)),
            Offer::Dropped(Gate::FutureStamp)
        );
        let end = InputSample {
            stamp_ns: i32::MAX as i64 * 1_000_000_000,
            ..sample(0.0, "map", [0.0; 3])
        };
        assert_eq!(pl.offer(&end), Offer::Dropped(Gate::StampOutOfRange));
        // A 1 km jump in 0.1 s (10 km/s) restarts the history at the new position.
        assert_eq!(
            pl.offer(&sample(1.1, "map", [0.1, 0.0, 0.0])),
            Offer::Accepted
        );
        assert_eq!(pl.held_samples(), 2);
        let jump = sample(1.2, "map", [1000.0, 0.0, 0.0]);
        assert_eq!(pl.offer(&jump), Offer::AcceptedAfterTeleport);
        assert_eq!(pl.held_samples(), 1);
        let out = pl.refit().unwrap();
        assert!(out.path.poses.iter().all(|p| p.pose.position.x == 1000.0));
        assert!(out.path.poses.iter().all(|p| p.header.stamp.sec < i32::MAX));
        let c = pl.counters();
        assert_eq!(
            (
                c.implausible,
                c.long_frame_ids,
                c.bad_stamps,
                c.teleports,
                c.accepted
            ),
            (1, 1, 2, 1, 3)
        );
        let switch = sample(1.3, &"g".repeat(200), [1000.0, 0.0, 0.0]);
        let o = pl.offer(&switch);
        let (kind, msg) = o.warning(&switch).unwrap();
        assert_eq!(kind, "frame_change");
        assert!(msg.contains('…') && msg.len() < 200, "{msg}");
    }

    /// A predictor that breaks every promise: NaN forecasts, then a panic.
    struct Broken(u32);
    impl Predictor for Broken {
        fn name(&self) -> &'static str {
            "broken"
        }
        fn push(&mut self, _s: Sample) -> PushOutcome {
            PushOutcome::Accepted
        }
        fn forecast(&mut self, req: &ForecastRequest) -> Forecast {
            self.0 += 1;
            if self.0 % 2 == 0 {
                panic!("engine bug");
            }
            let mut f = hold(Sample::new(0.0, [0.0; 3]), req, Status::Ok);
            f.median[3][1] = f64::NAN;
            f
        }
        fn reset(&mut self) {}
        fn stats(&self) -> HistoryStats {
            HistoryStats::default()
        }
    }

    #[test]
    fn non_finite_and_panicking_engines_never_leak() {
        let mut pl = Pipeline::new(
            "x",
            PipelineSettings::default(),
            Arc::new(|| Box::new(Broken(0)) as Box<dyn Predictor>),
        );
        pl.offer(&sample(5.0, "map", [1.0, 1.0, 1.0]));
        let a = pl.refit().unwrap();
        assert!(a.raw.is_finite());
        assert_eq!(a.forecast.status, ObstacleForecast::STATUS_DIVERGED);
        assert!(a.forecast.steps.iter().all(|p| p.position.y == 1.0));
        assert!(crate::forecast_msgs::forecast_is_finite(&a.forecast));
        // The rebuilt predictor starts at 0 again, so alternate: next call is #1 of a fresh one
        // only after a panic; here call #2 panics.
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let b = pl.refit().unwrap();
        std::panic::set_hook(prev);
        assert!(b.raw.is_finite());
        assert_eq!(b.forecast.status, ObstacleForecast::STATUS_FALLBACK_HOLD);
        let c = pl.counters();
        assert_eq!(
            (c.non_finite_forecasts, c.engine_panics, c.refits),
            (1, 1, 2)
        );
    }

    #[test]
    fn radii_follow_the_settings_and_stale_keeps_the_last_state() {
        let radii = Radii::parse(
            "obstacle_radius",
            0.7,
            "obstacle_radii",
            &["uav=0.2".into()],
        )
        .unwrap();
        let settings = PipelineSettings {
            radii,
            ..Default::default()
        };
        let mut a = Pipeline::new("uav", settings.clone(), hold_factory());
        let mut b = Pipeline::new("ped", settings, hold_factory());
        for k in 0..5 {
            let t = 1.0 + 0.1 * k as f64;
            a.offer(&sample(t, "map", [t, 0.0, 0.0]));
            b.offer(&sample(t, "map", [0.0, t, 0.0]));
        }
        let (fa, fb) = (a.refit().unwrap(), b.refit().unwrap());
        assert_eq!((fa.forecast.radius, fb.forecast.radius), (0.2, 0.7));
        assert!((fa.forecast.velocity.x - 1.0).abs() < 1e-6);
        let st = a.stale().unwrap();
        assert_eq!(st.forecast.position, fa.forecast.position);
        assert_eq!(st.forecast.state_covariance, fa.forecast.state_covariance);
        assert_eq!(
            (st.forecast.radius, st.forecast.header),
            (0.2, fa.forecast.header)
        );
    }

    #[test]
    fn ellipsoid_axes_follow_the_covariance() {
        let (s, q) = ellipsoid(&[[4.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]], 0.0);
        let mut axes = [s.x, s.y, s.z];
        axes.sort_by(f64::total_cmp);
        assert!((axes[2] - 2.0 * (4.0 * CHI2_3_90).sqrt()).abs() < 1e-9);
        assert!((axes[1] - 2.0 * CHI2_3_90.sqrt()).abs() < 1e-9);
        assert_eq!(axes[0], 0.01);
        assert!(((q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w) - 1.0).abs() < 1e-9);
        let (s, _) = ellipsoid(&[[0.0; 3]; 3], 0.3);
        assert_eq!((s.x, s.y, s.z), (0.6, 0.6, 0.6));
    }
}

//! The forecasting engine: pure math. No I/O, no ROS, no tokio, no clock — time comes in as data.
//!
//! Shapes and units used throughout: time in seconds (`f64`), positions in metres as `[x, y, z]`
//! in whatever `frame_id` the caller uses (2-D data has z = 0).
//!
//! Every forecasting method (weak SINDy, the finite-difference SINDy variants and the baselines)
//! implements [`Predictor`], so the evaluation, the node and replay treat them alike.

use serde::{Deserialize, Serialize};

pub mod band;
pub mod baselines;
pub mod config;
pub mod ensemble;
pub mod fd;
pub mod forecaster;
pub mod history;
pub mod identify;
pub mod imm;
pub mod integrate;
pub mod kind;
pub mod ladder;
pub mod library;
pub mod meas_noise;
pub mod motion;
pub mod outliers;
pub mod regress;
pub mod select;
pub mod simd;
pub mod state;
pub mod weak;
pub mod window;

pub use kind::{build, PredictorKind, PredictorSpec, UnknownKind};

/// One position sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Sample time, s.
    pub t: f64,
    /// Position, m, `[x, y, z]`.
    pub p: [f64; 3],
}

impl Sample {
    /// A sample at time `t` (s) and position `p` (m).
    pub fn new(t: f64, p: [f64; 3]) -> Self {
        Self { t, p }
    }
}

/// Why a forecast is what it is. Every forecast carries one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The identified model (or the method itself, for baselines) produced the forecast.
    Ok,
    /// The identified model was rejected or absent; a simple motion model stands in.
    Fallback(FallbackKind),
    /// The identified model blew up during integration; the path is a fallback (see `Forecast::fallback`).
    Diverged,
    /// Too few usable samples for any motion model: the path holds the last position (if any).
    InsufficientData,
}

/// Which simple motion model stood in for the identified one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FallbackKind {
    /// Hold the last position.
    Hold,
    /// Constant velocity: a least-squares line over the recent samples, or a CV Kalman filter run
    /// on them where that forecasts better.
    ConstantVelocity,
    /// Constant acceleration: a least-squares parabola over the recent samples, or where no
    /// parabola fits them and it forecasts better, the cubic through the newest four samples.
    ConstantAcceleration,
    /// The interacting-multiple-model filter (CV, CA, coordinated turn) run on the same samples.
    Imm,
}

impl Status {
    /// A short machine-readable name: `ok`, `fallback_cv`, `fallback_ca`, `fallback_hold`,
    /// `fallback_imm`, `diverged`, `insufficient_data`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Fallback(FallbackKind::Hold) => "fallback_hold",
            Status::Fallback(FallbackKind::ConstantVelocity) => "fallback_cv",
            Status::Fallback(FallbackKind::ConstantAcceleration) => "fallback_ca",
            Status::Fallback(FallbackKind::Imm) => "fallback_imm",
            Status::Diverged => "diverged",
            Status::InsufficientData => "insufficient_data",
        }
    }
}

/// One active term of an identified model: `d(state[eq])/dt += coef * term`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Term {
    /// Index of the state equation this term belongs to.
    pub equation: usize,
    /// Human-readable term name, e.g. `vx`, `x*y`, `1`.
    pub name: String,
    /// Coefficient (units follow the term).
    pub coef: f64,
}

/// The identified model that gave a forecast (median of the ensemble for weak SINDy).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ModelSummary {
    /// Names of the state variables, e.g. `["x", "y", "z", "vx", "vy", "vz"]`.
    pub state_names: Vec<String>,
    /// Active (non-zero) terms.
    pub terms: Vec<Term>,
    /// Selected SR3 / STLSQ threshold τ.
    pub tau: f64,
    /// Selected SR3 relaxation ν (NaN-free; 0 when not applicable, e.g. STLSQ).
    pub nu: f64,
}

impl ModelSummary {
    /// The model as equations, one per line: `x' = 1.0000 vx`.
    pub fn equations(&self) -> String {
        let mut out = String::new();
        for (i, name) in self.state_names.iter().enumerate() {
            let rhs: Vec<String> = self
                .terms
                .iter()
                .filter(|t| t.equation == i)
                .map(|t| format!("{:+.4} {}", t.coef, t.name))
                .collect();
            let rhs = if rhs.is_empty() {
                "0".to_string()
            } else {
                rhs.join(" ")
            };
            out.push_str(&format!("{name}' = {rhs}\n"));
        }
        out
    }
}

/// A forecast: where the obstacle will be at `t[k]`, with the spread of the ensemble.
///
/// All vectors have the same length `n` (the number of forecast steps). `t[0]` is one `dt` after
/// the latest accepted sample. Every number in a forecast is finite (a contract the node relies on:
/// nothing non-finite is ever published), and no covariance is zero (see [`state`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Forecast {
    /// Absolute forecast times, s, strictly increasing.
    pub t: Vec<f64>,
    /// The forecast path (median model for ensembles), m.
    pub median: Vec<[f64; 3]>,
    /// Per-step mean of the members' positions, m.
    pub mean: Vec<[f64; 3]>,
    /// Per-step 3×3 position covariance, m², row-major; never zero (diagonal at least
    /// [`state::MIN_STEP_VAR_M2`]). The weak-SINDy forecaster's is calibrated: isotropic,
    /// `band90² / χ²₃(0.9)` on the diagonal, so that its 90 % ellipsoid is the 90 % band's sphere
    /// and covers what the band covers; `hold`'s is the same function of its band. The Kalman
    /// baselines and the IMM give their predictive covariance.
    pub cov: Vec<[[f64; 3]; 3]>,
    /// Per-step radius (m) around `median` holding 50 % of the members.
    pub band50: Vec<f64>,
    /// Per-step radius (m) around `median` holding 90 % of the members (or of the model's
    /// predictive distribution for Kalman baselines).
    pub band90: Vec<f64>,
    /// Number of ensemble members behind the spread (1 for single-model methods).
    pub members: usize,
    /// What produced the path.
    pub status: Status,
    /// The identified model, when one was used (`None` for baselines and fallbacks).
    pub model: Option<ModelSummary>,
    /// Length of the window used, s.
    pub window_s: f64,
    /// Number of samples in the window used.
    pub window_samples: usize,
    /// The candidate paths behind the forecast with their weights in it (summing to 1), for
    /// planners that take several hypotheses; empty for methods with a single path.
    pub hypotheses: Vec<Hypothesis>,
    /// The estimated state at the newest accepted sample's time (the forecast's start): the
    /// least-squares line over the recent samples for weak SINDy and `hold`, the filtered state
    /// for the Kalman baselines and the IMM, the prior of [`state::StateEstimate::prior`] with
    /// fewer than two samples. Never zero covariance.
    pub state: state::StateEstimate,
}

/// Which candidate a [`Hypothesis`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HypothesisKind {
    /// The identified model.
    Model,
    /// Constant velocity: a least-squares line over the recent samples, or a CV Kalman filter run
    /// on them where that forecasts better.
    ConstantVelocity,
    /// Constant acceleration: a least-squares parabola over the recent samples, or where no
    /// parabola fits them and it forecasts better, the cubic through the newest four samples.
    ConstantAcceleration,
    /// The CV fit's current position, held.
    Still,
    /// The interacting-multiple-model filter run on the same samples.
    Imm,
}

/// One candidate path of a forecast.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hypothesis {
    /// Which candidate.
    pub kind: HypothesisKind,
    /// Its weight in the emitted path (0..1).
    pub weight: f64,
    /// Its path at the forecast's times, m.
    pub path: Vec<[f64; 3]>,
}

impl Forecast {
    /// Weight of the identified model in the emitted path: its hypothesis' weight, else 1 for a
    /// forecast with status `ok` and 0 otherwise.
    pub fn model_weight(&self) -> f64 {
        self.hypotheses
            .iter()
            .find(|h| h.kind == HypothesisKind::Model)
            .map_or(if self.status == Status::Ok { 1.0 } else { 0.0 }, |h| {
                h.weight
            })
    }

    /// Number of forecast steps.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// True when the forecast has no steps.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// True when every number in the forecast is finite.
    pub fn is_finite(&self) -> bool {
        let f3 = |v: &[f64; 3]| v.iter().all(|x| x.is_finite());
        self.t.iter().all(|x| x.is_finite())
            && self.median.iter().all(f3)
            && self.mean.iter().all(f3)
            && self.cov.iter().all(|c| c.iter().all(f3))
            && self.band50.iter().all(|x| x.is_finite())
            && self.band90.iter().all(|x| x.is_finite())
            && self.window_s.is_finite()
            && self.state.is_finite()
            && self
                .hypotheses
                .iter()
                .all(|h| h.weight.is_finite() && h.path.iter().all(f3))
    }

    /// Makes every covariance finite and never zero: the state's and each step's (see
    /// [`state`]).
    pub fn floor_spread(&mut self) {
        self.state = self.state.floored();
        self.cov.iter_mut().for_each(state::floor_cov3);
    }
}

/// What was asked of a forecast.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForecastRequest {
    /// How far ahead, s (> 0).
    pub horizon_s: f64,
    /// Output step, s (> 0); the forecast has `ceil(horizon_s / dt_s - 1e-9)` steps.
    pub dt_s: f64,
}

/// Why a sample was not accepted into a history.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rejection {
    /// Time or a coordinate is NaN or infinite.
    NonFinite,
    /// Same time as the previous accepted sample.
    DuplicateTime,
    /// Earlier than the previous accepted sample.
    BackwardsTime,
}

/// What happened to a pushed sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PushOutcome {
    /// Accepted and appended.
    Accepted,
    /// Accepted, but it followed a gap longer than the limit, so the history restarted with it.
    AcceptedAfterGap,
    /// Rejected and counted, never used.
    Rejected(Rejection),
}

/// Counters of a history: what was offered and what became of it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct HistoryStats {
    /// Samples accepted.
    pub accepted: u64,
    /// Samples rejected for non-finite values.
    pub non_finite: u64,
    /// Samples rejected for a duplicate time.
    pub duplicate_time: u64,
    /// Samples rejected for going back in time.
    pub backwards_time: u64,
    /// Number of times a gap restarted the history.
    pub gaps: u64,
}

/// A forecasting method: samples in, forecasts out.
///
/// Implementations own their history (cleaned as [`history::History`] does) and any state that
/// learns from how their past forecasts fared (the elastic window scores its own forecasts as the
/// truth arrives).
pub trait Predictor: Send {
    /// The method's [`PredictorKind::name`] (`wsindy`, `cv-kf`, …).
    fn name(&self) -> &'static str;
    /// Offers one sample.
    fn push(&mut self, s: Sample) -> PushOutcome;
    /// Forecasts from the latest accepted sample. Always returns a forecast of the requested
    /// length, all finite; `status` says how it was made. For the methods that identify models
    /// this is [`Predictor::identification`] run at once, installed, and
    /// [`Predictor::forecast_installed`].
    fn forecast(&mut self, req: &ForecastRequest) -> Forecast;
    /// The identification of the history as it is now, as owned data a front may run on another
    /// thread ([`identify::Job::run`]) and hand back with [`Predictor::install`]; `None` for the
    /// methods with nothing to identify.
    fn identification(&mut self) -> Option<identify::Job> {
        None
    }
    /// Installs what a job of [`Predictor::identification`] found (dropped when the history was
    /// reset since the job was taken).
    fn install(&mut self, _found: identify::Identified) {}
    /// [`Predictor::forecast`] from the models installed last, without identifying: the cheap
    /// part of a forecast (the models' initial states refitted on the newest samples and
    /// simulated, the motion models, the choice and the bands). Methods with nothing to identify
    /// forecast in full.
    fn forecast_installed(&mut self, req: &ForecastRequest) -> Forecast {
        self.forecast(req)
    }
    /// Forgets all samples (keeps configuration and counters).
    fn reset(&mut self);
    /// What became of the offered samples.
    fn stats(&self) -> HistoryStats;
}

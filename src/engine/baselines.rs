//! Baselines with the [`Predictor`] interface: hold the last position, a constant-velocity
//! Kalman filter and a constant-acceleration Kalman filter — the motion models robotics already
//! uses, to score weak SINDy against.
//!
//! All three clean their input with [`History`] (non-finite values and non-increasing time are
//! rejected and counted; a step longer than `gap_s` restarts the history, and the Kalman filters
//! restart with it).
//!
//! # Kalman models (per axis, the three axes independent and alike)
//! - **CV** (`cv-kf`): state `[p, v]`; white-noise acceleration of power spectral density `q`
//!   (m²/s³), discretised exactly for each (non-uniform) step `dt`:
//!   `Q = q [[dt³/3, dt²/2], [dt²/2, dt]]`.
//! - **CA** (`ca-kf`): state `[p, v, a]`; white-noise jerk of PSD `q` (m²/s⁵):
//!   `Q = q [[dt⁵/20, dt⁴/8, dt³/6], [dt⁴/8, dt³/3, dt²/2], [dt³/6, dt²/2, dt]]`.
//! - Measurement: position with variance `r` (m²). By default ([`MeasNoise::AtLeast`]) the
//!   variance in force is `max(σ̂², r)`, with `σ̂` estimated online from the data by
//!   [`NoiseEstimator`] (MAD of the interpolation residuals of the positions, see
//!   [`super::meas_noise`]) and updated at every sample: the configured `r` is a floor, and the
//!   estimate raises it on data noisier than that. With [`MeasNoise::Fixed`], `r` as given.
//! - Start: `p` = first sample, `v` = 0, `a` = 0, with standard deviations
//!   `sqrt(r)`, `init_speed_sd` (m/s) and `init_accel_sd` (m/s²).
//! - Validation gate (`gate`, default [`OUTLIER_GATE`]): a sample whose innovation's squared
//!   Mahalanobis distance (over the three axes) exceeds it is skipped as an outlier — the filter
//!   keeps its state and predicts over the sample — unless the sample before it was outside the
//!   gate too: a jump that persists (a manoeuvre, a teleport) is followed from its second sample
//!   on, every sample taken until one falls inside the gate again. Forecasts count
//!   their lead from the newest accepted sample whether or not the filter took it.
//!
//! Defaults ([`KalmanConfig::cv`], [`KalmanConfig::ca`]): `r = max(σ̂², (0.05 m)²)`,
//! `q = 1 m²/s³` (CV) and `q = 10 m²/s⁵` (CA), fixed (not scaled with the data),
//! `init_speed_sd = 10 m/s`, `init_accel_sd = 10 m/s²` — a generic "manoeuvring object" process
//! noise, chosen once and not per data set.
//!
//! The forecast's state (`Forecast::state`) is the filter's posterior position and velocity at
//! the last update with their covariance. The forecast is the filter's prediction
//! `x_k = F(τ_k) x`, `P_k = F P Fᵀ + Q(τ_k)` at the lead
//! times `τ_k`; its position covariance plus `r` (the truth that arrives is itself a measurement)
//! is `Forecast::cov`, and the 50 % / 90 % bands are the radii of that Gaussian:
//! `sqrt(χ²_d(p) · σ²)`, where `d` is the number of axes that moved in the history (so planar data
//! with a constant z gets the 2-D quantile) and `σ²` the per-axis variance (the same on every axis).
//!
//! # CV bank (not a baseline)
//! `CvBank`: the CV filter above at several process noises, each a fixed multiple of the
//! measurement variance the caller gives, for the forecaster's candidates (`forecaster.rs`).
//!
//! # Hold (`hold`)
//! The path is the last accepted position. Its band is not probabilistic: the radius
//! `speed · τ_k`, with `speed` the least-squares speed over the last `speed_window_s` of history
//! (50 % band: half of that), i.e. "as far as it would get if it kept moving". With fewer than two
//! samples in that span the band is zero. Its covariance is the isotropic one whose 90 % ellipsoid
//! is that band's sphere (`band90² / χ²₃(0.9)`, floored as every covariance, see
//! [`super::state`]); its state is the least-squares line over the same span.

use super::history::{History, HistoryLimits};
pub use super::meas_noise::MeasNoise;
use super::meas_noise::NoiseEstimator;
use super::motion;
use super::state::{self, StateEstimate, CHI2_3_90, MIN_STEP_VAR_M2};
use super::{Forecast, ForecastRequest, HistoryStats, Predictor, PushOutcome, Sample, Status};
use nalgebra::{SMatrix, SVector};

/// Most forecast steps a baseline produces for one request (guards absurd requests).
pub const MAX_STEPS: usize = 100_000;

/// The Kalman and IMM filters' validation gate: the squared Mahalanobis distance of a position
/// innovation (3 degrees of freedom) beyond which an isolated sample is skipped as an outlier
/// (a χ²₃ variable exceeds 25 with probability 1.6 · 10⁻⁵), unless the sample before it was
/// outside the gate too.
pub const OUTLIER_GATE: f64 = 25.0;

/// The validation gate's decision on a sample at squared Mahalanobis distance `d2`: skip it when
/// it is beyond `gate` and the sample before was not (`outside`, which this updates: whether the
/// latest sample was beyond the gate).
pub(crate) fn gate_skips(gate: Option<f64>, d2: f64, outside: &mut bool) -> bool {
    let out = gate.is_some_and(|g| d2 > g);
    let skip = out && !*outside;
    *outside = out;
    skip
}

/// χ² quantiles for 1, 2, 3 degrees of freedom at 50 % and 90 %.
const CHI2_50: [f64; 3] = [0.454_936_4, 1.386_294_4, 2.365_973_9];
const CHI2_90: [f64; 3] = [2.705_543_5, 4.605_170_2, 6.251_388_6];

/// Number of steps of a request: `ceil(horizon_s / dt_s - 1e-9)`, 0 for invalid requests, at most
/// [`MAX_STEPS`].
pub fn steps_of(req: &ForecastRequest) -> usize {
    if !(req.horizon_s.is_finite() && req.dt_s.is_finite() && req.horizon_s > 0.0 && req.dt_s > 0.0)
    {
        return 0;
    }
    let n = (req.horizon_s / req.dt_s - 1e-9).ceil();
    if n < 1.0 {
        0
    } else {
        (n as usize).min(MAX_STEPS)
    }
}

/// Which axes' coordinate changed over the samples (all three when none did).
fn moving_mask(samples: &[Sample]) -> [bool; 3] {
    let Some(first) = samples.first() else {
        return [true; 3];
    };
    let m = [0, 1, 2].map(|a| samples.iter().any(|s| s.p[a] != first.p[a]));
    if m.iter().any(|&b| b) {
        m
    } else {
        [true; 3]
    }
}

/// A Gaussian position forecast: per lead time `τ_k = (k + 1) dt`, `predict(τ_k)` gives the mean
/// (m) and the 3×3 covariance (m², measurement variance included); the bands are
/// `sqrt(χ²_d(p) · σ²)` with `d` the number of axes that moved in `samples` (the history) and
/// `σ²` the mean variance of those axes. A prediction that is `None` or not finite holds the
/// previous position from there on with status [`Status::Diverged`]. `window_s` /
/// `window_samples` report `samples`' span and count.
pub(crate) fn gaussian_forecast(
    last: Sample,
    samples: &[Sample],
    req: &ForecastRequest,
    mut predict: impl FnMut(f64) -> Option<([f64; 3], [[f64; 3]; 3])>,
) -> Forecast {
    let mask = moving_mask(samples);
    let d = mask.iter().filter(|&&b| b).count();
    let n = steps_of(req);
    let mut f = hold_forecast(last.t, last.p, req, Status::Ok);
    for k in 0..n {
        let tau = (k + 1) as f64 * req.dt_s;
        let pred = predict(tau).filter(|(p, c)| {
            p.iter().all(|v| v.is_finite())
                && c.iter().flatten().all(|v| v.is_finite())
                && (0..3).all(|a| c[a][a] >= 0.0)
        });
        let Some((p, cov)) = pred else {
            // Keep the contract (all finite): hold from here on.
            let prev = if k == 0 { last.p } else { f.median[k - 1] };
            for j in k..n {
                f.median[j] = prev;
                f.mean[j] = prev;
            }
            f.status = Status::Diverged;
            break;
        };
        let var = (0..3).filter(|&a| mask[a]).map(|a| cov[a][a]).sum::<f64>() / d as f64;
        f.median[k] = p;
        f.mean[k] = p;
        f.cov[k] = cov;
        f.band50[k] = (CHI2_50[d - 1] * var).sqrt();
        f.band90[k] = (CHI2_90[d - 1] * var).sqrt();
    }
    f.window_s = last.t - samples.first().map_or(last.t, |s| s.t);
    f.window_samples = samples.len();
    f.floor_spread();
    f
}

/// The forecast of a filter with fewer than two updates (or none): hold the last sample with
/// status [`Status::InsufficientData`].
pub(crate) fn early_forecast(hist: &History, req: &ForecastRequest) -> Forecast {
    match hist.last() {
        None => hold_forecast(0.0, [0.0; 3], req, Status::InsufficientData),
        Some(last) => {
            let mut f = hold_forecast(last.t, last.p, req, Status::InsufficientData);
            f.window_samples = hist.len();
            f
        }
    }
}

/// The isotropic 3×3 covariance `v · I`, m².
fn isotropic(v: f64) -> [[f64; 3]; 3] {
    [[v, 0.0, 0.0], [0.0, v, 0.0], [0.0, 0.0, v]]
}

/// A forecast holding `p` at the lead times of `req` from `t_last`, with zero bands, the
/// smallest covariance ([`MIN_STEP_VAR_M2`]) and the prior state at `p`
/// ([`StateEstimate::prior`]).
pub fn hold_forecast(t_last: f64, p: [f64; 3], req: &ForecastRequest, status: Status) -> Forecast {
    let n = steps_of(req);
    let t: Vec<f64> = (0..n).map(|k| t_last + (k + 1) as f64 * req.dt_s).collect();
    Forecast {
        t,
        median: vec![p; n],
        mean: vec![p; n],
        cov: vec![isotropic(MIN_STEP_VAR_M2); n],
        band50: vec![0.0; n],
        band90: vec![0.0; n],
        members: 1,
        status,
        model: None,
        window_s: 0.0,
        window_samples: 0,
        hypotheses: Vec::new(),
        state: StateEstimate::prior(p),
    }
}

/// The least-squares line state (see [`state::line_state`]) of `samples` at the time of the
/// last one; the prior at the last sample with fewer than two.
pub(crate) fn line_state_of(samples: &[Sample]) -> StateEstimate {
    let Some(last) = samples.last() else {
        return StateEstimate::prior([0.0; 3]);
    };
    let t: Vec<f64> = samples.iter().map(|s| s.t - last.t).collect();
    let p: Vec<[f64; 3]> = samples
        .iter()
        .map(|s| std::array::from_fn(|a| s.p[a] - last.p[a]))
        .collect();
    motion::poly_fit(&t, &p, &vec![1.0; t.len()], 1)
        .and_then(|st| state::line_state(&st, &t, samples))
        .map_or_else(|| StateEstimate::prior(last.p), |s| s.shifted(last.p))
}

/// Settings of [`Hold`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoldConfig {
    /// A step longer than this, s, restarts the history.
    pub gap_s: f64,
    /// Span of recent history, s, whose least-squares speed sets the band.
    pub speed_window_s: f64,
}

impl Default for HoldConfig {
    fn default() -> Self {
        Self {
            gap_s: 1.0,
            speed_window_s: 0.5,
        }
    }
}

/// Hold the last position (see the module doc for its band).
#[derive(Clone, Debug)]
pub struct Hold {
    cfg: HoldConfig,
    hist: History,
}

impl Hold {
    /// A hold predictor.
    pub fn new(cfg: HoldConfig) -> Self {
        let limits = HistoryLimits {
            max_age_s: cfg.speed_window_s.max(0.0),
            max_samples: 4096,
            gap_s: cfg.gap_s,
        };
        Self {
            cfg,
            hist: History::new(limits),
        }
    }
}

/// Least-squares velocity (m/s) of the samples: slope of p against t per axis; `None` with fewer
/// than two samples or no time spread.
pub fn ls_velocity(samples: &[Sample]) -> Option<[f64; 3]> {
    if samples.len() < 2 {
        return None;
    }
    let n = samples.len() as f64;
    let t0 = samples[0].t;
    let tm = samples.iter().map(|s| s.t - t0).sum::<f64>() / n;
    let stt: f64 = samples.iter().map(|s| (s.t - t0 - tm).powi(2)).sum();
    if stt.is_nan() || stt <= 0.0 {
        return None;
    }
    let mut v = [0.0; 3];
    for (a, va) in v.iter_mut().enumerate() {
        let pm = samples.iter().map(|s| s.p[a]).sum::<f64>() / n;
        *va = samples
            .iter()
            .map(|s| (s.t - t0 - tm) * (s.p[a] - pm))
            .sum::<f64>()
            / stt;
    }
    v.iter().all(|x| x.is_finite()).then_some(v)
}

impl Predictor for Hold {
    fn name(&self) -> &'static str {
        "hold"
    }
    fn push(&mut self, s: Sample) -> PushOutcome {
        self.hist.push(s)
    }
    fn forecast(&mut self, req: &ForecastRequest) -> Forecast {
        let Some(last) = self.hist.last().copied() else {
            return hold_forecast(0.0, [0.0; 3], req, Status::InsufficientData);
        };
        let status = Status::Ok;
        let window = self.hist.window(self.cfg.speed_window_s);
        let speed = ls_velocity(window)
            .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
            .unwrap_or(0.0);
        let (span, count) = (
            window.last().map(|s| s.t).unwrap_or(0.0) - window[0].t,
            window.len(),
        );
        let mut f = hold_forecast(last.t, last.p, req, status);
        for (k, (b50, b90)) in f.band50.iter_mut().zip(f.band90.iter_mut()).enumerate() {
            let lead = (k + 1) as f64 * req.dt_s;
            *b90 = speed * lead;
            *b50 = 0.5 * speed * lead;
        }
        if !f.band90.iter().all(|x| x.is_finite()) {
            f.band50.iter_mut().for_each(|x| *x = 0.0);
            f.band90.iter_mut().for_each(|x| *x = 0.0);
        }
        for (c, b90) in f.cov.iter_mut().zip(&f.band90) {
            *c = isotropic(b90 * b90 / CHI2_3_90);
        }
        f.state = line_state_of(window);
        f.window_s = span;
        f.window_samples = count;
        f.floor_spread();
        f
    }
    fn reset(&mut self) {
        self.hist.clear();
    }
    fn stats(&self) -> HistoryStats {
        self.hist.stats()
    }
}

/// Noise settings of a Kalman baseline (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KalmanConfig {
    /// Process-noise power spectral density: of acceleration (CV, m²/s³) or of jerk (CA, m²/s⁵).
    pub q: f64,
    /// Position measurement variance, m² (the floor of an estimated one).
    pub r: f64,
    /// Whether `r` is used as given or estimated from the data.
    pub noise: MeasNoise,
    /// Initial velocity standard deviation, m/s.
    pub init_speed_sd: f64,
    /// Initial acceleration standard deviation, m/s² (CA only).
    pub init_accel_sd: f64,
    /// A step longer than this, s, restarts the history and the filter.
    pub gap_s: f64,
    /// Validation gate (squared Mahalanobis distance of the innovation) beyond which a sample is
    /// skipped when the one before it was inside; `None`: every sample updates.
    pub gate: Option<f64>,
}

impl KalmanConfig {
    /// Default CV settings: `q = 1 m²/s³`, `r = max(σ̂², (0.05 m)²)`.
    pub fn cv() -> Self {
        Self {
            q: 1.0,
            r: 0.05 * 0.05,
            noise: MeasNoise::AtLeast,
            init_speed_sd: 10.0,
            init_accel_sd: 10.0,
            gap_s: 1.0,
            gate: Some(OUTLIER_GATE),
        }
    }
    /// Default CA settings: `q = 10 m²/s⁵`, `r = max(σ̂², (0.05 m)²)`.
    pub fn ca() -> Self {
        Self {
            q: 10.0,
            r: 0.05 * 0.05,
            noise: MeasNoise::AtLeast,
            init_speed_sd: 10.0,
            init_accel_sd: 10.0,
            gap_s: 1.0,
            gate: Some(OUTLIER_GATE),
        }
    }
}

/// A linear Gaussian filter of `N` states per axis (position first), the same covariance for the
/// three axes (they share `F`, `Q`, `H`, `R`, so their covariances coincide).
#[derive(Clone, Debug)]
struct AxisFilter<const N: usize> {
    cfg: KalmanConfig,
    /// State per axis: column `a` is axis `a`.
    x: SMatrix<f64, N, 3>,
    /// Per-axis state covariance.
    p: SMatrix<f64, N, N>,
    /// Time of the last update, s.
    t: f64,
    /// Updates since the (re)start.
    updates: usize,
    /// Whether the last sample was outside the gate (skipped, or taken after a skipped one).
    outside: bool,
}

impl<const N: usize> AxisFilter<N> {
    fn new(cfg: KalmanConfig) -> Self {
        Self {
            cfg,
            x: SMatrix::zeros(),
            p: SMatrix::zeros(),
            t: 0.0,
            updates: 0,
            outside: false,
        }
    }

    fn transition(dt: f64) -> SMatrix<f64, N, N> {
        let mut f = SMatrix::<f64, N, N>::identity();
        for i in 0..N {
            let mut c = 1.0;
            for j in (i + 1)..N {
                c *= dt / (j - i) as f64;
                f[(i, j)] = c;
            }
        }
        f
    }

    /// Exact discretisation of white noise on the highest derivative, PSD `q`.
    fn process(&self, dt: f64) -> SMatrix<f64, N, N> {
        // Q_ij = q dt^(2N-1-i-j) / ((2N-1-i-j) (N-1-i)! (N-1-j)!) with i, j counted from position.
        let fact = |k: usize| (1..=k).map(|v| v as f64).product::<f64>();
        let mut q = SMatrix::<f64, N, N>::zeros();
        for i in 0..N {
            for j in 0..N {
                let e = 2 * N - 1 - i - j;
                q[(i, j)] =
                    self.cfg.q * dt.powi(e as i32) / (e as f64 * fact(N - 1 - i) * fact(N - 1 - j));
            }
        }
        q
    }

    fn start(&mut self, s: &Sample, r: f64) {
        self.x = SMatrix::zeros();
        for a in 0..3 {
            self.x[(0, a)] = s.p[a];
        }
        self.p = SMatrix::zeros();
        self.p[(0, 0)] = r;
        if N > 1 {
            self.p[(1, 1)] = self.cfg.init_speed_sd.powi(2);
        }
        if N > 2 {
            self.p[(2, 2)] = self.cfg.init_accel_sd.powi(2);
        }
        self.t = s.t;
        self.updates = 1;
        self.outside = false;
    }

    fn update(&mut self, s: &Sample, r: f64) {
        let dt = s.t - self.t;
        let f = Self::transition(dt);
        let x = f * self.x;
        let p = f * self.p * f.transpose() + self.process(dt);
        let innov_var = p[(0, 0)] + r;
        let d2 = (0..3).map(|a| (s.p[a] - x[(0, a)]).powi(2)).sum::<f64>() / innov_var;
        if gate_skips(self.cfg.gate, d2, &mut self.outside) {
            return;
        }
        let k: SVector<f64, N> = p.column(0) / innov_var;
        let mut xn = x;
        for a in 0..3 {
            let innov = s.p[a] - x[(0, a)];
            for i in 0..N {
                xn[(i, a)] += k[i] * innov;
            }
        }
        // Joseph form keeps P symmetric positive semi-definite.
        let mut ikh = SMatrix::<f64, N, N>::identity();
        for i in 0..N {
            ikh[(i, 0)] -= k[i];
        }
        let pn = ikh * p * ikh.transpose() + k * k.transpose() * r;
        if xn.iter().all(|v| v.is_finite()) && pn.iter().all(|v| v.is_finite()) {
            self.x = xn;
            self.p = (pn + pn.transpose()) * 0.5;
            self.t = s.t;
            self.updates += 1;
        } else {
            // Numerically hopeless step (e.g. absurd magnitudes): restart from this sample.
            self.start(s, r);
        }
    }

    /// The posterior position and velocity at the last update with their covariance.
    fn state(&self) -> StateEstimate {
        let v = |a: usize| if N > 1 { self.x[(1, a)] } else { 0.0 };
        let (pv, vv) = if N > 1 {
            (self.p[(0, 1)], self.p[(1, 1)])
        } else {
            (0.0, 0.0)
        };
        StateEstimate::per_axis(
            [self.x[(0, 0)], self.x[(0, 1)], self.x[(0, 2)]],
            [v(0), v(1), v(2)],
            [[self.p[(0, 0)], pv], [pv, vv]],
        )
        .floored()
    }

    /// Position mean and per-axis position variance (plus `r`) at lead time `tau`.
    fn predict(&self, tau: f64, r: f64) -> ([f64; 3], f64) {
        let f = Self::transition(tau);
        let x = f * self.x;
        let p = f * self.p * f.transpose() + self.process(tau);
        ([x[(0, 0)], x[(0, 1)], x[(0, 2)]], p[(0, 0)] + r)
    }
}

/// CV Kalman filters (the model of [`CvKalman`]) that differ only in their process noise: filter
/// `k`'s acceleration PSD is `ratios[k]` times the measurement variance in force (s⁻³), so that
/// its gains, and its mean path, depend on that ratio alone. The forecaster scores their mean
/// paths on the arriving samples: the best-scored one is the filter with the process noise the
/// data ask for now.
#[derive(Clone, Debug)]
pub(crate) struct CvBank {
    ratios: Vec<f64>,
    filters: Vec<AxisFilter<2>>,
}

impl CvBank {
    /// One filter per ratio (each > 0).
    pub fn new(ratios: &[f64]) -> Self {
        Self {
            ratios: ratios.to_vec(),
            filters: ratios
                .iter()
                .map(|_| AxisFilter::new(KalmanConfig::cv()))
                .collect(),
        }
    }

    /// Number of filters.
    pub fn len(&self) -> usize {
        self.filters.len()
    }

    /// Takes an accepted sample with the measurement variance `r` (m²); `restart`: the first
    /// sample after a gap or a reset.
    pub fn push(&mut self, s: &Sample, restart: bool, r: f64) {
        for (f, &k) in self.filters.iter_mut().zip(&self.ratios) {
            f.cfg.q = k * r;
            f.cfg.r = r;
            if restart || f.updates == 0 {
                f.start(s, r);
            } else {
                f.update(s, r);
            }
        }
    }

    /// Forgets every filter's state.
    pub fn reset(&mut self) {
        self.filters.iter_mut().for_each(|f| f.updates = 0);
    }

    /// Filter `k`'s mean positions at the absolute times `t` (s), once it has two updates.
    pub fn mean_path(&self, k: usize, t: &[f64]) -> Option<Vec<[f64; 3]>> {
        let f = self.filters.get(k).filter(|f| f.updates >= 2)?;
        let path: Vec<[f64; 3]> = t
            .iter()
            .map(|&tk| {
                let x = AxisFilter::<2>::transition(tk - f.t) * f.x;
                [x[(0, 0)], x[(0, 1)], x[(0, 2)]]
            })
            .collect();
        path.iter().flatten().all(|v| v.is_finite()).then_some(path)
    }
}

/// A Kalman-filter baseline with `N` states per axis: `N = 2` is CV, `N = 3` is CA.
#[derive(Clone, Debug)]
pub struct KalmanPredictor<const N: usize> {
    name: &'static str,
    hist: History,
    filter: AxisFilter<N>,
    noise: NoiseEstimator,
}

/// Constant-velocity Kalman filter (`cv-kf`).
pub type CvKalman = KalmanPredictor<2>;
/// Constant-acceleration Kalman filter (`ca-kf`).
pub type CaKalman = KalmanPredictor<3>;

impl CvKalman {
    /// A CV Kalman baseline.
    pub fn new(cfg: KalmanConfig) -> Self {
        Self::build("cv-kf", cfg)
    }
}

impl CaKalman {
    /// A CA Kalman baseline.
    pub fn new(cfg: KalmanConfig) -> Self {
        Self::build("ca-kf", cfg)
    }
}

/// The history a filter baseline keeps: it only serves cleaning, gaps, the moving-axes test and
/// reporting the span used.
pub(crate) fn filter_history(gap_s: f64) -> History {
    History::new(HistoryLimits {
        max_age_s: 5.0,
        max_samples: 2048,
        gap_s,
    })
}

impl<const N: usize> KalmanPredictor<N> {
    fn build(name: &'static str, cfg: KalmanConfig) -> Self {
        Self {
            name,
            hist: filter_history(cfg.gap_s),
            filter: AxisFilter::new(cfg),
            noise: NoiseEstimator::new(),
        }
    }

    /// The settings in force.
    pub fn config(&self) -> KalmanConfig {
        self.filter.cfg
    }

    /// The measurement variance in force, m² (estimated or fixed, see [`KalmanConfig::noise`]).
    pub fn measurement_variance(&self) -> f64 {
        let cfg = &self.filter.cfg;
        cfg.noise.variance(&self.noise, cfg.r)
    }
}

impl<const N: usize> Predictor for KalmanPredictor<N> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn push(&mut self, s: Sample) -> PushOutcome {
        let out = self.hist.push(s);
        if !matches!(out, PushOutcome::Rejected(_)) {
            self.noise.push(&s, out == PushOutcome::AcceptedAfterGap);
        }
        let r = self.measurement_variance();
        match out {
            PushOutcome::Accepted if self.filter.updates > 0 => self.filter.update(&s, r),
            PushOutcome::Accepted | PushOutcome::AcceptedAfterGap => self.filter.start(&s, r),
            PushOutcome::Rejected(_) => {}
        }
        out
    }
    fn forecast(&mut self, req: &ForecastRequest) -> Forecast {
        let (Some(last), true) = (self.hist.last().copied(), self.filter.updates >= 2) else {
            return early_forecast(&self.hist, req);
        };
        let r = self.measurement_variance();
        let filter = &self.filter;
        // the lead counts from the newest sample, which the gate may have skipped
        let lag = (last.t - filter.t).max(0.0);
        let mut f = gaussian_forecast(last, self.hist.as_slice(), req, |tau| {
            let (p, var) = filter.predict(lag + tau, r);
            Some((p, isotropic(var)))
        });
        f.state = filter.state();
        f
    }
    fn reset(&mut self) {
        self.hist.clear();
        self.noise.reset();
        self.filter.updates = 0;
    }
    fn stats(&self) -> HistoryStats {
        self.hist.stats()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(h: f64, dt: f64) -> ForecastRequest {
        ForecastRequest {
            horizon_s: h,
            dt_s: dt,
        }
    }

    #[test]
    fn a_bank_is_exact_on_a_line_and_its_larger_ratios_follow_a_change_of_speed_sooner() {
        let mut bank = CvBank::new(&[1e2, 1e4]);
        assert_eq!(bank.len(), 2);
        // a noise-free line at irregular stamps: every filter's mean path is the line
        let line = |t: f64| [1.0 + 2.0 * t, -0.5 * t, 3.0];
        let mut t = 0.0;
        let mut stamps = Vec::new();
        for k in 0..150 {
            t += 0.02 + 0.004 * (k % 3) as f64;
            stamps.push(t);
        }
        assert!(
            bank.mean_path(0, &[t + 1.0]).is_none(),
            "no path before two updates"
        );
        for (k, &t) in stamps.iter().enumerate() {
            bank.push(&Sample::new(t, line(t)), k == 0, 1e-4);
        }
        let ahead = [t + 0.5, t + 1.0];
        for k in 0..2 {
            let path = bank.mean_path(k, &ahead).expect("a path");
            for (p, &tk) in path.iter().zip(&ahead) {
                let q = line(tk);
                assert!(
                    (0..3).all(|a| (p[a] - q[a]).abs() < 1e-6),
                    "{k}: {p:?} {q:?}"
                );
            }
        }
        // the x speed doubles: 0.3 s later the larger ratio's velocity is nearer the new one
        let t0 = t;
        let bent = |t: f64| [line(t0)[0] + 4.0 * (t - t0), -0.5 * t, 3.0];
        for k in 1..=15 {
            let tk = t0 + 0.02 * k as f64;
            bank.push(&Sample::new(tk, bent(tk)), false, 1e-4);
        }
        let t1 = t0 + 0.3;
        let speed = |k: usize| {
            let p = bank.mean_path(k, &[t1, t1 + 1.0]).expect("a path");
            p[1][0] - p[0][0]
        };
        assert!((speed(1) - 4.0).abs() < (speed(0) - 4.0).abs());
        assert!((speed(1) - 4.0).abs() < 0.2, "{}", speed(1));
        // a restart forgets the old line
        bank.push(&Sample::new(t1 + 5.0, [0.0; 3]), true, 1e-4);
        assert!(bank.mean_path(0, &[t1 + 6.0]).is_none());
        bank.reset();
        assert!(bank.mean_path(1, &[t1 + 6.0]).is_none());
    }

    #[test]
    fn process_noise_matches_closed_forms() {
        let f2 = AxisFilter::<2>::new(KalmanConfig {
            q: 2.0,
            ..KalmanConfig::cv()
        });
        let q = f2.process(0.5);
        assert!((q[(0, 0)] - 2.0 * 0.125 / 3.0).abs() < 1e-15);
        assert!((q[(0, 1)] - 2.0 * 0.25 / 2.0).abs() < 1e-15);
        assert!((q[(1, 1)] - 2.0 * 0.5).abs() < 1e-15);
        let f3 = AxisFilter::<3>::new(KalmanConfig {
            q: 1.0,
            ..KalmanConfig::ca()
        });
        let q = f3.process(2.0);
        assert!((q[(0, 0)] - 32.0 / 20.0).abs() < 1e-12);
        assert!((q[(0, 1)] - 16.0 / 8.0).abs() < 1e-12);
        assert!((q[(0, 2)] - 8.0 / 6.0).abs() < 1e-12);
        assert!((q[(1, 2)] - 4.0 / 2.0).abs() < 1e-12);
        let f = AxisFilter::<3>::transition(2.0);
        assert_eq!((f[(0, 1)], f[(0, 2)], f[(1, 2)]), (2.0, 2.0, 2.0));
    }

    #[test]
    fn too_few_samples_is_insufficient_but_finite() {
        let mut kf = CvKalman::new(KalmanConfig::cv());
        let f = kf.forecast(&req(1.0, 0.1));
        assert_eq!((f.len(), f.status), (10, Status::InsufficientData));
        kf.push(Sample::new(1.0, [1.0, 2.0, 3.0]));
        let f = kf.forecast(&req(1.0, 0.1));
        assert_eq!(f.status, Status::InsufficientData);
        assert!(f.median.iter().all(|p| *p == [1.0, 2.0, 3.0]) && f.is_finite());
        assert_eq!(kf.forecast(&req(-1.0, 0.1)).len(), 0);
        assert_eq!(kf.forecast(&req(1.0, f64::NAN)).len(), 0);
    }

    #[test]
    fn hold_band_grows_with_recent_speed() {
        let mut h = Hold::new(HoldConfig::default());
        for i in 0..10 {
            h.push(Sample::new(
                i as f64 * 0.1,
                [2.0 * i as f64 * 0.1, 0.0, 0.0],
            ));
        }
        let f = h.forecast(&req(1.0, 0.5));
        assert_eq!(f.median, vec![[1.8, 0.0, 0.0]; 2]);
        assert!((f.band90[0] - 1.0).abs() < 1e-9 && (f.band90[1] - 2.0).abs() < 1e-9);
    }
}

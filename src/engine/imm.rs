//! Interacting-multiple-model filter (`imm`): constant velocity, constant acceleration and a
//! nearly-coordinated turn, mixed Bar-Shalom style (mixing, mode-matched filters, mode
//! probability update), with the [`Predictor`] interface of the other baselines.
//!
//! # State
//! One 10-vector shared by the three modes: `[x, y, z, vx, vy, vz, ax, ay, az, ω]` (m, m/s, m/s²,
//! rad/s), so mixing is a weighted sum. A mode carries the components it does not model
//! unchanged (CV carries `a` and `ω`, CA carries `ω`), without process noise; when mode `i` is
//! mixed into a mode `j` that models a component `i` only carries, `j`'s own estimate of that
//! component is used in `i`'s place (so the turn rate is mixed only from the turn model).
//! - **CV**: `p += v dt`; white acceleration of PSD `q_cv` (m²/s³) on each axis.
//! - **CA**: `p += v dt + a dt²/2`, `v += a dt`; white jerk of PSD `q_ca` (m²/s⁵) on each axis.
//! - **CT** (extended Kalman filter): the exact coordinated turn at rate `ω` in x-y,
//!   `x += (vx sin ωT − vy (1 − cos ωT)) / ω`, `y += (vx (1 − cos ωT) + vy sin ωT) / ω`,
//!   `v_xy` rotated by `ωT` (the `ω → 0` limit by Taylor series below `|ωT| < 1e-4`); z as CV;
//!   white acceleration of PSD `q_ct` (m²/s³) on x, y, z and white turn-rate acceleration of PSD
//!   `q_turn` (rad²/s³) on `ω`; then `(ax, ay) = ω (−vy, vx)`, the centripetal acceleration (so a
//!   mix into CA starts from the acceleration of the turn), `az` carried.
//! - Measurement: position with variance `r` (m²) on each axis: by default `max(σ̂², r)` with
//!   `σ̂` estimated online from the data by [`NoiseEstimator`] ([`MeasNoise::AtLeast`]).
//! - Validation gate (`gate`, default [`OUTLIER_GATE`]): a sample whose innovation is beyond
//!   the gate under every mode is skipped as an outlier (the filter predicts over it), unless the
//!   sample before it was outside the gate too, as for the Kalman baselines.
//! - Mode switching: a continuous-time Markov chain with mean sojourn `sojourn_s` in each mode,
//!   leaving it equally to either other mode: over a step `dt`, `π_ii = exp(−dt / sojourn_s)`,
//!   `π_ij = (1 − π_ii) / 2` — so irregular steps switch as much per second as regular ones.
//! - Start (first sample, and after every gap): `p` = the sample, `v = a = 0`, `ω = 0` with
//!   standard deviations `sqrt(r)`, `init_speed_sd`, `init_accel_sd`, `init_turn_sd`; mode
//!   probabilities 1/3 each.
//!
//! The fixed parameter set ([`ImmConfig::default`]): `q_cv = 0.1 m²/s³`, `q_ca = 2 m²/s⁵`,
//! `q_ct = 0.01 m²/s³`, `q_turn = 0.01 rad²/s³`, `sojourn_s = 2 s`, `init_speed_sd = 10 m/s`,
//! `init_accel_sd = 10 m/s²`, `init_turn_sd = 1 rad/s`, `r = max(σ̂², (0.01 m)²)` (see
//! [`MeasNoise::AtLeast`]), `gate = 25`.
//!
//! # Forecast
//! Each mode's posterior is predicted to the lead time `τ` in one step of its own model; the mode
//! probabilities are held at their current values. The mean is the probability-weighted mean of
//! the modes' positions, the covariance `Σ μ_j (P_j + (m_j − m)(m_j − m)ᵀ) + r I` (the spread of
//! the modes' means included, and the measurement variance, as the truth is itself measured);
//! the bands follow from it as for the Kalman baselines (see [`super::baselines`]). The forecast's
//! state is the mixture's position and velocity at the last update, with the covariance
//! `Σ μ_j (P_j + (x_j − x)(x_j − x)ᵀ)` of those six components.

use super::baselines::{
    early_forecast, filter_history, gate_skips, gaussian_forecast, OUTLIER_GATE,
};
use super::history::History;
use super::meas_noise::{MeasNoise, NoiseEstimator};
use super::state::StateEstimate;
use super::{Forecast, ForecastRequest, HistoryStats, Predictor, PushOutcome, Sample};
use nalgebra::{SMatrix, SVector};

type X = SVector<f64, 10>;
type M = SMatrix<f64, 10, 10>;

/// Index of `vx` in the state.
const V: usize = 3;
/// Index of `ax` in the state.
const A: usize = 6;
/// Index of `ω` in the state.
const W: usize = 9;
/// `ln(2π)`.
const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// A motion model of the IMM.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Constant velocity.
    Cv,
    /// Constant acceleration.
    Ca,
    /// Nearly-coordinated turn in x-y, constant velocity in z.
    Ct,
}

/// The modes, in the order of [`Imm::mode_probabilities`].
pub const MODES: [Mode; 3] = [Mode::Cv, Mode::Ca, Mode::Ct];

/// Settings of [`Imm`] (see the module doc for their roles).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImmConfig {
    /// CV white-acceleration PSD, m²/s³.
    pub q_cv: f64,
    /// CA white-jerk PSD, m²/s⁵.
    pub q_ca: f64,
    /// CT white-acceleration PSD on x, y, z, m²/s³.
    pub q_ct: f64,
    /// CT white turn-rate-acceleration PSD, rad²/s³.
    pub q_turn: f64,
    /// Mean time spent in a mode, s.
    pub sojourn_s: f64,
    /// Position measurement variance, m² (the floor of an estimated one).
    pub r: f64,
    /// Whether `r` is used as given or estimated from the data.
    pub noise: MeasNoise,
    /// Initial velocity standard deviation, m/s.
    pub init_speed_sd: f64,
    /// Initial acceleration standard deviation, m/s².
    pub init_accel_sd: f64,
    /// Initial turn-rate standard deviation, rad/s.
    pub init_turn_sd: f64,
    /// A step longer than this, s, restarts the history and the filter.
    pub gap_s: f64,
    /// Validation gate: a sample whose innovation's squared Mahalanobis distance exceeds this
    /// under every mode is skipped as an outlier (the filter predicts over it), unless the
    /// sample before it was outside the gate too (a jump that persists is followed); `None`:
    /// every sample updates.
    pub gate: Option<f64>,
}

impl Default for ImmConfig {
    fn default() -> Self {
        Self {
            q_cv: 0.1,
            q_ca: 2.0,
            q_ct: 0.01,
            q_turn: 0.01,
            sojourn_s: 2.0,
            r: 1e-4,
            noise: MeasNoise::AtLeast,
            init_speed_sd: 10.0,
            init_accel_sd: 10.0,
            init_turn_sd: 1.0,
            gap_s: 1.0,
            gate: Some(OUTLIER_GATE),
        }
    }
}

impl ImmConfig {
    /// The same settings with every process-noise PSD multiplied by `k`.
    pub fn with_q_scale(self, k: f64) -> Self {
        Self {
            q_cv: self.q_cv * k,
            q_ca: self.q_ca * k,
            q_ct: self.q_ct * k,
            q_turn: self.q_turn * k,
            ..self
        }
    }
}

/// The state components a mode models (the others it only carries): CV `p, v`; CA `p, v, a`;
/// CT `p, v, a` (its centripetal acceleration) and `ω`.
fn models(mode: Mode) -> [bool; 10] {
    let n = match mode {
        Mode::Cv => A,
        Mode::Ca => W,
        Mode::Ct => W + 1,
    };
    std::array::from_fn(|k| k < n)
}

/// `sin(ωT)/ω`, `(1 − cos ωT)/ω` and their derivatives in `ω` (Taylor series near `ω = 0`).
fn turn_terms(w: f64, t: f64) -> [f64; 4] {
    let wt = w * t;
    if wt.abs() < 1e-4 {
        let (t2, t3, t4) = (t * t, t * t * t, t * t * t * t);
        return [
            t - w * w * t3 / 6.0,
            w * t2 / 2.0 - w * w * w * t4 / 24.0,
            -w * t3 / 3.0,
            t2 / 2.0 - w * w * t4 / 8.0,
        ];
    }
    let (s, c) = wt.sin_cos();
    // 1 − cos ωT without cancellation.
    let omc = 2.0 * (0.5 * wt).sin().powi(2);
    [
        s / w,
        omc / w,
        (t * c * w - s) / (w * w),
        (t * s * w - omc) / (w * w),
    ]
}

/// Adds the white-noise block of the `n`-th derivative (PSD `q`) on axis `axis` to `qm`: the
/// exact discretisation over `dt` on the states `[p, v, a][..n]` of that axis.
fn add_white_noise(qm: &mut M, axis: usize, n: usize, q: f64, dt: f64) {
    let fact = |k: usize| (1..=k).map(|v| v as f64).product::<f64>();
    for i in 0..n {
        for j in 0..n {
            let e = 2 * n - 1 - i - j;
            qm[(axis + 3 * i, axis + 3 * j)] +=
                q * dt.powi(e as i32) / (e as f64 * fact(n - 1 - i) * fact(n - 1 - j));
        }
    }
}

/// The position part of [`stage`]'s mean (the same operations, so the same bits), without its
/// Jacobian and process noise.
fn stage_position(mode: Mode, x: &X, dt: f64) -> [f64; 3] {
    match mode {
        Mode::Cv => std::array::from_fn(|a| x[a] + dt * x[V + a]),
        Mode::Ca => std::array::from_fn(|a| x[a] + dt * x[V + a] + 0.5 * dt * dt * x[A + a]),
        Mode::Ct => {
            let (vx, vy, w) = (x[V], x[V + 1], x[W]);
            let [sa, sb, _, _] = turn_terms(w, dt);
            [
                x[0] + (sa * vx - sb * vy),
                x[1] + (sb * vx + sa * vy),
                x[2] + dt * x[V + 2],
            ]
        }
    }
}

/// One mode's first stage over `dt`: the mean, its Jacobian and the process noise. For CT, the
/// centripetal acceleration is set afterwards by [`centripetal`].
fn stage(mode: Mode, cfg: &ImmConfig, x: &X, dt: f64) -> (X, M, M) {
    let mut f = M::identity();
    let mut q = M::zeros();
    match mode {
        Mode::Cv | Mode::Ca => {
            for a in 0..3 {
                f[(a, V + a)] = dt;
                if mode == Mode::Ca {
                    f[(a, A + a)] = 0.5 * dt * dt;
                    f[(V + a, A + a)] = dt;
                    add_white_noise(&mut q, a, 3, cfg.q_ca, dt);
                } else {
                    add_white_noise(&mut q, a, 2, cfg.q_cv, dt);
                }
            }
            (f * x, f, q)
        }
        Mode::Ct => {
            let (vx, vy, w) = (x[V], x[V + 1], x[W]);
            let [sa, sb, da, db] = turn_terms(w, dt);
            let (s, c) = (w * dt).sin_cos();
            let mut xn = *x;
            xn[0] += sa * vx - sb * vy;
            xn[1] += sb * vx + sa * vy;
            xn[2] += dt * x[V + 2];
            xn[V] = c * vx - s * vy;
            xn[V + 1] = s * vx + c * vy;
            f[(0, V)] = sa;
            f[(0, V + 1)] = -sb;
            f[(0, W)] = da * vx - db * vy;
            f[(1, V)] = sb;
            f[(1, V + 1)] = sa;
            f[(1, W)] = db * vx + da * vy;
            f[(2, V + 2)] = dt;
            f[(V, V)] = c;
            f[(V, V + 1)] = -s;
            f[(V, W)] = -dt * (s * vx + c * vy);
            f[(V + 1, V)] = s;
            f[(V + 1, V + 1)] = c;
            f[(V + 1, W)] = dt * (c * vx - s * vy);
            for a in 0..3 {
                add_white_noise(&mut q, a, 2, cfg.q_ct, dt);
            }
            q[(W, W)] += cfg.q_turn * dt;
            (xn, f, q)
        }
    }
}

/// CT's second stage: `(ax, ay) = ω (−vy, vx)` on the mean, and its Jacobian.
fn centripetal(x: &mut X) -> M {
    let (vx, vy, w) = (x[V], x[V + 1], x[W]);
    x[A] = -w * vy;
    x[A + 1] = w * vx;
    let mut g = M::identity();
    g[(A, A)] = 0.0;
    g[(A, V + 1)] = -w;
    g[(A, W)] = -vy;
    g[(A + 1, A + 1)] = 0.0;
    g[(A + 1, V)] = w;
    g[(A + 1, W)] = vx;
    g
}

/// One mode's prediction of `(x, p)` over `dt`.
fn predict(mode: Mode, cfg: &ImmConfig, x: &X, p: &M, dt: f64) -> (X, M) {
    let (mut xn, f, q) = stage(mode, cfg, x, dt);
    let mut pn = sandwich(&f, p) + q;
    if mode == Mode::Ct {
        let g = centripetal(&mut xn);
        pn = sandwich(&g, &pn);
    }
    (xn, (pn + pn.transpose()) * 0.5)
}

/// One mode's position mean and 3×3 position covariance at lead `tau` (the position rows only).
fn predict_position(
    mode: Mode,
    cfg: &ImmConfig,
    x: &X,
    p: &M,
    tau: f64,
) -> ([f64; 3], [[f64; 3]; 3]) {
    let (xn, f, q) = stage(mode, cfg, x, tau);
    let fp = f.fixed_rows::<3>(0);
    let pp = fp * p * fp.transpose() + q.fixed_view::<3, 3>(0, 0);
    (
        [xn[0], xn[1], xn[2]],
        std::array::from_fn(|i| std::array::from_fn(|j| 0.5 * (pp[(i, j)] + pp[(j, i)]))),
    )
}

/// `f m fᵀ` at the cost of `f`'s non-zero entries (the Jacobians and `I − KH` have at most four
/// per row of ten): every sum over the inner index taken in ascending order, as the dense
/// product takes it, so for finite inputs the same values as `f * m * f.transpose()`.
fn sandwich(f: &M, m: &M) -> M {
    let mut nz = [[(0usize, 0.0f64); 10]; 10];
    let mut len = [0usize; 10];
    for k in 0..10 {
        for i in 0..10 {
            let v = f[(i, k)];
            if v != 0.0 {
                nz[i][len[i]] = (k, v);
                len[i] += 1;
            }
        }
    }
    // Column operations throughout (the storage is column-major): row i of f m is built as
    // column i of (f m)ᵀ from the columns of mᵀ, then the columns of (f m) fᵀ from those of f m.
    let rows_of_f_times = |src: &M| {
        let mut out = M::zeros();
        for i in 0..10 {
            let mut col = out.column_mut(i);
            for &(k, v) in &nz[i][..len[i]] {
                col.zip_apply(&src.column(k), |c, x| *c += v * x);
            }
        }
        out
    };
    let fm = rows_of_f_times(&m.transpose()).transpose();
    rows_of_f_times(&fm)
}

/// Kalman update of `(x, p)` with position `z` of variance `r`; the log-likelihood of the
/// innovation and its squared Mahalanobis distance; `None` when the innovation covariance is not
/// positive definite.
fn update(x: &X, p: &M, z: &[f64; 3], r: f64) -> Option<(X, M, f64, f64)> {
    let s = p.fixed_view::<3, 3>(0, 0) + SMatrix::<f64, 3, 3>::identity() * r;
    let chol = s.cholesky()?;
    let nu = SVector::<f64, 3>::new(z[0] - x[0], z[1] - x[1], z[2] - x[2]);
    let pht = p.fixed_columns::<3>(0).into_owned();
    let k = chol.solve(&pht.transpose()).transpose();
    let xn = x + k * nu;
    let mut ikh = M::identity();
    let mut cols = ikh.fixed_columns_mut::<3>(0);
    cols -= &k;
    let pn = sandwich(&ikh, p) + k * k.transpose() * r;
    let ln_det = 2.0 * chol.l().diagonal().iter().map(|d| d.ln()).sum::<f64>();
    let d2 = nu.dot(&chol.solve(&nu));
    let ll = -0.5 * (d2 + ln_det + 3.0 * LN_2PI);
    Some((xn, (pn + pn.transpose()) * 0.5, ll, d2))
}

/// The IMM predictor (see the module doc).
#[derive(Clone, Debug)]
pub struct Imm {
    cfg: ImmConfig,
    hist: History,
    noise: NoiseEstimator,
    x: [X; 3],
    p: [M; 3],
    mu: [f64; 3],
    /// Time of the last update, s.
    t: f64,
    /// Updates since the (re)start.
    updates: usize,
    /// Whether the last sample was outside the gate (skipped, or taken after a skipped one).
    outside: bool,
}

impl Imm {
    /// The mixture's mean positions at the steps of `req` (absolute m, what the forecast's
    /// `median` holds), without the covariances a full [`Predictor::forecast`] propagates; `None`
    /// before two updates (the forecast is not the filter's own yet) or when a mean is not finite.
    pub fn mean_path(&self, req: &ForecastRequest) -> Option<Vec<[f64; 3]>> {
        if self.updates < 2 || self.hist.last().is_none() {
            return None;
        }
        let n = super::baselines::steps_of(req);
        let lag = self.lag();
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let tau = lag + (k + 1) as f64 * req.dt_s;
            let modes: [[f64; 3]; 3] =
                std::array::from_fn(|j| stage_position(MODES[j], &self.x[j], tau));
            let mean: [f64; 3] =
                std::array::from_fn(|a| (0..3).map(|j| self.mu[j] * modes[j][a]).sum());
            if !mean.iter().all(|v| v.is_finite()) {
                return None;
            }
            out.push(mean);
        }
        Some(out)
    }

    /// Time from the last update to the newest accepted sample, s (> 0 when the gate skipped
    /// that sample): forecasts count their lead from the sample.
    fn lag(&self) -> f64 {
        self.hist.last().map_or(0.0, |s| (s.t - self.t).max(0.0))
    }

    /// An IMM with the given settings.
    pub fn new(cfg: ImmConfig) -> Self {
        Self {
            cfg,
            hist: filter_history(cfg.gap_s),
            noise: NoiseEstimator::new(),
            x: [X::zeros(); 3],
            p: [M::zeros(); 3],
            mu: [1.0 / 3.0; 3],
            t: 0.0,
            updates: 0,
            outside: false,
        }
    }

    /// The settings in force.
    pub fn config(&self) -> ImmConfig {
        self.cfg
    }

    /// Current mode probabilities, in the order of [`MODES`].
    pub fn mode_probabilities(&self) -> [f64; 3] {
        self.mu
    }

    /// Current turn-rate estimate of the CT mode, rad/s.
    pub fn turn_rate(&self) -> f64 {
        self.x[2][W]
    }

    /// The measurement variance in force, m².
    pub fn measurement_variance(&self) -> f64 {
        self.cfg.noise.variance(&self.noise, self.cfg.r)
    }

    fn start(&mut self, s: &Sample, r: f64) {
        let mut x = X::zeros();
        let mut p = M::zeros();
        for a in 0..3 {
            x[a] = s.p[a];
            p[(a, a)] = r;
            p[(V + a, V + a)] = self.cfg.init_speed_sd.powi(2);
            p[(A + a, A + a)] = self.cfg.init_accel_sd.powi(2);
        }
        p[(W, W)] = self.cfg.init_turn_sd.powi(2);
        self.x = [x; 3];
        self.p = [p; 3];
        self.mu = [1.0 / 3.0; 3];
        self.t = s.t;
        self.updates = 1;
        self.outside = false;
    }

    /// The mixed initial condition of mode `j`: the estimates of the modes weighed by `w`, each
    /// as mixed into `j` — the components `j` models and mode `i` does not (see [`models`]) are
    /// `j`'s own (mean and covariance block, uncorrelated with the rest), so a mode never
    /// inherits a quantity another mode only carries. Mean `Σ wᵢ xᵢ`, covariance
    /// `Σ wᵢ (Pᵢ + (xᵢ − x)(xᵢ − x)ᵀ)`, element by element (no copies of the covariances).
    fn mixed(&self, j: usize, w: &[f64; 3]) -> (X, M) {
        let mj = models(MODES[j]);
        let rep: [[bool; 10]; 3] = std::array::from_fn(|i| {
            let mi = models(MODES[i]);
            std::array::from_fn(|k| mj[k] && !mi[k])
        });
        let xs: [X; 3] = std::array::from_fn(|i| {
            X::from_fn(|k, _| {
                if rep[i][k] {
                    self.x[j][k]
                } else {
                    self.x[i][k]
                }
            })
        });
        let x0: X = (0..3).map(|i| xs[i] * w[i]).sum();
        let mut p0 = M::zeros();
        for (i, rep) in rep.iter().enumerate() {
            let d = xs[i] - x0;
            let (pi, pj) = (&self.p[i], &self.p[j]);
            for c in 0..10 {
                for r in 0..10 {
                    let p = match (rep[r], rep[c]) {
                        (false, false) => pi[(r, c)],
                        (true, true) => pj[(r, c)],
                        _ => 0.0,
                    };
                    p0[(r, c)] += (p + d[r] * d[c]) * w[i];
                }
            }
        }
        (x0, p0)
    }

    /// [`Predictor::push`] with the measurement noise of `shared`, an IMM with the same gap
    /// setting that took the same samples, this one included, just before (the estimate would be
    /// the same; this filter's own estimator is left empty, so [`Imm::measurement_variance`] is
    /// `shared`'s).
    pub fn push_sharing_noise(&mut self, s: Sample, shared: &Imm) -> PushOutcome {
        self.push_with(s, Some(&shared.noise))
    }

    /// [`Predictor::push`], with the noise estimated by this filter (`None`) or by another one.
    fn push_with(&mut self, s: Sample, noise: Option<&NoiseEstimator>) -> PushOutcome {
        let out = self.hist.push(s);
        if matches!(out, PushOutcome::Rejected(_)) {
            return out;
        }
        let r = match noise {
            None => {
                self.noise.push(&s, out == PushOutcome::AcceptedAfterGap);
                self.measurement_variance()
            }
            Some(n) => self.cfg.noise.variance(n, self.cfg.r),
        };
        if out == PushOutcome::AcceptedAfterGap || self.updates == 0 {
            self.start(&s, r);
        } else if self.step(&s, r).is_none() {
            // Numerically hopeless step (e.g. absurd magnitudes): restart from this sample.
            self.start(&s, r);
        }
        out
    }

    /// The mixture's position and velocity at the last update, with their covariance.
    fn state(&self) -> StateEstimate {
        let x: X = (0..3).map(|j| self.x[j] * self.mu[j]).sum();
        let mut cov = [[0.0; 6]; 6];
        for j in 0..3 {
            let d = self.x[j] - x;
            for (a, row) in cov.iter_mut().enumerate() {
                for (b, c) in row.iter_mut().enumerate() {
                    *c += self.mu[j] * (self.p[j][(a, b)] + d[a] * d[b]);
                }
            }
        }
        StateEstimate {
            p: [x[0], x[1], x[2]],
            v: [x[V], x[V + 1], x[V + 2]],
            cov,
        }
        .floored()
    }

    /// One IMM cycle: mixing, mode-matched predict + update, mode probability update.
    fn step(&mut self, s: &Sample, r: f64) -> Option<()> {
        let dt = s.t - self.t;
        let stay = (-dt / self.cfg.sojourn_s).exp();
        let pi = |i: usize, j: usize| if i == j { stay } else { 0.5 * (1.0 - stay) };
        let c: [f64; 3] = std::array::from_fn(|j| (0..3).map(|i| pi(i, j) * self.mu[i]).sum());
        let mut nx = [X::zeros(); 3];
        let mut np = [M::zeros(); 3];
        let mut ll = [0.0; 3];
        let mut d2 = f64::INFINITY;
        for j in 0..3 {
            let w: [f64; 3] = std::array::from_fn(|i| pi(i, j) * self.mu[i] / c[j]);
            let (x0, p0) = self.mixed(j, &w);
            let (xp, pp) = predict(MODES[j], &self.cfg, &x0, &p0, dt);
            let (xu, pu, l, d) = update(&xp, &pp, &s.p, r)?;
            (nx[j], np[j], ll[j]) = (xu, pu, l + c[j].ln());
            d2 = d2.min(d);
        }
        if gate_skips(self.cfg.gate, d2, &mut self.outside) {
            return Some(());
        }
        let top = ll.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let e = ll.map(|l| (l - top).exp());
        let sum: f64 = e.iter().sum();
        let mu = e.map(|v| v / sum);
        let finite = mu.iter().all(|v| v.is_finite())
            && nx
                .iter()
                .all(|x| x.as_slice().iter().all(|v| v.is_finite()))
            && np
                .iter()
                .all(|p| p.as_slice().iter().all(|v| v.is_finite()));
        if !finite {
            return None;
        }
        (self.x, self.p, self.mu) = (nx, np, mu);
        self.t = s.t;
        self.updates += 1;
        Some(())
    }
}

impl Predictor for Imm {
    fn name(&self) -> &'static str {
        "imm"
    }
    fn push(&mut self, s: Sample) -> PushOutcome {
        self.push_with(s, None)
    }
    fn forecast(&mut self, req: &ForecastRequest) -> Forecast {
        let (Some(last), true) = (self.hist.last().copied(), self.updates >= 2) else {
            return early_forecast(&self.hist, req);
        };
        let r = self.measurement_variance();
        let lag = self.lag();
        let (cfg, x, p, mu) = (&self.cfg, &self.x, &self.p, self.mu);
        let mut f = gaussian_forecast(last, self.hist.as_slice(), req, |tau| {
            let modes: [([f64; 3], [[f64; 3]; 3]); 3] =
                std::array::from_fn(|j| predict_position(MODES[j], cfg, &x[j], &p[j], lag + tau));
            let mean: [f64; 3] =
                std::array::from_fn(|a| (0..3).map(|j| mu[j] * modes[j].0[a]).sum());
            let mut cov = [[0.0; 3]; 3];
            for (j, (m, c)) in modes.iter().enumerate() {
                for a in 0..3 {
                    for b in 0..3 {
                        cov[a][b] += mu[j] * (c[a][b] + (m[a] - mean[a]) * (m[b] - mean[b]));
                    }
                }
            }
            (0..3).for_each(|a| cov[a][a] += r);
            Some((mean, cov))
        });
        f.state = self.state();
        f
    }
    fn reset(&mut self) {
        self.hist.clear();
        self.noise.reset();
        self.updates = 0;
    }
    fn stats(&self) -> HistoryStats {
        self.hist.stats()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sparse_sandwich_equals_the_dense_product_bit_for_bit() {
        let mut k: u64 = 7;
        let mut rnd = || {
            k = k
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (k >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let a = M::from_fn(|_, _| rnd());
        let p = a * a.transpose();
        let cfg = ImmConfig::default();
        let mut x = X::from_fn(|_, _| rnd());
        x[W] = 0.7;
        for mode in MODES {
            let (mut xn, f, _) = stage(mode, &cfg, &x, 0.02);
            assert_eq!(sandwich(&f, &p), f * p * f.transpose(), "{mode:?}");
            let g = centripetal(&mut xn);
            assert_eq!(sandwich(&g, &p), g * p * g.transpose());
        }
        let dense = M::from_fn(|_, _| rnd());
        assert_eq!(sandwich(&dense, &p), dense * p * dense.transpose());
        let (_, pu, _, _) = update(&x, &p, &[0.1, -0.2, 0.3], 1e-4).expect("positive definite");
        let s = p.fixed_view::<3, 3>(0, 0) + SMatrix::<f64, 3, 3>::identity() * 1e-4;
        let kg = s
            .cholesky()
            .unwrap()
            .solve(&p.fixed_columns::<3>(0).transpose().into_owned());
        let mut ikh = M::identity();
        let mut cols = ikh.fixed_columns_mut::<3>(0);
        cols -= &kg.transpose();
        let pn = ikh * p * ikh.transpose() + kg.transpose() * kg * 1e-4;
        assert_eq!(pu, (pn + pn.transpose()) * 0.5);
    }

    #[test]
    fn a_filter_sharing_the_noise_estimate_follows_the_one_with_its_own() {
        let cfg = ImmConfig::default();
        let mut lead = Imm::new(cfg);
        let mut own = Imm::new(cfg.with_q_scale(100.0));
        let mut shared = Imm::new(cfg.with_q_scale(100.0));
        let req = ForecastRequest {
            horizon_s: 1.0,
            dt_s: 0.1,
        };
        for i in 0..400 {
            // a noisy turn, with a gap (longer than gap_s) half way
            let t = i as f64 * 0.02 + if i >= 200 { 3.0 } else { 0.0 };
            let n = 0.02 * (((i * 37) % 11) as f64 / 5.0 - 1.0);
            let s = Sample::new(t, [3.0 * t.cos() + n, 3.0 * t.sin() - n, 0.5 * n]);
            lead.push(s);
            own.push(s);
            shared.push_sharing_noise(s, &lead);
            assert_eq!(own.measurement_variance(), lead.measurement_variance());
            assert_eq!(own.mean_path(&req), shared.mean_path(&req), "{i}");
            assert_eq!(own.mode_probabilities(), shared.mode_probabilities());
        }
        assert!(
            own.measurement_variance() > cfg.r,
            "the noise was estimated"
        );
    }

    #[test]
    fn turn_terms_match_across_the_taylor_switch() {
        let t = 0.1;
        for w in [0.99e-3, 1.01e-3] {
            let [a, b, da, db] = turn_terms(w, t);
            let (s, c) = (w * t).sin_cos();
            assert!((a - s / w).abs() < 1e-12 && (b - (1.0 - c) / w).abs() < 1e-12);
            let h = 1e-5;
            let [ap, bp, ..] = turn_terms(w + h, t);
            let [am, bm, ..] = turn_terms(w - h, t);
            assert!((da - (ap - am) / (2.0 * h)).abs() < 1e-9, "{da}");
            assert!((db - (bp - bm) / (2.0 * h)).abs() < 1e-6 * db.abs(), "{db}");
        }
    }

    #[test]
    fn ct_jacobian_matches_finite_differences() {
        let cfg = ImmConfig::default();
        let x = X::from_column_slice(&[1.0, 2.0, 3.0, 1.5, -0.5, 0.2, 0.1, 0.2, 0.0, 0.7]);
        let (_, f, _) = stage(Mode::Ct, &cfg, &x, 0.3);
        for k in 0..10 {
            let h = 1e-6;
            let (mut xp, mut xm) = (x, x);
            xp[k] += h;
            xm[k] -= h;
            let d =
                (stage(Mode::Ct, &cfg, &xp, 0.3).0 - stage(Mode::Ct, &cfg, &xm, 0.3).0) / (2.0 * h);
            for i in 0..10 {
                assert!(
                    (f[(i, k)] - d[i]).abs() < 1e-6,
                    "F[{i},{k}] {} vs {}",
                    f[(i, k)],
                    d[i]
                );
            }
        }
    }

    #[test]
    fn the_mean_path_is_the_forecasts_median() {
        let mut imm = Imm::new(ImmConfig::default());
        let req = ForecastRequest {
            horizon_s: 2.0,
            dt_s: 0.05,
        };
        imm.push(Sample::new(0.0, [3.0, 0.0, 1.0]));
        assert!(
            imm.mean_path(&req).is_none(),
            "one update: not the filter's own yet"
        );
        for k in 1..300 {
            let t = k as f64 * 0.02;
            let e = 0.005 * if k % 3 == 0 { 1.0 } else { -0.5 };
            imm.push(Sample::new(
                t,
                [3.0 * (0.8 * t).cos() + e, 3.0 * (0.8 * t).sin(), 1.0 - e],
            ));
        }
        let f = imm.forecast(&req);
        assert_eq!(f.status, crate::engine::Status::Ok);
        assert_eq!(imm.mean_path(&req), Some(f.median), "the same bits");
    }
}

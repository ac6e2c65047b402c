//! One obstacle: samples in, [`Forecast`] out — the identified model when it can be trusted, a
//! simple motion model when not, and bands calibrated on the errors actually observed.
//!
//! Identifying a window's model (steps 1–4, `identify.rs`) is apart from forecasting with it: a
//! front may run [`Forecaster::identification_job`] anywhere and [`Forecaster::install`] what it
//! found; [`Predictor::forecast_installed`] simulates the installed models from the newest samples
//! (their initial states refitted there) and does steps 5–7. [`Predictor::forecast`] is the three
//! in a row.
//!
//! Per forecast ([`Forecaster::forecast`]):
//! 1. The window: the newest samples spanning the elastic window (`window.rs`), but at least the
//!    newest `min_samples` when the history holds them (seconds can hold too few samples on sparse
//!    data: 0.5 s is 6 samples at 10 Hz), positions relative
//!    to the window's mean position `p_ref`, times relative to the newest stamp. Single samples
//!    that jump off the line through their neighbours (`outliers.rs`, `outlier_gate`) are left out
//!    of every fit of the window (the history keeps them; the forecast times still count from the
//!    newest stamp).
//! 2. The fit (when ≥ `min_samples`): the weak system (`weak.rs`; the `sindy`/`esindy` variants use
//!    `fd.rs`), AICc over the (τ, ν) grid (`select.rs`), the bragging ensemble with the chosen pair
//!    (`ensemble.rs`). The median model is the forecast model.
//! 3. Guards: an all-zero model is "empty"; a model whose linear part grows faster than
//!    `max_growth_rate_per_s` is rejected; the integration (`integrate.rs`) stops on non-finite
//!    values, speed or acceleration beyond the limits ("diverged"). Members that blow up are left
//!    out of the spread.
//! 4. The initial state at the newest stamp (never shifted by one sample): for affine models, the
//!    state whose model trajectory best fits the window's samples, weighted by
//!    `exp((t − t_N)/ic_weight_tau_s)` (the model knows gravity or the turn rate, so this smooths noise
//!    without lag); for nonlinear models a weighted quadratic fit over the same weights.
//! 5. Fallbacks, always computed (they are cheap): least-squares constant velocity and constant
//!    acceleration over the last `fallback_fit_s` of samples (at least 2 / 3 samples; with the
//!    ladder, over the longest clean span, and in free fall with `gravity_mps2` fixed), and *still*
//!    (`choice_still`): the CV fit's position at the newest stamp, held. With the ladder, three IMM
//!    filters and a bank of CV Kalman filters run beside the fits on every sample
//!    (`IMM_Q_SCALES`, `CV_BANK_RATIOS`): the best-scored IMM path is a candidate, and the
//!    best-scored bank filter's path is the CV candidate where it scores better than the line.
//!    The jerk fit (a cubic through the newest `JERK_FIT_SAMPLES` samples, extrapolated with its
//!    jerk) is scored too: where no parabola is clean over a rung, it is the CA candidate when it
//!    scores below `JERK_MARGIN` × the CA candidate's score.
//! 6. The choice (config `choice`): with `best_recent` the path comes from whichever of
//!    model / CV / CA / still has the lowest exponentially forgotten mean squared RMSE over its
//!    recent scored forecasts (`window.rs` scores all of them as the truth arrives). Before the
//!    first forecast has been scored over `score_horizon_s` (a new obstacle: the scores are kept
//!    across gaps), the scores are the *partial* errors of the pending forecasts whose truth
//!    already reaches `partial_score_min_s` of lead, and before that the squared *hindcast* errors
//!    of this window (`hindcast_prior`, default on): the selection already
//!    forecasts the window's held-out tail with the model's supports refitted on the part before
//!    it, and the CV and CA fits of the samples before the split forecast the same tail
//!    (`select.rs`; still gets no prior: over so short a tail a slow object looks still). With the
//!    ladder, its per-sample scores decide once they score the model, and also once they score a
//!    fallback while the model is missing or not *settled* (its ensemble members spread beyond the
//!    samples' noise, or it has no ensemble): the unscored model is then priced like the worst
//!    fallback (`choice_scores`, `priced_model_score`). With no score and no hindcast at all (the
//!    first forecasts of a track on sparse samples) the path is the IMM filter's unless the model
//!    is settled; a candidate without a score otherwise yields to the model. Every score
//!    first loses the samples' own noise (`without_sample_noise`). This is how the engine is never much worse than the simple motion models
//!    on data the model cannot describe, while it uses the model where it predicts better. With
//!    `model_only` the model is used whenever it passed the guards; with `blend` (default) the path is the
//!    average of the candidates weighted by the inverse of their scores (status and model from the
//!    best); with the ladder each lead of it by their scores at that lead (`ladder::LEAD_BUCKETS`
//!    parts of `score_horizon_s`, linear between them, the longest's beyond).
//! 7. Bands (`band.rs`): the larger of the members' radius and the recent empirical error
//!    quantiles at that lead; the 90 % radius is then multiplied by adaptive scales (adaptive
//!    conformal inference, `band::BandScales`: one common to every lead, ×exp(γ(miss − 0.1)) after
//!    each scored point, γ = `band_adapt`, and one per lead that follows that lead's own misses), so
//!    that the observed miss rate at each lead tracks 10 % even when errors drift.
//!
//! Status: `ok` (model path), `fallback_cv` / `fallback_ca` / `fallback_hold` (still; model empty,
//! rejected, absent for a short window, or out-scored), `diverged` (the model blew up; the path is the
//! fallbacks' blend or best),
//! `insufficient_data` (< 2 samples: the last position is held, or the origin with no sample).

use super::band::{quantiles_of, BandScales, LeadErrors};
use super::baselines::CvBank;
use super::config::{Choice, EngineConfig, WindowMode};
use super::history::{History, HistoryLimits};
use super::identify::{identify_window, model_paths, Identified, Job, Plan, RungFit, WindowData};
use super::imm::{Imm, ImmConfig};
use super::ladder::{self, LeadScorer};
use super::library::Library;
use super::motion::{self, PolyState};
use super::outliers;
use super::state::{self, StateEstimate, CHI2_3_90, MIN_BAND90_M};
use super::window::{ElasticWindow, Scored, Scorer, SLOTS};
use super::{
    FallbackKind, Forecast, ForecastRequest, HistoryStats, Hypothesis, HypothesisKind,
    ModelSummary, Predictor, PushOutcome, Sample, Status, Term,
};
use nalgebra::DMatrix;

/// Largest F statistic (3 numerator degrees of freedom: one extra coefficient per axis; about
/// the 99 % point of F(3, ∞)) at which a polynomial fit of a rung window is *clean*: one degree
/// more does not explain significantly more of the samples (see [`Forecaster::poly_rungs`]).
const CLEAN_F: f64 = 4.0;

/// A ladder rung is fitted once the history spans this share of its length (the window then
/// holds the whole history): longer windows start while a track is young, when they already
/// forecast steady motion better than the short ones (chosen on the tuning set of
/// `scripts/split.json`).
const RUNG_SPAN_FRAC: f64 = 0.5;

/// The blend leaves out a candidate whose score (mean squared error) is more than this many times
/// the best candidate's, i.e. whose RMS error is more than about 3.2 times the best one's:
/// inverse-score weights alone still gave such candidates a share that cost the long leads (chosen
/// on the tuning set of `scripts/split.json`: 2.5, 4, 6, 10, 15, 20, 40 and no pruning were tried).
const BLEND_PRUNE: f64 = 10.0;

/// Where the newest samples fit one line over at least this span (s; the CV fit's clean span,
/// [`Forecaster::poly_rungs`]), the forecast is that line's fit alone: over such a span its least
/// squares is the best unbiased forecast of a steady line, and every other candidate only adds its
/// own error to a blend, whose scores on noise-level misses cannot tell them apart (chosen on the
/// tuning set of `scripts/split.json`: 0.5, 1, 1.5, 2, 4 and 7.5 s and no such rule were tried).
const CLEAN_LINE_S: f64 = 1.5;

/// Process-noise scales of the IMM filters run beside the fits (multiples of the in-project
/// peer's fixed set, `ImmConfig::default`): the peer's own, one for manoeuvring flight and one for
/// smooth motion (a walker's easy curves, a long steady turn); the best-scored one is the candidate
/// (chosen on the tuning sets: `scripts/split.json`'s 0.5249 → 0.5199 / 0.5197 / 0.5201 / 0.5207 /
/// 0.5213 with a third filter at 0.1 / 0.03 / 0.15 / 0.2 / 0.3 ×, 0.5202 at 0.01 ×, the simulator
/// tuning recordings 0.797 → 0.793 / 0.796 / 0.792 / 0.792 / 0.791, 0.801 at 0.01 ×; 0.15 × is the
/// best on both together).
const IMM_Q_SCALES: [f64; 3] = [1.0, 100.0, 0.15];

/// Number of IMM filters (their slots of the ladder's per-sample scorer follow the rungs', CV's,
/// CA's and still's).
const IMM_SLOTS: usize = IMM_Q_SCALES.len();

/// The ladder scorer's slots between the rungs' and the CV bank's: CV, CA, still and the IMM
/// filters.
const BANK_AFTER_RUNGS: usize = 3 + IMM_SLOTS;

/// Process-noise PSDs of the CV Kalman filters run beside the fits, as multiples of the
/// measurement variance (s⁻³; `baselines::CvBank`): three decades from a line's slow drift to a
/// pedestrian's or a drone's turns. The best-scored one is the CV candidate where it scores better
/// than the least-squares line (chosen on the tuning set of `scripts/split.json`: no bank, and
/// grids from one ratio to six between 1 and 10⁶ were tried; a CA bank as well, which lost).
const CV_BANK_RATIOS: [f64; 3] = [1e2, 1e3, 1e4];

/// Samples of the jerk fit: the cubic through the newest four kept samples of the shortest rung's
/// (thinned) window, extrapolated with its jerk (`p + v t + a t²/2 + j t³/6`) up to
/// `score_horizon_s`, the lead over which it is scored, and at constant acceleration from its state
/// there beyond (`motion::path_cubic`; held to 2 s, its 2 s error on the tuning set's dense frisbee
/// was 3 % larger). Scored beside the other candidates, it is the CA candidate where no parabola is
/// clean over a rung and it scores below [`JERK_MARGIN`] × the CA candidate's score: on smooth, nearly noise-free motion whose acceleration keeps changing (a frisbee's lift
/// and drag) it follows the change that a parabola lags; on noisy samples it scores far worse and
/// is not used. Chosen on the tuning set of `scripts/split.json` (0.5631 → 0.5308): cubics over
/// the newest 4 to 5 samples tied the best (0.5308–0.5314), over 0.1–0.2 s lost (0.5376–0.5450);
/// short parabolas over 0.05–0.6 × `fallback_fit_s` beside it lost a little (0.5319), and alone
/// more (0.5566).
const JERK_FIT_SAMPLES: usize = 4;

/// The ladder scorer's slots after the CV bank's: the jerk fit.
const AFTER_BANK: usize = 1;

/// How much better the jerk fit must score than the CA candidate to replace it (a ratio of the
/// ladder scorer's scores, m²: about 0.84 in RMS). Its scores are over the leads scored so far, and a jerk extrapolates worst at the
/// longest leads: at 0.9 UAV_takeoff went 0.833 → 0.946 × its best peer (in its abrupt phase, a
/// short parabola without a margin had picked fits whose 1 s forecasts missed by 1–1.5 m); 0.5–0.8
/// gave the same tuning set figures.
const JERK_MARGIN: f64 = 0.7;

/// How the linear system of a window is built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Weak form (`wsindy`).
    Weak,
    /// Finite differences, single fit (`sindy`).
    FiniteDiff,
    /// Finite differences with the bragging ensemble (`esindy`).
    FiniteDiffEnsemble,
}

impl Method {
    /// The `--method` name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Weak => "wsindy",
            Method::FiniteDiff => "sindy",
            Method::FiniteDiffEnsemble => "esindy",
        }
    }
}

/// What became of the identified model for one window.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelOutcome {
    /// Passed every guard.
    Ok,
    /// Too few samples or test functions for a fit.
    Absent,
    /// All coefficients zero.
    Empty,
    /// Linear part grows faster than allowed (rate, 1/s).
    Rejected(f64),
    /// Blew up during integration.
    Diverged,
}

/// The identified model's forecast for one window.
#[derive(Clone, Debug)]
pub struct ModelPaths {
    /// Median model's path, absolute m.
    pub median: Vec<[f64; 3]>,
    /// Every member's path that stayed within the limits, absolute m.
    pub members: Vec<Vec<[f64; 3]>>,
    /// The median model (shared with the identification that found it: a forecast copies only
    /// the chosen one's).
    pub summary: std::sync::Arc<ModelSummary>,
    /// Median coefficients (3 × n_cols, relative coordinates).
    pub coef: DMatrix<f64>,
    /// Initial state at the newest stamp (relative p, v).
    pub x0: [f64; 6],
}

impl ModelPaths {
    /// Mean over the first `n` steps of the members' mean squared distance from the median (m²,
    /// summed over the axes); 0 with fewer than two members, infinite when a position is not
    /// finite (a spread that cannot be measured prices the model out of the choice).
    pub fn members_msd(&self, n: usize) -> f64 {
        let n = n.min(self.median.len());
        if self.members.len() < 2 || n == 0 {
            return 0.0;
        }
        let (mut sum, mut count) = (0.0, 0usize);
        for p in &self.members {
            for (q, m) in p.iter().zip(&self.median).take(n) {
                sum += (0..3).map(|i| (q[i] - m[i]).powi(2)).sum::<f64>();
                count += 1;
            }
        }
        if count == 0 {
            return 0.0;
        }
        let msd = sum / count as f64;
        if msd.is_finite() {
            msd
        } else {
            f64::INFINITY
        }
    }
}

/// Everything one window yields: the model's paths (if any) and the fallbacks.
#[derive(Clone, Debug)]
pub struct Candidates {
    /// Absolute forecast times, s.
    pub t: Vec<f64>,
    /// The model's paths when it passed the guards.
    pub model: Option<ModelPaths>,
    /// What became of the model.
    pub outcome: ModelOutcome,
    /// Constant-velocity path (≥ 2 samples): a least-squares line, or in the ladder's
    /// candidates a CV Kalman filter's mean path where that scores better.
    pub cv: Option<Vec<[f64; 3]>>,
    /// Constant-acceleration path (≥ 3 samples): a least-squares parabola, or in the ladder's
    /// candidates the jerk fit (≥ 4 samples) where no parabola is clean and it scores better.
    pub ca: Option<Vec<[f64; 3]>>,
    /// Hold path (the last position, or the origin without samples).
    pub hold: Vec<[f64; 3]>,
    /// Still path: the CV fit's position at the newest stamp, held (a smoothed hold; ≥ 2 samples,
    /// `None` with `choice_still: false`).
    pub still: Option<Vec<[f64; 3]>>,
    /// The IMM filter's mean path (set by the forecaster once the filter has two updates; `None`
    /// from [`forecast_window`]).
    pub imm: Option<Vec<[f64; 3]>>,
    /// Rough noise level of the recent samples, m (RMS residual of the CA fit).
    pub noise: f64,
    /// The state at the newest stamp: the CV fit's position and velocity with their covariance
    /// ([`state::line_state`]), the prior at the newest kept sample without a CV fit.
    pub state: StateEstimate,
    /// Samples in the window (outliers excluded).
    pub window_samples: usize,
    /// Samples of the window left out as outliers (`outliers.rs`).
    pub outliers: usize,
    /// Hindcast RMSE (m) of model, CV, CA and still on the window's held-out tail (see
    /// [`super::select::Selection::hindcast`]): the choice's scores before any forecast was scored.
    pub hindcast: Option<[f64; 4]>,
    /// The (τ, ν) the model's selection picked per axis (`None` without a model fit).
    pub selected: Option<SelectedGrid>,
    /// How far back the kept samples fit the CV path's line, s: the span of its clean fit
    /// (the ladder's, `Forecaster::poly_rungs`; 0 without one).
    pub line_span_s: f64,
}

/// The (τ, ν) a selection picked for each axis: a rung's next fit can search only these
/// (`identify::Plan::grid`) instead of the whole grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelectedGrid {
    /// τ per axis.
    pub tau: [f64; 3],
    /// ν per axis.
    pub nu: [f64; 3],
}

impl SelectedGrid {
    pub(crate) fn taus(&self) -> Vec<f64> {
        distinct(&self.tau)
    }
    pub(crate) fn nus(&self) -> Vec<f64> {
        distinct(&self.nu)
    }
}

fn distinct(v: &[f64; 3]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::with_capacity(3);
    for &x in v {
        if !out.contains(&x) {
            out.push(x);
        }
    }
    out
}

/// Number of forecast steps for a request (0 for an invalid request; at most 100 000).
pub fn steps(req: &ForecastRequest) -> usize {
    if !(req.horizon_s.is_finite() && req.dt_s.is_finite() && req.horizon_s > 0.0 && req.dt_s > 0.0)
    {
        return 0;
    }
    ((req.horizon_s / req.dt_s - 1e-9).ceil().max(1.0) as usize).min(100_000)
}

/// The printable model: `x' = vx`, …, `vx' = Σ coef · term`, in absolute coordinates for the
/// affine terms (the constant absorbs `−B p_ref`); nonlinear monomials are in coordinates relative
/// to `p_ref` and named `rel(…)`.
pub fn summary(
    coef: &DMatrix<f64>,
    lib: &Library,
    p_ref: [f64; 3],
    tau: f64,
    nu: f64,
) -> ModelSummary {
    let state_names = ["x", "y", "z", "vx", "vy", "vz"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut terms = Vec::new();
    for i in 0..3 {
        terms.push(Term {
            equation: i,
            name: lib.name(lib.vel_col(i)),
            coef: 1.0,
        });
    }
    for e in 0..3 {
        let c0 = coef[(e, 0)]
            - (0..3)
                .map(|j| coef[(e, lib.pos_col(j))] * p_ref[j])
                .sum::<f64>();
        if coef[(e, 0)] != 0.0 || c0 != 0.0 {
            terms.push(Term {
                equation: 3 + e,
                name: "1".into(),
                coef: c0,
            });
        }
        for c in 1..lib.n_cols() {
            let k = coef[(e, c)];
            if k != 0.0 {
                let name = if lib.is_affine(c) {
                    lib.name(c)
                } else {
                    format!("rel({})", lib.name(c))
                };
                terms.push(Term {
                    equation: 3 + e,
                    name,
                    coef: k,
                });
            }
        }
    }
    ModelSummary {
        state_names,
        terms,
        tau,
        nu,
    }
}

/// The jerk fit's path (absolute m, at `t`): the cubic through the newest [`JERK_FIT_SAMPLES`]
/// kept samples of `wd`, extrapolated with its jerk up to `jerk_until_s` of lead and at constant
/// acceleration beyond; `None` with fewer samples, a degenerate fit or a path that overflows (four
/// samples nearly at one stamp can give a finite but huge jerk).
fn jerk_path(wd: &WindowData, t: &[f64], jerk_until_s: f64) -> Option<Vec<[f64; 3]>> {
    if wd.tl.len() < JERK_FIT_SAMPLES {
        return None;
    }
    let lead: Vec<f64> = t.iter().map(|x| x - wd.t_ref).collect();
    motion::recent_fit(&wd.tl, &wd.pl, 0.0, JERK_FIT_SAMPLES, 3)
        .filter(|s| s.degree == 3)
        .map(|s| abs_path(&motion::path_cubic(&s, &lead, jerk_until_s), wd.p_ref))
        .filter(|p| p.iter().flatten().all(|v| v.is_finite()))
}

fn abs_path(rel: &[[f64; 3]], p_ref: [f64; 3]) -> Vec<[f64; 3]> {
    rel.iter()
        .map(|p| std::array::from_fn(|i| p[i] + p_ref[i]))
        .collect()
}

/// Fits one window and computes every candidate path. Pure: same inputs, same result.
pub fn candidates(
    samples: &[Sample],
    cfg: &EngineConfig,
    lib: &Library,
    method: Method,
    req: &ForecastRequest,
) -> Candidates {
    let flags = outliers::flag(samples, cfg.outlier_gate, cfg.max_accel_mps2);
    candidates_flagged(samples, &flags, cfg, lib, method, req, true)
}

/// [`candidates`] with the window's outlier flags already computed (one per sample, from
/// [`outliers::flag`] with `cfg`'s `outlier_gate` and `max_accel_mps2`); without `model` only the
/// fallbacks.
fn candidates_flagged(
    samples: &[Sample],
    flags: &[bool],
    cfg: &EngineConfig,
    lib: &Library,
    method: Method,
    req: &ForecastRequest,
    model: bool,
) -> Candidates {
    let wd = WindowData::new(samples, flags);
    let mut out = fallback_candidates(&wd, cfg, req);
    if model {
        let plan = Plan {
            ensemble: true,
            grid: None,
        };
        let fit = identify_window(&wd, cfg, lib, method, plan);
        RungModel::of(&fit, &wd, cfg, lib, req).into_candidates(&mut out);
    }
    out
}

/// The candidates of window `wd` without a model: CV, CA, still and hold, the noise level and the
/// line state.
fn fallback_candidates(wd: &WindowData, cfg: &EngineConfig, req: &ForecastRequest) -> Candidates {
    let n_out = steps(req);
    let (samples, tl, pl, p_ref) = (&wd.kept, &wd.tl, &wd.pl, wd.p_ref);
    let n = samples.len();
    // the forecast times count from the newest stamp even when that sample is an outlier
    let t: Vec<f64> = (0..n_out)
        .map(|k| wd.t_ref + (k + 1) as f64 * req.dt_s)
        .collect();
    let lead: Vec<f64> = (0..n_out).map(|k| (k + 1) as f64 * req.dt_s).collect();
    let hold = vec![wd.p_last; n_out];
    let cv_st = if n >= 2 {
        motion::recent_fit(tl, pl, cfg.fallback_fit_s, 2, 1)
    } else {
        None
    };
    let ca_st = if n >= 3 {
        motion::recent_fit(tl, pl, cfg.fallback_fit_s, 3, 2).filter(|s| s.degree == 2)
    } else {
        None
    };
    let cv = cv_st
        .as_ref()
        .map(|s| abs_path(&motion::path(s, &lead, false), p_ref));
    let ca = ca_st
        .as_ref()
        .map(|s| abs_path(&motion::path(s, &lead, true), p_ref));
    let still = cv_st.as_ref().filter(|_| cfg.choice_still).map(|s| {
        let at = abs_path(&motion::path(s, &[0.0], false), p_ref)[0];
        vec![at; n_out]
    });
    let noise = ca_st.map(|s| s.rms).or(cv_st.map(|s| s.rms)).unwrap_or(0.0);
    let start = motion::recent_start(tl, cfg.fallback_fit_s, 2);
    let state = cv_st
        .as_ref()
        .and_then(|st| state::line_state(st, &tl[start..], samples))
        .map_or_else(
            || StateEstimate::prior(samples.last().map_or([0.0; 3], |s| s.p)),
            |s| s.shifted(p_ref),
        );
    Candidates {
        t,
        model: None,
        outcome: ModelOutcome::Absent,
        cv,
        ca,
        hold,
        still,
        imm: None,
        noise,
        state,
        window_samples: n,
        outliers: wd.n_outliers,
        hindcast: None,
        selected: None,
        line_span_s: 0.0,
    }
}

/// What a window's identified model gives one forecast: its paths from the newest sample of the
/// window, what became of it, and the selection's hindcast and (τ, ν).
struct RungModel {
    model: Option<ModelPaths>,
    outcome: ModelOutcome,
    hindcast: Option<[f64; 4]>,
    selected: Option<SelectedGrid>,
}

impl RungModel {
    /// No model (a request of no steps).
    const ABSENT: RungModel = RungModel {
        model: None,
        outcome: ModelOutcome::Absent,
        hindcast: None,
        selected: None,
    };

    /// The identified model `fit` of a window simulated from the newest sample of window `wd`.
    fn of(
        fit: &RungFit,
        wd: &WindowData,
        cfg: &EngineConfig,
        lib: &Library,
        req: &ForecastRequest,
    ) -> Self {
        if steps(req) == 0 {
            return Self::ABSENT;
        }
        let (model, outcome) = match fit
            .model
            .as_ref()
            .map(|m| model_paths(m, wd, cfg, lib, req))
        {
            Some(Ok(p)) => (Some(p), fit.outcome.clone()),
            Some(Err(o)) => (None, o),
            None => (None, fit.outcome.clone()),
        };
        Self {
            model,
            outcome,
            hindcast: fit.hindcast,
            selected: fit.selected,
        }
    }

    /// Takes the model into the candidates `c`.
    fn into_candidates(self, c: &mut Candidates) {
        (c.model, c.outcome, c.hindcast, c.selected) =
            (self.model, self.outcome, self.hindcast, self.selected);
    }
}

/// The model's score as the choice uses it (m², the scorer's unit: squared error summed over the
/// axes). A score is the recent error of the *earlier* fits of the model's rung; this fit may be
/// less certain than they were (on a short window early in a throw a fit can forecast metres off
/// at 1 s while its rung still scores like CA), so the mean squared distance of this fit's ensemble
/// members from its median over the first `score_n` steps (the scored leads) is added: the
/// expected squared error is the rung's error plus this fit's variance. A model with no score
/// takes the worst score of the scored fallbacks, so that it is blended with them rather than used
/// alone; with no fallback scored either it stays unscored (`Forecaster::choose` then picks the
/// IMM filter, or the model when there is none).
fn priced_model_score(
    mut scores: [Option<f64>; SLOTS],
    c: &Candidates,
    score_n: usize,
) -> [Option<f64>; SLOTS] {
    let Some(m) = c.model.as_ref() else {
        return scores;
    };
    scores[1] = match scores[1] {
        Some(s) => Some(s + m.members_msd(score_n)),
        None => scores[2..]
            .iter()
            .flatten()
            .copied()
            .filter(|x| x.is_finite())
            .reduce(f64::max),
    };
    scores
}

/// Mean squared distance (m², summed over the axes) of an unscored model's ensemble members from
/// its median over the scored leads below which the model is *settled* whatever the samples'
/// noise ([`settled`]; noise-free samples).
const SETTLED_MSD: f64 = 1e-6;

/// An unscored model is *settled* when its ensemble members agree within the samples' noise over
/// the first `score_n` steps (the scored leads): mean squared distance from the median at most
/// `3 noise²` (`noise`: the recent samples' RMS residual per axis, m), or [`SETTLED_MSD`]. A
/// model without an ensemble (a rung fitted once, not the preferred one) is never settled: its
/// spread is unknown, not zero. An unsettled model without a score is not trusted alone
/// ([`choice_scores`], `Forecaster::choose`).
fn settled(m: &ModelPaths, noise: f64, score_n: usize) -> bool {
    m.members.len() >= 2 && m.members_msd(score_n) <= (3.0 * noise * noise).max(SETTLED_MSD)
}

/// The scores the choice weighs the candidates by (slots of [`SLOTS`]): the ladder's per-sample
/// scores `lead` when they score the model, or when they score a fallback while the model is
/// missing or unsettled (`settled_model`: `None` without a model) — the model then has no score
/// and [`priced_model_score`] prices it like the worst-scored fallback; otherwise `effective`, the
/// window scorer's (the model's recent or partial scores, else the hindcast prior).
///
/// The hindcast prior scores a candidate on the window's held-out tail, a lead of a few samples,
/// where a parabola fitted to the newest samples always looks best; the ladder's scores are over
/// the leads that are published. Weighing the fallbacks by the hindcast instead (a CA fit alone
/// on a take-off whose climb then levels off, a model of the first half-second alone on a square
/// flight) made the forecasts between 1.5 and 2 s after a track's start up to 5 × worse than the
/// best Kalman filter's on the simulator tuning recordings of `scripts/sim_tuning.sh`.
fn choice_scores(
    lead: Option<[Option<f64>; SLOTS]>,
    settled_model: Option<bool>,
    effective: impl FnOnce() -> [Option<f64>; SLOTS],
) -> [Option<f64>; SLOTS] {
    match lead {
        Some(sc) if sc[1].is_some() => sc,
        Some(sc) if sc[2..].iter().any(Option::is_some) && settled_model != Some(true) => sc,
        _ => effective(),
    }
}

/// Floor of a score after [`without_sample_noise`], as a fraction of the score.
const NOISE_FLOOR_FRAC: f64 = 0.05;

/// The scores (m², squared error summed over the axes) without the samples' own noise: a score
/// is measured against noisy samples, so it is the candidate's squared error plus about
/// `3 noise²` (`noise`: the recent samples' RMS residual per axis, m), the same for every
/// candidate. Left in, it evens out the inverse-score weights of the blend wherever the
/// candidates' own errors are below the noise (short leads, the first scores of a track), and
/// a candidate metres off at 1 s kept a large share. Each score `s` becomes
/// `max(s − 3 noise², NOISE_FLOOR_FRAC · s)`: positive, and in the same order as before, so the
/// pick is unchanged and only the blend's weights move.
fn without_sample_noise(mut scores: [Option<f64>; SLOTS], noise: f64) -> [Option<f64>; SLOTS] {
    let nv = 3.0 * noise * noise;
    if !(nv.is_finite() && nv > 0.0) {
        return scores;
    }
    for x in scores.iter_mut().skip(1).flatten() {
        *x = (*x - nv).max(NOISE_FLOOR_FRAC * *x);
    }
    scores
}

/// Member statistics around a path: mean, covariance, 50 % and 90 % radii per step.
fn spread(
    path: &[[f64; 3]],
    members: &[Vec<[f64; 3]>],
) -> (Vec<[f64; 3]>, Vec<[[f64; 3]; 3]>, Vec<f64>, Vec<f64>) {
    let n = path.len();
    let mut mean = path.to_vec();
    let mut cov = vec![[[0.0; 3]; 3]; n];
    let mut r50 = vec![0.0; n];
    let mut r90 = vec![0.0; n];
    if members.len() < 2 {
        return (mean, cov, r50, r90);
    }
    let m = members.len() as f64;
    let mut d = vec![0.0; members.len()];
    for k in 0..n {
        let mu: [f64; 3] =
            std::array::from_fn(|i| members.iter().map(|p| p[k][i]).sum::<f64>() / m);
        mean[k] = mu;
        for i in 0..3 {
            for j in 0..3 {
                cov[k][i][j] = members
                    .iter()
                    .map(|p| (p[k][i] - mu[i]) * (p[k][j] - mu[j]))
                    .sum::<f64>()
                    / (m - 1.0);
            }
        }
        for (dj, p) in d.iter_mut().zip(members) {
            *dj = (0..3)
                .map(|i| (p[k][i] - path[k][i]).powi(2))
                .sum::<f64>()
                .sqrt();
        }
        [r50[k], r90[k]] = quantiles_of(&mut d, [0.5, 0.9]);
    }
    (mean, cov, r50, r90)
}

/// A forecast from one window without any memory of past scores: the model when it passed the
/// guards, else CV (or CA, or hold). Bands are the members' spread only. For protocols that
/// choose their own windows (the thesis tables).
pub fn forecast_window(
    samples: &[Sample],
    cfg: &EngineConfig,
    method: Method,
    req: &ForecastRequest,
) -> Forecast {
    let lib = Library::new(cfg.coupling, cfg.poly_degree);
    let c = candidates(samples, cfg, &lib, method, req);
    let span = match (samples.first(), samples.last()) {
        (Some(a), Some(b)) => b.t - a.t,
        _ => 0.0,
    };
    let pick = if c.model.is_some() {
        Pick::Model
    } else {
        default_fallback(&c)
    };
    assemble(&c, pick, span, None, None)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pick {
    Model,
    Cv,
    Ca,
    Hold,
    Still,
    Imm,
}

impl Pick {
    /// Its slot of the choice's scores ([`SLOTS`]: model 1, CV 2, CA 3, still 4, IMM 5); `None` for
    /// hold, which is never scored.
    fn slot(self) -> Option<usize> {
        match self {
            Pick::Model => Some(1),
            Pick::Cv => Some(2),
            Pick::Ca => Some(3),
            Pick::Still => Some(4),
            Pick::Imm => Some(5),
            Pick::Hold => None,
        }
    }
}

fn default_fallback(c: &Candidates) -> Pick {
    if c.cv.is_some() {
        Pick::Cv
    } else if c.ca.is_some() {
        Pick::Ca
    } else {
        Pick::Hold
    }
}

/// The samples fit the CV path's line over at least [`CLEAN_LINE_S`]: the forecast is that fit.
fn clean_line(c: &Candidates) -> bool {
    c.cv.is_some() && c.line_span_s >= CLEAN_LINE_S
}

/// The fallback candidates (CV, CA, still, IMM; the order breaks ties) with their paths, when
/// they exist, and their scores in `scores` (slots of [`SLOTS`]).
fn fallbacks<'a>(
    c: &'a Candidates,
    scores: &[Option<f64>; SLOTS],
) -> [(Option<&'a Vec<[f64; 3]>>, Option<f64>, Pick); 4] {
    [
        (c.cv.as_ref(), scores[2], Pick::Cv),
        (c.ca.as_ref(), scores[3], Pick::Ca),
        (c.still.as_ref(), scores[4], Pick::Still),
        (c.imm.as_ref(), scores[5], Pick::Imm),
    ]
}

/// Per-lead difficulty of a window (m): the largest distance between any two of the candidate
/// paths (model, CV, CA) plus the recent fit's noise growing with lead, floored at 1 mm.
///
/// Used to normalise the calibrated bands (config `band_normalized`): errors are stored as
/// multiples of the difficulty of the forecast they belong to, and a new band is the quantile of
/// those multiples times the new forecast's difficulty. When the candidates disagree (a manoeuvre,
/// a turn, a launch) the band widens at once instead of after the misses arrive; when they agree
/// it narrows.
fn difficulty(c: &Candidates) -> Vec<f64> {
    let n = c.t.len();
    let dt = if n >= 2 { c.t[1] - c.t[0] } else { 0.0 };
    let paths: Vec<&Vec<[f64; 3]>> = [
        c.model.as_ref().map(|m| &m.median),
        c.cv.as_ref(),
        c.ca.as_ref(),
    ]
    .into_iter()
    .flatten()
    .filter(|p| p.len() == n)
    .collect();
    (0..n)
        .map(|k| {
            let lead = (k + 1) as f64 * dt;
            let mut spread = 0.0f64;
            for i in 0..paths.len() {
                for j in i + 1..paths.len() {
                    let d2: f64 = (0..3)
                        .map(|a| (paths[i][k][a] - paths[j][k][a]).powi(2))
                        .sum();
                    spread = spread.max(d2.sqrt());
                }
            }
            let d = spread + c.noise * (1.0 + lead);
            if d.is_finite() {
                d.max(1e-3 * (1.0 + lead))
            } else {
                1e-3 * (1.0 + lead)
            }
        })
        .collect()
}

fn assemble(
    c: &Candidates,
    pick: Pick,
    window_s: f64,
    band: Option<&LeadErrors>,
    scale: Option<&[f64]>,
) -> Forecast {
    let (path, members, model) = match pick {
        Pick::Model => {
            let m = c.model.as_ref().expect("model picked only when present");
            (
                m.median.clone(),
                m.members.as_slice(),
                Some(ModelSummary::clone(&m.summary)),
            )
        }
        Pick::Cv => (
            c.cv.clone().unwrap_or_else(|| c.hold.clone()),
            &[][..],
            None,
        ),
        Pick::Ca => (
            c.ca.clone().unwrap_or_else(|| c.hold.clone()),
            &[][..],
            None,
        ),
        Pick::Hold => (c.hold.clone(), &[][..], None),
        Pick::Still => (
            c.still.clone().unwrap_or_else(|| c.hold.clone()),
            &[][..],
            None,
        ),
        Pick::Imm => (
            c.imm.clone().unwrap_or_else(|| c.hold.clone()),
            &[][..],
            None,
        ),
    };
    let (mean, cov, mut band50, mut band90) = spread(&path, members);
    let n = path.len();
    let dt = if n >= 2 { c.t[1] - c.t[0] } else { 0.0 };
    for k in 0..n {
        let lead = (k + 1) as f64 * dt;
        let d = scale.and_then(|s| s.get(k).copied());
        let (e50, e90) = match band.and_then(|b| b.quantiles_or_shorter(k, [0.5, 0.9])) {
            // normalised errors (see `difficulty`) are scaled back by this forecast's difficulty
            Some([q50, q90]) => match d {
                Some(d) => (q50 * d, q90 * d),
                None => (q50, q90),
            },
            // rough prior: isotropic noise of the recent fit, growing with lead time, and the
            // candidates' disagreement
            None => {
                let (p50, p90) = (1.54 * c.noise * (1.0 + lead), 2.5 * c.noise * (1.0 + lead));
                match d {
                    Some(d) => (p50.max(1.0 * d), p90.max(2.0 * d)),
                    None => (p50, p90),
                }
            }
        };
        band50[k] = band50[k].max(e50);
        band90[k] = band90[k].max(e90).max(band50[k]);
    }
    let status = match (pick, &c.outcome) {
        (Pick::Model, _) => Status::Ok,
        (_, _) if c.window_samples < 2 => Status::InsufficientData,
        (p, ModelOutcome::Diverged) if p != Pick::Hold && p != Pick::Still => Status::Diverged,
        (Pick::Cv, _) => Status::Fallback(FallbackKind::ConstantVelocity),
        (Pick::Ca, _) => Status::Fallback(FallbackKind::ConstantAcceleration),
        (Pick::Imm, _) => Status::Fallback(FallbackKind::Imm),
        (Pick::Hold | Pick::Still, _) => Status::Fallback(FallbackKind::Hold),
    };
    let members_n = if pick == Pick::Model {
        members.len().max(1)
    } else {
        1
    };
    let mut f = Forecast {
        t: c.t.clone(),
        median: path,
        mean,
        cov,
        band50,
        band90,
        members: members_n,
        status,
        model,
        window_s,
        window_samples: c.window_samples,
        hypotheses: Vec::new(),
        state: c.state,
    };
    sanitize(&mut f);
    f
}

/// The candidates' paths with their weights, as [`Hypothesis`] values (hold has none: it only
/// stands in when nothing else exists).
fn hypotheses(c: &Candidates, weights: Vec<(Pick, f64)>) -> Vec<Hypothesis> {
    weights
        .into_iter()
        .filter_map(|(pick, weight)| {
            let (kind, path) = match pick {
                Pick::Model => (HypothesisKind::Model, c.model.as_ref().map(|m| &m.median)),
                Pick::Cv => (HypothesisKind::ConstantVelocity, c.cv.as_ref()),
                Pick::Ca => (HypothesisKind::ConstantAcceleration, c.ca.as_ref()),
                Pick::Still => (HypothesisKind::Still, c.still.as_ref()),
                Pick::Imm => (HypothesisKind::Imm, c.imm.as_ref()),
                Pick::Hold => return None,
            };
            Some(Hypothesis {
                kind,
                weight,
                path: path?.clone(),
            })
        })
        .collect()
}

/// The per-step covariance whose 90 % ellipsoid is the 90 % band's sphere: `r² / χ²₃(0.9) · I`
/// with `r` the band radius, floored at [`MIN_BAND90_M`] (the band is raised to the floor too, so
/// both stay consistent).
fn calibrated_cov(band90: &mut [f64]) -> Vec<[[f64; 3]; 3]> {
    band90
        .iter_mut()
        .map(|r| {
            if !(r.is_finite() && *r >= MIN_BAND90_M) {
                *r = MIN_BAND90_M;
            }
            let v = *r * *r / CHI2_3_90;
            [[v, 0.0, 0.0], [0.0, v, 0.0], [0.0, 0.0, v]]
        })
        .collect()
}

/// Last line of defence of the finiteness contract: any non-finite number (which the guards
/// should already exclude) is replaced by a finite one (0 for spreads, the previous point for paths).
fn sanitize(f: &mut Forecast) {
    let fix3 = |v: &mut Vec<[f64; 3]>| {
        let mut last = [0.0; 3];
        for p in v.iter_mut() {
            for i in 0..3 {
                if !p[i].is_finite() {
                    p[i] = last[i];
                }
            }
            last = *p;
        }
    };
    fix3(&mut f.median);
    fix3(&mut f.mean);
    for c in f.cov.iter_mut() {
        c.iter_mut().flatten().for_each(|x| {
            if !x.is_finite() {
                *x = 0.0
            }
        });
    }
    f.band50
        .iter_mut()
        .chain(f.band90.iter_mut())
        .for_each(|x| {
            if !x.is_finite() {
                *x = 0.0
            }
        });
    if !f.window_s.is_finite() {
        f.window_s = 0.0;
    }
    f.floor_spread();
}

/// The weak-SINDy forecaster of one obstacle (also the `sindy` / `esindy` variants).
#[derive(Clone, Debug)]
pub struct Forecaster {
    cfg: EngineConfig,
    lib: Library,
    method: Method,
    history: History,
    /// [`outliers::deviations`] of the whole history, until it changes (`None`: not computed).
    deviations: Option<Vec<(f64, f64)>>,
    window: ElasticWindow,
    scorer: Scorer,
    band: LeadErrors,
    /// Exponentially forgotten mean squared RMSE of slots model, CV, CA (index 1..3).
    scores: [Option<f64>; SLOTS],
    choice_stats: ChoiceStats,
    scored_buf: Vec<Scored>,
    lead_buf: Vec<(usize, f64, f64, f64)>,
    /// Adaptive scales of the 90 % band (adaptive conformal inference, see `band_adapt`).
    band_scale: BandScales,
    /// Window lengths of the ladder, s (`window_mode: ladder`).
    rungs: Vec<f64>,
    /// Per-sample scores of the rungs' models (slots `0..rungs.len()`), then CV, CA, still, the
    /// IMM filters, the filters of the CV bank and the jerk fit.
    lead: LeadScorer,
    /// The ladder scorer's slot of each choice slot (model, CV, CA, still, IMM) of the latest
    /// ladder candidates (`None`: not a ladder slot), and their origin (s): the blend's per-lead
    /// weights read those slots' scores.
    blend_slots: ([Option<usize>; SLOTS], f64),
    /// The interacting-multiple-model filters (CV, CA, coordinated turn; `imm.rs`) run on the same
    /// samples, one per process-noise scale of [`IMM_Q_SCALES`]: the best-scored one's path is a
    /// candidate of the choice ([`Candidates::imm`]; the elastic window uses the first).
    imm: [Imm; IMM_SLOTS],
    /// The CV Kalman filters of [`CV_BANK_RATIOS`], on the same samples (their measurement
    /// variance the first IMM filter's estimate).
    bank: CvBank,
    /// Refits of the ladder so far: turns the rung [`ladder::fit_set`] adds in rotation.
    ladder_turn: usize,
    /// Per rung, the (τ, ν) of its last full selection: a rung fitted while another is preferred
    /// searches only these.
    rung_grid: Vec<Option<SelectedGrid>>,
    /// The newest installed identification (`identify.rs`): the models the forecasts simulate.
    installed: Option<Identified>,
    /// Counts the resets of the history: an identification of an earlier history is not installed.
    epoch: u64,
}

/// Running sums of the engine's own scores (RMSE over `score_horizon_s`, m) of the forecasts in
/// which model, CV and CA existed: the emitted path, the model, CV, CA and still alone (still: 0
/// when a forecast had none, `choice_still: false`), and the per-forecast best of the candidates (an
/// oracle no causal choice of one candidate can beat). Divide by `n` for means (still's sum by
/// `n_still`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChoiceStats {
    /// Forecasts counted.
    pub n: usize,
    /// Sum of the emitted path's RMSE, m.
    pub emitted: f64,
    /// Sums of the model's, CV's, CA's and still's RMSE, m.
    pub candidates: [f64; 4],
    /// Forecasts counted that had a still path.
    pub n_still: usize,
    /// Sum of the per-forecast smallest of the candidates, m.
    pub oracle: f64,
}

impl ChoiceStats {
    fn add(&mut self, sc: &Scored) {
        if let [Some(e), Some(m), Some(v), Some(a), still, _] = sc.rmse {
            self.n += 1;
            self.emitted += e;
            for (s, x) in self.candidates.iter_mut().zip([m, v, a]) {
                *s += x;
            }
            let mut best = m.min(v).min(a);
            if let Some(h) = still {
                self.n_still += 1;
                self.candidates[3] += h;
                best = best.min(h);
            }
            self.oracle += best;
        }
    }
}

impl Forecaster {
    /// A forecaster; `cfg` must be valid (see [`EngineConfig::validate`]).
    pub fn new(cfg: EngineConfig, method: Method) -> Result<Self, super::config::ConfigError> {
        cfg.validate()?;
        Ok(Self::from_valid(cfg, method))
    }

    /// A forecaster for a configuration that [`EngineConfig::validate`] accepted.
    pub(crate) fn from_valid(cfg: EngineConfig, method: Method) -> Self {
        let limits = HistoryLimits {
            max_age_s: cfg.window_max_s + cfg.fallback_fit_s + 1.0,
            max_samples: cfg.max_samples,
            gap_s: cfg.gap_s,
        };
        let rungs = ladder::rungs(cfg.window_min_s, cfg.window_max_s, cfg.window_ladder_ratio);
        Self {
            lib: Library::new(cfg.coupling, cfg.poly_degree),
            window: ElasticWindow::new(
                cfg.window_min_s,
                cfg.window_max_s,
                cfg.window_grow,
                cfg.window_shrink,
            ),
            band: LeadErrors::new(cfg.band_history),
            history: History::new(limits),
            deviations: None,
            scorer: Scorer::new(),
            scores: [None; SLOTS],
            choice_stats: ChoiceStats::default(),
            scored_buf: Vec::new(),
            lead_buf: Vec::new(),
            band_scale: BandScales::default(),
            blend_slots: ([None; SLOTS], 0.0),
            lead: LeadScorer::new(
                rungs.len() + BANK_AFTER_RUNGS + CV_BANK_RATIOS.len() + AFTER_BANK,
                cfg.score_memory_s,
            ),
            bank: CvBank::new(&CV_BANK_RATIOS),
            imm: IMM_Q_SCALES.map(|k| {
                Imm::new(
                    ImmConfig {
                        gap_s: cfg.gap_s,
                        ..ImmConfig::default()
                    }
                    .with_q_scale(k),
                )
            }),
            ladder_turn: 0,
            rung_grid: vec![None; rungs.len()],
            installed: None,
            epoch: 0,
            rungs,
            method,
            cfg,
        }
    }

    /// The configuration in force.
    pub fn config(&self) -> &EngineConfig {
        &self.cfg
    }

    /// Current elastic window length, s.
    pub fn window_length(&self) -> f64 {
        self.window.length()
    }

    /// What the choice between model, CV, CA and still has been worth so far (see [`ChoiceStats`]).
    pub fn choice_stats(&self) -> ChoiceStats {
        self.choice_stats
    }

    /// The recent error scores of model, CV, CA and still (mean squared RMSE, m²), when known.
    pub fn scores(&self) -> [Option<f64>; 4] {
        std::array::from_fn(|i| self.scores[i + 1])
    }

    /// [`outliers::flag`] of `samples`, the newest samples of the history: the deviations are
    /// computed once over the whole history and shared by every window until the history changes.
    fn outlier_flags(&mut self, samples: &[Sample]) -> Vec<bool> {
        let (gate, accel) = (self.cfg.outlier_gate, self.cfg.max_accel_mps2);
        if !outliers::flagging(samples, gate) {
            return vec![false; samples.len()];
        }
        let history = &mut self.history;
        let all = self
            .deviations
            .get_or_insert_with(|| outliers::deviations(history.as_slice(), accel));
        outliers::flag_suffix(samples, all, gate, accel)
    }

    /// The newest samples spanning `w` s (at least `min_samples`, and as many more as outliers
    /// are flagged near that floor), their outlier flags and the span they cover, s.
    fn window_samples(&mut self, w: f64) -> (Vec<Sample>, Vec<bool>, f64) {
        let mut samples = self
            .history
            .window_at_least(w, self.cfg.min_samples)
            .to_vec();
        let mut flags = self.outlier_flags(&samples);
        // near the `min_samples` floor, outliers left out of the fits would take the window below
        // it (at 10 Hz a 1.2 s window holds 12 samples): take as many more from the history
        if samples.len() < self.cfg.min_samples + 4 {
            let flagged = flags.iter().filter(|&&f| f).count();
            if flagged > 0 {
                samples = self
                    .history
                    .window_at_least(w, self.cfg.min_samples + flagged)
                    .to_vec();
                flags = self.outlier_flags(&samples);
            }
        }
        let span = match (samples.first(), samples.last()) {
            (Some(a), Some(b)) => w.max(b.t - a.t),
            _ => w,
        };
        (samples, flags, span)
    }

    /// The constant-velocity and constant-acceleration paths (absolute m, at `t`): least-squares
    /// fits of the kept samples of the longest rung window over which that polynomial is *clean*
    /// — the F test of the fit against one of one degree more, `F = ((RSS_d − RSS_{d+1}) / 3) /
    /// (RSS_{d+1} / (3 (n − d − 2)))` over the three axes, stays at most [`CLEAN_F`] — on that
    /// rung and every shorter one (so a manoeuvre inside a long window cuts it at once). Rung 0
    /// gives the shortest rung's own fallbacks `cv0` / `ca0`, the paths when no longer span is
    /// clean. A rung longer than the history fits all of it. On a steady line or a ballistic arc
    /// the clean span grows to the ladder's longest window and the fits' noise averages out. A CA
    /// fit whose samples are consistent with free fall is replaced by the free-fall fit
    /// ([`motion::free_fall`], `gravity_mps2`); where the line's clean span reaches at least as
    /// far back as the parabola's, the CA path is the CV path. Returns the CV and CA paths, the
    /// line's clean span (s) and whether a parabola was clean over some rung (never with a single
    /// rung: no span is tested).
    fn poly_rungs(
        &mut self,
        cv0: Option<Vec<[f64; 3]>>,
        ca0: Option<Vec<[f64; 3]>>,
        t: &[f64],
    ) -> (Option<Vec<[f64; 3]>>, Option<Vec<[f64; 3]>>, f64, bool) {
        let n_rungs = self.rungs.len();
        let mut out = [cv0, ca0];
        if n_rungs < 2 {
            let [cv, ca] = out;
            return (cv, ca, 0.0, false);
        }
        let longest = self.rungs[n_rungs - 1];
        let (samples, flags, _) = self.window_samples(longest);
        let kept: Vec<Sample> = samples
            .iter()
            .zip(&flags)
            .filter(|(_, &f)| !f)
            .map(|(s, _)| *s)
            .collect();
        let (t_ref, p_ref) = kept.last().map_or((0.0, [0.0; 3]), |s| (s.t, s.p));
        let tl: Vec<f64> = kept.iter().map(|s| s.t - t_ref).collect();
        let pl: Vec<[f64; 3]> = kept
            .iter()
            .map(|s| std::array::from_fn(|i| s.p[i] - p_ref[i]))
            .collect();
        let lead: Vec<f64> = t.iter().map(|x| x - t_ref).collect();
        let ones = vec![1.0; tl.len()];
        // per slot, the start of its longest clean span and the fit there
        let mut clean: [Option<(usize, PolyState)>; 2] = [None, None];
        for (slot, deg) in [(0usize, 1usize), (1, 2)] {
            let mut prev_start = usize::MAX;
            for k in 1..n_rungs {
                let start = motion::recent_start(&tl, self.rungs[k], deg + 2);
                if start == prev_start {
                    break;
                }
                prev_start = start;
                let n = tl.len() - start;
                let w = &ones[start..];
                let Some(st) = motion::poly_fit(&tl[start..], &pl[start..], w, deg)
                    .filter(|s| s.degree == deg && n > deg + 1)
                else {
                    break;
                };
                let Some(hi) = motion::poly_fit(&tl[start..], &pl[start..], w, deg + 1)
                    .filter(|s| s.degree == deg + 1 && n > deg + 2)
                else {
                    break;
                };
                if !(motion::f_one_more(&st, deg + 1, &hi, n) <= CLEAN_F) {
                    break;
                }
                clean[slot] = Some((start, st));
            }
        }
        let g = self.cfg.gravity_mps2;
        for (slot, fit) in clean.iter().enumerate() {
            if let Some((start, st)) = fit {
                let st = match slot {
                    1 => motion::free_fall(&tl[*start..], &pl[*start..], st, g, CLEAN_F)
                        .unwrap_or(*st),
                    _ => *st,
                };
                out[slot] = Some(abs_path(&motion::path(&st, &lead, slot == 1), p_ref));
            }
        }
        // where the line is clean at least as far back as the parabola, the acceleration is
        // not significant there: the CA candidate is the CV fit (a parabola only adds variance)
        if let [Some((cv, _)), Some((ca, _))] = clean {
            if cv <= ca {
                out[1] = out[0].clone();
            }
        }
        let line_span = clean[0].as_ref().map_or(0.0, |(start, _)| -tl[*start]);
        let ca_clean = clean[1].is_some();
        let [cv, ca] = out;
        (cv, ca, line_span, ca_clean)
    }

    /// IMM filter `k`'s mean path at the request's steps, once it has been updated twice (before,
    /// its forecast is not its own: `None`).
    fn imm_path(&self, k: usize, req: &ForecastRequest) -> Option<Vec<[f64; 3]>> {
        self.imm[k].mean_path(req)
    }

    /// The IMM filters this window mode uses: all for the ladder, the first for the elastic window.
    fn imm_used(&self) -> usize {
        match self.cfg.window_mode {
            WindowMode::Ladder => self.imm.len(),
            WindowMode::Elastic => 1,
        }
    }

    /// Forgets the installed models; an identification taken before is dropped when it comes
    /// back ([`Forecaster::install`]).
    fn forget_models(&mut self) {
        self.installed = None;
        self.epoch = self.epoch.wrapping_add(1);
    }

    /// Forgets the ladder's scores.
    fn clear_ladder(&mut self) {
        self.lead.clear();
        self.rung_grid.iter_mut().for_each(|g| *g = None);
    }

    /// The identification of the history as it is now (`identify.rs`), as owned data. The window
    /// ladder (`ladder.rs`): the rungs the history spans that [`ladder::fit_set`] picks this turn
    /// (the best-scored one, the preferred, with the ensemble; the others as single fits, searching
    /// only their last full search's (τ, ν) between full searches). The elastic window: its one
    /// window.
    pub fn identification_job(&mut self) -> Job {
        let mut windows = Vec::new();
        let preferred = match self.cfg.window_mode {
            WindowMode::Elastic => {
                let (samples, flags, _) = self.window_samples(self.window.length());
                let plan = Plan {
                    ensemble: true,
                    grid: None,
                };
                windows.push((0, WindowData::new(&samples, &flags), plan));
                0
            }
            WindowMode::Ladder => {
                let span = match (self.history.iter().next(), self.history.last()) {
                    (Some(a), Some(b)) => b.t - a.t,
                    _ => 0.0,
                };
                let avail = 1 + self.rungs[1..]
                    .iter()
                    .take_while(|&&r| span >= RUNG_SPAN_FRAC * r)
                    .count();
                // the rungs' preference uses only full scores (`LeadScorer::score`)
                let preferred = (0..avail)
                    .filter_map(|k| self.lead.score(k, None).map(|s| (k, s)))
                    .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
                    .map_or(0, |b| b.0);
                let turn = self.ladder_turn;
                let fitted = ladder::fit_set(avail, preferred, turn);
                self.ladder_turn = turn.wrapping_add(1);
                for k in (0..avail).filter(|&k| fitted[k]) {
                    let (samples, flags, _) = self.window_samples(self.rungs[k]);
                    let (samples, flags) = ladder::thin(samples, flags, ladder::MAX_FIT_SAMPLES);
                    let plan = Plan {
                        ensemble: k == preferred,
                        grid: self.rung_grid[k]
                            .filter(|_| k != preferred && !ladder::full_grid_turn(turn, k)),
                    };
                    windows.push((k, WindowData::new(&samples, &flags), plan));
                }
                preferred
            }
        };
        Job {
            epoch: self.epoch,
            preferred,
            cfg: self.cfg.clone(),
            lib: self.lib.clone(),
            method: self.method,
            windows,
        }
    }

    /// Installs what a job of [`Forecaster::identification_job`] found: the forecasts from now on
    /// simulate its models. A job taken before the history was reset (a gap, a reset) is
    /// dropped.
    pub fn install(&mut self, id: Identified) {
        if id.epoch != self.epoch {
            return;
        }
        if self.cfg.window_mode == WindowMode::Ladder {
            for f in id.fits.iter().filter(|f| f.full_grid) {
                self.rung_grid[f.rung] = f.fit.selected;
            }
        }
        self.installed = Some(id);
    }

    /// The window ladder's candidates: the fallbacks of the shortest rung's window, the model of
    /// every rung of the installed identification simulated from the newest samples, every rung's
    /// model path, the fallbacks, the IMM filters' paths `imm`, the CV bank's paths and the jerk
    /// fit's path registered with the per-sample scorer; the installed preferred rung (or, without
    /// a model, the best-scored rung with one) gives the model, the best-scored IMM path is
    /// [`Candidates::imm`], the best-scored bank filter replaces the least-squares
    /// [`Candidates::cv`] where it scores better and the line is not clean, and the jerk fit
    /// replaces the parabola of [`Candidates::ca`] where no parabola is clean and it scores below
    /// [`JERK_MARGIN`] × the parabola's score. Returns them, the
    /// window span (s) and the choice's per-sample scores (slots of [`SLOTS`]; the model's is
    /// `None` before it has one).
    fn ladder_candidates(
        &mut self,
        req: &ForecastRequest,
        imm: [Option<Vec<[f64; 3]>>; IMM_SLOTS],
    ) -> (Candidates, f64, [Option<f64>; SLOTS]) {
        let n_rungs = self.rungs.len();
        // the choice uses the partial scores of the first forecast's slots
        let min_lead = self.cfg.partial_score_min_s;
        let partial = (min_lead > 0.0).then_some(min_lead);
        let n_bank = self.bank.len();
        let all: Vec<Option<f64>> = (0..n_rungs + BANK_AFTER_RUNGS + n_bank + AFTER_BANK)
            .map(|k| self.lead.score(k, partial))
            .collect();
        let score = |k: usize| all[k];
        let by_score = |a: &(usize, f64), b: &(usize, f64)| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0));
        // the fallbacks of the shortest rung (it fits the newest samples densely)
        let (samples, flags, w0) = self.window_samples(self.rungs[0]);
        let (samples, flags) = ladder::thin(samples, flags, ladder::MAX_FIT_SAMPLES);
        let wd0 = WindowData::new(&samples, &flags);
        let base = fallback_candidates(&wd0, &self.cfg, req);
        // every installed rung's model, from the newest samples: (rung, its model, its window's
        // kept samples and outliers, its span)
        let installed = self.installed.take();
        let mut fits: Vec<(usize, RungModel, (usize, usize), f64)> = Vec::new();
        for f in installed.iter().flat_map(|id| &id.fits) {
            let k = f.rung;
            if k == 0 {
                let m = RungModel::of(&f.fit, &wd0, &self.cfg, &self.lib, req);
                fits.push((k, m, (base.window_samples, base.outliers), w0));
            } else {
                let (samples, flags, w) = self.window_samples(self.rungs[k]);
                let (samples, flags) = ladder::thin(samples, flags, ladder::MAX_FIT_SAMPLES);
                let wd = WindowData::new(&samples, &flags);
                let m = RungModel::of(&f.fit, &wd, &self.cfg, &self.lib, req);
                fits.push((k, m, (wd.kept.len(), wd.n_outliers), w));
            }
        }
        let preferred = installed.as_ref().map_or(0, |id| id.preferred);
        self.installed = installed;
        let has_model = |k: usize| fits.iter().any(|f| f.0 == k && f.1.model.is_some());
        let chosen = if has_model(preferred) {
            preferred
        } else {
            fits.iter()
                .filter(|f| f.1.model.is_some())
                .map(|f| (f.0, score(f.0).unwrap_or(f64::INFINITY)))
                .min_by(by_score)
                .map_or(preferred, |b| b.0)
        };
        let origin = self.history.last().map_or(0.0, |s| s.t);
        // the CV and CA fits over their longest clean span (they replace the shortest rung's)
        let mut c = base;
        let (mut cv, mut ca, line_span, ca_clean) = self.poly_rungs(c.cv.take(), c.ca.take(), &c.t);
        let mut jerk = jerk_path(&wd0, &c.t, self.cfg.score_horizon_s);
        let mut bank: Vec<Option<Vec<[f64; 3]>>> =
            (0..n_bank).map(|k| self.bank.mean_path(k, &c.t)).collect();
        {
            let mut paths: Vec<Option<&[[f64; 3]]>> = vec![None; n_rungs];
            for (k, m, _, _) in &fits {
                paths[*k] = m.model.as_ref().map(|m| m.median.as_slice());
            }
            paths.push(cv.as_deref());
            paths.push(ca.as_deref());
            paths.push(c.still.as_deref());
            paths.extend(imm.iter().map(|p| p.as_deref()));
            paths.extend(bank.iter().map(|p| p.as_deref()));
            paths.push(jerk.as_deref());
            self.lead
                .add(origin, &c.t, &paths, self.cfg.score_horizon_s);
        }
        // the best-scored IMM filter (the first while none has a score)
        let imm_k = (0..IMM_SLOTS)
            .filter_map(|k| score(n_rungs + 3 + k).map(|s| (k, s)))
            .min_by(by_score)
            .map_or(0, |b| b.0);
        // the best-scored filter of the CV bank is the CV candidate where it scores better than the
        // least-squares line (not on a clean line: that line's fit is the forecast)
        let mut s_cv = score(n_rungs);
        let mut slot_cv = n_rungs;
        if line_span < CLEAN_LINE_S {
            let b0 = n_rungs + BANK_AFTER_RUNGS;
            let best = (0..n_bank)
                .filter(|&k| bank[k].is_some())
                .filter_map(|k| score(b0 + k).map(|s| (k, s)))
                .min_by(by_score);
            if let Some((k, sb)) = best.filter(|b| s_cv.is_none_or(|s| b.1 < s)) {
                (cv, s_cv) = (bank[k].take(), Some(sb));
                slot_cv = b0 + k;
            }
        }
        // the jerk fit is the CA candidate where no parabola is clean over a rung and it scores
        // clearly better
        let mut s_ca = score(n_rungs + 1);
        let mut slot_ca = n_rungs + 1;
        let s_jerk = score(n_rungs + BANK_AFTER_RUNGS + n_bank);
        if let (false, Some(sj), true) = (ca_clean, s_jerk, jerk.is_some()) {
            if s_ca.is_none_or(|s| sj < JERK_MARGIN * s) {
                (ca, s_ca) = (jerk.take(), Some(sj));
                slot_ca = n_rungs + BANK_AFTER_RUNGS + n_bank;
            }
        }
        let slots = [chosen, slot_cv, slot_ca, n_rungs + 2, n_rungs + 3 + imm_k];
        self.blend_slots = (
            std::array::from_fn(|i| i.checked_sub(1).map(|i| slots[i])),
            origin,
        );
        let scores = [
            None,
            score(chosen),
            s_cv,
            s_ca,
            score(n_rungs + 2),
            score(n_rungs + 3 + imm_k),
        ];
        // the chosen rung's model and window (nothing installed yet: the fallbacks alone)
        let w = match fits.iter().position(|f| f.0 == chosen) {
            Some(i) => {
                let (_, m, (n, outliers), w) = fits.swap_remove(i);
                m.into_candidates(&mut c);
                (c.window_samples, c.outliers) = (n, outliers);
                w
            }
            None => w0,
        };
        (c.cv, c.ca, c.line_span_s) = (cv, ca, line_span);
        c.imm = imm.into_iter().nth(imm_k).flatten();
        (c, w, scores)
    }

    /// The scores `choice` uses: the recent scored errors once the model has one; before that the
    /// partial scores of the pending forecasts (`partial_score_min_s`), and before those (with
    /// `hindcast_prior`) the squared hindcast errors of this window for model, CV and CA (one
    /// scale for all: the scored errors of CV / CA, if any, are over a different lead), and none
    /// for still.
    ///
    /// A model without a finite hindcast stays *unknown* (no score: the model that passed its own
    /// guards is used, as without the prior). The hindcast model is another fit, on the part of the
    /// window before the split, and its failing the growth guard says little about the full fit:
    /// scoring it worst instead raised wsindy's ADE@1 on UAV_takeoff from 0.083 to 0.094 m and on
    /// UAV_takeoff_circle_cut from 0.219 to 0.226 m (horizon protocol).
    fn effective_scores(&self, c: &Candidates) -> [Option<f64>; SLOTS] {
        if self.scores[1].is_some() {
            return self.scores;
        }
        if self.cfg.partial_score_min_s > 0.0 {
            let part = self.scorer.partial(self.cfg.partial_score_min_s);
            if part[1].is_some() {
                return part;
            }
        }
        if !self.cfg.hindcast_prior {
            return self.scores;
        }
        match c.hindcast {
            Some(h) => {
                let f = |x: f64| x.is_finite().then_some(x * x);
                // still waits for real scores: over a window's short tail a slow object hindcasts
                // like a still one (on the thesis' noisy projectile still won a cycle and stopped it)
                [None, f(h[0]), f(h[1]), f(h[2]), None, None]
            }
            None => self.scores,
        }
    }

    /// Inverse-score weighted average of the scored candidate paths (model, CV, CA, still, IMM;
    /// the fallbacks alone when there is no model, nothing when the model has no score), leaving
    /// out those more than [`BLEND_PRUNE`] times worse than the best; the members' spread is
    /// carried along with the shift of the path. Still, the one candidate that does not move, only
    /// pulls a blend towards the present position. With the ladder, each step is weighted by the
    /// parts' scores at its lead where every part has them ([`Forecaster::bucket_weights`],
    /// `ladder::weights_at`; the same pruning at each step): a candidate that forecasts the next
    /// tenths of a second best and the next second worse leads the path's start, not its end.
    /// Chosen on the tuning sets: `scripts/split.json`'s 0.5292 → 0.5249, the simulator tuning
    /// recordings 0.804 → 0.799; holding the longest leads' weights past `score_horizon_s` gave
    /// ADE@2 0.4 % lower there than the whole-lead weights.
    ///
    /// Returns the blended candidates with their whole-lead weights (summing to 1), or `None` when
    /// the path is the pick alone.
    fn blend(
        &self,
        c: &Candidates,
        scores: &[Option<f64>; SLOTS],
        score_n: usize,
        f: &mut Forecast,
    ) -> Option<Vec<(Pick, f64)>> {
        let wt = |s: f64| 1.0 / s.max(1e-12);
        let mut parts: Vec<(&Vec<[f64; 3]>, f64, Pick)> = Vec::with_capacity(4);
        match (c.model.as_ref(), scores[1]) {
            (Some(m), Some(sm)) => parts.push((&m.median, wt(sm), Pick::Model)),
            // a model without a score is used alone (see `choose`)
            (Some(_), None) => return None,
            // no model: the fallbacks are blended among themselves
            (None, _) => {}
        }
        for (path, sc, pick) in fallbacks(c, scores) {
            if let (Some(p), Some(sc)) = (path, sc) {
                parts.push((p, wt(sc), pick));
            }
        }
        // candidates far behind the best one get no weight
        let best = parts.iter().map(|p| p.1).fold(0.0, f64::max);
        parts.retain(|p| p.1 * BLEND_PRUNE >= best);
        let total: f64 = parts.iter().map(|p| p.1).sum();
        if parts.len() < 2 || !(total > 0.0 && total.is_finite()) {
            return None;
        }
        let by_bucket = self.bucket_weights(c, &parts, score_n);
        let (origin, lead_s) = (self.blend_slots.1, self.cfg.score_horizon_s);
        let mut w = Vec::with_capacity(parts.len());
        for k in 0..f.len() {
            let lead = c.t.get(k).map_or(f64::INFINITY, |t| t - origin);
            // the parts' weights at this lead (those far behind the best left out), else overall
            let at = by_bucket
                .as_ref()
                .filter(|b| ladder::weights_at(b, lead, lead_s, &mut w))
                .map(|_| {
                    let best = w.iter().copied().fold(0.0, f64::max);
                    w.iter_mut()
                        .filter(|x| **x * BLEND_PRUNE < best)
                        .for_each(|x| *x = 0.0);
                    w.iter().sum::<f64>()
                })
                .filter(|sum| *sum > 0.0 && sum.is_finite());
            let b: [f64; 3] = match at {
                Some(sum) => std::array::from_fn(|i| {
                    parts
                        .iter()
                        .zip(&w)
                        .map(|((p, _, _), w)| p[k][i] * w)
                        .sum::<f64>()
                        / sum
                }),
                None => std::array::from_fn(|i| {
                    parts.iter().map(|(p, w, _)| p[k][i] * w).sum::<f64>() / total
                }),
            };
            for i in 0..3 {
                f.mean[k][i] += b[i] - f.median[k][i];
            }
            f.median[k] = b;
        }
        Some(parts.iter().map(|&(_, w, p)| (p, w / total)).collect())
    }

    /// Per lead bucket of the ladder's scorer, the blend parts' weights (summing to 1) from their
    /// scores over that bucket's leads, priced as the whole-lead ones (`without_sample_noise`,
    /// `priced_model_score` over the first `score_n` steps); `None` for a bucket where a part has
    /// no such score, and for all without the ladder.
    fn bucket_weights(
        &self,
        c: &Candidates,
        parts: &[(&Vec<[f64; 3]>, f64, Pick)],
        score_n: usize,
    ) -> Option<Vec<Option<Vec<f64>>>> {
        let (slots, _) = self.blend_slots;
        slots[1]?;
        let partial = (self.cfg.partial_score_min_s > 0.0).then_some(self.cfg.partial_score_min_s);
        Some(
            (0..ladder::LEAD_BUCKETS)
                .map(|b| {
                    let mut sc = [None; SLOTS];
                    for (s, slot) in sc.iter_mut().zip(slots) {
                        *s = slot.and_then(|k| self.lead.score_bucket(k, b, partial));
                    }
                    let sc = priced_model_score(without_sample_noise(sc, c.noise), c, score_n);
                    let w: Option<Vec<f64>> = parts
                        .iter()
                        .map(|p| Some(1.0 / sc[p.2.slot()?]?.max(1e-12)))
                        .collect();
                    let w = w.filter(|w| w.iter().all(|x| x.is_finite() && *x > 0.0))?;
                    let sum: f64 = w.iter().sum();
                    Some(w.iter().map(|x| x / sum).collect())
                })
                .collect(),
        )
    }

    /// The candidate the path comes from: the best-scored one (ties: the model, then the earlier
    /// fallback); `score_n` is the number of scored lead steps.
    fn choose(&self, c: &Candidates, scores: &[Option<f64>; SLOTS], score_n: usize) -> Pick {
        // the best-scored fallback (ties: the earlier; a NaN score counts as none)
        let mut best_fallback: Option<(f64, Pick)> = None;
        for (path, sc, pick) in fallbacks(c, scores) {
            if let (Some(_), Some(s)) = (path, sc.filter(|s| !s.is_nan())) {
                if best_fallback.is_none_or(|b| s < b.0) {
                    best_fallback = Some((s, pick));
                }
            }
        }
        if c.model.is_none() {
            return best_fallback.map_or_else(|| default_fallback(c), |b| b.1);
        }
        if self.cfg.choice == Choice::ModelOnly {
            return Pick::Model;
        }
        // nothing scored yet: the IMM filter, unless the model's members agree within the noise
        let m = c.model.as_ref();
        if scores[1].is_none()
            && best_fallback.is_none()
            && c.imm.is_some()
            && m.is_some_and(|m| !settled(m, c.noise, score_n))
        {
            return Pick::Imm;
        }
        // a model without a score is used (ties go to the model)
        match (scores[1], best_fallback) {
            (Some(ms), Some((s, pick))) if s < ms => pick,
            _ => Pick::Model,
        }
    }
}

impl Predictor for Forecaster {
    fn name(&self) -> &'static str {
        self.method.name()
    }

    fn push(&mut self, s: Sample) -> PushOutcome {
        let used = self.imm_used();
        if let Some((first, rest)) = self.imm[..used].split_first_mut() {
            let _ = first.push(s);
            for imm in rest {
                let _ = imm.push_sharing_noise(s, first);
            }
        }
        self.deviations = None;
        let out = self.history.push(s);
        match out {
            PushOutcome::Rejected(_) => return out,
            PushOutcome::AcceptedAfterGap => {
                self.scorer.clear();
                self.clear_ladder();
                self.window.reset();
                self.forget_models();
            }
            PushOutcome::Accepted => {}
        }
        self.lead.observe(s);
        if self.cfg.window_mode == WindowMode::Ladder {
            // the bank's candidates are the ladder's
            let r = self.imm[0].measurement_variance();
            self.bank.push(&s, out == PushOutcome::AcceptedAfterGap, r);
        }

        self.scored_buf.clear();
        self.lead_buf.clear();
        self.scorer
            .observe(s, &mut self.scored_buf, &mut self.lead_buf);
        let f = self.cfg.choice_forget;
        for sc in &self.scored_buf {
            self.choice_stats.add(sc);
            if let Some(r) = sc.rmse[1].or(sc.rmse[0]) {
                self.window.update(r);
            }
            for slot in 1..SLOTS {
                if let Some(r) = sc.rmse[slot] {
                    let v = r * r;
                    self.scores[slot] = Some(match self.scores[slot] {
                        Some(old) => f * old + (1.0 - f) * v,
                        None => v,
                    });
                }
            }
        }
        for &(k, e, b, d) in &self.lead_buf {
            self.band
                .push(k, if self.cfg.band_normalized { e / d } else { e });
            if b.is_finite() && self.cfg.band_adapt > 0.0 {
                self.band_scale.update(k, e > b, self.cfg.band_adapt);
            }
        }
        out
    }

    fn forecast(&mut self, req: &ForecastRequest) -> Forecast {
        let job = self.identification_job();
        Forecaster::install(self, job.run());
        self.forecast_installed(req)
    }

    fn identification(&mut self) -> Option<Job> {
        Some(self.identification_job())
    }

    fn install(&mut self, id: Identified) {
        Forecaster::install(self, id)
    }

    fn forecast_installed(&mut self, req: &ForecastRequest) -> Forecast {
        if self.installed.is_none() {
            // a new track: its first forecast identifies (its hindcast chooses the fallback)
            let job = self.identification_job();
            Forecaster::install(self, job.run());
        }
        let (c, w, lead_scores) = match self.cfg.window_mode {
            WindowMode::Elastic => {
                self.blend_slots = ([None; SLOTS], 0.0);
                let (samples, flags, w) = self.window_samples(self.window.length());
                let wd = WindowData::new(&samples, &flags);
                let mut c = fallback_candidates(&wd, &self.cfg, req);
                if let Some(fit) = self.installed.as_ref().and_then(|id| id.fit(0)) {
                    RungModel::of(fit, &wd, &self.cfg, &self.lib, req).into_candidates(&mut c);
                }
                (
                    Candidates {
                        imm: self.imm_path(0, req),
                        ..c
                    },
                    w,
                    None,
                )
            }
            WindowMode::Ladder => {
                let imm = std::array::from_fn(|k| self.imm_path(k, req));
                let (c, w, sc) = self.ladder_candidates(req, imm);
                (c, w, Some(sc))
            }
        };
        let n = c.t.len();
        let score_n =
            ((self.cfg.score_horizon_s / req.dt_s - 1e-9).ceil() as usize).clamp(1, n.max(1));
        // the choice's scores, once for the pick and the blend
        let settled_model = c.model.as_ref().map(|m| settled(m, c.noise, score_n));
        let scores = choice_scores(lead_scores, settled_model, || self.effective_scores(&c));
        let scores = priced_model_score(without_sample_noise(scores, c.noise), &c, score_n);
        let line = self.cfg.choice != Choice::ModelOnly && clean_line(&c);
        let pick = if line {
            Pick::Cv
        } else {
            self.choose(&c, &scores, score_n)
        };
        self.band.prepare(req.dt_s, n);
        let scale = self.cfg.band_normalized.then(|| difficulty(&c));
        let mut f = assemble(&c, pick, w, Some(&self.band), scale.as_deref());
        let weights = match self.cfg.choice {
            Choice::Blend if !line => self.blend(&c, &scores, score_n, &mut f),
            _ => None,
        };
        f.hypotheses = hypotheses(&c, weights.unwrap_or_else(|| vec![(pick, 1.0)]));
        for k in 0..f.len() {
            let scale = self.band_scale.scale(k);
            f.band90[k] = (f.band90[k] * scale).max(f.band50[k]);
        }
        f.cov = calibrated_cov(&mut f.band90);
        if n > 0 && c.window_samples > 0 {
            let model = c.model.as_ref().map(|m| m.median.clone());
            self.scorer.add(
                c.t.clone(),
                [
                    Some(f.median.clone()),
                    model,
                    c.cv.clone(),
                    c.ca.clone(),
                    c.still.clone(),
                    c.imm.clone(),
                ],
                score_n,
                f.band90.clone(),
                scale.unwrap_or_default(),
            );
        }
        f
    }

    fn reset(&mut self) {
        self.history.clear();
        self.deviations = None;
        self.scorer.clear();
        self.clear_ladder();
        self.window.reset();
        self.forget_models();
        self.imm.iter_mut().for_each(|imm| imm.reset());
        self.bank.reset();
    }

    fn stats(&self) -> HistoryStats {
        self.history.stats()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_lose_the_samples_noise_and_stay_positive() {
        let s = [
            None,
            Some(0.0004),
            Some(0.0010),
            None,
            Some(0.00029),
            Some(1.0),
        ];
        let out = without_sample_noise(s, 0.01);
        let nv = 3.0 * 0.01 * 0.01;
        assert_eq!(out[0], None);
        assert_eq!(out[3], None);
        assert!((out[1].unwrap() - (0.0004 - nv)).abs() < 1e-15);
        assert!((out[2].unwrap() - (0.0010 - nv)).abs() < 1e-15);
        // below the noise: floored, not zero or negative, and still in the same order
        assert!((out[4].unwrap() - NOISE_FLOOR_FRAC * 0.00029).abs() < 1e-15);
        assert!(out[4] < out[1]);
        // the weights of the candidates now differ as their own errors do
        assert!(out[1].unwrap() / out[2].unwrap() < s[1].unwrap() / s[2].unwrap());
        // no noise estimate: unchanged
        assert_eq!(without_sample_noise(s, f64::NAN), s);
        assert_eq!(without_sample_noise(s, 0.0), s);
    }

    /// Samples at 50 Hz over `dur` s of `f(t)` plus deterministic ±`noise` m on every axis.
    fn feed(fc: &mut Forecaster, dur: f64, noise: f64, f: impl Fn(f64) -> [f64; 3]) {
        let n = (dur * 50.0) as usize;
        for k in 0..=n {
            let t = k as f64 / 50.0;
            let p = f(t);
            let e = |a: usize| noise * if (k * 7 + a * 3) % 5 < 2 { 1.0 } else { -0.67 };
            fc.push(Sample::new(t, std::array::from_fn(|a| p[a] + e(a))));
        }
    }

    /// A default ladder forecaster, a 1 s request at 0.1 s steps, its number of rungs and the
    /// partial-score lead its choice uses.
    fn ladder_fixture() -> (Forecaster, ForecastRequest, usize, Option<f64>) {
        let fc = Forecaster::new(EngineConfig::default(), Method::Weak).unwrap();
        let req = ForecastRequest {
            horizon_s: 1.0,
            dt_s: 0.1,
        };
        let (n, partial) = (fc.rungs.len(), Some(fc.cfg.partial_score_min_s));
        (fc, req, n, partial)
    }

    /// Sample `k` (50 Hz) of a slalom along x with about 5 mm of noise per axis.
    fn slalom_sample(k: usize) -> Sample {
        let t = k as f64 / 50.0;
        let p = [t, 0.5 * (1.5 * t).sin(), 1.0];
        let e = |a: usize| 0.005 * if (k * 7 + a * 3) % 5 < 2 { 1.0 } else { -0.67 };
        Sample::new(t, std::array::from_fn(|a| p[a] + e(a)))
    }

    #[test]
    fn the_cv_candidate_is_the_best_scored_bank_filter_where_it_beats_the_line_fit() {
        // a slalom: no line is clean for long, and the filters' short memories follow it
        let (mut fc, req, n, partial) = ladder_fixture();
        let (mut from_bank, mut checked) = (0, 0);
        for k in 0..500 {
            fc.push(slalom_sample(k));
            if k % 5 != 0 || k == 0 {
                continue;
            }
            if k % 50 == 5 {
                let job = fc.identification_job();
                Forecaster::install(&mut fc, job.run());
            }
            let imm = std::array::from_fn(|k| fc.imm_path(k, &req));
            let (c, _, sc) = fc.ladder_candidates(&req, imm);
            let bank: Vec<_> = (0..fc.bank.len())
                .map(|j| fc.bank.mean_path(j, &c.t))
                .collect();
            let ls = fc.lead.score(n, partial);
            let best = (0..bank.len())
                .filter(|&j| bank[j].is_some())
                .filter_map(|j| {
                    fc.lead
                        .score(n + BANK_AFTER_RUNGS + j, partial)
                        .map(|s| (j, s))
                })
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if c.line_span_s >= CLEAN_LINE_S {
                assert_eq!(sc[2], ls);
                continue;
            }
            checked += 1;
            match best.filter(|b| ls.is_none_or(|s| b.1 < s)) {
                Some((j, s)) => {
                    assert_eq!(sc[2], Some(s));
                    assert_eq!(c.cv, bank[j], "the CV path is that filter's");
                    from_bank += 1;
                }
                None => assert_eq!(sc[2], ls),
            }
        }
        assert!(checked > 50, "{checked}");
        assert!(from_bank > 0, "{from_bank} of {checked}");
    }

    #[test]
    fn the_blend_weighs_each_lead_by_the_scores_at_that_lead() {
        // the slalom: the candidates' errors grow differently with lead
        let (mut fc, req, _, partial) = ladder_fixture();
        let mut checked = 0;
        for k in 0..400 {
            fc.push(slalom_sample(k));
            if k % 5 != 0 || k == 0 {
                continue;
            }
            let imm = std::array::from_fn(|k| fc.imm_path(k, &req));
            let (c, _, _) = fc.ladder_candidates(&req, imm);
            let (Some(cv), Some(ca)) = (c.cv.as_ref(), c.ca.as_ref()) else {
                continue;
            };
            let parts = [(cv, 1.0, Pick::Cv), (ca, 1.0, Pick::Ca)];
            let score_n = (fc.cfg.score_horizon_s / req.dt_s - 1e-9).ceil() as usize;
            let by_bucket = fc
                .bucket_weights(&c, &parts, score_n)
                .expect("the ladder's slots");
            assert_eq!(by_bucket.len(), ladder::LEAD_BUCKETS);
            let (slots, _) = fc.blend_slots;
            for (b, w) in by_bucket.iter().enumerate() {
                let s = |i: usize| fc.lead.score_bucket(slots[i].unwrap(), b, partial);
                match (w, s(2), s(3)) {
                    (Some(w), Some(s_cv), Some(s_ca)) => {
                        assert!((w[0] + w[1] - 1.0).abs() < 1e-12);
                        // inverse scores, less the noise: the better-scored part weighs more
                        assert_eq!(w[0] > w[1], s_cv < s_ca, "bucket {b}: {w:?} {s_cv} {s_ca}");
                        checked += 1;
                    }
                    (None, s_cv, s_ca) => assert!(s_cv.is_none() || s_ca.is_none()),
                    (Some(_), _, _) => panic!("weights without both scores in bucket {b}"),
                }
            }
        }
        assert!(checked > 100, "{checked}");
    }

    /// Runs the ladder's candidates every 0.1 s over `dur` s of `f` at 100 Hz plus `noise(k, axis)`
    /// and counts the forecasts whose CA candidate is the jerk fit, checking each time that the CA
    /// score is the CA fit's, or the jerk fit's below `JERK_MARGIN` × it with the jerk fit's path.
    fn jerk_picks(
        dur: f64,
        f: impl Fn(f64) -> [f64; 3],
        noise: impl Fn(usize, usize) -> f64,
    ) -> (usize, usize) {
        let (mut fc, req, n, partial) = ladder_fixture();
        let slot = n + BANK_AFTER_RUNGS + fc.bank.len();
        let (mut picks, mut checked) = (0, 0);
        for k in 0..(dur * 100.0) as usize {
            let t = k as f64 / 100.0;
            let p = f(t);
            fc.push(Sample::new(t, std::array::from_fn(|a| p[a] + noise(k, a))));
            if k % 10 != 0 || k == 0 {
                continue;
            }
            if k % 100 == 10 {
                let job = fc.identification_job();
                Forecaster::install(&mut fc, job.run());
            }
            let (samples, flags, _) = fc.window_samples(fc.rungs[0]);
            let (samples, flags) = ladder::thin(samples, flags, ladder::MAX_FIT_SAMPLES);
            let wd0 = WindowData::new(&samples, &flags);
            let imm = std::array::from_fn(|k| fc.imm_path(k, &req));
            let (c, _, sc) = fc.ladder_candidates(&req, imm);
            let base = fc.lead.score(n + 1, partial);
            checked += 1;
            if sc[3] == base {
                continue;
            }
            let s = fc.lead.score(slot, partial);
            assert_eq!(
                sc[3], s,
                "a CA score other than the CA fit's is the jerk fit's"
            );
            let b = base.unwrap_or(f64::INFINITY);
            assert!(s.unwrap() < JERK_MARGIN * b, "{s:?} vs {b}");
            let jerk = jerk_path(&wd0, &c.t, fc.cfg.score_horizon_s);
            assert_eq!(c.ca, jerk, "the CA path is the jerk fit's");
            let (_, _, _, ca_clean) = fc.poly_rungs(None, None, &c.t);
            assert!(!ca_clean, "the jerk fit only where no parabola is clean");
            picks += 1;
        }
        (picks, checked)
    }

    #[test]
    fn the_jerk_fit_gives_no_path_that_overflows() {
        // four samples 2.9e-103 s apart, zig-zagging by 1 m: the fit's state is finite (jerk about
        // 1.5e308 m/s³), its path 2 s ahead is not
        let samples: Vec<Sample> = (0..4)
            .map(|k| Sample::new(k as f64 * 2.9e-103, [(k % 2) as f64, 0.0, 0.0]))
            .collect();
        let flags = vec![false; samples.len()];
        let wd = WindowData::new(&samples, &flags);
        let t: Vec<f64> = (1..=20).map(|k| wd.t_ref + 0.1 * k as f64).collect();
        assert_eq!(jerk_path(&wd, &t, 1.0), None);
        // an ordinary cubic gives its path
        let samples: Vec<Sample> = (0..4)
            .map(|k| Sample::new(k as f64 * 0.01, [(k * k * k) as f64 * 1e-3, 0.0, 0.0]))
            .collect();
        let wd = WindowData::new(&samples, &flags);
        let t: Vec<f64> = (1..=10).map(|k| wd.t_ref + 0.1 * k as f64).collect();
        assert!(jerk_path(&wd, &t, 1.0).is_some());
    }

    #[test]
    fn the_jerk_fit_is_the_ca_candidate_on_smooth_motion_whose_acceleration_keeps_changing() {
        // noise-free, the acceleration turning at 2 rad/s: a parabola lags, the cubic follows
        let swirl = |t: f64| [3.0 * (2.0 * t).sin(), 0.5 * t * t, 2.0 * (1.3 * t).cos()];
        let (picks, checked) = jerk_picks(8.0, swirl, |_, _| 0.0);
        assert!(checked > 70, "{checked}");
        assert!(picks > checked / 2, "{picks} of {checked}");
        // 1 cm noise on a ballistic arc: the parabola is clean, or the jerk fit scores worse
        let arc = |t: f64| [2.0 * t, 1.0 * t, 10.0 + 8.0 * t - 4.905 * t * t];
        let noise = |k: usize, a: usize| 0.01 * if (k * 7 + a * 3) % 5 < 2 { 1.0 } else { -0.67 };
        let (picks, checked) = jerk_picks(3.0, arc, noise);
        assert!(checked > 25, "{checked}");
        assert_eq!(picks, 0, "of {checked}");
    }

    #[test]
    fn the_imm_path_is_a_candidate_and_follows_a_turn() {
        let circle = |t: f64| [3.0 * (0.8 * t).cos(), 3.0 * (0.8 * t).sin(), 1.0];
        let mut fc = Forecaster::new(EngineConfig::default(), Method::Weak).unwrap();
        let req = ForecastRequest {
            horizon_s: 1.0,
            dt_s: 0.1,
        };
        // before two updates the filter's forecast is not its own
        fc.push(Sample::new(0.0, circle(0.0)));
        assert!((0..2).all(|k| fc.imm_path(k, &req).is_none()));
        feed(&mut fc, 6.0, 0.005, circle);
        let imm = fc.imm_path(0, &req).expect("an IMM path after 6 s");
        let miss = |p: [f64; 3]| {
            let q = circle(7.0);
            (0..3).map(|a| (p[a] - q[a]).powi(2)).sum::<f64>().sqrt()
        };
        // the coordinated-turn mode bends with the circle: 1 s ahead within 10 cm (a straight line
        // misses by more than 1 m)
        assert!(miss(imm[9]) < 0.1, "{}", miss(imm[9]));
        // and the forecast offers it as a hypothesis once it has been scored
        let mut seen = false;
        for k in 1..=20 {
            fc.push(Sample::new(
                6.0 + 0.02 * k as f64,
                circle(6.0 + 0.02 * k as f64),
            ));
            let f = fc.forecast(&req);
            seen |= f.hypotheses.iter().any(|h| h.kind == HypothesisKind::Imm);
        }
        assert!(seen);
    }

    #[test]
    fn an_installed_model_forecasts_from_later_samples_and_a_job_from_before_a_reset_is_dropped() {
        let circle = |t: f64| [3.0 * (0.8 * t).cos(), 3.0 * (0.8 * t).sin(), 1.0];
        let req = ForecastRequest {
            horizon_s: 1.0,
            dt_s: 0.1,
        };
        // one 4 s rung: a window that identifies the circle
        let cfg = EngineConfig {
            window_min_s: 4.0,
            window_max_s: 4.0,
            ..EngineConfig::default()
        };
        let mut fc = Forecaster::new(cfg, Method::Weak).unwrap();
        feed(&mut fc, 6.0, 0.005, circle);
        let job = fc.identification_job();
        assert!(!job.is_empty());
        fc.install(job.run());
        // 0.3 s of samples after the identification: the installed circle is re-anchored on them
        for k in 1..=15 {
            let t = 6.0 + 0.02 * k as f64;
            fc.push(Sample::new(t, circle(t)));
        }
        let (c, _, _) = fc.ladder_candidates(&req, std::array::from_fn(|_| None));
        let m = c.model.as_ref().expect("the installed model is simulated");
        let miss = |k: usize| {
            let q = circle(6.3 + 0.1 * (k + 1) as f64);
            (0..3)
                .map(|a| (m.median[k][a] - q[a]).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        // from the newest sample (6.3 s), not from the identification's (6.0 s)
        assert!(miss(0) < 0.02 && miss(9) < 0.05, "{} {}", miss(0), miss(9));
        // a job taken before a reset is not installed
        let stale = fc.identification_job();
        fc.reset();
        fc.push(Sample::new(0.0, [0.0; 3]));
        fc.install(stale.run());
        assert!(fc.installed.is_none());
    }

    #[test]
    fn the_blend_leaves_out_candidates_far_behind_the_best() {
        let cfg = EngineConfig::default();
        let fc = Forecaster::new(cfg.clone(), Method::Weak).unwrap();
        let s: Vec<Sample> = (0..50)
            .map(|k| Sample::new(k as f64 * 0.02, [k as f64 * 0.02, 0.0, 0.0]))
            .collect();
        let req = ForecastRequest {
            horizon_s: 1.0,
            dt_s: 0.1,
        };
        let mut c = candidates_flagged(&s, &[false; 50], &cfg, &fc.lib, Method::Weak, &req, false);
        assert!(c.model.is_none() && c.cv.is_some() && c.ca.is_some());
        c.imm = c.cv.clone();
        let mut f = assemble(&c, Pick::Cv, 1.0, None, None);
        // MSE: CV 1, CA 9.9 (within BLEND_PRUNE = 10 times), IMM 10.1 (beyond), still none
        let scores = [None, None, Some(1.0), Some(9.9), None, Some(10.1)];
        let w = fc
            .blend(&c, &scores, 10, &mut f)
            .expect("two candidates left");
        let picks: Vec<Pick> = w.iter().map(|x| x.0).collect();
        assert_eq!(picks, [Pick::Cv, Pick::Ca]);
        assert!((w[0].1 - 9.9 / 10.9).abs() < 1e-12, "{w:?}");
        // one candidate left: the pick alone
        let scores = [None, None, Some(1.0), Some(10.5), None, Some(20.0)];
        assert!(fc.blend(&c, &scores, 10, &mut f).is_none());
    }

    #[test]
    fn polynomial_candidates_fit_the_longest_clean_span_and_a_turn_cuts_it() {
        let cfg = EngineConfig::default();
        let line = |t: f64| [1.0 + 2.0 * t, -0.5 * t, 3.0];
        let mut fc = Forecaster::new(cfg.clone(), Method::Weak).unwrap();
        feed(&mut fc, 9.0, 0.01, line);
        let t: Vec<f64> = (1..=20).map(|k| 9.0 + 0.05 * k as f64).collect();
        let (cv, ca, span, ca_clean) = fc.poly_rungs(None, None, &t);
        // the line is clean over the ladder's longest window
        assert!((span - cfg.window_max_s).abs() < 0.05, "{span}");
        assert!(ca_clean);
        let (cv, ca) = (
            cv.expect("a clean line span"),
            ca.expect("a clean line span"),
        );
        let err = |p: &[[f64; 3]]| {
            let q = line(t[19]);
            (0..3)
                .map(|a| (p[19][a] - q[a]).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        // 8 s of 1 cm noise: the 1 s extrapolation is within a few mm
        assert!(
            err(&cv) < 0.005 && err(&ca) < 0.02,
            "{} {}",
            err(&cv),
            err(&ca)
        );
        // the line is clean as far back as the parabola: the CA candidate is the CV fit
        assert_eq!(cv, ca);
        // a gentle horizontal acceleration (no free fall): the parabola stays its own fit
        let accel = |t: f64| [1.0 + 2.0 * t + 0.3 * t * t, -0.5 * t, 3.0];
        let mut fc = Forecaster::new(cfg.clone(), Method::Weak).unwrap();
        feed(&mut fc, 9.0, 0.01, accel);
        let (cv, ca, _, ca_clean) = fc.poly_rungs(None, None, &t);
        let ca = ca.expect("a clean parabola span");
        assert!(ca_clean);
        assert_ne!(cv.as_ref(), Some(&ca));
        let q = accel(t[19]);
        let d = (0..3)
            .map(|a| (ca[19][a] - q[a]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(d < 0.02, "{d}");
        // the same line, turned by 90 degrees 0.4 s ago: the long spans are not clean any more
        let turned = |t: f64| {
            if t < 8.6 {
                line(t)
            } else {
                let p = line(8.6);
                [p[0] + 0.5 * (t - 8.6), p[1] + 2.0 * (t - 8.6), 3.0]
            }
        };
        let mut fc = Forecaster::new(cfg, Method::Weak).unwrap();
        feed(&mut fc, 9.0, 0.01, turned);
        let (cv, _, span, _) = fc.poly_rungs(None, None, &t);
        // the turn cuts the line's span to its newest 0.4 s
        assert!(span < 0.45, "{span}");
        // without a clean span longer than the shortest rung the caller's (absent) fit stays
        if let Some(cv) = cv {
            let q = turned(t[19]);
            let d = (0..3)
                .map(|a| (cv[19][a] - q[a]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(d < 0.3, "{d}");
        }
    }

    #[test]
    fn a_line_clean_over_the_span_is_forecast_by_its_fit_alone_and_a_turn_is_not() {
        let req = ForecastRequest {
            horizon_s: 1.0,
            dt_s: 0.1,
        };
        let kinds = |f: &Forecast| f.hypotheses.iter().map(|h| h.kind).collect::<Vec<_>>();
        // 4 s of a 1 cm noisy line: the CV fit alone, with all the weight
        let line = |t: f64| [1.0 + 2.0 * t, -0.5 * t, 3.0];
        let mut fc = Forecaster::new(EngineConfig::default(), Method::Weak).unwrap();
        feed(&mut fc, 4.0, 0.01, line);
        let f = fc.forecast(&req);
        assert_eq!(kinds(&f), [HypothesisKind::ConstantVelocity]);
        assert_eq!(f.hypotheses[0].weight, 1.0);
        assert_eq!(f.hypotheses[0].path, f.median);
        // 1 s of it: the span is short of CLEAN_LINE_S, the candidates are weighed as usual
        let mut fc = Forecaster::new(EngineConfig::default(), Method::Weak).unwrap();
        feed(&mut fc, 1.0, 0.01, line);
        let f = fc.forecast(&req);
        assert_ne!(kinds(&f), [HypothesisKind::ConstantVelocity]);
        // a circle does not fit one line over the span
        let circle = |t: f64| [3.0 * (0.8 * t).cos(), 3.0 * (0.8 * t).sin(), 1.0];
        let mut fc = Forecaster::new(EngineConfig::default(), Method::Weak).unwrap();
        feed(&mut fc, 4.0, 0.005, circle);
        let f = fc.forecast(&req);
        assert_ne!(kinds(&f), [HypothesisKind::ConstantVelocity]);
    }

    #[test]
    fn choice_stats_count_complete_scores_and_the_oracle_is_the_best_candidate() {
        let mut st = ChoiceStats::default();
        let sc = |r: [Option<f64>; SLOTS]| Scored { rmse: r };
        st.add(&sc([
            Some(1.0),
            Some(3.0),
            Some(2.0),
            Some(4.0),
            None,
            None,
        ]));
        st.add(&sc([
            Some(1.0),
            Some(0.5),
            Some(2.0),
            Some(0.25),
            Some(3.0),
            None,
        ]));
        st.add(&sc([
            Some(1.0),
            Some(0.5),
            Some(2.0),
            Some(0.25),
            Some(0.125),
            None,
        ]));
        st.add(&sc([
            Some(1.0),
            None,
            Some(2.0),
            Some(4.0),
            Some(0.1),
            None,
        ])); // no model: not counted
        assert_eq!((st.n, st.n_still), (3, 2));
        assert_eq!(st.emitted, 3.0);
        assert_eq!(st.candidates, [4.0, 6.0, 4.5, 3.125]);
        assert_eq!(st.oracle, 2.0 + 0.25 + 0.125);
    }
}

#[cfg(test)]
mod priced_score_tests {
    use super::*;

    /// The candidates of one noisy circle window (a model with a full ensemble).
    fn circle_candidates() -> Candidates {
        let s: Vec<Sample> = (0..200)
            .map(|k| {
                let t = k as f64 * 0.02;
                let e = 0.005 * if k % 3 == 0 { 1.0 } else { -0.5 };
                Sample::new(
                    t,
                    [3.0 * (0.8 * t).cos() + e, 3.0 * (0.8 * t).sin() - e, 1.0],
                )
            })
            .collect();
        let cfg = EngineConfig::default();
        let lib = Library::new(cfg.coupling, cfg.poly_degree);
        let req = ForecastRequest {
            horizon_s: 2.0,
            dt_s: 0.1,
        };
        candidates(&s, &cfg, &lib, Method::Weak, &req)
    }

    #[test]
    fn a_fit_whose_members_disagree_scores_worse_and_an_unscored_model_scores_as_the_worst_fallback(
    ) {
        let mut c = circle_candidates();
        let m = c.model.as_mut().expect("the circle window gives a model");
        assert!(m.members.len() >= 2);
        // members 1 m either side of the median along x over the whole path
        let median = m.median.clone();
        for (j, p) in m.members.iter_mut().enumerate() {
            let d = if j % 2 == 0 { 1.0 } else { -1.0 };
            *p = median.iter().map(|q| [q[0] + d, q[1], q[2]]).collect();
        }
        assert!((m.members_msd(10) - 1.0).abs() < 1e-12);
        let mut broken = m.clone();
        broken.members[0][3][1] = f64::NAN;
        assert_eq!(
            broken.members_msd(10),
            f64::INFINITY,
            "an unmeasurable spread is no spread of 0"
        );
        let scored = [None, Some(0.01), Some(0.02), Some(0.5), None, Some(0.04)];
        let priced = priced_model_score(scored, &c, 10);
        assert!((priced[1].unwrap() - 1.01).abs() < 1e-12, "{priced:?}");
        assert_eq!(
            priced[2..],
            scored[2..],
            "the fallbacks' scores are untouched"
        );
        // a model without a score takes the worst scored fallback's
        let unscored = [None, None, Some(0.02), Some(0.5), None, Some(f64::NAN)];
        assert_eq!(priced_model_score(unscored, &c, 10)[1], Some(0.5));
        // and stays unscored when nothing is scored
        assert_eq!(priced_model_score([None; SLOTS], &c, 10)[1], None);
        // without a model nothing changes
        c.model = None;
        assert_eq!(priced_model_score(scored, &c, 10), scored);
    }

    #[test]
    fn the_ladders_scores_weigh_the_fallbacks_unless_a_settled_model_has_none() {
        let effective = [None, Some(1e-6), Some(1e-3), Some(1e-5), None, None];
        let with_model = [None, Some(0.2), Some(0.1), Some(0.3), Some(2.0), Some(0.15)];
        let fallbacks_only = [None, None, Some(0.1), Some(0.3), None, Some(0.15)];
        let nothing = [None; SLOTS];
        let pick = |lead, settled| choice_scores(lead, settled, || effective);
        // a scored model: the ladder's scores, whatever the model's spread
        for settled in [None, Some(false), Some(true)] {
            assert_eq!(pick(Some(with_model), settled), with_model);
        }
        // scored fallbacks and no model, or an unsettled one: the ladder's (the model unscored)
        assert_eq!(pick(Some(fallbacks_only), None), fallbacks_only);
        assert_eq!(pick(Some(fallbacks_only), Some(false)), fallbacks_only);
        // a settled model without a score of its own: the window scorer's, which has one for it
        assert_eq!(pick(Some(fallbacks_only), Some(true)), effective);
        // nothing scored by the ladder, or no ladder (the elastic window): the window scorer's
        assert_eq!(pick(Some(nothing), None), effective);
        assert_eq!(pick(None, Some(false)), effective);
        // the circle window's model: settled within its noise, not with members 1 m apart
        let mut c = circle_candidates();
        let m = c.model.as_mut().expect("the circle window gives a model");
        assert!(
            settled(m, c.noise, 10),
            "{} vs noise {}",
            m.members_msd(10),
            c.noise
        );
        let median = m.median.clone();
        for (j, p) in m.members.iter_mut().enumerate() {
            let d = if j % 2 == 0 { 1.0 } else { -1.0 };
            *p = median.iter().map(|q| [q[0] + d, q[1], q[2]]).collect();
        }
        assert!(!settled(m, c.noise, 10));
        // nor without an ensemble: an unknown spread
        m.members.clear();
        assert_eq!(m.members_msd(10), 0.0);
        assert!(!settled(m, c.noise, 10));
    }

    #[test]
    fn with_nothing_scored_the_imm_is_used_unless_the_models_members_agree() {
        let fc = Forecaster::new(EngineConfig::default(), Method::Weak).unwrap();
        let mut c = circle_candidates();
        c.imm = c.cv.clone();
        let none = [None; SLOTS];
        let m = c.model.as_mut().unwrap();
        let median = m.median.clone();
        // members within the samples' noise of the median: the model
        for p in m.members.iter_mut() {
            *p = median
                .iter()
                .map(|q| [q[0] + 0.1 * c.noise, q[1], q[2]])
                .collect();
        }
        assert_eq!(fc.choose(&c, &none, 10), Pick::Model);
        // members 1 m apart: the IMM filter
        let m = c.model.as_mut().unwrap();
        for (j, p) in m.members.iter_mut().enumerate() {
            let d = if j % 2 == 0 { 0.5 } else { -0.5 };
            *p = median.iter().map(|q| [q[0] + d, q[1], q[2]]).collect();
        }
        assert_eq!(fc.choose(&c, &none, 10), Pick::Imm);
        // without the IMM, or once anything is scored, the rule is the scores'
        let scored = [None, Some(0.5), Some(0.02), None, None, None];
        assert_eq!(fc.choose(&c, &scored, 10), Pick::Cv);
        c.imm = None;
        assert_eq!(fc.choose(&c, &none, 10), Pick::Model);
    }
}

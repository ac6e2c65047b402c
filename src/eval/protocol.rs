//! Evaluation protocols: how the samples of a track are fed to a predictor, when it forecasts,
//! and which truth each forecast is scored against.
//!
//! Every protocol feeds the predictor **causally**: before the forecast made at time `T`, exactly
//! the input samples with `t ≤ T` have been pushed (so a predictor that scores its own past
//! forecasts — the engine's elastic window — sees the truth only as it arrives). Each method gets a
//! fresh predictor per track, and all methods are run on the same forecast times. A predictor that
//! identifies models forecasts from the models it identified before (as the node does): once per
//! period on the last sample expected before the next forecast time, or right after a forecast
//! whose period had none ([`Ahead`], the rule `replay` and the node follow); the refit time of a
//! cycle counts its forecast and the identifications before it.
//!
//! # Thesis protocols (`thesis-gazebo`, `thesis-frisbee`, `thesis-projectile`)
//! The seed's scoring (the thesis' code, docs/data_sources.md): input = clean data + noise
//! (`--noise`, seed `--noise-seed`, see [`super::noise`]), smoothed by the 15-sample moving
//! average for CSV/Gazebo data (not for the projectile, as the seed); a forecast every `FREQ`; the
//! samples in `(T, T + PRED]` are predicted and scored against the **clean** data, RMSE over those
//! samples and the three axes, mean over cycles. Presets ([`ThesisPreset`]): Gazebo 0.5 s / 0.1 s
//! / window 0.5–1 s, frisbee 0.5 / 0.5 / 1.5–2.25 s, projectile 3 / 0.5 / 1.5–3 s.
//! Differences from the seed, all deliberate: the window is chosen by the engine's own elastic
//! window inside `[window_min, window_max]` (the protocol sets those bounds); so the forecast times
//! are fixed at `T_k = t₀ + window_min + k·FREQ` while `T_k ≤ t_end − FREQ` (the seed's first
//! cycle; later seed cycles start where its window happens to end), skipping a `T_k` inside a gap
//! (no new sample since the previous `T_k` and the latest one older than the gap limit: there is
//! nothing to forecast from, and work stays bounded by the samples, not by the gap's length); the
//! forecast starts from the
//! engine's own estimate of the latest state (the seed starts it from the *clean* last sample,
//! which no real forecaster has); and the forecast is requested on a fine grid and linearly
//! interpolated at the data's (non-uniform) future sample times.
//!
//! # Horizon protocol (`horizon`)
//! Input = the file's samples (+ `--noise` if asked, no smoothing); forecasts at
//! `T_k = t₀ + 1 s + k·every` (`--every`, default 0.1 s; the first second is warm-up), skipping a
//! `T_k` at which no new sample arrived since the previous forecast (it would repeat it); each
//! forecast covers `--horizon` s (default 2) on a grid of `min(0.05 s, horizon/10)` from the latest
//! sample; truth = the clean samples linearly interpolated at the forecast times. Steps beyond the
//! data's end, or inside a gap longer than the gap limit, are not scored.

use super::data::Track;
use super::methods::Setup;
use super::metrics::{Cycle, Step};
use super::noise::{add_noise, moving_average};
use crate::engine::identify::Ahead;
use crate::engine::{Forecast, ForecastRequest, Predictor, PushOutcome, Sample, Status};
use std::time::Instant;

/// Samples of the seed's moving average.
pub const MA_WINDOW: usize = 15;
/// Warm-up of the horizon protocol before its first forecast, s.
pub const HORIZON_WARMUP_S: f64 = 1.0;

/// A protocol.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Protocol {
    /// The thesis' Gazebo UAV scoring.
    ThesisGazebo,
    /// The thesis' frisbee scoring.
    ThesisFrisbee,
    /// The thesis' projectile scoring.
    ThesisProjectile,
    /// Forecast every `--every` s over `--horizon` s.
    Horizon,
}

impl Protocol {
    /// The `--protocol` name.
    pub fn name(self) -> &'static str {
        match self {
            Protocol::ThesisGazebo => "thesis-gazebo",
            Protocol::ThesisFrisbee => "thesis-frisbee",
            Protocol::ThesisProjectile => "thesis-projectile",
            Protocol::Horizon => "horizon",
        }
    }
    /// The thesis preset, for thesis protocols.
    pub fn preset(self) -> Option<ThesisPreset> {
        match self {
            Protocol::ThesisGazebo => Some(ThesisPreset {
                freq: 0.5,
                pred: 0.1,
                wmin: 0.5,
                wmax: 1.0,
                filter: true,
            }),
            Protocol::ThesisFrisbee => Some(ThesisPreset {
                freq: 0.5,
                pred: 0.5,
                wmin: 1.5,
                wmax: 2.25,
                filter: true,
            }),
            Protocol::ThesisProjectile => Some(ThesisPreset {
                freq: 3.0,
                pred: 0.5,
                wmin: 1.5,
                wmax: 3.0,
                filter: false,
            }),
            Protocol::Horizon => None,
        }
    }
}

/// The seed's timing of a thesis protocol, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThesisPreset {
    /// Time between forecasts (the seed's PREDICTION_FREQUENCY).
    pub freq: f64,
    /// Span predicted and scored (PREDICTION_TIME).
    pub pred: f64,
    /// Shortest window.
    pub wmin: f64,
    /// Longest window.
    pub wmax: f64,
    /// Apply the 15-sample moving average to the noisy input.
    pub filter: bool,
}

/// Options shared by the protocols.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Horizon protocol: forecast span, s.
    pub horizon_s: f64,
    /// Horizon protocol: time between forecasts, s.
    pub every_s: f64,
    /// Noise level (fraction of the mean column RMS).
    pub noise: f64,
    /// Noise seed (track `i` of a multi-track file uses `seed + i`).
    pub noise_seed: u64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            horizon_s: 2.0,
            every_s: 0.1,
            noise: 0.0,
            noise_seed: 100,
        }
    }
}

/// One forecast kept for plotting: the path from the latest input sample.
#[derive(Clone, Debug, PartialEq)]
pub struct KeptForecast {
    /// Times, s (the first is the latest input sample's).
    pub t: Vec<f64>,
    /// Positions, m.
    pub p: Vec<[f64; 3]>,
}

/// The cycles of one method on one track.
#[derive(Clone, Debug, Default)]
pub struct TrackRun {
    /// Scored forecasts.
    pub cycles: Vec<Cycle>,
    /// Every forecast's path (for plots), when asked.
    pub kept: Vec<KeptForecast>,
}

/// Input (noisy, maybe smoothed) and truth (clean) of a track under a protocol.
pub fn prepare(
    track: &Track,
    index: usize,
    protocol: Protocol,
    opts: &Options,
) -> (Vec<Sample>, Vec<Sample>) {
    let clean: Vec<[f64; 3]> = track.samples.iter().map(|s| s.p).collect();
    let mut noisy = add_noise(
        &clean,
        opts.noise,
        opts.noise_seed.wrapping_add(index as u64),
    );
    if protocol.preset().is_some_and(|p| p.filter) {
        noisy = moving_average(&noisy, MA_WINDOW);
    }
    let input = track
        .samples
        .iter()
        .zip(noisy)
        .map(|(s, p)| Sample::new(s.t, p))
        .collect();
    (input, track.samples.clone())
}

/// Position of the forecast path at `t`, with `(t_last, p_last)` as the path's point at lead 0:
/// linear interpolation, `None` beyond the last forecast time.
pub fn path_at(f: &Forecast, t_last: f64, p_last: [f64; 3], t: f64) -> Option<[f64; 3]> {
    let i = f.t.partition_point(|&ft| ft < t);
    if i >= f.t.len() {
        return (f.t.last().is_some_and(|&l| (t - l).abs() <= 1e-9))
            .then(|| *f.median.last().unwrap());
    }
    let (t0, p0) = if i == 0 {
        (t_last, p_last)
    } else {
        (f.t[i - 1], f.median[i - 1])
    };
    let (t1, p1) = (f.t[i], f.median[i]);
    let w = if t1 > t0 {
        ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    Some([0, 1, 2].map(|a| p0[a] + (p1[a] - p0[a]) * w))
}

/// The truth at `t`: linear interpolation between the samples around it; `None` outside the data
/// or inside a step longer than `gap_s`.
pub fn truth_at(truth: &[Sample], t: f64, gap_s: f64) -> Option<[f64; 3]> {
    let i = truth.partition_point(|s| s.t < t);
    if i >= truth.len() {
        return None;
    }
    let b = &truth[i];
    if b.t == t {
        return Some(b.p);
    }
    if i == 0 {
        return None;
    }
    let a = &truth[i - 1];
    if b.t - a.t > gap_s {
        return None;
    }
    let w = (t - a.t) / (b.t - a.t);
    Some([0, 1, 2].map(|k| a.p[k] + (b.p[k] - a.p[k]) * w))
}

/// Band radius at `t` (linear between steps, 0 at lead 0).
pub fn band_at(f: &Forecast, t_last: f64, t: f64) -> f64 {
    let i = f.t.partition_point(|&ft| ft < t);
    if i >= f.t.len() {
        return f.band90.last().copied().unwrap_or(0.0);
    }
    let (t0, b0) = if i == 0 {
        (t_last, 0.0)
    } else {
        (f.t[i - 1], f.band90[i - 1])
    };
    let w = if f.t[i] > t0 {
        ((t - t0) / (f.t[i] - t0)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    b0 + (f.band90[i] - b0) * w
}

/// True when `err` (m) lies inside the 90 % ellipsoid of the forecast's covariance at the
/// forecast step nearest to `t` (`errᵀ C⁻¹ err ≤ χ²₃(0.9)`; a singular covariance holds only
/// errors below [`super::metrics::COVER_TOL_M`]).
pub fn in_ellipsoid90(f: &Forecast, t: f64, err: [f64; 3]) -> bool {
    const CHI2_3_90: f64 = 6.251_388_6;
    let small = err.iter().map(|e| e * e).sum::<f64>().sqrt() <= super::metrics::COVER_TOL_M;
    let i = f.t.partition_point(|&ft| ft < t);
    let i = match (i.checked_sub(1), f.t.get(i)) {
        (Some(j), Some(&ti)) if (t - f.t[j]) < (ti - t) => j,
        (Some(j), None) => j,
        _ => i,
    };
    let Some(c) = f.cov.get(i) else { return small };
    let m = nalgebra::Matrix3::from_fn(|r, k| c[r][k]);
    let e = nalgebra::Vector3::from(err);
    match m.try_inverse() {
        Some(inv) if m.determinant() > 0.0 => (e.transpose() * inv * e)[0] <= CHI2_3_90 || small,
        _ => small,
    }
}

/// True when the forecast does not move (the thesis' "empty model": the obstacle stays put).
pub fn is_static(f: &Forecast) -> bool {
    let Some(p0) = f.median.first() else {
        return true;
    };
    let scale = 1.0 + p0.iter().map(|v| v.abs()).fold(0.0, f64::max);
    f.median
        .iter()
        .all(|p| (0..3).all(|a| (p[a] - p0[a]).abs() <= 1e-9 * scale))
}

/// The scored steps of forecast `f` from sample `last` at `times` (s) against `truth`,
/// interpolated linearly (steps past the data, inside gaps longer than `gap_s` or not finite are
/// left out). Eval's and replay's one scoring rule.
pub fn score_steps(
    f: &Forecast,
    last: Sample,
    times: &[f64],
    truth: &[Sample],
    gap_s: f64,
) -> Vec<Step> {
    let mut steps = Vec::new();
    for &t in times {
        let (Some(tr), Some(fp)) = (truth_at(truth, t, gap_s), path_at(f, last.t, last.p, t))
        else {
            continue;
        };
        let err = [fp[0] - tr[0], fp[1] - tr[1], fp[2] - tr[2]];
        if err.iter().all(|e| e.is_finite()) {
            steps.push(Step {
                lead: t - last.t,
                err,
                band90: band_at(f, last.t, t),
                in_ellipsoid90: in_ellipsoid90(f, t, err),
            });
        }
    }
    steps
}

/// Evenly spaced forecast times `base + k·step`, `k < n` (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule {
    /// First time, s.
    pub base: f64,
    /// Spacing, s (> 0).
    pub step: f64,
    /// Number of times.
    pub n: usize,
}

impl Schedule {
    /// The `k`-th time, s.
    pub fn at(&self, k: usize) -> f64 {
        self.base + k as f64 * self.step
    }

    /// The smallest `k ≥ from` with `at(k) ≥ t` (`n` when none): O(1) whatever the distance,
    /// so a gap in the data costs nothing.
    pub fn first_at_or_after(&self, t: f64, from: usize) -> usize {
        let guess = ((t - self.base) / self.step).floor();
        let mut k = if guess.is_finite() && guess > 0.0 {
            (guess as usize).max(from).min(self.n)
        } else {
            from.min(self.n)
        };
        while k > from && self.at(k - 1) >= t {
            k -= 1;
        }
        while k < self.n && self.at(k) < t {
            k += 1;
        }
        k
    }
}

/// Runs one predictor over one track: forecasts at `origins`; `plan(origin, t_last)` gives the
/// request and the times to score; keeps every path when `keep`.
#[allow(clippy::too_many_arguments)]
fn drive(
    pred: &mut dyn Predictor,
    input: &[Sample],
    truth: &[Sample],
    origins: Schedule,
    plan: &dyn Fn(f64, f64) -> (ForecastRequest, Vec<f64>),
    gap_s: f64,
    skip_repeats: bool,
    keep: bool,
) -> TrackRun {
    let mut run = TrackRun::default();
    // identifications between the forecasts, as the node and replay make them
    let mut ahead = Ahead::default();
    // the identifications' time, counted in the refit time of the next forecast
    let mut ident_ms = 0.0;
    let identify = |pred: &mut dyn Predictor| {
        let t0 = Instant::now();
        if let Some(job) = pred.identification() {
            pred.install(job.run());
        }
        t0.elapsed().as_secs_f64() * 1e3
    };
    let mut next = 0usize;
    let mut last_pushed: Option<Sample> = None;
    let mut pushed_since = false;
    let mut k = 0usize;
    while k < origins.n {
        let origin = origins.at(k);
        while next < input.len() && input[next].t <= origin {
            let s = input[next];
            if !matches!(pred.push(s), PushOutcome::Rejected(_)) && ahead.sample(s.t, Some(origin))
            {
                ident_ms += identify(pred);
            }
            last_pushed = Some(s);
            pushed_since = true;
            next += 1;
        }
        // A forecast time with no new sample is skipped when repeats are skipped, or when the
        // latest sample is older than the gap limit (inside a gap). Nothing changes before the
        // next input sample, so the following forecast times up to it are skipped too: jump.
        let skip = match last_pushed {
            None => true,
            Some(l) => !pushed_since && (skip_repeats || origin - l.t > gap_s),
        };
        if skip {
            k = match input.get(next) {
                Some(s) => origins.first_at_or_after(s.t, k + 1),
                None => origins.n,
            };
            continue;
        }
        k += 1;
        let Some(last) = last_pushed else { continue };
        pushed_since = false;
        let (req, times) = plan(origin, last.t);
        let t0 = Instant::now();
        let f = pred.forecast_installed(&req);
        let refit_ms = t0.elapsed().as_secs_f64() * 1e3 + std::mem::take(&mut ident_ms);
        if ahead.forecast(last.t) {
            ident_ms += identify(pred);
        }
        let steps = score_steps(&f, last, &times, truth, gap_s);
        if keep {
            let mut kt = vec![last.t];
            kt.extend(&f.t);
            let mut kp = vec![last.p];
            kp.extend(&f.median);
            run.kept.push(KeptForecast { t: kt, p: kp });
        }
        run.cycles.push(Cycle {
            steps,
            fallback: f.status != Status::Ok,
            static_path: is_static(&f),
            refit_ms,
            model_weight: (f.model.is_some() || !f.hypotheses.is_empty()).then(|| f.model_weight()),
            age_s: input.first().map_or(0.0, |s0| last.t - s0.t),
        });
    }
    run
}

/// Runs `pred` (fresh) on one prepared track under `protocol`.
pub fn run_predictor(
    pred: &mut dyn Predictor,
    setup: &Setup,
    protocol: Protocol,
    opts: &Options,
    input: &[Sample],
    truth: &[Sample],
    keep: bool,
) -> TrackRun {
    let (Some(first), Some(last)) = (truth.first(), truth.last()) else {
        return TrackRun::default();
    };
    let (t0, t_end) = (first.t, last.t);
    match protocol.preset() {
        Some(p) => {
            let n = if t_end - p.freq >= t0 + p.wmin {
                ((t_end - p.freq - t0 - p.wmin) / p.freq + 1e-9).floor() as usize + 1
            } else {
                0
            };
            let origins = Schedule {
                base: t0 + p.wmin,
                step: p.freq,
                n,
            };
            let median_dt = median_step(truth);
            let plan = move |origin: f64, t_last: f64| {
                let dt = (p.pred / 50.0).min(median_dt).max(1e-4);
                let req = ForecastRequest {
                    horizon_s: origin + p.pred - t_last + dt,
                    dt_s: dt,
                };
                let i0 = truth.partition_point(|s| s.t <= origin);
                let i1 = truth.partition_point(|s| s.t <= origin + p.pred);
                (req, truth[i0..i1].iter().map(|s| s.t).collect())
            };
            drive(
                pred,
                input,
                truth,
                origins,
                &plan,
                setup.gap_s(),
                false,
                keep,
            )
        }
        None => {
            let every = opts.every_s;
            let h = opts.horizon_s;
            let dt = (0.05f64).min(h / 10.0);
            let n = if t_end >= t0 + HORIZON_WARMUP_S {
                ((t_end - t0 - HORIZON_WARMUP_S) / every + 1e-9).floor() as usize + 1
            } else {
                0
            };
            let origins = Schedule {
                base: t0 + HORIZON_WARMUP_S,
                step: every,
                n,
            };
            let plan = move |_origin: f64, t_last: f64| {
                let req = ForecastRequest {
                    horizon_s: h,
                    dt_s: dt,
                };
                let steps = crate::engine::baselines::steps_of(&req);
                (
                    req,
                    (0..steps).map(|k| t_last + (k + 1) as f64 * dt).collect(),
                )
            };
            drive(
                pred,
                input,
                truth,
                origins,
                &plan,
                setup.gap_s(),
                true,
                keep,
            )
        }
    }
}

/// Median step between samples, s (1 for fewer than two samples).
pub fn median_step(s: &[Sample]) -> f64 {
    let mut d: Vec<f64> = s.windows(2).map(|w| w[1].t - w[0].t).collect();
    if d.is_empty() {
        return 1.0;
    }
    d.sort_by(|a, b| a.total_cmp(b));
    d[d.len() / 2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_jumps_to_the_first_time_at_or_after() {
        let s = Schedule {
            base: 1.0,
            step: 0.1,
            n: 2_000_000_000,
        };
        for t in [0.0, 1.0, 1.05, 1.1, 1.3, 7.77, 1e8 + 0.05] {
            let k = s.first_at_or_after(t, 0);
            assert!(s.at(k) >= t && (k == 0 || s.at(k - 1) < t), "t {t} k {k}");
        }
        assert_eq!(s.first_at_or_after(0.0, 5), 5);
        assert_eq!(s.first_at_or_after(1e12, 0), s.n);
    }

    #[test]
    fn truth_interpolation_respects_ends_and_gaps() {
        let tr = vec![
            Sample::new(0.0, [0.0; 3]),
            Sample::new(1.0, [1.0, 2.0, 3.0]),
            Sample::new(5.0, [0.0; 3]),
        ];
        assert_eq!(truth_at(&tr, 0.5, 1.5), Some([0.5, 1.0, 1.5]));
        assert_eq!(truth_at(&tr, 1.0, 1.5), Some([1.0, 2.0, 3.0]));
        assert_eq!(truth_at(&tr, 3.0, 1.5), None);
        assert_eq!(truth_at(&tr, 5.1, 10.0), None);
        assert_eq!(truth_at(&tr, -0.1, 10.0), None);
    }
}

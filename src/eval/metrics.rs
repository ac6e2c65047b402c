//! Scoring forecasts against the truth.
//!
//! A scored forecast is a [`Cycle`]: its scored steps (lead time after the latest input sample,
//! error vector forecast − truth in m, 90 % band radius), its status and its refit time.
//! [`summarize`] turns the cycles of one method into a [`Summary`]:
//! - `rmse`: mean over cycles of `sqrt(mean over the cycle's steps and the 3 axes of err²)` — the
//!   thesis' per-cycle RMSE, averaged over cycles;
//! - `ade_h`: mean over the cycles whose scored steps reach lead `h` of the mean Euclidean error
//!   over their steps with lead ≤ `h`; `fde_h`: mean over those cycles of the Euclidean error at
//!   lead `h` (linearly interpolated between the two scored steps around it);
//!   `ade`/`fde`/`rmse_h` likewise, `ade`, `fde` at the full horizon (the thesis protocols: at the
//!   last scored step of each cycle);
//! - `coverage90`: fraction of all scored steps whose Euclidean error is ≤ the 90 % band radius
//!   (plus [`COVER_TOL_M`]);
//! - `empty_models`: cycles whose forecast path does not move at all ("stays where it is");
//! - `fallbacks`: cycles whose status is not `ok`;
//! - `refit_ms_p50` / `refit_ms_p99`: nearest-rank percentiles of the wall time of `forecast`
//!   (`refit_ms_mean` its mean), measured with `std::time::Instant` around the call.
//!
//! Undefined figures (no cycle reaches the lead, no cycle at all) are `None` (JSON `null`).

use serde::Serialize;

/// Tolerance, s, when matching a lead time to a scored step.
pub const LEAD_TOL: f64 = 1e-6;
/// Errors up to this, m, count as inside any band (round-off of an exact forecast, e.g. a
/// ballistic fit to noise-free data, is not a forecasting error; without it a zero-width band
/// around an exact forecast would count as a miss).
pub const COVER_TOL_M: f64 = 1e-6;

/// One scored forecast step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// Lead time after the latest input sample, s (> 0).
    pub lead: f64,
    /// Forecast minus truth, m.
    pub err: [f64; 3],
    /// 90 % band radius, m.
    pub band90: f64,
    /// The error lies inside the 90 % ellipsoid of the forecast's covariance.
    pub in_ellipsoid90: bool,
}

impl Step {
    /// Euclidean error, m.
    pub fn dist(&self) -> f64 {
        (self.err[0] * self.err[0] + self.err[1] * self.err[1] + self.err[2] * self.err[2]).sqrt()
    }
}

/// One forecast and how it fared.
#[derive(Clone, Debug, PartialEq)]
pub struct Cycle {
    /// Scored steps, increasing lead.
    pub steps: Vec<Step>,
    /// The forecast's status was not `ok`.
    pub fallback: bool,
    /// The forecast path did not move.
    pub static_path: bool,
    /// Wall time of the `forecast` call, ms.
    pub refit_ms: f64,
    /// Weight of the identified model in the emitted path (`None` for methods without one).
    pub model_weight: Option<f64>,
    /// Time from the track's first sample to the forecast's latest sample, s.
    pub age_s: f64,
}

impl Cycle {
    fn rmse_upto(&self, h: f64) -> Option<f64> {
        let s: Vec<&Step> = self
            .steps
            .iter()
            .filter(|s| s.lead <= h + LEAD_TOL)
            .collect();
        if s.is_empty() {
            return None;
        }
        let sq: f64 = s
            .iter()
            .map(|s| s.err.iter().map(|e| e * e).sum::<f64>())
            .sum();
        Some((sq / (3.0 * s.len() as f64)).sqrt())
    }
    fn ade_upto(&self, h: f64) -> Option<f64> {
        let s: Vec<f64> = self
            .steps
            .iter()
            .filter(|s| s.lead <= h + LEAD_TOL)
            .map(Step::dist)
            .collect();
        (!s.is_empty()).then(|| s.iter().sum::<f64>() / s.len() as f64)
    }
    /// The cycle's scored steps reach lead `h`.
    pub fn reaches(&self, h: f64) -> bool {
        self.steps.last().is_some_and(|s| s.lead >= h - LEAD_TOL)
    }
    /// Euclidean error at lead `h` (interpolated), when the steps reach it.
    pub fn error_at(&self, h: f64) -> Option<f64> {
        if !self.reaches(h) {
            return None;
        }
        let i = self.steps.partition_point(|s| s.lead < h - LEAD_TOL);
        let b = &self.steps[i];
        if (b.lead - h).abs() <= LEAD_TOL || i == 0 {
            return Some(b.dist());
        }
        let a = &self.steps[i - 1];
        let w = (h - a.lead) / (b.lead - a.lead);
        Some(a.dist() * (1.0 - w) + b.dist() * w)
    }
}

/// The scores of one method over a set of cycles (see the module doc).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Summary {
    /// Scored cycles (forecasts with at least one scored step).
    pub cycles: usize,
    /// Mean per-cycle RMSE, m.
    pub rmse: Option<f64>,
    /// ADE at the full horizon, m.
    pub ade: Option<f64>,
    /// FDE at the full horizon, m.
    pub fde: Option<f64>,
    /// ADE up to 0.5 s, m.
    pub ade_0_5: Option<f64>,
    /// ADE up to 1 s, m.
    pub ade_1: Option<f64>,
    /// ADE up to 2 s, m.
    pub ade_2: Option<f64>,
    /// FDE at 0.5 s, m.
    pub fde_0_5: Option<f64>,
    /// FDE at 1 s, m.
    pub fde_1: Option<f64>,
    /// FDE at 2 s, m.
    pub fde_2: Option<f64>,
    /// RMSE up to 0.5 s, m.
    pub rmse_0_5: Option<f64>,
    /// RMSE up to 1 s, m.
    pub rmse_1: Option<f64>,
    /// RMSE up to 2 s, m.
    pub rmse_2: Option<f64>,
    /// Fraction of scored steps inside the 90 % band.
    pub coverage90: Option<f64>,
    /// Fraction of the steps at lead 0.5 s inside the 90 % band.
    pub coverage90_0_5: Option<f64>,
    /// Fraction of the steps at lead 1 s inside the 90 % band.
    pub coverage90_1: Option<f64>,
    /// Fraction of the steps at lead 2 s inside the 90 % band.
    pub coverage90_2: Option<f64>,
    /// Fraction of scored steps inside the 90 % ellipsoid of the forecast's covariance.
    pub cov_coverage90: Option<f64>,
    /// Fraction of the cycles from [`MODEL_SHARE_AFTER_S`] after a track's start whose emitted
    /// path is the identified model or weighted at least half on it (`None` for methods without
    /// a model).
    pub model_share: Option<f64>,
    /// Cycles whose path does not move (`None` for `hold`, which never moves by design).
    pub empty_models: Option<usize>,
    /// Cycles whose status was not `ok`.
    pub fallbacks: Option<usize>,
    /// Mean refit (forecast call) time, ms.
    pub refit_ms_mean: Option<f64>,
    /// Median refit (forecast call) time, ms.
    pub refit_ms_p50: Option<f64>,
    /// 99th-percentile refit time, ms.
    pub refit_ms_p99: Option<f64>,
}

/// `model_share` counts the cycles from this long after a track's first sample, s.
pub const MODEL_SHARE_AFTER_S: f64 = 3.0;

/// Fraction of `steps` inside their 90 % band.
fn coverage<'a>(steps: impl Iterator<Item = &'a Step>) -> Option<f64> {
    let (mut inside, mut n) = (0usize, 0usize);
    for s in steps {
        n += 1;
        inside += usize::from(s.dist() <= s.band90 + COVER_TOL_M);
    }
    (n > 0).then(|| inside as f64 / n as f64)
}

fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x;
        n += 1;
    }
    (n > 0).then(|| s / n as f64)
}

/// Nearest-rank percentile `q` (0–100) of `v`.
pub fn percentile(v: &[f64], q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let rank = ((q / 100.0) * s.len() as f64).ceil().max(1.0) as usize;
    Some(s[rank.min(s.len()) - 1])
}

/// Scores cycles; `horizon` is the full horizon (s) for `ade`/`fde`, or `None` to take each
/// cycle's last scored step (thesis protocols); `is_hold` makes `empty_models` undefined.
pub fn summarize(cycles: &[Cycle], horizon: Option<f64>, is_hold: bool) -> Summary {
    let c: Vec<&Cycle> = cycles.iter().filter(|c| !c.steps.is_empty()).collect();
    let at = |h: f64, f: &dyn Fn(&Cycle) -> Option<f64>| -> Option<f64> {
        if horizon.is_some_and(|hz| h > hz + LEAD_TOL) {
            return None;
        }
        mean(c.iter().filter(|c| c.reaches(h)).filter_map(|c| f(c)))
    };
    let (ade, fde) = match horizon {
        Some(h) => (at(h, &|c| c.ade_upto(h)), at(h, &|c| c.error_at(h))),
        None => (
            mean(c.iter().filter_map(|c| c.ade_upto(f64::INFINITY))),
            mean(c.iter().filter_map(|c| c.steps.last().map(Step::dist))),
        ),
    };
    let steps: Vec<&Step> = c.iter().flat_map(|c| c.steps.iter()).collect();
    let times: Vec<f64> = c.iter().map(|c| c.refit_ms).collect();
    Summary {
        cycles: c.len(),
        rmse: mean(
            c.iter()
                .filter_map(|c| c.rmse_upto(horizon.unwrap_or(f64::INFINITY))),
        ),
        ade,
        fde,
        ade_0_5: at(0.5, &|c| c.ade_upto(0.5)),
        ade_1: at(1.0, &|c| c.ade_upto(1.0)),
        ade_2: at(2.0, &|c| c.ade_upto(2.0)),
        fde_0_5: at(0.5, &|c| c.error_at(0.5)),
        fde_1: at(1.0, &|c| c.error_at(1.0)),
        fde_2: at(2.0, &|c| c.error_at(2.0)),
        rmse_0_5: at(0.5, &|c| c.rmse_upto(0.5)),
        rmse_1: at(1.0, &|c| c.rmse_upto(1.0)),
        rmse_2: at(2.0, &|c| c.rmse_upto(2.0)),
        coverage90: coverage(steps.iter().copied()),
        coverage90_0_5: coverage(
            steps
                .iter()
                .copied()
                .filter(|s| (s.lead - 0.5).abs() <= LEAD_TOL),
        ),
        coverage90_1: coverage(
            steps
                .iter()
                .copied()
                .filter(|s| (s.lead - 1.0).abs() <= LEAD_TOL),
        ),
        coverage90_2: coverage(
            steps
                .iter()
                .copied()
                .filter(|s| (s.lead - 2.0).abs() <= LEAD_TOL),
        ),
        cov_coverage90: (!steps.is_empty())
            .then(|| steps.iter().filter(|s| s.in_ellipsoid90).count() as f64 / steps.len() as f64),
        model_share: {
            let w: Vec<f64> = c
                .iter()
                .filter(|c| c.age_s >= MODEL_SHARE_AFTER_S)
                .filter_map(|c| c.model_weight)
                .collect();
            (!w.is_empty()).then(|| w.iter().filter(|&&x| x >= 0.5).count() as f64 / w.len() as f64)
        },
        empty_models: (!is_hold && !c.is_empty())
            .then(|| c.iter().filter(|c| c.static_path).count()),
        fallbacks: (!c.is_empty()).then(|| c.iter().filter(|c| c.fallback).count()),
        refit_ms_mean: mean(times.iter().copied()),
        refit_ms_p50: percentile(&times, 50.0),
        refit_ms_p99: percentile(&times, 99.0),
    }
}

/// Mean Euclidean error per lead-time bin of width `bin` s (bin `k` holds leads in
/// `((k)·bin, (k+1)·bin]`), as (bin's upper lead, mean error) for the non-empty bins.
pub fn error_by_lead(cycles: &[Cycle], bin: f64) -> Vec<(f64, f64)> {
    if bin.is_nan() || bin <= 0.0 {
        return Vec::new();
    }
    let mut acc: Vec<(f64, usize)> = Vec::new();
    for s in cycles.iter().flat_map(|c| c.steps.iter()) {
        let k = ((s.lead / bin - 1e-9).ceil().max(1.0) as usize) - 1;
        if k >= 100_000 {
            continue;
        }
        if acc.len() <= k {
            acc.resize(k + 1, (0.0, 0));
        }
        acc[k].0 += s.dist();
        acc[k].1 += 1;
    }
    acc.iter()
        .enumerate()
        .filter(|(_, a)| a.1 > 0)
        .map(|(k, a)| ((k + 1) as f64 * bin, a.0 / a.1 as f64))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cyc(errs: &[(f64, f64)], band: f64) -> Cycle {
        Cycle {
            steps: errs
                .iter()
                .map(|&(lead, e)| Step {
                    lead,
                    err: [e, 0.0, 0.0],
                    band90: band,
                    in_ellipsoid90: e <= band,
                })
                .collect(),
            fallback: false,
            static_path: false,
            refit_ms: 1.0,
            model_weight: None,
            age_s: 0.0,
        }
    }

    #[test]
    fn hand_made_cycles() {
        // Error grows linearly: e = lead.
        let a = cyc(&[(0.5, 0.5), (1.0, 1.0), (1.5, 1.5), (2.0, 2.0)], 1.2);
        // A cycle cut short by the end of the data (reaches 1 s only).
        let b = cyc(&[(0.5, 1.0), (1.0, 3.0)], 0.0);
        let s = summarize(&[a.clone(), b.clone()], Some(2.0), false);
        assert_eq!(s.cycles, 2);
        assert!((s.ade_0_5.unwrap() - 0.75).abs() < 1e-12);
        assert!((s.ade_1.unwrap() - (0.75 + 2.0) / 2.0).abs() < 1e-12);
        assert!((s.ade_2.unwrap() - 1.25).abs() < 1e-12); // only `a` reaches 2 s
        assert!((s.fde_1.unwrap() - 2.0).abs() < 1e-12);
        assert!((s.fde_2.unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(s.ade, s.ade_2);
        // rmse: a: sqrt((0.25+1+2.25+4)/(3*4)); b: sqrt((1+9)/(3*2))
        let ra = (7.5_f64 / 12.0).sqrt();
        let rb = (10.0_f64 / 6.0).sqrt();
        assert!((s.rmse.unwrap() - (ra + rb) / 2.0).abs() < 1e-12);
        // coverage: a's 0.5 and 1.0 inside 1.2, b none: 2 of 6.
        assert!((s.coverage90.unwrap() - 2.0 / 6.0).abs() < 1e-12);
        assert_eq!((s.empty_models, s.fallbacks), (Some(0), Some(0)));
        // interpolated FDE at 0.75 s between 0.5 and 1.0
        assert!((a.error_at(0.75).unwrap() - 0.75).abs() < 1e-12);
        assert_eq!(b.error_at(1.5), None);
    }

    #[test]
    fn undefined_is_none() {
        let s = summarize(&[], Some(2.0), false);
        assert_eq!(
            (s.cycles, s.rmse, s.ade_1, s.coverage90, s.empty_models),
            (0, None, None, None, None)
        );
        let s = summarize(&[cyc(&[(0.1, 1.0)], 2.0)], Some(0.5), true);
        assert_eq!((s.ade_1, s.fde_2, s.empty_models), (None, None, None));
        assert!(s.ade_0_5.is_none()); // the cycle does not reach 0.5 s
        assert_eq!(s.rmse, Some((1.0_f64 / 3.0).sqrt()));
    }

    #[test]
    fn percentiles_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(|i| i as f64).collect();
        assert_eq!(percentile(&v, 50.0), Some(50.0));
        assert_eq!(percentile(&v, 99.0), Some(99.0));
        assert_eq!(percentile(&[3.0], 99.0), Some(3.0));
        assert_eq!(percentile(&[], 50.0), None);
    }

    #[test]
    fn error_bins() {
        let a = cyc(&[(0.05, 1.0), (0.1, 3.0), (0.15, 5.0)], 0.0);
        assert_eq!(error_by_lead(&[a], 0.1), vec![(0.1, 2.0), (0.2, 5.0)]);
    }
}

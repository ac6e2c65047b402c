//! Online, robust estimate of the position measurement noise, for the Kalman baselines and the IMM.
//!
//! For every accepted sample `i` with a neighbour on each side (`i − 1`, `i + 1`, no gap between
//! them), the residual of linear interpolation
//! `e_i = x_i − (w₋ x_{i−1} + w₊ x_{i+1})`, `w₋ = (t_{i+1} − t_i) / (t_{i+1} − t_{i−1})`,
//! `w₊ = 1 − w₋`, is taken per axis. For white noise of standard deviation `σ` (m) and a motion
//! smooth on the scale of one step, `Var e_i = σ² (1 + w₋² + w₊²)`, so
//! `e_i / sqrt(1 + w₋² + w₊²)` has standard deviation `σ` whatever the (irregular) steps.
//! The estimate is the MAD-based `σ̂ = median |e| / 0.6745` over the last [`RESIDUALS_KEPT`]
//! normalised residuals of every axis that moved (an axis whose residuals are all exactly zero —
//! a constant coordinate, e.g. z of planar data — is left out), floored at [`SD_FLOOR_M`].
//! Until [`MIN_RESIDUALS`] residuals exist, the caller's prior variance is returned.
//!
//! The residuals survive a gap (the sensor's noise does not change with it); only the pairing of
//! neighbours restarts. [`NoiseEstimator::reset`] forgets everything.

use super::Sample;
use std::collections::VecDeque;

/// Normalised residuals kept per axis.
pub const RESIDUALS_KEPT: usize = 200;
/// Residuals needed (over the moving axes) before the estimate replaces the prior.
pub const MIN_RESIDUALS: usize = 5;
/// Smallest standard deviation reported, m.
pub const SD_FLOOR_M: f64 = 1e-4;
/// `Φ⁻¹(0.75)`: median of `|N(0, 1)|`.
const MAD_TO_SD: f64 = 0.674_489_75;

/// Robust online estimate of the measurement variance (see the module doc).
#[derive(Clone, Debug)]
pub struct NoiseEstimator {
    /// The two latest accepted samples since the last gap, oldest first.
    prev: Vec<Sample>,
    /// Normalised absolute residuals per axis, oldest first.
    res: [VecDeque<f64>; 3],
    /// Per axis: how many of its kept residuals are non-zero (the axis moved when any is).
    nonzero: [usize; 3],
    /// Every kept residual of every axis, ascending: the median is read off it, kept sorted by
    /// one insertion and one removal per residual instead of a selection over all of them (the
    /// residuals are finite and non-negative, so `<` orders them).
    sorted: Vec<f64>,
    /// Current estimate (variance, m²), `None` before [`MIN_RESIDUALS`].
    var: Option<f64>,
}

impl Default for NoiseEstimator {
    fn default() -> Self {
        Self::new()
    }
}

impl NoiseEstimator {
    /// An estimator with no data.
    pub fn new() -> Self {
        Self {
            prev: Vec::with_capacity(2),
            res: std::array::from_fn(|_| VecDeque::with_capacity(RESIDUALS_KEPT)),
            nonzero: [0; 3],
            sorted: Vec::with_capacity(3 * RESIDUALS_KEPT),
            var: None,
        }
    }

    /// Takes one accepted sample; `after_gap` when it starts a new history (no residual spans it).
    pub fn push(&mut self, s: &Sample, after_gap: bool) {
        if after_gap {
            self.prev.clear();
        }
        if let [a, b] = self.prev[..] {
            if let Some(e) = residual(&a, &b, s) {
                for (ax, e) in e.iter().enumerate() {
                    if e.is_finite() {
                        self.keep(ax, e.abs());
                    }
                }
                self.refresh();
            }
            self.prev.remove(0);
        }
        self.prev.push(*s);
    }

    /// Adds residual `e` (≥ 0) of axis `ax`, dropping that axis' oldest one beyond
    /// [`RESIDUALS_KEPT`].
    fn keep(&mut self, ax: usize, e: f64) {
        let q = &mut self.res[ax];
        if q.len() == RESIDUALS_KEPT {
            if let Some(old) = q.pop_front() {
                self.nonzero[ax] -= usize::from(old != 0.0);
                let at = self.sorted.partition_point(|v| *v < old);
                self.sorted.remove(at);
            }
        }
        q.push_back(e);
        self.nonzero[ax] += usize::from(e != 0.0);
        let at = self.sorted.partition_point(|v| *v < e);
        self.sorted.insert(at, e);
    }

    /// The estimate from the residuals of the axes that moved: those of a still axis are all
    /// zero, so they are the first entries of `sorted`, and the moving axes' residuals, sorted,
    /// are the rest.
    fn refresh(&mut self) {
        let still: usize = (0..3)
            .filter(|&ax| self.nonzero[ax] == 0)
            .map(|ax| self.res[ax].len())
            .sum();
        self.var = mad_variance_sorted(&self.sorted[still..], self.sorted.len());
    }

    /// The estimated variance, m², or `prior` while too few residuals exist.
    pub fn variance_or(&self, prior: f64) -> f64 {
        self.var.unwrap_or(prior)
    }

    /// The estimated variance, m², once enough residuals exist.
    pub fn variance(&self) -> Option<f64> {
        self.var
    }

    /// Forgets every sample and residual.
    pub fn reset(&mut self) {
        self.prev.clear();
        self.res.iter_mut().for_each(|q| q.clear());
        self.nonzero = [0; 3];
        self.sorted.clear();
        self.var = None;
    }
}

/// The normalised interpolation residual of `b` between its neighbours `a` and `s` per axis, m
/// (see the module doc); `None` when `a` and `s` share a time.
fn residual(a: &Sample, b: &Sample, s: &Sample) -> Option<[f64; 3]> {
    let span = s.t - a.t;
    if !(span > 0.0) {
        return None;
    }
    let wm = (s.t - b.t) / span;
    let wp = 1.0 - wm;
    let norm = (1.0 + wm * wm + wp * wp).sqrt();
    Some(std::array::from_fn(|ax| {
        (b.p[ax] - (wm * a.p[ax] + wp * s.p[ax])) / norm
    }))
}

/// The variance (m²) of `moving`, the absolute residuals of the axes that moved, from their
/// median (MAD), floored at [`SD_FLOOR_M`]²; `total` counts the residuals of every axis. Too
/// few residuals, or none on a moving axis (e.g. a still object): no estimate, unless every axis
/// is exactly still ([`MIN_RESIDUALS`] residuals, all zero), which is then the floor.
fn mad_variance(moving: &mut [f64], total: usize) -> Option<f64> {
    moving.sort_unstable_by(f64::total_cmp);
    mad_variance_sorted(moving, total)
}

/// [`mad_variance`] of residuals already in ascending order.
fn mad_variance_sorted(moving: &[f64], total: usize) -> Option<f64> {
    if moving.len() < MIN_RESIDUALS {
        return (total >= MIN_RESIDUALS && moving.is_empty()).then_some(SD_FLOOR_M * SD_FLOOR_M);
    }
    let sd = (moving[moving.len() / 2] / MAD_TO_SD).max(SD_FLOOR_M);
    Some(sd * sd)
}

/// The estimate of [`NoiseEstimator`] over a batch of samples at once (consecutive samples
/// neighbours, increasing times, no gap handling): the variance, m², or `None` with too few
/// residuals.
pub fn batch_variance(samples: &[Sample]) -> Option<f64> {
    let mut res: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(samples.len()));
    for w in samples.windows(3) {
        if let Some(e) = residual(&w[0], &w[1], &w[2]) {
            for ax in 0..3 {
                if e[ax].is_finite() {
                    res[ax].push(e[ax].abs());
                }
            }
        }
    }
    let total = res.iter().map(Vec::len).sum();
    let mut moving: Vec<f64> = res
        .into_iter()
        .filter(|q| q.iter().any(|&e| e != 0.0))
        .flatten()
        .collect();
    mad_variance(&mut moving, total)
}

/// How a filter sets its measurement variance from its configured `r` (m²).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeasNoise {
    /// `r`, always.
    Fixed,
    /// `max(estimate, r)`: [`NoiseEstimator`]'s estimate, never below `r` (`r` until an estimate
    /// exists). The estimate raises the variance on data noisier than `r`; on cleaner data `r`
    /// stays, as the forecast error at leads of a second is then the motion's, not the sensor's.
    AtLeast,
}

impl MeasNoise {
    /// The variance in force, m².
    pub fn variance(self, est: &NoiseEstimator, r: f64) -> f64 {
        match self {
            MeasNoise::Fixed => r,
            MeasNoise::AtLeast => est.variance().map_or(r, |v| v.max(r)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_on_lines_and_floor_on_still_data() {
        let mut e = NoiseEstimator::new();
        for i in 0..50 {
            let t = i as f64 * 0.1 + 0.003 * (i % 3) as f64;
            e.push(&Sample::new(t, [2.0 * t, -t, 5.0]), false);
        }
        // A straight line is interpolated exactly: the floor.
        let v = e.variance().unwrap();
        assert!((v.sqrt() - SD_FLOOR_M).abs() < 1e-12, "{v}");
        assert_eq!(NoiseEstimator::new().variance_or(0.25), 0.25);
    }

    #[test]
    fn the_batch_estimate_is_the_online_one() {
        let mut e = NoiseEstimator::new();
        let samples: Vec<Sample> = (0..80)
            .map(|i| {
                let t = i as f64 * 0.05 + 0.004 * (i % 4) as f64;
                let n = 0.02 * (((i * 37) % 11) as f64 / 5.0 - 1.0);
                Sample::new(t, [3.0, 0.5 * t + n, 2.0])
            })
            .collect();
        for s in &samples {
            e.push(s, false);
        }
        let v = batch_variance(&samples).unwrap();
        assert_eq!(Some(v), e.variance());
        assert!(v > SD_FLOOR_M * SD_FLOOR_M);
        assert_eq!(batch_variance(&samples[..4]), None);
    }

    #[test]
    fn the_kept_order_gives_the_median_of_the_moving_axes_past_the_window() {
        let mut e = NoiseEstimator::new();
        let mut k: u64 = 3;
        let samples: Vec<Sample> = (0..700)
            .map(|i| {
                k = k
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let n = 0.01 * ((k >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
                let t = i as f64 * 0.02;
                // x noisy, y noisy only from sample 400 on, z still
                let y = if i >= 400 { n } else { 0.0 };
                Sample::new(t, [t + n * (1.0 + (i % 5) as f64), y, 1.0])
            })
            .collect();
        for (i, s) in samples.iter().enumerate() {
            e.push(s, false);
            if i >= 2 && i % 37 == 0 {
                let from = i.saturating_sub(RESIDUALS_KEPT + 1);
                assert_eq!(e.variance(), batch_variance(&samples[from..=i]), "{i}");
            }
        }
        assert_eq!(e.sorted.len(), 3 * RESIDUALS_KEPT);
        assert!(e.sorted.windows(2).all(|w| w[0] <= w[1]));
    }

    #[test]
    fn gap_breaks_the_pairing() {
        let mut e = NoiseEstimator::new();
        e.push(&Sample::new(0.0, [0.0; 3]), false);
        e.push(&Sample::new(0.1, [1.0, 0.0, 0.0]), false);
        e.push(&Sample::new(5.0, [0.0; 3]), true);
        assert!(e.res.iter().all(|q| q.is_empty()));
    }
}

//! Calibrated forecast bands from the recently observed errors, per lead step.
//!
//! The ensemble's spread only reflects model uncertainty and is usually far too narrow (the
//! initial state, the noise and model error are missing). So the band radius at lead step k is the
//! larger of the members' radius and the empirical quantile of the last `band_history` observed
//! error distances of emitted forecasts at lead k (a split-conformal band that adapts as the truth
//! arrives). Until 5 errors are known at a lead, a prior is used: the members' radius or the fit's
//! noise level scaled by the normal quantile, whichever is larger.

use std::collections::VecDeque;

/// Recent error distances per lead step.
#[derive(Clone, Debug, Default)]
pub struct LeadErrors {
    dt: f64,
    cap: usize,
    bins: Vec<VecDeque<f64>>,
}

/// Fewest errors at a lead before its empirical quantile is used.
pub const MIN_ERRORS: usize = 5;

impl LeadErrors {
    /// Keeps at most `cap` errors per lead.
    pub fn new(cap: usize) -> Self {
        Self {
            dt: 0.0,
            cap: cap.max(MIN_ERRORS),
            bins: Vec::new(),
        }
    }

    /// Forgets all errors.
    pub fn clear(&mut self) {
        self.bins.clear();
    }

    /// Makes sure the bins are for output step `dt` (s) and at least `n` leads; a changed step
    /// clears them (a lead index would mean another lead time).
    pub fn prepare(&mut self, dt: f64, n: usize) {
        if dt != self.dt {
            self.dt = dt;
            self.bins.clear();
        }
        if self.bins.len() < n {
            self.bins.resize_with(n, VecDeque::new);
        }
    }

    /// Records an error distance (m) at lead index `k`.
    pub fn push(&mut self, k: usize, err: f64) {
        if !err.is_finite() {
            return;
        }
        if k >= self.bins.len() {
            self.bins.resize_with(k + 1, VecDeque::new);
        }
        let b = &mut self.bins[k];
        if b.len() >= self.cap {
            b.pop_front();
        }
        b.push_back(err);
    }

    /// The empirical `q`-quantile of the errors at lead `k`, when enough are known.
    pub fn quantile(&self, k: usize, q: f64) -> Option<f64> {
        self.quantiles(k, [q]).map(|[x]| x)
    }

    /// The empirical quantiles `qs` of the errors at lead `k` (one sort), when enough are known.
    pub fn quantiles<const N: usize>(&self, k: usize, qs: [f64; N]) -> Option<[f64; N]> {
        let b = self.bins.get(k)?;
        if b.len() < MIN_ERRORS {
            return None;
        }
        let mut v: Vec<f64> = b.iter().copied().collect();
        Some(quantiles_of(&mut v, qs))
    }
}

/// The `qs`-quantiles (linear interpolation) of `v`, with one sort of `v` in place. 0 for an empty
/// slice.
pub fn quantiles_of<const N: usize>(v: &mut [f64], qs: [f64; N]) -> [f64; N] {
    if v.is_empty() {
        return [0.0; N];
    }
    v.sort_unstable_by(|a, b| a.total_cmp(b));
    qs.map(|q| sorted_quantile(v, q))
}

/// The `q`-quantile (linear interpolation) of the sorted, non-empty `v`.
fn sorted_quantile(v: &[f64], q: f64) -> f64 {
    let x = q.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let i = x.floor() as usize;
    let f = x - i as f64;
    if i + 1 < v.len() {
        v[i] * (1.0 - f) + v[i + 1] * f
    } else {
        v[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_need_enough_errors_and_reset_on_new_step() {
        let mut le = LeadErrors::new(10);
        le.prepare(0.1, 3);
        for i in 0..4 {
            le.push(1, i as f64);
        }
        assert_eq!(le.quantile(1, 0.9), None);
        le.push(1, 4.0);
        assert!((le.quantile(1, 0.5).unwrap() - 2.0).abs() < 1e-12);
        for i in 0..20 {
            le.push(1, 100.0 + i as f64);
        }
        assert!(le.quantile(1, 0.0).unwrap() >= 110.0);
        le.prepare(0.2, 3);
        assert_eq!(le.quantile(1, 0.5), None);
    }
}

//! Calibrated forecast bands from the recently observed errors, per lead step.
//!
//! The ensemble's spread only reflects model uncertainty and is usually far too narrow (the
//! initial state, the noise and model error are missing). So the band radius at lead step k is the
//! larger of the members' radius and the empirical quantile of the last `band_history` observed
//! error distances of emitted forecasts at lead k (a split-conformal band that adapts as the truth
//! arrives). Until 5 errors are known at a lead, those of the longest shorter lead with 5 are scaled
//! by the ratio of the leads; until some lead has 5, a prior is used: the members' radius or the
//! fit's noise level scaled by the normal quantile, whichever is larger.

use std::collections::VecDeque;

/// Recent error distances per lead step.
#[derive(Clone, Debug, Default)]
pub struct LeadErrors {
    dt: f64,
    cap: usize,
    /// Per lead: the errors, oldest first.
    bins: Vec<VecDeque<f64>>,
    /// Per lead: the same errors in ascending order (`total_cmp`), kept by one insertion and one
    /// removal per error, so that a quantile is read off instead of selected.
    sorted: Vec<Vec<f64>>,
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
            sorted: Vec::new(),
        }
    }

    /// Forgets all errors.
    pub fn clear(&mut self) {
        self.bins.clear();
        self.sorted.clear();
    }

    /// Makes sure the bins are for output step `dt` (s) and at least `n` leads; a changed step
    /// clears them (a lead index would mean another lead time).
    pub fn prepare(&mut self, dt: f64, n: usize) {
        if dt != self.dt {
            self.dt = dt;
            self.clear();
        }
        self.grow(n);
    }

    /// At least `n` leads' bins.
    fn grow(&mut self, n: usize) {
        if self.bins.len() < n {
            self.bins.resize_with(n, VecDeque::new);
            self.sorted.resize_with(n, Vec::new);
        }
    }

    /// Records an error distance (m) at lead index `k`.
    pub fn push(&mut self, k: usize, err: f64) {
        if !err.is_finite() {
            return;
        }
        self.grow(k + 1);
        let (b, sorted) = (&mut self.bins[k], &mut self.sorted[k]);
        if b.len() >= self.cap {
            if let Some(old) = b.pop_front() {
                let at = sorted.partition_point(|v| v.total_cmp(&old).is_lt());
                sorted.remove(at);
            }
        }
        b.push_back(err);
        let at = sorted.partition_point(|v| v.total_cmp(&err).is_lt());
        sorted.insert(at, err);
    }

    /// The quantiles `qs` at lead `k` ([`LeadErrors::quantiles`]); while lead `k` has fewer than
    /// [`MIN_ERRORS`] errors, those of the longest shorter lead `j` that has enough, times the
    /// ratio of the leads, `(k + 1) / (j + 1)` (errors grow with the lead: a forecast's long leads
    /// are scored last). `None` while no lead up to `k` has enough.
    pub fn quantiles_or_shorter<const N: usize>(&self, k: usize, qs: [f64; N]) -> Option<[f64; N]> {
        if let Some(q) = self.quantiles(k, qs) {
            return Some(q);
        }
        let j = (0..k.min(self.sorted.len()))
            .rev()
            .find(|&j| self.sorted[j].len() >= MIN_ERRORS)?;
        let ratio = (k + 1) as f64 / (j + 1) as f64;
        self.quantiles(j, qs).map(|q| q.map(|x| x * ratio))
    }

    /// The empirical `q`-quantile of the errors at lead `k`, when enough are known.
    pub fn quantile(&self, k: usize, q: f64) -> Option<f64> {
        self.quantiles(k, [q]).map(|[x]| x)
    }

    /// The empirical quantiles `qs` of the errors at lead `k`, when enough are known: those of
    /// [`quantiles_of`], read off the ordered errors.
    pub fn quantiles<const N: usize>(&self, k: usize, qs: [f64; N]) -> Option<[f64; N]> {
        let v = self.sorted.get(k)?;
        if v.len() < MIN_ERRORS {
            return None;
        }
        Some(qs.map(|q| {
            let (i, f) = quantile_position(q, v.len());
            between(v[i], v.get(i + 1).copied(), f)
        }))
    }
}

/// Where the `q`-quantile of `n ≥ 1` ordered values lies: the order statistic `i` at or below
/// it and the fraction `f` of the way to the next one (`q (n − 1) = i + f`, `q` clamped to 0–1).
fn quantile_position(q: f64, n: usize) -> (usize, f64) {
    let x = q.clamp(0.0, 1.0) * (n - 1) as f64;
    let i = x.floor() as usize;
    (i, x - i as f64)
}

/// `f` of the way from order statistic `at` to the next one, `next` (`at` itself without one).
fn between(at: f64, next: Option<f64>, f: f64) -> f64 {
    match next {
        Some(next) => at * (1.0 - f) + next * f,
        None => at,
    }
}

/// The `qs`-quantiles (linear interpolation between the order statistics around `q (n − 1)`) of
/// `v`, reordering `v` in place: each quantile selects its order statistic
/// (`select_nth_unstable`, O(n)) and takes the next one as the smallest above it, instead of
/// sorting. 0 for an empty slice.
pub fn quantiles_of<const N: usize>(v: &mut [f64], qs: [f64; N]) -> [f64; N] {
    if v.is_empty() {
        return [0.0; N];
    }
    qs.map(|q| {
        let (i, f) = quantile_position(q, v.len());
        let (_, at, above) = v.select_nth_unstable_by(i, |a, b| a.total_cmp(b));
        let next = above.iter().copied().min_by(|a, b| a.total_cmp(b));
        between(*at, next, f)
    })
}

/// Step of the per-lead scales of [`BandScales`] (per scored point of that lead).
pub const LEAD_ADAPT: f64 = 0.1;
/// Range of each scale of [`BandScales`].
const SCALE_RANGE: (f64, f64) = (0.2, 20.0);

/// Adaptive conformal scales of the 90 % band: the radius at lead `k` is multiplied by
/// `scale(k)`, the product of a scale common to every lead and one of lead `k` alone. After each
/// scored point at lead `k` both move by `exp(γ (miss − 0.1))` (γ = the caller's step for the
/// common scale, [`LEAD_ADAPT`] for the lead's): the common one follows a change of every lead's
/// errors within a few forecasts, the lead's own one the shape over the leads (errors at 2 s often
/// grow faster than the calibration at 0.5 s does), so the miss rate tracks 10 % at each lead.
#[derive(Clone, Debug)]
pub struct BandScales {
    common: f64,
    lead: Vec<f64>,
}

impl Default for BandScales {
    fn default() -> Self {
        Self {
            common: 1.0,
            lead: Vec::new(),
        }
    }
}

impl BandScales {
    /// Records whether the error at lead `k` fell outside its 90 % radius; `gamma` is the common
    /// scale's step (`band_adapt`).
    pub fn update(&mut self, k: usize, miss: bool, gamma: f64) {
        let m = if miss { 1.0 } else { 0.0 };
        let step = |s: f64, g: f64| (s * (g * (m - 0.1)).exp()).clamp(SCALE_RANGE.0, SCALE_RANGE.1);
        self.common = step(self.common, gamma);
        if self.lead.len() <= k {
            self.lead.resize(k + 1, 1.0);
        }
        self.lead[k] = step(self.lead[k], LEAD_ADAPT);
    }

    /// The factor on the 90 % radius at lead `k` (within the range of one scale).
    pub fn scale(&self, k: usize) -> f64 {
        (self.common * self.lead.get(k).copied().unwrap_or(1.0)).clamp(SCALE_RANGE.0, SCALE_RANGE.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_by_selection_equal_those_of_the_sorted_values_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let sorted = |v: &[f64], q: f64| {
            let mut s = v.to_vec();
            s.sort_by(f64::total_cmp);
            let x = q * (s.len() - 1) as f64;
            let (i, f) = (x.floor() as usize, x - x.floor());
            if i + 1 < s.len() {
                s[i] * (1.0 - f) + s[i + 1] * f
            } else {
                s[i]
            }
        };
        for n in 1..70 {
            // with repeated values (rounded draws) and both signs
            let v: Vec<f64> = (0..n)
                .map(|_| {
                    (rng.gen_range(-5.0..5.0f64) * 4.0).round() / 4.0 + rng.gen_range(0.0..1e-3)
                })
                .collect();
            let mut w = v.clone();
            let got = quantiles_of(&mut w, [0.0, 0.1, 0.5, 0.9, 1.0]);
            for (g, q) in got.iter().zip([0.0, 0.1, 0.5, 0.9, 1.0]) {
                assert_eq!(g.to_bits(), sorted(&v, q).to_bits(), "n {n} q {q}");
            }
        }
        assert_eq!(quantiles_of(&mut [], [0.5]), [0.0]);
    }

    #[test]
    fn kept_order_quantiles_equal_the_selected_ones_past_the_cap() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut le = LeadErrors::new(40);
        for i in 0..500 {
            let k = i % 3;
            // repeated values, and ±0
            let e = (rng.gen_range(0.0..3.0f64) * 4.0).round() / 4.0
                * if i % 11 == 0 { -0.0 } else { 1.0 };
            le.push(k, e);
            let qs = [0.0, 0.1, 0.5, 0.9, 1.0];
            let mut v: Vec<f64> = le.bins[k].iter().copied().collect();
            let want = (v.len() >= MIN_ERRORS).then(|| quantiles_of(&mut v, qs));
            let got = le.quantiles(k, qs);
            assert_eq!(
                got.map(|g| g.map(f64::to_bits)),
                want.map(|w| w.map(f64::to_bits)),
                "{i}"
            );
        }
        assert_eq!(le.sorted[0].len(), 40);
    }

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

    #[test]
    fn a_lead_short_of_errors_borrows_the_longest_shorter_leads_scaled_by_the_lead_ratio() {
        let mut le = LeadErrors::new(10);
        le.prepare(0.1, 6);
        assert_eq!(le.quantiles_or_shorter(3, [0.5, 0.9]), None);
        // leads 0 and 1 have 5 errors, lead 3 two: lead 3 borrows lead 1's, times 4 / 2
        for i in 0..5 {
            le.push(0, 10.0 + i as f64);
            le.push(1, i as f64);
        }
        le.push(3, 50.0);
        le.push(3, 60.0);
        let own = le.quantiles(1, [0.5, 0.9]).unwrap();
        assert_eq!(le.quantiles_or_shorter(1, [0.5, 0.9]), Some(own));
        assert_eq!(
            le.quantiles_or_shorter(3, [0.5, 0.9]),
            Some(own.map(|x| x * 2.0))
        );
        // past the bins too (a longer request than any error yet)
        assert_eq!(le.quantiles_or_shorter(8, [0.5]), Some([own[0] * 4.5]));
        // lead 3 with enough of its own uses them
        for _ in 0..3 {
            le.push(3, 55.0);
        }
        assert_eq!(
            le.quantiles_or_shorter(3, [0.5, 0.9]),
            le.quantiles(3, [0.5, 0.9])
        );
        assert_eq!(le.quantiles_or_shorter(3, [0.5]), Some([55.0]));
    }

    /// Errors at lead 0 always inside a fixed radius, at lead 1 lognormal with a spread the
    /// radius does not know: the scales bring each lead's miss rate to about 10 %.
    #[test]
    fn band_scales_calibrate_each_lead_to_ten_percent_misses() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut sc = BandScales::default();
        let (mut n, mut miss) = ([0usize; 2], [0usize; 2]);
        for i in 0..20_000 {
            let errs = [
                0.5 * rng.gen::<f64>(),
                (2.0 * (rng.gen::<f64>() - 0.5)).exp() * 3.0,
            ];
            for (k, e) in errs.into_iter().enumerate() {
                let r = sc.scale(k);
                if i >= 5_000 {
                    n[k] += 1;
                    miss[k] += (e > r) as usize;
                }
                sc.update(k, e > r, 0.02);
            }
        }
        for k in 0..2 {
            let rate = miss[k] as f64 / n[k] as f64;
            assert!((0.08..0.12).contains(&rate), "lead {k}: miss rate {rate}");
        }
        assert!(sc.scale(1) > 2.0 * sc.scale(0), "{sc:?}");
    }
}

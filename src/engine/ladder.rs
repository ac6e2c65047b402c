//! The window ladder: the fitting window's length chosen by the data at every refit.
//!
//! No fixed window length serves both regimes an obstacle lives in: a steady turn is identified
//! best from several seconds of samples (the noise averages out over a long window), a manoeuvre
//! only from the samples since it began. The ladder fits the model on a geometric series of nested
//! windows ([`rungs`]: `window_min_s`, `window_min_s · ratio`, …, up to `window_max_s`, each one
//! only once the history spans it) and keeps forecasting with each of them.
//!
//! [`LeadScorer`] scores every rung's forecast, and the CV / CA / still fallbacks', against each
//! sample as it arrives, at every lead up to `score_horizon_s` that the sample reaches: the truth
//! at a forecast time is the linear interpolation between the two samples around it. A slot's
//! score is the geometric mean of two mean squared errors (m², summed over the axes) over the
//! scored points: one with each point weighted by `exp(−age / memory_s)`, `age` being the time
//! since that point was scored, and one with the longer memory [`SLOW_MEMORY`] × `memory_s`. The
//! short memory makes a candidate that stops predicting the samples lose its weight within samples
//! of the change, not one `score_horizon_s` later; the long one keeps a few seconds of record, so
//! that a candidate's weight does not follow each second's luck (either memory alone forecast
//! worse on the tuning set of `scripts/split.json`). Long leads (where the candidates differ most)
//! count as much as short ones. The same sums are also kept per lead bucket
//! ([`LEAD_BUCKETS`] equal parts of the scored lead, [`LeadScorer::score_bucket`]): a candidate
//! can forecast the next tenths of a second best and the next second worst, and the blend weighs
//! each lead of its path by the scores at that lead.
//!
//! The forecaster emits the best-scored rung's model (`forecaster.rs`); its score and the
//! fallbacks' are the choice's scores.

use super::window::truth_between;
use super::Sample;
use std::collections::VecDeque;

/// Most rungs of a ladder (bounds the work of one refit).
pub const MAX_RUNGS: usize = 8;

/// The window lengths of the ladder (s): `min_s · ratioᵏ` for k = 0, 1, … while below `max_s`,
/// then `max_s` itself (a last rung closer than 10 % to the previous one replaces it), at most
/// [`MAX_RUNGS`]. `min_s > 0`, `max_s ≥ min_s` and `ratio > 1` are assumed (validated config).
pub fn rungs(min_s: f64, max_s: f64, ratio: f64) -> Vec<f64> {
    let mut out = vec![min_s];
    let mut w = min_s;
    while out.len() < MAX_RUNGS {
        w *= ratio;
        if !(w < max_s * 0.999) {
            break;
        }
        out.push(w);
    }
    let last = *out.last().unwrap_or(&min_s);
    if max_s > last * 1.1 {
        if out.len() == MAX_RUNGS {
            out.pop();
        }
        out.push(max_s);
    } else if out.len() > 1 {
        let n = out.len();
        out[n - 1] = max_s;
    }
    out
}

/// Most rungs whose model is fitted at one refit (the work of a refit is bounded by this count).
pub const MAX_FITS_PER_REFIT: usize = 4;

/// Which of the `avail` rungs get their model fitted at refit number `turn`: the preferred rung
/// (the best-scored one, which the forecast uses) and its two neighbours, its likeliest
/// challengers, plus one more in rotation, so that every rung is refitted at least every
/// `avail - 3` refits and keeps being scored. All of them while `avail` ≤ [`MAX_FITS_PER_REFIT`].
pub fn fit_set(avail: usize, preferred: usize, turn: usize) -> Vec<bool> {
    let mut set = vec![avail <= MAX_FITS_PER_REFIT; avail];
    if avail <= MAX_FITS_PER_REFIT {
        return set;
    }
    for k in [preferred.wrapping_sub(1), preferred, preferred + 1] {
        if k < avail {
            set[k] = true;
        }
    }
    let others: Vec<usize> = (0..avail).filter(|&k| !set[k]).collect();
    let extra = MAX_FITS_PER_REFIT - set.iter().filter(|&&f| f).count();
    for i in 0..extra.min(others.len()) {
        set[others[(turn * extra + i) % others.len()]] = true;
    }
    set
}

/// Refits apart of the full (τ, ν) searches of a rung that is not preferred (it searches only
/// its last full search's picks in between; the preferred rung always searches the whole grid).
pub const FULL_GRID_EVERY: usize = 5;

/// True when rung `k` searches the whole (τ, ν) grid at refit number `turn` (staggered over the
/// rungs).
pub fn full_grid_turn(turn: usize, k: usize) -> bool {
    (turn + k) % FULL_GRID_EVERY == 0
}

/// Most samples a rung's fit uses: a longer window is thinned to every k-th sample (the newest
/// kept), which bounds the work of a rung by this count whatever the window's length or the rate.
pub const MAX_FIT_SAMPLES: usize = 200;

/// `samples` (and their outlier flags) thinned to at most `max_n` (≥ 2): every k-th sample
/// counting back from the newest, `k = ⌈len / max_n⌉`.
pub fn thin(samples: Vec<Sample>, flags: Vec<bool>, max_n: usize) -> (Vec<Sample>, Vec<bool>) {
    let n = samples.len();
    let max_n = max_n.max(2);
    if n <= max_n {
        return (samples, flags);
    }
    let k = n.div_ceil(max_n);
    // the kept positions: those a multiple of k before the newest
    let kept = || ((n - 1) % k..n).step_by(k);
    let s = kept().map(|i| samples[i]).collect();
    let f = kept()
        .map(|i| flags.get(i).copied().unwrap_or(false))
        .collect();
    (s, f)
}

#[derive(Clone, Debug)]
struct Pending {
    /// Absolute forecast times within the scored lead, s.
    t: Vec<f64>,
    /// One path per slot (None where the slot had none), absolute m, as long as `t`.
    paths: Vec<Option<Vec<[f64; 3]>>>,
    /// Next point to score.
    next: usize,
    /// The forecast's origin, s.
    origin: f64,
}

/// Lead buckets of [`LeadScorer::score_bucket`]: equal parts of the scored lead. Chosen on the
/// tuning sets (`scripts/split.json`'s; the simulator recordings of `scripts/sim_tuning.sh`): 2, 3,
/// 4 and 8 buckets gave 0.5244 / 0.800, 0.5249 / 0.799, 0.5256 / 0.799 and 0.5273 (against 0.5292 /
/// 0.804 with whole-lead weights); 3 is the best on both together.
pub const LEAD_BUCKETS: usize = 3;

/// Fewest (decayed) scored points in a lead bucket before a slot has a score there: a bucket's
/// few points early in a track would swing the blend's weights at that lead (at 1.5 points, as for
/// the whole-lead scores, UAV_takeoff_new went 1.02 → 1.10 × its best peer; with 4 buckets and each
/// step weighted by its own bucket's scores the tuning set scored 0.5266 at 1.5, 0.5263 at 5 and
/// 0.5268 at 10 points, against 0.5292 with whole-lead weights).
pub const MIN_BUCKET_POINTS: f64 = 5.0;

/// Scores of candidate paths on the samples that already arrived (see the module doc).
#[derive(Clone, Debug)]
pub struct LeadScorer {
    slots: usize,
    memory_s: f64,
    pending: VecDeque<Pending>,
    /// Per slot: decayed sum of squared errors (m²) and decayed number of points, with the
    /// memory `memory_s`, and with [`SLOW_MEMORY`] × `memory_s`.
    sums: Vec<[(f64, f64); 2]>,
    /// Per slot and lead bucket: the sums of `sums` over that bucket's points alone.
    bucket_sums: Vec<[[(f64, f64); 2]; LEAD_BUCKETS]>,
    /// The scored lead of the latest forecast registered, s.
    lead_s: f64,
    /// Per slot: the time (s) from which its score counts every lead, i.e. the origin of its
    /// first registered path plus the scored lead; `None` before it had a path.
    full_from: Vec<Option<f64>>,
    /// Origin of the first forecast registered since the last [`LeadScorer::clear`], s.
    first_origin: Option<f64>,
    last: Option<Sample>,
}

/// The long memory of a [`LeadScorer`], as a multiple of its short one (chosen on the tuning set
/// of `scripts/split.json`: 4, 8 and 16 scored alike there).
pub const SLOW_MEMORY: f64 = 8.0;

/// Most pending forecasts kept (the oldest is dropped).
const MAX_PENDING: usize = 128;

/// Fewest (decayed) scored points before a slot has a score.
const MIN_POINTS: f64 = 1.5;

impl LeadScorer {
    /// A scorer of `slots` candidates forgetting with time constant `memory_s` (s).
    pub fn new(slots: usize, memory_s: f64) -> Self {
        Self {
            slots,
            memory_s,
            pending: VecDeque::new(),
            sums: vec![[(0.0, 0.0); 2]; slots],
            bucket_sums: vec![[[(0.0, 0.0); 2]; LEAD_BUCKETS]; slots],
            lead_s: 1.0,
            full_from: vec![None; slots],
            first_origin: None,
            last: None,
        }
    }

    /// Forgets every pending forecast and every score (after a gap or a reset).
    pub fn clear(&mut self) {
        self.pending.clear();
        self.sums.iter_mut().for_each(|s| *s = [(0.0, 0.0); 2]);
        self.bucket_sums
            .iter_mut()
            .for_each(|s| *s = [[(0.0, 0.0); 2]; LEAD_BUCKETS]);
        self.full_from.iter_mut().for_each(|s| *s = None);
        self.first_origin = None;
        self.last = None;
    }

    /// Registers a forecast: absolute times `t` (s, increasing) and one path per slot (`paths.len()`
    /// = the scorer's slots, each path as long as `t`); only the points up to `lead_s` after
    /// `origin` are kept.
    pub fn add(&mut self, origin: f64, t: &[f64], paths: &[Option<&[[f64; 3]]>], lead_s: f64) {
        debug_assert_eq!(paths.len(), self.slots, "one path (or None) per slot");
        let n = t
            .iter()
            .take_while(|&&x| x - origin <= lead_s + 1e-9)
            .count();
        if n == 0 || paths.len() != self.slots {
            return;
        }
        if self.pending.len() >= MAX_PENDING {
            self.pending.pop_front();
        }
        let paths: Vec<Option<Vec<[f64; 3]>>> = paths
            .iter()
            .map(|p| p.filter(|p| p.len() >= n).map(|p| p[..n].to_vec()))
            .collect();
        self.first_origin.get_or_insert(origin);
        self.lead_s = lead_s;
        for (from, p) in self.full_from.iter_mut().zip(&paths) {
            if from.is_none() && p.is_some() {
                *from = Some(t[n - 1]);
            }
        }
        self.pending.push_back(Pending {
            t: t[..n].to_vec(),
            paths,
            next: 0,
            origin,
        });
    }

    /// Scores the pending forecasts against an accepted sample (times must increase; others are
    /// ignored).
    pub fn observe(&mut self, s: Sample) {
        let Some(prev) = self.last.replace(s) else {
            return;
        };
        let dt = s.t - prev.t;
        if !(dt > 0.0) {
            self.last = Some(prev);
            return;
        }
        let decay = [
            (-dt / self.memory_s).exp(),
            (-dt / (self.memory_s * SLOW_MEMORY)).exp(),
        ];
        for pair in self
            .sums
            .iter_mut()
            .chain(self.bucket_sums.iter_mut().flatten())
        {
            for ((sq, w), d) in pair.iter_mut().zip(decay) {
                *sq *= d;
                *w *= d;
            }
        }
        let lead_s = self.lead_s;
        for pf in self.pending.iter_mut() {
            while pf.next < pf.t.len() && pf.t[pf.next] <= s.t {
                let tk = pf.t[pf.next];
                if tk >= prev.t {
                    let truth = truth_between(&prev, &s, tk);
                    let b = bucket_of(tk - pf.origin, lead_s);
                    let slots = self.sums.iter_mut().zip(self.bucket_sums.iter_mut());
                    for ((sum, by_lead), path) in slots.zip(&pf.paths) {
                        if let Some(path) = path {
                            let d2: f64 =
                                (0..3).map(|i| (path[pf.next][i] - truth[i]).powi(2)).sum();
                            if d2.is_finite() {
                                for (sq, w) in sum.iter_mut().chain(by_lead[b].iter_mut()) {
                                    *sq += d2;
                                    *w += 1.0;
                                }
                            }
                        }
                    }
                }
                pf.next += 1;
            }
        }
        self.pending.retain(|pf| pf.next < pf.t.len());
    }

    /// The score of `slot` (m²): the geometric mean of its mean squared errors decayed with the
    /// short and with the long memory (see the module doc); `None` before enough points, and
    /// before the truth has reached the last lead of the slot's first path (until then only its
    /// short leads are scored, and its score would not compare with the other slots'), except
    /// with `partial = Some(min_lead_s)` for a slot registered with the first forecast since the
    /// last [`clear`], once the truth has reached `min_lead_s` of that forecast's lead: those slots
    /// have been scored on the same points from the start. (Over the first few tenths of a second
    /// of lead every smooth candidate looks alike; their differences grow with lead.)
    ///
    /// [`clear`]: LeadScorer::clear
    pub fn score(&self, slot: usize, partial: Option<f64>) -> Option<f64> {
        let sums = *self.sums.get(slot)?;
        let from = self.full_from[slot]?;
        let first = self
            .full_from
            .iter()
            .flatten()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let last = self.last?.t;
        let reached = |min: f64| self.first_origin.is_some_and(|o| last - o >= min - 1e-9);
        let full = from <= last || (partial.is_some_and(reached) && from == first);
        full.then(|| memories_mean(sums, MIN_POINTS)).flatten()
    }

    /// [`LeadScorer::score`] over the points of lead bucket `b` alone (m²): `None` where the slot
    /// has no score or that bucket fewer than [`MIN_BUCKET_POINTS`] points.
    pub fn score_bucket(&self, slot: usize, b: usize, partial: Option<f64>) -> Option<f64> {
        self.score(slot, partial)?;
        memories_mean(*self.bucket_sums.get(slot)?.get(b)?, MIN_BUCKET_POINTS)
    }
}

/// The geometric mean of the short and the long memory's mean squared errors of `sums` (decayed
/// sums of squared errors and of points), once the short one has `min_points` points (the long
/// one holds at least as many).
fn memories_mean([(sq, w), (sq_slow, w_slow)]: [(f64, f64); 2], min_points: f64) -> Option<f64> {
    (w >= min_points && w_slow > 0.0).then(|| (sq / w * (sq_slow / w_slow)).sqrt())
}

/// The lead bucket (`0..LEAD_BUCKETS`) of lead `lead` (s) over the scored lead `lead_s`: bucket
/// `b` holds the leads in `(b, b + 1] · lead_s / LEAD_BUCKETS`, the first also those below, the last
/// those beyond.
pub fn bucket_of(lead: f64, lead_s: f64) -> usize {
    let x = (lead / lead_s.max(1e-9) * LEAD_BUCKETS as f64).ceil() - 1.0;
    x.clamp(0.0, (LEAD_BUCKETS - 1) as f64) as usize
}

/// The blend's weights at lead `lead` (s) from the per-bucket weights `by_bucket` (each summing to
/// 1, `None` where a bucket has none), written into `out`: linear between the buckets' centres,
/// those of the first bucket below its centre and of the last one beyond its centre (also past
/// `lead_s`, where no lead is scored: the longest scored leads are the best evidence there).
/// `false` (and `out` empty) where a bucket it needs has none.
pub fn weights_at(
    by_bucket: &[Option<Vec<f64>>],
    lead: f64,
    lead_s: f64,
    out: &mut Vec<f64>,
) -> bool {
    out.clear();
    let nb = by_bucket.len();
    if nb == 0 {
        return false;
    }
    let x = lead / lead_s.max(1e-9) * nb as f64 - 0.5;
    let held = if !(x > 0.0) {
        Some(0)
    } else if x >= (nb - 1) as f64 {
        Some(nb - 1)
    } else {
        None
    };
    if let Some(i) = held {
        return match &by_bucket[i] {
            Some(w) => {
                out.extend_from_slice(w);
                true
            }
            None => false,
        };
    }
    let i = x.floor() as usize;
    let fr = x - i as f64;
    match (&by_bucket[i], &by_bucket[i + 1]) {
        (Some(a), Some(b)) if a.len() == b.len() => {
            out.extend(a.iter().zip(b).map(|(a, b)| a * (1.0 - fr) + b * fr));
            true
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rungs_are_geometric_and_end_at_the_maximum() {
        assert_eq!(rungs(0.5, 8.0, 2.0), vec![0.5, 1.0, 2.0, 4.0, 8.0]);
        assert_eq!(rungs(0.5, 8.0, 1.5).len(), 8);
        assert_eq!(rungs(0.5, 6.0, 2.0), vec![0.5, 1.0, 2.0, 4.0, 6.0]);
        assert_eq!(rungs(0.5, 4.2, 2.0), vec![0.5, 1.0, 2.0, 4.2]);
        assert_eq!(rungs(1.0, 1.0, 2.0), vec![1.0]);
        let many = rungs(0.01, 100.0, 1.5);
        assert_eq!(many.len(), MAX_RUNGS);
        assert_eq!(*many.last().unwrap(), 100.0);
        assert!(many.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn leads_fall_in_equal_buckets_and_weights_run_between_their_centres() {
        let nb = LEAD_BUCKETS as f64;
        let b = |lead| bucket_of(lead, 1.0);
        for k in 0..LEAD_BUCKETS {
            let (lo, hi) = (k as f64 / nb, (k + 1) as f64 / nb);
            assert_eq!((b(lo + 1e-6), b(hi)), (k, k), "bucket {k}: ({lo}, {hi}]");
        }
        assert_eq!(b(0.0), 0);
        let last = LEAD_BUCKETS - 1;
        assert_eq!(
            (b(7.0), b(f64::NAN)),
            (last, 0),
            "beyond the lead: the last; no lead: the first"
        );
        let weights_at = |by: &[Option<Vec<f64>>], lead, lead_s| {
            let mut out = Vec::new();
            weights_at(by, lead, lead_s, &mut out).then_some(out)
        };
        let w = |a: f64| Some(vec![a, 1.0 - a]);
        let by = [w(1.0), w(0.6), w(0.2), w(0.0)];
        let at = |lead| weights_at(&by, lead, 1.0).unwrap();
        // below the first centre (0.125 s) and beyond the last (0.875 s): held
        assert_eq!(at(0.05), vec![1.0, 0.0]);
        assert_eq!(at(0.875), vec![0.0, 1.0]);
        assert_eq!(
            at(2.0),
            vec![0.0, 1.0],
            "past the scored lead: the longest leads' weights"
        );
        // halfway between the first two centres
        let mid = at(0.25);
        assert!((mid[0] - 0.8).abs() < 1e-12 && (mid[0] + mid[1] - 1.0).abs() < 1e-12);
        // a bucket without weights: none where it is needed, the others still
        let gap = [w(1.0), None, w(0.2), w(0.0)];
        assert_eq!(weights_at(&gap, 0.25, 1.0), None);
        let late = weights_at(&gap, 0.7, 1.0).expect("buckets 2 and 3 have weights");
        assert!(
            (late[0] - 0.14).abs() < 1e-12 && (late[1] - 0.86).abs() < 1e-12,
            "{late:?}"
        );
        assert_eq!(weights_at(&[], 0.5, 1.0), None);
    }

    #[test]
    fn a_slot_exact_at_short_leads_scores_best_there_and_worst_at_long_ones() {
        // truth x = t; slot 0 right for 0.5 s then 0.2 m off, slot 1 always 0.1 m off
        let mut sc = LeadScorer::new(2, 1.0);
        sc.observe(Sample::new(0.0, [0.0; 3]));
        let mut next = 0.1;
        for k in 1..=60 {
            let x = 0.1 * k as f64;
            if x >= next - 1e-9 {
                let t: Vec<f64> = (1..=10).map(|j| x + 0.1 * j as f64).collect();
                let short: Vec<[f64; 3]> = t
                    .iter()
                    .map(|&u| [u, if u - x <= 0.5 + 1e-9 { 0.0 } else { 0.2 }, 0.0])
                    .collect();
                let off: Vec<[f64; 3]> = t.iter().map(|&u| [u, 0.1, 0.0]).collect();
                sc.add(x, &t, &[Some(&short), Some(&off)], 1.0);
                next += 0.1;
            }
            sc.observe(Sample::new(x + 1e-3, [x + 1e-3, 0.0, 0.0]));
        }
        let (s0, s1) = (sc.score(0, None).unwrap(), sc.score(1, None).unwrap());
        let b = |slot, k| sc.score_bucket(slot, k, None).unwrap();
        // the first bucket's leads are at most 0.5 s, the last one's beyond 0.5 s
        assert!(LEAD_BUCKETS >= 2);
        let l = LEAD_BUCKETS - 1;
        assert!(b(0, 0) < 1e-4, "{}", b(0, 0));
        assert!((b(0, l) - 0.04).abs() < 1e-3 && (b(1, l) - 0.01).abs() < 1e-3);
        assert!(b(0, 0) < b(1, 0) && b(0, l) > b(1, l));
        // the whole-lead score mixes the two
        assert!(s0 > b(0, 0) && s0 < b(0, l) && (s1 - 0.01).abs() < 1e-3);
        // a new scorer: too few points in a bucket, no score there
        let mut fresh = LeadScorer::new(1, 1.0);
        fresh.observe(Sample::new(0.0, [0.0; 3]));
        assert_eq!(fresh.score_bucket(0, 0, None), None);
    }

    #[test]
    fn the_slot_that_predicts_the_arriving_samples_scores_best_within_samples() {
        let mut sc = LeadScorer::new(2, 1.0);
        sc.observe(Sample::new(0.0, [0.0; 3]));
        // truth x = t; slot 0 exact, slot 1 0.1 m off in y
        let t: Vec<f64> = (1..=20).map(|k| 0.1 * k as f64).collect();
        let exact: Vec<[f64; 3]> = t.iter().map(|&x| [x, 0.0, 0.0]).collect();
        let off: Vec<[f64; 3]> = t.iter().map(|&x| [x, 0.1, 0.0]).collect();
        sc.add(0.0, &t, &[Some(&exact), Some(&off)], 1.0);
        assert_eq!(sc.score(0, None), None);
        for k in 1..=3 {
            let x = 0.1 * k as f64;
            sc.observe(Sample::new(x, [x, 0.0, 0.0]));
        }
        // a slot's first path counts once the truth reaches its last lead (1 s): until then
        // only its short leads were scored
        assert_eq!(sc.score(0, None), None);
        for k in 4..=10 {
            let x = 0.1 * k as f64;
            sc.observe(Sample::new(x, [x, 0.0, 0.0]));
        }
        assert!(sc.score(0, None).unwrap() < 1e-20);
        assert!((sc.score(1, None).unwrap() - 0.01).abs() < 1e-12);
        // a new forecast is scored from its first point on: within samples
        let t2: Vec<f64> = (11..=30).map(|k| 0.1 * k as f64).collect();
        let bad: Vec<[f64; 3]> = t2.iter().map(|&x| [x, 1.0, 0.0]).collect();
        let good: Vec<[f64; 3]> = t2.iter().map(|&x| [x, 0.0, 0.0]).collect();
        sc.add(1.0, &t2, &[Some(&bad), Some(&good)], 1.0);
        for k in 11..=13 {
            let x = 0.1 * k as f64;
            sc.observe(Sample::new(x, [x, 0.0, 0.0]));
        }
        assert!(sc.score(0, None).unwrap() > sc.score(1, None).unwrap());
        // points beyond the scored lead (1 s) are not kept
        for k in 14..=30 {
            let x = 0.1 * k as f64;
            sc.observe(Sample::new(x, [x, 0.0, 0.0]));
        }
        assert_eq!(sc.pending.len(), 0);
        // memory: scores decay away, and a reset forgets them
        sc.clear();
        assert_eq!(sc.score(1, None), None);
    }

    /// Errors 0.1 m off for a second, then 0.3 m: the score is the geometric mean of the two
    /// decayed means, each point weighted by exp(−age / memory), the short and the long one.
    #[test]
    fn a_score_is_the_geometric_mean_of_the_short_and_the_long_memorys_mean_squared_errors() {
        let mem = 0.5;
        let mut sc = LeadScorer::new(1, mem);
        sc.observe(Sample::new(0.0, [0.0; 3]));
        let (dt, n) = (0.02, 150);
        let off = |t: f64| if t <= 1.0 { 0.1 } else { 0.3 };
        // one forecast per sample, one lead (the next sample), off by `off` along y
        let mut points = Vec::new();
        for k in 1..=n {
            let t = dt * k as f64;
            let at = [t];
            let path = [[t, off(t), 0.0]];
            sc.add(t - dt, &at, &[Some(&path)], 1.0);
            sc.observe(Sample::new(t, [t, 0.0, 0.0]));
            points.push((t, off(t) * off(t)));
        }
        let now = dt * n as f64;
        let mean = |m: f64| {
            let (sq, w) = points.iter().fold((0.0, 0.0), |(sq, w), &(t, e2)| {
                let wt = (-(now - t) / m).exp();
                (sq + wt * e2, w + wt)
            });
            sq / w
        };
        let want = (mean(mem) * mean(mem * SLOW_MEMORY)).sqrt();
        let got = sc.score(0, None).expect("scored");
        assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
        // between the two memories' means: the short one is nearly 0.09, the long one less
        assert!(mean(mem * SLOW_MEMORY) < got && got < mean(mem), "{got}");
    }

    #[test]
    fn partial_scores_only_for_the_first_forecasts_slots() {
        let mut sc = LeadScorer::new(2, 1.0);
        sc.observe(Sample::new(0.0, [0.0; 3]));
        let t: Vec<f64> = (1..=10).map(|k| 0.1 * k as f64).collect();
        let exact: Vec<[f64; 3]> = t.iter().map(|&x| [x, 0.0, 0.0]).collect();
        // slot 1 has no path in the first forecast
        sc.add(0.0, &t, &[Some(&exact), None], 1.0);
        for k in 1..=3 {
            let x = 0.1 * k as f64;
            sc.observe(Sample::new(x, [x, 0.0, 0.0]));
        }
        let t2: Vec<f64> = (4..=13).map(|k| 0.1 * k as f64).collect();
        let p2: Vec<[f64; 3]> = t2.iter().map(|&x| [x, 0.0, 0.0]).collect();
        sc.add(0.3, &t2, &[Some(&p2), Some(&p2)], 1.0);
        for k in 4..=6 {
            let x = 0.1 * k as f64;
            sc.observe(Sample::new(x, [x, 0.0, 0.0]));
        }
        // truth has reached 0.6 s of the first forecast's 1 s: slot 0 has a partial score,
        // slot 1 (registered later, scored on fewer and shorter leads) none, and no full scores
        assert!(sc.score(0, Some(0.0)).unwrap() < 1e-20);
        assert_eq!(sc.score(0, None), None);
        assert_eq!(sc.score(1, Some(0.0)), None);
        for k in 7..=14 {
            let x = 0.1 * k as f64;
            sc.observe(Sample::new(x, [x, 0.0, 0.0]));
        }
        assert!(sc.score(1, Some(0.0)).is_some() && sc.score(1, None).is_some());
    }

    #[test]
    fn partial_scores_wait_for_their_minimum_lead() {
        let mut sc = LeadScorer::new(1, 1.0);
        sc.observe(Sample::new(0.0, [0.0; 3]));
        let t: Vec<f64> = (1..=10).map(|k| 0.1 * k as f64).collect();
        let p: Vec<[f64; 3]> = t.iter().map(|&x| [x, 0.0, 0.0]).collect();
        sc.add(0.0, &t, &[Some(&p)], 1.0);
        for k in 1..=3 {
            let x = 0.1 * k as f64;
            sc.observe(Sample::new(x, [x, 0.0, 0.0]));
        }
        // 0.3 s of the first forecast's lead reached
        assert!(sc.score(0, Some(0.3)).is_some());
        assert_eq!(sc.score(0, Some(0.5)), None);
        sc.observe(Sample::new(0.5, [0.5, 0.0, 0.0]));
        assert!(sc.score(0, Some(0.5)).is_some());
        assert_eq!(sc.score(0, None), None);
    }

    #[test]
    fn thinning_keeps_the_newest_sample_and_bounds_the_count() {
        let s: Vec<Sample> = (0..1000).map(|i| Sample::new(i as f64, [0.0; 3])).collect();
        let f = vec![false; 1000];
        let (t, g) = thin(s.clone(), f.clone(), 120);
        assert!(t.len() <= 120 && t.len() >= 100, "{}", t.len());
        assert_eq!(t.len(), g.len());
        assert_eq!(t.last().unwrap().t, 999.0);
        assert!(t.windows(2).all(|w| w[1].t - w[0].t == 9.0));
        let (u, _) = thin(s[..50].to_vec(), f[..50].to_vec(), 120);
        assert_eq!(u.len(), 50);
        // every k-th sample counting back from the newest, k = ⌈len / max_n⌉, flags alongside
        let f: Vec<bool> = (0..1000).map(|i| i % 7 == 0).collect();
        for (n, max_n) in [
            (1000usize, 120usize),
            (999, 200),
            (201, 200),
            (400, 200),
            (401, 2),
        ] {
            let k = n.div_ceil(max_n);
            let want: Vec<usize> = (0..n).filter(|i| (n - 1 - i) % k == 0).collect();
            let (t, g) = thin(s[..n].to_vec(), f[..n].to_vec(), max_n);
            assert_eq!(t.iter().map(|x| x.t as usize).collect::<Vec<_>>(), want);
            assert_eq!(g, want.iter().map(|&i| f[i]).collect::<Vec<_>>());
        }
    }

    #[test]
    fn old_errors_are_forgotten_with_the_memory_time_constant() {
        let mut sc = LeadScorer::new(1, 0.5);
        sc.observe(Sample::new(0.0, [0.0; 3]));
        let t = [0.1, 0.2, 0.3];
        let bad = [[1.0, 0.0, 0.0]; 3];
        sc.add(0.0, &t, &[Some(&bad)], 0.3);
        for k in 1..=3 {
            sc.observe(Sample::new(0.1 * k as f64, [0.0; 3]));
        }
        assert!((sc.score(0, None).unwrap() - 1.0).abs() < 1e-12);
        // new exact forecasts over the next 3 s: the old misses weigh exp(-6) of new points
        for j in 0..30 {
            let o = 0.3 + 0.1 * j as f64;
            let t = [o + 0.1];
            sc.add(o, &t, &[Some(&[[0.0; 3]])], 1.0);
            sc.observe(Sample::new(o + 0.1, [0.0; 3]));
        }
        assert!(sc.score(0, None).unwrap() < 0.05, "{:?}", sc.score(0, None));
    }

    #[test]
    fn fit_set_fits_the_preferred_rung_its_neighbours_and_every_rung_in_turn() {
        assert_eq!(fit_set(3, 1, 0), vec![true; 3]);
        assert_eq!(fit_set(4, 0, 7), vec![true; 4]);
        let mut seen = [0usize; 7];
        for turn in 0..4 {
            let set = fit_set(7, 3, turn);
            assert_eq!(set.iter().filter(|&&f| f).count(), MAX_FITS_PER_REFIT);
            assert!(set[2] && set[3] && set[4], "{set:?}");
            for (k, &f) in set.iter().enumerate() {
                seen[k] += f as usize;
            }
        }
        // the four others rotate: each is fitted once in four refits
        assert_eq!(seen, [1, 1, 4, 4, 4, 1, 1]);
        // at the ends of the ladder the missing neighbour's place goes to the rotation
        let set = fit_set(7, 0, 0);
        assert!(set[0] && set[1]);
        assert_eq!(set.iter().filter(|&&f| f).count(), MAX_FITS_PER_REFIT);
    }
}

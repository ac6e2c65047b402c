//! The elastic moving window (thesis Algorithm 2) and the scoring of forecasts as the truth arrives.
//!
//! [`ElasticWindow`]: starts at `window_min_s`; each time a forecast's RMSE is final, the window
//! is multiplied by `window_grow` (1.5) if that RMSE fell below the previous one and by
//! `window_shrink` (0.75) if it rose, **clamped** to `[window_min_s, window_max_s]` (the thesis code
//! checks the bounds before scaling, so it can leave them).
//!
//! [`Scorer`]: every forecast is kept as *pending* with its candidate paths (slot 0 the emitted
//! one, then model / CV / CA when they existed). Each accepted sample scores the forecast points it
//! brackets: the truth at a forecast time is the linear interpolation between the two samples around
//! it. A forecast's RMSE over the points up to `score_horizon_s` (sqrt of the mean over points and
//! axes of the squared error, as the thesis) is final once the truth has passed that lead; the
//! pending forecast is dropped once the truth has passed its last point (or after a gap / reset).
//! Per-lead errors of the emitted path feed the calibrated bands (`band.rs`).

use super::Sample;
use std::collections::VecDeque;

/// Algorithm 2.
#[derive(Clone, Debug, PartialEq)]
pub struct ElasticWindow {
    min: f64,
    max: f64,
    grow: f64,
    shrink: f64,
    w: f64,
    prev: Option<f64>,
}

impl ElasticWindow {
    /// A window starting at `min` s.
    pub fn new(min: f64, max: f64, grow: f64, shrink: f64) -> Self {
        Self {
            min,
            max: max.max(min),
            grow,
            shrink,
            w: min,
            prev: None,
        }
    }

    /// Current length, s.
    pub fn length(&self) -> f64 {
        self.w
    }

    /// Feeds a final RMSE (m); returns the new length. Non-finite RMSEs are ignored.
    pub fn update(&mut self, rmse: f64) -> f64 {
        if !rmse.is_finite() {
            return self.w;
        }
        if let Some(prev) = self.prev {
            if rmse > prev {
                self.w = (self.w * self.shrink).clamp(self.min, self.max);
            } else if rmse < prev {
                self.w = (self.w * self.grow).clamp(self.min, self.max);
            }
        }
        self.prev = Some(rmse);
        self.w
    }

    /// Back to the minimum, forgetting the last RMSE.
    pub fn reset(&mut self) {
        self.w = self.min;
        self.prev = None;
    }
}

/// The truth at `t` between two consecutive accepted samples (`a.t ≤ t ≤ b.t`, `a.t < b.t`):
/// their linear interpolation, m.
pub fn truth_between(a: &Sample, b: &Sample, t: f64) -> [f64; 3] {
    let w = (t - a.t) / (b.t - a.t);
    std::array::from_fn(|i| a.p[i] + w * (b.p[i] - a.p[i]))
}

/// Number of candidate slots per forecast: emitted, model, CV, CA, still, IMM.
pub const SLOTS: usize = 6;

#[derive(Clone, Debug)]
struct Pending {
    t: Vec<f64>,
    paths: [Option<Vec<[f64; 3]>>; SLOTS],
    next: usize,
    score_n: usize,
    sq: [f64; SLOTS],
    /// Points counted in `sq` so far.
    pts: usize,
    /// Forecast origin (one step before `t[0]`), s.
    origin: f64,
    done: bool,
    band: Vec<f64>,
    /// Per-lead difficulty scale (m) the band was normalised by.
    scale: Vec<f64>,
}

/// The final score of one forecast: RMSE per slot (None where the slot had no path).
#[derive(Clone, Debug, PartialEq)]
pub struct Scored {
    /// RMSE over the scored points, m, per slot.
    pub rmse: [Option<f64>; SLOTS],
}

/// Pending forecasts and their scoring.
#[derive(Clone, Debug, Default)]
pub struct Scorer {
    pending: VecDeque<Pending>,
    last: Option<Sample>,
}

const MAX_PENDING: usize = 256;

impl Scorer {
    /// An empty scorer.
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets all pending forecasts and the last sample (after a gap or a reset).
    pub fn clear(&mut self) {
        self.pending.clear();
        self.last = None;
    }

    /// Number of pending forecasts.
    pub fn pending(&self) -> usize {
        self.pending.len()
    }

    /// Registers a forecast: absolute times `t` and the slot paths; the first `score_n` points
    /// make its RMSE.
    pub fn add(
        &mut self,
        t: Vec<f64>,
        paths: [Option<Vec<[f64; 3]>>; SLOTS],
        score_n: usize,
        band: Vec<f64>,
        scale: Vec<f64>,
    ) {
        if t.is_empty() {
            return;
        }
        if self.pending.len() >= MAX_PENDING {
            self.pending.pop_front();
        }
        let score_n = score_n.clamp(1, t.len());
        let step = if t.len() >= 2 { t[1] - t[0] } else { 0.0 };
        let origin = t[0] - step;
        self.pending.push_back(Pending {
            t,
            paths,
            next: 0,
            score_n,
            sq: [0.0; SLOTS],
            pts: 0,
            origin,
            done: false,
            band,
            scale,
        });
    }

    /// Scores pending forecasts against an accepted sample. Appends final scores to `scored` and
    /// `(lead index, error distance m, band radius m, difficulty scale m)` of the emitted path to
    /// `lead_err` (the band radius and scale registered with the forecast at that lead, or +∞ / 1
    /// without one).
    pub fn observe(
        &mut self,
        s: Sample,
        scored: &mut Vec<Scored>,
        lead_err: &mut Vec<(usize, f64, f64, f64)>,
    ) {
        let Some(prev) = self.last.replace(s) else {
            return;
        };
        let dt = s.t - prev.t;
        if !(dt > 0.0) {
            return;
        }
        for pf in self.pending.iter_mut() {
            while pf.next < pf.t.len() && pf.t[pf.next] <= s.t {
                let tk = pf.t[pf.next];
                if tk >= prev.t {
                    let truth = truth_between(&prev, &s, tk);
                    if pf.next < pf.score_n {
                        pf.pts += 1;
                    }
                    for (slot, path) in pf.paths.iter().enumerate() {
                        if let Some(path) = path {
                            let d2: f64 =
                                (0..3).map(|i| (path[pf.next][i] - truth[i]).powi(2)).sum();
                            if pf.next < pf.score_n {
                                pf.sq[slot] += d2;
                            }
                            if slot == 0 {
                                lead_err.push((
                                    pf.next,
                                    d2.sqrt(),
                                    pf.band.get(pf.next).copied().unwrap_or(f64::INFINITY),
                                    pf.scale.get(pf.next).copied().unwrap_or(1.0),
                                ));
                            }
                        }
                    }
                }
                pf.next += 1;
                if pf.next == pf.score_n && !pf.done {
                    pf.done = true;
                    let n = (3 * pf.score_n) as f64;
                    let rmse = std::array::from_fn(|k| {
                        pf.paths[k].as_ref().map(|_| (pf.sq[k] / n).sqrt())
                    });
                    scored.push(Scored { rmse });
                }
            }
        }
        self.pending.retain(|pf| pf.next < pf.t.len());
    }

    /// Partial scores: per slot, the mean of the mean squared errors so far (m² per axis, the square
    /// of an RMSE over the points scored so far) of the pending forecasts that have a model path,
    /// are not yet finally scored, and whose scored points already reach `min_lead_s` of lead.
    /// `None` for a slot no such forecast has. A new obstacle's choice can use these long before the first forecast has
    /// been scored over its whole `score_horizon_s`.
    pub fn partial(&self, min_lead_s: f64) -> [Option<f64>; SLOTS] {
        let mut sum = [0.0; SLOTS];
        let mut cnt = [0usize; SLOTS];
        for pf in &self.pending {
            // only forecasts with a model path: all slots are then averaged over the same ones
            if pf.done
                || pf.paths[1].is_none()
                || pf.pts == 0
                || pf.next == 0
                || pf.t[pf.next - 1] - pf.origin < min_lead_s
            {
                continue;
            }
            for k in 0..SLOTS {
                if pf.paths[k].is_some() {
                    sum[k] += pf.sq[k] / (3 * pf.pts) as f64;
                    cnt[k] += 1;
                }
            }
        }
        std::array::from_fn(|k| (cnt[k] > 0).then(|| sum[k] / cnt[k] as f64))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn algorithm_2_with_clamping() {
        let mut w = ElasticWindow::new(1.0, 2.0, 1.5, 0.75);
        assert_eq!(w.update(1.0), 1.0); // first score only sets the reference
        assert_eq!(w.update(0.5), 1.5);
        assert_eq!(w.update(0.4), 2.0); // 2.25 clamped
        assert_eq!(w.update(0.4), 2.0); // equal: unchanged
        assert_eq!(w.update(0.9), 1.5);
        assert_eq!(w.update(1.0), 1.125);
        assert_eq!(w.update(2.0), 1.0); // 0.84 clamped
        assert_eq!(w.update(f64::NAN), 1.0);
        w.reset();
        assert_eq!(w.length(), 1.0);
    }

    #[test]
    fn scores_against_interpolated_truth() {
        let mut sc = Scorer::new();
        let mut scored = Vec::new();
        let mut lead = Vec::new();
        sc.observe(Sample::new(0.0, [0.0; 3]), &mut scored, &mut lead);
        // forecast at 0.1, 0.2, 0.3: emitted path exact for truth x = t, CV slot off by 1 m in y
        let t = vec![0.1, 0.2, 0.3];
        let exact: Vec<[f64; 3]> = t.iter().map(|&x| [x, 0.0, 0.0]).collect();
        let off: Vec<[f64; 3]> = t.iter().map(|&x| [x, 1.0, 0.0]).collect();
        sc.add(
            t,
            [Some(exact), None, Some(off), None, None, None],
            2,
            vec![],
            vec![],
        );
        sc.observe(Sample::new(0.15, [0.15, 0.0, 0.0]), &mut scored, &mut lead);
        assert!(scored.is_empty());
        sc.observe(Sample::new(0.25, [0.25, 0.0, 0.0]), &mut scored, &mut lead);
        assert_eq!(scored.len(), 1);
        assert!(scored[0].rmse[0].unwrap() < 1e-15);
        assert_eq!(scored[0].rmse[1], None);
        assert!((scored[0].rmse[2].unwrap() - (2.0f64 / 6.0).sqrt()).abs() < 1e-12);
        assert_eq!(lead.len(), 2);
        assert_eq!(sc.pending(), 1);
        sc.observe(Sample::new(0.4, [0.4, 0.0, 0.0]), &mut scored, &mut lead);
        assert_eq!(sc.pending(), 0);
        assert_eq!(lead.len(), 3);
    }

    #[test]
    fn partial_scores_come_from_forecasts_whose_truth_reaches_the_lead() {
        let mut sc = Scorer::new();
        let (mut scored, mut lead) = (Vec::new(), Vec::new());
        sc.observe(Sample::new(0.0, [0.0; 3]), &mut scored, &mut lead);
        // a 1 s forecast on a 0.1 s grid, scored over its first 5 points (so that it stays pending
        // after its final score); model and CV slots 1 m off in y
        let t: Vec<f64> = (1..=10).map(|k| 0.1 * k as f64).collect();
        let exact: Vec<[f64; 3]> = t.iter().map(|&x| [x, 0.0, 0.0]).collect();
        let off: Vec<[f64; 3]> = t.iter().map(|&x| [x, 1.0, 0.0]).collect();
        let paths = [Some(exact), Some(off.clone()), Some(off), None, None, None];
        sc.add(t, paths, 5, vec![], vec![]);
        assert_eq!(sc.partial(0.2), [None; SLOTS]);
        sc.observe(Sample::new(0.35, [0.35, 0.0, 0.0]), &mut scored, &mut lead);
        assert!(scored.is_empty());
        // points at 0.1, 0.2, 0.3 s scored: lead 0.3 s reached, 0.5 s not
        let p = sc.partial(0.2);
        assert!(p[0].unwrap() < 1e-15);
        assert_eq!((p[3], p[4]), (None, None));
        assert!((p[1].unwrap() - 1.0 / 3.0).abs() < 1e-12);
        assert!((p[2].unwrap() - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(sc.partial(0.5), [None; SLOTS]);
        // once final, a forecast no longer gives partial scores, though it is still pending
        sc.observe(Sample::new(0.55, [0.55, 0.0, 0.0]), &mut scored, &mut lead);
        assert_eq!((scored.len(), sc.pending()), (1, 1));
        assert_eq!(sc.partial(0.2), [None; SLOTS]);
        // a forecast without a model path gives none either
        let t2: Vec<f64> = (1..=10).map(|k| 0.6 + 0.1 * k as f64).collect();
        let p2: Vec<[f64; 3]> = t2.iter().map(|&x| [x, 0.0, 0.0]).collect();
        sc.add(
            t2,
            [Some(p2.clone()), None, Some(p2), None, None, None],
            10,
            vec![],
            vec![],
        );
        sc.observe(Sample::new(1.05, [1.05, 0.0, 0.0]), &mut scored, &mut lead);
        assert_eq!(sc.partial(0.2), [None; SLOTS]);
    }
}

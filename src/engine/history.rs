//! Cleaning samples: finite values, strictly increasing time, gaps; and keeping a bounded history.
//!
//! A [`History`] is the elastic ring buffer of one obstacle: it never holds more than
//! `max_samples` samples nor samples older than `max_age_s` before the newest, so its memory does
//! not grow with run time. Rejected samples are counted, never stored.

use super::{HistoryStats, PushOutcome, Rejection, Sample};
use std::collections::VecDeque;

/// Limits of a [`History`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HistoryLimits {
    /// Oldest sample kept, s before the newest (the window maximum plus any scoring margin).
    pub max_age_s: f64,
    /// Most samples kept (bounds memory whatever the input rate).
    pub max_samples: usize,
    /// A step longer than this, s, restarts the history (a window never spans a gap).
    pub gap_s: f64,
}

impl Default for HistoryLimits {
    fn default() -> Self {
        Self {
            max_age_s: 10.0,
            max_samples: 4096,
            gap_s: 1.0,
        }
    }
}

/// A cleaned, bounded, time-ordered history of samples.
#[derive(Clone, Debug)]
pub struct History {
    limits: HistoryLimits,
    buf: VecDeque<Sample>,
    stats: HistoryStats,
}

impl History {
    /// An empty history with the given limits (`max_samples` is raised to at least 2).
    pub fn new(limits: HistoryLimits) -> Self {
        let limits = HistoryLimits {
            max_samples: limits.max_samples.max(2),
            ..limits
        };
        Self {
            limits,
            buf: VecDeque::with_capacity(limits.max_samples.min(4096)),
            stats: HistoryStats::default(),
        }
    }

    /// The limits in force.
    pub fn limits(&self) -> HistoryLimits {
        self.limits
    }

    /// Changes the limits; trims at once if they shrank.
    pub fn set_limits(&mut self, limits: HistoryLimits) {
        self.limits = HistoryLimits {
            max_samples: limits.max_samples.max(2),
            ..limits
        };
        self.trim();
    }

    /// Offers one sample: rejects non-finite values and non-increasing time (counted), restarts
    /// after a gap longer than `gap_s`, and drops what falls outside the limits.
    pub fn push(&mut self, s: Sample) -> PushOutcome {
        if !s.t.is_finite() || !s.p.iter().all(|v| v.is_finite()) {
            self.stats.non_finite += 1;
            return PushOutcome::Rejected(Rejection::NonFinite);
        }
        let mut outcome = PushOutcome::Accepted;
        if let Some(last) = self.buf.back() {
            if s.t == last.t {
                self.stats.duplicate_time += 1;
                return PushOutcome::Rejected(Rejection::DuplicateTime);
            }
            if s.t < last.t {
                self.stats.backwards_time += 1;
                return PushOutcome::Rejected(Rejection::BackwardsTime);
            }
            if s.t - last.t > self.limits.gap_s {
                self.buf.clear();
                self.stats.gaps += 1;
                outcome = PushOutcome::AcceptedAfterGap;
            }
        }
        self.buf.push_back(s);
        self.stats.accepted += 1;
        self.trim();
        outcome
    }

    fn trim(&mut self) {
        while self.buf.len() > self.limits.max_samples {
            self.buf.pop_front();
        }
        if let Some(newest) = self.buf.back().map(|s| s.t) {
            while self
                .buf
                .front()
                .is_some_and(|s| newest - s.t > self.limits.max_age_s)
            {
                self.buf.pop_front();
            }
        }
    }

    /// Forgets all samples; keeps the counters.
    pub fn clear(&mut self) {
        self.buf.clear();
    }

    /// Number of samples held.
    pub fn len(&self) -> usize {
        self.buf.len()
    }

    /// True when no sample is held.
    pub fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }

    /// The newest sample.
    pub fn last(&self) -> Option<&Sample> {
        self.buf.back()
    }

    /// All samples held, oldest first, as one slice.
    pub fn as_slice(&mut self) -> &[Sample] {
        self.buf.make_contiguous()
    }

    /// The newest samples spanning at most `duration_s` (the newest sample's time minus the
    /// oldest returned one's is ≤ `duration_s`), oldest first.
    pub fn window(&mut self, duration_s: f64) -> &[Sample] {
        let all = self.buf.make_contiguous();
        let Some(newest) = all.last().map(|s| s.t) else {
            return all;
        };
        let start = all.partition_point(|s| newest - s.t > duration_s);
        &all[start..]
    }

    /// Like [`History::window`], but never fewer than the newest `min_samples` samples when the
    /// history holds that many (a window in seconds can hold too few samples on sparse data).
    pub fn window_at_least(&mut self, duration_s: f64, min_samples: usize) -> &[Sample] {
        let all = self.buf.make_contiguous();
        let Some(newest) = all.last().map(|s| s.t) else {
            return all;
        };
        let by_time = all.partition_point(|s| newest - s.t > duration_s);
        &all[by_time.min(all.len().saturating_sub(min_samples))..]
    }

    /// Iterates the samples, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &Sample> {
        self.buf.iter()
    }

    /// What became of the offered samples.
    pub fn stats(&self) -> HistoryStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn h() -> History {
        History::new(HistoryLimits {
            max_age_s: 2.0,
            max_samples: 5,
            gap_s: 0.5,
        })
    }

    #[test]
    fn rejects_bad_samples_and_counts_them() {
        let mut h = h();
        assert_eq!(h.push(Sample::new(0.0, [0.0; 3])), PushOutcome::Accepted);
        assert_eq!(
            h.push(Sample::new(f64::NAN, [0.0; 3])),
            PushOutcome::Rejected(Rejection::NonFinite)
        );
        assert_eq!(
            h.push(Sample::new(0.1, [f64::INFINITY, 0.0, 0.0])),
            PushOutcome::Rejected(Rejection::NonFinite)
        );
        assert_eq!(
            h.push(Sample::new(0.0, [1.0; 3])),
            PushOutcome::Rejected(Rejection::DuplicateTime)
        );
        assert_eq!(
            h.push(Sample::new(-0.1, [1.0; 3])),
            PushOutcome::Rejected(Rejection::BackwardsTime)
        );
        let s = h.stats();
        assert_eq!(
            (s.accepted, s.non_finite, s.duplicate_time, s.backwards_time),
            (1, 2, 1, 1)
        );
        assert_eq!(h.len(), 1);
    }

    #[test]
    fn gap_restarts_and_limits_bound_memory() {
        let mut h = h();
        for i in 0..20 {
            h.push(Sample::new(i as f64 * 0.1, [i as f64; 3]));
        }
        assert_eq!(h.len(), 5);
        assert_eq!(
            h.push(Sample::new(10.0, [0.0; 3])),
            PushOutcome::AcceptedAfterGap
        );
        assert_eq!(h.len(), 1);
        assert_eq!(h.stats().gaps, 1);
        let mut h = History::new(HistoryLimits {
            max_age_s: 0.25,
            max_samples: 100,
            gap_s: 1.0,
        });
        for i in 0..10 {
            h.push(Sample::new(i as f64 * 0.1, [0.0; 3]));
        }
        assert_eq!(h.len(), 3);
        assert_eq!(h.window(0.1).len(), 2);
        assert_eq!(h.window_at_least(0.1, 3).len(), 3);
        assert_eq!(h.window_at_least(0.1, 1).len(), 2);
        assert_eq!(h.window_at_least(0.1, 50).len(), 3);
    }
}

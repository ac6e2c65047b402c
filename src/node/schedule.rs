//! When each obstacle refits: on its own phase of `prediction_period`, so that obstacles whose
//! samples arrive in the same burst do not all fall due in the same burst.
//!
//! An obstacle's refit slots are `phase + k · period` (ns on the node's clock); the phase is a
//! stable hash of its id ([`super::shard::stable_hash`], the same on every run and machine)
//! scaled into the period. A refit runs on the first sample at or after the next slot; the slot
//! after it is the first one after the refit's start, so one obstacle refits at most once per
//! period and, with samples in every slot, exactly once.

/// The refit phase of obstacle `id` in `[0, period_ns)`.
pub fn phase_ns(id: &str, period_ns: i64) -> i64 {
    let p = period_ns.max(1) as u128;
    ((super::shard::stable_hash(id) as u128 * p) >> 64) as i64
}

/// The first slot `phase + k · period` strictly after `now`, ns.
pub fn next_slot(now: i64, phase: i64, period_ns: i64) -> i64 {
    let period = period_ns.max(1);
    let k = (now - phase).div_euclid(period) + 1;
    phase + k * period
}

/// Whether a refit is due at `now` given the next slot (`None`: nothing fitted yet, due). With
/// `now` unknown (simulation time before the first `/clock`) only a first refit is due; a clock
/// that jumped back by more than a period makes it due.
pub fn due(slot: Option<i64>, now: Option<i64>, period_ns: i64) -> bool {
    match (slot, now) {
        (None, _) => true,
        (Some(s), Some(n)) => n >= s || n < s - 2 * period_ns,
        (Some(_), None) => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_are_stable_and_spread_over_the_period() {
        let period = 100_000_000;
        assert_eq!(phase_ns("o1", period), phase_ns("o1", period));
        let mut bins = [0usize; 5];
        for i in 0..100 {
            let p = phase_ns(&format!("o{i}"), period);
            assert!((0..period).contains(&p));
            bins[(p / (period / 5)) as usize] += 1;
        }
        // 100 ids over five 20 ms bursts: none takes more than a third of them.
        assert!(bins.iter().all(|&b| (8..=34).contains(&b)), "{bins:?}");
    }

    #[test]
    fn slots_follow_the_phase_once_per_period() {
        let (ph, per) = (30, 100);
        assert_eq!(next_slot(0, ph, per), 30);
        assert_eq!(next_slot(30, ph, per), 130);
        assert_eq!(next_slot(129, ph, per), 130);
        assert_eq!(next_slot(-5, ph, per), 30);
        // Samples every 20: refits at the first sample at or after each slot, one per period.
        let mut slot = None;
        let mut fits = vec![];
        for t in (0..1000).step_by(20) {
            if due(slot, Some(t), per) {
                fits.push(t);
                slot = Some(next_slot(t, ph, per));
            }
        }
        assert_eq!(fits, [0, 40, 140, 240, 340, 440, 540, 640, 740, 840, 940]);
        assert!(!due(Some(130), None, per));
        assert!(due(None, None, per));
        assert!(due(Some(1_000), Some(700), per), "clock jumped back");
    }
}

//! When each obstacle refits: on its own phase of `prediction_period`, so that obstacles whose
//! samples arrive in the same burst do not all fall due in the same burst.
//!
//! An obstacle's refit slots are `phase + k · period` (ns on the node's clock). The phases of
//! the obstacles tracked together are spread evenly over the period in the order of a stable hash
//! of their ids ([`staggered_phase_ns`], re-spread as obstacles come and go), so that every burst
//! of samples finds the same number of obstacles due; an obstacle on its own (before it is
//! ranked) takes the hash scaled into the period ([`phase_ns`]). A refit runs on the first
//! sample at or after the next slot; the slot after it is the first one after the refit's start,
//! so one obstacle refits at most once per period and, with samples in every slot, exactly once.

/// The refit phase of obstacle `id` in `[0, period_ns)`.
pub fn phase_ns(id: &str, period_ns: i64) -> i64 {
    let p = period_ns.max(1) as u128;
    ((super::shard::stable_hash(id) as u128 * p) >> 64) as i64
}

/// The refit phase of the obstacle ranked `rank` of `of` ([`ranks`]): `(rank + ½) · period / of`.
pub fn staggered_phase_ns(rank: usize, of: usize, period_ns: i64) -> i64 {
    let of = of.max(1) as u128;
    let rank = (rank as u128).min(of - 1);
    ((2 * rank + 1) * period_ns.max(1) as u128 / (2 * of)) as i64
}

/// Each id's rank among `ids` by [`super::shard::stable_hash`] (ties by id): the same ranks for
/// the same set, whatever its order.
pub fn ranks<S: AsRef<str>>(ids: &[S]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..ids.len()).collect();
    let key = |i: usize| (super::shard::stable_hash(ids[i].as_ref()), ids[i].as_ref());
    order.sort_by(|&a, &b| key(a).cmp(&key(b)));
    let mut rank = vec![0; ids.len()];
    for (r, i) in order.into_iter().enumerate() {
        rank[i] = r;
    }
    rank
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
    fn staggered_phases_fill_every_burst_equally() {
        let period = 100_000_000;
        let ids: Vec<String> = (0..100).map(|i| format!("o{i}")).collect();
        let r = ranks(&ids);
        let mut sorted = r.clone();
        sorted.sort();
        assert_eq!(sorted, (0..100).collect::<Vec<_>>());
        // The same set in another order: the same ranks.
        let rev: Vec<String> = ids.iter().rev().cloned().collect();
        let rr = ranks(&rev);
        for (i, id) in ids.iter().enumerate() {
            assert_eq!(rr[rev.iter().position(|x| x == id).unwrap()], r[i]);
        }
        // Bursts every 20 ms: exactly 20 phases in each (hash phases: unequal).
        let count = |phases: Vec<i64>| {
            let mut c = [0; 5];
            for p in phases {
                c[(p / 20_000_000) as usize] += 1;
            }
            c
        };
        let st = count(
            r.iter()
                .map(|&k| staggered_phase_ns(k, 100, period))
                .collect(),
        );
        assert_eq!(st, [20; 5]);
        let hashed = count(ids.iter().map(|id| phase_ns(id, period)).collect());
        assert_ne!(hashed, [20; 5]);
        assert_eq!(staggered_phase_ns(0, 1, period), period / 2);
    }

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

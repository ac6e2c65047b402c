//! Outlier samples of a window: single positions that jump away from their neighbours (a tracker
//! glitch, a mis-associated detection) and would otherwise pull every fit of the window.
//!
//! Each sample is compared with the straight line through its neighbours at its own stamp: the
//! two samples either side for an interior sample, the two before it for the newest (its
//! extrapolation). The deviation `d` (m, 3-D) is divided by the factor by which that prediction
//! amplifies independent position noise (`√(1 + α² + β²)` for weights α, β of the neighbours), so
//! that every normalised deviation has the noise's scale; the scale σ is the median absolute
//! normalised deviation over the window / 0.6745 (a noise estimate that the outliers themselves
//! cannot inflate). A sample is a suspect when its normalised deviation exceeds `gate · σ` and
//! the kinematic allowance `max_accel · Δt² / 2` of its neighbours' span Δt (a real manoeuvre
//! within the acceleration limit is never flagged). An outlier displaces its neighbours'
//! predictions as well, so which samples are flagged is decided by what their removal leaves
//! (see [`flag`]).
//!
//! Outliers are only left out of the fits of this window: the history keeps every sample, so a
//! jump that the next samples confirm stops deviating and is used.

use super::Sample;

/// Fewest samples for which outliers are looked for (the scale needs a few deviations).
pub const MIN_SAMPLES: usize = 8;

/// Positions of the neighbours that predict position `j` of a run of `m` samples: the two either
/// side, or the two before it for the newest; `None` for the oldest (and runs of < 3).
fn neighbours(j: usize, m: usize) -> Option<(usize, usize)> {
    if j + 1 < m && j >= 1 {
        Some((j - 1, j + 1))
    } else if j + 1 == m && j >= 2 {
        Some((j - 2, j - 1))
    } else {
        None
    }
}

/// Normalised deviation of `si` from the line through `sa` and `sb`, and its kinematic allowance
/// (m; see the module doc); `(0, ∞)` when the neighbours' stamps do not span a positive time.
fn deviation3(sa: &Sample, si: &Sample, sb: &Sample, max_accel_mps2: f64) -> (f64, f64) {
    let span = sb.t - sa.t;
    if !(span > 0.0) {
        return (0.0, f64::INFINITY);
    }
    // p_i ≈ (1 − λ) p_a + λ p_b with λ = (t_i − t_a) / span (λ > 1 extrapolates)
    let lam = (si.t - sa.t) / span;
    let d2: f64 = (0..3)
        .map(|k| (si.p[k] - ((1.0 - lam) * sa.p[k] + lam * sb.p[k])).powi(2))
        .sum();
    let amp = (1.0 + (1.0 - lam).powi(2) + lam * lam).sqrt();
    let reach = (si.t - sa.t).max(span);
    (
        d2.sqrt() / amp,
        0.5 * max_accel_mps2.max(0.0) * reach * reach / amp,
    )
}

/// [`deviation3`] of the sample at position `j` of the kept samples `idx` of `s`.
fn deviation(s: &[Sample], idx: &[usize], j: usize, max_accel_mps2: f64) -> (f64, f64) {
    match neighbours(j, idx.len()) {
        Some((a, b)) => deviation3(&s[idx[a]], &s[idx[j]], &s[idx[b]], max_accel_mps2),
        None => (0.0, f64::INFINITY),
    }
}

/// Largest normalised excess `dev / max(limit, allowance)` left around position `j` of `idx`
/// once the positions `gone` (ascending, near `j`) are removed; only the samples within three
/// positions of `j` are looked at (a removal changes the deviations of its two neighbours on each
/// side only), so a trial costs O(1).
fn left_after(
    s: &[Sample],
    idx: &[usize],
    j: usize,
    gone: &[usize],
    limit: f64,
    max_accel_mps2: f64,
) -> f64 {
    let lo = j.saturating_sub(3);
    let hi = (j + 4).min(idx.len());
    let local: Vec<usize> = (lo..hi)
        .filter(|r| !gone.contains(r))
        .map(|r| idx[r])
        .collect();
    let at_end = hi == idx.len();
    let mut worst: f64 = 0.0;
    for r in 1..local.len() {
        // interior samples of the local run, and its last only if it is the window's newest
        if r + 1 == local.len() && !at_end {
            continue;
        }
        let (d, allow) = deviation(s, &local, r, max_accel_mps2);
        worst = worst.max(d / limit.max(allow));
    }
    worst
}

/// Flags the outliers of `s` (time-ordered, finite). `gate` is the threshold in units of the
/// window's noise scale (0 or non-finite: nothing is flagged); `max_accel_mps2` bounds the motion
/// a genuine sample can show between its neighbours. Returns one flag per sample.
///
/// Greedy: while some sample deviates beyond the limit, a removal is made that leaves its
/// neighbourhood within the limit (an outlier also displaces the predictions of its neighbours,
/// and the newest sample's extrapolation amplifies that: removing the true outlier clears them
/// all). A single sample is tried first, then two adjacent ones (a two-sample glitch: removing
/// one of a pair leaves its twin); when neither clears, the single removal that leaves the least.
/// At most a fifth of the window is removed, and the eight largest suspects are tried per round.
pub fn flag(s: &[Sample], gate: f64, max_accel_mps2: f64) -> Vec<bool> {
    if !flagging(s, gate) {
        return vec![false; s.len()];
    }
    flag_suffix(s, &deviations(s, max_accel_mps2), gate, max_accel_mps2)
}

/// Whether [`flag`] looks for outliers in `s` at all (enough samples, a usable gate).
pub fn flagging(s: &[Sample], gate: f64) -> bool {
    s.len() >= MIN_SAMPLES && gate > 0.0 && gate.is_finite()
}

/// The normalised deviation and kinematic allowance (m) of every sample of `s` from its
/// neighbours (see the module doc); `(0, ∞)` for the oldest. A sample other than the oldest has
/// the same neighbours in every window of `s` that ends at its newest sample and holds it, so
/// nested windows share one pass ([`flag_suffix`]).
pub fn deviations(s: &[Sample], max_accel_mps2: f64) -> Vec<(f64, f64)> {
    let n = s.len();
    (0..n)
        .map(|j| match neighbours(j, n) {
            Some((a, b)) => deviation3(&s[a], &s[j], &s[b], max_accel_mps2),
            None => (0.0, f64::INFINITY),
        })
        .collect()
}

/// [`flag`] of `s`, the newest `s.len()` samples of a run whose [`deviations`] are `all`
/// (at least as long as `s`): the same flags, without recomputing the deviations.
pub fn flag_suffix(s: &[Sample], all: &[(f64, f64)], gate: f64, max_accel_mps2: f64) -> Vec<bool> {
    let n = s.len();
    let mut out = vec![false; n];
    if !flagging(s, gate) {
        return out;
    }
    if all.len() < n {
        // not a suffix of those samples: the deviations of `s` itself
        return flag_suffix(s, &deviations(s, max_accel_mps2), gate, max_accel_mps2);
    }
    let mut dev: Vec<(f64, f64)> = all[all.len() - n..].to_vec();
    // the window's oldest sample has no neighbour before it within the window
    dev[0] = (0.0, f64::INFINITY);
    let mut devs: Vec<f64> = dev[1..].iter().map(|d| d.0).collect();
    let mid = devs.len() / 2;
    let sigma = *devs.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1 / 0.6745;
    if !(sigma > 0.0 && sigma.is_finite()) {
        return out;
    }
    let limit = gate * sigma;
    let bad = |d: (f64, f64)| d.0 > limit && d.0 > d.1;
    if !dev.iter().any(|&d| bad(d)) {
        return out;
    }
    // positions in `s` of the samples not (yet) flagged
    let mut idx: Vec<usize> = (0..n).collect();
    let mut removed = 0;
    while removed < n / 5 {
        let mut suspects: Vec<usize> = (0..idx.len()).filter(|&j| bad(dev[j])).collect();
        if suspects.is_empty() {
            break;
        }
        suspects.sort_by(|&a, &b| dev[b].0.total_cmp(&dev[a].0));
        suspects.truncate(8);
        let mut single: Option<(f64, usize)> = None;
        let mut pair: Option<(f64, usize)> = None;
        for &j0 in &suspects {
            for j in j0.saturating_sub(1)..(j0 + 2).min(idx.len()) {
                let left = left_after(s, &idx, j, &[j], limit, max_accel_mps2);
                if single.is_none_or(|(l, _)| left < l) {
                    single = Some((left, j));
                }
                if j + 1 < idx.len() && removed + 2 <= n / 5 {
                    let left = left_after(s, &idx, j, &[j, j + 1], limit, max_accel_mps2);
                    if pair.is_none_or(|(l, _)| left < l) {
                        pair = Some((left, j));
                    }
                }
            }
        }
        let Some((ls, js)) = single else { break };
        let gone: Vec<usize> = match pair {
            Some((lp, jp)) if ls > 1.0 && lp <= 1.0 => vec![jp, jp + 1],
            _ => vec![js],
        };
        for &j in gone.iter().rev() {
            out[idx[j]] = true;
            idx.remove(j);
            removed += 1;
        }
        dev = (0..idx.len())
            .map(|r| deviation(s, &idx, r, max_accel_mps2))
            .collect();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize, dt: f64) -> Vec<Sample> {
        (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                // tiny deterministic "noise" so that the scale is not zero
                let e = 1e-3 * (((k * 7919) % 13) as f64 / 13.0 - 0.5);
                Sample {
                    t,
                    p: [2.0 * t + e, -t - e, 0.5 * t * t + e],
                }
            })
            .collect()
    }

    #[test]
    fn nested_windows_sharing_one_pass_of_deviations_get_the_same_flags() {
        let mut s = line(120, 0.02);
        s[30].p[0] += 0.4;
        s[100].p[2] -= 0.3;
        s[101].p[2] -= 0.3;
        s[119].p[1] += 0.5;
        let all = deviations(&s, 50.0);
        for m in [5, 8, 9, 20, 21, 60, 91, 119, 120] {
            let w = &s[s.len() - m..];
            assert_eq!(flag_suffix(w, &all, 6.0, 50.0), flag(w, 6.0, 50.0), "{m}");
        }
        assert!(flag(&s, 6.0, 50.0)[30], "the test's outliers are flagged");
    }

    #[test]
    fn jumps_in_the_middle_and_at_or_near_the_end_are_flagged_and_nothing_else() {
        let at = |s: &[Sample]| -> Vec<usize> {
            let f = flag(s, 6.0, 50.0);
            (0..s.len()).filter(|&i| f[i]).collect()
        };
        let clean = line(40, 0.02);
        // a two-sample glitch: both samples, not their neighbours
        let mut s = clean.clone();
        s[20].p[1] += 0.5;
        s[21].p[1] += 0.5;
        assert_eq!(at(&s), vec![20, 21], "two-sample glitch");
        // glitches of the newest sample, from just above the kinematic allowance (50 m/s² over
        // the 40 ms back to its second neighbour: 4 cm) up
        for size in [0.05, 0.08, 0.5] {
            let mut s = clean.clone();
            s[39].p[0] += size;
            assert_eq!(at(&s), vec![39], "newest off by {size} m");
        }
        for (k, last) in [(17, 39), (5, 38), (20, 37)] {
            let mut s = clean.clone();
            s[k].p[0] += 0.5;
            s[last].p[2] -= 0.5;
            assert_eq!(at(&s), vec![k, last], "outliers at {k} and {last}");
        }
    }

    #[test]
    fn clean_and_short_windows_and_gate_zero_flag_nothing() {
        let s = line(40, 0.02);
        assert!(!flag(&s, 6.0, 50.0).iter().any(|&x| x));
        let mut short = line(MIN_SAMPLES - 1, 0.02);
        short[3].p[1] += 5.0;
        assert!(!flag(&short, 6.0, 50.0).iter().any(|&x| x));
        let mut s = line(40, 0.02);
        s[10].p[1] += 5.0;
        assert!(!flag(&s, 0.0, 50.0).iter().any(|&x| x));
    }

    #[test]
    fn a_turn_within_the_acceleration_limit_is_not_flagged() {
        // 10 Hz samples: a 0.2 m kink is within 50 m/s² · (0.2 s)² / 2 = 1 m
        let mut s = line(30, 0.1);
        for (k, q) in s.iter_mut().enumerate().skip(15) {
            q.p[0] += 0.2 * (k - 14) as f64;
        }
        assert!(!flag(&s, 6.0, 50.0).iter().any(|&x| x));
    }
}

//! Outlier samples of a window: single positions that jump away from their neighbours (a tracker
//! glitch, a mis-associated detection) and would otherwise pull every fit of the window.
//!
//! Each sample is compared with the straight line through its neighbours at its own stamp: the
//! two samples either side for an interior sample, the two before it for the newest (its
//! extrapolation). The deviation `d` (m, 3-D) is divided by the factor by which that prediction
//! amplifies independent position noise (`√(1 + α² + β²)` for weights α, β of the neighbours), so
//! that every normalised deviation has the noise's scale; the scale σ is the median absolute
//! normalised deviation over the window / 0.6745 (a noise estimate that the outliers themselves
//! cannot inflate). A sample is an outlier when its normalised deviation exceeds `gate · σ` and
//! the kinematic allowance `max_accel · Δt² / 2` of its neighbours' span Δt (a real manoeuvre
//! within the acceleration limit is never flagged), and it is the larger of the two when a
//! neighbour deviates too (an outlier displaces its neighbours' predictions as well).
//!
//! Outliers are only left out of the fits of this window: the history keeps every sample, so a
//! jump that the next samples confirm stops deviating and is used.

use super::Sample;

/// Fewest samples for which outliers are looked for (the scale needs a few deviations).
pub const MIN_SAMPLES: usize = 8;

/// Normalised deviation and kinematic allowance (m) of the sample at position `j` of the kept
/// samples `idx` of `s` (see the module doc); `(0, ∞)` when it has no usable neighbours.
fn deviation(s: &[Sample], idx: &[usize], j: usize, max_accel_mps2: f64) -> (f64, f64) {
    let m = idx.len();
    let (a, b) = if j + 1 < m && j >= 1 {
        (j - 1, j + 1)
    } else if j + 1 == m && j >= 2 {
        (j - 2, j - 1)
    } else {
        return (0.0, f64::INFINITY);
    };
    let (sa, si, sb) = (&s[idx[a]], &s[idx[j]], &s[idx[b]]);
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

/// Flags the outliers of `s` (time-ordered, finite). `gate` is the threshold in units of the
/// window's noise scale (0 or non-finite: nothing is flagged); `max_accel_mps2` bounds the motion
/// a genuine sample can show between its neighbours. Returns one flag per sample.
///
/// Greedy: while some sample deviates beyond the limit, the one is removed whose removal leaves
/// its neighbourhood deviating least (an outlier also displaces the predictions of its
/// neighbours, and the newest sample's extrapolation amplifies that: removing the true outlier
/// clears them all), at most a fifth of the window.
pub fn flag(s: &[Sample], gate: f64, max_accel_mps2: f64) -> Vec<bool> {
    let n = s.len();
    let mut out = vec![false; n];
    if n < MIN_SAMPLES || !(gate > 0.0 && gate.is_finite()) {
        return out;
    }
    let mut idx: Vec<usize> = (0..n).collect();
    let mut dev: Vec<(f64, f64)> = (0..n)
        .map(|j| deviation(s, &idx, j, max_accel_mps2))
        .collect();
    let mut devs: Vec<f64> = dev[1..].iter().map(|d| d.0).collect();
    let mid = devs.len() / 2;
    let sigma = *devs.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1 / 0.6745;
    if !(sigma > 0.0 && sigma.is_finite()) {
        return out;
    }
    let limit = gate * sigma;
    let bad = |d: (f64, f64)| d.0 > limit && d.0 > d.1;
    for _ in 0..n / 5 {
        let suspects: Vec<usize> = (0..idx.len()).filter(|&j| bad(dev[j])).collect();
        if suspects.is_empty() {
            break;
        }
        // each suspect and its neighbours are candidates; score = worst deviation left nearby
        let mut best: Option<(f64, f64, usize)> = None;
        for &j0 in &suspects {
            for j in j0.saturating_sub(1)..(j0 + 2).min(idx.len()) {
                let mut rest = idx.clone();
                rest.remove(j);
                let lo = j.saturating_sub(2);
                let hi = (j + 2).min(rest.len());
                let left = (lo..hi)
                    .map(|r| {
                        let d = deviation(s, &rest, r, max_accel_mps2);
                        if bad(d) {
                            d.0
                        } else {
                            0.0
                        }
                    })
                    .fold(0.0, f64::max);
                let own = dev[j].0;
                if best.is_none_or(|(l, o, _)| left < l || (left == l && own > o)) {
                    best = Some((left, own, j));
                }
            }
        }
        let Some((_, _, j)) = best else { break };
        out[idx[j]] = true;
        idx.remove(j);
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
    fn jumps_in_the_middle_and_at_or_near_the_end_are_flagged_and_nothing_else() {
        let at = |s: &[Sample]| -> Vec<usize> {
            let f = flag(s, 6.0, 50.0);
            (0..s.len()).filter(|&i| f[i]).collect()
        };
        let clean = line(40, 0.02);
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

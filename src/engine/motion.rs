//! Simple motion models fitted by least squares to the recent samples: the fallbacks (constant
//! position, velocity or acceleration, and the jerk fit's cubic) and the polynomial initial state
//! of nonlinear models.
//!
//! Times are local (s, relative to the newest sample, ≤ 0); positions relative to a reference
//! point (m). The fit is a weighted polynomial in time of degree 0–3, evaluated at local time 0:
//! position, velocity, acceleration and jerk there. Time is scaled by the span for conditioning.

use nalgebra::DMatrix;

/// A polynomial motion state at local time 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolyState {
    /// Position, m.
    pub p: [f64; 3],
    /// Velocity, m/s.
    pub v: [f64; 3],
    /// Acceleration, m/s².
    pub a: [f64; 3],
    /// Jerk, m/s³ (0 below degree 3).
    pub j: [f64; 3],
    /// Degree actually fitted (lowered when too few samples).
    pub degree: usize,
    /// RMS residual of the fit, m (0 when exact or too few samples to tell).
    pub rms: f64,
}

/// Weighted least-squares polynomial of degree ≤ `degree` (≤ 3) through (`t`, `p`), evaluated at 0
/// (a cubic's jerk is kept in [`PolyState::j`]; [`path`] leaves it out, [`path_cubic`] uses it). The
/// degree is lowered to `samples − 1`; `None` without samples or with a singular fit.
pub fn poly_fit(t: &[f64], p: &[[f64; 3]], w: &[f64], degree: usize) -> Option<PolyState> {
    let n = t.len();
    if n == 0 {
        return None;
    }
    let deg = degree.min(3).min(n - 1);
    let span = (t[n - 1] - t[0]).abs().max(f64::MIN_POSITIVE);
    let nb = deg + 1;
    let mut nrm = DMatrix::<f64>::zeros(nb, nb);
    let mut rhs = DMatrix::<f64>::zeros(nb, 3);
    for k in 0..n {
        let s = t[k] / span;
        let basis = [1.0, s, s * s, s * s * s];
        for i in 0..nb {
            for j in 0..nb {
                nrm[(i, j)] += w[k] * basis[i] * basis[j];
            }
            for a in 0..3 {
                rhs[(i, a)] += w[k] * basis[i] * p[k][a];
            }
        }
    }
    let scale = (0..nb).map(|i| nrm[(i, i)]).fold(0.0, f64::max);
    if !(scale > 0.0) {
        return None;
    }
    let reg = &nrm + DMatrix::identity(nb, nb) * (1e-14 * scale);
    let c = reg.cholesky()?.solve(&rhs);
    let mut st = PolyState {
        p: [0.0; 3],
        v: [0.0; 3],
        a: [0.0; 3],
        j: [0.0; 3],
        degree: deg,
        rms: 0.0,
    };
    for a in 0..3 {
        st.p[a] = c[(0, a)];
        if deg >= 1 {
            st.v[a] = c[(1, a)] / span;
        }
        if deg >= 2 {
            st.a[a] = 2.0 * c[(2, a)] / (span * span);
        }
        if deg >= 3 {
            st.j[a] = 6.0 * c[(3, a)] / (span * span * span);
        }
    }
    let (mut ss, mut ws) = (0.0, 0.0);
    for k in 0..n {
        let s = t[k] / span;
        for a in 0..3 {
            let mut f = c[(0, a)];
            if deg >= 1 {
                f += c[(1, a)] * s;
            }
            if deg >= 2 {
                f += c[(2, a)] * s * s;
            }
            if deg >= 3 {
                f += c[(3, a)] * s * s * s;
            }
            ss += w[k] * (p[k][a] - f).powi(2);
        }
        ws += w[k];
    }
    if n > nb && ws > 0.0 {
        st.rms = (ss / (3.0 * ws) * n as f64 / (n - nb) as f64).sqrt();
    }
    let ok =
        st.p.iter()
            .chain(&st.v)
            .chain(&st.a)
            .chain(&st.j)
            .all(|x| x.is_finite());
    ok.then_some(st)
}

/// Positions at local times `times` of the polynomial motion `p + v t + a t²/2`.
pub fn path(st: &PolyState, times: &[f64], with_accel: bool) -> Vec<[f64; 3]> {
    times
        .iter()
        .map(|&t| {
            std::array::from_fn(|i| {
                st.p[i]
                    + st.v[i] * t
                    + if with_accel {
                        0.5 * st.a[i] * t * t
                    } else {
                        0.0
                    }
            })
        })
        .collect()
}

/// Positions at local times `times` of the cubic motion `p + v t + a t²/2 + j t³/6` up to
/// `jerk_until` (s), and past it of constant acceleration from the cubic's state there (its jerk
/// held only as far as it was checked; `f64::INFINITY`: the cubic throughout).
pub fn path_cubic(st: &PolyState, times: &[f64], jerk_until: f64) -> Vec<[f64; 3]> {
    let cubic =
        |t: f64, i: usize| st.p[i] + t * (st.v[i] + t * (0.5 * st.a[i] + t * st.j[i] / 6.0));
    times
        .iter()
        .map(|&t| {
            std::array::from_fn(|i| {
                if t <= jerk_until {
                    return cubic(t, i);
                }
                let h = jerk_until;
                let (v, a) = (
                    st.v[i] + h * (st.a[i] + 0.5 * h * st.j[i]),
                    st.a[i] + h * st.j[i],
                );
                let d = t - h;
                cubic(h, i) + d * (v + 0.5 * a * d)
            })
        })
        .collect()
}

/// The F statistic of the unit-weight fit `lo` (`lo_params` parameters per axis) of `n` samples
/// against the fit `hi` of the same samples with one parameter more per axis, over the three axes:
/// `((RSS_lo − RSS_hi) / 3) / (RSS_hi / (3 (n − lo_params − 1)))`, each RSS restored from the fit's
/// `rms`. Large when the extra parameter explains more than noise.
pub fn f_one_more(lo: &PolyState, lo_params: usize, hi: &PolyState, n: usize) -> f64 {
    let rss = |s: &PolyState, nb: usize| s.rms * s.rms * (3 * (n - nb)) as f64;
    let (lo_rss, hi_rss) = (rss(lo, lo_params), rss(hi, lo_params + 1));
    (lo_rss - hi_rss) / 3.0 / (hi_rss / (3 * (n - lo_params - 1)) as f64).max(1e-300)
}

/// The free-fall fit of `(t, p)` (unit weights, `t` relative to the forecast origin, s; `p`, m):
/// position and velocity fitted with the acceleration fixed at `(0, 0, −g)` (`g`, m/s², along
/// the frame's z axis, up in REP 103 frames), when the samples are consistent with it: the F
/// statistic of this fit against the free quadratic `ca` of the same samples (3 numerator degrees
/// of freedom: one acceleration per axis) is at most `max_f`. With one parameter fewer per axis
/// its extrapolation varies less than the quadratic's, most of all early in a throw, when the
/// samples span a fraction of a second. `None` when `g` is not positive, the samples are too few
/// or the acceleration differs from `(0, 0, −g)`.
pub fn free_fall(
    t: &[f64],
    p: &[[f64; 3]],
    ca: &PolyState,
    g: f64,
    max_f: f64,
) -> Option<PolyState> {
    let n = t.len();
    if !(g > 0.0) || ca.degree != 2 || n < 5 {
        return None;
    }
    let shifted: Vec<[f64; 3]> = t
        .iter()
        .zip(p)
        .map(|(&x, q)| [q[0], q[1], q[2] + 0.5 * g * x * x])
        .collect();
    let w = vec![1.0; n];
    let mut st = poly_fit(t, &shifted, &w, 1).filter(|s| s.degree == 1)?;
    if !(f_one_more(&st, 2, ca, n) <= max_f) {
        return None;
    }
    st.a = [0.0, 0.0, -g];
    st.degree = 2;
    Some(st)
}

/// Index of the first of the samples [`recent_fit`] uses: those of the last `span_s` seconds,
/// at least the newest `min_n`.
pub fn recent_start(t: &[f64], span_s: f64, min_n: usize) -> usize {
    t.partition_point(|&x| x < -span_s)
        .min(t.len().saturating_sub(min_n))
}

/// Fits on the samples of the last `span_s` seconds (at least `min_n` of the newest samples).
pub fn recent_fit(
    t: &[f64],
    p: &[[f64; 3]],
    span_s: f64,
    min_n: usize,
    degree: usize,
) -> Option<PolyState> {
    let n = t.len();
    let start = recent_start(t, span_s, min_n);
    let w = vec![1.0; n - start];
    poly_fit(&t[start..], &p[start..], &w, degree)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_is_recovered_and_degree_drops() {
        let t: Vec<f64> = (0..10)
            .map(|i| -0.9 + 0.1 * i as f64 + 0.01 * (i % 3) as f64)
            .map(|x: f64| x.min(0.0))
            .collect();
        let t: Vec<f64> = {
            let mut u = t;
            u.dedup();
            u
        };
        let p: Vec<[f64; 3]> = t
            .iter()
            .map(|&s| [1.0 + 2.0 * s - 4.9 * s * s, 3.0, -s])
            .collect();
        let w = vec![1.0; t.len()];
        let st = poly_fit(&t, &p, &w, 2).unwrap();
        assert!(
            (st.p[0] - 1.0).abs() < 1e-10
                && (st.v[0] - 2.0).abs() < 1e-9
                && (st.a[0] + 9.8).abs() < 1e-7
        );
        assert!((st.v[2] + 1.0).abs() < 1e-9);
        let two = poly_fit(&t[..2], &p[..2], &w[..2], 2).unwrap();
        assert_eq!(two.degree, 1);
        // a cubic: degree 3 fits it exactly, degree 2 leaves a residual
        let pc: Vec<[f64; 3]> = t.iter().map(|&s| [s * s * s, 0.0, 0.0]).collect();
        assert!(poly_fit(&t, &pc, &w, 3).unwrap().rms < 1e-9);
        assert!(poly_fit(&t, &pc, &w, 2).unwrap().rms > 1e-4);
        let one = poly_fit(&t[..1], &p[..1], &w[..1], 2).unwrap();
        assert_eq!((one.degree, one.v), (0, [0.0; 3]));
    }

    #[test]
    fn a_cubic_through_four_samples_gives_its_jerk_and_extrapolates_it() {
        // p = 1 + 2t − 1.5t² + 0.5t³ on x (jerk 3), the same scaled on y and z
        let f = |t: f64| 1.0 + 2.0 * t - 1.5 * t * t + 0.5 * t * t * t;
        let t = [-0.3, -0.2, -0.1, 0.0];
        let p: Vec<[f64; 3]> = t.iter().map(|&x| [f(x), 2.0 * f(x), -f(x)]).collect();
        let st = poly_fit(&t, &p, &[1.0; 4], 3).unwrap();
        assert_eq!(st.degree, 3);
        for (i, k) in [1.0, 2.0, -1.0].into_iter().enumerate() {
            assert!((st.j[i] - 3.0 * k).abs() < 1e-6, "{:?}", st.j);
            assert!((st.a[i] + 3.0 * k).abs() < 1e-6, "{:?}", st.a);
        }
        let ahead = path_cubic(&st, &[0.5, 1.0], f64::INFINITY);
        assert!((ahead[1][0] - f(1.0)).abs() < 1e-6, "{:?}", ahead);
        assert!((ahead[0][2] + f(0.5)).abs() < 1e-6, "{:?}", ahead);
        // a parabola's jerk is 0, and `path` leaves the jerk out
        let st2 = poly_fit(&t, &p, &[1.0; 4], 2).unwrap();
        assert_eq!(st2.j, [0.0; 3]);
        let (c, q) = (
            path_cubic(&st2, &[0.7], 0.3)[0],
            path(&st2, &[0.7], true)[0],
        );
        assert!((0..3).all(|i| (c[i] - q[i]).abs() < 1e-12), "{c:?} {q:?}");
        // the jerk held to 0.5 s: the cubic up to there, then constant acceleration from its
        // state at 0.5 s (x: p 1.6875, v 0.875, a −1.5)
        let held = path_cubic(&st, &[0.25, 0.5, 1.0], 0.5);
        assert!((held[0][0] - f(0.25)).abs() < 1e-6 && (held[1][0] - f(0.5)).abs() < 1e-6);
        let ca = 1.6875 + 0.875 * 0.5 - 0.5 * 1.5 * 0.25;
        assert!((held[2][0] - ca).abs() < 1e-6, "{held:?}");
        assert!(
            (held[2][0] - f(1.0)).abs() > 0.05,
            "the jerk is not held past 0.5 s"
        );
    }

    #[test]
    fn free_fall_fits_a_throw_and_not_a_hover_or_a_sideways_push() {
        // 0.6 s of a throw at 50 Hz, ±5 mm of deterministic noise, times relative to the newest
        let t: Vec<f64> = (0..=30).map(|k| (k as f64 - 30.0) * 0.02).collect();
        let e = |k: usize, a: usize| 0.005 * if (k * 7 + a * 3) % 5 < 2 { 1.0 } else { -0.67 };
        let throw = |acc: [f64; 3]| -> Vec<[f64; 3]> {
            t.iter()
                .enumerate()
                .map(|(k, &s)| {
                    let v = [3.0, 1.0, 4.0];
                    std::array::from_fn(|a| 1.0 + v[a] * s + 0.5 * acc[a] * s * s + e(k, a))
                })
                .collect()
        };
        let w = vec![1.0; t.len()];
        let p = throw([0.0, 0.0, -9.81]);
        let ca = poly_fit(&t, &p, &w, 2).unwrap();
        let ff = free_fall(&t, &p, &ca, 9.81, 4.0).expect("a throw is consistent with free fall");
        assert_eq!((ff.degree, ff.a), (2, [0.0, 0.0, -9.81]));
        for a in 0..3 {
            assert!((ff.v[a] - [3.0, 1.0, 4.0][a]).abs() < 0.05, "{:?}", ff.v);
            assert!((ff.p[a] - 1.0).abs() < 0.01, "{:?}", ff.p);
        }
        // one parameter fewer per axis: its velocity is nearer the truth than the quadratic's
        let err = |s: &PolyState| {
            (0..3)
                .map(|a| (s.v[a] - [3.0, 1.0, 4.0][a]).powi(2))
                .sum::<f64>()
        };
        assert!(err(&ff) < err(&ca), "{} vs {}", err(&ff), err(&ca));
        // a hovering object and one pushed sideways are not in free fall; g = 0 is off
        for acc in [[0.0, 0.0, 0.0], [5.0, 0.0, -9.81]] {
            let p = throw(acc);
            let ca = poly_fit(&t, &p, &w, 2).unwrap();
            assert_eq!(free_fall(&t, &p, &ca, 9.81, 4.0), None, "{acc:?}");
        }
        assert_eq!(free_fall(&t, &p, &ca, 0.0, 4.0), None);
    }
}

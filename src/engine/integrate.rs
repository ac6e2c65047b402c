//! Integrating an identified model on a fixed output grid, with a blow-up guard; and the
//! model-based initial state.
//!
//! State `x = (p, v)` (6, positions relative to the window's reference point, m and m/s).
//! The model is `ṗ = v`, `v̇_e = Σ_c ξ_ec θ_c(p, v)` (see `library.rs`).
//!
//! * **Affine models** (only `1, x, y, z, vx, vy, vz` active — the default library) are integrated
//!   *exactly*: with the augmented state `(p, v, 1)` the model is `ẋ = M x` (7 × 7), and one
//!   propagator `E = exp(M dt)` (scaling and squaring with a Taylor series, accurate to rounding)
//!   advances every output step. That makes 20 members × 20 steps nearly free.
//! * **Nonlinear models** (position monomials of degree ≥ 2 active) use adaptive Dormand–Prince
//!   5(4) (rtol 1e-9, atol 1e-9 m) between output times, with a cap on the total number of steps.
//!
//! Guard: every output step must be finite, with speed ≤ `max_speed_mps` and acceleration ≤
//! `max_accel_mps2`; otherwise the integration stops with a [`Blowup`]. [`growth_rate`] gives the
//! largest real part of the eigenvalues of the linear part, checked before a model is trusted.

use super::library::{Column, Library};
use nalgebra::{DMatrix, SMatrix};

/// Why an integration was stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Blowup {
    /// A value became NaN or infinite.
    #[error("non-finite state")]
    NonFinite,
    /// Speed above the limit.
    #[error("speed above the limit")]
    Speed,
    /// Acceleration above the limit.
    #[error("acceleration above the limit")]
    Accel,
    /// The adaptive integrator needed too many steps (stiff or exploding model).
    #[error("too many integration steps")]
    Stiff,
}

/// Physical limits of a forecast.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// m/s.
    pub max_speed: f64,
    /// m/s².
    pub max_accel: f64,
}

type M7 = SMatrix<f64, 7, 7>;

/// True when only affine columns carry non-zero coefficients.
pub fn is_affine(coef: &DMatrix<f64>, lib: &Library) -> bool {
    (0..lib.n_cols()).all(|c| lib.is_affine(c) || (0..3).all(|e| coef[(e, c)] == 0.0))
}

/// The 7 × 7 generator of the affine part, state `(p, v, 1)`.
pub fn generator(coef: &DMatrix<f64>, lib: &Library) -> M7 {
    let mut m = M7::zeros();
    for i in 0..3 {
        m[(i, 3 + i)] = 1.0;
    }
    for e in 0..3 {
        m[(3 + e, 6)] = coef[(e, 0)];
        for j in 0..3 {
            m[(3 + e, j)] = coef[(e, lib.pos_col(j))];
            m[(3 + e, 3 + j)] = coef[(e, lib.vel_col(j))];
        }
    }
    m
}

/// `exp(A)` by scaling and squaring with a degree-18 Taylor series (‖A/2^s‖₁ ≤ 0.5).
pub fn expm<const N: usize>(a: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    let norm = (0..N)
        .map(|j| (0..N).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    if !norm.is_finite() {
        return SMatrix::from_element(f64::NAN);
    }
    let s = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let a = a / 2f64.powi(s);
    let mut term = SMatrix::<f64, N, N>::identity();
    let mut sum = term;
    for k in 1..=18 {
        term = term * a / k as f64;
        sum += term;
    }
    for _ in 0..s {
        sum = sum * sum;
    }
    sum
}

/// Largest real part of the eigenvalues of the linear part `[[0, I], [B, C]]`, 1/s.
pub fn growth_rate(coef: &DMatrix<f64>, lib: &Library) -> f64 {
    let g = generator(coef, lib);
    let a: SMatrix<f64, 6, 6> = g.fixed_view::<6, 6>(0, 0).into_owned();
    if !a.iter().all(|x| x.is_finite()) {
        return f64::INFINITY;
    }
    // block-diagonal (axis-decoupled) models: closed form per axis
    let coupled = (0..3)
        .any(|e| (0..3).any(|j| j != e && (a[(3 + e, j)] != 0.0 || a[(3 + e, 3 + j)] != 0.0)));
    if !coupled {
        let mut r = f64::NEG_INFINITY;
        for e in 0..3 {
            let ax = Axis {
                a: 0.0,
                b: a[(3 + e, e)],
                c: a[(3 + e, 3 + e)],
            };
            r = r.max(ax.growth_rate());
        }
        return r;
    }
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Acceleration of the (general) model at relative position `p`, velocity `v`.
pub fn accel(
    coef: &DMatrix<f64>,
    lib: &Library,
    p: [f64; 3],
    v: [f64; 3],
    buf: &mut [f64],
) -> [f64; 3] {
    lib.eval_pos(p, buf);
    let mut out = [0.0; 3];
    for (e, o) in out.iter_mut().enumerate() {
        let mut s = 0.0;
        for (c, col) in lib.columns().iter().enumerate() {
            let k = coef[(e, c)];
            if k == 0.0 {
                continue;
            }
            s += k * match *col {
                Column::Vel(i) => v[i],
                _ => buf[c],
            };
        }
        *o = s;
    }
    out
}

fn check(x: &[f64; 6], a: [f64; 3], lim: &Limits) -> Result<(), Blowup> {
    if !x.iter().chain(a.iter()).all(|v| v.is_finite()) {
        return Err(Blowup::NonFinite);
    }
    if (x[3] * x[3] + x[4] * x[4] + x[5] * x[5]).sqrt() > lim.max_speed {
        return Err(Blowup::Speed);
    }
    if (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt() > lim.max_accel {
        return Err(Blowup::Accel);
    }
    Ok(())
}

/// States at `dt, 2 dt, …, n dt` after `x0`. Affine models exactly, others by Dormand–Prince.
pub fn simulate(
    coef: &DMatrix<f64>,
    lib: &Library,
    x0: [f64; 6],
    dt: f64,
    n: usize,
    lim: &Limits,
) -> Result<Vec<[f64; 6]>, Blowup> {
    let mut out = Vec::with_capacity(n);
    if is_axis_decoupled(coef, lib) {
        // three independent 3 × 3 propagators: same exact result, a fraction of the cost
        let axes: [Axis; 3] = std::array::from_fn(|e| Axis::of(coef, lib, e));
        let props = axis_propagators(&axes, dt).ok_or(Blowup::NonFinite)?;
        let mut x = x0;
        for _ in 0..n {
            let mut acc = [0.0; 3];
            for e in 0..3 {
                let (p, v) = (x[e], x[3 + e]);
                let m = &props[e];
                x[e] = m[(0, 0)] * p + m[(0, 1)] * v + m[(0, 2)];
                x[3 + e] = m[(1, 0)] * p + m[(1, 1)] * v + m[(1, 2)];
                acc[e] = axes[e].a + axes[e].b * x[e] + axes[e].c * x[3 + e];
            }
            check(&x, acc, lim)?;
            out.push(x);
        }
        return Ok(out);
    }
    if is_affine(coef, lib) {
        let m = generator(coef, lib);
        let e = expm(&(m * dt));
        let mut x = nalgebra::SVector::<f64, 7>::from_fn(|i, _| if i < 6 { x0[i] } else { 1.0 });
        for _ in 0..n {
            x = e * x;
            let xs: [f64; 6] = std::array::from_fn(|i| x[i]);
            let a = m * x;
            check(&xs, [a[3], a[4], a[5]], lim)?;
            out.push(xs);
        }
        return Ok(out);
    }
    let mut buf = vec![0.0; lib.n_pos()];
    let mut f = |x: &[f64; 6]| -> [f64; 6] {
        let a = accel(coef, lib, [x[0], x[1], x[2]], [x[3], x[4], x[5]], &mut buf);
        [x[3], x[4], x[5], a[0], a[1], a[2]]
    };
    let mut x = x0;
    let mut h = dt / 4.0;
    let mut steps = 0usize;
    for _ in 0..n {
        let mut rem = dt;
        while rem > 1e-15 * dt {
            steps += 1;
            if steps > 20_000 {
                return Err(Blowup::Stiff);
            }
            let hh = h.min(rem);
            let (xn, err) = dopri_step(&mut f, &x, hh);
            let sc: f64 = (0..6)
                .map(|i| (err[i] / (1e-9 + 1e-9 * x[i].abs().max(xn[i].abs()))).powi(2))
                .sum::<f64>()
                / 6.0;
            let en = sc.sqrt();
            if !en.is_finite() {
                return Err(Blowup::NonFinite);
            }
            if en <= 1.0 {
                x = xn;
                rem -= hh;
            }
            h = hh * (0.9 * en.max(1e-10).powf(-0.2)).clamp(0.2, 5.0);
        }
        let d = f(&x);
        check(&x, [d[3], d[4], d[5]], lim)?;
        out.push(x);
    }
    Ok(out)
}

fn dopri_step(
    f: &mut impl FnMut(&[f64; 6]) -> [f64; 6],
    x: &[f64; 6],
    h: f64,
) -> ([f64; 6], [f64; 6]) {
    const C: [[f64; 6]; 6] = [
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
            0.0,
        ],
        [
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
        ],
    ];
    const E: [f64; 7] = [
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ];
    let mut k = [[0.0; 6]; 7];
    k[0] = f(x);
    for s in 0..6 {
        let mut y = *x;
        for (j, kj) in k.iter().enumerate().take(s + 1) {
            for i in 0..6 {
                y[i] += h * C[s][j] * kj[i];
            }
        }
        k[s + 1] = f(&y);
    }
    let mut xn = *x;
    for (j, kj) in k.iter().enumerate().take(6) {
        for i in 0..6 {
            xn[i] += h * C[5][j] * kj[i];
        }
    }
    let mut err = [0.0; 6];
    for (j, kj) in k.iter().enumerate() {
        for i in 0..6 {
            err[i] += h * E[j] * kj[i];
        }
    }
    (xn, err)
}

/// Recency weights `exp((t − t_ref)/tau_s)` of samples at times `t` (≤ `t_ref`), 0 below 1e-3;
/// `tau_s = 0` weighs every sample alike.
pub fn recency_weights(t: &[f64], t_ref: f64, tau_s: f64) -> Vec<f64> {
    if !(tau_s > 0.0) {
        return vec![1.0; t.len()];
    }
    t.iter()
        .map(|&x| {
            let v = ((x - t_ref) / tau_s).exp();
            if v < 1e-3 {
                0.0
            } else {
                v
            }
        })
        .collect()
}

/// The state at local time 0 that makes the affine model's trajectory closest (weighted least
/// squares) to the observed relative positions `p` at local times `t` (≤ 0, increasing).
///
/// The trajectory is linear in the state: `p(Δ) = R(Δ) (x, 1)` with `R(Δ) = [I 0 0] exp(MΔ)`, which
/// is propagated backwards from Δ = 0 sample by sample with a degree-12 Taylor series (steps with
/// ‖MΔ‖₁ ≤ 0.25: error below 1e-15). Returns `None` for non-affine models or singular fits.
pub fn fit_initial_state(
    coef: &DMatrix<f64>,
    lib: &Library,
    t: &[f64],
    p: &[[f64; 3]],
    w: &[f64],
) -> Option<[f64; 6]> {
    if !is_affine(coef, lib) || t.len() < 3 {
        return None;
    }
    if is_axis_decoupled(coef, lib) {
        // per axis: 2 unknowns, 3 × 3 propagation of one row
        let first = w.iter().position(|&x| x > 0.0)?;
        let axes: [Axis; 3] = std::array::from_fn(|e| Axis::of(coef, lib, e));
        let pa: [Vec<f64>; 3] = std::array::from_fn(|e| p[first..].iter().map(|q| q[e]).collect());
        let st = axis_states(
            &axes,
            &t[first..],
            &pa.each_ref().map(|v| v.as_slice()),
            &w[first..],
        );
        let mut out = [0.0; 6];
        for e in 0..3 {
            let (p0, v0) = st[e]?;
            out[e] = p0;
            out[3 + e] = v0;
        }
        return Some(out);
    }
    let m = generator(coef, lib);
    let norm = (0..7)
        .map(|j| (0..7).map(|i| m[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut r = SMatrix::<f64, 3, 7>::zeros();
    for i in 0..3 {
        r[(i, i)] = 1.0;
    }
    let mut nrm = SMatrix::<f64, 6, 6>::zeros();
    let mut rhs = SMatrix::<f64, 6, 1>::zeros();
    let mut at = 0.0;
    let mut used = 0;
    for k in (0..t.len()).rev() {
        if w[k] <= 0.0 {
            continue;
        }
        let span = t[k] - at;
        let nsub = ((span.abs() * norm / 0.25).ceil() as usize).max(1);
        if nsub > 10_000 {
            return None;
        }
        let hm = m * (span / nsub as f64);
        for _ in 0..nsub {
            let mut term = r;
            let mut acc = r;
            for j in 1..=12 {
                term = term * hm / j as f64;
                acc += term;
            }
            r = acc;
        }
        at = t[k];
        let a: SMatrix<f64, 3, 6> = r.fixed_view::<3, 6>(0, 0).into_owned();
        let y = SMatrix::<f64, 3, 1>::from_fn(|i, _| p[k][i] - r[(i, 6)]);
        nrm += a.transpose() * a * w[k];
        rhs += a.transpose() * y * w[k];
        used += 1;
    }
    if used < 3 {
        return None;
    }
    let scale = (0..6).map(|i| nrm[(i, i)]).fold(0.0, f64::max);
    let reg = nrm + SMatrix::<f64, 6, 6>::identity() * (1e-13 * scale);
    let x = reg.cholesky()?.solve(&rhs);
    let out: [f64; 6] = std::array::from_fn(|i| x[i]);
    out.iter().all(|v| v.is_finite()).then_some(out)
}

#[cfg(test)]
mod tests {
    #[test]
    fn taylor_orders_from_thresholds_equal_the_bound_loop() {
        // the loop the thresholds replaced: the first order whose bound x^K / K! is <= 1e-17
        let looped = |x: f64| {
            let (mut order, mut bound) = (1usize, x);
            while order < 16 && bound > 1e-17 {
                order += 1;
                bound *= x * INV[order];
            }
            order
        };
        let mut x = 1e-20;
        while x <= 0.25 {
            let (_, _, order) = taylor_plan(x, 1.0).expect("a plan");
            assert_eq!(order, looped(x), "x = {x:e}");
            x *= 1.001;
        }
        // and right at every threshold, from both sides
        for &xk in ORDER_AT.iter().filter(|&&xk| xk <= 0.25) {
            for y in [
                xk,
                f64::from_bits(xk.to_bits() + 1),
                f64::from_bits(xk.to_bits() - 1),
            ] {
                let (_, _, order) = taylor_plan(y, 1.0).expect("a plan");
                assert_eq!(order, looped(y), "x = {y:e}");
            }
        }
    }

    #[test]
    fn axis_propagators_equal_the_matrix_exponential() {
        use super::*;
        let axes = [
            Axis {
                a: -9.81,
                b: 0.0,
                c: -0.3,
            },
            Axis {
                a: 0.4,
                b: -2.25,
                c: 0.0,
            },
            Axis {
                a: 0.0,
                b: 0.0,
                c: 0.0,
            },
        ];
        for dt in [1e-4, 0.05, 0.1, 0.7, 3.0] {
            let p = axis_propagators(&axes, dt).unwrap();
            for e in 0..3 {
                let want = expm(&(axes[e].gen() * dt));
                assert!(
                    (p[e] - want).abs().max() < 1e-13 * (1.0 + want.abs().max()),
                    "{dt} {e}"
                );
            }
        }
        let bad = [
            Axis {
                a: f64::NAN,
                b: 0.0,
                c: 0.0,
            },
            axes[1],
            axes[2],
        ];
        assert!(axis_propagators(&bad, 0.1).is_none());
    }

    use super::*;
    use crate::engine::config::Coupling;

    #[test]
    fn expm_matches_rotation() {
        let mut a = SMatrix::<f64, 2, 2>::zeros();
        a[(0, 1)] = -3.0;
        a[(1, 0)] = 3.0;
        let e = expm(&a);
        assert!((e[(0, 0)] - 3f64.cos()).abs() < 1e-14 && (e[(1, 0)] - 3f64.sin()).abs() < 1e-14);
    }

    #[test]
    fn affine_and_dopri_agree_on_oscillator() {
        let lib = Library::new(Coupling::Axis, 2);
        let mut coef = DMatrix::zeros(3, lib.n_cols());
        coef[(0, lib.pos_col(0))] = -4.0;
        coef[(0, lib.vel_col(0))] = -0.2;
        coef[(1, 0)] = -9.81;
        let lim = Limits {
            max_speed: 100.0,
            max_accel: 100.0,
        };
        let x0 = [1.0, 0.0, 0.0, 0.0, 2.0, 0.0];
        let exact = simulate(&coef, &lib, x0, 0.1, 20, &lim).unwrap();
        // same model plus a zero-effect nonlinear column forces Dormand–Prince
        let mut c2 = coef.clone();
        c2[(2, 4)] = 1e-300;
        let rk = simulate(&c2, &lib, x0, 0.1, 20, &lim).unwrap();
        for (a, b) in exact.iter().zip(&rk) {
            for i in 0..6 {
                assert!((a[i] - b[i]).abs() < 1e-7, "{a:?} {b:?}");
            }
        }
        let t = 2.0;
        assert!((exact[19][1] - (2.0 * t - 0.5 * 9.81 * t * t)).abs() < 1e-11);
        // x decays, y and z are ballistic (eigenvalue 0)
        assert!(growth_rate(&coef, &lib).abs() < 1e-12);
    }

    #[test]
    fn blowup_is_flagged() {
        let lib = Library::new(Coupling::Axis, 1);
        let mut coef = DMatrix::zeros(3, lib.n_cols());
        coef[(0, 1)] = 25.0; // ẍ = 25 x: growth rate 5 / s
        assert!((growth_rate(&coef, &lib) - 5.0).abs() < 1e-12);
        let lim = Limits {
            max_speed: 100.0,
            max_accel: 50.0,
        };
        assert!(simulate(&coef, &lib, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.1, 20, &lim).is_err());
    }

    #[test]
    fn initial_state_fit_recovers_state() {
        let lib = Library::new(Coupling::Axis, 1);
        let mut coef = DMatrix::zeros(3, lib.n_cols());
        let w = 1.3;
        coef[(0, lib.pos_col(0))] = -w * w;
        coef[(1, lib.pos_col(1))] = -w * w;
        coef[(2, 0)] = -9.81;
        // truth: x = cos(w t), y = sin(w t), z = 2 t - g t²/2 (local t <= 0), state at 0: (1, 0, 0, 0, w, 2)
        let t: Vec<f64> = (0..40)
            .map(|i| -1.5 + (i as f64).powf(1.1) * 0.0344)
            .filter(|&x| x <= 0.0)
            .collect();
        let p: Vec<[f64; 3]> = t
            .iter()
            .map(|&s| [(w * s).cos(), (w * s).sin(), 2.0 * s - 4.905 * s * s])
            .collect();
        let wts = vec![1.0; t.len()];
        let x = fit_initial_state(&coef, &lib, &t, &p, &wts).unwrap();
        let want = [1.0, 0.0, 0.0, 0.0, w, 2.0];
        for i in 0..6 {
            assert!((x[i] - want[i]).abs() < 1e-9, "{x:?}");
        }
    }
}

/// `ORDER_AT[k − 1]` is the largest `x` with `x^k / k! ≤ 1e-17` (k = 1..15), by bisection on the
/// same products as the series' bound: the Taylor order of a step with `x = ‖A‖·|h|` (≤ 0.25) is
/// 1 + the number of these that `x` exceeds. (Comparisons that do not depend on each other: the
/// loop that multiplied the bound up order by order was a chain as long as the series itself.)
const ORDER_AT: [f64; 15] = {
    let mut out = [0.0; 15];
    let mut k = 1;
    while k <= 15 {
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        let mut it = 0;
        while it < 200 {
            let mid = 0.5 * (lo + hi);
            let mut bound = 1.0;
            let mut j = 1;
            while j <= k {
                bound *= mid * INV[j];
                j += 1;
            }
            if bound > 1e-17 {
                hi = mid;
            } else {
                lo = mid;
            }
            it += 1;
        }
        out[k - 1] = lo;
        k += 1;
    }
    out
};

const INV: [f64; 17] = [
    0.0,
    1.0,
    0.5,
    1.0 / 3.0,
    0.25,
    0.2,
    1.0 / 6.0,
    1.0 / 7.0,
    0.125,
    1.0 / 9.0,
    0.1,
    1.0 / 11.0,
    1.0 / 12.0,
    1.0 / 13.0,
    1.0 / 14.0,
    1.0 / 15.0,
    0.0625,
];

/// One decoupled axis of an affine model: `p̈ = a + b p + c ṗ` (p relative, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    /// Constant term, m/s².
    pub a: f64,
    /// Position coefficient, 1/s².
    pub b: f64,
    /// Velocity coefficient, 1/s.
    pub c: f64,
}

impl Axis {
    /// Axis `e` of an axis-decoupled affine model.
    pub fn of(coef: &DMatrix<f64>, lib: &Library, e: usize) -> Self {
        Self {
            a: coef[(e, 0)],
            b: coef[(e, lib.pos_col(e))],
            c: coef[(e, lib.vel_col(e))],
        }
    }

    /// Norm `max(|b|, 1 + |c|)` of the generator's 2 × 2 block, which sets the Taylor steps of a
    /// propagation; `None` when a coefficient is not finite (`f64::max` alone would hide a NaN).
    pub fn norm(&self) -> Option<f64> {
        (self.a.is_finite() && self.b.is_finite() && self.c.is_finite())
            .then(|| self.b.abs().max(1.0 + self.c.abs()))
    }

    /// Largest real part of the eigenvalues of `p̈ = b p + c ṗ` (1/s): how fast the axis can grow.
    pub fn growth_rate(&self) -> f64 {
        let disc = self.c * self.c + 4.0 * self.b;
        if disc >= 0.0 {
            0.5 * (self.c + disc.sqrt())
        } else {
            0.5 * self.c
        }
    }

    /// The generator `M` of `(p, v, 1)`: `d/dt (p, v, 1) = M (p, v, 1)`.
    #[cfg(test)]
    fn gen(&self) -> SMatrix<f64, 3, 3> {
        SMatrix::<f64, 3, 3>::new(0.0, 1.0, 0.0, self.b, self.c, self.a, 0.0, 0.0, 0.0)
    }
}

/// True when no equation uses another axis' position or velocity and only affine columns are active.
pub fn is_axis_decoupled(coef: &DMatrix<f64>, lib: &Library) -> bool {
    is_affine(coef, lib)
        && (0..3).all(|e| {
            (0..3).all(|j| {
                j == e || (coef[(e, lib.pos_col(j))] == 0.0 && coef[(e, lib.vel_col(j))] == 0.0)
            })
        })
}

/// Rows `r(t_k) = e₀ᵀ exp(M (t_k − t0))` of one axis for increasing times `t` (any side of `t0`):
/// the position at `t_k` is `r · (p(t0), v(t0), 1)`. Stepped sample to sample with a Taylor series
/// truncated at rounding (steps with ‖MΔ‖₁ ≤ 0.25); `axis_rows_many` with one axis.
///
/// The generator `M = [[0, 1, 0], [b, c, a], [0, 0, 0]]` is applied in its structured form
/// (`r·M = (r₁b, r₀ + r₁c, r₁a)`). The constant's column never feeds back into the position and
/// velocity components, so step sizes and the Taylor order follow the 2 × 2 block's norm
/// [`Axis::norm`] only: the third component's truncation error is relative to its own size.
pub fn axis_rows(ax: &Axis, t: &[f64], t0: f64) -> Option<Vec<[f64; 3]>> {
    let mut out = vec![Vec::new()];
    axis_rows_many(std::slice::from_ref(ax), t, t0, &mut out)?;
    out.pop()
}

/// Weighted least-squares state `(p, v)` at the reference time of `rows` (see [`axis_rows`])
/// from positions `p` (m). `None` when singular or non-finite.
pub fn axis_state_fit(rows: &[[f64; 3]], p: &[f64], w: &[f64]) -> Option<(f64, f64)> {
    let (mut a11, mut a12, mut a22, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut used = 0;
    for ((r, &y), &wk) in rows.iter().zip(p).zip(w) {
        if wk <= 0.0 {
            continue;
        }
        let z = y - r[2];
        a11 += wk * r[0] * r[0];
        a12 += wk * r[0] * r[1];
        a22 += wk * r[1] * r[1];
        b1 += wk * r[0] * z;
        b2 += wk * r[1] * z;
        used += 1;
    }
    if used < 2 {
        return None;
    }
    let reg = 1e-13 * a11.max(a22);
    let (a11, a22) = (a11 + reg, a22 + reg);
    let det = a11 * a22 - a12 * a12;
    if !(det > 0.0) || !det.is_finite() {
        return None;
    }
    let p0 = (a22 * b1 - a12 * b2) / det;
    let v0 = (a11 * b2 - a12 * b1) / det;
    (p0.is_finite() && v0.is_finite()).then_some((p0, v0))
}

/// [`axis_state_fit`] of each axis' model on its positions `p[i]` (stamps `t`, weights `w`
/// shared): the propagations in one batch of `axis_rows_many` (≤ 3 axes).
pub fn axis_states(axes: &[Axis], t: &[f64], p: &[&[f64]], w: &[f64]) -> Vec<Option<(f64, f64)>> {
    let k = axes.len().min(MANY);
    let mut bufs: Vec<Vec<[f64; 3]>> = vec![Vec::new(); k];
    let whole = axis_rows_many(&axes[..k], t, 0.0, &mut bufs).is_some();
    (0..k)
        .map(|i| {
            if !whole {
                axis_rows_many(&axes[i..i + 1], t, 0.0, &mut bufs[i..i + 1])?;
            }
            axis_state_fit(&bufs[i], p[i], w)
        })
        .collect()
}

/// `exp(M_e dt)` of each axis' generator `M_e` (see [`Axis`]), all in one batch of Taylor steps
/// (rows `e₀ᵀ exp(M dt)` and `e₁ᵀ exp(M dt)` as two lanes per axis; the third row is `e₂ᵀ`).
/// `None` for a non-finite or blown-up generator.
pub fn axis_propagators(axes: &[Axis; 3], dt: f64) -> Option<[SMatrix<f64, 3, 3>; 3]> {
    let mut m = ([0.0; MANY], [0.0; MANY], [0.0; MANY], 0.0f64);
    let mut r = [[0.0; MANY]; 3];
    for (e, ax) in axes.iter().enumerate() {
        m.3 = m.3.max(ax.norm()?);
        for row in 0..2 {
            let l = 2 * e + row;
            (m.0[l], m.1[l], m.2[l]) = (ax.b, ax.c, ax.a);
            r[row][l] = 1.0;
        }
    }
    step_lanes_dispatch(&mut r, &m, dt)?;
    Some(std::array::from_fn(|e| {
        let (l0, l1) = (2 * e, 2 * e + 1);
        SMatrix::<f64, 3, 3>::new(
            r[0][l0], r[1][l0], r[2][l0], r[0][l1], r[1][l1], r[2][l1], 0.0, 0.0, 1.0,
        )
    }))
}

/// [`step_lanes`] with `MANY` lanes, compiled for AVX-512F or AVX2 where the CPU has it (lane-wise
/// operations only: the same results on every path).
fn step_lanes_dispatch(
    r: &mut [[f64; MANY]; 3],
    m: &([f64; MANY], [f64; MANY], [f64; MANY], f64),
    span: f64,
) -> Option<()> {
    #[cfg(target_arch = "x86_64")]
    {
        if super::simd::avx512() {
            // SAFETY: the CPU supports AVX-512F (checked just above).
            return unsafe { step_lanes_avx512(r, m, span) };
        }
        if super::simd::avx2() {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { step_lanes_avx2(r, m, span) };
        }
    }
    step_lanes::<MANY>(r, m, span)
}

/// [`step_lanes`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn step_lanes_avx2(
    r: &mut [[f64; MANY]; 3],
    m: &([f64; MANY], [f64; MANY], [f64; MANY], f64),
    span: f64,
) -> Option<()> {
    step_lanes::<MANY>(r, m, span)
}

/// [`step_lanes`] compiled for AVX-512F (the same lane-wise operations: the same results).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn step_lanes_avx512(
    r: &mut [[f64; MANY]; 3],
    m: &([f64; MANY], [f64; MANY], [f64; MANY], f64),
    span: f64,
) -> Option<()> {
    step_lanes::<MANY>(r, m, span)
}

/// Most axes `axis_rows_many` steps at once.
pub(crate) const MANY: usize = 8;

/// [`axis_rows`] for up to `MANY` axes at once on the same stamps: their Taylor chains are
/// independent, so they are stepped side by side in lanes (structure of arrays, 4 or 8 lanes,
/// unused lanes run a zero model). Steps and orders follow the largest 2 × 2 norm of the batch (so
/// each row is at least as accurate as alone). On x86-64 the same code compiled for AVX-512F (more
/// than 4 axes: 8 lanes in one register) or AVX2 is chosen at run time where the CPU has it; the
/// operations are lane-wise, hence the results are the same on every path.
pub(crate) fn axis_rows_many(
    axes: &[Axis],
    t: &[f64],
    t0: f64,
    out: &mut [Vec<[f64; 3]>],
) -> Option<()> {
    #[cfg(target_arch = "x86_64")]
    {
        if axes.len() > 4 && super::simd::avx512() {
            // SAFETY: the CPU supports AVX-512F (checked just above).
            return unsafe { rows_lanes_avx512::<MANY>(axes, t, t0, out) };
        }
        if super::simd::avx2() {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe {
                if axes.len() <= 4 {
                    rows_lanes_avx2::<4>(axes, t, t0, out)
                } else {
                    rows_lanes_avx2::<MANY>(axes, t, t0, out)
                }
            };
        }
    }
    if axes.len() <= 4 {
        rows_lanes::<4>(axes, t, t0, out)
    } else {
        rows_lanes::<MANY>(axes, t, t0, out)
    }
}

/// [`rows_lanes`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn rows_lanes_avx2<const L: usize>(
    axes: &[Axis],
    t: &[f64],
    t0: f64,
    out: &mut [Vec<[f64; 3]>],
) -> Option<()> {
    rows_lanes::<L>(axes, t, t0, out)
}

/// [`rows_lanes`] compiled for AVX-512F (8 lanes in one register; the same lane-wise operations:
/// the same results).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn rows_lanes_avx512<const L: usize>(
    axes: &[Axis],
    t: &[f64],
    t0: f64,
    out: &mut [Vec<[f64; 3]>],
) -> Option<()> {
    rows_lanes::<L>(axes, t, t0, out)
}

/// The body of `axis_rows_many` with `L ≥ axes.len()` lanes.
#[inline(always)]
fn rows_lanes<const L: usize>(
    axes: &[Axis],
    t: &[f64],
    t0: f64,
    out: &mut [Vec<[f64; 3]>],
) -> Option<()> {
    let k = axes.len();
    if k == 0 || k > L || out.len() < k {
        return None;
    }
    let mut norm = 0.0f64;
    for ax in axes {
        norm = norm.max(ax.norm()?);
    }
    for o in out.iter_mut().take(k) {
        o.clear();
        o.resize(t.len(), [0.0; 3]);
    }
    let (mut bs, mut cs, mut as_) = ([0.0; L], [0.0; L], [0.0; L]);
    for (l, ax) in axes.iter().enumerate() {
        bs[l] = ax.b;
        cs[l] = ax.c;
        as_[l] = ax.a;
    }
    let split = t.partition_point(|&x| x < t0);
    let m = (bs, cs, as_, norm);
    let start = [[1.0; L], [0.0; L], [0.0; L]];
    let mut r = start;
    let mut at = t0;
    for i in split..t.len() {
        step_lanes(&mut r, &m, t[i] - at)?;
        at = t[i];
        for l in 0..k {
            out[l][i] = [r[0][l], r[1][l], r[2][l]];
        }
    }
    let mut r = start;
    let mut at = t0;
    for i in (0..split).rev() {
        step_lanes(&mut r, &m, t[i] - at)?;
        at = t[i];
        for l in 0..k {
            out[l][i] = [r[0][l], r[1][l], r[2][l]];
        }
    }
    Some(())
}

/// One Taylor step of span `span` (s) of the lanes' rows `r[component][lane]`; `m` = the lanes'
/// (b, c, a) and the batch norm.
#[inline(always)]
fn step_lanes<const L: usize>(
    r: &mut [[f64; L]; 3],
    m: &([f64; L], [f64; L], [f64; L], f64),
    span: f64,
) -> Option<()> {
    let (bs, cs, as_, norm) = m;
    let (nsub, hs, order) = taylor_plan(span, *norm)?;
    // r·exp(M h) = Σ_k v_k / k! with v_k = v_{k−1}·(M h), M h = [[0, h, 0], [b h, c h, a h], 0]:
    // the factorials stay off the dependency chain from one order to the next
    let bh: [f64; L] = std::array::from_fn(|l| bs[l] * hs);
    let ch: [f64; L] = std::array::from_fn(|l| cs[l] * hs);
    let ah: [f64; L] = std::array::from_fn(|l| as_[l] * hs);
    for _ in 0..nsub {
        let mut v0 = r[0];
        let mut v1 = r[1];
        let mut acc = *r;
        let mut f = 1.0;
        for inv in &INV[1..=order] {
            f *= inv;
            for l in 0..L {
                let n0 = v1[l] * bh[l];
                let n1 = v0[l] * hs + v1[l] * ch[l];
                let n2 = v1[l] * ah[l];
                v0[l] = n0;
                v1[l] = n1;
                acc[0][l] += n0 * f;
                acc[1][l] += n1 * f;
                acc[2][l] += n2 * f;
            }
        }
        *r = acc;
    }
    Some(())
}

/// Weighted least squares of `(p0, v0, a)` of one axis on given rows (positions `r0 p0 + r1 v0 +
/// a r2`, rows of the generator at `a = 1`): the state, `a` and the weighted residual sum of
/// squares. With `e`, also the residuals scaled by `sw` (`sw[k] = √max(w[k], 0)`, one per row).
fn linear_fit_rows(
    rows: &[[f64; 3]],
    p: &[f64],
    w: &[f64],
    e: Option<(&mut Vec<f64>, &[f64])>,
) -> Option<(f64, f64, f64, f64)> {
    // the normal matrix's six distinct entries (the products of a symmetric outer product)
    let (mut n00, mut n01, mut n02, mut n11, mut n12, mut n22) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut r = [0.0f64; 3];
    for ((row, &y), &wk) in rows.iter().zip(p).zip(w) {
        if wk <= 0.0 {
            continue;
        }
        let v = [row[0], row[1], row[2]];
        n00 += v[0] * v[0] * wk;
        n01 += v[0] * v[1] * wk;
        n02 += v[0] * v[2] * wk;
        n11 += v[1] * v[1] * wk;
        n12 += v[1] * v[2] * wk;
        n22 += v[2] * v[2] * wk;
        let yw = y * wk;
        r[0] += v[0] * yw;
        r[1] += v[1] * yw;
        r[2] += v[2] * yw;
    }
    let n = SMatrix::<f64, 3, 3>::new(n00, n01, n02, n01, n11, n12, n02, n12, n22);
    let r = SMatrix::<f64, 3, 1>::new(r[0], r[1], r[2]);
    let scale = (0..3).map(|i| n[(i, i)]).fold(0.0, f64::max);
    let x = (n + SMatrix::<f64, 3, 3>::identity() * (1e-12 * scale))
        .cholesky()?
        .solve(&r);
    let mut rss = 0.0;
    match e {
        Some((e, sw)) => {
            e.clear();
            for (((row, &y), &wk), &s) in rows.iter().zip(p).zip(w).zip(sw) {
                let res = y - row[0] * x[0] - row[1] * x[1] - row[2] * x[2];
                if wk > 0.0 {
                    rss += wk * res.powi(2);
                }
                e.push(s * res);
            }
        }
        None => {
            for ((row, &y), &wk) in rows.iter().zip(p).zip(w) {
                if wk > 0.0 {
                    rss += wk * (y - row[0] * x[0] - row[1] * x[1] - row[2] * x[2]).powi(2);
                }
            }
        }
    }
    (x.iter().all(|v| v.is_finite()) && rss.is_finite()).then_some((x[0], x[1], x[2], rss))
}

/// Output-error refinement of the axes of an identified affine model (variable projection), up to
/// [`MAX_REFINED`] axes on the same stamps and weights, in lockstep.
///
/// The weak form picks the *support*; its coefficients are noisy, because every weak row sees the
/// noise of the same samples. Here the active coefficients are re-estimated by matching the model's
/// trajectory to the samples: for given `(b, c)` the best `(p0, v0, a)` is linear least squares
/// (weights `w`), and `(b, c)` (those active) are improved by Gauss–Newton on the projected
/// residual (Jacobian by forward differences; at most 8 iterations; a step is kept only if it
/// lowers the residual, else it is halved up to 4 times). Returns per axis, in order, the refined
/// axis and state at local time 0, or `None` when the fit fails.
///
/// Every point is evaluated together with its finite-difference probes, and all axes' points of
/// a step of the iteration are one batch of `axis_rows_many` (two when three axes fit both `b`
/// and `c`: 9 lanes for `MANY` = 8), and a batch costs about as much as a single row (a
/// propagation is bound by the latency of its Taylor chain, not by arithmetic).
/// So an accepted step already carries the Jacobian of the next iteration, and an iteration costs
/// one batched propagation instead of two per axis.
pub fn refine_axes(axes: &[(Axis, &[f64])], t: &[f64], w: &[f64]) -> Vec<Option<(Axis, f64, f64)>> {
    type Fit = (f64, f64, f64, f64);
    let na = axes.len().min(MAX_REFINED);
    let n = t.len();
    let uses = |i: usize| (axes[i].0.b != 0.0, axes[i].0.c != 0.0);
    /// A point, its projected fit and residual, and the (residual, step, is b) of its probes.
    struct Point {
        b: f64,
        c: f64,
        fit: Fit,
        e: Vec<f64>,
        probes: Vec<(Vec<f64>, f64, bool)>,
    }
    let mut bufs: Vec<Vec<[f64; 3]>> = vec![Vec::new(); MANY];
    // the residuals' weights
    let sw: Vec<f64> = w.iter().map(|&x| x.max(0.0).sqrt()).collect();
    // evaluates each (axis, b, c) with its probes; `None` where the point or a probe fails
    let mut eval = |pts: &[(usize, f64, f64)]| -> Vec<Option<Point>> {
        // lanes: (point index, b, c, probe: None for the point itself, else (step, is the b probe))
        type Lane = (usize, f64, f64, Option<(f64, bool)>);
        let mut lanes: Vec<Lane> = Vec::with_capacity(3 * pts.len());
        for (k, &(i, b, c)) in pts.iter().enumerate() {
            lanes.push((k, b, c, None));
            let (use_b, use_c) = uses(i);
            if use_b {
                let bb = b + 1e-6 * (1.0 + b.abs());
                lanes.push((k, bb, c, Some((bb - b, true))));
            }
            if use_c {
                let cc = c + 1e-6 * (1.0 + c.abs());
                lanes.push((k, b, cc, Some((cc - c, false))));
            }
        }
        let mut out: Vec<Option<Point>> = Vec::with_capacity(pts.len());
        let mut ok = vec![true; pts.len()];
        let mut res: Vec<Option<(Fit, Vec<f64>)>> = Vec::with_capacity(lanes.len());
        for chunk in lanes.chunks(MANY) {
            let batch: Vec<Axis> = chunk
                .iter()
                .map(|l| Axis {
                    a: 1.0,
                    b: l.1,
                    c: l.2,
                })
                .collect();
            // a batch steps with its largest norm: if that fails, each lane is tried alone
            let whole = axis_rows_many(&batch, t, 0.0, &mut bufs).is_some();
            for (l, lane) in chunk.iter().enumerate() {
                let rows_ok = whole
                    || axis_rows_many(&batch[l..l + 1], t, 0.0, &mut bufs[l..l + 1]).is_some();
                let p = axes[pts[lane.0].0].1;
                let mut e = Vec::with_capacity(n);
                let r = rows_ok
                    .then(|| linear_fit_rows(&bufs[l], p, w, Some((&mut e, &sw))))
                    .flatten()
                    .map(|fit| (fit, e));
                res.push(r);
            }
        }
        let mut at = 0;
        for (k, &(_, b, c)) in pts.iter().enumerate() {
            let mut point: Option<Point> = None;
            while at < lanes.len() && lanes[at].0 == k {
                match (res[at].take(), lanes[at].3) {
                    (Some((fit, e)), None) => {
                        point = Some(Point {
                            b,
                            c,
                            fit,
                            e,
                            probes: Vec::with_capacity(2),
                        })
                    }
                    (Some((_, e)), Some((step, is_b))) if step > 0.0 => {
                        if let Some(pt) = point.as_mut() {
                            pt.probes.push((e, step, is_b));
                        }
                    }
                    _ => ok[k] = false,
                }
                at += 1;
            }
            out.push(point.map(|mut pt| {
                if !ok[k] {
                    pt.probes.clear(); // no Jacobian: the point is kept, the iteration stops
                }
                pt
            }));
        }
        out
    };
    // per axis: the best point and whether it still iterates
    let first = eval(
        &(0..na)
            .map(|i| (i, axes[i].0.b, axes[i].0.c))
            .collect::<Vec<_>>(),
    );
    let mut st: Vec<Option<(Point, bool)>> = first
        .into_iter()
        .enumerate()
        .map(|(i, p)| {
            p.map(|p| {
                let live = axes[i].0.b != 0.0 || axes[i].0.c != 0.0;
                (p, live)
            })
        })
        .collect();
    let nparam = |i: usize| uses(i).0 as usize + uses(i).1 as usize;
    for _ in 0..8 {
        // Gauss–Newton step of each live axis: (axis, db, dc)
        let mut steps: Vec<(usize, f64, f64)> = Vec::with_capacity(na);
        for i in 0..na {
            let Some((pt, live)) = st[i].as_mut().filter(|s| s.1) else {
                continue;
            };
            if pt.probes.len() != nparam(i) {
                *live = false; // a probe failed: keep the best point so far
                continue;
            }
            // Jacobian columns (forward differences of the projected residual)
            let cols: Vec<(Vec<f64>, bool)> = pt
                .probes
                .iter()
                .map(|(e, hh, is_b)| {
                    let col = e.iter().zip(&pt.e).map(|(x, y)| (x - y) / hh).collect();
                    (col, *is_b)
                })
                .collect();
            match gauss_newton_step(&cols, &pt.e) {
                // converged: the best step left would lower the residual by less than 1e-6 of it
                // (its coefficient change is then far inside the noise)
                Some((db, dc, predicted)) if predicted > 1e-6 * pt.fit.3 => steps.push((i, db, dc)),
                _ => *live = false,
            }
        }
        if steps.is_empty() {
            break;
        }
        // line search in lockstep: a step is kept only if it lowers the residual, else halved
        let before: Vec<f64> = st
            .iter()
            .map(|s| s.as_ref().map_or(0.0, |s| s.0.fit.3))
            .collect();
        let mut improved = vec![false; na];
        let mut last = vec![(0.0, 0.0); na];
        for _ in 0..5 {
            steps.retain(|&(_, db, dc)| db.is_finite() && dc.is_finite());
            if steps.is_empty() {
                break;
            }
            let pts: Vec<(usize, f64, f64)> = steps
                .iter()
                .map(|&(i, db, dc)| {
                    let s = &st[i].as_ref().expect("a stepping axis has a state").0;
                    (i, s.b + db, s.c + dc)
                })
                .collect();
            let res = eval(&pts);
            let mut next = Vec::with_capacity(steps.len());
            for (&(i, db, dc), r) in steps.iter().zip(res) {
                let s = st[i].as_mut().expect("a stepping axis has a state");
                last[i] = (db, dc);
                match r {
                    Some(p) if p.fit.3 < s.0.fit.3 => {
                        s.0 = p;
                        improved[i] = true;
                    }
                    _ => {
                        next.push((i, db * 0.5, dc * 0.5));
                        last[i] = (db * 0.5, dc * 0.5);
                    }
                }
            }
            steps = next;
        }
        for i in 0..na {
            let Some((pt, live)) = st[i].as_mut().filter(|s| s.1) else {
                continue;
            };
            let (db, dc) = last[i];
            if !improved[i]
                || (db.abs() < 1e-9 * (1.0 + pt.b.abs()) && dc.abs() < 1e-9 * (1.0 + pt.c.abs()))
                || before[i] - pt.fit.3 <= 1e-9 * before[i]
            {
                *live = false;
            }
        }
    }
    // the constant keeps its place in the support: an inactive `a` stays 0 (refit without it)
    let refit: Vec<Axis> = (0..na)
        .map(|i| match &st[i] {
            Some((p, _)) if axes[i].0.a == 0.0 => Axis {
                a: 0.0,
                b: p.b,
                c: p.c,
            },
            _ => Axis {
                a: 0.0,
                b: 0.0,
                c: 0.0,
            },
        })
        .collect();
    let ps: Vec<&[f64]> = axes[..na].iter().map(|a| a.1).collect();
    let restated = if (0..na).any(|i| axes[i].0.a == 0.0) {
        axis_states(&refit, t, &ps, w)
    } else {
        vec![None; na]
    };
    (0..na)
        .map(|i| {
            let (p, _) = st[i].as_ref()?;
            if axes[i].0.a == 0.0 {
                let (p0, v0) = restated[i]?;
                return Some((
                    Axis {
                        a: 0.0,
                        b: p.b,
                        c: p.c,
                    },
                    p0,
                    v0,
                ));
            }
            let (p0, v0, a, _) = p.fit;
            Some((Axis { a, b: p.b, c: p.c }, p0, v0))
        })
        .collect()
}

/// Most axes [`refine_axes`] refines at once.
pub const MAX_REFINED: usize = 3;

/// The Gauss–Newton step `(db, dc)` of `min ‖e0 + J δ‖` for Jacobian columns `(column, is the b
/// column)` (one or two), and the decrease of the residual it predicts; `None` when singular.
fn gauss_newton_step(cols: &[(Vec<f64>, bool)], e0: &[f64]) -> Option<(f64, f64, f64)> {
    let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
    if cols.len() == 2 {
        let (j0, j1) = (&cols[0].0, &cols[1].0);
        let (a00, a01, a11) = (dot(j0, j0), dot(j0, j1), dot(j1, j1));
        let (g0, g1) = (dot(j0, e0), dot(j1, e0));
        let reg = 1e-12 * (a00 + a11);
        let det = (a00 + reg) * (a11 + reg) - a01 * a01;
        if !(det > 0.0) {
            return None;
        }
        let (d0, d1) = (
            -((a11 + reg) * g0 - a01 * g1) / det,
            -((a00 + reg) * g1 - a01 * g0) / det,
        );
        Some((d0, d1, -(g0 * d0 + g1 * d1)))
    } else {
        let j0 = &cols.first()?.0;
        let a00 = dot(j0, j0);
        if !(a00 > 0.0) {
            return None;
        }
        let g = dot(j0, e0);
        let d = -g / a00;
        if cols[0].1 {
            Some((d, 0.0, -g * d))
        } else {
            Some((0.0, d, -g * d))
        }
    }
}

/// Largest generator norm `max(|b|, 1 + |c|)` of an axis model that is propagated at all: `|b|`
/// = 2500 s⁻² is a natural frequency of 50 rad/s (8 Hz). Obstacles do not oscillate that fast (a
/// 2 cm amplitude would already exceed the 50 m/s² acceleration guard), but a model fitted to noise
/// can, and its propagation costs steps in proportion to the norm: a 300-sample window of a model
/// with `|b|` = 10⁶ took over a second in the node's load test. Such a model counts as blown up.
pub const MAX_AXIS_NORM: f64 = 2500.0;

/// Sub-steps of a Taylor propagation over `span` (s) for a system of norm `norm` (1/s): the number
/// of sub-steps (each with ‖A‖·h ≤ 0.25), their length h (s, signed like `span`) and the Taylor
/// order K with x^(K+1)/(K+1)! below 1e-17 for x = ‖A‖·|h|. `None` for a norm above
/// [`MAX_AXIS_NORM`] or when more than 10⁵ sub-steps would be needed (a blown-up model).
#[inline(always)]
fn taylor_plan(span: f64, norm: f64) -> Option<(usize, f64, usize)> {
    if !(norm <= MAX_AXIS_NORM) {
        return None;
    }
    // (multiplications by 1/k: a chain of divisions would dominate the cost of a short step)
    let nsub = ((span.abs() * norm * 4.0).ceil() as usize).max(1);
    if nsub > 100_000 {
        return None;
    }
    let hs = span / nsub as f64;
    let x = norm * hs.abs();
    let order = 1 + ORDER_AT.partition_point(|&xk| x > xk);
    Some((nsub, hs, order))
}

//! Choosing (τ, ν) by minimum AICc (thesis eq. 9) over the configured grid, scored on held-out rows.
//!
//! The rows of the weak system are ordered by test-function centre; the latest `holdout_frac` of
//! them (at least 2) are held out. Each grid point is fitted on the Gram sums of the earlier rows
//! (precomputed once: SR3 on a 3- or 7-column problem is then tiny, and the SR3 factor is computed
//! once per ν) and scored by the residual of the held-out rows:
//!
//! `AICc = m ln(RSS/m) + 2k + 2(k+1)(k+2)/(m − k − 2)`, m = held-out rows × 3, k = non-zero terms.
//!
//! Residuals are computed per row with row scaling by the held-out `b`'s RMS per axis, so that
//! the three axes count alike whatever their units. RSS is floored at 1e-20 of the held-out ‖b‖²
//! so that rounding-level differences between noise-free fits never decide (ties go to fewer
//! terms, then to the earlier grid point). For STLSQ, ν is not used: the grid is τ only.
//!
//! [`select_sim`] (the default score) chooses per equation by default (`selection_per_axis`):
//! each axis takes the (τ, ν) whose fit forecasts *its* held-out samples best by AICc (m = held-out
//! samples of that axis), since gravity on z and a turn in x–y want different thresholds. With
//! `enumerate_supports` the candidates of an axis also include every support of `[1, x, ẋ]`
//! (off: with the default whole-window grid fits it no longer changed the worst noisy ballistic
//! draw, see `tests/engine_recovery.rs`; with before-split fits it fixed draws that lost gravity
//! but cost up to 13 % ADE at 1 s on the Gazebo UAV files).

use super::config::{EngineConfig, Optimizer};
use super::library::Library;
use super::regress::{equation_problem_gated, Coefs, PruneCache};
use super::weak::LinearSystem;
use nalgebra::DMatrix;

/// The chosen hyperparameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Selection {
    /// Threshold τ (with per-axis selection: the largest of `tau_axes`).
    pub tau: f64,
    /// SR3 relaxation ν (0 for STLSQ; with per-axis selection: the one paired with `tau`).
    pub nu: f64,
    /// Threshold of each equation (x, y, z); all equal to `tau` with joint selection.
    pub tau_axes: [f64; 3],
    /// Relaxation of each equation.
    pub nu_axes: [f64; 3],
    /// Per equation, the support `[1, x, ẋ]` when the winner was one of the enumerated supports
    /// rather than a grid point (see [`select_sim`]); the ensemble then fits that support.
    pub support_axes: [Option<[bool; 3]>; 3],
    /// Its AICc.
    pub aicc: f64,
    /// Non-zero terms of the selected training fit.
    pub nnz: usize,
    /// Grid points evaluated.
    pub evaluated: usize,
    /// Hindcast RMSE (m, over the held-out samples and axes) of the selected model, the CV and
    /// the CA fallback and the still candidate (the CV fit's position, held), each fitted only on
    /// the samples before the split (see [`select_sim`]); `None` for the weak-residual selection.
    pub hindcast: Option<[f64; 4]>,
}

/// The noise gate per equation over all rows (see [`LinearSystem::rhs_is_noise`]).
pub fn gate(sys: &LinearSystem, cfg: &EngineConfig) -> [bool; 3] {
    std::array::from_fn(|e| sys.rhs_is_noise(e, 0, sys.rows(), cfg.signal_gate))
}

/// Rows held out for scoring out of `k` (at least 2, leaving at least 3 to fit).
pub fn holdout_rows(k: usize, frac: f64) -> usize {
    ((k as f64 * frac).round() as usize).clamp(2, k.saturating_sub(3).max(2))
}

/// AICc of thesis eq. 9.
pub fn aicc(rss: f64, m: usize, k: usize) -> f64 {
    let mf = m as f64;
    let denom = (m as f64 - k as f64 - 2.0).max(1.0);
    mf * (rss / mf).ln() + 2.0 * k as f64 + 2.0 * (k as f64 + 1.0) * (k as f64 + 2.0) / denom
}

/// Runs the grid. `sys` must have at least 5 rows.
pub fn select(sys: &LinearSystem, lib: &Library, cfg: &EngineConfig) -> Selection {
    let kk = sys.rows();
    let nval = holdout_rows(kk, cfg.holdout_frac);
    let nfit = kk - nval;
    let gram = sys.gram_range(0, nfit);
    let taus = cfg.tau_grid();
    let nus: Vec<f64> = if cfg.optimizer == Optimizer::Stlsq {
        vec![0.0]
    } else {
        cfg.nu_grid.clone()
    };

    // held-out rows, scaled per axis by their RMS so that axes count alike
    let mut scale = [0.0; 3];
    for (e, sc) in scale.iter_mut().enumerate() {
        let ss: f64 = (nfit..kk).map(|r| sys.b[(r, e)].powi(2)).sum();
        *sc = if ss > 0.0 {
            (nval as f64 / ss).sqrt()
        } else {
            0.0
        };
    }
    let bval_ss: f64 = (0..3)
        .map(|e| {
            (nfit..kk)
                .map(|r| (sys.b[(r, e)] * scale[e]).powi(2))
                .sum::<f64>()
        })
        .sum();
    let floor = 1e-20 * bval_ss.max(1e-300) + 1e-300;
    let zero = gate(sys, cfg);
    let problems: Vec<_> = (0..3)
        .map(|e| equation_problem_gated(&gram, lib.eq_cols(e), e, zero[e]))
        .collect();
    let m = nval * 3;

    let mut best: Option<Selection> = None;
    let mut evaluated = 0;
    for &nu in &nus {
        let chols: Vec<_> = problems
            .iter()
            .map(|p| if nu > 0.0 { p.factor(nu) } else { None })
            .collect();
        for &tau in &taus {
            let mut coef = DMatrix::<f64>::zeros(3, lib.n_cols());
            let mut k = 0;
            for e in 0..3 {
                let pr = &problems[e];
                let wn = match (cfg.optimizer, &chols[e]) {
                    (Optimizer::Stlsq, _) | (_, None) => pr.stlsq(tau, cfg.max_iter),
                    (opt, Some(ch)) => pr.sr3(ch, nu, tau, opt == Optimizer::Sr3L0, cfg.max_iter),
                };
                let w = pr.denormalize(&wn);
                for (i, &c) in lib.eq_cols(e).iter().enumerate() {
                    coef[(e, c)] = w[i];
                    if w[i] != 0.0 {
                        k += 1;
                    }
                }
            }
            let mut rss = 0.0;
            for e in 0..3 {
                if scale[e] == 0.0 {
                    continue;
                }
                for r in nfit..kk {
                    let mut pred = 0.0;
                    for &c in lib.eq_cols(e) {
                        pred += sys.g[(r, c)] * coef[(e, c)];
                    }
                    rss += ((sys.b[(r, e)] - pred) * scale[e]).powi(2);
                }
            }
            evaluated += 1;
            let score = aicc(rss.max(floor), m, k);
            let better = match &best {
                None => true,
                Some(b) => {
                    score < b.aicc - 1e-9 * b.aicc.abs()
                        || (score <= b.aicc + 1e-9 * b.aicc.abs() && k < b.nnz)
                }
            };
            if better && score.is_finite() {
                best = Some(Selection {
                    tau,
                    nu,
                    tau_axes: [tau; 3],
                    nu_axes: [nu; 3],
                    support_axes: [None; 3],
                    aicc: score,
                    nnz: k,
                    evaluated: 0,
                    hindcast: None,
                });
            }
        }
    }
    let mut s = best.unwrap_or(Selection {
        tau: taus[0],
        nu: nus[0],
        tau_axes: [taus[0]; 3],
        nu_axes: [nus[0]; 3],
        support_axes: [None; 3],
        aicc: f64::INFINITY,
        nnz: 0,
        evaluated: 0,
        hindcast: None,
    });
    s.evaluated = evaluated;
    s
}

/// Selection scored by a short simulation (default for axis-decoupled affine libraries).
///
/// The window is split at `t_s = t_N − holdout_frac · T`. Each grid point is fitted on the Gram
/// sums of the whole window (`selection_fit_window`, default) or only of the test functions whose
/// support ends before `t_s` (no test function then sees a held-out sample); the fitted model's
/// state at `t_s` is fitted to the samples before it (model-based, weights
/// `exp((t − t_s)/ic_weight_tau_s)`), then the model forecasts the held-out samples.
///
/// Why the whole window by default: the forecast model is the whole window's fit, and the
/// pre-split fit's threshold path can differ from it, so that a (τ, ν) chosen on the pre-split
/// fit lands on another support of the whole-window fit. On the simulated projectile (1 cm noise,
/// 2 ms stamp jitter) that dropped gravity (`z̈ = 0`) in 4 of its 12 first forecasts. Scoring the
/// fit that is forecast costs the coefficients' independence from the held-out samples (their
/// test functions overlap them), not the state's: the state is still fitted before `t_s`. RSS is the squared forecast error in metres over held-out
/// samples and axes, so AICc directly rewards what the engine is for: models that *predict*.
/// Noise-fitting terms forecast badly and lose; models growing faster than `max_growth_rate_per_s`
/// score +∞. Evaluations are cached per axis by coefficient (unbiasing makes the coefficients a
/// function of the support, so 55 grid points need only a handful of simulations).
///
/// Returns `None` when the library is not axis-decoupled and affine, or the window has too few
/// rows before `t_s` or samples after it; the caller then uses [`select`].
pub fn select_sim(
    sys: &LinearSystem,
    t: &[f64],
    p: &[[f64; 3]],
    lib: &Library,
    cfg: &EngineConfig,
) -> Option<Selection> {
    let nus: Vec<f64> = if cfg.optimizer == Optimizer::Stlsq {
        vec![0.0]
    } else {
        cfg.nu_grid.clone()
    };
    select_sim_on(sys, t, p, lib, cfg, &cfg.tau_grid(), &nus)
}

/// [`select_sim`] over the grid `taus` × `nus` instead of the configured one (a warm start: the
/// picks of an earlier selection on a similar window). `nus` is ignored with STLSQ.
pub fn select_sim_on(
    sys: &LinearSystem,
    t: &[f64],
    p: &[[f64; 3]],
    lib: &Library,
    cfg: &EngineConfig,
    taus: &[f64],
    nus: &[f64],
) -> Option<Selection> {
    use super::integrate::{axis_rows_many, Axis, MANY};
    if lib.degree() != 1 || (0..3).any(|e| lib.eq_cols(e).len() != 3) {
        return None;
    }
    let n = t.len();
    let span = t[n - 1] - t[0];
    let t_s = t[n - 1] - cfg.holdout_frac * span;
    let split = t.partition_point(|&x| x <= t_s);
    let nval = n - split;
    // the weak system's times count from its newest sample, `t` from the newest stamp (they
    // differ by `t[n - 1]` when the newest sample was left out as an outlier)
    let nfit = sys
        .centers
        .iter()
        .take_while(|&&c| c + t[n - 1] + sys.half_width <= t_s + 1e-12 * span)
        .count();
    if nval < 3 || split < 4 || nfit < 4 {
        return None;
    }
    let gram = sys.gram_range(
        0,
        if cfg.selection_fit_window {
            sys.rows()
        } else {
            nfit
        },
    );
    let stlsq = [0.0];
    let nus: &[f64] = if cfg.optimizer == Optimizer::Stlsq {
        &stlsq
    } else {
        nus
    };
    let w = super::integrate::recency_weights(&t[..split], t_s, cfg.ic_weight_tau_s);
    // only the weighted samples before t_s and the held-out ones are simulated
    let first = w.iter().position(|&x| x > 0.0).unwrap_or(0);
    let zero = gate(sys, cfg);
    let problems: Vec<_> = (0..3)
        .map(|e| equation_problem_gated(&gram, lib.eq_cols(e), e, zero[e]))
        .collect();
    let scale2: f64 = p
        .iter()
        .map(|q| q.iter().map(|x| x * x).sum::<f64>())
        .sum::<f64>()
        / n as f64;
    let m = nval * 3;
    let floor = 1e-18 * scale2.max(1e-300) * m as f64 + 1e-300;
    let growth_ok = |ax: &Axis| ax.growth_rate() <= cfg.max_growth_rate_per_s;
    // index of `ax` among an axis' distinct models (equal bits: the same simulation)
    let intern = |list: &mut Vec<Axis>, ax: Axis| -> usize {
        let key = |d: &Axis| [d.a.to_bits(), d.b.to_bits(), d.c.to_bits()];
        match list.iter().position(|d| key(d) == key(&ax)) {
            Some(i) => i,
            None => {
                list.push(ax);
                list.len() - 1
            }
        }
    };
    // pass 1: every grid point's per-axis model and term count
    let mut grid: Vec<(f64, f64, [usize; 3], [usize; 3])> =
        Vec::with_capacity(nus.len() * taus.len());
    let mut distinct: [Vec<Axis>; 3] = Default::default();
    let mut prune_cache: [PruneCache; 3] =
        std::array::from_fn(|e| PruneCache::new(problems[e].len(), taus.len()));
    for &nu in nus {
        let chols: Vec<_> = problems
            .iter()
            .map(|pr| if nu > 0.0 { pr.factor(nu) } else { None })
            .collect();
        // hard-thresholded SR3 of every τ at once (the same coefficients as one call per τ)
        let l0: Vec<Option<Vec<Coefs>>> = (0..3)
            .map(|e| match (cfg.optimizer, &chols[e]) {
                (Optimizer::Sr3L0, Some(ch)) => {
                    Some(problems[e].sr3_l0_grid(ch, nu, taus, cfg.max_iter, &mut prune_cache[e]))
                }
                _ => None,
            })
            .collect();
        for (ti, &tau) in taus.iter().enumerate() {
            let mut k = [0usize; 3];
            let mut idx = [0usize; 3];
            for e in 0..3 {
                let pr = &problems[e];
                let wn = match (cfg.optimizer, &chols[e], &l0[e]) {
                    (_, _, Some(all)) => all[ti].clone(),
                    (Optimizer::Stlsq, _, _) | (_, None, _) => pr.stlsq(tau, cfg.max_iter),
                    (opt, Some(ch), _) => {
                        pr.sr3(ch, nu, tau, opt == Optimizer::Sr3L0, cfg.max_iter)
                    }
                };
                let wv = pr.denormalize(&wn);
                k[e] = wv.iter().filter(|x| **x != 0.0).count();
                // eq_cols of an axis library are [1, own position, own velocity]
                let ax = Axis {
                    a: wv[0],
                    b: wv[1],
                    c: wv[2],
                };
                idx[e] = intern(&mut distinct[e], ax);
            }
            grid.push((tau, nu, k, idx));
        }
    }
    // the enumerated supports (per-axis selection only): every support of `[1, x, ẋ]` in which
    // `x` brings its anchored constant, fitted by least squares. The threshold path of a grid can
    // miss the true support when columns are nearly collinear (over a short ballistic window
    // `ż` is nearly affine in time, so `−c ż` mimics gravity and thresholding keeps it instead of
    // the constant); with three columns per axis AICc can simply compare all of them.
    const SUPPORTS: [[bool; 3]; 6] = [
        [false, false, false],
        [true, false, false],
        [false, false, true],
        [true, false, true],
        [true, true, false],
        [true, true, true],
    ];
    let mut extra: [Vec<([bool; 3], usize, usize)>; 3] = Default::default();
    if cfg.selection_per_axis && cfg.enumerate_supports {
        for e in 0..3 {
            for sup in SUPPORTS {
                let wv = problems[e].denormalize(&problems[e].lstsq_support(&sup));
                let ax = Axis {
                    a: wv[0],
                    b: wv[1],
                    c: wv[2],
                };
                let k = wv.iter().filter(|x| **x != 0.0).count();
                let i = intern(&mut distinct[e], ax);
                extra[e].push((sup, i, k));
            }
        }
    }
    // pass 2: simulate each distinct axis model once, the three axes' models together, up to MANY
    // at a time (the axes share the stamps)
    let sp = split - first;
    let mut bufs: Vec<Vec<[f64; 3]>> = vec![Vec::new(); MANY];
    let pa: [Vec<f64>; 3] = std::array::from_fn(|e| p[first..].iter().map(|q| q[e]).collect());
    let mut rss_of: [Vec<f64>; 3] = std::array::from_fn(|e| vec![f64::INFINITY; distinct[e].len()]);
    let live: Vec<(usize, usize)> = (0..3)
        .flat_map(|e| (0..distinct[e].len()).map(move |i| (e, i)))
        .filter(|&(e, i)| growth_ok(&distinct[e][i]))
        .collect();
    // a batch steps with its largest norm: if that fails, each model is tried alone
    let mut queue: Vec<(Vec<(usize, usize)>, bool)> =
        live.chunks(MANY).map(|c| (c.to_vec(), true)).collect();
    while let Some((chunk, batched)) = queue.pop() {
        let axes: Vec<Axis> = chunk.iter().map(|&(e, i)| distinct[e][i]).collect();
        if axis_rows_many(&axes, &t[first..], t_s, &mut bufs).is_none() {
            if batched && chunk.len() > 1 {
                queue.extend(chunk.iter().map(|&ei| (vec![ei], false)));
            }
            continue;
        }
        for (l, &(e, i)) in chunk.iter().enumerate() {
            let (rows, pa) = (&bufs[l], &pa[e]);
            if let Some(r) = tail_rss(rows, pa, &w[first..], sp) {
                rss_of[e][i] = r;
            }
        }
    }
    let [cv_rss, ca_rss, still_rss] = fallback_hindcast_rss(t, p, split, t_s, cfg.fallback_fit_s);
    // the model's hindcast: the selected supports refitted on the test functions before `t_s`
    // only (with `selection_fit_window` the grid's fits saw the held-out samples)
    let pre = PreSplit {
        sys,
        nfit,
        zero,
        lib,
        t: &t[first..],
        t_s,
        pa: &pa,
        w: &w[first..],
        sp,
        growth: cfg.max_growth_rate_per_s,
    };
    let hindcast = |model_rss: f64| -> [f64; 4] {
        [model_rss, cv_rss, ca_rss, still_rss].map(|r| (r / m as f64).sqrt())
    };
    // pass 3: scores (jointly, or per axis)
    let better = |score: f64, k: usize, b: &Option<(f64, usize)>| match b {
        None => true,
        Some((ba, bk)) => {
            score < ba - 1e-9 * ba.abs() || (score <= ba + 1e-9 * ba.abs() && k < *bk)
        }
    };
    let score_of = |rss: f64, m: usize, k: usize, floor: f64| {
        if rss.is_finite() {
            aicc(rss.max(floor), m, k)
        } else {
            f64::INFINITY
        }
    };
    let evaluated = grid.len();
    if cfg.selection_per_axis {
        // each equation its own (τ, ν): AICc of its own held-out forecast (m = held-out samples).
        // An axis whose every candidate grows too fast takes the sparsest candidate (the growth
        // guard of the forecaster then drops it if it still grows).
        let mut pick = [0usize; 3];
        let mut support_axes = [None; 3];
        let mut total = 0.0;
        let mut nnz = 0;
        let mut model_rss = 0.0;
        for e in 0..3 {
            let mut best: Option<(f64, usize)> = None;
            let mut at = None;
            let mut rss_e = f64::INFINITY;
            for (g, &(_, _, k, idx)) in grid.iter().enumerate() {
                let score = score_of(rss_of[e][idx[e]], nval, k[e], floor / 3.0);
                if score.is_finite() && better(score, k[e], &best) {
                    best = Some((score, k[e]));
                    at = Some(g);
                    rss_e = rss_of[e][idx[e]];
                }
            }
            let mut sup = None;
            for &(s, i, k) in &extra[e] {
                let score = score_of(rss_of[e][i], nval, k, floor / 3.0);
                if score.is_finite() && better(score, k, &best) {
                    best = Some((score, k));
                    sup = Some((s, k));
                    rss_e = rss_of[e][i];
                }
            }
            model_rss += rss_e;
            pick[e] = match at {
                Some(g) => g,
                None => (0..grid.len())
                    .min_by_key(|&g| (grid[g].2[e], std::cmp::Reverse(g)))
                    .unwrap_or(0),
            };
            total += best.map(|b| b.0).unwrap_or(f64::INFINITY);
            match sup {
                Some((s, k)) => {
                    support_axes[e] = Some(s);
                    nnz += k;
                }
                None => nnz += grid[pick[e]].2[e],
            }
        }
        if cfg.selection_fit_window {
            let sup: [[bool; 3]; 3] = std::array::from_fn(|e| {
                support_axes[e].unwrap_or_else(|| support(&distinct[e][grid[pick[e]].3[e]]))
            });
            model_rss = pre.rss(&sup);
        }
        let tau_axes: [f64; 3] = std::array::from_fn(|e| grid[pick[e]].0);
        let nu_axes: [f64; 3] = std::array::from_fn(|e| grid[pick[e]].1);
        let top = (0..3)
            .max_by(|&a, &b| tau_axes[a].total_cmp(&tau_axes[b]))
            .unwrap_or(0);
        return Some(Selection {
            tau: tau_axes[top],
            nu: nu_axes[top],
            tau_axes,
            nu_axes,
            support_axes,
            aicc: total,
            nnz,
            evaluated,
            hindcast: Some(hindcast(model_rss)),
        });
    }
    let mut best: Option<(f64, usize)> = None;
    let mut at = None;
    for (g, &(_, _, k, idx)) in grid.iter().enumerate() {
        let rss: f64 = (0..3).map(|e| rss_of[e][idx[e]]).sum();
        let kt = k.iter().sum();
        let score = score_of(rss, m, kt, floor);
        if at.is_none() || better(score, kt, &best) {
            best = Some((score, kt));
            at = Some(g);
        }
    }
    let g = at?;
    let (tau, nu, k, idx) = grid[g];
    let model_rss: f64 = if cfg.selection_fit_window {
        pre.rss(&std::array::from_fn(|e| support(&distinct[e][idx[e]])))
    } else {
        (0..3).map(|e| rss_of[e][idx[e]]).sum()
    };
    Some(Selection {
        tau,
        nu,
        tau_axes: [tau; 3],
        nu_axes: [nu; 3],
        support_axes: [None; 3],
        aicc: best.map(|b| b.0).unwrap_or(f64::INFINITY),
        nnz: k.iter().sum(),
        evaluated,
        hindcast: Some(hindcast(model_rss)),
    })
}

/// Residual sum of squares (m², held-out samples × axes) of the CV and CA fallbacks and the still
/// candidate (the CV fit's position at `t_s`, held) fitted on
/// the last `fit_s` seconds before `t[split]` (as the forecaster fits them at the newest sample),
/// forecasting the samples `split..`. `+∞` when a fit is impossible.
fn fallback_hindcast_rss(
    t: &[f64],
    p: &[[f64; 3]],
    split: usize,
    t_s: f64,
    fit_s: f64,
) -> [f64; 3] {
    let tb: Vec<f64> = t[..split].iter().map(|&x| x - t_s).collect();
    let lead: Vec<f64> = t[split..].iter().map(|&x| x - t_s).collect();
    let fit = |degree: usize, min_n: usize| {
        super::motion::recent_fit(&tb, &p[..split], fit_s, min_n, degree)
            .filter(|st| st.degree == degree)
    };
    let rss = |path: &mut dyn Iterator<Item = [f64; 3]>| -> f64 {
        path.zip(&p[split..])
            .map(|(a, b)| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>())
            .sum()
    };
    let (cv, ca) = (fit(1, 2), fit(2, 3));
    let path_rss = |st: &Option<super::motion::PolyState>, accel: bool| match st {
        Some(st) => rss(&mut super::motion::path(st, &lead, accel).into_iter()),
        None => f64::INFINITY,
    };
    // still: the CV fit's position at `t_s`, held
    let still = match &cv {
        Some(st) => {
            let at = super::motion::path(st, &[0.0], false)[0];
            rss(&mut std::iter::repeat(at))
        }
        None => f64::INFINITY,
    };
    [path_rss(&cv, false), path_rss(&ca, true), still]
}

/// The pre-split refit of selected supports, forecasting the held-out samples (the model's
/// hindcast when the grid was fitted on the whole window).
struct PreSplit<'a> {
    sys: &'a LinearSystem,
    nfit: usize,
    zero: [bool; 3],
    lib: &'a Library,
    /// Stamps from the first weighted sample on, s.
    t: &'a [f64],
    t_s: f64,
    /// Positions per axis, aligned with `t`, m.
    pa: &'a [Vec<f64>; 3],
    /// State-fit weights of the samples before the split, aligned with `t`.
    w: &'a [f64],
    /// Samples of `t` before the split.
    sp: usize,
    growth: f64,
}

impl PreSplit<'_> {
    /// Squared hindcast error (m², held-out samples × axes) of the least-squares fits of the
    /// supports `sup` (per axis, of `[1, x, ẋ]`) on the rows before the split; `+∞` when a fit
    /// grows too fast or its simulation or state fit fails.
    fn rss(&self, sup: &[[bool; 3]; 3]) -> f64 {
        use super::integrate::{axis_rows_many, Axis};
        let gram = self.sys.gram_range(0, self.nfit);
        let axes: Vec<Axis> = (0..3)
            .map(|e| {
                let pr = equation_problem_gated(&gram, self.lib.eq_cols(e), e, self.zero[e]);
                let wv = pr.denormalize(&pr.lstsq_support(&sup[e]));
                Axis {
                    a: wv[0],
                    b: wv[1],
                    c: wv[2],
                }
            })
            .collect();
        if axes.iter().any(|ax| !(ax.growth_rate() <= self.growth)) {
            return f64::INFINITY;
        }
        let mut bufs = vec![Vec::new(); 3];
        if axis_rows_many(&axes, self.t, self.t_s, &mut bufs).is_none() {
            return f64::INFINITY;
        }
        let mut rss = 0.0;
        for (e, rows) in bufs.iter().enumerate() {
            let Some(r) = tail_rss(rows, &self.pa[e], self.w, self.sp) else {
                return f64::INFINITY;
            };
            rss += r;
        }
        rss
    }
}

/// The support (non-zero terms of `[1, x, ẋ]`) of an axis model.
fn support(ax: &super::integrate::Axis) -> [bool; 3] {
    [ax.a != 0.0, ax.b != 0.0, ax.c != 0.0]
}

/// Squared forecast error (m²) of the held-out samples `pa[sp..]` from the state fitted to the
/// samples before them (weights `w`, aligned with `pa[..sp]`); `rows` are the model's propagation
/// rows at the same stamps (see `integrate::axis_rows`). `None` when the state fit fails.
fn tail_rss(rows: &[[f64; 3]], pa: &[f64], w: &[f64], sp: usize) -> Option<f64> {
    let (p0, v0) = super::integrate::axis_state_fit(&rows[..sp], &pa[..sp], w)?;
    Some(
        (sp..pa.len())
            .map(|k| (pa[k] - (rows[k][0] * p0 + rows[k][1] * v0 + rows[k][2])).powi(2))
            .sum(),
    )
}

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

use super::config::{EngineConfig, Optimizer};
use super::library::Library;
use super::regress::equation_problem;
use super::weak::LinearSystem;
use nalgebra::DMatrix;

/// The chosen hyperparameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Selection {
    /// Threshold τ.
    pub tau: f64,
    /// SR3 relaxation ν (0 for STLSQ).
    pub nu: f64,
    /// Its AICc.
    pub aicc: f64,
    /// Non-zero terms of the selected training fit.
    pub nnz: usize,
    /// Grid points evaluated.
    pub evaluated: usize,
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
    let problems: Vec<_> = (0..3)
        .map(|e| equation_problem(&gram, lib.eq_cols(e), e))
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
                    aicc: score,
                    nnz: k,
                    evaluated: 0,
                });
            }
        }
    }
    let mut s = best.unwrap_or(Selection {
        tau: taus[0],
        nu: nus[0],
        aicc: f64::INFINITY,
        nnz: 0,
        evaluated: 0,
    });
    s.evaluated = evaluated;
    s
}

//! Sparse regression on Gram sums: SR3 (thesis eq. 2) with L0 or L1 thresholding, and STLSQ.
//!
//! Every problem is one equation: minimise `½‖b − Gξ‖²` (+ sparsity) given `A = GᵀG`, `g = Gᵀb`,
//! `bb = bᵀb`. Columns are **normalised** (`ξ̃_j = ξ_j ‖G_j‖ / ‖b‖`, the share of ‖b‖ a term carries),
//! so the threshold τ means the same for every window, unit and data scale. A column whose norm is
//! below 1e-12 of the largest (e.g. `z` of planar data) is inactive; a zero right-hand side gives the
//! zero model.
//!
//! SR3: `min_{w,u} ½‖b̃ − G̃w‖² + λR(u) + (1/2ν)‖w − u‖²`, iterated as
//! `w ← (Ã + I/ν)⁻¹(g̃ + u/ν)`, `u ← prox(w)`. τ is the threshold of the prox on normalised
//! coefficients: hard at τ for L0 (τ = √(2λν), as PySINDy 1.x's `threshold`), soft by τ for L1
//! (at the fixed point an L1 lasso of weight τ/ν).
//! The result is unbiased by least squares on the support of `u` (PySINDy's default `unbias=True`).
//! STLSQ alternates least squares on the support and dropping |ξ̃| < τ.
//!
//! Least squares on a support uses a Cholesky of `Ã_SS + 1e-12 I` (unit diagonal after normalising),
//! which tolerates exactly collinear columns.

use super::config::Optimizer;
use nalgebra::{Cholesky, DMatrix, DVector};

/// One normalised equation.
#[derive(Clone, Debug)]
pub struct NormProblem {
    a: DMatrix<f64>,
    g: DVector<f64>,
    d: DVector<f64>,
    s: f64,
    active: Vec<bool>,
    ls_all: DVector<f64>,
}

/// `(Ã + I/ν)⁻¹` of one problem (see [`NormProblem::factor`]).
#[derive(Clone, Debug)]
pub struct Factor {
    inv: Vec<f64>,
    p: usize,
}

const RIDGE: f64 = 1e-12;

impl NormProblem {
    /// Normalises `A = GᵀG` (p × p), `g = Gᵀb` (p), `bb = bᵀb`.
    pub fn new(a: &DMatrix<f64>, g: &DVector<f64>, bb: f64) -> Self {
        let p = a.nrows();
        let dmax = (0..p)
            .map(|i| a[(i, i)].max(0.0).sqrt())
            .fold(0.0, f64::max);
        let active: Vec<bool> = (0..p)
            .map(|i| a[(i, i)].is_finite() && a[(i, i)].sqrt() > 1e-12 * dmax && dmax > 0.0)
            .collect();
        let d = DVector::from_fn(p, |i, _| if active[i] { a[(i, i)].sqrt() } else { 1.0 });
        let s = if bb.is_finite() && bb > 0.0 {
            bb.sqrt()
        } else {
            0.0
        };
        let mut an = DMatrix::zeros(p, p);
        let mut gn = DVector::zeros(p);
        for i in 0..p {
            if !active[i] {
                an[(i, i)] = 1.0;
                continue;
            }
            for j in 0..p {
                if active[j] {
                    an[(i, j)] = a[(i, j)] / (d[i] * d[j]);
                }
            }
            if s > 0.0 {
                gn[i] = g[i] / (d[i] * s);
            }
        }
        let mut pr = Self {
            a: an,
            g: gn,
            d,
            s,
            active,
            ls_all: DVector::zeros(p),
        };
        let all = vec![true; p];
        pr.ls_all = pr.lstsq_support(&all);
        pr
    }

    /// Number of columns.
    pub fn len(&self) -> usize {
        self.g.len()
    }

    /// True for a problem without columns.
    pub fn is_empty(&self) -> bool {
        self.g.is_empty()
    }

    /// Coefficients in the original units from normalised ones.
    pub fn denormalize(&self, wn: &DVector<f64>) -> DVector<f64> {
        DVector::from_fn(self.len(), |i, _| {
            if self.active[i] && self.s > 0.0 {
                wn[i] * self.s / self.d[i]
            } else {
                0.0
            }
        })
    }

    /// `(Ã + I/ν)⁻¹` for SR3, dense row-major (computed once per ν and reused over the τ grid).
    pub fn factor(&self, nu: f64) -> Option<Factor> {
        let p = self.len();
        let m = &self.a + DMatrix::identity(p, p) / nu;
        let inv = Cholesky::new(m)?.inverse();
        Some(Factor {
            inv: (0..p * p).map(|k| inv[(k / p, k % p)]).collect(),
            p,
        })
    }

    /// Normalised least squares restricted to `support` (others 0).
    pub fn lstsq_support(&self, support: &[bool]) -> DVector<f64> {
        let idx: Vec<usize> = (0..self.len())
            .filter(|&i| support[i] && self.active[i])
            .collect();
        let mut w = DVector::zeros(self.len());
        if idx.is_empty() || self.s == 0.0 {
            return w;
        }
        let k = idx.len();
        let m = DMatrix::from_fn(k, k, |i, j| {
            self.a[(idx[i], idx[j])] + if i == j { RIDGE } else { 0.0 }
        });
        let r = DVector::from_fn(k, |i, _| self.g[idx[i]]);
        if let Some(ch) = Cholesky::new(m) {
            let x = ch.solve(&r);
            for (i, &j) in idx.iter().enumerate() {
                w[j] = x[i];
            }
        }
        w
    }

    /// SR3 with a precomputed factor of `Ã + I/ν`; returns unbiased normalised coefficients.
    ///
    /// Stops when the iterate moves less than 1e-10 or its support has not changed for 8
    /// iterations (the unbiased result depends on the support only), or after `max_iter`.
    pub fn sr3(&self, f: &Factor, nu: f64, tau: f64, l0: bool, max_iter: usize) -> DVector<f64> {
        let p = self.len();
        if self.s == 0.0 || f.p != p {
            return DVector::zeros(p);
        }
        let prox = |x: f64, i: usize| -> f64 {
            if !self.active[i] {
                0.0
            } else if l0 {
                if x.abs() > tau {
                    x
                } else {
                    0.0
                }
            } else {
                x.signum() * (x.abs() - tau).max(0.0)
            }
        };
        let mut u: Vec<f64> = (0..p).map(|i| prox(self.ls_all[i], i)).collect();
        let mut rhs = vec![0.0; p];
        let mut stable = 0;
        for _ in 0..max_iter {
            for i in 0..p {
                rhs[i] = self.g[i] + u[i] / nu;
            }
            let mut delta = 0.0f64;
            let mut same = true;
            for i in 0..p {
                let row = &f.inv[i * p..(i + 1) * p];
                let w: f64 = row.iter().zip(&rhs).map(|(a, b)| a * b).sum();
                let un = prox(w, i);
                delta = delta.max((un - u[i]).abs());
                same &= (un == 0.0) == (u[i] == 0.0);
                u[i] = un;
            }
            stable = if same { stable + 1 } else { 0 };
            if delta < 1e-10 || stable >= 8 {
                break;
            }
        }
        let support: Vec<bool> = u.iter().map(|&x| x != 0.0).collect();
        self.lstsq_support(&support)
    }

    /// STLSQ with threshold τ on normalised coefficients.
    pub fn stlsq(&self, tau: f64, max_iter: usize) -> DVector<f64> {
        let mut support: Vec<bool> = self.active.clone();
        let mut w = self.lstsq_support(&support);
        for _ in 0..max_iter {
            let next: Vec<bool> = (0..self.len())
                .map(|i| support[i] && w[i].abs() >= tau)
                .collect();
            if next == support {
                break;
            }
            support = next;
            w = self.lstsq_support(&support);
        }
        w
    }

    /// Solves with the configured optimizer (factoring on the fly); original units.
    pub fn solve(&self, opt: Optimizer, tau: f64, nu: f64, max_iter: usize) -> DVector<f64> {
        let wn = match opt {
            Optimizer::Stlsq => self.stlsq(tau, max_iter),
            Optimizer::Sr3L0 | Optimizer::Sr3L1 => match self.factor(nu) {
                Some(ch) => self.sr3(&ch, nu, tau, opt == Optimizer::Sr3L0, max_iter),
                None => self.stlsq(tau, max_iter),
            },
        };
        self.denormalize(&wn)
    }
}

/// The normalised problem of equation `eq` (axis 0, 1, 2) restricted to its library columns.
pub fn equation_problem(gram: &super::weak::Gram, cols: &[usize], eq: usize) -> NormProblem {
    equation_problem_gated(gram, cols, eq, false)
}

/// As [`equation_problem`]; `zero` forces the zero model (the noise gate said "no signal").
pub fn equation_problem_gated(
    gram: &super::weak::Gram,
    cols: &[usize],
    eq: usize,
    zero: bool,
) -> NormProblem {
    let k = cols.len();
    let a = DMatrix::from_fn(k, k, |i, j| gram.a[(cols[i], cols[j])]);
    let g = DVector::from_fn(k, |i, _| gram.gb[(cols[i], eq)]);
    // a right-hand side at rounding level (straight flight on this axis) gives the zero model
    let bb = if zero || gram.bb[eq] <= super::weak::ROUNDING.powi(2) * gram.bmag2[eq] {
        0.0
    } else {
        gram.bb[eq]
    };
    NormProblem::new(&a, &g, bb)
}

/// Fits all three equations with one (τ, ν): a 3 × n_cols coefficient matrix (zeros where a
/// column is not offered to an equation or was thresholded away).
pub fn fit_model(
    gram: &super::weak::Gram,
    lib: &super::library::Library,
    opt: Optimizer,
    tau: f64,
    nu: f64,
    max_iter: usize,
    zero: [bool; 3],
) -> DMatrix<f64> {
    let mut coef = DMatrix::zeros(3, lib.n_cols());
    for eq in 0..3 {
        let cols = lib.eq_cols(eq);
        let w = equation_problem_gated(gram, cols, eq, zero[eq]).solve(opt, tau, nu, max_iter);
        for (i, &c) in cols.iter().enumerate() {
            coef[(eq, c)] = w[i];
        }
    }
    coef
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(coef: &[f64], noise: f64) -> (DMatrix<f64>, DVector<f64>, f64) {
        // 40 rows, columns with different scales; deterministic pseudo-noise
        let n = 40;
        let p = coef.len();
        let gm = DMatrix::from_fn(n, p, |i, j| {
            ((i + 1) as f64 * (j + 1) as f64 * 0.37 + j as f64).sin() * 10f64.powi(j as i32 - 1)
        });
        let mut b = &gm * DVector::from_column_slice(coef);
        for i in 0..n {
            b[i] += noise * ((i as f64) * 1.7).cos();
        }
        (gm.transpose() * &gm, gm.transpose() * &b, b.dot(&b))
    }

    #[test]
    fn exact_sparse_recovery_all_optimizers() {
        let coef = [0.0, 2.5, 0.0, -0.3];
        let (a, g, bb) = problem(&coef, 0.0);
        let pr = NormProblem::new(&a, &g, bb);
        for opt in [Optimizer::Sr3L0, Optimizer::Sr3L1, Optimizer::Stlsq] {
            // L1-SR3 soft-thresholds by τ, which acts as a lasso weight τ/ν at the fixed point
            let w = pr.solve(opt, 0.01, 1.0, 100);
            for (x, y) in w.iter().zip(coef) {
                assert!((x - y).abs() < 1e-9, "{opt:?}: {w}");
            }
        }
    }

    #[test]
    fn threshold_drops_small_terms_and_zero_rhs_is_zero_model() {
        let (a, g, bb) = problem(&[1.0, 0.0, 0.0, 1e-5], 0.01);
        let pr = NormProblem::new(&a, &g, bb);
        let w = pr.solve(Optimizer::Sr3L0, 0.1, 1.0, 100);
        assert_eq!(w.iter().filter(|x| **x != 0.0).count(), 1, "{w}");
        let z = NormProblem::new(&a, &DVector::zeros(4), 0.0);
        assert!(z
            .solve(Optimizer::Sr3L0, 0.0, 1.0, 100)
            .iter()
            .all(|x| *x == 0.0));
    }

    #[test]
    fn collinear_columns_do_not_break() {
        let mut a = DMatrix::from_element(2, 2, 4.0);
        a[(1, 1)] = 4.0;
        let g = DVector::from_vec(vec![2.0, 2.0]);
        let w = NormProblem::new(&a, &g, 1.0).solve(Optimizer::Sr3L0, 0.0, 1.0, 50);
        assert!(w.iter().all(|x| x.is_finite()));
        assert!((w.sum() - 0.5).abs() < 1e-6, "{w}");
    }
}

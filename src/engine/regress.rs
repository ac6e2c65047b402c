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
//! Least squares on a support uses a Cholesky of `Ã_SS + 1e-12 I` (unit diagonal after normalising;
//! hand-written, in stack buffers for up to 8 columns),
//! which tolerates exactly collinear columns.

use super::config::Optimizer;
use nalgebra::{DMatrix, DVector};
use smallvec::SmallVec;

/// A vector of one problem's columns, inline up to `SMALL` columns.
type ColVec<T> = SmallVec<[T; SMALL]>;

/// Coefficients of one equation (normalised or in original units), inline up to `SMALL`
/// columns.
pub type Coefs = ColVec<f64>;

/// A row-major square matrix of one problem, inline up to `SMALL` columns.
type SqMat = SmallVec<[f64; SMALL * SMALL]>;

/// One normalised equation.
#[derive(Clone, Debug)]
pub struct NormProblem {
    /// Normalised `Ã` (p × p, row-major).
    a: SqMat,
    g: ColVec<f64>,
    d: ColVec<f64>,
    s: f64,
    active: ColVec<bool>,
    ls_all: ColVec<f64>,
    /// `(constant, anchors)`: the constant column is kept, whatever its size, while any anchor
    /// column (a degree-1 position term) is kept (see [`NormProblem::with_anchor`]).
    anchor: Option<(usize, ColVec<usize>)>,
    /// Least squares per support (problems of at most [`CACHED`] columns; index: the support's
    /// bit mask): the grid's thresholds and the pruning solve the same few supports again.
    ls_cache: [std::cell::OnceCell<LsEntry>; 1 << CACHED],
}

/// Widest problem whose least-squares solves are cached (the axis library's 3 columns).
const CACHED: usize = 3;

/// A cached [`NormProblem::lstsq_into`]: whether it solved, `w` and the inverse's diagonal.
#[derive(Clone, Debug)]
struct LsEntry {
    solved: bool,
    w: [f64; CACHED],
    invd: [f64; CACHED],
}

/// Pruned least squares of one problem per (support, τ index) (see
/// [`NormProblem::sr3_l0_grid`]).
#[derive(Clone, Debug)]
pub struct PruneCache {
    p: usize,
    taus: usize,
    slots: Vec<Option<Coefs>>,
}

impl PruneCache {
    /// An empty cache for a problem of `p` columns and a grid of `taus` thresholds (used only
    /// for `p` ≤ 8 columns and at most 32 thresholds).
    pub fn new(p: usize, taus: usize) -> Self {
        let n = if p <= SMALL && taus <= 32 {
            taus << p
        } else {
            0
        };
        Self {
            p,
            taus,
            slots: vec![None; n],
        }
    }

    fn get(&mut self, mask: u32, ti: usize, f: impl FnOnce() -> Coefs) -> Coefs {
        self.slots[mask as usize * self.taus + ti]
            .get_or_insert_with(f)
            .clone()
    }
}

/// `(Ã + I/ν)⁻¹` of one problem (see [`NormProblem::factor`]).
#[derive(Clone, Debug)]
pub struct Factor {
    inv: SqMat,
    p: usize,
}

const RIDGE: f64 = 1e-12;

/// Problems with at most this many columns are solved in stack buffers (no heap allocation: the
/// grid and the ensemble solve a few hundred 3-column problems per refit).
const SMALL: usize = 8;

/// A zeroed scratch buffer of `n` values: on the stack when `n ≤ SMALL²`, else on the heap.
macro_rules! scratch {
    ($stack:ident, $heap:ident, $n:expr) => {{
        let n = $n;
        if n <= SMALL * SMALL {
            &mut $stack[..n]
        } else {
            $heap = vec![0.0; n];
            &mut $heap[..]
        }
    }};
}

/// In-place Cholesky factor (lower triangle) of the `k × k` row-major `a`; false when not
/// positive definite.
fn chol(a: &mut [f64], k: usize) -> bool {
    for j in 0..k {
        let mut d = a[j * k + j];
        for m in 0..j {
            d -= a[j * k + m] * a[j * k + m];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let l = d.sqrt();
        a[j * k + j] = l;
        for i in j + 1..k {
            let mut v = a[i * k + j];
            for m in 0..j {
                v -= a[i * k + m] * a[j * k + m];
            }
            a[i * k + j] = v / l;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place with the factor of [`chol`].
fn chol_solve(l: &[f64], k: usize, b: &mut [f64]) {
    for i in 0..k {
        let mut v = b[i];
        for m in 0..i {
            v -= l[i * k + m] * b[m];
        }
        b[i] = v / l[i * k + i];
    }
    for i in (0..k).rev() {
        let mut v = b[i];
        for m in i + 1..k {
            v -= l[m * k + i] * b[m];
        }
        b[i] = v / l[i * k + i];
    }
}

/// `[(L Lᵀ)⁻¹]_jj = ‖L⁻¹ e_j‖²` for the factor of [`chol`]; `y` is scratch of length k.
fn chol_inv_diag(l: &[f64], k: usize, j: usize, y: &mut [f64]) -> f64 {
    let mut acc = 0.0;
    for i in 0..k {
        let mut v = if i == j { 1.0 } else { 0.0 };
        for m in 0..i {
            v -= l[i * k + m] * y[m];
        }
        y[i] = v / l[i * k + i];
        acc += y[i] * y[i];
    }
    acc
}

impl NormProblem {
    /// Normalises `A = GᵀG` (p × p), `g = Gᵀb` (p), `bb = bᵀb`.
    pub fn new(a: &DMatrix<f64>, g: &DVector<f64>, bb: f64) -> Self {
        let p = a.nrows();
        Self::from_fn(p, |i, j| a[(i, j)], |i| g[i], bb)
    }

    /// [`NormProblem::new`] with `A[i][j] = a(i, j)` and `g[i] = g(i)` (p columns).
    fn from_fn(
        p: usize,
        a: impl Fn(usize, usize) -> f64,
        g: impl Fn(usize) -> f64,
        bb: f64,
    ) -> Self {
        let dmax = (0..p).map(|i| a(i, i).max(0.0).sqrt()).fold(0.0, f64::max);
        let active: ColVec<bool> = (0..p)
            .map(|i| a(i, i).is_finite() && a(i, i).sqrt() > 1e-12 * dmax && dmax > 0.0)
            .collect();
        let d: ColVec<f64> = (0..p)
            .map(|i| if active[i] { a(i, i).sqrt() } else { 1.0 })
            .collect();
        let s = if bb.is_finite() && bb > 0.0 {
            bb.sqrt()
        } else {
            0.0
        };
        let mut an: SqMat = smallvec::smallvec![0.0; p * p];
        let mut gn: ColVec<f64> = smallvec::smallvec![0.0; p];
        for i in 0..p {
            if !active[i] {
                an[i * p + i] = 1.0;
                continue;
            }
            for j in 0..p {
                if active[j] {
                    an[i * p + j] = a(i, j) / (d[i] * d[j]);
                }
            }
            if s > 0.0 {
                gn[i] = g(i) / (d[i] * s);
            }
        }
        let mut pr = Self {
            a: an,
            g: gn,
            d,
            s,
            active,
            ls_all: ColVec::new(),
            anchor: None,
            ls_cache: Default::default(),
        };
        let mut ls: ColVec<f64> = smallvec::smallvec![0.0; p];
        let all: ColVec<bool> = smallvec::smallvec![true; p];
        pr.lstsq_into(&all, &mut ls, None);
        pr.ls_all = ls;
        pr
    }

    /// Links the constant column `constant` to the degree-1 position columns `anchors`: while any
    /// anchor survives the threshold, the constant is kept whatever its size.
    ///
    /// Why: positions are relative to the window's mean, an arbitrary origin. A restoring term
    /// `b (x − x_eq)` is one physical term whose constant `−b x_eq` depends on where the origin
    /// is, so its size says nothing about sparsity; thresholding it on its own would pull the
    /// equilibrium (a circle's centre) to the window mean. Without an anchor the constant is a
    /// physical constant acceleration (gravity) and is thresholded like any other term.
    pub fn with_anchor(
        mut self,
        constant: usize,
        anchors: impl IntoIterator<Item = usize>,
    ) -> Self {
        let anchors: ColVec<usize> = anchors.into_iter().collect();
        if constant < self.len() && anchors.iter().all(|&a| a < self.len() && a != constant) {
            self.anchor = Some((constant, anchors));
        }
        self
    }

    /// Applies the anchor rule to thresholded coefficients `u` given the raw ones `w`.
    fn keep_anchored(&self, w: &[f64], u: &mut [f64]) {
        if let Some((c, anchors)) = &self.anchor {
            if self.active[*c] && anchors.iter().any(|&a| u[a] != 0.0) {
                u[*c] = w[*c];
            }
        }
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
    pub fn denormalize(&self, wn: &[f64]) -> Coefs {
        (0..self.len())
            .map(|i| {
                if self.active[i] && self.s > 0.0 {
                    wn[i] * self.s / self.d[i]
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// `(Ã + I/ν)⁻¹` for SR3, dense row-major (computed once per ν and reused over the τ grid).
    pub fn factor(&self, nu: f64) -> Option<Factor> {
        let p = self.len();
        let (mut ms, mut mh): ([f64; SMALL * SMALL], Vec<f64>);
        ms = [0.0; SMALL * SMALL];
        let m = scratch!(ms, mh, p * p);
        for i in 0..p {
            for j in 0..p {
                m[i * p + j] = self.a[i * p + j] + if i == j { 1.0 / nu } else { 0.0 };
            }
        }
        if !chol(m, p) {
            return None;
        }
        // the inverse column by column
        let mut inv: SqMat = smallvec::smallvec![0.0; p * p];
        let mut col: ColVec<f64> = smallvec::smallvec![0.0; p];
        for j in 0..p {
            col.iter_mut()
                .enumerate()
                .for_each(|(i, c)| *c = if i == j { 1.0 } else { 0.0 });
            chol_solve(m, p, &mut col);
            for i in 0..p {
                inv[i * p + j] = col[i];
            }
        }
        inv.iter()
            .all(|v| v.is_finite())
            .then_some(Factor { inv, p })
    }

    /// Normalised least squares restricted to `support` (others 0).
    pub fn lstsq_support(&self, support: &[bool]) -> Coefs {
        let mut w: Coefs = smallvec::smallvec![0.0; self.len()];
        self.lstsq_into(support, &mut w, None);
        w
    }

    /// [`NormProblem::lstsq_support`] into `w` (length p); with `invd`, also writes
    /// `[(Ã_SS)⁻¹]_jj` at each supported `j` (for removal costs). False when nothing was solved
    /// (empty support, zero right-hand side or a singular block: `w` is then all zero).
    fn lstsq_into(&self, support: &[bool], w: &mut [f64], invd: Option<&mut [f64]>) -> bool {
        let p = self.len();
        if p > CACHED {
            return self.lstsq_solve(support, w, invd);
        }
        let key = (0..p)
            .filter(|&i| support[i] && self.active[i])
            .fold(0usize, |k, i| k | 1 << i);
        let e = self.ls_cache[key].get_or_init(|| {
            let (mut w, mut invd) = ([0.0; CACHED], [0.0; CACHED]);
            let mut sup = [false; CACHED];
            (0..p).for_each(|i| sup[i] = key >> i & 1 == 1);
            let solved = self.lstsq_solve(&sup[..p], &mut w[..p], Some(&mut invd[..p]));
            LsEntry { solved, w, invd }
        });
        w[..p].copy_from_slice(&e.w[..p]);
        if let Some(d) = invd {
            for i in (0..p).filter(|&i| key >> i & 1 == 1) {
                d[i] = e.invd[i];
            }
        }
        e.solved
    }

    /// [`NormProblem::lstsq_into`] without the cache.
    fn lstsq_solve(&self, support: &[bool], w: &mut [f64], mut invd: Option<&mut [f64]>) -> bool {
        let p = self.len();
        w.iter_mut().for_each(|x| *x = 0.0);
        let mut idx = [0usize; SMALL];
        let mut idx_heap: Vec<usize>;
        let idx: &mut [usize] = if p <= SMALL {
            &mut idx[..]
        } else {
            idx_heap = vec![0; p];
            &mut idx_heap[..]
        };
        let mut k = 0;
        for i in 0..p {
            if support[i] && self.active[i] {
                idx[k] = i;
                k += 1;
            }
        }
        if k == 0 || self.s == 0.0 {
            return false;
        }
        let (mut ms, mut mh): ([f64; SMALL * SMALL], Vec<f64>);
        ms = [0.0; SMALL * SMALL];
        let m = scratch!(ms, mh, k * k);
        for i in 0..k {
            for j in 0..k {
                m[i * k + j] = self.a[idx[i] * p + idx[j]] + if i == j { RIDGE } else { 0.0 };
            }
        }
        if !chol(m, k) {
            return false;
        }
        let (mut rs, mut rh): ([f64; SMALL * SMALL], Vec<f64>);
        rs = [0.0; SMALL * SMALL];
        let r = scratch!(rs, rh, 2 * k);
        let (r, y) = r.split_at_mut(k);
        for i in 0..k {
            r[i] = self.g[idx[i]];
        }
        chol_solve(m, k, r);
        for i in 0..k {
            w[idx[i]] = r[i];
        }
        if let Some(d) = invd.as_deref_mut() {
            for i in 0..k {
                d[idx[i]] = chol_inv_diag(m, k, i, y);
            }
        }
        true
    }

    /// SR3 with a precomputed factor of `Ã + I/ν`; returns unbiased normalised coefficients.
    ///
    /// Stops when the iterate moves less than 1e-10 or its support has not changed for 4
    /// iterations (the unbiased result depends on the support only), or after `max_iter`.
    pub fn sr3(&self, f: &Factor, nu: f64, tau: f64, l0: bool, max_iter: usize) -> Coefs {
        let p = self.len();
        if self.s == 0.0 || f.p != p {
            return smallvec::smallvec![0.0; p];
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
        let (mut bs, mut bh): ([f64; SMALL * SMALL], Vec<f64>);
        bs = [0.0; SMALL * SMALL];
        let buf = scratch!(bs, bh, 4 * p);
        let (u, rest) = buf.split_at_mut(p);
        let (rhs, rest) = rest.split_at_mut(p);
        let (w, un) = rest.split_at_mut(p);
        for i in 0..p {
            u[i] = prox(self.ls_all[i], i);
        }
        self.keep_anchored(&self.ls_all, u);
        let mut stable = 0;
        for _ in 0..max_iter {
            for i in 0..p {
                rhs[i] = self.g[i] + u[i] / nu;
            }
            for i in 0..p {
                let row = &f.inv[i * p..(i + 1) * p];
                w[i] = row.iter().zip(rhs.iter()).map(|(a, b)| a * b).sum();
                un[i] = prox(w[i], i);
            }
            self.keep_anchored(w, un);
            let mut delta = 0.0f64;
            let mut same = true;
            for i in 0..p {
                delta = delta.max((un[i] - u[i]).abs());
                same &= (un[i] == 0.0) == (u[i] == 0.0);
                u[i] = un[i];
            }
            stable = if same { stable + 1 } else { 0 };
            if delta < 1e-10 || stable >= 4 {
                break;
            }
        }
        let support: ColVec<bool> = u.iter().map(|&x| x != 0.0).collect();
        self.prune(support, tau)
    }

    /// [`NormProblem::sr3`] with L0 thresholding (`l0 = true`) for every τ of `taus` at once:
    /// the same coefficients, bit for bit, as one call per τ.
    ///
    /// With hard thresholding an iterate is `w` or 0 entry by entry, so two thresholds whose
    /// iterates keep the same entries share the rest of their iteration: the τs are carried in
    /// groups, the product with the factor is computed once per group and iteration, and a group
    /// splits where its thresholds keep different entries. The pruned result of a (support, τ)
    /// is kept in `cache` (start it with [`PruneCache::new`] per problem and τ grid; it holds
    /// across the ν grid, whose supports recur).
    pub fn sr3_l0_grid(
        &self,
        f: &Factor,
        nu: f64,
        taus: &[f64],
        max_iter: usize,
        cache: &mut PruneCache,
    ) -> Vec<Coefs> {
        let p = self.len();
        if self.s == 0.0 || f.p != p {
            return taus.iter().map(|_| smallvec::smallvec![0.0; p]).collect();
        }
        if p > SMALL || taus.len() > 32 || cache.taus != taus.len() || cache.p != p {
            return taus
                .iter()
                .map(|&t| self.sr3(f, nu, t, true, max_iter))
                .collect();
        }
        // the thresholded iterate of `w` for `tau` (the anchor rule applied) and its kept entries
        let keep = |w: &[f64; SMALL], tau: f64| -> ([f64; SMALL], u32) {
            let mut un = [0.0; SMALL];
            for i in 0..p {
                if self.active[i] && w[i].abs() > tau {
                    un[i] = w[i];
                }
            }
            self.keep_anchored(&w[..p], &mut un[..p]);
            let mask = (0..p)
                .filter(|&i| un[i] != 0.0)
                .fold(0u32, |m, i| m | 1 << i);
            (un, mask)
        };
        /// Thresholds (a bit set of indices into `taus`) sharing the iterate `u`, its count of
        /// iterations without a support change and the iterations done.
        #[derive(Clone, Copy)]
        struct Group {
            taus: u32,
            u: [f64; SMALL],
            stable: usize,
            done: usize,
        }
        // splits the thresholds `set` by the iterate `w` keeps for them
        let split = |w: &[f64; SMALL], set: u32, parts: &mut Vec<(u32, u32, [f64; SMALL])>| {
            parts.clear();
            let mut rest = set;
            while rest != 0 {
                let ti = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                let (un, mask) = keep(w, taus[ti]);
                match parts.iter_mut().find(|(m, _, _)| *m == mask) {
                    Some(part) => part.1 |= 1 << ti,
                    None => parts.push((mask, 1 << ti, un)),
                }
            }
        };
        let mut out: Vec<Coefs> = vec![Coefs::new(); taus.len()];
        let mut finish = |mask: u32, set: u32| {
            let mut rest = set;
            while rest != 0 {
                let ti = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                out[ti] = cache.get(mask, ti, || {
                    let support: ColVec<bool> = (0..p).map(|i| mask >> i & 1 == 1).collect();
                    self.prune(support, taus[ti])
                });
            }
        };
        let mut ls = [0.0; SMALL];
        ls[..p].copy_from_slice(&self.ls_all);
        let mut parts = Vec::with_capacity(p + 2);
        split(&ls, (1u32 << taus.len()) - 1, &mut parts);
        let mut stack: Vec<Group> = parts
            .iter()
            .map(|&(_, taus, u)| Group {
                taus,
                u,
                stable: 0,
                done: 0,
            })
            .collect();
        let mut w = [0.0; SMALL];
        let mut rhs = [0.0; SMALL];
        while let Some(g) = stack.pop() {
            if g.done >= max_iter {
                let mask = (0..p)
                    .filter(|&i| g.u[i] != 0.0)
                    .fold(0u32, |m, i| m | 1 << i);
                finish(mask, g.taus);
                continue;
            }
            for i in 0..p {
                rhs[i] = self.g[i] + g.u[i] / nu;
            }
            for i in 0..p {
                let row = &f.inv[i * p..(i + 1) * p];
                w[i] = row.iter().zip(rhs[..p].iter()).map(|(a, b)| a * b).sum();
            }
            split(&w, g.taus, &mut parts);
            for &(mask, set, un) in &parts {
                let mut delta = 0.0f64;
                let mut same = true;
                for i in 0..p {
                    delta = delta.max((un[i] - g.u[i]).abs());
                    same &= (un[i] == 0.0) == (g.u[i] == 0.0);
                }
                let stable = if same { g.stable + 1 } else { 0 };
                if delta < 1e-10 || stable >= 4 {
                    finish(mask, set);
                } else {
                    stack.push(Group {
                        taus: set,
                        u: un,
                        stable,
                        done: g.done + 1,
                    });
                }
            }
        }
        out
    }

    /// Least squares on `support` after backward elimination: while some term of the support
    /// explains less than `tau²` of `‖b‖²` *beyond the other terms* (its removal cost
    /// `w̃_j² / [(Ã_SS)⁻¹]_jj` in normalised units), the cheapest such term is dropped and the
    /// rest refitted.
    ///
    /// Why: the thresholds of SR3 and STLSQ look at coefficients, which collinear columns inflate
    /// (over a short window `1`, `x` and `ẋ` of a ballistic arc are nearly collinear, and noise
    /// gives them large opposite coefficients that no τ of the grid removes). The removal cost is
    /// what a term actually contributes; for orthonormal columns it equals `w̃_j²`, so τ keeps
    /// its meaning. An anchored constant is not a candidate while its anchor is kept.
    fn prune(&self, mut support: ColVec<bool>, tau: f64) -> Coefs {
        let tau2 = tau * tau;
        let p = self.len();
        let mut w: Coefs = smallvec::smallvec![0.0; p];
        if tau2 <= 0.0 || self.s == 0.0 {
            self.lstsq_into(&support, &mut w, None);
            return w;
        }
        let (mut ds, mut dh): ([f64; SMALL * SMALL], Vec<f64>);
        ds = [0.0; SMALL * SMALL];
        let invd = scratch!(ds, dh, p);
        loop {
            if !self.lstsq_into(&support, &mut w, Some(invd)) {
                return w;
            }
            let anchored = |i: usize| match &self.anchor {
                Some((c, anchors)) => i == *c && anchors.iter().any(|&a| support[a]),
                None => false,
            };
            let mut cheapest: Option<(f64, usize)> = None;
            for i in 0..p {
                if !(support[i] && self.active[i]) || anchored(i) {
                    continue;
                }
                let cost = w[i] * w[i] / invd[i].max(1e-300);
                if cost < tau2 && cheapest.map_or(true, |(c, _)| cost < c) {
                    cheapest = Some((cost, i));
                }
            }
            match cheapest {
                Some((_, i)) => support[i] = false,
                None => return w,
            }
        }
    }

    /// STLSQ with threshold τ on normalised coefficients.
    pub fn stlsq(&self, tau: f64, max_iter: usize) -> Coefs {
        let mut support: ColVec<bool> = self.active.clone();
        let mut w = self.lstsq_support(&support);
        for _ in 0..max_iter {
            let mut next: ColVec<bool> = (0..self.len())
                .map(|i| support[i] && w[i].abs() >= tau)
                .collect();
            if let Some((c, anchors)) = &self.anchor {
                if support[*c] && anchors.iter().any(|&a| next[a]) {
                    next[*c] = true;
                }
            }
            if next == support {
                break;
            }
            support = next;
            w = self.lstsq_support(&support);
        }
        let support: ColVec<bool> = (0..self.len()).map(|i| support[i] && w[i] != 0.0).collect();
        self.prune(support, tau)
    }

    /// Solves with the configured optimizer (factoring on the fly); original units.
    pub fn solve(&self, opt: Optimizer, tau: f64, nu: f64, max_iter: usize) -> Coefs {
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
    // a right-hand side at rounding level (straight flight on this axis) gives the zero model
    let bb = if zero || gram.bb[eq] <= super::weak::ROUNDING.powi(2) * gram.bmag2[eq] {
        0.0
    } else {
        gram.bb[eq]
    };
    let pr = NormProblem::from_fn(
        k,
        |i, j| gram.a[(cols[i], cols[j])],
        |i| gram.gb[(cols[i], eq)],
        bb,
    );
    // the constant (column 0) is anchored to the degree-1 position columns (1, 2, 3)
    match cols.iter().position(|&c| c == 0) {
        Some(ci) => pr.with_anchor(ci, (0..k).filter(|&i| (1..=3).contains(&cols[i]))),
        None => pr,
    }
}

/// Fits all three equations, equation `e` with its own `(tau[e], nu[e])` (or least squares on
/// its fixed `support[e]`, when given and of the equation's width): a 3 × n_cols
/// coefficient matrix (zeros where a column is not offered to an equation or was thresholded away).
pub fn fit_model(
    gram: &super::weak::Gram,
    lib: &super::library::Library,
    opt: Optimizer,
    tau: [f64; 3],
    nu: [f64; 3],
    max_iter: usize,
    zero: [bool; 3],
    support: [Option<[bool; 3]>; 3],
) -> DMatrix<f64> {
    let mut coef = DMatrix::zeros(3, lib.n_cols());
    for eq in 0..3 {
        let cols = lib.eq_cols(eq);
        let pr = equation_problem_gated(gram, cols, eq, zero[eq]);
        let w = match support[eq] {
            Some(sup) if sup.len() == cols.len() => pr.denormalize(&pr.lstsq_support(&sup)),
            _ => pr.solve(opt, tau[eq], nu[eq], max_iter),
        };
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
                assert!((x - y).abs() < 1e-9, "{opt:?}: {w:?}");
            }
        }
    }

    #[test]
    fn threshold_drops_small_terms_and_zero_rhs_is_zero_model() {
        let (a, g, bb) = problem(&[1.0, 0.0, 0.0, 1e-5], 0.01);
        let pr = NormProblem::new(&a, &g, bb);
        let w = pr.solve(Optimizer::Sr3L0, 0.1, 1.0, 100);
        assert_eq!(w.iter().filter(|x| **x != 0.0).count(), 1, "{w:?}");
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
        assert!((w.iter().sum::<f64>() - 0.5).abs() < 1e-6, "{w:?}");
    }

    /// `b = 1·a` over t ∈ [1, 2] with columns [1, t (nearly collinear with 1 there), small
    /// noise]: the coefficient threshold keeps both (large opposite coefficients), the removal
    /// cost drops the collinear one.
    #[test]
    fn prune_drops_a_collinear_noise_term() {
        let n = 30;
        let t: Vec<f64> = (0..n).map(|i| 1.0 + i as f64 / (n - 1) as f64).collect();
        let gm = DMatrix::from_fn(n, 2, |i, j| if j == 0 { 1.0 } else { t[i] });
        let b = DVector::from_fn(n, |i, _| -9.81 + 0.3 * ((i as f64) * 2.3).sin());
        let pr = NormProblem::new(&(gm.transpose() * &gm), &(gm.transpose() * &b), b.dot(&b));
        let ls = pr.solve(Optimizer::Stlsq, 0.0, 1.0, 50);
        assert!(ls.iter().all(|x| *x != 0.0), "{ls:?}");
        for opt in [Optimizer::Sr3L0, Optimizer::Stlsq] {
            let w = pr.solve(opt, 0.1, 1.0, 100);
            assert!(w[1] == 0.0 && (w[0] + 9.81).abs() < 0.2, "{opt:?}: {w:?}");
        }
    }

    /// A restoring term about an equilibrium far from the origin of the columns has a small
    /// constant in normalised units; anchored to the position column it survives any threshold.
    #[test]
    fn anchored_constant_stays_with_its_position_term() {
        let n = 40;
        // columns [1, x], b = -2 (x - 0.05): the constant 0.1 is tiny next to x's share
        let x: Vec<f64> = (0..n).map(|i| 3.0 * (i as f64 * 0.4).sin()).collect();
        let gm = DMatrix::from_fn(n, 2, |i, j| if j == 0 { 1.0 } else { x[i] });
        let b = DVector::from_fn(n, |i, _| -2.0 * (x[i] - 0.05));
        let (a, g, bb) = (gm.transpose() * &gm, gm.transpose() * &b, b.dot(&b));
        let free = NormProblem::new(&a, &g, bb).solve(Optimizer::Sr3L0, 0.1, 1.0, 100);
        assert_eq!(
            free[0], 0.0,
            "unanchored, the constant is thresholded: {free:?}"
        );
        let pr = NormProblem::new(&a, &g, bb).with_anchor(0, vec![1]);
        for opt in [Optimizer::Sr3L0, Optimizer::Stlsq] {
            let w = pr.solve(opt, 0.1, 1.0, 100);
            assert!(
                (w[0] - 0.1).abs() < 1e-9 && (w[1] + 2.0).abs() < 1e-9,
                "{opt:?}: {w:?}"
            );
        }
    }

    /// The grid SR3 gives every τ the coefficients of its own call, bit for bit, also with an
    /// anchored constant, collinear columns and noise (whose iterates split on the grid).
    #[test]
    fn l0_grid_equals_one_call_per_tau_bit_for_bit() {
        let taus: Vec<f64> = (0..11).map(|i| 0.02 * i as f64).collect();
        for (coef, noise) in [
            (vec![0.0, 2.5, 0.0, -0.3], 0.0),
            (vec![1.0, 0.0, 0.0, 1e-3], 0.05),
            (vec![0.2, -1.0, 0.5], 0.3),
            (vec![0.01, 0.02, 0.0], 1.0),
        ] {
            let (a, g, bb) = problem(&coef, noise);
            for anchored in [false, true] {
                let mut pr = NormProblem::new(&a, &g, bb);
                if anchored {
                    pr = pr.with_anchor(0, vec![1]);
                }
                // the cached least squares are the uncached ones, bit for bit
                let p = coef.len();
                for mask in 0..1usize << p {
                    let sup: Vec<bool> = (0..p).map(|i| mask >> i & 1 == 1).collect();
                    let (mut w1, mut w2, mut d1, mut d2) =
                        (vec![0.0; p], vec![0.0; p], vec![0.0; p], vec![0.0; p]);
                    let a = pr.lstsq_into(&sup, &mut w1, Some(&mut d1));
                    let b = pr.lstsq_solve(&sup, &mut w2, Some(&mut d2));
                    assert_eq!((a, &w1, &d1), (b, &w2, &d2), "support {sup:?}");
                }
                // one cache across ν and iteration limits, as in the selection
                let mut cache = PruneCache::new(p, taus.len());
                for nu in [1.0 / 30.0, 0.1, 1.0, 10.0 / 3.0] {
                    let f = pr.factor(nu).unwrap();
                    for max_iter in [0, 1, 3, 100] {
                        let grid = pr.sr3_l0_grid(&f, nu, &taus, max_iter, &mut cache);
                        for (t, got) in taus.iter().zip(&grid) {
                            let want = pr.sr3(&f, nu, *t, true, max_iter);
                            let bits =
                                |v: &Coefs| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                            assert_eq!(bits(got), bits(&want), "tau {t} nu {nu} iters {max_iter}");
                        }
                    }
                }
            }
        }
    }
}

//! Test functions, quadrature on the real (non-uniform) stamps, and the weak linear system.
//!
//! For the second-order model `p̈_i = Σ_j ξ_ij θ_j(p) + Σ_j ζ_ij ṗ_j` (see `library.rs`), multiply by
//! a test function φ_k with compact support and integrate by parts (φ and φ' vanish at the ends):
//!
//! `∫ φ_k'' p_i dt = Σ_j ξ_ij ∫ φ_k θ_j(p) dt − Σ_j ζ_ij ∫ φ_k' p_j dt`
//!
//! Only positions appear: no derivative of (noisy) data is ever taken. Row k of the system is
//! `G[k, :] ξ_i = b[k, i]` with `G[k, j] = ∫φ_k θ_j` for position columns, `G[k, v_j] = −∫φ_k' p_j`
//! for velocity columns and `b[k, i] = ∫φ_k'' p_i`.
//!
//! **Test functions** (Messenger & Bortz): `φ(t) = (1 − s²)^q`, `s = (t − c)/h`, q ≥ 3 (config
//! `test_fn_exponent`, default 4 as the thesis' p = 4). **Support rule** (deterministic, documented
//! instead of a spectral corner, which is unreliable on 15-sample windows): `2h = max(support_frac ·
//! T, support_min_steps · median step)`, capped at 0.8 T, where T is the window length. **Placement**:
//! one test function centred on each sample whose support fits inside the window and holds at least
//! 3 samples, evenly thinned to at most `test_functions_max`. Nothing is random, nothing loops
//! until a condition holds, so short windows cannot hang (PySINDy issues #327/#335).
//!
//! **Quadrature**: the data are interpolated by the local cubic through the four samples around
//! each interval (one-sided at the ends), and `φ·interpolant` is integrated per interval (split at
//! the support ends) with Gauss–Legendre of `q + 2` nodes — exact for data that are cubic in time
//! on each stencil, so ballistic data give the weak system to rounding on *any* stamps, and smooth
//! data converge as O(Δt⁴). Position monomials are evaluated on the interpolated positions.
//!
//! Times are local (`t − t_ref`, `t_ref` = last sample) and positions relative to `p_ref` (the last
//! sample) so that the system is well conditioned for any absolute time or coordinate.

use super::library::Library;
use super::Sample;
use faer::Mat;
use nalgebra::DMatrix;

/// Why no weak system could be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum WeakError {
    /// Too few samples in the window.
    #[error("weak form: {have} samples, need at least {need}")]
    TooFewSamples {
        /// Samples offered.
        have: usize,
        /// Samples needed.
        need: usize,
    },
    /// Too few admissible test functions (supports that fit the window with ≥ 3 samples).
    #[error("weak form: {have} admissible test functions, need at least {need}")]
    TooFewTestFunctions {
        /// Admissible test functions.
        have: usize,
        /// Needed.
        need: usize,
    },
    /// The window has zero length or non-increasing stamps.
    #[error("weak form: degenerate time stamps")]
    DegenerateTime,
}

/// A linear system `G ξ_i = b_i` (rows: test functions or samples; columns: the library).
#[derive(Clone, Debug)]
pub struct LinearSystem {
    /// K × n_cols.
    pub g: Mat<f64>,
    /// K × 3: one right-hand side per axis.
    pub b: Mat<f64>,
    /// K × 3: the sum of the magnitudes of the terms that make each `b` (its rounding scale: a
    /// `|b|` below ~1e-10 of it is cancellation noise, e.g. the zero acceleration of straight flight).
    pub bmag: Mat<f64>,
    /// Local time (s, relative to the last sample) each row is centred on; increasing.
    pub centers: Vec<f64>,
    /// Test-function half-width h, s (0 for pointwise systems).
    pub half_width: f64,
    /// Per row, `‖β_k‖₂` where `b[k, ·] ≈ Σ_i β_ki p_i`: a white position noise of std σ gives
    /// `b[k, ·]` a noise of std `σ · bnoise[k]`.
    pub bnoise: Vec<f64>,
    /// Per-axis noise level of the window's positions, m ([`noise_level`]).
    pub noise: [f64; 3],
    /// Per-row products for [`LinearSystem::gram_weighted`], computed on first use from `g`, `b`
    /// and `bmag` (so those must not change once it is filled; only the builders set it).
    pub(crate) products: std::sync::OnceLock<Vec<f64>>,
}

impl LinearSystem {
    /// True when the right-hand side of axis `e` over rows `start..start + n` carries no more
    /// energy than `gate` times what the estimated noise alone would give: that equation is
    /// then fitted as zero (no acceleration), since any term would only fit noise.
    pub fn rhs_is_noise(&self, e: usize, start: usize, n: usize, gate: f64) -> bool {
        if gate <= 0.0 {
            return false;
        }
        let (mut bb, mut nn) = (0.0, 0.0);
        for r in start..start + n {
            bb += self.b[(r, e)].powi(2);
            nn += (self.noise[e] * self.bnoise[r]).powi(2);
        }
        bb <= gate * nn
    }
}

/// Relative size below which a right-hand side is cancellation noise.
pub const ROUNDING: f64 = 1e-10;

/// Sums `GᵀG`, `Gᵀb`, `bᵀb` over a set of rows: everything the regressions need.
#[derive(Clone, Debug)]
pub struct Gram {
    /// n_cols × n_cols.
    pub a: DMatrix<f64>,
    /// n_cols × 3.
    pub gb: DMatrix<f64>,
    /// Per-axis `bᵀb`.
    pub bb: [f64; 3],
    /// Per-axis sum of squared rounding scales `bmag` (see [`LinearSystem::bmag`]).
    pub bmag2: [f64; 3],
    /// Number of rows summed (with multiplicity).
    pub rows: usize,
}

impl LinearSystem {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.g.nrows()
    }

    /// True when axis `e`'s right-hand side over rows `start..start + n` is at rounding level.
    pub fn rhs_is_rounding(&self, e: usize, start: usize, n: usize) -> bool {
        let (mut bb, mut mm) = (0.0, 0.0);
        for r in start..start + n {
            bb += self.b[(r, e)].powi(2);
            mm += self.bmag[(r, e)].powi(2);
        }
        bb <= ROUNDING * ROUNDING * mm
    }

    /// Gram sums over the contiguous rows `start..start + n` (dense product with faer).
    pub fn gram_range(&self, start: usize, n: usize) -> Gram {
        let nc = self.g.ncols();
        let aug = Mat::from_fn(n, nc + 3, |i, j| {
            if j < nc {
                self.g[(start + i, j)]
            } else {
                self.b[(start + i, j - nc)]
            }
        });
        let p = aug.transpose() * &aug;
        let a = DMatrix::from_fn(nc, nc, |i, j| p[(i, j)]);
        let gb = DMatrix::from_fn(nc, 3, |i, j| p[(i, nc + j)]);
        let bb = std::array::from_fn(|j| p[(nc + j, nc + j)]);
        let bmag2 =
            std::array::from_fn(|j| (start..start + n).map(|r| self.bmag[(r, j)].powi(2)).sum());
        Gram {
            a,
            gb,
            bb,
            bmag2,
            rows: n,
        }
    }

    /// Length of one row's block in [`Self::row_products`].
    fn products_len(&self) -> usize {
        let nc = self.g.ncols();
        nc * (nc + 1) / 2 + 3 * nc + 6
    }

    /// Every row's products, row after row: `g_j g_l` (j ≤ l, row-major upper triangle), then
    /// `g_j b_e` (j-major), then `b_e²` and `bmag_e²` — so that a weighted Gram is one weighted
    /// sum of these blocks.
    fn row_products(&self) -> &[f64] {
        self.products.get_or_init(|| {
            let (k, nc) = (self.g.nrows(), self.g.ncols());
            let mut out = Vec::with_capacity(k * self.products_len());
            let mut row = vec![0.0; nc];
            for r in 0..k {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = self.g[(r, j)];
                }
                let b: [f64; 3] = std::array::from_fn(|e| self.b[(r, e)]);
                for j in 0..nc {
                    out.extend(row[j..].iter().map(|&x| row[j] * x));
                }
                for &x in &row {
                    out.extend(b.iter().map(|&y| x * y));
                }
                out.extend(b.iter().map(|&y| y * y));
                out.extend((0..3).map(|e| self.bmag[(r, e)] * self.bmag[(r, e)]));
            }
            out
        })
    }

    /// Gram sums with a multiplicity per row (bootstrap counts).
    pub fn gram_weighted(&self, counts: &[u32]) -> Gram {
        let nc = self.g.ncols();
        let np = self.products_len();
        let prod = self.row_products();
        // on the stack for the axis library (7 columns: 55 products)
        let (mut acc_s, mut acc_h) = ([0.0; 64], Vec::new());
        let acc: &mut [f64] = if np <= 64 {
            &mut acc_s[..np]
        } else {
            acc_h.resize(np, 0.0);
            &mut acc_h
        };
        let mut rows = 0usize;
        for (k, &c) in counts.iter().enumerate().take(self.g.nrows()) {
            if c == 0 {
                continue;
            }
            rows += c as usize;
            let w = c as f64;
            for (a, &o) in acc.iter_mut().zip(&prod[k * np..(k + 1) * np]) {
                *a += w * o;
            }
        }
        let mut a = DMatrix::zeros(nc, nc);
        let mut at = 0;
        for j in 0..nc {
            for l in j..nc {
                a[(j, l)] = acc[at];
                a[(l, j)] = acc[at];
                at += 1;
            }
        }
        let gb = DMatrix::from_fn(nc, 3, |j, e| acc[at + 3 * j + e]);
        at += 3 * nc;
        let bb = std::array::from_fn(|e| acc[at + e]);
        let bmag2 = std::array::from_fn(|e| acc[at + 3 + e]);
        Gram {
            a,
            gb,
            bb,
            bmag2,
            rows,
        }
    }
}

/// Robust per-axis noise level of positions (m): the median absolute deviation of each sample
/// from the straight line through its two neighbours, scaled to a standard deviation for white
/// noise (smooth motion adds only its curvature × step², negligible at normal rates).
pub fn noise_level(t: &[f64], p: &[[f64; 3]]) -> [f64; 3] {
    noise_level_in(t, p, &mut Vec::new())
}

/// [`noise_level`] with its working buffer `dev`.
fn noise_level_in(t: &[f64], p: &[[f64; 3]], dev: &mut Vec<f64>) -> [f64; 3] {
    let n = t.len();
    if n < 3 {
        return [0.0; 3];
    }
    let m = n - 2;
    // the three axes' deviations side by side (one division and root per sample, not per axis)
    let r = sized(dev, 3 * m);
    for i in 1..n - 1 {
        let al = (t[i] - t[i - 1]) / (t[i + 1] - t[i - 1]);
        let gain = (1.0 + al * al + (1.0 - al) * (1.0 - al)).sqrt();
        for a in 0..3 {
            let lin = p[i - 1][a] * (1.0 - al) + p[i + 1][a] * al;
            r[a * m + i - 1] = ((p[i][a] - lin) / gain).abs();
        }
    }
    std::array::from_fn(|a| {
        let ra = &mut r[a * m..(a + 1) * m];
        let med = *ra.select_nth_unstable_by(m / 2, |x, y| x.total_cmp(y)).1;
        med / 0.6745
    })
}

/// [`gauss_legendre`] computed once per `n` per thread.
fn gauss_cached(n: usize) -> (Vec<f64>, Vec<f64>) {
    thread_local! {
        static RULES: std::cell::RefCell<Vec<Option<(Vec<f64>, Vec<f64>)>>> =
            const { std::cell::RefCell::new(Vec::new()) };
    }
    RULES.with(|r| {
        let mut r = r.borrow_mut();
        if r.len() <= n {
            r.resize(n + 1, None);
        }
        r[n].get_or_insert_with(|| gauss_legendre(n)).clone()
    })
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on the Legendre recurrence).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            if n == 1 {
                p1 = z;
                p0 = 1.0;
            }
            dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// The test-function support half-width h (s) for local stamps `t` (increasing) — see the module docs.
pub fn half_width(t: &[f64], support_frac: f64, support_min_steps: f64) -> f64 {
    let n = t.len();
    let span = t[n - 1] - t[0];
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let mid = steps.len() / 2;
    let med = *steps.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1;
    let two_h = (support_frac * span)
        .max(support_min_steps * med)
        .min(0.8 * span);
    0.5 * two_h
}

/// φ, φ', φ'' at `t` for centre `c`, reciprocal half-width `r = 1/h` (no division in the inner
/// loops) and exponent `q`; zero outside the support.
#[inline]
fn phi_r(t: f64, c: f64, r: f64, q: i32) -> (f64, f64, f64) {
    let s = (t - c) * r;
    let u = 1.0 - s * s;
    if u <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    let mut uq2 = 1.0;
    for _ in 0..(q - 2) {
        uq2 *= u;
    }
    let uq1 = uq2 * u;
    let qf = q as f64;
    (
        uq1 * u,
        -2.0 * qf * s * uq1 * r,
        -2.0 * qf * uq2 * (u - 2.0 * (qf - 1.0) * s * s) * (r * r),
    )
}

/// Weak sums of the affine library over a run of quadrature nodes:
/// `[∫φ, ∫φx, ∫φy, ∫φz, −∫φ'x, −∫φ'y, −∫φ'z, ∫φ''x, ∫φ''y, ∫φ''z, |·| of the last three]`.
/// Nodes are given as separate arrays (time, weight, x, y, z) and summed in independent lanes
/// (per-lane accumulators, added pairwise at the end) so that the compiler can vectorise the loop.
///
/// The path is chosen at run time on x86-64:
/// - AVX-512F: `LANES_512` = 8 lanes (one register per accumulator). Its lanes group the nodes
///   differently, so its sums can differ from the other paths' in the last bits;
/// - AVX2: [`LANES`] = 4 lanes, the portable code compiled for AVX2 (the 13 × 4 accumulators fit
///   in registers): the same operations in the same order, hence the same bits, as the portable path;
/// - otherwise the portable path, 4 lanes. No path contracts to FMA.
fn fast_sums(nodes: Nodes, c: f64, r: f64, q: i32) -> [f64; 13] {
    #[cfg(target_arch = "x86_64")]
    {
        if super::simd::avx512() {
            // SAFETY: the CPU supports AVX-512F (checked just above).
            return unsafe { fast_sums_avx512(nodes, c, r, q) };
        }
        if super::simd::avx2() {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { fast_sums_avx2(nodes, c, r, q) };
        }
    }
    fast_sums_portable::<LANES>(nodes, c, r, q)
}

/// A run of quadrature nodes: times (s), weights, and the three position coordinates (m).
#[derive(Clone, Copy)]
struct Nodes<'a> {
    t: &'a [f64],
    w: &'a [f64],
    p: [&'a [f64]; 3],
}

/// [`fast_sums_portable`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fast_sums_avx2(nodes: Nodes, c: f64, r: f64, q: i32) -> [f64; 13] {
    fast_sums_portable::<LANES>(nodes, c, r, q)
}

/// [`fast_sums_portable`] with [`LANES_512`] lanes compiled for AVX-512F (one register per
/// accumulator, 32 registers: no spills). Its lanes group the nodes differently from the 4-lane
/// path, so its sums can differ from the other paths' in the last bits (never in what is summed).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn fast_sums_avx512(nodes: Nodes, c: f64, r: f64, q: i32) -> [f64; 13] {
    fast_sums_portable::<LANES_512>(nodes, c, r, q)
}

/// The body of [`fast_sums`] with `W` lanes (a power of two).
#[inline(always)]
fn fast_sums_portable<const W: usize>(nodes: Nodes, c: f64, r: f64, q: i32) -> [f64; 13] {
    const { assert!(W.is_power_of_two()) };
    let Nodes {
        t: nt,
        w: nw,
        p: np,
    } = nodes;
    let qf = q as f64;
    let k = [r, -2.0 * qf * r, -2.0 * qf * r * r, 2.0 * (qf - 1.0), c];
    let mut acc = [[0.0f64; W]; 13];
    let n = nt.len().min(nw.len()).min(np[0].len());
    let chunks = n / W;
    for ch in 0..chunks {
        let b = ch * W;
        sums_lanes::<W, W>(
            &mut acc,
            &nt[b..b + W],
            &nw[b..b + W],
            [&np[0][b..b + W], &np[1][b..b + W], &np[2][b..b + W]],
            &k,
            q,
        );
    }
    for i in chunks * W..n {
        sums_lanes::<1, W>(
            &mut acc,
            &nt[i..i + 1],
            &nw[i..i + 1],
            [&np[0][i..i + 1], &np[1][i..i + 1], &np[2][i..i + 1]],
            &k,
            q,
        );
    }
    // pairwise over the lanes (for W = 4: (l0 + l1) + (l2 + l3))
    std::array::from_fn(|k| {
        let mut v = acc[k];
        let mut w = W;
        while w > 1 {
            w /= 2;
            for l in 0..w {
                v[l] = v[2 * l] + v[2 * l + 1];
            }
        }
        v[0]
    })
}

/// Lanes of [`fast_sums`] (portable and AVX2 paths).
const LANES: usize = 4;
/// Lanes of the AVX-512 path of [`fast_sums`].
#[cfg(target_arch = "x86_64")]
const LANES_512: usize = 8;

/// `L` (≤ `W`) nodes of [`fast_sums`], each into its own lane of `acc`;
/// `k = [1/h, −2q/h, −2q/h², 2(q − 1), c]`.
#[inline(always)]
fn sums_lanes<const L: usize, const W: usize>(
    acc: &mut [[f64; W]; 13],
    nt: &[f64],
    nw: &[f64],
    np: [&[f64]; 3],
    k: &[f64; 5],
    q: i32,
) {
    let (nt, nw) = (&nt[..L], &nw[..L]);
    let (px, py, pz) = (&np[0][..L], &np[1][..L], &np[2][..L]);
    let mut s = [0.0; L];
    let mut u = [0.0; L];
    let mut uq2 = [1.0; L];
    for l in 0..L {
        s[l] = (nt[l] - k[4]) * k[0];
        u[l] = (1.0 - s[l] * s[l]).max(0.0);
    }
    for _ in 0..(q - 2) {
        for l in 0..L {
            uq2[l] *= u[l];
        }
    }
    for l in 0..L {
        let uq1 = uq2[l] * u[l];
        let w = nw[l];
        let w0 = w * uq1 * u[l];
        let w1 = w * (k[1] * s[l] * uq1);
        let w2 = w * (k[2] * uq2[l] * (u[l] - k[3] * s[l] * s[l]));
        let (x, y, z) = (px[l], py[l], pz[l]);
        acc[0][l] += w0;
        acc[1][l] += w0 * x;
        acc[2][l] += w0 * y;
        acc[3][l] += w0 * z;
        acc[4][l] -= w1 * x;
        acc[5][l] -= w1 * y;
        acc[6][l] -= w1 * z;
        let (ex, ey, ez) = (w2 * x, w2 * y, w2 * z);
        acc[7][l] += ex;
        acc[8][l] += ey;
        acc[9][l] += ez;
        acc[10][l] += ex.abs();
        acc[11][l] += ey.abs();
        acc[12][l] += ez.abs();
    }
}

/// Reciprocal Lagrange denominators `1 / Π_{j≠m} (t_m − t_j)` of the stencil `lo..hi` (≤ 4 points).
#[inline]
fn lagrange_inv_den(t: &[f64], lo: usize, hi: usize) -> [f64; 4] {
    let mut out = [0.0; 4];
    for m in lo..hi {
        let mut den = 1.0;
        for j in lo..hi {
            if j != m {
                den *= t[m] - t[j];
            }
        }
        out[m - lo] = 1.0 / den;
    }
    out
}

/// Lagrange interpolation of positions at `x` through the stencil `lo..hi` of (local) stamps,
/// with precomputed reciprocal denominators ([`lagrange_inv_den`]).
#[cfg(test)]
#[inline(always)]
fn interp_pre(t: &[f64], p: &[[f64; 3]], lo: usize, hi: usize, inv: &[f64; 4], x: f64) -> [f64; 3] {
    if hi == lo + 4 {
        // the usual 4-point stencil, unrolled (the same products in the same order as below)
        let d = [x - t[lo], x - t[lo + 1], x - t[lo + 2], x - t[lo + 3]];
        let l = [
            d[1] * d[2] * d[3] * inv[0],
            d[0] * d[2] * d[3] * inv[1],
            d[0] * d[1] * d[3] * inv[2],
            d[0] * d[1] * d[2] * inv[3],
        ];
        return std::array::from_fn(|a| {
            0.0 + l[0] * p[lo][a] + l[1] * p[lo + 1][a] + l[2] * p[lo + 2][a] + l[3] * p[lo + 3][a]
        });
    }
    let mut out = [0.0; 3];
    for m in lo..hi {
        let mut num = 1.0;
        for j in lo..hi {
            if j != m {
                num *= x - t[j];
            }
        }
        let l = num * inv[m - lo];
        for a in 0..3 {
            out[a] += l * p[m][a];
        }
    }
    out
}

/// First sample of the 4-point interpolation stencil of interval `[t_j, t_{j+1}]` among `n ≥ 4`
/// samples: `clamp(j − 1, 0, n − 4)`.
#[inline]
fn stencil_lo(j: usize, n: usize) -> usize {
    j.saturating_sub(1).min(n - 4)
}

/// What [`fill_nodes`] reads: local stamps `t` (s, increasing, ≥ 4), positions `p` (m), each
/// interval's reciprocal Lagrange denominators `invs` ([`lagrange_inv_den`] of its
/// [`stencil_lo`] stencil) and the Gauss rule `(gx, gw)` on [−1, 1].
#[derive(Clone, Copy)]
struct NodeInputs<'a> {
    t: &'a [f64],
    p: &'a [[f64; 3]],
    invs: &'a [[f64; 4]],
    gx: &'a [f64],
    gw: &'a [f64],
}

/// What [`fill_nodes`] writes, `gx.len()` nodes per interval, row-major by interval: node times
/// (s), weights, and the interpolated positions per axis (m).
struct NodeOutputs<'a> {
    t: &'a mut [f64],
    w: &'a mut [f64],
    xyz: [&'a mut [f64]; 3],
}

/// The Gauss nodes of every interval `[t_j, t_{j+1}]`, with the positions interpolated by the
/// interval's 4-point stencil.
///
/// The nodes of an interval are computed side by side in lanes (they share the stencil), with
/// exactly `interp_pre`'s operations in its order: the same bits on every path. On x86-64 the
/// same code compiled for AVX-512F or AVX2 is chosen at run time where the CPU has it.
fn fill_nodes(inp: NodeInputs, out: NodeOutputs) {
    #[cfg(target_arch = "x86_64")]
    {
        if super::simd::avx512() {
            // SAFETY: the CPU supports AVX-512F (checked just above).
            return unsafe { fill_nodes_avx512(inp, out) };
        }
        if super::simd::avx2() {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { fill_nodes_avx2(inp, out) };
        }
    }
    fill_nodes_lanes::<4>(inp, out)
}

/// [`fill_nodes_lanes`] with 8 lanes compiled for AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn fill_nodes_avx512(inp: NodeInputs, out: NodeOutputs) {
    fill_nodes_lanes::<8>(inp, out)
}

/// [`fill_nodes_lanes`] with 4 lanes compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fill_nodes_avx2(inp: NodeInputs, out: NodeOutputs) {
    fill_nodes_lanes::<4>(inp, out)
}

/// The body of [`fill_nodes`], `W` nodes of an interval at a time.
#[inline(always)]
fn fill_nodes_lanes<const W: usize>(inp: NodeInputs, out: NodeOutputs) {
    let NodeInputs { t, p, invs, gx, gw } = inp;
    let n = t.len();
    let ng = gx.len();
    if n < 4 {
        return;
    }
    let [ox, oy, oz] = out.xyz;
    for (j, inv) in invs.iter().enumerate().take(n - 1) {
        let k0 = j * ng;
        let k1 = k0 + ng;
        interval_nodes::<W>(
            (t[j], t[j + 1]),
            Stencil::of(t, p, j, inv),
            (gx, gw),
            IntervalOut {
                t: &mut out.t[k0..k1],
                w: &mut out.w[k0..k1],
                xyz: [&mut ox[k0..k1], &mut oy[k0..k1], &mut oz[k0..k1]],
            },
        );
    }
}

/// The 4-point interpolation stencil of one interval: stamps (s), positions (m) and reciprocal
/// Lagrange denominators.
#[derive(Clone, Copy)]
struct Stencil<'a> {
    ts: [f64; 4],
    ps: [[f64; 3]; 4],
    inv: &'a [f64; 4],
}

impl<'a> Stencil<'a> {
    /// The stencil of interval `j` (`n ≥ 4` samples) with its denominators `inv`.
    #[inline(always)]
    fn of(t: &[f64], p: &[[f64; 3]], j: usize, inv: &'a [f64; 4]) -> Self {
        let lo = stencil_lo(j, t.len());
        Self {
            ts: [t[lo], t[lo + 1], t[lo + 2], t[lo + 3]],
            ps: [p[lo], p[lo + 1], p[lo + 2], p[lo + 3]],
            inv,
        }
    }
}

/// Where [`interval_nodes`] writes one interval's nodes: times (s), weights, positions per axis
/// (m), each `gx.len()` long.
struct IntervalOut<'a> {
    t: &'a mut [f64],
    w: &'a mut [f64],
    xyz: [&'a mut [f64]; 3],
}

/// The Gauss nodes (rule `(gx, gw)` on [−1, 1]) of `[a, b]`, with the positions interpolated by
/// `st`, `W` nodes at a time: exactly `interp_pre`'s operations in its order.
#[inline(always)]
fn interval_nodes<const W: usize>(
    (a, b): (f64, f64),
    st: Stencil,
    (gx, gw): (&[f64], &[f64]),
    mut out: IntervalOut,
) {
    let Stencil { ts, ps, inv } = st;
    let ng = gx.len();
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    let mut g0 = 0;
    while g0 < ng {
        let m = W.min(ng - g0);
        let x: [f64; W] = std::array::from_fn(|l| mid + half * gx[g0 + l.min(m - 1)]);
        let d: [[f64; W]; 4] = std::array::from_fn(|s| std::array::from_fn(|l| x[l] - ts[s]));
        let mut lw = [[0.0; W]; 4];
        for l in 0..W {
            lw[0][l] = d[1][l] * d[2][l] * d[3][l] * inv[0];
            lw[1][l] = d[0][l] * d[2][l] * d[3][l] * inv[1];
            lw[2][l] = d[0][l] * d[1][l] * d[3][l] * inv[2];
            lw[3][l] = d[0][l] * d[1][l] * d[2][l] * inv[3];
        }
        for (ax, o) in out.xyz.iter_mut().enumerate() {
            let v: [f64; W] = std::array::from_fn(|l| {
                0.0 + lw[0][l] * ps[0][ax]
                    + lw[1][l] * ps[1][ax]
                    + lw[2][l] * ps[2][ax]
                    + lw[3][l] * ps[3][ax]
            });
            o[g0..g0 + m].copy_from_slice(&v[..m]);
        }
        out.t[g0..g0 + m].copy_from_slice(&x[..m]);
        for l in 0..m {
            out.w[g0 + l] = half * gw[g0 + l];
        }
        g0 += m;
    }
}

/// `Σ_i (d_i φ''(t_i))²` for centre `c`, reciprocal half-width `r` and exponent `q` (the noise
/// gain of a row): φ'' in lanes with [`phi_r`]'s operations, summed in order.
fn noise_gain(t: &[f64], d: &[f64], c: f64, r: f64, q: i32) -> f64 {
    const W: usize = 4;
    let qf = q as f64;
    let mut gain = 0.0;
    for (tc, dc) in t.chunks(W).zip(d.chunks(W)) {
        let m = tc.len().min(dc.len());
        let mut s = [0.0; W];
        let mut u = [0.0; W];
        let mut uq2 = [1.0; W];
        for l in 0..W {
            s[l] = (tc[l.min(m - 1)] - c) * r;
            u[l] = 1.0 - s[l] * s[l];
        }
        for _ in 0..(q - 2) {
            for l in 0..W {
                uq2[l] *= u[l];
            }
        }
        let mut f2 = [0.0; W];
        for l in 0..W {
            let v = -2.0 * qf * uq2[l] * (u[l] - 2.0 * (qf - 1.0) * s[l] * s[l]) * (r * r);
            f2[l] = if u[l] <= 0.0 { 0.0 } else { v };
        }
        for l in 0..m {
            gain += (dc[l] * f2[l]).powi(2);
        }
    }
    gain
}

/// Weak-form settings (from the engine config).
#[derive(Clone, Copy, Debug)]
pub struct WeakSettings {
    /// Test-function exponent q.
    pub exponent: u32,
    /// Support 2h as a fraction of the window length.
    pub support_frac: f64,
    /// Smallest 2h in median steps.
    pub support_min_steps: f64,
    /// Most test functions.
    pub max_test_functions: usize,
    /// Fewest test functions accepted.
    pub min_test_functions: usize,
}

impl WeakSettings {
    /// The settings the forecaster uses for `cfg` (at least 6 test functions per window).
    pub fn from_config(cfg: &super::config::EngineConfig) -> Self {
        Self {
            exponent: cfg.test_fn_exponent,
            support_frac: cfg.support_frac,
            support_min_steps: cfg.support_min_steps,
            max_test_functions: cfg.test_functions_max,
            min_test_functions: 6,
        }
    }
}

/// Builds the weak system of a window. `samples` must have strictly increasing time (as a
/// [`super::history::History`] guarantees); positions are taken relative to `p_ref` and times
/// relative to the last sample.
pub fn build(
    samples: &[Sample],
    p_ref: [f64; 3],
    lib: &Library,
    ws: &WeakSettings,
) -> Result<LinearSystem, WeakError> {
    thread_local! {
        static SCRATCH: std::cell::Cell<BuildScratch> = std::cell::Cell::new(BuildScratch::default());
    }
    // taken out and put back, so that a nested call would only allocate afresh
    let mut sc = SCRATCH.with(|s| s.take());
    let out = build_in(samples, p_ref, lib, ws, &mut sc);
    SCRATCH.with(|s| s.set(sc));
    out
}

/// Working buffers of [`build`], kept per thread between calls (their contents never carry
/// over: every entry read is written first in the same call).
#[derive(Default)]
struct BuildScratch {
    /// Local stamps (s).
    t: Vec<f64>,
    /// Positions relative to the reference (m).
    p: Vec<[f64; 3]>,
    /// Each interval's reciprocal Lagrange denominators.
    invs: Vec<[f64; 4]>,
    /// Node times (s), weights and positions per axis (m), `ng` per interval.
    node_t: Vec<f64>,
    node_w: Vec<f64>,
    node_xyz: [Vec<f64>; 3],
    /// Per sample, its trapezoid weight (s).
    trap: Vec<f64>,
    /// [`noise_level`]'s deviations.
    dev: Vec<f64>,
}

/// Makes `v` exactly `len` long without clearing what it held (the caller writes every entry).
fn sized<T: Copy + Default>(v: &mut Vec<T>, len: usize) -> &mut [T] {
    if v.len() < len {
        v.resize(len, T::default());
    }
    &mut v[..len]
}

/// [`build`] with its working buffers.
fn build_in(
    samples: &[Sample],
    p_ref: [f64; 3],
    lib: &Library,
    ws: &WeakSettings,
    sc: &mut BuildScratch,
) -> Result<LinearSystem, WeakError> {
    let n = samples.len();
    if n < 5 {
        return Err(WeakError::TooFewSamples { have: n, need: 5 });
    }
    let t_ref = samples[n - 1].t;
    sc.t.clear();
    sc.t.extend(samples.iter().map(|s| s.t - t_ref));
    let t: &[f64] = &sc.t;
    if !t.windows(2).all(|w| w[1] > w[0]) || !(t[n - 1] - t[0] > 0.0) {
        return Err(WeakError::DegenerateTime);
    }
    sc.p.clear();
    sc.p.extend(
        samples
            .iter()
            .map(|s| -> [f64; 3] { std::array::from_fn(|a| s.p[a] - p_ref[a]) }),
    );
    let p: &[[f64; 3]] = &sc.p;
    let h = half_width(&t, ws.support_frac, ws.support_min_steps);
    if !(h > 0.0 && h.is_finite()) {
        return Err(WeakError::DegenerateTime);
    }

    // admissible centres: a sample whose support [c-h, c+h] lies in the window and holds >= 3
    // samples; with the support's samples `lo..hi` (lo = #{t <= c - h}, hi = #{t < c + h}), found
    // by one sweep (both ends only move forward as c increases)
    let tol = 1e-12 * (t[n - 1] - t[0]);
    let mut centers: Vec<f64> = Vec::new();
    let mut spans: Vec<(usize, usize)> = Vec::new();
    let (mut lo, mut hi) = (0usize, 0usize);
    for &c in t {
        if c - h < t[0] - tol || c + h > t[n - 1] + tol {
            continue;
        }
        while lo < n && t[lo] <= c - h {
            lo += 1;
        }
        while hi < n && t[hi] < c + h {
            hi += 1;
        }
        if hi.saturating_sub(lo) >= 3 {
            centers.push(c);
            spans.push((lo, hi));
        }
    }
    if centers.len() < ws.min_test_functions {
        return Err(WeakError::TooFewTestFunctions {
            have: centers.len(),
            need: ws.min_test_functions,
        });
    }
    if centers.len() > ws.max_test_functions {
        let m = ws.max_test_functions;
        let nc = centers.len();
        let mut pick: Vec<usize> = (0..m)
            .map(|i| (i * (nc - 1) + (m - 1) / 2) / (m - 1))
            .collect();
        pick.dedup();
        centers = pick.iter().map(|&i| centers[i]).collect();
        spans = pick.iter().map(|&i| spans[i]).collect();
    }

    // per-interval Gauss nodes, interpolated positions and position features
    let q = ws.exponent as i32;
    let ng = ws.exponent as usize + 2;
    let (gx, gw) = gauss_cached(ng);
    let npos = lib.n_pos();
    let nc = lib.n_cols();
    // (n >= 5 here: every interval has a 4-point stencil)
    let stencil = |j: usize| -> (usize, usize) {
        let lo = stencil_lo(j, n);
        (lo, lo + 4)
    };
    let nint = n - 1;
    let node_t = sized(&mut sc.node_t, nint * ng);
    let node_w = sized(&mut sc.node_w, nint * ng);
    // positions as rows only where the library needs more than the affine columns' sums
    let mut node_p = if npos != 4 {
        vec![[0.0; 3]; nint * ng]
    } else {
        Vec::new()
    };
    let [sx, sy, sz] = &mut sc.node_xyz;
    let mut node_xyz = [
        sized(sx, nint * ng),
        sized(sy, nint * ng),
        sized(sz, nint * ng),
    ];
    let mut node_f = if npos != 4 {
        vec![0.0; nint * ng * npos]
    } else {
        Vec::new()
    };
    sc.invs.clear();
    sc.invs.extend((0..nint).map(|j| {
        let (lo, hi) = stencil(j);
        lagrange_inv_den(t, lo, hi)
    }));
    let invs: &[[f64; 4]] = &sc.invs;
    fill_nodes(
        NodeInputs {
            t: &t,
            p: &p,
            invs: &invs,
            gx: &gx,
            gw: &gw,
        },
        NodeOutputs {
            t: node_t,
            w: node_w,
            xyz: {
                let [x, y, z] = &mut node_xyz;
                [&mut **x, &mut **y, &mut **z]
            },
        },
    );
    if npos != 4 {
        // the affine library's full intervals use `fast_sums` (positions only)
        for k in 0..nint * ng {
            let pk = [node_xyz[0][k], node_xyz[1][k], node_xyz[2][k]];
            node_p[k] = pk;
            lib.eval_pos(pk, &mut node_f[k * npos..(k + 1) * npos]);
        }
    }

    let kk = centers.len();
    let mut gm = Mat::<f64>::zeros(kk, nc);
    let mut bm = Mat::<f64>::zeros(kk, 3);
    let mut bmm = Mat::<f64>::zeros(kk, 3);
    let mut feat = vec![0.0; npos];
    let mut row = vec![0.0; nc];
    // the nodes of a partial interval (at a support's end)
    let (mut part_t, mut part_w) = (vec![0.0; ng], vec![0.0; ng]);
    let mut part_xyz = [vec![0.0; ng], vec![0.0; ng], vec![0.0; ng]];
    let rh = 1.0 / h;
    for (r, (&c, &(lo, hi))) in centers.iter().zip(&spans).enumerate() {
        row.iter_mut().for_each(|v| *v = 0.0);
        let mut rb = [0.0; 3];
        let mut rm = [0.0; 3];
        let mut acc0 = [0.0; 4];
        let mut accv = [0.0; 3];
        let (s0, s1) = (c - h, c + h);
        let (j0, j1) = (lo.saturating_sub(1), hi.min(nint));
        if npos == 4 {
            // full intervals: t[j] >= s0 and t[j + 1] <= s1, one contiguous run of nodes
            let jf0 = t.partition_point(|&x| x < s0);
            let jf1 = t.partition_point(|&x| x <= s1).saturating_sub(1).max(jf0);
            let (n0, n1) = (jf0 * ng, jf1 * ng);
            let nodes = Nodes {
                t: &node_t[n0..n1],
                w: &node_w[n0..n1],
                p: [
                    &node_xyz[0][n0..n1],
                    &node_xyz[1][n0..n1],
                    &node_xyz[2][n0..n1],
                ],
            };
            let f = fast_sums(nodes, c, rh, q);
            acc0 = [f[0], f[1], f[2], f[3]];
            accv = [f[4], f[5], f[6]];
            rb = [f[7], f[8], f[9]];
            rm = [f[10], f[11], f[12]];
        }
        // the affine library's full intervals were summed by `fast_sums` above: only the (at most
        // two) partial intervals at the support's ends remain
        let ends = [j0, j1.saturating_sub(1).max(j0 + 1)];
        let visit: &mut dyn Iterator<Item = usize> = if npos == 4 {
            &mut ends.into_iter().filter(|&j| j < j1)
        } else {
            &mut (j0..j1)
        };
        for j in visit {
            let (a, b) = (t[j].max(s0), t[j + 1].min(s1));
            if b <= a {
                continue;
            }
            let full = a == t[j] && b == t[j + 1];
            if full && npos == 4 {
                continue;
            }
            if !full {
                let [px, py, pz] = &mut part_xyz;
                interval_nodes::<4>(
                    (a, b),
                    Stencil::of(&t, &p, j, &invs[j]),
                    (&gx, &gw),
                    IntervalOut {
                        t: &mut part_t,
                        w: &mut part_w,
                        xyz: [px, py, pz],
                    },
                );
            }
            for g in 0..ng {
                let (x, w, pp, ff): (f64, f64, [f64; 3], &[f64]) = if full {
                    let k = j * ng + g;
                    (
                        node_t[k],
                        node_w[k],
                        node_p[k],
                        &node_f[k * npos..(k + 1) * npos],
                    )
                } else {
                    let pp = [part_xyz[0][g], part_xyz[1][g], part_xyz[2][g]];
                    lib.eval_pos(pp, &mut feat);
                    (part_t[g], part_w[g], pp, &feat)
                };
                let (f0, f1, f2) = phi_r(x, c, rh, q);
                let (w0, w1, w2) = (w * f0, w * f1, w * f2);
                for (o, &f) in row[..npos].iter_mut().zip(ff) {
                    *o += w0 * f;
                }
                for a in 0..3 {
                    row[npos + a] -= w1 * pp[a];
                    rb[a] += w2 * pp[a];
                    rm[a] += (w2 * pp[a]).abs();
                }
            }
        }
        if npos == 4 {
            for a in 0..4 {
                row[a] += acc0[a];
            }
            for a in 0..3 {
                row[npos + a] += accv[a];
            }
        }
        for j in 0..nc {
            gm[(r, j)] = row[j];
        }
        for a in 0..3 {
            bm[(r, a)] = rb[a];
            bmm[(r, a)] = rm[a];
        }
    }
    // per row, the noise gain ‖β_k‖ ≈ sqrt(Σ_i (Δ_i φ_k''(t_i))²) over the samples in its support
    // (Δ_i the sample's trapezoid weight)
    sc.trap.clear();
    sc.trap
        .extend((0..n).map(|i| 0.5 * (t[(i + 1).min(n - 1)] - t[i.saturating_sub(1)])));
    let trap: &[f64] = &sc.trap;
    let bnoise: Vec<f64> = centers
        .iter()
        .zip(&spans)
        .map(|(&c, &(lo, hi))| noise_gain(&t[lo..hi], &trap[lo..hi], c, rh, q).sqrt())
        .collect();
    let noise = noise_level_in(t, p, &mut sc.dev);
    Ok(LinearSystem {
        products: Default::default(),
        bnoise,
        noise,
        g: gm,
        b: bm,
        bmag: bmm,
        centers,
        half_width: h,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::config::Coupling;

    #[test]
    fn gauss_legendre_integrates_polynomials() {
        let (x, w) = gauss_legendre(6);
        let i: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(10)).sum();
        assert!((i - 2.0 / 11.0).abs() < 1e-14, "{i}");
        assert!((w.iter().sum::<f64>() - 2.0).abs() < 1e-14);
    }

    #[test]
    fn ballistic_weak_system_is_exact_on_random_stamps() {
        // p(t) = p0 + v0 t + g t^2 / 2 on irregular stamps: every row satisfies b = g * ∫φ exactly.
        let mut t = 0.0;
        let mut s = Vec::new();
        let mut k = 1u64;
        for _ in 0..60 {
            k = k
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            t += 0.01 + 0.05 * ((k >> 33) as f64 / (1u64 << 31) as f64);
            s.push(Sample::new(
                t,
                [1.0 + 3.0 * t, 2.0 + 5.0 * t - 4.905 * t * t, 7.0 * t * t],
            ));
        }
        let lib = Library::new(Coupling::Axis, 1);
        let ws = WeakSettings {
            exponent: 4,
            support_frac: 0.3,
            support_min_steps: 4.0,
            max_test_functions: 64,
            min_test_functions: 4,
        };
        let sys = build(&s, s[59].p, &lib, &ws).unwrap();
        assert!(sys.rows() >= 20);
        for r in 0..sys.rows() {
            let int_phi = sys.g[(r, 0)];
            assert!(
                (sys.b[(r, 0)] - 0.0).abs()
                    < 1e-12 * int_phi.abs().max(1.0) / (sys.half_width * sys.half_width)
            );
            let rel_y = (sys.b[(r, 1)] + 9.81 * int_phi).abs() / (9.81 * int_phi);
            let rel_z = (sys.b[(r, 2)] - 14.0 * int_phi).abs() / (14.0 * int_phi);
            assert!(
                rel_y < 1e-10 && rel_z < 1e-10,
                "row {r}: {rel_y:e} {rel_z:e}"
            );
        }
    }

    #[test]
    fn lane_interpolated_nodes_equal_the_scalar_interpolation_bit_for_bit() {
        // irregular stamps; 2..14 Gauss nodes per interval (q = 0..12: one or two lane chunks)
        let n: usize = 37;
        let t: Vec<f64> = (0..n)
            .map(|i| -1.0 + i as f64 / 20.0 + 7e-3 * (3.0 * i as f64).sin())
            .collect();
        let p: Vec<[f64; 3]> = t
            .iter()
            .map(|&x| [x.sin(), 2.0 * x * x - 1.0, (0.5 * x).exp()])
            .collect();
        let invs: Vec<[f64; 4]> = (0..n - 1)
            .map(|j| lagrange_inv_den(&t, stencil_lo(j, n), stencil_lo(j, n) + 4))
            .collect();
        for ng in [2, 5, 8, 9, 14] {
            let (gx, gw) = gauss_legendre(ng);
            let len = (n - 1) * ng;
            let run = |lanes: usize| {
                let (mut nt, mut nw) = (vec![0.0; len], vec![0.0; len]);
                let mut xyz = [vec![0.0; len], vec![0.0; len], vec![0.0; len]];
                let inp = NodeInputs {
                    t: &t,
                    p: &p,
                    invs: &invs,
                    gx: &gx,
                    gw: &gw,
                };
                let out = NodeOutputs {
                    t: &mut nt,
                    w: &mut nw,
                    xyz: {
                        let [x, y, z] = &mut xyz;
                        [&mut x[..], &mut y[..], &mut z[..]]
                    },
                };
                match lanes {
                    0 => fill_nodes(inp, out),
                    4 => fill_nodes_lanes::<4>(inp, out),
                    _ => fill_nodes_lanes::<8>(inp, out),
                }
                (nt, nw, xyz)
            };
            for lanes in [0, 4, 8] {
                let (nt, nw, xyz) = run(lanes);
                for j in 0..n - 1 {
                    let (a, b) = (t[j], t[j + 1]);
                    let lo = stencil_lo(j, n);
                    for g in 0..ng {
                        let k = j * ng + g;
                        let x = 0.5 * (a + b) + 0.5 * (b - a) * gx[g];
                        let want = interp_pre(&t, &p, lo, lo + 4, &invs[j], x);
                        assert_eq!(
                            nt[k].to_bits(),
                            x.to_bits(),
                            "ng {ng} lanes {lanes} node {k}"
                        );
                        assert_eq!(nw[k].to_bits(), (0.5 * (b - a) * gw[g]).to_bits());
                        for a in 0..3 {
                            assert_eq!(xyz[a][k].to_bits(), want[a].to_bits(), "ng {ng} axis {a}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn simd_weak_sums_match_the_portable_sums() {
        // 203 nodes (not a multiple of any lane count), a support covering part of them
        let n = 203;
        let t: Vec<f64> = (0..n)
            .map(|i| -1.0 + i as f64 / 100.0 + 1e-3 * (i as f64).sin())
            .collect();
        let w: Vec<f64> = (0..n).map(|i| 0.01 + 1e-3 * (i as f64).cos()).collect();
        let p: [Vec<f64>; 3] = std::array::from_fn(|a| {
            t.iter()
                .map(|&x| (a as f64 + 1.0) * x.sin() + 0.1 * x)
                .collect()
        });
        let nodes = Nodes {
            t: &t,
            w: &w,
            p: [&p[0], &p[1], &p[2]],
        };
        let (c, r) = (-0.1, 1.0 / 0.6);
        for q in [3, 4, 6] {
            let want = fast_sums_portable::<LANES>(nodes, c, r, q);
            // the dispatched path of this CPU, and the 8-lane body of the AVX-512 path on any CPU
            for got in [
                fast_sums(nodes, c, r, q),
                fast_sums_portable::<8>(nodes, c, r, q),
            ] {
                for k in 0..13 {
                    // scale: the sum of magnitudes of the same quantity (the |·| sums for φ'')
                    let scale = if (7..10).contains(&k) {
                        want[k + 3]
                    } else {
                        want[k].abs()
                    };
                    let tol = 1e-13 * (scale + 1e-300);
                    assert!(
                        (got[k] - want[k]).abs() <= tol,
                        "q {q} sum {k}: {} vs {}",
                        got[k],
                        want[k]
                    );
                }
            }
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // the AVX2 path runs the portable path's operations: the same bits
                // SAFETY: the CPU supports AVX2 (checked just above).
                assert_eq!(unsafe { fast_sums_avx2(nodes, c, r, q) }, want);
            }
        }
    }

    #[test]
    fn short_and_sparse_windows_do_not_hang() {
        let lib = Library::new(Coupling::Axis, 1);
        let ws = WeakSettings {
            exponent: 4,
            support_frac: 0.3,
            support_min_steps: 4.0,
            max_test_functions: 64,
            min_test_functions: 4,
        };
        let s: Vec<Sample> = (0..5)
            .map(|i| Sample::new(i as f64 * 0.1, [i as f64, 0.0, 0.0]))
            .collect();
        // 5 samples: supports of >= 4 steps cannot fit 4 centres
        assert!(build(&s, s[4].p, &lib, &ws).is_err());
        let s: Vec<Sample> = (0..15)
            .map(|i| Sample::new(i as f64 * 0.101, [i as f64, 0.0, 0.0]))
            .collect();
        let sys = build(&s, s[14].p, &lib, &ws).unwrap();
        assert!(sys.rows() >= 4);
    }
}

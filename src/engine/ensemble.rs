//! Bragging (bootstrap aggregating with the median): resample the rows of the weak system with
//! replacement, fit each resample with the selected (τ, ν) of each equation, and take the element-wise median of
//! the coefficients. Every member is kept: each is simulated for the forecast spread.
//!
//! The draws come from a ChaCha8 generator seeded with `seed`, so a given seed and window always
//! give the same ensemble. With one member no resampling happens: the single fit uses every row.

use super::config::Optimizer;
use super::library::Library;
use super::regress::fit_model;
use super::weak::LinearSystem;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The ensemble of one window.
#[derive(Clone, Debug)]
pub struct Ensemble {
    /// Element-wise median of the members' coefficients (3 × n_cols).
    pub median: DMatrix<f64>,
    /// Every member's coefficients.
    pub members: Vec<DMatrix<f64>>,
}

/// Settings of one ensemble fit.
#[derive(Clone, Copy, Debug)]
pub struct EnsembleSettings {
    /// Number of members (1 = a single fit on all rows).
    pub members: usize,
    /// Seed of the bootstrap.
    pub seed: u64,
    /// Regression.
    pub optimizer: Optimizer,
    /// Threshold per equation (x, y, z).
    pub tau: [f64; 3],
    /// Relaxation per equation.
    pub nu: [f64; 3],
    /// Per equation, a fixed support `[1, x, ẋ]` (axis library) fitted by least squares instead
    /// of the thresholded regression.
    pub support: [Option<[bool; 3]>; 3],
    /// Iteration cap.
    pub max_iter: usize,
    /// Equations fitted as zero (the noise gate of `weak.rs`).
    pub zero: [bool; 3],
}

impl EnsembleSettings {
    /// The settings the forecaster uses after a selection: `members` bootstrap members, the
    /// selected (τ, ν) and supports of each equation, and the noise gate of `sys`.
    pub fn from_selection(
        sel: &super::select::Selection,
        sys: &LinearSystem,
        cfg: &super::config::EngineConfig,
        members: usize,
    ) -> Self {
        Self {
            members,
            seed: cfg.seed,
            optimizer: cfg.optimizer,
            tau: sel.tau_axes,
            nu: sel.nu_axes,
            support: sel.support_axes,
            max_iter: cfg.max_iter,
            zero: super::select::gate(sys, cfg),
        }
    }
}

/// Element-wise median of matrices of equal shape (mean of the middle two for even counts).
pub fn median(ms: &[DMatrix<f64>]) -> DMatrix<f64> {
    let (r, c) = ms[0].shape();
    let mut buf = vec![0.0; ms.len()];
    DMatrix::from_fn(r, c, |i, j| {
        for (b, m) in buf.iter_mut().zip(ms) {
            *b = m[(i, j)];
        }
        buf.sort_by(|a, b| a.total_cmp(b));
        let n = buf.len();
        if n % 2 == 1 {
            buf[n / 2]
        } else {
            0.5 * (buf[n / 2 - 1] + buf[n / 2])
        }
    })
}

/// Fits the ensemble.
pub fn fit(sys: &LinearSystem, lib: &Library, s: &EnsembleSettings) -> Ensemble {
    let k = sys.rows();
    if s.members <= 1 {
        let m = fit_model(
            &sys.gram_range(0, k),
            lib,
            s.optimizer,
            s.tau,
            s.nu,
            s.max_iter,
            s.zero,
            s.support,
        );
        return Ensemble {
            median: m.clone(),
            members: vec![m],
        };
    }
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let mut counts = vec![0u32; k];
    let members: Vec<DMatrix<f64>> = (0..s.members)
        .map(|_| {
            counts.iter_mut().for_each(|c| *c = 0);
            for _ in 0..k {
                counts[rng.gen_range(0..k)] += 1;
            }
            fit_model(
                &sys.gram_weighted(&counts),
                lib,
                s.optimizer,
                s.tau,
                s.nu,
                s.max_iter,
                s.zero,
                s.support,
            )
        })
        .collect();
    Ensemble {
        median: median(&members),
        members,
    }
}

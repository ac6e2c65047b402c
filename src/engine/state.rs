//! The estimated state at a forecast's start (the newest accepted sample's time) — position,
//! velocity and their joint 6×6 covariance — and the floors that keep every covariance a forecast
//! carries finite and never zero.
//!
//! # The least-squares line ([`line_state`]; weak SINDy and `hold`)
//! Per axis `p(t) = a + b t` fitted to the samples (local times, the newest sample at 0): the state
//! is `(a, b)` and its covariance is the parameter covariance `σ² (XᵀX)⁻¹`, `X = [1, t]`:
//! `Var a = σ² (1/n + t̄²/S)`, `Cov(a, b) = −σ² t̄/S`, `Var b = σ²/S`, `S = Σ (t − t̄)²`, the same on
//! every axis (no cross-axis terms). `σ²` is the largest of
//! - the measurement variance estimated from the samples' interpolation residuals
//!   ([`super::meas_noise::batch_variance`], robust: MAD),
//! - the fit's residual variance `RSS / (3 (n − 2))` pooled over the axes (this includes what a
//!   straight line does not explain, e.g. a turn, so the covariance widens when the motion bends),
//! - [`SD_FLOOR_M`]²;
//!
//! and [`PRIOR_SD_M`]² when neither estimate exists (two samples).
//!
//! # Without a fit ([`StateEstimate::prior`])
//! One sample (or none: the origin): that position with variance [`PRIOR_SD_M`]², velocity 0
//! with variance [`PRIOR_SPEED_SD_MPS`]² (the Kalman baselines' initial speed uncertainty).
//!
//! # Floors ([`StateEstimate::floored`], [`floor_cov3`])
//! A non-finite state becomes the prior at its position (the origin if that is not finite); the
//! diagonal is raised to [`SD_FLOOR_M`]² (m², m²/s²). A per-step 3×3 covariance that is not finite
//! becomes isotropic [`MIN_STEP_VAR_M2`]; its diagonal is raised to that floor.

use super::meas_noise::{self, SD_FLOOR_M as NOISE_FLOOR_M};
use super::motion::PolyState;
use super::Sample;
use serde::{Deserialize, Serialize};

/// Smallest standard deviation of a state component, m (position) and m/s (velocity).
pub const SD_FLOOR_M: f64 = NOISE_FLOOR_M;
/// Position standard deviation when nothing estimates it (one or two samples), m.
pub const PRIOR_SD_M: f64 = 0.05;
/// Velocity standard deviation when nothing estimates it (one sample), m/s.
pub const PRIOR_SPEED_SD_MPS: f64 = 10.0;
/// χ² quantile of 3 degrees of freedom at 90 %.
pub(crate) const CHI2_3_90: f64 = 6.251_388_6;
/// Smallest 90 % radius of a forecast step, m.
pub const MIN_BAND90_M: f64 = 1e-3;
/// Smallest variance on the diagonal of a per-step covariance, m²: the isotropic covariance whose
/// 90 % ellipsoid is a sphere of [`MIN_BAND90_M`].
pub const MIN_STEP_VAR_M2: f64 = MIN_BAND90_M * MIN_BAND90_M / CHI2_3_90;

/// The estimated state at a forecast's start time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StateEstimate {
    /// Position, m.
    pub p: [f64; 3],
    /// Velocity, m/s.
    pub v: [f64; 3],
    /// Covariance over `(x, y, z, vx, vy, vz)`, row-major: m², m²/s, m²/s².
    pub cov: [[f64; 6]; 6],
}

impl StateEstimate {
    /// The state of one sample at `p` (see the module doc): variance [`PRIOR_SD_M`]² on the
    /// position, velocity 0 with variance [`PRIOR_SPEED_SD_MPS`]².
    pub fn prior(p: [f64; 3]) -> Self {
        Self::per_axis(
            p,
            [0.0; 3],
            [
                [PRIOR_SD_M * PRIOR_SD_M, 0.0],
                [0.0, PRIOR_SPEED_SD_MPS * PRIOR_SPEED_SD_MPS],
            ],
        )
    }

    /// A state whose `(p, v)` covariance on every axis is the 2×2 `block` (no cross-axis terms).
    pub fn per_axis(p: [f64; 3], v: [f64; 3], block: [[f64; 2]; 2]) -> Self {
        let mut cov = [[0.0; 6]; 6];
        for a in 0..3 {
            for i in 0..2 {
                for j in 0..2 {
                    cov[a + 3 * i][a + 3 * j] = block[i][j];
                }
            }
        }
        Self { p, v, cov }
    }

    /// The same state with the position shifted by `d` (m).
    pub fn shifted(mut self, d: [f64; 3]) -> Self {
        for a in 0..3 {
            self.p[a] += d[a];
        }
        self
    }

    /// True when every number is finite.
    pub fn is_finite(&self) -> bool {
        self.p.iter().chain(&self.v).all(|x| x.is_finite())
            && self.cov.iter().flatten().all(|x| x.is_finite())
    }

    /// The state made finite and never zero (see the module doc).
    pub fn floored(self) -> Self {
        let mut s = if self.is_finite() {
            self
        } else if self.p.iter().all(|x| x.is_finite()) {
            Self::prior(self.p)
        } else {
            Self::prior([0.0; 3])
        };
        let min = SD_FLOOR_M * SD_FLOOR_M;
        for i in 0..6 {
            if !(s.cov[i][i] >= min) {
                s.cov[i][i] = min;
            }
        }
        s
    }
}

/// The state of a least-squares line `st` (a degree-1 [`PolyState`] at local time 0) fitted to
/// `samples` at local times `t` (s, the newest at 0), with its parameter covariance (see the
/// module doc); `None` with fewer than two distinct times.
pub fn line_state(st: &PolyState, t: &[f64], samples: &[Sample]) -> Option<StateEstimate> {
    let n = t.len();
    if n < 2 || st.degree < 1 {
        return None;
    }
    let nf = n as f64;
    let tm = t.iter().sum::<f64>() / nf;
    let s: f64 = t.iter().map(|x| (x - tm).powi(2)).sum();
    if !(s > 0.0 && s.is_finite()) {
        return None;
    }
    let resid = (n > 2).then(|| st.rms * st.rms);
    let meas = meas_noise::batch_variance(samples);
    let var = match (meas, resid) {
        (None, None) => PRIOR_SD_M * PRIOR_SD_M,
        (a, b) => a.unwrap_or(0.0).max(b.unwrap_or(0.0)),
    }
    .max(SD_FLOOR_M * SD_FLOOR_M);
    let block = [
        [var * (1.0 / nf + tm * tm / s), -var * tm / s],
        [-var * tm / s, var / s],
    ];
    Some(StateEstimate::per_axis(st.p, st.v, block).floored())
}

/// Makes a per-step 3×3 covariance finite and never zero (see the module doc).
pub fn floor_cov3(c: &mut [[f64; 3]; 3]) {
    if !c.iter().flatten().all(|x| x.is_finite()) {
        *c = [[0.0; 3]; 3];
    }
    for (i, row) in c.iter_mut().enumerate() {
        if !(row[i] >= MIN_STEP_VAR_M2) {
            row[i] = MIN_STEP_VAR_M2;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::motion::poly_fit;

    /// Samples of `p(t) = p0 + v t` (plus `noise(k)` on x) at `n` irregular times ending at 0.
    fn line(n: usize, noise: impl Fn(usize) -> f64) -> (Vec<f64>, Vec<Sample>) {
        let jitter = |k: usize| {
            if k + 1 < n {
                0.003 * ((k * 7) % 3) as f64
            } else {
                0.0
            }
        };
        let t: Vec<f64> = (0..n)
            .map(|k| -((n - 1 - k) as f64) * 0.02 - jitter(k))
            .collect();
        let s = t
            .iter()
            .enumerate()
            .map(|(k, &x)| Sample::new(x, [1.0 + 2.0 * x + noise(k), -3.0 + 0.5 * x, 4.0]))
            .collect();
        (t, s)
    }

    fn fit(t: &[f64], s: &[Sample]) -> StateEstimate {
        let p: Vec<[f64; 3]> = s.iter().map(|x| x.p).collect();
        let st = poly_fit(t, &p, &vec![1.0; t.len()], 1).unwrap();
        line_state(&st, t, s).unwrap()
    }

    #[test]
    fn a_noise_free_line_gives_its_exact_state_and_a_floored_covariance() {
        let (t, s) = line(25, |_| 0.0);
        let st = fit(&t, &s);
        assert!(
            (st.v[0] - 2.0).abs() < 1e-9 && (st.v[1] - 0.5).abs() < 1e-9,
            "{:?}",
            st.v
        );
        assert!(st.v[2].abs() < 1e-9);
        assert!((st.p[0] - 1.0).abs() < 1e-9 && (st.p[1] + 3.0).abs() < 1e-9);
        // never zero: the noise floor sets the scale
        for i in 0..6 {
            assert!(st.cov[i][i] > 0.0, "{i}: {:?}", st.cov);
        }
        assert!(st.cov[0][0] < 1e-6, "{}", st.cov[0][0]);
    }

    #[test]
    fn the_covariance_shrinks_with_more_samples() {
        let noise = |k: usize| {
            0.01 * if (k * 2_654_435_761) % 7 < 3 {
                1.0
            } else {
                -1.0
            }
        };
        let vars: Vec<(f64, f64)> = [10, 40, 160]
            .iter()
            .map(|&n| {
                let (t, s) = line(n, noise);
                let st = fit(&t, &s);
                assert!((st.v[0] - 2.0).abs() < 1.0, "{n}: {:?}", st.v);
                (st.cov[0][0], st.cov[3][3])
            })
            .collect();
        assert!(
            vars.windows(2).all(|w| w[1].0 < w[0].0 && w[1].1 < w[0].1),
            "{vars:?}"
        );
    }

    #[test]
    fn priors_and_floors_are_finite_and_never_zero() {
        let p = StateEstimate::prior([1.0, 2.0, 3.0]);
        assert_eq!(p.cov[0][0], PRIOR_SD_M * PRIOR_SD_M);
        assert_eq!(p.cov[4][4], PRIOR_SPEED_SD_MPS * PRIOR_SPEED_SD_MPS);
        let mut bad = p;
        bad.cov[1][2] = f64::NAN;
        assert_eq!(bad.floored(), p);
        let mut zero = p;
        zero.cov = [[0.0; 6]; 6];
        assert!((0..6).all(|i| zero.floored().cov[i][i] == SD_FLOOR_M * SD_FLOOR_M));
        let mut nowhere = p;
        nowhere.p[0] = f64::INFINITY;
        assert_eq!(nowhere.floored().p, [0.0; 3]);
        let mut c = [[0.0; 3]; 3];
        floor_cov3(&mut c);
        assert!((0..3).all(|i| c[i][i] == MIN_STEP_VAR_M2));
        let mut c = [[f64::NAN; 3]; 3];
        floor_cov3(&mut c);
        assert!(c.iter().flatten().all(|x| x.is_finite()) && c[2][2] == MIN_STEP_VAR_M2);
        // two samples: no residual, no noise estimate: the prior's scale
        let (t, s) = line(2, |_| 0.0);
        let st = fit(&t, &s);
        assert!(
            st.cov[0][0] >= 0.5 * PRIOR_SD_M * PRIOR_SD_M,
            "{:?}",
            st.cov
        );
    }
}

//! [`EngineConfig`]: every tunable of the engine, with the thesis' defaults and a `validate()`
//! that names the offending key.
//!
//! Keys are flat snake_case with units in their names, because the ROS 2 node loads the same
//! struct from node parameters of the same names (and `eval --config FILE` from YAML/JSON).
//! Unknown keys are rejected by serde (`deny_unknown_fields`); missing keys take their default.

use serde::{Deserialize, Serialize};

/// Sparse regression used for the selection grid and the ensemble members.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Optimizer {
    /// SR3 with the L0 penalty (hard threshold at τ on normalised coefficients).
    Sr3L0,
    /// SR3 with the L1 penalty (soft threshold by τ on normalised coefficients).
    Sr3L1,
    /// Sequentially thresholded least squares (threshold τ; ν unused).
    Stlsq,
}

/// Which library columns each acceleration equation may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// Equation of axis i uses 1, its own position powers and its own velocity (3 columns at degree 1).
    Axis,
    /// Every equation uses every column (1, x, y, z, vx, vy, vz and the position monomials).
    Full,
}

/// How a (τ, ν) grid point is scored (see `select.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SelectionScore {
    /// Forecast the held-out end of the window with the model fitted before it (axis-decoupled
    /// affine libraries; others fall back to `weak_residual`).
    Simulation,
    /// Residual of the held-out rows of the weak system.
    WeakResidual,
}

/// How the forecaster chooses between the identified model and its CV / CA fallbacks when all
/// three are usable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Choice {
    /// Always use the identified model when it passes the guards.
    ModelOnly,
    /// Use whichever of model / CV / CA / still had the lowest recently scored error (see
    /// `forecaster.rs`).
    BestRecent,
    /// Average the model / CV / CA (/ still) paths weighted by the inverse of their recent scores.
    Blend,
}

/// How the fitting window's length is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WindowMode {
    /// Fit a ladder of nested windows from `window_min_s` to `window_max_s` at every refit and
    /// forecast with the one whose recent forecasts best predicted the arriving samples
    /// (`ladder.rs`).
    Ladder,
    /// The thesis' Algorithm 2: one window, ×`window_grow` / ×`window_shrink` after each scored
    /// forecast (`window.rs`).
    Elastic,
}

/// Every tunable of the engine. `Default` gives the thesis' settings where the thesis has one
/// (ν grid, 11 τ values, 20 members, ×1.5 / ×0.75 window factors). The window bounds (0.5–1.5 s,
/// close to the thesis' Gazebo preset 0.5–1 s), `choice = blend` and `choice_forget = 0.95` were
/// chosen on the horizon protocol of the seed UAV / frisbee files and two real files (see the
/// engine report); the thesis protocols impose their own window bounds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EngineConfig {
    // --- history and window ---
    /// How the window length is chosen: `ladder` (by the data, at every refit) or `elastic`
    /// (thesis Algorithm 2).
    pub window_mode: WindowMode,
    /// Shortest fitting window, s (the ladder's first rung; the elastic window starts here).
    pub window_min_s: f64,
    /// Longest fitting window, s.
    pub window_max_s: f64,
    /// Ratio between consecutive rungs of the window ladder (> 1).
    pub window_ladder_ratio: f64,
    /// Short time constant of the forgetting of the ladder's per-sample scores, s; the long one
    /// is `ladder::SLOW_MEMORY` times it (`ladder.rs`).
    pub score_memory_s: f64,
    /// Window factor when the last scored forecast's RMSE fell (thesis 1.5).
    pub window_grow: f64,
    /// Window factor when the last scored forecast's RMSE rose (thesis 0.75).
    pub window_shrink: f64,
    /// A step between samples longer than this, s, restarts the history.
    pub gap_s: f64,
    /// Most samples held per obstacle (bounds memory).
    pub max_samples: usize,
    /// Lead time over which a forecast's RMSE is scored for the window and the choice, s
    /// (clamped to the forecast horizon).
    pub score_horizon_s: f64,

    // --- library ---
    /// Column coupling of the acceleration equations.
    pub coupling: Coupling,
    /// Highest degree of the position monomials (1 = affine model, integrated exactly).
    pub poly_degree: usize,

    // --- weak form ---
    /// Exponent q of the test functions φ(t) = (1 − ((t − c)/h)²)^q (≥ 3: φ'' continuous).
    pub test_fn_exponent: u32,
    /// Test-function support 2h as a fraction of the window length.
    pub support_frac: f64,
    /// Smallest support 2h in median sample steps (short or sparse windows).
    pub support_min_steps: f64,
    /// Most test functions per window (evenly thinned from one per sample).
    pub test_functions_max: usize,
    /// Fewest samples in a window before the weak fit is tried; the forecaster also widens a
    /// shorter elastic window to this many samples. 12 is the fewest uniform samples for which the
    /// default support rule (`support_frac` 0.45, `support_min_steps` 4) admits the 6 test functions
    /// a weak fit needs: with 8–11 samples the weak system cannot be built.
    pub min_samples: usize,

    // --- regression and selection ---
    /// Sparse regression.
    pub optimizer: Optimizer,
    /// SR3 relaxation values ν tried by the AICc grid.
    pub nu_grid: Vec<f64>,
    /// Smallest threshold τ of the grid (normalised-coefficient units).
    pub tau_min: f64,
    /// Largest threshold τ of the grid.
    pub tau_max: f64,
    /// Number of τ values, linearly spaced in [tau_min, tau_max].
    pub tau_grid_len: usize,
    /// Fraction of the window (the latest part) held out to score AICc.
    pub holdout_frac: f64,
    /// How AICc's residual is measured on the held-out part.
    pub selection_score: SelectionScore,
    /// With `selection_score: simulation`, fit each grid point on the whole window's weak system
    /// (the very fit that is forecast) instead of only the test functions that end before the
    /// split; the held-out samples still score it, from a state fitted to the samples before the
    /// split. The pre-split fit's threshold path can differ from the whole window's, so a (τ, ν)
    /// chosen on it can land on another support (on noisy ballistic arcs: no gravity).
    pub selection_fit_window: bool,
    /// Choose (τ, ν) per equation (x, y, z), each by the AICc of its own held-out forecast,
    /// instead of one pair for all three (only with `selection_score: simulation`). An obstacle's
    /// axes carry different physics (gravity on z, a turn in x–y): one threshold cannot suit all.
    pub selection_per_axis: bool,
    /// With per-axis selection, also offer AICc every support of `[1, x, ẋ]` (least squares;
    /// `x` brings its constant), besides the grid's thresholded fits: the threshold path can miss
    /// the true support when columns are nearly collinear (`select.rs`).
    pub enumerate_supports: bool,
    /// Noise gate: an acceleration equation whose weak right-hand side carries at most this many
    /// times the energy the estimated position noise alone would give is fitted as zero (0 = off).
    pub signal_gate: f64,
    /// Most SR3 / STLSQ iterations.
    pub max_iter: usize,

    // --- ensemble ---
    /// Bootstrap members (1 = no ensemble, a single fit on all rows).
    pub ensemble_members: usize,
    /// Seed of the bootstrap draws.
    pub seed: u64,

    // --- initial state and forecast guards ---
    /// Time constant of the exponential weights of the initial-state fit, s.
    pub ic_weight_tau_s: f64,
    /// Refine the active coefficients of the median model by matching its trajectory to the
    /// window's samples (output error; `integrate.rs`).
    pub refine: bool,
    /// Time constant of the exponential weights `exp((t − t_N)/τ)` of the refinement, s; 0 weighs
    /// every sample of the window alike.
    pub refine_weight_tau_s: f64,
    /// Largest admitted growth rate (real part of an eigenvalue) of the identified linear model, 1/s.
    pub max_growth_rate_per_s: f64,
    /// Largest admitted speed along a forecast, m/s.
    pub max_speed_mps: f64,
    /// Largest admitted acceleration along a forecast, m/s².
    pub max_accel_mps2: f64,
    /// Outlier gate of a window's samples (`outliers.rs`): a sample deviating from the line
    /// through its neighbours by more than this many times the window's robust noise scale, and by
    /// more than `max_accel_mps2` allows, is left out of the window's fits (0 = off).
    pub outlier_gate: f64,

    // --- fallbacks and choice ---
    /// Span of recent samples fitted by the CV / CA fallbacks, s.
    pub fallback_fit_s: f64,
    /// How the output path is chosen among model / CV / CA (/ still, `choice_still`).
    pub choice: Choice,
    /// Forgetting factor of the recent-error scores used by `choice` (0..1, per scored forecast).
    pub choice_forget: f64,
    /// Scored forecast errors kept per lead step for the calibrated bands.
    pub band_history: usize,
    /// Step of the adaptive band scale (adaptive conformal): after each scored point the 90 %
    /// band scale is multiplied by `exp(band_adapt · (miss − 0.1))` (0 = off).
    pub band_adapt: f64,
    /// Calibrate the bands on errors normalised by each forecast's difficulty (the spread of
    /// the model, CV and CA paths plus the noise; `forecaster.rs`) instead of on raw errors.
    pub band_normalized: bool,
    /// Before any forecast has been scored, let `choice` use each candidate's hindcast error
    /// on the window's held-out tail (`select.rs`) instead of trusting the model blindly.
    pub hindcast_prior: bool,
    /// Offer `choice` a fourth candidate besides model, CV and CA: *still*, the CV fit's
    /// position at the newest sample, held (status `fallback_hold`). Hovering and waiting
    /// obstacles are best forecast by not moving, which a CV or CA fit of noisy samples cannot do.
    pub choice_still: bool,
    /// Before the first forecast has been scored over its whole `score_horizon_s`, let `choice`
    /// use the errors of the pending forecasts whose truth already reaches this lead, s (0 = off;
    /// `window.rs`): the hindcast prior's lead is only the window's held-out tail.
    pub partial_score_min_s: f64,
    /// Gravity along the frame's −z axis, m/s² (z up, as in REP 103 world frames): the CA
    /// candidate of a span whose samples are consistent with free fall is fitted with this
    /// acceleration fixed (`motion::free_fall`); 0 = off (frames whose z is not up).
    pub gravity_mps2: f64,
}

impl Default for EngineConfig {
    fn default() -> Self {
        Self {
            window_mode: WindowMode::Ladder,
            window_min_s: 0.5,
            window_max_s: 8.0,
            window_ladder_ratio: 1.5,
            score_memory_s: 0.5,
            window_grow: 1.5,
            window_shrink: 0.75,
            gap_s: 1.0,
            max_samples: 4096,
            score_horizon_s: 1.0,
            coupling: Coupling::Axis,
            poly_degree: 1,
            test_fn_exponent: 3,
            support_frac: 0.45,
            support_min_steps: 4.0,
            test_functions_max: 32,
            min_samples: 12,
            optimizer: Optimizer::Sr3L0,
            nu_grid: vec![1.0 / 30.0, 0.1, 1.0 / 3.0, 1.0, 10.0 / 3.0],
            tau_min: 0.0,
            tau_max: 0.2,
            tau_grid_len: 11,
            holdout_frac: 0.25,
            selection_score: SelectionScore::Simulation,
            selection_fit_window: true,
            selection_per_axis: true,
            enumerate_supports: false,
            signal_gate: 2.0,
            max_iter: 100,
            ensemble_members: 20,
            seed: 0,
            ic_weight_tau_s: 1.2,
            refine: true,
            refine_weight_tau_s: 0.0,
            max_growth_rate_per_s: 1.0,
            max_speed_mps: 100.0,
            max_accel_mps2: 50.0,
            outlier_gate: 6.0,
            fallback_fit_s: 0.325,
            choice: Choice::Blend,
            choice_forget: 0.95,
            band_history: 60,
            band_adapt: 0.02,
            band_normalized: true,
            hindcast_prior: true,
            choice_still: true,
            partial_score_min_s: 0.2,
            gravity_mps2: 9.81,
        }
    }
}

/// A configuration value out of range; the message names the key.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A key's value is invalid.
    #[error("engine config: `{key}` = {value}: {why}")]
    Invalid {
        /// The snake_case key.
        key: &'static str,
        /// The offending value, printed.
        value: String,
        /// What is required.
        why: &'static str,
    },
}

fn bad(key: &'static str, value: impl std::fmt::Display, why: &'static str) -> ConfigError {
    ConfigError::Invalid {
        key,
        value: value.to_string(),
        why,
    }
}

/// `v` must be finite and ≥ 0; `why` says so (and what 0 means, where it means something).
fn non_neg(key: &'static str, v: f64, why: &'static str) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(bad(key, v, why))
    }
}

fn pos(key: &'static str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(key, v, "must be finite and > 0"))
    }
}

impl EngineConfig {
    /// Checks every key; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        pos("window_min_s", self.window_min_s)?;
        pos("window_max_s", self.window_max_s)?;
        if self.window_max_s < self.window_min_s {
            return Err(bad(
                "window_max_s",
                self.window_max_s,
                "must be >= window_min_s",
            ));
        }
        if !(self.window_ladder_ratio.is_finite() && self.window_ladder_ratio > 1.0) {
            return Err(bad(
                "window_ladder_ratio",
                self.window_ladder_ratio,
                "must be finite and > 1",
            ));
        }
        pos("score_memory_s", self.score_memory_s)?;
        if !(self.window_grow.is_finite() && self.window_grow >= 1.0) {
            return Err(bad(
                "window_grow",
                self.window_grow,
                "must be finite and >= 1",
            ));
        }
        if !(self.window_shrink > 0.0 && self.window_shrink <= 1.0) {
            return Err(bad(
                "window_shrink",
                self.window_shrink,
                "must be in (0, 1]",
            ));
        }
        pos("gap_s", self.gap_s)?;
        for (key, v, max) in [
            ("gap_s", self.gap_s, 3600.0),
            ("window_max_s", self.window_max_s, 3600.0),
            ("score_horizon_s", self.score_horizon_s, 600.0),
        ] {
            if v > max {
                return Err(bad(
                    key,
                    v,
                    "beyond its bound (gap_s, window_max_s <= 3600 s; score_horizon_s <= 600 s)",
                ));
            }
        }
        if self.max_samples < 2 {
            return Err(bad("max_samples", self.max_samples, "must be >= 2"));
        }
        pos("score_horizon_s", self.score_horizon_s)?;
        if !(1..=3).contains(&self.poly_degree) {
            return Err(bad("poly_degree", self.poly_degree, "must be 1, 2 or 3"));
        }
        if !(3..=12).contains(&self.test_fn_exponent) {
            return Err(bad(
                "test_fn_exponent",
                self.test_fn_exponent,
                "must be in 3..=12",
            ));
        }
        if !(self.support_frac > 0.0 && self.support_frac < 1.0) {
            return Err(bad("support_frac", self.support_frac, "must be in (0, 1)"));
        }
        if !(self.support_min_steps.is_finite() && self.support_min_steps >= 2.0) {
            return Err(bad(
                "support_min_steps",
                self.support_min_steps,
                "must be finite and >= 2",
            ));
        }
        if self.test_functions_max < 8 {
            return Err(bad(
                "test_functions_max",
                self.test_functions_max,
                "must be >= 8",
            ));
        }
        if self.min_samples < 5 {
            return Err(bad("min_samples", self.min_samples, "must be >= 5"));
        }
        if self.nu_grid.is_empty() {
            return Err(bad("nu_grid", "[]", "must hold at least one value"));
        }
        for &nu in &self.nu_grid {
            pos("nu_grid", nu)?;
        }
        non_neg("tau_min", self.tau_min, "must be finite and >= 0")?;
        if !(self.tau_max.is_finite() && self.tau_max >= self.tau_min) {
            return Err(bad(
                "tau_max",
                self.tau_max,
                "must be finite and >= tau_min",
            ));
        }
        if self.tau_grid_len == 0 || self.tau_grid_len > 1000 {
            return Err(bad(
                "tau_grid_len",
                self.tau_grid_len,
                "must be in 1..=1000",
            ));
        }
        if !(self.holdout_frac > 0.0 && self.holdout_frac < 0.9) {
            return Err(bad(
                "holdout_frac",
                self.holdout_frac,
                "must be in (0, 0.9)",
            ));
        }
        non_neg("signal_gate", self.signal_gate, "must be finite and >= 0")?;
        if self.max_iter == 0 {
            return Err(bad("max_iter", self.max_iter, "must be >= 1"));
        }
        if self.ensemble_members == 0 || self.ensemble_members > 1000 {
            return Err(bad(
                "ensemble_members",
                self.ensemble_members,
                "must be in 1..=1000",
            ));
        }
        pos("ic_weight_tau_s", self.ic_weight_tau_s)?;
        non_neg(
            "refine_weight_tau_s",
            self.refine_weight_tau_s,
            "must be finite and >= 0 (0: uniform weights)",
        )?;
        non_neg(
            "max_growth_rate_per_s",
            self.max_growth_rate_per_s,
            "must be finite and >= 0",
        )?;
        pos("max_speed_mps", self.max_speed_mps)?;
        pos("max_accel_mps2", self.max_accel_mps2)?;
        non_neg(
            "partial_score_min_s",
            self.partial_score_min_s,
            "must be finite and >= 0 (0: off)",
        )?;
        non_neg(
            "gravity_mps2",
            self.gravity_mps2,
            "must be finite and >= 0 (0: off)",
        )?;
        non_neg(
            "outlier_gate",
            self.outlier_gate,
            "must be finite and >= 0 (0: off)",
        )?;
        pos("fallback_fit_s", self.fallback_fit_s)?;
        if !(self.choice_forget > 0.0 && self.choice_forget < 1.0) {
            return Err(bad(
                "choice_forget",
                self.choice_forget,
                "must be in (0, 1)",
            ));
        }
        if !(self.band_adapt.is_finite() && (0.0..=1.0).contains(&self.band_adapt)) {
            return Err(bad("band_adapt", self.band_adapt, "must be in [0, 1]"));
        }
        if self.band_history < 5 {
            return Err(bad("band_history", self.band_history, "must be >= 5"));
        }
        Ok(())
    }

    /// The τ grid: `tau_grid_len` values linearly spaced in `[tau_min, tau_max]`.
    pub fn tau_grid(&self) -> Vec<f64> {
        let n = self.tau_grid_len.max(1);
        if n == 1 {
            return vec![self.tau_min];
        }
        (0..n)
            .map(|i| self.tau_min + (self.tau_max - self.tau_min) * i as f64 / (n - 1) as f64)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_grid_is_55_pairs() {
        let c = EngineConfig::default();
        c.validate().unwrap();
        assert_eq!(c.tau_grid().len() * c.nu_grid.len(), 55);
        assert_eq!(c.tau_grid()[0], 0.0);
        assert!((c.tau_grid()[10] - 0.2).abs() < 1e-15);
    }

    #[test]
    fn errors_name_the_key() {
        let c = EngineConfig {
            window_max_s: 0.3,
            ..Default::default()
        };
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("window_max_s"), "{e}");
        let c = EngineConfig {
            nu_grid: vec![0.1, f64::NAN],
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("nu_grid"));
        let c = EngineConfig {
            window_shrink: 1.5,
            ..Default::default()
        };
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("window_shrink"));
    }

    #[test]
    fn serde_roundtrip_and_unknown_keys() {
        let c = EngineConfig::default();
        let s = serde_json::to_string(&c).unwrap();
        let back: EngineConfig = serde_json::from_str(&s).unwrap();
        assert_eq!(c, back);
        let partial: EngineConfig =
            serde_json::from_str(r#"{"window_min_s": 0.5, "optimizer": "stlsq"}"#).unwrap();
        assert_eq!(partial.window_min_s, 0.5);
        assert_eq!(partial.optimizer, Optimizer::Stlsq);
        assert!(serde_json::from_str::<EngineConfig>(r#"{"window_min": 0.5}"#).is_err());
    }
}

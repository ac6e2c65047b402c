//! The forecasting methods `eval` compares, by their `--method` names, and how each is built.

use super::EvalError;
use crate::engine::Predictor;

/// A forecasting method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Weak-form SINDy with the bragging ensemble and elastic window (the product).
    Wsindy,
    /// SINDy on finite-difference derivatives (same library and regression).
    Sindy,
    /// `sindy` with the ensemble.
    Esindy,
    /// Constant-velocity Kalman filter.
    CvKf,
    /// Constant-acceleration Kalman filter.
    CaKf,
    /// Interacting multiple models (CV, CA, coordinated turn).
    Imm,
    /// Hold the last position.
    Hold,
    /// Oracle: `cv-kf` with the process and measurement noise of [`grid`] best on the file.
    CvKfTuned,
    /// Oracle: `ca-kf` with the noise of [`grid`] best on the file.
    CaKfTuned,
    /// Oracle: `imm` with the noise of [`grid`] best on the file.
    ImmTuned,
}

/// One point of the oracles' noise grid: a factor on the untuned method's process-noise PSDs
/// and a fixed measurement variance (`None`: the untuned method's rule, see
/// [`crate::engine::meas_noise::MeasNoise::AtLeast`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct GridPoint {
    /// Factor on every process-noise PSD.
    pub q_scale: f64,
    /// Measurement variance, m² (`None`: the untuned method's).
    pub r: Option<f64>,
}

/// Process-noise factors of the oracle grid (log-spaced, 1 = the untuned method).
pub const Q_SCALES: [f64; 7] = [1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3];
/// Measurement variances of the oracle grid, m² (σ = 1 mm … 32 cm, √10 apart; `None` = the
/// untuned method's rule).
pub const R_GRID: [Option<f64>; 7] = [
    None,
    Some(1e-6),
    Some(1e-5),
    Some(1e-4),
    Some(1e-3),
    Some(1e-2),
    Some(1e-1),
];

/// The oracle grid: every pair of [`Q_SCALES`] × [`R_GRID`] (49 points, the untuned method's
/// point among them).
pub fn grid() -> impl Iterator<Item = GridPoint> {
    Q_SCALES
        .into_iter()
        .flat_map(|q_scale| R_GRID.into_iter().map(move |r| GridPoint { q_scale, r }))
}

impl Method {
    /// Every method, in table order.
    pub const ALL: [Method; 10] = [
        Method::Wsindy,
        Method::Sindy,
        Method::Esindy,
        Method::CvKf,
        Method::CaKf,
        Method::Imm,
        Method::Hold,
        Method::CvKfTuned,
        Method::CaKfTuned,
        Method::ImmTuned,
    ];

    /// The `--method` name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Wsindy => "wsindy",
            Method::Sindy => "sindy",
            Method::Esindy => "esindy",
            Method::CvKf => "cv-kf",
            Method::CaKf => "ca-kf",
            Method::Imm => "imm",
            Method::Hold => "hold",
            Method::CvKfTuned => "cv-kf-tuned",
            Method::CaKfTuned => "ca-kf-tuned",
            Method::ImmTuned => "imm-tuned",
        }
    }

    /// True for the classical baselines (the filters, their oracles and hold).
    pub fn is_baseline(self) -> bool {
        !matches!(self, Method::Wsindy | Method::Sindy | Method::Esindy)
    }

    /// True for the oracles, which pick their noise per file by their own score on it.
    pub fn is_oracle(self) -> bool {
        matches!(
            self,
            Method::CvKfTuned | Method::CaKfTuned | Method::ImmTuned
        )
    }
}

/// What a protocol asks of the methods it builds.
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    /// Engine settings (from `--config`, else the engine's defaults), with the protocol's window
    /// bounds applied.
    pub engine: crate::engine::config::EngineConfig,
    /// Window bounds the protocol imposes (s), `None` to keep the engine's.
    pub window_s: Option<(f64, f64)>,
    /// Gap that restarts a history, s (the engine config's, used for the baselines too).
    pub gap_s: f64,
}

/// A fresh predictor for `method` (through [`crate::engine::make_predictor`], as the node builds
/// them): the engine settings with the protocol's window bounds; the baselines take the settings'
/// gap limit and their own documented noise defaults.
/// An oracle is built by [`make_tuned`] instead (this returns [`EvalError::Method`] for it).
pub fn make(method: Method, setup: &Setup) -> Result<Box<dyn Predictor>, EvalError> {
    let mut cfg = setup.engine.clone();
    if let Some((lo, hi)) = setup.window_s {
        cfg.window_min_s = lo;
        cfg.window_max_s = hi;
    }
    crate::engine::make_predictor(method.name(), &cfg).map_err(|source| EvalError::Method {
        method: method.name().to_string(),
        source,
    })
}

/// The predictor of oracle `method` at grid point `g`: the untuned method's settings (and the
/// setup's gap limit) with its process-noise PSDs times `g.q_scale` and, when `g.r` is set, that
/// fixed measurement variance. `None` for a method that is not an oracle.
pub fn make_tuned(method: Method, setup: &Setup, g: GridPoint) -> Option<Box<dyn Predictor>> {
    use crate::engine::baselines::{CaKalman, CvKalman, KalmanConfig, MeasNoise};
    use crate::engine::imm::{Imm, ImmConfig};
    let noise = |base_r: f64| match g.r {
        Some(r) => (MeasNoise::Fixed, r),
        None => (MeasNoise::AtLeast, base_r),
    };
    let kf = |base: KalmanConfig| {
        let (noise, r) = noise(base.r);
        KalmanConfig {
            q: base.q * g.q_scale,
            noise,
            r,
            gap_s: setup.gap_s,
            ..base
        }
    };
    Some(match method {
        Method::CvKfTuned => Box::new(CvKalman::new(kf(KalmanConfig::cv()))),
        Method::CaKfTuned => Box::new(CaKalman::new(kf(KalmanConfig::ca()))),
        Method::ImmTuned => {
            let base = ImmConfig::default().with_q_scale(g.q_scale);
            let (noise, r) = noise(base.r);
            Box::new(Imm::new(ImmConfig {
                noise,
                r,
                gap_s: setup.gap_s,
                ..base
            }))
        }
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error;

    #[test]
    fn a_method_that_cannot_be_built_keeps_the_engine_error_as_its_source() {
        let setup = Setup {
            engine: crate::engine::config::EngineConfig::default(),
            window_s: Some((5.0, 1.0)),
            gap_s: 1.0,
        };
        let e = make(Method::Wsindy, &setup)
            .err()
            .expect("inverted window accepted");
        let source = e.source().expect("no source");
        assert!(source
            .downcast_ref::<crate::engine::MakePredictorError>()
            .is_some());
        assert!(e.to_string().contains(&source.to_string()), "{e}");
    }
}

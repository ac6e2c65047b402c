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
    /// Hold the last position.
    Hold,
}

impl Method {
    /// Every method, in table order.
    pub const ALL: [Method; 6] = [
        Method::Wsindy,
        Method::Sindy,
        Method::Esindy,
        Method::CvKf,
        Method::CaKf,
        Method::Hold,
    ];

    /// The `--method` name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Wsindy => "wsindy",
            Method::Sindy => "sindy",
            Method::Esindy => "esindy",
            Method::CvKf => "cv-kf",
            Method::CaKf => "ca-kf",
            Method::Hold => "hold",
        }
    }

    /// True for the three baselines.
    pub fn is_baseline(self) -> bool {
        matches!(self, Method::CvKf | Method::CaKf | Method::Hold)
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
        let e = make(Method::Wsindy, &setup).err().expect("inverted window accepted");
        let source = e.source().expect("no source");
        assert!(source
            .downcast_ref::<crate::engine::MakePredictorError>()
            .is_some());
        assert!(e.to_string().contains(&source.to_string()), "{e}");
    }
}

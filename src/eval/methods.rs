//! The forecasting methods `eval` compares, by their `--method` names, and how each is built.

use super::EvalError;
use crate::engine::{Predictor, PredictorKind};

/// A forecasting method `eval` scores: a library predictor, or a filter tuned on the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// A predictor as the node builds it ([`crate::engine::build`]).
    Predictor(PredictorKind),
    /// An oracle: a filter with the noise settings of [`grid`] best on the file itself.
    Oracle(Oracle),
}

/// The filters `eval` tunes per file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Oracle {
    /// `cv-kf-tuned`.
    CvKf,
    /// `ca-kf-tuned`.
    CaKf,
    /// `imm-tuned`.
    Imm,
}

impl serde::Serialize for Method {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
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
    /// Every method, in table order: the predictors, then the oracles.
    pub const ALL: [Method; 10] = [
        Method::Predictor(PredictorKind::Wsindy),
        Method::Predictor(PredictorKind::Sindy),
        Method::Predictor(PredictorKind::Esindy),
        Method::Predictor(PredictorKind::CvKf),
        Method::Predictor(PredictorKind::CaKf),
        Method::Predictor(PredictorKind::Imm),
        Method::Predictor(PredictorKind::Hold),
        Method::Oracle(Oracle::CvKf),
        Method::Oracle(Oracle::CaKf),
        Method::Oracle(Oracle::Imm),
    ];

    /// The `--method` name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Predictor(k) => k.name(),
            Method::Oracle(Oracle::CvKf) => "cv-kf-tuned",
            Method::Oracle(Oracle::CaKf) => "ca-kf-tuned",
            Method::Oracle(Oracle::Imm) => "imm-tuned",
        }
    }
}

impl From<PredictorKind> for Method {
    fn from(k: PredictorKind) -> Self {
        Method::Predictor(k)
    }
}

/// What a protocol asks of the methods it builds.
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    /// Engine settings (from `--config`, else the engine's defaults); its `gap_s` restarts the
    /// baselines' histories too.
    pub engine: crate::engine::config::EngineConfig,
    /// Window bounds the protocol imposes (s), `None` to keep the engine's.
    pub window_s: Option<(f64, f64)>,
}

impl Setup {
    /// The engine settings `engine`, with no window bounds imposed.
    pub fn new(engine: crate::engine::config::EngineConfig) -> Self {
        Self {
            engine,
            window_s: None,
        }
    }

    /// Gap that restarts a history, s.
    pub fn gap_s(&self) -> f64 {
        self.engine.gap_s
    }
}

/// A fresh predictor of `kind` ([`crate::engine::build`], as the node builds them): the engine
/// settings with the protocol's window bounds.
pub fn make(kind: PredictorKind, setup: &Setup) -> Result<Box<dyn Predictor>, EvalError> {
    let mut cfg = setup.engine.clone();
    if let Some((lo, hi)) = setup.window_s {
        cfg.window_min_s = lo;
        cfg.window_max_s = hi;
    }
    crate::engine::build(kind, &cfg).map_err(|source| EvalError::Method {
        method: kind.name().to_string(),
        source,
    })
}

/// The predictor of `oracle` at grid point `g`: the untuned filter's settings (and the setup's
/// gap limit) with its process-noise PSDs times `g.q_scale` and, when `g.r` is set, that fixed
/// measurement variance.
pub fn make_tuned(oracle: Oracle, setup: &Setup, g: GridPoint) -> Box<dyn Predictor> {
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
            gap_s: setup.gap_s(),
            ..base
        }
    };
    match oracle {
        Oracle::CvKf => Box::new(CvKalman::new(kf(KalmanConfig::cv()))),
        Oracle::CaKf => Box::new(CaKalman::new(kf(KalmanConfig::ca()))),
        Oracle::Imm => {
            let base = ImmConfig::default().with_q_scale(g.q_scale);
            let (noise, r) = noise(base.r);
            Box::new(Imm::new(ImmConfig {
                noise,
                r,
                gap_s: setup.gap_s(),
                ..base
            }))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error;

    #[test]
    fn a_method_that_cannot_be_built_keeps_the_engine_error_as_its_source() {
        let setup = Setup {
            window_s: Some((5.0, 1.0)),
            ..Setup::new(crate::engine::config::EngineConfig::default())
        };
        let e = make(PredictorKind::Wsindy, &setup)
            .err()
            .expect("inverted window accepted");
        let source = e.source().expect("no source");
        assert!(source
            .downcast_ref::<crate::engine::config::ConfigError>()
            .is_some());
        assert!(e.to_string().contains(&source.to_string()), "{e}");
    }
}

//! The one way to build a predictor: a [`PredictorKind`] (parsed from its `--method` name) and a
//! validated [`PredictorSpec`] that makes fresh predictors of that kind.

use super::baselines::{CaKalman, CvKalman, Hold, HoldConfig, KalmanConfig};
use super::config::{ConfigError, EngineConfig};
use super::forecaster::{Forecaster, Method};
use super::imm::{Imm, ImmConfig};
use super::Predictor;

/// A forecasting method the library builds: the engine (weak SINDy and its finite-difference
/// variants) or a classical peer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PredictorKind {
    /// Weak-form SINDy with the bragging ensemble and the window ladder (the product).
    Wsindy,
    /// SINDy on finite-difference derivatives (same library and regression).
    Sindy,
    /// `sindy` with the ensemble.
    Esindy,
    /// Constant-velocity Kalman filter (noise estimated from the data).
    CvKf,
    /// Constant-acceleration Kalman filter (noise estimated from the data).
    CaKf,
    /// Interacting multiple models: CV, CA and a nearly-coordinated turn.
    Imm,
    /// Hold the last position.
    Hold,
}

/// A name that is not a [`PredictorKind`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown method `{0}` (methods: wsindy, sindy, esindy, cv-kf, ca-kf, imm, hold)")]
pub struct UnknownKind(pub String);

impl PredictorKind {
    /// Every kind, in table order.
    pub const ALL: [PredictorKind; 7] = [
        PredictorKind::Wsindy,
        PredictorKind::Sindy,
        PredictorKind::Esindy,
        PredictorKind::CvKf,
        PredictorKind::CaKf,
        PredictorKind::Imm,
        PredictorKind::Hold,
    ];

    /// The `--method` name (`wsindy`, `cv-kf`, …).
    pub fn name(self) -> &'static str {
        match self {
            PredictorKind::Wsindy => "wsindy",
            PredictorKind::Sindy => "sindy",
            PredictorKind::Esindy => "esindy",
            PredictorKind::CvKf => "cv-kf",
            PredictorKind::CaKf => "ca-kf",
            PredictorKind::Imm => "imm",
            PredictorKind::Hold => "hold",
        }
    }

    /// True for the classical peers (the filters and hold).
    pub fn is_baseline(self) -> bool {
        !matches!(
            self,
            PredictorKind::Wsindy | PredictorKind::Sindy | PredictorKind::Esindy
        )
    }
}

impl std::str::FromStr for PredictorKind {
    type Err = UnknownKind;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownKind(s.chars().take(64).collect()))
    }
}

impl std::fmt::Display for PredictorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A kind with a validated engine configuration: [`PredictorSpec::build`] cannot fail.
///
/// The baselines take the configuration's `gap_s` and their own documented noise defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct PredictorSpec {
    kind: PredictorKind,
    cfg: EngineConfig,
}

impl PredictorSpec {
    /// Validates `cfg` for `kind`.
    pub fn new(kind: PredictorKind, cfg: EngineConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        Ok(Self { kind, cfg })
    }

    /// The kind this spec builds.
    pub fn kind(&self) -> PredictorKind {
        self.kind
    }

    /// The validated engine configuration.
    pub fn config(&self) -> &EngineConfig {
        &self.cfg
    }

    /// A fresh predictor.
    pub fn build(&self) -> Box<dyn Predictor> {
        let gap_s = self.cfg.gap_s;
        let engine = |m| Box::new(Forecaster::from_valid(self.cfg.clone(), m));
        match self.kind {
            PredictorKind::Wsindy => engine(Method::Weak),
            PredictorKind::Sindy => engine(Method::FiniteDiff),
            PredictorKind::Esindy => engine(Method::FiniteDiffEnsemble),
            PredictorKind::CvKf => Box::new(CvKalman::new(KalmanConfig {
                gap_s,
                ..KalmanConfig::cv()
            })),
            PredictorKind::CaKf => Box::new(CaKalman::new(KalmanConfig {
                gap_s,
                ..KalmanConfig::ca()
            })),
            PredictorKind::Imm => Box::new(Imm::new(ImmConfig {
                gap_s,
                ..ImmConfig::default()
            })),
            PredictorKind::Hold => Box::new(Hold::new(HoldConfig {
                gap_s,
                ..HoldConfig::default()
            })),
        }
    }
}

/// A fresh predictor of `kind` configured by `cfg` (validated first).
pub fn build(kind: PredictorKind, cfg: &EngineConfig) -> Result<Box<dyn Predictor>, ConfigError> {
    Ok(PredictorSpec::new(kind, cfg.clone())?.build())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_parses_back_to_its_kind_and_the_predictor_reports_it() {
        for k in PredictorKind::ALL {
            assert_eq!(k.name().parse::<PredictorKind>(), Ok(k));
            let p = build(k, &EngineConfig::default()).unwrap();
            assert_eq!(p.name(), k.name());
        }
        let e = "cv-kf-tuned".parse::<PredictorKind>().unwrap_err();
        assert!(e.to_string().contains("cv-kf-tuned"), "{e}");
    }

    #[test]
    fn an_invalid_config_is_refused_with_the_key_named() {
        let cfg = EngineConfig {
            window_min_s: 5.0,
            window_max_s: 1.0,
            ..EngineConfig::default()
        };
        let e = PredictorSpec::new(PredictorKind::Wsindy, cfg).unwrap_err();
        assert!(e.to_string().contains("window"), "{e}");
    }
}

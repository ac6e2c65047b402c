//! Scoring forecasting methods on trajectory files: `obstacle_forecaster eval`.
//!
//! - [`data`]: reading trajectory files (CSV, Gazebo `.txt`, multi-track CSV, the projectile).
//! - [`noise`]: the thesis' noise model and moving average.
//! - [`methods`]: the methods by `--method` name, and the oracles' noise grid (an oracle —
//!   `cv-kf-tuned`, `ca-kf-tuned`, `imm-tuned` — runs every grid point on the whole file and
//!   reports the one with the best ADE@1 s there, see [`evaluate`]).
//! - [`protocol`]: thesis and horizon protocols (how samples are fed, when forecasts are made).
//! - [`metrics`]: ADE / FDE / RMSE / coverage / counts / refit-time percentiles.
//! - [`table`]: the readable table and the JSON lines.
//! - [`plot`]: truth vs forecasts and error vs horizon, as SVG.

pub mod data;
pub mod methods;
pub mod metrics;
pub mod noise;
pub mod plot;
pub mod protocol;
pub mod table;

use crate::engine::Sample;
use methods::{GridPoint, Method, Setup};
use metrics::{error_by_lead, summarize, Summary};
use protocol::{KeptForecast, Options, Protocol};

/// What can go wrong in an evaluation.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The file cannot be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// File.
        path: String,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// A line of the file is malformed.
    #[error("{path}: line {line}: {msg}")]
    Parse {
        /// File.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        msg: String,
    },
    /// The file holds no usable sample.
    #[error("{path}: no usable samples (need a header line and rows t,x,y,z)")]
    Empty {
        /// File.
        path: String,
    },
    /// A method cannot be built.
    #[error("method {method}: {source}")]
    Method {
        /// Method name.
        method: String,
        /// Why.
        source: crate::engine::config::ConfigError,
    },
    /// An option is out of range.
    #[error("{0}")]
    Options(String),
    /// The plot cannot be drawn or written.
    #[error("plot {path}: {source}")]
    Plot {
        /// Output file.
        path: String,
        /// Why (the plotting library's or the file system's error).
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// The evaluation of one method on one file.
#[derive(Clone, Debug)]
pub struct MethodResult {
    /// The file (as given).
    pub file: String,
    /// Method.
    pub method: Method,
    /// Protocol.
    pub protocol: Protocol,
    /// Noise level used.
    pub noise: f64,
    /// Tracks with at least one scored forecast.
    pub tracks: usize,
    /// Scores.
    pub summary: Summary,
    /// Mean Euclidean error per lead bin, (lead s, m).
    pub by_lead: Vec<(f64, f64)>,
    /// The forecasts on the plotted track (the longest).
    pub kept: Vec<KeptForecast>,
    /// For an oracle, the grid point it picked on this file.
    pub oracle: Option<GridPoint>,
}

/// A whole evaluation: every method on the same file and forecast times.
#[derive(Clone, Debug)]
pub struct Report {
    /// The plotted track's clean samples: the longest track (the first among equals).
    pub first_truth: Vec<Sample>,
    /// The plotted track's name.
    pub first_name: String,
    /// Number of tracks in the file.
    pub tracks_in_file: usize,
    /// One result per method, in the order asked.
    pub results: Vec<MethodResult>,
}

/// Evaluates `methods` on the tracks of `file` under `protocol`.
pub fn evaluate(
    file: &str,
    tracks: &[data::Track],
    methods: &[Method],
    protocol: Protocol,
    opts: &Options,
    setup: &Setup,
    keep_first: bool,
) -> Result<Report, EvalError> {
    if !(opts.horizon_s.is_finite() && opts.horizon_s > 0.0 && opts.horizon_s <= 600.0) {
        return Err(EvalError::Options(format!(
            "--horizon {} must be in (0, 600] s",
            opts.horizon_s
        )));
    }
    if !(opts.every_s.is_finite() && opts.every_s >= 1e-3) {
        return Err(EvalError::Options(format!(
            "--every {} must be >= 0.001 s",
            opts.every_s
        )));
    }
    if !(opts.noise.is_finite() && (0.0..=10.0).contains(&opts.noise)) {
        return Err(EvalError::Options(format!(
            "--noise {} must be in [0, 10]",
            opts.noise
        )));
    }
    let prepared: Vec<_> = tracks
        .iter()
        .enumerate()
        .map(|(i, t)| protocol::prepare(t, i, protocol, opts))
        .collect();
    let horizon = match protocol {
        Protocol::Horizon => Some(opts.horizon_s),
        _ => None,
    };
    // The track drawn by `--plot`: the longest (the first of a single-track file).
    let shown = (0..tracks.len())
        .max_by(|&a, &b| {
            tracks[a]
                .duration()
                .total_cmp(&tracks[b].duration())
                .then(b.cmp(&a))
        })
        .unwrap_or(0);
    let bin = match protocol.preset() {
        Some(p) => p.pred / 10.0,
        None => (0.05f64).min(opts.horizon_s / 10.0),
    };
    let run_all = |make: &dyn Fn() -> Result<Box<dyn crate::engine::Predictor>, EvalError>,
                   keep: bool|
     -> Result<(Vec<metrics::Cycle>, Vec<KeptForecast>, usize), EvalError> {
        let (mut cycles, mut kept, mut used) = (Vec::new(), Vec::new(), 0);
        for (i, (input, truth)) in prepared.iter().enumerate() {
            let mut pred = make()?;
            let run = protocol::run_predictor(
                pred.as_mut(),
                setup,
                protocol,
                opts,
                input,
                truth,
                keep && i == shown,
            );
            if run.cycles.iter().any(|c| !c.steps.is_empty()) {
                used += 1;
            }
            if i == shown {
                kept = run.kept;
            }
            cycles.extend(run.cycles);
        }
        Ok((cycles, kept, used))
    };
    let mut results = Vec::new();
    for &m in methods {
        let (cycles, kept, used, oracle) = match m {
            Method::Oracle(o) => {
                // Every grid point on the whole file; the best ADE@1 s wins (the first among
                // equals, a point without any 1-s score only when no point has one).
                let mut best: Option<(f64, GridPoint, Vec<metrics::Cycle>, usize)> = None;
                for g in methods::grid() {
                    let (cycles, _, used) =
                        run_all(&|| Ok(methods::make_tuned(o, setup, g)), false)?;
                    let score = summarize(&cycles, horizon, false)
                        .ade_1
                        .unwrap_or(f64::INFINITY);
                    if best.as_ref().is_none_or(|b| score < b.0) {
                        best = Some((score, g, cycles, used));
                    }
                }
                let (_, g, cycles, used) = best.expect("the grid is not empty");
                let kept = if keep_first {
                    run_all(&|| Ok(methods::make_tuned(o, setup, g)), true)?.1
                } else {
                    Vec::new()
                };
                (cycles, kept, used, Some(g))
            }
            Method::Predictor(k) => {
                let (c, k, u) = run_all(&|| methods::make(k, setup), keep_first)?;
                (c, k, u, None)
            }
        };
        results.push(MethodResult {
            file: file.to_string(),
            method: m,
            protocol,
            noise: opts.noise,
            tracks: used,
            summary: summarize(
                &cycles,
                horizon,
                m == Method::Predictor(crate::engine::PredictorKind::Hold),
            ),
            by_lead: error_by_lead(&cycles, bin),
            kept,
            oracle,
        });
    }
    Ok(Report {
        first_truth: tracks
            .get(shown)
            .map(|t| t.samples.clone())
            .unwrap_or_default(),
        first_name: tracks
            .get(shown)
            .map(|t| t.name.clone())
            .unwrap_or_default(),
        tracks_in_file: tracks.len(),
        results,
    })
}

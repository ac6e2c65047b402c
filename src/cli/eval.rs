//! `obstacle_forecaster eval FILE`: scores forecasting methods on a trajectory file.
//!
//! See [`crate::eval`] for the protocols and metrics, and docs/horizon_table.md for results.

use crate::engine::config::EngineConfig;
use crate::eval::data::{self, TimeUnit};
use crate::eval::methods::{Method, Setup};
use crate::eval::protocol::{Options, Protocol, HORIZON_WARMUP_S};
use crate::eval::{evaluate, plot, table};
use anyhow::{bail, Context};
use std::path::PathBuf;

/// `--method`: one method's name or `all`.
#[derive(Clone, Debug, PartialEq)]
pub struct Methods(pub Vec<Method>);

impl std::str::FromStr for Methods {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "all" {
            return Ok(Methods(Method::ALL.to_vec()));
        }
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .map(|m| Methods(vec![m]))
            .ok_or_else(|| {
                let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
                format!("unknown method (one of: all, {})", names.join(", "))
            })
    }
}

/// Arguments of `eval`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Trajectory file: CSV with header t,x,y,z (extra columns ignored) or t,id,x,y,z
    /// (multi-track), a Gazebo .txt (with --time-unit ms), or the word `projectile`.
    pub file: String,
    /// Unit of the file's time column.
    #[arg(long, value_enum, default_value = "s")]
    pub time_unit: TimeUnit,
    /// Method to score: `all` (default), `wsindy`, `sindy`, `esindy`, `cv-kf`, `ca-kf`, `imm`,
    /// `hold`, or an oracle (`cv-kf-tuned`, `ca-kf-tuned`, `imm-tuned`: the filter with the noise
    /// settings best on this file).
    #[arg(long, default_value = "all")]
    pub method: Methods,
    /// Protocol.
    #[arg(long, value_enum, default_value = "horizon")]
    pub protocol: Protocol,
    /// Horizon protocol: forecast span, s.
    #[arg(long, default_value_t = 2.0)]
    pub horizon: f64,
    /// Horizon protocol: time between forecasts, s.
    #[arg(long, default_value_t = 0.1)]
    pub every: f64,
    /// Noise level: std as a fraction of the mean column RMS (thesis: 0 or 0.02).
    #[arg(long, default_value_t = 0.0)]
    pub noise: f64,
    /// Noise seed (thesis: 100).
    #[arg(long, default_value_t = 100)]
    pub noise_seed: u64,
    /// Engine settings: a ROS 2 parameter YAML (`obstacle_forecaster: ros__parameters: {engine: {...}}`,
    /// or the engine keys directly under ros__parameters), or a plain YAML/JSON mapping of engine keys.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Print one JSON object per method per line.
    #[arg(long)]
    pub json: bool,
    /// Draw truth vs forecasts and error vs lead time to this SVG file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Reads the engine configuration from a parameter file (see `--config`): the first node's
/// `ros__parameters` (or the whole file when it has none). Engine keys ([`EngineConfig`] fields)
/// are taken flat, as the node declares them, or under an `engine:` mapping, or as `engine.KEY`;
/// the node's own parameters (topics, QoS, ...) are skipped; any other key is an error naming it.
pub fn load_config(path: &std::path::Path) -> anyhow::Result<EngineConfig> {
    let doc = crate::yaml::read_file(path, crate::node::params_file::MAX_PARAMS_FILE_BYTES)
        .with_context(|| format!("{}", path.display()))?;
    let Some(map) = doc.as_map() else {
        bail!("{}: expected a YAML mapping", path.display())
    };
    let params = map
        .iter()
        .find_map(|(_, v)| v.get("ros__parameters"))
        .unwrap_or(&doc);
    let Some(pm) = params.as_map() else {
        bail!("{}: ros__parameters is not a mapping", path.display())
    };
    let engine_keys: Vec<String> = match serde_json::to_value(EngineConfig::default()) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    };
    let node_keys: Vec<String> = crate::node::settings::declared()
        .into_iter()
        .map(|d| d.0)
        .collect();
    let mut engine = serde_json::Map::new();
    for (k, v) in pm {
        let k = k.as_str();
        if k == "engine" {
            let Some(e) = v.as_map() else {
                bail!("{}: `engine` is not a mapping", path.display())
            };
            engine.extend(e.iter().map(|(k, v)| (k.clone(), v.to_json())));
        } else if let Some(rest) = k.strip_prefix("engine.") {
            engine.insert(rest.into(), v.to_json());
        } else if engine_keys.iter().any(|e| e == k) {
            engine.insert(k.into(), v.to_json());
        } else if !node_keys.iter().any(|n| n == k) && k != "use_sim_time" {
            bail!(
                "{}: unknown parameter `{k}` (neither an engine key nor a node parameter)",
                path.display()
            );
        }
    }
    let cfg: EngineConfig = serde_json::from_value(serde_json::Value::Object(engine))
        .with_context(|| format!("{}: engine settings", path.display()))?;
    cfg.validate()
        .with_context(|| format!("{}", path.display()))?;
    Ok(cfg)
}

/// Runs `eval`.
pub fn main(args: Args) -> anyhow::Result<()> {
    let engine = match &args.config {
        Some(p) => load_config(p)?,
        None => EngineConfig::default(),
    };
    let tracks = data::load(&args.file, args.time_unit)?;
    let window_s = args.protocol.preset().map(|p| (p.wmin, p.wmax));
    let setup = Setup {
        window_s,
        ..Setup::new(engine)
    };
    let opts = Options {
        horizon_s: args.horizon,
        every_s: args.every,
        noise: args.noise,
        noise_seed: args.noise_seed,
    };
    let report = evaluate(
        &args.file,
        &tracks,
        &args.method.0,
        args.protocol,
        &opts,
        &setup,
        args.plot.is_some(),
    )?;
    if args.json {
        for r in &report.results {
            println!("{}", table::json_line(r));
        }
    } else {
        print!("{}", table::text_table(&report.results));
    }
    if report.results.iter().all(|r| r.tracks == 0) {
        eprintln!(
            "note: {}",
            why_no_tracks(&args.file, &tracks, args.protocol)
        );
    }
    if let Some(p) = &args.plot {
        plot::plot(&report, &p.to_string_lossy())?;
    }
    Ok(())
}

/// Why nothing was scored: how much usable data the file holds against what the protocol needs.
fn why_no_tracks(file: &str, tracks: &[data::Track], protocol: Protocol) -> String {
    let samples: usize = tracks.iter().map(|t| t.samples.len()).sum();
    let dropped: usize = tracks.iter().map(|t| t.dropped).sum();
    let longest = tracks.iter().map(|t| t.duration()).fold(0.0, f64::max);
    let need = match protocol.preset() {
        Some(p) => format!(
            "{} s (window_min {} s + one period {} s)",
            p.wmin + p.freq,
            p.wmin,
            p.freq
        ),
        None => format!("{HORIZON_WARMUP_S} s of warm-up plus later samples"),
    };
    format!(
        "no forecast was scored: {file} holds {samples} usable samples in {} track(s), the longest spanning {longest:.3} s ({dropped} rows dropped for non-finite values or time not increasing); the {} protocol needs more than {need} per track",
        tracks.len(),
        protocol.name()
    )
}

//! `obstacle_forecaster run [--params-file FILE] [--ros-args -p NAME:=VALUE … -r FROM:=TO …]`:
//! the live ROS 2 node (see `src/node/runner.rs` and launch_notes.md).

use crate::engine::PredictorKind;
use crate::node::discovery::Discovery;
use crate::node::names::NameContext;
use crate::node::ros_args::RosArgs;
use crate::node::runner::run_blocking;
use crate::node::settings::Settings;
use anyhow::Context as _;
use std::path::PathBuf;

/// Default node name.
pub const NODE_NAME: &str = "obstacle_forecaster";

/// Arguments of `run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// ROS 2 parameter YAML file(s) (`obstacle_forecaster: ros__parameters: …` or `/**:`);
    /// may also be given after --ros-args.
    #[arg(long = "params-file", value_name = "FILE")]
    pub params_file: Vec<PathBuf>,
    /// Forecasting method: the engine (`wsindy`, default; `sindy`, `esindy`) or a classical peer
    /// (`cv-kf`, `ca-kf`, `imm`, `hold`) for comparisons.
    #[arg(long, default_value = "wsindy")]
    pub method: PredictorKind,
    /// Stop after this many seconds (default: run until SIGINT / SIGTERM).
    #[arg(long, value_name = "S")]
    pub run_for: Option<f64>,
    /// Write the exit summary (counts, latency and fit-time percentiles) as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub summary: Option<PathBuf>,
    /// Check the parameters and print the effective ones as a ROS 2 parameter file, then exit
    /// (starts no DDS).
    #[arg(long)]
    pub check: bool,
    /// `--ros-args -p NAME:=VALUE -r FROM:=TO --params-file FILE …` (ROS 2 syntax).
    #[arg(
        trailing_var_arg = true,
        allow_hyphen_values = true,
        value_name = "ROS_ARGS"
    )]
    pub ros_args: Vec<String>,
}

/// Sets up logging to stderr from `--log-level` or `RUST_LOG` (default: info for us, warnings
/// for DDS), and to `/rosout` while a node runs at `--log-level` (default info) and above, unless
/// `rosout` is false.
pub fn init_logging(level: Option<&str>, rosout: bool) {
    use tracing_subscriber::filter::FilterExt;
    use tracing_subscriber::layer::SubscriberExt;
    use tracing_subscriber::util::SubscriberInitExt;
    use tracing_subscriber::Layer;
    let filter = match level {
        Some(l) => tracing_subscriber::EnvFilter::new(format!("{l},rustdds=warn,ros2_client=warn")),
        None => tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| {
            tracing_subscriber::EnvFilter::new("info,rustdds=warn,ros2_client=warn")
        }),
    };
    let rosout_level = rosout.then(|| crate::node::rosout::level_from_ros(level));
    // The DDS libraries' lines repeat without bound (e.g. per discovery message): one per 10 s
    // per source line, and a count of the rest once a minute.
    let limit = crate::node::warn_limit::ThirdPartyLimit::new(
        std::time::Duration::from_secs(10),
        Some(std::time::Duration::from_secs(60)),
    );
    let _ = tracing_subscriber::registry()
        .with(
            tracing_subscriber::fmt::layer()
                .with_writer(std::io::stderr)
                .with_filter(filter.and(limit)),
        )
        .with(crate::node::rosout::RosoutLayer::new(rosout_level))
        .try_init();
}

/// Runs `run`.
pub fn main(args: Args) -> anyhow::Result<()> {
    let ros = RosArgs::parse(&args.ros_args).context("--ros-args")?;
    init_logging(ros.log_level.as_deref(), !ros.disable_rosout_logs);
    let names = NameContext::new(NODE_NAME, "/", &ros.remaps).context("node name / namespace")?;
    let settings = Settings::load(&args.params_file, &ros, &names.fq_node_name(), NODE_NAME)?;
    // Fail now, not in the first refit, when the method cannot be built.
    settings.factory(args.method).context("engine parameters")?;
    if args.check {
        print!("{}", params_yaml(&settings));
        return Ok(());
    }
    let discovery = Discovery::from_env()?;
    let run_for = match args.run_for {
        Some(s) if s.is_finite() && s > 0.0 => Some(std::time::Duration::from_secs_f64(s)),
        Some(s) => anyhow::bail!("--run-for {s}: must be a positive number of seconds"),
        None => None,
    };
    let summary = run_blocking(settings, names, discovery, args.method, run_for)?;
    let json = serde_json::to_string_pretty(&summary)?;
    if let Some(p) = &args.summary {
        std::fs::write(p, &json).with_context(|| format!("writing {}", p.display()))?;
    }
    eprintln!("{json}");
    Ok(())
}

/// The settings as a ROS 2 parameter file (`obstacle_forecaster: ros__parameters: …`).
pub fn params_yaml(settings: &Settings) -> String {
    use ros2_client::parameters::ParameterValue as P;
    let num = |d: f64| {
        let s = format!("{d:?}");
        s
    };
    let q = |s: &str| format!("'{}'", s.replace('\'', "''"));
    let mut out = format!("{NODE_NAME}:\n  ros__parameters:\n");
    for (k, v) in &settings.values {
        let val = match v {
            P::Boolean(b) => b.to_string(),
            P::Integer(i) => i.to_string(),
            P::Double(d) => num(*d),
            P::String(s) => q(s),
            P::StringArray(a) => format!(
                "[{}]",
                a.iter().map(|s| q(s)).collect::<Vec<_>>().join(", ")
            ),
            P::DoubleArray(a) => format!(
                "[{}]",
                a.iter().map(|d| num(*d)).collect::<Vec<_>>().join(", ")
            ),
            P::IntegerArray(a) => format!(
                "[{}]",
                a.iter()
                    .map(|i| i.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            P::BooleanArray(a) => format!(
                "[{}]",
                a.iter()
                    .map(|b| b.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            P::ByteArray(_) | P::NotSet => continue,
        };
        out.push_str(&format!("    {k}: {val}\n"));
    }
    out
}

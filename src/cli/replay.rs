//! `obstacle_forecaster replay BAG [--params-file FILE] [--out DIR] [--rate R | --fast] [--json]`:
//! feeds a bag's pose topics through the node's per-obstacle loop on the bag's clock, writes inputs and outputs
//! to a rosbag2 MCAP bag, and scores each obstacle with eval's metrics (see `src/replay.rs`).

use crate::engine::PredictorKind;
use crate::eval::protocol::Protocol;
use crate::eval::table::{json_line, text_table};
use crate::eval::MethodResult;
use crate::node::ros_args::RosArgs;
use crate::node::settings::Settings;
use crate::replay::{pose_topics, replay, Pace, ReplayOptions, ReplayReport, Truth};
use anyhow::Context as _;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Arguments of `replay`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Bag directory (with metadata.yaml) or .mcap file.
    pub bag: PathBuf,
    /// ROS 2 parameter file (the node's); without `obstacle_topics`, every pose topic of the
    /// bag is replayed.
    #[arg(long = "params-file", value_name = "FILE")]
    pub params_file: Vec<PathBuf>,
    /// Output bag directory (inputs plus `/<id>/predicted_path`, `/<id>/forecast`, markers, diagnostics).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Playback rate on the bag's clock (1 = real time).
    #[arg(long, value_name = "R", default_value_t = 1.0, conflicts_with = "fast")]
    pub rate: f64,
    /// As fast as possible.
    #[arg(long)]
    pub fast: bool,
    /// Print one JSON object per obstacle (the keys of `eval --json`; `file` is `BAG#<id>`).
    #[arg(long)]
    pub json: bool,
    /// Score against `<topic>_truth` when present (`auto`) or the obstacle's own samples (`input`).
    #[arg(long, value_enum, default_value = "auto")]
    pub truth: Truth,
    /// Refit on eval's horizon-protocol instants on the header stamps, none during the first
    /// second (for comparing with `eval`); default: the live node's schedule on log time.
    #[arg(long)]
    pub eval_schedule: bool,
    /// Forecasting method: `wsindy` (default), `sindy`, `esindy`, or a classical peer (`cv-kf`,
    /// `ca-kf`, `imm`, `hold`) for comparison.
    #[arg(long, default_value = "wsindy")]
    pub method: PredictorKind,
    /// Parameter overrides, ROS 2 syntax: `--ros-args -p NAME:=VALUE …`.
    #[arg(
        trailing_var_arg = true,
        allow_hyphen_values = true,
        value_name = "ROS_ARGS"
    )]
    pub ros_args: Vec<String>,
}

/// Loads the node's settings for a replay; `obstacle_topics` defaults to the bag's pose topics.
/// Returns the settings and whether the topics were taken from the bag.
pub fn settings_for(
    bag: &std::path::Path,
    files: &[PathBuf],
    ros: &RosArgs,
) -> anyhow::Result<(Settings, bool)> {
    let name = crate::cli::run::NODE_NAME;
    let fq = format!("/{name}");
    match Settings::load(files, ros, &fq, name) {
        Ok(s) => Ok((s, false)),
        Err(crate::node::settings::SettingsError::Param(
            crate::node::params::ParamError::Invalid { key, .. },
        )) if key == "obstacle_topics" => {
            let b =
                crate::bag::read_bag(bag).with_context(|| format!("reading {}", bag.display()))?;
            let topics = pose_topics(&b);
            anyhow::ensure!(
                !topics.is_empty(),
                "{}: no pose topic to replay",
                bag.display()
            );
            let list: Vec<String> = topics.iter().map(|t| t.topic.clone()).collect();
            let types: Vec<String> = topics
                .iter()
                .map(|t| t.input_type.ros_name().to_string())
                .collect();
            let mut ros = ros.clone();
            for (k, v) in [("obstacle_topics", list), ("obstacle_types", types)] {
                ros.params.insert(
                    0,
                    crate::node::ros_args::ParamAssignment {
                        node: None,
                        name: k.into(),
                        value: crate::yaml::Value::Seq(
                            v.into_iter().map(crate::yaml::Value::String).collect(),
                        ),
                    },
                );
            }
            Ok((Settings::load(files, &ros, &fq, name)?, true))
        }
        Err(e) => Err(e.into()),
    }
}

/// Prints a replay report as eval does (table, or JSON lines with `--json`).
pub fn print_report(report: &ReplayReport, method: PredictorKind, json: bool) {
    let results: Vec<MethodResult> = report
        .obstacles
        .iter()
        .map(|o| MethodResult {
            file: format!("{}#{}", report.bag.display(), o.id),
            method: method.into(),
            protocol: Protocol::Horizon,
            noise: 0.0,
            tracks: usize::from(o.summary.cycles > 0),
            summary: o.summary.clone(),
            by_lead: Vec::new(),
            kept: Vec::new(),
            oracle: None,
        })
        .collect();
    if json {
        for r in &results {
            println!("{}", json_line(r));
        }
    } else {
        for (o, r) in report.obstacles.iter().zip(&results) {
            println!(
                "obstacle {} ({}), scored against {}: {} forecasts {:?}, all finite: {}",
                o.id,
                o.topic,
                o.truth_topic.as_deref().unwrap_or("its own later samples"),
                o.forecasts,
                o.statuses,
                o.all_finite
            );
            print!("{}", text_table(std::slice::from_ref(r)));
        }
        if let Some(out) = &report.out {
            println!("output bag: {}", out.display());
        }
    }
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
}

/// Runs `replay`.
pub fn main(args: Args) -> anyhow::Result<()> {
    crate::cli::run::init_logging(None, false);
    let ros = RosArgs::parse(&args.ros_args).context("--ros-args")?;
    let (settings, auto) = settings_for(&args.bag, &args.params_file, &ros)?;
    anyhow::ensure!(
        args.rate.is_finite() && args.rate > 0.0,
        "--rate {}: must be > 0",
        args.rate
    );
    let method = args.method;
    let factory = settings.factory(method).context("engine parameters")?;
    let opts = ReplayOptions {
        out: args.out.clone(),
        pace: if args.fast {
            Pace::Fast
        } else {
            Pace::Rate(args.rate)
        },
        truth: args.truth,
        progress: std::io::stderr().is_terminal(),
        eval_schedule: args.eval_schedule,
        keep: false,
    };
    let report = replay(&args.bag, &settings, auto, factory, &opts)?;
    print_report(&report, method, args.json);
    anyhow::ensure!(
        report.obstacles.iter().all(|o| o.all_finite),
        "a forecast held a non-finite number"
    );
    Ok(())
}

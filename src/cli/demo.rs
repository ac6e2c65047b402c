//! `obstacle_forecaster demo [--out DIR]`: the whole job on a fresh machine, without ROS or a
//! network (no DDS participant is started).
//!
//! 1. Simulates the `uav_takeoff_circle` scenario (quadrotor take-off, hover, circle; 50 Hz noisy
//!    sensor) and writes it as a rosbag2 bag `DIR/input`.
//! 2. Replays it through the node's per-obstacle pipeline with the engine (`wsindy`) and with the
//!    baselines `cv-kf`, `ca-kf`, `hold`, scoring every forecast against `/uav/pose_truth`.
//! 3. Prints the error table, writes the engine's output bag `DIR/forecast` (inputs, paths,
//!    forecasts, markers, diagnostics: open it in Foxglove) and `DIR/forecast.svg`.

use crate::engine::PredictorKind;
use crate::eval::metrics::error_by_lead;
use crate::eval::protocol::Protocol;
use crate::eval::table::text_table;
use crate::eval::{MethodResult, Report};
use crate::node::ros_args::RosArgs;
use crate::replay::{replay, Pace, ReplayOptions, Truth};
use anyhow::Context as _;
use std::path::PathBuf;

/// Arguments of `demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory (created; `input/`, `forecast/`, `forecast.svg` inside are replaced).
    #[arg(long, value_name = "DIR", default_value = "demo_out")]
    pub out: PathBuf,
    /// Simulation seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Scenario to simulate (see `simulate --list`).
    #[arg(long, default_value = "uav_takeoff_circle")]
    pub scenario: String,
}

/// Runs `demo`.
pub fn main(args: Args) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let input = args.out.join("input");
    let output = args.out.join("forecast");
    let svg = args.out.join("forecast.svg");
    for d in [&input, &output] {
        if d.exists() {
            std::fs::remove_dir_all(d).with_context(|| format!("replacing {}", d.display()))?;
        }
    }
    let opts = crate::sim::SimOptions {
        seed: args.seed,
        ..Default::default()
    };
    let run = crate::sim::scenario(&args.scenario, &opts)?;
    crate::cli::simulate::write_bag(&run, &input)?;
    let n: usize = run.tracks.iter().map(|t| t.measured.len()).sum();
    println!(
        "simulated {} ({:.1} s, {} measured poses) -> {}",
        args.scenario,
        run.duration_s,
        n,
        input.display()
    );

    let (settings, auto) = crate::cli::replay::settings_for(&input, &[], &RosArgs::default())?;
    let mut results = Vec::new();
    let mut first_truth = Vec::new();
    for kind in [
        PredictorKind::Wsindy,
        PredictorKind::CvKf,
        PredictorKind::CaKf,
        PredictorKind::Hold,
    ] {
        let factory = settings.factory(kind).context("engine parameters")?;
        let opts = ReplayOptions {
            out: (kind == PredictorKind::Wsindy).then(|| output.clone()),
            pace: Pace::Fast,
            truth: Truth::Auto,
            progress: false,
            eval_schedule: false,
            keep: true,
        };
        let rep = replay(&input, &settings, auto, factory, &opts)?;
        anyhow::ensure!(
            rep.obstacles.iter().all(|o| o.all_finite),
            "{}: a non-finite forecast",
            kind.name()
        );
        for o in rep.obstacles {
            if first_truth.is_empty() {
                first_truth = o.truth.clone();
            }
            results.push(MethodResult {
                file: format!("{}#{}", args.scenario, o.id),
                method: kind.into(),
                protocol: Protocol::Horizon,
                noise: 0.0,
                tracks: 1,
                by_lead: error_by_lead(&o.cycles, 0.1),
                summary: o.summary,
                kept: o.kept,
                oracle: None,
            });
        }
    }
    println!(
        "forecasts every {} s over {} s, scored against /uav/pose_truth after a 1 s warm-up (m, ms):",
        settings.node.prediction_period_s, settings.node.horizon_s
    );
    print!("{}", text_table(&results));
    let report = Report {
        first_truth,
        first_name: args.scenario.clone(),
        tracks_in_file: 1,
        results,
    };
    crate::eval::plot::plot(&report, &svg.to_string_lossy())?;
    println!(
        "output bag (inputs, /uav/predicted_path, /uav/forecast, markers, diagnostics): {}",
        output.display()
    );
    println!("plot: {}", svg.display());
    println!("done in {:.1} s", started.elapsed().as_secs_f64());
    Ok(())
}

//! `obstacle_forecaster simulate`: runs a built-in scenario and writes a rosbag2 MCAP bag
//! directory (plus CSV files and an SVG plot on request).
//!
//! Topics: `/<id>/pose` (measured) and `/<id>/pose_truth` (noise-free), both
//! `geometry_msgs/msg/PoseStamped`; `header.stamp` = simulation time (default start 1000 s);
//! the MCAP log time equals the stamp, so a bag is a pure function of the arguments.

use crate::bag::{BagWriter, Qos, TopicId, WriterOptions, WrittenBag};
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::geometry_msgs::{Point, Pose, PoseStamped, Quaternion};
use crate::msgs::std_msgs::Header;
use crate::sim::{self, SimOptions, SimRun, WindConfig};
use anyhow::{bail, Context};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario to run (see `--list`).
    #[arg(long, required_unless_present = "list")]
    pub scenario: Option<String>,
    /// List the scenarios and exit.
    #[arg(long)]
    pub list: bool,
    /// Duration, s (default: the scenario's).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Sensor rate, Hz.
    #[arg(long, default_value_t = 50.0)]
    pub rate: f64,
    /// Standard deviation of the position noise, m.
    #[arg(long, default_value_t = 0.01)]
    pub noise: f64,
    /// Standard deviation of the sampling-time jitter, s.
    #[arg(long, default_value_t = 0.002)]
    pub jitter: f64,
    /// Probability of a lost sample.
    #[arg(long, default_value_t = 0.01)]
    pub dropout: f64,
    /// Probability of an outlier among delivered samples.
    #[arg(long, default_value_t = 0.002)]
    pub outliers: f64,
    /// Size of an outlier, m.
    #[arg(long, default_value_t = 0.5)]
    pub outlier_size: f64,
    /// Blow seeded wind (1.1 m/s breeze, gusts up to 4 m/s) in UAV scenarios.
    #[arg(long)]
    pub wind: bool,
    /// Seed of every random draw.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// `frame_id` of the poses.
    #[arg(long, default_value = "map")]
    pub frame: String,
    /// Stamp of simulation time 0, s.
    #[arg(long, default_value_t = 1000.0)]
    pub t0: f64,
    /// Output bag directory (must not exist yet, as with `ros2 bag record -o`).
    #[arg(long, required_unless_present = "list")]
    pub out: Option<PathBuf>,
    /// Also write `<out>/<id>_pose.csv` and `<out>/<id>_pose_truth.csv` (header `t,x,y,z`).
    #[arg(long)]
    pub csv: bool,
    /// Also write an SVG plot of the run to this file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

impl Args {
    /// The simulator options these arguments ask for.
    pub fn options(&self) -> SimOptions {
        let mut o = SimOptions {
            duration_s: self.duration,
            seed: self.seed,
            frame_id: self.frame.clone(),
            t0_s: self.t0,
            ..Default::default()
        };
        o.sensor.rate_hz = self.rate;
        o.sensor.noise_m = self.noise;
        o.sensor.jitter_s = self.jitter;
        o.sensor.dropout_prob = self.dropout;
        o.sensor.outlier_prob = self.outliers;
        o.sensor.outlier_m = self.outlier_size;
        if self.wind {
            o.wind = Some(WindConfig::default());
        }
        o
    }
}

/// Runs `simulate`.
pub fn main(args: Args) -> anyhow::Result<()> {
    if args.list {
        for s in sim::SCENARIOS {
            println!(
                "{:<26} {:>5.1} s  {}",
                s.name, s.default_duration_s, s.description
            );
        }
        return Ok(());
    }
    let (Some(name), Some(out)) = (args.scenario.as_deref(), args.out.as_deref()) else {
        bail!("--scenario and --out are required (or use --list)");
    };
    let run =
        sim::scenario(name, &args.options()).with_context(|| format!("simulating `{name}`"))?;
    write_outputs(&run, out, args.csv, args.plot.as_deref())?;
    for t in &run.tracks {
        println!(
            "{}: {} truth / {} measured poses over {:.3} s ({} dropped, {} outliers) -> {}",
            t.id,
            t.truth.len(),
            t.measured.len(),
            run.duration_s,
            t.stats.dropped,
            t.stats.outliers,
            out.display()
        );
    }
    Ok(())
}

/// Writes the bag directory `out` and, on request, the CSV files and the plot.
pub fn write_outputs(
    run: &SimRun,
    out: &Path,
    csv: bool,
    plot: Option<&Path>,
) -> anyhow::Result<()> {
    if out.exists() {
        bail!("output directory {} already exists", out.display());
    }
    write_bag(run, out)?;
    if csv {
        for t in &run.tracks {
            write_csv(&out.join(format!("{}_pose.csv", t.id)), &t.measured_poses)?;
            write_csv(
                &out.join(format!("{}_pose_truth.csv", t.id)),
                &t.truth_poses,
            )?;
        }
    }
    if let Some(p) = plot {
        let svg = sim::plot::svg(run)?;
        std::fs::write(p, svg).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}

/// Writes `t,x,y,z`: t is the stamp in seconds with all nine decimals (exact), positions in
/// shortest round-trip form (exactly the simulated values).
fn write_csv(path: &Path, poses: &[sim::Pose]) -> anyhow::Result<()> {
    let file =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut f = std::io::BufWriter::new(file);
    writeln!(f, "t,x,y,z")?;
    for p in poses {
        let (s, ns) = (
            p.stamp_ns.div_euclid(1_000_000_000),
            p.stamp_ns.rem_euclid(1_000_000_000),
        );
        writeln!(f, "{s}.{ns:09},{},{},{}", p.p[0], p.p[1], p.p[2])?;
    }
    f.flush()?;
    Ok(())
}

/// Writes `run` as a rosbag2 bag directory `out`: per track, `/<id>/pose` (measured) and
/// `/<id>/pose_truth` (truth), `geometry_msgs/msg/PoseStamped`, default QoS (reliable, keep last
/// 10, volatile), log time = publish time = `header.stamp`. Messages are written in stamp order
/// (truth before measured at equal stamps).
pub fn write_bag(run: &SimRun, out: &Path) -> anyhow::Result<WrittenBag> {
    let mut w = BagWriter::create(out, &WriterOptions::default())
        .with_context(|| format!("creating bag {}", out.display()))?;
    let mut msgs: Vec<(i64, u8, TopicId, PoseStamped)> = Vec::new();
    for t in &run.tracks {
        let measured = w.add_topic::<PoseStamped>(&format!("/{}/pose", t.id), &Qos::default())?;
        let truth =
            w.add_topic::<PoseStamped>(&format!("/{}/pose_truth", t.id), &Qos::default())?;
        for p in &t.truth_poses {
            msgs.push((p.stamp_ns, 0, truth, pose_msg(p, &run.frame_id)));
        }
        for p in &t.measured_poses {
            msgs.push((p.stamp_ns, 1, measured, pose_msg(p, &run.frame_id)));
        }
    }
    msgs.sort_by_key(|m| (m.0, m.1));
    for (stamp, _, topic, msg) in &msgs {
        let ns = u64::try_from(*stamp).context("negative stamp")?;
        w.write(*topic, ns, msg)?;
    }
    Ok(w.finish()?)
}

/// A simulator pose as a `PoseStamped` in `frame_id`.
pub fn pose_msg(p: &sim::Pose, frame_id: &str) -> PoseStamped {
    PoseStamped {
        header: Header {
            stamp: Time::from_nanos(p.stamp_ns),
            frame_id: frame_id.to_string(),
        },
        pose: Pose {
            position: Point {
                x: p.p[0],
                y: p.p[1],
                z: p.p[2],
            },
            orientation: Quaternion {
                x: p.q[0],
                y: p.q[1],
                z: p.q[2],
                w: p.q[3],
            },
        },
    }
}

//! `obstacle_forecaster convert IN --out OUT`: trajectory CSV ⇄ rosbag2 bag.
//!
//! - CSV (`t,x,y,z`, the seed's `times,x,y,z` / `Time,X,Y,Z`, the Gazebo `.txt` files with
//!   `--time-unit ms`) → a bag directory with `geometry_msgs/msg/PoseStamped` on `--topic`
//!   (default `/obstacle/pose`) in frame `--frame` (default `map`); header.stamp and log time are
//!   the CSV time.
//! - bag (directory or `.mcap`) → CSV with the header `t,x,y,z` (t = header.stamp in s) and one
//!   row per pose of the chosen topic (`--topic`; needed when the bag has several pose topics)
//!   or, for `/tf`, of the chosen child frame (`--child-frame`).

use crate::bag::csv::{read_csv, write_csv, TimeUnit};
use crate::bag::{extract_poses, read_bag, BagWriter, PoseFilter, Qos, WriterOptions};
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::geometry_msgs::{Point, Pose, PoseStamped};
use crate::msgs::std_msgs::Header;
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};

/// Arguments of `convert`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Input: a CSV/TXT trajectory file, or a bag (rosbag2 directory or .mcap file).
    pub input: PathBuf,
    /// Output: the bag directory (from CSV) or the CSV file (from a bag).
    #[arg(long)]
    pub out: PathBuf,
    /// Topic to write (CSV → bag, default /obstacle/pose) or to read (bag → CSV).
    #[arg(long)]
    pub topic: Option<String>,
    /// frame_id of the poses written (CSV → bag).
    #[arg(long, default_value = "map")]
    pub frame: String,
    /// Unit of the CSV time column: s or ms (the Gazebo .txt files are in ms).
    #[arg(long, default_value = "s")]
    pub time_unit: TimeUnit,
    /// bag → CSV from tf2_msgs/TFMessage: the child_frame_id to follow.
    #[arg(long)]
    pub child_frame: Option<String>,
    /// Replace an existing output.
    #[arg(long)]
    pub overwrite: bool,
}

fn is_bag(p: &Path) -> bool {
    p.is_dir() || p.extension().is_some_and(|e| e == "mcap")
}

/// Runs `convert`.
pub fn main(args: Args) -> anyhow::Result<()> {
    if is_bag(&args.input) {
        bag_to_csv(&args)
    } else {
        csv_to_bag(&args)
    }
}

fn csv_to_bag(args: &Args) -> anyhow::Result<()> {
    let samples = read_csv(&args.input, args.time_unit)?;
    if let Some(s) = samples.iter().find(|s| s.t < 0.0) {
        bail!(
            "{}: negative time {} s cannot be a bag log time",
            args.input.display(),
            s.t
        );
    }
    let topic = args.topic.as_deref().unwrap_or("/obstacle/pose");
    let opts = WriterOptions {
        overwrite: args.overwrite,
        ..Default::default()
    };
    let mut w = BagWriter::create(&args.out, &opts)?;
    let id = w.add_topic::<PoseStamped>(topic, &Qos::default())?;
    for s in &samples {
        let stamp = Time::from_secs_f64(s.t);
        let msg = PoseStamped {
            header: Header::new(stamp, args.frame.clone()),
            pose: Pose {
                position: Point::from_array(s.p),
                ..Default::default()
            },
        };
        w.write(id, stamp.to_nanos().max(0) as u64, &msg)?;
    }
    let written = w.finish()?;
    println!(
        "wrote {} poses on {topic} to {}",
        written.metadata.message_count,
        written.mcap.display()
    );
    Ok(())
}

fn bag_to_csv(args: &Args) -> anyhow::Result<()> {
    let bag = read_bag(&args.input)?;
    for w in &bag.warnings {
        eprintln!("warning: {w}");
    }
    let filter = PoseFilter {
        topic: args.topic.clone(),
        child_frame: args.child_frame.clone(),
    };
    let ex = extract_poses(&bag, &filter);
    for n in &ex.notes {
        eprintln!("note: {n}");
    }
    let by = ex.by_obstacle();
    let (name, samples) = match by.len() {
        0 => bail!(
            "{}: no poses found (see the notes above)",
            args.input.display()
        ),
        1 => by.into_iter().next().expect("one entry"),
        _ => bail!(
            "{}: several pose sources ({}); choose one with --topic (and --child-frame for /tf)",
            args.input.display(),
            by.keys().cloned().collect::<Vec<_>>().join(", ")
        ),
    };
    if args.out.exists() && !args.overwrite {
        bail!("{}: already exists (use --overwrite)", args.out.display());
    }
    write_csv(&args.out, &samples).with_context(|| format!("writing {}", args.out.display()))?;
    println!(
        "wrote {} rows of {name} to {}",
        samples.len(),
        args.out.display()
    );
    Ok(())
}

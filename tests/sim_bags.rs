//! The committed recordings in `bags/` are what `simulate` makes today: each is regenerated with
//! the exact command printed in `bags/README.md` and compared with the committed bag message for
//! message (topics, schemas, QoS metadata, sequence numbers, log/publish times, payload bytes),
//! decoded with our reader. Each plot next to the README is regenerated and compared too.

mod common;

use obstacle_forecaster::bag::{read_bag, Bag};
use obstacle_forecaster::msgs::decode_cdr;
use obstacle_forecaster::msgs::geometry_msgs::PoseStamped;
use std::path::Path;
use std::process::Command;

/// Every committed bag: (directory under `bags/`, obstacle id). The command that made it is
/// `obstacle_forecaster simulate --scenario NAME --out bags/NAME --plot bags/NAME.svg`.
const BAGS: &[(&str, &str)] = &[
    ("uav_takeoff", "uav"),
    ("uav_takeoff_circle", "uav"),
    ("uav_takeoff_circle_land", "uav"),
    ("uav_abrupt", "uav"),
    ("uav_square", "uav"),
    ("uav_figure8", "uav"),
    ("uav_hover_wind", "uav"),
    ("projectile", "projectile"),
    ("frisbee", "frisbee"),
    ("pedestrian", "pedestrian"),
];

fn command(name: &str) -> String {
    format!(
        "obstacle_forecaster simulate --scenario {name} --out bags/{name} --plot bags/{name}.svg"
    )
}

#[test]
fn readme_gives_the_exact_command_of_every_bag() {
    let readme =
        std::fs::read_to_string(common::repo().join("bags/README.md")).expect("bags/README.md");
    for (name, _) in BAGS {
        assert!(
            readme.contains(&command(name)),
            "bags/README.md lacks `{}`",
            command(name)
        );
        assert!(
            common::repo()
                .join("bags")
                .join(name)
                .join("metadata.yaml")
                .is_file(),
            "bags/{name} missing"
        );
        assert!(
            readme.contains(&format!("{name}.svg")),
            "bags/README.md does not show {name}.svg"
        );
    }
}

fn assert_same(name: &str, committed: &Bag, fresh: &Bag) {
    assert_eq!(committed.profile, "ros2", "{name}");
    assert_eq!(committed.profile, fresh.profile, "{name}: profile");
    assert!(
        committed.warnings.is_empty() && !committed.truncated,
        "{name}: {:?}",
        committed.warnings
    );
    assert_eq!(
        committed.channels, fresh.channels,
        "{name}: channels (topics, schemas, QoS) differ"
    );
    assert_eq!(
        committed.messages.len(),
        fresh.messages.len(),
        "{name}: message counts differ"
    );
    for (i, (a, b)) in committed.messages.iter().zip(&fresh.messages).enumerate() {
        assert_eq!(a, b, "{name}: message {i} differs");
    }
}

#[test]
fn every_committed_bag_regenerates_message_for_message() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, id) in BAGS {
        let committed_dir = common::repo().join("bags").join(name);
        // Same directory name, so the .mcap file inside gets the same name.
        let out = tmp.path().join(name);
        let plot = tmp.path().join(format!("{name}.svg"));
        let cmd = command(name);
        let args: Vec<String> = cmd
            .split_whitespace()
            .skip(1)
            .map(|a| {
                if a == format!("bags/{name}") {
                    out.display().to_string()
                } else if a == format!("bags/{name}.svg") {
                    plot.display().to_string()
                } else {
                    a.to_string()
                }
            })
            .collect();
        let st = Command::new(common::bin()).args(&args).output().unwrap();
        assert!(
            st.status.success(),
            "{cmd}: {}",
            String::from_utf8_lossy(&st.stderr)
        );

        let committed = read_bag(&committed_dir).unwrap();
        let fresh = read_bag(&out).unwrap();
        assert_same(name, &committed, &fresh);

        // What the bag holds: both topics, PoseStamped in `map`, stamp = log time, measured ⊆ truth.
        let counts = committed.topic_counts();
        let (pose, truth) = (format!("/{id}/pose"), format!("/{id}/pose_truth"));
        assert_eq!(counts.len(), 2, "{name}: {counts:?}");
        assert!(
            counts[&pose] > 100 && counts[&truth] >= counts[&pose],
            "{name}: {counts:?}"
        );
        for c in &committed.channels {
            assert_eq!(c.schema_name, "geometry_msgs/msg/PoseStamped");
            assert_eq!(c.message_encoding, "cdr");
        }
        let mut truth_stamps = std::collections::BTreeSet::new();
        for m in committed.messages_on(&truth) {
            let msg: PoseStamped = decode_cdr(&m.data).unwrap();
            assert_eq!(msg.header.frame_id, "map");
            assert_eq!(
                msg.header.stamp.to_nanos() as u64,
                m.log_time,
                "{name}: stamp != log time"
            );
            assert!(msg.pose.position.z >= 0.0, "{name}: truth below ground");
            truth_stamps.insert(m.log_time);
        }
        for m in committed.messages_on(&pose) {
            assert!(
                truth_stamps.contains(&m.log_time),
                "{name}: a measured stamp without truth"
            );
        }

        let mcap_size: u64 = committed
            .files
            .iter()
            .map(|f| f.metadata().unwrap().len())
            .sum();
        assert!(mcap_size <= 1 << 20, "{name}: {mcap_size} bytes > 1 MB");

        let committed_svg =
            std::fs::read(common::repo().join("bags").join(format!("{name}.svg"))).unwrap();
        let fresh_svg = std::fs::read(&plot).unwrap();
        assert!(
            committed_svg == fresh_svg,
            "{name}: bags/{name}.svg is stale (rerun its command)"
        );
    }
}

#[test]
fn csv_output_holds_exactly_the_bag_values() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fr");
    let st = Command::new(common::bin())
        .args([
            "simulate",
            "--scenario",
            "frisbee",
            "--seed",
            "5",
            "--frame",
            "world",
            "--rate",
            "40",
            "--csv",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let bag = read_bag(&out).unwrap();
    for (topic, file) in [
        ("/frisbee/pose", "frisbee_pose.csv"),
        ("/frisbee/pose_truth", "frisbee_pose_truth.csv"),
    ] {
        let text = std::fs::read_to_string(out.join(file)).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("t,x,y,z"));
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        let msgs: Vec<_> = bag.messages_on(topic).collect();
        assert_eq!(rows.len(), msgs.len(), "{file}");
        for (row, m) in rows.iter().zip(msgs) {
            let msg: PoseStamped = decode_cdr(&m.data).unwrap();
            assert_eq!(msg.header.frame_id, "world");
            let (s, ns) = row[0].split_once('.').unwrap();
            assert_eq!(
                s.parse::<u64>().unwrap() * 1_000_000_000 + ns.parse::<u64>().unwrap(),
                m.log_time
            );
            let p = &msg.pose.position;
            assert_eq!(
                [row[1], row[2], row[3]].map(|v| v.parse::<f64>().unwrap()),
                [p.x, p.y, p.z]
            );
        }
    }
}

#[test]
fn simulate_cli_lists_scenarios_and_rejects_bad_input() {
    let out = Command::new(common::bin())
        .args(["simulate", "--list"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for name in obstacle_forecaster::sim::scenario_names() {
        assert!(
            text.lines().any(|l| l.starts_with(name)),
            "--list lacks {name}"
        );
    }
    let tmp = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        Command::new(common::bin())
            .arg("simulate")
            .args(args)
            .output()
            .unwrap()
    };
    let o = run(&[
        "--scenario",
        "nope",
        "--out",
        tmp.path().join("a").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown scenario `nope`"));
    let o = run(&[
        "--scenario",
        "uav_takeoff",
        "--rate",
        "0",
        "--out",
        tmp.path().join("b").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("rate_hz"));
    assert!(
        !Path::new(&tmp.path().join("b")).exists(),
        "a failed run left a directory"
    );
    // An existing output directory is refused, not overwritten.
    let o = run(&[
        "--scenario",
        "uav_takeoff",
        "--out",
        tmp.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("already exists"));
}

//! Our reader on real recordings (tests/fixtures/bags: rosbag2, the mcap Go writer, Nav2 in
//! Gazebo) and on odd files made here: per-topic counts and log times must equal what the Python
//! `mcap` reader reports, positions must equal what mcap-ros2-support decodes, and a truncated
//! file must yield exactly the messages before the cut plus a warning.
//!
//! Needs `python3` with `venv` and PyPI access (fails loudly otherwise).

mod common;

use obstacle_forecaster::bag::{
    extract_poses, read_bag, read_mcap_bytes, BagWriter, ChunkCompression, PoseFilter, Qos,
    WriterOptions,
};
use obstacle_forecaster::msgs::builtin_interfaces::Time;
use obstacle_forecaster::msgs::geometry_msgs::{Point, PointStamped, PoseStamped};
use obstacle_forecaster::msgs::std_msgs::Header;
use obstacle_forecaster::msgs::{encode_cdr, encode_cdr_be, RosMsg};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const PY_PACKAGES: &[&str] = &["mcap==1.6.0", "mcap-ros2-support==0.6.0", "rosbags==0.11.9"];

fn python_json(script: &str, args: &[&Path]) -> Value {
    let py = common::venv("bag-readers", PY_PACKAGES);
    let script = common::repo().join("tests/python").join(script);
    let out = common::run_ok(
        Command::new(py).arg(&script).args(args),
        script.to_str().unwrap(),
    );
    serde_json::from_slice(&out.stdout).expect("python JSON")
}

fn fixture_bags() -> Vec<PathBuf> {
    let root = common::fixture("bags");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir() && p.file_name().unwrap() != "seed_csv")
        .collect();
    dirs.sort();
    assert_eq!(dirs.len(), 4, "fixture bags: {dirs:?}");
    dirs
}

fn mcap_in(dir: &Path) -> PathBuf {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "mcap"))
        .unwrap()
}

/// Per-topic counts (non-empty topics) and log times of our reader.
fn ours(
    bag: &obstacle_forecaster::bag::Bag,
) -> (BTreeMap<String, u64>, BTreeMap<String, Vec<u64>>) {
    let counts = bag
        .topic_counts()
        .into_iter()
        .filter(|(_, n)| *n > 0)
        .collect();
    let mut times: BTreeMap<String, Vec<u64>> = BTreeMap::new();
    for m in &bag.messages {
        times
            .entry(bag.channels[m.channel].topic.clone())
            .or_default()
            .push(m.log_time);
    }
    (counts, times)
}

fn assert_matches_python(path: &Path, py: &Value) {
    for (label, bag) in [
        ("as given", read_bag(path).unwrap()),
        ("bare .mcap", read_bag(mcap_in_or(path)).unwrap()),
    ] {
        let (counts, times) = ours(&bag);
        let want_counts: BTreeMap<String, u64> =
            serde_json::from_value(py["counts"].clone()).unwrap();
        let want_times: BTreeMap<String, Vec<u64>> =
            serde_json::from_value(py["log_times"].clone()).unwrap();
        assert!(
            !want_counts.is_empty(),
            "{}: python saw no messages",
            path.display()
        );
        assert_eq!(counts, want_counts, "{} ({label}) counts", path.display());
        assert_eq!(times, want_times, "{} ({label}) log times", path.display());
        let names: Vec<String> = bag
            .metadata_records
            .iter()
            .map(|m| m.name.clone())
            .collect();
        assert_eq!(
            serde_json::json!(names),
            py["metadata"],
            "{} metadata records",
            path.display()
        );
        assert!(!bag.truncated, "{}: {:?}", path.display(), bag.warnings);
    }
}

fn mcap_in_or(path: &Path) -> PathBuf {
    if path.is_dir() {
        mcap_in(path)
    } else {
        path.to_path_buf()
    }
}

#[test]
fn every_real_bag_matches_python_mcap() {
    let dirs = fixture_bags();
    let files: Vec<PathBuf> = dirs.iter().map(|d| mcap_in(d)).collect();
    let refs: Vec<&Path> = files.iter().map(|p| p.as_path()).collect();
    let py = python_json("bag_counts.py", &refs);
    for (dir, file) in dirs.iter().zip(&files) {
        assert_matches_python(dir, &py[file.to_str().unwrap()]);
    }
    // Odd features present in these files are reported, not fatal.
    let svc = read_bag(&dirs[1]).unwrap();
    assert!(dirs[1].ends_with("rosbag2_bag_with_topics_and_service_events"));
    assert_eq!(svc.metadata_records.len(), 2);
    assert!(
        svc.warnings
            .iter()
            .any(|w| w.contains("Statistics record says 4 channels")),
        "{:?}",
        svc.warnings
    );
    let talker = read_bag(&dirs[3]).unwrap();
    assert_eq!(talker.profile, "ros2");
    assert!(talker.library.contains("mcap go"), "{}", talker.library);
}

#[test]
fn nav2_poses_equal_mcap_ros2_support_decoding() {
    let file = common::fixture("bags/evo_nav2_turtlebot/nav2_turtlebot.mcap");
    let py = python_json("bag_poses.py", &[&file]);
    let bag = read_bag(&file).unwrap();
    let ex = extract_poses(&bag, &PoseFilter::default());
    let mut ours: BTreeMap<String, Vec<Value>> = BTreeMap::new();
    for r in &ex.records {
        let p = r.sample.p;
        ours.entry(r.obstacle.clone())
            .or_default()
            .push(serde_json::json!([
                r.stamp_ns,
                p[0].to_bits(),
                p[1].to_bits(),
                p[2].to_bits(),
                r.frame_id
            ]));
        assert!((r.sample.t - r.stamp_ns as f64 / 1e9).abs() <= 1e-12 * r.sample.t.abs().max(1.0));
    }
    let want: BTreeMap<String, Vec<Value>> = serde_json::from_value(py).unwrap();
    assert_eq!(
        ours.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>()
    );
    for (k, v) in &want {
        assert_eq!(&ours[k], v, "{k}");
    }
    assert_eq!(ours["/odom"].len(), 2639);
    assert_eq!(ours["/amcl_pose"].len(), 135);
    // The motion-capture case: one child frame out of /tf.
    let only = extract_poses(
        &bag,
        &PoseFilter {
            topic: Some("/tf".into()),
            child_frame: Some("base_link".into()),
        },
    );
    assert_eq!(only.records.len(), want["base_link"].len());
    assert!(only
        .records
        .iter()
        .all(|r| r.obstacle == "base_link" && r.frame_id == "odom"));
    // Stamps are sim time (~928 s) while log times are wall clock.
    assert!(only.records[0].sample.t > 900.0 && only.records[0].sample.t < 1000.0);
    assert!(only.records[0].log_time_ns > 1_000_000_000_000_000_000);
}

#[test]
fn truncated_files_yield_the_messages_before_the_cut() {
    let tmp = common::tempdir();
    let lz4 = odd_files(tmp.path())
        .into_iter()
        .find(|(_, n)| *n == "lz4")
        .unwrap()
        .0;
    let cases = [
        (
            common::fixture("bags/evo_nav2_turtlebot/nav2_turtlebot.mcap"),
            true,
        ),
        (lz4, true),
        // One small zstd chunk (a single zstd block): a cut inside it loses the whole chunk.
        (common::fixture("bags/rosbag2_talker/talker.mcap"), false),
    ];
    for (path, expect_partial) in cases {
        let bytes = std::fs::read(&path).unwrap();
        let full = read_mcap_bytes(&bytes);
        assert!(!full.truncated);
        let n = full.messages.len();
        let mut seen_partial = false;
        for step in 1..50 {
            let cut = bytes.len() * step / 50;
            let part = read_mcap_bytes(&bytes[..cut]);
            let k = part.messages.len();
            assert!(k <= n);
            assert_eq!(
                part.messages[..],
                full.messages[..k],
                "{} cut at {cut}: not a prefix",
                path.display()
            );
            assert!(
                !part.warnings.is_empty(),
                "{} cut at {cut}: no warning",
                path.display()
            );
            if part.truncated {
                assert!(
                    part.warnings
                        .iter()
                        .any(|w| w.contains("truncated") || w.contains("interrupted")),
                    "{:?}",
                    part.warnings
                );
                seen_partial |= k > 0 && k < n;
            } else {
                // The cut fell after the data section: every message is there.
                assert_eq!(k, n, "{} cut at {cut}", path.display());
            }
        }
        assert_eq!(seen_partial, expect_partial, "{}", path.display());
    }
    // Through the file API too, with a bag directory holding the truncated copy.
    let tmp = common::tempdir();
    let dir = tmp.path().join("nav2_cut");
    std::fs::create_dir(&dir).unwrap();
    let bytes = std::fs::read(common::fixture(
        "bags/evo_nav2_turtlebot/nav2_turtlebot.mcap",
    ))
    .unwrap();
    std::fs::write(dir.join("nav2_cut.mcap"), &bytes[..bytes.len() * 6 / 10]).unwrap();
    let bag = read_bag(&dir).unwrap();
    assert!(bag.truncated);
    assert!(bag.messages.len() > 1000, "{}", bag.messages.len());
    assert!(
        bag.warnings
            .iter()
            .any(|w| w.starts_with("nav2_cut.mcap: file is truncated")),
        "{:?}",
        bag.warnings
    );
    let poses = extract_poses(
        &bag,
        &PoseFilter {
            topic: Some("/odom".into()),
            child_frame: None,
        },
    );
    assert!(!poses.records.is_empty());
}

fn pose(i: u32) -> PoseStamped {
    PoseStamped {
        header: Header::new(
            Time {
                sec: 10 + i as i32,
                nanosec: 5 * i,
            },
            "map",
        ),
        pose: obstacle_forecaster::msgs::geometry_msgs::Pose {
            position: Point {
                x: i as f64 * 0.5,
                y: -(i as f64),
                z: 1.0 / (1.0 + i as f64),
            },
            ..Default::default()
        },
    }
}

/// Files with layouts real recorders produce, written with the mcap crate directly.
fn odd_files(dir: &Path) -> Vec<(PathBuf, &'static str)> {
    use mcap::records::{MessageHeader, Metadata};
    let mut out = Vec::new();
    let variants: [(&str, mcap::WriteOptions); 4] = [
        ("no_chunks", mcap::WriteOptions::new().use_chunks(false)),
        (
            "no_summary_no_index",
            mcap::WriteOptions::new()
                .emit_summary_records(false)
                .emit_message_indexes(false)
                .emit_summary_offsets(false),
        ),
        (
            "lz4",
            mcap::WriteOptions::new()
                .compression(Some(mcap::Compression::Lz4))
                .chunk_size(Some(500)),
        ),
        (
            "uncompressed",
            mcap::WriteOptions::new()
                .compression(None)
                .chunk_size(Some(700)),
        ),
    ];
    for (name, opts) in variants {
        let path = dir.join(format!("{name}.mcap"));
        let f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        let mut w = opts
            .profile("ros2")
            .compression_threads(0)
            .create(f)
            .unwrap();
        // Non-contiguous ids, an unknown schema, a big-endian publisher.
        let s_pose = w
            .add_schema_with_id(
                7,
                PoseStamped::type_name(),
                "ros2msg",
                PoseStamped::schema_text().as_bytes(),
            )
            .unwrap();
        let s_pt = w
            .add_schema_with_id(
                3,
                PointStamped::type_name(),
                "ros2msg",
                PointStamped::schema_text().as_bytes(),
            )
            .unwrap();
        let s_odd = w
            .add_schema_with_id(900, "weird_msgs/msg/Thing", "ros2msg", b"int64 a\n")
            .unwrap();
        let meta = BTreeMap::new();
        let c_pose = w
            .add_channel_with_id(42, s_pose, "/obstacle/pose", "cdr", &meta)
            .unwrap();
        let c_be = w
            .add_channel_with_id(5, s_pt, "/be/point", "cdr", &meta)
            .unwrap();
        let c_odd = w
            .add_channel_with_id(1000, s_odd, "/weird", "cdr", &meta)
            .unwrap();
        w.write_metadata(&Metadata {
            name: "first".into(),
            metadata: BTreeMap::new(),
        })
        .unwrap();
        for i in 0..40u32 {
            // log times out of order on purpose (two interleaved sequences)
            let t = 1_000
                + if i % 2 == 0 {
                    i as u64 * 10
                } else {
                    1_000 - i as u64
                };
            let h = |c| MessageHeader {
                channel_id: c,
                sequence: i,
                log_time: t,
                publish_time: t,
            };
            w.write_to_known_channel(&h(c_pose), &encode_cdr(&pose(i)))
                .unwrap();
            let pt = PointStamped {
                header: pose(i).header,
                point: pose(i).pose.position,
            };
            w.write_to_known_channel(&h(c_be), &encode_cdr_be(&pt))
                .unwrap();
            w.write_to_known_channel(&h(c_odd), &7i64.to_le_bytes())
                .unwrap();
        }
        w.write_metadata(&Metadata {
            name: "second".into(),
            metadata: BTreeMap::new(),
        })
        .unwrap();
        w.finish().unwrap();
        out.push((path, name));
    }
    out
}

#[test]
fn odd_layouts_match_python_and_decode_both_endiannesses() {
    let tmp = common::tempdir();
    let files = odd_files(tmp.path());
    let refs: Vec<&Path> = files.iter().map(|(p, _)| p.as_path()).collect();
    let py = python_json("bag_counts.py", &refs);
    for (path, name) in &files {
        assert_matches_python(path, &py[path.to_str().unwrap()]);
        let bag = read_bag(path).unwrap();
        assert_eq!(bag.metadata_records.len(), 2, "{name}");
        let ex = extract_poses(&bag, &PoseFilter::default());
        assert!(
            ex.notes
                .iter()
                .any(|n| n.starts_with("/weird: weird_msgs/msg/Thing carries no pose")),
            "{:?}",
            ex.notes
        );
        let by = ex.by_obstacle();
        assert_eq!(by["/obstacle/pose"].len(), 40);
        assert_eq!(
            by["/be/point"], by["/obstacle/pose"],
            "{name}: big-endian points differ"
        );
        // log-time order
        assert!(ex
            .records
            .windows(2)
            .all(|w| w[0].log_time_ns <= w[1].log_time_ns));
        let first = &ex.records[0];
        let i = (0..40u32)
            .min_by_key(|&i| 1_000 + if i % 2 == 0 { i * 10 } else { 1_000 - i })
            .unwrap();
        assert_eq!(first.sample.p, pose(i).pose.position.to_array());
        assert_eq!(
            first.stamp_ns,
            (10 + i as i64) * 1_000_000_000 + 5 * i as i64
        );
    }
}

#[test]
fn our_writer_round_trips_through_our_reader() {
    let tmp = common::tempdir();
    for (k, comp) in [
        ChunkCompression::Zstd,
        ChunkCompression::Lz4,
        ChunkCompression::None,
    ]
    .into_iter()
    .enumerate()
    {
        let dir = tmp.path().join(format!("rt{k}"));
        let mut w = BagWriter::create(
            &dir,
            &WriterOptions {
                compression: comp,
                chunk_size: 1000,
                ..Default::default()
            },
        )
        .unwrap();
        let t = w
            .add_topic::<PoseStamped>("/uav/pose", &Qos::default())
            .unwrap();
        for i in 0..100 {
            w.write(t, 5_000 + i as u64, &pose(i)).unwrap();
        }
        let written = w.finish().unwrap();
        assert_eq!(written.metadata.message_count, 100);
        let bag = read_bag(&dir).unwrap();
        assert!(bag.warnings.is_empty(), "{:?}", bag.warnings);
        assert_eq!(bag.metadata_records.len(), 1);
        assert_eq!(bag.metadata_records[0].name, "rosbag2");
        let poses = extract_poses(&bag, &PoseFilter::default()).records;
        assert_eq!(poses.len(), 100);
        for (i, r) in poses.iter().enumerate() {
            assert_eq!(r.sample.p, pose(i as u32).pose.position.to_array());
            assert_eq!(r.log_time_ns, 5_000 + i as u64);
        }
    }
}

#[test]
fn not_a_bag_is_a_clear_error() {
    let tmp = common::tempdir();
    let f = tmp.path().join("x.mcap");
    std::fs::write(&f, b"hello").unwrap();
    let e = read_bag(&f).unwrap_err();
    assert!(
        e.to_string()
            .contains("not a rosbag2 directory or .mcap file"),
        "{e}"
    );
    let e = read_bag(tmp.path().join("missing")).unwrap_err();
    assert!(e.to_string().contains("missing"), "{e}");
    // A broken metadata.yaml is a warning, not a failure: the .mcap files are read anyway.
    let broken = tmp.path().join("broken_yaml");
    std::fs::create_dir(&broken).unwrap();
    std::fs::copy(
        common::fixture("bags/rosbag2_talker/talker.mcap"),
        broken.join("talker.mcap"),
    )
    .unwrap();
    std::fs::write(
        broken.join("metadata.yaml"),
        "rosbag2_bagfile_information: [unclosed",
    )
    .unwrap();
    let bag = read_bag(&broken).unwrap();
    assert_eq!(bag.messages.len(), 20);
    assert!(
        bag.warnings
            .iter()
            .any(|w| w.contains("invalid rosbag2 metadata")),
        "{:?}",
        bag.warnings
    );
    let empty = tmp.path().join("empty_dir");
    std::fs::create_dir(&empty).unwrap();
    assert!(read_bag(&empty)
        .unwrap_err()
        .to_string()
        .contains("no .mcap file"));
}

//! `obstacle_forecaster convert`: seed CSV/TXT files → bag (read back by our reader and by
//! Python rosbags / mcap-ros2-support) → CSV, and real bags → CSV.

mod common;

use obstacle_forecaster::bag::csv::{read_csv, TimeUnit};
use obstacle_forecaster::bag::{extract_poses, read_bag, PoseFilter};
use serde_json::Value;
use std::path::Path;
use std::process::Command;

const PY_PACKAGES: &[&str] = &["mcap==1.6.0", "mcap-ros2-support==0.6.0", "rosbags==0.11.9"];

fn convert(args: &[&str]) -> std::process::Output {
    Command::new(common::bin())
        .arg("convert")
        .args(args)
        .output()
        .expect("run binary")
}

fn convert_ok(args: &[&str]) -> String {
    let out = convert(args);
    assert!(
        out.status.success(),
        "convert {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn gazebo_ms_txt_to_bag_and_back_is_exact() {
    let tmp = common::tempdir();
    let txt = common::fixture("bags/seed_csv/UAV_takeoff.txt");
    let bagdir = tmp.path().join("uav_takeoff");
    let stdout = convert_ok(&[
        s(&txt),
        "--out",
        s(&bagdir),
        "--time-unit",
        "ms",
        "--topic",
        "/uav/pose",
    ]);
    assert!(stdout.contains("wrote 235 poses on /uav/pose"), "{stdout}");
    let want = read_csv(&txt, TimeUnit::Milliseconds).unwrap();
    assert_eq!(want.len(), 235);

    // Our reader: stamps are the millisecond times exactly, positions bit-exact.
    let bag = read_bag(&bagdir).unwrap();
    let poses = extract_poses(&bag, &PoseFilter::default()).records;
    assert_eq!(poses.len(), 235);
    let raw = std::fs::read_to_string(&txt).unwrap();
    let ms: Vec<i64> = raw
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    for ((r, w), ms) in poses.iter().zip(&want).zip(&ms) {
        assert_eq!(r.stamp_ns, ms * 1_000_000);
        assert_eq!(r.sample, *w);
        assert_eq!(r.frame_id, "map");
    }

    // Python rosbags (bag directory) and mcap-ros2-support agree.
    let py = common::venv("bag-readers", PY_PACKAGES);
    let out = common::run_ok(
        Command::new(py)
            .arg(common::repo().join("tests/python/bag_decode.py"))
            .arg(&bagdir),
        "bag_decode.py",
    );
    let got: Value = serde_json::from_slice(&out.stdout).unwrap();
    for lib in ["rosbags", "mcap_ros2"] {
        let msgs = got[lib]["/uav/pose"].as_array().unwrap();
        assert_eq!(msgs.len(), 235, "{lib}");
        for (m, w) in msgs.iter().zip(&want) {
            let p = &m["pose"]["position"];
            assert_eq!(p["x"].as_u64().unwrap(), w.p[0].to_bits(), "{lib}");
            assert_eq!(p["y"].as_u64().unwrap(), w.p[1].to_bits(), "{lib}");
            assert_eq!(p["z"].as_u64().unwrap(), w.p[2].to_bits(), "{lib}");
        }
    }

    // Back to CSV: header t,x,y,z, one row per message, values read back exactly.
    let csv = tmp.path().join("back.csv");
    let stdout = convert_ok(&[s(&bagdir), "--out", s(&csv)]);
    assert!(stdout.contains("wrote 235 rows of /uav/pose"), "{stdout}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("t,x,y,z\n"));
    assert_eq!(text.lines().count(), 236);
    assert_eq!(read_csv(&csv, TimeUnit::Seconds).unwrap(), want);
    // Existing output is not overwritten silently.
    let e = convert(&[s(&bagdir), "--out", s(&csv)]);
    assert!(!e.status.success());
    assert!(String::from_utf8_lossy(&e.stderr).contains("already exists"));
}

#[test]
fn seed_csv_layouts_round_trip() {
    let tmp = common::tempdir();
    for (name, rows) in [("Frisbee.csv", 83), ("circular_motion_3d.csv", 51)] {
        let src = common::fixture(&format!("bags/seed_csv/{name}"));
        let bagdir = tmp.path().join(name.replace('.', "_"));
        convert_ok(&[s(&src), "--out", s(&bagdir), "--frame", "world"]);
        let bag = read_bag(&bagdir).unwrap();
        assert_eq!(bag.topic_counts()["/obstacle/pose"], rows);
        let ex = extract_poses(&bag, &PoseFilter::default());
        assert!(ex.records.iter().all(|r| r.frame_id == "world"));
        let csv = tmp.path().join(format!("{name}.out.csv"));
        convert_ok(&[s(&bagdir), "--out", s(&csv)]);
        let want = read_csv(&src, TimeUnit::Seconds).unwrap();
        let got = read_csv(&csv, TimeUnit::Seconds).unwrap();
        assert_eq!(got.len(), rows as usize);
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(g.p, w.p);
            // The bag keeps integer ns: times agree to the nanosecond.
            assert!((g.t - w.t).abs() <= 5e-10, "{} vs {}", g.t, w.t);
        }
    }
}

#[test]
fn real_bag_to_csv_needs_a_choice_of_source() {
    let tmp = common::tempdir();
    let nav2 = common::fixture("bags/evo_nav2_turtlebot/nav2_turtlebot.mcap");
    let csv = tmp.path().join("x.csv");
    let e = convert(&[s(&nav2), "--out", s(&csv)]);
    assert!(!e.status.success());
    let err = String::from_utf8_lossy(&e.stderr);
    assert!(
        err.contains("several pose sources") && err.contains("/amcl_pose"),
        "{err}"
    );
    convert_ok(&[s(&nav2), "--out", s(&csv), "--topic", "/amcl_pose"]);
    assert_eq!(read_csv(&csv, TimeUnit::Seconds).unwrap().len(), 135);
    let tf = tmp.path().join("tf.csv");
    let stdout = convert_ok(&[
        s(&nav2),
        "--out",
        s(&tf),
        "--topic",
        "/tf",
        "--child-frame",
        "base_link",
    ]);
    assert!(stdout.contains("rows of base_link"), "{stdout}");
    assert_eq!(read_csv(&tf, TimeUnit::Seconds).unwrap().len(), 2639);
    // A bag without poses: a clear error, not an empty file.
    let talker = common::fixture("bags/rosbag2_talker");
    let e = convert(&[s(&talker), "--out", s(&tmp.path().join("t.csv"))]);
    assert!(!e.status.success());
    assert!(String::from_utf8_lossy(&e.stderr).contains("no poses found"));
}

#[test]
fn bad_csv_is_a_clear_error() {
    let tmp = common::tempdir();
    let f = tmp.path().join("bad.csv");
    std::fs::write(&f, "t,x,y,z\n0,1,2,3\n0.1,1,zz,3\n").unwrap();
    let e = convert(&[s(&f), "--out", s(&tmp.path().join("b"))]);
    assert!(!e.status.success());
    let err = String::from_utf8_lossy(&e.stderr);
    assert!(
        err.contains("bad.csv:3: column 3: \"zz\" is not a number"),
        "{err}"
    );
}

//! Hostile inputs end to end: each case runs the binary as a child process that must exit within
//! [`LIMIT`] (killed and failed otherwise), with a result or a clear error naming the file and
//! line or the key. Work must follow the number of samples, not the values of their stamps.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// How long a case may run before it counts as a hang (generous: a bound, not a speed check).
const LIMIT: Duration = Duration::from_secs(60);

/// Runs `args` on the binary; kills it and fails the test when it outlives [`LIMIT`].
fn bounded(args: &[&str]) -> Output {
    let child = Command::new(common::bin())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start obstacle_forecaster");
    let pid = child.id();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(LIMIT) {
        Ok(out) => out.expect("wait for obstacle_forecaster"),
        Err(_) => {
            let _ = Command::new("kill").arg("-9").arg(pid.to_string()).status();
            panic!(
                "`obstacle_forecaster {}` still running after {LIMIT:?}",
                args.join(" ")
            );
        }
    }
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn refused(out: &Output) -> String {
    assert!(!out.status.success(), "accepted");
    let e = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!e.contains("panicked"), "{e}");
    e
}

/// A circle sampled at 20 Hz for 400 rows; `t(i)` gives row i's time.
fn circle_csv(dir: &Path, name: &str, t: impl Fn(usize) -> f64) -> PathBuf {
    let mut s = String::from("t,x,y,z\n");
    for i in 0..400 {
        let a = i as f64 * 0.05;
        s += &format!("{},{},{},1\n", t(i), a.cos(), a.sin());
    }
    let p = dir.join(name);
    std::fs::write(&p, s).unwrap();
    p
}

fn jump_at_half(gap: f64) -> impl Fn(usize) -> f64 {
    move |i| i as f64 * 0.05 + if i >= 200 { gap } else { 0.0 }
}

fn bag_of(csv: &Path) -> PathBuf {
    let out = csv.with_extension("bag");
    ok(&bounded(&[
        "convert",
        csv.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--overwrite",
    ]));
    out
}

fn cycles(table: &str) -> usize {
    let head = table.lines().next().unwrap_or_default();
    let i = head.find("cycles ").expect("cycles in the header") + 7;
    head[i..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn eval_skips_a_huge_gap_in_time() {
    let dir = common::tempdir();
    let f = circle_csv(dir.path(), "gap.csv", jump_at_half(1e9));
    let f = f.to_str().unwrap();
    let t = ok(&bounded(&["eval", f, "--method", "cv-kf"]));
    assert!(cycles(&t) > 100, "{t}");
    for p in ["thesis-gazebo", "thesis-frisbee", "thesis-projectile"] {
        let t = ok(&bounded(&["eval", f, "--method", "cv-kf", "--protocol", p]));
        assert!(cycles(&t) > 0, "{p}: {t}");
    }
}

#[test]
fn eval_thesis_protocol_skips_a_long_gap() {
    let dir = common::tempdir();
    let f = circle_csv(dir.path(), "gap1000.csv", jump_at_half(1000.0));
    let t = ok(&bounded(&[
        "eval",
        f.to_str().unwrap(),
        "--protocol",
        "thesis-gazebo",
    ]));
    assert!(cycles(&t) > 0, "{t}");
}

#[test]
fn eval_groups_many_ids() {
    let dir = common::tempdir();
    let n = 100_000;
    let mut s = String::from("t,id,x,y,z\n");
    for i in 0..n {
        s += &format!("0,{i},1,2,3\n0.1,{i},1,2,3\n");
    }
    let p = dir.path().join("ids.csv");
    std::fs::write(&p, s).unwrap();
    let t = ok(&bounded(&["eval", p.to_str().unwrap(), "--method", "hold"]));
    assert!(t.contains("hold"), "{t}");
}

#[test]
fn replay_skips_stamp_jumps_and_far_future_stamps() {
    let dir = common::tempdir();
    let jump = bag_of(&circle_csv(dir.path(), "jump.csv", jump_at_half(1e9)));
    let t = ok(&bounded(&["replay", "--fast", jump.to_str().unwrap()]));
    assert!(t.contains("wsindy"), "{t}");
    let future = bag_of(&circle_csv(dir.path(), "future.csv", |i| {
        if i == 200 {
            2_147_483_647.0
        } else {
            i as f64 * 0.05
        }
    }));
    let t = ok(&bounded(&["replay", "--fast", future.to_str().unwrap()]));
    assert!(t.contains("wsindy"), "{t}");
}

#[test]
fn periods_below_a_millisecond_are_refused_naming_the_key() {
    let dir = common::tempdir();
    let bag = bag_of(&circle_csv(dir.path(), "c.csv", |i| i as f64 * 0.05));
    let e = refused(&bounded(&[
        "replay",
        "--fast",
        bag.to_str().unwrap(),
        "--ros-args",
        "-p",
        "prediction_period:=1e-300",
    ]));
    assert!(
        e.contains("`prediction_period`") && e.contains("1e-300"),
        "{e}"
    );
    for (key, v) in [
        ("prediction_period", "1e-300"),
        ("time_step", "1e-9"),
        ("horizon", "1e300"),
        ("diagnostics_period", "0.0000001"),
        ("engine.gap_s", "1e12"),
    ] {
        let e = refused(&bounded(&[
            "run",
            "--check",
            "--ros-args",
            "-p",
            "obstacle_topics:=['/a/pose']",
            "-p",
            &format!("{key}:={v}"),
        ]));
        let name = key.trim_start_matches("engine.");
        assert!(e.contains(name), "{key}: {e}");
    }
}

/// `tests/fixtures/hostile/projectile_0.mcap` with bit `bit` of byte `pos` flipped, in `dir`.
fn flipped(dir: &Path, pos: usize, bit: u8) -> PathBuf {
    let mut d = std::fs::read(common::fixture("hostile/projectile_0.mcap")).unwrap();
    let n = d.len();
    d[pos % n] ^= 1 << bit;
    let p = dir.join(format!("flip_{pos}_{bit}.mcap"));
    std::fs::write(&p, d).unwrap();
    p
}

#[test]
fn replay_of_single_bit_flips_ends() {
    let dir = common::tempdir();
    // Flips that turned a pose stamp into one far ahead (the replay stepped through the gap),
    // then a sweep over the file.
    let mut cases = vec![(5052, 1), (5225, 3), (9098, 3)];
    cases.extend((0..60).map(|i| (i * 367 + 11, (i % 8) as u8)));
    for (pos, bit) in cases {
        let p = flipped(dir.path(), pos, bit);
        let out = bounded(&["replay", "--fast", p.to_str().unwrap()]);
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!e.contains("panicked"), "flip {pos}/{bit}: {e}");
    }
}

#[test]
fn eval_refuses_an_unbounded_line_and_names_bad_bytes_line() {
    let dir = common::tempdir();
    let p = dir.path().join("long.csv");
    let mut text = b"t,x,y,z\n0,".to_vec();
    text.extend(std::iter::repeat_n(b'1', 40_000_000));
    text.extend(b",2,3\n");
    std::fs::write(&p, text).unwrap();
    let e = refused(&bounded(&["eval", p.to_str().unwrap()]));
    assert!(e.contains("line 2") && e.contains("longer than"), "{e}");
    // `convert` reads its CSV the same way.
    let out = dir.path().join("long.bag");
    let e = refused(&bounded(&[
        "convert",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("long.csv:2") && e.contains("longer than"), "{e}");
    let p = dir.path().join("bytes.csv");
    std::fs::write(&p, b"t,x,y,z\n0,1,2,3\n0.1,1,\xfe,3\n").unwrap();
    let e = refused(&bounded(&["eval", p.to_str().unwrap()]));
    assert!(e.contains("bytes.csv") && e.contains("line 3"), "{e}");
}

#[test]
fn files_without_a_scored_track_say_why() {
    let dir = common::tempdir();
    for (name, text, says) in [
        (
            "two.csv",
            "t,x,y,z\n0,1,2,3\n0.1,1,2,3\n",
            "2 usable samples",
        ),
        (
            "dec.csv",
            "t,x,y,z\n3,1,2,3\n2,1,2,3\n1,1,2,3\n",
            "2 rows dropped",
        ),
    ] {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        let out = bounded(&["eval", p.to_str().unwrap(), "--method", "hold"]);
        ok(&out);
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(
            e.contains("no forecast was scored") && e.contains(says),
            "{name}: {e}"
        );
    }
}

#[test]
fn metadata_naming_a_missing_mcap_names_the_one_present() {
    let dir = common::tempdir();
    let bag = bag_of(&circle_csv(dir.path(), "m.csv", |i| i as f64 * 0.05));
    let mcap = std::fs::read_dir(&bag)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|e| e == "mcap"))
        .unwrap();
    std::fs::rename(&mcap, bag.join("renamed.mcap")).unwrap();
    let e = refused(&bounded(&["replay", "--fast", bag.to_str().unwrap()]));
    assert!(
        e.contains("metadata.yaml") && e.contains("renamed.mcap"),
        "{e}"
    );
}

/// Inputs found by the fuzz targets (fuzz/README.md, docs/fuzzing.md): each once produced a
/// message echoing kilobytes of its input.
#[test]
fn fuzz_findings_give_short_messages() {
    use obstacle_forecaster::bag::read_mcap_bytes;
    use obstacle_forecaster::eval::data::TimeUnit;
    use obstacle_forecaster::node::params_file;
    use obstacle_forecaster::node::ros_args::RosArgs;
    use obstacle_forecaster::node::settings::Settings;
    let short = |what: &str, msg: &str| assert!(msg.len() < 400, "{what}: {} bytes", msg.len());
    // CSV: a long header name and a long field that is not a number.
    let dir = common::tempdir();
    let f = dir.path().join("wide.csv");
    let wide = "y".repeat(5000);
    std::fs::write(&f, format!("t,x,{wide},z\n0,1,{wide},3\n")).unwrap();
    let e = obstacle_forecaster::eval::data::load(f.to_str().unwrap(), TimeUnit::S)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 2") && e.contains("is not a number"), "{e}");
    short("eval CSV", &e);
    let e = obstacle_forecaster::bag::csv::read_csv(
        &f,
        obstacle_forecaster::bag::csv::TimeUnit::Seconds,
    )
    .unwrap_err()
    .to_string();
    short("convert CSV", &e);
    // convert escapes control characters: 1000 DEL bytes in a field stay a short message.
    std::fs::write(&f, format!("t,x,y,z\n0,1,2,5.{}\n", "\u{7f}".repeat(1000))).unwrap();
    let e = obstacle_forecaster::bag::csv::read_csv(
        &f,
        obstacle_forecaster::bag::csv::TimeUnit::Seconds,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("\\u{7f}"), "{e}");
    short("convert CSV, control characters", &e);
    // mcap: a chunk compression name of 5 KB.
    let bytes = std::fs::read(common::fixture("hostile/fuzz_long_compression.mcap")).unwrap();
    let c = read_mcap_bytes(&bytes);
    assert!(c
        .warnings
        .iter()
        .any(|w| w.contains("unsupported compression")));
    for w in &c.warnings {
        short("mcap warning", w);
    }
    // --ros-args: long unexpected, unsupported or unassigned words.
    let long = "x".repeat(10_000);
    for args in [
        vec![long.clone()],
        vec!["--ros-args".into(), format!("-{long}")],
        vec!["--ros-args".into(), "-p".into(), long.clone()],
        vec!["--ros-args".into(), "-r".into(), format!(":={long}")],
        vec!["--ros-args".into(), "-p".into(), format!("{long}:=[")],
    ] {
        let e = RosArgs::parse(&args).unwrap_err().to_string();
        short("--ros-args", &e);
    }
    // A long invalid node name, namespace or topic.
    use obstacle_forecaster::node::names::{resolve, NameContext};
    for rule in [format!("__node:={long}!"), format!("__ns:=/{long}!")] {
        let ros = RosArgs::parse(&["--ros-args", "-r", &rule]).unwrap();
        let e = NameContext::new("obstacle_forecaster", "/", &ros.remaps).unwrap_err();
        short("node name", &e.to_string());
    }
    short(
        "topic",
        &resolve(&format!("/{long}!"), "/", "n")
            .unwrap_err()
            .to_string(),
    );
    let ros = RosArgs::parse(&["--ros-args", "-p", &format!("{long}:=1")]).unwrap();
    let e = Settings::load(&[], &ros, "/obstacle_forecaster", "obstacle_forecaster")
        .unwrap_err()
        .to_string();
    short("unknown -p key", &e);
    assert!(e.contains("unknown parameter"), "{e}");
    // Parameter files: a long node path holding a value, or a long key (YAML caps an implicit
    // key at 1024 characters).
    let key = "k".repeat(1000);
    for text in [
        format!("{key}: 3\n"),
        format!("{key}:\n  ros__parameters: [1]\n"),
    ] {
        let e = params_file::parse(&text, "/obstacle_forecaster").unwrap_err();
        assert!(
            matches!(e, params_file::ParamsFileError::Layout { .. }),
            "{e}"
        );
        short("parameter file", &e.to_string());
    }
    let pairs = params_file::parse(
        &format!("/**:\n  ros__parameters:\n    {key}: 1\n"),
        "/obstacle_forecaster",
    )
    .unwrap();
    let e = Settings::load_parsed(&pairs, &RosArgs::default(), "obstacle_forecaster")
        .unwrap_err()
        .to_string();
    short("unknown file key", &e);
}

/// Many chunks that each decompress within the per-chunk cap cannot add up past the file's
/// budget (64 times its size, at least 16 MiB): reading stops there with a warning.
#[test]
fn chunks_decompressing_far_beyond_the_file_size_are_cut() {
    use obstacle_forecaster::bag::reader::{read_mcap_bytes, MAX_DECOMPRESSED_PER_FILE_BYTE};
    use obstacle_forecaster::bag::{BagWriter, Qos, WriterOptions};
    use obstacle_forecaster::msgs::geometry_msgs::PoseStamped;
    use obstacle_forecaster::msgs::nav_msgs::Path as PathMsg;
    let dir = common::tempdir();
    let opts = WriterOptions {
        chunk_size: 1 << 20,
        ..Default::default()
    };
    let mut w = BagWriter::create(dir.path().join("bomb"), &opts).unwrap();
    let id = w.add_topic::<PathMsg>("/p", &Qos::default()).unwrap();
    // 40 messages of about 1 MB of zeros each: zstd makes them a few hundred bytes.
    let msg = PathMsg {
        poses: vec![PoseStamped::default(); 12_000],
        ..Default::default()
    };
    for i in 0..40u64 {
        w.write(id, i * 1_000_000, &msg).unwrap();
    }
    let written = w.finish().unwrap();
    let bytes = std::fs::read(&written.mcap).unwrap();
    let budget = (bytes.len() * MAX_DECOMPRESSED_PER_FILE_BYTE).max(16 << 20);
    assert!(budget < 30 << 20, "file of {} bytes", bytes.len());
    let c = read_mcap_bytes(&bytes);
    let kept: usize = c.messages.iter().map(|m| m.data.len()).sum();
    assert!(kept <= budget, "{kept} bytes kept, budget {budget}");
    assert!(c.messages.len() < 40, "{} messages", c.messages.len());
    assert!(
        c.warnings.iter().any(|w| w.contains("times its size")),
        "{:?}",
        c.warnings
    );
}

//! Oversized or deeply nested parameter input is refused at the edge with a message naming the
//! file or the key, by every command that reads parameters (`run --check`, `replay
//! --params-file`, `eval --config`), and the process ends within its bound instead of parsing on.

mod common;

use obstacle_forecaster::node::params::{MAX_OBSTACLES, MAX_STRING_PARAM_BYTES};
use obstacle_forecaster::node::params_file::MAX_PARAMS_FILE_BYTES;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A bound on each child process: it is killed (and the test fails) past this.
const BOUND: Duration = Duration::from_secs(5);

/// Runs the binary with `args`, killing it past [`BOUND`]; returns (success, stderr).
fn run_bounded(args: &[&str]) -> (bool, String) {
    let err_file = tempfile::NamedTempFile::new().unwrap();
    let mut child = Command::new(common::bin())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(err_file.reopen().unwrap())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > BOUND {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("{args:?} still running after {BOUND:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let err = std::fs::read_to_string(err_file.path()).unwrap();
    (status.success(), err)
}

/// A parameter file for the node whose `ros__parameters` body is `body`.
fn params_file(dir: &Path, name: &str, body: &str) -> String {
    let p = dir.join(name);
    std::fs::write(
        &p,
        format!("obstacle_forecaster:\n  ros__parameters:\n{body}"),
    )
    .unwrap();
    p.to_str().unwrap().to_string()
}

/// Every command that reads a parameter file refuses `file`, naming it and `what`.
fn refused_by_every_reader(file: &str, what: &str) {
    let bag = common::fixture("bags/rosbag2_talker");
    let bag = bag.to_str().unwrap();
    let csv = common::fixture("data/Frisbee.csv");
    let csv = csv.to_str().unwrap();
    for args in [
        vec!["run", "--check", "--ros-args", "--params-file", file],
        vec!["replay", bag, "--fast", "--params-file", file],
        vec!["eval", csv, "--config", file],
    ] {
        let (ok, err) = run_bounded(&args);
        assert!(!ok, "{args:?} was accepted");
        assert!(err.contains(file) && err.contains(what), "{args:?}: {err}");
        assert!(err.len() < 2000, "{args:?}: the message echoes the input");
    }
}

#[test]
fn deep_nesting_is_refused_before_parsing_further() {
    let dir = common::tempdir();
    let levels = 200_000;
    let deep = format!(
        "    horizon: {}{}\n",
        "[".repeat(levels),
        "]".repeat(levels)
    );
    let f = params_file(dir.path(), "deep.yaml", &deep);
    assert!(std::fs::metadata(&f).unwrap().len() > 400_000);
    refused_by_every_reader(&f, "nested deeper than");
}

#[test]
fn oversized_files_are_refused_before_reading() {
    let dir = common::tempdir();
    let topics: Vec<String> = (0..1_000_000).map(|i| format!("'/o{i}/pose'")).collect();
    let f = params_file(
        dir.path(),
        "million_topics.yaml",
        &format!("    obstacle_topics: [{}]\n", topics.join(", ")),
    );
    let limit = format!("limit of {MAX_PARAMS_FILE_BYTES} bytes");
    refused_by_every_reader(&f, &limit);
    let f = params_file(
        dir.path(),
        "long_frame.yaml",
        &format!("    path_frame_override: '{}'\n", "f".repeat(50 << 20)),
    );
    refused_by_every_reader(&f, &limit);
}

#[test]
fn too_many_topics_or_too_long_strings_name_the_key() {
    let dir = common::tempdir();
    // Under the file limit: 100k topics in a 300 KB file.
    let many = vec!["/a"; 100_000].join(",");
    let f = params_file(
        dir.path(),
        "many.yaml",
        &format!("    obstacle_topics: [{many}]\n"),
    );
    let (ok, err) = run_bounded(&["run", "--check", "--ros-args", "--params-file", &f]);
    assert!(!ok && err.contains("`obstacle_topics`"), "{err}");
    assert!(err.contains(&format!("at most {MAX_OBSTACLES}")), "{err}");
    // On the command line.
    let topics = format!("obstacle_topics:=[{}]", vec!["/a"; 10_000].join(","));
    let (ok, err) = run_bounded(&["run", "--check", "--ros-args", "-p", &topics]);
    assert!(!ok && err.contains("`obstacle_topics`"), "{err}");
    let frame = |len: usize| {
        let p = format!("path_frame_override:={}", "f".repeat(len));
        let args = [
            "run",
            "--check",
            "--ros-args",
            "-p",
            "obstacle_topics:=['/uav/pose']",
        ];
        run_bounded(&[&args[..], &["-p", &p]].concat())
    };
    let (ok, err) = frame(100_000);
    assert!(!ok && err.contains("`path_frame_override`"), "{err}");
    assert!(
        err.contains(&format!("at most {MAX_STRING_PARAM_BYTES}")),
        "{err}"
    );
    assert!(
        err.len() < 2000,
        "the message echoes the input: {} bytes",
        err.len()
    );
    // At the limit, accepted.
    let (ok, err) = frame(MAX_STRING_PARAM_BYTES);
    assert!(ok, "{err}");
}

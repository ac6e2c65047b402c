//! `obstacle_forecaster eval` end to end: output format, protocols on the fixture trajectories,
//! and clear errors (file and line, non-zero exit, no panic) on bad input.

mod common;

use std::path::PathBuf;
use std::process::{Command, Output};

fn fixture(name: &str) -> String {
    common::repo()
        .join("tests/fixtures/data")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

fn eval(args: &[&str]) -> Output {
    Command::new(common::bin())
        .arg("eval")
        .args(args)
        .output()
        .expect("run obstacle_forecaster")
}

fn json_lines(out: &Output) -> Vec<serde_json::Value> {
    assert!(
        out.status.success(),
        "eval failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON line"))
        .collect()
}

const KEYS: [&str; 17] = [
    "file",
    "method",
    "protocol",
    "cycles",
    "rmse",
    "ade",
    "fde",
    "ade_0_5",
    "ade_1",
    "ade_2",
    "fde_1",
    "fde_2",
    "coverage90",
    "empty_models",
    "fallbacks",
    "refit_ms_p50",
    "refit_ms_p99",
];

fn tmp_file(name: &str, text: &str) -> (tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    let p: PathBuf = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    (dir, p.to_string_lossy().into_owned())
}

#[test]
fn json_has_every_key_and_baselines_rank_sensibly_on_the_projectile() {
    let out = eval(&["projectile", "--method", "cv-kf", "--json"]);
    let cv = &json_lines(&out)[0];
    let out = eval(&["projectile", "--method", "ca-kf", "--json"]);
    let ca = &json_lines(&out)[0];
    let out = eval(&["projectile", "--method", "hold", "--json"]);
    let hold = &json_lines(&out)[0];
    for k in KEYS {
        assert!(cv.get(k).is_some(), "missing key {k} in {cv}");
    }
    assert_eq!(hold["empty_models"], serde_json::Value::Null);
    // 310 samples at 0.05 s: forecasts at 1.0, 1.1, ... 15.4 s on new samples only (every 0.05 s
    // sample arrives before some 0.1 s tick): 145 cycles.
    assert_eq!(cv["cycles"], 145);
    let ade1 = |v: &serde_json::Value| v["ade_1"].as_f64().unwrap();
    // Ballistic motion: CA is exact, CV misses gravity, hold misses everything.
    assert!(ade1(ca) < 1e-3, "{ca}");
    assert!(ade1(cv) > 100.0 * ade1(ca));
    assert!(ade1(hold) > ade1(cv));
    assert!(ca["fde_2"].as_f64().unwrap() > ca["fde_1"].as_f64().unwrap());
}

#[test]
fn table_gazebo_ms_multitrack_and_plot() {
    let out = eval(&[
        &fixture("UAV_takeoff.txt"),
        "--time-unit",
        "ms",
        "--method",
        "cv-kf",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("cv-kf") && text.contains("ade@1") && text.contains("UAV_takeoff.txt"),
        "{text}"
    );

    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("out.svg");
    let out = eval(&[
        &fixture("biwi_eth_tracks_cut.csv"),
        "--method",
        "hold",
        "--json",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    let v = &json_lines(&out)[0];
    assert!(v["tracks"].as_u64().unwrap() >= 20, "{v}");
    let svg = std::fs::read_to_string(svg).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("polyline") && svg.contains("lead time"));
}

#[test]
fn thesis_protocols_run_with_baselines() {
    let out = eval(&[
        &fixture("UAV_takeoff.txt"),
        "--time-unit",
        "ms",
        "--protocol",
        "thesis-gazebo",
        "--method",
        "ca-kf",
        "--json",
    ]);
    let v = &json_lines(&out)[0];
    // 4.84 s of data: forecasts at t0 + 0.5 + 0.5 k while <= t_end - 0.5: 8 cycles.
    assert_eq!(v["cycles"], 8, "{v}");
    assert!(v["rmse"].as_f64().unwrap() < 0.5);
    let out = eval(&[
        "projectile",
        "--protocol",
        "thesis-projectile",
        "--method",
        "ca-kf",
        "--noise",
        "0.02",
        "--json",
    ]);
    let v = &json_lines(&out)[0];
    assert_eq!(v["cycles"], 4, "{v}");
    let out = eval(&[
        &fixture("Frisbee.csv"),
        "--protocol",
        "thesis-frisbee",
        "--method",
        "hold",
        "--json",
    ]);
    assert!(json_lines(&out)[0]["cycles"].as_u64().unwrap() > 5);
}

fn assert_clean_error(out: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "should fail");
    assert_eq!(out.status.code(), Some(1), "exit code; stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
}

#[test]
fn bad_input_is_a_clear_error() {
    let (_d, p) = tmp_file("bad.csv", "t,x,y,z\n0,0,0,0\n0.1,0,zz,0\n");
    assert_clean_error(
        &eval(&[&p, "--method", "hold"]),
        &["bad.csv", "line 3", "zz"],
    );
    let (_d, p) = tmp_file("short.csv", "t,x,y,z\n0,0,0,0\n0.1,0\n");
    assert_clean_error(
        &eval(&[&p, "--method", "hold"]),
        &["short.csv", "line 3", "2 fields"],
    );
    let (_d, p) = tmp_file("noheader.csv", "0,0,0,0\n0.1,0,0,0\n");
    assert_clean_error(
        &eval(&[&p, "--method", "hold"]),
        &["noheader.csv", "line 1", "header"],
    );
    let (_d, p) = tmp_file("empty.csv", "");
    assert_clean_error(
        &eval(&[&p, "--method", "hold"]),
        &["empty.csv", "no usable samples"],
    );
    let (_d, p) = tmp_file("allnan.csv", "t,x,y,z\nnan,0,0,0\n1,inf,0,0\n");
    assert_clean_error(
        &eval(&[&p, "--method", "hold"]),
        &["allnan.csv", "no usable samples"],
    );
    assert_clean_error(
        &eval(&["/nonexistent/x.csv"]),
        &["/nonexistent/x.csv", "cannot read"],
    );
    assert_clean_error(
        &eval(&["projectile", "--horizon=-1", "--method", "hold"]),
        &["--horizon"],
    );
    assert_clean_error(
        &eval(&["projectile", "--every", "0", "--method", "hold"]),
        &["--every"],
    );
    let (_d, cfg) = tmp_file(
        "cfg.yaml",
        "obstacle_forecaster:\n  ros__parameters:\n    engine:\n      window_min_s: -1.0\n",
    );
    assert_clean_error(
        &eval(&["projectile", "--config", &cfg, "--method", "hold"]),
        &["cfg.yaml", "window_min_s"],
    );
    let (_d, cfg) = tmp_file(
        "cfg2.yaml",
        "obstacle_forecaster:\n  ros__parameters:\n    no_such_key: 1\n",
    );
    assert_clean_error(
        &eval(&["projectile", "--config", &cfg, "--method", "hold"]),
        &["cfg2.yaml", "no_such_key"],
    );
}

#[test]
fn rows_with_nan_or_backwards_time_are_dropped_not_fatal() {
    let mut text = String::from("t,x,y,z,extra\n");
    for i in 0..100 {
        let t = i as f64 * 0.05;
        text.push_str(&format!("{t},{},{},0,foo\n", 2.0 * t, -t));
        if i == 50 {
            text.push_str("1.0,nan,0,0,foo\n2.0,5,5,5,foo\n");
        }
    }
    let (_d, p) = tmp_file("gappy.csv", &text);
    let v = &json_lines(&eval(&[&p, "--method", "cv-kf", "--json"]))[0];
    // Constant velocity; the bad rows never reach the filter, so CV stays near exact.
    assert!(v["ade_1"].as_f64().unwrap() < 1e-3, "{v}");
}

#[test]
fn noise_is_seeded_and_every_sets_the_cycles() {
    let run = |extra: &[&str]| {
        let mut a = vec!["projectile", "--method", "cv-kf", "--json"];
        a.extend_from_slice(extra);
        json_lines(&eval(&a)).remove(0)
    };
    let clean = run(&[]);
    let n1 = run(&["--noise", "0.02"]);
    let n1b = run(&["--noise", "0.02", "--noise-seed", "100"]);
    let n2 = run(&["--noise", "0.02", "--noise-seed", "7"]);
    assert_eq!(n1["ade_1"], n1b["ade_1"]); // the default seed is 100
    assert_eq!(n1["coverage90"], n1b["coverage90"]);
    assert_ne!(n1["ade_1"], clean["ade_1"]);
    assert_ne!(n1["ade_1"], n2["ade_1"]);
    // 15.45 s of data, first forecast at 1 s: every 0.5 s gives 29 forecasts.
    assert_eq!(run(&["--every", "0.5"])["cycles"], 29);
}

#[test]
fn thesis_scoring_by_hand_on_uniform_motion() {
    // x = t m, sampled every 0.125 s (exact in binary) for 16 s. Hold at the last sample before each
    // forecast time T misses the samples in (T, T + 0.5] by 0.125, 0.25, 0.375, 0.5 m on x only:
    // RMSE = sqrt((0.125² + 0.25² + 0.375² + 0.5²) / (4 · 3)) per cycle, the same every cycle.
    let mut text = String::from("t,x,y,z\n");
    for k in 0..=128 {
        let t = k as f64 * 0.125;
        text.push_str(&format!("{t},{t},0,0\n"));
    }
    let (_d, p) = tmp_file("line.csv", &text);
    let want = ((0.125f64.powi(2) + 0.25f64.powi(2) + 0.375f64.powi(2) + 0.25) / 12.0).sqrt();
    // Projectile preset: T = 1.5, 4.5, 7.5, 10.5 (T <= 16 - 3).
    let v = &json_lines(&eval(&[
        &p,
        "--protocol",
        "thesis-projectile",
        "--method",
        "hold",
        "--json",
    ]))[0];
    assert_eq!(v["cycles"], 4);
    assert!(
        (v["rmse"].as_f64().unwrap() - want).abs() < 1e-12,
        "{v} vs {want}"
    );
    // Frisbee preset (the moving average leaves a straight line unchanged): T = 1.5 + 0.5 k <= 15.5.
    let v = &json_lines(&eval(&[
        &p,
        "--protocol",
        "thesis-frisbee",
        "--method",
        "hold",
        "--json",
    ]))[0];
    assert_eq!(v["cycles"], 29);
    assert!(
        (v["rmse"].as_f64().unwrap() - want).abs() < 1e-12,
        "{v} vs {want}"
    );
    // FDE: the last scored sample, 0.5 m off.
    assert!((v["fde"].as_f64().unwrap() - 0.5).abs() < 1e-12);
}

#[test]
fn horizon_scoring_by_hand_on_uniform_motion() {
    // x = t m every 0.125 s for 16 s; hold misses by exactly the lead time at every step.
    let mut text = String::from("t,x,y,z\n");
    for k in 0..=128 {
        let t = k as f64 * 0.125;
        text.push_str(&format!("{t},0,{t},0\n"));
    }
    let (_d, p) = tmp_file("line.csv", &text);
    let v = &json_lines(&eval(&[&p, "--method", "hold", "--json"]))[0];
    // Leads 0.05, 0.10, ..., 1.00: mean 0.525; at 2 s: mean 1.025.
    let near =
        |k: &str, want: f64| assert!((v[k].as_f64().unwrap() - want).abs() < 1e-9, "{k}: {v}");
    near("ade_0_5", 0.275);
    near("ade_1", 0.525);
    near("ade_2", 1.025);
    near("fde_1", 1.0);
    near("fde_2", 2.0);
    // Ticks at 1.0, 1.1, ..., 16.0, each seeing at most one new sample (they come every 0.125 s);
    // a tick without a new sample is skipped: one forecast per sample from 1.0 s to 16.0 s (121),
    // and the last one (at the data's end) has no truth to score.
    assert_eq!(v["cycles"], 120);
}

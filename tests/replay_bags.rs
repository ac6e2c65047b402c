//! Replay of the committed UAV bags (bags/uav_takeoff, bags/uav_takeoff_circle) through the node's
//! pipeline: the output bag (inputs, /uav/predicted_path, /uav/forecast, ~/debug, ~/forecasts,
//! markers, diagnostics) decodes with Python `mcap` + `mcap-ros2-support`, every number in it is
//! finite, the forecasts are consistent, and the replayed error equals `eval`'s on the same samples.
//!
//! Needs `python3` with `venv` and PyPI access (fails loudly otherwise).

mod common;

use obstacle_forecaster::bag::read_bag;
use obstacle_forecaster::cli::replay::settings_for;
use obstacle_forecaster::engine::PredictorKind;
use obstacle_forecaster::engine::Sample;
use obstacle_forecaster::eval::data::Track;
use obstacle_forecaster::eval::methods::Setup;
use obstacle_forecaster::eval::protocol::{Options, Protocol};
use obstacle_forecaster::msgs::decode_cdr;
use obstacle_forecaster::msgs::geometry_msgs::PoseStamped;
use obstacle_forecaster::node::ros_args::RosArgs;
use obstacle_forecaster::replay::{replay, Pace, ReplayOptions, Truth};
use serde_json::Value;
use std::process::Command;

const PY_PACKAGES: &[&str] = &["mcap==1.6.0", "mcap-ros2-support==0.6.0", "rosbags==0.11.9"];
const BAGS: &[&str] = &["uav_takeoff", "uav_takeoff_circle"];

/// The methods checked against eval. `wsindy` is the product; `cv-kf` a baseline through the
/// same pipeline.
const METHODS: &[PredictorKind] = &[PredictorKind::Wsindy, PredictorKind::CvKf];

fn bag(name: &str) -> std::path::PathBuf {
    common::repo().join("bags").join(name)
}

#[test]
fn replay_output_decodes_in_python_and_is_finite() {
    let python = common::venv("bag-readers", PY_PACKAGES);
    for name in BAGS {
        let dir = common::tempdir();
        let out_dir = dir.path().join("out");
        let out = common::run_ok(
            Command::new(common::bin())
                .args(["replay", "--fast", "--json", "--out"])
                .arg(&out_dir)
                .arg(bag(name)),
            "replay",
        );
        let stdout = String::from_utf8_lossy(&out.stdout);
        let lines: Vec<Value> = stdout
            .lines()
            .map(|l| serde_json::from_str(l).expect("JSON line"))
            .collect();
        assert_eq!(lines.len(), 1, "{name}: one obstacle: {stdout}");
        let j = &lines[0];
        assert_eq!(j["method"], "wsindy");
        assert!(j["cycles"].as_u64().unwrap() > 20, "{name}: {j}");
        for key in ["ade", "fde", "rmse"] {
            assert!(
                j[key].as_f64().is_some_and(f64::is_finite),
                "{name}: {key} {j}"
            );
        }
        let mcap = std::fs::read_dir(&out_dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| p.extension().is_some_and(|e| e == "mcap"))
            .expect("an .mcap in the output bag");
        let dec = common::run_ok(
            Command::new(&python)
                .arg(common::repo().join("tests/interop/decode_replay.py"))
                .arg(&mcap),
            "decode_replay.py",
        );
        let d: Value = serde_json::from_slice(&dec.stdout).expect("decoder JSON");
        let counts = &d["counts"];
        let n_in = read_bag(bag(name)).unwrap().topic_counts()["/uav/pose"];
        assert_eq!(
            counts["/uav/pose"].as_u64(),
            Some(n_in),
            "{name}: inputs copied: {d}"
        );
        let n_fc = counts["/uav/forecast"].as_u64().unwrap();
        assert!(n_fc > 20, "{name}: {d}");
        // Once the input ends the obstacle goes stale, as in the live node: one `stale`
        // forecast (no path) beside the paths.
        assert_eq!(d["statuses"]["stale"], 1, "{name}: {d}");
        assert_eq!(
            counts["/uav/predicted_path"].as_u64(),
            Some(n_fc - 1),
            "{name}: {d}"
        );
        assert!(counts["/diagnostics"].as_u64().unwrap() >= 1, "{name}: {d}");
        // ~/debug beside every forecast; ~/forecasts once per round holding the round's newest
        // forecast (one obstacle: at most one per round; a round can hold two refits, so some
        // forecasts are replaced by a newer one of the same round).
        assert_eq!(
            counts["/obstacle_forecaster/debug"].as_u64(),
            Some(n_fc),
            "{name}: {d}"
        );
        let n_arr = counts["/obstacle_forecaster/forecasts"].as_u64().unwrap();
        assert_eq!(d["array_forecasts"].as_u64(), Some(n_arr), "{name}: {d}");
        assert!(n_arr <= n_fc && n_arr * 10 >= n_fc * 8, "{name}: {d}");
        // Markers as the node's markers task publishes them: one MarkerArray per round that
        // drew (or deleted) something, i.e. per round with a forecast.
        assert_eq!(
            counts["/obstacle_forecaster/markers"].as_u64(),
            Some(n_arr),
            "{name}: {d}"
        );
        assert_eq!(d["arrays_unique"], true, "{name}: {d}");
        assert_eq!(d["arrays_match"], true, "{name}: {d}");
        assert_eq!(d["debug_ids"], serde_json::json!(["uav"]), "{name}: {d}");
        assert!(d["with_hypotheses"].as_u64().unwrap() > 0, "{name}: {d}");
        assert_eq!(d["non_finite"], 0, "{name}: {d}");
        assert_eq!(d["shapes_ok"], true, "{name}: {d}");
        // Default horizon 2 s at 0.1 s: 20 poses per path.
        assert_eq!(d["path_lengths"], serde_json::json!([20]), "{name}: {d}");
    }
}

/// The bag's /uav/pose samples as eval sees a CSV of them (t = stamp in s).
fn bag_track(name: &str) -> Track {
    let b = read_bag(bag(name)).unwrap();
    let samples: Vec<Sample> = b
        .messages_on("/uav/pose")
        .map(|m| {
            let p: PoseStamped = decode_cdr(&m.data).unwrap();
            let t = p.header.stamp.to_nanos() as f64 * 1e-9;
            Sample::new(t, p.pose.position.to_array())
        })
        .collect();
    Track {
        name: name.into(),
        samples,
        dropped: 0,
    }
}

#[test]
fn replayed_error_equals_eval_on_the_same_samples() {
    for name in BAGS {
        for &method in METHODS {
            // eval's horizon protocol scores on a 0.05 s grid every 0.1 s over 2 s: same settings.
            let ros = RosArgs::parse(&[
                "--ros-args",
                "-p",
                "time_step:=0.05",
                "-p",
                "prediction_period:=0.1",
            ])
            .unwrap();
            let (settings, auto) = settings_for(&bag(name), &[], &ros).unwrap();
            let factory = settings.factory(method).unwrap();
            let opts = ReplayOptions {
                out: None,
                pace: Pace::Fast,
                truth: Truth::Input,
                progress: false,
                eval_schedule: true,
                keep: false,
            };
            let rep = replay(&bag(name), &settings, auto, factory, &opts).unwrap();
            assert_eq!(rep.obstacles.len(), 1);
            let r = &rep.obstacles[0];
            assert!(r.all_finite);
            let setup = Setup::new(settings.engine.clone());
            let eval = obstacle_forecaster::eval::evaluate(
                name,
                &[bag_track(name)],
                &[method.into()],
                Protocol::Horizon,
                &Options::default(),
                &setup,
                false,
            )
            .unwrap();
            let e = &eval.results[0].summary;
            let s = &r.summary;
            assert_eq!(s.cycles, e.cycles, "{name} {method:?}: cycles");
            assert!(s.cycles > 20);
            for (what, a, b) in [
                ("rmse", s.rmse, e.rmse),
                ("ade", s.ade, e.ade),
                ("fde", s.fde, e.fde),
                ("ade_1", s.ade_1, e.ade_1),
                ("fde_1", s.fde_1, e.fde_1),
                ("coverage90", s.coverage90, e.coverage90),
            ] {
                let (a, b) = (a.unwrap(), b.unwrap());
                assert!(
                    (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
                    "{name} {method:?} {what}: replay {a} vs eval {b}"
                );
            }
            assert_eq!(s.fallbacks, e.fallbacks, "{name} {method:?}: fallbacks");
        }
    }
}

//! Live interop: the node against real ROS 2 Jazzy peers, over real DDS, in a network namespace
//! that has only loopback (`unshare -n`, `ip link set lo up`; nothing reaches a real interface).
//!
//! - rclpy (PyPI wheels ros-jazzy-*, Fast DDS) publishes the simulator's UAV take-off + circle at
//!   50 Hz on /uav/pose (reliable) and /uav2/pose (best effort), subscribes to the predicted paths and
//!   the markers, and reads / sets parameters with rclpy's parameter client;
//! - Python `cyclonedds` reads /uav/forecast, /obstacle_forecaster/forecasts and
//!   /obstacle_forecaster/debug with its own structs of the same DDS type names;
//! - the node is stopped with SIGTERM and must exit 0 with its summary written.
//!
//! Every process is stopped by PID (tests/interop/run_interop.py; the namespace's own process by
//! this test on timeout). Needs root (`unshare -n`), `ip`, python3 with venv and PyPI access: fails
//! loudly otherwise.

mod common;

use serde_json::Value;
use std::process::Command;
use std::time::Duration;

#[test]
fn node_interoperates_with_rclpy_and_cyclonedds_on_loopback() {
    common::require_netns_tools();
    let python = common::venv("ros-jazzy-peers", common::INTEROP_PEERS);
    let work = common::tempdir();
    let w = work.path();
    let sim = w.join("sim");
    common::run_ok(
        Command::new(common::bin())
            .args([
                "simulate",
                "--scenario",
                "uav_takeoff_circle",
                "--csv",
                "--out",
            ])
            .arg(&sim),
        "simulate",
    );
    let interop = common::repo().join("tests/interop");
    let out = w.join("result.json");
    let script = format!(
        "ip link set lo up; exec {py} {dir}/run_interop.py --node {bin} --params {dir}/interop_params.yaml \
         --measured {sim}/uav_pose.csv --truth {sim}/uav_pose_truth.csv --work {w} --out {out} --timeout 90",
        py = python.display(),
        dir = interop.display(),
        bin = common::bin().display(),
        sim = sim.display(),
        w = w.display(),
        out = out.display(),
    );
    let status = common::run_in_netns(&script, Duration::from_secs(180));
    assert!(
        status.is_some_and(|s| s.success()),
        "interop run failed or timed out: {status:?}"
    );
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("result.json")).unwrap();
    let ctx = serde_json::to_string_pretty(&r).unwrap();
    println!("{ctx}");

    // Clean shutdown on SIGTERM, with the summary written.
    assert_eq!(r["node_exit"], 0, "{ctx}");
    assert!(
        r["summary"]["published"].as_u64().unwrap_or(0) > 50,
        "{ctx}"
    );
    assert_eq!(r["summary"]["publish_errors"], 0, "{ctx}");

    // rclpy sees the paths of both inputs (reliable and best-effort publishers), at the refit rate.
    let u = &r["uav_peer"]["uav"];
    // Rates: the peer receives every forecast the node makes (all but possibly the last ones,
    // made after it stopped listening). prediction_period 0.1 s caps the rate at 10 Hz; the
    // engine's debug build (what `cargo test` runs) on 2 shared cores takes 0.05-4 s per fit, so
    // the rate itself only has a floor of 1 Hz here (the release build refits at 8-9 Hz with 100
    // obstacles on one core, docs/node_benchmark.md).
    for key in ["uav", "uav2"] {
        let got = r["uav_peer"][key]["count"].as_u64().unwrap();
        let made = r["summary"]["obstacles"][key]["refits"].as_u64().unwrap();
        assert!(
            got >= 20 && got + (made / 10).max(5) >= made,
            "{key}: peer got {got} of {made} paths: {ctx}"
        );
        let rate = r["uav_peer"][key]["rate_hz"].as_f64().unwrap();
        assert!(
            (1.0..=11.0).contains(&rate),
            "{key}: path rate {rate} Hz: {ctx}"
        );
    }
    assert_eq!(r["summary"]["queue_drops"], 0, "no input backlog: {ctx}");
    assert_eq!(u["stamps_increasing"], true, "{ctx}");
    // Bad inputs on /uav2/pose (NaN every 25th, repeated stamp every 40th): dropped and counted,
    // never published.
    let c2 = &r["summary"]["obstacles"]["uav2"];
    assert!(c2["non_finite"].as_u64().unwrap() >= 20, "{ctx}");
    assert!(c2["duplicate_time"].as_u64().unwrap() >= 10, "{ctx}");
    assert_eq!(r["summary"]["obstacles"]["uav"]["non_finite"], 0, "{ctx}");
    for key in ["uav", "uav2"] {
        assert_eq!(r["uav_peer"][key]["non_finite"], 0, "{ctx}");
    }
    assert_eq!(u["frames"], serde_json::json!(["map"]), "{ctx}");
    // Forecasts track the truth: the pose 0.5 s ahead is far closer to the truth than holding.
    let (e, hold) = (
        u["err_0_5s_mean"].as_f64().unwrap(),
        u["hold_err_0_5s_mean"].as_f64().unwrap(),
    );
    assert!(u["scored"].as_u64().unwrap() >= 20, "{ctx}");
    assert!(
        e < 0.3 && e < 0.75 * hold,
        "error at 0.5 s {e} m vs hold {hold} m: {ctx}"
    );
    let m = &r["uav_peer"]["markers"];
    assert!(m["count"].as_u64().unwrap() > 20, "{ctx}");
    assert_eq!(m["namespaces"], serde_json::json!(["uav", "uav2"]), "{ctx}");
    assert_eq!(
        m["types"],
        serde_json::json!([2, 4]),
        "SPHERE and LINE_STRIP: {ctx}"
    );

    // Parameters through rclpy's parameter client: read, set at run time (paths get shorter at the
    // next refit), and a start-only parameter refused.
    let p = &r["uav_peer"]["param"];
    assert!(
        p["listed"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n == "horizon"),
        "{ctx}"
    );
    assert_eq!(p["before"], serde_json::json!([2.0, 0.1]), "{ctx}");
    assert_eq!(
        p["topics"],
        serde_json::json!(["/uav/pose", "/uav2/pose"]),
        "{ctx}"
    );
    assert_eq!(p["set_horizon"], serde_json::json!([true]), "{ctx}");
    assert_eq!(p["set_topics"][0][0], false, "{ctx}");
    assert_eq!(p["after"], serde_json::json!([1.0]), "{ctx}");
    assert!(
        u["lengths_before_set"]
            .as_array()
            .unwrap()
            .contains(&serde_json::json!(20)),
        "{ctx}"
    );
    // Takes effect at each obstacle's next refit: after the set, the first 10-pose path is
    // followed only by 10-pose paths (a fit already running may still end with 20).
    for key in ["uav", "uav2"] {
        assert_eq!(r["uav_peer"][key]["switched_to_10"], true, "{key}: {ctx}");
        assert!(
            r["uav_peer"][key]["paths_after_set"].as_u64().unwrap() >= 5,
            "{key}: {ctx}"
        );
    }

    // The independent Cyclone DDS peer decoded valid forecasts.
    assert_eq!(r["confirmed"], true, "{ctx}");
    let f = &r["forecast_peer"];
    assert!(f["received"].as_u64().unwrap() >= 10, "{ctx}");
    assert_eq!(f["n_problems"], 0, "{ctx}");
    // Planner-side content: blended forecasts carry their candidate paths.
    assert!(f["with_hypotheses"].as_u64().unwrap() >= 1, "{ctx}");
    // ~/forecasts: one message per refit round with each obstacle at most once, all valid.
    assert!(f["arrays"].as_u64().unwrap() >= 10, "{ctx}");
    assert_eq!(f["array_ids"], serde_json::json!(["uav", "uav2"]), "{ctx}");
    assert_eq!(f["n_array_problems"], 0, "{ctx}");
    // ~/debug: an entry beside every forecast of both obstacles, the model text among them.
    assert!(f["debug"].as_u64().unwrap() >= 20, "{ctx}");
    assert_eq!(f["debug_ids"], serde_json::json!(["uav", "uav2"]), "{ctx}");
    assert_eq!(f["n_debug_problems"], 0, "{ctx}");
    assert!(f["debug_with_model"].as_u64().unwrap() >= 1, "{ctx}");
}

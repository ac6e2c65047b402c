//! Live accuracy on the wire: an rclpy peer publishes a steady circle (radius 3 m, 0.8 rad/s,
//! 1 cm noise, 50 Hz) to the node over real DDS, in a network namespace that has only loopback,
//! and scores the end point (≥ 1.9 s ahead) of every `/c1/predicted_path` received after 10 s
//! against the exact circle (tests/interop/circle_peer.py, which starts and stops the node by PID).
//! The node may use one CPU (`--node-cpus 0`), so its forecasts run in place on the runtime
//! thread; every other live test runs it on all CPUs (forecasts on the blocking pool).
//! Needs root (`unshare -n`), `ip`, python3 with venv and PyPI access: fails loudly otherwise.

mod common;

use serde_json::Value;
use std::time::Duration;

#[test]
fn a_live_circle_is_forecast_within_15_cm_two_seconds_ahead() {
    let python = common::venv("ros-jazzy-peers", common::INTEROP_PEERS);
    let work = common::tempdir();
    let w = work.path();
    let out = w.join("circle.json");
    let script = format!(
        "ip link set lo up; exec {py} {peer} --node {bin} --work {w} --out {out} --node-cpus 0",
        py = python.display(),
        peer = common::repo()
            .join("tests/interop/circle_peer.py")
            .display(),
        bin = common::bin().display(),
        w = w.display(),
        out = out.display(),
    );
    let status = common::run_in_netns(&script, Duration::from_secs(120));
    let log = std::fs::read_to_string(w.join("node.log")).unwrap_or_default();
    assert!(
        status.is_some_and(|s| s.success()),
        "circle peer failed or timed out: {status:?}\n{log}"
    );
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&out).expect("circle.json"))
        .expect("peer JSON");
    println!("{}", serde_json::to_string_pretty(&r).unwrap());
    assert_eq!(r["node_exit"], 0, "{r}\n{log}");
    assert!(
        log.contains("forecasts run in place on the runtime thread"),
        "pinned to one CPU, the node should fit in place: {log}"
    );
    assert!(r["paths_scored"].as_u64().unwrap_or(0) >= 50, "{r}\n{log}");
    assert!(r["median_lead_s"].as_f64().unwrap() >= 1.9, "{r}");
    let med = r["median_end_error_m"].as_f64().unwrap();
    assert!(med <= 0.15, "median end-point error {med} m: {r}");
}

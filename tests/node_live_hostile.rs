//! Hostile input on the wire: one topic carries hostile samples while another carries a clean
//! circle, and nothing the node publishes balloons, leaks or loses accuracy.
//!
//! An rclpy peer (tests/interop/hostile_peer.py) runs two phases in a loopback-only network
//! namespace, each with its own node: `clean` (a circle on /c1/pose, a slow line on /h1/pose) and
//! `hostile` (the same circle; on /h1/pose the line interleaved with 1e300 and NaN coordinates,
//! 1 km teleports, far-future and last-representable stamps, a 64 KB frame_id and a frame switch
//! every 3 s). It records the serialized size of every message on every topic the node publishes
//! (raw CDR through Cyclone DDS) and checks the numbers and stamps of the standard ones. Checks:
//! - the circle's median end-point error (≥ 1.9 s ahead) stays within 15 cm and within 5 cm of
//!   the clean phase's, its 90th percentile within 10 cm of the clean one's;
//! - per topic, no message of the hostile phase is more than 1 KB larger than the largest of the
//!   clean phase;
//! - the node's log (stdout + stderr) and its /rosout stay under 100 lines per minute, and no
//!   line echoes the 64 KB frame_id (none over 4 KB; /rosout messages under 1 KB);
//! - no published number is non-finite or beyond max_position, no stamp far from the clock;
//! - every hostile class reached the node and was counted.
//!
//! Needs root (`unshare -n`), `ip`, python3 with venv and PyPI access: fails loudly otherwise.

mod common;

use obstacle_forecaster::msgs::encode_cdr;
use obstacle_forecaster::msgs::geometry_msgs::Point;
use obstacle_forecaster::msgs::obstacle_forecast::{ForecastHypothesis, ObstacleForecast};
use serde_json::Value;
use std::time::Duration;

/// The interop peers plus the diagnostics messages (decoded by the peer).
fn peers() -> Vec<&'static str> {
    let mut p = common::INTEROP_PEERS.to_vec();
    p.push("ros-jazzy-diagnostic-msgs==5.3.6");
    p
}

/// Lines per minute of `count` lines over `seconds`.
fn per_minute(count: &Value, seconds: &Value) -> f64 {
    count.as_f64().unwrap() / (seconds.as_f64().unwrap() / 60.0)
}

#[test]
fn hostile_samples_on_one_topic_leave_the_wire_bounded_and_the_other_obstacle_accurate() {
    common::require_netns_tools();
    let python = common::venv("ros-jazzy-hostile", &peers());
    let work = common::tempdir();
    let w = work.path();
    let out = w.join("hostile.json");
    let script = format!(
        "ip link set lo up; exec {py} {peer} --node {bin} --work {w} --out {out}",
        py = python.display(),
        peer = common::repo()
            .join("tests/interop/hostile_peer.py")
            .display(),
        bin = common::bin().display(),
        w = w.display(),
        out = out.display(),
    );
    let status = common::run_in_netns(&script, Duration::from_secs(200));
    let text = std::fs::read_to_string(&out).unwrap_or_default();
    assert!(
        status.is_some_and(|s| s.success()),
        "hostile peer failed or timed out: {status:?}\n{text}"
    );
    let r: Value = serde_json::from_str(&text).expect("peer JSON");
    let (clean, hostile) = (&r["clean"], &r["hostile"]);
    let brief = |p: &Value| {
        let mut p = p.clone();
        p.as_object_mut().unwrap().remove("summary");
        serde_json::to_string_pretty(&p).unwrap()
    };
    println!("clean: {}\nhostile: {}", brief(clean), brief(hostile));
    for (name, p) in [("clean", clean), ("hostile", hostile)] {
        assert_eq!(p["matched"], true, "{name}: {}", brief(p));
        assert_eq!(p["node_exit"], 0, "{name}: {}", brief(p));
        assert_eq!(p["problems"], Value::Array(vec![]), "{name}: {}", brief(p));
        assert!(
            p["circle_scored"].as_u64().unwrap_or(0) >= 50,
            "{name}: {}",
            brief(p)
        );
    }
    // Every hostile class reached the node and was counted.
    let h1 = &hostile["summary"]["obstacles"]["h1"];
    for key in [
        "implausible",
        "non_finite",
        "teleports",
        "bad_stamps",
        "long_frame_ids",
        "frame_resets",
    ] {
        assert!(h1[key].as_u64().unwrap_or(0) > 0, "h1 `{key}` is 0: {h1}");
    }
    // The clean obstacle keeps its accuracy.
    let f = |p: &Value, k: &str| p[k].as_f64().unwrap();
    let (med, med0) = (f(hostile, "circle_median_m"), f(clean, "circle_median_m"));
    let (p90, p900) = (f(hostile, "circle_p90_m"), f(clean, "circle_p90_m"));
    assert!(med <= 0.15, "median end-point error {med} m");
    assert!(med <= med0 + 0.05, "median {med} m, clean {med0} m");
    assert!(p90 <= p900 + 0.10, "p90 {p90} m, clean {p900} m");
    // No message grows by more than 1 KB over its clean size, beyond the candidate paths a
    // forecast carries when the engine blends (up to MAX_HYPOTHESES of them, each one position
    // per step: 20 at the default horizon 2 s and time_step 0.1 s), whose number varies with the
    // timing of the fits also for a clean obstacle.
    let hypothesis = encode_cdr(&ForecastHypothesis {
        kind: ForecastHypothesis::KIND_MODEL,
        weight: 1.0,
        positions: vec![Point::default(); 20],
    })
    .len()
        - 4;
    let hypotheses = |ty: &Value, per_message: usize| match ty.as_str() {
        Some("obstacle_forecaster_msgs/msg/ObstacleForecast") => per_message,
        Some("obstacle_forecaster_msgs/msg/ObstacleForecastArray") => 2 * per_message,
        _ => 0,
    };
    let topics = hostile["topics"].as_object().unwrap();
    for (topic, h) in topics {
        let c = &clean["topics"][topic];
        let (hn, cn) = (
            h["count"].as_u64().unwrap(),
            c["count"].as_u64().unwrap_or(0),
        );
        assert!(
            cn > 0 && hn > 0,
            "{topic}: {cn} clean and {hn} hostile messages"
        );
        let (hb, cb) = (
            h["max_bytes"].as_u64().unwrap(),
            c["max_bytes"].as_u64().unwrap(),
        );
        let slack = hypotheses(&h["type"], ObstacleForecast::MAX_HYPOTHESES * hypothesis) as u64;
        assert!(
            hb <= cb + 1024 + slack,
            "{topic}: largest message {hb} bytes, clean {cb} bytes (+ {slack} for hypotheses)"
        );
    }
    // The log stays readable.
    let lines = per_minute(&hostile["log_lines"], &hostile["node_run_s"]);
    assert!(
        lines < 100.0,
        "{lines:.0} log lines per minute:\n{}",
        hostile["log_tail"]
    );
    assert!(hostile["log_max_line"].as_u64().unwrap() < 4096);
    let rosout = per_minute(&hostile["rosout_count"], &hostile["node_run_s"]);
    assert!(
        rosout < 100.0,
        "{rosout:.0} /rosout lines per minute: {}",
        hostile["rosout_warnings"]
    );
    assert!(hostile["rosout_max_len"].as_u64().unwrap() < 1024);
}

//! Live checks of the node's runtime against rclpy (PyPI wheels ros-jazzy-*, Fast DDS), each in
//! its own network namespace that has only loopback (`unshare -n`, `ip link set lo up`):
//!
//! - simulation time: `/clock` at 0.25x real time, then paused for 3 s: nothing goes stale, and
//!   refits follow `prediction_period` in simulation time;
//! - `/rosout`: a frame switch is a warning there, with the node's name, file, function and line;
//! - two instances with different names publish distinct diagnostics;
//! - a name already in the graph (an rclpy node, or a running instance) is refused at start;
//! - a clock that starts again (a bag played in a loop with `--clock`): one `stale`, and the second
//!   lap is forecast as the first;
//! - a bag played into the node at its rate (with `/clock`) and the same bag through `replay`,
//!   with the same parameters, publish the same forecasts on the same topics.
//!
//! The peer script (tests/interop/live_checks.py) stops every process it starts by PID; this test
//! stops the namespace's process by PID on timeout. Needs root (`unshare -n`), `ip`, python3 with
//! venv and PyPI access: fails loudly otherwise.

mod common;

use serde_json::Value;

const NS: i64 = 1_000_000_000;

/// The live-versus-replay case runs alone (write), the other cases side by side (read). Its live
/// node installs each identification when its `SCHED_IDLE` thread finishes, replay before the next
/// message: the two agree while the threads keep up with the samples, which the other cases'
/// nodes and peers on the same two cores would prevent.
static ALONE: std::sync::RwLock<()> = std::sync::RwLock::new(());

/// Runs one case of live_checks.py in a loopback-only namespace; returns its JSON result.
fn run_case(case: &str) -> Value {
    let _side_by_side = ALONE.read().unwrap_or_else(|e| e.into_inner());
    common::run_live_case("live_checks.py", case).0
}

fn short(r: &Value) -> String {
    let mut r = r.clone();
    if let Some(p) = r.get_mut("peer").and_then(|p| p.as_object_mut()) {
        for k in ["paths", "diagnostics", "logs", "arrays"] {
            if let Some(v) = p.get_mut(k).and_then(|v| v.as_array_mut()) {
                let n = v.len();
                v.truncate(8);
                v.push(Value::from(format!("… {n} in all")));
            }
        }
    }
    serde_json::to_string_pretty(&r).unwrap()
}

#[test]
fn sim_time_paused_clock_stops_staleness_and_refits_follow_sim_time() {
    let r = run_case("sim_time");
    let ctx = short(&r);
    let p = &r["peer"];
    assert_eq!(p["matched"], true, "{ctx}");
    assert_eq!(r["exit_sim"], 0, "{ctx}");
    // The 3 s pause (no pose, clock frozen) exceeds stale_timeout 1 s of wall time: on the wall
    // clock the obstacle would go stale; on simulation time no time passed.
    assert_eq!(r["summary_sim"]["stale"], 0, "{ctx}");
    assert_eq!(r["summary_sim"]["obstacles"]["sim"]["gaps"], 0, "{ctx}");
    let paths = p["paths"].as_array().unwrap();
    let stamps = |phase: &str| -> Vec<i64> {
        paths
            .iter()
            .filter(|x| x["phase"] == phase)
            .map(|x| x["stamp"].as_i64().unwrap())
            .collect()
    };
    let (run, pause, resumed) = (stamps("run"), stamps("pause"), stamps("resumed"));
    // Paths carry simulation-time stamps (the clock started at 100 s).
    for s in run.iter().chain(&resumed) {
        assert!((100 * NS..200 * NS).contains(s), "stamp {s}: {ctx}");
    }
    // Nothing new during the pause (at most a fit that was running when it began).
    assert!(pause.len() <= 1, "{ctx}");
    // Forecasts continue after the pause, from newer samples.
    let resume = p["resume_sim_ns"].as_i64().unwrap();
    assert!(resumed.len() >= 10, "{ctx}");
    assert!(resumed.iter().all(|&s| s >= resume - NS / 10), "{ctx}");
    // Refits follow prediction_period 0.1 s of simulation time: about 10 per simulated second
    // (on the wall clock, with samples every 0.08 s of wall time, about 10 per wall second, i.e.
    // 40 per simulated second).
    for (name, s) in [("run", &run), ("resumed", &resumed)] {
        let span = (s.last().unwrap() - s.first().unwrap()) as f64 / NS as f64;
        let per_sim_s = (s.len() - 1) as f64 / span;
        assert!(
            (7.0..=11.0).contains(&per_sim_s),
            "{name}: {per_sim_s} paths per simulated second: {ctx}"
        );
    }
    // The diagnostics stamp follows /clock too, and its period runs on it: none during the pause.
    let diags = p["diagnostics"].as_array().unwrap();
    assert!(diags.len() >= 5, "{ctx}");
    for d in diags {
        let s = d["stamp"].as_i64().unwrap();
        assert!(s == 0 || (100 * NS..200 * NS).contains(&s), "{ctx}");
    }
    assert!(
        diags.iter().filter(|d| d["phase"] == "pause").count() <= 1,
        "{ctx}"
    );
}

#[test]
fn frame_switch_is_a_warning_on_rosout() {
    let r = run_case("rosout");
    let ctx = short(&r);
    assert_eq!(r["peer"]["matched"], true, "{ctx}");
    assert_eq!(r["peer"]["switched"], true, "{ctx}");
    assert_eq!(r["exit_rosout"], 0, "{ctx}");
    let logs = r["peer"]["logs"].as_array().unwrap();
    let warn = logs
        .iter()
        .find(|l| {
            l["msg"]
                .as_str()
                .unwrap()
                .contains("frame_id changed from `map` to `odom`")
        })
        .unwrap_or_else(|| panic!("no frame switch on /rosout: {ctx}"));
    assert_eq!(warn["level"], 30, "WARN: {ctx}");
    // rcl's logger name of the node /live/fc_rosout.
    assert_eq!(warn["name"], "live.fc_rosout", "{ctx}");
    assert!(
        warn["file"].as_str().unwrap().ends_with("runner.rs"),
        "{ctx}"
    );
    assert!(
        warn["function"].as_str().unwrap().contains("runner"),
        "{ctx}"
    );
    assert!(warn["line"].as_u64().unwrap() > 0, "{ctx}");
    // Stamped on the host clock (no use_sim_time here).
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as i64;
    let s = warn["stamp"].as_i64().unwrap();
    assert!((now - 300 * NS..=now).contains(&s), "{ctx}");
    // Nothing below the default level (info) is published.
    assert!(
        logs.iter().all(|l| l["level"].as_u64().unwrap() >= 20),
        "{ctx}"
    );
}

#[test]
fn two_instances_publish_distinct_diagnostics() {
    let r = run_case("two_names");
    let ctx = short(&r);
    assert_eq!(r["peer"]["matched"], true, "{ctx}");
    assert_eq!(r["exit_a"], 0, "{ctx}");
    assert_eq!(r["exit_b"], 0, "{ctx}");
    let arrays = r["peer"]["arrays"].as_array().unwrap();
    let names: std::collections::BTreeSet<String> = arrays
        .iter()
        .flat_map(|a| a.as_array().unwrap())
        .map(|s| s["name"].as_str().unwrap().to_string())
        .collect();
    // One entry per obstacle (`<node>: <id>`) and the node's own (`<node>`).
    assert_eq!(
        names,
        ["/fc_a", "/fc_a: uav", "/fc_b", "/fc_b: uav"]
            .into_iter()
            .map(String::from)
            .collect(),
        "{ctx}"
    );
    // Each array comes from one instance only.
    for a in arrays {
        let n: std::collections::BTreeSet<&str> = a
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["name"].as_str().unwrap().split(": ").next().unwrap())
            .collect();
        assert_eq!(n.len(), 1, "{ctx}");
    }
    // A circling target gets the engine's normal output (model, or its blend with the
    // fallbacks): OK, never WARN once forecasting.
    for who in ["/fc_a: uav", "/fc_b: uav"] {
        let last = arrays
            .iter()
            .flat_map(|a| a.as_array().unwrap())
            .filter(|s| s["name"] == who)
            .last()
            .unwrap();
        assert_eq!(last["level"], 0, "{who}: {ctx}");
    }
}

#[test]
fn a_node_name_already_in_the_graph_is_refused_at_start() {
    let r = run_case("same_name");
    let p = &r["peer"];
    let ctx = serde_json::to_string_pretty(p).unwrap();
    // Against an rclpy node of the same name: a non-zero exit of its own, within the bounded
    // discovery wait (plus start-up), naming the name and the way out.
    let code = p["vs_rclpy_exit"].as_i64();
    assert!(code.is_some_and(|c| c != 0), "{ctx}");
    assert!(p["vs_rclpy_s"].as_f64().unwrap() < 10.0, "{ctx}");
    let log = p["vs_rclpy_log"].as_str().unwrap();
    assert!(
        log.contains("`/obstacle_forecaster` is already running") && log.contains("__node:="),
        "{ctx}"
    );
    // Two of ours: the later one refuses, the first keeps running and stops cleanly.
    assert!(p["second_exit"].as_i64().is_some_and(|c| c != 0), "{ctx}");
    assert!(
        p["second_log"]
            .as_str()
            .unwrap()
            .contains("`/live/fc_dup` is already running"),
        "{ctx}"
    );
    assert_eq!(p["first_running"], true, "{ctx}");
    assert_eq!(p["first_exit"], 0, "{ctx}");
    assert!(
        !p["first_log"].as_str().unwrap().contains("already running"),
        "{ctx}"
    );
}

#[test]
fn a_bag_played_live_and_replayed_publishes_the_same_forecasts_on_the_same_topics() {
    use obstacle_forecaster::msgs::decode_cdr;
    use obstacle_forecaster::msgs::nav_msgs::Path;
    use std::collections::{BTreeMap, BTreeSet};

    let alone = ALONE.write().unwrap_or_else(|e| e.into_inner());
    let (r, work) = common::run_live_case("live_checks.py", "replay_live");
    drop(alone);
    let ctx = short(&r);
    let p = &r["peer"];
    assert_eq!(p["simulate_exit"], 0, "{ctx}");
    assert_eq!(p["matched"], true, "{ctx}");
    assert_eq!(r["exit_replay"], 0, "{ctx}");
    // The same bag through `replay`, with the node's parameters.
    let out = work.path().join("replayed");
    let params: Vec<String> = p["params"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    common::run_ok(
        std::process::Command::new(common::bin())
            .arg("replay")
            .arg(work.path().join("bag"))
            .arg("--fast")
            .arg("--out")
            .arg(&out)
            .arg("--ros-args")
            .args(&params),
        "replay",
    );
    let bag = obstacle_forecaster::bag::read_bag(&out).unwrap();
    let replayed: BTreeMap<i64, Vec<[f64; 3]>> = bag
        .messages_on("/uav/predicted_path")
        .map(|m| {
            let path = decode_cdr::<Path>(&m.data).unwrap();
            let pts = path
                .poses
                .iter()
                .map(|q| [q.pose.position.x, q.pose.position.y, q.pose.position.z])
                .collect();
            (path.header.stamp.to_nanos(), pts)
        })
        .collect();
    // Every live path: its stamp among the replayed ones, with the same positions.
    let live = p["paths"].as_array().unwrap();
    assert!(live.len() >= 100, "{} live paths\n{ctx}", live.len());
    let (mut found, mut same) = (0, 0);
    for l in live {
        let Some(rp) = replayed.get(&l["stamp"].as_i64().unwrap()) else {
            continue;
        };
        found += 1;
        let lp = l["p"].as_array().unwrap();
        let close = lp.len() == rp.len()
            && lp
                .iter()
                .zip(rp)
                .all(|(a, b)| (0..3).all(|i| (a[i].as_f64().unwrap() - b[i]).abs() <= 1e-6));
        same += close as usize;
    }
    let n = live.len();
    eprintln!(
        "{n} live paths: {found} stamps replayed, {same} with the same positions; {} replayed",
        replayed.len()
    );
    assert!(
        found * 10 >= n * 9 && same * 10 >= n * 9,
        "{found} of {n} live path stamps replayed, {same} with the same positions \
         ({} replayed)\n{ctx}",
        replayed.len()
    );
    // The same output topics, with the same types.
    let inputs = ["/uav/pose", "/uav/pose_truth"];
    let out_topics: BTreeSet<(String, String)> = bag
        .channels
        .iter()
        .filter(|c| !inputs.contains(&c.topic.as_str()))
        .map(|c| (c.topic.clone(), c.schema_name.clone()))
        .collect();
    let live_topics: BTreeSet<(String, String)> = p["topics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| (t[0].as_str().unwrap().into(), t[1].as_str().unwrap().into()))
        .filter(|(t, _): &(String, String)| t != "/rosout" && t != "/parameter_events")
        .collect();
    assert_eq!(out_topics, live_topics, "{ctx}");
}

#[test]
fn a_bag_played_in_a_loop_is_forecast_on_every_lap() {
    let r = run_case("clock_loop");
    let ctx = short(&r);
    let p = &r["peer"];
    assert_eq!(p["matched"], true, "{ctx}");
    assert_eq!(r["exit_loop"], 0, "{ctx}");
    let paths = p["paths"].as_array().unwrap();
    let lap = |k: i64| paths.iter().filter(|x| x["lap"] == k).count();
    eprintln!("paths: lap 1 {}, lap 2 {}", lap(1), lap(2));
    // About 10 paths per second of each 4 s lap: the second lap's samples (stamps that start
    // again) are taken after one stale notice resets the history.
    assert!(lap(1) >= 30, "{ctx}");
    assert!(lap(2) >= 30, "{ctx}");
    assert_eq!(r["summary_loop"]["stale"], 1, "{ctx}");
}

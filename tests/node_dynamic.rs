//! Live checks of obstacles that come and go (`obstacle_topic_pattern`) and of sharding
//! (`shard_count` / `shard_index`) against rclpy (PyPI wheels ros-jazzy-*, Fast DDS), each in its
//! own network namespace that has only loopback (`unshare -n`, `ip link set lo up`):
//!
//! - topics appearing 5 s after the node started are picked up through the pattern and forecast;
//!   decoys (a deeper topic, a matching name of another type) are not; a topic whose publisher
//!   leaves goes stale, then is freed (its diagnostics entry goes, the node's `tracked_obstacles`
//!   drops, the log says so in that order), and is picked up again when it comes back;
//! - two instances with `shard_count: 2` (one with the fixed list, one with the pattern) split 20
//!   obstacles exactly: each is forecast, reported and published by one instance, the one its
//!   stable hash names.
//!
//! The peer script (tests/interop/dynamic_checks.py) stops every process it starts by PID; the
//! namespace's process is stopped by PID on timeout. Needs root (`unshare -n`), `ip`, python3
//! with venv and PyPI access: fails loudly otherwise.

mod common;

use obstacle_forecaster::node::shard::Shard;
use serde_json::Value;
use std::collections::BTreeSet;

fn short(r: &Value) -> String {
    let mut r = r.clone();
    if let Some(d) = r["peer"]
        .get_mut("diagnostics")
        .and_then(|v| v.as_array_mut())
    {
        let n = d.len();
        let keep: Vec<Value> = d.iter().rev().take(6).rev().cloned().collect();
        *d = keep;
        d.push(Value::from(format!("… {n} in all")));
    }
    serde_json::to_string_pretty(&r).unwrap()
}

/// `tracked_obstacles` of node `name` in each diagnostics array, with the array's time, s.
fn tracked(diags: &[Value], name: &str) -> Vec<(f64, u64)> {
    diags
        .iter()
        .filter_map(|d| {
            let s = d["statuses"]
                .as_array()?
                .iter()
                .find(|s| s["name"] == name)?;
            let n = s["values"]["tracked_obstacles"].as_str()?.parse().ok()?;
            Some((d["t"].as_f64()?, n))
        })
        .collect()
}

fn all_names(diags: &[Value]) -> BTreeSet<String> {
    diags
        .iter()
        .flat_map(|d| d["statuses"].as_array().unwrap().iter())
        .map(|s| s["name"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn pattern_picks_up_late_topics_and_frees_vanished_ones() {
    let (r, work) = common::run_live_case("dynamic_checks.py", "pattern");
    let ctx = short(&r);
    let p = &r["peer"];
    let log = std::fs::read_to_string(work.path().join("node_dyn.log")).unwrap_or_default();
    assert_eq!(r["exit_dyn"], 0, "{ctx}");
    let diags = p["diagnostics"].as_array().unwrap();
    let counts = tracked(diags, "/fc_dyn");
    println!(
        "topics published at {:.2} s; all forecast {:.2} s later; dyn_c freed {:.2} s after its \
         publisher left; forecast again {:.2} s after it came back; tracked_obstacles over time: {:?}",
        p["published_at_s"].as_f64().unwrap_or(f64::NAN),
        p["up_s"].as_f64().unwrap_or(f64::NAN),
        p["freed_after_s"].as_f64().unwrap_or(f64::NAN),
        p["back_s"].as_f64().unwrap_or(f64::NAN),
        counts.iter().map(|c| c.1).collect::<Vec<_>>()
    );
    let published_at = p["published_at_s"].as_f64().unwrap();
    assert!(published_at >= 5.0, "{ctx}");
    // Before the topics exist: the node runs and tracks nothing.
    let before: Vec<u64> = counts
        .iter()
        .filter(|(t, _)| *t < published_at)
        .map(|c| c.1)
        .collect();
    assert!(before.len() >= 3, "diagnostics before the topics: {ctx}");
    assert!(before.iter().all(|&n| n == 0), "{ctx}");
    // Then the three pose topics are forecast, and nothing else is tracked.
    for id in ["dyn_a", "dyn_b", "dyn_c"] {
        assert!(
            p["paths_up"][id].as_u64().unwrap() >= 5,
            "{id} not forecast: {ctx}"
        );
        assert_eq!(
            p["forecast_publishers_up"][id],
            serde_json::json!(["/fc_dyn"]),
            "{id}'s /forecast published by {}: {ctx}",
            p["forecast_publishers_up"][id]
        );
    }
    assert!(counts.iter().all(|c| c.1 <= 3), "{ctx}");
    assert!(counts.iter().any(|c| c.1 == 3), "{ctx}");
    let names = all_names(diags);
    let want: BTreeSet<String> = [
        "/fc_dyn",
        "/fc_dyn: dyn_a",
        "/fc_dyn: dyn_b",
        "/fc_dyn: dyn_c",
    ]
    .into_iter()
    .map(String::from)
    .collect();
    assert_eq!(names, want, "decoys must not be tracked: {ctx}");
    // dyn_c's publisher left: stale, then freed (entry gone, tracked 2) while the others go on.
    // (rclpy's graph is no witness of the freed writers: it still lists them after the node
    // dropped them, while a RustDDS participant receives their disposal at once.)
    assert_eq!(p["freed"], true, "{ctx}");
    let gone_at = p["gone_at_s"].as_f64().unwrap();
    let back_at = p["back_at_s"].as_f64().unwrap();
    let between: Vec<u64> = counts
        .iter()
        .filter(|(t, _)| *t > gone_at && *t < back_at)
        .map(|c| c.1)
        .collect();
    assert_eq!(between.last(), Some(&2), "{ctx}");
    for id in ["dyn_a", "dyn_b"] {
        assert!(
            p["paths_after_free"][id].as_u64().unwrap() >= 3,
            "{id} stopped: {ctx}"
        );
    }
    let stale = log
        .find("dyn_c: no ")
        .unwrap_or_else(|| panic!("no stale notice: {log}"));
    let forgotten = log
        .find("`dyn_c`: no publisher on /dyn_c/pose for 2 s: forgotten")
        .unwrap_or_else(|| panic!("not forgotten: {log}"));
    let freed = log
        .find("dyn_c: unsubscribed and freed")
        .unwrap_or_else(|| panic!("not freed: {log}"));
    assert!(stale < freed && forgotten < freed, "{log}");
    assert!(r["summary_dyn"]["stale"].as_u64().unwrap() >= 1, "{ctx}");
    // It comes back: tracked afresh and forecast again.
    assert!(p["paths_back"].as_u64().unwrap() >= 3, "{ctx}");
    assert_eq!(counts.last().map(|c| c.1), Some(3), "{ctx}");
    let summary_ids: BTreeSet<&str> = r["summary_dyn"]["obstacles"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    assert_eq!(
        summary_ids,
        BTreeSet::from(["dyn_a", "dyn_b", "dyn_c"]),
        "{ctx}"
    );
}

#[test]
fn two_shards_split_twenty_obstacles_exactly() {
    let (r, _work) = common::run_live_case("dynamic_checks.py", "shard");
    let ctx = short(&r);
    let p = &r["peer"];
    assert_eq!(r["exit_s0"], 0, "{ctx}");
    assert_eq!(r["exit_s1"], 0, "{ctx}");
    let ids: Vec<String> = (0..20).map(|i| format!("s{i:02}")).collect();
    let mut per = [0usize; 2];
    for id in &ids {
        let index = (0..2)
            .find(|&index| Shard { count: 2, index }.owns(id))
            .unwrap();
        per[index as usize] += 1;
        let owner = format!("/fc_s{index}");
        // Forecast, reported by one instance only, published by that one only.
        assert!(
            p["paths"][id].as_u64().unwrap() >= 3,
            "{id} not forecast: {ctx}"
        );
        assert_eq!(
            p["owners"][id],
            serde_json::json!([owner]),
            "{id} reported by {}: {ctx}",
            p["owners"][id]
        );
        assert_eq!(
            p["forecast_publishers"][id],
            serde_json::json!([owner]),
            "{id}'s /forecast published by {}: {ctx}",
            p["forecast_publishers"][id]
        );
    }
    assert!(per[0] > 0 && per[1] > 0, "{per:?}");
    println!(
        "20 obstacles: {} on /fc_s0 (fixed list), {} on /fc_s1 (pattern); all forecast and reported {:.2} s after \
         the peer started",
        per[0],
        per[1],
        p["up_s"].as_f64().unwrap_or(f64::NAN)
    );
    let reported: BTreeSet<&str> = p["owners"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    assert_eq!(reported.len(), 20, "{ctx}");
    // Each node's own entry counts its share.
    let diags = p["diagnostics"].as_array().unwrap();
    for (index, want) in per.iter().enumerate() {
        let c = tracked(diags, &format!("/fc_s{index}"));
        assert_eq!(c.last().map(|c| c.1 as usize), Some(*want), "{ctx}");
    }
}

//! The interface package msg_schemas/ built by rosidl (colcon + ament_cmake + rosidl from the ROS 2
//! Jazzy wheels on PyPI, `scripts/build_msgs.sh`, cached in target/rosidl), against the node:
//!
//! - the RIHS01 type hash of every message of the package, as rosidl generates it (the build's
//!   `rosidl_generator_type_description` JSON), equals the hash the node's binary reports
//!   (`obstacle_forecaster interfaces --json`) and the `topic_type_hash` the node writes into a bag
//!   (`replay --out`); the bag's other types equal the hashes the message wheels ship. (RustDDS sends
//!   no DDS USER_DATA, so a ROS 2 peer sees no type hash on the wire; these are the node's hashes.)
//! - live, in a loopback-only network namespace: an rclpy peer with the generated Python types
//!   receives the node's `/<id>/forecast`, `~/forecasts` and `~/debug`, and the planner-side example
//!   examples/forecast_consumer.py flags the obstacle that crosses its ego path and clears the one
//!   that passes 2 m outside it (tests/interop/msgs_peer.py);
//! - the example's unit tests (tests/python/forecast_consumer_unit.py) on synthetic messages of the
//!   generated type.
//!
//! Needs root (`unshare -n`), `ip`, python3.11 with venv and its headers, gcc, and PyPI access:
//! fails loudly otherwise.

mod common;

use serde_json::Value;
use std::collections::BTreeMap;
use std::process::Command;
use std::time::Duration;

const PACKAGE: &str = "obstacle_forecaster_msgs";

fn json_file(path: &std::path::Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The hash of `pkg/msg/Type` in one rosidl type-description JSON (`type_hashes[0]` is the type
/// itself, the rest its dependencies).
fn described_hash(desc: &Value, type_name: &str) -> String {
    let first = &desc["type_hashes"][0];
    assert_eq!(first["type_name"], type_name, "{desc}");
    first["hash_string"].as_str().unwrap().to_string()
}

/// The message names listed in msg_schemas/CMakeLists.txt.
fn package_messages() -> Vec<String> {
    let cmake = std::fs::read_to_string(common::repo().join("msg_schemas/CMakeLists.txt")).unwrap();
    cmake
        .lines()
        .filter_map(|l| l.trim().strip_prefix("\"msg/")?.strip_suffix(".msg\""))
        .map(str::to_string)
        .collect()
}

#[test]
fn rosidl_type_hashes_equal_the_nodes_and_its_bags() {
    let build = common::rosidl_msgs();
    let messages = package_messages();
    assert!(messages.len() >= 3, "{messages:?}");
    let rosidl: BTreeMap<String, String> = messages
        .iter()
        .map(|m| {
            let name = format!("{PACKAGE}/msg/{m}");
            let hash = described_hash(&json_file(&build.type_description(m)), &name);
            (name, hash)
        })
        .collect();

    // The binary's report.
    let out = common::run_ok(
        Command::new(common::bin()).args(["interfaces", "--json"]),
        "interfaces --json",
    );
    let node: BTreeMap<String, String> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| {
            let v: Value = serde_json::from_str(l).expect("JSON line");
            let dds = format!(
                "{PACKAGE}::msg::dds_::{}_",
                v["type"].as_str().unwrap().rsplit('/').next().unwrap()
            );
            assert_eq!(v["dds_type"], dds.as_str(), "{v}");
            (
                v["type"].as_str().unwrap().to_string(),
                v["type_hash"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    assert_eq!(node, rosidl, "node (left) vs rosidl (right)");

    // A bag the node writes: every channel's topic_type_hash.
    let dir = common::tempdir();
    let out_dir = dir.path().join("out");
    common::run_ok(
        Command::new(common::bin())
            .args(["replay", "--fast", "--out"])
            .arg(&out_dir)
            .arg(common::repo().join("bags/uav_takeoff")),
        "replay",
    );
    let bag = obstacle_forecaster::bag::read_bag(&out_dir).expect("read the replayed bag");
    let mut ours = BTreeMap::new();
    let mut others = 0;
    for ch in &bag.channels {
        let hash = &ch.metadata["topic_type_hash"];
        if let Some(want) = rosidl.get(&ch.schema_name) {
            assert_eq!(hash, want, "{}: {}", ch.topic, ch.schema_name);
            ours.insert(ch.schema_name.clone(), ch.topic.clone());
        } else {
            // Other packages' types: the description the message wheels install, when present.
            let mut parts = ch.schema_name.split('/');
            let (pkg, ty) = (parts.next().unwrap(), parts.nth(1).unwrap());
            let desc = build.dir.join(format!("venv/share/{pkg}/msg/{ty}.json"));
            if desc.exists() {
                assert_eq!(
                    hash,
                    &described_hash(&json_file(&desc), &ch.schema_name),
                    "{}: {}",
                    ch.topic,
                    ch.schema_name
                );
                others += 1;
            }
        }
    }
    println!(
        "rosidl hashes: {rosidl:#?}\nin the bag: {ours:?}, and {others} other channels checked"
    );
    for ty in ["ObstacleForecast", "ObstacleForecastArray", "ForecastDebug"] {
        assert!(
            ours.contains_key(&format!("{PACKAGE}/msg/{ty}")),
            "{ty} not in the replayed bag: {ours:?}"
        );
    }
    assert!(others >= 1, "no geometry_msgs / std_msgs channel checked");
}

#[test]
fn consumer_example_unit_tests_pass_on_generated_messages() {
    let build = common::rosidl_msgs();
    let cmd = build.shell(&format!(
        "{} -m unittest -v forecast_consumer_unit",
        build.python.display()
    ));
    let out = common::run_ok(
        Command::new("bash")
            .args(["-c", &cmd])
            .current_dir(common::repo().join("tests/python")),
        "forecast_consumer_unit",
    );
    let log = String::from_utf8_lossy(&out.stderr);
    println!("{log}");
    assert!(log.contains("\nOK"), "{log}");
    assert!(!log.contains("Ran 0 tests"), "{log}");
}

#[test]
fn generated_types_receive_forecasts_and_the_consumer_flags_only_the_crossing_obstacle() {
    common::require_netns_tools();
    let build = common::rosidl_msgs();
    let work = common::tempdir();
    let w = work.path();
    let out = w.join("msgs_peer.json");
    let peer = format!(
        "{py} {peer} --node {bin} --consumer {consumer} --work {w} --out {out}",
        py = build.python.display(),
        peer = common::repo().join("tests/interop/msgs_peer.py").display(),
        bin = common::bin().display(),
        consumer = common::repo()
            .join("examples/forecast_consumer.py")
            .display(),
        w = w.display(),
        out = out.display(),
    );
    let script = format!(
        "ip link set lo up; cd {}; {}",
        common::repo().join("tests/interop").display(),
        build.shell(&peer)
    );
    let status = common::run_in_netns(&script, Duration::from_secs(150));
    let log = std::fs::read_to_string(w.join("node.log")).unwrap_or_default();
    assert!(
        status.is_some_and(|s| s.success()),
        "msgs peer failed or timed out: {status:?}\n{log}"
    );
    let r = json_file(&out);
    let ctx = serde_json::to_string_pretty(&r).unwrap();
    println!("{ctx}");
    assert_eq!(r["matched"], true, "{ctx}");
    assert_eq!(r["node_exit"], 0, "{ctx}");
    assert_eq!(r["consumer_exit"], 0, "{ctx}");

    // The generated ObstacleForecast decodes the node's forecasts: valid, and close to the truth.
    for (id, radius) in [("cross", 0.5), ("side", 0.3)] {
        let f = &r["forecasts"][id];
        assert!(f["count"].as_u64().unwrap_or(0) >= 50, "{id}: {ctx}");
        assert_eq!(f["n_problems"], 0, "{id}: {ctx}");
        assert_eq!(f["frames"], serde_json::json!(["map"]), "{id}: {ctx}");
        assert_eq!(f["radii"], serde_json::json!([radius]), "{id}: {ctx}");
        assert!(f["err_1s_n"].as_u64().unwrap_or(0) >= 30, "{id}: {ctx}");
        let e = f["err_1s_median"].as_f64().unwrap();
        assert!(e < 0.1, "{id}: median error 1 s ahead {e} m: {ctx}");
    }
    // ~/forecasts (ObstacleForecastArray) and ~/debug (ForecastDebug) with the generated types.
    let a = &r["arrays"];
    assert!(a["count"].as_u64().unwrap_or(0) >= 20, "{ctx}");
    assert_eq!(a["n_problems"], 0, "{ctx}");
    assert!(
        a["id_sets"]
            .as_array()
            .unwrap()
            .contains(&serde_json::json!(["cross", "side"])),
        "{ctx}"
    );
    let d = &r["debug"];
    assert!(d["count"].as_u64().unwrap_or(0) >= 50, "{ctx}");
    assert_eq!(d["n_problems"], 0, "{ctx}");

    // The consumer, from 5 s after the first sample on (tests/interop/msgs_peer.py: WARMUP_S):
    // - the crossing obstacle is flagged, and nearly every true conflict (true bodies 0.2 m into each
    //   other) is caught;
    // - the obstacle 2 m outside the path is cleared. Exceptions allowed: the node now and then sends a
    //   forecast whose 90 % region is metres wide 2 s ahead (σ up to 1.7 m on these 0.3 m/s lines, while
    //   its median error 1 s ahead is about 1 cm), and a flag then is the rule working on the message; at
    //   most 5 % of the checks, and only with a region ≥ 1 m;
    // - every flag with a narrower region is a true near miss (true bodies < 1 m apart at its stamp).
    let c = &r["consumer"];
    let n = |v: &Value| v.as_u64().unwrap_or(0);
    for id in ["cross", "side"] {
        let a = &c[id]["after_warmup"];
        assert!(n(&a["checks"]) >= 100, "{id}: {ctx}");
        assert!(n(&a["wide_flags"]) * 20 <= n(&a["checks"]), "{id}: {ctx}");
        assert!(n(&a["far_flagged"]) * 20 <= n(&a["checks"]), "{id}: {ctx}");
        if let Some(gap) = a["narrow_gap_max_m"].as_f64() {
            assert!(
                gap < 1.0,
                "{id}: a narrow flag {gap} m from touching: {ctx}"
            );
        }
    }
    let cross = &c["cross"]["after_warmup"];
    assert!(n(&cross["narrow_flags"]) >= 10, "{ctx}");
    assert!(n(&cross["clear"]) >= 10, "{ctx}");
    assert!(n(&cross["true_conflicts"]) >= 10, "{ctx}");
    assert!(
        n(&cross["missed"]) * 10 <= n(&cross["true_conflicts"]),
        "{ctx}"
    );
    let side = &c["side"]["after_warmup"];
    assert_eq!(side["narrow_flags"], 0, "{ctx}");
    assert_eq!(side["true_conflicts"], 0, "{ctx}");
    assert!(n(&side["clear"]) * 20 >= n(&side["checks"]) * 19, "{ctx}");
}

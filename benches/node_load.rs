//! Load benchmark and soak of the live node (not a criterion bench: one long measured run).
//!
//! `cargo bench --bench node_load` (or scripts/bench_node.sh): re-executes itself inside a
//! loopback-only network namespace (`unshare -n`, `ip link set lo up`), starts the release node
//! pinned to CPU 0 (`taskset -c 0`; `OF_LOAD_NODE_CPUS`, e.g. `0,1`, for others; `OF_LOAD_NODE_BIN`
//! for another build of the node) with
//! `OF_LOAD_OBSTACLES` obstacles (default 100), and — pinned
//! to CPU 1 — publishes each obstacle's PoseStamped at `OF_LOAD_RATE` Hz (default 50) for
//! `OF_LOAD_SECONDS` s (default 60) with the node refitting every 0.1 s. `OF_LOAD_PARAMS` adds node
//! parameters (`key: value` pairs separated by `;`, e.g. `publish_markers: false`), `OF_LOAD_METHOD`
//! (default `wsindy`) is the node's `--method` (`hold`: the floor under the forecaster, see
//! docs/node_benchmark.md). `OF_LOAD_BAD` (default 0) is the fraction of bad inputs mixed in (NaN /
//! Inf positions, duplicate and backwards stamps, frame_id switches) for the soak. It samples the
//! node's RSS and CPU time from /proc every 5 s, stops it with SIGTERM (by PID) and prints one JSON
//! report: pose-to-publish latency percentiles
//! (from the generator's DDS source timestamp to the node's publish, both on this host's clock),
//! in-node latency, fit times, refit rate, dropped samples, CPU share and RSS start / end / peak;
//! and, measured by the generator process itself (a receiver thread subscribed to every
//! `/o<i>/predicted_path`), the sample-to-received-path latency and each obstacle's path rate.

use obstacle_forecaster::msgs::builtin_interfaces::Time;
use obstacle_forecaster::msgs::geometry_msgs::{Point, Pose, PoseStamped, Quaternion};
use obstacle_forecaster::msgs::nav_msgs::Path;
use obstacle_forecaster::msgs::std_msgs::Header;
use ros2_client::{Context, MessageTypeName, Name, NodeName, NodeOptions};
use std::io::Write;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

fn env_or<T: std::str::FromStr>(k: &str, d: T) -> T {
    std::env::var(k)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(d)
}

fn main() {
    // `cargo test --all-targets` runs bench targets without `--bench`: nothing to measure there.
    if std::env::var("OF_LOAD_INSIDE").is_err() && !std::env::args().any(|a| a == "--bench") {
        println!("node_load: a 60 s measured run; start it with `cargo bench --bench node_load`");
        return;
    }
    if std::env::var("OF_LOAD_INSIDE").is_err() {
        let me = std::env::current_exe().expect("own path");
        let script = format!(
            "ip link set lo up; exec env OF_LOAD_INSIDE=1 taskset -c 1 {}",
            me.display()
        );
        let st = Command::new("unshare")
            .args(["-n", "bash", "-c", &script])
            .status()
            .expect("unshare (needs root)");
        std::process::exit(st.code().unwrap_or(1));
    }
    inside();
}

fn wall_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_nanos() as i64
}

/// (utime + stime in clock ticks, VmRSS kB, VmHWM kB) of a process.
fn proc_stats(pid: u32) -> Option<(u64, u64, u64)> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let cpu = f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?;
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kb = |key: &str| -> Option<u64> {
        status
            .lines()
            .find(|l| l.starts_with(key))?
            .split_whitespace()
            .nth(1)?
            .parse()
            .ok()
    };
    Some((cpu, kb("VmRSS:")?, kb("VmHWM:")?))
}

fn inside() {
    let n: usize = env_or("OF_LOAD_OBSTACLES", 100);
    let rate: f64 = env_or("OF_LOAD_RATE", 50.0);
    let seconds: f64 = env_or("OF_LOAD_SECONDS", 60.0);
    let bad: f64 = env_or("OF_LOAD_BAD", 0.0);
    let method: String = env_or("OF_LOAD_METHOD", "wsindy".to_string());
    // `OF_LOAD_NODE_BIN`: another build of the node (e.g. to compare two versions on one host).
    let bin = std::env::var("OF_LOAD_NODE_BIN")
        .unwrap_or_else(|_| env!("CARGO_BIN_EXE_obstacle_forecaster").to_string());
    let dir = tempfile::tempdir().expect("tempdir");
    let params = dir.path().join("load.yaml");
    let topics: Vec<String> = (0..n).map(|i| format!("'/o{i}/pose'")).collect();
    // `OF_LOAD_PARAMS`: more node parameters, `key: value` pairs separated by `;`
    let extra: String = std::env::var("OF_LOAD_PARAMS")
        .unwrap_or_default()
        .split(';')
        .filter(|kv| !kv.trim().is_empty())
        .map(|kv| format!("    {}\n", kv.trim()))
        .collect();
    std::fs::write(
        &params,
        format!(
            "obstacle_forecaster:\n  ros__parameters:\n    obstacle_topics: [{}]\n    prediction_period: 0.1\n    stale_timeout: 2.0\n{extra}",
            topics.join(", ")
        ),
    )
    .unwrap();
    let summary = dir.path().join("summary.json");
    let log = std::fs::File::create(dir.path().join("node.log")).unwrap();
    std::env::set_var("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST");
    std::env::set_var("ROS_DOMAIN_ID", "23");
    let node_cpus = std::env::var("OF_LOAD_NODE_CPUS").unwrap_or_else(|_| "0".into());
    let mut node = Command::new("taskset")
        .args([
            "-c",
            &node_cpus,
            &bin,
            "run",
            "--method",
            &method,
            "--params-file",
        ])
        .arg(&params)
        .arg("--summary")
        .arg(&summary)
        .args(["--run-for", &format!("{}", seconds + 60.0)])
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(log)
        .spawn()
        .expect("start node");
    let pid = node.id();

    let ctx = Context::from_domain_participant(
        obstacle_forecaster::node::discovery::Discovery::from_env()
            .unwrap()
            .builder()
            .build()
            .unwrap(),
    )
    .unwrap();
    let mut gen = ctx
        .new_node(
            NodeName::new("/", "load_gen").unwrap(),
            NodeOptions::new().enable_rosout(false),
        )
        .unwrap();
    let qos = ros2_client::QosProfile::publisher_default()
        .history(ros2_client::qos::History::KeepLast { depth: 10 });
    let pubs: Vec<_> = (0..n)
        .map(|i| {
            let t = gen
                .create_topic(
                    &Name::parse(&format!("/o{i}/pose")).unwrap(),
                    MessageTypeName::new("geometry_msgs", "PoseStamped"),
                    &qos,
                )
                .unwrap();
            gen.create_publisher::<PoseStamped>(&t, Some(qos.clone()))
                .unwrap()
        })
        .collect();
    let path_qos = ros2_client::QosProfile::subscription_default()
        .reliability(ros2_client::qos::Reliability::Reliable {
            when_full: ros2_client::qos::WhenFull::DEFAULT,
        })
        .history(ros2_client::qos::History::KeepLast { depth: 10 });
    let path_subs: Vec<_> = (0..n)
        .map(|i| {
            let t = gen
                .create_topic(
                    &Name::parse(&format!("/o{i}/predicted_path")).unwrap(),
                    MessageTypeName::new("nav_msgs", "Path"),
                    &path_qos,
                )
                .unwrap();
            gen.create_subscription::<Path>(&t, Some(path_qos.clone()))
                .unwrap()
        })
        .collect();
    // Discovery: give both participants time to match before the measured run.
    std::thread::sleep(Duration::from_secs(6));
    let warm = 5.0;
    let receiver = spawn_receiver(path_subs, warm, seconds);

    let mut rng: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    let period = Duration::from_secs_f64(1.0 / rate);
    let start = Instant::now();
    let mut tick = 0u64;
    let mut last_stamp = vec![0i64; n];
    let mut bad_sent = 0u64;
    let mut sent = 0u64;
    let mut samples: Vec<(f64, u64, u64)> = Vec::new();
    let mut cpu0: Option<(Instant, u64)> = None;
    let mut next_sample = 0.0;
    while start.elapsed().as_secs_f64() < seconds {
        let due = start + period * tick as u32;
        if let Some(w) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(w);
        }
        let now_ns = wall_ns();
        let t = tick as f64 / rate;
        for (i, p) in pubs.iter().enumerate() {
            let ph = i as f64 * 0.37;
            let r = 1.0 + (i % 7) as f64 * 0.3;
            let w = 0.5 + (i % 5) as f64 * 0.15;
            let mut pos = [
                r * (w * t + ph).cos(),
                r * (w * t + ph).sin(),
                1.0 + 0.2 * (0.3 * t + ph).sin(),
            ];
            let mut stamp = now_ns;
            let mut frame = "map";
            if bad > 0.0 && next() < bad {
                bad_sent += 1;
                match (next() * 5.0) as u32 {
                    0 => pos[0] = f64::NAN,
                    1 => pos[2] = f64::INFINITY,
                    2 => stamp = last_stamp[i],
                    3 => stamp = last_stamp[i] - 1_000_000_000,
                    _ => frame = "odom",
                }
            }
            if stamp > last_stamp[i] {
                last_stamp[i] = stamp;
            }
            let msg = PoseStamped {
                header: Header::new(Time::from_nanos(stamp), frame),
                pose: Pose {
                    position: Point {
                        x: pos[0],
                        y: pos[1],
                        z: pos[2],
                    },
                    orientation: Quaternion::default(),
                },
            };
            if p.publish(msg).is_ok() {
                sent += 1;
            }
        }
        tick += 1;
        let el = start.elapsed().as_secs_f64();
        if el >= next_sample {
            next_sample += 5.0;
            if let Some((cpu, rss, _)) = proc_stats(pid) {
                samples.push((el, rss, cpu));
                if cpu0.is_none() && el >= warm {
                    cpu0 = Some((Instant::now(), cpu));
                }
            }
        }
    }
    let (cpu_end, rss_end, hwm) = proc_stats(pid).unwrap_or((0, 0, 0));
    let received = receiver.join().expect("receiver thread");
    let clk = 100.0; // USER_HZ on Linux
    let cpu_share = cpu0.map(|(t0, c0)| (cpu_end - c0) as f64 / clk / t0.elapsed().as_secs_f64());
    let _ = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status();
    let deadline = Instant::now() + Duration::from_secs(20);
    let exit = loop {
        if let Some(s) = node.try_wait().unwrap() {
            break s.code();
        }
        if Instant::now() > deadline {
            let _ = node.kill();
            break None;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let node_summary: serde_json::Value = std::fs::read_to_string(&summary)
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok())
        .unwrap_or(serde_json::Value::Null);
    let refits: u64 = node_summary["obstacles"]
        .as_object()
        .map(|o| o.values().map(|c| c["refits"].as_u64().unwrap_or(0)).sum())
        .unwrap_or(0);
    let run_s = node_summary["run_s"].as_f64().unwrap_or(f64::NAN);
    let report = serde_json::json!({
        "obstacles": n, "rate_hz": rate, "seconds": seconds, "bad_fraction": bad, "method": method,
        "sent": sent, "bad_sent": bad_sent,
        "node_exit": exit,
        "cpu_share_of_one_core": cpu_share,
        "rss_kb_first": samples.first().map(|s| s.1), "rss_kb_last": rss_end, "rss_kb_peak": hwm,
        "rss_kb_samples": samples.iter().map(|s| [s.0.round(), s.1 as f64]).collect::<Vec<_>>(),
        "refit_hz_per_obstacle": refits as f64 / run_s / n as f64,
        "peer": received,
        "node": {
            "pose_to_publish_ms_p50_p90_p99_max": node_summary["pose_to_publish_ms"],
            "in_node_ms_p50_p90_p99_max": node_summary["in_node_ms"],
            "fit_ms_p50_p90_p99_max": node_summary["fit_ms"],
            "identify_ms_p50_p90_p99_max": node_summary["identify_ms"],
            "received": node_summary["received"], "queue_drops": node_summary["queue_drops"],
            "published": node_summary["published"], "stale": node_summary["stale"],
            "publish_errors": node_summary["publish_errors"],
            "non_finite": node_summary["obstacles"].as_object().map(|o| o.values().map(|c| c["non_finite"].as_u64().unwrap_or(0)).sum::<u64>()),
            "frame_resets": node_summary["obstacles"].as_object().map(|o| o.values().map(|c| c["frame_resets"].as_u64().unwrap_or(0)).sum::<u64>()),
            "engine_panics": node_summary["obstacles"].as_object().map(|o| o.values().map(|c| c["engine_panics"].as_u64().unwrap_or(0)).sum::<u64>()),
        },
    });
    let text = serde_json::to_string_pretty(&report).unwrap();
    println!("{text}");
    if let Ok(p) = std::env::var("OF_LOAD_REPORT") {
        let _ = std::fs::File::create(p).and_then(|mut f| f.write_all(text.as_bytes()));
    }
    drop(ctx);
}

/// Receives every obstacle's predicted path on its own thread (same CPU as the generator) from
/// `warm` s to `seconds` s after its start; returns the sample-to-received-path latency
/// percentiles (the path's header stamp is its newest input sample's stamp, which the generator
/// set to its wall clock when publishing) and the slowest and fastest obstacle's path rate.
fn spawn_receiver(
    subs: Vec<ros2_client::Subscription<Path>>,
    warm: f64,
    seconds: f64,
) -> std::thread::JoinHandle<serde_json::Value> {
    use futures::StreamExt;
    std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        rt.block_on(async move {
            let n = subs.len();
            let streams = futures::stream::select_all(
                subs.iter()
                    .enumerate()
                    .map(|(i, s)| s.async_stream().map(move |r| (i, r)).boxed_local()),
            );
            futures::pin_mut!(streams);
            let start = Instant::now();
            let mut lat_ms: Vec<f64> = Vec::new();
            let mut counts = vec![0u64; n];
            let end = tokio::time::sleep(Duration::from_secs_f64(seconds));
            tokio::pin!(end);
            loop {
                tokio::select! {
                    _ = &mut end => break,
                    item = streams.next() => match item {
                        Some((i, Ok((p, _)))) => {
                            if start.elapsed().as_secs_f64() >= warm {
                                lat_ms.push((wall_ns() - p.header.stamp.to_nanos()) as f64 * 1e-6);
                                counts[i] += 1;
                            }
                        }
                        Some((_, Err(_))) => {}
                        None => break,
                    },
                }
            }
            lat_ms.sort_by(f64::total_cmp);
            let q = |p: f64| {
                (!lat_ms.is_empty()).then(|| {
                    lat_ms[((p / 100.0 * lat_ms.len() as f64).ceil().max(1.0) as usize)
                        .min(lat_ms.len())
                        - 1]
                })
            };
            let span = seconds - warm;
            let rate = |f: fn(&u64, &u64) -> bool| {
                counts
                    .iter()
                    .copied()
                    .reduce(|a, b| if f(&a, &b) { a } else { b })
                    .map(|c| c as f64 / span)
            };
            serde_json::json!({
                "paths": lat_ms.len(),
                "sample_to_received_path_ms_p50_p90_p99_max": [q(50.0), q(90.0), q(99.0), q(100.0)],
                "paths_per_s_min_obstacle": rate(|a, b| a <= b),
                "paths_per_s_max_obstacle": rate(|a, b| a >= b),
            })
        })
    })
}

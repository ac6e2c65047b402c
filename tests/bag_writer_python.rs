//! Bags written by our writer, decoded by independent Python readers (`mcap` +
//! `mcap-ros2-support` on the .mcap, `rosbags` on the bag directory with a typestore built from
//! the embedded schema text): every field of every message must come back exactly.
//!
//! Needs `python3` with `venv` and PyPI access (fails loudly otherwise).

mod common;

use obstacle_forecaster::bag::{BagWriter, ChunkCompression, Qos, WriterOptions};
use obstacle_forecaster::msgs::builtin_interfaces::{Duration, Time};
use obstacle_forecaster::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use obstacle_forecaster::msgs::geometry_msgs::*;
use obstacle_forecaster::msgs::nav_msgs::{Odometry, Path};
use obstacle_forecaster::msgs::std_msgs::{ColorRGBA, Header};
use obstacle_forecaster::msgs::tf2_msgs::TFMessage;
use obstacle_forecaster::msgs::visualization_msgs::{Marker, MarkerArray, MeshFile, UVCoordinate};
use obstacle_forecaster::msgs::{encode_cdr_be, RosMsg};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::process::Command;

const PY_PACKAGES: &[&str] = &["mcap==1.6.0", "mcap-ros2-support==0.6.0", "rosbags==0.11.9"];

fn python() -> std::path::PathBuf {
    common::venv("bag-readers", PY_PACKAGES)
}

fn header(i: usize) -> Header {
    Header::new(
        Time {
            sec: 1_700_000_000 + i as i32,
            nanosec: 123_456_789 - i as u32,
        },
        "map",
    )
}

fn pose(i: usize) -> Pose {
    let f = i as f64;
    Pose {
        position: Point {
            x: 0.1 * f + 1e-9,
            y: -3.7 * f,
            z: f.sqrt() + 1.0 / 3.0,
        },
        orientation: Quaternion {
            x: 0.0,
            y: 0.0,
            z: (f * 0.01).sin(),
            w: (f * 0.01).cos(),
        },
    }
}

/// `v` with every float replaced by its IEEE-754 bit pattern (as `bag_decode.py` prints them).
fn float_bits(v: Value) -> Value {
    match v {
        Value::Number(n) if n.is_f64() => json!(n.as_f64().unwrap().to_bits()),
        Value::Array(a) => Value::Array(a.into_iter().map(float_bits).collect()),
        Value::Object(o) => Value::Object(o.into_iter().map(|(k, v)| (k, float_bits(v))).collect()),
        other => other,
    }
}

/// Expected messages per topic, as JSON (our serde field names are the ROS field names).
struct Expected(BTreeMap<String, Vec<Value>>, BTreeMap<String, Vec<u64>>);

impl Expected {
    fn push<T: RosMsg>(&mut self, topic: &str, t_ns: u64, m: &T) {
        self.0
            .entry(topic.into())
            .or_default()
            .push(float_bits(serde_json::to_value(m).unwrap()));
        self.1.entry(topic.into()).or_default().push(t_ns);
    }
}

fn write_bag(dir: &std::path::Path, opts: &WriterOptions) -> Expected {
    let mut w = BagWriter::create(dir, opts).unwrap();
    let mut exp = Expected(BTreeMap::new(), BTreeMap::new());
    let t_pose = w
        .add_topic::<PoseStamped>("/uav/pose", &Qos::best_effort(5))
        .unwrap();
    let t_path = w
        .add_topic::<Path>("/forecast/path", &Qos::default())
        .unwrap();
    let t_mark = w
        .add_topic::<MarkerArray>("/forecast/markers", &Qos::transient_local(1))
        .unwrap();
    let t_diag = w
        .add_topic::<DiagnosticArray>("/diagnostics", &Qos::default())
        .unwrap();
    let t_tf = w
        .add_topic::<TFMessage>("/tf", &Qos::reliable(100))
        .unwrap();
    let t_odom = w.add_topic::<Odometry>("/odom", &Qos::default()).unwrap();
    let t_pwc = w
        .add_topic::<PoseWithCovarianceStamped>("/amcl_pose", &Qos::default())
        .unwrap();
    let t_pt = w
        .add_topic::<PointStamped>("/clicked_point", &Qos::default())
        .unwrap();
    // A big-endian publisher (CDR header 00 00): both Python readers must decode it too.
    let t_be = w
        .add_topic::<PoseStamped>("/be/pose", &Qos::default())
        .unwrap();
    let base = 1_700_000_000_000_000_000u64;
    for i in 0..200 {
        let t = base + i as u64 * 10_000_000;
        let m = PoseStamped {
            header: header(i),
            pose: pose(i),
        };
        w.write(t_pose, t, &m).unwrap();
        exp.push("/uav/pose", t, &m);
        if i % 20 == 3 {
            w.write_cdr(t_be, t + 9, t + 9, &encode_cdr_be(&m)).unwrap();
            exp.push("/be/pose", t + 9, &m);
        }
        if i % 50 == 7 {
            let path = Path {
                header: header(i),
                poses: (0..5)
                    .map(|k| PoseStamped {
                        header: header(i + k),
                        pose: pose(i + k),
                    })
                    .collect(),
            };
            w.write(t_path, t + 1, &path).unwrap();
            exp.push("/forecast/path", t + 1, &path);
            let marker = Marker {
                header: header(i),
                ns: "forecast".into(),
                id: i as i32,
                type_: Marker::LINE_STRIP,
                action: Marker::ADD,
                pose: pose(i),
                scale: Vector3 {
                    x: 0.05,
                    y: 0.0,
                    z: -1.5,
                },
                color: ColorRGBA {
                    r: 0.25,
                    g: 0.5,
                    b: 1.0,
                    a: 0.75,
                },
                lifetime: Duration {
                    sec: 1,
                    nanosec: 500_000_000,
                },
                frame_locked: true,
                points: (0..4).map(|k| pose(i + k).position).collect(),
                colors: vec![
                    ColorRGBA {
                        r: 1.0,
                        g: 0.125,
                        b: 0.0,
                        a: 1.0
                    };
                    4
                ],
                texture_resource: "embedded://tex".into(),
                texture: obstacle_forecaster::msgs::sensor_msgs::CompressedImage {
                    header: header(1),
                    format: "png".into(),
                    data: vec![0, 255, 7, 128],
                },
                uv_coordinates: vec![UVCoordinate { u: 0.5, v: 0.25 }],
                text: "uav ✈ \"quoted\"".into(),
                mesh_resource: String::new(),
                mesh_file: MeshFile {
                    filename: "m.stl".into(),
                    data: vec![1, 2, 3],
                },
                mesh_use_embedded_materials: false,
            };
            let arr = MarkerArray {
                markers: vec![marker.clone(), Marker { id: -3, ..marker }],
            };
            w.write(t_mark, t + 2, &arr).unwrap();
            exp.push("/forecast/markers", t + 2, &arr);
            let diag = DiagnosticArray {
                header: header(i),
                status: vec![DiagnosticStatus {
                    level: DiagnosticStatus::WARN,
                    name: "obstacle_forecaster: uav".into(),
                    message: "fallback_cv".into(),
                    hardware_id: String::new(),
                    values: vec![
                        KeyValue {
                            key: "status".into(),
                            value: "fallback_cv".into(),
                        },
                        KeyValue {
                            key: "refit_ms".into(),
                            value: "3.25".into(),
                        },
                    ],
                }],
            };
            w.write(t_diag, t + 3, &diag).unwrap();
            exp.push("/diagnostics", t + 3, &diag);
            let tf = TFMessage {
                transforms: vec![TransformStamped {
                    header: header(i),
                    child_frame_id: "uav/base_link".into(),
                    transform: Transform {
                        translation: Vector3 {
                            x: 1.0,
                            y: 2.0,
                            z: i as f64,
                        },
                        rotation: Quaternion::default(),
                    },
                }],
            };
            w.write(t_tf, t + 4, &tf).unwrap();
            exp.push("/tf", t + 4, &tf);
            let mut odom = Odometry {
                header: header(i),
                child_frame_id: "base_link".into(),
                ..Default::default()
            };
            odom.pose.pose = pose(i);
            odom.pose.covariance = std::array::from_fn(|k| k as f64 * 0.5 - 3.0);
            odom.twist.twist.linear = Vector3 {
                x: 0.3,
                y: -0.1,
                z: 0.0,
            };
            odom.twist.covariance[7] = 1e-12;
            w.write(t_odom, t + 5, &odom).unwrap();
            exp.push("/odom", t + 5, &odom);
            let pwc = PoseWithCovarianceStamped {
                header: header(i),
                pose: odom.pose,
            };
            w.write(t_pwc, t + 6, &pwc).unwrap();
            exp.push("/amcl_pose", t + 6, &pwc);
            let pt = PointStamped {
                header: header(i),
                point: pose(i).position,
            };
            w.write(t_pt, t + 7, &pt).unwrap();
            exp.push("/clicked_point", t + 7, &pt);
        }
    }
    w.finish().unwrap();
    exp
}

/// The first place where two JSON values differ, as `path: left != right`.
fn first_diff(a: &Value, b: &Value, path: &str) -> Option<String> {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for k in x.keys().chain(y.keys()) {
                let (l, r) = (
                    x.get(k).unwrap_or(&Value::Null),
                    y.get(k).unwrap_or(&Value::Null),
                );
                if let Some(d) = first_diff(l, r, &format!("{path}.{k}")) {
                    return Some(d);
                }
            }
            None
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (l, r))| first_diff(l, r, &format!("{path}[{i}]"))),
        _ if a == b => None,
        _ => Some(format!("{path}: {a} != {b}")),
    }
}

fn decode(dir: &std::path::Path) -> Value {
    let script = common::repo().join("tests/python/bag_decode.py");
    let out = common::run_ok(Command::new(python()).arg(script).arg(dir), "bag_decode.py");
    serde_json::from_slice(&out.stdout).expect("decoder JSON")
}

fn check(opts: WriterOptions, expect_chunk: &str) {
    let tmp = common::tempdir();
    let dir = tmp.path().join("written_bag");
    let exp = write_bag(&dir, &opts);
    let got = decode(&dir);

    assert_eq!(got["profile"], "ros2");
    for (topic, msgs) in &exp.0 {
        assert_eq!(
            got["mcap_ros2"][topic].as_array().map(|a| a.len()),
            Some(msgs.len()),
            "{topic}"
        );
        for (k, m) in msgs.iter().enumerate() {
            for lib in ["mcap_ros2", "rosbags"] {
                let d = first_diff(&got[lib][topic][k], m, "");
                assert!(d.is_none(), "{lib}: {topic} message {k}: {}", d.unwrap());
            }
        }
        assert_eq!(
            got["log_times"][topic],
            json!(exp.1[topic]),
            "{topic} log times"
        );
        assert_eq!(
            got["rosbags_counts"][topic],
            json!(msgs.len()),
            "{topic} rosbags count"
        );
        let ch = &got["channels"][topic];
        assert_eq!(ch["encoding"], "cdr");
        let ty = ch["schema"].as_str().unwrap();
        assert_eq!(got["schemas"][ty]["encoding"], "ros2msg");
        // The hash rosbags computes from our schema text equals the one we wrote.
        assert_eq!(
            ch["metadata"]["topic_type_hash"], got["rosbags_hash"][ty],
            "{ty}"
        );
        // QoS in the channel and in metadata.yaml are the same string.
        let yaml_topic = got["metadata_yaml"]["topics_with_message_count"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["topic_metadata"]["name"] == json!(topic))
            .unwrap();
        assert_eq!(
            yaml_topic["topic_metadata"]["offered_qos_profiles"],
            ch["metadata"]["offered_qos_profiles"]
        );
        assert_eq!(
            yaml_topic["topic_metadata"]["type_description_hash"],
            ch["metadata"]["topic_type_hash"]
        );
        assert_eq!(yaml_topic["message_count"], json!(msgs.len()));
    }
    let total: usize = exp.0.values().map(|v| v.len()).sum();
    assert_eq!(got["statistics_message_count"], json!(total));
    let all: Vec<u64> = exp.1.values().flatten().copied().collect();
    let (lo, hi) = (*all.iter().min().unwrap(), *all.iter().max().unwrap());
    let meta = &got["metadata_yaml"];
    assert_eq!(meta["message_count"], json!(total));
    assert_eq!(meta["starting_time"]["nanoseconds_since_epoch"], json!(lo));
    assert_eq!(meta["duration"]["nanoseconds"], json!(hi - lo));
    assert_eq!(got["rosbags_start"], json!(lo));
    // One Metadata record `rosbag2` whose YAML is metadata.yaml's body.
    let recs = got["metadata_records"].as_array().unwrap();
    assert_eq!(recs.len(), 1);
    assert_eq!(recs[0]["name"], "rosbag2");
    let body = obstacle_forecaster::yaml::parse(
        recs[0]["metadata"]["serialized_metadata"].as_str().unwrap(),
    )
    .unwrap();
    let file = obstacle_forecaster::yaml::parse(
        &std::fs::read_to_string(dir.join("metadata.yaml")).unwrap(),
    )
    .unwrap();
    assert_eq!(body, file["rosbag2_bagfile_information"]);
    // Chunked with the requested compression, with message indexes.
    let chunks = got["stream"]["chunks"].as_array().unwrap();
    assert!(!chunks.is_empty());
    assert!(chunks.iter().all(|c| c == expect_chunk), "{chunks:?}");
    assert!(got["stream"]["message_indexes"].as_u64().unwrap() >= exp.0.len() as u64);
    assert_eq!(
        got["chunk_index_compressions"].as_array().unwrap().len(),
        chunks.len()
    );
}

#[test]
fn python_readers_decode_our_zstd_bag_exactly() {
    check(WriterOptions::default(), "zstd");
}

#[test]
fn python_readers_decode_our_small_chunk_lz4_and_uncompressed_bags_exactly() {
    check(
        WriterOptions {
            compression: ChunkCompression::Lz4,
            chunk_size: 2048,
            ..Default::default()
        },
        "lz4",
    );
    check(
        WriterOptions {
            compression: ChunkCompression::None,
            chunk_size: 4096,
            ..Default::default()
        },
        "",
    );
}

//! Property tests of the CDR decoder and the MCAP reading path on arbitrary and on mutated
//! bytes: no panic, and bounded allocation (a counting global allocator measures the peak of
//! every call).
//!
//! Cases per property: `PROPTEST_CASES` (default 25 000; six properties, so 150 000 cases in
//! all by default). A longer run: `PROPTEST_CASES=200000 cargo test --release --test bag_proptest`.
//!
//! Everything runs inside one `#[test]` so that no other test thread disturbs the allocation
//! counter.

use obstacle_forecaster::bag::{read_mcap_bytes, BagWriter, ChunkCompression, Qos, WriterOptions};
use obstacle_forecaster::msgs::builtin_interfaces::{Duration, Time};
use obstacle_forecaster::msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use obstacle_forecaster::msgs::geometry_msgs::*;
use obstacle_forecaster::msgs::nav_msgs::{Odometry, Path};
use obstacle_forecaster::msgs::sensor_msgs::CompressedImage;
use obstacle_forecaster::msgs::std_msgs::{ColorRGBA, Header};
use obstacle_forecaster::msgs::tf2_msgs::TFMessage;
use obstacle_forecaster::msgs::visualization_msgs::{Marker, MarkerArray, MeshFile, UVCoordinate};
use obstacle_forecaster::msgs::{decode_cdr, encode_cdr, encode_cdr_be};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = System.alloc(l);
        if !p.is_null() {
            let now = CURRENT.fetch_add(l.size(), Ordering::Relaxed) + l.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l);
        CURRENT.fetch_sub(l.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        let q = System.realloc(p, l, new);
        if !q.is_null() {
            if new >= l.size() {
                let now = CURRENT.fetch_add(new - l.size(), Ordering::Relaxed) + (new - l.size());
                PEAK.fetch_max(now, Ordering::Relaxed);
            } else {
                CURRENT.fetch_sub(l.size() - new, Ordering::Relaxed);
            }
        }
        q
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` and returns its result with the peak extra memory it held, bytes.
fn measured<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let base = CURRENT.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let r = f();
    (r, PEAK.load(Ordering::Relaxed).saturating_sub(base))
}

const MIB: usize = 1 << 20;

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(25_000)
}

fn runner() -> TestRunner {
    TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        ..Config::default()
    })
}

/// Decodes `bytes` as every message type; returns how many decoded.
fn decode_all(bytes: &[u8]) -> usize {
    let mut ok = 0;
    ok += decode_cdr::<PoseStamped>(bytes).is_ok() as usize;
    ok += decode_cdr::<PoseWithCovarianceStamped>(bytes).is_ok() as usize;
    ok += decode_cdr::<PointStamped>(bytes).is_ok() as usize;
    ok += decode_cdr::<Odometry>(bytes).is_ok() as usize;
    ok += decode_cdr::<TFMessage>(bytes).is_ok() as usize;
    ok += decode_cdr::<Path>(bytes).is_ok() as usize;
    ok += decode_cdr::<MarkerArray>(bytes).is_ok() as usize;
    ok += decode_cdr::<DiagnosticArray>(bytes).is_ok() as usize;
    ok += decode_cdr::<CompressedImage>(bytes).is_ok() as usize;
    ok
}

/// CDR allocation bound: serde pre-allocates at most 1 MiB per sequence, and sequences nest at
/// most three deep in our types; everything else is proportional to the input.
fn cdr_bound(len: usize) -> usize {
    8 * MIB + 64 * len
}

/// MCAP allocation bound: the reader caps a record at 256 bytes per input byte (at least
/// 1 MiB), which a growing buffer may double; the messages it keeps are proportional to the
/// input.
fn mcap_bound(len: usize) -> usize {
    8 * MIB + 1024 * len
}

fn header(i: u32) -> Header {
    Header::new(
        Time {
            sec: i as i32,
            nanosec: i * 7,
        },
        format!("frame_{i}"),
    )
}

fn rich_messages() -> Vec<Vec<u8>> {
    let marker = Marker {
        header: header(3),
        ns: "forecast".into(),
        id: 4,
        type_: Marker::LINE_STRIP,
        points: vec![
            Point {
                x: 1.0,
                y: 2.0,
                z: 3.0
            };
            3
        ],
        colors: vec![
            ColorRGBA {
                r: 1.0,
                g: 0.5,
                b: 0.0,
                a: 1.0
            };
            3
        ],
        texture: CompressedImage {
            header: header(1),
            format: "png".into(),
            data: vec![1, 2, 3],
        },
        uv_coordinates: vec![UVCoordinate { u: 0.5, v: 0.5 }],
        mesh_file: MeshFile {
            filename: "a".into(),
            data: vec![9; 5],
        },
        lifetime: Duration { sec: 1, nanosec: 2 },
        text: "t".into(),
        ..Default::default()
    };
    let path = Path {
        header: header(1),
        poses: (0..4)
            .map(|i| PoseStamped {
                header: header(i),
                pose: Pose::default(),
            })
            .collect(),
    };
    let tf = TFMessage {
        transforms: vec![
            TransformStamped {
                header: header(2),
                child_frame_id: "c".into(),
                ..Default::default()
            };
            2
        ],
    };
    let diag = DiagnosticArray {
        header: header(5),
        status: vec![DiagnosticStatus {
            level: 1,
            name: "n".into(),
            message: "m".into(),
            hardware_id: "h".into(),
            values: vec![KeyValue {
                key: "k".into(),
                value: "v".into(),
            }],
        }],
    };
    vec![
        encode_cdr(&MarkerArray {
            markers: vec![marker.clone(), marker.clone()],
        }),
        encode_cdr_be(&MarkerArray {
            markers: vec![marker],
        }),
        encode_cdr(&path),
        encode_cdr(&tf),
        encode_cdr_be(&tf),
        encode_cdr(&diag),
        encode_cdr(&Odometry::default()),
        encode_cdr(&PoseStamped {
            header: header(9),
            pose: Pose::default(),
        }),
    ]
}

fn small_bags() -> Vec<Vec<u8>> {
    let tmp = tempfile::tempdir().unwrap();
    let mut out = Vec::new();
    for (k, compression) in [
        ChunkCompression::Zstd,
        ChunkCompression::Lz4,
        ChunkCompression::None,
    ]
    .into_iter()
    .enumerate()
    {
        let dir = tmp.path().join(format!("b{k}"));
        let opts = WriterOptions {
            compression,
            chunk_size: 300,
            ..Default::default()
        };
        let mut w = BagWriter::create(&dir, &opts).unwrap();
        let a = w.add_topic::<PoseStamped>("/a", &Qos::default()).unwrap();
        let b = w.add_topic::<TFMessage>("/tf", &Qos::default()).unwrap();
        for i in 0..6 {
            w.write(
                a,
                i * 10,
                &PoseStamped {
                    header: header(i as u32),
                    pose: Pose::default(),
                },
            )
            .unwrap();
            w.write(b, i * 10 + 5, &TFMessage::default()).unwrap();
        }
        out.push(std::fs::read(w.finish().unwrap().mcap).unwrap());
    }
    let nochunk = tmp.path().join("nochunk.mcap");
    {
        let f = std::io::BufWriter::new(std::fs::File::create(&nochunk).unwrap());
        let mut w = mcap::WriteOptions::new()
            .use_chunks(false)
            .profile("ros2")
            .create(f)
            .unwrap();
        let s = w
            .add_schema("geometry_msgs/msg/PoseStamped", "ros2msg", b"x")
            .unwrap();
        let c = w.add_channel(s, "/p", "cdr", &Default::default()).unwrap();
        for i in 0..4u32 {
            let h = mcap::records::MessageHeader {
                channel_id: c,
                sequence: i,
                log_time: i as u64,
                publish_time: 0,
            };
            w.write_to_known_channel(&h, &encode_cdr(&PoseStamped::default()))
                .unwrap();
        }
        w.finish().unwrap();
    }
    out.push(std::fs::read(&nochunk).unwrap());
    out
}

/// Applies `(position, xor)` mutations and an optional truncation.
fn mutate(base: &[u8], flips: &[(usize, u8)], cut: Option<usize>) -> Vec<u8> {
    let mut v = base.to_vec();
    for &(pos, x) in flips {
        if !v.is_empty() {
            let i = pos % v.len();
            v[i] ^= x.max(1);
        }
    }
    if let Some(c) = cut {
        let c = c % (v.len() + 1);
        v.truncate(c);
    }
    v
}

fn check_mcap(bytes: &[u8]) -> Result<(), TestCaseError> {
    let (contents, peak) = measured(|| read_mcap_bytes(bytes));
    prop_assert!(
        peak <= mcap_bound(bytes.len()),
        "peak {peak} B for {} B of input",
        bytes.len()
    );
    for m in &contents.messages {
        prop_assert!(m.channel < contents.channels.len());
    }
    let payload: usize = contents.messages.iter().map(|m| m.data.len()).sum();
    prop_assert!(payload <= mcap_bound(bytes.len()));
    Ok(())
}

fn arb_string() -> impl Strategy<Value = String> {
    proptest::string::string_regex("[a-z_/\u{e9}\u{2708}]{0,12}").unwrap()
}

#[test]
fn cdr_and_mcap_survive_arbitrary_and_mutated_bytes() {
    let start = std::time::Instant::now();
    let n = cases();

    // 1. Arbitrary bytes behind a valid or random encapsulation header.
    runner()
        .run(
            &(
                prop_oneof![
                    Just(vec![0u8, 1, 0, 0]),
                    Just(vec![0u8, 0, 0, 0]),
                    proptest::collection::vec(any::<u8>(), 0..4)
                ],
                proptest::collection::vec(any::<u8>(), 0..400),
            ),
            |(head, body)| {
                let bytes = [head, body].concat();
                let (_ok, peak) = measured(|| decode_all(&bytes));
                prop_assert!(
                    peak <= cdr_bound(bytes.len()),
                    "peak {peak} B for {} B",
                    bytes.len()
                );
                Ok(())
            },
        )
        .unwrap();

    // 2. Mutated and truncated valid messages (lengths and counts become garbage).
    let rich = rich_messages();
    runner()
        .run(
            &(
                0..rich.len(),
                proptest::collection::vec((any::<usize>(), any::<u8>()), 0..6),
                proptest::option::of(any::<usize>()),
            ),
            |(k, flips, cut)| {
                let bytes = mutate(&rich[k], &flips, cut);
                let (_ok, peak) = measured(|| decode_all(&bytes));
                prop_assert!(
                    peak <= cdr_bound(bytes.len()),
                    "peak {peak} B for {} B",
                    bytes.len()
                );
                Ok(())
            },
        )
        .unwrap();

    // 3. Round trip of arbitrary values, both byte orders.
    runner()
        .run(
            &(
                any::<i32>(),
                any::<u32>(),
                arb_string(),
                proptest::array::uniform3(any::<f64>()),
                arb_string(),
                any::<bool>(),
            ),
            |(sec, nanosec, frame, p, child, be)| {
                let tf = TFMessage {
                    transforms: vec![TransformStamped {
                        header: Header::new(Time { sec, nanosec }, frame.clone()),
                        child_frame_id: child,
                        transform: Transform {
                            translation: Vector3 {
                                x: p[0],
                                y: p[1],
                                z: p[2],
                            },
                            rotation: Quaternion::default(),
                        },
                    }],
                };
                let bytes = if be {
                    encode_cdr_be(&tf)
                } else {
                    encode_cdr(&tf)
                };
                let back: TFMessage =
                    decode_cdr(&bytes).map_err(|e| TestCaseError::fail(e.to_string()))?;
                let (a, b) = (
                    &back.transforms[0].transform.translation,
                    &tf.transforms[0].transform.translation,
                );
                prop_assert_eq!(
                    [a.x.to_bits(), a.y.to_bits(), a.z.to_bits()],
                    [b.x.to_bits(), b.y.to_bits(), b.z.to_bits()]
                );
                prop_assert_eq!(&back.transforms[0].header, &tf.transforms[0].header);
                prop_assert_eq!(
                    &back.transforms[0].child_frame_id,
                    &tf.transforms[0].child_frame_id
                );
                Ok(())
            },
        )
        .unwrap();

    // 4. Arbitrary bytes after the MCAP magic.
    runner()
        .run(&proptest::collection::vec(any::<u8>(), 0..1500), |body| {
            let bytes = [b"\x89MCAP0\r\n".as_slice(), &body].concat();
            check_mcap(&bytes)?;
            check_mcap(&body)
        })
        .unwrap();

    // 5. Mutated and truncated valid bags (zstd, lz4, uncompressed, unchunked).
    let bags = small_bags();
    runner()
        .run(
            &(
                0..bags.len(),
                proptest::collection::vec((any::<usize>(), any::<u8>()), 0..8),
                proptest::option::of(any::<usize>()),
            ),
            |(k, flips, cut)| check_mcap(&mutate(&bags[k], &flips, cut)),
        )
        .unwrap();

    // 6. Valid bags with a random record-length field blown up (a 64-bit length at a random
    //    8-byte-aligned offset set to a huge value): must not allocate it.
    runner()
        .run(
            &(0..bags.len(), any::<usize>(), 1u64..u64::MAX),
            |(k, pos, len)| {
                let mut b = bags[k].clone();
                let i = 8 + (pos % (b.len() - 16));
                b[i..i + 8].copy_from_slice(&len.to_le_bytes());
                check_mcap(&b)
            },
        )
        .unwrap();

    eprintln!(
        "6 properties x {n} cases in {:.1} s",
        start.elapsed().as_secs_f64()
    );
}

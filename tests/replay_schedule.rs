//! Replay runs the live node's per-obstacle loop on the bag's log time: refits on the
//! obstacle's slot of `prediction_period` (one obstacle alone: the middle of the period), a paused
//! input refitted once, and a `stale` notice `stale_timeout` after the last sample, in a pause
//! and after the end of the bag, as the live node publishes them.

mod common;

use obstacle_forecaster::bag::{read_bag, BagWriter, Qos, WriterOptions};
use obstacle_forecaster::cli::replay::settings_for;
use obstacle_forecaster::engine::PredictorKind;
use obstacle_forecaster::msgs::builtin_interfaces::Time;
use obstacle_forecaster::msgs::decode_cdr;
use obstacle_forecaster::msgs::geometry_msgs::PoseStamped;
use obstacle_forecaster::msgs::obstacle_forecast::ObstacleForecast;
use obstacle_forecaster::msgs::std_msgs::Header;
use obstacle_forecaster::node::ros_args::RosArgs;
use obstacle_forecaster::replay::{replay, Pace, ReplayOptions, Truth};

const MS: u64 = 1_000_000;
/// The bag's first log time (a multiple of the period).
const T0: u64 = 1_000_000 * 1_000 * MS;

#[test]
fn replay_refits_on_the_node_s_slots_and_goes_stale_in_a_pause_and_at_the_end() {
    let dir = common::tempdir();
    let bag = dir.path().join("pause");
    let mut w = BagWriter::create(&bag, &WriterOptions::default()).unwrap();
    let topic = w
        .add_topic::<PoseStamped>("/p/pose", &Qos::default())
        .unwrap();
    // 50 Hz for 4 s, a 3 s pause, 50 Hz for 4 s more (a straight line).
    let stamps: Vec<u64> = (0..200)
        .map(|k| T0 + k * 20 * MS)
        .chain((0..200).map(|k| T0 + 7_000 * MS + k * 20 * MS))
        .collect();
    for &ns in &stamps {
        let t = (ns - T0) as f64 * 1e-9;
        let mut p = PoseStamped {
            header: Header::new(Time::from_nanos(ns as i64), "map"),
            ..Default::default()
        };
        p.pose.position.x = 0.5 * t;
        w.write(topic, ns, &p).unwrap();
    }
    w.finish().unwrap();

    let ros = RosArgs::parse(&[
        "--ros-args",
        "-p",
        "prediction_period:=0.1",
        "-p",
        "stale_timeout:=1.0",
    ])
    .unwrap();
    let (settings, auto) = settings_for(&bag, &[], &ros).unwrap();
    let out = dir.path().join("out");
    let opts = ReplayOptions {
        out: Some(out.clone()),
        pace: Pace::Fast,
        truth: Truth::Input,
        progress: false,
        eval_schedule: false,
        keep: false,
    };
    let factory = settings.factory(PredictorKind::CvKf).unwrap();
    let rep = replay(&bag, &settings, auto, factory, &opts).unwrap();
    assert_eq!(rep.obstacles.len(), 1);

    let b = read_bag(&out).unwrap();
    let mut paths = Vec::new();
    let mut stale = Vec::new();
    for m in b.messages_on("/p/forecast") {
        let f: ObstacleForecast = decode_cdr(&m.data).unwrap();
        if f.status == ObstacleForecast::STATUS_STALE {
            stale.push(m.log_time);
        } else {
            paths.push(m.log_time);
        }
    }
    let ms = |t: u64| (t - T0) / MS;
    let st: Vec<u64> = stale.iter().map(|&t| ms(t)).collect();
    let got: Vec<u64> = paths.iter().map(|&t| ms(t)).collect();
    // Timer ticks every 0.1 s of log time from the first message. Two stale notices, on the
    // first tick more than `stale_timeout` after the last sample before the pause (3.98 s)
    // and after the last one of the bag (10.98 s).
    assert_eq!(st, [5_000, 12_000], "stale at {st:?} ms");
    // The first sample is fitted; then one refit per period on the first sample at or after the
    // obstacle's slot (alone: the middle of the period, 50 ms); the paused input's last sample
    // on the first tick a period after it (4.1 s); the first sample after the pause at once;
    // the bag's last sample on the first tick a period after it (11.1 s).
    let mut want = vec![0];
    want.extend((0..40).map(|k| 60 + 100 * k));
    want.push(4_100);
    want.push(7_000);
    want.extend((0..40).map(|k| 7_060 + 100 * k));
    want.push(11_100);
    assert_eq!(got, want);
    assert_eq!(rep.obstacles[0].forecasts, want.len());
}

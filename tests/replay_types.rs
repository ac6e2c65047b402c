//! Replay of the other input types (nav_msgs/Odometry, geometry_msgs/PointStamped,
//! geometry_msgs/PoseWithCovarianceStamped) with bad samples mixed in: every pose topic of the bag
//! becomes an obstacle, NaN samples are dropped and counted, a frame_id change resets the history,
//! nothing non-finite comes out, and a straight constant-velocity track is forecast closely.

mod common;

use obstacle_forecaster::bag::{BagWriter, Qos, WriterOptions};
use obstacle_forecaster::cli::replay::settings_for;
use obstacle_forecaster::engine::PredictorKind;
use obstacle_forecaster::msgs::builtin_interfaces::Time;
use obstacle_forecaster::msgs::geometry_msgs::{Point, PointStamped, PoseWithCovarianceStamped};
use obstacle_forecaster::msgs::nav_msgs::Odometry;
use obstacle_forecaster::msgs::std_msgs::Header;
use obstacle_forecaster::node::ros_args::RosArgs;
use obstacle_forecaster::replay::{replay, Pace, ReplayOptions, Truth};

#[test]
fn odometry_point_and_pose_with_covariance_inputs_replay() {
    let dir = common::tempdir();
    let bag = dir.path().join("types");
    let mut w = BagWriter::create(&bag, &WriterOptions::default()).unwrap();
    let q = Qos::default();
    let odom = w.add_topic::<Odometry>("/a/odom", &q).unwrap();
    let point = w.add_topic::<PointStamped>("/b/point", &q).unwrap();
    let cov = w
        .add_topic::<PoseWithCovarianceStamped>("/c/pose", &q)
        .unwrap();
    for k in 0..120i64 {
        let ns = 1_000_000_000 + k * 50_000_000; // 20 Hz for 6 s
        let t = k as f64 * 0.05;
        let p = Point {
            x: 1.0 + 0.8 * t,
            y: -0.5 * t,
            z: 1.0,
        };
        let frame = if k >= 60 { "odom" } else { "map" };
        let mut o = Odometry {
            header: Header::new(Time::from_nanos(ns), "map"),
            ..Default::default()
        };
        o.pose.pose.position = if k == 30 {
            Point { x: f64::NAN, ..p }
        } else {
            p
        };
        w.write(odom, ns as u64, &o).unwrap();
        w.write(
            point,
            ns as u64,
            &PointStamped {
                header: Header::new(Time::from_nanos(ns), frame),
                point: p,
            },
        )
        .unwrap();
        let mut c = PoseWithCovarianceStamped {
            header: Header::new(Time::from_nanos(ns), "map"),
            ..Default::default()
        };
        c.pose.pose.position = p;
        w.write(cov, ns as u64, &c).unwrap();
    }
    w.finish().unwrap();

    let (settings, auto) = settings_for(&bag, &[], &RosArgs::default()).unwrap();
    assert!(auto);
    let factory = settings.factory(PredictorKind::CvKf).unwrap();
    let out = dir.path().join("out");
    let opts = ReplayOptions {
        out: Some(out.clone()),
        pace: Pace::Fast,
        truth: Truth::Auto,
        progress: false,
        eval_schedule: false,
        keep: false,
    };
    let rep = replay(&bag, &settings, auto, factory, &opts).unwrap();
    let ids: Vec<&str> = rep.obstacles.iter().map(|o| o.id.as_str()).collect();
    assert_eq!(ids, ["a/odom", "b/point", "c"]);
    for o in &rep.obstacles {
        assert!(o.all_finite, "{}", o.id);
        assert!(o.forecasts >= 50, "{}: {} forecasts", o.id, o.forecasts);
        assert_eq!(o.undecodable, 0);
        let fde1 = o.summary.fde_1.unwrap();
        assert!(
            fde1 < 0.05,
            "{}: constant velocity forecast 1 s ahead off by {fde1} m",
            o.id
        );
    }
    assert_eq!(rep.obstacles[0].counters.non_finite, 1);
    assert_eq!(rep.obstacles[1].counters.frame_resets, 1);
    assert_eq!(rep.obstacles[2].counters.accepted, 120);
    // The output bag holds the outputs of all three under their ids.
    let b = obstacle_forecaster::bag::read_bag(&out).unwrap();
    let counts = b.topic_counts();
    for topic in [
        "/a/odom/forecast",
        "/b/point/predicted_path",
        "/c/forecast",
        "/obstacle_forecaster/markers",
    ] {
        assert!(
            counts.get(topic).copied().unwrap_or(0) >= 50,
            "{topic}: {counts:?}"
        );
    }
}

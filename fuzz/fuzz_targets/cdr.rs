//! CDR payloads (4-byte encapsulation header, either byte order) decoded as the message types
//! the node and `replay` take in: PoseStamped, PoseWithCovarianceStamped, Odometry,
//! PointStamped (the node's inputs), TFMessage (bags) and rosgraph_msgs/Clock (`/clock`). The
//! first input byte picks the type, the rest is the payload.
//!
//! Properties: no panic; a decoded message re-encodes to bytes that decode to a message encoding
//! to the same bytes; a decoded input sample goes through the per-obstacle pipeline (plausibility
//! gates, refit with the hold baseline) to outputs that are finite and of bounded size.
#![no_main]

use libfuzzer_sys::fuzz_target;
use obstacle_forecaster::engine::baselines::{Hold, HoldConfig};
use obstacle_forecaster::engine::Predictor;
use obstacle_forecaster::forecast_msgs::forecast_is_finite;
use obstacle_forecaster::msgs::geometry_msgs::{
    PointStamped, PoseStamped, PoseWithCovarianceStamped,
};
use obstacle_forecaster::msgs::nav_msgs::Odometry;
use obstacle_forecaster::msgs::rosgraph_msgs::Clock;
use obstacle_forecaster::msgs::tf2_msgs::TFMessage;
use obstacle_forecaster::msgs::{decode_cdr, encode_cdr, RosMsg};
use obstacle_forecaster::pipeline::{
    InputSample, Pipeline, PipelineSettings, PredictorFactory, MAX_FRAME_ID_BYTES,
};
use std::sync::Arc;

/// Decodes `payload` as `M`; when it decodes, checks that encoding is a fixed point.
fn decode<M: RosMsg>(payload: &[u8]) -> Option<M> {
    let m: M = decode_cdr(payload).ok()?;
    let once = encode_cdr(&m);
    let again: M = decode_cdr(&once).expect("our own encoding decodes");
    assert_eq!(encode_cdr(&again), once, "{}", M::type_name());
    Some(m)
}

/// Feeds one sample (twice: as the first one and after a kept one) to a pipeline and checks
/// what a refit would publish.
fn through_pipeline(s: InputSample) {
    let factory: PredictorFactory =
        Arc::new(|| Box::new(Hold::new(HoldConfig::default())) as Box<dyn Predictor>);
    let mut pl = Pipeline::new("fuzz", PipelineSettings::default(), factory);
    let first = InputSample {
        stamp_ns: s.stamp_ns.saturating_sub(100_000_000),
        frame_id: "map".into(),
        p: [0.0; 3],
    };
    for sample in [first, s.clone()] {
        let offer = pl.offer_at(&sample, Some(s.stamp_ns));
        if let Some((_, msg)) = offer.warning(&sample) {
            assert!(msg.len() < 512, "warning of {} bytes", msg.len());
        }
        let Some(out) = pl.refit() else { continue };
        let lim = PipelineSettings::default().max_position_m;
        for p in &out.path.poses {
            let q = &p.pose.position;
            assert!(
                [q.x, q.y, q.z]
                    .iter()
                    .all(|v| v.is_finite() && v.abs() <= lim),
                "{q:?}"
            );
            assert!(p.header.frame_id.len() <= MAX_FRAME_ID_BYTES);
            assert!(p.header.stamp.sec >= out.path.header.stamp.sec);
        }
        let f = &out.forecast;
        assert!(forecast_is_finite(f), "{f:?}");
        let d = &out.debug;
        for v in [d.window_length, d.model_weight, d.tau, d.nu, d.fit_time] {
            assert!(v.is_finite(), "{d:?}");
        }
        assert!(encode_cdr(&out.path).len() < 64 * 1024);
        assert!(encode_cdr(f).len() < 64 * 1024);
        assert!(encode_cdr(d).len() < 64 * 1024);
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&which, payload)) = data.split_first() else {
        return;
    };
    match which % 6 {
        0 => {
            if let Some(m) = decode::<PoseStamped>(payload) {
                through_pipeline((&m).into());
            }
        }
        1 => {
            if let Some(m) = decode::<PoseWithCovarianceStamped>(payload) {
                through_pipeline((&m).into());
            }
        }
        2 => {
            if let Some(m) = decode::<Odometry>(payload) {
                through_pipeline((&m).into());
            }
        }
        3 => {
            if let Some(m) = decode::<PointStamped>(payload) {
                through_pipeline((&m).into());
            }
        }
        4 => {
            let _ = decode::<TFMessage>(payload);
        }
        _ => {
            let _ = decode::<Clock>(payload);
        }
    }
});

//! `obstacle_forecaster_msgs/msg/ObstacleForecast`: our own forecast message, defined in
//! `msg_schemas/msg/ObstacleForecast.msg` (a real ROS 2 interface package) and mirrored here
//! field by field, so the node publishes it and bags embed its exact `.msg` text.

use super::builtin_interfaces::{Duration, Time, DURATION, TIME};
use super::def::{f, m, p, seq, MsgDef, Prim};
use super::geometry_msgs::{Pose, POSE};
use super::std_msgs::{Header, HEADER};
use serde::{Deserialize, Serialize};

/// The `.msg` text, verbatim from `msg_schemas/msg/ObstacleForecast.msg`.
pub const OBSTACLE_FORECAST_MSG: &str = include_str!("../../msg_schemas/msg/ObstacleForecast.msg");

/// Forecast of one obstacle. Positions in `header.frame_id`, m; times absolute; all finite.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ObstacleForecast {
    /// Stamp of the newest input sample used; the input's frame.
    pub header: Header,
    /// Obstacle id.
    pub obstacle_id: String,
    /// One of the `STATUS_*` constants.
    pub status: u8,
    /// The status' name (`ok`, `fallback_cv`, …, `stale`).
    pub status_text: String,
    /// Step between forecast poses.
    pub time_step: Duration,
    /// Absolute time of each pose.
    pub stamps: Vec<Time>,
    /// Median positions (identity orientation), m.
    pub poses: Vec<Pose>,
    /// 9 values per pose: row-major 3×3 position covariance, m².
    pub position_covariance: Vec<f64>,
    /// 50 % band radius per pose, m: the larger of the members' radius and the recent errors'
    /// 50 % quantile at that lead (see `engine::band`).
    pub band50_radius: Vec<f64>,
    /// 90 % band radius per pose, m (as `band50_radius`, with the 90 % quantile).
    pub band90_radius: Vec<f64>,
    /// Ensemble members behind the spread.
    pub member_count: u32,
    /// Fitted window length, s.
    pub window_length: f64,
    /// Samples in the fitted window.
    pub window_samples: u32,
    /// Selected threshold τ.
    pub tau: f64,
    /// Selected SR3 relaxation ν.
    pub nu: f64,
    /// The model as equations (≤ 4 KiB).
    pub model: String,
    /// Wall time of the refit, s.
    pub fit_time: f64,
}

#[allow(missing_docs)]
impl ObstacleForecast {
    pub const STATUS_OK: u8 = 0;
    pub const STATUS_FALLBACK_HOLD: u8 = 1;
    pub const STATUS_FALLBACK_CONSTANT_VELOCITY: u8 = 2;
    pub const STATUS_FALLBACK_CONSTANT_ACCELERATION: u8 = 3;
    pub const STATUS_INSUFFICIENT_DATA: u8 = 4;
    pub const STATUS_STALE: u8 = 5;
    pub const STATUS_DIVERGED: u8 = 6;
    /// Largest number of steps a forecast message carries (keeps it well under 64 KiB).
    pub const MAX_STEPS: usize = 200;
    /// Largest `model` text, bytes.
    pub const MAX_MODEL_BYTES: usize = 4096;
}

/// Definition of [`ObstacleForecast`].
pub static OBSTACLE_FORECAST: MsgDef = MsgDef {
    name: "obstacle_forecaster_msgs/msg/ObstacleForecast",
    text: OBSTACLE_FORECAST_MSG,
    fields: &[
        f("header", m(&HEADER)),
        f("obstacle_id", p(Prim::String)),
        f("status", p(Prim::U8)),
        f("status_text", p(Prim::String)),
        f("time_step", m(&DURATION)),
        seq("stamps", m(&TIME)),
        seq("poses", m(&POSE)),
        seq("position_covariance", p(Prim::F64)),
        seq("band50_radius", p(Prim::F64)),
        seq("band90_radius", p(Prim::F64)),
        f("member_count", p(Prim::U32)),
        f("window_length", p(Prim::F64)),
        f("window_samples", p(Prim::U32)),
        f("tau", p(Prim::F64)),
        f("nu", p(Prim::F64)),
        f("model", p(Prim::String)),
        f("fit_time", p(Prim::F64)),
    ],
};
crate::ros_message!(ObstacleForecast, OBSTACLE_FORECAST);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::{decode_cdr, encode_cdr, RosMsg};

    /// The field list above and the `.msg` file must name the same fields in the same order.
    #[test]
    fn fields_match_the_msg_file() {
        let from_file: Vec<&str> = OBSTACLE_FORECAST_MSG
            .lines()
            .map(|l| l.split('#').next().unwrap().trim())
            .filter(|l| !l.is_empty() && !l.contains('='))
            .map(|l| l.split_whitespace().nth(1).unwrap())
            .collect();
        let ours: Vec<&str> = OBSTACLE_FORECAST.fields.iter().map(|f| f.name).collect();
        assert_eq!(from_file, ours);
        assert_eq!(
            ObstacleForecast::dds_type_name(),
            "obstacle_forecaster_msgs::msg::dds_::ObstacleForecast_"
        );
    }

    #[test]
    fn largest_message_stays_under_64_kib() {
        let n = ObstacleForecast::MAX_STEPS;
        let msg = ObstacleForecast {
            header: Header::new(Time::default(), "a_rather_long_frame_name_for_the_map"),
            obstacle_id: "x".repeat(64),
            status_text: "insufficient_data".into(),
            stamps: vec![Time::default(); n],
            poses: vec![Pose::default(); n],
            position_covariance: vec![0.0; 9 * n],
            band50_radius: vec![0.0; n],
            band90_radius: vec![0.0; n],
            model: "m".repeat(ObstacleForecast::MAX_MODEL_BYTES),
            ..Default::default()
        };
        let bytes = encode_cdr(&msg);
        assert!(bytes.len() < 40 * 1024, "{} bytes", bytes.len());
        assert_eq!(decode_cdr::<ObstacleForecast>(&bytes).unwrap(), msg);
    }
}

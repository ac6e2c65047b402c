//! `obstacle_forecaster_msgs`: our own interface package, defined in `msg_schemas/msg/*.msg` (a
//! real ROS 2 interface package) and mirrored here field by field, so the node publishes its types
//! and bags embed their exact `.msg` texts.
//!
//! - [`ObstacleForecast`] (`/<id>/forecast`): the state at `header.stamp`, one [`ForecastStep`]
//!   per step, the obstacle's radius and up to [`ObstacleForecast::MAX_HYPOTHESES`]
//!   [`ForecastHypothesis`] paths;
//! - [`ObstacleForecastArray`] (`~/forecasts`): every obstacle's newest forecast of a refit round;
//! - [`ForecastDebug`] (`~/debug`): how a forecast was made (model text, τ, ν, fit time).

use super::builtin_interfaces::{Duration, Time, DURATION, TIME};
use super::cdr::fixed_array;
use super::def::{arr, f, m, p, seq, MsgDef, Prim};
use super::geometry_msgs::{Point, Vector3, POINT, VECTOR3};
use super::std_msgs::{Header, HEADER};
use serde::{Deserialize, Serialize};

/// The `.msg` text, verbatim from `msg_schemas/msg/ObstacleForecast.msg`.
pub const OBSTACLE_FORECAST_MSG: &str = include_str!("../../msg_schemas/msg/ObstacleForecast.msg");
/// The `.msg` text, verbatim from `msg_schemas/msg/ForecastStep.msg`.
pub const FORECAST_STEP_MSG: &str = include_str!("../../msg_schemas/msg/ForecastStep.msg");
/// The `.msg` text, verbatim from `msg_schemas/msg/ForecastHypothesis.msg`.
pub const FORECAST_HYPOTHESIS_MSG: &str =
    include_str!("../../msg_schemas/msg/ForecastHypothesis.msg");
/// The `.msg` text, verbatim from `msg_schemas/msg/ObstacleForecastArray.msg`.
pub const OBSTACLE_FORECAST_ARRAY_MSG: &str =
    include_str!("../../msg_schemas/msg/ObstacleForecastArray.msg");
/// The `.msg` text, verbatim from `msg_schemas/msg/ForecastDebug.msg`.
pub const FORECAST_DEBUG_MSG: &str = include_str!("../../msg_schemas/msg/ForecastDebug.msg");

/// One forecast step. Units: m, m/s, m²; frame: the forecast's `header.frame_id`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForecastStep {
    /// Absolute time of the step.
    pub stamp: Time,
    /// Median position, m.
    pub position: Point,
    /// Velocity, m/s: the path's central difference (one-sided at the ends).
    pub velocity: Vector3,
    /// Calibrated 3×3 position covariance, row-major, m²; never zero.
    #[serde(with = "fixed_array")]
    pub position_covariance: [f64; 9],
    /// Radius around `position` holding 50 % of the errors observed at this lead, m.
    pub band50_radius: f64,
    /// Radius around `position` holding 90 % of the errors observed at this lead, m.
    pub band90_radius: f64,
}

impl Default for ForecastStep {
    fn default() -> Self {
        Self {
            stamp: Time::default(),
            position: Point::default(),
            velocity: Vector3::default(),
            position_covariance: [0.0; 9],
            band50_radius: 0.0,
            band90_radius: 0.0,
        }
    }
}

/// Definition of [`ForecastStep`].
pub static FORECAST_STEP: MsgDef = MsgDef {
    name: "obstacle_forecaster_msgs/msg/ForecastStep",
    text: FORECAST_STEP_MSG,
    fields: &[
        f("stamp", m(&TIME)),
        f("position", m(&POINT)),
        f("velocity", m(&VECTOR3)),
        arr("position_covariance", p(Prim::F64), 9),
        f("band50_radius", p(Prim::F64)),
        f("band90_radius", p(Prim::F64)),
    ],
};
crate::ros_message!(ForecastStep, FORECAST_STEP);

/// One candidate path behind a forecast, with its weight in it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ForecastHypothesis {
    /// One of the `KIND_*` constants.
    pub kind: u8,
    /// Its weight in the forecast, 0..1.
    pub weight: f64,
    /// Its positions at the forecast's step stamps, m.
    pub positions: Vec<Point>,
}

#[allow(missing_docs)]
impl ForecastHypothesis {
    pub const KIND_MODEL: u8 = 0;
    pub const KIND_CONSTANT_VELOCITY: u8 = 1;
    pub const KIND_CONSTANT_ACCELERATION: u8 = 2;
    pub const KIND_STILL: u8 = 3;
    /// `KIND_IMM`.
    pub const KIND_IMM: u8 = 4;
}

/// Definition of [`ForecastHypothesis`].
pub static FORECAST_HYPOTHESIS: MsgDef = MsgDef {
    name: "obstacle_forecaster_msgs/msg/ForecastHypothesis",
    text: FORECAST_HYPOTHESIS_MSG,
    fields: &[
        f("kind", p(Prim::U8)),
        f("weight", p(Prim::F64)),
        seq("positions", m(&POINT)),
    ],
};
crate::ros_message!(ForecastHypothesis, FORECAST_HYPOTHESIS);

/// Forecast of one obstacle. Positions in `header.frame_id`, m; times absolute; all finite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObstacleForecast {
    /// Stamp of the newest input sample (also the time of the state); the input's frame.
    pub header: Header,
    /// Obstacle id.
    pub obstacle_id: String,
    /// One of the `STATUS_*` constants.
    pub status: u8,
    /// The status' name (`ok`, `fallback_cv`, …, `stale`).
    pub status_text: String,
    /// Radius of the obstacle's body, m (`obstacle_radii`).
    pub radius: f64,
    /// Estimated position at `header.stamp`, m.
    pub position: Point,
    /// Estimated velocity at `header.stamp`, m/s.
    pub velocity: Vector3,
    /// Row-major 6×6 covariance over (x, y, z, vx, vy, vz): m², m²/s, m²/s².
    #[serde(with = "fixed_array")]
    pub state_covariance: [f64; 36],
    /// Step between forecast steps.
    pub time_step: Duration,
    /// One entry per step (empty when stale or without data).
    pub steps: Vec<ForecastStep>,
    /// The candidate paths, most weighted first (at most [`Self::MAX_HYPOTHESES`]).
    pub hypotheses: Vec<ForecastHypothesis>,
}

impl Default for ObstacleForecast {
    fn default() -> Self {
        Self {
            header: Header::default(),
            obstacle_id: String::new(),
            status: 0,
            status_text: String::new(),
            radius: 0.0,
            position: Point::default(),
            velocity: Vector3::default(),
            state_covariance: [0.0; 36],
            time_step: Duration::default(),
            steps: Vec::new(),
            hypotheses: Vec::new(),
        }
    }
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
    /// `STATUS_FALLBACK_IMM`.
    pub const STATUS_FALLBACK_IMM: u8 = 7;
    /// Largest number of steps a forecast message carries (`MAX_STEPS` of the `.msg`).
    pub const MAX_STEPS: usize = 200;
    /// Largest number of hypotheses a forecast message carries (`MAX_HYPOTHESES` of the `.msg`).
    pub const MAX_HYPOTHESES: usize = 5;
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
        f("radius", p(Prim::F64)),
        f("position", m(&POINT)),
        f("velocity", m(&VECTOR3)),
        arr("state_covariance", p(Prim::F64), 36),
        f("time_step", m(&DURATION)),
        seq("steps", m(&FORECAST_STEP)),
        seq("hypotheses", m(&FORECAST_HYPOTHESIS)),
    ],
};
crate::ros_message!(ObstacleForecast, OBSTACLE_FORECAST);

/// Every obstacle's newest forecast of a refit round, under one header.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ObstacleForecastArray {
    /// The node's clock when the round ended; the common frame, or empty.
    pub header: Header,
    /// One forecast per obstacle (each with its own header).
    pub forecasts: Vec<ObstacleForecast>,
}

/// Definition of [`ObstacleForecastArray`].
pub static OBSTACLE_FORECAST_ARRAY: MsgDef = MsgDef {
    name: "obstacle_forecaster_msgs/msg/ObstacleForecastArray",
    text: OBSTACLE_FORECAST_ARRAY_MSG,
    fields: &[
        f("header", m(&HEADER)),
        seq("forecasts", m(&OBSTACLE_FORECAST)),
    ],
};
crate::ros_message!(ObstacleForecastArray, OBSTACLE_FORECAST_ARRAY);

/// How a forecast was made (published on `~/debug` beside each `/<id>/forecast`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ForecastDebug {
    /// The forecast's header.
    pub header: Header,
    /// Obstacle id.
    pub obstacle_id: String,
    /// The forecast's status (`ObstacleForecast::STATUS_*`).
    pub status: u8,
    /// Ensemble members behind the spread.
    pub member_count: u32,
    /// Fitted window length, s.
    pub window_length: f64,
    /// Samples in the fitted window.
    pub window_samples: u32,
    /// Weight of the identified model in the forecast, 0..1.
    pub model_weight: f64,
    /// Selected threshold τ (0 without a model).
    pub tau: f64,
    /// Selected SR3 relaxation ν (0 without a model).
    pub nu: f64,
    /// The model as equations (≤ [`ForecastDebug::MAX_MODEL_BYTES`]).
    pub model: String,
    /// Wall time of the refit, s.
    pub fit_time: f64,
}

impl ForecastDebug {
    /// Largest `model` text, bytes.
    pub const MAX_MODEL_BYTES: usize = 4096;
}

/// Definition of [`ForecastDebug`].
pub static FORECAST_DEBUG: MsgDef = MsgDef {
    name: "obstacle_forecaster_msgs/msg/ForecastDebug",
    text: FORECAST_DEBUG_MSG,
    fields: &[
        f("header", m(&HEADER)),
        f("obstacle_id", p(Prim::String)),
        f("status", p(Prim::U8)),
        f("member_count", p(Prim::U32)),
        f("window_length", p(Prim::F64)),
        f("window_samples", p(Prim::U32)),
        f("model_weight", p(Prim::F64)),
        f("tau", p(Prim::F64)),
        f("nu", p(Prim::F64)),
        f("model", p(Prim::String)),
        f("fit_time", p(Prim::F64)),
    ],
};
crate::ros_message!(ForecastDebug, FORECAST_DEBUG);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::{decode_cdr, encode_cdr, RosMsg};

    /// `(type, name)` of every field of a `.msg` text, in order (constants left out).
    fn fields_of(text: &str) -> Vec<(&str, &str)> {
        text.lines()
            .map(|l| l.split('#').next().unwrap().trim())
            .filter(|l| !l.is_empty() && !l.contains('='))
            .map(|l| {
                let mut w = l.split_whitespace();
                (w.next().unwrap(), w.next().unwrap())
            })
            .collect()
    }

    /// The `.msg` spelling of a mirrored field's type.
    fn spelled(field: &crate::msgs::def::Field) -> String {
        use crate::msgs::def::{FieldType, Kind};
        let base = match field.ty {
            FieldType::Prim(p) => match p {
                Prim::U8 => "uint8".to_string(),
                Prim::U16 => "uint16".into(),
                Prim::U32 => "uint32".into(),
                Prim::F64 => "float64".into(),
                Prim::String => "string".into(),
                other => format!("{other:?}"),
            },
            FieldType::Msg(d) => {
                let short = d.short_name();
                // same-package types are written without their package
                match short.strip_prefix("obstacle_forecaster_msgs/") {
                    Some(local) => local.to_string(),
                    None => short,
                }
            }
        };
        match field.kind {
            Kind::Single => base,
            Kind::Array(n) => format!("{base}[{n}]"),
            Kind::Seq => format!("{base}[]"),
        }
    }

    /// The field lists above and the `.msg` files name the same fields, of the same types, in
    /// the same order.
    #[test]
    fn fields_match_the_msg_files() {
        for def in [
            &OBSTACLE_FORECAST,
            &FORECAST_STEP,
            &FORECAST_HYPOTHESIS,
            &OBSTACLE_FORECAST_ARRAY,
            &FORECAST_DEBUG,
        ] {
            let from_file = fields_of(def.text);
            let ours: Vec<(String, &str)> =
                def.fields.iter().map(|f| (spelled(f), f.name)).collect();
            let from_file: Vec<(String, &str)> = from_file
                .into_iter()
                .map(|(t, n)| (t.to_string(), n))
                .collect();
            assert_eq!(from_file, ours, "{}", def.name);
        }
        assert_eq!(
            ObstacleForecast::dds_type_name(),
            "obstacle_forecaster_msgs::msg::dds_::ObstacleForecast_"
        );
    }

    /// The constants of the `.msg` files and of the structs agree.
    #[test]
    fn constants_match_the_msg_files() {
        let consts = |text: &str| -> Vec<(String, u64)> {
            text.lines()
                .map(|l| l.split('#').next().unwrap().trim())
                .filter_map(|l| {
                    let (lhs, v) = l.split_once('=')?;
                    let name = lhs.split_whitespace().nth(1)?;
                    Some((name.to_string(), v.trim().parse().ok()?))
                })
                .collect()
        };
        let fc = consts(OBSTACLE_FORECAST_MSG);
        let want: Vec<(String, u64)> = [
            ("STATUS_OK", ObstacleForecast::STATUS_OK as u64),
            (
                "STATUS_FALLBACK_HOLD",
                ObstacleForecast::STATUS_FALLBACK_HOLD as u64,
            ),
            (
                "STATUS_FALLBACK_CONSTANT_VELOCITY",
                ObstacleForecast::STATUS_FALLBACK_CONSTANT_VELOCITY as u64,
            ),
            (
                "STATUS_FALLBACK_CONSTANT_ACCELERATION",
                ObstacleForecast::STATUS_FALLBACK_CONSTANT_ACCELERATION as u64,
            ),
            (
                "STATUS_INSUFFICIENT_DATA",
                ObstacleForecast::STATUS_INSUFFICIENT_DATA as u64,
            ),
            ("STATUS_STALE", ObstacleForecast::STATUS_STALE as u64),
            ("STATUS_DIVERGED", ObstacleForecast::STATUS_DIVERGED as u64),
            (
                "STATUS_FALLBACK_IMM",
                ObstacleForecast::STATUS_FALLBACK_IMM as u64,
            ),
            ("MAX_STEPS", ObstacleForecast::MAX_STEPS as u64),
            ("MAX_HYPOTHESES", ObstacleForecast::MAX_HYPOTHESES as u64),
        ]
        .iter()
        .map(|(n, v)| (n.to_string(), *v))
        .collect();
        assert_eq!(fc, want);
        let kinds: Vec<(String, u64)> = [
            ("KIND_MODEL", ForecastHypothesis::KIND_MODEL),
            (
                "KIND_CONSTANT_VELOCITY",
                ForecastHypothesis::KIND_CONSTANT_VELOCITY,
            ),
            (
                "KIND_CONSTANT_ACCELERATION",
                ForecastHypothesis::KIND_CONSTANT_ACCELERATION,
            ),
            ("KIND_STILL", ForecastHypothesis::KIND_STILL),
            ("KIND_IMM", ForecastHypothesis::KIND_IMM),
        ]
        .iter()
        .map(|(n, v)| (n.to_string(), *v as u64))
        .collect();
        assert_eq!(consts(FORECAST_HYPOTHESIS_MSG), kinds);
    }

    /// rosbag2's schema text for a type with same-package dependencies: `MSG: pkg/Type`
    /// sections, each dependency once, depth first, dependencies sorted by `pkg/Type`.
    #[test]
    fn schema_text_names_same_package_types_as_rosbag2_does() {
        let s = ObstacleForecastArray::schema_text();
        let sep = format!("\n{}\n", "=".repeat(80));
        let names: Vec<&str> = s
            .split(&sep)
            .skip(1)
            .map(|p| p.lines().next().unwrap())
            .collect();
        assert_eq!(
            names,
            [
                "MSG: obstacle_forecaster_msgs/ObstacleForecast",
                "MSG: builtin_interfaces/Duration",
                "MSG: geometry_msgs/Point",
                "MSG: geometry_msgs/Vector3",
                "MSG: obstacle_forecaster_msgs/ForecastHypothesis",
                "MSG: obstacle_forecaster_msgs/ForecastStep",
                "MSG: builtin_interfaces/Time",
                "MSG: std_msgs/Header",
            ]
        );
        assert!(s.starts_with(OBSTACLE_FORECAST_ARRAY_MSG));
    }

    /// The largest message the node sends: 200 steps, 5 hypotheses of 200 points, a 64-byte id
    /// and a long frame. Prints its size (reported in launch_notes.md).
    #[test]
    fn largest_message_stays_under_64_kib_and_round_trips() {
        let n = ObstacleForecast::MAX_STEPS;
        let step = ForecastStep {
            stamp: Time {
                sec: 1_700_000_000,
                nanosec: 123_456_789,
            },
            position: Point {
                x: 1.0,
                y: -2.0,
                z: 3.0,
            },
            velocity: Vector3 {
                x: 0.5,
                y: 0.25,
                z: -0.125,
            },
            position_covariance: [0.01, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.01],
            band50_radius: 0.1,
            band90_radius: 0.2,
        };
        let hyp = |kind| ForecastHypothesis {
            kind,
            weight: 0.25,
            positions: vec![Point::default(); n],
        };
        let msg = ObstacleForecast {
            header: Header::new(
                Time::default(),
                "f".repeat(crate::node::params::MAX_FRAME_ID_BYTES),
            ),
            obstacle_id: "x".repeat(64),
            status: ObstacleForecast::STATUS_FALLBACK_CONSTANT_ACCELERATION,
            status_text: "insufficient_data".into(),
            radius: 0.5,
            state_covariance: [1e-4; 36],
            steps: vec![step; n],
            hypotheses: (0..ObstacleForecast::MAX_HYPOTHESES as u8)
                .map(hyp)
                .collect(),
            ..Default::default()
        };
        let bytes = encode_cdr(&msg);
        println!(
            "ObstacleForecast at {n} steps and {} hypotheses of {n} points: {} bytes",
            msg.hypotheses.len(),
            bytes.len()
        );
        assert!(bytes.len() < 64 * 1024, "{} bytes", bytes.len());
        assert_eq!(decode_cdr::<ObstacleForecast>(&bytes).unwrap(), msg);
        let arr = ObstacleForecastArray {
            header: Header::new(Time::default(), "map"),
            forecasts: vec![msg.clone(), msg],
        };
        let b2 = encode_cdr(&arr);
        assert_eq!(decode_cdr::<ObstacleForecastArray>(&b2).unwrap(), arr);
        let dbg = ForecastDebug {
            obstacle_id: "x".repeat(64),
            model: "m".repeat(ForecastDebug::MAX_MODEL_BYTES),
            fit_time: 0.01,
            ..Default::default()
        };
        assert_eq!(decode_cdr::<ForecastDebug>(&encode_cdr(&dbg)).unwrap(), dbg);
    }
}

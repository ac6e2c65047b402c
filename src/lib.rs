//! obstacle_forecaster: forecasts where moving obstacles will be, from their past positions,
//! with weak-form SINDy (see README.md; the method follows the thesis *Moving Obstacle Trajectory
//! Forecasting*, docs/data_sources.md).
//!
//! The library's face is re-exported here: a [`Predictor`] built with [`build`] from a
//! [`PredictorKind`] and an [`EngineConfig`] takes [`Sample`]s and returns a [`Forecast`] for a
//! [`ForecastRequest`]; [`read_bag`] / [`BagWriter`] read and write rosbag2 MCAP bags;
//! [`scenario`] runs the built-in simulator.
//!
//! ```
//! use obstacle_forecaster::{build, EngineConfig, ForecastRequest, PredictorKind, Sample, Status};
//!
//! // A circle of radius 3 m at 0.8 rad/s, sampled at 50 Hz for 4 s.
//! let mut p = build(PredictorKind::Wsindy, &EngineConfig::default())?;
//! for k in 0..200 {
//!     let t = k as f64 * 0.02;
//!     p.push(Sample::new(t, [3.0 * (0.8 * t).cos(), 3.0 * (0.8 * t).sin(), 1.0]));
//! }
//! let f = p.forecast(&ForecastRequest { horizon_s: 2.0, dt_s: 0.1 });
//! assert_eq!(f.median.len(), 20); // one position per 0.1 s, 2 s ahead
//! assert!(f.cov.iter().all(|c| c[0][0] > 0.0)); // never a zero covariance
//! // The identified model bends with the circle: 2 s ahead it is within centimetres.
//! let t_end: f64 = 3.98 + 2.0;
//! let truth = [3.0 * (0.8 * t_end).cos(), 3.0 * (0.8 * t_end).sin(), 1.0];
//! let end = f.median[19];
//! let miss = ((end[0] - truth[0]).powi(2) + (end[1] - truth[1]).powi(2)).sqrt();
//! assert!(miss < 0.05, "missed by {miss} m ({:?})", f.status);
//! assert_eq!(f.status, Status::Ok);
//! # Ok::<(), obstacle_forecaster::engine::config::ConfigError>(())
//! ```
//!
//! Module directions: [`engine`] is pure math and imports nothing of the project; [`sim`] knows only
//! [`engine::Sample`]; [`bag`] knows [`msgs`]; the node and replay are the only places where the
//! engine meets ROS types, and they share one per-obstacle pipeline. The modules below the
//! library's face (the node, replay, the CLI, eval's internals) are public for the binary, the
//! integration tests and the fuzz targets, and hidden from the documentation: they are not a
//! stable API.

pub mod bag;
pub mod engine;
pub mod msgs;
pub mod sim;

#[doc(hidden)]
pub mod cli;
#[doc(hidden)]
pub mod driver;
#[doc(hidden)]
pub mod eval;
#[doc(hidden)]
pub mod forecast_msgs;
#[doc(hidden)]
pub mod input;
#[doc(hidden)]
pub mod lines;
#[doc(hidden)]
pub mod node;
#[doc(hidden)]
pub mod pipeline;
#[doc(hidden)]
pub mod replay;
#[doc(hidden)]
pub mod rounds;
#[doc(hidden)]
pub mod yaml;

pub use bag::{read_bag, Bag, BagError, BagWriter, WriterOptions};
pub use engine::config::{ConfigError, EngineConfig};
pub use engine::forecaster::Forecaster;
pub use engine::{
    build, Forecast, ForecastRequest, Predictor, PredictorKind, PredictorSpec, Sample, Status,
};
pub use sim::{scenario, scenario_names, SimError, SimOptions, SimRun};

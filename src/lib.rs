//! obstacle_forecaster: forecasts where moving obstacles will be, from their past positions,
//! with weak-form SINDy (see README.md; the method follows the thesis *Moving Obstacle Trajectory
//! Forecasting*, docs/data_sources.md).
//!
//! Module directions: [`engine`] is pure math and imports nothing of the project; [`sim`] knows only
//! [`engine::Sample`]; [`bag`] knows [`msgs`]; [`node`] and [`replay`] are the only places where the
//! engine meets ROS types, and they share one per-obstacle [`pipeline`] (which writes its
//! forecasts as messages with [`forecast_msgs`]) and the refit rounds of [`rounds`].

pub mod bag;
pub mod cli;
pub mod engine;
pub mod eval;
pub mod forecast_msgs;
pub mod input;
pub mod lines;
pub mod msgs;
pub mod node;
pub mod pipeline;
pub mod replay;
pub mod rounds;
pub mod sim;
pub mod yaml;

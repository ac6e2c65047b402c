//! The node's forecast outputs: per obstacle `<id>/predicted_path` and `<id>/forecast`, and, for
//! all obstacles together, `~/debug` (`ForecastDebug` beside every forecast) and `~/forecasts`
//! (`ObstacleForecastArray`, one per refit round).
//!
//! A refit round is one `prediction_period` on the node's clock (refits are staggered over the
//! period, see [`super::schedule`]): the rounds task gathers the forecasts (stale notices
//! included) the obstacles hand it ([`crate::rounds::ForecastRound`]: each obstacle's newest of
//! the round) and publishes them at the end of the round, stamped with the node's clock; a round
//! without a forecast publishes nothing. A change of `prediction_period` applies from the next
//! round. Forecasts are handed over a bounded channel without blocking the fit's thread; when it
//! is full (the rounds task far behind) a forecast is left out of its round, never queued
//! without bound.

use super::clock::Clock;
use super::names::NameContext;
use super::runner::{publisher, NodeError};
use super::settings::Settings;
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::nav_msgs::Path;
use crate::msgs::obstacle_forecast::{ForecastDebug, ObstacleForecast, ObstacleForecastArray};
use crate::rounds::ForecastRound;
use ros2_client::qos::QosProfile;
use ros2_client::{Node, Publisher};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{mpsc, watch};
use tracing::info;

/// Forecasts waiting for the rounds task, at most.
const ROUND_QUEUE: usize = 4096;

/// The publishers every obstacle shares.
#[derive(Clone)]
pub struct NodeOutputs {
    debug: Arc<Publisher<ForecastDebug>>,
    round: mpsc::Sender<ObstacleForecast>,
}

/// What one obstacle publishes on.
#[derive(Clone)]
pub struct ObstaclePubs {
    path: Arc<Publisher<Path>>,
    forecast: Arc<Publisher<ObstacleForecast>>,
    shared: NodeOutputs,
}

impl NodeOutputs {
    /// Creates `~/debug` and `~/forecasts` and spawns the rounds task (on the current
    /// `LocalSet`); `on_error` is called for every failed publish of the task.
    pub fn spawn(
        node: &mut Node,
        names: &NameContext,
        qos: &QosProfile,
        clock: Clock,
        mut settings: watch::Receiver<Arc<Settings>>,
        mut shutdown: watch::Receiver<bool>,
        on_error: impl Fn() + 'static,
    ) -> Result<(Self, tokio::task::JoinHandle<()>), NodeError> {
        let debug_topic = names.topic("~/debug")?;
        let arrays_topic = names.topic("~/forecasts")?;
        let debug = Arc::new(publisher::<ForecastDebug>(node, &debug_topic, qos)?);
        let arrays: Publisher<ObstacleForecastArray> = publisher(node, &arrays_topic, qos)?;
        info!("forecast details on {debug_topic}, every obstacle's forecasts per round on {arrays_topic}");
        let (tx, mut rx) = mpsc::channel::<ObstacleForecast>(ROUND_QUEUE);
        let period_of = |s: &Settings| Duration::from_secs_f64(s.node.prediction_period_s);
        let mut period = period_of(&settings.borrow());
        let task = tokio::task::spawn_local(async move {
            let mut tick = clock.interval(period);
            // the first tick is immediate: the first round starts there
            tick.tick().await;
            let mut round = ForecastRound::default();
            loop {
                tokio::select! {
                    _ = shutdown.changed() => break,
                    changed = settings.changed() => {
                        if changed.is_err() { break; }
                        let p = period_of(&settings.borrow_and_update());
                        if p != period {
                            period = p;
                            tick = clock.interval(period);
                            tick.tick().await;
                        }
                    }
                    f = rx.recv() => match f {
                        Some(f) => round.add(f),
                        None => break,
                    },
                    _ = tick.tick() => {
                        if let Some(m) = round.take(Time::from_nanos(clock.stamp_ns())) {
                            if arrays.async_publish(m).await.is_err() {
                                on_error();
                            }
                        }
                    }
                }
            }
        });
        Ok((Self { debug, round: tx }, task))
    }

    /// Creates the publishers of one obstacle: `path_topic` and `forecast_topic` (resolved).
    pub fn obstacle(
        &self,
        node: &mut Node,
        path_topic: &str,
        forecast_topic: &str,
        qos: &QosProfile,
    ) -> Result<ObstaclePubs, NodeError> {
        Ok(ObstaclePubs {
            path: Arc::new(publisher(node, path_topic, qos)?),
            forecast: Arc::new(publisher(node, forecast_topic, qos)?),
            shared: self.clone(),
        })
    }
}

impl ObstaclePubs {
    /// Publishes a refit's path (first: what a planner waits for), forecast and debug entry
    /// (blocking; from the fit's thread) and hands the forecast to the round. True when every
    /// publish succeeded.
    pub fn publish(&self, path: Path, forecast: ObstacleForecast, debug: ForecastDebug) -> bool {
        let mut ok = self.path.publish(path).is_ok();
        let _ = self.shared.round.try_send(forecast.clone());
        ok &= self.forecast.publish(forecast).is_ok();
        ok &= self.shared.debug.publish(debug).is_ok();
        ok
    }

    /// Publishes a stale notice and its debug entry and hands it to the round. True when both
    /// publishes succeeded.
    pub async fn publish_stale(&self, forecast: ObstacleForecast, debug: ForecastDebug) -> bool {
        let _ = self.shared.round.try_send(forecast.clone());
        let ok = self.forecast.async_publish(forecast).await.is_ok();
        ok & self.shared.debug.async_publish(debug).await.is_ok()
    }
}

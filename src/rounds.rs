//! One refit round's forecasts in one message (`~/forecasts`, `ObstacleForecastArray`), for the
//! live node and replay alike: each obstacle's newest [`ObstacleForecast`] (a stale notice
//! included) since the last round, ordered by obstacle id, under one header stamped when the
//! round ends, its frame the forecasts' common frame (empty when they differ).

use crate::msgs::builtin_interfaces::Time;
use crate::msgs::obstacle_forecast::{ObstacleForecast, ObstacleForecastArray};
use crate::msgs::std_msgs::Header;
use std::collections::BTreeMap;

/// The forecasts of the round in progress.
#[derive(Clone, Debug, Default)]
pub struct ForecastRound {
    newest: BTreeMap<String, ObstacleForecast>,
}

impl ForecastRound {
    /// Adds a forecast; it replaces an earlier one of the same obstacle in this round.
    pub fn add(&mut self, f: ObstacleForecast) {
        self.newest.insert(f.obstacle_id.clone(), f);
    }

    /// Obstacles with a forecast in this round.
    pub fn len(&self) -> usize {
        self.newest.len()
    }

    /// True when no forecast arrived in this round.
    pub fn is_empty(&self) -> bool {
        self.newest.is_empty()
    }

    /// Ends the round at `stamp`: its message, or `None` when no forecast arrived.
    pub fn take(&mut self, stamp: Time) -> Option<ObstacleForecastArray> {
        if self.newest.is_empty() {
            return None;
        }
        let forecasts: Vec<ObstacleForecast> =
            std::mem::take(&mut self.newest).into_values().collect();
        let first = &forecasts[0].header.frame_id;
        let frame = if forecasts.iter().all(|f| &f.header.frame_id == first) {
            first.clone()
        } else {
            String::new()
        };
        Some(ObstacleForecastArray {
            header: Header::new(stamp, frame),
            forecasts,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fc(id: &str, frame: &str, status: u8) -> ObstacleForecast {
        ObstacleForecast {
            header: Header::new(Time::default(), frame),
            obstacle_id: id.into(),
            status,
            ..Default::default()
        }
    }

    #[test]
    fn a_round_keeps_each_obstacles_newest_forecast() {
        let mut r = ForecastRound::default();
        assert!(r.take(Time::default()).is_none());
        r.add(fc("b", "map", 0));
        r.add(fc("a", "map", 0));
        r.add(fc("b", "map", ObstacleForecast::STATUS_STALE));
        assert_eq!(r.len(), 2);
        let stamp = Time { sec: 7, nanosec: 5 };
        let m = r.take(stamp).unwrap();
        assert_eq!(m.header, Header::new(stamp, "map"));
        let ids: Vec<&str> = m.forecasts.iter().map(|f| f.obstacle_id.as_str()).collect();
        assert_eq!(ids, ["a", "b"]);
        assert_eq!(m.forecasts[1].status, ObstacleForecast::STATUS_STALE);
        assert!(r.is_empty() && r.take(stamp).is_none());
        r.add(fc("a", "map", 0));
        r.add(fc("c", "odom", 0));
        assert_eq!(r.take(stamp).unwrap().header.frame_id, "");
    }
}

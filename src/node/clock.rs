//! The node's clock: the host clock, or ROS simulation time from `/clock` when `use_sim_time`
//! is set.
//!
//! Every timer and timeout of the node (`prediction_period`, `stale_timeout`, the markers and
//! diagnostics periods) and every stamp it writes itself (diagnostics) read this clock. Times are
//! nanoseconds: since the Unix epoch for the host clock (advancing monotonically from the
//! process start, so a wall-clock step never fires or stalls a timer), or the newest `/clock`
//! value for simulation time. Simulation time is unknown until the first `/clock` message
//! ([`Clock::now_ns`] is `None`): no timer fires and nothing goes stale before it, and a
//! paused `/clock` stops every timer and timeout.

use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tokio::sync::watch;

/// A cheap-to-clone handle on the node's clock.
#[derive(Clone, Debug)]
pub struct Clock {
    inner: Arc<Source>,
}

#[derive(Debug)]
enum Source {
    /// Host clock: epoch ns at `start`, advanced by the monotonic clock.
    Wall { start: Instant, start_ns: i64 },
    /// Simulation time: the newest `/clock` value, ns (`None` before the first message).
    Sim(watch::Receiver<Option<i64>>),
}

/// The host's system clock, ns since the Unix epoch (0 if it is set before the epoch).
pub fn system_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

impl Clock {
    /// The host clock.
    pub fn wall() -> Self {
        Self {
            inner: Arc::new(Source::Wall {
                start: Instant::now(),
                start_ns: system_ns(),
            }),
        }
    }

    /// Simulation time read from `rx` (fed by the `/clock` subscription).
    pub fn sim(rx: watch::Receiver<Option<i64>>) -> Self {
        Self {
            inner: Arc::new(Source::Sim(rx)),
        }
    }

    /// True for simulation time.
    pub fn is_sim(&self) -> bool {
        matches!(*self.inner, Source::Sim(_))
    }

    /// Now, ns; `None` for simulation time before the first `/clock` message.
    pub fn now_ns(&self) -> Option<i64> {
        match &*self.inner {
            Source::Wall { start, start_ns } => {
                Some(start_ns.saturating_add(start.elapsed().as_nanos() as i64))
            }
            Source::Sim(rx) => *rx.borrow(),
        }
    }

    /// The stamp for a message written now, ns (0 while simulation time is unknown, as ROS
    /// stamps then).
    pub fn stamp_ns(&self) -> i64 {
        self.now_ns().unwrap_or(0)
    }

    /// A periodic timer on this clock; the first tick is immediate (as `tokio::time::interval`;
    /// for simulation time: at the first `/clock` message). A late tick delays the next ones.
    pub fn interval(&self, period: Duration) -> Ticker {
        let period = period.max(Duration::from_micros(100));
        match &*self.inner {
            Source::Wall { .. } => {
                let mut i = tokio::time::interval(period);
                i.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
                Ticker::Wall(i)
            }
            Source::Sim(rx) => Ticker::Sim {
                rx: rx.clone(),
                period_ns: period.as_nanos() as i64,
                next: None,
            },
        }
    }
}

/// A periodic timer made by [`Clock::interval`].
#[derive(Debug)]
pub enum Ticker {
    /// On the host's monotonic clock.
    Wall(tokio::time::Interval),
    /// On simulation time: wakes on every `/clock` message, returns once a period has passed.
    Sim {
        /// The simulation clock.
        rx: watch::Receiver<Option<i64>>,
        /// Period, ns.
        period_ns: i64,
        /// Next due time, ns (`None` before the first tick).
        next: Option<i64>,
    },
}

impl Ticker {
    /// Waits for the next tick. Cancel-safe (usable in `tokio::select!`).
    pub async fn tick(&mut self) {
        match self {
            Ticker::Wall(i) => {
                i.tick().await;
            }
            Ticker::Sim {
                rx,
                period_ns,
                next,
            } => loop {
                let now = *rx.borrow_and_update();
                if let Some(now) = now {
                    if sim_due(next, now, *period_ns) {
                        return;
                    }
                }
                if rx.changed().await.is_err() {
                    // The clock subscription ended (shutdown): no more ticks.
                    std::future::pending::<()>().await;
                }
            },
        }
    }
}

/// Whether a simulation-time timer with next due time `next` fires at `now`; moves `next` on
/// when it does. A clock that jumps backwards (a bag played in a loop) restarts the timer.
fn sim_due(next: &mut Option<i64>, now: i64, period_ns: i64) -> bool {
    match *next {
        Some(n) if now < n && now >= n - period_ns => false,
        _ => {
            *next = Some(now.saturating_add(period_ns));
            true
        }
    }
}

/// Whether more than `timeout_ns` passed from `last` to `now` (staleness). False when either
/// is unknown or the clock went backwards.
pub fn elapsed_more_than(last: Option<i64>, now: Option<i64>, timeout_ns: i64) -> bool {
    matches!((last, now), (Some(l), Some(n)) if n - l > timeout_ns)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sim_timer_fires_once_per_period_and_restarts_after_a_jump_back() {
        let mut next = None;
        assert!(sim_due(&mut next, 1_000, 100));
        assert!(!sim_due(&mut next, 1_050, 100));
        assert!(!sim_due(&mut next, 1_099, 100));
        assert!(sim_due(&mut next, 1_100, 100));
        // A paused clock (same value) never fires again.
        assert!(!sim_due(&mut next, 1_100, 100));
        assert!(!sim_due(&mut next, 1_100, 100));
        // Jumped back by more than a period: fires and restarts from there.
        assert!(sim_due(&mut next, 500, 100));
        assert!(!sim_due(&mut next, 550, 100));
    }

    #[test]
    fn timeouts_need_a_known_clock() {
        assert!(!elapsed_more_than(Some(100), None, 10));
        assert!(!elapsed_more_than(None, Some(1_000), 10));
        assert!(!elapsed_more_than(Some(100), Some(110), 10));
        assert!(elapsed_more_than(Some(100), Some(111), 10));
        assert!(!elapsed_more_than(Some(100), Some(50), 10));
    }

    #[tokio::test(flavor = "current_thread")]
    async fn paused_sim_clock_stops_the_timer() {
        let (tx, rx) = watch::channel(None);
        let clock = Clock::sim(rx);
        assert_eq!(clock.now_ns(), None);
        assert_eq!(clock.stamp_ns(), 0);
        let mut t = clock.interval(Duration::from_millis(100));
        async fn ticks(t: &mut Ticker) -> bool {
            tokio::time::timeout(Duration::from_millis(50), t.tick())
                .await
                .is_ok()
        }
        assert!(!ticks(&mut t).await, "no tick before the first /clock");
        tx.send(Some(5_000_000_000)).unwrap();
        assert!(ticks(&mut t).await, "first tick at the first /clock");
        tx.send(Some(5_050_000_000)).unwrap();
        assert!(!ticks(&mut t).await, "half a period");
        assert!(!ticks(&mut t).await, "paused");
        tx.send(Some(5_100_000_000)).unwrap();
        assert!(ticks(&mut t).await, "one period later");
        assert_eq!(clock.now_ns(), Some(5_100_000_000));
    }

    #[test]
    fn wall_clock_is_near_the_system_clock_and_monotonic() {
        let c = Clock::wall();
        let a = c.now_ns().unwrap();
        let b = c.now_ns().unwrap();
        assert!(b >= a);
        assert!((a - system_ns()).abs() < 1_000_000_000);
        assert!(!c.is_sim());
    }
}

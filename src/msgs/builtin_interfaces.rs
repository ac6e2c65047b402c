//! `builtin_interfaces`: ROS time stamps and durations.

use super::def::{f, p, MsgDef, Prim};
use super::texts;
use serde::{Deserialize, Serialize};

/// `builtin_interfaces/msg/Time`: a time point, `sec` s + `nanosec` ns (`nanosec` < 1e9).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Time {
    /// Whole seconds (may be negative).
    pub sec: i32,
    /// Nanoseconds to add, in [0, 1e9).
    pub nanosec: u32,
}

/// Definition of [`Time`].
pub static TIME: MsgDef = MsgDef {
    name: "builtin_interfaces/msg/Time",
    text: texts::BUILTIN_INTERFACES__TIME,
    fields: &[f("sec", p(Prim::I32)), f("nanosec", p(Prim::U32))],
};
crate::ros_message!(Time, TIME);

impl Time {
    /// The time `ns` nanoseconds after the epoch, split into `sec`/`nanosec` with
    /// `nanosec` in [0, 1e9). Saturates at the `i32` seconds range.
    pub fn from_nanos(ns: i64) -> Self {
        let sec = ns.div_euclid(1_000_000_000);
        let nanosec = ns.rem_euclid(1_000_000_000) as u32;
        if sec > i32::MAX as i64 {
            Time {
                sec: i32::MAX,
                nanosec: 999_999_999,
            }
        } else if sec < i32::MIN as i64 {
            Time {
                sec: i32::MIN,
                nanosec: 0,
            }
        } else {
            Time {
                sec: sec as i32,
                nanosec,
            }
        }
    }

    /// The time `t` seconds after the epoch, rounded to the nearest nanosecond; non-finite
    /// input gives the epoch.
    pub fn from_secs_f64(t: f64) -> Self {
        if !t.is_finite() {
            return Time::default();
        }
        Self::from_nanos((t * 1e9).round().clamp(i64::MIN as f64, i64::MAX as f64) as i64)
    }

    /// Nanoseconds after the epoch (exact; `nanosec` is used as given even if ≥ 1e9).
    pub fn to_nanos(&self) -> i64 {
        self.sec as i64 * 1_000_000_000 + self.nanosec as i64
    }

    /// Seconds after the epoch as `f64` (not exact for large stamps: keep [`Time::to_nanos`]
    /// when exactness matters).
    pub fn to_secs_f64(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}

/// `builtin_interfaces/msg/Duration`: `sec` s + `nanosec` ns.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Duration {
    /// Whole seconds (may be negative).
    pub sec: i32,
    /// Nanoseconds to add, in [0, 1e9).
    pub nanosec: u32,
}

/// Definition of [`Duration`].
pub static DURATION: MsgDef = MsgDef {
    name: "builtin_interfaces/msg/Duration",
    text: texts::BUILTIN_INTERFACES__DURATION,
    fields: &[f("sec", p(Prim::I32)), f("nanosec", p(Prim::U32))],
};
crate::ros_message!(Duration, DURATION);

impl Duration {
    /// A duration of `t` seconds, rounded to the nearest nanosecond (non-finite → zero).
    pub fn from_secs_f64(t: f64) -> Self {
        let tm = Time::from_secs_f64(t);
        Duration {
            sec: tm.sec,
            nanosec: tm.nanosec,
        }
    }
}

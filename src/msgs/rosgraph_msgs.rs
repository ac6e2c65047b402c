//! `rosgraph_msgs`: the simulation clock (`/clock`).

use super::builtin_interfaces::{Time, TIME};
use super::def::{f, m, MsgDef};
use super::texts;
use serde::{Deserialize, Serialize};

/// `rosgraph_msgs/msg/Clock`: the current ROS time, published on `/clock` by simulators and
/// `ros2 bag play --clock`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Clock {
    /// The current time.
    pub clock: Time,
}

/// Definition of [`Clock`].
pub static CLOCK: MsgDef = MsgDef {
    name: "rosgraph_msgs/msg/Clock",
    text: texts::ROSGRAPH_MSGS__CLOCK,
    fields: &[f("clock", m(&TIME))],
};
crate::ros_message!(Clock, CLOCK);

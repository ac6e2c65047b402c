//! `std_msgs`: message header and colour.

use super::builtin_interfaces::{Time, TIME};
use super::def::{f, m, p, MsgDef, Prim};
use super::texts;
use serde::{Deserialize, Serialize};

/// `std_msgs/msg/Header`: time stamp and coordinate frame of the data.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    /// Time the data refers to.
    pub stamp: Time,
    /// Coordinate frame of the data.
    pub frame_id: String,
}

/// Definition of [`Header`].
pub static HEADER: MsgDef = MsgDef {
    name: "std_msgs/msg/Header",
    text: texts::STD_MSGS__HEADER,
    fields: &[f("stamp", m(&TIME)), f("frame_id", p(Prim::String))],
};
crate::ros_message!(Header, HEADER);

impl Header {
    /// A header at `stamp` in `frame_id`.
    pub fn new(stamp: Time, frame_id: impl Into<String>) -> Self {
        Header {
            stamp,
            frame_id: frame_id.into(),
        }
    }
}

/// `std_msgs/msg/ColorRGBA`: colour components in [0, 1].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRGBA {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Alpha (opacity).
    pub a: f32,
}

/// Definition of [`ColorRGBA`].
pub static COLOR_RGBA: MsgDef = MsgDef {
    name: "std_msgs/msg/ColorRGBA",
    text: texts::STD_MSGS__COLOR_RGBA,
    fields: &[
        f("r", p(Prim::F32)),
        f("g", p(Prim::F32)),
        f("b", p(Prim::F32)),
        f("a", p(Prim::F32)),
    ],
};
crate::ros_message!(ColorRGBA, COLOR_RGBA);

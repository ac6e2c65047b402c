//! `sensor_msgs`: only what `visualization_msgs/Marker` needs.

use super::def::{f, m, p, seq, MsgDef, Prim};
use super::std_msgs::{Header, HEADER};
use super::texts;
use serde::{Deserialize, Serialize};

/// `sensor_msgs/msg/CompressedImage` (used as a marker texture).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Acquisition stamp and optical frame.
    pub header: Header,
    /// Format, e.g. `png`.
    pub format: String,
    /// Compressed bytes.
    pub data: Vec<u8>,
}

/// Definition of [`CompressedImage`].
pub static COMPRESSED_IMAGE: MsgDef = MsgDef {
    name: "sensor_msgs/msg/CompressedImage",
    text: texts::SENSOR_MSGS__COMPRESSED_IMAGE,
    fields: &[
        f("header", m(&HEADER)),
        f("format", p(Prim::String)),
        seq("data", p(Prim::U8)),
    ],
};
crate::ros_message!(CompressedImage, COMPRESSED_IMAGE);

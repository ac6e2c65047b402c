//! `tf2_msgs`: transform trees (`/tf`, `/tf_static`).

use super::def::{m, seq, MsgDef};
use super::geometry_msgs::{TransformStamped, TRANSFORM_STAMPED};
use super::texts;
use serde::{Deserialize, Serialize};

/// `tf2_msgs/msg/TFMessage`: a batch of transforms.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TFMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

/// Definition of [`TFMessage`].
pub static TF_MESSAGE: MsgDef = MsgDef {
    name: "tf2_msgs/msg/TFMessage",
    text: texts::TF2_MSGS__TFMESSAGE,
    fields: &[seq("transforms", m(&TRANSFORM_STAMPED))],
};
crate::ros_message!(TFMessage, TF_MESSAGE);

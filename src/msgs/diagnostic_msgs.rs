//! `diagnostic_msgs`: component health reports (`/diagnostics`).

use super::def::{f, m, p, seq, MsgDef, Prim};
use super::std_msgs::{Header, HEADER};
use super::texts;
use serde::{Deserialize, Serialize};

/// `diagnostic_msgs/msg/KeyValue`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct KeyValue {
    /// Label.
    pub key: String,
    /// Value.
    pub value: String,
}

/// Definition of [`KeyValue`].
pub static KEY_VALUE: MsgDef = MsgDef {
    name: "diagnostic_msgs/msg/KeyValue",
    text: texts::DIAGNOSTIC_MSGS__KEY_VALUE,
    fields: &[f("key", p(Prim::String)), f("value", p(Prim::String))],
};
crate::ros_message!(KeyValue, KEY_VALUE);

/// `diagnostic_msgs/msg/DiagnosticStatus`: one component's status.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// `OK`, `WARN`, `ERROR` or `STALE`.
    pub level: u8,
    /// Component name.
    pub name: String,
    /// Human-readable status.
    pub message: String,
    /// Hardware id.
    pub hardware_id: String,
    /// Values.
    pub values: Vec<KeyValue>,
}

#[allow(missing_docs)]
impl DiagnosticStatus {
    pub const OK: u8 = 0;
    pub const WARN: u8 = 1;
    pub const ERROR: u8 = 2;
    pub const STALE: u8 = 3;
}

/// Definition of [`DiagnosticStatus`].
pub static DIAGNOSTIC_STATUS: MsgDef = MsgDef {
    name: "diagnostic_msgs/msg/DiagnosticStatus",
    text: texts::DIAGNOSTIC_MSGS__DIAGNOSTIC_STATUS,
    fields: &[
        f("level", p(Prim::Byte)),
        f("name", p(Prim::String)),
        f("message", p(Prim::String)),
        f("hardware_id", p(Prim::String)),
        seq("values", m(&KEY_VALUE)),
    ],
};
crate::ros_message!(DiagnosticStatus, DIAGNOSTIC_STATUS);

/// `diagnostic_msgs/msg/DiagnosticArray`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DiagnosticArray {
    /// Stamp.
    pub header: Header,
    /// Component statuses.
    pub status: Vec<DiagnosticStatus>,
}

/// Definition of [`DiagnosticArray`].
pub static DIAGNOSTIC_ARRAY: MsgDef = MsgDef {
    name: "diagnostic_msgs/msg/DiagnosticArray",
    text: texts::DIAGNOSTIC_MSGS__DIAGNOSTIC_ARRAY,
    fields: &[
        f("header", m(&HEADER)),
        seq("status", m(&DIAGNOSTIC_STATUS)),
    ],
};
crate::ros_message!(DiagnosticArray, DIAGNOSTIC_ARRAY);

//! Static descriptions of ROS 2 message types: their `.msg` text and their field layout.
//!
//! From a [`MsgDef`] we derive the two things a rosbag2 MCAP file needs besides the CDR bytes:
//! the complete `ros2msg` schema text ([`schema_text`]) and the REP-2011 type hash
//! ([`type_hash_rihs01`]).

use sha2::{Digest, Sha256};
use std::collections::{BTreeMap, BTreeSet};

/// A ROS 2 primitive type, with its `type_description_interfaces/FieldType` id.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Prim {
    /// `bool`
    Bool,
    /// `byte`
    Byte,
    /// `char`
    Char,
    /// `float32`
    F32,
    /// `float64`
    F64,
    /// `int8`
    I8,
    /// `uint8`
    U8,
    /// `int16`
    I16,
    /// `uint16`
    U16,
    /// `int32`
    I32,
    /// `uint32`
    U32,
    /// `int64`
    I64,
    /// `uint64`
    U64,
    /// `string` (unbounded)
    String,
}

impl Prim {
    /// The `FieldType` id of REP-2011 (`type_description_interfaces/msg/FieldType`).
    pub fn type_id(self) -> u8 {
        match self {
            Prim::I8 => 2,
            Prim::U8 => 3,
            Prim::I16 => 4,
            Prim::U16 => 5,
            Prim::I32 => 6,
            Prim::U32 => 7,
            Prim::I64 => 8,
            Prim::U64 => 9,
            Prim::F32 => 10,
            Prim::F64 => 11,
            Prim::Char => 13,
            Prim::Bool => 15,
            Prim::Byte => 16,
            Prim::String => 17,
        }
    }
}

/// The element type of a field.
#[derive(Clone, Copy, Debug)]
pub enum FieldType {
    /// A primitive.
    Prim(Prim),
    /// A nested message.
    Msg(&'static MsgDef),
}

/// Scalar, fixed-size array or unbounded sequence.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// One value.
    Single,
    /// `T[N]`.
    Array(u32),
    /// `T[]`.
    Seq,
}

/// One field of a message, in `.msg` order.
#[derive(Clone, Copy, Debug)]
pub struct Field {
    /// Field name.
    pub name: &'static str,
    /// Element type.
    pub ty: FieldType,
    /// Array kind.
    pub kind: Kind,
}

/// A message type: full name `pkg/msg/Type`, `.msg` text and field layout.
#[derive(Debug)]
pub struct MsgDef {
    /// `pkg/msg/Type`, e.g. `geometry_msgs/msg/PoseStamped`.
    pub name: &'static str,
    /// The `.msg` file text, verbatim (comments included), ending in a newline.
    pub text: &'static str,
    /// Fields in declaration order (constants are not fields).
    pub fields: &'static [Field],
}

/// A scalar field.
pub const fn f(name: &'static str, ty: FieldType) -> Field {
    Field {
        name,
        ty,
        kind: Kind::Single,
    }
}

/// A `T[]` field.
pub const fn seq(name: &'static str, ty: FieldType) -> Field {
    Field {
        name,
        ty,
        kind: Kind::Seq,
    }
}

/// A `T[N]` field.
pub const fn arr(name: &'static str, ty: FieldType, n: u32) -> Field {
    Field {
        name,
        ty,
        kind: Kind::Array(n),
    }
}

/// A nested-message field type.
pub const fn m(def: &'static MsgDef) -> FieldType {
    FieldType::Msg(def)
}

/// A primitive field type.
pub const fn p(prim: Prim) -> FieldType {
    FieldType::Prim(prim)
}

impl MsgDef {
    /// The name as written after `MSG:` in a schema: `pkg/Type` (no `/msg/`).
    pub fn short_name(&self) -> String {
        self.name.replacen("/msg/", "/", 1)
    }

    /// Direct message dependencies, sorted by `pkg/Type` name and deduplicated (as rosbag2's
    /// `std::set` of dependencies orders them).
    fn sorted_deps(&self) -> Vec<&'static MsgDef> {
        let mut by_name: BTreeMap<String, &'static MsgDef> = BTreeMap::new();
        for field in self.fields {
            if let FieldType::Msg(d) = field.ty {
                by_name.insert(d.short_name(), d);
            }
        }
        by_name.into_values().collect()
    }
}

/// The complete `ros2msg` schema text, as rosbag2 writes it: the type's own `.msg` text, then for
/// every (transitive) dependency `"\n" + 80 '=' + "\nMSG: pkg/Type\n" + text`, depth-first with
/// each message's dependencies in sorted order and every dependency emitted once.
pub fn schema_text(def: &'static MsgDef) -> String {
    let mut seen = BTreeSet::new();
    let mut out = String::new();
    append_recursive(def, &mut seen, &mut out);
    out
}

fn append_recursive(def: &'static MsgDef, seen: &mut BTreeSet<String>, out: &mut String) {
    out.push_str(def.text);
    for dep in def.sorted_deps() {
        if seen.insert(dep.short_name()) {
            out.push('\n');
            out.push_str(&"=".repeat(80));
            out.push_str("\nMSG: ");
            out.push_str(&dep.short_name());
            out.push('\n');
            append_recursive(dep, seen, out);
        }
    }
}

/// The REP-2011 type hash `RIHS01_<sha256 hex>` of a message type: SHA-256 of the JSON form of its
/// type description (fields without default values, referenced types sorted by name), serialized
/// as Python's `json.dumps` does by default (`", "` and `": "` separators).
pub fn type_hash_rihs01(def: &'static MsgDef) -> String {
    let mut referenced: BTreeMap<&'static str, &'static MsgDef> = BTreeMap::new();
    collect_referenced(def, &mut referenced);
    referenced.remove(def.name);
    let mut json = String::from("{\"type_description\": ");
    json.push_str(&struct_json(def));
    json.push_str(", \"referenced_type_descriptions\": [");
    let parts: Vec<String> = referenced.values().map(|d| struct_json(d)).collect();
    json.push_str(&parts.join(", "));
    json.push_str("]}");
    let digest = Sha256::digest(json.as_bytes());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    format!("RIHS01_{hex}")
}

fn collect_referenced(def: &'static MsgDef, acc: &mut BTreeMap<&'static str, &'static MsgDef>) {
    for field in def.fields {
        if let FieldType::Msg(d) = field.ty {
            if acc.insert(d.name, d).is_none() {
                collect_referenced(d, acc);
            }
        }
    }
}

fn struct_json(def: &MsgDef) -> String {
    let fields: Vec<String> = if def.fields.is_empty() {
        vec![field_json("structure_needs_at_least_one_member", 3, 0, "")]
    } else {
        def.fields
            .iter()
            .map(|field| {
                let (base, nested) = match field.ty {
                    FieldType::Prim(p) => (p.type_id() as u32, ""),
                    FieldType::Msg(d) => (1, d.name),
                };
                let (inc, cap) = match field.kind {
                    Kind::Single => (0, 0),
                    Kind::Array(n) => (48, n),
                    Kind::Seq => (144, 0),
                };
                field_json(field.name, base + inc, cap, nested)
            })
            .collect()
    };
    format!(
        "{{\"type_name\": \"{}\", \"fields\": [{}]}}",
        def.name,
        fields.join(", ")
    )
}

fn field_json(name: &str, type_id: u32, capacity: u32, nested: &str) -> String {
    format!(
        "{{\"name\": \"{name}\", \"type\": {{\"type_id\": {type_id}, \"capacity\": {capacity}, \
         \"string_capacity\": 0, \"nested_type_name\": \"{nested}\"}}}}"
    )
}

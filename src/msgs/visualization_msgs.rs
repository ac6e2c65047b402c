//! `visualization_msgs`: RViz / Foxglove markers (Jazzy layout, with texture and mesh fields).

use super::builtin_interfaces::{Duration, DURATION};
use super::def::{f, m, p, seq, MsgDef, Prim};
use super::geometry_msgs::{Point, Pose, Vector3, POINT, POSE, VECTOR3};
use super::sensor_msgs::{CompressedImage, COMPRESSED_IMAGE};
use super::std_msgs::{ColorRGBA, Header, COLOR_RGBA, HEADER};
use super::texts;
use serde::{Deserialize, Serialize};

/// `visualization_msgs/msg/UVCoordinate`: a texture coordinate in [0, 1]².
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UVCoordinate {
    /// u.
    pub u: f64,
    /// v.
    pub v: f64,
}

/// Definition of [`UVCoordinate`].
pub static UV_COORDINATE: MsgDef = MsgDef {
    name: "visualization_msgs/msg/UVCoordinate",
    text: texts::VISUALIZATION_MSGS__UVCOORDINATE,
    fields: &[f("u", p(Prim::F64)), f("v", p(Prim::F64))],
};
crate::ros_message!(UVCoordinate, UV_COORDINATE);

/// `visualization_msgs/msg/MeshFile`: an embedded mesh file.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MeshFile {
    /// File name (its extension selects the parser).
    pub filename: String,
    /// Raw file bytes.
    pub data: Vec<u8>,
}

/// Definition of [`MeshFile`].
pub static MESH_FILE: MsgDef = MsgDef {
    name: "visualization_msgs/msg/MeshFile",
    text: texts::VISUALIZATION_MSGS__MESH_FILE,
    fields: &[f("filename", p(Prim::String)), seq("data", p(Prim::U8))],
};
crate::ros_message!(MeshFile, MESH_FILE);

/// `visualization_msgs/msg/Marker` (Jazzy). Geometry in `header.frame_id`, m; colours in [0, 1].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    /// Stamp and frame.
    pub header: Header,
    /// Namespace.
    pub ns: String,
    /// Id within the namespace.
    pub id: i32,
    /// Shape, one of the `Marker::ARROW` .. `Marker::ARROW_STRIP` constants.
    #[serde(rename = "type")]
    pub type_: i32,
    /// `ADD`, `DELETE` or `DELETEALL`.
    pub action: i32,
    /// Pose of the marker, m.
    pub pose: Pose,
    /// Scale, m (1, 1, 1 is the default size).
    pub scale: Vector3,
    /// Colour.
    pub color: ColorRGBA,
    /// How long the marker lives (0 = forever).
    pub lifetime: Duration,
    /// Re-transform every frame.
    pub frame_locked: bool,
    /// Points (LINE_STRIP, POINTS, ...), m.
    pub points: Vec<Point>,
    /// Per-point colours (empty or as many as `points`).
    pub colors: Vec<ColorRGBA>,
    /// Texture URI.
    pub texture_resource: String,
    /// Embedded texture.
    pub texture: CompressedImage,
    /// Texture coordinates per vertex.
    pub uv_coordinates: Vec<UVCoordinate>,
    /// Text (TEXT_VIEW_FACING).
    pub text: String,
    /// Mesh URI (MESH_RESOURCE).
    pub mesh_resource: String,
    /// Embedded mesh.
    pub mesh_file: MeshFile,
    /// Use the mesh's own materials.
    pub mesh_use_embedded_materials: bool,
}

#[allow(missing_docs)]
impl Marker {
    pub const ARROW: i32 = 0;
    pub const CUBE: i32 = 1;
    pub const SPHERE: i32 = 2;
    pub const CYLINDER: i32 = 3;
    pub const LINE_STRIP: i32 = 4;
    pub const LINE_LIST: i32 = 5;
    pub const CUBE_LIST: i32 = 6;
    pub const SPHERE_LIST: i32 = 7;
    pub const POINTS: i32 = 8;
    pub const TEXT_VIEW_FACING: i32 = 9;
    pub const MESH_RESOURCE: i32 = 10;
    pub const TRIANGLE_LIST: i32 = 11;
    pub const ARROW_STRIP: i32 = 12;
    pub const ADD: i32 = 0;
    pub const MODIFY: i32 = 0;
    pub const DELETE: i32 = 2;
    pub const DELETEALL: i32 = 3;
}

/// Definition of [`Marker`].
pub static MARKER: MsgDef = MsgDef {
    name: "visualization_msgs/msg/Marker",
    text: texts::VISUALIZATION_MSGS__MARKER,
    fields: &[
        f("header", m(&HEADER)),
        f("ns", p(Prim::String)),
        f("id", p(Prim::I32)),
        f("type", p(Prim::I32)),
        f("action", p(Prim::I32)),
        f("pose", m(&POSE)),
        f("scale", m(&VECTOR3)),
        f("color", m(&COLOR_RGBA)),
        f("lifetime", m(&DURATION)),
        f("frame_locked", p(Prim::Bool)),
        seq("points", m(&POINT)),
        seq("colors", m(&COLOR_RGBA)),
        f("texture_resource", p(Prim::String)),
        f("texture", m(&COMPRESSED_IMAGE)),
        seq("uv_coordinates", m(&UV_COORDINATE)),
        f("text", p(Prim::String)),
        f("mesh_resource", p(Prim::String)),
        f("mesh_file", m(&MESH_FILE)),
        f("mesh_use_embedded_materials", p(Prim::Bool)),
    ],
};
crate::ros_message!(Marker, MARKER);

/// `visualization_msgs/msg/MarkerArray`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}

/// Definition of [`MarkerArray`].
pub static MARKER_ARRAY: MsgDef = MsgDef {
    name: "visualization_msgs/msg/MarkerArray",
    text: texts::VISUALIZATION_MSGS__MARKER_ARRAY,
    fields: &[seq("markers", m(&MARKER))],
};
crate::ros_message!(MarkerArray, MARKER_ARRAY);

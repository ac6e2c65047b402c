//! `geometry_msgs`: points, poses, transforms and velocities. Positions in metres, orientations
//! as unit quaternions, velocities in m/s and rad/s, in the frame of the enclosing header.

use super::cdr::fixed_array;
use super::def::{arr, f, m, p, MsgDef, Prim};
use super::std_msgs::{Header, HEADER};
use super::texts;
use serde::{Deserialize, Serialize};

/// `geometry_msgs/msg/Point`: a position, m.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// z, m.
    pub z: f64,
}

/// Definition of [`Point`].
pub static POINT: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Point",
    text: texts::GEOMETRY_MSGS__POINT,
    fields: &[
        f("x", p(Prim::F64)),
        f("y", p(Prim::F64)),
        f("z", p(Prim::F64)),
    ],
};
crate::ros_message!(Point, POINT);

impl Point {
    /// The point `[x, y, z]`.
    pub fn from_array(v: [f64; 3]) -> Self {
        Point {
            x: v[0],
            y: v[1],
            z: v[2],
        }
    }
    /// `[x, y, z]`.
    pub fn to_array(&self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
}

/// `geometry_msgs/msg/Quaternion`: an orientation (x, y, z, w); the default is the identity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// Definition of [`Quaternion`].
pub static QUATERNION: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Quaternion",
    text: texts::GEOMETRY_MSGS__QUATERNION,
    fields: &[
        f("x", p(Prim::F64)),
        f("y", p(Prim::F64)),
        f("z", p(Prim::F64)),
        f("w", p(Prim::F64)),
    ],
};
crate::ros_message!(Quaternion, QUATERNION);

/// `geometry_msgs/msg/Pose`: position (m) and orientation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position, m.
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

/// Definition of [`Pose`].
pub static POSE: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Pose",
    text: texts::GEOMETRY_MSGS__POSE,
    fields: &[f("position", m(&POINT)), f("orientation", m(&QUATERNION))],
};
crate::ros_message!(Pose, POSE);

/// `geometry_msgs/msg/PoseStamped`: a pose in `header.frame_id` at `header.stamp`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

/// Definition of [`PoseStamped`].
pub static POSE_STAMPED: MsgDef = MsgDef {
    name: "geometry_msgs/msg/PoseStamped",
    text: texts::GEOMETRY_MSGS__POSE_STAMPED,
    fields: &[f("header", m(&HEADER)), f("pose", m(&POSE))],
};
crate::ros_message!(PoseStamped, POSE_STAMPED);

/// `geometry_msgs/msg/PoseWithCovariance`: a pose with its row-major 6×6 covariance
/// (x, y, z, rotation about X, Y, Z).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Row-major 6×6 covariance (m², m·rad, rad²).
    #[serde(with = "fixed_array")]
    pub covariance: [f64; 36],
}

impl Default for PoseWithCovariance {
    fn default() -> Self {
        PoseWithCovariance {
            pose: Pose::default(),
            covariance: [0.0; 36],
        }
    }
}

/// Definition of [`PoseWithCovariance`].
pub static POSE_WITH_COVARIANCE: MsgDef = MsgDef {
    name: "geometry_msgs/msg/PoseWithCovariance",
    text: texts::GEOMETRY_MSGS__POSE_WITH_COVARIANCE,
    fields: &[f("pose", m(&POSE)), arr("covariance", p(Prim::F64), 36)],
};
crate::ros_message!(PoseWithCovariance, POSE_WITH_COVARIANCE);

/// `geometry_msgs/msg/PoseWithCovarianceStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovarianceStamped {
    /// Stamp and frame.
    pub header: Header,
    /// Pose with covariance.
    pub pose: PoseWithCovariance,
}

/// Definition of [`PoseWithCovarianceStamped`].
pub static POSE_WITH_COVARIANCE_STAMPED: MsgDef = MsgDef {
    name: "geometry_msgs/msg/PoseWithCovarianceStamped",
    text: texts::GEOMETRY_MSGS__POSE_WITH_COVARIANCE_STAMPED,
    fields: &[f("header", m(&HEADER)), f("pose", m(&POSE_WITH_COVARIANCE))],
};
crate::ros_message!(PoseWithCovarianceStamped, POSE_WITH_COVARIANCE_STAMPED);

/// `geometry_msgs/msg/PointStamped`: a point in `header.frame_id` at `header.stamp`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PointStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The point, m.
    pub point: Point,
}

/// Definition of [`PointStamped`].
pub static POINT_STAMPED: MsgDef = MsgDef {
    name: "geometry_msgs/msg/PointStamped",
    text: texts::GEOMETRY_MSGS__POINT_STAMPED,
    fields: &[f("header", m(&HEADER)), f("point", m(&POINT))],
};
crate::ros_message!(PointStamped, POINT_STAMPED);

/// `geometry_msgs/msg/Vector3`: a free vector (m, m/s, rad/s, ... by context).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// Definition of [`Vector3`].
pub static VECTOR3: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Vector3",
    text: texts::GEOMETRY_MSGS__VECTOR3,
    fields: &[
        f("x", p(Prim::F64)),
        f("y", p(Prim::F64)),
        f("z", p(Prim::F64)),
    ],
};
crate::ros_message!(Vector3, VECTOR3);

/// `geometry_msgs/msg/Twist`: linear (m/s) and angular (rad/s) velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub linear: Vector3,
    /// Angular velocity, rad/s.
    pub angular: Vector3,
}

/// Definition of [`Twist`].
pub static TWIST: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Twist",
    text: texts::GEOMETRY_MSGS__TWIST,
    fields: &[f("linear", m(&VECTOR3)), f("angular", m(&VECTOR3))],
};
crate::ros_message!(Twist, TWIST);

/// `geometry_msgs/msg/TwistWithCovariance`: a twist with its row-major 6×6 covariance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The twist.
    pub twist: Twist,
    /// Row-major 6×6 covariance.
    #[serde(with = "fixed_array")]
    pub covariance: [f64; 36],
}

impl Default for TwistWithCovariance {
    fn default() -> Self {
        TwistWithCovariance {
            twist: Twist::default(),
            covariance: [0.0; 36],
        }
    }
}

/// Definition of [`TwistWithCovariance`].
pub static TWIST_WITH_COVARIANCE: MsgDef = MsgDef {
    name: "geometry_msgs/msg/TwistWithCovariance",
    text: texts::GEOMETRY_MSGS__TWIST_WITH_COVARIANCE,
    fields: &[f("twist", m(&TWIST)), arr("covariance", p(Prim::F64), 36)],
};
crate::ros_message!(TwistWithCovariance, TWIST_WITH_COVARIANCE);

/// `geometry_msgs/msg/Transform`: translation (m) and rotation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    /// Translation, m.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}

/// Definition of [`Transform`].
pub static TRANSFORM: MsgDef = MsgDef {
    name: "geometry_msgs/msg/Transform",
    text: texts::GEOMETRY_MSGS__TRANSFORM,
    fields: &[f("translation", m(&VECTOR3)), f("rotation", m(&QUATERNION))],
};
crate::ros_message!(Transform, TRANSFORM);

/// `geometry_msgs/msg/TransformStamped`: the pose of `child_frame_id` in `header.frame_id`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TransformStamped {
    /// Stamp and parent frame.
    pub header: Header,
    /// Child frame.
    pub child_frame_id: String,
    /// Child frame's pose in the parent frame.
    pub transform: Transform,
}

/// Definition of [`TransformStamped`].
pub static TRANSFORM_STAMPED: MsgDef = MsgDef {
    name: "geometry_msgs/msg/TransformStamped",
    text: texts::GEOMETRY_MSGS__TRANSFORM_STAMPED,
    fields: &[
        f("header", m(&HEADER)),
        f("child_frame_id", p(Prim::String)),
        f("transform", m(&TRANSFORM)),
    ],
};
crate::ros_message!(TransformStamped, TRANSFORM_STAMPED);

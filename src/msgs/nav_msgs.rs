//! `nav_msgs`: paths and odometry.

use super::def::{f, m, p, seq, MsgDef, Prim};
use super::geometry_msgs::{
    PoseStamped, PoseWithCovariance, TwistWithCovariance, POSE_STAMPED, POSE_WITH_COVARIANCE,
    TWIST_WITH_COVARIANCE,
};
use super::std_msgs::{Header, HEADER};
use super::texts;
use serde::{Deserialize, Serialize};

/// `nav_msgs/msg/Path`: a sequence of stamped poses in `header.frame_id`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Path {
    /// Stamp and frame of the path.
    pub header: Header,
    /// Poses, in order.
    pub poses: Vec<PoseStamped>,
}

/// Definition of [`Path`].
pub static PATH: MsgDef = MsgDef {
    name: "nav_msgs/msg/Path",
    text: texts::NAV_MSGS__PATH,
    fields: &[f("header", m(&HEADER)), seq("poses", m(&POSE_STAMPED))],
};
crate::ros_message!(Path, PATH);

/// `nav_msgs/msg/Odometry`: pose in `header.frame_id`, twist in `child_frame_id`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp and pose frame.
    pub header: Header,
    /// Frame of the twist.
    pub child_frame_id: String,
    /// Pose with covariance.
    pub pose: PoseWithCovariance,
    /// Twist with covariance.
    pub twist: TwistWithCovariance,
}

/// Definition of [`Odometry`].
pub static ODOMETRY: MsgDef = MsgDef {
    name: "nav_msgs/msg/Odometry",
    text: texts::NAV_MSGS__ODOMETRY,
    fields: &[
        f("header", m(&HEADER)),
        f("child_frame_id", p(Prim::String)),
        f("pose", m(&POSE_WITH_COVARIANCE)),
        f("twist", m(&TWIST_WITH_COVARIANCE)),
    ],
};
crate::ros_message!(Odometry, ODOMETRY);

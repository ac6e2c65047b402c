//! The obstacle inputs: the pose message types a topic may carry ([`InputType`]) and the
//! [`InputSample`] taken from each, the same for the live node (typed DDS subscriptions) and
//! replay (CDR payloads from a bag, [`decode`]).

use crate::msgs::decode_cdr;
use crate::msgs::geometry_msgs::{Point, PointStamped, PoseStamped, PoseWithCovarianceStamped};
use crate::msgs::nav_msgs::Odometry;
use crate::msgs::std_msgs::Header;

/// Input message type of one obstacle topic.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum InputType {
    /// geometry_msgs/msg/PoseStamped (default).
    PoseStamped,
    /// geometry_msgs/msg/PoseWithCovarianceStamped.
    PoseWithCovarianceStamped,
    /// nav_msgs/msg/Odometry.
    Odometry,
    /// geometry_msgs/msg/PointStamped.
    PointStamped,
}

impl InputType {
    /// Parses `geometry_msgs/msg/PoseStamped`, `geometry_msgs/PoseStamped` or `PoseStamped`.
    pub fn parse(s: &str) -> Option<Self> {
        let short = s.rsplit('/').next().unwrap_or(s);
        let pkg_ok = |pkg: &str| !s.contains('/') || s.starts_with(pkg);
        match short {
            "PoseStamped" if pkg_ok("geometry_msgs") => Some(Self::PoseStamped),
            "PoseWithCovarianceStamped" if pkg_ok("geometry_msgs") => {
                Some(Self::PoseWithCovarianceStamped)
            }
            "Odometry" if pkg_ok("nav_msgs") => Some(Self::Odometry),
            "PointStamped" if pkg_ok("geometry_msgs") => Some(Self::PointStamped),
            _ => None,
        }
    }
    /// The full ROS type name, e.g. `geometry_msgs/msg/PoseStamped`.
    pub fn ros_name(&self) -> &'static str {
        match self {
            Self::PoseStamped => "geometry_msgs/msg/PoseStamped",
            Self::PoseWithCovarianceStamped => "geometry_msgs/msg/PoseWithCovarianceStamped",
            Self::Odometry => "nav_msgs/msg/Odometry",
            Self::PointStamped => "geometry_msgs/msg/PointStamped",
        }
    }
}

/// One position sample as it arrives: header stamp (ns), frame and position (m).
#[derive(Clone, Debug, PartialEq)]
pub struct InputSample {
    /// `header.stamp`, ns.
    pub stamp_ns: i64,
    /// `header.frame_id`.
    pub frame_id: String,
    /// Position in `frame_id`, m.
    pub p: [f64; 3],
}

impl InputSample {
    fn new(h: &Header, p: &Point) -> Self {
        Self {
            stamp_ns: h.stamp.to_nanos(),
            frame_id: h.frame_id.clone(),
            p: [p.x, p.y, p.z],
        }
    }
}
impl From<&PoseStamped> for InputSample {
    fn from(m: &PoseStamped) -> Self {
        Self::new(&m.header, &m.pose.position)
    }
}
impl From<&PoseWithCovarianceStamped> for InputSample {
    fn from(m: &PoseWithCovarianceStamped) -> Self {
        Self::new(&m.header, &m.pose.pose.position)
    }
}
impl From<&Odometry> for InputSample {
    fn from(m: &Odometry) -> Self {
        Self::new(&m.header, &m.pose.pose.position)
    }
}
impl From<&PointStamped> for InputSample {
    fn from(m: &PointStamped) -> Self {
        Self::new(&m.header, &m.point)
    }
}

/// The sample in the CDR payload `data` of a `ty` message (`None`: it does not decode).
pub fn decode(ty: InputType, data: &[u8]) -> Option<InputSample> {
    Some(match ty {
        InputType::PoseStamped => (&decode_cdr::<PoseStamped>(data).ok()?).into(),
        InputType::PoseWithCovarianceStamped => {
            (&decode_cdr::<PoseWithCovarianceStamped>(data).ok()?).into()
        }
        InputType::Odometry => (&decode_cdr::<Odometry>(data).ok()?).into(),
        InputType::PointStamped => (&decode_cdr::<PointStamped>(data).ok()?).into(),
    })
}

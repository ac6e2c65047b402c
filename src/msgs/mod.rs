//! ROS 2 message types as plain serde structs, fields in exact `.msg` order, so that CDR
//! (de)serialization with `cdr-encoding` produces the bytes every ROS 2 tool produces.
//!
//! Every type implements [`RosMsg`] (type name, complete rosbag2 schema text, REP-2011 type hash)
//! and `ros2_client::Message` (so the node publishes and subscribes them directly).
//! [`encode_cdr`] / [`decode_cdr`] add / strip the 4-byte encapsulation header.
//!
//! Adding a type (e.g. our own forecast message in `obstacle_forecast.rs`): a serde struct in
//! field order, a `pub static NAME: MsgDef` with its `.msg` text and [`def::Field`] list, then
//! `crate::ros_message!(Type, NAME);`.

pub mod cdr;
pub mod def;
pub mod texts;

/// Implements [`RosMsg`] and `ros2_client::Message` for a message struct given its
/// `static` [`MsgDef`].
#[macro_export]
macro_rules! ros_message {
    ($ty:ty, $def:path) => {
        impl $crate::msgs::RosMsg for $ty {
            const DEF: &'static $crate::msgs::def::MsgDef = &$def;
        }
        impl ::ros2_client::Message for $ty {}
    };
}

pub mod builtin_interfaces;
pub mod diagnostic_msgs;
pub mod geometry_msgs;
pub mod nav_msgs;
pub mod rosgraph_msgs;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod tf2_msgs;
pub mod visualization_msgs;
// --- types defined by other modules of the project go below this line ---------------------------
pub mod obstacle_forecast;

pub use cdr::{decode_cdr, encode_cdr, encode_cdr_be, CdrError};
pub use def::MsgDef;

/// A ROS 2 message type we can put in a bag or on a topic.
pub trait RosMsg:
    serde::Serialize + serde::de::DeserializeOwned + Clone + std::fmt::Debug + PartialEq + 'static
{
    /// The type's definition (name, `.msg` text, fields).
    const DEF: &'static MsgDef;

    /// The full type name, e.g. `geometry_msgs/msg/PoseStamped`.
    fn type_name() -> &'static str {
        Self::DEF.name
    }

    /// The ROS 2 DDS type name, e.g. `geometry_msgs::msg::dds_::PoseStamped_`.
    fn dds_type_name() -> String {
        let mut parts = Self::DEF.name.splitn(3, '/');
        let (pkg, sub, ty) = (parts.next(), parts.next(), parts.next());
        match (pkg, sub, ty) {
            (Some(pkg), Some(sub), Some(ty)) => format!("{pkg}::{sub}::dds_::{ty}_"),
            _ => Self::DEF.name.to_string(),
        }
    }

    /// The complete `ros2msg` schema text, exactly as rosbag2 writes it into MCAP.
    fn schema_text() -> String {
        def::schema_text(Self::DEF)
    }

    /// The REP-2011 type hash (`RIHS01_…`), as rosbag2 (Iron and later) writes it into the
    /// channel metadata `topic_type_hash`.
    fn type_hash() -> String {
        def::type_hash_rihs01(Self::DEF)
    }
}

#[cfg(test)]
mod tests {
    use super::builtin_interfaces::Time;
    use super::geometry_msgs::*;
    use super::nav_msgs::Odometry;
    use super::std_msgs::Header;
    use super::tf2_msgs::TFMessage;
    use super::visualization_msgs::{Marker, MarkerArray};
    use super::*;

    fn pose_stamped() -> PoseStamped {
        PoseStamped {
            header: Header::new(
                Time {
                    sec: 12,
                    nanosec: 345,
                },
                "map",
            ),
            pose: Pose {
                position: Point {
                    x: 1.5,
                    y: -2.0,
                    z: 3.25,
                },
                orientation: Quaternion::default(),
            },
        }
    }

    #[test]
    fn pose_stamped_cdr_bytes_match_ros2_layout() {
        let b = encode_cdr(&pose_stamped());
        // header, sec, nanosec, string len 4 ("map\0"), then pad to 8 relative to body start.
        let mut want = vec![0u8, 1, 0, 0];
        want.extend_from_slice(&12i32.to_le_bytes());
        want.extend_from_slice(&345u32.to_le_bytes());
        want.extend_from_slice(&4u32.to_le_bytes());
        want.extend_from_slice(b"map\0");
        // body offset now 16: already 8-aligned.
        for v in [1.5f64, -2.0, 3.25, 0.0, 0.0, 0.0, 1.0] {
            want.extend_from_slice(&v.to_le_bytes());
        }
        assert_eq!(b, want);
    }

    #[test]
    fn round_trip_le_and_be() {
        let m = pose_stamped();
        assert_eq!(decode_cdr::<PoseStamped>(&encode_cdr(&m)).unwrap(), m);
        let be = encode_cdr_be(&m);
        assert_eq!(&be[..4], &[0, 0, 0, 0]);
        assert_ne!(be, encode_cdr(&m));
        assert_eq!(decode_cdr::<PoseStamped>(&be).unwrap(), m);
        let mut marker = Marker {
            ns: "forecast".into(),
            type_: Marker::LINE_STRIP,
            ..Default::default()
        };
        marker.points = vec![
            Point {
                x: 1.0,
                y: 2.0,
                z: 3.0
            };
            3
        ];
        let arr = MarkerArray {
            markers: vec![marker.clone(), marker],
        };
        assert_eq!(decode_cdr::<MarkerArray>(&encode_cdr(&arr)).unwrap(), arr);
        let mut odom = Odometry::default();
        odom.pose.covariance[35] = 7.0;
        odom.child_frame_id = "base_link".into();
        assert_eq!(decode_cdr::<Odometry>(&encode_cdr(&odom)).unwrap(), odom);
    }

    #[test]
    fn bad_payloads_are_errors() {
        assert!(matches!(
            decode_cdr::<PoseStamped>(&[0, 1]),
            Err(CdrError::TooShort { len: 2 })
        ));
        assert!(matches!(
            decode_cdr::<PoseStamped>(&[0, 3, 0, 0]),
            Err(CdrError::UnsupportedEncapsulation(0, 3))
        ));
        let b = encode_cdr(&pose_stamped());
        assert!(matches!(
            decode_cdr::<PoseStamped>(&b[..b.len() - 1]),
            Err(CdrError::Body(_))
        ));
    }

    #[test]
    fn schema_text_has_rosbag2_layout() {
        let s = PoseStamped::schema_text();
        let sep = format!("\n{}\n", "=".repeat(80));
        let parts: Vec<&str> = s.split(&sep).collect();
        let names: Vec<&str> = parts[1..]
            .iter()
            .map(|p| p.lines().next().unwrap())
            .collect();
        assert_eq!(
            names,
            [
                "MSG: geometry_msgs/Pose",
                "MSG: geometry_msgs/Point",
                "MSG: geometry_msgs/Quaternion",
                "MSG: std_msgs/Header",
                "MSG: builtin_interfaces/Time"
            ]
        );
        assert!(parts[0].starts_with("# A Pose with reference"));
        assert_eq!(PoseStamped::type_name(), "geometry_msgs/msg/PoseStamped");
        assert_eq!(
            PoseStamped::dds_type_name(),
            "geometry_msgs::msg::dds_::PoseStamped_"
        );
    }

    /// The schema texts and type hashes rosbag2 wrote into a real recording (the evo Nav2
    /// TurtleBot bag, see tests/fixtures/bags/PROVENANCE.md).
    #[test]
    fn schema_and_hash_equal_a_real_rosbag2_recording() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/bags/evo_nav2_turtlebot/nav2_turtlebot.mcap"
        );
        let bytes = std::fs::read(path).expect("fixture bag");
        let summary = mcap::Summary::read(&bytes).unwrap().expect("summary");
        let mut checked = 0;
        for ch in summary.channels.values() {
            let schema = ch.schema.as_ref().unwrap();
            let (text, hash) = match schema.name.as_str() {
                "nav_msgs/msg/Odometry" => (Odometry::schema_text(), Odometry::type_hash()),
                "tf2_msgs/msg/TFMessage" => (TFMessage::schema_text(), TFMessage::type_hash()),
                "geometry_msgs/msg/PoseWithCovarianceStamped" => (
                    PoseWithCovarianceStamped::schema_text(),
                    PoseWithCovarianceStamped::type_hash(),
                ),
                other => panic!("unexpected schema {other}"),
            };
            assert_eq!(
                std::str::from_utf8(&schema.data).unwrap(),
                text,
                "{}",
                schema.name
            );
            assert_eq!(ch.metadata["topic_type_hash"], hash, "{}", schema.name);
            checked += 1;
        }
        assert_eq!(checked, 4);
    }

    #[test]
    fn time_conversions() {
        assert_eq!(
            Time::from_nanos(-1_700_000_000),
            Time {
                sec: -2,
                nanosec: 300_000_000
            }
        );
        assert_eq!(Time::from_nanos(1_700_000_000).to_nanos(), 1_700_000_000);
        assert_eq!(
            Time::from_secs_f64(1.25),
            Time {
                sec: 1,
                nanosec: 250_000_000
            }
        );
        assert_eq!(Time::from_secs_f64(f64::NAN), Time::default());
    }
}

//! Refusing a name that is taken: at start, the node listens to the ROS graph
//! (`ros_discovery_info`, which every rcl and ros2-client node publishes, transient local) for
//! `name_check_wait` seconds (default 4 s); when another participant already holds a node of the
//! same fully qualified name, the node does not start. ROS 2 itself only warns about duplicates,
//! and consumers then get two interleaved streams of forecasts under one name.
//!
//! The wait is bounded and its default covers an rclpy (Fast DDS) peer on the same host, whose
//! graph information arrives about 3 s after the node joins (Fast DDS's 3 s heartbeat period). A
//! node that appears later is not detected (its own start check sees this one). Two instances
//! started within the wait of each other both refuse.

use futures::StreamExt;
use ros2_client::entities_info::ParticipantEntitiesInfo;
use ros2_client::gid::Gid;
use ros2_client::qos::{Durability, History, QosProfile, Reliability, WhenFull};
use ros2_client::{Context, MessageTypeName, Node};
use std::time::Duration;

/// True when `namespace` and `name` (as ROS writes them: `/` or `/a/b`, and a base name) are
/// the node's own.
pub fn same_name(namespace: &str, name: &str, own_namespace: &str, own_name: &str) -> bool {
    let norm = |ns: &str| {
        let body = ns.trim_matches('/');
        format!("/{body}")
    };
    name == own_name && norm(namespace) == norm(own_namespace)
}

/// Listens for `wait` (the node's spinner must run; zero: no check) and returns the participant that holds a
/// node named `namespace`/`name`, other than `own`; `None` when none showed up. Reads
/// `ros_discovery_info` with its own transient-local reader (as rmw's QoS: reliable, keep last
/// 1), so that what the others published before this node joined arrives too.
pub async fn find_duplicate(
    node: &mut Node,
    context: &Context,
    own: Gid,
    namespace: &str,
    name: &str,
    wait: Duration,
) -> Result<Option<Gid>, Box<dyn std::error::Error + Send + Sync>> {
    if wait.is_zero() {
        return Ok(None);
    }
    let qos = QosProfile::subscription_default()
        .reliability(Reliability::Reliable {
            when_full: WhenFull::DEFAULT,
        })
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 });
    let topic = context.create_topic(
        "ros_discovery_info".to_string(),
        MessageTypeName::new("rmw_dds_common", "ParticipantEntitiesInfo"),
        &qos,
    )?;
    let sub = node.create_subscription::<ParticipantEntitiesInfo>(&topic, Some(qos))?;
    let stream = sub.async_stream();
    futures::pin_mut!(stream);
    let deadline = tokio::time::Instant::now() + wait;
    loop {
        match tokio::time::timeout_at(deadline, stream.next()).await {
            Err(_) | Ok(None) => return Ok(None),
            Ok(Some(Ok((info, _)))) if info.gid() != own => {
                if info
                    .nodes()
                    .iter()
                    .any(|n| same_name(n.namespace(), n.name(), namespace, name))
                {
                    return Ok(Some(info.gid()));
                }
            }
            Ok(Some(_)) => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_compare_as_ros_writes_them() {
        assert!(same_name("/", "fc", "/", "fc"));
        assert!(same_name("/robot/", "fc", "/robot", "fc"));
        assert!(same_name("robot", "fc", "/robot", "fc"));
        assert!(!same_name("/robot", "fc", "/", "fc"));
        assert!(!same_name("/", "fc2", "/", "fc"));
    }
}

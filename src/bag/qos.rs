//! Offered QoS profiles as rosbag2 stores them: a YAML list, serialized to a string, in both the
//! channel metadata `offered_qos_profiles` and `metadata.yaml` (rosbags returns no messages when
//! the two differ, so both come from [`qos_profiles_yaml`]).

/// History policy (rmw enum values).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum History {
    /// Keep the last `depth` samples (1).
    KeepLast,
    /// Keep all samples (2).
    KeepAll,
}

/// Reliability policy (rmw enum values).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reliability {
    /// Reliable (1).
    Reliable,
    /// Best effort (2).
    BestEffort,
}

/// Durability policy (rmw enum values).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Durability {
    /// Late joiners get the last samples (1).
    TransientLocal,
    /// Volatile (2).
    Volatile,
}

/// One offered QoS profile. Deadline, lifespan and liveliness lease are "infinite" and
/// liveliness is automatic, as for every default ROS 2 publisher.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Qos {
    /// History policy.
    pub history: History,
    /// History depth.
    pub depth: u32,
    /// Reliability.
    pub reliability: Reliability,
    /// Durability.
    pub durability: Durability,
}

impl Default for Qos {
    /// Keep last 10, reliable, volatile: the rclcpp/rclpy default publisher profile.
    fn default() -> Self {
        Qos {
            history: History::KeepLast,
            depth: 10,
            reliability: Reliability::Reliable,
            durability: Durability::Volatile,
        }
    }
}

impl Qos {
    /// Reliable, volatile, keep last `depth`.
    pub fn reliable(depth: u32) -> Self {
        Qos {
            depth,
            ..Qos::default()
        }
    }

    /// Reliable, transient local, keep last `depth` (latched topics such as `/tf_static`).
    pub fn transient_local(depth: u32) -> Self {
        Qos {
            depth,
            durability: Durability::TransientLocal,
            ..Qos::default()
        }
    }

    /// Best effort, volatile, keep last `depth` (sensor data).
    pub fn best_effort(depth: u32) -> Self {
        Qos {
            depth,
            reliability: Reliability::BestEffort,
            ..Qos::default()
        }
    }

    fn yaml_item(&self) -> String {
        let history = match self.history {
            History::KeepLast => 1,
            History::KeepAll => 2,
        };
        let reliability = match self.reliability {
            Reliability::Reliable => 1,
            Reliability::BestEffort => 2,
        };
        let durability = match self.durability {
            Durability::TransientLocal => 1,
            Durability::Volatile => 2,
        };
        const INF: &str = "    sec: 9223372036\n    nsec: 854775807";
        format!(
            "- history: {history}\n  depth: {}\n  reliability: {reliability}\n  durability: \
             {durability}\n  deadline:\n{INF}\n  lifespan:\n{INF}\n  liveliness: 1\n  \
             liveliness_lease_duration:\n{INF}\n  avoid_ros_namespace_conventions: false",
            self.depth
        )
    }
}

/// The rosbag2 (metadata version 8) string form of a list of offered QoS profiles, with integer
/// policy values, e.g. `- history: 1\n  depth: 10\n  reliability: 1\n ...`.
pub fn qos_profiles_yaml(profiles: &[Qos]) -> String {
    profiles
        .iter()
        .map(Qos::yaml_item)
        .collect::<Vec<_>>()
        .join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_parses_to_the_profile() {
        let s = qos_profiles_yaml(&[Qos::transient_local(1), Qos::best_effort(5)]);
        let v = crate::yaml::parse(&s).unwrap();
        let list = v.as_seq().unwrap();
        assert_eq!(list.len(), 2);
        assert_eq!(list[0]["durability"].as_u64(), Some(1));
        assert_eq!(list[0]["depth"].as_u64(), Some(1));
        assert_eq!(list[1]["reliability"].as_u64(), Some(2));
        assert_eq!(list[1]["lifespan"]["nsec"].as_u64(), Some(854775807));
    }
}

//! `obstacle_forecaster interfaces [--json]`: the messages of the interface package
//! `obstacle_forecaster_msgs` (msg_schemas/) as the node encodes them: type name, DDS type name and
//! REP-2011 type hash (`RIHS01_…`).
//!
//! The hash is the one the node writes as `topic_type_hash` into the channels of the bags it records
//! (`replay --out`). RustDDS does not send DDS `USER_DATA`, so a ROS 2 peer sees no type hash in
//! the node's discovery data; this command is how to compare the node's hashes with the ones rosidl
//! generates for a build of msg_schemas/ (`rosidl_generator_type_description/…/<Type>.json`).

use crate::msgs::obstacle_forecast::{
    ForecastDebug, ForecastHypothesis, ForecastStep, ObstacleForecast, ObstacleForecastArray,
};
use crate::msgs::RosMsg;

/// Arguments of `interfaces`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// One JSON object per message: `{"type", "dds_type", "type_hash"}`.
    #[arg(long)]
    pub json: bool,
}

/// One message type: full name (`pkg/msg/Type`), DDS type name and RIHS01 type hash.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Interface {
    pub type_name: &'static str,
    pub dds_type: String,
    pub type_hash: String,
}

fn interface<T: RosMsg>() -> Interface {
    Interface {
        type_name: T::type_name(),
        dds_type: T::dds_type_name(),
        type_hash: T::type_hash(),
    }
}

/// Every message of `obstacle_forecaster_msgs`, in the order of msg_schemas/CMakeLists.txt.
pub fn interfaces() -> Vec<Interface> {
    vec![
        interface::<ForecastStep>(),
        interface::<ForecastHypothesis>(),
        interface::<ObstacleForecast>(),
        interface::<ObstacleForecastArray>(),
        interface::<ForecastDebug>(),
    ]
}

/// Prints [`interfaces`], one per line: a table (name, hash) or JSON lines.
pub fn main(a: Args) -> anyhow::Result<()> {
    for i in interfaces() {
        if a.json {
            println!(
                "{}",
                serde_json::json!({"type": i.type_name, "dds_type": i.dds_type, "type_hash": i.type_hash})
            );
        } else {
            println!("{}  {}", i.type_name, i.type_hash);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_message_of_the_package_is_listed_once_with_a_rihs01_hash() {
        let all = interfaces();
        let cmake = include_str!("../../msg_schemas/CMakeLists.txt");
        let listed: Vec<String> = cmake
            .lines()
            .filter_map(|l| l.trim().strip_prefix("\"msg/"))
            .filter_map(|l| l.strip_suffix(".msg\""))
            .map(|t| format!("obstacle_forecaster_msgs/msg/{t}"))
            .collect();
        let names: Vec<&str> = all.iter().map(|i| i.type_name).collect();
        assert_eq!(names, listed);
        for i in &all {
            assert!(
                i.type_hash.starts_with("RIHS01_") && i.type_hash.len() == 71,
                "{i:?}"
            );
            assert!(
                i.dds_type
                    .starts_with("obstacle_forecaster_msgs::msg::dds_::"),
                "{i:?}"
            );
        }
    }
}

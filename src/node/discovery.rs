//! DDS discovery settings from the ROS 2 environment variables, applied to a RustDDS
//! `DomainParticipantBuilder` (RustDDS reads none of them itself).
//!
//! - `ROS_DOMAIN_ID`: DDS domain, 0–232 (default 0).
//! - `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` (Iron and later) or the older
//!   `ROS_LOCALHOST_ONLY=1`: use only 127.0.0.1 (`with_only_networks([127.0.0.1])`).
//!   `SUBNET` (the default) uses every interface; `OFF` is refused (it would leave the
//!   node deaf) and `SYSTEM_DEFAULT` is treated as `SUBNET`.
//! - `ROS_STATIC_PEERS` is not supported: a non-empty value is reported as a warning.

use std::net::Ipv4Addr;
use thiserror::Error;

/// A bad discovery setting in the environment.
#[derive(Debug, Error, PartialEq, Eq)]
pub enum DiscoveryError {
    /// ROS_DOMAIN_ID is not an integer in 0..=232.
    #[error("ROS_DOMAIN_ID=`{0}`: must be an integer in 0..=232")]
    DomainId(String),
    /// ROS_AUTOMATIC_DISCOVERY_RANGE has an unknown value.
    #[error("ROS_AUTOMATIC_DISCOVERY_RANGE=`{0}`: must be SUBNET, LOCALHOST, SYSTEM_DEFAULT (or OFF, not supported)")]
    Range(String),
    /// ROS_AUTOMATIC_DISCOVERY_RANGE=OFF.
    #[error("ROS_AUTOMATIC_DISCOVERY_RANGE=OFF is not supported (no static peers in RustDDS); use LOCALHOST")]
    Off,
}

/// Where discovery may reach.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Range {
    /// Every interface (DDS default).
    Subnet,
    /// Loopback only.
    Localhost,
}

/// The discovery settings of the node.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Discovery {
    /// DDS domain id.
    pub domain_id: u16,
    /// Reach of discovery and traffic.
    pub range: Range,
    /// Warnings to log (unsupported variables that were set).
    pub warnings: Vec<String>,
}

impl Discovery {
    /// Reads the settings from the process environment.
    pub fn from_env() -> Result<Self, DiscoveryError> {
        Self::from_lookup(|k| std::env::var(k).ok())
    }

    /// Reads the settings through `get` (a variable lookup; for tests).
    pub fn from_lookup(get: impl Fn(&str) -> Option<String>) -> Result<Self, DiscoveryError> {
        let domain_id = match get("ROS_DOMAIN_ID")
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
        {
            None => 0,
            Some(s) => match s.parse::<u16>() {
                Ok(d) if d <= 232 => d,
                _ => return Err(DiscoveryError::DomainId(s)),
            },
        };
        let mut warnings = Vec::new();
        let range = match get("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .map(|s| s.trim().to_uppercase())
            .filter(|s| !s.is_empty())
        {
            Some(r) if r == "LOCALHOST" => Range::Localhost,
            Some(r) if r == "SUBNET" || r == "SYSTEM_DEFAULT" => Range::Subnet,
            Some(r) if r == "OFF" => return Err(DiscoveryError::Off),
            Some(r) => return Err(DiscoveryError::Range(r)),
            None => Range::Subnet,
        };
        let localhost_only = get("ROS_LOCALHOST_ONLY").is_some_and(|v| v.trim() == "1");
        let range = if localhost_only {
            Range::Localhost
        } else {
            range
        };
        if get("ROS_STATIC_PEERS").is_some_and(|v| !v.trim().is_empty()) {
            warnings.push("ROS_STATIC_PEERS is set but not supported; ignored".to_string());
        }
        Ok(Self {
            domain_id,
            range,
            warnings,
        })
    }

    /// A participant builder with these settings.
    pub fn builder(&self) -> rustdds::DomainParticipantBuilder {
        let b = rustdds::DomainParticipantBuilder::new(self.domain_id);
        match self.range {
            Range::Localhost => b.with_only_networks([Ipv4Addr::LOCALHOST]),
            Range::Subnet => b,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn d(vars: &[(&str, &str)]) -> Result<Discovery, DiscoveryError> {
        let m: HashMap<String, String> = vars
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        Discovery::from_lookup(|k| m.get(k).cloned())
    }

    #[test]
    fn reads_domain_and_range() {
        assert_eq!(
            d(&[]).unwrap(),
            Discovery {
                domain_id: 0,
                range: Range::Subnet,
                warnings: vec![]
            }
        );
        assert_eq!(d(&[("ROS_DOMAIN_ID", "42")]).unwrap().domain_id, 42);
        assert_eq!(
            d(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")])
                .unwrap()
                .range,
            Range::Localhost
        );
        assert_eq!(
            d(&[("ROS_LOCALHOST_ONLY", "1")]).unwrap().range,
            Range::Localhost
        );
        assert_eq!(
            d(&[("ROS_LOCALHOST_ONLY", "0")]).unwrap().range,
            Range::Subnet
        );
        assert_eq!(
            d(&[("ROS_DOMAIN_ID", "300")]),
            Err(DiscoveryError::DomainId("300".into()))
        );
        assert_eq!(
            d(&[("ROS_DOMAIN_ID", "x")]),
            Err(DiscoveryError::DomainId("x".into()))
        );
        assert_eq!(
            d(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")]),
            Err(DiscoveryError::Off)
        );
        assert!(matches!(
            d(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "MARS")]),
            Err(DiscoveryError::Range(_))
        ));
        assert_eq!(
            d(&[("ROS_STATIC_PEERS", "10.0.0.1")])
                .unwrap()
                .warnings
                .len(),
            1
        );
    }
}

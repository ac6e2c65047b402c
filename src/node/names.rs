//! ROS 2 name resolution and remapping, as rcl does it: relative names are put in the node's
//! namespace, `~` is the node's private namespace, and the first matching `-r FROM:=TO` rule
//! (both sides resolved the same way) replaces a resolved name.

use super::ros_args::RemapRule;
use crate::lines::{clip, MAX_ECHO_BYTES};
use thiserror::Error;

/// A name that is not a valid ROS 2 topic or node name (the name cut to
/// [`MAX_ECHO_BYTES`]).
#[derive(Debug, Error, PartialEq, Eq)]
#[error("`{name}` is not a valid ROS 2 {what} name: {why}")]
pub struct NameError {
    /// The offending name.
    pub name: String,
    /// `topic`, `namespace` or `node`.
    pub what: &'static str,
    /// What is wrong.
    pub why: &'static str,
}

fn token_ok(tok: &str) -> bool {
    !tok.is_empty()
        && tok.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !tok.starts_with(|c: char| c.is_ascii_digit())
        && !tok.contains("__")
}

/// Checks a node base name (`obstacle_forecaster`).
pub fn check_node_name(name: &str) -> Result<(), NameError> {
    if token_ok(name) {
        Ok(())
    } else {
        Err(NameError {
            name: clip(name, MAX_ECHO_BYTES),
            what: "node",
            why: "use letters, digits and single underscores",
        })
    }
}

/// Normalizes a namespace to `/` or `/a/b` (no trailing slash); checks its tokens.
pub fn normalize_namespace(ns: &str) -> Result<String, NameError> {
    let body = ns.trim_matches('/');
    if body.is_empty() {
        return Ok("/".into());
    }
    if !body.split('/').all(token_ok) {
        return Err(NameError {
            name: clip(ns, MAX_ECHO_BYTES),
            what: "namespace",
            why: "tokens must be letters, digits and single underscores",
        });
    }
    Ok(format!("/{body}"))
}

/// Resolves `name` (absolute, relative or `~`-private) to an absolute topic name.
pub fn resolve(name: &str, ns: &str, node: &str) -> Result<String, NameError> {
    let bad = |why| NameError {
        name: clip(name, MAX_ECHO_BYTES),
        what: "topic",
        why,
    };
    let expanded = if name == "~" {
        join(ns, node)
    } else if let Some(rest) = name.strip_prefix("~/") {
        format!("{}/{}", join(ns, node), rest)
    } else if name.starts_with('/') {
        name.to_string()
    } else {
        join(ns, name)
    };
    if expanded.ends_with('/') || expanded.contains("//") {
        return Err(bad("empty token (trailing or doubled `/`)"));
    }
    let body = &expanded[1..];
    if body.is_empty() {
        return Err(bad("empty name"));
    }
    if !body.split('/').all(token_ok) {
        return Err(bad(
            "tokens must be letters, digits and single underscores, not starting with a digit",
        ));
    }
    Ok(expanded)
}

fn join(ns: &str, rest: &str) -> String {
    if ns == "/" {
        format!("/{rest}")
    } else {
        format!("{ns}/{rest}")
    }
}

/// The node's name and namespace after `__node` / `__ns` rules, and its topic remappings.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NameContext {
    /// Node base name.
    pub node: String,
    /// Namespace, `/` or `/a/b`.
    pub namespace: String,
    rules: Vec<RemapRule>,
}

impl NameContext {
    /// Applies `__node` and `__ns` rules (first match wins, node-prefixed rules only for this
    /// node) to the default name and namespace; keeps the other rules for [`Self::topic`].
    pub fn new(
        default_node: &str,
        default_ns: &str,
        rules: &[RemapRule],
    ) -> Result<Self, NameError> {
        let applies = |r: &RemapRule| r.node.as_deref().is_none_or(|n| n == default_node);
        let node = rules
            .iter()
            .find(|r| applies(r) && r.from == "__node" || applies(r) && r.from == "__name")
            .map(|r| r.to.clone())
            .unwrap_or_else(|| default_node.to_string());
        check_node_name(&node)?;
        let ns = rules
            .iter()
            .find(|r| applies(r) && r.from == "__ns")
            .map(|r| r.to.clone())
            .unwrap_or_else(|| default_ns.to_string());
        let namespace = normalize_namespace(&ns)?;
        let rules = rules
            .iter()
            .filter(|r| {
                !r.from.starts_with("__")
                    && (r.node.is_none()
                        || r.node.as_deref() == Some(default_node)
                        || r.node.as_deref() == Some(node.as_str()))
            })
            .cloned()
            .collect();
        Ok(Self {
            node,
            namespace,
            rules,
        })
    }

    /// Fully qualified node name, `/ns/node`.
    pub fn fq_node_name(&self) -> String {
        join(&self.namespace, &self.node)
    }

    /// Resolves `name` and applies the first matching topic remapping.
    pub fn topic(&self, name: &str) -> Result<String, NameError> {
        let resolved = resolve(name, &self.namespace, &self.node)?;
        for r in &self.rules {
            if resolve(&r.from, &self.namespace, &self.node)
                .ok()
                .as_deref()
                == Some(resolved.as_str())
            {
                return resolve(&r.to, &self.namespace, &self.node);
            }
        }
        Ok(resolved)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rule(from: &str, to: &str) -> RemapRule {
        RemapRule {
            node: None,
            from: from.into(),
            to: to.into(),
        }
    }

    #[test]
    fn resolves_relative_private_and_absolute() {
        assert_eq!(resolve("uav/pose", "/", "n").unwrap(), "/uav/pose");
        assert_eq!(
            resolve("uav/pose", "/robot", "n").unwrap(),
            "/robot/uav/pose"
        );
        assert_eq!(resolve("/uav/pose", "/robot", "n").unwrap(), "/uav/pose");
        assert_eq!(
            resolve("~/markers", "/", "obstacle_forecaster").unwrap(),
            "/obstacle_forecaster/markers"
        );
        assert!(resolve("/a//b", "/", "n").is_err());
        assert!(resolve("/a/1b", "/", "n").is_err());
        assert!(resolve("/a b", "/", "n").is_err());
    }

    #[test]
    fn remaps_node_namespace_and_topics() {
        let c = NameContext::new(
            "obstacle_forecaster",
            "/",
            &[
                rule("__ns", "/robot"),
                rule("__node", "forecaster"),
                rule("uav/pose", "/mocap/uav"),
                rule("/x", "y"),
            ],
        )
        .unwrap();
        assert_eq!(c.fq_node_name(), "/robot/forecaster");
        assert_eq!(c.topic("uav/pose").unwrap(), "/mocap/uav");
        assert_eq!(c.topic("/x").unwrap(), "/robot/y");
        assert_eq!(c.topic("~/markers").unwrap(), "/robot/forecaster/markers");
        let other = RemapRule {
            node: Some("someone_else".into()),
            from: "__ns".into(),
            to: "/z".into(),
        };
        assert_eq!(
            NameContext::new("obstacle_forecaster", "/", &[other])
                .unwrap()
                .namespace,
            "/"
        );
        assert!(
            NameContext::new("obstacle_forecaster", "/", &[rule("__node", "bad name")]).is_err()
        );
    }
}

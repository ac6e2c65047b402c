//! The node's diagnostics entry of one obstacle: the pipeline's status under the node's name,
//! at the level the node reports it.

use super::shard::Shard;
use super::topics::Counts;
use crate::engine::config::Choice;
use crate::msgs::diagnostic_msgs::{DiagnosticStatus, KeyValue};

/// Names `status` `<node>: <obstacle id>` (`node` fully qualified, e.g. `/robot1/forecaster`), so
/// that two instances never report under one name; with `choice = blend` (the engine's default)
/// a fallback status is OK-level: the path is then the blend of the model and the fallbacks, or
/// the line's fit where the samples fit one line, the engine's normal output (status named after
/// its best-scored candidate, or the line). With the other
/// choices a fallback stays WARN: the model was not used.
pub fn obstacle_status(
    mut status: DiagnosticStatus,
    node: &str,
    choice: Choice,
) -> DiagnosticStatus {
    status.name = format!("{node}: {}", status.hardware_id);
    if choice == Choice::Blend
        && status.level == DiagnosticStatus::WARN
        && status.message.starts_with("fallback_")
    {
        status.level = DiagnosticStatus::OK;
    }
    status
}

/// The node's own entry, named `<node>` (fully qualified, no `: id`): how many obstacles it
/// tracks (`tracked_obstacles`), its shard (`i/N`) and, with `obstacle_topic_pattern`, the
/// watcher's last counts ([`Counts`]). WARN while topics are left out for the obstacle limit.
pub fn node_status(
    node: &str,
    tracked: usize,
    shard: Shard,
    pattern: Option<(&str, Counts)>,
) -> DiagnosticStatus {
    let kv = |k: &str, v: String| KeyValue {
        key: k.into(),
        value: v,
    };
    let mut values = vec![
        kv("tracked_obstacles", tracked.to_string()),
        kv("shard", shard.label()),
    ];
    let mut level = DiagnosticStatus::OK;
    let mut message = format!("{tracked} obstacle(s) tracked");
    if let Some((p, c)) = pattern {
        values.extend([
            kv("pattern", p.to_string()),
            kv("pattern_matched", c.matched.to_string()),
            kv("pattern_tracked", c.tracked.to_string()),
            kv("other_shard", c.other_shard.to_string()),
            kv("over_limit", c.over_limit.to_string()),
            kv("skipped", c.skipped.to_string()),
            kv("forgotten", c.forgotten.to_string()),
        ]);
        if c.over_limit > 0 {
            level = DiagnosticStatus::WARN;
            message += &format!(", {} more left out (obstacle limit)", c.over_limit);
        }
    }
    DiagnosticStatus {
        level,
        name: node.to_string(),
        message,
        hardware_id: node.to_string(),
        values,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_entry_counts_obstacles() {
        let s = node_status("/fc", 2, Shard { count: 2, index: 1 }, None);
        assert_eq!((s.name.as_str(), s.level), ("/fc", DiagnosticStatus::OK));
        assert_eq!(s.values[0].value, "2");
        assert_eq!(s.values[1].value, "1/2");
        let c = Counts {
            over_limit: 3,
            ..Counts::default()
        };
        let s = node_status("/fc", 256, Shard::default(), Some(("/*/pose", c)));
        assert_eq!(s.level, DiagnosticStatus::WARN);
        assert!(s
            .values
            .iter()
            .any(|v| v.key == "over_limit" && v.value == "3"));
    }

    fn st(level: u8, message: &str) -> DiagnosticStatus {
        DiagnosticStatus {
            level,
            name: "obstacle_forecaster: uav".into(),
            message: message.into(),
            hardware_id: "uav".into(),
            values: vec![],
        }
    }

    #[test]
    fn named_after_the_node_and_blends_are_ok() {
        let s = obstacle_status(
            st(DiagnosticStatus::WARN, "fallback_cv"),
            "/fc_a",
            Choice::Blend,
        );
        assert_eq!(s.name, "/fc_a: uav");
        assert_eq!(s.level, DiagnosticStatus::OK);
        assert_eq!(s.message, "fallback_cv");
        let s = obstacle_status(
            st(DiagnosticStatus::WARN, "fallback_hold"),
            "/b",
            Choice::ModelOnly,
        );
        assert_eq!(s.level, DiagnosticStatus::WARN);
        for (level, msg) in [
            (DiagnosticStatus::WARN, "no data yet"),
            (DiagnosticStatus::WARN, "insufficient_data"),
            (DiagnosticStatus::ERROR, "diverged"),
            (DiagnosticStatus::STALE, "stale"),
            (DiagnosticStatus::OK, "ok"),
        ] {
            assert_eq!(
                obstacle_status(st(level, msg), "/n", Choice::Blend).level,
                level,
                "{msg}"
            );
        }
    }
}

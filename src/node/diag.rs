//! The node's diagnostics entry of one obstacle: the pipeline's status under the node's name,
//! at the level the node reports it.

use crate::engine::config::Choice;
use crate::msgs::diagnostic_msgs::DiagnosticStatus;

/// Names `status` `<node>: <obstacle id>` (`node` fully qualified, e.g. `/robot1/forecaster`), so
/// that two instances never report under one name; with `choice = blend` (the engine's default)
/// a fallback status is OK-level: the path is then the blend of the model and the fallbacks,
/// the engine's normal output (status named after its best-scored candidate). With the other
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

#[cfg(test)]
mod tests {
    use super::*;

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

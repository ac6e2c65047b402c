//! All parameters of the node together: node-level ([`super::params`]) and engine
//! ([`super::engine_params`]) keys, merged from defaults, parameter files and `-p`, validated as
//! a whole; and the rule for run-time changes.

use super::engine_params::{engine_config, engine_defaults};
use super::params::{coerce, node_specs, yaml_to_param, NodeParams, ParamError, Values};
use super::params_file::{self, ParamsFileError};
use super::ros_args::RosArgs;
use crate::engine::config::EngineConfig;
use crate::lines::{clip, MAX_ECHO_BYTES};
use crate::pipeline::PipelineSettings;
use ros2_client::parameters::ParameterValue;
use std::path::PathBuf;
use thiserror::Error;

/// `use_sim_time` is every ROS 2 node's built-in parameter; accepted and passed through.
pub const USE_SIM_TIME: &str = "use_sim_time";

/// Why the settings cannot be built.
#[derive(Debug, Error)]
pub enum SettingsError {
    /// A parameter file problem.
    #[error(transparent)]
    File(#[from] ParamsFileError),
    /// A parameter problem (names the key).
    #[error(transparent)]
    Param(#[from] ParamError),
}

/// Name, default and whether it may change at run time, of every declared parameter.
pub fn declared() -> Vec<(String, ParameterValue, bool)> {
    let mut out: Vec<(String, ParameterValue, bool)> = node_specs()
        .into_iter()
        .map(|s| (s.name.to_string(), s.default, s.runtime))
        .collect();
    out.extend(engine_defaults().into_iter().map(|(k, v)| (k, v, true)));
    out
}

/// The validated settings.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Every declared parameter's value.
    pub values: Values,
    /// Node-level settings.
    pub node: NodeParams,
    /// Engine settings.
    pub engine: EngineConfig,
    /// `use_sim_time`.
    pub use_sim_time: bool,
}

impl Settings {
    /// Validates a complete set of values.
    pub fn from_values(values: Values) -> Result<Self, ParamError> {
        let node = NodeParams::from_values(&values)?;
        let engine = engine_config(&values)?;
        let use_sim_time = matches!(
            values.get(USE_SIM_TIME),
            Some(ParameterValue::Boolean(true))
        );
        Ok(Self {
            values,
            node,
            engine,
            use_sim_time,
        })
    }

    /// Merges defaults, `files` (in order) and `-p` assignments for node `fq_name` (`/ns/name`,
    /// base name `name`), then validates. Unknown keys are errors (a typo must not pass silently).
    pub fn load(
        files: &[PathBuf],
        args: &RosArgs,
        fq_name: &str,
        name: &str,
    ) -> Result<Self, SettingsError> {
        let mut from_files = Vec::new();
        for f in files.iter().chain(args.params_files.iter()) {
            from_files.extend(params_file::load(f, fq_name)?);
        }
        Self::load_parsed(&from_files, args, name)
    }

    /// Like [`Self::load`], with the parameter files already read: `from_files` holds their
    /// (dotted name, value) pairs for this node in file order (`args.params_files` is not read).
    pub fn load_parsed(
        from_files: &[(String, crate::yaml::Value)],
        args: &RosArgs,
        name: &str,
    ) -> Result<Self, SettingsError> {
        let decl = declared();
        let mut values: Values = decl
            .iter()
            .map(|(k, v, _)| (k.clone(), v.clone()))
            .collect();
        values.insert(USE_SIM_TIME.into(), ParameterValue::Boolean(false));
        let mut set = |key: &str, v: &crate::yaml::Value| -> Result<(), ParamError> {
            let like = values
                .get(key)
                .ok_or_else(|| ParamError::Unknown(clip(key, MAX_ECHO_BYTES)))?;
            let pv = yaml_to_param(key, v, like)?;
            values.insert(key.to_string(), pv);
            Ok(())
        };
        for (k, v) in from_files {
            set(k, v)?;
        }
        for a in &args.params {
            if a.node.as_deref().is_none_or(|n| n == name) {
                set(&a.name, &a.value)?;
            }
        }
        Ok(Self::from_values(values)?)
    }

    /// Checks a run-time change of `key` to `value`: the key must exist and be a run-time one,
    /// the value of its type, and the whole set valid afterwards. Returns the new settings.
    pub fn with_change(&self, key: &str, value: &ParameterValue) -> Result<Self, ParamError> {
        if key == USE_SIM_TIME {
            return Err(ParamError::ReadOnly(key.into()));
        }
        let (_, default, runtime) = declared()
            .into_iter()
            .find(|(k, _, _)| k == key)
            .ok_or_else(|| ParamError::Unknown(clip(key, MAX_ECHO_BYTES)))?;
        if !runtime {
            return Err(ParamError::ReadOnly(key.into()));
        }
        let v = coerce(key, value, &default)?;
        let mut values = self.values.clone();
        values.insert(key.to_string(), v);
        Self::from_values(values)
    }

    /// The factory of fresh `kind` predictors with these engine settings.
    pub fn factory(
        &self,
        kind: crate::engine::PredictorKind,
    ) -> Result<crate::pipeline::PredictorFactory, crate::engine::config::ConfigError> {
        let spec = crate::engine::PredictorSpec::new(kind, self.engine.clone())?;
        Ok(crate::pipeline::factory(spec))
    }

    /// The per-obstacle driver's settings these parameters give.
    pub fn driver(&self) -> crate::driver::DriverSettings {
        let ns = |s: f64| (s * 1e9).round() as i64;
        crate::driver::DriverSettings {
            pipeline: self.pipeline(),
            period_ns: ns(self.node.prediction_period_s).max(1),
            stale_timeout_ns: ns(self.node.stale_timeout_s).max(1),
        }
    }

    /// The pipeline settings these parameters give.
    pub fn pipeline(&self) -> PipelineSettings {
        let n = &self.node;
        PipelineSettings {
            horizon_s: n.horizon_s,
            time_step_s: n.time_step_s,
            max_sample_rate_hz: n.max_sample_rate_hz,
            frame_override: n.path_frame_override.clone(),
            marker_lifetime_s: n.marker_lifetime_s,
            keep_s: self.engine.window_max_s + self.engine.score_horizon_s.max(n.horizon_s) + 1.0,
            gap_s: self.engine.gap_s,
            max_position_m: n.max_position_m,
            max_future_s: n.max_future_s,
            max_speed_mps: self.engine.max_speed_mps,
            radii: n.radii.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &std::path::Path, text: &str) -> PathBuf {
        let p = dir.join("p.yaml");
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn file_then_command_line_then_runtime_changes() {
        let dir = tempfile::tempdir().unwrap();
        let f = write(
            dir.path(),
            "/**:\n  ros__parameters:\n    obstacle_topics: ['/uav/pose']\n    horizon: 3\nobstacle_forecaster:\n  ros__parameters:\n    ensemble_members: 7\n",
        );
        let args = RosArgs::parse(&[
            "--ros-args",
            "-p",
            "horizon:=1.5",
            "-p",
            "window_min_s:=0.8",
        ])
        .unwrap();
        let s = Settings::load(&[f], &args, "/obstacle_forecaster", "obstacle_forecaster").unwrap();
        assert_eq!(s.node.horizon_s, 1.5);
        assert_eq!(s.engine.ensemble_members, 7);
        assert_eq!(s.engine.window_min_s, 0.8);
        assert_eq!(s.node.obstacles[0].id, "uav");
        let s2 = s
            .with_change("horizon", &ParameterValue::Double(4.0))
            .unwrap();
        assert_eq!(s2.node.horizon_s, 4.0);
        assert_eq!(
            s.with_change("ensemble_members", &ParameterValue::Integer(3))
                .unwrap()
                .engine
                .ensemble_members,
            3
        );
        assert!(matches!(
            s.with_change("obstacle_topics", &ParameterValue::StringArray(vec![])),
            Err(ParamError::ReadOnly(_))
        ));
        assert!(s
            .with_change("horizon", &ParameterValue::Double(-1.0))
            .unwrap_err()
            .to_string()
            .contains("`horizon`"));
        assert!(matches!(
            s.with_change("nope", &ParameterValue::Double(1.0)),
            Err(ParamError::Unknown(_))
        ));
    }

    #[test]
    fn values_are_typed_as_rcl_types_them() {
        let dir = tempfile::tempdir().unwrap();
        let f = write(
            dir.path(),
            "obstacle_forecaster:\n  ros__parameters:\n    obstacle_topics: ['/uav/pose']\n    publish_markers: no\n    publish_diagnostics: on\n    path_frame_override: ~\n",
        );
        let load = |args: &[&str]| {
            let mut all = vec!["--ros-args"];
            all.extend_from_slice(args);
            let args = RosArgs::parse(&all).unwrap();
            Settings::load(
                std::slice::from_ref(&f),
                &args,
                "/obstacle_forecaster",
                "obstacle_forecaster",
            )
        };
        let s = load(&[]).unwrap();
        assert!(!s.node.publish_markers);
        assert!(s.node.publish_diagnostics);
        // `~` is the string "~" for rcl, not a null.
        assert_eq!(s.node.path_frame_override, "~");
        let s = load(&[
            "-p",
            "publish_markers:=yes",
            "-p",
            "publish_diagnostics:=False",
        ])
        .unwrap();
        assert!(s.node.publish_markers);
        assert!(!s.node.publish_diagnostics);
        assert!(
            load(&["-p", "publish_markers:=True"])
                .unwrap()
                .node
                .publish_markers
        );
        // Quoted, or `~` where a bool is declared: a type error naming the key.
        for bad in ["publish_markers:='yes'", "publish_markers:=~"] {
            let e = load(&["-p", bad]).unwrap_err().to_string();
            assert!(
                e.contains("`publish_markers`") && e.contains("string"),
                "{e}"
            );
        }
    }

    #[test]
    fn unknown_or_mistyped_keys_stop_the_start() {
        let dir = tempfile::tempdir().unwrap();
        let f = write(
            dir.path(),
            "obstacle_forecaster:\n  ros__parameters:\n    horizn: 2.0\n",
        );
        let e = Settings::load(
            &[f],
            &RosArgs::default(),
            "/obstacle_forecaster",
            "obstacle_forecaster",
        )
        .unwrap_err();
        assert!(e.to_string().contains("`horizn`"), "{e}");
        let args = RosArgs::parse(&[
            "--ros-args",
            "-p",
            "obstacle_topics:=['/a/pose']",
            "-p",
            "ensemble_members:=many",
        ])
        .unwrap();
        let e =
            Settings::load(&[], &args, "/obstacle_forecaster", "obstacle_forecaster").unwrap_err();
        assert!(e.to_string().contains("`ensemble_members`"), "{e}");
        // A -p for another node is ignored.
        let args = RosArgs::parse(&[
            "--ros-args",
            "-p",
            "obstacle_topics:=['/a/pose']",
            "-p",
            "other:horizon:=x",
        ])
        .unwrap();
        assert!(Settings::load(&[], &args, "/obstacle_forecaster", "obstacle_forecaster").is_ok());
    }
}

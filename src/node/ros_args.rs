//! The ROS 2 command-line arguments the node understands, parsed as `rcl` parses them:
//! `--ros-args -p NAME:=VALUE -r FROM:=TO --params-file FILE [--]`.
//!
//! Values of `-p` are YAML, as in ROS 2: `-p horizon:=2.5` is a double, `-p horizon:=2` an
//! integer, `-p obstacle_topics:="['/a/pose', '/b/pose']"` a string array. `-p` and `-r` may be
//! prefixed with a node name (`-p obstacle_forecaster:horizon:=2.0`); such rules apply only when
//! that name is the node's name. `-r __ns:=/NS` and `-r __node:=NAME` rename the node.

use crate::lines::{clip, MAX_ECHO_BYTES};
use crate::yaml::{Value, YamlError};
use std::path::PathBuf;
use thiserror::Error;

/// A problem in the `--ros-args` part of the command line.
#[derive(Debug, Error)]
pub enum RosArgsError {
    /// A flag that needs a value was last on the line.
    #[error("`{0}` needs a value after it")]
    MissingValue(String),
    /// `-p`/`-r` without `:=`.
    #[error("`{flag} {arg}`: expected NAME:=VALUE")]
    NoAssignment { flag: String, arg: String },
    /// A `-p` value that is not valid YAML.
    #[error("`-p {name}:=…`: the value is not valid YAML: {source}")]
    BadYaml {
        /// Parameter name.
        name: String,
        /// Why the value was refused.
        source: YamlError,
    },
    /// A flag this node does not implement.
    #[error("`{0}` is not supported by obstacle_forecaster (see launch_notes.md)")]
    Unsupported(String),
    /// An argument outside `--ros-args` that the node does not know.
    #[error("unexpected argument `{0}` (ROS arguments must follow --ros-args)")]
    Unexpected(String),
}

/// One `-p` assignment.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamAssignment {
    /// Node name the rule is limited to (`None` applies to every node).
    pub node: Option<String>,
    /// Parameter name (dots for nesting, as in ROS 2).
    pub name: String,
    /// The value, parsed as YAML.
    pub value: Value,
}

/// One `-r` remapping rule.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RemapRule {
    /// Node name the rule is limited to (`None` applies to every node).
    pub node: Option<String>,
    /// Name matched (a topic name, or `__ns` / `__node`).
    pub from: String,
    /// Replacement.
    pub to: String,
}

/// Everything parsed from the command line's ROS part.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RosArgs {
    /// `-p` assignments, in command-line order (later ones win).
    pub params: Vec<ParamAssignment>,
    /// `-r` rules in command-line order (the first matching rule wins, as in rcl).
    pub remaps: Vec<RemapRule>,
    /// `--params-file` files in command-line order.
    pub params_files: Vec<PathBuf>,
    /// `--log-level` value, if given (applied to our tracing filter).
    pub log_level: Option<String>,
    /// `--disable-rosout-logs` given (and not undone by a later `--enable-rosout-logs`).
    pub disable_rosout_logs: bool,
}

impl RosArgs {
    /// Parses `args` (the words after the subcommand). Words before the first `--ros-args`
    /// are rejected; `--` ends a ROS section; several `--ros-args` sections may follow.
    pub fn parse<S: AsRef<str>>(args: &[S]) -> Result<Self, RosArgsError> {
        let mut out = RosArgs::default();
        let mut in_ros = false;
        let mut i = 0;
        let next = |i: &mut usize, flag: &str| -> Result<String, RosArgsError> {
            *i += 1;
            args.get(*i)
                .map(|s| s.as_ref().to_string())
                .ok_or_else(|| RosArgsError::MissingValue(clip(flag, MAX_ECHO_BYTES)))
        };
        while i < args.len() {
            let a = args[i].as_ref();
            if a == "--ros-args" {
                in_ros = true;
            } else if a == "--" {
                in_ros = false;
            } else if !in_ros {
                return Err(RosArgsError::Unexpected(clip(a, MAX_ECHO_BYTES)));
            } else {
                match a {
                    "-p" | "--param" => {
                        let v = next(&mut i, a)?;
                        out.params.push(parse_param(a, &v)?);
                    }
                    "-r" | "--remap" => {
                        let v = next(&mut i, a)?;
                        let (node, from, to) = split_rule(a, &v)?;
                        out.remaps.push(RemapRule { node, from, to });
                    }
                    "--params-file" => out.params_files.push(PathBuf::from(next(&mut i, a)?)),
                    "--log-level" => {
                        let v = next(&mut i, a)?;
                        // `--log-level NAME:=LEVEL` sets one logger; we keep only the global one.
                        out.log_level = Some(v.rsplit(":=").next().unwrap_or(&v).to_lowercase());
                    }
                    "--enable-rosout-logs" => out.disable_rosout_logs = false,
                    "--disable-rosout-logs" => out.disable_rosout_logs = true,
                    "--enable-stdout-logs"
                    | "--disable-stdout-logs"
                    | "--enable-external-lib-logs"
                    | "--disable-external-lib-logs" => {}
                    "-e" | "--enclave" | "--log-config-file" | "--log-file-name" => {
                        return Err(RosArgsError::Unsupported(clip(a, MAX_ECHO_BYTES)))
                    }
                    other => return Err(RosArgsError::Unsupported(clip(other, MAX_ECHO_BYTES))),
                }
            }
            i += 1;
        }
        Ok(out)
    }
}

/// Splits `[node:]from:=to`.
fn split_rule(flag: &str, arg: &str) -> Result<(Option<String>, String, String), RosArgsError> {
    let Some((lhs, rhs)) = arg.split_once(":=") else {
        return Err(RosArgsError::NoAssignment {
            flag: flag.into(),
            arg: clip(arg, MAX_ECHO_BYTES),
        });
    };
    // A node prefix is `name:` before the rule; `:` cannot occur in ROS names otherwise.
    let (node, from) = match lhs.split_once(':') {
        Some((n, f)) => (Some(n.to_string()), f.to_string()),
        None => (None, lhs.to_string()),
    };
    if from.is_empty() {
        return Err(RosArgsError::NoAssignment {
            flag: flag.into(),
            arg: clip(arg, MAX_ECHO_BYTES),
        });
    }
    Ok((node, from, rhs.to_string()))
}

fn parse_param(flag: &str, arg: &str) -> Result<ParamAssignment, RosArgsError> {
    let (node, name, raw) = split_rule(flag, arg)?;
    let value = parse_yaml_value(&raw).map_err(|source| RosArgsError::BadYaml {
        name: clip(&name, MAX_ECHO_BYTES),
        source,
    })?;
    Ok(ParamAssignment { node, name, value })
}

/// Parses one command-line value as YAML with rcl's typing (see [`crate::yaml`]; an empty
/// value is an empty string).
pub fn parse_yaml_value(raw: &str) -> Result<Value, YamlError> {
    if raw.trim().is_empty() {
        return Ok(Value::String(String::new()));
    }
    crate::yaml::parse(raw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_params_remaps_and_files() {
        let a = RosArgs::parse(&[
            "--ros-args",
            "-p",
            "obstacle_topics:=['/a/pose', '/b/pose']",
            "-p",
            "horizon:=2.5",
            "--param",
            "obstacle_forecaster:publish_markers:=false",
            "-r",
            "__ns:=/robot",
            "-r",
            "/a/pose:=/mocap/a",
            "--params-file",
            "x.yaml",
            "--",
        ])
        .unwrap();
        assert_eq!(a.params.len(), 3);
        assert_eq!(
            a.params[0].value,
            Value::Seq(vec![
                Value::String("/a/pose".into()),
                Value::String("/b/pose".into())
            ])
        );
        assert_eq!(a.params[1].value, Value::Float(2.5));
        assert_eq!(a.params[2].node.as_deref(), Some("obstacle_forecaster"));
        assert_eq!(a.params[2].value, Value::Bool(false));
        assert_eq!(
            a.remaps[0],
            RemapRule {
                node: None,
                from: "__ns".into(),
                to: "/robot".into()
            }
        );
        assert_eq!(a.remaps[1].to, "/mocap/a");
        assert_eq!(a.params_files, vec![PathBuf::from("x.yaml")]);
    }

    #[test]
    fn rejects_malformed() {
        assert!(matches!(
            RosArgs::parse(&["--ros-args", "-p"]),
            Err(RosArgsError::MissingValue(f)) if f == "-p"
        ));
        assert!(matches!(
            RosArgs::parse(&["--ros-args", "-p", "horizon=2"]),
            Err(RosArgsError::NoAssignment { .. })
        ));
        assert!(matches!(
            RosArgs::parse(&["--ros-args", "-p", "x:=[1, 2"]),
            Err(RosArgsError::BadYaml { .. })
        ));
        assert!(matches!(
            RosArgs::parse(&["-p", "x:=1"]),
            Err(RosArgsError::Unexpected(a)) if a == "-p"
        ));
        assert!(matches!(
            RosArgs::parse(&["--ros-args", "--enclave", "/e"]),
            Err(RosArgsError::Unsupported(_))
        ));
    }
}

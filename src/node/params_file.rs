//! ROS 2 parameter YAML files (`--params-file`), read as `rcl_yaml_param_parser` reads them.
//!
//! ```yaml
//! obstacle_forecaster:          # or /ns/obstacle_forecaster, /**, /**/obstacle_forecaster
//!   ros__parameters:
//!     horizon: 2.0
//!     ensemble_members: 20      # engine keys are flat, like the node's
//! ```
//!
//! Nested maps become dotted names (`a: {b: 1}` is `a.b`), as in rcl; the node declares no dotted
//! name, so a nested `engine:` map is refused as unknown (`eval --config` accepts one).
//!
//! A node key without a leading `/` is taken from the root namespace (rcl prepends `/`).
//! Nested namespace keys (`robot: { obstacle_forecaster: { ros__parameters: … } }`) are joined
//! with `/`. `*` matches one name token, `**` any number. Every matching section applies, in
//! file order.

use crate::lines::{clip, MAX_ECHO_BYTES};
use crate::yaml::{self, Value, YamlError};
use std::path::Path;
use thiserror::Error;

/// Largest parameter file read, bytes (checked before parsing; ROS 2 parameter files are
/// kilobytes).
pub const MAX_PARAMS_FILE_BYTES: u64 = 1 << 20;

/// A problem with a parameter file.
#[derive(Debug, Error)]
pub enum ParamsFileError {
    /// The file cannot be read, is too large or too deeply nested, or is not YAML.
    #[error("parameter file {path}: {source}")]
    Yaml {
        /// The file.
        path: String,
        /// What is wrong with it.
        source: YamlError,
    },
    /// The YAML does not have the ROS 2 layout.
    #[error("parameter file {path}: {what}")]
    Layout {
        /// The file.
        path: String,
        /// What is wrong with it.
        what: String,
    },
}

/// The parameters a file gives the node `fq_name` (e.g. `/obstacle_forecaster`), as
/// (dotted name, value) pairs in file order. Files over [`MAX_PARAMS_FILE_BYTES`] or nested
/// deeper than [`yaml::MAX_DEPTH`] are refused before they are parsed further.
pub fn load(path: &Path, fq_name: &str) -> Result<Vec<(String, Value)>, ParamsFileError> {
    let p = path.display().to_string();
    let doc =
        yaml::read_file(path, MAX_PARAMS_FILE_BYTES).map_err(|source| ParamsFileError::Yaml {
            path: p.clone(),
            source,
        })?;
    sections_for(doc, fq_name).map_err(|what| ParamsFileError::Layout { path: p, what })
}

/// Like [`load`], from the file's text.
pub fn parse(text: &str, fq_name: &str) -> Result<Vec<(String, Value)>, ParamsFileError> {
    let doc = yaml::parse(text).map_err(|source| ParamsFileError::Yaml {
        path: String::new(),
        source,
    })?;
    sections_for(doc, fq_name).map_err(|what| ParamsFileError::Layout {
        path: String::new(),
        what,
    })
}

/// The flattened parameters of every section of `doc` that matches `fq_name`.
fn sections_for(doc: Value, fq_name: &str) -> Result<Vec<(String, Value)>, String> {
    let mut out = Vec::new();
    match doc {
        Value::Null => Ok(out),
        Value::Map(m) => {
            let mut sections = Vec::new();
            collect_sections(&m, String::new(), &mut sections)?;
            for (pattern, params) in sections {
                if matches_node(&pattern, fq_name) {
                    flatten(&params, String::new(), &mut out);
                }
            }
            Ok(out)
        }
        _ => Err("the top level must be a map of node names".into()),
    }
}

/// Finds every `ros__parameters` map and the node path leading to it.
fn collect_sections(
    m: &[(String, Value)],
    prefix: String,
    out: &mut Vec<(String, Value)>,
) -> Result<(), String> {
    for (k, v) in m {
        if k == "ros__parameters" {
            if prefix.is_empty() {
                return Err("`ros__parameters` must sit under a node name".into());
            }
            let v = match v {
                Value::Null => Value::Map(Vec::new()),
                Value::Map(_) => v.clone(),
                _ => {
                    return Err(format!(
                        "`{}: ros__parameters` must be a map",
                        clip(&prefix, MAX_ECHO_BYTES)
                    ))
                }
            };
            out.push((prefix.clone(), v));
            continue;
        }
        let path = if prefix.is_empty() {
            if k.starts_with('/') {
                k.clone()
            } else {
                format!("/{k}")
            }
        } else {
            format!("{}/{}", prefix, k.trim_start_matches('/'))
        };
        match v {
            Value::Map(inner) => collect_sections(inner, path, out)?,
            _ => {
                return Err(format!(
                    "`{}` must hold `ros__parameters:` (a map), found a value",
                    clip(&path, MAX_ECHO_BYTES)
                ))
            }
        }
    }
    Ok(())
}

fn flatten(v: &Value, prefix: String, out: &mut Vec<(String, Value)>) {
    match v {
        Value::Map(m) => {
            for (k, v) in m {
                let name = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(v, name, out);
            }
        }
        _ => out.push((prefix, v.clone())),
    }
}

/// True when the node-name pattern (with `*` and `**` tokens) matches the fully qualified
/// node name.
pub fn matches_node(pattern: &str, fq_name: &str) -> bool {
    let p: Vec<&str> = pattern.split('/').filter(|s| !s.is_empty()).collect();
    let n: Vec<&str> = fq_name.split('/').filter(|s| !s.is_empty()).collect();
    glob(&p, &n)
}

fn glob(p: &[&str], n: &[&str]) -> bool {
    match p.first() {
        None => n.is_empty(),
        Some(&"**") => (0..=n.len()).any(|k| glob(&p[1..], &n[k..])),
        Some(&"*") => !n.is_empty() && glob(&p[1..], &n[1..]),
        Some(tok) => n.first() == Some(tok) && glob(&p[1..], &n[1..]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_section_wildcard_and_nesting() {
        let text = r#"
/**:
  ros__parameters:
    use_sim_time: false
    horizon: 1.0
obstacle_forecaster:
  ros__parameters:
    horizon: 2.5
    engine:
      ensemble_members: 10
other_node:
  ros__parameters:
    horizon: 9.0
"#;
        let got = parse(text, "/obstacle_forecaster").unwrap();
        let names: Vec<_> = got.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "use_sim_time",
                "horizon",
                "horizon",
                "engine.ensemble_members"
            ]
        );
        assert_eq!(got[2].1, Value::Float(2.5));
        // In a namespace, the bare key (root namespace) no longer matches; the wildcard does.
        let got = parse(text, "/robot/obstacle_forecaster").unwrap();
        assert_eq!(got.len(), 2);
        let nested = "robot:\n  obstacle_forecaster:\n    ros__parameters:\n      horizon: 3.0\n";
        assert_eq!(
            parse(nested, "/robot/obstacle_forecaster").unwrap()[0].1,
            Value::Float(3.0)
        );
        assert!(matches_node(
            "/**/obstacle_forecaster",
            "/a/b/obstacle_forecaster"
        ));
        assert!(matches_node(
            "/*/obstacle_forecaster",
            "/a/obstacle_forecaster"
        ));
        assert!(!matches_node(
            "/*/obstacle_forecaster",
            "/obstacle_forecaster"
        ));
    }

    #[test]
    fn layout_errors_are_clear() {
        assert!(matches!(
            parse("[1, 2]", "/n"),
            Err(ParamsFileError::Layout { .. })
        ));
        assert!(matches!(
            parse("n: 3", "/n"),
            Err(ParamsFileError::Layout { .. })
        ));
        assert!(matches!(
            parse("n: {ros__parameters: [1]}", "/n"),
            Err(ParamsFileError::Layout { .. })
        ));
        assert!(matches!(
            parse("n: {ros__parameters: {a: 1}", "/n"),
            Err(ParamsFileError::Yaml { .. })
        ));
    }
}

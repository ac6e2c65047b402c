//! The engine's tuning keys ([`EngineConfig`]) as ROS 2 parameters of the same flat names
//! (`window_min_s`, `ensemble_members`, `optimizer`, …), derived from the struct itself so the
//! node never falls behind the engine: numbers become doubles or integers, enums strings,
//! lists double arrays. All of them may be set at run time (they apply at the next refit).

use super::params::{ParamError, Values};
use crate::engine::config::EngineConfig;
use ros2_client::parameters::ParameterValue;
use serde_json::Value as Json;

/// The engine keys and their default values, in struct order.
pub fn engine_defaults() -> Vec<(String, ParameterValue)> {
    let json = serde_json::to_value(EngineConfig::default()).unwrap_or(Json::Null);
    let Json::Object(map) = json else {
        return Vec::new();
    };
    map.into_iter()
        .filter_map(|(k, v)| json_to_param(&v).map(|p| (k, p)))
        .collect()
}

fn json_to_param(v: &Json) -> Option<ParameterValue> {
    Some(match v {
        Json::Bool(b) => ParameterValue::Boolean(*b),
        Json::Number(n) if n.is_f64() => ParameterValue::Double(n.as_f64()?),
        Json::Number(n) => ParameterValue::Integer(n.as_i64()?),
        Json::String(s) => ParameterValue::String(s.clone()),
        Json::Array(a) if a.iter().all(|x| x.is_number()) => {
            ParameterValue::DoubleArray(a.iter().filter_map(|x| x.as_f64()).collect())
        }
        Json::Array(a) if a.iter().all(|x| x.is_string()) => ParameterValue::StringArray(
            a.iter()
                .filter_map(|x| x.as_str().map(str::to_string))
                .collect(),
        ),
        _ => return None,
    })
}

fn param_to_json(v: &ParameterValue) -> Json {
    use ParameterValue as P;
    match v {
        P::Boolean(b) => Json::Bool(*b),
        P::Integer(i) => Json::from(*i),
        P::Double(d) => serde_json::Number::from_f64(*d)
            .map(Json::Number)
            .unwrap_or(Json::Null),
        P::String(s) => Json::String(s.clone()),
        P::DoubleArray(a) => Json::Array(
            a.iter()
                .map(|d| {
                    serde_json::Number::from_f64(*d)
                        .map(Json::Number)
                        .unwrap_or(Json::Null)
                })
                .collect(),
        ),
        P::IntegerArray(a) => Json::Array(a.iter().map(|i| Json::from(*i)).collect()),
        P::StringArray(a) => Json::Array(a.iter().map(|s| Json::String(s.clone())).collect()),
        P::BooleanArray(a) => Json::Array(a.iter().map(|b| Json::Bool(*b)).collect()),
        P::ByteArray(_) | P::NotSet => Json::Null,
    }
}

/// Builds and validates the engine configuration from the parameter values (engine keys
/// missing from `values` keep their defaults). The error names the key.
pub fn engine_config(values: &Values) -> Result<EngineConfig, ParamError> {
    let defaults = engine_defaults();
    let mut obj = serde_json::Map::new();
    for (k, d) in &defaults {
        obj.insert(k.clone(), param_to_json(values.get(k).unwrap_or(d)));
    }
    let cfg: EngineConfig = match serde_json::from_value(Json::Object(obj.clone())) {
        Ok(c) => c,
        Err(_) => {
            // Find the key: apply the values one at a time onto the defaults.
            let base = serde_json::to_value(EngineConfig::default()).unwrap_or(Json::Null);
            for (k, v) in &obj {
                let mut one = base.clone();
                one[k] = v.clone();
                if let Err(e) = serde_json::from_value::<EngineConfig>(one) {
                    return Err(ParamError::Invalid {
                        key: k.clone(),
                        why: e.to_string(),
                    });
                }
            }
            return Err(ParamError::Invalid {
                key: "engine".into(),
                why: "inconsistent engine keys".into(),
            });
        }
    };
    cfg.validate().map_err(|e| {
        let crate::engine::config::ConfigError::Invalid { key, value, why } = e;
        ParamError::Invalid {
            key: key.to_string(),
            why: format!("{why} (got {value})"),
        }
    })?;
    Ok(cfg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_and_errors_name_the_key() {
        let d = engine_defaults();
        assert!(d
            .iter()
            .any(|(k, v)| k == "window_min_s" && matches!(v, ParameterValue::Double(_))));
        assert!(d
            .iter()
            .any(|(k, v)| k == "ensemble_members" && matches!(v, ParameterValue::Integer(_))));
        assert!(d
            .iter()
            .any(|(k, v)| k == "optimizer" && matches!(v, ParameterValue::String(_))));
        let values: Values = d.into_iter().collect();
        assert_eq!(engine_config(&values).unwrap(), EngineConfig::default());
        let mut bad = values.clone();
        bad.insert("optimizer".into(), ParameterValue::String("magic".into()));
        assert!(engine_config(&bad)
            .unwrap_err()
            .to_string()
            .contains("`optimizer`"));
        let mut bad = values.clone();
        bad.insert("window_max_s".into(), ParameterValue::Double(0.1));
        assert!(engine_config(&bad)
            .unwrap_err()
            .to_string()
            .contains("`window_max_s`"));
        let mut ok = values;
        ok.insert("ensemble_members".into(), ParameterValue::Integer(5));
        assert_eq!(engine_config(&ok).unwrap().ensemble_members, 5);
    }
}

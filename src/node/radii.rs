//! The obstacles' body radii (`ObstacleForecast.radius`): `obstacle_radius`, the radius of every
//! obstacle, and `obstacle_radii`, per-id exceptions written `id=radius` (ROS 2 parameters cannot
//! be maps), e.g. `obstacle_radii: ['uav1=0.3', 'people/ped_4=0.25']`.
//!
//! Radii are metres in `[0, MAX_RADIUS_M]`; an id is written as in `obstacle_ids` (leading and
//! trailing `/` ignored) and may name an obstacle that appears only later. An entry without `=`,
//! with an empty id, a radius that is not a number in range, or an id given twice is refused,
//! naming the key and the entry.

use super::params::ParamError;
use std::collections::BTreeMap;

/// Largest radius accepted, m.
pub const MAX_RADIUS_M: f64 = 1000.0;

/// The radius of each obstacle, m.
#[derive(Clone, Debug, PartialEq)]
pub struct Radii {
    /// Radius of an obstacle without an entry, m.
    pub default_m: f64,
    /// Radius by obstacle id, m.
    pub by_id: BTreeMap<String, f64>,
}

impl Default for Radii {
    fn default() -> Self {
        Self {
            default_m: 0.5,
            by_id: BTreeMap::new(),
        }
    }
}

impl Radii {
    /// The radius of obstacle `id`, m.
    pub fn of(&self, id: &str) -> f64 {
        self.by_id.get(id).copied().unwrap_or(self.default_m)
    }

    /// Validates `default_m` (from `default_key`) and the `id=radius` `entries` (from
    /// `entries_key`); errors name the key.
    pub fn parse(
        default_key: &str,
        default_m: f64,
        entries_key: &str,
        entries: &[String],
    ) -> Result<Self, ParamError> {
        let bad = |key: &str, why: String| ParamError::Invalid {
            key: key.into(),
            why,
        };
        let in_range = |r: f64| r.is_finite() && (0.0..=MAX_RADIUS_M).contains(&r);
        if !in_range(default_m) {
            return Err(bad(
                default_key,
                format!("must be in [0, {MAX_RADIUS_M}] m, got {default_m}"),
            ));
        }
        let mut by_id = BTreeMap::new();
        for e in entries {
            let shown = crate::pipeline::clip(e, crate::pipeline::MAX_ECHO_BYTES);
            let Some((id, r)) = e.split_once('=') else {
                return Err(bad(
                    entries_key,
                    format!("entry `{shown}` is not `id=radius` (e.g. `uav1=0.3`)"),
                ));
            };
            let id = id.trim().trim_matches('/');
            if id.is_empty() {
                return Err(bad(entries_key, format!("entry `{shown}` has no id")));
            }
            let r: f64 = r.trim().parse().map_err(|_| {
                bad(
                    entries_key,
                    format!("entry `{shown}`: the radius is not a number"),
                )
            })?;
            if !in_range(r) {
                return Err(bad(
                    entries_key,
                    format!("entry `{shown}`: the radius must be in [0, {MAX_RADIUS_M}] m"),
                ));
            }
            if by_id.insert(id.to_string(), r).is_some() {
                return Err(bad(
                    entries_key,
                    format!(
                        "obstacle id `{}` is given twice",
                        crate::pipeline::clip(id, crate::pipeline::MAX_ECHO_BYTES)
                    ),
                ));
            }
        }
        Ok(Self { default_m, by_id })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(default_m: f64, entries: &[&str]) -> Result<Radii, ParamError> {
        let e: Vec<String> = entries.iter().map(|s| s.to_string()).collect();
        Radii::parse("obstacle_radius", default_m, "obstacle_radii", &e)
    }

    #[test]
    fn entries_override_the_default_by_id() {
        let r = parse(0.5, &["uav1=0.3", " /people/ped_4/ = 0.25 ", "big=2"]).unwrap();
        assert_eq!(r.of("uav1"), 0.3);
        assert_eq!(r.of("people/ped_4"), 0.25);
        assert_eq!(r.of("big"), 2.0);
        assert_eq!(r.of("other"), 0.5);
        assert_eq!(parse(0.0, &[]).unwrap().of("x"), 0.0);
        assert_eq!(Radii::default().of("x"), 0.5);
    }

    #[test]
    fn bad_entries_are_refused_naming_the_key_and_entry() {
        let err = |d: f64, e: &[&str]| parse(d, e).unwrap_err().to_string();
        for (d, e, key, text) in [
            (
                0.5,
                &["uav1"][..],
                "obstacle_radii",
                "`uav1` is not `id=radius`",
            ),
            (0.5, &["=0.3"], "obstacle_radii", "has no id"),
            (0.5, &["a=wide"], "obstacle_radii", "not a number"),
            (0.5, &["a=-1"], "obstacle_radii", "must be in"),
            (0.5, &["a=NaN"], "obstacle_radii", "must be in"),
            (0.5, &["a=1e9"], "obstacle_radii", "must be in"),
            (0.5, &["a=1", "/a=2"], "obstacle_radii", "given twice"),
            (-0.1, &[], "obstacle_radius", "must be in"),
            (f64::INFINITY, &[], "obstacle_radius", "must be in"),
        ] {
            let m = err(d, e);
            assert!(m.contains(&format!("`{key}`")) && m.contains(text), "{m}");
        }
        let long = format!("{}=1", "x".repeat(300));
        let m = err(0.5, &[long.as_str(), long.as_str()]);
        assert!(m.len() < 200, "{m}");
    }
}

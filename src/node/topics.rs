//! Obstacles found in the ROS graph: which discovered topics `obstacle_topic_pattern` selects,
//! and the set of tracked topics as publishers come and go.
//!
//! **Pattern syntax.** A topic name (absolute `/…`, relative to the node's namespace, or `~/…`
//! in its private namespace) whose segments may contain `*`: within a segment, `*` matches any
//! run of characters (`/uav*/pose` matches `/uav/pose` and `/uav12/pose`); a segment `*` is any
//! one segment (`/*/pose` matches `/uav1/pose`, not `/robot/uav1/pose`); a whole segment `**`
//! is any number of segments, none included (`/**/pose` matches `/pose`, `/a/pose` and
//! `/a/b/pose`). There is no other wildcard; `**` inside a longer segment is refused.
//!
//! **What is tracked.** A topic is a candidate when it matches the pattern and at least one
//! writer of another participant publishes it with a type the node reads (PoseStamped,
//! PoseWithCovarianceStamped, Odometry, PointStamped). The node's own outputs are never
//! candidates: none has one of these types, and only other participants' writers count. The
//! obstacle id is the topic relative to the node's namespace without a trailing `/pose` (as
//! for `obstacle_topics`: `/uav1/pose` → `uav1`); a topic of the fixed list, an id already
//! tracked, and an id another shard owns ([`super::shard`]) are skipped. At most
//! [`MAX_OBSTACLES`] obstacles are tracked, fixed list included; further topics are counted
//! (`over_limit`) and taken when a place frees up.
//!
//! **Gone.** A tracked topic that no scan has found a writer of for `obstacle_forget_after`
//! (counted from the first scan that found none) is forgotten ([`Change::Forget`]): the node publishes its `stale`
//! forecast (unless it already did), unsubscribes and drops the obstacle's pipeline. A topic
//! whose publisher stays but falls silent only goes `stale` (as for the fixed list), so that it
//! resumes when samples come back. A forgotten topic that reappears is tracked afresh.

use super::names;
use super::params::{
    default_id, InputType, NodeParams, ObstacleSpec, MAX_NAME_BYTES, MAX_OBSTACLES,
};
use super::shard::Shard;
use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};
use thiserror::Error;
use tracing::{info, warn};

/// A pattern that is not a valid topic pattern.
#[derive(Debug, Error, PartialEq, Eq)]
#[error("`{pattern}` is not a valid topic pattern: {why}")]
pub struct PatternError {
    /// The pattern as given.
    pub pattern: String,
    /// What is wrong.
    pub why: &'static str,
}

/// One segment of a pattern.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Seg {
    /// `**`: any number of segments.
    Any,
    /// A segment in which `*` matches any run of characters.
    Glob(String),
}

/// A parsed, resolved `obstacle_topic_pattern`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TopicPattern {
    text: String,
    segs: Vec<Seg>,
}

impl TopicPattern {
    /// Resolves `pattern` as a topic name of the node `fq_node` (`/ns/name`) in namespace `ns`
    /// (`/` or `/a/b`), then parses it (see the module docs for the syntax).
    pub fn parse(pattern: &str, ns: &str, fq_node: &str) -> Result<Self, PatternError> {
        let bad = |why| PatternError {
            pattern: pattern.into(),
            why,
        };
        let join = |base: &str, rest: &str| {
            if base == "/" {
                format!("/{rest}")
            } else {
                format!("{base}/{rest}")
            }
        };
        let text = if pattern == "~" {
            fq_node.to_string()
        } else if let Some(rest) = pattern.strip_prefix("~/") {
            join(fq_node, rest)
        } else if pattern.starts_with('/') {
            pattern.to_string()
        } else {
            join(ns, pattern)
        };
        if text.len() > MAX_NAME_BYTES {
            return Err(bad("longer than 255 bytes"));
        }
        let body = &text[1..];
        if body.is_empty() || body.ends_with('/') || body.contains("//") {
            return Err(bad("empty segment (trailing or doubled `/`)"));
        }
        let mut segs = Vec::new();
        for s in body.split('/') {
            if !s
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '*')
            {
                return Err(bad("segments are letters, digits, `_` and `*`"));
            }
            if s == "**" {
                if segs.last() != Some(&Seg::Any) {
                    segs.push(Seg::Any);
                }
            } else if s.contains("**") {
                return Err(bad("`**` must be a whole segment"));
            } else {
                segs.push(Seg::Glob(s.to_string()));
            }
        }
        Ok(Self { text, segs })
    }

    /// The resolved pattern, e.g. `/*/pose`.
    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// Whether the absolute topic name `topic` matches.
    pub fn matches(&self, topic: &str) -> bool {
        let Some(body) = topic.strip_prefix('/') else {
            return false;
        };
        let parts: Vec<&str> = body.split('/').collect();
        // ok[j]: the pattern's first i segments match the topic's first j segments.
        let mut ok = vec![false; parts.len() + 1];
        ok[0] = true;
        for seg in &self.segs {
            let mut next = vec![false; parts.len() + 1];
            match seg {
                Seg::Any => {
                    let mut reach = false;
                    for j in 0..=parts.len() {
                        reach |= ok[j];
                        next[j] = reach;
                    }
                }
                Seg::Glob(g) => {
                    for j in 0..parts.len() {
                        next[j + 1] = ok[j] && glob(g, parts[j]);
                    }
                }
            }
            ok = next;
        }
        ok[parts.len()]
    }
}

/// `*`-glob of one segment (greedy with backtracking to the last `*`: O(len²) at worst).
fn glob(pattern: &str, s: &str) -> bool {
    let (p, s) = (pattern.as_bytes(), s.as_bytes());
    let (mut i, mut j) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while j < s.len() {
        if i < p.len() && p[i] == b'*' {
            star = Some((i, j));
            i += 1;
        } else if i < p.len() && p[i] == s[j] {
            i += 1;
            j += 1;
        } else if let Some((si, sj)) = star {
            i = si + 1;
            j = sj + 1;
            star = Some((si, sj + 1));
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == b'*')
}

/// The ROS topic of a DDS topic name: `rt/a/b` → `/a/b`; `None` for other DDS topics.
pub fn ros_topic(dds_name: &str) -> Option<String> {
    dds_name
        .strip_prefix("rt/")
        .filter(|r| !r.is_empty())
        .map(|r| format!("/{r}"))
}

/// The input type of a DDS type name (`geometry_msgs::msg::dds_::PoseStamped_`); `None` for
/// a type the node does not read.
pub fn input_type(dds_type: &str) -> Option<InputType> {
    let mut parts = dds_type.split("::");
    let (pkg, msg, dds, name) = (parts.next()?, parts.next()?, parts.next()?, parts.next()?);
    if msg != "msg" || dds != "dds_" || parts.next().is_some() {
        return None;
    }
    InputType::parse(&format!("{pkg}/msg/{}", name.strip_suffix('_')?))
}

/// The obstacle id of a discovered topic: relative to namespace `ns`, without a trailing
/// `/pose` (`/robot/uav1/pose` in `/robot` → `uav1`; `/uav1/pose` in `/robot` → `uav1`).
pub fn id_for(topic: &str, ns: &str) -> String {
    let rel = match topic.strip_prefix(ns) {
        Some(rest) if ns != "/" && rest.starts_with('/') => rest,
        _ => topic,
    };
    default_id(rel)
}

/// A discovered publication: topic and input type of one remote writer.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Discovered {
    /// Absolute ROS topic name.
    pub topic: String,
    /// Its message type.
    pub input_type: InputType,
}

/// What the node must do after a scan.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Change {
    /// Track a new obstacle (its `topic` is the absolute discovered name: no remapping).
    Add(ObstacleSpec),
    /// Forget the obstacle of this id (publish `stale` if not yet, unsubscribe, free it).
    Forget(String),
}

/// Counts of the last scan, for diagnostics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Candidate topics matching the pattern (any shard, fixed list excluded).
    pub matched: usize,
    /// Of those, topics whose id another shard owns.
    pub other_shard: usize,
    /// Topics not tracked because [`MAX_OBSTACLES`] obstacles are.
    pub over_limit: usize,
    /// Topics skipped for an id conflict or an invalid name.
    pub skipped: usize,
    /// Obstacles tracked from the pattern.
    pub tracked: usize,
    /// Obstacles forgotten since start.
    pub forgotten: u64,
}

struct Entry {
    id: String,
    input_type: InputType,
    /// The first scan that found no writer, since the last one that found one.
    missing_since: Option<Instant>,
}

/// The pattern-matched topic set of one node.
pub struct Tracker {
    pattern: TopicPattern,
    shard: Shard,
    namespace: String,
    fixed_topics: BTreeSet<String>,
    fixed_ids: BTreeSet<String>,
    /// Obstacles of the fixed list this node tracks (they count against the limit).
    fixed_tracked: usize,
    limit: usize,
    entries: BTreeMap<String, Entry>,
    /// Topics already warned about (only those still in the graph are kept).
    warned: BTreeSet<String>,
    counts: Counts,
}

impl Tracker {
    /// A tracker for `pattern` in namespace `ns`; `fixed` lists the fixed list's resolved topics
    /// and ids (all of them, any shard), `fixed_tracked` how many of them this node tracks.
    pub fn new(
        pattern: TopicPattern,
        shard: Shard,
        ns: &str,
        fixed: &[(String, String)],
        fixed_tracked: usize,
    ) -> Self {
        Self {
            pattern,
            shard,
            namespace: ns.to_string(),
            fixed_topics: fixed.iter().map(|(t, _)| t.clone()).collect(),
            fixed_ids: fixed.iter().map(|(_, i)| i.clone()).collect(),
            fixed_tracked,
            limit: MAX_OBSTACLES,
            entries: BTreeMap::new(),
            warned: BTreeSet::new(),
            counts: Counts::default(),
        }
    }

    /// The counts of the last [`Self::update`].
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// Applies a snapshot of the graph's publications taken at `now`; returns what to forget
    /// (first) and to add.
    pub fn update(
        &mut self,
        seen: &[Discovered],
        now: Instant,
        forget_after: Duration,
    ) -> Vec<Change> {
        let mut cand: BTreeMap<&str, Vec<InputType>> = BTreeMap::new();
        for d in seen {
            if self.pattern.matches(&d.topic) && !self.fixed_topics.contains(&d.topic) {
                let types = cand.entry(d.topic.as_str()).or_default();
                if !types.contains(&d.input_type) {
                    types.push(d.input_type);
                }
            }
        }
        self.warned.retain(|t| cand.contains_key(t.as_str()));
        let mut changes = Vec::new();
        let mut gone = Vec::new();
        for (topic, e) in &mut self.entries {
            if cand
                .get(topic.as_str())
                .is_some_and(|t| t.contains(&e.input_type))
            {
                e.missing_since = None;
            } else if now.saturating_duration_since(*e.missing_since.get_or_insert(now))
                >= forget_after
            {
                gone.push(topic.clone());
            }
        }
        for topic in gone {
            let e = self.entries.remove(&topic).expect("listed above");
            info!(
                "`{}`: no publisher on {topic} for {} s: forgotten",
                e.id,
                forget_after.as_secs_f64()
            );
            self.counts.forgotten += 1;
            changes.push(Change::Forget(e.id));
        }
        let (mut other_shard, mut over_limit, mut skipped) = (0, 0, 0);
        for (topic, types) in &cand {
            if self.entries.contains_key(*topic) {
                continue;
            }
            let id = id_for(topic, &self.namespace);
            if !self.shard.owns(&id) {
                other_shard += 1;
                continue;
            }
            let taken = self.fixed_ids.contains(&id) || self.entries.values().any(|e| e.id == id);
            let valid = id.len() <= MAX_NAME_BYTES
                && names::resolve(&format!("/{id}/predicted_path"), "/", "n").is_ok();
            if taken || !valid {
                skipped += 1;
                if self.warned.insert(topic.to_string()) {
                    if taken {
                        warn!("{topic}: obstacle id `{id}` is already tracked; topic ignored");
                    } else {
                        warn!("{topic}: obstacle id `{id}` is not a valid name; topic ignored");
                    }
                }
                continue;
            }
            if self.fixed_tracked + self.entries.len() >= self.limit {
                over_limit += 1;
                if self.warned.insert(topic.to_string()) {
                    warn!(
                        "{topic}: {} obstacles tracked, the most one node serves; topic ignored while they are",
                        self.limit
                    );
                }
                continue;
            }
            let input_type = types[0];
            if types.len() > 1 && self.warned.insert(topic.to_string()) {
                warn!(
                    "{topic}: published with {} types; reading {}",
                    types.len(),
                    input_type.ros_name()
                );
            }
            self.entries.insert(
                topic.to_string(),
                Entry {
                    id: id.clone(),
                    input_type,
                    missing_since: None,
                },
            );
            changes.push(Change::Add(ObstacleSpec {
                topic: topic.to_string(),
                id,
                input_type,
            }));
        }
        self.counts = Counts {
            matched: cand.len(),
            other_shard,
            over_limit,
            skipped,
            tracked: self.entries.len(),
            forgotten: self.counts.forgotten,
        };
        changes
    }
}

/// The obstacles of a node with parameters `node` among the known publications `available`
/// (a bag's topics, for replay): its shard's part of the fixed list, then of the topics the
/// pattern matches (resolved in namespace `/`), as the live node would track them.
pub fn select(node: &NodeParams, available: &[Discovered]) -> Vec<ObstacleSpec> {
    let mut out: Vec<ObstacleSpec> = node.obstacles.clone();
    if let Ok(p) = TopicPattern::parse(&node.topic_pattern, "/", "/obstacle_forecaster") {
        let fixed: Vec<(String, String)> = node
            .obstacles
            .iter()
            .map(|o| (o.topic.clone(), o.id.clone()))
            .collect();
        let mut t = Tracker::new(p, Shard::default(), "/", &fixed, fixed.len());
        for c in t.update(available, Instant::now(), Duration::MAX) {
            if let Change::Add(o) = c {
                out.push(o);
            }
        }
    }
    out.retain(|o| node.shard.owns(&o.id));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pat(p: &str) -> TopicPattern {
        TopicPattern::parse(p, "/", "/obstacle_forecaster").unwrap()
    }

    #[test]
    fn pattern_cases() {
        let cases: &[(&str, &[&str], &[&str])] = &[
            (
                "/*/pose",
                &["/uav1/pose", "/a/pose"],
                &[
                    "/pose",
                    "/a/b/pose",
                    "/uav1/pose2",
                    "/uav1/odom",
                    "uav1/pose",
                ],
            ),
            (
                "/uav*/pose",
                &["/uav/pose", "/uav12/pose"],
                &["/ua/pose", "/xuav/pose"],
            ),
            (
                "/**/pose",
                &["/pose", "/a/pose", "/a/b/c/pose"],
                &["/a/pose/x", "/a/poses"],
            ),
            ("/robot/**", &["/robot/a", "/robot/a/b"], &["/robot2/a"]),
            (
                "/*_tracker/*/pose",
                &["/mocap_tracker/p1/pose"],
                &["/tracker/p1/pose"],
            ),
            ("/a*b*c", &["/abc", "/aXbYc", "/abbc"], &["/acb", "/ab"]),
            ("/**/**/x", &["/x", "/a/x"], &["/a/y"]),
            (
                "/exact/pose",
                &["/exact/pose"],
                &["/exact/pose/x", "/exac/pose"],
            ),
        ];
        for (p, yes, no) in cases {
            let tp = pat(p);
            for t in *yes {
                assert!(tp.matches(t), "{p} should match {t}");
            }
            for t in *no {
                assert!(!tp.matches(t), "{p} should not match {t}");
            }
        }
    }

    #[test]
    fn patterns_resolve_and_bad_ones_are_refused() {
        let tp = TopicPattern::parse("*/pose", "/robot", "/robot/fc").unwrap();
        assert_eq!(tp.as_str(), "/robot/*/pose");
        assert!(tp.matches("/robot/uav/pose") && !tp.matches("/uav/pose"));
        let tp = TopicPattern::parse("~/in/*", "/robot", "/robot/fc").unwrap();
        assert_eq!(tp.as_str(), "/robot/fc/in/*");
        for bad in ["/a//b", "/a/", "/", "/a b/*", "/a**/x", "/a/***", "/é/*"] {
            let e = TopicPattern::parse(bad, "/", "/n").unwrap_err();
            assert_eq!(e.pattern, bad);
        }
        let long = format!("/{}", "a".repeat(300));
        assert!(TopicPattern::parse(&long, "/", "/n").is_err());
    }

    #[test]
    fn dds_names_and_types() {
        assert_eq!(ros_topic("rt/uav1/pose").as_deref(), Some("/uav1/pose"));
        assert_eq!(ros_topic("rq/x/get_parametersRequest"), None);
        assert_eq!(ros_topic("rt/"), None);
        assert_eq!(ros_topic("DCPSParticipant"), None);
        assert_eq!(
            input_type("geometry_msgs::msg::dds_::PoseStamped_"),
            Some(InputType::PoseStamped)
        );
        assert_eq!(
            input_type("nav_msgs::msg::dds_::Odometry_"),
            Some(InputType::Odometry)
        );
        assert_eq!(
            input_type("geometry_msgs::msg::dds_::PoseWithCovarianceStamped_"),
            Some(InputType::PoseWithCovarianceStamped)
        );
        assert_eq!(
            input_type("geometry_msgs::msg::dds_::PointStamped_"),
            Some(InputType::PointStamped)
        );
        for other in [
            "nav_msgs::msg::dds_::Path_",
            "obstacle_forecaster_msgs::msg::dds_::ObstacleForecast_",
            "geometry_msgs::msg::dds_::Pose_",
            "std_msgs::msg::dds_::PoseStamped_",
            "geometry_msgs::msg::PoseStamped",
            "PoseStamped",
        ] {
            assert_eq!(input_type(other), None, "{other}");
        }
        assert_eq!(id_for("/uav1/pose", "/"), "uav1");
        assert_eq!(id_for("/robot/uav1/pose", "/robot"), "uav1");
        assert_eq!(id_for("/robotx/uav1/pose", "/robot"), "robotx/uav1");
        assert_eq!(id_for("/mocap/a", "/"), "mocap/a");
    }

    fn seen(topics: &[&str]) -> Vec<Discovered> {
        topics
            .iter()
            .map(|t| Discovered {
                topic: t.to_string(),
                input_type: InputType::PoseStamped,
            })
            .collect()
    }

    fn ids(ch: &[Change]) -> (Vec<String>, Vec<String>) {
        let mut add = vec![];
        let mut forget = vec![];
        for c in ch {
            match c {
                Change::Add(o) => add.push(o.id.clone()),
                Change::Forget(i) => forget.push(i.clone()),
            }
        }
        (add, forget)
    }

    #[test]
    fn topics_come_and_go_after_the_grace_period() {
        let fixed = [("/fixed/pose".to_string(), "fixed".to_string())];
        let mut t = Tracker::new(pat("/*/pose"), Shard::default(), "/", &fixed, 1);
        let t0 = Instant::now();
        let grace = Duration::from_secs(2);
        let s = |x: u64| t0 + Duration::from_millis(x);
        assert_eq!(t.update(&[], s(0), grace), vec![]);
        let mut snap = seen(&["/a/pose", "/b/pose", "/fixed/pose", "/deep/x/pose"]);
        // Any type the node reads is taken (here Odometry); the fixed list's topic and a
        // topic two segments deep are not candidates.
        snap.push(Discovered {
            topic: "/c/pose".into(),
            input_type: InputType::Odometry,
        });
        let (add, forget) = ids(&t.update(&snap, s(100), grace));
        assert_eq!(add, ["a", "b", "c"]);
        assert!(forget.is_empty());
        assert_eq!(t.counts().tracked, 3);
        assert_eq!(t.counts().matched, 3);
        // Seen again: nothing to do.
        assert_eq!(t.update(&snap, s(200), grace), vec![]);
        // b leaves: kept for the grace period from the first scan that misses it, then
        // forgotten once.
        let snap2: Vec<Discovered> = snap
            .iter()
            .filter(|d| d.topic != "/b/pose")
            .cloned()
            .collect();
        assert_eq!(t.update(&snap2, s(1200), grace), vec![]);
        assert_eq!(t.update(&snap2, s(3199), grace), vec![]);
        let (add, forget) = ids(&t.update(&snap2, s(3200), grace));
        assert!(add.is_empty());
        assert_eq!(forget, ["b"]);
        assert_eq!(t.counts().tracked, 2);
        assert_eq!(t.counts().forgotten, 1);
        assert_eq!(t.update(&snap2, s(5000), grace), vec![]);
        // b is back after it was forgotten: tracked afresh.
        let (add, _) = ids(&t.update(&snap, s(6000), grace));
        assert_eq!(add, ["b"]);
        // A blip shorter than the grace period keeps it, and the grace period restarts.
        assert_eq!(t.update(&snap2, s(6500), grace), vec![]);
        assert_eq!(t.update(&snap, s(7000), grace), vec![]);
        assert_eq!(t.update(&snap2, s(8500), grace), vec![]);
        assert_eq!(t.update(&snap2, s(10_000), grace), vec![]);
        // A type change: the old one's writers left; forgotten, then the new type is taken.
        let c_pose = vec![Discovered {
            topic: "/c/pose".into(),
            input_type: InputType::PoseStamped,
        }];
        let (add, forget) = ids(&t.update(&c_pose, s(10_500), grace));
        assert_eq!((add.len(), forget), (0, vec!["b".to_string()]));
        let (add, forget) = ids(&t.update(&c_pose, s(12_500), grace));
        assert_eq!(forget, ["a", "c"]);
        assert_eq!(add, ["c"]);
    }

    #[test]
    fn replay_selects_as_the_node_does() {
        let mut v: crate::node::params::Values = crate::node::params::node_specs()
            .into_iter()
            .map(|s| (s.name.to_string(), s.default))
            .collect();
        use ros2_client::parameters::ParameterValue as P;
        v.insert(
            "obstacle_topics".into(),
            P::StringArray(vec!["/a/pose".into()]),
        );
        v.insert("obstacle_topic_pattern".into(), P::String("/*/pose".into()));
        let node = NodeParams::from_values(&v).unwrap();
        let bag = seen(&["/a/pose", "/b/pose", "/c/odom", "/d/pose"]);
        let ids =
            |n: &NodeParams| -> Vec<String> { select(n, &bag).into_iter().map(|o| o.id).collect() };
        assert_eq!(ids(&node), ["a", "b", "d"]);
        let mut halves = vec![];
        for index in 0..2 {
            v.insert("shard_count".into(), P::Integer(2));
            v.insert("shard_index".into(), P::Integer(index));
            halves.extend(ids(&NodeParams::from_values(&v).unwrap()));
        }
        halves.sort();
        assert_eq!(halves, ["a", "b", "d"]);
    }

    #[test]
    fn shards_limits_and_conflicts() {
        let grace = Duration::from_secs(1);
        let now = Instant::now();
        let names: Vec<String> = (0..20).map(|i| format!("/s{i:02}/pose")).collect();
        let snap = seen(&names.iter().map(String::as_str).collect::<Vec<_>>());
        let mut all = BTreeSet::new();
        for index in 0..3 {
            let shard = Shard { count: 3, index };
            let mut t = Tracker::new(pat("/*/pose"), shard, "/", &[], 0);
            let (add, _) = ids(&t.update(&snap, now, grace));
            assert!(add.iter().all(|id| shard.owns(id)));
            assert_eq!(t.counts().other_shard + add.len(), 20);
            for id in add {
                assert!(all.insert(id), "tracked twice");
            }
        }
        assert_eq!(all.len(), 20);

        // The limit counts the fixed list; a freed place is taken at the next scan.
        let mut t = Tracker::new(
            pat("/*/pose"),
            Shard::default(),
            "/",
            &[],
            MAX_OBSTACLES - 2,
        );
        let (add, _) = ids(&t.update(&snap, now, grace));
        assert_eq!(add, ["s00", "s01"]);
        assert_eq!(t.counts().over_limit, 18);
        assert_eq!(t.update(&snap[1..], now, grace), vec![]);
        let (add, forget) = ids(&t.update(&snap[1..], now + grace, grace));
        assert_eq!(
            (add, forget),
            (vec!["s02".to_string()], vec!["s00".to_string()])
        );

        // Conflicting ids: `/a/pose` and `/a` both give `a`; a fixed id wins.
        let fixed = [("/fixed_topic".to_string(), "b".to_string())];
        let mut t = Tracker::new(pat("/**"), Shard::default(), "/", &fixed, 1);
        let (add, _) = ids(&t.update(&seen(&["/a", "/a/pose", "/b/pose"]), now, grace));
        assert_eq!(add, ["a"]);
        assert_eq!(t.counts().skipped, 2);
    }
}

//! The built-in simulator: quadrotor missions, projectiles, frisbees and a walking pedestrian, seen through a noisy,
//! jittery, lossy position sensor. Pure Rust and deterministic: the same options and seed give
//! bit-identical output (no wall clock, no global state; randomness from seeded ChaCha8).
//!
//! Conventions:
//! - Frame: `map` is **ENU, z up** (x east, y north), metres; gravity is −z; the ground is z = 0.
//!   (The seed's Gazebo logs are NED-like with z negative up; ours are not.)
//! - Time: simulation time starts at 0; stamps are `t0_s + t` (default `t0_s` = 1000 s, a
//!   realistic nonzero ROS time) in integer nanoseconds; [`Sample::t`] is that stamp in seconds.
//! - Integration: fixed-step RK4 at `internal_rate_hz` (default 1 kHz); the sensor samples the
//!   truth between steps by cubic Hermite interpolation.
//! - Orientation: quaternions `[x, y, z, w]` (ROS order), body→`map`.
//!
//! Entry point: [`scenario`] (`simulate --list` shows [`SCENARIOS`]).

use crate::engine::Sample;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

pub mod body;
pub mod frisbee;
pub mod geometric;
pub mod mission;
pub mod pedestrian;
pub mod plot;
pub mod projectile;
pub mod quadrotor;
pub mod rk4;
pub mod scenarios;
pub mod sensor;
pub mod uav;
pub mod wind;

pub use scenarios::{ScenarioInfo, SCENARIOS};
pub use sensor::{SensorConfig, SensorStats};
pub use wind::WindConfig;

/// Why a simulation could not run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    /// No scenario of that name.
    #[error("unknown scenario `{0}` (see `simulate --list`)")]
    UnknownScenario(String),
    /// An option is out of range or not finite.
    #[error("invalid option `{name}`: {reason}")]
    InvalidOption {
        /// Which option.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A mission segment is malformed.
    #[error("invalid mission: {0}")]
    InvalidMission(String),
    /// The state became non-finite (a bug or absurd parameters).
    #[error("the simulation diverged at t = {t_s} s")]
    Diverged {
        /// Simulation time, s.
        t_s: f64,
    },
}

/// How to run a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// Length of the run, s (`None`: the scenario's default). Thrown bodies end earlier on the
    /// ground. Must be in (0, 3600].
    pub duration_s: Option<f64>,
    /// The sensor (rate, jitter, noise, dropouts, outliers).
    pub sensor: SensorConfig,
    /// Seed of every random draw (mixed with the scenario name; streams: 1 sampling instants,
    /// 2 measurement errors, 3 wind).
    pub seed: u64,
    /// `frame_id` of the poses (the simulator itself always works in ENU).
    pub frame_id: String,
    /// Stamp of simulation time 0, s (≥ 0).
    pub t0_s: f64,
    /// Integration rate, Hz (≥ 100).
    pub internal_rate_hz: f64,
    /// Wind for UAV scenarios (`None`: the scenario's default, calm except `uav_hover_wind`).
    pub wind: Option<WindConfig>,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            duration_s: None,
            sensor: SensorConfig::default(),
            seed: 0,
            frame_id: "map".into(),
            t0_s: 1000.0,
            internal_rate_hz: 1000.0,
            wind: None,
        }
    }
}

/// One pose: stamp, position and orientation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Stamp, ns (ROS time).
    pub stamp_ns: i64,
    /// Position, m, in the run's frame.
    pub p: [f64; 3],
    /// Orientation `[x, y, z, w]`, body→frame.
    pub q: [f64; 4],
}

impl Pose {
    /// As an engine sample (t in s).
    pub fn sample(&self) -> Sample {
        Sample::new(self.stamp_ns as f64 * 1e-9, self.p)
    }
}

/// What one obstacle did and what the sensor saw of it.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Obstacle id used in topic names (`uav`, `projectile`, `frisbee`).
    pub id: String,
    /// Noise-free poses at every sampling instant (`/<id>/pose_truth`).
    pub truth_poses: Vec<Pose>,
    /// What the sensor delivered (`/<id>/pose`): a subset of the instants, with noise/outliers.
    pub measured_poses: Vec<Pose>,
    /// `truth_poses` as engine samples.
    pub truth: Vec<Sample>,
    /// `measured_poses` as engine samples.
    pub measured: Vec<Sample>,
    /// Ticks, dropouts and outliers.
    pub stats: SensorStats,
}

impl Track {
    fn new(
        id: &str,
        truth_poses: Vec<Pose>,
        measured_poses: Vec<Pose>,
        stats: SensorStats,
    ) -> Self {
        Self {
            id: id.into(),
            truth: truth_poses.iter().map(Pose::sample).collect(),
            measured: measured_poses.iter().map(Pose::sample).collect(),
            truth_poses,
            measured_poses,
            stats,
        }
    }
}

/// The result of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimRun {
    /// Scenario name.
    pub scenario: String,
    /// `frame_id` of every pose.
    pub frame_id: String,
    /// Stamp of simulation time 0, ns.
    pub t0_ns: i64,
    /// Simulated time actually covered, s (≤ the requested duration).
    pub duration_s: f64,
    /// One track per obstacle.
    pub tracks: Vec<Track>,
}

impl SimRun {
    /// The track of obstacle `id`.
    pub fn track(&self, id: &str) -> Option<&Track> {
        self.tracks.iter().find(|t| t.id == id)
    }
}

/// Names of all scenarios.
pub fn scenario_names() -> Vec<&'static str> {
    SCENARIOS.iter().map(|s| s.name).collect()
}

/// FNV-1a hash of a scenario name: mixed into the seed so that two scenarios run with the same
/// seed do not share their noise, dropouts and outliers sample for sample.
fn name_key(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Independent random stream `n` of `seed` for scenario `name`.
fn stream(seed: u64, name: &str, n: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed ^ name_key(name));
    r.set_stream(n);
    r
}

/// Runs scenario `name` with `opts`.
pub fn scenario(name: &str, opts: &SimOptions) -> Result<SimRun, SimError> {
    let info = scenarios::info(name)?;
    opts.sensor.validate()?;
    let duration = opts.duration_s.unwrap_or(info.default_duration_s);
    if !(duration.is_finite() && duration > 0.0 && duration <= 3600.0) {
        return Err(SimError::InvalidOption {
            name: "duration_s",
            reason: format!("must be in (0, 3600] s, got {duration}"),
        });
    }
    if !(opts.t0_s.is_finite() && opts.t0_s >= 0.0 && opts.t0_s <= 1e9) {
        return Err(SimError::InvalidOption {
            name: "t0_s",
            reason: format!("must be in [0, 1e9] s, got {}", opts.t0_s),
        });
    }
    if !(opts.internal_rate_hz.is_finite() && (100.0..=1e6).contains(&opts.internal_rate_hz)) {
        return Err(SimError::InvalidOption {
            name: "internal_rate_hz",
            reason: format!("must be in [100, 1e6] Hz, got {}", opts.internal_rate_hz),
        });
    }
    if opts.frame_id.is_empty() {
        return Err(SimError::InvalidOption {
            name: "frame_id",
            reason: "must not be empty".into(),
        });
    }
    let (mut r_ticks, mut r_meas, mut r_wind) = (
        stream(opts.seed, name, 1),
        stream(opts.seed, name, 2),
        stream(opts.seed, name, 3),
    );
    let mut body = scenarios::build(info, opts.wind.as_ref(), duration, &mut r_wind)?;
    let ticks = opts.sensor.tick_times_ns(duration, &mut r_ticks);
    let t0_ns = (opts.t0_s * 1e9).round() as i64;
    let (truth, t_end) = body::run(
        body.as_mut(),
        duration,
        1.0 / opts.internal_rate_hz,
        &ticks,
        t0_ns,
    )?;
    let (measured, stats) = opts.sensor.measure(&truth, &mut r_meas);
    Ok(SimRun {
        scenario: name.into(),
        frame_id: opts.frame_id.clone(),
        t0_ns,
        duration_s: t_end,
        tracks: vec![Track::new(info.kind.id(), truth, measured, stats)],
    })
}

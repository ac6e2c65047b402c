//! The named scenarios of `simulate --scenario NAME`: which body, which mission or throw, how long.

use super::body::Body;
use super::frisbee::{DiscParams, Frisbee};
use super::geometric::GeometricGains;
use super::mission::{Mission, Segment};
use super::pedestrian::{Pedestrian, Route};
use super::projectile::{Projectile, ProjectileParams};
use super::quadrotor::QuadParams;
use super::uav::Uav;
use super::wind::{Wind, WindConfig};
use super::SimError;

/// What kind of body a scenario simulates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A quadrotor flying a mission.
    Uav,
    /// A thrown ball.
    Projectile,
    /// A thrown disc.
    Frisbee,
    /// A person walking on the ground.
    Pedestrian,
}

impl Kind {
    /// The obstacle id used in topic names: `uav`, `projectile`, `frisbee`, `pedestrian`.
    pub fn id(&self) -> &'static str {
        match self {
            Kind::Uav => "uav",
            Kind::Projectile => "projectile",
            Kind::Frisbee => "frisbee",
            Kind::Pedestrian => "pedestrian",
        }
    }
}

/// A scenario's name, summary and defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScenarioInfo {
    /// Name as given to `--scenario`.
    pub name: &'static str,
    /// One line on what happens.
    pub description: &'static str,
    /// Body kind.
    pub kind: Kind,
    /// Duration when none is given, s. Thrown bodies stop earlier when they reach the ground.
    pub default_duration_s: f64,
    /// Whether the scenario blows seeded wind gusts by default.
    pub windy: bool,
}

/// Every scenario, in `--list` order.
pub const SCENARIOS: &[ScenarioInfo] = &[
    ScenarioInfo { name: "uav_takeoff", description: "1 s on the ground, climb to 1 m at 1 m/s, hover", kind: Kind::Uav, default_duration_s: 8.0, windy: false },
    ScenarioInfo {
        name: "uav_takeoff_circle",
        description: "take off to 1 m, hover 2 s, fly out 1.2 m and circle (r 1.2 m, 0.94 m/s, 8 s a turn) until the end",
        kind: Kind::Uav,
        default_duration_s: 20.0,
        windy: false,
    },
    ScenarioInfo {
        name: "uav_takeoff_circle_land",
        description: "take off to 1 m, hover 2 s, two turns of the 1.2 m circle, hover 1 s, land at 0.5 m/s",
        kind: Kind::Uav,
        default_duration_s: 28.0,
        windy: false,
    },
    ScenarioInfo {
        name: "uav_abrupt",
        description: "take off to 1.5 m, fly +x at 2 m/s for 5 m, turn abruptly (127 deg) to (2, 4) m, hover",
        kind: Kind::Uav,
        default_duration_s: 14.0,
        windy: false,
    },
    ScenarioInfo {
        name: "uav_square",
        description: "take off to 1.5 m, two laps of a 2 m square through its corners at 1 m/s, hover",
        kind: Kind::Uav,
        default_duration_s: 24.0,
        windy: false,
    },
    ScenarioInfo {
        name: "uav_figure8",
        description: "take off to 1.5 m, figure-eight (lemniscate, 4 m x 2 m, 12 s a period) until the end",
        kind: Kind::Uav,
        default_duration_s: 30.0,
        windy: false,
    },
    ScenarioInfo {
        name: "uav_hover_wind",
        description: "take off to 1.5 m and hover in a 1.1 m/s breeze with seeded gusts up to 4 m/s",
        kind: Kind::Uav,
        default_duration_s: 20.0,
        windy: true,
    },
    ScenarioInfo {
        name: "projectile",
        description: "baseball thrown from 1.5 m at 30 m/s, 35 deg up, with quadratic drag, until it lands",
        kind: Kind::Projectile,
        default_duration_s: 10.0,
        windy: false,
    },
    ScenarioInfo {
        name: "frisbee",
        description: "Ultrastar disc (Hummel/frispy model) thrown level at 13 m/s from 1 m, 62 rad/s spin, until it lands",
        kind: Kind::Frisbee,
        default_duration_s: 10.0,
        windy: false,
    },
    ScenarioInfo {
        name: "pedestrian",
        description: "a person walking on the ground at 1.0-1.6 m/s: seeded straight legs, curves (0.15-0.5 rad/s) and stops",
        kind: Kind::Pedestrian,
        default_duration_s: 20.0,
        windy: false,
    },
];

/// Looks a scenario up by name.
pub fn info(name: &str) -> Result<&'static ScenarioInfo, SimError> {
    SCENARIOS
        .iter()
        .find(|s| s.name == name)
        .ok_or_else(|| SimError::UnknownScenario(name.to_string()))
}

/// The mission of a UAV scenario (`None` for the other kinds).
pub fn mission_segments(name: &str) -> Option<Vec<Segment>> {
    let idle = Segment::Idle { duration_s: 1.0 };
    let up1 = Segment::Takeoff {
        altitude_m: 1.0,
        speed_mps: 1.0,
    };
    let up15 = Segment::Takeoff {
        altitude_m: 1.5,
        speed_mps: 1.0,
    };
    let circle = |turns: f64| Segment::Circle {
        centre: [0.0, 0.0, 1.0],
        radius_m: 1.2,
        speed_mps: 1.2 * std::f64::consts::TAU / 8.0,
        turns,
        approach_speed_mps: 1.0,
    };
    Some(match name {
        "uav_takeoff" => vec![idle, up1],
        "uav_takeoff_circle" => vec![
            idle,
            up1,
            Segment::Hover { duration_s: 2.0 },
            circle(f64::INFINITY),
        ],
        "uav_takeoff_circle_land" => vec![
            idle,
            up1,
            Segment::Hover { duration_s: 2.0 },
            circle(2.0),
            Segment::Hover { duration_s: 1.0 },
            Segment::Land { speed_mps: 0.5 },
        ],
        "uav_abrupt" => vec![
            idle,
            up15,
            Segment::Hover { duration_s: 1.0 },
            Segment::GoTo {
                to: [5.0, 0.0, 1.5],
                speed_mps: 2.0,
            },
            Segment::GoTo {
                to: [2.0, 4.0, 1.5],
                speed_mps: 2.0,
            },
        ],
        "uav_square" => {
            let mut s = vec![idle, up15, Segment::Hover { duration_s: 1.0 }];
            for _ in 0..2 {
                for c in [[2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [0.0, 0.0]] {
                    s.push(Segment::GoTo {
                        to: [c[0], c[1], 1.5],
                        speed_mps: 1.0,
                    });
                }
            }
            s
        }
        "uav_figure8" => vec![
            idle,
            up15,
            Segment::Hover { duration_s: 1.0 },
            Segment::Figure8 {
                centre: [0.0, 0.0, 1.5],
                half_width_m: 2.0,
                period_s: 12.0,
                turns: f64::INFINITY,
                approach_speed_mps: 1.0,
            },
        ],
        "uav_hover_wind" => vec![idle, up15],
        _ => return None,
    })
}

/// Builds the body of scenario `info` for a run of `duration_s`, drawing wind (or a walker's
/// route) from `wind_rng`.
pub fn build(
    info: &ScenarioInfo,
    wind: Option<&WindConfig>,
    duration_s: f64,
    wind_rng: &mut rand_chacha::ChaCha8Rng,
) -> Result<Box<dyn Body>, SimError> {
    Ok(match info.kind {
        Kind::Uav => {
            let segments = mission_segments(info.name)
                .ok_or_else(|| SimError::UnknownScenario(info.name.into()))?;
            let mission = Mission::new([0.0; 3], &segments)?;
            let default_wind = WindConfig::default();
            let cfg = wind.or(if info.windy {
                Some(&default_wind)
            } else {
                None
            });
            let wind = match cfg {
                Some(c) => Wind::draw(c, duration_s, wind_rng)?,
                None => Wind::calm(),
            };
            // The plant carries 50 g the controller does not know about (see geometric.rs).
            let plant = QuadParams {
                mass_kg: 2.0,
                ..QuadParams::default()
            };
            Box::new(Uav::new(
                plant,
                GeometricGains::default(),
                mission,
                wind,
                [0.0; 3],
            ))
        }
        Kind::Projectile => Box::new(Projectile::new(ProjectileParams::baseball())?),
        Kind::Frisbee => Box::new(Frisbee::new(DiscParams::default())?),
        Kind::Pedestrian => Box::new(Pedestrian::new(Route::draw(duration_s, wind_rng))?),
    })
}

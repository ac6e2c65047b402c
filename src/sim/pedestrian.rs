//! A walking pedestrian on the ground plane (z = 0): a unicycle whose speed and turn rate follow
//! a seeded route of legs. Each leg sets a target speed and turn rate; the walker's speed relaxes
//! to its target with time constant [`SPEED_TAU_S`] and its turn rate with [`TURN_TAU_S`], so
//! walks bend and slow smoothly, as people do:
//!
//! `ṗ = s (cos ψ, sin ψ, 0)`, `ψ̇ = ω`, `ṡ = (s* − s) / τ_s`, `ω̇ = (ω* − ω) / τ_ω`.
//!
//! A leg is a straight walk (ω* ~ N(0, 0.05) rad/s; 65 % of the legs), a curve (|ω*| uniform in
//! 0.15–0.5 rad/s, either way; 25 %) or a stop (s* = 0 for 1–2.5 s; 10 %, never the first);
//! walking speeds are uniform in 1.0–1.6 m/s and walking legs last 2–5 s. The walker is already walking when the run starts (as when someone enters a
//! camera's view), heading in a uniform direction from the origin.

use super::body::{Body, Kin};
use super::{rk4, SimError};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Time constant of the speed's approach to its target, s.
pub const SPEED_TAU_S: f64 = 0.6;
/// Time constant of the turn rate's approach to its target, s.
pub const TURN_TAU_S: f64 = 0.4;

/// One leg of a route: from `t0_s` on, the walker heads for these targets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leg {
    /// Start, s after the run's start.
    pub t0_s: f64,
    /// Target speed, m/s (0: a stop).
    pub speed_mps: f64,
    /// Target turn rate, rad/s (counter-clockwise positive).
    pub turn_rps: f64,
}

/// A drawn route: the legs in time order (the first at 0) and the initial heading.
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    /// Legs, `t0_s` increasing from 0.
    pub legs: Vec<Leg>,
    /// Heading at the start, rad from +x.
    pub heading0_rad: f64,
}

impl Route {
    /// Draws legs covering `duration_s` from `rng`.
    pub fn draw(duration_s: f64, rng: &mut ChaCha8Rng) -> Self {
        let heading0_rad = rng.gen_range(0.0..std::f64::consts::TAU);
        let mut legs = Vec::new();
        let mut t = 0.0;
        while t < duration_s {
            let u: f64 = rng.gen();
            // the first leg walks: a stop only after the walker has been seen moving
            let (leg, dur) = if u < 0.1 && !legs.is_empty() {
                (
                    Leg {
                        t0_s: t,
                        speed_mps: 0.0,
                        turn_rps: 0.0,
                    },
                    rng.gen_range(1.0..2.5),
                )
            } else {
                let speed_mps = rng.gen_range(1.0..1.6);
                let turn_rps = if u < 0.75 {
                    0.05 * rand_distr::Distribution::<f64>::sample(&rand_distr::StandardNormal, rng)
                } else {
                    let side = if rng.gen::<bool>() { 1.0 } else { -1.0 };
                    side * rng.gen_range(0.15..0.5)
                };
                (
                    Leg {
                        t0_s: t,
                        speed_mps,
                        turn_rps,
                    },
                    rng.gen_range(2.0..5.0),
                )
            };
            legs.push(leg);
            t += dur;
        }
        Self { legs, heading0_rad }
    }

    /// The leg in force at `t` s.
    fn leg_at(&self, t: f64) -> &Leg {
        let k = self.legs.partition_point(|l| l.t0_s <= t).max(1) - 1;
        &self.legs[k]
    }
}

/// The walker being integrated: state `[x, y, ψ, s, ω]`.
#[derive(Clone, Debug)]
pub struct Pedestrian {
    route: Route,
    x: [f64; 5],
}

impl Pedestrian {
    /// At the origin, walking at its first leg's speed along the route's initial heading.
    pub fn new(route: Route) -> Result<Self, SimError> {
        let first = route.legs.first().copied();
        let ok = route.heading0_rad.is_finite()
            && route.legs.iter().all(|l| {
                l.t0_s.is_finite()
                    && l.speed_mps.is_finite()
                    && l.speed_mps >= 0.0
                    && l.turn_rps.is_finite()
            })
            && route.legs.windows(2).all(|w| w[1].t0_s > w[0].t0_s)
            && first.is_some_and(|l| l.t0_s == 0.0);
        let Some(first) = first.filter(|_| ok) else {
            return Err(SimError::InvalidOption {
                name: "pedestrian route",
                reason: format!("{route:?}"),
            });
        };
        let x = [
            0.0,
            0.0,
            route.heading0_rad,
            first.speed_mps,
            first.turn_rps,
        ];
        Ok(Self { route, x })
    }
}

impl Body for Pedestrian {
    fn kin(&self) -> Kin {
        let [_, _, psi, s, _] = self.x;
        let (sn, cs) = (0.5 * psi).sin_cos();
        Kin {
            p: [self.x[0], self.x[1], 0.0],
            v: [s * psi.cos(), s * psi.sin(), 0.0],
            q: [0.0, 0.0, sn, cs],
        }
    }

    fn step(&mut self, t: f64, h: f64) -> Result<bool, SimError> {
        // the targets of the leg in force at the step's start, held over the step
        let leg = *self.route.leg_at(t);
        self.x = rk4::step(
            |_, x: &[f64; 5]| {
                [
                    x[3] * x[2].cos(),
                    x[3] * x[2].sin(),
                    x[4],
                    (leg.speed_mps - x[3]) / SPEED_TAU_S,
                    (leg.turn_rps - x[4]) / TURN_TAU_S,
                ]
            },
            t,
            &self.x,
            h,
        );
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn a_straight_leg_walks_a_line_at_its_speed_and_a_curve_turns_at_its_rate() {
        let route = Route {
            legs: vec![
                Leg {
                    t0_s: 0.0,
                    speed_mps: 1.2,
                    turn_rps: 0.0,
                },
                Leg {
                    t0_s: 5.0,
                    speed_mps: 1.2,
                    turn_rps: 0.5,
                },
            ],
            heading0_rad: 0.0,
        };
        let mut w = Pedestrian::new(route).unwrap();
        let h = 1e-3;
        for k in 0..5000 {
            w.step(k as f64 * h, h).unwrap();
        }
        let k = w.kin();
        assert!(
            (k.p[0] - 6.0).abs() < 1e-9 && k.p[1].abs() < 1e-12,
            "{:?}",
            k.p
        );
        for k in 5000..15000 {
            w.step(k as f64 * h, h).unwrap();
        }
        // 10 s into the curve: the turn rate has long reached 0.5 rad/s
        assert!((w.x[4] - 0.5).abs() < 1e-9, "turn rate {}", w.x[4]);
        // heading: 0.5 (10 − τ_ω (1 − e^{−10/τ_ω})) rad
        let psi = 0.5 * (10.0 - TURN_TAU_S);
        assert!(
            (w.x[2] - psi).abs() < 1e-6,
            "heading {} against {psi}",
            w.x[2]
        );
        assert_eq!(w.kin().p[2], 0.0);
    }

    #[test]
    fn drawn_routes_cover_the_run_start_walking_and_stop_only_later() {
        for seed in 0..50 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let r = Route::draw(20.0, &mut rng);
            assert_eq!(r.legs[0].t0_s, 0.0);
            assert!(r.legs[0].speed_mps >= 1.0);
            assert!(r.legs.last().unwrap().t0_s < 20.0);
            assert!(r.legs.windows(2).all(|w| w[1].t0_s - w[0].t0_s >= 1.0));
            assert!(Pedestrian::new(r).is_ok());
        }
        let bad = Route {
            legs: vec![],
            heading0_rad: 0.0,
        };
        assert!(Pedestrian::new(bad).is_err());
    }
}

//! The closed loop of one UAV: mission reference → geometric controller → motor allocation →
//! rigid-body dynamics in the wind, stepped by RK4 with the controller output held over a step.

use super::body::{Body, Kin};
use super::geometric::{GeometricController, GeometricGains};
use super::mission::Mission;
use super::quadrotor::{ground_contact, QuadParams, QuadState};
use super::wind::Wind;
use super::{rk4, SimError};

/// A flying (or waiting, or landed) quadrotor.
#[derive(Clone, Debug)]
pub struct Uav {
    /// Airframe (the plant).
    pub params: QuadParams,
    /// The controller.
    pub controller: GeometricController,
    /// What it flies.
    pub mission: Mission,
    /// The air it flies in.
    pub wind: Wind,
    /// Current state.
    pub state: QuadState,
    landed: bool,
}

impl Uav {
    /// A UAV at rest on the ground at `start` (m).
    pub fn new(
        params: QuadParams,
        gains: GeometricGains,
        mission: Mission,
        wind: Wind,
        start: [f64; 3],
    ) -> Self {
        Self {
            params,
            controller: GeometricController::new(gains),
            mission,
            wind,
            state: QuadState::at_rest(start),
            landed: false,
        }
    }

    /// True once the UAV has touched down at the end of a landing.
    pub fn is_landed(&self) -> bool {
        self.landed
    }
}

impl Body for Uav {
    fn kin(&self) -> Kin {
        let q = self.state.q.quaternion();
        Kin {
            p: self.state.p.into(),
            v: self.state.v.into(),
            q: [q.i, q.j, q.k, q.w],
        }
    }

    fn step(&mut self, t: f64, h: f64) -> Result<bool, SimError> {
        let r = self.mission.reference(t);
        let airborne = self.state.p.z > 0.01;
        let cmd = if r.motors_off || self.landed {
            self.controller.reset_integral();
            [0.0; 4]
        } else {
            if !airborne {
                self.controller.reset_integral();
            }
            let u = self.controller.update(&self.state, &r, h, airborne);
            self.params.allocate(&u)
        };
        let params = &self.params;
        let wind = &self.wind;
        let x = rk4::step(
            |tt, x| params.derivative(x, &cmd, &wind.at(tt)),
            t,
            &self.state.to_vec(),
            h,
        );
        let mut s = QuadState::from_vec(&x);
        if !s.is_finite() {
            return Err(SimError::Diverged { t_s: t + h });
        }
        if ground_contact(&mut s) {
            if self.state.p.z <= 0.0 {
                // Already resting on the ground: static friction holds it in place.
                s.p.x = self.state.p.x;
                s.p.y = self.state.p.y;
            }
            if r.landing {
                self.landed = true;
            }
        }
        self.state = s;
        Ok(true)
    }
}

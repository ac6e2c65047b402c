//! A point-mass projectile under gravity with optional quadratic air drag:
//! `a = −g e3 − k |v| v`, with `k = ρ C_d A / (2 m)` (1/m). `map` is z-up; the flight ends when
//! the projectile reaches the ground (z = 0).

use super::body::{Body, Kin};
use super::{rk4, SimError};

/// Launch and air of a projectile.
#[derive(Clone, Debug, PartialEq)]
pub struct ProjectileParams {
    /// Launch position, m.
    pub p0: [f64; 3],
    /// Launch velocity, m/s.
    pub v0: [f64; 3],
    /// Gravity, m/s².
    pub g: f64,
    /// Quadratic drag constant k = ρ C_d A / (2 m), 1/m (0 = vacuum).
    pub drag_k: f64,
}

impl ProjectileParams {
    /// A baseball (m = 0.145 kg, d = 74 mm, C_d = 0.35, ρ = 1.225 kg/m³ → k ≈ 0.0064 /m) thrown
    /// from 1.5 m at 30 m/s, 35° up, heading 20° left of +x.
    pub fn baseball() -> Self {
        let (speed, elev, head) = (30.0f64, 35f64.to_radians(), 20f64.to_radians());
        let area = std::f64::consts::PI * 0.037f64.powi(2);
        Self {
            p0: [0.0, 0.0, 1.5],
            v0: [
                speed * elev.cos() * head.cos(),
                speed * elev.cos() * head.sin(),
                speed * elev.sin(),
            ],
            g: 9.81,
            drag_k: 1.225 * 0.35 * area / (2.0 * 0.145),
        }
    }

    /// The drag-free closed form at time `t` (s): `(p, v)`.
    pub fn vacuum(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        let p = [
            self.p0[0] + self.v0[0] * t,
            self.p0[1] + self.v0[1] * t,
            self.p0[2] + self.v0[2] * t - 0.5 * self.g * t * t,
        ];
        let v = [self.v0[0], self.v0[1], self.v0[2] - self.g * t];
        (p, v)
    }

    fn validate(&self) -> Result<(), SimError> {
        let ok = self.p0.iter().chain(self.v0.iter()).all(|v| v.is_finite())
            && self.g.is_finite()
            && self.drag_k.is_finite()
            && self.drag_k >= 0.0;
        if ok {
            Ok(())
        } else {
            Err(SimError::InvalidOption {
                name: "projectile",
                reason: format!("{self:?}"),
            })
        }
    }
}

/// The projectile being integrated.
#[derive(Clone, Debug)]
pub struct Projectile {
    params: ProjectileParams,
    x: [f64; 6],
}

impl Projectile {
    /// At its launch point.
    pub fn new(params: ProjectileParams) -> Result<Self, SimError> {
        params.validate()?;
        let x = [
            params.p0[0],
            params.p0[1],
            params.p0[2],
            params.v0[0],
            params.v0[1],
            params.v0[2],
        ];
        Ok(Self { params, x })
    }
}

impl Body for Projectile {
    fn kin(&self) -> Kin {
        Kin {
            p: [self.x[0], self.x[1], self.x[2]],
            v: [self.x[3], self.x[4], self.x[5]],
            q: [0.0, 0.0, 0.0, 1.0],
        }
    }

    fn step(&mut self, t: f64, h: f64) -> Result<bool, SimError> {
        let (g, k) = (self.params.g, self.params.drag_k);
        self.x = rk4::step(
            |_, x: &[f64; 6]| {
                let s = (x[3] * x[3] + x[4] * x[4] + x[5] * x[5]).sqrt();
                [
                    x[3],
                    x[4],
                    x[5],
                    -k * s * x[3],
                    -k * s * x[4],
                    -g - k * s * x[5],
                ]
            },
            t,
            &self.x,
            h,
        );
        Ok(self.x[2] >= 0.0)
    }
}

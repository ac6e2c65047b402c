//! A spinning flying disc with Hummel's aerodynamic model, as implemented by the `frispy`
//! package (T. McClintock, github.com/tmcclintock/FrisPy; S. A. Hummel, "Frisbee flight
//! simulation and throw biomechanics", MSc thesis, UC Davis, 2003).
//!
//! With the disc normal `ẑ`, the in-plane velocity direction `x̂`, `ŷ = ẑ × x̂`, the angle of
//! attack `α = −atan(v·ẑ / |v − (v·ẑ) ẑ|)` and `q∞ = ½ ρ |v|²`:
//!
//! ```text
//!   lift  = (C_L0 + C_Lα α)            q∞ A  (v̂ × ŷ)
//!   drag  = (C_D0 + C_Dα (α − α0)²)    q∞ A  (−v̂)
//!   roll torque  (about x̂) = (C_Txwx ω_x + C_Txwz ω_z)     q∞ A d
//!   pitch torque (about ŷ) = (C_Ty0 + C_Tyα α + C_Tywy ω_y) q∞ A d
//!   spin torque  (about ẑ) =  C_Tzwz ω_z                   q∞ A d
//! ```
//!
//! where `ω_x, ω_y, ω_z` are the components of the angular velocity on `x̂, ŷ, ẑ` and
//! `d = 2 √(A/π)`. Coefficients and disc properties are frispy's defaults (Discraft Ultrastar,
//! 175 g). Unlike frispy, which integrates Euler-angle rates, this module integrates the rigid
//! body exactly: quaternion attitude and Euler's equations `J ω̇ = τ − ω × J ω` with the
//! axisymmetric inertia `J = diag(I_xx, I_xx, I_zz)`, so gyroscopic precession (the turn and fade
//! of a spinning disc) follows from the pitching moment. `map` is z-up; the flight ends on the
//! ground (z = 0).

use super::body::{Body, Kin};
use super::{rk4, SimError};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Hummel's coefficients (frispy `Model` defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct HummelCoefficients {
    /// Lift at zero angle of attack, `C_L0` (frispy `PL0`).
    pub cl0: f64,
    /// Lift slope `C_Lα`, 1/rad (`PLa`).
    pub cla: f64,
    /// Minimum drag `C_D0` (`PD0`).
    pub cd0: f64,
    /// Drag curvature `C_Dα`, 1/rad² (`PDa`).
    pub cda: f64,
    /// Angle of attack of least drag `α0`, rad (`alpha_0`).
    pub alpha0: f64,
    /// Roll damping, per rad/s (`PTxwx`).
    pub tx_wx: f64,
    /// Roll torque from spin, per rad/s (`PTxwz`).
    pub tx_wz: f64,
    /// Pitching moment at zero angle of attack (`PTy0`).
    pub ty0: f64,
    /// Pitching-moment slope, 1/rad (`PTya`).
    pub ty_a: f64,
    /// Pitch damping, per rad/s (`PTywy`).
    pub ty_wy: f64,
    /// Spin-down, per rad/s (`PTzwz`).
    pub tz_wz: f64,
}

impl Default for HummelCoefficients {
    fn default() -> Self {
        Self {
            cl0: 0.33,
            cla: 1.9,
            cd0: 0.18,
            cda: 0.69,
            alpha0: 4f64.to_radians(),
            tx_wx: -1.3e-2,
            tx_wz: -1.7e-3,
            ty0: -8.2e-2,
            ty_a: 0.43,
            ty_wy: -1.4e-2,
            tz_wz: -3.4e-5,
        }
    }
}

/// The disc, the air and the throw.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscParams {
    /// Mass, kg (frispy: 0.175).
    pub mass_kg: f64,
    /// Planform area, m² (frispy: 0.058556).
    pub area_m2: f64,
    /// Moment of inertia about a diameter, kg m² (frispy: 0.001219).
    pub i_xx: f64,
    /// Moment of inertia about the symmetry axis, kg m² (frispy: 0.002352).
    pub i_zz: f64,
    /// Air density, kg/m³.
    pub rho: f64,
    /// Gravity, m/s².
    pub g: f64,
    /// Aerodynamic coefficients.
    pub coef: HummelCoefficients,
    /// Release position, m.
    pub p0: [f64; 3],
    /// Release velocity, m/s.
    pub v0: [f64; 3],
    /// Release roll φ (about x), rad; attitude is `Rx(φ) Ry(θ)` as in frispy.
    pub phi: f64,
    /// Release pitch θ (about y), rad (negative = nose up for a throw along +x).
    pub theta: f64,
    /// Spin about the disc's axis, rad/s (frispy default 62).
    pub spin: f64,
}

impl Default for DiscParams {
    /// A level throw: released 1 m up at 13 m/s along +x and 0.5 m/s up, disc level in pitch
    /// (θ = 0), rolled 0.1 rad, 62 rad/s of spin. With frispy's coefficients the disc climbs to
    /// about 4 m, curls to the right (−y, the spin is counter-clockwise seen from above) and lands
    /// after about 4 s.
    fn default() -> Self {
        Self {
            mass_kg: 0.175,
            area_m2: 0.058556,
            i_xx: 0.001219,
            i_zz: 0.002352,
            rho: 1.225,
            g: 9.81,
            coef: HummelCoefficients::default(),
            p0: [0.0, 0.0, 1.0],
            v0: [13.0, 0.0, 0.5],
            phi: 0.1,
            theta: 0.0,
            spin: 62.0,
        }
    }
}

/// Size of the flat state: p (3), v (3), q (4, `[w, x, y, z]`), ω body (3).
const N: usize = 13;

/// The disc being integrated.
#[derive(Clone, Debug)]
pub struct Frisbee {
    params: DiscParams,
    x: [f64; N],
}

impl Frisbee {
    /// At its release point.
    pub fn new(params: DiscParams) -> Result<Self, SimError> {
        let vals = [
            params.mass_kg,
            params.area_m2,
            params.i_xx,
            params.i_zz,
            params.rho,
        ];
        let ok = vals.iter().all(|v| v.is_finite() && *v > 0.0)
            && params
                .p0
                .iter()
                .chain(params.v0.iter())
                .all(|v| v.is_finite())
            && [params.phi, params.theta, params.spin, params.g]
                .iter()
                .all(|v| v.is_finite());
        if !ok {
            return Err(SimError::InvalidOption {
                name: "frisbee",
                reason: format!("{params:?}"),
            });
        }
        let q = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), params.phi)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), params.theta);
        let qq = q.quaternion();
        let (p, v) = (params.p0, params.v0);
        let x = [
            p[0],
            p[1],
            p[2],
            v[0],
            v[1],
            v[2],
            qq.w,
            qq.i,
            qq.j,
            qq.k,
            0.0,
            0.0,
            params.spin,
        ];
        Ok(Self { params, x })
    }

    /// Angle of attack of the current state, rad.
    pub fn angle_of_attack(&self) -> f64 {
        let q = UnitQuaternion::from_quaternion(Quaternion::new(
            self.x[6], self.x[7], self.x[8], self.x[9],
        ));
        let v = Vector3::new(self.x[3], self.x[4], self.x[5]);
        let z = q * Vector3::z();
        let vz = v.dot(&z);
        (-vz).atan2((v - z * vz).norm())
    }
}

fn derivative(d: &DiscParams, x: &[f64; N]) -> [f64; N] {
    let c = &d.coef;
    let qr = Quaternion::new(x[6], x[7], x[8], x[9]);
    let q = UnitQuaternion::from_quaternion(qr);
    let v = Vector3::new(x[3], x[4], x[5]);
    let wb = Vector3::new(x[10], x[11], x[12]);
    let speed = v.norm();
    let zhat = q * Vector3::z();
    let mut acc = -Vector3::z() * d.g;
    let mut torque_lab = Vector3::zeros();
    if speed > 1e-9 {
        let vz = v.dot(&zhat);
        let v_in = v - zhat * vz;
        let n_in = v_in.norm();
        let xhat = if n_in > 1e-12 {
            v_in / n_in
        } else {
            q * Vector3::x()
        };
        let yhat = zhat.cross(&xhat);
        let alpha = (-vz).atan2(n_in);
        let vhat = v / speed;
        let qinf = 0.5 * d.rho * speed * speed;
        let cl = c.cl0 + c.cla * alpha;
        let cd = c.cd0 + c.cda * (alpha - c.alpha0).powi(2);
        let force = vhat.cross(&yhat) * (cl * qinf * d.area_m2) - vhat * (cd * qinf * d.area_m2);
        acc += force / d.mass_kg;
        let w_lab = q * wb;
        let (wx, wy, wz) = (w_lab.dot(&xhat), w_lab.dot(&yhat), w_lab.dot(&zhat));
        let diameter = 2.0 * (d.area_m2 / std::f64::consts::PI).sqrt();
        let amp = qinf * d.area_m2 * diameter;
        torque_lab = xhat * ((c.tx_wx * wx + c.tx_wz * wz) * amp)
            + yhat * ((c.ty0 + c.ty_a * alpha + c.ty_wy * wy) * amp)
            + zhat * (c.tz_wz * wz * amp);
    }
    let tau = q.inverse() * torque_lab;
    let j = Vector3::new(d.i_xx, d.i_xx, d.i_zz);
    let wdot = (tau - wb.cross(&wb.component_mul(&j))).component_div(&j);
    let qdot = qr * Quaternion::new(0.0, wb.x, wb.y, wb.z) * 0.5;
    [
        x[3], x[4], x[5], acc.x, acc.y, acc.z, qdot.w, qdot.i, qdot.j, qdot.k, wdot.x, wdot.y,
        wdot.z,
    ]
}

impl Body for Frisbee {
    fn kin(&self) -> Kin {
        let x = &self.x;
        let n = (x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9]).sqrt();
        Kin {
            p: [x[0], x[1], x[2]],
            v: [x[3], x[4], x[5]],
            q: [x[7] / n, x[8] / n, x[9] / n, x[6] / n],
        }
    }

    fn step(&mut self, t: f64, h: f64) -> Result<bool, SimError> {
        let params = &self.params;
        let mut x = rk4::step(|_, x| derivative(params, x), t, &self.x, h);
        let n = (x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9]).sqrt();
        for v in &mut x[6..10] {
            *v /= n;
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err(SimError::Diverged { t_s: t + h });
        }
        self.x = x;
        Ok(x[2] >= 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_disc_lift_and_drag_match_the_coefficients() {
        // Level disc, horizontal velocity: α = 0, lift = C_L0 q A upward, drag = C_D(0) q A back.
        let d = DiscParams {
            phi: 0.0,
            theta: 0.0,
            v0: [10.0, 0.0, 0.0],
            ..Default::default()
        };
        let f = Frisbee::new(d.clone()).unwrap();
        assert!(f.angle_of_attack().abs() < 1e-12);
        let dx = derivative(&d, &f.x);
        let qa = 0.5 * d.rho * 100.0 * d.area_m2;
        let cd = d.coef.cd0 + d.coef.cda * d.coef.alpha0.powi(2);
        assert!((dx[3] + cd * qa / d.mass_kg).abs() < 1e-12);
        assert!((dx[5] - (d.coef.cl0 * qa / d.mass_kg - d.g)).abs() < 1e-12);
    }

    #[test]
    fn nose_up_means_positive_angle_of_attack() {
        let f = Frisbee::new(DiscParams {
            phi: 0.0,
            theta: -0.1,
            v0: [10.0, 0.0, 0.0],
            ..Default::default()
        })
        .unwrap();
        assert!(
            (f.angle_of_attack() - 0.1).abs() < 1e-9,
            "{}",
            f.angle_of_attack()
        );
    }

    #[test]
    fn without_air_the_disc_is_a_projectile_and_keeps_its_spin() {
        let d = DiscParams {
            rho: 1e-300,
            ..Default::default()
        };
        let mut f = Frisbee::new(d.clone()).unwrap();
        let h = 1e-3;
        for k in 0..500 {
            f.step(k as f64 * h, h).unwrap();
        }
        let t = 0.5;
        let want_z = d.p0[2] + d.v0[2] * t - 0.5 * d.g * t * t;
        assert!((f.x[2] - want_z).abs() < 1e-9);
        assert!((f.x[0] - d.v0[0] * t).abs() < 1e-9);
        assert!((f.x[12] - d.spin).abs() < 1e-9);
    }
}

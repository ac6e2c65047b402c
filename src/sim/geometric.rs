//! Cascaded geometric tracking controller on SE(3) (T. Lee, M. Leok, N. H. McClamroch,
//! "Geometric tracking control of a quadrotor UAV on SE(3)", CDC 2010) — the controller family
//! of the fdcl-gwu `uav_simulator` that flew the seed's Gazebo trajectories — written here for a
//! z-up (ENU/FLU) convention:
//!
//! ```text
//!   e_x = x − x_d,  e_v = v − v_d,  e_I = ∫ (e_x + e_v) dt (saturated; only while airborne)
//!   A   = −k_x e_x − k_v e_v − k_I e_I + m g e3 + m a_d          (desired force, N)
//!   f   = A · R e3                                               (collective thrust)
//!   b3c = A/|A|,  b2c = b3c × b1d / |…|,  b1c = b2c × b3c,  R_c = [b1c b2c b3c]
//!   Ω_c = (R_cᵀ Ṙ_c)^∨  with Ṙ_c from Ȧ = −k_x e_v − k_v e_a + m j_d   (Ω̇_c taken as 0)
//!   e_R = ½ (R_cᵀ R − Rᵀ R_c)^∨,  e_Ω = Ω − Rᵀ R_c Ω_c
//!   M   = −k_R e_R − k_Ω e_Ω + Ω × J Ω − J (Ω̂ Rᵀ R_c Ω_c)
//! ```
//!
//! Two practical limits are added: the horizontal part of `A` is clipped to a maximum tilt
//! (35° by default) and its vertical part is kept ≥ 30 % of the weight, so a sudden reference
//! jump asks for a hard bank, never for flipping over. The controller uses its own mass
//! estimate, which may differ from the plant's (a payload the controller does not know about);
//! the integral term then slowly removes the altitude sag, as in the seed's flights.

use super::mission::Reference;
use super::quadrotor::{QuadState, Wrench};
use nalgebra::{Matrix3, Vector3};

/// Gains and model of the controller.
#[derive(Clone, Debug, PartialEq)]
pub struct GeometricGains {
    /// Position gains `[x, y, z]`, N/m.
    pub kx: [f64; 3],
    /// Velocity gains, N/(m/s).
    pub kv: [f64; 3],
    /// Position integral gain, N/(m s).
    pub ki: f64,
    /// Saturation of each integral component, m s.
    pub i_max: f64,
    /// Attitude gains `[roll, pitch, yaw]`, N m.
    pub kr: [f64; 3],
    /// Angular-rate gains, N m/(rad/s).
    pub kw: [f64; 3],
    /// Largest commanded tilt, rad.
    pub max_tilt_rad: f64,
    /// Mass the controller believes in, kg.
    pub mass_kg: f64,
    /// Inertia the controller believes in, kg m².
    pub inertia: [f64; 3],
    /// Gravity, m/s².
    pub g: f64,
}

impl Default for GeometricGains {
    /// fdcl-gwu `uav_simulator` attitude gains (k_R = diag(1.6, 1.6, 0.6), k_Ω = diag(0.4, 0.4,
    /// 0.1)) and position gain k_x = 16; k_v = 10 (fdcl uses 12; a little less damping gives the
    /// takeoff overshoot the Gazebo flights show); integral 1.5 N/(m s) saturated at 1 m s.
    fn default() -> Self {
        Self {
            kx: [16.0, 16.0, 16.0],
            kv: [10.0, 10.0, 10.0],
            ki: 1.5,
            i_max: 1.0,
            kr: [1.6, 1.6, 0.6],
            kw: [0.4, 0.4, 0.1],
            max_tilt_rad: 35f64.to_radians(),
            mass_kg: 1.95,
            inertia: [0.02, 0.02, 0.04],
            g: 9.81,
        }
    }
}

/// The controller with its integral state.
#[derive(Clone, Debug, PartialEq)]
pub struct GeometricController {
    /// Gains and model.
    pub gains: GeometricGains,
    e_i: Vector3<f64>,
}

fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)])
}

fn hat(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Derivative of `u / |u|` given `u` and `u̇`.
fn unit_dot(u: &Vector3<f64>, u_dot: &Vector3<f64>) -> Vector3<f64> {
    let n = u.norm();
    let e = u / n;
    (u_dot - e * e.dot(u_dot)) / n
}

impl GeometricController {
    /// A controller with zero integral state.
    pub fn new(gains: GeometricGains) -> Self {
        Self {
            gains,
            e_i: Vector3::zeros(),
        }
    }

    /// Clears the integral state (done while the vehicle sits on the ground).
    pub fn reset_integral(&mut self) {
        self.e_i = Vector3::zeros();
    }

    /// The wrench to apply now for state `s` and reference `r`; integrates the position error
    /// over `dt` s when `integrate` is set.
    pub fn update(&mut self, s: &QuadState, r: &Reference, dt: f64, integrate: bool) -> Wrench {
        let g = &self.gains;
        let m = g.mass_kg;
        let kx = Vector3::from(g.kx);
        let kv = Vector3::from(g.kv);
        let e3 = Vector3::z();
        let ex = s.p - Vector3::from(r.p);
        let ev = s.v - Vector3::from(r.v);
        if integrate {
            self.e_i += (ex + ev) * dt;
            self.e_i = self.e_i.map(|c| c.clamp(-g.i_max, g.i_max));
        }
        let mut a = -kx.component_mul(&ex) - kv.component_mul(&ev) - self.e_i * g.ki
            + e3 * (m * g.g)
            + Vector3::from(r.a) * m;
        // Tilt and minimum-lift limits.
        a.z = a.z.max(0.3 * m * g.g);
        let horiz = (a.x * a.x + a.y * a.y).sqrt();
        let hmax = a.z * g.max_tilt_rad.tan();
        let clipped = horiz > hmax;
        if clipped {
            a.x *= hmax / horiz;
            a.y *= hmax / horiz;
        }
        let rot = s.q.to_rotation_matrix().into_inner();
        let b3 = rot * e3;
        let thrust = a.dot(&b3);

        // Desired attitude and its rate.
        let b1d = Vector3::new(r.yaw.cos(), r.yaw.sin(), 0.0);
        let b3c = a.normalize();
        let c = b3c.cross(&b1d);
        let b2c = c.normalize();
        let b1c = b2c.cross(&b3c);
        let rc = Matrix3::from_columns(&[b1c, b2c, b3c]);
        let wc = if clipped {
            Vector3::zeros()
        } else {
            let acc = b3 * (thrust / m) - e3 * g.g;
            let ea = acc - Vector3::from(r.a);
            let a_dot = -kx.component_mul(&ev) - kv.component_mul(&ea) + Vector3::from(r.j) * m;
            let b3c_dot = unit_dot(&a, &a_dot);
            let c_dot = b3c_dot.cross(&b1d);
            let b2c_dot = unit_dot(&c, &c_dot);
            let b1c_dot = b2c_dot.cross(&b3c) + b2c.cross(&b3c_dot);
            let rc_dot = Matrix3::from_columns(&[b1c_dot, b2c_dot, b3c_dot]);
            vee(&(rc.transpose() * rc_dot))
        };

        let e_r = 0.5 * vee(&(rc.transpose() * rot - rot.transpose() * rc));
        let w_ref = rot.transpose() * rc * wc;
        let e_w = s.w - w_ref;
        let j = Vector3::from(g.inertia);
        let jw = s.w.component_mul(&j);
        let torque = -Vector3::from(g.kr).component_mul(&e_r)
            - Vector3::from(g.kw).component_mul(&e_w)
            + s.w.cross(&jw)
            - (hat(&s.w) * w_ref).component_mul(&j);
        Wrench { thrust, torque }
    }
}

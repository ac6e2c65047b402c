//! Rigid-body 6-DOF quadrotor: thrust and torques from four saturated, first-order-lag motors,
//! linear aerodynamic drag relative to the air, and a flat ground at z = 0.
//!
//! Frame: world `map` is ENU (x east, y north, **z up**, gravity along −z); the body frame is
//! FLU (x forward, y left, z up, thrust along +b3). Attitude is the body→world rotation, kept as
//! a unit quaternion `[w, x, y, z]`; body rates `Ω` are in the body frame.
//!
//! Motor layout ("+" configuration, like the fdcl-gwu airframe): motor 1 on +x, 2 on +y, 3 on −x,
//! 4 on −y, each at arm length `l`; motors 1 and 3 spin clockwise seen from above. With motor
//! forces `f_i` (N, ≥ 0):
//!
//! ```text
//!   f  = f1 + f2 + f3 + f4           M_x = l (f2 − f4)
//!   M_y = l (f3 − f1)                M_z = c_tf (−f1 + f2 − f3 + f4)
//! ```

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// Physical parameters of the airframe. Defaults follow the fdcl-gwu `uav_simulator` rover
/// (the one that produced the seed's Gazebo flights): m = 1.95 kg, J = diag(0.02, 0.02, 0.04)
/// kg m², arm 0.23 m, c_tf = 0.0135 m. Motor limit, lag and drag are this simulator's choices.
#[derive(Clone, Debug, PartialEq)]
pub struct QuadParams {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Principal moments of inertia `[Jxx, Jyy, Jzz]`, kg m².
    pub inertia: [f64; 3],
    /// Arm length (centre to motor), m.
    pub arm_m: f64,
    /// Reaction-torque coefficient of a propeller: yaw torque per newton of thrust, m.
    pub c_tf_m: f64,
    /// Largest force one motor can produce, N.
    pub motor_max_n: f64,
    /// Time constant of a motor's first-order response to its command, s.
    pub motor_tau_s: f64,
    /// Linear translational drag `[cx, cy, cz]` (world axes), N per m/s of air-relative velocity.
    pub drag_lin: [f64; 3],
    /// Linear rotational damping, N m per rad/s (body axes).
    pub drag_rot: f64,
    /// Gravitational acceleration, m/s².
    pub g: f64,
}

impl Default for QuadParams {
    fn default() -> Self {
        Self {
            mass_kg: 1.95,
            inertia: [0.02, 0.02, 0.04],
            arm_m: 0.23,
            c_tf_m: 0.0135,
            motor_max_n: 9.0,
            motor_tau_s: 0.02,
            drag_lin: [0.25, 0.25, 0.35],
            drag_rot: 0.002,
            g: 9.81,
        }
    }
}

/// Size of the flat state vector: p (3), v (3), q (4, `[w, x, y, z]`), Ω (3), motor forces (4).
pub const STATE_LEN: usize = 17;

/// The full state of the quadrotor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadState {
    /// Position of the centre of mass in `map` (ENU), m.
    pub p: Vector3<f64>,
    /// Velocity in `map`, m/s.
    pub v: Vector3<f64>,
    /// Attitude, body→world.
    pub q: UnitQuaternion<f64>,
    /// Body angular velocity, rad/s.
    pub w: Vector3<f64>,
    /// Actual motor forces, N.
    pub motors: [f64; 4],
}

impl QuadState {
    /// At rest, level, heading +x, motors off, at `p` (m).
    pub fn at_rest(p: [f64; 3]) -> Self {
        Self {
            p: Vector3::from(p),
            v: Vector3::zeros(),
            q: UnitQuaternion::identity(),
            w: Vector3::zeros(),
            motors: [0.0; 4],
        }
    }

    /// The flat vector the integrator works on.
    pub fn to_vec(&self) -> [f64; STATE_LEN] {
        let q = self.q.quaternion();
        [
            self.p.x,
            self.p.y,
            self.p.z,
            self.v.x,
            self.v.y,
            self.v.z,
            q.w,
            q.i,
            q.j,
            q.k,
            self.w.x,
            self.w.y,
            self.w.z,
            self.motors[0],
            self.motors[1],
            self.motors[2],
            self.motors[3],
        ]
    }

    /// Back from the flat vector (the quaternion is re-normalized).
    pub fn from_vec(x: &[f64; STATE_LEN]) -> Self {
        Self {
            p: Vector3::new(x[0], x[1], x[2]),
            v: Vector3::new(x[3], x[4], x[5]),
            q: UnitQuaternion::from_quaternion(Quaternion::new(x[6], x[7], x[8], x[9])),
            w: Vector3::new(x[10], x[11], x[12]),
            motors: [x[13], x[14], x[15], x[16]],
        }
    }

    /// True when every number is finite.
    pub fn is_finite(&self) -> bool {
        self.to_vec().iter().all(|v| v.is_finite())
    }
}

/// Collective thrust (N, along +b3) and body torques (N m) asked of the motors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wrench {
    /// Collective thrust, N.
    pub thrust: f64,
    /// Body torques, N m.
    pub torque: Vector3<f64>,
}

impl QuadParams {
    /// Inertia matrix, kg m².
    pub fn inertia_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::from(self.inertia))
    }

    /// Motor force commands for a wrench, each clamped to `[0, motor_max_n]` (saturation: when a
    /// motor clips, the produced wrench differs from the asked one).
    pub fn allocate(&self, u: &Wrench) -> [f64; 4] {
        let (l, c) = (self.arm_m, self.c_tf_m);
        let s13 = 0.5 * (u.thrust - u.torque.z / c);
        let s24 = 0.5 * (u.thrust + u.torque.z / c);
        let f = [
            0.5 * (s13 - u.torque.y / l),
            0.5 * (s24 + u.torque.x / l),
            0.5 * (s13 + u.torque.y / l),
            0.5 * (s24 - u.torque.x / l),
        ];
        f.map(|fi| fi.clamp(0.0, self.motor_max_n))
    }

    /// The wrench four motor forces produce.
    pub fn wrench(&self, f: &[f64; 4]) -> Wrench {
        let (l, c) = (self.arm_m, self.c_tf_m);
        Wrench {
            thrust: f[0] + f[1] + f[2] + f[3],
            torque: Vector3::new(
                l * (f[1] - f[3]),
                l * (f[2] - f[0]),
                c * (-f[0] + f[1] - f[2] + f[3]),
            ),
        }
    }

    /// Time derivative of the flat state for motor commands `cmd` (N) and air velocity `wind`
    /// (m/s, `map`).
    pub fn derivative(
        &self,
        x: &[f64; STATE_LEN],
        cmd: &[f64; 4],
        wind: &Vector3<f64>,
    ) -> [f64; STATE_LEN] {
        let q = Quaternion::new(x[6], x[7], x[8], x[9]);
        let v = Vector3::new(x[3], x[4], x[5]);
        let w = Vector3::new(x[10], x[11], x[12]);
        let motors = [x[13], x[14], x[15], x[16]];
        let u = self.wrench(&motors);
        let uq = UnitQuaternion::from_quaternion(q);
        let b3 = uq * Vector3::z();
        let rel = v - wind;
        let drag = Vector3::new(
            -self.drag_lin[0] * rel.x,
            -self.drag_lin[1] * rel.y,
            -self.drag_lin[2] * rel.z,
        );
        let acc = b3 * (u.thrust / self.mass_kg) + drag / self.mass_kg - Vector3::z() * self.g;
        let j = Vector3::from(self.inertia);
        let jw = w.component_mul(&j);
        let tau = u.torque - w.cross(&jw) - w * self.drag_rot;
        let wdot = tau.component_div(&j);
        // q̇ = ½ q ⊗ (0, Ω), on the unnormalized stored quaternion.
        let qdot = q * Quaternion::new(0.0, w.x, w.y, w.z) * 0.5;
        let mut d = [0.0; STATE_LEN];
        d[0..3].copy_from_slice(v.as_slice());
        d[3..6].copy_from_slice(acc.as_slice());
        d[6] = qdot.w;
        d[7] = qdot.i;
        d[8] = qdot.j;
        d[9] = qdot.k;
        d[10..13].copy_from_slice(wdot.as_slice());
        for i in 0..4 {
            d[13 + i] = (cmd[i] - motors[i]) / self.motor_tau_s;
        }
        d
    }
}

/// Applies the ground (z = 0): a state below it is put on it, at rest and level with its heading
/// kept. Returns true when the state touches the ground.
pub fn ground_contact(s: &mut QuadState) -> bool {
    if s.p.z > 0.0 {
        return false;
    }
    s.p.z = 0.0;
    s.v = Vector3::zeros();
    s.w = Vector3::zeros();
    let b1 = s.q * Vector3::x();
    let yaw = b1.y.atan2(b1.x);
    s.q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn allocation_inverts_the_mixer_inside_limits() {
        let p = QuadParams::default();
        let u = Wrench {
            thrust: 20.0,
            torque: Vector3::new(0.1, -0.2, 0.03),
        };
        let back = p.wrench(&p.allocate(&u));
        assert!((back.thrust - u.thrust).abs() < 1e-12);
        assert!((back.torque - u.torque).norm() < 1e-12);
    }

    #[test]
    fn allocation_saturates() {
        let p = QuadParams::default();
        let f = p.allocate(&Wrench {
            thrust: 100.0,
            torque: Vector3::zeros(),
        });
        assert!(f.iter().all(|&fi| fi == p.motor_max_n));
        let f = p.allocate(&Wrench {
            thrust: -5.0,
            torque: Vector3::zeros(),
        });
        assert!(f.iter().all(|&fi| fi == 0.0));
    }

    #[test]
    fn hover_thrust_gives_zero_acceleration_and_free_fall_gives_g() {
        let p = QuadParams::default();
        let mut s = QuadState::at_rest([0.0, 0.0, 5.0]);
        let hover = p.mass_kg * p.g / 4.0;
        s.motors = [hover; 4];
        let d = p.derivative(&s.to_vec(), &[hover; 4], &Vector3::zeros());
        assert!(d[3..6].iter().all(|a| a.abs() < 1e-12), "{:?}", &d[3..6]);
        s.motors = [0.0; 4];
        let d = p.derivative(&s.to_vec(), &[0.0; 4], &Vector3::zeros());
        assert!((d[5] + p.g).abs() < 1e-12);
    }
}

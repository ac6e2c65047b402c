//! What every simulated body offers the fixed-step driver, and the driver itself: integrate at the
//! internal rate, and sample the truth at the sensor's instants by cubic Hermite interpolation
//! between integration steps (positions from positions and velocities; orientations by
//! normalized linear interpolation).

use super::{Pose, SimError};

/// Kinematic state of a body at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kin {
    /// Position, m, `map`.
    pub p: [f64; 3],
    /// Velocity, m/s, `map`.
    pub v: [f64; 3],
    /// Orientation body→`map` as a unit quaternion `[x, y, z, w]` (ROS order).
    pub q: [f64; 4],
}

/// A body the driver can step.
pub trait Body {
    /// The current kinematic state.
    fn kin(&self) -> Kin;
    /// Advances from time `t` (s) by `h` s. Returns `Ok(false)` when the body's flight has ended
    /// during this step (it hit the ground): that step is not sampled and the run stops.
    fn step(&mut self, t: f64, h: f64) -> Result<bool, SimError>;
}

/// Integrates `body` over `[0, duration_s]` with step `h` and samples it at `ticks_ns` (ns after
/// the start, increasing). Returns the truth poses (stamps are `t0_ns + tick`) and the time the
/// run actually ended (earlier than `duration_s` if the body hit the ground).
pub fn run(
    body: &mut dyn Body,
    duration_s: f64,
    h: f64,
    ticks_ns: &[i64],
    t0_ns: i64,
) -> Result<(Vec<Pose>, f64), SimError> {
    // The tolerance keeps 30 s / 1 ms from becoming 30 001 steps.
    let n_steps = (duration_s / h - 1e-9).ceil().max(0.0) as u64;
    let mut out = Vec::with_capacity(ticks_ns.len());
    let mut next = 0usize;
    let mut prev = body.kin();
    let mut t_end = 0.0;
    for k in 0..n_steps {
        let t0 = k as f64 * h;
        let t1 = ((k + 1) as f64 * h).min(duration_s);
        let h_k = t1 - t0;
        if h_k <= 0.0 {
            break;
        }
        let alive = body.step(t0, h_k)?;
        if !alive {
            break;
        }
        let cur = body.kin();
        if !(cur
            .p
            .iter()
            .chain(cur.v.iter())
            .chain(cur.q.iter())
            .all(|x| x.is_finite()))
        {
            return Err(SimError::Diverged { t_s: t1 });
        }
        let last = k + 1 == n_steps;
        // Compare instants in integer ns, so a tick at exactly the end is never lost to rounding.
        let t1_ns = (t1 * 1e9).round() as i64;
        while next < ticks_ns.len() {
            let tick = ticks_ns[next];
            if tick > t1_ns || (tick == t1_ns && !last) {
                break;
            }
            let s = ((tick as f64 * 1e-9 - t0) / h_k).clamp(0.0, 1.0);
            out.push(Pose {
                stamp_ns: t0_ns + tick,
                p: above_ground(hermite(&prev, &cur, s, h_k), &prev, &cur),
                q: nlerp(&prev.q, &cur.q, s),
            });
            next += 1;
        }
        prev = cur;
        t_end = t1;
    }
    Ok((out, t_end))
}

/// Every body lives above the ground z = 0: when both ends of a step are on or above it, the
/// cubic's tiny undershoot (at lift-off from rest, ~1e-7 m) is clipped.
fn above_ground(mut p: [f64; 3], a: &Kin, b: &Kin) -> [f64; 3] {
    if a.p[2] >= 0.0 && b.p[2] >= 0.0 {
        p[2] = p[2].max(0.0);
    }
    p
}

/// Cubic Hermite interpolation of position at fraction `s` of a step of `h` s.
fn hermite(a: &Kin, b: &Kin, s: f64, h: f64) -> [f64; 3] {
    let s2 = s * s;
    let s3 = s2 * s;
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    std::array::from_fn(|i| h00 * a.p[i] + h10 * h * a.v[i] + h01 * b.p[i] + h11 * h * b.v[i])
}

fn nlerp(a: &[f64; 4], b: &[f64; 4], s: f64) -> [f64; 4] {
    let dot: f64 = (0..4).map(|i| a[i] * b[i]).sum();
    let sign = if dot < 0.0 { -1.0 } else { 1.0 };
    let mut q = [0.0; 4];
    for i in 0..4 {
        q[i] = (1.0 - s) * a[i] + s * sign * b[i];
    }
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    q.map(|x| x / n)
}

//! The position sensor: when it samples (rate plus timing jitter), and what it reports (Gaussian
//! noise, dropouts, occasional outliers). All randomness comes from the seeded generators handed
//! in, and every sample draws the same random numbers whatever the settings, so changing, say, the
//! noise level never moves the dropouts.

use super::{Pose, SimError};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Sensor settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorConfig {
    /// Nominal sampling rate, Hz (> 0).
    pub rate_hz: f64,
    /// Standard deviation of the sampling-instant jitter, s (clipped to ±40 % of the period, so
    /// samples stay in order). The stamp is the instant actually sampled: jitter makes the
    /// sampling non-uniform, as in the seed's Gazebo logs, but does not put error on the stamp.
    pub jitter_s: f64,
    /// Standard deviation of the Gaussian noise on each coordinate, m.
    pub noise_m: f64,
    /// Probability that a sample is lost, in `[0, 1)`.
    pub dropout_prob: f64,
    /// Probability that a delivered sample is an outlier, in `[0, 1]`.
    pub outlier_prob: f64,
    /// Size of an outlier: the sample is displaced by this distance (m) in a uniformly random
    /// direction, on top of the noise.
    pub outlier_m: f64,
}

impl Default for SensorConfig {
    /// 50 Hz (the seed's Gazebo logs run at ~20 ms), 2 ms jitter, 1 cm noise, 1 % dropouts,
    /// 0.2 % outliers of 0.5 m.
    fn default() -> Self {
        Self {
            rate_hz: 50.0,
            jitter_s: 0.002,
            noise_m: 0.01,
            dropout_prob: 0.01,
            outlier_prob: 0.002,
            outlier_m: 0.5,
        }
    }
}

/// What the sensor did to a run's samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SensorStats {
    /// Sampling instants (= truth samples).
    pub ticks: usize,
    /// Samples lost.
    pub dropped: usize,
    /// Delivered samples that are outliers.
    pub outliers: usize,
}

impl SensorConfig {
    /// Checks every field; a clear error names the first bad one.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad =
            |name: &'static str, reason: String| Err(SimError::InvalidOption { name, reason });
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= 1e6) {
            return bad(
                "rate_hz",
                format!("must be in (0, 1e6] Hz, got {}", self.rate_hz),
            );
        }
        if !(self.jitter_s.is_finite() && self.jitter_s >= 0.0) {
            return bad(
                "jitter_s",
                format!("must be finite and >= 0, got {}", self.jitter_s),
            );
        }
        if !(self.noise_m.is_finite() && self.noise_m >= 0.0) {
            return bad(
                "noise_m",
                format!("must be finite and >= 0, got {}", self.noise_m),
            );
        }
        if !(self.dropout_prob >= 0.0 && self.dropout_prob < 1.0) {
            return bad(
                "dropout_prob",
                format!("must be in [0, 1), got {}", self.dropout_prob),
            );
        }
        if !(self.outlier_prob >= 0.0 && self.outlier_prob <= 1.0) {
            return bad(
                "outlier_prob",
                format!("must be in [0, 1], got {}", self.outlier_prob),
            );
        }
        if !(self.outlier_m.is_finite() && self.outlier_m >= 0.0) {
            return bad(
                "outlier_m",
                format!("must be finite and >= 0, got {}", self.outlier_m),
            );
        }
        Ok(())
    }

    /// Sampling instants, ns after the start of the simulation, strictly increasing, all in
    /// `[0, duration_s]`.
    pub fn tick_times_ns(&self, duration_s: f64, rng: &mut ChaCha8Rng) -> Vec<i64> {
        let period = 1.0 / self.rate_hz;
        let limit = 0.4 * period;
        let end_ns = (duration_s * 1e9).round() as i64;
        let mut out = Vec::new();
        let mut k: u64 = 0;
        loop {
            let nominal = k as f64 * period;
            if nominal > duration_s + 1e-12 {
                break;
            }
            let z: f64 = StandardNormal.sample(rng);
            let jitter = (z * self.jitter_s).clamp(-limit, limit);
            let t_ns = ((nominal + jitter) * 1e9).round() as i64;
            let t_ns = t_ns.clamp(0, end_ns);
            if out.last().map_or(true, |&last| t_ns > last) {
                out.push(t_ns);
            }
            k += 1;
        }
        out
    }

    /// The measured poses from the true ones: drops, noise and outliers. Orientation is passed
    /// through unchanged (the sensor model is a position sensor).
    pub fn measure(&self, truth: &[Pose], rng: &mut ChaCha8Rng) -> (Vec<Pose>, SensorStats) {
        let mut out = Vec::with_capacity(truth.len());
        let mut stats = SensorStats {
            ticks: truth.len(),
            ..Default::default()
        };
        for t in truth {
            // Always draw the same numbers per sample (see the module docs).
            let u_drop: f64 = rng.gen();
            let u_out: f64 = rng.gen();
            let n: [f64; 3] = [
                StandardNormal.sample(rng),
                StandardNormal.sample(rng),
                StandardNormal.sample(rng),
            ];
            let cz: f64 = rng.gen_range(-1.0..=1.0);
            let az: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
            if u_drop < self.dropout_prob {
                stats.dropped += 1;
                continue;
            }
            let mut p = [
                t.p[0] + self.noise_m * n[0],
                t.p[1] + self.noise_m * n[1],
                t.p[2] + self.noise_m * n[2],
            ];
            if u_out < self.outlier_prob {
                stats.outliers += 1;
                let sz = (1.0 - cz * cz).max(0.0).sqrt();
                let d = [sz * az.cos(), sz * az.sin(), cz];
                for i in 0..3 {
                    p[i] += self.outlier_m * d[i];
                }
            }
            out.push(Pose {
                stamp_ns: t.stamp_ns,
                p,
                q: t.q,
            });
        }
        (out, stats)
    }
}

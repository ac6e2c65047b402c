//! Seeded wind: a steady mean plus discrete "1 − cos" gusts at Poisson-distributed onsets.
//!
//! A gust starting at `t0` with duration `T`, horizontal direction `d` and peak `U` adds
//! `d · U/2 · (1 − cos(2π (t − t0)/T))` (m/s, `map` frame) for `t ∈ [t0, t0 + T]` — the discrete
//! gust shape of the aviation standards (e.g. MIL-F-8785C). The wind enters the quadrotor through
//! its drag on the air-relative velocity.

use super::SimError;
use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// How the wind is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct WindConfig {
    /// Steady wind, m/s, `map`.
    pub mean: [f64; 3],
    /// Mean number of gusts per second (Poisson rate), 1/s.
    pub gust_rate_hz: f64,
    /// Largest gust peak, m/s (each gust's peak is uniform in `[0.5, 1] ×` this).
    pub gust_peak_mps: f64,
    /// Gust duration range `[min, max]`, s (uniform).
    pub gust_duration_s: [f64; 2],
}

impl Default for WindConfig {
    /// A breeze of 1.1 m/s (towards +x and +y), a gust of up to 4 m/s every 3 s on average, each
    /// 1–3 s long.
    fn default() -> Self {
        Self {
            mean: [1.0, 0.5, 0.0],
            gust_rate_hz: 0.33,
            gust_peak_mps: 4.0,
            gust_duration_s: [1.0, 3.0],
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
struct Gust {
    t0: f64,
    dur: f64,
    dir: [f64; 2],
    peak: f64,
}

/// A drawn wind field (uniform in space), a pure function of time.
#[derive(Clone, Debug, PartialEq)]
pub struct Wind {
    mean: Vector3<f64>,
    gusts: Vec<Gust>,
}

impl Wind {
    /// Still air.
    pub fn calm() -> Self {
        Self {
            mean: Vector3::zeros(),
            gusts: Vec::new(),
        }
    }

    /// Draws the gusts for `[0, duration_s]` from `rng`.
    pub fn draw(cfg: &WindConfig, duration_s: f64, rng: &mut ChaCha8Rng) -> Result<Self, SimError> {
        let ok = cfg.mean.iter().all(|v| v.is_finite())
            && cfg.gust_rate_hz.is_finite()
            && cfg.gust_rate_hz >= 0.0
            && cfg.gust_peak_mps.is_finite()
            && cfg.gust_peak_mps >= 0.0
            && cfg.gust_duration_s[0] > 0.0
            && cfg.gust_duration_s[1] >= cfg.gust_duration_s[0]
            && cfg.gust_duration_s[1].is_finite();
        if !ok {
            return Err(SimError::InvalidOption {
                name: "wind",
                reason: format!("{cfg:?}"),
            });
        }
        let mut gusts = Vec::new();
        if cfg.gust_rate_hz > 0.0 && duration_s.is_finite() {
            let mut t = 0.0;
            loop {
                let u: f64 = rng.gen_range(f64::EPSILON..1.0);
                t += -u.ln() / cfg.gust_rate_hz;
                if t > duration_s {
                    break;
                }
                let ang = rng.gen_range(0.0..std::f64::consts::TAU);
                let dur = rng.gen_range(cfg.gust_duration_s[0]..=cfg.gust_duration_s[1]);
                let peak = cfg.gust_peak_mps * rng.gen_range(0.5..=1.0);
                gusts.push(Gust {
                    t0: t,
                    dur,
                    dir: [ang.cos(), ang.sin()],
                    peak,
                });
            }
        }
        Ok(Self {
            mean: Vector3::from(cfg.mean),
            gusts,
        })
    }

    /// Air velocity at time `t` (s), m/s.
    pub fn at(&self, t: f64) -> Vector3<f64> {
        let mut w = self.mean;
        for g in &self.gusts {
            let x = t - g.t0;
            if x >= 0.0 && x <= g.dur {
                let s = 0.5 * g.peak * (1.0 - (std::f64::consts::TAU * x / g.dur).cos());
                w.x += g.dir[0] * s;
                w.y += g.dir[1] * s;
            }
        }
        w
    }

    /// Number of gusts drawn.
    pub fn gust_count(&self) -> usize {
        self.gusts.len()
    }
}

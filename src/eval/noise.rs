//! The thesis' measurement-noise model and smoothing (`src/utils_noise.py` of the seed).
//!
//! - Noise: Gaussian, standard deviation `level × mean over x, y, z of RMS(column)` (relative to
//!   the coordinates' magnitude, as sklearn's `mean_squared_error(x, 0, squared=False)` in the
//!   original), added to every coordinate. The seed draws it with numpy's global RNG seeded 100;
//!   we draw it with ChaCha8 seeded with the same number, so the noise has the same law and seed
//!   number but not numpy's exact stream (replicating numpy's Mersenne-Twister + polar Box–Muller
//!   stream is not attempted): 2 % figures differ from the thesis' by the luck of the draw.
//! - Smoothing: a centred 15-sample moving average (numpy `convolve(..., mode="same")`), with the
//!   first and last 7 samples left raw. It is applied to the whole series before the protocol, as
//!   the seed does — which means a window's last 7 samples were smoothed with samples from after
//!   the forecast time (a look-ahead the seed's scoring has and ours reproduces).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Mean over the three axes of the root-mean-square of each coordinate column.
pub fn mean_column_rms(p: &[[f64; 3]]) -> f64 {
    if p.is_empty() {
        return 0.0;
    }
    let n = p.len() as f64;
    (0..3)
        .map(|a| (p.iter().map(|v| v[a] * v[a]).sum::<f64>() / n).sqrt())
        .sum::<f64>()
        / 3.0
}

/// `p` plus Gaussian noise of std `level × mean_column_rms(p)`, drawn row by row (x, y, z) from
/// ChaCha8 seeded with `seed`. `level == 0` returns `p` unchanged.
pub fn add_noise(p: &[[f64; 3]], level: f64, seed: u64) -> Vec<[f64; 3]> {
    let sd = level * mean_column_rms(p);
    if !(sd > 0.0 && sd.is_finite()) {
        return p.to_vec();
    }
    let normal = Normal::new(0.0, sd).expect("finite positive sd");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    p.iter()
        .map(|v| {
            [
                v[0] + normal.sample(&mut rng),
                v[1] + normal.sample(&mut rng),
                v[2] + normal.sample(&mut rng),
            ]
        })
        .collect()
}

/// Centred moving average of `w` samples (odd), first and last `w / 2` samples left raw. Series
/// shorter than `w` are returned unchanged.
pub fn moving_average(p: &[[f64; 3]], w: usize) -> Vec<[f64; 3]> {
    let h = w / 2;
    let mut out = p.to_vec();
    if w < 2 || p.len() < w {
        return out;
    }
    for i in h..p.len() - h {
        let mut s = [0.0; 3];
        for v in &p[i - h..=i + h] {
            for a in 0..3 {
                s[a] += v[a];
            }
        }
        out[i] = s.map(|x| x / w as f64);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rms_and_noise_level() {
        let p: Vec<[f64; 3]> = (0..20000)
            .map(|i| [3.0, -4.0 * ((i % 2) as f64 * 2.0 - 1.0), 5.0])
            .collect();
        assert!((mean_column_rms(&p) - 4.0).abs() < 1e-12);
        let q = add_noise(&p, 0.02, 100);
        let var = q
            .iter()
            .zip(&p)
            .map(|(a, b)| (a[0] - b[0]).powi(2))
            .sum::<f64>()
            / p.len() as f64;
        assert!((var.sqrt() - 0.08).abs() < 0.004, "{}", var.sqrt());
        assert_eq!(add_noise(&p, 0.02, 100), q);
        assert_ne!(add_noise(&p, 0.02, 101), q);
        assert_eq!(add_noise(&p, 0.0, 100), p);
    }

    #[test]
    fn moving_average_keeps_edges_raw() {
        let p: Vec<[f64; 3]> = (0..20).map(|i| [(i * i) as f64, i as f64, 0.0]).collect();
        let m = moving_average(&p, 15);
        assert_eq!(&m[..7], &p[..7]);
        assert_eq!(&m[13..], &p[13..]);
        // mean of i^2 for i in 0..15 at index 7: (0+1+...+196)/15 = 1015/15
        assert!((m[7][0] - 1015.0 / 15.0).abs() < 1e-12);
        assert!((m[9][1] - 9.0).abs() < 1e-12);
    }
}

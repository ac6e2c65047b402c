//! The IMM filter and the online noise estimate on motions with a known answer, and the oracles'
//! grid search against their untuned methods.

use obstacle_forecaster::engine::baselines::{CvKalman, KalmanConfig};
use obstacle_forecaster::engine::imm::{Imm, ImmConfig};
use obstacle_forecaster::engine::meas_noise::NoiseEstimator;
use obstacle_forecaster::engine::{Forecast, ForecastRequest, Predictor, Sample, Status};

fn req() -> ForecastRequest {
    ForecastRequest {
        horizon_s: 2.0,
        dt_s: 0.05,
    }
}

/// Non-uniform stamps: steps of 10–30 ms from 0.
fn stamps(n: usize) -> Vec<f64> {
    let mut t = 0.0;
    (0..n)
        .map(|i| {
            let now = t;
            t += 0.01 + 0.02 * ((i * 7919 % 13) as f64 / 12.0);
            now
        })
        .collect()
}

/// Circle of radius 3 m at 0.8 rad/s in x-y at height 1 m.
fn circle(t: f64) -> [f64; 3] {
    let (s, c) = (0.8 * t).sin_cos();
    [3.0 * c, 3.0 * s, 1.0]
}

/// Euclidean error of forecast `f` at lead `lead` s against `truth`.
fn error_at(f: &Forecast, lead: f64, truth: impl Fn(f64) -> [f64; 3]) -> f64 {
    let k = f.t.iter().position(|&t| (t - f.t[0] + 0.05 - lead).abs() < 1e-9).unwrap();
    let tr = truth(f.t[k]);
    (0..3).map(|a| (f.median[k][a] - tr[a]).powi(2)).sum::<f64>().sqrt()
}

#[test]
fn imm_forecasts_a_noise_free_turn_and_beats_cv() {
    let mut imm = Imm::new(ImmConfig::default());
    let mut cv = CvKalman::new(KalmanConfig::cv());
    let ts = stamps(1500);
    let mut worst: f64 = 0.0;
    let (mut e_imm, mut e_cv) = (0.0, 0.0);
    for (i, &t) in ts.iter().enumerate() {
        imm.push(Sample::new(t, circle(t)));
        cv.push(Sample::new(t, circle(t)));
        if i > 500 && i % 50 == 0 {
            let (fi, fc) = (imm.forecast(&req()), cv.forecast(&req()));
            assert_eq!(fi.status, Status::Ok);
            let (a, b) = (error_at(&fi, 1.0, circle), error_at(&fc, 1.0, circle));
            println!("t {t:.2} imm {a:.4} cv {b:.4} mu {:?} w {:.4}", imm.mode_probabilities(), imm.turn_rate());
            worst = worst.max(a);
            e_imm += a;
            e_cv += b;
        }
    }
    println!("worst {worst} imm {e_imm} cv {e_cv}");
    assert!(worst < 0.02, "IMM error at 1 s up to {worst} m");
    assert!(e_imm < 0.1 * e_cv, "IMM {e_imm} vs CV {e_cv}");
}

//! The IMM filter and the online noise estimate on motions with a known answer, and the oracles'
//! grid search against their untuned methods.

use obstacle_forecaster::engine::baselines::{CvKalman, KalmanConfig};
use obstacle_forecaster::engine::imm::{Imm, ImmConfig};
use obstacle_forecaster::engine::meas_noise::NoiseEstimator;
use obstacle_forecaster::engine::{
    Forecast, ForecastRequest, Predictor, PredictorKind, Sample, Status,
};
use obstacle_forecaster::eval::methods::{Method, Oracle, Setup};
use obstacle_forecaster::eval::protocol::{Options, Protocol};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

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
    let k =
        f.t.iter()
            .position(|&t| (t - f.t[0] + 0.05 - lead).abs() < 1e-9)
            .unwrap();
    let tr = truth(f.t[k]);
    (0..3)
        .map(|a| (f.median[k][a] - tr[a]).powi(2))
        .sum::<f64>()
        .sqrt()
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
            worst = worst.max(a);
            e_imm += a;
            e_cv += b;
        }
    }
    // The turn model took over and found the turn rate.
    assert!(
        imm.mode_probabilities()[2] > 0.9,
        "{:?}",
        imm.mode_probabilities()
    );
    assert!((imm.turn_rate() - 0.8).abs() < 1e-3, "{}", imm.turn_rate());
    assert!(worst < 0.03, "IMM error at 1 s up to {worst} m");
    assert!(e_imm < 0.1 * e_cv, "IMM {e_imm} vs CV {e_cv}");
}

#[test]
fn imm_is_near_exact_on_a_noise_free_line_and_restarts_after_a_gap() {
    let v = [1.5, -0.7, 0.3];
    let at = |t: f64| [10.0 + v[0] * t, 20.0 + v[1] * t, -5.0 + v[2] * t];
    let mut imm = Imm::new(ImmConfig::default());
    let mut ts = stamps(400);
    // A 2-s gap (longer than the 1-s gap limit) in the middle.
    ts.iter_mut().skip(200).for_each(|t| *t += 2.0);
    for &t in &ts {
        imm.push(Sample::new(t, at(t)));
    }
    assert_eq!(imm.stats().gaps, 1);
    let f = imm.forecast(&req());
    assert_eq!(f.status, Status::Ok);
    assert!(f.is_finite());
    for (t, p) in f.t.iter().zip(&f.median) {
        let tr = at(*t);
        let e = (0..3).map(|a| (p[a] - tr[a]).powi(2)).sum::<f64>().sqrt();
        assert!(e < 2e-3, "error {e} at {t}");
    }
    // The band grows with lead time; its covariance holds the measurement variance at least.
    assert!(f.band90.windows(2).all(|w| w[1] > w[0]));
    assert!(f
        .cov
        .iter()
        .all(|c| (0..3).all(|a| c[a][a] >= imm.measurement_variance())));
}

#[test]
fn noise_estimate_recovers_a_known_level_on_a_curved_path() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for sd in [0.002, 0.01, 0.05] {
        let noise = Normal::new(0.0, sd).unwrap();
        let mut est = NoiseEstimator::new();
        for &t in &stamps(600) {
            let p = circle(t);
            let noisy = [0, 1, 2].map(|a| p[a] + noise.sample(&mut rng));
            est.push(&Sample::new(t, noisy), false);
        }
        let got = est.variance().unwrap().sqrt();
        assert!((got / sd - 1.0).abs() < 0.15, "sd {sd}: estimated {got}");
    }
    // Outliers (5 % of samples 1 m off) barely move the robust estimate.
    let noise = Normal::new(0.0, 0.01).unwrap();
    let mut est = NoiseEstimator::new();
    for (i, &t) in stamps(600).iter().enumerate() {
        let mut p = circle(t).map(|v| v + noise.sample(&mut rng));
        if i % 20 == 7 {
            p[0] += 1.0;
        }
        est.push(&Sample::new(t, p), false);
    }
    let got = est.variance().unwrap().sqrt();
    assert!((got / 0.01 - 1.0).abs() < 0.3, "with outliers: {got}");
}

#[test]
fn kalman_and_imm_use_the_estimate_above_their_floor() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let noise = Normal::new(0.0, 0.2).unwrap();
    let mut kf = CvKalman::new(KalmanConfig::cv());
    let mut imm = Imm::new(ImmConfig::default());
    for &t in &stamps(400) {
        let p = circle(t).map(|v| v + noise.sample(&mut rng));
        kf.push(Sample::new(t, p));
        imm.push(Sample::new(t, p));
    }
    for r in [kf.measurement_variance(), imm.measurement_variance()] {
        assert!((r.sqrt() / 0.2 - 1.0).abs() < 0.15, "{}", r.sqrt());
    }
    // Clean data: the floors.
    let mut kf = CvKalman::new(KalmanConfig::cv());
    for &t in &stamps(100) {
        kf.push(Sample::new(t, circle(t)));
    }
    assert_eq!(kf.measurement_variance(), KalmanConfig::cv().r);
}

#[test]
fn oracles_are_never_worse_than_their_untuned_methods() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/data/UAV_takeoff_circle.txt"
    );
    let tracks =
        obstacle_forecaster::eval::data::load(path, obstacle_forecaster::eval::data::TimeUnit::Ms)
            .unwrap();
    let engine = obstacle_forecaster::engine::config::EngineConfig::default();
    let setup = Setup {
        window_s: None,
        ..Setup::new(engine)
    };
    let pairs = [
        (PredictorKind::CvKf, Oracle::CvKf),
        (PredictorKind::CaKf, Oracle::CaKf),
        (PredictorKind::Imm, Oracle::Imm),
    ];
    let methods: Vec<Method> = pairs
        .iter()
        .flat_map(|&(a, b)| [Method::Predictor(a), Method::Oracle(b)])
        .collect();
    let rep = obstacle_forecaster::eval::evaluate(
        path,
        &tracks,
        &methods,
        Protocol::Horizon,
        &Options::default(),
        &setup,
        false,
    )
    .unwrap();
    for pair in rep.results.chunks(2) {
        let (plain, tuned) = (&pair[0], &pair[1]);
        assert!(plain.oracle.is_none() && tuned.oracle.is_some());
        assert_eq!(plain.summary.cycles, tuned.summary.cycles);
        let (a, b) = (plain.summary.ade_1.unwrap(), tuned.summary.ade_1.unwrap());
        assert!(b <= a, "{:?}: tuned {b} > untuned {a}", tuned.method);
    }
    // On this manoeuvring flight the grid finds better settings for the plain filters.
    assert!(rep.results[1].summary.ade_1 < rep.results[0].summary.ade_1);
}

#[test]
fn imm_keeps_its_output_finite_on_bad_and_absurd_input() {
    let mut imm = Imm::new(ImmConfig::default());
    assert_eq!(imm.forecast(&req()).status, Status::InsufficientData);
    imm.push(Sample::new(0.0, [0.0; 3]));
    assert!(matches!(
        imm.push(Sample::new(f64::NAN, [0.0; 3])),
        obstacle_forecaster::engine::PushOutcome::Rejected(_)
    ));
    assert!(matches!(
        imm.push(Sample::new(0.01, [f64::INFINITY, 0.0, 0.0])),
        obstacle_forecaster::engine::PushOutcome::Rejected(_)
    ));
    for i in 1..60 {
        let t = i as f64 * 0.01;
        let big = if i % 2 == 0 { 1e150 } else { -1e150 };
        imm.push(Sample::new(t, [big, 1e-300, big * t]));
        let f = imm.forecast(&req());
        assert!(f.is_finite(), "step {i}: {:?}", f.status);
    }
}

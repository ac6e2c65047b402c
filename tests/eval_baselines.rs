//! The baselines against motions they model exactly, and their bands.

use obstacle_forecaster::engine::baselines::{CaKalman, CvKalman, Hold, HoldConfig, KalmanConfig};
use obstacle_forecaster::engine::{ForecastRequest, Predictor, PushOutcome, Sample, Status};

fn req() -> ForecastRequest {
    ForecastRequest {
        horizon_s: 2.0,
        dt_s: 0.1,
    }
}

/// Non-uniform stamps: steps of 10–30 ms.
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

#[test]
fn cv_kalman_is_exact_on_constant_velocity() {
    let v = [1.5, -0.7, 0.3];
    let p0 = [10.0, 20.0, -5.0];
    let at = |t: f64| [p0[0] + v[0] * t, p0[1] + v[1] * t, p0[2] + v[2] * t];
    let mut kf = CvKalman::new(KalmanConfig::cv());
    let ts = stamps(400);
    for &t in &ts {
        assert_eq!(kf.push(Sample::new(t, at(t))), PushOutcome::Accepted);
    }
    let f = kf.forecast(&req());
    assert_eq!((f.status, f.len()), (Status::Ok, 20));
    let last = *ts.last().unwrap();
    for (k, (t, p)) in f.t.iter().zip(&f.median).enumerate() {
        assert!((t - (last + 0.1 * (k + 1) as f64)).abs() < 1e-12);
        let truth = at(*t);
        let e = (0..3)
            .map(|a| (p[a] - truth[a]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(e < 1e-6, "step {k}: error {e}");
    }
    // The band grows with lead time and is finite.
    assert!(f.is_finite());
    assert!(f.band90.windows(2).all(|w| w[1] > w[0]));
    assert!(f.band50.iter().zip(&f.band90).all(|(a, b)| a < b));
}

#[test]
fn ca_kalman_is_exact_on_ballistic_and_cv_is_not() {
    let g = 9.81;
    let at = |t: f64| [3.0 + 5.0 * t, 2.0 * t, 40.0 + 12.0 * t - 0.5 * g * t * t];
    let mut ca = CaKalman::new(KalmanConfig::ca());
    let mut cv = CvKalman::new(KalmanConfig::cv());
    let ts = stamps(200);
    for &t in &ts {
        ca.push(Sample::new(t, at(t)));
        cv.push(Sample::new(t, at(t)));
    }
    let last = *ts.last().unwrap();
    let err = |f: &obstacle_forecaster::engine::Forecast| {
        let p = f.median.last().unwrap();
        let tr = at(last + 2.0);
        (0..3).map(|a| (p[a] - tr[a]).powi(2)).sum::<f64>().sqrt()
    };
    let (fa, fv) = (ca.forecast(&req()), cv.forecast(&req()));
    assert!(err(&fa) < 1e-4, "CA error at 2 s: {}", err(&fa));
    // CV misses 0.5 g t² = 19.6 m at 2 s (minus what its velocity lag absorbs).
    assert!(err(&fv) > 10.0, "CV error at 2 s: {}", err(&fv));
}

#[test]
fn kalman_band_covers_about_90_percent_of_its_own_model() {
    // Random-walk-acceleration truth with the filter's own noise settings: the 90 % radius at
    // 0.5 s should hold roughly 90 % of the outcomes (planar motion: the 2-D quantile is used).
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let cfg = KalmanConfig::cv();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (dt, n) = (0.02, 2000);
    let acc = Normal::new(0.0, (cfg.q / dt).sqrt()).unwrap();
    let meas = Normal::new(0.0, cfg.r.sqrt()).unwrap();
    let (mut p, mut v) = ([0.0f64; 2], [1.0f64, 0.5]);
    let mut path = Vec::new();
    for i in 0..n {
        for a in 0..2 {
            let w = acc.sample(&mut rng);
            p[a] += v[a] * dt + 0.5 * w * dt * dt;
            v[a] += w * dt;
        }
        path.push((i as f64 * dt, p));
    }
    let noisy: Vec<Sample> = path
        .iter()
        .map(|(t, p)| {
            Sample::new(
                *t,
                [
                    p[0] + meas.sample(&mut rng),
                    p[1] + meas.sample(&mut rng),
                    0.0,
                ],
            )
        })
        .collect();
    let mut kf = CvKalman::new(cfg);
    let (mut inside, mut total) = (0, 0);
    let lead = 25; // 0.5 s
    for i in 0..n - lead {
        kf.push(noisy[i]);
        if i > 100 && i % 10 == 0 {
            let f = kf.forecast(&ForecastRequest {
                horizon_s: 0.5,
                dt_s: dt,
            });
            let k = f.len() - 1;
            let tr = noisy[i + lead].p;
            let e = ((f.median[k][0] - tr[0]).powi(2) + (f.median[k][1] - tr[1]).powi(2)).sqrt();
            inside += (e <= f.band90[k]) as usize;
            total += 1;
        }
    }
    let cov = inside as f64 / total as f64;
    assert!((0.8..=0.97).contains(&cov), "coverage {cov} over {total}");
}

#[test]
fn hold_and_gaps_and_bad_samples() {
    let mut h = Hold::new(HoldConfig::default());
    assert_eq!(h.forecast(&req()).status, Status::InsufficientData);
    h.push(Sample::new(0.0, [1.0, 1.0, 1.0]));
    h.push(Sample::new(0.1, [1.1, 1.0, 1.0]));
    assert!(matches!(
        h.push(Sample::new(f64::NAN, [0.0; 3])),
        PushOutcome::Rejected(_)
    ));
    let f = h.forecast(&req());
    assert!(f.median.iter().all(|p| *p == [1.1, 1.0, 1.0]));
    assert_eq!(h.stats().non_finite, 1);

    // A gap restarts the Kalman filter: no velocity carried across it.
    let mut kf = CvKalman::new(KalmanConfig::cv());
    for i in 0..50 {
        kf.push(Sample::new(
            i as f64 * 0.02,
            [i as f64 * 0.02 * 3.0, 0.0, 0.0],
        ));
    }
    assert_eq!(
        kf.push(Sample::new(100.0, [7.0, 7.0, 7.0])),
        PushOutcome::AcceptedAfterGap
    );
    let f = kf.forecast(&req());
    assert_eq!(f.status, Status::InsufficientData);
    assert!(f.median.iter().all(|p| *p == [7.0, 7.0, 7.0]));
    assert_eq!(kf.stats().gaps, 1);
}

#[test]
fn no_panic_on_degenerate_input() {
    let cases: Vec<Vec<Sample>> = vec![
        (0..5)
            .map(|i| Sample::new(i as f64 * 1e-6, [1e7, -1e7, 1e7]))
            .collect(),
        (0..50)
            .map(|i| Sample::new(i as f64 * 0.01, [0.0; 3]))
            .collect(),
        vec![Sample::new(0.0, [0.0; 3]), Sample::new(0.5, [1.0; 3])],
        (0..30)
            .map(|i| Sample::new(i as f64 * 0.01, [1e300 * (i % 2) as f64, 0.0, 0.0]))
            .collect(),
    ];
    for samples in cases {
        let mut ps: Vec<Box<dyn Predictor>> = vec![
            Box::new(CvKalman::new(KalmanConfig::cv())),
            Box::new(CaKalman::new(KalmanConfig::ca())),
            Box::new(Hold::new(HoldConfig::default())),
        ];
        for p in ps.iter_mut() {
            for s in &samples {
                p.push(*s);
            }
            let f = p.forecast(&req());
            assert_eq!(f.len(), 20, "{}", p.name());
            assert!(f.is_finite(), "{} not finite", p.name());
        }
    }
}

/// The Kalman and IMM filters, gated (their defaults) or not.
fn gated_filters(gate: bool) -> Vec<(&'static str, Box<dyn Predictor>)> {
    use obstacle_forecaster::engine::imm::{Imm, ImmConfig};
    let g = |on: bool, v: Option<f64>| if on { v } else { None };
    let cv = KalmanConfig::cv();
    let ca = KalmanConfig::ca();
    let imm = ImmConfig::default();
    vec![
        (
            "cv-kf",
            Box::new(CvKalman::new(KalmanConfig {
                gate: g(gate, cv.gate),
                ..cv
            })),
        ),
        (
            "ca-kf",
            Box::new(CaKalman::new(KalmanConfig {
                gate: g(gate, ca.gate),
                ..ca
            })),
        ),
        (
            "imm",
            Box::new(Imm::new(ImmConfig {
                gate: g(gate, imm.gate),
                ..imm
            })),
        ),
    ]
}

/// Largest distance over a forecast's steps from the line `at` (m).
fn miss(p: &mut dyn Predictor, t_last: f64, at: impl Fn(f64) -> [f64; 3]) -> f64 {
    let f = p.forecast(&req());
    f.median
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let q = at(t_last + (k + 1) as f64 * 0.1);
            (0..3).map(|a| (m[a] - q[a]).powi(2)).sum::<f64>().sqrt()
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_gate_skips_an_isolated_outlier_and_follows_a_jump_that_persists() {
    let at = |t: f64| [1.0 + 1.2 * t, -0.5 * t, 2.0];
    let ts = stamps(200);
    let n = ts.len();
    for gate in [true, false] {
        for (name, mut f) in gated_filters(gate) {
            // a 1 m outlier ten samples before the end, then the newest sample an outlier too
            for (i, &t) in ts.iter().enumerate() {
                let mut p = at(t);
                if i == n - 10 {
                    p[0] += 1.0;
                }
                f.push(Sample::new(t, p));
            }
            let before_last = miss(f.as_mut(), ts[n - 1], at);
            let mut q = at(ts[n - 1] + 0.02);
            q[1] += 1.0;
            f.push(Sample::new(ts[n - 1] + 0.02, q));
            let after_last = miss(f.as_mut(), ts[n - 1] + 0.02, at);
            if gate {
                assert!(before_last < 1e-3, "{name}: {before_last} m off the line");
                assert!(after_last < 1e-3, "{name}: {after_last} m off the line");
            } else {
                assert!(
                    before_last.max(after_last) > 0.05,
                    "{name}: ungated, the outliers should show ({before_last}, {after_last})"
                );
            }
        }
    }
    // a jump that persists: taken from its second sample on, the gated filters follow it as the
    // ungated ones do, one sample late
    let jump = |gate: bool| -> Vec<(&'static str, f64)> {
        gated_filters(gate)
            .into_iter()
            .map(|(name, mut f)| {
                for &t in &ts {
                    f.push(Sample::new(t, at(t)));
                }
                let t0 = ts[n - 1];
                for k in 1..=30 {
                    let t = t0 + 0.02 * k as f64;
                    let mut p = at(t);
                    p[2] += 1.0;
                    f.push(Sample::new(t, p));
                }
                (name, f.forecast(&req()).median[0][2])
            })
            .collect()
    };
    for ((name, z), (_, z_ungated)) in jump(true).into_iter().zip(jump(false)) {
        assert!(
            z > 2.5,
            "{name}: 0.6 s after the 1 m jump the forecast starts at z = {z}"
        );
        assert!(
            (z - z_ungated).abs() < 0.1,
            "{name}: gated z = {z}, ungated {z_ungated}"
        );
    }
}

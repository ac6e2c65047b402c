//! The state every method reports at a forecast's start (`Forecast::state`): finite, never a
//! zero covariance, the exact velocity of a noise-free line, a covariance that shrinks as more
//! samples support it, and the newest sample's position before there is a fit.

use obstacle_forecaster::engine::config::EngineConfig;
use obstacle_forecaster::engine::state::{PRIOR_SD_M, PRIOR_SPEED_SD_MPS};
use obstacle_forecaster::engine::{build, Forecast, ForecastRequest, Sample};

const METHODS: &[&str] = &["wsindy", "sindy", "esindy", "hold", "cv-kf", "ca-kf", "imm"];
/// The methods whose state is the least-squares line over the recent samples.
const LINE_METHODS: &[&str] = &["wsindy", "sindy", "esindy", "hold"];

const REQ: ForecastRequest = ForecastRequest {
    horizon_s: 1.0,
    dt_s: 0.1,
};

/// The forecast of `method` after `samples`.
fn forecast(method: &str, samples: &[Sample]) -> Forecast {
    let mut p = build(method.parse().unwrap(), &EngineConfig::default()).unwrap();
    for s in samples {
        p.push(*s);
    }
    p.forecast(&REQ)
}

/// `p = (1 + 2 t, −1 + 0.5 t, 3)` at `rate_hz` for `span_s`, with ±`noise` m on x and y
/// (a fixed pseudo-random sign pattern).
fn line(rate_hz: f64, span_s: f64, noise: f64) -> Vec<Sample> {
    let n = (span_s * rate_hz) as usize;
    (0..=n)
        .map(|k| {
            let t = k as f64 / rate_hz;
            let e = |salt: usize| {
                noise
                    * if (k * 2_654_435_761 + salt) % 7 < 3 {
                        1.0
                    } else {
                        -1.0
                    }
            };
            Sample::new(t, [1.0 + 2.0 * t + e(0), -1.0 + 0.5 * t + e(3), 3.0])
        })
        .collect()
}

fn never_zero(f: &Forecast, what: &str) {
    assert!(
        f.state.p.iter().chain(&f.state.v).all(|x| x.is_finite()),
        "{what}: {:?}",
        f.state
    );
    assert!(
        f.state.cov.iter().flatten().all(|x| x.is_finite()),
        "{what}"
    );
    assert!(
        (0..6).all(|i| f.state.cov[i][i] > 0.0),
        "{what}: {:?}",
        f.state.cov
    );
    assert!(
        f.cov.iter().all(|c| (0..3).all(|i| c[i][i] > 0.0)),
        "{what}: {:?}",
        f.cov
    );
    for i in 0..6 {
        for j in 0..6 {
            let (a, b) = (f.state.cov[i][j], f.state.cov[j][i]);
            assert!(
                (a - b).abs() <= 1e-9 * (1.0 + a.abs()),
                "{what}: not symmetric"
            );
        }
    }
}

#[test]
fn every_method_reports_a_finite_never_zero_state() {
    for m in METHODS {
        let none = forecast(m, &[]);
        never_zero(&none, &format!("{m}, no sample"));
        let one = forecast(m, &[Sample::new(5.0, [1.0, 2.0, 3.0])]);
        never_zero(&one, &format!("{m}, one sample"));
        assert_eq!(one.state.p, [1.0, 2.0, 3.0], "{m}");
        assert_eq!(one.state.v, [0.0; 3], "{m}");
        assert_eq!(one.state.cov[0][0], PRIOR_SD_M * PRIOR_SD_M, "{m}");
        assert_eq!(one.state.cov[3][3], PRIOR_SPEED_SD_MPS.powi(2), "{m}");
        let noisy = forecast(m, &line(50.0, 3.0, 0.01));
        never_zero(&noisy, &format!("{m}, noisy line"));
        // the state is at the newest sample: close to the line there
        let (p, v) = (noisy.state.p, noisy.state.v);
        assert!(
            (p[0] - 7.0).abs() < 0.05 && (p[1] - 0.5).abs() < 0.05,
            "{m}: {p:?}"
        );
        assert!(
            (v[0] - 2.0).abs() < 0.3 && (v[1] - 0.5).abs() < 0.3,
            "{m}: {v:?}"
        );
    }
}

#[test]
fn a_noise_free_line_gives_its_exact_velocity() {
    for m in LINE_METHODS {
        let f = forecast(m, &line(20.0, 2.0, 0.0));
        let (p, v) = (f.state.p, f.state.v);
        assert!(
            (v[0] - 2.0).abs() < 1e-9 && (v[1] - 0.5).abs() < 1e-9,
            "{m}: {v:?}"
        );
        assert!(v[2].abs() < 1e-9, "{m}: {v:?}");
        assert!(
            (p[0] - 5.0).abs() < 1e-9 && (p[1] + 0.0).abs() < 1e-9,
            "{m}: {p:?}"
        );
        never_zero(&f, m);
    }
    // the Kalman filters converge to it
    for m in ["cv-kf", "ca-kf", "imm"] {
        let f = forecast(m, &line(20.0, 2.0, 0.0));
        assert!((f.state.v[0] - 2.0).abs() < 0.05, "{m}: {:?}", f.state.v);
    }
}

#[test]
fn the_covariance_shrinks_with_more_samples() {
    // the same noisy line sampled ever faster: more samples in the same span
    for m in METHODS {
        let var: Vec<(f64, f64)> = [10.0, 40.0, 160.0]
            .iter()
            .map(|&hz| {
                let f = forecast(m, &line(hz, 3.0, 0.02));
                (f.state.cov[0][0], f.state.cov[3][3])
            })
            .collect();
        assert!(
            var.windows(2).all(|w| w[1].0 < w[0].0 && w[1].1 < w[0].1),
            "{m}: {var:?}"
        );
    }
}

//! Bad inputs and adversarial windows: every forecast exists, has the requested length and is
//! finite; bad samples are rejected and counted; gaps restart the history.

use obstacle_forecaster::engine::config::EngineConfig;
use obstacle_forecaster::engine::{build, ForecastRequest, PushOutcome, Rejection, Sample, Status};
use proptest::prelude::*;

const REQ: ForecastRequest = ForecastRequest {
    horizon_s: 2.0,
    dt_s: 0.1,
};

fn check(f: &obstacle_forecaster::engine::Forecast) {
    assert_eq!(f.len(), 20);
    assert!(f.is_finite(), "{f:?}");
    assert!(f.t.windows(2).all(|w| w[1] > w[0]));
    assert_eq!(f.median.len(), 20);
    assert_eq!(f.band90.len(), 20);
    assert!(f
        .band90
        .iter()
        .zip(&f.band50)
        .all(|(a, b)| a >= b && *b >= 0.0));
    // no covariance is zero: every step's and the state's
    assert!(
        f.cov.iter().all(|c| (0..3).all(|i| c[i][i] > 0.0)),
        "{:?}",
        f.cov
    );
    assert!((0..6).all(|i| f.state.cov[i][i] > 0.0), "{:?}", f.state);
}

#[test]
fn bad_samples_are_rejected_and_counted() {
    for method in ["wsindy", "sindy", "esindy"] {
        let mut p = build(method.parse().unwrap(), &EngineConfig::default()).unwrap();
        assert_eq!(
            p.push(Sample::new(0.0, [1.0, 2.0, 3.0])),
            PushOutcome::Accepted
        );
        assert_eq!(
            p.push(Sample::new(f64::NAN, [0.0; 3])),
            PushOutcome::Rejected(Rejection::NonFinite)
        );
        assert_eq!(
            p.push(Sample::new(0.1, [f64::INFINITY, 0.0, 0.0])),
            PushOutcome::Rejected(Rejection::NonFinite)
        );
        assert_eq!(
            p.push(Sample::new(0.1, [0.0, f64::NEG_INFINITY, 0.0])),
            PushOutcome::Rejected(Rejection::NonFinite)
        );
        assert_eq!(
            p.push(Sample::new(0.0, [1.0; 3])),
            PushOutcome::Rejected(Rejection::DuplicateTime)
        );
        assert_eq!(
            p.push(Sample::new(-1.0, [1.0; 3])),
            PushOutcome::Rejected(Rejection::BackwardsTime)
        );
        let st = p.stats();
        assert_eq!(
            (
                st.accepted,
                st.non_finite,
                st.duplicate_time,
                st.backwards_time
            ),
            (1, 3, 1, 1)
        );
        // one sample: the last position is held
        let f = p.forecast(&REQ);
        check(&f);
        assert_eq!(f.status, Status::InsufficientData);
        assert!(f.median.iter().all(|q| *q == [1.0, 2.0, 3.0]));
    }
}

#[test]
fn no_sample_gives_a_finite_forecast() {
    let mut p = build("wsindy".parse().unwrap(), &EngineConfig::default()).unwrap();
    let f = p.forecast(&REQ);
    check(&f);
    assert_eq!(f.status, Status::InsufficientData);
}

#[test]
fn gap_restarts_the_history() {
    let cfg = EngineConfig {
        gap_s: 0.5,
        ..EngineConfig::default()
    };
    let mut p = build("wsindy".parse().unwrap(), &cfg).unwrap();
    for i in 0..100 {
        p.push(Sample::new(i as f64 * 0.02, [i as f64 * 0.02, 0.0, 0.0]));
    }
    assert!(p.forecast(&REQ).window_samples > 20);
    assert_eq!(
        p.push(Sample::new(10.0, [5.0, 5.0, 5.0])),
        PushOutcome::AcceptedAfterGap
    );
    assert_eq!(p.stats().gaps, 1);
    let f = p.forecast(&REQ);
    check(&f);
    assert_eq!(f.window_samples, 1, "a window never spans a gap");
    assert_eq!(f.status, Status::InsufficientData);
    p.push(Sample::new(10.1, [5.1, 5.0, 5.0]));
    let f = p.forecast(&REQ);
    assert_eq!(
        f.status,
        Status::Fallback(obstacle_forecaster::engine::FallbackKind::ConstantVelocity)
    );
    assert!(
        (f.median[9][0] - 6.1).abs() < 1e-9,
        "CV through two samples: {:?}",
        f.median[9]
    );
}

#[test]
fn a_long_run_stays_finite_and_bounded() {
    // a UAV-like path with a turn, forecasts every 0.1 s: the engine scores itself as it goes
    let mut p = build("wsindy".parse().unwrap(), &EngineConfig::default()).unwrap();
    let mut t: f64 = 0.0;
    let mut k = 0u32;
    let mut oks = 0;
    while t < 20.0 {
        let pos = if t < 8.0 {
            [t, 0.0, 2.0]
        } else {
            [
                8.0 + 3.0 * (t - 8.0).sin(),
                3.0 - 3.0 * (t - 8.0).cos(),
                2.0,
            ]
        };
        p.push(Sample::new(t, pos));
        k += 1;
        t += 0.02 + 0.01 * ((k * 37) % 5) as f64 / 5.0;
        if k % 5 == 0 {
            let f = p.forecast(&REQ);
            check(&f);
            if f.status == Status::Ok {
                oks += 1;
            }
        }
    }
    assert!(oks > 0, "the model is used at least sometimes");
}

fn window_strategy() -> impl Strategy<Value = Vec<Sample>> {
    let kind = 0..6u8;
    (kind, 2usize..120, any::<u64>()).prop_map(|(kind, n, seed)| {
        let mut s = Vec::with_capacity(n);
        let mut r = seed | 1;
        let mut rnd = move || {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            (r >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut t = 1000.0 * rnd();
        for i in 0..n {
            let step = match kind {
                4 => 1e-6,
                _ => 0.001 + 0.15 * rnd(),
            };
            t += step;
            let p = match kind {
                0 => [
                    rnd() * 100.0 - 50.0,
                    rnd() * 100.0 - 50.0,
                    rnd() * 100.0 - 50.0,
                ], // random
                1 => [3.0, -2.0, 7.0], // constant
                2 => {
                    let a = i as f64;
                    [a, 2.0 * a, -a]
                } // collinear
                3 => [1e7 + t, 1e7 - 0.5 * t * t, 1e7 + rnd() * 0.01], // 1e7 m
                4 => [t.sin(), t.cos(), 0.0], // 1e-6 s steps
                _ => [if rnd() < 0.1 { 1e6 } else { 0.0 }, rnd(), 0.0], // outliers
            };
            s.push(Sample::new(t, p));
        }
        s
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]
    #[test]
    fn adversarial_windows_never_panic_and_stay_finite(s in window_strategy(), m in 0usize..3) {
        let method = ["wsindy", "sindy", "esindy"][m];
        let cfg = EngineConfig { ensemble_members: 5, ..EngineConfig::default() };
        let mut p = build(method.parse().unwrap(), &cfg).unwrap();
        for x in &s {
            p.push(*x);
        }
        let f = p.forecast(&REQ);
        check(&f);
        let f = p.forecast(&ForecastRequest { horizon_s: 0.5, dt_s: 0.05 });
        prop_assert_eq!(f.len(), 10);
        prop_assert!(f.is_finite());
    }
}

/// Single-sample outliers (a tracker glitch of 0.5 m) in the window, one of them the newest
/// sample, are left out of the fits: the forecast stays close to the one without them, where
/// with the gate off they pull it far away.
#[test]
fn outlier_samples_are_left_out_of_the_fits() {
    use obstacle_forecaster::engine::forecaster::{candidates, Method};
    use obstacle_forecaster::engine::library::Library;
    let cfg = EngineConfig {
        window_min_s: 1.0,
        window_max_s: 1.0,
        ..EngineConfig::default()
    };
    let lib = Library::new(cfg.coupling, cfg.poly_degree);
    // a 50 Hz ballistic arc with 5 mm deterministic pseudo-noise
    let clean: Vec<Sample> = (0..51)
        .map(|k| {
            let t = k as f64 * 0.02;
            let e = 5e-3 * ((((k * 7919) % 17) as f64 / 17.0) - 0.5);
            Sample::new(t, [8.0 * t + e, 1.0 - e, 2.0 + 6.0 * t - 4.905 * t * t + e])
        })
        .collect();
    let mut dirty = clean.clone();
    dirty[20].p[0] += 0.5;
    dirty[50].p[2] -= 0.5;
    let end = |s: &[Sample], cfg: &EngineConfig| {
        let c = candidates(s, cfg, &lib, Method::Weak, &REQ);
        let m = c.model.as_ref().expect("a model");
        (m.median[9], c.outliers)
    };
    let dist = |a: [f64; 3], b: [f64; 3]| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt();
    let (ref_p, n0) = end(&clean, &cfg);
    let (p, n) = end(&dirty, &cfg);
    let off = EngineConfig {
        outlier_gate: 0.0,
        ..cfg.clone()
    };
    let (q, _) = end(&dirty, &off);
    println!(
        "1 s point moved by {:.4} m with the gate, {:.4} m without",
        dist(p, ref_p),
        dist(q, ref_p)
    );
    assert_eq!((n0, n), (0, 2));
    assert!(dist(p, ref_p) < 0.03, "{}", dist(p, ref_p));
    assert!(dist(q, ref_p) > 5.0 * dist(p, ref_p).max(0.01));
}

/// At the `min_samples` floor (10 Hz: the window holds just 12 samples), an outlier left out of
/// the fits must not leave too few samples for the model: the forecaster takes one more sample
/// from the history instead.
#[test]
fn an_outlier_at_the_sample_floor_does_not_switch_the_model_off() {
    let cfg = EngineConfig::default();
    let mut p = build("wsindy".parse().unwrap(), &cfg).unwrap();
    for k in 0..30 {
        let t = k as f64 * 0.1;
        let mut q = [4.0 * t, -1.0, 1.0 + 5.0 * t - 4.905 * t * t];
        if k == 27 {
            q[0] += 1.5;
        }
        p.push(Sample::new(t, q));
    }
    let f = p.forecast(&REQ);
    check(&f);
    println!("{:?}, {} samples", f.status, f.window_samples);
    assert_eq!(f.window_samples, cfg.min_samples);
    assert_eq!(f.status, Status::Ok);
}

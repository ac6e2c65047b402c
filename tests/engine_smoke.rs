//! Smoke test of the engine through the public Predictor interface.
use obstacle_forecaster::engine::config::EngineConfig;
use obstacle_forecaster::engine::{build, ForecastRequest, Sample, Status};

#[test]
fn ballistic_forecast_through_build() {
    let cfg = EngineConfig::default();
    let mut p = build("wsindy".parse().unwrap(), &cfg).unwrap();
    assert_eq!(p.name(), "wsindy");
    let req = ForecastRequest {
        horizon_s: 2.0,
        dt_s: 0.1,
    };
    let truth = |t: f64| {
        [
            30.0 + 34.64 * t,
            40.0 + 20.0 * t - 4.905 * t * t,
            60.0 + 34.64 * t - 4.905 * t * t,
        ]
    };
    let mut t = 0.0;
    let mut k = 0u32;
    while t < 3.0 {
        p.push(Sample::new(t, truth(t)));
        k += 1;
        t += 0.03 + 0.02 * ((k * 7919) % 11) as f64 / 11.0;
    }
    let f = p.forecast(&req);
    assert_eq!(f.len(), 20);
    assert!(f.is_finite());
    assert_eq!(f.status, Status::Ok, "{:?}", f.status);
    let last_t = f.t[0] - 0.1;
    for (tk, pk) in f.t.iter().zip(&f.median) {
        let want = truth(*tk);
        for i in 0..3 {
            assert!(
                (pk[i] - want[i]).abs() < 1e-6,
                "t={tk} (from {last_t}) {pk:?} vs {want:?}"
            );
        }
    }
    println!("{}", f.model.unwrap().equations());
    assert!("nope"
        .parse::<obstacle_forecaster::engine::PredictorKind>()
        .is_err());
}

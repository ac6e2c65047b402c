// The refit benchmark's window, shared by benches/refit.rs and examples/refit_breakdown.rs
// (`include!`d): a noisy helix, 300 samples with non-uniform 10–30 ms steps, 6 s long.

/// The window (deterministic generator and seed).
fn window() -> Vec<Sample> {
    let mut s = Vec::with_capacity(300);
    let mut t = 0.0;
    let mut k: u64 = 12345;
    let mut rnd = || {
        k = k
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (k >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..300 {
        t += 0.01 + 0.02 * rnd();
        let noise = [rnd() - 0.5, rnd() - 0.5, rnd() - 0.5];
        let p = helix_at(t).p;
        s.push(Sample::new(t, std::array::from_fn(|a| p[a] + 0.02 * noise[a])));
    }
    s
}

/// The window's helix at time `t`, s, without noise (the samples that follow the window).
fn helix_at(t: f64) -> Sample {
    Sample::new(
        t,
        [5.0 * (0.8 * t).cos(), 5.0 * (0.8 * t).sin(), 10.0 + 0.5 * t],
    )
}

/// A forecaster with the default window ladder fed `window()` with a 2 s / 0.1 s forecast every
/// 0.1 s (so that every rung has a score): the ladder's steady state, and that request.
#[allow(dead_code)]
fn ladder_in_steady_state() -> (
    obstacle_forecaster::engine::forecaster::Forecaster,
    ForecastRequest,
) {
    use obstacle_forecaster::engine::Predictor;
    let s = window();
    let req = ForecastRequest {
        horizon_s: 2.0,
        dt_s: 0.1,
    };
    let mut f = obstacle_forecaster::engine::forecaster::Forecaster::new(
        obstacle_forecaster::engine::config::EngineConfig::default(),
        obstacle_forecaster::engine::forecaster::Method::Weak,
    )
    .expect("default config");
    let mut next = s[0].t + 1.0;
    for x in &s {
        f.push(*x);
        if x.t >= next {
            f.forecast(&req);
            next += 0.1;
        }
    }
    (f, req)
}

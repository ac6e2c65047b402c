//! One full refit of the weak-SINDy engine: weak system, the 55-pair (τ, ν) AICc grid, the
//! 20-member bragging ensemble and a 2 s forecast (0.1 s steps) of every member, on a 300-sample
//! 3-D window (a noisy helix with non-uniform stamps, ~20 ms median step, 6 s long).
//!
//! `ladder_refit_300_samples`: one `Forecaster::forecast` with the default window ladder on the
//! same window (every rung the 6 s history spans fitted, the best-scored one with the ensemble), in
//! steady state (rung scores exist).
//!
//! `ladder_forecast_installed_300_samples`: one `Predictor::forecast_installed` there — the forecast
//! from the models installed by the last identification, without identifying (the part of a refit
//! on the node's latency path).
//!
//! `ladder_push_one_sample`: one `Predictor::push` of the next sample of the same helix into that
//! forecaster (20 ms steps), with a `forecast_installed` every fifth sample and an identification
//! every fiftieth outside the timing (the node's 50 Hz input and 10 Hz forecasts): the per-sample
//! work on the node's input path (IMM filters, history, scorers, bands).
//!
//! Run: `cargo bench --bench refit`; `OBSTACLE_FORECASTER_SIMD=avx2 cargo bench --bench refit` takes
//! the AVX2 path on an AVX-512 CPU, `OBSTACLE_FORECASTER_SIMD=scalar` the portable one (`engine::simd`).
//! On a shared machine count instructions instead (`examples/ladder_profile.rs`).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use obstacle_forecaster::engine::config::EngineConfig;
use obstacle_forecaster::engine::forecaster::{candidates, Method};
use obstacle_forecaster::engine::library::Library;
use obstacle_forecaster::engine::{ForecastRequest, Predictor, Sample};

include!("common/refit_window.rs");

fn refit(c: &mut Criterion) {
    let s = window();
    let cfg = EngineConfig {
        window_min_s: 10.0,
        window_max_s: 10.0,
        ..EngineConfig::default()
    };
    assert_eq!(cfg.tau_grid().len() * cfg.nu_grid.len(), 55);
    assert_eq!(cfg.ensemble_members, 20);
    let lib = Library::new(cfg.coupling, cfg.poly_degree);
    let req = ForecastRequest {
        horizon_s: 2.0,
        dt_s: 0.1,
    };
    let cand = candidates(&s, &cfg, &lib, Method::Weak, &req);
    let m = cand.model.as_ref().expect("the helix window gives a model");
    assert_eq!(m.members.len(), 20, "every member simulated");
    assert_eq!(m.median.len(), 20);
    c.bench_function("refit_300_samples_55_pairs_20_members_2s", |b| {
        b.iter(|| candidates(black_box(&s), &cfg, &lib, Method::Weak, &req))
    });
}

fn ladder_refit(c: &mut Criterion) {
    let (mut f, req) = ladder_in_steady_state();
    c.bench_function("ladder_refit_300_samples", |b| {
        b.iter(|| f.forecast(black_box(&req)))
    });
}

fn ladder_forecast_installed(c: &mut Criterion) {
    let (mut f, req) = ladder_in_steady_state();
    let job = f.identification().expect("the forecaster identifies");
    f.install(job.run());
    let fc = f.forecast_installed(&req);
    assert!(fc.model.is_some(), "the installed model is forecast");
    c.bench_function("ladder_forecast_installed_300_samples", |b| {
        b.iter(|| f.forecast_installed(black_box(&req)))
    });
}

fn ladder_push(c: &mut Criterion) {
    let (mut f, req) = ladder_in_steady_state();
    let mut t = window().last().expect("a window").t;
    let mut k = 0u64;
    c.bench_function("ladder_push_one_sample", |b| {
        b.iter_custom(|iters| {
            let mut spent = std::time::Duration::ZERO;
            for _ in 0..iters {
                k += 1;
                t += 0.02;
                let s = helix_at(t);
                let start = std::time::Instant::now();
                black_box(f.push(black_box(s)));
                spent += start.elapsed();
                if k % 50 == 0 {
                    let job = f.identification().expect("the forecaster identifies");
                    f.install(job.run());
                }
                if k % 5 == 0 {
                    black_box(f.forecast_installed(&req));
                }
            }
            spent
        })
    });
}

criterion_group!(
    benches,
    refit,
    ladder_refit,
    ladder_forecast_installed,
    ladder_push
);
criterion_main!(benches);

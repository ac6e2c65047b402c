//! One full refit of the weak-SINDy engine: weak system, the 55-pair (τ, ν) AICc grid, the
//! 20-member bragging ensemble and a 2 s forecast (0.1 s steps) of every member, on a 300-sample
//! 3-D window (a noisy helix with non-uniform stamps, ~20 ms median step, 6 s long).
//!
//! Run: `cargo bench --bench refit`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use obstacle_forecaster::engine::config::EngineConfig;
use obstacle_forecaster::engine::forecaster::{candidates, Method};
use obstacle_forecaster::engine::library::Library;
use obstacle_forecaster::engine::{ForecastRequest, Sample};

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

criterion_group!(benches, refit);
criterion_main!(benches);

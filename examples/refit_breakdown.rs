//! Where one refit's time and allocations go, on the window of `benches/refit.rs` (300 samples,
//! 6 s, noisy helix): the weak system, the AICc selection, the 20-member ensemble and the whole
//! `candidates` call (which adds refinement, initial state and member forecasts), and the first
//! (cold) call of the process.
//!
//! Run: `cargo run --release --example refit_breakdown`. Times are the fastest of 10 batches (a
//! shared machine varies by ±30 %); `cargo bench --bench refit` is the number to quote. Allocation counts are exact.

use obstacle_forecaster::engine::config::EngineConfig;
use obstacle_forecaster::engine::ensemble::{self, EnsembleSettings};
use obstacle_forecaster::engine::forecaster::{candidates, Method};
use obstacle_forecaster::engine::library::Library;
use obstacle_forecaster::engine::weak::{self, WeakSettings};
use obstacle_forecaster::engine::{select, ForecastRequest, Sample};
use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Counts allocations.
struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
}
#[global_allocator]
static A: Counting = Counting;

include!("../benches/common/refit_window.rs");

/// µs (the fastest of 10 batches, the least disturbed by other load) and allocations per call of
/// `f` over `reps` calls.
fn measure(reps: usize, mut f: impl FnMut()) -> (f64, f64) {
    let a0 = ALLOCS.load(Ordering::Relaxed);
    let batch = (reps / 10).max(1);
    let mut best = f64::INFINITY;
    for _ in 0..10 {
        let t0 = Instant::now();
        for _ in 0..batch {
            f();
        }
        best = best.min(t0.elapsed().as_secs_f64() / batch as f64 * 1e6);
    }
    let allocs = (ALLOCS.load(Ordering::Relaxed) - a0) as f64 / (10 * batch) as f64;
    (best, allocs)
}

fn main() {
    let s = window();
    let cfg = EngineConfig {
        window_min_s: 10.0,
        window_max_s: 10.0,
        ..EngineConfig::default()
    };
    let lib = Library::new(cfg.coupling, cfg.poly_degree);
    let req = ForecastRequest {
        horizon_s: 2.0,
        dt_s: 0.1,
    };
    // the first refit of a process runs on cold code and caches
    let t0 = Instant::now();
    black_box(candidates(&s, &cfg, &lib, Method::Weak, &req));
    let cold_us = t0.elapsed().as_secs_f64() * 1e6;
    let n = s.len();
    let t_ref = s[n - 1].t;
    // the same local frame as `candidates`: times relative to the newest stamp, positions to the mean
    let p_ref: [f64; 3] = std::array::from_fn(|i| s.iter().map(|q| q.p[i]).sum::<f64>() / n as f64);
    let tl: Vec<f64> = s.iter().map(|q| q.t - t_ref).collect();
    let pl: Vec<[f64; 3]> = s
        .iter()
        .map(|q| std::array::from_fn(|i| q.p[i] - p_ref[i]))
        .collect();
    let ws = WeakSettings::from_config(&cfg);
    let sys = weak::build(&s, p_ref, &lib, &ws).expect("weak system");
    let sel = select::select_sim(&sys, &tl, &pl, &lib, &cfg).expect("simulation selection");
    let es = EnsembleSettings::from_selection(&sel, &sys, &cfg, cfg.ensemble_members);
    let reps = 1000;
    let rows = [
        (
            "weak system",
            measure(reps, || {
                black_box(weak::build(&s, p_ref, &lib, &ws).ok());
            }),
        ),
        (
            "AICc selection",
            measure(reps, || {
                black_box(select::select_sim(&sys, &tl, &pl, &lib, &cfg));
            }),
        ),
        (
            "ensemble",
            measure(reps, || {
                black_box(ensemble::fit(&sys, &lib, &es));
            }),
        ),
        (
            "whole candidates()",
            measure(reps, || {
                black_box(candidates(&s, &cfg, &lib, Method::Weak, &req));
            }),
        ),
    ];
    println!("first candidates() call of the process (cold): {cold_us:.1} µs");
    println!("{} test-function rows; per call:", sys.rows());
    for (name, (us, allocs)) in rows {
        println!("  {name:20} {us:8.1} µs {allocs:8.0} allocations");
    }
}

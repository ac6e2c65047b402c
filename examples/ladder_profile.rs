//! Runs N (default 200) ladder refits in the steady state of the `ladder_refit_300_samples`
//! bench and prints the mean time: a target for instruction counts, which a shared machine does
//! not disturb. Per-refit instructions = the difference of two runs' totals over the difference of
//! their N:
//!
//! ```text
//! cargo build --release --example ladder_profile
//! valgrind --tool=callgrind target/release/examples/ladder_profile 30
//! valgrind --tool=callgrind target/release/examples/ladder_profile 130
//! ```
//!
//! `ladder_profile N installed` runs N forecasts from the installed models instead
//! (`Predictor::forecast_installed`, the part of a refit on the node's forecast path), and
//! `ladder_profile N push` N pushes of the helix's next samples (20 ms steps) with a forecast from
//! the installed models every fifth and an identification every fiftieth, as in the
//! `ladder_push_one_sample` bench (the mean printed is that of the whole loop; attribute the
//! push's share with a profiler).

use obstacle_forecaster::engine::{ForecastRequest, Predictor, Sample};

include!("../benches/common/refit_window.rs");

fn main() {
    let (mut f, req) = ladder_in_steady_state();
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200);
    let mode = std::env::args().nth(2);
    let installed = mode.as_deref() == Some("installed");
    let push = mode.as_deref() == Some("push");
    let mut t = window().last().expect("a window").t;
    let t0 = std::time::Instant::now();
    for k in 1..=n {
        if push {
            t += 0.02;
            let s = helix_at(t);
            std::hint::black_box(f.push(s));
            if k % 50 == 0 {
                let job = f.identification().expect("the forecaster identifies");
                f.install(job.run());
            }
            if k % 5 == 0 {
                std::hint::black_box(f.forecast_installed(&req));
            }
        } else if installed {
            std::hint::black_box(f.forecast_installed(&req));
        } else {
            std::hint::black_box(f.forecast(&req));
        }
    }
    let us = t0.elapsed().as_secs_f64() / n.max(1) as f64 * 1e6;
    let what = if push {
        "sample pushed (with its share of forecasts and identifications)"
    } else if installed {
        "forecast from the installed models"
    } else {
        "ladder refit"
    };
    println!("{us:.1} µs per {what} ({n})");
}

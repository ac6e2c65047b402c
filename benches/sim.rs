//! Simulating 60 s of `uav_takeoff_circle` (1 kHz RK4 closed loop: geometric controller, motor
//! lag, drag) sampled by the sensor model at 100 Hz — the figure asked of the simulator ("well
//! under a second in release mode"). Also a 60 s bag-free frisbee and projectile for scale.
//!
//! Run: `cargo bench --bench sim`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use obstacle_forecaster::sim::{self, SimOptions};

fn options(duration_s: f64) -> SimOptions {
    let mut o = SimOptions {
        duration_s: Some(duration_s),
        ..Default::default()
    };
    o.sensor.rate_hz = 100.0;
    o
}

fn bench(c: &mut Criterion) {
    let o = options(60.0);
    let run = sim::scenario("uav_takeoff_circle", &o).unwrap();
    assert_eq!(run.tracks[0].truth.len(), 6001);
    let mut g = c.benchmark_group("sim");
    g.sample_size(20);
    g.bench_function("uav_takeoff_circle_60s_100hz", |b| {
        b.iter(|| sim::scenario(black_box("uav_takeoff_circle"), black_box(&o)).unwrap())
    });
    g.bench_function("frisbee_flight_100hz", |b| {
        b.iter(|| sim::scenario(black_box("frisbee"), black_box(&o)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

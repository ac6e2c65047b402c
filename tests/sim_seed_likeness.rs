//! Our `uav_takeoff_circle` flight against the seed's Gazebo flight of the same manoeuvre
//! (`tests/fixtures/data/UAV_takeoff_circle.txt`, fdcl-gwu uav_simulator, ms time, NED-like z):
//! the circle's radius, its angular rate and the overshoot of the radius on entering the circle
//! must agree — the motion of a controlled rigid body, not a kinematic curve (which would not
//! overshoot at all).

mod common;

use obstacle_forecaster::sim::{self, SensorConfig, SimOptions};

/// `(t s, x, y)` of the seed file, rows whose time does not increase dropped.
fn seed() -> Vec<(f64, f64, f64)> {
    let text =
        std::fs::read_to_string(common::repo().join("tests/fixtures/data/UAV_takeoff_circle.txt"))
            .unwrap();
    let mut out: Vec<(f64, f64, f64)> = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<f64> = line
            .split(',')
            .filter(|s| !s.is_empty())
            .map(|s| s.parse().unwrap())
            .collect();
        if f.len() < 4 {
            continue;
        }
        let t = f[0] / 1000.0;
        if out.last().map_or(true, |l| t > l.0) {
            out.push((t, f[1], f[2]));
        }
    }
    out
}

/// Steady radius (median 3 s after the radius first passes 1 m), largest radius (the entry
/// overshoot) and the mean angular rate over the steady part (least-squares slope of the
/// unwrapped azimuth), rad/s.
fn circle_stats(p: &[(f64, f64, f64)]) -> (f64, f64, f64) {
    let r = |q: &(f64, f64, f64)| (q.1 * q.1 + q.2 * q.2).sqrt();
    let t_in = p.iter().find(|q| r(q) > 1.0).unwrap().0;
    let steady: Vec<_> = p.iter().filter(|q| q.0 > t_in + 3.0).collect();
    let mut radii: Vec<f64> = steady.iter().map(|q| r(q)).collect();
    radii.sort_by(f64::total_cmp);
    let median = radii[radii.len() / 2];
    let rmax = p.iter().map(r).fold(0.0, f64::max);
    let mut ang = Vec::with_capacity(steady.len());
    let mut prev: Option<f64> = None;
    for q in &steady {
        let mut a = q.2.atan2(q.1);
        if let Some(pa) = prev {
            while a - pa > std::f64::consts::PI {
                a -= std::f64::consts::TAU;
            }
            while a - pa < -std::f64::consts::PI {
                a += std::f64::consts::TAU;
            }
        }
        prev = Some(a);
        ang.push((q.0, a));
    }
    let n = ang.len() as f64;
    let (mt, ma) = (
        ang.iter().map(|x| x.0).sum::<f64>() / n,
        ang.iter().map(|x| x.1).sum::<f64>() / n,
    );
    let slope = ang.iter().map(|x| (x.0 - mt) * (x.1 - ma)).sum::<f64>()
        / ang.iter().map(|x| (x.0 - mt).powi(2)).sum::<f64>();
    (median, rmax, slope)
}

#[test]
fn circle_matches_the_seed_gazebo_flight() {
    let (g_r, g_max, g_w) = circle_stats(&seed());
    let sensor = SensorConfig {
        rate_hz: 50.0,
        jitter_s: 0.0,
        noise_m: 0.0,
        dropout_prob: 0.0,
        outlier_prob: 0.0,
        outlier_m: 0.0,
    };
    let run = sim::scenario(
        "uav_takeoff_circle",
        &SimOptions {
            sensor,
            ..Default::default()
        },
    )
    .unwrap();
    let ours: Vec<_> = run.tracks[0]
        .truth
        .iter()
        .map(|s| (s.t, s.p[0], s.p[1]))
        .collect();
    let (o_r, o_max, o_w) = circle_stats(&ours);
    eprintln!("seed: r {g_r:.3} m, max {g_max:.3} m, w {g_w:.4} rad/s; ours: r {o_r:.3}, max {o_max:.3}, w {o_w:.4}");
    assert!(
        (g_r - o_r).abs() < 0.05,
        "steady radius: seed {g_r}, ours {o_r}"
    );
    assert!(
        (g_w - o_w).abs() < 0.03 * g_w.abs(),
        "angular rate: seed {g_w}, ours {o_w}"
    );
    let (g_over, o_over) = (g_max / g_r, o_max / o_r);
    assert!(g_over > 1.1, "the seed overshoots on entry: {g_over}");
    assert!(
        (g_over - o_over).abs() < 0.1,
        "entry overshoot ratio: seed {g_over}, ours {o_over}"
    );
}

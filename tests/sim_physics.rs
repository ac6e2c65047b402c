//! Physics sanity and determinism of the simulator (`src/sim`): closed forms, energy, the
//! quadrotor's takeoff, circle, banking and landing, the sensor model, and bad options.

use obstacle_forecaster::sim::body::{self, Body};
use obstacle_forecaster::sim::frisbee::{DiscParams, Frisbee};
use obstacle_forecaster::sim::projectile::{Projectile, ProjectileParams};
use obstacle_forecaster::sim::{self, SensorConfig, SimError, SimOptions, SimRun};

/// A sensor that reports the truth exactly, at exactly `rate_hz`.
fn perfect(rate_hz: f64) -> SensorConfig {
    SensorConfig {
        rate_hz,
        jitter_s: 0.0,
        noise_m: 0.0,
        dropout_prob: 0.0,
        outlier_prob: 0.0,
        outlier_m: 0.0,
    }
}

fn run(name: &str, sensor: SensorConfig) -> SimRun {
    sim::scenario(
        name,
        &SimOptions {
            sensor,
            ..Default::default()
        },
    )
    .unwrap()
}

/// Tilt of the body z axis from vertical, rad, and its horizontal part, from `[x, y, z, w]`.
fn body_z(q: [f64; 4]) -> [f64; 3] {
    let [x, y, z, w] = q;
    [
        2.0 * (x * z + w * y),
        2.0 * (y * z - w * x),
        1.0 - 2.0 * (x * x + y * y),
    ]
}

#[test]
fn projectile_without_drag_matches_the_closed_form() {
    let params = ProjectileParams {
        drag_k: 0.0,
        ..ProjectileParams::baseball()
    };
    let mut p = Projectile::new(params.clone()).unwrap();
    let ticks: Vec<i64> = (0..300).map(|k| k * 10_000_000).collect(); // every 10 ms
    let (truth, t_end) = body::run(&mut p, 10.0, 1e-3, &ticks, 0).unwrap();
    // Flight time of the closed form: z0 + vz t − g t²/2 = 0.
    let (z0, vz, g) = (params.p0[2], params.v0[2], params.g);
    let t_fall = (vz + (vz * vz + 2.0 * g * z0).sqrt()) / g;
    assert!(
        (t_end - t_fall).abs() < 2e-3,
        "landed at {t_end}, closed form {t_fall}"
    );
    assert!(truth.len() > 100);
    for s in &truth {
        let t = s.stamp_ns as f64 * 1e-9;
        let (want, _) = params.vacuum(t);
        for i in 0..3 {
            assert!(
                (s.p[i] - want[i]).abs() < 1e-9,
                "t = {t}: {:?} vs {want:?}",
                s.p
            );
        }
    }
}

#[test]
fn projectile_energy_is_conserved_in_vacuum_and_lost_to_drag() {
    let energy = |k: &obstacle_forecaster::sim::body::Kin, g: f64| {
        0.5 * (k.v[0].powi(2) + k.v[1].powi(2) + k.v[2].powi(2)) + g * k.p[2]
    };
    for drag in [0.0, ProjectileParams::baseball().drag_k] {
        let params = ProjectileParams {
            drag_k: drag,
            ..ProjectileParams::baseball()
        };
        let mut p = Projectile::new(params.clone()).unwrap();
        let e0 = energy(&p.kin(), params.g);
        let mut prev = e0;
        let h = 1e-3;
        let mut k = 0;
        while p.step(k as f64 * h, h).unwrap() {
            let e = energy(&p.kin(), params.g);
            if drag == 0.0 {
                assert!((e - e0).abs() < 1e-9, "energy drifted: {e} vs {e0}");
            } else {
                assert!(e < prev, "energy rose under drag at step {k}");
            }
            prev = e;
            k += 1;
        }
        if drag > 0.0 {
            assert!(
                prev < 0.8 * e0,
                "drag took too little energy: {prev} of {e0}"
            );
        }
    }
}

#[test]
fn projectile_with_drag_falls_short_of_the_vacuum_range() {
    let range = |drag_k: f64| {
        let mut p = Projectile::new(ProjectileParams {
            drag_k,
            ..ProjectileParams::baseball()
        })
        .unwrap();
        let ticks: Vec<i64> = (0..1000).map(|k| k * 10_000_000).collect();
        let (truth, _) = body::run(&mut p, 10.0, 1e-3, &ticks, 0).unwrap();
        let last = truth.last().unwrap().p;
        (last[0].powi(2) + last[1].powi(2)).sqrt()
    };
    let (vac, air) = (range(0.0), range(ProjectileParams::baseball().drag_k));
    assert!(vac > 85.0 && vac < 95.0, "vacuum range {vac}");
    assert!(
        air < 0.85 * vac && air > 0.4 * vac,
        "drag range {air} vs vacuum {vac}"
    );
}

#[test]
fn frisbee_loses_energy_lands_and_curves() {
    // Lift is perpendicular to the velocity and drag opposes it: mechanical energy only falls.
    let d = DiscParams::default();
    let mut f = Frisbee::new(d.clone()).unwrap();
    let energy = |f: &Frisbee| {
        let k = f.kin();
        0.5 * (k.v[0].powi(2) + k.v[1].powi(2) + k.v[2].powi(2)) + d.g * k.p[2]
    };
    let mut prev = energy(&f);
    let (h, mut k) = (1e-3, 0);
    let mut max_lateral: f64 = 0.0;
    while f.step(k as f64 * h, h).unwrap() {
        let e = energy(&f);
        assert!(e <= prev + 1e-12, "energy rose at step {k}: {prev} -> {e}");
        prev = e;
        max_lateral = max_lateral.max(f.kin().p[1].abs());
        k += 1;
        assert!(k < 20_000, "the disc never landed");
    }
    let t = k as f64 * h;
    assert!((2.0..6.0).contains(&t), "flight time {t}");
    assert!(
        max_lateral > 1.0,
        "a spinning disc should turn: {max_lateral} m lateral"
    );
    let run = run("frisbee", perfect(100.0));
    let last = run.tracks[0].truth.last().unwrap();
    assert!(
        last.p[2] >= 0.0 && last.p[2] < 0.2,
        "last sample at z = {}",
        last.p[2]
    );
}

#[test]
fn quadrotor_takes_off_overshoots_and_holds_altitude() {
    let r = run("uav_takeoff", perfect(100.0));
    let tr = &r.tracks[0].truth;
    let t0 = r.t0_ns as f64 * 1e-9;
    // On the ground, motors off, for the first second.
    assert!(tr.iter().filter(|s| s.t - t0 < 0.95).all(|s| s.p[2] == 0.0));
    let zmax = tr.iter().map(|s| s.p[2]).fold(0.0, f64::max);
    assert!(
        zmax > 1.02 && zmax < 1.2,
        "takeoff peak {zmax} m: expected a modest overshoot of the 1 m target"
    );
    for s in tr.iter().filter(|s| s.t - t0 > 4.0) {
        assert!(
            (s.p[2] - 1.0).abs() < 0.05,
            "altitude {} at t = {}",
            s.p[2],
            s.t - t0
        );
        assert!(
            s.p[0].abs() < 0.01 && s.p[1].abs() < 0.01,
            "drifted to {:?}",
            s.p
        );
    }
}

#[test]
fn the_pedestrian_walks_on_the_ground_at_walking_speeds_turning_no_faster_than_its_legs() {
    for seed in [1, 2, 3] {
        let r = sim::scenario(
            "pedestrian",
            &SimOptions {
                seed,
                sensor: perfect(50.0),
                ..Default::default()
            },
        )
        .unwrap();
        let truth = &r.tracks[0].truth;
        assert_eq!(r.tracks[0].id, "pedestrian");
        assert_eq!(truth.len(), 1001, "20 s at 50 Hz");
        assert!(
            truth.iter().all(|s| s.p[2] == 0.0),
            "seed {seed}: off the ground"
        );
        let vel: Vec<[f64; 2]> = truth
            .windows(2)
            .map(|w| {
                let dt = w[1].t - w[0].t;
                [(w[1].p[0] - w[0].p[0]) / dt, (w[1].p[1] - w[0].p[1]) / dt]
            })
            .collect();
        let speed: Vec<f64> = vel.iter().map(|v| v[0].hypot(v[1])).collect();
        assert!(
            speed.iter().all(|&s| s < 1.6 + 1e-3),
            "seed {seed}: too fast"
        );
        assert!(
            speed[0] > 0.99,
            "seed {seed}: not walking at the start ({})",
            speed[0]
        );
        // the heading turns at most at a curve's 0.5 rad/s (where the walker moves)
        for (w, s) in vel.windows(2).zip(speed.windows(2)) {
            if s[0] > 0.3 && s[1] > 0.3 {
                let turn = (w[0][0] * w[1][1] - w[0][1] * w[1][0])
                    .atan2(w[0][0] * w[1][0] + w[0][1] * w[1][1]);
                assert!(
                    turn.abs() / 0.02 < 0.71,
                    "seed {seed}: turning at {} rad/s",
                    turn / 0.02
                );
            }
        }
        // it covers ground: at least 10 m of path in 20 s
        let path: f64 = speed.iter().sum::<f64>() * 0.02;
        assert!(path > 10.0, "seed {seed}: walked only {path} m");
    }
}

#[test]
fn quadrotor_circles_at_the_radius_and_banks_into_the_turn() {
    let r = run("uav_takeoff_circle", perfect(100.0));
    let t0 = r.t0_ns as f64 * 1e-9;
    let track = &r.tracks[0];
    let mut n = 0;
    for (s, pose) in track
        .truth
        .iter()
        .zip(&track.truth_poses)
        .filter(|(s, _)| s.t - t0 > 10.0)
    {
        let rad = (s.p[0].powi(2) + s.p[1].powi(2)).sqrt();
        assert!((rad - 1.2).abs() < 0.05, "radius {rad} at t = {}", s.t - t0);
        assert!(
            (s.p[2] - 1.0).abs() < 0.05,
            "altitude {} at t = {}",
            s.p[2],
            s.t - t0
        );
        // Banking: the thrust axis leans towards the centre by about atan(v²/(r g)) ≈ 4.3°.
        let b3 = body_z(pose.q);
        let tilt = (b3[0].powi(2) + b3[1].powi(2))
            .sqrt()
            .atan2(b3[2])
            .to_degrees();
        assert!(
            (2.5..7.0).contains(&tilt),
            "tilt {tilt} deg at t = {}",
            s.t - t0
        );
        let inward = -(b3[0] * s.p[0] + b3[1] * s.p[1]) / rad;
        assert!(
            inward > 0.8 * (b3[0].powi(2) + b3[1].powi(2)).sqrt(),
            "not banking inwards at t = {}",
            s.t - t0
        );
        n += 1;
    }
    assert!(n > 900, "{n} samples checked");
    // Entering the circle, the vehicle overshoots the radius (as the seed's Gazebo flight does).
    let rmax = track
        .truth
        .iter()
        .map(|s| (s.p[0].powi(2) + s.p[1].powi(2)).sqrt())
        .fold(0.0, f64::max);
    assert!(rmax > 1.25 && rmax < 1.8, "entry overshoot to {rmax} m");
}

#[test]
fn quadrotor_lands_and_stays_down() {
    let r = run("uav_takeoff_circle_land", perfect(50.0));
    let t0 = r.t0_ns as f64 * 1e-9;
    let tr = &r.tracks[0].truth;
    let t_land = tr
        .iter()
        .filter(|s| s.t - t0 > 5.0)
        .find(|s| s.p[2] == 0.0)
        .map(|s| s.t - t0)
        .expect("never landed");
    assert!((22.0..27.0).contains(&t_land), "landed at {t_land}");
    let rest: Vec<_> = tr.iter().filter(|s| s.t - t0 >= t_land).collect();
    assert!(rest.len() > 20);
    assert!(rest.iter().all(|s| s.p == rest[0].p), "moved after landing");
}

#[test]
fn abrupt_turn_overshoots_but_stays_within_the_tilt_limit() {
    let r = run("uav_abrupt", perfect(100.0));
    let track = &r.tracks[0];
    let xmax = track.truth.iter().map(|s| s.p[0]).fold(f64::MIN, f64::max);
    assert!(xmax > 5.1 && xmax < 6.5, "corner overshoot to x = {xmax}");
    let max_tilt = track
        .truth_poses
        .iter()
        .map(|p| {
            let b3 = body_z(p.q);
            (b3[0].powi(2) + b3[1].powi(2))
                .sqrt()
                .atan2(b3[2])
                .to_degrees()
        })
        .fold(0.0, f64::max);
    assert!(
        max_tilt > 15.0 && max_tilt < 40.0,
        "largest tilt {max_tilt} deg"
    );
    let last = track.truth.last().unwrap().p;
    assert!(
        (last[0] - 2.0).abs() < 0.05 && (last[1] - 4.0).abs() < 0.05,
        "ends at {last:?}"
    );
}

#[test]
fn every_scenario_runs_and_stays_finite() {
    for name in sim::scenario_names() {
        let r = run(name, SensorConfig::default());
        let t = &r.tracks[0];
        assert!(t.truth.len() > 100, "{name}: {} samples", t.truth.len());
        assert!(
            t.truth
                .iter()
                .chain(&t.measured)
                .all(|s| s.t.is_finite() && s.p.iter().all(|v| v.is_finite())),
            "{name}"
        );
        assert!(
            t.truth.windows(2).all(|w| w[1].t > w[0].t),
            "{name}: time not increasing"
        );
        assert!(
            t.truth.iter().all(|s| s.p[2] >= 0.0),
            "{name}: below ground"
        );
    }
}

#[test]
fn same_seed_same_run_other_seed_other_noise() {
    let opts = |seed| SimOptions {
        seed,
        ..Default::default()
    };
    for name in [
        "uav_takeoff_circle",
        "uav_hover_wind",
        "frisbee",
        "pedestrian",
    ] {
        let a = sim::scenario(name, &opts(7)).unwrap();
        let b = sim::scenario(name, &opts(7)).unwrap();
        assert_eq!(a, b, "{name}: same seed, different run");
        let c = sim::scenario(name, &opts(8)).unwrap();
        assert_ne!(a.tracks[0].measured, c.tracks[0].measured, "{name}");
        if name == "pedestrian" {
            // the seed draws the walker's route
            assert_ne!(a.tracks[0].truth, c.tracks[0].truth, "{name}");
        }
        if !matches!(name, "uav_hover_wind" | "pedestrian") {
            // In calm air the seed only moves the sensor: without jitter the truth is the same.
            let still = |seed| {
                let mut o = opts(seed);
                o.sensor.jitter_s = 0.0;
                sim::scenario(name, &o).unwrap()
            };
            let (x, y) = (still(7), still(8));
            assert_eq!(x.tracks[0].truth, y.tracks[0].truth, "{name}");
            assert_ne!(x.tracks[0].measured, y.tracks[0].measured, "{name}");
        }
    }
}

#[test]
fn wind_gusts_push_the_hovering_uav_around() {
    let calm = sim::scenario(
        "uav_hover_wind",
        &SimOptions {
            sensor: perfect(50.0),
            wind: Some(sim::WindConfig {
                gust_rate_hz: 0.0,
                gust_peak_mps: 0.0,
                mean: [0.0; 3],
                ..Default::default()
            }),
            ..Default::default()
        },
    )
    .unwrap();
    let windy = run("uav_hover_wind", perfect(50.0));
    let t0 = windy.t0_ns as f64 * 1e-9;
    let dev = |r: &SimRun| {
        r.tracks[0]
            .truth
            .iter()
            .filter(|s| s.t - t0 > 5.0)
            .map(|s| (s.p[0].powi(2) + s.p[1].powi(2)).sqrt())
            .fold(0.0, f64::max)
    };
    assert!(dev(&calm) < 0.01, "calm deviation {}", dev(&calm));
    assert!(
        dev(&windy) > 0.01 && dev(&windy) < 0.5,
        "windy deviation {}",
        dev(&windy)
    );
}

#[test]
fn perfect_sensor_reports_the_truth() {
    let r = run("uav_square", perfect(20.0));
    let t = &r.tracks[0];
    assert_eq!(t.truth, t.measured);
    assert_eq!(t.stats.dropped + t.stats.outliers, 0);
    let dt: Vec<i64> = t
        .truth_poses
        .windows(2)
        .map(|w| w[1].stamp_ns - w[0].stamp_ns)
        .collect();
    assert!(
        dt.iter().all(|&d| d == 50_000_000),
        "uniform 20 Hz expected"
    );
    assert_eq!(t.truth_poses[0].stamp_ns, 1_000_000_000_000);
}

#[test]
fn sensor_noise_dropouts_outliers_and_jitter_have_the_asked_statistics() {
    let sensor = SensorConfig {
        rate_hz: 100.0,
        jitter_s: 0.001,
        noise_m: 0.02,
        dropout_prob: 0.05,
        outlier_prob: 0.01,
        outlier_m: 1.0,
    };
    let r = sim::scenario(
        "uav_takeoff_circle",
        &SimOptions {
            sensor,
            duration_s: Some(60.0),
            seed: 3,
            ..Default::default()
        },
    )
    .unwrap();
    let t = &r.tracks[0];
    let n = t.truth.len();
    assert_eq!(n, 6001);
    let drop = t.stats.dropped as f64 / n as f64;
    assert!((0.035..0.065).contains(&drop), "dropout rate {drop}");
    assert_eq!(t.measured.len(), n - t.stats.dropped);
    let out = t.stats.outliers as f64 / t.measured.len() as f64;
    assert!((0.005..0.015).contains(&out), "outlier rate {out}");
    // Residuals: pair measured with truth by stamp.
    let mut j = 0;
    let (mut sum2, mut count, mut big) = (0.0, 0usize, 0usize);
    for m in &t.measured_poses {
        while t.truth_poses[j].stamp_ns != m.stamp_ns {
            j += 1;
        }
        let e: Vec<f64> = (0..3).map(|i| m.p[i] - t.truth_poses[j].p[i]).collect();
        let d = e.iter().map(|x| x * x).sum::<f64>().sqrt();
        if d > 0.5 {
            big += 1;
        } else {
            sum2 += e.iter().map(|x| x * x).sum::<f64>();
            count += 3;
        }
    }
    assert_eq!(
        big, t.stats.outliers,
        "outliers are the samples displaced by ~1 m"
    );
    let std = (sum2 / count as f64).sqrt();
    assert!((std - 0.02).abs() < 0.001, "noise std {std}");
    let dt: Vec<f64> = t
        .truth_poses
        .windows(2)
        .map(|w| (w[1].stamp_ns - w[0].stamp_ns) as f64 * 1e-9)
        .collect();
    assert!(
        dt.iter()
            .all(|d| (0.002 - 1e-12..=0.018 + 1e-12).contains(d)),
        "jitter beyond its clip"
    );
    let mean = dt.iter().sum::<f64>() / dt.len() as f64;
    let sd = (dt.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / dt.len() as f64).sqrt();
    // Difference of two independent jitters: std √2 · 1 ms (the ±4 ms clip is 4 σ away).
    assert!(
        (sd - 0.001 * 2f64.sqrt()).abs() < 0.0001,
        "interval std {sd}"
    );
}

#[test]
fn bad_options_are_clear_errors() {
    let e = sim::scenario("nope", &SimOptions::default()).unwrap_err();
    assert_eq!(e, SimError::UnknownScenario("nope".into()));
    let bad = |o: SimOptions| sim::scenario("uav_takeoff", &o).unwrap_err();
    let mut o = SimOptions::default();
    o.sensor.rate_hz = -1.0;
    assert!(matches!(
        bad(o),
        SimError::InvalidOption {
            name: "rate_hz",
            ..
        }
    ));
    let mut o = SimOptions::default();
    o.sensor.noise_m = f64::NAN;
    assert!(matches!(
        bad(o),
        SimError::InvalidOption {
            name: "noise_m",
            ..
        }
    ));
    let mut o = SimOptions::default();
    o.sensor.dropout_prob = 1.0;
    assert!(matches!(
        bad(o),
        SimError::InvalidOption {
            name: "dropout_prob",
            ..
        }
    ));
    for d in [0.0, -1.0, f64::INFINITY, 1e6] {
        assert!(matches!(
            bad(SimOptions {
                duration_s: Some(d),
                ..Default::default()
            }),
            SimError::InvalidOption {
                name: "duration_s",
                ..
            }
        ));
    }
    assert!(matches!(
        bad(SimOptions {
            t0_s: -5.0,
            ..Default::default()
        }),
        SimError::InvalidOption { name: "t0_s", .. }
    ));
    assert!(matches!(
        bad(SimOptions {
            frame_id: String::new(),
            ..Default::default()
        }),
        SimError::InvalidOption {
            name: "frame_id",
            ..
        }
    ));
}

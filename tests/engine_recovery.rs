//! Recovery of known systems by the weak-SINDy engine, noise-free and noisy, on non-uniform stamps;
//! AICc sparsity; determinism of the seeded ensemble.

use nalgebra::DMatrix;
use obstacle_forecaster::engine::config::EngineConfig;
use obstacle_forecaster::engine::forecaster::{candidates, Candidates, Method, ModelOutcome};
use obstacle_forecaster::engine::library::Library;
use obstacle_forecaster::engine::{ForecastRequest, Sample};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Non-uniform stamps in [0, span]: steps uniform in [10, 40] ms.
fn stamps(span: f64, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut t = vec![0.0];
    while *t.last().unwrap() < span {
        let next = t.last().unwrap() + rng.gen_range(0.01..0.04);
        t.push(next);
    }
    t
}

/// Samples of `f` at `ts`, with Gaussian noise of std `level` × the RMS excursion of the motion
/// about its mean position (over all axes). Relative to the motion rather than to the coordinates
/// (the thesis' model), so that the test does not depend on where the origin is.
fn sample(ts: &[f64], f: impl Fn(f64) -> [f64; 3], level: f64, seed: u64) -> Vec<Sample> {
    let clean: Vec<[f64; 3]> = ts.iter().map(|&t| f(t)).collect();
    let n = clean.len() as f64;
    let mean: [f64; 3] = std::array::from_fn(|a| clean.iter().map(|p| p[a]).sum::<f64>() / n);
    let rms = (clean
        .iter()
        .map(|p| (0..3).map(|a| (p[a] - mean[a]).powi(2)).sum::<f64>())
        .sum::<f64>()
        / n)
        .sqrt();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nd = Normal::new(0.0, 1.0).unwrap();
    ts.iter()
        .zip(&clean)
        .map(|(&t, p)| {
            Sample::new(
                t,
                std::array::from_fn(|a| p[a] + level * rms * nd.sample(&mut rng)),
            )
        })
        .collect()
}

fn fit(s: &[Sample], cfg: &EngineConfig, horizon: f64) -> (Candidates, Library) {
    let lib = Library::new(cfg.coupling, cfg.poly_degree);
    let req = ForecastRequest {
        horizon_s: horizon,
        dt_s: 0.1,
    };
    (candidates(s, cfg, &lib, Method::Weak, &req), lib)
}

/// Largest distance between the median path and the truth.
fn max_err(c: &Candidates, f: impl Fn(f64) -> [f64; 3]) -> f64 {
    let m = c.model.as_ref().expect("a model");
    c.t.iter()
        .zip(&m.median)
        .map(|(&t, p)| {
            let q = f(t);
            (0..3).map(|i| (p[i] - q[i]).powi(2)).sum::<f64>().sqrt()
        })
        .fold(0.0, f64::max)
}

fn coef(c: &Candidates) -> &DMatrix<f64> {
    &c.model.as_ref().expect("a model").coef
}

fn ballistic(t: f64) -> [f64; 3] {
    [
        30.0 + 34.64 * t,
        40.0 + 20.0 * t - 4.905 * t * t,
        60.0 + 34.64 * t - 4.905 * t * t,
    ]
}
const W: f64 = 1.2;
fn circle(t: f64) -> [f64; 3] {
    [3.0 + 5.0 * (W * t).cos(), -2.0 + 5.0 * (W * t).sin(), 10.0]
}
fn damped(t: f64) -> [f64; 3] {
    // x'' = -k x - c x' with k = 4, c = 0.4; y, z at rest
    let (k, c) = (4.0f64, 0.4f64);
    let wd = (k - c * c / 4.0).sqrt();
    [1.0 + 2.0 * (-c / 2.0 * t).exp() * (wd * t).cos(), 0.5, -1.0]
}

fn cfg_window(span: f64) -> EngineConfig {
    EngineConfig {
        window_min_s: span,
        window_max_s: span,
        ..EngineConfig::default()
    }
}

#[test]
fn ballistic_noise_free_is_exact() {
    let ts = stamps(2.5, 1);
    let s = sample(&ts, ballistic, 0.0, 0);
    let (c, lib) = fit(&s, &cfg_window(3.0), 2.0);
    assert_eq!(c.outcome, ModelOutcome::Ok);
    let k = coef(&c);
    assert!(
        (k[(1, 0)] + 9.81).abs() < 1e-9 && (k[(2, 0)] + 9.81).abs() < 1e-9,
        "{k}"
    );
    assert_eq!(
        k.iter().filter(|x| **x != 0.0).count(),
        2,
        "only the two gravity terms: {k}"
    );
    assert!(k[(0, lib.vel_col(0))] == 0.0);
    let e = max_err(&c, ballistic);
    assert!(e < 1e-7, "2 s forecast error {e:e} m");
}

#[test]
fn circle_noise_free_is_exact_to_quadrature_order() {
    let ts = stamps(3.0, 2);
    let s = sample(&ts, circle, 0.0, 0);
    let (c, lib) = fit(&s, &cfg_window(3.0), 2.0);
    assert_eq!(c.outcome, ModelOutcome::Ok);
    let k = coef(&c);
    for a in 0..2 {
        let w2 = -k[(a, lib.pos_col(a))];
        assert!(
            (w2 - W * W).abs() < 1e-6 * W * W,
            "axis {a}: ω² = {w2} want {}",
            W * W
        );
    }
    let e = max_err(&c, circle);
    assert!(e < 1e-5, "2 s forecast error {e:e} m on a 5 m circle");
}

#[test]
fn damped_oscillator_noise_free() {
    let ts = stamps(4.0, 3);
    let s = sample(&ts, damped, 0.0, 0);
    let (c, lib) = fit(&s, &cfg_window(4.0), 2.0);
    assert_eq!(c.outcome, ModelOutcome::Ok);
    let k = coef(&c);
    assert!((k[(0, lib.pos_col(0))] + 4.0).abs() < 1e-5, "{k}");
    assert!((k[(0, lib.vel_col(0))] + 0.4).abs() < 1e-5, "{k}");
    let e = max_err(&c, damped);
    assert!(e < 1e-5, "2 s forecast error {e:e} m");
}

/// Median of `v` (sorted in place).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

const SEEDS: u64 = 16;

#[test]
fn noisy_recovery() {
    // 1 % and 2 % noise (of the motion's RMS excursion: σ ≈ 0.04 / 0.08 m on the 5 m circle,
    // 0.35 / 0.7 m on the 100 m ballistic arc), 16 noise draws each on non-uniform stamps, default
    // configuration. Per system: the median over draws of the identified coefficient and of the
    // largest error of the 1 s forecast. Measured on 2026-12-13 (commit of this test), median
    // 1 s error: circle 0.086 / 0.171 m, damped 0.007 / 0.014 m, ballistic 0.45 / 1.77 m; the
    // bounds leave about 1.7× room. Single draws are worse (ballistic at 2 %: up to 16 m when the
    // selection drops gravity on one axis; see `enumerate_supports`).
    for (level, cbound, dbound, bbound) in [(0.01, 0.15, 0.03, 1.0), (0.02, 0.3, 0.05, 3.0)] {
        let (mut w2, mut ce) = (vec![], vec![]);
        let (mut kk, mut cc, mut de) = (vec![], vec![], vec![]);
        let (mut gy, mut gz, mut be) = (vec![], vec![], vec![]);
        for sd in 0..SEEDS {
            let ts = stamps(3.0, sd + 1000);
            let s = sample(&ts, circle, level, sd + 2000);
            let (c, lib) = fit(&s, &cfg_window(3.0), 1.0);
            let k = coef(&c);
            for a in 0..2 {
                w2.push(-k[(a, lib.pos_col(a))]);
            }
            ce.push(max_err(&c, circle));

            let ts = stamps(4.0, sd + 1000);
            let s = sample(&ts, damped, level, sd + 2000);
            let (c, lib) = fit(&s, &cfg_window(4.0), 1.0);
            let k = coef(&c);
            kk.push(-k[(0, lib.pos_col(0))]);
            cc.push(-k[(0, lib.vel_col(0))]);
            de.push(max_err(&c, damped));

            let ts = stamps(3.0, sd + 1000);
            let s = sample(&ts, ballistic, level, sd + 2000);
            let (c, _) = fit(&s, &cfg_window(3.0), 1.0);
            let k = coef(&c);
            gy.push(k[(1, 0)]);
            gz.push(k[(2, 0)]);
            be.push(max_err(&c, ballistic));
        }
        let (w2, ce) = (median(&mut w2), median(&mut ce));
        let (kk, cc, de) = (median(&mut kk), median(&mut cc), median(&mut de));
        let (gy, gz, be) = (median(&mut gy), median(&mut gz), median(&mut be));
        println!("noise {level}: circle ω² {w2:.4} (1.44), 1 s error {ce:.3} m");
        println!("noise {level}: damped k {kk:.4} (4), c {cc:.4} (0.4), 1 s error {de:.4} m");
        println!("noise {level}: ballistic g {gy:.3} {gz:.3} (-9.81), 1 s error {be:.3} m");
        assert!(
            (w2 - W * W).abs() < 0.03 * W * W,
            "noise {level}: ω² = {w2}"
        );
        assert!(ce < cbound, "circle, noise {level}: 1 s error {ce} m");
        assert!(
            (kk - 4.0).abs() < 0.1 && (cc - 0.4).abs() < 0.05,
            "damped k {kk} c {cc}"
        );
        assert!(de < dbound, "damped, noise {level}: 1 s error {de} m");
        assert!(
            (gy + 9.81).abs() < 0.5 && (gz + 9.81).abs() < 0.5,
            "noise {level}: g = {gy}, {gz}"
        );
        assert!(be < bbound, "ballistic, noise {level}: 1 s error {be} m");
    }
}

#[test]
fn aicc_picks_the_true_sparsity() {
    // With 1 % noise, over 20 noise draws, how often the selected (median) model keeps exactly the
    // true terms: ballistic: gravity on y and z (2 terms); circle in a plane: 1 and the own
    // coordinate on x, y (4); damped oscillator: 1, x and vx on x (3). Measured with
    // the default configuration: 14, 9 and 14 of 20; with the whole-window selection fits
    // (`selection_fit_window`): 11, 12 and 14. The misses keep a spurious ẋ term on a
    // circle axis, or fit a fast oscillation about the mean to an axis at rest (its forecast
    // stays within the noise). The bounds are a little below the measured rates: this is a
    // regression test of the selection, not a claim of perfect recovery.
    let cases: [(&str, fn(f64) -> [f64; 3], f64, usize, usize); 3] = [
        ("ballistic", ballistic, 3.0, 2, 10),
        ("circle", circle, 3.0, 4, 10),
        ("damped", damped, 4.0, 3, 12),
    ];
    for (name, f, span, want, need) in cases {
        let mut hits = 0;
        for sd in 0..20u64 {
            let ts = stamps(span, sd + 7);
            let s = sample(&ts, f, 0.01, sd + 8);
            let (c, _) = fit(&s, &cfg_window(span), 1.0);
            let nnz = coef(&c).iter().filter(|x| **x != 0.0).count();
            if nnz == want {
                hits += 1;
            } else {
                let m = c.model.as_ref().unwrap();
                println!("{name} draw {sd}: {nnz} terms\n{}", m.summary.equations());
            }
        }
        println!("{name}: exact support in {hits} of 20 draws");
        assert!(
            hits >= need,
            "{name}: exact support in {hits} of 20 (need {need})"
        );
    }
}

#[test]
fn same_seed_same_result_other_seed_other_members() {
    let ts = stamps(3.0, 5);
    let s = sample(&ts, circle, 0.02, 5);
    let cfg = cfg_window(3.0);
    let (a, _) = fit(&s, &cfg, 2.0);
    let (b, _) = fit(&s, &cfg, 2.0);
    let (ma, mb) = (a.model.unwrap(), b.model.unwrap());
    assert_eq!(ma.coef, mb.coef);
    assert_eq!(ma.members, mb.members);
    let (c, _) = fit(&s, &EngineConfig { seed: 99, ..cfg }, 2.0);
    assert_ne!(ma.members, c.model.unwrap().members);
}

#[test]
fn whole_window_selection_fits_keep_gravity_on_noisy_arcs() {
    // On the 2 % noisy ballistic draws of `noisy_recovery`, fitting the grid only on the test
    // functions before the held-out split (`selection_fit_window: false`) can lose gravity on one
    // axis: the (τ, ν) chosen there thresholds the whole window's fit to another support.
    // Measured 2026-12-13, worst 1 s error over the draws (m), printed with `-- --nocapture`:
    // before-split fits 11.5 (2.20 with `enumerate_supports`); whole-window fits (default) 4.18,
    // 4.18 with enumeration.
    let worst_of = |window: bool, enumerate: bool| -> f64 {
        let mut worst: f64 = 0.0;
        for sd in 0..SEEDS {
            let ts = stamps(3.0, sd + 1000);
            let s = sample(&ts, ballistic, 0.02, sd + 2000);
            let cfg = EngineConfig {
                selection_fit_window: window,
                enumerate_supports: enumerate,
                ..cfg_window(3.0)
            };
            let (c, _) = fit(&s, &cfg, 1.0);
            worst = worst.max(max_err(&c, ballistic));
        }
        worst
    };
    let (pre, pre_enum) = (worst_of(false, false), worst_of(false, true));
    let (whole, whole_enum) = (worst_of(true, false), worst_of(true, true));
    println!(
        "ballistic 2 %: worst 1 s error (m): before-split fits {pre:.3} ({pre_enum:.3} enumerated), \
         whole-window fits {whole:.3} ({whole_enum:.3} enumerated)"
    );
    assert!(whole < 5.0, "worst 1 s error {whole} m");
    assert!(
        whole < 0.5 * pre,
        "whole window {whole} m, before split {pre} m"
    );
    assert!(pre_enum < pre, "enumeration {pre_enum} m, without {pre} m");
}

/// The hindcast (model and fallbacks fitted before the window's held-out tail, forecasting it)
/// ranks the candidates as the physics says, and before any scored forecast it steers the choice.
#[test]
fn hindcast_ranks_the_candidates_and_steers_the_first_choice() {
    // ballistic: the model and CA are exact, CV is not, still (not moving) is worst
    let s = sample(&stamps(2.5, 1), ballistic, 0.0, 0);
    let (c, _) = fit(&s, &cfg_window(3.0), 2.0);
    let [m, cv, ca, still] = c.hindcast.expect("a hindcast");
    println!("ballistic hindcast RMSE m: model {m:.3e} cv {cv:.3e} ca {ca:.3e} still {still:.3e}");
    assert!(
        m < 1e-6 && ca < 1e-6 && cv > 1e-2 && still > cv,
        "{m} {cv} {ca} {still}"
    );
    // circle: only the model is exact, CV is worse than CA
    let s = sample(&stamps(3.0, 2), circle, 0.0, 0);
    let (c, _) = fit(&s, &cfg_window(3.0), 2.0);
    let [m, cv, ca, _] = c.hindcast.expect("a hindcast");
    println!("circle hindcast RMSE m: model {m:.3e} cv {cv:.3e} ca {ca:.3e}");
    assert!(m < 1e-4 && ca > 10.0 * m && cv > ca, "{m} {cv} {ca}");

    // the first forecast of a fresh predictor (nothing scored yet) on a circle is the model's ...
    use obstacle_forecaster::engine::{build, Forecast, Status};
    let first = |cfg: &EngineConfig, s: &[Sample]| -> Forecast {
        let mut p = build("wsindy".parse().unwrap(), cfg).unwrap();
        for q in s {
            p.push(*q);
        }
        p.forecast(&ForecastRequest {
            horizon_s: 1.0,
            dt_s: 0.1,
        })
    };
    let cfg = cfg_window(3.0);
    assert_eq!(first(&cfg, &s).status, Status::Ok);
    // ... and on a jerk (x = t³, which no affine second-order model continues: the fit is empty
    // or diverges) the fallback that hindcasts better (CA) gives the status and carries the blend
    // of the fallbacks (`choice: blend`), where without the prior the path is CV's alone
    let jerk = |t: f64| [2.0 * t * t * t, 1.0, -0.5 * t * t * t];
    let s = sample(&stamps(2.0, 3), jerk, 0.0, 0);
    let (c, _) = fit(&s, &cfg_window(2.0), 1.0);
    let [_, cv, ca, _] = c.hindcast.expect("a hindcast");
    println!(
        "jerk hindcast RMSE m: {:?}, outcome {:?}",
        c.hindcast, c.outcome
    );
    assert!(ca < cv, "{ca} {cv}");
    // largest distance of the forecast from a fallback path, m
    let off = |f: &Forecast, path: &Option<Vec<[f64; 3]>>| -> f64 {
        let path = path.as_ref().expect("a fallback path");
        assert_eq!(f.median.len(), path.len());
        f.median
            .iter()
            .zip(path)
            .map(|(a, b)| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt())
            .fold(0.0, f64::max)
    };
    use obstacle_forecaster::engine::FallbackKind;
    let diverged_or = |f: &Forecast, kind| {
        assert!(
            matches!(f.status, Status::Diverged) || f.status == Status::Fallback(kind),
            "{:?}",
            f.status
        )
    };
    let f = first(&cfg_window(2.0), &s);
    let (to_ca, to_cv) = (off(&f, &c.ca), off(&f, &c.cv));
    println!(
        "jerk first forecast: {:?}, {to_ca:.3} m from CA, {to_cv:.3} m from CV",
        f.status
    );
    diverged_or(&f, FallbackKind::ConstantAcceleration);
    assert!(to_ca < 0.5 * to_cv, "{to_ca} {to_cv}");
    let no_prior = EngineConfig {
        hindcast_prior: false,
        ..cfg_window(2.0)
    };
    let f = first(&no_prior, &s);
    diverged_or(&f, FallbackKind::ConstantVelocity);
    assert!(
        off(&f, &c.cv) < 1e-9,
        "without the prior the path is not CV's"
    );
}

/// A hovering obstacle (a fixed point under 1 cm noise) is best forecast by not moving. Two
/// candidates do that: still (`choice_still`) and the CV fit, which spans the longest window over
/// which a line is clean (`Forecaster::poly_rungs`) and so extrapolates almost no noise. The
/// emitted 1 s error stays within 10 % of the better of the two, with or without still, and
/// below the 1 cm noise floor of the truth (the noisy samples themselves).
#[test]
fn a_hovering_obstacle_is_forecast_still() {
    use obstacle_forecaster::engine::forecaster::{Forecaster, Method};
    use obstacle_forecaster::engine::{FallbackKind, Predictor, Status};
    let run = |still: bool| {
        let cfg = EngineConfig {
            choice_still: still,
            ..EngineConfig::default()
        };
        let mut f = Forecaster::new(cfg, Method::Weak).unwrap();
        // 1 cm Gaussian noise about a fixed point (`sample` scales noise by the motion: none here)
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let nd = Normal::new(0.0, 0.01).unwrap();
        let s: Vec<Sample> = stamps(8.0, 11)
            .into_iter()
            .map(|t| {
                let p = [1.0, -2.0, 1.5];
                Sample::new(t, std::array::from_fn(|i| p[i] + nd.sample(&mut rng)))
            })
            .collect();
        let mut next = 1.0;
        let mut last = None;
        for q in &s {
            f.push(*q);
            if q.t >= next {
                last = Some(f.forecast(&ForecastRequest {
                    horizon_s: 2.0,
                    dt_s: 0.05,
                }));
                next += 0.1;
            }
        }
        (f.choice_stats(), last.unwrap().status)
    };
    let (with, status) = run(true);
    let (without, _) = run(false);
    let mean = |x: f64, n: usize| x / n.max(1) as f64;
    let (e, cv) = (mean(with.emitted, with.n), mean(with.candidates[1], with.n));
    let e0 = mean(without.emitted, without.n);
    println!(
        "hover, 1 s RMSE m: emitted {e:.4} (without still {e0:.4}), cv {cv:.4}, still {:.4}; last status {status:?}",
        mean(with.candidates[3], with.n_still)
    );
    assert!(with.n_still > 20, "{with:?}");
    let still = mean(with.candidates[3], with.n_still);
    let best = still.min(cv);
    assert!(
        e < 1.1 * best && e0 < 1.1 * cv,
        "emitted {e} / {e0} without still, cv {cv}, still {still}"
    );
    assert!(
        e < 0.0105 && e0 < 0.0105,
        "emitted {e} / {e0} without still"
    );
    assert!(
        matches!(
            status,
            Status::Fallback(FallbackKind::Hold | FallbackKind::ConstantVelocity)
        ),
        "{status:?}"
    );
}

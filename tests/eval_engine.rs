//! The engine's methods under `eval`: the thesis' Table 2 runs (noise-free ones; the 2 % rows are
//! in docs/thesis_table.md), every method on the same cycles, and `--config`.

mod common;

use std::process::Command;

fn fixture(name: &str) -> String {
    common::repo()
        .join("tests/fixtures/data")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

fn eval_json(args: &[&str]) -> Vec<serde_json::Value> {
    let out = Command::new(common::bin())
        .arg("eval")
        .args(args)
        .arg("--json")
        .output()
        .expect("run");
    assert!(
        out.status.success(),
        "eval {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn rmse(v: &serde_json::Value) -> f64 {
    v["rmse"].as_f64().unwrap()
}

fn thesis_row(file: &str, args: &[&str]) -> serde_json::Value {
    let path = if file == "projectile" {
        file.to_string()
    } else {
        fixture(file)
    };
    let mut a = vec![path.as_str(), "--method", "wsindy"];
    a.extend_from_slice(args);
    eval_json(&a).remove(0)
}

#[test]
fn thesis_rows_met_so_far_stay_at_most_the_thesis_values_without_empty_models() {
    // The rows of docs/thesis_table.md that the engine meets (frisbee rows: see that document).
    let rows: [(&str, &[&str], f64); 4] = [
        ("projectile", &["--protocol", "thesis-projectile"], 2.39),
        (
            "projectile",
            &["--protocol", "thesis-projectile", "--noise", "0.02"],
            10.62,
        ),
        (
            "UAV_takeoff.txt",
            &["--protocol", "thesis-gazebo", "--time-unit", "ms"],
            0.06,
        ),
        (
            "UAV_takeoff_circle.txt",
            &["--protocol", "thesis-gazebo", "--time-unit", "ms"],
            0.02,
        ),
    ];
    for (file, args, thesis) in rows {
        let v = thesis_row(file, args);
        assert!(v["cycles"].as_u64().unwrap() >= 4, "{file}: {v}");
        assert!(
            rmse(&v) <= thesis,
            "{file} {args:?}: wsindy RMSE {} > thesis {thesis}",
            rmse(&v)
        );
        assert_eq!(v["empty_models"], 0, "{file}: {v}");
    }
}

#[test]
fn frisbee_csv_finishes_where_the_seed_hangs() {
    // The seed's code never finishes on Frisbee.csv (PySINDy subdomains holding < 2 samples).
    for noise in ["0", "0.02"] {
        let v = thesis_row(
            "Frisbee.csv",
            &["--protocol", "thesis-frisbee", "--noise", noise],
        );
        assert_eq!(v["cycles"], 13, "{v}");
        assert_eq!(v["empty_models"], 0, "{v}");
        assert!(rmse(&v).is_finite() && rmse(&v) < 2.0, "{v}");
    }
}

#[test]
fn all_methods_share_the_cycles_and_wsindy_is_exact_on_the_projectile() {
    let res = eval_json(&["projectile", "--method", "all", "--horizon", "1"]);
    let names: Vec<&str> = res.iter().map(|v| v["method"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "wsindy",
            "sindy",
            "esindy",
            "cv-kf",
            "ca-kf",
            "imm",
            "hold",
            "cv-kf-tuned",
            "ca-kf-tuned",
            "imm-tuned"
        ]
    );
    assert!(res.iter().all(|v| v["cycles"] == res[0]["cycles"]));
    // Noise-free ballistic motion: the identified model (or its CA fallback) is exact.
    assert!(res[0]["ade_1"].as_f64().unwrap() < 1e-3, "{}", res[0]);
    assert_eq!(res[0]["ade_2"], serde_json::Value::Null); // horizon 1 s
}

#[test]
fn config_file_reaches_the_engine() {
    let dir = tempfile::tempdir().unwrap();
    // The node's layout: engine keys flat among the node's own parameters.
    let flat = dir.path().join("params.yaml");
    std::fs::write(
        &flat,
        "obstacle_forecaster:\n  ros__parameters:\n    horizon: 2.0\n    obstacle_topics: ['/uav/pose']\n    ensemble_members: 1\n    tau_grid_len: 3\n",
    )
    .unwrap();
    let nested = dir.path().join("nested.yaml");
    std::fs::write(&nested, "/**:\n  ros__parameters:\n    engine:\n      ensemble_members: 1\n    engine.tau_grid_len: 3\n").unwrap();
    let f = fixture("UAV_takeoff.txt");
    let base = &eval_json(&[&f, "--time-unit", "ms", "--method", "wsindy"])[0];
    let a = &eval_json(&[
        &f,
        "--time-unit",
        "ms",
        "--method",
        "wsindy",
        "--config",
        flat.to_str().unwrap(),
    ])[0];
    let b = &eval_json(&[
        &f,
        "--time-unit",
        "ms",
        "--method",
        "wsindy",
        "--config",
        nested.to_str().unwrap(),
    ])[0];
    // Both spellings give the same settings, hence the same (deterministic) forecasts.
    assert_eq!(a["ade_1"], b["ade_1"]);
    assert_eq!(a["coverage90"], b["coverage90"]);
    // One member and 3 thresholds instead of 20 and 11 change the forecasts or their spread.
    assert_ne!(
        (&a["ade_1"], &a["coverage90"]),
        (&base["ade_1"], &base["coverage90"])
    );
    // The repository's own parameter file is accepted and gives the defaults.
    let repo_cfg = common::repo().join("config/default.yaml");
    let c = &eval_json(&[
        &f,
        "--time-unit",
        "ms",
        "--method",
        "wsindy",
        "--config",
        repo_cfg.to_str().unwrap(),
    ])[0];
    assert_eq!(
        (&c["ade_1"], &c["coverage90"]),
        (&base["ade_1"], &base["coverage90"])
    );
}

#[test]
fn calibrated_bands_cover_about_ninety_percent() {
    // The 90 % band of wsindy's horizon forecasts (default: normalised by the candidates'
    // disagreement) on three kinds of motion. Measured 2026-12-13: 0.887 (Gazebo UAV circle),
    // 0.869 (frisbee), 0.867 (ETH pedestrians at 2.5 Hz, 466 cycles); with
    // `band_normalized: false` the same runs gave 0.840, 0.800 and 0.351.
    for (file, unit) in [
        ("UAV_takeoff_circle.txt", "ms"),
        ("Frisbee_frispy_dense.csv", "s"),
        ("biwi_eth_tracks_cut.csv", "s"),
    ] {
        let path = fixture(file);
        let r = eval_json(&[
            path.as_str(),
            "--time-unit",
            unit,
            "--protocol",
            "horizon",
            "--method",
            "wsindy",
        ])
        .remove(0);
        let cov = r["coverage90"].as_f64().unwrap();
        assert!((0.84..=0.96).contains(&cov), "{file}: coverage {cov}");
    }
}

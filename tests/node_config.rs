//! The node's configuration files and parameter documentation: every example in config/ is
//! valid, config/default.yaml and docs/parameters.md list every declared parameter, and an invalid
//! value stops `run` at start with a message naming the key (no DDS is started: `--check`).

mod common;

use obstacle_forecaster::node::ros_args::RosArgs;
use obstacle_forecaster::node::settings::{declared, Settings};
use std::process::Command;

fn load(file: &str) -> Settings {
    Settings::load(
        &[common::repo().join("config").join(file)],
        &RosArgs::default(),
        "/obstacle_forecaster",
        "obstacle_forecaster",
    )
    .unwrap_or_else(|e| panic!("config/{file}: {e}"))
}

#[test]
fn example_configs_are_valid() {
    let d = load("default.yaml");
    assert_eq!(d.node.obstacles.len(), 1);
    let u = load("uav_50hz.yaml");
    assert_eq!(u.node.obstacles[0].id, "uav");
    assert_eq!(u.node.stale_timeout_s, 0.5);
    let p = load("pedestrians_2_5hz.yaml");
    assert_eq!(p.node.obstacles.len(), 3);
    assert_eq!(p.node.obstacles[2].id, "p3");
    assert_eq!(p.engine.window_min_s, 4.0);
}

#[test]
fn default_yaml_and_docs_list_every_parameter() {
    let d = load("default.yaml");
    let text = std::fs::read_to_string(common::repo().join("config/default.yaml")).unwrap();
    let docs = std::fs::read_to_string(common::repo().join("docs/parameters.md")).unwrap();
    for (key, default, _) in declared() {
        assert!(
            text.lines()
                .any(|l| l.trim_start().starts_with(&format!("{key}:"))),
            "config/default.yaml lacks `{key}`"
        );
        assert!(
            docs.contains(&format!("| `{key}` |")),
            "docs/parameters.md lacks `{key}`"
        );
        if key != "obstacle_topics" {
            assert_eq!(
                d.values[&key], default,
                "config/default.yaml: `{key}` is not the default"
            );
        }
    }
}

#[test]
fn invalid_values_stop_the_node_naming_the_key() {
    let cases: &[(&[&str], &str)] = &[
        (&["-p", "horizon:=-1"], "`horizon`"),
        (&["-p", "time_step:=fast"], "`time_step`"),
        (&["-p", "obstacle_types:=['Twist']"], "`obstacle_types`"),
        (&["-p", "window_max_s:=0.1"], "`window_max_s`"),
        (&["-p", "optimizer:=magic"], "`optimizer`"),
        (&["-p", "horizn:=2.0"], "`horizn`"),
        (&["-r", "__node:=bad name"], "bad name"),
    ];
    for (extra, key) in cases {
        let out = Command::new(common::bin())
            .args([
                "run",
                "--check",
                "--ros-args",
                "-p",
                "obstacle_topics:=['/uav/pose']",
            ])
            .args(*extra)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{extra:?} was accepted");
        assert!(err.contains(key), "{extra:?}: {err}");
    }
    let out = Command::new(common::bin())
        .args(["run", "--check"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("`obstacle_topics`"));
    // A good command line prints the effective parameters as a parameter file that loads again.
    let out = common::run_ok(
        Command::new(common::bin()).args([
            "run",
            "--check",
            "--ros-args",
            "-p",
            "obstacle_topics:=['/a/pose', '/b/pose']",
            "-p",
            "horizon:=3",
        ]),
        "run --check",
    );
    let dir = common::tempdir();
    let f = dir.path().join("effective.yaml");
    std::fs::write(&f, &out.stdout).unwrap();
    let s = Settings::load(
        &[f],
        &RosArgs::default(),
        "/obstacle_forecaster",
        "obstacle_forecaster",
    )
    .unwrap();
    assert_eq!(s.node.horizon_s, 3.0);
    assert_eq!(s.node.obstacles[1].id, "b");
}

#[test]
fn yaml_booleans_in_a_parameter_file_are_booleans_as_in_rcl() {
    let dir = common::tempdir();
    let check = |markers: &str| {
        let f = dir.path().join("bools.yaml");
        std::fs::write(
            &f,
            format!(
                "obstacle_forecaster:\n  ros__parameters:\n    obstacle_topics: ['/uav/pose']\n    publish_markers: {markers}\n"
            ),
        )
        .unwrap();
        Command::new(common::bin())
            .args(["run", "--check", "--params-file"])
            .arg(&f)
            .output()
            .unwrap()
    };
    for (word, want) in [("yes", true), ("On", true), ("no", false), ("OFF", false)] {
        let out = check(word);
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "`publish_markers: {word}`: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            text.contains(&format!("publish_markers: {want}")),
            "`publish_markers: {word}`: {text}"
        );
    }
    // Quoted, it is a string: refused naming the key and the type.
    let out = check("'yes'");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "`publish_markers: 'yes'` was accepted"
    );
    assert!(
        err.contains("`publish_markers`") && err.contains("string"),
        "{err}"
    );
}

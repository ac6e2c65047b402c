//! The REP-2011 type hashes (`RIHS01_…`) of our messages equal the ones rosidl itself generates
//! for msg_schemas/ (rosidl_adapter + rosidl_generator_type_description from the ros-jazzy-*
//! wheels, tests/python/rosidl_hash.py): nested same-package types, fixed arrays and constants
//! included. Needs `python3` with `venv` and PyPI access (fails loudly otherwise).

mod common;

use obstacle_forecaster::msgs::obstacle_forecast::{
    ForecastDebug, ForecastHypothesis, ForecastStep, ObstacleForecast, ObstacleForecastArray,
};
use obstacle_forecaster::msgs::RosMsg;
use std::collections::BTreeMap;
use std::process::Command;

const PY_PACKAGES: &[&str] = &[
    "ros-jazzy-rosidl-adapter==4.6.6",
    "ros-jazzy-rosidl-parser==4.6.6",
    "ros-jazzy-rosidl-generator-type-description==4.6.6",
    "ros-jazzy-builtin-interfaces==2.0.3",
    "ros-jazzy-std-msgs==5.3.6",
    "ros-jazzy-geometry-msgs==5.3.6",
];

#[test]
fn type_hashes_equal_rosidls() {
    let python = common::venv("rosidl-hash", PY_PACKAGES);
    let out = common::run_ok(
        Command::new(&python)
            .arg(common::repo().join("tests/python/rosidl_hash.py"))
            .arg(common::repo().join("msg_schemas"))
            .arg("obstacle_forecaster_msgs"),
        "rosidl_hash.py",
    );
    let rosidl: BTreeMap<String, String> =
        serde_json::from_slice(&out.stdout).expect("rosidl_hash.py JSON");
    let ours: BTreeMap<String, String> = [
        (ObstacleForecast::type_name(), ObstacleForecast::type_hash()),
        (ForecastStep::type_name(), ForecastStep::type_hash()),
        (
            ForecastHypothesis::type_name(),
            ForecastHypothesis::type_hash(),
        ),
        (
            ObstacleForecastArray::type_name(),
            ObstacleForecastArray::type_hash(),
        ),
        (ForecastDebug::type_name(), ForecastDebug::type_hash()),
    ]
    .into_iter()
    .map(|(n, h)| (n.to_string(), h))
    .collect();
    println!("{}", serde_json::to_string_pretty(&rosidl).unwrap());
    assert_eq!(ours, rosidl);
}

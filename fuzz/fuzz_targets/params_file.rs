//! ROS 2 parameter files, from the file's text to validated settings: `yaml::parse` (rcl's scalar
//! typing, depth limit), `node::params_file::parse` (node sections, wildcards, flattening) and
//! `Settings::load_parsed` (types, ranges, cross-key checks).
//!
//! Properties: no panic; errors stay short; valid settings print (`run --check`) as a parameter
//! file that loads back to the same values.
#![no_main]

use libfuzzer_sys::fuzz_target;
use obstacle_forecaster::cli::run::params_yaml;
use obstacle_forecaster::node::params_file;
use obstacle_forecaster::node::ros_args::RosArgs;
use obstacle_forecaster::node::settings::Settings;

const NODE: &str = "obstacle_forecaster";
const FQ: &str = "/obstacle_forecaster";
/// Longest error message accepted, bytes.
const MAX_ERROR: usize = 1024;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let pairs = match params_file::parse(text, FQ) {
        Ok(p) => p,
        Err(e) => {
            assert!(e.to_string().len() < MAX_ERROR, "{e}");
            return;
        }
    };
    match Settings::load_parsed(&pairs, &RosArgs::default(), NODE) {
        Ok(s) => {
            let printed = params_yaml(&s);
            let again = params_file::parse(&printed, FQ)
                .unwrap_or_else(|e| panic!("printed settings do not parse: {e}\n{printed}"));
            let back = Settings::load_parsed(&again, &RosArgs::default(), NODE)
                .unwrap_or_else(|e| panic!("printed settings do not load: {e}\n{printed}"));
            assert_eq!(back.values, s.values, "{printed}");
        }
        Err(e) => assert!(e.to_string().len() < MAX_ERROR, "{e}"),
    }
});

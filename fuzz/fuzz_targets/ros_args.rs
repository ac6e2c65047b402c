//! The `--ros-args` command line, from the words after the subcommand to validated settings:
//! `RosArgs::parse` (`-p` values as YAML, `-r` rules), `NameContext::new` (`__node`, `__ns`) and
//! `Settings::load`. The input is the argument list, words separated by NUL bytes (as argv).
//! `--params-file` paths are dropped before loading (the file parser has its own target).
//!
//! Properties: no panic; errors stay short; every topic of valid settings resolves to a valid
//! name or a clear error; valid settings print as a parameter file that loads back to the same
//! values.
#![no_main]

use libfuzzer_sys::fuzz_target;
use obstacle_forecaster::cli::run::params_yaml;
use obstacle_forecaster::node::names::NameContext;
use obstacle_forecaster::node::params_file;
use obstacle_forecaster::node::ros_args::RosArgs;
use obstacle_forecaster::node::settings::Settings;

const NODE: &str = "obstacle_forecaster";
/// Longest error message accepted, bytes.
const MAX_ERROR: usize = 1024;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let words: Vec<&str> = text.split('\0').collect();
    let mut ros = match RosArgs::parse(&words) {
        Ok(r) => r,
        Err(e) => {
            assert!(e.to_string().len() < MAX_ERROR, "{e}");
            return;
        }
    };
    ros.params_files.clear();
    let names = match NameContext::new(NODE, "/", &ros.remaps) {
        Ok(n) => n,
        Err(e) => {
            assert!(e.to_string().len() < MAX_ERROR, "{e}");
            return;
        }
    };
    let fq = names.fq_node_name();
    let s = match Settings::load(&[], &ros, &fq, &names.node) {
        Ok(s) => s,
        Err(e) => {
            assert!(e.to_string().len() < MAX_ERROR, "{e}");
            return;
        }
    };
    for ob in &s.node.obstacles {
        for t in [
            ob.topic.clone(),
            format!("{}/predicted_path", ob.id),
            format!("{}/forecast", ob.id),
        ] {
            if let Err(e) = names.topic(&t) {
                assert!(e.to_string().len() < MAX_ERROR, "{e}");
            }
        }
    }
    let printed = params_yaml(&s);
    let again = params_file::parse(&printed, &format!("/{NODE}"))
        .unwrap_or_else(|e| panic!("printed settings do not parse: {e}\n{printed}"));
    let back = Settings::load_parsed(&again, &RosArgs::default(), NODE)
        .unwrap_or_else(|e| panic!("printed settings do not load: {e}\n{printed}"));
    assert_eq!(back.values, s.values, "{printed}");
});

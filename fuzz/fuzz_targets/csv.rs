//! The trajectory CSV readers, from bytes as a file holds them: `convert`'s
//! (`bag::csv::read_csv_from`) and `eval`'s (`eval::data::read_from`, multi-track).
//!
//! Properties: no panic; what is read is finite, and each eval track strictly increasing in
//! time; errors stay short (they never echo an unbounded field).
#![no_main]

use libfuzzer_sys::fuzz_target;
use obstacle_forecaster::bag::csv::{read_csv_from, TimeUnit};
use obstacle_forecaster::eval::data::{read_from, TimeUnit as EvalUnit};
use std::path::Path;

/// Longest error message accepted, bytes.
const MAX_ERROR: usize = 512;

fuzz_target!(|data: &[u8]| {
    match read_csv_from(data, Path::new("fuzz.csv"), TimeUnit::Seconds) {
        Ok(samples) => {
            assert!(!samples.is_empty());
            for s in &samples {
                assert!(
                    s.t.is_finite() && s.p.iter().all(|v| v.is_finite()),
                    "{s:?}"
                );
            }
        }
        Err(e) => assert!(e.to_string().len() < MAX_ERROR, "{e}"),
    }
    match read_from(data, "fuzz.csv", "fuzz", EvalUnit::S) {
        Ok(tracks) => {
            for t in &tracks {
                assert!(t.name.len() < MAX_ERROR, "{}", t.name.len());
                for w in t.samples.windows(2) {
                    assert!(w[0].t < w[1].t, "{:?}", &w);
                }
                for s in &t.samples {
                    assert!(
                        s.t.is_finite() && s.p.iter().all(|v| v.is_finite()),
                        "{s:?}"
                    );
                }
            }
        }
        Err(e) => assert!(e.to_string().len() < MAX_ERROR, "{e}"),
    }
});

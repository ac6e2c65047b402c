//! Which SIMD code path the engine's kernels take (x86_64): the widest the CPU has, unless the
//! environment variable `OBSTACLE_FORECASTER_SIMD` asks for a narrower one — `avx2` (no AVX-512),
//! `scalar` (neither) or `auto` (the default) — so that each path can be measured and tested on one
//! machine. A path the CPU lacks is never taken. Read once per process.

use std::sync::OnceLock;

/// The environment variable that narrows the SIMD path.
pub const ENV: &str = "OBSTACLE_FORECASTER_SIMD";

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Level {
    Scalar,
    Avx2,
    Avx512,
}

fn allowed() -> Level {
    static L: OnceLock<Level> = OnceLock::new();
    *L.get_or_init(|| match std::env::var(ENV).as_deref() {
        Ok("scalar") => Level::Scalar,
        Ok("avx2") => Level::Avx2,
        _ => Level::Avx512,
    })
}

/// True when the AVX-512F path may run (the CPU has it and the environment allows it).
#[cfg(target_arch = "x86_64")]
pub fn avx512() -> bool {
    allowed() >= Level::Avx512 && std::arch::is_x86_feature_detected!("avx512f")
}

/// True when the AVX2 path may run (the CPU has it and the environment allows it).
#[cfg(target_arch = "x86_64")]
pub fn avx2() -> bool {
    allowed() >= Level::Avx2 && std::arch::is_x86_feature_detected!("avx2")
}

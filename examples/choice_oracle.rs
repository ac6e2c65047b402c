//! How much the choice between the identified model and the CV / CA fallbacks is worth, and how
//! much any choice could be worth: runs the default `wsindy` forecaster over a trajectory file on
//! a schedule like the horizon protocol's (a 2 s forecast on the first sample at or after each
//! 0.1 s tick, from 1 s after a track's first sample; `eval` forecasts at the ticks themselves, so
//! the forecast count differs a little) and prints the engine's own 1 s scores (RMSE, m, mean over the forecasts where model,
//! CV and CA all existed) of the emitted path, each candidate alone (model, CV, CA, still), and the
//! per-forecast best candidate (an oracle: no causal choice of one candidate can beat it).
//!
//! Run: `cargo run --release --example choice_oracle -- FILE [s|ms]`
//! (e.g. `tests/fixtures/data/UAV_takeoff.txt ms`).

use obstacle_forecaster::engine::config::EngineConfig;
use obstacle_forecaster::engine::forecaster::{ChoiceStats, Forecaster, Method};
use obstacle_forecaster::engine::{ForecastRequest, Predictor};
use obstacle_forecaster::eval::data::{load, TimeUnit};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let file = args
        .next()
        .ok_or_else(|| anyhow::anyhow!("usage: choice_oracle FILE [s|ms]"))?;
    let unit = match args.next().as_deref() {
        Some("ms") => TimeUnit::Ms,
        None | Some("s") => TimeUnit::S,
        Some(u) => anyhow::bail!("time unit must be s or ms, not {u}"),
    };
    let req = ForecastRequest {
        horizon_s: 2.0,
        dt_s: 0.05,
    };
    let mut total = ChoiceStats::default();
    for track in load(&file, unit)? {
        let mut f = Forecaster::new(EngineConfig::default(), Method::Weak)?;
        let Some(t0) = track.samples.first().map(|s| s.t) else {
            continue;
        };
        let mut next = t0 + 1.0;
        for s in &track.samples {
            f.push(*s);
            if s.t >= next {
                f.forecast(&req);
                while next <= s.t {
                    next += 0.1;
                }
            }
        }
        let st = f.choice_stats();
        total.n += st.n;
        total.n_still += st.n_still;
        total.emitted += st.emitted;
        total.oracle += st.oracle;
        for k in 0..4 {
            total.candidates[k] += st.candidates[k];
        }
    }
    let n = total.n.max(1) as f64;
    let [m, v, a, _] = total.candidates.map(|x| x / n);
    let still = total.candidates[3] / total.n_still.max(1) as f64;
    println!(
        "{file}: {} scored forecasts; 1 s RMSE (m): emitted {:.4}, model {m:.4}, cv {v:.4}, ca {a:.4}, still {still:.4} (over {} with a still path), per-forecast best candidate {:.4} ({:.2} x emitted)",
        total.n,
        total.emitted / n,
        total.n_still,
        total.oracle / n,
        total.oracle / total.emitted.max(1e-300)
    );
    Ok(())
}

//! What the thesis frisbee protocol's clean-data score measures: runs `wsindy` and `ca-kf` on a
//! file under `--protocol thesis-frisbee` (0 % noise; the input is the 15-sample centred moving
//! average of the track, see src/eval/protocol.rs) and prints each method's mean per-cycle RMSE
//! (m, over the predicted samples and the three axes) scored against the clean track, as the
//! thesis table does, and against the smoothed input the protocol feeds it.
//!
//! Run: `cargo run --release --example thesis_input_score -- FILE` (e.g. `seed/Frisbee.csv` of the
//! data folder).

use obstacle_forecaster::engine::config::EngineConfig;
use obstacle_forecaster::engine::PredictorKind;
use obstacle_forecaster::eval::data::{load, TimeUnit};
use obstacle_forecaster::eval::methods::{make, Setup};
use obstacle_forecaster::eval::metrics::Cycle;
use obstacle_forecaster::eval::protocol::{prepare, run_predictor, Options, Protocol};

/// Mean over cycles of each cycle's RMSE (m).
fn mean_rmse(cycles: &[Cycle]) -> f64 {
    let per: Vec<f64> = cycles
        .iter()
        .filter(|c| !c.steps.is_empty())
        .map(|c| {
            let ss: f64 = c.steps.iter().flat_map(|s| s.err).map(|e| e * e).sum();
            (ss / (3 * c.steps.len()) as f64).sqrt()
        })
        .collect();
    per.iter().sum::<f64>() / per.len().max(1) as f64
}

fn main() -> anyhow::Result<()> {
    let file = std::env::args()
        .nth(1)
        .ok_or_else(|| anyhow::anyhow!("usage: thesis_input_score FILE"))?;
    let protocol = Protocol::ThesisFrisbee;
    let preset = protocol.preset().expect("a thesis protocol");
    let mut setup = Setup::new(EngineConfig::default());
    setup.window_s = Some((preset.wmin, preset.wmax));
    let opts = Options {
        horizon_s: 2.0,
        every_s: 0.1,
        noise: 0.0,
        noise_seed: 100,
    };
    let tracks = load(&file, TimeUnit::S)?;
    for kind in [PredictorKind::Wsindy, PredictorKind::CaKf] {
        let (mut clean, mut smoothed) = (Vec::new(), Vec::new());
        for (i, track) in tracks.iter().enumerate() {
            let (input, truth) = prepare(track, i, protocol, &opts);
            for (scored, against) in [(&mut clean, &truth), (&mut smoothed, &input)] {
                let mut pred = make(kind, &setup)?;
                let run = run_predictor(
                    pred.as_mut(),
                    &setup,
                    protocol,
                    &opts,
                    &input,
                    against,
                    false,
                );
                scored.extend(run.cycles);
            }
        }
        println!(
            "{kind:?}: {} cycles; mean RMSE against the clean track {:.4} m, against the smoothed input {:.4} m",
            clean.len(),
            mean_rmse(&clean),
            mean_rmse(&smoothed)
        );
    }
    Ok(())
}

//! An SVG picture of a run: top view (x–y) and height over time (z–t), truth as a line and the
//! measured samples as dots, so a reader sees what a bag holds.

use super::SimRun;
use plotters::prelude::*;

/// Most measured samples drawn per panel.
const MAX_DOTS: usize = 400;

/// Why a plot could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The run has no samples to draw.
    #[error("nothing to plot: the run has no truth samples")]
    Empty,
    /// The drawing backend failed.
    #[error("drawing failed: {0}")]
    Draw(String),
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    let pad = ((hi - lo) * 0.05).max(0.05);
    (lo - pad, hi + pad)
}

/// The run as an SVG document (900 × 420 px).
pub fn svg(run: &SimRun) -> Result<String, PlotError> {
    let track = run.tracks.first().ok_or(PlotError::Empty)?;
    if track.truth.is_empty() {
        return Err(PlotError::Empty);
    }
    let err = |e: &dyn std::fmt::Display| PlotError::Draw(e.to_string());
    let t0 = run.t0_ns as f64 * 1e-9;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (900, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        // At most ~400 dots per panel keeps the file small; the title says which ones are shown.
        let stride = track.measured.len().div_ceil(MAX_DOTS).max(1);
        let shown = if stride == 1 {
            String::new()
        } else {
            format!(", 1 in {stride} drawn")
        };
        let title = format!(
            "{}: /{}/pose ({} samples{shown}, dots) and /{}/pose_truth (line), frame {}",
            run.scenario,
            track.id,
            track.measured.len(),
            track.id,
            run.frame_id
        );
        let dots = || track.measured.iter().step_by(stride);
        let root = root
            .titled(&title, ("sans-serif", 16))
            .map_err(|e| err(&e))?;
        let (left, right) = root.split_horizontally(450);
        let all = || track.truth.iter().chain(track.measured.iter());
        // Top view with equal axis scales.
        let (mut x0, mut x1) = range(all().map(|s| s.p[0]));
        let (mut y0, mut y1) = range(all().map(|s| s.p[1]));
        let span = (x1 - x0).max(y1 - y0);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        (x0, x1, y0, y1) = (
            cx - span / 2.0,
            cx + span / 2.0,
            cy - span / 2.0,
            cy + span / 2.0,
        );
        let mut top = ChartBuilder::on(&left)
            .caption("top view", ("sans-serif", 14))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        top.configure_mesh()
            .x_desc("x (m, east)")
            .y_desc("y (m, north)")
            .draw()
            .map_err(|e| err(&e))?;
        top.draw_series(dots().map(|s| Circle::new((s.p[0], s.p[1]), 2, RED.mix(0.5).filled())))
            .map_err(|e| err(&e))?;
        top.draw_series(LineSeries::new(
            track.truth.iter().map(|s| (s.p[0], s.p[1])),
            BLUE.stroke_width(2),
        ))
        .map_err(|e| err(&e))?;

        let (t_lo, t_hi) = range(all().map(|s| s.t - t0));
        let (z_lo, z_hi) = range(all().map(|s| s.p[2]));
        let mut side = ChartBuilder::on(&right)
            .caption("height over time", ("sans-serif", 14))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(t_lo..t_hi, z_lo..z_hi)
            .map_err(|e| err(&e))?;
        side.configure_mesh()
            .x_desc(format!("t - {t0:.0} s"))
            .y_desc("z (m, up)")
            .draw()
            .map_err(|e| err(&e))?;
        side.draw_series(dots().map(|s| Circle::new((s.t - t0, s.p[2]), 2, RED.mix(0.5).filled())))
            .map_err(|e| err(&e))?;
        side.draw_series(LineSeries::new(
            track.truth.iter().map(|s| (s.t - t0, s.p[2])),
            BLUE.stroke_width(2),
        ))
        .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(out)
}

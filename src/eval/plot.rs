//! `eval --plot OUT.svg`: left, the longest track's truth with forecasts of every method (on the two
//! axes along which the truth extends most); right, mean Euclidean error against lead time, one
//! line per method.

use super::{EvalError, Report};
use plotters::prelude::*;

const COLORS: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(127, 127, 127),
];
const AXES: [&str; 3] = ["x", "y", "z"];
/// Forecasts drawn per method.
const SHOWN: usize = 10;

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-3);
    (lo - pad, hi + pad)
}

/// Draws `report` to `path` as SVG.
pub fn plot(report: &Report, path: &str) -> Result<(), EvalError> {
    draw(report, path).map_err(|source| EvalError::Plot {
        path: path.to_string(),
        source,
    })
}

fn draw(report: &Report, path: &str) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let root = SVGBackend::new(path, (1400, 620)).into_drawing_area();
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(760);
    let truth = &report.first_truth;
    // The two axes with the largest extent.
    let mut ext: Vec<(usize, f64)> = (0..3)
        .map(|a| {
            let (lo, hi) = range(truth.iter().map(|s| s.p[a]));
            (a, hi - lo)
        })
        .collect();
    ext.sort_by(|a, b| b.1.total_cmp(&a.1));
    let (ax, ay) = (ext[0].0.min(ext[1].0), ext[0].0.max(ext[1].0));
    let (x0, x1) = range(truth.iter().map(|s| s.p[ax]));
    let (y0, y1) = range(truth.iter().map(|s| s.p[ay]));
    let mut chart = ChartBuilder::on(&left)
        .caption(
            format!(
                "{}: truth and forecasts ({} vs {})",
                report.first_name, AXES[ay], AXES[ax]
            ),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(format!("{} (m)", AXES[ax]))
        .y_desc(format!("{} (m)", AXES[ay]))
        .draw()?;
    chart
        .draw_series(LineSeries::new(
            truth
                .iter()
                .step_by(truth.len() / 2000 + 1)
                .map(|s| (s.p[ax], s.p[ay])),
            BLACK.stroke_width(2),
        ))?
        .label("truth")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(2)));
    let inside = |p: &[f64; 3]| p[ax] >= x0 && p[ax] <= x1 && p[ay] >= y0 && p[ay] <= y1;
    for (mi, r) in report.results.iter().enumerate() {
        let color = COLORS[mi % COLORS.len()];
        let stride = (r.kept.len() / SHOWN).max(1);
        let mut first = true;
        for k in r.kept.iter().step_by(stride).take(SHOWN) {
            // Clip at the first point leaving the plot (diverging forecasts stay readable).
            let pts: Vec<(f64, f64)> =
                k.p.iter()
                    .take_while(|p| inside(p))
                    .map(|p| (p[ax], p[ay]))
                    .collect();
            let s = chart.draw_series(LineSeries::new(pts, color.stroke_width(1)))?;
            if first {
                s.label(r.method.name())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
                first = false;
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;

    let (l0, l1) = range(
        report
            .results
            .iter()
            .flat_map(|r| r.by_lead.iter().map(|p| p.0))
            .chain([0.0]),
    );
    let (_, e1) = range(
        report
            .results
            .iter()
            .flat_map(|r| r.by_lead.iter().map(|p| p.1))
            .chain([0.0]),
    );
    let mut chart = ChartBuilder::on(&right)
        .caption("mean error vs lead time (all tracks)", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(l0.max(0.0)..l1, 0.0..e1)?;
    chart
        .configure_mesh()
        .x_desc("lead time (s)")
        .y_desc("mean Euclidean error (m)")
        .draw()?;
    for (mi, r) in report.results.iter().enumerate() {
        let color = COLORS[mi % COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                r.by_lead.iter().copied(),
                color.stroke_width(2),
            ))?
            .label(r.method.name())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

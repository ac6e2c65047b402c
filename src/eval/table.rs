//! Output of an evaluation: one JSON object per method per line, or a readable table.

use super::MethodResult;
use serde::Serialize;

#[derive(Serialize)]
struct Line<'a> {
    file: &'a str,
    method: &'a str,
    protocol: &'a str,
    noise: f64,
    tracks: usize,
    /// The oracle's grid point (oracles only).
    #[serde(skip_serializing_if = "Option::is_none")]
    oracle: Option<super::methods::GridPoint>,
    #[serde(flatten)]
    summary: &'a super::metrics::Summary,
}

/// The JSON line of one result (keys: file, method, protocol, noise, tracks, for an oracle
/// `oracle: {q_scale, r_scale}`, then every
/// [`super::metrics::Summary`] field; undefined figures are `null`).
pub fn json_line(r: &MethodResult) -> String {
    let line = Line {
        file: &r.file,
        method: r.method.name(),
        protocol: r.protocol.name(),
        noise: r.noise,
        tracks: r.tracks,
        oracle: r.oracle,
        summary: &r.summary,
    };
    serde_json::to_string(&line).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
}

fn num(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) if x.abs() >= 1e5 => format!("{x:.3e}"),
        Some(x) => format!("{x:.digits$}"),
        None => "-".into(),
    }
}

fn int(v: Option<usize>) -> String {
    v.map(|x| x.to_string()).unwrap_or_else(|| "-".into())
}

/// A readable table, one row per method (m, %, ms; `-` where undefined).
pub fn text_table(results: &[MethodResult]) -> String {
    let mut out = String::new();
    if let Some(r) = results.first() {
        out.push_str(&format!(
            "file {}  protocol {}  noise {}  tracks {}  cycles {}\n",
            r.file,
            r.protocol.name(),
            r.noise,
            r.tracks,
            r.summary.cycles
        ));
    }
    let head = [
        "method", "rmse", "ade", "fde", "ade@0.5", "ade@1", "ade@2", "fde@1", "fde@2", "cov90%",
        "empty", "fallb", "ms p50", "ms p99",
    ];
    let rows: Vec<Vec<String>> = results
        .iter()
        .map(|r| {
            let s = &r.summary;
            vec![
                r.method.name().to_string(),
                num(s.rmse, 4),
                num(s.ade, 4),
                num(s.fde, 4),
                num(s.ade_0_5, 4),
                num(s.ade_1, 4),
                num(s.ade_2, 4),
                num(s.fde_1, 4),
                num(s.fde_2, 4),
                num(s.coverage90.map(|c| 100.0 * c), 1),
                int(s.empty_models),
                int(s.fallbacks),
                num(s.refit_ms_p50, 3),
                num(s.refit_ms_p99, 3),
            ]
        })
        .collect();
    let widths: Vec<usize> = (0..head.len())
        .map(|i| {
            rows.iter()
                .map(|r| r[i].len())
                .chain([head[i].len()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let fmt = |cells: Vec<String>| -> String {
        let mut line: Vec<String> = Vec::new();
        for (i, c) in cells.iter().enumerate() {
            line.push(if i == 0 {
                format!("{c:<w$}", w = widths[i])
            } else {
                format!("{c:>w$}", w = widths[i])
            });
        }
        line.join("  ") + "\n"
    };
    out.push_str(&fmt(head.iter().map(|s| s.to_string()).collect()));
    for r in rows {
        out.push_str(&fmt(r));
    }
    out
}

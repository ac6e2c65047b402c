//! The finite-difference linear system for the `sindy` / `esindy` variants (thesis Table 3).
//!
//! Same library, same regression, same selection and ensemble as weak SINDy; only the rows
//! differ: one row per interior sample, with velocities and accelerations from the three-point
//! finite differences on the real (non-uniform) stamps:
//!
//! `v_i = −h₂/(h₁(h₁+h₂)) p_{i−1} + (h₂−h₁)/(h₁h₂) p_i + h₁/(h₂(h₁+h₂)) p_{i+1}`,
//! `a_i = 2 [p_{i−1}/(h₁(h₁+h₂)) − p_i/(h₁h₂) + p_{i+1}/(h₂(h₁+h₂))]`,
//!
//! `G[i, :] = [θ(p_i − p_ref), v_i]`, `b[i, :] = a_i`. Exact for data quadratic in time; noise is
//! amplified by 1/h² — which is the point of the comparison.

use super::library::Library;
use super::weak::{LinearSystem, WeakError};
use super::Sample;
use faer::Mat;

/// Builds the pointwise finite-difference system of a window (strictly increasing stamps).
pub fn build(
    samples: &[Sample],
    p_ref: [f64; 3],
    lib: &Library,
    min_rows: usize,
) -> Result<LinearSystem, WeakError> {
    let n = samples.len();
    if n < 3 || n - 2 < min_rows {
        return Err(WeakError::TooFewSamples {
            have: n,
            need: min_rows + 2,
        });
    }
    let t_ref = samples[n - 1].t;
    let npos = lib.n_pos();
    let rows = n - 2;
    let mut g = Mat::<f64>::zeros(rows, lib.n_cols());
    let mut b = Mat::<f64>::zeros(rows, 3);
    let mut bmag = Mat::<f64>::zeros(rows, 3);
    let mut centers = Vec::with_capacity(rows);
    let mut bnoise = Vec::with_capacity(rows);
    let mut feat = vec![0.0; npos];
    for i in 1..n - 1 {
        let (h1, h2) = (
            samples[i].t - samples[i - 1].t,
            samples[i + 1].t - samples[i].t,
        );
        if !(h1 > 0.0 && h2 > 0.0) {
            return Err(WeakError::DegenerateTime);
        }
        let r = i - 1;
        let rel: [f64; 3] = std::array::from_fn(|a| samples[i].p[a] - p_ref[a]);
        lib.eval_pos(rel, &mut feat);
        for (j, f) in feat.iter().enumerate() {
            g[(r, j)] = *f;
        }
        for a in 0..3 {
            let (pm, p0, pp) = (
                samples[i - 1].p[a] - p_ref[a],
                rel[a],
                samples[i + 1].p[a] - p_ref[a],
            );
            let v = -h2 / (h1 * (h1 + h2)) * pm
                + (h2 - h1) / (h1 * h2) * p0
                + h1 / (h2 * (h1 + h2)) * pp;
            let acc = 2.0 * (pm / (h1 * (h1 + h2)) - p0 / (h1 * h2) + pp / (h2 * (h1 + h2)));
            g[(r, npos + a)] = v;
            b[(r, a)] = acc;
            bmag[(r, a)] = 2.0
                * ((pm / (h1 * (h1 + h2))).abs()
                    + (p0 / (h1 * h2)).abs()
                    + (pp / (h2 * (h1 + h2))).abs());
        }
        centers.push(samples[i].t - t_ref);
        let (c1, c2, c3) = (
            2.0 / (h1 * (h1 + h2)),
            2.0 / (h1 * h2),
            2.0 / (h2 * (h1 + h2)),
        );
        bnoise.push((c1 * c1 + c2 * c2 + c3 * c3).sqrt());
    }
    let tl: Vec<f64> = samples.iter().map(|s| s.t - t_ref).collect();
    let pl: Vec<[f64; 3]> = samples
        .iter()
        .map(|s| std::array::from_fn(|a| s.p[a] - p_ref[a]))
        .collect();
    let noise = super::weak::noise_level(&tl, &pl);
    Ok(LinearSystem {
        g,
        b,
        bmag,
        centers,
        half_width: 0.0,
        bnoise,
        noise,
        products: Default::default(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::config::Coupling;

    #[test]
    fn exact_for_quadratics_on_uneven_stamps() {
        let ts = [0.0, 0.03, 0.1, 0.12, 0.2, 0.31];
        let s: Vec<Sample> = ts
            .iter()
            .map(|&t| Sample::new(t, [2.0 * t, -4.905 * t * t, 1.0]))
            .collect();
        let lib = Library::new(Coupling::Axis, 1);
        let sys = build(&s, s[5].p, &lib, 2).unwrap();
        for r in 0..sys.rows() {
            assert!((sys.b[(r, 1)] + 9.81).abs() < 1e-9);
            assert!((sys.g[(r, lib.vel_col(0))] - 2.0).abs() < 1e-12);
        }
    }
}

//! Candidate terms of the acceleration equations and their names.
//!
//! The engine identifies a **second-order** model, one equation per axis:
//!
//! `p̈_i = Σ_j ξ_ij θ_j(p, ṗ)`, with columns θ = `[1, x, y, z, (monomials of x, y, z of degree 2..d), vx, vy, vz]`.
//!
//! Why second order: ballistic flight (p̈ = g), a circle at constant rate (p̈ = −ω²(p − c)) and a
//! damped oscillator are then *exactly* affine in the library, so noise-free data are recovered to
//! rounding, and the affine model integrates exactly with a matrix exponential. Velocity enters only
//! linearly, so the weak form moves its derivative onto the test function (no derivative of data).
//!
//! Positions in the library are **relative to a reference point** (the window's last sample, see
//! `weak.rs`): that keeps the constant and position columns well conditioned even for coordinates
//! of 1e7 m. A fitted `1` term therefore absorbs `B p_ref`.
//!
//! With [`Coupling::Axis`] (default) the equation of axis i only sees `1`, powers of its own
//! coordinate and its own velocity: 3 columns at degree 1. It represents all three target motions,
//! keeps the regression tiny and avoids the exact collinearity of a planar circle in the coupled
//! library (there `ẍ = −ω²(x − c_x)` and `ẍ = −ω ẏ` fit equally well). [`Coupling::Full`] offers
//! every column to every equation.

use super::config::Coupling;

/// One library column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Column {
    /// The constant 1.
    Const,
    /// A monomial x^a y^b z^c of the (relative) position, degree a + b + c ≥ 1.
    Mono([u8; 3]),
    /// The velocity component of axis 0, 1 or 2.
    Vel(usize),
}

/// The candidate library: its columns and which of them each equation may use.
#[derive(Clone, Debug, PartialEq)]
pub struct Library {
    cols: Vec<Column>,
    /// Number of leading columns that are functions of position only (Const and Mono).
    n_pos: usize,
    eq_cols: [Vec<usize>; 3],
    degree: usize,
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl Library {
    /// The library for a coupling and a polynomial degree (clamped to 1..=3).
    pub fn new(coupling: Coupling, degree: usize) -> Self {
        let degree = degree.clamp(1, 3);
        let mut cols = vec![Column::Const];
        for d in 1..=degree as u8 {
            // monomials of total degree d in lexicographic order (x first)
            for a in (0..=d).rev() {
                for b in (0..=(d - a)).rev() {
                    let c = d - a - b;
                    cols.push(Column::Mono([a, b, c]));
                }
            }
        }
        let n_pos = cols.len();
        for i in 0..3 {
            cols.push(Column::Vel(i));
        }
        let eq_cols = std::array::from_fn(|i| {
            (0..cols.len())
                .filter(|&j| match (coupling, cols[j]) {
                    (Coupling::Full, _) => true,
                    (Coupling::Axis, Column::Const) => true,
                    (Coupling::Axis, Column::Mono(e)) => (0..3).all(|k| k == i || e[k] == 0),
                    (Coupling::Axis, Column::Vel(k)) => k == i,
                })
                .collect()
        });
        Self {
            cols,
            n_pos,
            eq_cols,
            degree,
        }
    }

    /// All columns, position-only ones first.
    pub fn columns(&self) -> &[Column] {
        &self.cols
    }

    /// Number of columns.
    pub fn n_cols(&self) -> usize {
        self.cols.len()
    }

    /// Number of position-only columns (Const and Mono), which come first.
    pub fn n_pos(&self) -> usize {
        self.n_pos
    }

    /// Highest monomial degree.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// Column indices equation `eq` (0, 1, 2 for the accelerations of x, y, z) may use.
    pub fn eq_cols(&self, eq: usize) -> &[usize] {
        &self.eq_cols[eq]
    }

    /// Index of the column `x_axis` (degree-1 monomial).
    pub fn pos_col(&self, axis: usize) -> usize {
        1 + axis
    }

    /// Index of the column `v_axis`.
    pub fn vel_col(&self, axis: usize) -> usize {
        self.n_pos + axis
    }

    /// True when the column is affine in the state (1, x, y, z, vx, vy, vz).
    pub fn is_affine(&self, col: usize) -> bool {
        match self.cols[col] {
            Column::Const | Column::Vel(_) => true,
            Column::Mono(e) => e.iter().map(|&v| v as u32).sum::<u32>() == 1,
        }
    }

    /// Evaluates the position-only columns at relative position `p` (m) into `out[..n_pos]`.
    pub fn eval_pos(&self, p: [f64; 3], out: &mut [f64]) {
        if self.degree == 1 && out.len() >= 4 {
            out[0] = 1.0;
            out[1..4].copy_from_slice(&p);
            return;
        }
        for (o, c) in out.iter_mut().zip(&self.cols[..self.n_pos]) {
            *o = match *c {
                Column::Const => 1.0,
                Column::Mono(e) => {
                    p[0].powi(e[0] as i32) * p[1].powi(e[1] as i32) * p[2].powi(e[2] as i32)
                }
                Column::Vel(_) => unreachable!("velocity columns come after n_pos"),
            };
        }
    }

    /// Human-readable name of a column: `1`, `x`, `x*y`, `z^2`, `vx`.
    pub fn name(&self, col: usize) -> String {
        match self.cols[col] {
            Column::Const => "1".into(),
            Column::Vel(i) => format!("v{}", AXES[i]),
            Column::Mono(e) => {
                let parts: Vec<String> = (0..3)
                    .filter(|&k| e[k] > 0)
                    .map(|k| {
                        if e[k] == 1 {
                            AXES[k].to_string()
                        } else {
                            format!("{}^{}", AXES[k], e[k])
                        }
                    })
                    .collect();
                parts.join("*")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degree_one_axis_library() {
        let l = Library::new(Coupling::Axis, 1);
        let names: Vec<String> = (0..l.n_cols()).map(|c| l.name(c)).collect();
        assert_eq!(names, ["1", "x", "y", "z", "vx", "vy", "vz"]);
        assert_eq!(l.eq_cols(1), &[0, 2, 5]);
        assert_eq!(l.vel_col(2), 6);
        assert_eq!(l.pos_col(0), 1);
        let full = Library::new(Coupling::Full, 1);
        assert_eq!(full.eq_cols(0).len(), 7);
    }

    #[test]
    fn degree_two_monomials() {
        let l = Library::new(Coupling::Full, 2);
        assert_eq!(l.n_pos(), 10);
        assert_eq!(l.name(4), "x^2");
        assert_eq!(l.name(5), "x*y");
        let mut out = vec![0.0; l.n_pos()];
        l.eval_pos([2.0, 3.0, 5.0], &mut out);
        assert_eq!(out, [1.0, 2.0, 3.0, 5.0, 4.0, 6.0, 10.0, 9.0, 15.0, 25.0]);
        assert!(l.is_affine(3) && !l.is_affine(4) && l.is_affine(l.vel_col(0)));
        let a = Library::new(Coupling::Axis, 2);
        assert_eq!(
            a.eq_cols(0).iter().map(|&c| a.name(c)).collect::<Vec<_>>(),
            ["1", "x", "x^2", "vx"]
        );
    }
}

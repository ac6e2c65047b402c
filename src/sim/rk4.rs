//! The classical fixed-step fourth-order Runge–Kutta integrator on a flat state vector.

/// One RK4 step of `dx/dt = f(t, x)` from `(t, x)` over `h` seconds; returns `x(t + h)`.
///
/// `N` is the state dimension; `f` must be a pure function of its arguments (the simulator
/// holds control inputs constant over a step, a zero-order hold).
pub fn step<const N: usize>(
    mut f: impl FnMut(f64, &[f64; N]) -> [f64; N],
    t: f64,
    x: &[f64; N],
    h: f64,
) -> [f64; N] {
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * h, &axpy(x, &k1, 0.5 * h));
    let k3 = f(t + 0.5 * h, &axpy(x, &k2, 0.5 * h));
    let k4 = f(t + h, &axpy(x, &k3, h));
    let mut out = *x;
    for i in 0..N {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

/// `x + a * k`, element-wise.
fn axpy<const N: usize>(x: &[f64; N], k: &[f64; N], a: f64) -> [f64; N] {
    let mut out = *x;
    for i in 0..N {
        out[i] += a * k[i];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponential_decay_is_fourth_order_accurate() {
        // dx/dt = -x, x(0) = 1: x(1) = e^-1. Halving h must cut the error by about 2^4.
        let run = |n: usize| {
            let h = 1.0 / n as f64;
            let mut x = [1.0];
            for k in 0..n {
                x = step(|_, x: &[f64; 1]| [-x[0]], k as f64 * h, &x, h);
            }
            (x[0] - (-1.0f64).exp()).abs()
        };
        let (e1, e2) = (run(10), run(20));
        assert!(e1 < 1e-5, "error {e1}");
        let ratio = e1 / e2;
        assert!((12.0..20.0).contains(&ratio), "convergence ratio {ratio}");
    }
}

//! The first step size of an integration (Hairer & Wanner, Solving ODEs I, II.4), for a method
//! whose local error scales as `h^p`: `order_root(x) = x^(1/p)`.
use nalgebra::SVector;

use super::system::{with_pose_rows, OdeSystem};

/// Explicit-Euler probe of the curvature at `(t, y)` with `f0 = f(t, y)`, one rhs evaluation.
/// Not clipped to any interval, so it carries over. Returns the step and the evaluations spent.
pub(crate) fn initial_step<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    rtol: f64,
    atol: &SVector<f64, N>,
    t: f64,
    y: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    order_root: fn(f64) -> f64,
) -> (f64, u64) {
    // The solver's f leaves a pose's X, Y rows to the system; f1 below is rhs, with them.
    let f0 = &with_pose_rows::<S, N>(y, f0);
    let sc = y.map(|v| rtol * v.abs()) + atol;
    let sc = sc.map(|s| s.max(f64::MIN_POSITIVE));
    let d0 = rms(&y.component_div(&sc));
    let d1 = rms(&f0.component_div(&sc));
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let y1 = y + f0 * h0;
    let mut f1 = SVector::<f64, N>::zeros();
    sys.rhs(t + h0, &y1, &mut f1);
    let d2 = rms(&(f1 - f0).component_div(&sc)) / h0;
    if !d2.is_finite() {
        return (h0, 1);
    }
    let dmax = d1.max(d2);
    let h1 = if dmax <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        order_root(0.01 / dmax)
    };
    let h = (100.0 * h0).min(h1);
    (if h.is_finite() && h > 0.0 { h } else { h0 }, 1)
}

fn rms<const N: usize>(v: &SVector<f64, N>) -> f64 {
    (v.norm_squared() / N.max(1) as f64).sqrt()
}

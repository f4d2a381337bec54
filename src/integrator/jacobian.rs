//! Central differences: the Jacobian of a model without an exact one, and the reference the
//! exact ones are tested against (src/physics/derivative_tests.rs).
use nalgebra::{SMatrix, SVector};

/// Central differences of `f` at `y` in the columns `cols`, writing the rows `rows` of `jac`
/// (other entries are left alone). Column `j` is perturbed by `cbrt(eps) * max(|y_j|,
/// floor[j])`, the step that balances truncation and rounding for a central difference; the
/// floor keeps the step below the scale on which `f` bends (the slip regularisation). Central,
/// not forward: the stencil is symmetric, so mirrored states give mirrored Jacobians. Returns
/// the number of evaluations of `f`.
pub fn central_difference<const N: usize>(
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
    y: &SVector<f64, N>,
    cols: &[usize],
    rows: &[usize],
    floor: &[f64; N],
    jac: &mut SMatrix<f64, N, N>,
) -> u32 {
    for &j in cols {
        let h = f64::EPSILON.cbrt() * y[j].abs().max(floor[j]);
        let (mut yp, mut ym) = (*y, *y);
        yp[j] += h;
        ym[j] -= h;
        let (hi, lo) = (f(&yp), f(&ym));
        for &i in rows {
            jac[(i, j)] = (hi[i] - lo[i]) / (2.0 * h);
        }
    }
    2 * cols.len() as u32
}

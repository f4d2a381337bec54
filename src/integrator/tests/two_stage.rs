//! The two-stage step a landing tries first (ROS2): its order with any Jacobian, its damping of
//! a stiff mode, and the solver's use of it: taken where it meets the tolerance, backed off
//! where it does not.
use nalgebra::{SMatrix, SVector, Vector1, Vector2};

use super::problems::*;
use crate::integrator::lu::Lu;
use crate::integrator::rosenbrock::two_stage::{step, GAMMA};
use crate::integrator::{OdeSystem, Options, Point};

/// `n` fixed two-stage steps over `[0, t]` with Jacobian `jac(y)`; the final state.
fn fixed<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    y0: SVector<f64, N>,
    t: f64,
    n: usize,
    jac: impl Fn(&SVector<f64, N>) -> SMatrix<f64, N, N>,
) -> SVector<f64, N> {
    let opts = Options::new(1.0, SVector::from_element(1.0));
    let h = t / n as f64;
    let mut y = y0;
    for k in 0..n {
        let m = SMatrix::<f64, N, N>::identity() / (h * GAMMA) - jac(&y);
        let lu = Lu::new(m).expect("regular");
        let mut f = SVector::zeros();
        sys.rhs(k as f64 * h, &y, &mut f);
        let at = Point {
            t: k as f64 * h,
            y: &y,
            f: &f,
        };
        y = step(sys, &opts, &lu, at, h).0;
    }
    y
}

/// Order 2 on a nonlinear problem with the exact Jacobian, with half of it, and with none
/// (the W property: the solver keeps its Jacobian across input jumps).
#[test]
fn order_is_two_with_any_jacobian() {
    let exact = |y: &Vector2<f64>| SMatrix::<f64, 2, 2>::new(-1.0, 2.0 * y[1], 0.0, -2.0);
    type Jacobian<'a> = &'a dyn Fn(&Vector2<f64>) -> SMatrix<f64, 2, 2>;
    let jacobians: [(&str, Jacobian); 3] = [
        ("exact", &exact),
        ("half", &|y| exact(y) * 0.5),
        ("zero", &|_| SMatrix::zeros()),
    ];
    for (name, jac) in jacobians {
        let errs: Vec<f64> = [32, 64, 128, 256]
            .iter()
            .map(|&n| {
                (fixed(&Quadratic, Vector2::new(1.0, 1.0), 2.0, n, jac) - quadratic_exact(2.0))
                    .amax()
            })
            .collect();
        for w in errs.windows(2) {
            let p = (w[0] / w[1]).log2();
            assert!((p - 2.0).abs() < 0.3, "{name}: errors {errs:?}, order {p}");
        }
    }
}

/// `y' = -1e4 (y - 1)`: autonomous and stiff, as the two-stage step is used.
struct Relaxation;
impl OdeSystem<1> for Relaxation {
    fn rhs(&self, _t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        dy[0] = -1e4 * (y[0] - 1.0);
    }
}

/// L-stable: one step of h = 0.1 (1000 time constants) from 0 leaves the stiff mode at
/// `R(z)` of its start, `R(z) = (1 + (1 - 2 gamma) z) / (1 - gamma z)^2 -> 0` as `z -> -inf`
/// (not carried, not flipped at full size): 5e-3 at z = -1000, 5e-4 at z = -1e4. A Jacobian
/// far off the stiff mode's (half of it) can amplify it: the error estimate says so, and the
/// solver's ROS34PW2 takes such a step instead.
#[test]
fn a_stiff_mode_is_damped_in_one_step() {
    let r = |z: f64| (1.0 + (1.0 - 2.0 * GAMMA) * z) / (1.0 - GAMMA * z).powi(2);
    for h in [0.1, 1.0] {
        let y = fixed(&Relaxation, Vector1::new(0.0), h, 1, |_| {
            SMatrix::<f64, 1, 1>::new(-1e4)
        });
        let (left, want) = (y[0] - 1.0, -r(-1e4 * h));
        assert!(
            (left - want).abs() < 1e-9 * want.abs(),
            "h {h}: {left:e}, R(z) {want:e}"
        );
        assert!(left.abs() < 5e-3, "h {h}: {left:e} of the start left");
    }
    let h = 0.1;
    let lu = Lu::new(SMatrix::<f64, 1, 1>::new(1.0 / (h * GAMMA) + 0.5e4)).unwrap();
    let (y, f) = (Vector1::new(0.0), Vector1::new(1e4));
    let opts = Options::new(1e-3, SVector::from_element(1e-3));
    let (y1, error) = step(
        &Relaxation,
        &opts,
        &lu,
        Point {
            t: 0.0,
            y: &y,
            f: &f,
        },
        h,
    );
    assert!(
        y1[0].abs() > 2.0 && error > 1e3,
        "stale J: {y1} with error {error}"
    );
}

/// Through the solver, landing on 6000 points of 10 ms: at a loose tolerance nearly every
/// landing is one two-stage step (3 rhs with the end's slope); where its estimate fails (1e-4
/// with a tenth of it as the absolute tolerance) the trials back off and cost little; below
/// 1e-4 none is tried.
#[test]
fn landings_take_two_stages_where_the_tolerance_allows_and_back_off_where_not() {
    for (rtol, atol, at_most_rhs_per_step) in
        [(1e-3, 1e-5, 3.1), (1e-4, 1e-5, 5.05), (1e-6, 1e-8, 5.0)]
    {
        let mut integ = solver::<6>(rtol, atol);
        let mut y = SVector::<f64, 6>::from([0.0, 0.0, 0.0, VL_U, 0.0, 0.0]);
        for k in 0..6000 {
            let (t0, t1) = (k as f64 * 0.01, (k + 1) as f64 * 0.01);
            integ.advance(&VehicleLike, t0, &mut y, t1).unwrap();
        }
        let s = integ.stats().clone();
        let err = (y - vehicle_like_exact(60.0)).amax();
        assert!(err < 1e3 * rtol.max(1e-8), "rtol {rtol:e}: error {err:e}");
        let per_step = (s.n_rhs - 7 * s.n_jac) as f64 / s.n_accepted as f64;
        assert!(
            per_step <= at_most_rhs_per_step,
            "rtol {rtol:e}: {per_step} rhs a step, {s:?}"
        );
        assert!(s.n_rejected <= 60, "rtol {rtol:e}: {s:?}");
    }
}

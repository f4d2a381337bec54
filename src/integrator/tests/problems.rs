//! The test problems, each next to its exact solution where it has one, and the helpers every
//! test file uses.
use nalgebra::{SMatrix, SVector, Vector1, Vector2, Vector3};

use crate::integrator::{
    Bound, IntegratorError, Limit, Method, OdeSystem, Options, Point, Rosenbrock, Solver, Stats,
    Step, Work,
};

/// `y1, y2`: damped rotation (eigenvalues -0.5 +- 2i); `y3' = -(y3 - sin t) + cos t`, which is
/// non-autonomous so the `df/dt` term is exercised. Exact solution below.
pub(super) struct Linear3;
impl OdeSystem<3> for Linear3 {
    fn rhs(&self, t: f64, y: &Vector3<f64>, dy: &mut Vector3<f64>) {
        dy[0] = -0.5 * y[0] + 2.0 * y[1];
        dy[1] = -2.0 * y[0] - 0.5 * y[1];
        dy[2] = -(y[2] - t.sin()) + t.cos();
    }
}
pub(super) fn linear3_exact(t: f64) -> Vector3<f64> {
    // From y(0) = (1, 0, 1).
    let d = (-0.5 * t).exp();
    Vector3::new(
        d * (2.0 * t).cos(),
        -d * (2.0 * t).sin(),
        t.sin() + (-t).exp(),
    )
}

/// `Linear3` with a deliberately wrong Jacobian (half the true one) and `df/dt = 0`: a W-method
/// must keep its order with it.
pub(super) struct Linear3WrongW;
impl OdeSystem<3> for Linear3WrongW {
    fn rhs(&self, t: f64, y: &Vector3<f64>, dy: &mut Vector3<f64>) {
        Linear3.rhs(t, y, dy)
    }
    fn jacobian(
        &self,
        _t: f64,
        _y: &Vector3<f64>,
        _f0: &Vector3<f64>,
        jac: &mut SMatrix<f64, 3, 3>,
    ) -> u32 {
        *jac = SMatrix::<f64, 3, 3>::new(-0.5, 2.0, 0.0, -2.0, -0.5, 0.0, 0.0, 0.0, -1.0) * 0.5;
        0
    }
    fn time_derivative(
        &self,
        _t: f64,
        _y: &Vector3<f64>,
        _f0: &Vector3<f64>,
        dfdt: &mut Vector3<f64>,
    ) -> u32 {
        *dfdt = Vector3::zeros();
        0
    }
}

/// Nonlinear: `y1' = -y1 + y2^2`, `y2' = -2 y2`; from (1, 1):
/// `y2 = e^{-2t}`, `y1 = (4/3) e^{-t} - (1/3) e^{-4t}`.
pub(super) struct Quadratic;
impl OdeSystem<2> for Quadratic {
    fn rhs(&self, _t: f64, y: &Vector2<f64>, dy: &mut Vector2<f64>) {
        dy[0] = -y[0] + y[1] * y[1];
        dy[1] = -2.0 * y[1];
    }
}
pub(super) fn quadratic_exact(t: f64) -> Vector2<f64> {
    Vector2::new(
        4.0 / 3.0 * (-t).exp() - 1.0 / 3.0 * (-4.0 * t).exp(),
        (-2.0 * t).exp(),
    )
}

/// Prothero-Robinson, `y' = -1e4 (y - sin t) + cos t`; from y(0) = 0 the solution is `sin t`.
pub(super) struct ProtheroRobinson;
impl OdeSystem<1> for ProtheroRobinson {
    fn rhs(&self, t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        dy[0] = -1e4 * (y[0] - t.sin()) + t.cos();
    }
}

/// Van der Pol, `mu = 1000`: `y'' - mu (1 - y^2) y' + y = 0` (stiff relaxation oscillation,
/// period ~(3 - 2 ln 2) mu ~ 1614).
pub(super) struct VanDerPol;
impl OdeSystem<2> for VanDerPol {
    fn rhs(&self, _t: f64, y: &Vector2<f64>, dy: &mut Vector2<f64>) {
        dy[0] = y[1];
        dy[1] = 1000.0 * (1.0 - y[0] * y[0]) * y[1] - y[0];
    }
}

/// Shaped like the vehicle: `X, Y, psi` integrate body velocities (non-stiff, nonlinear),
/// `u, v, r` relax toward constants with `lambda = -1e4` (the stiff slip modes).
pub(super) struct VehicleLike;
pub(super) const VL_LAMBDA: f64 = -1e4;
pub(super) const VL_U: f64 = 5.0;
pub(super) const VL_R: f64 = 0.2;
impl OdeSystem<6> for VehicleLike {
    fn rhs(&self, _t: f64, y: &SVector<f64, 6>, dy: &mut SVector<f64, 6>) {
        let (psi, u, v, r) = (y[2], y[3], y[4], y[5]);
        let (s, c) = psi.sin_cos();
        dy[0] = u * c - v * s;
        dy[1] = u * s + v * c;
        dy[2] = r;
        dy[3] = VL_LAMBDA * (u - VL_U);
        dy[4] = VL_LAMBDA * v;
        dy[5] = VL_LAMBDA * (r - VL_R);
    }
}
/// From (0, 0, 0, 5, 0, 0): `r = 0.2 (1 - e^{lambda t})`, `psi = 0.2 t - d(t)` with
/// `d -> 0.2/1e4`; X, Y follow the circle of radius 25 m shifted by that tiny phase.
pub(super) fn vehicle_like_exact(t: f64) -> SVector<f64, 6> {
    let e = (VL_LAMBDA * t).exp();
    let d = VL_R * (1.0 - e) / -VL_LAMBDA;
    let psi = VL_R * t - d;
    let rad = VL_U / VL_R;
    // The phase lag builds up within ~1 ms; after that X, Y are the circle with a constant lag
    // (error of this formula ~ U * 1e-3 * d ~ 1e-7 m).
    SVector::<f64, 6>::from([
        rad * (psi.sin() + d.sin()),
        rad * (d.cos() - psi.cos()),
        psi,
        VL_U,
        0.0,
        VL_R * (1.0 - e),
    ])
}

/// Harmonic oscillator: the step size stays bounded, so a huge interval needs huge step counts.
pub(super) struct Oscillator;
impl OdeSystem<2> for Oscillator {
    fn rhs(&self, _t: f64, y: &Vector2<f64>, dy: &mut Vector2<f64>) {
        dy[0] = y[1];
        dy[1] = -y[0];
    }
}

/// `y' = 1`, but `f` is NaN once `y > 1.5` (a model leaving its domain at t = 0.5). The
/// analytic Jacobian (0) keeps finite differences from probing across the edge.
pub(super) struct NanBeyond;
impl OdeSystem<1> for NanBeyond {
    fn rhs(&self, _t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        dy[0] = if y[0] > 1.5 { f64::NAN } else { 1.0 };
    }
    fn jacobian(
        &self,
        _t: f64,
        _y: &Vector1<f64>,
        _f0: &Vector1<f64>,
        jac: &mut SMatrix<f64, 1, 1>,
    ) -> u32 {
        jac[(0, 0)] = 0.0;
        0
    }
}

/// `f` is NaN everywhere.
pub(super) struct AlwaysNan;
impl OdeSystem<1> for AlwaysNan {
    fn rhs(&self, _t: f64, _y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        dy[0] = f64::NAN;
    }
}

/// `y' = y^2` from 1: blows up at t = 1.
pub(super) struct BlowUp;
impl OdeSystem<1> for BlowUp {
    fn rhs(&self, _t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        dy[0] = y[0] * y[0];
    }
}

/// `y' = lambda y` with the exact Jacobian.
pub(super) struct Dahlquist(pub(super) f64);
impl OdeSystem<1> for Dahlquist {
    fn rhs(&self, _t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        dy[0] = self.0 * y[0];
    }
    fn jacobian(
        &self,
        _t: f64,
        _y: &Vector1<f64>,
        _f0: &Vector1<f64>,
        jac: &mut SMatrix<f64, 1, 1>,
    ) -> u32 {
        jac[(0, 0)] = self.0;
        0
    }
}

/// A ROS34PW2 solver with tolerances `rtol` and `atol` (every state), steps over points at most
/// 1 s long.
pub(super) fn solver<const N: usize>(rtol: f64, atol: f64) -> Ros<N> {
    let options = Options::new(rtol, SVector::from_element(atol)).with_max_step(1.0);
    Solver::with_method(options, Rosenbrock::default())
}

/// A ROS34PW2 solver (the method these tests are of, beside the BDF's in `bdf.rs`).
pub(super) type Ros<const N: usize> = Solver<N, Rosenbrock<N>>;

/// The solver's options changed by `f`.
pub(super) fn set<const N: usize>(s: &mut Ros<N>, f: impl FnOnce(Options<N>) -> Options<N>) {
    s.set_options(f(*s.options()));
}

/// One proposal of the method alone from `(t, y)`, at most `h_max` long.
pub(super) fn propose<S: OdeSystem<N>, const N: usize>(
    method: &mut Rosenbrock<N>,
    sys: &S,
    options: &Options<N>,
    t: f64,
    y: &SVector<f64, N>,
    h_max: f64,
) -> Result<Step<N>, IntegratorError> {
    let mut f = SVector::zeros();
    sys.rhs(t, y, &mut f);
    let (mut stats, mut budget) = (Stats::default(), options.max_steps());
    let mut work = Work {
        options,
        stats: &mut stats,
        budget: &mut budget,
    };
    let limit = Limit {
        bound: Bound::Max(h_max),
        h_pose: f64::INFINITY,
    };
    method.propose(sys, &mut work, Point { t, y, f: &f }, limit)
}

/// Deterministic pseudo-random numbers in [0, 1) (no dev-dependency needed).
pub(super) struct Lcg(pub(super) u64);
impl Lcg {
    pub(super) fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `y' = -y`.
pub(super) struct Quadratic1;
impl OdeSystem<1> for Quadratic1 {
    fn rhs(&self, _t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        dy[0] = -y[0];
    }
}

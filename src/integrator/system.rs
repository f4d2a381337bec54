//! What a model implements to be integrated: `dy/dt = f(t, y)`, optionally its Jacobian and
//! `df/dt`, and the planar pose the solver then integrates by quadrature.
use super::pose::Pose;
use nalgebra::{SMatrix, SVector};

/// An autonomous or time-dependent ODE `dy/dt = f(t, y)`; inputs are held by the implementor.
pub trait OdeSystem<const N: usize> {
    /// The states that form a planar pose driven by body velocities, if any: the integrator
    /// then integrates them by quadrature of the velocities and leaves them out of the error
    /// norm (see [`Pose`]). Default: none.
    const POSE: Option<Pose> = None;

    /// The states this system holds constant (bit `i`: `f_i` is identically 0 and no other
    /// derivative reads `y_i`): a [`HeadSolver`](super::HeadSolver) then steps the others alone.
    /// For a model whose state vector is fixed (a Model Exchange interface) but some of whose
    /// states exist only with an option on. Default: none.
    fn constant_states(&self) -> u64 {
        0
    }

    /// Writes `f(t, y)` into `dy`.
    fn rhs(&self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>);

    /// [`rhs`](Self::rhs) for a system with a [`POSE`](Self::POSE): the rows of its `X` and
    /// `Y` may be left zero. The integrator's steps call this (nothing reads those rows there:
    /// no derivative depends on `X, Y`, and the quadrature replaces them). Default: `rhs`.
    fn rhs_dynamics(&self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        self.rhs(t, y, dy);
    }

    /// [`rhs`](Self::rhs) of the first `M` states, the others at `held`'s (states this system
    /// holds constant): what a [`HeadSolver`](super::HeadSolver) steps. Default: `rhs` of the
    /// whole state; a system that has an `M`-state one inside may call that instead.
    fn head_rhs<const M: usize>(
        &self,
        t: f64,
        y: &SVector<f64, M>,
        held: &SVector<f64, N>,
        dy: &mut SVector<f64, M>,
    ) {
        of_head(y, held, dy, |y, d| self.rhs(t, y, d));
    }

    /// [`rhs_dynamics`](Self::rhs_dynamics) as [`head_rhs`](Self::head_rhs).
    fn head_rhs_dynamics<const M: usize>(
        &self,
        t: f64,
        y: &SVector<f64, M>,
        held: &SVector<f64, N>,
        dy: &mut SVector<f64, M>,
    ) {
        of_head(y, held, dy, |y, d| self.rhs_dynamics(t, y, d));
    }

    /// Writes `df/dy` at `(t, y)` into `jac`; `f0 = f(t, y)` is given. Returns the number of
    /// `rhs` evaluations it spent (for honest statistics). Default: forward differences.
    fn jacobian(
        &self,
        t: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
        jac: &mut SMatrix<f64, N, N>,
    ) -> u32 {
        let mut yp = *y;
        let mut fp = SVector::<f64, N>::zeros();
        for j in 0..N {
            let h = f64::EPSILON.sqrt() * y[j].abs().max(1e-5);
            yp[j] = y[j] + h;
            self.rhs(t, &yp, &mut fp);
            jac.set_column(j, &((fp - f0) / h));
            yp[j] = y[j];
        }
        N as u32
    }

    /// Writes `df/dt` at `(t, y)` into `dfdt`; `f0 = f(t, y)`. Returns the `rhs` evaluations
    /// spent. Used only together with the Jacobian (same reuse policy), so its cost is rare.
    /// Default: one forward difference (exactly zero for a system that ignores `t`). A system
    /// that is autonomous may override this to write zeros and return 0.
    fn time_derivative(
        &self,
        t: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
        dfdt: &mut SVector<f64, N>,
    ) -> u32 {
        // Time is in seconds here, so 1 s is the scale below which |t| stops mattering.
        let tp = t + f64::EPSILON.sqrt() * t.abs().max(1.0);
        let dt = tp - t; // the increment actually representable
        let mut fp = SVector::<f64, N>::zeros();
        self.rhs(tp, y, &mut fp);
        *dfdt = (fp - f0) / dt;
        1
    }
}

/// `f` of the whole state (`y` over the first `M` of `held`), the first `M` rows into `dy`:
/// [`OdeSystem::head_rhs`]'s default.
pub fn of_head<const N: usize, const M: usize>(
    y: &SVector<f64, M>,
    held: &SVector<f64, N>,
    dy: &mut SVector<f64, M>,
    f: impl FnOnce(&SVector<f64, N>, &mut SVector<f64, N>),
) {
    let mut full = *held;
    full.fixed_rows_mut::<M>(0).copy_from(y);
    let mut d = SVector::<f64, N>::zeros();
    f(&full, &mut d);
    dy.copy_from(&d.fixed_rows::<M>(0));
}

/// `f` where a step needs it: [`OdeSystem::rhs_dynamics`] for a system with a pose (its `X, Y`
/// rows are never read in a step), else [`OdeSystem::rhs`].
pub(crate) fn step_rhs<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &SVector<f64, N>,
    f: &mut SVector<f64, N>,
) {
    if S::POSE.is_some() {
        sys.rhs_dynamics(t, y, f);
    } else {
        sys.rhs(t, y, f);
    }
}

/// [`step_rhs`]'s `f` with a pose's rows written ([`Pose::kinematics`]): `rhs` itself, for what
/// compares `f` with `rhs` (a Jacobian by differences, the first step's size).
pub(crate) fn with_pose_rows<S: OdeSystem<N>, const N: usize>(
    y: &SVector<f64, N>,
    f: &SVector<f64, N>,
) -> SVector<f64, N> {
    let mut full = *f;
    if let Some(p) = S::POSE {
        p.kinematics(y, &mut full);
    }
    full
}

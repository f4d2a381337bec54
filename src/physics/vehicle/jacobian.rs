//! The vehicle as the integrator's ODE system: its right-hand side and the exact Jacobian
//! (the kinematic rows by hand, the force rows by forward-mode differentiation).
use super::super::dual::{seeded, tangent_columns};
use super::kinematics::POSE;
use super::types::{idx, State, Vehicle, N_STATES};
use crate::integrator::{OdeSystem, Pose};
use nalgebra::SMatrix;

/// The exact rows of eq. 21 (and `dpsi/dt = r`) in a Jacobian whose first six states are
/// `[X, Y, psi, u, v, r]`; other entries are left alone.
pub fn kinematic_jacobian<const N: usize>(psi: f64, u: f64, v: f64, jac: &mut SMatrix<f64, N, N>) {
    use idx::*;
    let (sin, cos) = psi.sin_cos();
    jac[(X, PSI)] = -u * sin - v * cos;
    jac[(X, U)] = cos;
    jac[(X, V)] = -sin;
    jac[(Y, PSI)] = u * cos - v * sin;
    jac[(Y, U)] = sin;
    jac[(Y, V)] = cos;
    jac[(PSI, R)] = 1.0;
}

impl OdeSystem<N_STATES> for Vehicle {
    /// The forces do not depend on `X, Y, psi`: the pose is integrated by quadrature.
    const POSE: Option<Pose> = Some(POSE);

    fn rhs(&self, _t: f64, y: &State, dy: &mut State) {
        *dy = self.derivatives_and_forces(y).0;
    }

    fn rhs_dynamics(&self, _t: f64, y: &State, dy: &mut State) {
        *dy = self
            .dynamics_at(&(*y).into(), self.inputs.omegas())
            .0
            .into();
    }

    /// Exact: the kinematic rows by hand, the force rows by forward-mode differentiation in
    /// `(u, v, r)` (the forces do not depend on `X, Y, psi`). No `rhs` evaluation.
    fn jacobian(
        &self,
        _t: f64,
        y: &State,
        _f0: &State,
        jac: &mut SMatrix<f64, N_STATES, N_STATES>,
    ) -> u32 {
        use idx::*;
        jac.fill(0.0);
        kinematic_jacobian(y[PSI], y[U], y[V], jac);
        let vars = [U, V, R];
        if self.params.slope_angle != 0.0 {
            // On a slope gravity's body components turn with psi.
            let vars = [PSI, U, V, R];
            let (dy, _) = self.derivatives_at(&seeded(y, vars), self.inputs.omegas());
            tangent_columns(&dy, U..=R, vars, jac);
            return 0;
        }
        let (dy, _) = self.derivatives_at(&seeded(y, vars), self.inputs.omegas());
        tangent_columns(&dy, U..=R, vars, jac);
        0
    }

    /// The equations do not depend on time (inputs are held over a step).
    fn time_derivative(&self, _t: f64, _y: &State, _f0: &State, dfdt: &mut State) -> u32 {
        dfdt.fill(0.0);
        0
    }
}

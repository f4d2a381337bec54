//! The vehicle in torque causality: drive torques in, the sprocket speeds integrated as states.
//!
//! Each side's sprocket (and track, and drive-shaft) inertia is integrated here,
//! `J domega/dt = T_drive - Rs Fx`, giving 8 states `[X, Y, psi, u, v, r, omegaLeft,
//! omegaRight]`. The forces are exactly those of [`Vehicle`] at the sprocket speeds of the state.

use super::dual::{seeded, tangent_columns, Real};
use super::vehicle::{kinematic_jacobian, position_rates};
use super::{idx, Forces, Inputs, Outputs, Params, State, Vehicle, N_STATES};
use crate::integrator::{OdeSystem, Pose};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// `[X, Y, psi, u, v, r, omega_l, omega_r]`.
pub const N_TORQUE_STATES: usize = N_STATES + 2;
pub type TorqueState = SVector<f64, N_TORQUE_STATES>;
/// Indices of the sprocket speeds in [`TorqueState`].
pub const OMEGA_L: usize = N_STATES;
pub const OMEGA_R: usize = N_STATES + 1;

/// Default inertia of one side's drive referred to the sprocket [kg.m2]: the moving track
/// (about 250 kg of track per side on a vehicle of this size, all of it moving at `Rs omega`
/// relative to the hull: 250 * 0.3^2 = 22.5), the sprocket and final drive (about 1), and an
/// electric traction motor rotor of about 0.08 kg.m2 through an 11:1 reduction (0.08 * 121 =
/// 9.7). These are estimates for a 8 t vehicle, not data of the CVR(T); see docs/cosim.md.
pub const DEFAULT_SPROCKET_INERTIA: f64 = 33.0;

/// The vehicle with drive torques as inputs: the ODE of the TrackedVehicleTorque FMU.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TorqueVehicle {
    pub params: Params,
    /// Inertia of each side referred to the sprocket [kg.m2].
    pub sprocket_inertia: f64,
    /// Drive torques `(left, right)` [N.m], held over a step.
    pub drive_torque: (f64, f64),
}

impl Default for TorqueVehicle {
    fn default() -> Self {
        TorqueVehicle {
            params: Params::default(),
            sprocket_inertia: DEFAULT_SPROCKET_INERTIA,
            drive_torque: (0.0, 0.0),
        }
    }
}

impl TorqueVehicle {
    /// The plain vehicle at the sprocket speeds of state `y`.
    pub fn vehicle(&self, y: &TorqueState) -> Vehicle {
        Vehicle::new(
            self.params,
            Inputs {
                omega_left: y[OMEGA_L],
                omega_right: y[OMEGA_R],
            },
        )
    }

    /// The vehicle part of the state.
    pub fn body(y: &TorqueState) -> State {
        y.fixed_rows::<N_STATES>(0).into_owned()
    }

    /// `dy/dt` and the forces it came from: eqs. 11-13 and 21, plus
    /// `J domega/dt = T_drive - Rs Fx` per side.
    pub fn derivatives_and_forces(&self, y: &TorqueState) -> (TorqueState, Forces) {
        let (dy, f) = self.derivatives_at(&(*y).into(), self.torques());
        (dy.into(), f)
    }

    /// The drive torques as constants of type `T`.
    pub fn torques<T: Real>(&self) -> [T; 2] {
        [T::cst(self.drive_torque.0), T::cst(self.drive_torque.1)]
    }

    /// [`TorqueVehicle::derivatives_and_forces`] at drive torques `torque` (the held inputs
    /// are not read).
    pub fn derivatives_at<T: Real>(
        &self,
        y: &[T; N_TORQUE_STATES],
        torque: [T; 2],
    ) -> ([T; N_TORQUE_STATES], Forces<T>) {
        let (mut dy, f) = self.dynamics_at(y, torque);
        (dy[idx::X], dy[idx::Y]) = position_rates(&std::array::from_fn(|i| y[i]));
        (dy, f)
    }

    /// [`TorqueVehicle::derivatives_at`] with `dX/dt` and `dY/dt` left zero (see
    /// [`Vehicle::dynamics_at`]).
    pub fn dynamics_at<T: Real>(
        &self,
        y: &[T; N_TORQUE_STATES],
        torque: [T; 2],
    ) -> ([T; N_TORQUE_STATES], Forces<T>) {
        let body = std::array::from_fn(|i| y[i]);
        let (dy6, f) = Vehicle::new(self.params, Inputs::default())
            .dynamics_at(&body, [y[OMEGA_L], y[OMEGA_R]]);
        let mut dy = [T::default(); N_TORQUE_STATES];
        dy[..N_STATES].copy_from_slice(&dy6);
        dy[OMEGA_L] = (torque[0] - f.left.sprocket_torque) / self.sprocket_inertia;
        dy[OMEGA_R] = (torque[1] - f.right.sprocket_torque) / self.sprocket_inertia;
        (dy, f)
    }

    /// Every output at state `y` and drive torques `torque`, the sprocket speeds' derivatives
    /// and the drives' kinetic energy included.
    /// For a system of `N >= 8` states whose first eight are these: the derivatives beyond
    /// them are left zero.
    pub fn outputs_at<T: Real, const N: usize>(
        &self,
        y: &[T; N_TORQUE_STATES],
        torque: [T; 2],
    ) -> Outputs<N, T> {
        let body = std::array::from_fn(|i| y[i]);
        let omega = [y[OMEGA_L], y[OMEGA_R]];
        let mut o: Outputs<N, T> =
            Vehicle::new(self.params, Inputs::default()).outputs_at(&body, omega);
        let f = &o.forces;
        o.derivatives[OMEGA_L] = (torque[0] - f.left.sprocket_torque) / self.sprocket_inertia;
        o.derivatives[OMEGA_R] = (torque[1] - f.right.sprocket_torque) / self.sprocket_inertia;
        o.kinetic_energy +=
            (omega[0] * omega[0] + omega[1] * omega[1]) * (0.5 * self.sprocket_inertia);
        o
    }

    /// Both tracks' normal loads before the lift-off clamp at state `y`: the event indicators
    /// of lift-off ([`Vehicle::unclamped_loads`]).
    pub fn unclamped_loads(&self, y: &TorqueState) -> (f64, f64) {
        self.vehicle(y)
            .unclamped_loads(y[idx::U], y[idx::V], y[idx::R])
    }

    /// Kinetic energy of the hull and of both sides' drives [J].
    pub fn kinetic_energy(&self, y: &TorqueState) -> f64 {
        let p = &self.params;
        0.5 * p.mass * (y[idx::U] * y[idx::U] + y[idx::V] * y[idx::V])
            + 0.5 * p.yaw_inertia * y[idx::R] * y[idx::R]
            + 0.5 * self.sprocket_inertia * (y[OMEGA_L] * y[OMEGA_L] + y[OMEGA_R] * y[OMEGA_R])
    }
}

impl OdeSystem<N_TORQUE_STATES> for TorqueVehicle {
    /// The vehicle's pose: nothing depends on `X, Y, psi` here either.
    const POSE: Option<Pose> = Some(super::vehicle::POSE);

    fn rhs(&self, _t: f64, y: &TorqueState, dy: &mut TorqueState) {
        *dy = self.derivatives_and_forces(y).0;
    }

    fn rhs_dynamics(&self, _t: f64, y: &TorqueState, dy: &mut TorqueState) {
        *dy = self.dynamics_at(&(*y).into(), self.torques()).0.into();
    }

    /// Exact, as [`Vehicle`]'s: forward-mode differentiation in `(u, v, r, omega_l,
    /// omega_r)`, the kinematic rows by hand.
    fn jacobian(
        &self,
        _t: f64,
        y: &TorqueState,
        _f0: &TorqueState,
        jac: &mut SMatrix<f64, N_TORQUE_STATES, N_TORQUE_STATES>,
    ) -> u32 {
        use idx::*;
        jac.fill(0.0);
        kinematic_jacobian(y[PSI], y[U], y[V], jac);
        let vars = [U, V, R, OMEGA_L, OMEGA_R];
        if self.params.slope_angle != 0.0 {
            // On a slope gravity's body components turn with psi.
            let vars = [PSI, U, V, R, OMEGA_L, OMEGA_R];
            let (dy, _) = self.derivatives_at(&seeded(y, vars), self.torques());
            tangent_columns(&dy, U..N_TORQUE_STATES, vars, jac);
            return 0;
        }
        let (dy, _) = self.derivatives_at(&seeded(y, vars), self.torques());
        tangent_columns(&dy, U..N_TORQUE_STATES, vars, jac);
        0
    }

    fn time_derivative(
        &self,
        _t: f64,
        _y: &TorqueState,
        _f0: &TorqueState,
        dfdt: &mut TorqueState,
    ) -> u32 {
        dfdt.fill(0.0);
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unclamped_loads_are_the_vehicle_s_at_the_sprocket_speeds_of_the_state() {
        // cgHeight 3 m: a tight turn where the right track lifts off.
        let p = Params {
            cg_height: 3.0,
            ..Params::default()
        };
        let tv = TorqueVehicle {
            params: p,
            ..Default::default()
        };
        let y = TorqueState::from_fn(|i, _| [0.0, 0.0, 0.0, 1.4, -2.5, 2.8, 20.0, 11.0][i]);
        let veh = Vehicle::new(
            p,
            Inputs {
                omega_left: 20.0,
                omega_right: 11.0,
            },
        );
        assert_eq!(tv.unclamped_loads(&y), veh.unclamped_loads(1.4, -2.5, 2.8));
    }
}

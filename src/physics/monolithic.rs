//! The monolithic reference: drive and vehicle in one ODE, what a coupled run of the drive and
//! the torque-driven vehicle converges to as the communication step shrinks.

use super::drive::{controller, DriveOutputs, DriveParams};
use super::torque_vehicle::{TorqueState, TorqueVehicle, N_TORQUE_STATES, OMEGA_L, OMEGA_R};
use super::{sprocket_speeds, Params};
use crate::integrator::jacobian::central_difference;
use crate::integrator::OdeSystem;
use nalgebra::{SMatrix, SVector};

/// `[X, Y, psi, u, v, r, omega_l, omega_r, I_l, I_r]`.
pub const N_MONOLITHIC: usize = N_TORQUE_STATES + 2;
pub type MonolithicState = SVector<f64, N_MONOLITHIC>;

/// Drive and vehicle integrated together: what either causality's coupled run converges to.
/// The drive's `inertia` is the inertia (the vehicle side's `sprocketInertia` must equal it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Monolithic {
    pub vehicle: Params,
    pub drive: DriveParams,
    pub speed_command: f64,
    pub steer_ratio: f64,
}

impl Monolithic {
    pub fn split(y: &MonolithicState) -> (TorqueState, [f64; 2]) {
        (
            y.fixed_rows::<N_TORQUE_STATES>(0).into_owned(),
            [y[N_TORQUE_STATES], y[N_TORQUE_STATES + 1]],
        )
    }

    /// The controller outputs, the vehicle ODE with those torques, and its derivatives.
    pub fn evaluate(
        &self,
        y: &MonolithicState,
    ) -> (MonolithicState, DriveOutputs, TorqueVehicle, TorqueState) {
        let (yv, integral) = Self::split(y);
        let (cl, cr) = sprocket_speeds(
            self.steer_ratio,
            self.speed_command,
            self.drive.sprocket_radius,
        );
        let l = controller(&self.drive, cl, yv[OMEGA_L], integral[0]);
        let r = controller(&self.drive, cr, yv[OMEGA_R], integral[1]);
        let veh = TorqueVehicle {
            params: self.vehicle,
            sprocket_inertia: self.drive.inertia,
            drive_torque: (l.torque, r.torque),
        };
        let (dyv, _) = veh.derivatives_and_forces(&yv);
        let mut dy = MonolithicState::zeros();
        dy.fixed_rows_mut::<N_TORQUE_STATES>(0).copy_from(&dyv);
        dy[N_TORQUE_STATES] = l.integral_rate(&self.drive);
        dy[N_TORQUE_STATES + 1] = r.integral_rate(&self.drive);
        (dy, DriveOutputs { side: [l, r] }, veh, yv)
    }
}

impl OdeSystem<N_MONOLITHIC> for Monolithic {
    fn rhs(&self, _t: f64, y: &MonolithicState, dy: &mut MonolithicState) {
        *dy = self.evaluate(y).0;
    }

    /// Central differences, with a perturbation below the slip regularisation for velocities.
    fn jacobian(
        &self,
        _t: f64,
        y: &MonolithicState,
        _f0: &MonolithicState,
        jac: &mut SMatrix<f64, N_MONOLITHIC, N_MONOLITHIC>,
    ) -> u32 {
        let eps = self.vehicle.slip_regularization;
        let omega_floor = 0.1 * eps / self.vehicle.sprocket_radius;
        let floors = [
            1.0,
            1.0,
            1e-3,
            0.1 * eps,
            0.1 * eps,
            0.1 * eps,
            omega_floor,
            omega_floor,
            1e-4,
            1e-4,
        ];
        let all: [usize; N_MONOLITHIC] = std::array::from_fn(|i| i);
        let f = |y: &MonolithicState| self.evaluate(y).0;
        central_difference(f, y, &all, &all, &floors, jac)
    }

    fn time_derivative(
        &self,
        _t: f64,
        _y: &MonolithicState,
        _f0: &MonolithicState,
        dfdt: &mut MonolithicState,
    ) -> u32 {
        dfdt.fill(0.0);
        0
    }
}

/// Absolute-tolerance scales of the monolithic state (as the two FMUs').
pub fn monolithic_atol(rtol: f64) -> MonolithicState {
    let mut a = MonolithicState::zeros();
    let s = super::vehicle::ATOL_SCALE;
    for i in 0..6 {
        a[i] = s[i] * rtol;
    }
    for i in 6..8 {
        a[i] = 1e-2 * rtol;
    }
    for i in 8..10 {
        a[i] = 1e-2 * rtol;
    }
    a
}

//! The vehicle in speed causality with an optional compliant final drive: per side a shaft of
//! stiffness `k` and damping `c` between the drive's speed `omega_in` (the input) and a
//! sprocket of inertia `J_s` that drives the track:
//!
//! `dtheta/dt = omega_in - omega_s`, `J_s domega_s/dt = T_shaft - Rs Fx`,
//! `T_shaft = k theta + c (omega_in - omega_s)`,
//!
//! and the drive feels `T_shaft`. The sprocket is [`TorqueVehicle`]'s, driven by `T_shaft`.
//! `k = 0` is the rigid drive of the paper ([`Vehicle`]): `omega_s = omega_in`, the sprocket
//! torque `Rs Fx`. The state vector is the same either way, `[X, Y, psi, u, v, r, omega_s_l,
//! omega_s_r, theta_l, theta_r]` (a Model Exchange interface has a fixed number of states);
//! rigid, the last four are held constant ([`OdeSystem::constant_states`]): a
//! [`HeadSolver`](crate::integrator::HeadSolver) then steps the first six by [`Vehicle`]'s own
//! right-hand side ([`OdeSystem::head_rhs`]), so the vehicle is integrated exactly as
//! [`Vehicle`] alone.
//!
//! Why: in speed causality the rigid vehicle's sprocket torque answers a sprocket speed at
//! once, with a stiffness `Rs^2 mu Fz / eps`, and explicit co-simulation chatters
//! (docs/cosim.md); through the shaft it answers only as fast as the shaft winds up.

use super::dual::{seeded, tangent_columns, Real};
use super::params::Range;
use super::torque_vehicle::{TorqueVehicle, N_TORQUE_STATES, OMEGA_L, OMEGA_R};
use super::vehicle::{kinematic_jacobian, POSE};
use super::{idx, Forces, Inputs, Outputs, State, Vehicle, N_STATES};
use crate::integrator::{of_head, OdeSystem, Pose};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// `[X, Y, psi, u, v, r, omega_s_l, omega_s_r, theta_l, theta_r]`.
pub const N_SPEED_STATES: usize = N_TORQUE_STATES + 2;
pub type SpeedState = SVector<f64, N_SPEED_STATES>;
/// The sprocket speeds `omega_s` in [`SpeedState`] (where [`TorqueVehicle`] has them).
pub const SPROCKET_L: usize = OMEGA_L;
pub const SPROCKET_R: usize = OMEGA_R;
/// The shaft twists `theta` in [`SpeedState`].
pub const TWIST_L: usize = N_TORQUE_STATES;
pub const TWIST_R: usize = N_TORQUE_STATES + 1;
/// The states a rigid drive holds constant (at whatever they were set to; nothing reads them).
const COMPLIANT_STATES: u64 = 1 << SPROCKET_L | 1 << SPROCKET_R | 1 << TWIST_L | 1 << TWIST_R;

/// `shaftStiffness` [N.m/rad]: 0 is rigid; 1e9 N.m/rad winds up by 1e-5 rad under 10 kN.m.
pub const SHAFT_STIFFNESS: Range = Range::new(0.0, 1e9);
/// `shaftDamping` [N.m.s/rad].
pub const SHAFT_DAMPING: Range = Range::new(0.0, 1e9);
/// `sprocketInertia` [kg.m2]: 0 with a rigid drive; with a compliant one at least the
/// smallest inertia [`TorqueVehicle`] accepts.
pub const SPROCKET_INERTIA: Range = Range::new(0.0, 1e6);
const MIN_COMPLIANT_INERTIA: f64 = 1e-6;

/// Both sides' final drive (the same each side); all zero is rigid, the default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FinalDrive {
    /// Torsional stiffness `k` of the shaft [N.m/rad]; 0 = rigid.
    pub stiffness: f64,
    /// Torsional damping `c` of the shaft [N.m.s/rad].
    pub damping: f64,
    /// Inertia `J_s` of the sprocket and what turns with it beyond the shaft [kg.m2].
    pub sprocket_inertia: f64,
}

impl FinalDrive {
    /// Compliant: a shaft and a sprocket of its own. (A validated drive with `k > 0` has
    /// `J_s > 0`; before validation an inconsistent one is treated as rigid, so every output
    /// stays finite.)
    pub fn is_compliant(&self) -> bool {
        self.stiffness > 0.0 && self.sprocket_inertia > 0.0
    }

    /// Refuses what has no meaning: a compliant shaft without a sprocket inertia, and a
    /// damping or inertia that a rigid drive would ignore.
    pub fn validate(&self) -> Result<(), String> {
        let field = |name: &str, range: Range, x: f64| {
            range.check(x).map_err(|e| format!("{name} = {x}: {e}"))
        };
        field("shaftStiffness", SHAFT_STIFFNESS, self.stiffness)?;
        field("shaftDamping", SHAFT_DAMPING, self.damping)?;
        field("sprocketInertia", SPROCKET_INERTIA, self.sprocket_inertia)?;
        let (k, c, j) = (self.stiffness, self.damping, self.sprocket_inertia);
        if k > 0.0 && j < MIN_COMPLIANT_INERTIA {
            return Err(format!(
                "sprocketInertia = {j}: a compliant final drive (shaftStiffness = {k}) needs sprocketInertia >= {MIN_COMPLIANT_INERTIA:e} kg.m2"
            ));
        }
        if k == 0.0 && (c != 0.0 || j != 0.0) {
            let (name, x) = if c != 0.0 {
                ("shaftDamping", c)
            } else {
                ("sprocketInertia", j)
            };
            return Err(format!(
                "{name} = {x}: it acts only with a compliant final drive; set shaftStiffness > 0 or {name} = 0"
            ));
        }
        Ok(())
    }

    /// Each side's shaft torque `k theta + c (omega_in - omega_s)`.
    pub fn shaft_torques<T: Real>(&self, y: &[T; N_SPEED_STATES], omega_in: [T; 2]) -> [T; 2] {
        let side = |twist: T, omega_in: T, omega_s: T| {
            twist * self.stiffness + (omega_in - omega_s) * self.damping
        };
        [
            side(y[TWIST_L], omega_in[0], y[SPROCKET_L]),
            side(y[TWIST_R], omega_in[1], y[SPROCKET_R]),
        ]
    }
}

/// The ODE of the TrackedVehicle FMU: the vehicle at the drive's speeds `vehicle.inputs`,
/// through `drive`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SpeedVehicle {
    pub vehicle: Vehicle,
    pub drive: FinalDrive,
}

impl SpeedVehicle {
    /// The sprocket and track of a compliant drive: [`TorqueVehicle`] at `J_s`.
    fn sprockets(&self) -> TorqueVehicle {
        TorqueVehicle {
            params: self.vehicle.params,
            sprocket_inertia: self.drive.sprocket_inertia,
            drive_torque: (0.0, 0.0),
        }
    }

    /// The plain vehicle at the sprocket speeds of state `y`.
    pub fn vehicle_at(&self, y: &SpeedState) -> Vehicle {
        if !self.drive.is_compliant() {
            return self.vehicle;
        }
        Vehicle::new(
            self.vehicle.params,
            Inputs {
                omega_left: y[SPROCKET_L],
                omega_right: y[SPROCKET_R],
            },
        )
    }

    /// Rigid, the vehicle's own state: `y` when it is the first six states.
    fn body<const M: usize>(&self, y: &SVector<f64, M>) -> Option<State> {
        (M == N_STATES && !self.drive.is_compliant())
            .then(|| State::from_column_slice(y.as_slice()))
    }

    /// A head right-hand side: `rigid` (the vehicle's) on the first six states when they are
    /// the vehicle's, else `full` (this system's) with the others at `held`'s.
    fn on_head<const M: usize>(
        &self,
        y: &SVector<f64, M>,
        held: &SpeedState,
        dy: &mut SVector<f64, M>,
        rigid: impl FnOnce(&State, &mut State),
        full: impl FnOnce(&SpeedState, &mut SpeedState),
    ) {
        match self.body(y) {
            Some(body) => {
                let mut d = State::zeros();
                rigid(&body, &mut d);
                dy.copy_from_slice(d.as_slice());
            }
            None => of_head(y, held, dy, full),
        }
    }

    /// The drive's speeds as constants of type `T`.
    pub fn omegas<T: Real>(&self) -> [T; 2] {
        self.vehicle.inputs.omegas()
    }

    /// `dy/dt` at state `y` and drive speeds `omega_in`, with the forces it came from
    /// (`with_position`: the rows of `X, Y` too, else left zero as [`Vehicle::dynamics_at`]).
    fn rates_at<T: Real>(
        &self,
        y: &[T; N_SPEED_STATES],
        omega_in: [T; 2],
        with_position: bool,
    ) -> ([T; N_SPEED_STATES], Forces<T>) {
        let mut dy = [T::default(); N_SPEED_STATES];
        if !self.drive.is_compliant() {
            let body: [T; N_STATES] = std::array::from_fn(|i| y[i]);
            let (d, f) = if with_position {
                self.vehicle.derivatives_at(&body, omega_in)
            } else {
                self.vehicle.dynamics_at(&body, omega_in)
            };
            dy[..N_STATES].copy_from_slice(&d);
            return (dy, f);
        }
        let torque = self.drive.shaft_torques(y, omega_in);
        let inner: [T; N_TORQUE_STATES] = std::array::from_fn(|i| y[i]);
        let (d, f) = if with_position {
            self.sprockets().derivatives_at(&inner, torque)
        } else {
            self.sprockets().dynamics_at(&inner, torque)
        };
        dy[..N_TORQUE_STATES].copy_from_slice(&d);
        dy[TWIST_L] = omega_in[0] - y[SPROCKET_L];
        dy[TWIST_R] = omega_in[1] - y[SPROCKET_R];
        (dy, f)
    }

    /// `dy/dt` and the forces at state `y` and drive speeds `omega_in`.
    pub fn derivatives_at<T: Real>(
        &self,
        y: &[T; N_SPEED_STATES],
        omega_in: [T; 2],
    ) -> ([T; N_SPEED_STATES], Forces<T>) {
        self.rates_at(y, omega_in, true)
    }

    /// Every output at state `y` and drive speeds `omega_in`. Compliant, `sprocketTorque` is
    /// the shaft torque (what the drive feels) and `sprocketPower` the drive's power
    /// `T_shaft omega_in`; the kinetic energy includes the sprockets'.
    pub fn outputs_at<T: Real>(
        &self,
        y: &[T; N_SPEED_STATES],
        omega_in: [T; 2],
    ) -> Outputs<N_SPEED_STATES, T> {
        if !self.drive.is_compliant() {
            let body: [T; N_STATES] = std::array::from_fn(|i| y[i]);
            return self.vehicle.outputs_at(&body, omega_in);
        }
        let torque = self.drive.shaft_torques(y, omega_in);
        let inner: [T; N_TORQUE_STATES] = std::array::from_fn(|i| y[i]);
        let mut o = self.sprockets().outputs_at(&inner, torque);
        o.derivatives[TWIST_L] = omega_in[0] - y[SPROCKET_L];
        o.derivatives[TWIST_R] = omega_in[1] - y[SPROCKET_R];
        let (l, r) = (&mut o.forces.left, &mut o.forces.right);
        (l.sprocket_torque, l.sprocket_power) = (torque[0], torque[0] * omega_in[0]);
        (r.sprocket_torque, r.sprocket_power) = (torque[1], torque[1] * omega_in[1]);
        o
    }

    /// Every output at state `y` with the held drive speeds.
    pub fn outputs(&self, y: &SpeedState) -> Outputs<N_SPEED_STATES> {
        self.outputs_at(&(*y).into(), self.omegas())
    }

    /// The energy the drives' shafts store, `k (theta_l^2 + theta_r^2) / 2` [J].
    pub fn shaft_energy(&self, y: &SpeedState) -> f64 {
        0.5 * self.drive.stiffness * (y[TWIST_L] * y[TWIST_L] + y[TWIST_R] * y[TWIST_R])
    }

    /// The power the shafts' damping dissipates, `c (omega_in - omega_s)^2` summed [W].
    pub fn damping_power(&self, y: &SpeedState) -> f64 {
        let i = &self.vehicle.inputs;
        let (dl, dr) = (i.omega_left - y[SPROCKET_L], i.omega_right - y[SPROCKET_R]);
        self.drive.damping * (dl * dl + dr * dr)
    }
}

impl OdeSystem<N_SPEED_STATES> for SpeedVehicle {
    /// The vehicle's pose: nothing depends on `X, Y, psi` here either.
    const POSE: Option<Pose> = Some(POSE);

    fn constant_states(&self) -> u64 {
        if self.drive.is_compliant() {
            0
        } else {
            COMPLIANT_STATES
        }
    }

    fn rhs(&self, _t: f64, y: &SpeedState, dy: &mut SpeedState) {
        *dy = self.rates_at(&(*y).into(), self.omegas(), true).0.into();
    }

    fn rhs_dynamics(&self, _t: f64, y: &SpeedState, dy: &mut SpeedState) {
        *dy = self.rates_at(&(*y).into(), self.omegas(), false).0.into();
    }

    /// Rigid, the first six states are [`Vehicle`]'s: its own right-hand side.
    fn head_rhs<const M: usize>(
        &self,
        t: f64,
        y: &SVector<f64, M>,
        held: &SpeedState,
        dy: &mut SVector<f64, M>,
    ) {
        self.on_head(
            y,
            held,
            dy,
            |y, d| self.vehicle.rhs(t, y, d),
            |y, d| self.rhs(t, y, d),
        );
    }

    fn head_rhs_dynamics<const M: usize>(
        &self,
        t: f64,
        y: &SVector<f64, M>,
        held: &SpeedState,
        dy: &mut SVector<f64, M>,
    ) {
        self.on_head(
            y,
            held,
            dy,
            |y, d| self.vehicle.rhs_dynamics(t, y, d),
            |y, d| self.rhs_dynamics(t, y, d),
        );
    }

    /// Exact: rigid, the vehicle's own Jacobian in the first six rows and columns (zeros
    /// elsewhere); compliant, the kinematic rows by hand and forward-mode differentiation in
    /// `(u, v, r, omega_s, theta)` (and `psi` on a slope).
    fn jacobian(
        &self,
        t: f64,
        y: &SpeedState,
        _f0: &SpeedState,
        jac: &mut SMatrix<f64, N_SPEED_STATES, N_SPEED_STATES>,
    ) -> u32 {
        use idx::*;
        jac.fill(0.0);
        if !self.drive.is_compliant() {
            let body = y.fixed_rows::<N_STATES>(0).into_owned();
            let mut j6 = SMatrix::<f64, N_STATES, N_STATES>::zeros();
            let spent = self.vehicle.jacobian(t, &body, &SVector::zeros(), &mut j6);
            jac.fixed_view_mut::<N_STATES, N_STATES>(0, 0)
                .copy_from(&j6);
            return spent;
        }
        kinematic_jacobian(y[PSI], y[U], y[V], jac);
        let rows = U..N_SPEED_STATES;
        if self.vehicle.params.slope_angle != 0.0 {
            // On a slope gravity's body components turn with psi.
            let vars = [PSI, U, V, R, SPROCKET_L, SPROCKET_R, TWIST_L, TWIST_R];
            let (dy, _) = self.derivatives_at(&seeded(y, vars), self.omegas());
            tangent_columns(&dy, rows, vars, jac);
            return 0;
        }
        let vars = [U, V, R, SPROCKET_L, SPROCKET_R, TWIST_L, TWIST_R];
        let (dy, _) = self.derivatives_at(&seeded(y, vars), self.omegas());
        tangent_columns(&dy, rows, vars, jac);
        0
    }

    /// The equations do not depend on time (inputs are held over a step).
    fn time_derivative(
        &self,
        _t: f64,
        _y: &SpeedState,
        _f0: &SpeedState,
        dfdt: &mut SpeedState,
    ) -> u32 {
        dfdt.fill(0.0);
        0
    }
}

//! The TrackedVehicleTorque FMU: the vehicle in torque causality ([`TorqueVehicle`]): drive
//! torques in, sprocket speeds out. The stiff part of the coupled problem (the Coulomb
//! regularisation, whose load torque changes by `Rs^2 mu Fz / eps` per rad/s of sprocket speed)
//! lies wholly inside this FMU, where the implicit integrator handles it; what crosses the FMU
//! boundary is a torque, to which the sprocket speed answers only through the inertia `J`
//! (docs/cosim.md).

use super::super::shell::{derivative, input, parameter, state, OdeFmu, Shell};
use super::super::table::{numbered, output};
use super::rows::{
    body_derivatives, body_states, force_deps, option_rows, vehicle_outputs, vehicle_parameters,
};
use super::{max_steps, sections_advice, VehicleSystem, SPROCKET_SPEED};
use crate::fmi::model::Variable;
use crate::integrator::Solver;
use crate::physics::dual::{along, along_inputs};
use crate::physics::params::Range;
use crate::physics::torque_vehicle::{
    TorqueState, TorqueVehicle, N_TORQUE_STATES, OMEGA_L, OMEGA_R,
};
use crate::physics::vehicle::ATOL_SCALE;
use crate::physics::{Outputs, Vehicle};
use std::sync::LazyLock;

/// The FMU: the torque-driven vehicle in the integration shell.
pub type TrackedVehicleTorque = Shell<TorqueVehicle, N_TORQUE_STATES>;
type Fmu = TrackedVehicleTorque;

/// Drive torques an input accepts [N.m]: far beyond any drive, with every product finite.
pub const DRIVE_TORQUE: Range = Range::symmetric(1e9);
/// `sprocketInertia` [kg.m2].
pub const SPROCKET_INERTIA: Range = Range::new(1e-6, 1e6);

impl OdeFmu<N_TORQUE_STATES> for TorqueVehicle {
    type Outputs = Outputs<N_TORQUE_STATES>;
    type Integrator = Solver<N_TORQUE_STATES>;
    const MODEL_IDENTIFIER: &'static str = "TrackedVehicleTorque";
    const DESCRIPTION: &'static str = "Skid-steered tracked vehicle (Purdy and Wormell 2003) in torque causality: drive torques in, sprocket speeds out; integrates the sprocket and track inertias itself";
    /// The vehicle's scales, and 1e-2 rad/s for the sprocket speeds.
    const ATOL_SCALE: [f64; N_TORQUE_STATES] = {
        let mut a = [1e-2; N_TORQUE_STATES];
        let mut i = 0;
        while i < ATOL_SCALE.len() {
            a[i] = ATOL_SCALE[i];
            i += 1;
        }
        a
    };

    fn variables() -> &'static [Variable<Fmu>] {
        &*VARIABLES
    }
    fn validate(&self) -> Result<(), String> {
        self.params.validate().map_err(|e| e.to_string())?;
        SPROCKET_INERTIA.check(self.sprocket_inertia)?;
        DRIVE_TORQUE.check(self.drive_torque.0)?;
        DRIVE_TORQUE.check(self.drive_torque.1)
    }
    fn max_steps(&self) -> u64 {
        max_steps(self.params.n_sections)
    }
    fn set_tolerance(&mut self, rtol: f64) {
        self.params.shear_tolerance = rtol;
    }
    fn cost_advice(&self) -> Option<String> {
        sections_advice(&self.params)
    }
    /// Inputs `[driveTorqueLeft, driveTorqueRight]`.
    fn input_mut(&mut self, k: usize) -> &mut f64 {
        match k {
            0 => &mut self.drive_torque.0,
            1 => &mut self.drive_torque.1,
            _ => unreachable!("two inputs"),
        }
    }
    fn outputs(&self, y: &TorqueState) -> Self::Outputs {
        self.outputs_at(&(*y).into(), self.torques())
    }
    /// Inputs `[driveTorqueLeft, driveTorqueRight]`.
    fn outputs_tangent(
        &self,
        y: &TorqueState,
        dy: &TorqueState,
        du: &[f64],
    ) -> (Self::Outputs, Self::Outputs) {
        let torque = [self.drive_torque.0, self.drive_torque.1];
        self.outputs_at(&along(y, dy), along_inputs(torque, du))
            .split()
    }
    fn state_derivatives(o: &Self::Outputs) -> TorqueState {
        o.derivatives.into()
    }
}

impl VehicleSystem<N_TORQUE_STATES> for TorqueVehicle {
    fn vehicle(&self, y: &TorqueState) -> Vehicle {
        TorqueVehicle::vehicle(self, y)
    }
}

static VARIABLES: LazyLock<[Variable<Fmu>; 74]> = LazyLock::new(|| {
    let mut rows = vec![
        input!(Fmu; "driveTorqueLeft", "N.m", DRIVE_TORQUE, "Torque the left drive applies to the left sprocket (positive drives forward)", |s| s.drive_torque.0, |s, x| s.drive_torque.0 = x),
        input!(Fmu; "driveTorqueRight", "N.m", DRIVE_TORQUE, "Torque the right drive applies to the right sprocket (positive drives forward)", |s| s.drive_torque.1, |s, x| s.drive_torque.1 = x),
    ];
    rows.extend(body_states());
    rows.extend([
        state!(Fmu; "omegaLeft", "rad/s", Some("rpm"), SPROCKET_SPEED, "Left sprocket angular speed (a state: J domega/dt = driveTorque - sprocketTorque)", OMEGA_L),
        state!(Fmu; "omegaRight", "rad/s", Some("rpm"), SPROCKET_SPEED, "Right sprocket angular speed (a state: J domega/dt = driveTorque - sprocketTorque)", OMEGA_R),
    ]);
    rows.extend(vehicle_outputs());
    rows.extend([
        output::<Fmu>("kineticEnergy", "J", None, "Kinetic energy of hull (translation, yaw) and both drives (J omega^2 / 2 each)", &["u", "v", "r", "omegaLeft", "omegaRight", "mass", "yawInertia", "sprocketInertia"], |_, o| o.kinetic_energy),
        parameter!(Fmu; "sprocketInertia", "kg.m2", SPROCKET_INERTIA, "Inertia of each side (track, sprocket, final drive, motor rotor) referred to the sprocket J", |s| s.sprocket_inertia, |s, x| s.sprocket_inertia = x),
    ]);
    rows.extend(vehicle_parameters());
    rows.extend(body_derivatives());
    // J domega/dt = T_drive - Rs Fx: Fx of each track depends on both sprocket speeds (the
    // weight transfer couples the tracks).
    rows.extend([
        derivative!(Fmu; "omegaLeft", "rad/s2", OMEGA_L, force_deps!("driveTorqueLeft", "mass", "sprocketInertia")),
        derivative!(Fmu; "omegaRight", "rad/s2", OMEGA_R, force_deps!("driveTorqueRight", "mass", "sprocketInertia")),
    ]);
    rows.extend(option_rows());
    numbered(rows)
});

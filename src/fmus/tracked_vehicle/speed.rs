//! The TrackedVehicle FMU: the vehicle of [`crate::physics::Vehicle`], sprocket speeds in.

use super::super::shell::{input, OdeFmu, Shell};
use super::super::table::numbered;
use super::rows::{
    body_derivatives, body_states, option_rows, vehicle_outputs, vehicle_parameters,
};
use super::{max_steps, sections_advice, VehicleSystem, SPROCKET_SPEED};
use crate::fmi::model::Variable;
use crate::physics::dual::{along, along_inputs};
use crate::physics::vehicle::ATOL_SCALE;
use crate::physics::{Outputs, State, Vehicle, N_STATES};
use std::sync::LazyLock;

/// The FMU: the vehicle in the integration shell.
pub type TrackedVehicle = Shell<Vehicle, N_STATES>;
type Fmu = TrackedVehicle;

impl VehicleSystem<N_STATES> for Vehicle {
    fn vehicle(&self, _y: &State) -> Vehicle {
        *self
    }
}

impl OdeFmu<N_STATES> for Vehicle {
    type Outputs = Outputs;
    const MODEL_IDENTIFIER: &'static str = "TrackedVehicle";
    const DESCRIPTION: &'static str = "Handling of a skid-steered tracked vehicle (Purdy and Wormell 2003): 3-DOF plan motion with Coulomb track-ground friction and lateral weight transfer; sprocket speeds in, motion and track forces out";
    const ATOL_SCALE: [f64; N_STATES] = ATOL_SCALE;

    fn variables() -> &'static [Variable<Fmu>] {
        &*VARIABLES
    }
    fn validate(&self) -> Result<(), String> {
        self.params.validate().map_err(|e| e.to_string())?;
        SPROCKET_SPEED.check(self.inputs.omega_left)?;
        SPROCKET_SPEED.check(self.inputs.omega_right)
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
    /// Inputs `[omegaLeft, omegaRight]`.
    fn input_mut(&mut self, k: usize) -> &mut f64 {
        match k {
            0 => &mut self.inputs.omega_left,
            1 => &mut self.inputs.omega_right,
            _ => unreachable!("two inputs"),
        }
    }
    fn outputs(&self, y: &State) -> Outputs {
        Vehicle::outputs(self, y)
    }
    /// Inputs `[omegaLeft, omegaRight]`.
    fn outputs_tangent(&self, y: &State, dy: &State, du: &[f64]) -> (Outputs, Outputs) {
        let omega = [self.inputs.omega_left, self.inputs.omega_right];
        self.outputs_at(&along(y, dy), along_inputs(omega, du))
            .split()
    }
    fn state_derivatives(o: &Outputs) -> State {
        o.derivatives.into()
    }
}

static VARIABLES: LazyLock<[Variable<Fmu>; 68]> = LazyLock::new(|| {
    let mut rows = vec![
        input!(Fmu; "omegaLeft", "rad/s", SPROCKET_SPEED, "Left sprocket angular speed (positive drives forward)", |s| s.inputs.omega_left, |s, x| s.inputs.omega_left = x),
        input!(Fmu; "omegaRight", "rad/s", SPROCKET_SPEED, "Right sprocket angular speed (positive drives forward)", |s| s.inputs.omega_right, |s, x| s.inputs.omega_right = x),
    ];
    rows.extend(body_states());
    rows.extend(vehicle_outputs());
    rows.extend(vehicle_parameters());
    rows.extend(body_derivatives());
    rows.extend(option_rows());
    numbered(rows)
});

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_spec_variable_is_there() {
        let names: Vec<&str> = VARIABLES.iter().map(|v| v.name).collect();
        for n in [
            "omegaLeft",
            "omegaRight",
            "X",
            "Y",
            "psi",
            "u",
            "v",
            "r",
            "speed",
            "sideslip",
            "latac",
            "longac",
            "VX",
            "VY",
            "curvature",
            "turnRadius",
            "FxLeft",
            "FyLeft",
            "MzLeft",
            "FzLeft",
            "slipLeft",
            "sprocketTorqueLeft",
            "sprocketPowerLeft",
            "FxRight",
            "FyRight",
            "MzRight",
            "FzRight",
            "slipRight",
            "sprocketTorqueRight",
            "sprocketPowerRight",
            "liftOff",
            "slidingPower",
            "mass",
            "yawInertia",
            "trackGauge",
            "contactLength",
            "cgHeight",
            "mu",
            "sprocketRadius",
            "gravity",
            "nSections",
            "weightTransfer",
            "slipRegularization",
            "relativeTolerance",
        ] {
            assert!(names.contains(&n), "{n} missing");
        }
    }
}

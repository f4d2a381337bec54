//! The TrackedVehicle FMU: the vehicle of [`crate::physics::Vehicle`], sprocket speeds in,
//! with the optional compliant final drive of [`crate::physics::final_drive`].

use super::super::shell::{derivative, input, parameter, state, OdeFmu, Shell, WithParams};
use super::super::table::numbered;
use super::rows::{
    body_derivatives, body_states, force_deps, option_rows, pressure_centre_deps, vehicle_outputs,
    vehicle_parameters,
};
use super::{max_steps, sections_advice, VehicleSystem, SPROCKET_SPEED};
use crate::fmi::model::{Causality, Variable};
use crate::integrator::{Auto, HeadSolver, Integrate, Solver};
use crate::physics::dual::{along, along_inputs};
use crate::physics::final_drive::{
    SpeedState, SpeedVehicle, N_SPEED_STATES, SHAFT_DAMPING, SHAFT_STIFFNESS, SPROCKET_INERTIA,
    SPROCKET_L, SPROCKET_R, TWIST_L, TWIST_R,
};
use crate::physics::params::Range;
use crate::physics::vehicle::ATOL_SCALE;
use crate::physics::{Outputs, Params, Vehicle, N_STATES};
use std::sync::LazyLock;

/// The FMU: the vehicle (with its optional compliant final drive) in the integration shell.
pub type TrackedVehicle = Shell<SpeedVehicle, N_SPEED_STATES>;
type Fmu = TrackedVehicle;
type SpeedOutputs = Outputs<N_SPEED_STATES>;

/// The solver TrackedVehicle steps its rigid vehicle with (its integrator's head: the six
/// states, ROS34PW2 and the BDF), built as the FMU builds it, with the FMU's options at `rtol`
/// for `n_sections`: what the benches and tests replay the FMU's calls on, without the FMU
/// (tests/rigid_head.rs checks that they end in the FMU's state to the bit).
pub fn rigid_solver(rtol: f64, n_sections: u32) -> Solver<N_STATES, Auto<N_STATES>> {
    Integrate::new(Fmu::options(rtol, max_steps(n_sections)).head())
}

/// Largest shaft twist accepted as an initial condition [rad]: 1e3 rad at 1e9 N.m/rad is a
/// torque of 1e12 N.m, every product still finite.
const TWIST: Range = Range::symmetric(1e3);

impl VehicleSystem<N_SPEED_STATES> for SpeedVehicle {
    fn vehicle(&self, y: &SpeedState) -> Vehicle {
        self.vehicle_at(y)
    }
}

impl OdeFmu<N_SPEED_STATES> for SpeedVehicle {
    type Outputs = SpeedOutputs;
    /// Rigid, the six states of the vehicle alone are stepped, as [`Vehicle`] would be.
    type Integrator = HeadSolver<N_SPEED_STATES, N_STATES>;
    const MODEL_IDENTIFIER: &'static str = "TrackedVehicle";
    const DESCRIPTION: &'static str = "Handling of a skid-steered tracked vehicle (Purdy and Wormell 2003): 3-DOF plan motion with Coulomb track-ground friction and lateral weight transfer; sprocket speeds in, motion and track forces out; optionally a compliant final drive per side";
    /// The vehicle's scales, 1e-2 rad/s for the sprocket speeds and 1e-3 rad for the twists.
    const ATOL_SCALE: [f64; N_SPEED_STATES] = {
        let mut a = [1e-2; N_SPEED_STATES];
        let mut i = 0;
        while i < ATOL_SCALE.len() {
            a[i] = ATOL_SCALE[i];
            i += 1;
        }
        a[TWIST_L] = 1e-3;
        a[TWIST_R] = 1e-3;
        a
    };

    fn variables() -> &'static [Variable<Fmu>] {
        &*VARIABLES
    }
    fn validate(&self) -> Result<(), String> {
        self.vehicle.params.validate().map_err(|e| e.to_string())?;
        self.drive.validate()?;
        SPROCKET_SPEED.check(self.vehicle.inputs.omega_left)?;
        SPROCKET_SPEED.check(self.vehicle.inputs.omega_right)
    }
    fn max_steps(&self) -> u64 {
        max_steps(self.vehicle.params.n_sections)
    }
    fn set_tolerance(&mut self, rtol: f64) {
        self.vehicle.params.shear_tolerance = rtol;
    }
    fn cost_advice(&self) -> Option<String> {
        sections_advice(&self.vehicle.params)
    }
    /// Inputs `[omegaLeft, omegaRight]`.
    fn input_mut(&mut self, k: usize) -> &mut f64 {
        match k {
            0 => &mut self.vehicle.inputs.omega_left,
            1 => &mut self.vehicle.inputs.omega_right,
            _ => unreachable!("two inputs"),
        }
    }
    fn outputs(&self, y: &SpeedState) -> SpeedOutputs {
        SpeedVehicle::outputs(self, y)
    }
    /// Inputs `[omegaLeft, omegaRight]`.
    fn outputs_tangent(
        &self,
        y: &SpeedState,
        dy: &SpeedState,
        du: &[f64],
    ) -> (SpeedOutputs, SpeedOutputs) {
        let omega = self.vehicle.inputs.omegas();
        self.outputs_at(&along(y, dy), along_inputs(omega, du))
            .split()
    }
    fn state_derivatives(o: &SpeedOutputs) -> SpeedState {
        o.derivatives.into()
    }
}

impl WithParams for SpeedVehicle {
    type Params = Params;
    fn params(&self) -> &Params {
        &self.vehicle.params
    }
    fn params_mut(&mut self) -> &mut Params {
        &mut self.vehicle.params
    }
}

/// A state that is no output (the compliant drive's: the outputs stay those of the rigid
/// vehicle).
fn local(v: Variable<Fmu>) -> Variable<Fmu> {
    Variable {
        causality: Causality::Local,
        ..v
    }
}

/// Knowns of each side's sprocket acceleration `(T_shaft - Rs Fx) / J_s`: the track forces at
/// the sprocket-speed states, the shaft and the drive's speed of that side.
macro_rules! sprocket_deps {
    ($omega:literal, $twist:literal) => {
        &[
            $omega,
            "sprocketSpeedLeft",
            "sprocketSpeedRight",
            $twist,
            "u",
            "v",
            "r",
            "trackGauge",
            "contactLength",
            "cgHeight",
            "mu",
            "sprocketRadius",
            "gravity",
            "nSections",
            "weightTransfer",
            "slipRegularization",
            "rollingResistance",
            "cgOffset",
            "longitudinalWeightTransfer",
            "muRightFactor",
            "slopeAngle",
            "trackModel",
            "shearModulus",
            "mass",
            "sprocketInertia",
            "shaftStiffness",
            "shaftDamping",
        ]
    };
}

/// The shared rows' Knowns with the compliant drive's states added: what reads the sprocket
/// speeds reads the sprocket-speed states when the drive is compliant, and the sprocket torque
/// and power are then the shaft's.
fn with_compliant_knowns(v: Variable<Fmu>) -> Variable<Fmu> {
    const S: (&str, &str) = ("sprocketSpeedLeft", "sprocketSpeedRight");
    let d = v.depends_on;
    let is = |list: &[&str]| d == list;
    let depends_on: &'static [&'static str] = match v.name {
        "sprocketTorqueLeft" | "sprocketPowerLeft" => force_deps!(
            "mass",
            "sprocketSpeedLeft",
            "shaftTwistLeft",
            "shaftStiffness",
            "shaftDamping"
        ),
        "sprocketTorqueRight" | "sprocketPowerRight" => force_deps!(
            "mass",
            "sprocketSpeedRight",
            "shaftTwistRight",
            "shaftStiffness",
            "shaftDamping"
        ),
        "slipLeft" => &["omegaLeft", "u", "r", "trackGauge", "sprocketRadius", S.0],
        "slipRight" => &["omegaRight", "u", "r", "trackGauge", "sprocketRadius", S.1],
        _ if is(force_deps!("mass")) => {
            force_deps!("mass", "sprocketSpeedLeft", "sprocketSpeedRight")
        }
        _ if is(force_deps!("psi", "slopeHeading")) => force_deps!(
            "psi",
            "slopeHeading",
            "sprocketSpeedLeft",
            "sprocketSpeedRight"
        ),
        _ if is(force_deps!("mass", "yawInertia")) => force_deps!(
            "mass",
            "yawInertia",
            "sprocketSpeedLeft",
            "sprocketSpeedRight"
        ),
        _ if is(force_deps!()) => force_deps!("sprocketSpeedLeft", "sprocketSpeedRight"),
        _ if is(pressure_centre_deps!()) => {
            pressure_centre_deps!("sprocketSpeedLeft", "sprocketSpeedRight")
        }
        _ => {
            assert!(
                !d.contains(&"omegaLeft") && !d.contains(&"omegaRight"),
                "{}: Knowns not extended",
                v.name
            );
            d
        }
    };
    Variable { depends_on, ..v }
}

static VARIABLES: LazyLock<[Variable<Fmu>; 79]> = LazyLock::new(|| {
    let mut rows = vec![
        input!(Fmu; "omegaLeft", "rad/s", SPROCKET_SPEED, "Left sprocket angular speed (positive drives forward); with a compliant final drive, the drive's speed at the shaft", |s| s.vehicle.inputs.omega_left, |s, x| s.vehicle.inputs.omega_left = x),
        input!(Fmu; "omegaRight", "rad/s", SPROCKET_SPEED, "Right sprocket angular speed (positive drives forward); with a compliant final drive, the drive's speed at the shaft", |s| s.vehicle.inputs.omega_right, |s, x| s.vehicle.inputs.omega_right = x),
    ];
    rows.extend(body_states());
    rows.extend(vehicle_outputs());
    rows.extend(vehicle_parameters());
    rows.extend(body_derivatives());
    rows.extend(option_rows());
    let mut rows: Vec<_> = rows.into_iter().map(with_compliant_knowns).collect();
    // The compliant final drive, after the rows of the rigid vehicle (whose value references
    // stay).
    rows.extend([
        parameter!(Fmu; "shaftStiffness", "N.m/rad", SHAFT_STIFFNESS, "Torsional stiffness k of each side's final drive between the drive (omega) and the sprocket; 0 = rigid (the paper): the sprocket turns at omega", |s| s.drive.stiffness, |s, x| s.drive.stiffness = x),
        parameter!(Fmu; "shaftDamping", "N.m.s/rad", SHAFT_DAMPING, "Torsional damping c of each side's final drive (needs shaftStiffness > 0)", |s| s.drive.damping, |s, x| s.drive.damping = x),
        parameter!(Fmu; "sprocketInertia", "kg.m2", SPROCKET_INERTIA, "Inertia J_s of each sprocket beyond the shaft, with the track it moves (0 when rigid; > 0 with shaftStiffness > 0)", |s| s.drive.sprocket_inertia, |s, x| s.drive.sprocket_inertia = x),
        local(state!(Fmu; "sprocketSpeedLeft", "rad/s", Some("rpm"), SPROCKET_SPEED, "Left sprocket speed behind a compliant final drive (J_s domega/dt = shaft torque - Rs FxLeft; constant when rigid)", SPROCKET_L)),
        local(state!(Fmu; "sprocketSpeedRight", "rad/s", Some("rpm"), SPROCKET_SPEED, "Right sprocket speed behind a compliant final drive (J_s domega/dt = shaft torque - Rs FxRight; constant when rigid)", SPROCKET_R)),
        local(state!(Fmu; "shaftTwistLeft", "rad", None, TWIST, "Left final drive's twist (dtheta/dt = omegaLeft - sprocketSpeedLeft; constant when rigid)", TWIST_L)),
        local(state!(Fmu; "shaftTwistRight", "rad", None, TWIST, "Right final drive's twist (dtheta/dt = omegaRight - sprocketSpeedRight; constant when rigid)", TWIST_R)),
        derivative!(Fmu; "sprocketSpeedLeft", "rad/s2", SPROCKET_L, sprocket_deps!("omegaLeft", "shaftTwistLeft")),
        derivative!(Fmu; "sprocketSpeedRight", "rad/s2", SPROCKET_R, sprocket_deps!("omegaRight", "shaftTwistRight")),
        derivative!(Fmu; "shaftTwistLeft", "rad/s", TWIST_L, &["omegaLeft", "sprocketSpeedLeft"]),
        derivative!(Fmu; "shaftTwistRight", "rad/s", TWIST_R, &["omegaRight", "sprocketSpeedRight"]),
    ]);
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

//! The Drivetrain FMU: the drive of [`crate::physics::drive`] behind the FMI layer.

use crate::fmi::model::{
    Access, Causality, Context, DefaultExperiment, FmuModel, Initial, ModelError, StepFailure,
    Unit, Variability, Variable,
};
use crate::integrator::Rosenbrock;
use crate::physics::drive::{
    Drive, DriveInputs, DriveOutputs, DriveParams, DriveState, N_DRIVE_STATES,
};
use serde::{Deserialize, Serialize};

// ---------------------------------------------------------------------------------------------
// The FMU

/// Drive integrator work bound per fmi2DoStep (the drive is cheap: well under a microsecond per
/// step attempt, so this is a fraction of a second of work).
const MAX_STEPS: u64 = 200_000;

fn atol(rtol: f64) -> DriveState {
    DriveState::new(1e-2 * rtol, 1e-2 * rtol, 1e-2 * rtol, 1e-2 * rtol)
}

/// The model behind the Drivetrain FMU.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Drivetrain {
    pub drive: Drive,
    pub state: DriveState,
    integrator: Rosenbrock<N_DRIVE_STATES>,
    experiment_tolerance: Option<f64>,
    tolerance_set: bool,
}

impl Drivetrain {
    pub fn effective_tolerance(&self) -> f64 {
        match (self.tolerance_set, self.experiment_tolerance) {
            (false, Some(tol)) => tol.clamp(1e-12, 1e-2),
            _ => self.drive.params.relative_tolerance,
        }
    }

    fn set_param(
        &mut self,
        x: f64,
        lo: f64,
        hi: f64,
        allowed: &str,
        change: impl FnOnce(&mut DriveParams, f64),
    ) -> Result<(), ModelError> {
        if !(x >= lo && x <= hi) {
            return Err(format!("must be {allowed}").into());
        }
        change(&mut self.drive.params, x);
        self.integrator.invalidate_jacobian();
        Ok(())
    }

    fn set_input(
        &mut self,
        x: f64,
        change: impl FnOnce(&mut DriveInputs, f64),
    ) -> Result<(), ModelError> {
        if !x.is_finite() {
            return Err("must be finite".into());
        }
        let before = self.drive.inputs;
        change(&mut self.drive.inputs, x);
        // Hosts set every input before every step; only a new value stales the Jacobian.
        if self.drive.inputs != before {
            self.integrator.invalidate_jacobian();
        }
        Ok(())
    }

    fn set_state(&mut self, i: usize, x: f64) -> Result<(), ModelError> {
        self.state[i] = x;
        self.integrator.reset();
        Ok(())
    }
}

impl FmuModel for Drivetrain {
    type Outputs = DriveOutputs;

    const MODEL_IDENTIFIER: &'static str = "Drivetrain";
    const DESCRIPTION: &'static str = "Example electric drivetrain for the TrackedVehicle FMUs: per side a speed-controlled motor with torque and power limits and the shaft/sprocket inertia; speed or torque causality";
    const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment {
        start_time: 0.0,
        stop_time: 20.0,
        tolerance: 1e-6,
        step_size: 0.01,
    };

    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }

    fn units() -> &'static [Unit] {
        &super::units::SI
    }

    fn instantiate(_ctx: &Context) -> Self {
        let params = DriveParams::default();
        let rtol = params.relative_tolerance;
        let mut integrator = Rosenbrock::new(rtol, atol(rtol));
        integrator.set_max_steps(MAX_STEPS);
        Drivetrain {
            drive: Drive {
                params,
                inputs: DriveInputs::default(),
            },
            state: DriveState::zeros(),
            integrator,
            experiment_tolerance: None,
            tolerance_set: false,
        }
    }

    fn setup_experiment(&mut self, tolerance: Option<f64>) {
        self.experiment_tolerance = tolerance;
    }

    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        let rtol = self.effective_tolerance();
        self.integrator.set_tolerances(rtol, atol(rtol));
        self.integrator.reset();
        if self.drive.params.torque_causality {
            self.state[0] = self.drive.inputs.sprocket_speed[0];
            self.state[1] = self.drive.inputs.sprocket_speed[1];
        }
        Ok(())
    }

    fn calculate(&self) -> DriveOutputs {
        self.drive.outputs(&self.state)
    }

    fn check_restored(&self) -> Result<(), ModelError> {
        let p = &self.drive.params;
        let i = &self.drive.inputs;
        let finite = [
            p.sprocket_radius,
            p.inertia,
            p.torque_limit,
            p.power_limit,
            p.kp,
            p.ki,
            p.anti_windup,
        ]
        .iter()
        .chain(&[i.speed_command, i.steer_ratio])
        .chain(&i.load_torque)
        .chain(&i.sprocket_speed)
        .chain(self.state.iter())
        .all(|x| x.is_finite());
        if !finite || p.sprocket_radius <= 0.0 || p.inertia <= 0.0 || i.steer_ratio <= -1.0 {
            return Err("a parameter, input or state is out of range or not finite".into());
        }
        if !(p.relative_tolerance > 0.0 && p.relative_tolerance < 0.1) {
            return Err("relativeTolerance is not in (0, 0.1)".into());
        }
        if self
            .experiment_tolerance
            .is_some_and(|t| !(t.is_finite() && t > 0.0))
        {
            return Err("the experiment tolerance is not finite and > 0".into());
        }
        Ok(self.integrator.check_restored(MAX_STEPS)?)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        let mut y = self.state;
        if self.drive.params.torque_causality {
            // The speeds are the vehicle's: the state follows the input (for the output).
            y[0] = self.drive.inputs.sprocket_speed[0];
            y[1] = self.drive.inputs.sprocket_speed[1];
        }
        self.integrator
            .advance(&self.drive, t, &mut y, t + h)
            .map_err(|e| StepFailure {
                message: e.to_string(),
            })?;
        self.state = y;
        Ok(())
    }
}

type DT = Drivetrain;

type Setter = fn(&mut DT, f64) -> Result<(), ModelError>;

#[allow(clippy::too_many_arguments)]
const fn real(
    name: &'static str,
    vr: u32,
    causality: Causality,
    unit: &'static str,
    description: &'static str,
    depends_on: &'static [&'static str],
    get: fn(&DT, &DriveOutputs) -> f64,
    set: Option<Setter>,
) -> Variable<DT> {
    let (variability, initial) = match causality {
        Causality::Parameter => (Variability::Fixed, Some(Initial::Exact)),
        Causality::Input => (Variability::Continuous, None),
        _ => (
            Variability::Continuous,
            if set.is_some() {
                Some(Initial::Exact)
            } else {
                Some(Initial::Calculated)
            },
        ),
    };
    Variable {
        name,
        vr,
        description,
        causality,
        variability,
        initial,
        unit: Some(unit),
        display_unit: None,
        min: None,
        max: None,
        depends_on,
        access: Access::Real { get, set },
    }
}

/// Knowns a side's torque depends on.
macro_rules! torque_deps {
    ($side:literal) => {
        &[
            "speedCommand",
            "steerRatio",
            concat!("sprocketSpeed", $side),
            concat!("omega", $side),
            concat!("controllerIntegral", $side),
            "sprocketRadius",
            "torqueLimit",
            "powerLimit",
            "speedGain",
            "integralGain",
            "torqueCausality",
        ]
    };
}

macro_rules! param {
    ($name:literal, $vr:literal, $unit:literal, $lo:expr, $hi:expr, $allowed:literal, $desc:literal, $field:ident) => {
        Variable {
            min: Some($lo),
            max: Some($hi),
            ..real(
                $name,
                $vr,
                Causality::Parameter,
                $unit,
                $desc,
                &[],
                |m, _| m.drive.params.$field,
                Some(|m, x| m.set_param(x, $lo, $hi, $allowed, |p, x| p.$field = x)),
            )
        }
    };
}

static VARIABLES: [Variable<DT>; 29] = [
    // Inputs
    Variable {
        display_unit: Some("km/h"),
        ..real("speedCommand", 0, Causality::Input, "m/s", "Commanded straight-running speed Vn (sprocket speed Vn / Rs at steer ratio 1)", &[],
            |m, _| m.drive.inputs.speed_command, Some(|m, x| m.set_input(x, |i, x| i.speed_command = x)))
    },
    real("steerRatio", 1, Causality::Input, "1", "Commanded steer ratio n = omegaLeft / omegaRight (1 straight, > 1 turns right; must be > -1)", &[],
        |m, _| m.drive.inputs.steer_ratio,
        Some(|m, x| {
            if !x.is_finite() || x <= -1.0 {
                return Err("must be finite and > -1".into());
            }
            m.set_input(x, |i, x| i.steer_ratio = x)
        })),
    real("loadTorqueLeft", 2, Causality::Input, "N.m", "Speed causality: load torque of the left sprocket (the vehicle's sprocketTorqueLeft)", &[],
        |m, _| m.drive.inputs.load_torque[0], Some(|m, x| m.set_input(x, |i, x| i.load_torque[0] = x))),
    real("loadTorqueRight", 3, Causality::Input, "N.m", "Speed causality: load torque of the right sprocket (the vehicle's sprocketTorqueRight)", &[],
        |m, _| m.drive.inputs.load_torque[1], Some(|m, x| m.set_input(x, |i, x| i.load_torque[1] = x))),
    real("sprocketSpeedLeft", 4, Causality::Input, "rad/s", "Torque causality: left sprocket speed measured on the vehicle (its omegaLeft)", &[],
        |m, _| m.drive.inputs.sprocket_speed[0], Some(|m, x| m.set_input(x, |i, x| i.sprocket_speed[0] = x))),
    real("sprocketSpeedRight", 5, Causality::Input, "rad/s", "Torque causality: right sprocket speed measured on the vehicle (its omegaRight)", &[],
        |m, _| m.drive.inputs.sprocket_speed[1], Some(|m, x| m.set_input(x, |i, x| i.sprocket_speed[1] = x))),
    // States
    Variable {
        display_unit: Some("rpm"),
        ..real("omegaLeft", 6, Causality::Output, "rad/s", "Left sprocket speed: a state in speed causality; in torque causality the last sprocketSpeedLeft", &[],
            |m, _| m.state[0], Some(|m, x| m.set_state(0, x)))
    },
    Variable {
        display_unit: Some("rpm"),
        ..real("omegaRight", 7, Causality::Output, "rad/s", "Right sprocket speed: a state in speed causality; in torque causality the last sprocketSpeedRight", &[],
            |m, _| m.state[1], Some(|m, x| m.set_state(1, x)))
    },
    real("controllerIntegralLeft", 8, Causality::Output, "rad", "Left speed controller: integral of the speed error I (with anti-windup)", &[],
        |m, _| m.state[2], Some(|m, x| m.set_state(2, x))),
    real("controllerIntegralRight", 9, Causality::Output, "rad", "Right speed controller: integral of the speed error I (with anti-windup)", &[],
        |m, _| m.state[3], Some(|m, x| m.set_state(3, x))),
    // Outputs
    real("driveTorqueLeft", 10, Causality::Output, "N.m", "Torque the left drive applies to the left sprocket", torque_deps!("Left"), |_, o| o.side[0].torque, None),
    real("driveTorqueRight", 11, Causality::Output, "N.m", "Torque the right drive applies to the right sprocket", torque_deps!("Right"), |_, o| o.side[1].torque, None),
    real("omegaCommandLeft", 12, Causality::Output, "rad/s", "Commanded left sprocket speed (eqs. 17-20)", &["speedCommand", "steerRatio", "sprocketRadius"], |_, o| o.side[0].omega_command, None),
    real("omegaCommandRight", 13, Causality::Output, "rad/s", "Commanded right sprocket speed (eqs. 17-20)", &["speedCommand", "steerRatio", "sprocketRadius"], |_, o| o.side[1].omega_command, None),
    real("drivePowerLeft", 14, Causality::Output, "W", "Power of the left drive, driveTorqueLeft times the sprocket speed", torque_deps!("Left"), |_, o| o.side[0].power, None),
    real("drivePowerRight", 15, Causality::Output, "W", "Power of the right drive, driveTorqueRight times the sprocket speed", torque_deps!("Right"), |_, o| o.side[1].power, None),
    real("torqueBoundLeft", 16, Causality::Output, "N.m", "Available torque of the left drive, min(torqueLimit, powerLimit / |omega|)", &["sprocketSpeedLeft", "omegaLeft", "torqueLimit", "powerLimit", "torqueCausality"], |_, o| o.side[0].torque_bound, None),
    real("torqueBoundRight", 17, Causality::Output, "N.m", "Available torque of the right drive, min(torqueLimit, powerLimit / |omega|)", &["sprocketSpeedRight", "omegaRight", "torqueLimit", "powerLimit", "torqueCausality"], |_, o| o.side[1].torque_bound, None),
    Variable {
        name: "torqueLimitedLeft",
        vr: 18,
        description: "The left drive is at its torque or power limit",
        causality: Causality::Output,
        variability: Variability::Discrete,
        initial: Some(Initial::Calculated),
        unit: None,
        display_unit: None,
        min: None,
        max: None,
        depends_on: torque_deps!("Left"),
        access: Access::Boolean { get: |_, o| o.side[0].limited, set: None },
    },
    Variable {
        name: "torqueLimitedRight",
        vr: 19,
        description: "The right drive is at its torque or power limit",
        causality: Causality::Output,
        variability: Variability::Discrete,
        initial: Some(Initial::Calculated),
        unit: None,
        display_unit: None,
        min: None,
        max: None,
        depends_on: torque_deps!("Right"),
        access: Access::Boolean { get: |_, o| o.side[1].limited, set: None },
    },
    // Parameters
    param!("sprocketRadius", 20, "m", 1e-3, 10.0, "in [1e-3, 10] m", "Sprocket pitch radius Rs (converts speedCommand into sprocket speeds)", sprocket_radius),
    param!("driveInertia", 21, "kg.m2", 1e-6, 1e6, "in [1e-6, 1e6] kg.m2", "Speed causality: inertia of one side referred to the sprocket J (track, sprocket, reduction, motor rotor); in torque causality the vehicle's sprocketInertia is used instead", inertia),
    param!("torqueLimit", 22, "N.m", 0.0, 1e7, "in [0, 1e7] N.m", "Torque limit per side at the sprocket", torque_limit),
    param!("powerLimit", 23, "W", 0.0, 1e9, "in [0, 1e9] W", "Power limit per side", power_limit),
    param!("speedGain", 24, "N.m", 0.0, 1e9, "in [0, 1e9] N.m.s/rad", "Proportional gain Kp of the speed controller [N.m/(rad/s)]", kp),
    param!("integralGain", 25, "N.m", 0.0, 1e10, "in [0, 1e10] N.m/rad", "Integral gain Ki of the speed controller [N.m/rad]", ki),
    param!("antiWindupGain", 26, "1/s", 0.0, 1e6, "in [0, 1e6] 1/s", "Back-calculation anti-windup gain Kaw: dI/dt = e + Kaw (T - T_raw) / Ki", anti_windup),
    Variable {
        name: "torqueCausality",
        vr: 27,
        description: "false: speed causality (integrate driveInertia, loadTorque* in, omega* out); true: torque causality (sprocketSpeed* in, driveTorque* out)",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        unit: None,
        display_unit: None,
        min: None,
        max: None,
        depends_on: &[],
        access: Access::Boolean {
            get: |m, _| m.drive.params.torque_causality,
            set: Some(|m, x| {
                m.drive.params.torque_causality = x;
                m.integrator.invalidate_jacobian();
                Ok(())
            }),
        },
    },
    Variable {
        max: Some(0.1),
        ..real("relativeTolerance", 28, Causality::Parameter, "1", "Relative tolerance of the integrator inside each communication step (set explicitly, it overrides fmi2SetupExperiment's tolerance)", &[],
            |m, _| m.drive.params.relative_tolerance,
            Some(|m, x| {
                if !(x > 0.0 && x < 0.1) {
                    return Err("must be in (0, 0.1)".into());
                }
                m.drive.params.relative_tolerance = x;
                m.tolerance_set = true;
                Ok(())
            }))
    },
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi::xml::check_table;

    #[test]
    fn table_is_consistent() {
        let problems = check_table::<DT>();
        assert!(problems.is_empty(), "{problems:#?}");
    }
}

//! The two drivetrain FMUs, one per causality, so that a drive cannot be coupled to the wrong
//! vehicle by accident:
//!
//! - `Drivetrain` ([`SpeedDrive`]) for TrackedVehicle: load torques in (the vehicle's
//!   `sprocketTorque*`), sprocket speeds out (`omegaLeft`, `omegaRight`: it integrates the
//!   drive inertia);
//! - `DrivetrainTorque` ([`TorqueDrive`]) for TrackedVehicleTorque: sprocket speeds in (the
//!   vehicle's `omegaLeft`, `omegaRight`), drive torques out (`driveTorqueLeft`,
//!   `driveTorqueRight`: the vehicle integrates the inertia).
//!
//! Both share the command inputs, the controller outputs and the parameters.

use super::shell::{
    derivative, input, param_field, relative_tolerance, state, with_params, OdeFmu, Shell,
    Switches, WithParams,
};
use super::table::{flag, numbered, output};
use crate::fmi::model::Variable;
use crate::integrator::Solver;
use crate::physics::drive::{
    ranges, torque_bound, Command, DriveOutputs, DriveParams, SideOutput, SpeedDrive,
    SpeedDriveState, TorqueDrive, TorqueDriveState, N_SPEED_DRIVE_STATES, N_TORQUE_DRIVE_STATES,
};
use crate::physics::dual::{along, along_inputs, Real};
use crate::physics::params::Range;
use nalgebra::SVector;
use std::sync::LazyLock;

/// Drive integrator work bound per fmi2DoStep (the drive is cheap: well under a microsecond per
/// step attempt, so this is a fraction of a second of work).
const MAX_STEPS: u64 = 200_000;
/// Controller integrals accepted as initial states [rad].
const INTEGRAL: Range = Range::symmetric(1e9);

/// A drive in either causality: what the shared rows read and write.
pub trait DriveSystem<const N: usize>:
    OdeFmu<N, Outputs = DriveOutputs<N>> + WithParams<Params = DriveParams>
{
    fn command(&self) -> &Command;
    fn command_mut(&mut self) -> &mut Command;
    /// The two inputs after the command (load torques, or sprocket speeds), held over a step.
    fn held(&self) -> [f64; 2];
    /// The outputs at state `y`, command `[speed, steer ratio]` and held inputs, of any scalar.
    fn outputs_with<T: Real>(
        &self,
        y: &[T; N],
        command: [T; 2],
        held: [T; 2],
    ) -> DriveOutputs<N, T>;
}

macro_rules! drive_system {
    ($t:ty, $n:expr, $held:ident) => {
        impl DriveSystem<$n> for $t {
            fn command(&self) -> &Command {
                &self.command
            }
            fn command_mut(&mut self) -> &mut Command {
                &mut self.command
            }
            fn held(&self) -> [f64; 2] {
                self.$held
            }
            fn outputs_with<T: Real>(
                &self,
                y: &[T; $n],
                command: [T; 2],
                held: [T; 2],
            ) -> DriveOutputs<$n, T> {
                self.outputs_at(y, command, held)
            }
        }
    };
}
drive_system!(SpeedDrive, N_SPEED_DRIVE_STATES, load_torque);
drive_system!(TorqueDrive, N_TORQUE_DRIVE_STATES, sprocket_speed);
with_params!(SpeedDrive => DriveParams, TorqueDrive => DriveParams);

/// The drives: each side's controller saturating (`|T_raw|` reaching the torque bound, which
/// also switches `torqueLimited*`) and its bound passing the corner speed (torque limit below,
/// power limit above).
const DRIVE_INDICATORS: &[&str] = &[
    "left drive: torque bound - |unsaturated torque| (saturated below 0)",
    "right drive: torque bound - |unsaturated torque| (saturated below 0)",
    "left drive: powerLimit - torqueLimit |omega| (power-limited below 0)",
    "right drive: powerLimit - torqueLimit |omega| (power-limited below 0)",
];

fn drive_indicators(p: &DriveParams, sides: &[SideOutput; 2], z: &mut [f64]) {
    for (i, s) in sides.iter().enumerate() {
        z[i] = torque_bound(p, s.omega) - s.raw_torque.abs();
        z[2 + i] = p.power_limit - p.torque_limit * s.omega.abs();
    }
}

/// What a drive logs in `logEvents`, in the bit order of [`drive_conditions`] (the switches its
/// event indicators locate).
const DRIVE_EVENTS: &[(&str, &str)] = &[
    (
        "the left drive saturates: torqueLimitedLeft (its torque is held at the torque bound)",
        "the left drive leaves its torque bound: torqueLimitedLeft is false",
    ),
    (
        "the right drive saturates: torqueLimitedRight (its torque is held at the torque bound)",
        "the right drive leaves its torque bound: torqueLimitedRight is false",
    ),
    (
        "the left drive passes the corner speed: its torque bound is powerLimit / |omega|",
        "the left drive falls below the corner speed: its torque bound is torqueLimit",
    ),
    (
        "the right drive passes the corner speed: its torque bound is powerLimit / |omega|",
        "the right drive falls below the corner speed: its torque bound is torqueLimit",
    ),
];

/// Bits 0, 1: each side saturated (`torqueLimited*`); bits 2, 3: each side's bound is the power
/// limit.
fn drive_conditions<S: DriveSystem<N>, const N: usize>(s: &S, y: &SVector<f64, N>) -> u32 {
    let p = s.params();
    let sides = s.outputs(y).side;
    let mut bits = 0;
    for (i, side) in sides.iter().enumerate() {
        bits |= u32::from(side.limited) << i;
        let power_limited = p.torque_limit * side.omega.abs() > p.power_limit;
        bits |= u32::from(power_limited) << (2 + i);
    }
    bits
}

/// [`Switches`] of a drive: the indicators and conditions above, the same in both causalities.
macro_rules! drive_switches {
    ($t:ty, $n:expr) => {
        impl Switches<$n> for $t {
            const INDICATORS: &'static [&'static str] = DRIVE_INDICATORS;
            fn indicators(&self, y: &SVector<f64, $n>, z: &mut [f64]) {
                drive_indicators(&self.params, &self.outputs(y).side, z);
            }
            const CONDITIONS: &'static [(&'static str, &'static str)] = DRIVE_EVENTS;
            fn conditions(&self, y: &SVector<f64, $n>) -> u32 {
                drive_conditions(self, y)
            }
        }
    };
}
drive_switches!(SpeedDrive, N_SPEED_DRIVE_STATES);
drive_switches!(TorqueDrive, N_TORQUE_DRIVE_STATES);

/// [`OdeFmu::outputs_tangent`] of a drive: inputs `[speedCommand, steerRatio, held[0],
/// held[1]]`.
fn drive_tangent<S: DriveSystem<N>, const N: usize>(
    s: &S,
    y: &SVector<f64, N>,
    dy: &SVector<f64, N>,
    du: &[f64],
) -> (DriveOutputs<N>, DriveOutputs<N>) {
    let (c, [a, b]) = (s.command(), s.held());
    let [speed, steer, a, b] = along_inputs([c.speed, c.steer_ratio, a, b], du);
    s.outputs_with(&along(y, dy), [speed, steer], [a, b])
        .split()
}

/// A drive's `k`-th input: `[speedCommand, steerRatio, held[0], held[1]]`.
fn drive_input<'a>(command: &'a mut Command, held: &'a mut [f64; 2], k: usize) -> &'a mut f64 {
    match k {
        0 => &mut command.speed,
        1 => &mut command.steer_ratio,
        2 | 3 => &mut held[k - 2],
        _ => unreachable!("four inputs"),
    }
}

fn validate_drive<S: DriveSystem<N>, const N: usize>(
    s: &S,
    inputs: [(Range, f64); 2],
) -> Result<(), String> {
    s.params().validate().map_err(|e| e.to_string())?;
    s.command().validate().map_err(|e| e.to_string())?;
    inputs.iter().try_for_each(|(range, x)| range.check(*x))
}

impl OdeFmu<N_SPEED_DRIVE_STATES> for SpeedDrive {
    type Outputs = DriveOutputs<N_SPEED_DRIVE_STATES>;
    type Integrator = Solver<N_SPEED_DRIVE_STATES>;
    const MODEL_IDENTIFIER: &'static str = "Drivetrain";
    const DESCRIPTION: &'static str = "Example electric drivetrain for TrackedVehicle (speed causality): per side a speed-controlled motor with torque and power limits that integrates the shaft and sprocket inertia; load torques in, sprocket speeds out";
    const ATOL_SCALE: [f64; N_SPEED_DRIVE_STATES] = [1e-2; N_SPEED_DRIVE_STATES];

    fn variables() -> &'static [Variable<Shell<Self, N_SPEED_DRIVE_STATES>>] {
        &*SPEED_VARIABLES
    }
    fn validate(&self) -> Result<(), String> {
        validate_drive(self, self.load_torque.map(|x| (ranges::TORQUE, x)))
    }
    fn max_steps(&self) -> u64 {
        MAX_STEPS
    }
    fn input_mut(&mut self, k: usize) -> &mut f64 {
        drive_input(&mut self.command, &mut self.load_torque, k)
    }
    fn outputs(&self, y: &SpeedDriveState) -> Self::Outputs {
        SpeedDrive::outputs(self, y)
    }
    fn outputs_tangent(
        &self,
        y: &SpeedDriveState,
        dy: &SpeedDriveState,
        du: &[f64],
    ) -> (Self::Outputs, Self::Outputs) {
        drive_tangent(self, y, dy, du)
    }
    fn state_derivatives(o: &Self::Outputs) -> SpeedDriveState {
        o.derivatives.into()
    }
}

impl OdeFmu<N_TORQUE_DRIVE_STATES> for TorqueDrive {
    type Outputs = DriveOutputs<N_TORQUE_DRIVE_STATES>;
    type Integrator = Solver<N_TORQUE_DRIVE_STATES>;
    const MODEL_IDENTIFIER: &'static str = "DrivetrainTorque";
    const DESCRIPTION: &'static str = "Example electric drivetrain for TrackedVehicleTorque (torque causality): per side a speed-controlled motor with torque and power limits; sprocket speeds in, drive torques out";
    const ATOL_SCALE: [f64; N_TORQUE_DRIVE_STATES] = [1e-2; N_TORQUE_DRIVE_STATES];

    fn variables() -> &'static [Variable<Shell<Self, N_TORQUE_DRIVE_STATES>>] {
        &*TORQUE_VARIABLES
    }
    fn validate(&self) -> Result<(), String> {
        validate_drive(
            self,
            self.sprocket_speed.map(|x| (ranges::SPROCKET_SPEED, x)),
        )
    }
    fn max_steps(&self) -> u64 {
        MAX_STEPS
    }
    fn input_mut(&mut self, k: usize) -> &mut f64 {
        drive_input(&mut self.command, &mut self.sprocket_speed, k)
    }
    fn outputs(&self, y: &TorqueDriveState) -> Self::Outputs {
        TorqueDrive::outputs(self, y)
    }
    fn outputs_tangent(
        &self,
        y: &TorqueDriveState,
        dy: &TorqueDriveState,
        du: &[f64],
    ) -> (Self::Outputs, Self::Outputs) {
        drive_tangent(self, y, dy, du)
    }
    fn state_derivatives(o: &Self::Outputs) -> TorqueDriveState {
        o.derivatives.into()
    }
}

/// The Knowns one side's torque depends on: `omega` names that side's sprocket speed.
macro_rules! torque_deps {
    ($omega:literal, $integral:literal) => {
        &[
            "speedCommand",
            "steerRatio",
            $omega,
            $integral,
            "sprocketRadius",
            "torqueLimit",
            "powerLimit",
            "speedGain",
            "integralGain",
        ]
    };
}

/// Where each side's sprocket speed and controller integral come from, by name.
struct SideNames {
    torque: [&'static [&'static str]; 2],
    bound: [&'static [&'static str]; 2],
}

/// The command inputs.
fn command_inputs<S: DriveSystem<N>, const N: usize>() -> Vec<Variable<Shell<S, N>>> {
    vec![
        Variable {
            display_unit: Some("km/h"),
            ..input!(Shell<S, N>; "speedCommand", "m/s", ranges::SPEED, "Commanded straight-running speed Vn (sprocket speed Vn / Rs at steer ratio 1)",
                |s| s.command().speed, |s, x| s.command_mut().speed = x)
        },
        input!(Shell<S, N>; "steerRatio", "1", ranges::STEER_RATIO, "Commanded steer ratio n = omegaLeft / omegaRight (1 straight, > 1 turns right)",
            |s| s.command().steer_ratio, |s, x| s.command_mut().steer_ratio = x),
    ]
}

/// The controller outputs and the parameters (`inertia` only where the drive integrates it).
fn drive_rows<S: DriveSystem<N>, const N: usize>(
    names: SideNames,
    with_inertia: bool,
) -> Vec<Variable<Shell<S, N>>> {
    type Fmu<S, const N: usize> = Shell<S, N>;
    let cmd_deps: &[&str] = &["speedCommand", "steerRatio", "sprocketRadius"];
    let mut rows = vec![
        output(
            "driveTorqueLeft",
            "N.m",
            None,
            "Torque the left drive applies to the left sprocket",
            names.torque[0],
            |_, o: &DriveOutputs<N>| o.side[0].torque,
        ),
        output(
            "driveTorqueRight",
            "N.m",
            None,
            "Torque the right drive applies to the right sprocket",
            names.torque[1],
            |_, o: &DriveOutputs<N>| o.side[1].torque,
        ),
        output(
            "omegaCommandLeft",
            "rad/s",
            None,
            "Commanded left sprocket speed (eqs. 17-20)",
            cmd_deps,
            |_, o: &DriveOutputs<N>| o.side[0].omega_command,
        ),
        output(
            "omegaCommandRight",
            "rad/s",
            None,
            "Commanded right sprocket speed (eqs. 17-20)",
            cmd_deps,
            |_, o: &DriveOutputs<N>| o.side[1].omega_command,
        ),
        output(
            "drivePowerLeft",
            "W",
            None,
            "Power of the left drive, driveTorqueLeft times the sprocket speed",
            names.torque[0],
            |_, o: &DriveOutputs<N>| o.side[0].power,
        ),
        output(
            "drivePowerRight",
            "W",
            None,
            "Power of the right drive, driveTorqueRight times the sprocket speed",
            names.torque[1],
            |_, o: &DriveOutputs<N>| o.side[1].power,
        ),
        output(
            "torqueBoundLeft",
            "N.m",
            None,
            "Available torque of the left drive, min(torqueLimit, powerLimit / |omega|)",
            names.bound[0],
            |_, o: &DriveOutputs<N>| o.side[0].torque_bound,
        ),
        output(
            "torqueBoundRight",
            "N.m",
            None,
            "Available torque of the right drive, min(torqueLimit, powerLimit / |omega|)",
            names.bound[1],
            |_, o: &DriveOutputs<N>| o.side[1].torque_bound,
        ),
        flag(
            "torqueLimitedLeft",
            "The left drive is at its torque or power limit",
            names.torque[0],
            |s: &Fmu<S, N>, o: &DriveOutputs<N>| s.discrete(1, o.side[0].limited),
        ),
        flag(
            "torqueLimitedRight",
            "The right drive is at its torque or power limit",
            names.torque[1],
            |s: &Fmu<S, N>, o: &DriveOutputs<N>| s.discrete(0b10, o.side[1].limited),
        ),
        param_field!(Fmu<S, N>; "sprocketRadius", "m", ranges::SPROCKET_RADIUS, "Sprocket pitch radius Rs (converts speedCommand into sprocket speeds)", sprocket_radius),
    ];
    if with_inertia {
        rows.push(param_field!(Fmu<S, N>; "driveInertia", "kg.m2", ranges::INERTIA, "Inertia of one side referred to the sprocket J (track, sprocket, reduction, motor rotor)", inertia));
    }
    rows.extend([
        param_field!(Fmu<S, N>; "torqueLimit", "N.m", ranges::TORQUE_LIMIT, "Torque limit per side at the sprocket", torque_limit),
        param_field!(Fmu<S, N>; "powerLimit", "W", ranges::POWER_LIMIT, "Power limit per side", power_limit),
        param_field!(Fmu<S, N>; "speedGain", "N.m.s/rad", ranges::KP, "Proportional gain Kp of the speed controller", kp),
        param_field!(Fmu<S, N>; "integralGain", "N.m/rad", ranges::KI, "Integral gain Ki of the speed controller (at most 1e8: beyond it the loop rings at sqrt(Ki / J), near 1 kHz and barely damped, faster than any drive and than the default tolerance follows)", ki),
        param_field!(Fmu<S, N>; "antiWindupGain", "1/s", ranges::ANTI_WINDUP, "Back-calculation anti-windup gain Kaw: dI/dt = e + Kaw (T - T_raw) / Ki", anti_windup),
        relative_tolerance::<S, N>(),
    ]);
    rows
}

/// The drive FMUs' types.
pub type Drivetrain = Shell<SpeedDrive, N_SPEED_DRIVE_STATES>;
pub type DrivetrainTorque = Shell<TorqueDrive, N_TORQUE_DRIVE_STATES>;

static SPEED_VARIABLES: LazyLock<[Variable<Drivetrain>; 30]> = LazyLock::new(|| {
    type Fmu = Drivetrain;
    let mut rows = command_inputs();
    rows.extend([
        input!(Fmu; "loadTorqueLeft", "N.m", ranges::TORQUE, "Load torque of the left sprocket (the vehicle's sprocketTorqueLeft)", |s| s.load_torque[0], |s, x| s.load_torque[0] = x),
        input!(Fmu; "loadTorqueRight", "N.m", ranges::TORQUE, "Load torque of the right sprocket (the vehicle's sprocketTorqueRight)", |s| s.load_torque[1], |s, x| s.load_torque[1] = x),
        state!(Fmu; "omegaLeft", "rad/s", Some("rpm"), ranges::SPROCKET_SPEED, "Left sprocket speed (a state: J domega/dt = driveTorqueLeft - loadTorqueLeft)", 0),
        state!(Fmu; "omegaRight", "rad/s", Some("rpm"), ranges::SPROCKET_SPEED, "Right sprocket speed (a state: J domega/dt = driveTorqueRight - loadTorqueRight)", 1),
        state!(Fmu; "controllerIntegralLeft", "rad", None, INTEGRAL, "Left speed controller: integral of the speed error I (with anti-windup)", 2),
        state!(Fmu; "controllerIntegralRight", "rad", None, INTEGRAL, "Right speed controller: integral of the speed error I (with anti-windup)", 3),
    ]);
    let names = SideNames {
        torque: [
            torque_deps!("omegaLeft", "controllerIntegralLeft"),
            torque_deps!("omegaRight", "controllerIntegralRight"),
        ],
        bound: [
            &["omegaLeft", "torqueLimit", "powerLimit"],
            &["omegaRight", "torqueLimit", "powerLimit"],
        ],
    };
    rows.extend(drive_rows(names, true));
    // J domega/dt = T - T_load; dI/dt = e + Kaw (T - T_raw) / Ki.
    macro_rules! deps {
        ($omega:literal, $integral:literal, $($extra:literal),*) => {
            &["speedCommand", "steerRatio", $omega, $integral, "sprocketRadius", "torqueLimit",
              "powerLimit", "speedGain", "integralGain", $($extra),*]
        };
    }
    rows.extend([
        derivative!(Fmu; "omegaLeft", "rad/s2", 0, deps!("omegaLeft", "controllerIntegralLeft", "loadTorqueLeft", "driveInertia")),
        derivative!(Fmu; "omegaRight", "rad/s2", 1, deps!("omegaRight", "controllerIntegralRight", "loadTorqueRight", "driveInertia")),
        derivative!(Fmu; "controllerIntegralLeft", "rad/s", 2, deps!("omegaLeft", "controllerIntegralLeft", "antiWindupGain")),
        derivative!(Fmu; "controllerIntegralRight", "rad/s", 3, deps!("omegaRight", "controllerIntegralRight", "antiWindupGain")),
    ]);
    numbered(rows)
});

static TORQUE_VARIABLES: LazyLock<[Variable<DrivetrainTorque>; 25]> = LazyLock::new(|| {
    type Fmu = DrivetrainTorque;
    let mut rows = command_inputs();
    rows.extend([
        Variable { display_unit: Some("rpm"), ..input!(Fmu; "sprocketSpeedLeft", "rad/s", ranges::SPROCKET_SPEED, "Left sprocket speed measured on the vehicle (its omegaLeft)", |s| s.sprocket_speed[0], |s, x| s.sprocket_speed[0] = x) },
        Variable { display_unit: Some("rpm"), ..input!(Fmu; "sprocketSpeedRight", "rad/s", ranges::SPROCKET_SPEED, "Right sprocket speed measured on the vehicle (its omegaRight)", |s| s.sprocket_speed[1], |s, x| s.sprocket_speed[1] = x) },
        state!(Fmu; "controllerIntegralLeft", "rad", None, INTEGRAL, "Left speed controller: integral of the speed error I (with anti-windup)", 0),
        state!(Fmu; "controllerIntegralRight", "rad", None, INTEGRAL, "Right speed controller: integral of the speed error I (with anti-windup)", 1),
    ]);
    let names = SideNames {
        torque: [
            torque_deps!("sprocketSpeedLeft", "controllerIntegralLeft"),
            torque_deps!("sprocketSpeedRight", "controllerIntegralRight"),
        ],
        bound: [
            &["sprocketSpeedLeft", "torqueLimit", "powerLimit"],
            &["sprocketSpeedRight", "torqueLimit", "powerLimit"],
        ],
    };
    rows.extend(drive_rows(names, false));
    rows.extend([
        derivative!(Fmu; "controllerIntegralLeft", "rad/s", 0, &["speedCommand", "steerRatio", "sprocketSpeedLeft", "controllerIntegralLeft", "sprocketRadius", "torqueLimit", "powerLimit", "speedGain", "integralGain", "antiWindupGain"]),
        derivative!(Fmu; "controllerIntegralRight", "rad/s", 1, &["speedCommand", "steerRatio", "sprocketSpeedRight", "controllerIntegralRight", "sprocketRadius", "torqueLimit", "powerLimit", "speedGain", "integralGain", "antiWindupGain"]),
    ]);
    numbered(rows)
});

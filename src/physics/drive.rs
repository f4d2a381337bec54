//! An example electric drive for the tracked vehicle, one per side.
//!
//! Each side is a traction motor with a speed controller, referred to the sprocket:
//!
//! - commanded sprocket speeds from the commanded straight-running speed `Vn` and steer ratio
//!   `n` (eqs. 17-20: `omega_n = Vn / Rs`, `d_omega = omega_n (n - 1) / (n + 1)`);
//! - PI speed control with back-calculation anti-windup:
//!   `T_raw = Kp e + Ki I`, `e = omega_cmd - omega`, `T = sat(T_raw)`,
//!   `dI/dt = e + Kaw (T - T_raw) / Ki`;
//! - saturation at the torque limit and, above the corner speed, the power limit:
//!   `|T| <= min(T_max, P_max / |omega|)`;
//! - in speed causality the drive integrates its own inertia, `J domega/dt = T - T_load`, with
//!   the load torque an input; in torque causality the vehicle integrates the inertia and the
//!   drive reads the sprocket speeds.
//!
//! States `[omega_l, omega_r, I_l, I_r]`. No losses: all the drive power reaches the sprocket.

use super::dual::{seeded, tangent_columns, Dual, Real};
use super::params::{check_field, ParamError};
use super::sprocket_speeds;
use super::torque_vehicle::DEFAULT_SPROCKET_INERTIA;
use crate::integrator::OdeSystem;
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// States of the speed-causality drive, `[omega_l, omega_r, I_l, I_r]`.
pub const N_SPEED_DRIVE_STATES: usize = 4;
pub type SpeedDriveState = SVector<f64, N_SPEED_DRIVE_STATES>;
/// States of the torque-causality drive, `[I_l, I_r]`.
pub const N_TORQUE_DRIVE_STATES: usize = 2;
pub type TorqueDriveState = SVector<f64, N_TORQUE_DRIVE_STATES>;

/// Parameters of both sides (the sides are identical). Defaults: an electric drive sized for a
/// vehicle of the CVR(T)'s size and power (docs/cosim.md gives the reasoning).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DriveParams {
    /// Sprocket pitch radius `Rs` [m] (0.3, as the TrackedVehicle's assumption): converts the
    /// commanded speed into sprocket speeds.
    pub sprocket_radius: f64,
    /// Inertia of one side referred to the sprocket `J` [kg.m2] (33: track loop, sprocket,
    /// reduction and motor rotor; see [`DEFAULT_SPROCKET_INERTIA`]).
    pub inertia: f64,
    /// Torque limit per side at the sprocket `T_max` [N.m] (10000: 2 x 10000 / 0.3 = 67 kN of
    /// tractive effort, 0.86 of the weight, just below the mu = 0.9 adhesion limit, so the
    /// tracks still grip at full torque in a straight line; skid steering at the paper's steer
    /// ratios needs about `mu Fz Rs` = 10.5 kN.m at the outer sprocket, so a drive much weaker
    /// than this cannot hold n = 1.69 at low speed).
    pub torque_limit: f64,
    /// Power limit per side `P_max` [W] (120 kW: the CVR(T)'s Jaguar J60 4.2 l engine gives
    /// about 142 kW; a side motor of an electric drive must carry the outer track's power plus
    /// what the inner track regenerates in a turn, so each is rated near the engine's power;
    /// corner speed 12 rad/s = 3.6 m/s).
    pub power_limit: f64,
    /// Proportional speed gain `Kp` [N.m/(rad/s)] (3000: with the vehicle's mass at the sprocket,
    /// `J + m Rs^2 / 2 ~ 390 kg.m2`, a closed-loop bandwidth of about 8 rad/s).
    pub kp: f64,
    /// Integral gain `Ki` [N.m/rad] (7500: integral time `Kp / Ki` = 0.4 s).
    pub ki: f64,
    /// Anti-windup (back-calculation) gain `Kaw` [1/s] (10: tracking time 0.1 s).
    pub anti_windup: f64,
}

impl Default for DriveParams {
    fn default() -> Self {
        DriveParams {
            sprocket_radius: 0.3,
            inertia: DEFAULT_SPROCKET_INERTIA,
            torque_limit: 10000.0,
            power_limit: 120e3,
            kp: 3000.0,
            ki: 7500.0,
            anti_windup: 10.0,
        }
    }
}

/// Allowed ranges of the drive parameters and inputs.
pub mod ranges {
    use crate::physics::params::Range;
    pub const SPROCKET_RADIUS: Range = Range::new(1e-3, 10.0);
    pub const INERTIA: Range = Range::new(1e-6, 1e6);
    pub const TORQUE_LIMIT: Range = Range::new(0.0, 1e7);
    pub const POWER_LIMIT: Range = Range::new(0.0, 1e9);
    pub const KP: Range = Range::new(0.0, 1e9);
    /// Beyond 1e8 the speed loop rings at `sqrt(Ki / J)` (900 Hz at 1e9 with the default
    /// inertia, damping ratio `Kp / (2 sqrt(Ki J))` below 0.01), faster than any drive's loop
    /// and than a tolerance of 1e-6 follows.
    pub const KI: Range = Range::new(0.0, 1e8);
    pub const ANTI_WINDUP: Range = Range::new(0.0, 1e6);
    /// Commanded speed [m/s], load torque [N.m], sprocket speed [rad/s]: finite and far beyond
    /// any drive, so that every product stays finite.
    pub const SPEED: Range = Range::symmetric(1e4);
    pub const TORQUE: Range = Range::symmetric(1e9);
    pub const SPROCKET_SPEED: Range = Range::symmetric(1e5);
    /// `n > -1` keeps `omega_n (n - 1) / (n + 1)` finite.
    pub const STEER_RATIO: Range = Range::new(-0.999, 1e6);
}

impl DriveParams {
    /// Checks every parameter against [`ranges`]; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ParamError> {
        use ranges::*;
        check_field(SPROCKET_RADIUS, "sprocket_radius", self.sprocket_radius)?;
        check_field(INERTIA, "inertia", self.inertia)?;
        check_field(TORQUE_LIMIT, "torque_limit", self.torque_limit)?;
        check_field(POWER_LIMIT, "power_limit", self.power_limit)?;
        check_field(KP, "kp", self.kp)?;
        check_field(KI, "ki", self.ki)?;
        check_field(ANTI_WINDUP, "anti_windup", self.anti_windup)
    }
}

/// What the driver commands.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Command {
    /// Commanded straight-running speed `Vn` [m/s].
    pub speed: f64,
    /// Commanded steer ratio `n = omega_l / omega_r` [1] (1: straight; > 1 turns right).
    pub steer_ratio: f64,
}

impl Default for Command {
    fn default() -> Self {
        Command {
            speed: 0.0,
            steer_ratio: 1.0,
        }
    }
}

impl Command {
    /// Checks the command against [`ranges`].
    pub fn validate(&self) -> Result<(), ParamError> {
        check_field(ranges::SPEED, "speed", self.speed)?;
        check_field(ranges::STEER_RATIO, "steer_ratio", self.steer_ratio)
    }

    /// Commanded sprocket speeds `[left, right]` (eqs. 17-20).
    pub fn omegas(&self, sprocket_radius: f64) -> [f64; 2] {
        command_omegas(self.steer_ratio, self.speed, sprocket_radius)
    }
}

/// Commanded sprocket speeds `[left, right]` at steer ratio `n` and speed `vn` (eqs. 17-20).
pub fn command_omegas<T: Real>(n: T, vn: T, sprocket_radius: f64) -> [T; 2] {
    let (l, r) = sprocket_speeds(n, vn, sprocket_radius);
    [l, r]
}

/// One side's controller output.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SideOutput<T = f64> {
    /// Commanded sprocket speed [rad/s].
    pub omega_command: T,
    /// Sprocket speed the controller acts on [rad/s].
    pub omega: T,
    /// Unsaturated controller torque `Kp e + Ki I` [N.m].
    pub raw_torque: T,
    /// Torque applied to the sprocket [N.m].
    pub torque: T,
    /// `min(T_max, P_max / |omega|)` [N.m].
    pub torque_bound: T,
    /// `torque * omega` [W].
    pub power: T,
    /// The torque or power limit is active.
    pub limited: bool,
}

impl<T: Copy> SideOutput<T> {
    /// Every real field through `f`.
    pub fn map<U>(&self, f: impl Fn(T) -> U) -> SideOutput<U> {
        SideOutput {
            omega_command: f(self.omega_command),
            omega: f(self.omega),
            raw_torque: f(self.raw_torque),
            torque: f(self.torque),
            torque_bound: f(self.torque_bound),
            power: f(self.power),
            limited: self.limited,
        }
    }
}

/// Both sides, and the state derivatives of the `N`-state system they belong to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveOutputs<const N: usize, T = f64> {
    pub side: [SideOutput<T>; 2],
    /// `dy/dt`.
    pub derivatives: [T; N],
}

impl<const N: usize, T: Real> Default for DriveOutputs<N, T> {
    fn default() -> Self {
        let z = T::default();
        let side = SideOutput {
            omega_command: z,
            omega: z,
            raw_torque: z,
            torque: z,
            torque_bound: z,
            power: z,
            limited: false,
        };
        DriveOutputs {
            side: [side; 2],
            derivatives: [z; N],
        }
    }
}

impl<const N: usize, T: Copy> DriveOutputs<N, T> {
    /// Every real field through `f`.
    pub fn map<U>(&self, f: impl Fn(T) -> U) -> DriveOutputs<N, U> {
        DriveOutputs {
            side: [self.side[0].map(&f), self.side[1].map(&f)],
            derivatives: self.derivatives.map(&f),
        }
    }
}

impl<const N: usize> DriveOutputs<N, Dual<1>> {
    /// The values and the tangents, each as plain outputs.
    pub fn split(&self) -> (DriveOutputs<N>, DriveOutputs<N>) {
        (self.map(|x| x.re), self.map(|x| x.eps[0]))
    }
}

/// The torque bound at sprocket speed `omega`: the torque limit up to the corner speed
/// `P_max / T_max`, the power limit above it.
pub fn torque_bound<T: Real>(p: &DriveParams, omega: T) -> T {
    if omega.abs().re() * p.torque_limit > p.power_limit {
        T::cst(p.power_limit) / omega.abs()
    } else {
        T::cst(p.torque_limit)
    }
}

/// The largest back-calculation gain `Kaw / Ki` [1/s]: the windup then decays in a picosecond,
/// far below any step, and the rate stays finite for every `Ki` in range.
const MAX_BACK_CALCULATION: f64 = 1e12;

/// The speed controller of one side.
pub fn controller<T: Real>(
    p: &DriveParams,
    omega_command: T,
    omega: T,
    integral: T,
) -> SideOutput<T> {
    let raw = (omega_command - omega) * p.kp + integral * p.ki;
    let bound = torque_bound(p, omega);
    let torque = raw.clamp(-bound, bound);
    SideOutput {
        omega_command,
        omega,
        raw_torque: raw,
        torque,
        torque_bound: bound,
        power: torque * omega,
        limited: raw.abs().re() > bound.re(),
    }
}

impl<T: Real> SideOutput<T> {
    /// `dI/dt`: the speed error, plus back-calculation while saturated.
    pub fn integral_rate(&self, p: &DriveParams) -> T {
        let e = self.omega_command - self.omega;
        if p.ki > 0.0 {
            // Kaw / Ki at most MAX_BACK_CALCULATION: a tiny (subnormal) Ki would overflow it.
            let gain = (p.anti_windup / p.ki).min(MAX_BACK_CALCULATION);
            e + (self.torque - self.raw_torque) * gain
        } else {
            e
        }
    }
}

/// Both sides' controllers at commanded speeds `cmd`, sprocket speeds `omega` and controller
/// integrals `integral`.
pub fn drive_sides<T: Real>(
    p: &DriveParams,
    cmd: [T; 2],
    omega: [T; 2],
    integral: [T; 2],
) -> [SideOutput<T>; 2] {
    [0, 1].map(|i| controller(p, cmd[i], omega[i], integral[i]))
}

/// `[speed, steer ratio]` of a command as constants of type `T`.
fn command_at<T: Real>(c: &Command) -> [T; 2] {
    [T::cst(c.speed), T::cst(c.steer_ratio)]
}

/// The drive in speed causality: it integrates its own inertia, `J domega/dt = T - T_load`,
/// with the load torques (the vehicle's `Rs Fx`) held over a step. States `[omega_l, omega_r,
/// I_l, I_r]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SpeedDrive {
    pub params: DriveParams,
    pub command: Command,
    /// Load torques `Rs Fx` of the vehicle `[left, right]` [N.m].
    pub load_torque: [f64; 2],
}

impl SpeedDrive {
    pub fn outputs(&self, y: &SpeedDriveState) -> DriveOutputs<N_SPEED_DRIVE_STATES> {
        let load = self.load_torque.map(f64::cst);
        self.outputs_at(&(*y).into(), command_at(&self.command), load)
    }

    /// The outputs and `dy/dt` at state `y`, command `[speed, steer ratio]` and load torques
    /// `load` (the held inputs are not read).
    pub fn outputs_at<T: Real>(
        &self,
        y: &[T; N_SPEED_DRIVE_STATES],
        command: [T; 2],
        load: [T; 2],
    ) -> DriveOutputs<N_SPEED_DRIVE_STATES, T> {
        let p = &self.params;
        let cmd = command_omegas(command[1], command[0], p.sprocket_radius);
        let side = drive_sides(p, cmd, [y[0], y[1]], [y[2], y[3]]);
        let mut derivatives = [T::default(); N_SPEED_DRIVE_STATES];
        for i in 0..2 {
            derivatives[i] = (side[i].torque - load[i]) / p.inertia;
            derivatives[2 + i] = side[i].integral_rate(p);
        }
        DriveOutputs { side, derivatives }
    }
}

impl OdeSystem<N_SPEED_DRIVE_STATES> for SpeedDrive {
    fn rhs(&self, _t: f64, y: &SpeedDriveState, dy: &mut SpeedDriveState) {
        *dy = self.outputs(y).derivatives.into();
    }

    /// Exact (forward-mode differentiation); the saturations give the slope of the branch
    /// taken.
    fn jacobian(
        &self,
        _t: f64,
        y: &SpeedDriveState,
        _f0: &SpeedDriveState,
        jac: &mut SMatrix<f64, N_SPEED_DRIVE_STATES, N_SPEED_DRIVE_STATES>,
    ) -> u32 {
        let vars = [0, 1, 2, 3];
        let load = self.load_torque.map(Dual::constant);
        let o = self.outputs_at(&seeded(y, vars), command_at(&self.command), load);
        tangent_columns(&o.derivatives, 0..N_SPEED_DRIVE_STATES, vars, jac);
        0
    }

    fn time_derivative(
        &self,
        _t: f64,
        _y: &SpeedDriveState,
        _f0: &SpeedDriveState,
        dfdt: &mut SpeedDriveState,
    ) -> u32 {
        dfdt.fill(0.0);
        0
    }
}

/// The drive in torque causality: the vehicle integrates the inertia and sends back the
/// sprocket speeds, held over a step; the drive integrates only its controllers. States
/// `[I_l, I_r]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TorqueDrive {
    pub params: DriveParams,
    pub command: Command,
    /// Sprocket speeds measured on the vehicle `[left, right]` [rad/s].
    pub sprocket_speed: [f64; 2],
}

impl TorqueDrive {
    pub fn outputs(&self, y: &TorqueDriveState) -> DriveOutputs<N_TORQUE_DRIVE_STATES> {
        let speed = self.sprocket_speed.map(f64::cst);
        self.outputs_at(&(*y).into(), command_at(&self.command), speed)
    }

    /// The outputs and `dy/dt` at state `y`, command `[speed, steer ratio]` and sprocket
    /// speeds `omega` (the held inputs are not read).
    pub fn outputs_at<T: Real>(
        &self,
        y: &[T; N_TORQUE_DRIVE_STATES],
        command: [T; 2],
        omega: [T; 2],
    ) -> DriveOutputs<N_TORQUE_DRIVE_STATES, T> {
        let p = &self.params;
        let cmd = command_omegas(command[1], command[0], p.sprocket_radius);
        let side = drive_sides(p, cmd, omega, *y);
        let derivatives = [side[0].integral_rate(p), side[1].integral_rate(p)];
        DriveOutputs { side, derivatives }
    }
}

impl OdeSystem<N_TORQUE_DRIVE_STATES> for TorqueDrive {
    fn rhs(&self, _t: f64, y: &TorqueDriveState, dy: &mut TorqueDriveState) {
        *dy = self.outputs(y).derivatives.into();
    }

    /// Exact (forward-mode differentiation), as [`SpeedDrive`]'s.
    fn jacobian(
        &self,
        _t: f64,
        y: &TorqueDriveState,
        _f0: &TorqueDriveState,
        jac: &mut SMatrix<f64, N_TORQUE_DRIVE_STATES, N_TORQUE_DRIVE_STATES>,
    ) -> u32 {
        let vars = [0, 1];
        let omega = self.sprocket_speed.map(Dual::constant);
        let o = self.outputs_at(&seeded(y, vars), command_at(&self.command), omega);
        tangent_columns(&o.derivatives, 0..N_TORQUE_DRIVE_STATES, vars, jac);
        0
    }

    fn time_derivative(
        &self,
        _t: f64,
        _y: &TorqueDriveState,
        _f0: &TorqueDriveState,
        dfdt: &mut TorqueDriveState,
    ) -> u32 {
        dfdt.fill(0.0);
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torque_bound_is_the_torque_limit_below_the_corner_speed_and_power_above() {
        let p = DriveParams::default();
        let corner = p.power_limit / p.torque_limit;
        assert_eq!(torque_bound(&p, 0.0), p.torque_limit);
        assert_eq!(torque_bound(&p, 0.9 * corner), p.torque_limit);
        let w = 2.0 * corner;
        assert!((torque_bound(&p, -w) * w - p.power_limit).abs() < 1e-9 * p.power_limit);
    }

    #[test]
    fn controller_saturates_and_anti_windup_pulls_the_integral_back() {
        let p = DriveParams::default();
        let s = controller(&p, 30.0, 0.0, 0.0);
        assert!(s.limited && s.torque == p.torque_limit);
        // Saturated: dI/dt = e + Kaw (T - T_raw)/Ki < e.
        assert!(s.integral_rate(&p) < 30.0);
        let s = controller(&p, 1.0, 1.0, 0.1);
        assert!(!s.limited && (s.torque - p.ki * 0.1).abs() < 1e-9);
    }

    #[test]
    fn commanded_speeds_follow_eqs_17_20() {
        let c = Command {
            speed: 3.0,
            steer_ratio: 1.69,
        };
        let [l, r] = c.omegas(0.3);
        assert!((l / r - 1.69).abs() < 1e-12 && ((l + r) / 2.0 * 0.3 - 3.0).abs() < 1e-12);
    }
}

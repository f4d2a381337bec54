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

use super::sprocket_speeds;
use super::torque_vehicle::DEFAULT_SPROCKET_INERTIA;
use crate::integrator::OdeSystem;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// Drive states `[omega_l, omega_r, I_l, I_r]`.
pub const N_DRIVE_STATES: usize = 4;
pub type DriveState = SVector<f64, N_DRIVE_STATES>;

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
    /// `true`: the vehicle integrates the inertia; inputs sprocket speeds, outputs torques.
    pub torque_causality: bool,
    /// Relative tolerance of the integrator inside a communication step.
    pub relative_tolerance: f64,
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
            torque_causality: false,
            relative_tolerance: 1e-6,
        }
    }
}

/// What the drive is told: the command, and what the other FMU sends back.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DriveInputs {
    /// Commanded straight-running speed `Vn` [m/s].
    pub speed_command: f64,
    /// Commanded steer ratio `n = omega_l / omega_r` [1] (1: straight; > 1 turns right).
    pub steer_ratio: f64,
    /// Load torques `Rs Fx` from the vehicle [N.m] (speed causality).
    pub load_torque: [f64; 2],
    /// Measured sprocket speeds from the vehicle [rad/s] (torque causality).
    pub sprocket_speed: [f64; 2],
}

impl Default for DriveInputs {
    fn default() -> Self {
        DriveInputs {
            speed_command: 0.0,
            steer_ratio: 1.0,
            load_torque: [0.0; 2],
            sprocket_speed: [0.0; 2],
        }
    }
}

/// One side's controller output.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SideOutput {
    /// Commanded sprocket speed [rad/s].
    pub omega_command: f64,
    /// Sprocket speed the controller acts on [rad/s].
    pub omega: f64,
    /// Unsaturated controller torque `Kp e + Ki I` [N.m].
    pub raw_torque: f64,
    /// Torque applied to the sprocket [N.m].
    pub torque: f64,
    /// `min(T_max, P_max / |omega|)` [N.m].
    pub torque_bound: f64,
    /// `torque * omega` [W].
    pub power: f64,
    /// The torque or power limit is active.
    pub limited: bool,
}

/// Both sides.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveOutputs {
    pub side: [SideOutput; 2],
}

/// The torque bound at sprocket speed `omega`: the torque limit up to the corner speed
/// `P_max / T_max`, the power limit above it.
pub fn torque_bound(p: &DriveParams, omega: f64) -> f64 {
    if omega.abs() * p.torque_limit > p.power_limit {
        p.power_limit / omega.abs()
    } else {
        p.torque_limit
    }
}

/// The speed controller of one side.
pub fn controller(p: &DriveParams, omega_command: f64, omega: f64, integral: f64) -> SideOutput {
    let raw = p.kp * (omega_command - omega) + p.ki * integral;
    let bound = torque_bound(p, omega);
    let torque = raw.clamp(-bound, bound);
    SideOutput {
        omega_command,
        omega,
        raw_torque: raw,
        torque,
        torque_bound: bound,
        power: torque * omega,
        limited: raw.abs() > bound,
    }
}

impl SideOutput {
    /// `dI/dt`: the speed error, plus back-calculation while saturated.
    pub fn integral_rate(&self, p: &DriveParams) -> f64 {
        let e = self.omega_command - self.omega;
        if p.ki > 0.0 {
            e + p.anti_windup * (self.torque - self.raw_torque) / p.ki
        } else {
            e
        }
    }
}

/// The drive as an ODE, with its inputs held.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Drive {
    pub params: DriveParams,
    pub inputs: DriveInputs,
}

impl Drive {
    pub fn omega_commands(&self) -> (f64, f64) {
        sprocket_speeds(
            self.inputs.steer_ratio,
            self.inputs.speed_command,
            self.params.sprocket_radius,
        )
    }

    /// The controller outputs at state `y` (in torque causality the speeds are the inputs).
    pub fn outputs(&self, y: &DriveState) -> DriveOutputs {
        let cmd = self.omega_commands();
        let cmd = [cmd.0, cmd.1];
        let mut out = DriveOutputs::default();
        for i in 0..2 {
            let omega = if self.params.torque_causality {
                self.inputs.sprocket_speed[i]
            } else {
                y[i]
            };
            out.side[i] = controller(&self.params, cmd[i], omega, y[2 + i]);
        }
        out
    }
}

impl OdeSystem<N_DRIVE_STATES> for Drive {
    fn rhs(&self, _t: f64, y: &DriveState, dy: &mut DriveState) {
        let out = self.outputs(y);
        for i in 0..2 {
            let s = &out.side[i];
            dy[i] = if self.params.torque_causality {
                0.0
            } else {
                (s.torque - self.inputs.load_torque[i]) / self.params.inertia
            };
            dy[2 + i] = s.integral_rate(&self.params);
        }
    }

    fn time_derivative(
        &self,
        _t: f64,
        _y: &DriveState,
        _f0: &DriveState,
        dfdt: &mut DriveState,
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
        let d = Drive {
            params: DriveParams::default(),
            inputs: DriveInputs {
                speed_command: 3.0,
                steer_ratio: 1.69,
                ..Default::default()
            },
        };
        let (l, r) = d.omega_commands();
        assert!((l / r - 1.69).abs() < 1e-12 && ((l + r) / 2.0 * 0.3 - 3.0).abs() < 1e-12);
    }
}

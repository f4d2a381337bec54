//! Lift-off, once for both vehicle FMUs: a track's normal load reaching zero (eqs. 14-15
//! clamped). For a Model Exchange importer the event indicators are the loads before the clamp;
//! the shell logs each track's lift-off and landing; `liftOffLeft`/`liftOffRight` read the same
//! flags.

use super::super::shell::Switches;
use crate::physics::final_drive::{SpeedState, SpeedVehicle, N_SPEED_STATES};
use crate::physics::torque_vehicle::{TorqueState, TorqueVehicle, N_TORQUE_STATES};
use crate::physics::{idx, Forces, Params, Vehicle};
use nalgebra::SVector;

/// The event indicators, in the order of [`indicators`].
const INDICATORS: &[&str] = &[
    "left track: normal load before the lift-off clamp (lift-off where it falls through 0)",
    "right track: normal load before the lift-off clamp (lift-off where it falls through 0)",
];

/// Lift-off messages, in the bit order of [`conditions`].
const CONDITIONS: &[(&str, &str)] = &[
    (
        "the left track lifts off (its load is 0)",
        "the left track is on the ground again",
    ),
    (
        "the right track lifts off (its load is 0)",
        "the right track is on the ground again",
    ),
];

/// Bit 0: the left track has lifted off; bit 1: the right one.
fn conditions<const N: usize>(v: &Vehicle, y: &SVector<f64, N>) -> u32 {
    // Only where a track can lift at all: the forces cost a fifth of a step otherwise.
    if !can_lift_off(&v.params) {
        return 0;
    }
    let f = v.forces(y[idx::U], y[idx::V], y[idx::R]);
    let (l, r) = lift_flags(&f);
    l as u32 | (r as u32) << 1
}

/// Whether the left and the right track have lifted off (carry no load).
pub fn lift_flags(f: &Forces) -> (bool, bool) {
    (
        f.lift_off && f.left.fz <= 0.0,
        f.lift_off && f.right.fz <= 0.0,
    )
}

/// Whether a track can lift off at all with these parameters. Each track's lateral force
/// coefficient has |phi| < 1 (Coulomb: |Fy| < mu Fz), so with k = H / 2C the loads of eqs.
/// 14-15, `Fz_r (1 - a) = W (1/2 - mu k phi_l)`, `|a| = mu k |phi_l - phi_r| < 2 mu k`,
/// stay above `W (1/2 - mu k) / (1 + 2 mu k)` > 0 whenever `mu k < 1/2`, i.e. `mu H < C`
/// (the CVR(T): 0.81 m < 0.858 m). The margin keeps rounding far from the boundary.
pub fn can_lift_off(p: &Params) -> bool {
    // Split mu: the bound holds with the larger mu (|Fy_i| < mu_i Fz_i).
    let mu = p.mu * p.mu_right_factor.max(1.0);
    p.weight_transfer && mu * p.cg_height / p.track_gauge >= 0.5 * (1.0 - 1e-6)
}

/// Each track's normal load before the lift-off clamp at `y`.
fn indicators<const N: usize>(v: &Vehicle, y: &SVector<f64, N>, z: &mut [f64]) {
    (z[0], z[1]) = v.unclamped_loads(y[idx::U], y[idx::V], y[idx::R]);
}

impl Switches<N_SPEED_STATES> for SpeedVehicle {
    const INDICATORS: &'static [&'static str] = INDICATORS;
    const CONDITIONS: &'static [(&'static str, &'static str)] = CONDITIONS;
    fn indicators(&self, y: &SpeedState, z: &mut [f64]) {
        if self.drive.is_compliant() {
            indicators(&self.vehicle_at(y), y, z)
        } else {
            indicators(&self.vehicle, y, z)
        }
    }
    /// Rigid, the vehicle's own (no copy: this runs after every fmi2DoStep).
    fn conditions(&self, y: &SpeedState) -> u32 {
        if self.drive.is_compliant() {
            conditions(&self.vehicle_at(y), y)
        } else {
            conditions(&self.vehicle, y)
        }
    }
}

impl Switches<N_TORQUE_STATES> for TorqueVehicle {
    const INDICATORS: &'static [&'static str] = INDICATORS;
    const CONDITIONS: &'static [(&'static str, &'static str)] = CONDITIONS;
    fn indicators(&self, y: &TorqueState, z: &mut [f64]) {
        indicators(&self.vehicle(y), y, z);
    }
    fn conditions(&self, y: &TorqueState) -> u32 {
        conditions(&self.vehicle(y), y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::derivative_tests::xorshift;
    use crate::physics::Inputs;

    #[test]
    fn no_load_reaches_zero_where_can_lift_off_says_it_cannot() {
        // The bound behind skipping the lift-off check in do_step: over random states and
        // sprocket speeds, with mu H just below C and with the defaults, no track lifts.
        let base = Params::default();
        assert!(!can_lift_off(&base));
        let edge = Params {
            cg_height: 0.999 * base.half_gauge() / base.mu,
            ..base
        };
        let lifts = Params {
            cg_height: 3.0,
            ..base
        };
        assert!(!can_lift_off(&edge) && can_lift_off(&lifts));
        let mut u01 = xorshift(0x2545_f491_4f6c_dd1d);
        let mut rnd = |scale: f64| scale * (u01() * 2.0 - 1.0);
        let mut lifted = 0;
        for i in 0..20_000 {
            let n_sections = [0, 1, 10][i % 3];
            let inputs = Inputs {
                omega_left: rnd(40.0),
                omega_right: rnd(40.0),
            };
            let (u, v, r) = (rnd(12.0), rnd(12.0), rnd(8.0));
            for p in [base, edge] {
                let p = Params { n_sections, ..p };
                let f = Vehicle::new(p, inputs).forces(u, v, r);
                assert!(!f.lift_off, "{p:?} {inputs:?} {u} {v} {r}");
                assert!(f.left.fz > 0.0 && f.right.fz > 0.0);
            }
            let p = Params {
                n_sections,
                ..lifts
            };
            lifted += Vehicle::new(p, inputs).forces(u, v, r).lift_off as u32;
        }
        assert!(
            lifted > 100,
            "the high centre of mass lifts a track: {lifted}"
        );
    }
}

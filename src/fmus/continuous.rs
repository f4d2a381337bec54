//! The integration shell's Model Exchange side ([`ContinuousModel`] for every [`Shell`]): the
//! importer integrates the shell's state vector with the system's right-hand side, and locates
//! the events of what each system switches on ([`Switches`]). Directional derivatives (both
//! interfaces) come from the same system.

use super::shell::{OdeFmu, Shell};
use crate::fmi::instance::fmt_real;
use crate::fmi::model::{
    Access, Causality, ContinuousModel, EventUpdate, FmuModel, ModelError, Variable,
};
use crate::physics::drive::{
    torque_bound, DriveOutputs, DriveParams, SpeedDrive, TorqueDrive, N_SPEED_DRIVE_STATES,
    N_TORQUE_DRIVE_STATES,
};
use crate::physics::torque_vehicle::{TorqueVehicle, N_TORQUE_STATES};
use crate::physics::{idx, Vehicle, N_STATES};
use nalgebra::SVector;

/// What a system switches on, as event indicators: functions of the state (and the held inputs)
/// that change sign exactly where the right-hand side or a discrete output switches (FMI 2.0.4,
/// section 3.1). Default: nothing.
pub trait Switches<const N: usize> {
    /// What each indicator is (the documentation lists them).
    const INDICATORS: &'static [&'static str] = &[];
    /// The indicators at `y`, `z.len() == INDICATORS.len()`; each finite.
    fn indicators(&self, _y: &SVector<f64, N>, _z: &mut [f64]) {}
}

/// The largest number of continuous inputs a table may have (the input seed lives on the stack).
pub const MAX_INPUTS: usize = 8;

impl<S: OdeFmu<N>, const N: usize> Shell<S, N> {
    /// `dy/dt` at the current state (the systems are autonomous: inputs are held).
    pub fn derivative(&self, i: usize) -> f64 {
        let mut dy = SVector::zeros();
        self.system.rhs(0.0, &self.state, &mut dy);
        dy[i]
    }

    fn row(vr: u32) -> &'static Variable<Self> {
        let vars = Self::variables();
        match vars.get(vr as usize) {
            Some(v) if v.vr == vr => v,
            _ => vars
                .iter()
                .find(|v| v.vr == vr)
                .expect("vr checked by the instance"),
        }
    }

    /// The position of an input row among the table's inputs (the order of `du`).
    fn input_index(vr: u32) -> Option<usize> {
        Self::variables()
            .iter()
            .filter(|v| v.causality == Causality::Input)
            .position(|v| v.vr == vr)
    }

    /// The value of row `v` of model `m` (a state, a derivative or an output).
    fn value(m: &Self, v: &Variable<Self>) -> f64 {
        match (v.state, v.derivative_of, &v.access) {
            (Some(i), _, _) => m.state[i],
            (_, Some(i), _) => m.derivative(i),
            (_, _, Access::Real { get, .. }) => get(m, &m.calculate()),
            _ => unreachable!("the instance passes Real unknowns only"),
        }
    }
}

impl<S: OdeFmu<N>, const N: usize> ContinuousModel for Shell<S, N> {
    const N_STATES: usize = N;
    const N_EVENT_INDICATORS: usize = S::INDICATORS.len();
    const EVENT_INDICATORS: &'static [&'static str] = S::INDICATORS;

    fn states(&self, x: &mut [f64]) {
        x.copy_from_slice(self.state.as_slice());
    }

    fn set_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        for v in Self::variables() {
            let Some(i) = v.state else { continue };
            let ok = x[i].is_finite()
                && v.min.is_none_or(|lo| x[i] >= lo)
                && v.max.is_none_or(|hi| x[i] <= hi);
            if !ok {
                let range = match (v.min, v.max) {
                    (Some(lo), Some(hi)) => format!("[{}, {}]", fmt_real(lo), fmt_real(hi)),
                    _ => "finite numbers".to_string(),
                };
                return Err(ModelError::new(format!(
                    "x[{i}] ({}) = {} is rejected: it must be in {range}",
                    v.name,
                    fmt_real(x[i])
                )));
            }
        }
        self.state.copy_from_slice(x);
        Ok(())
    }

    fn nominals(&self, nominals: &mut [f64]) {
        nominals.copy_from_slice(&S::ATOL_SCALE);
    }

    fn derivatives(&self, t: f64, dx: &mut [f64]) {
        let mut dy = SVector::zeros();
        self.system.rhs(t, &self.state, &mut dy);
        dx.copy_from_slice(dy.as_slice());
    }

    fn event_indicators(&self, _t: f64, z: &mut [f64]) {
        self.system.indicators(&self.state, z);
    }

    fn event_update(&mut self, _t: f64) -> EventUpdate {
        // No discrete state changes the equations: an event only tells the importer's
        // integrator where the right-hand side bends, and the conditions are logged.
        self.update_conditions();
        EventUpdate::default()
    }

    fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) {
        let mut dy = SVector::<f64, N>::zeros();
        let mut du = [0.0; MAX_INPUTS];
        for (&vr, &s) in knowns.iter().zip(seed) {
            match (Self::row(vr).state, Self::input_index(vr)) {
                (Some(i), _) => dy[i] += s,
                (None, Some(k)) => du[k] += s,
                (None, None) => unreachable!("knowns checked by the instance"),
            }
        }
        for (slot, &vr) in out.iter_mut().zip(unknowns) {
            *slot = self.tangent(Self::row(vr), &dy, &du);
        }
    }
}

impl<S: OdeFmu<N>, const N: usize> Shell<S, N> {
    // TEMPORARY until branch ad lands: central differences of the value along (dy, du).
    fn tangent(&self, v: &Variable<Self>, dy: &SVector<f64, N>, du: &[f64; MAX_INPUTS]) -> f64 {
        if let Some(i) = v.state {
            return dy[i];
        }
        let scale = dy.norm() + du.iter().map(|x| x * x).sum::<f64>().sqrt();
        if scale == 0.0 {
            return 0.0;
        }
        let h = 1e-6 * (1.0 + self.state.norm()) / scale;
        let at = |sign: f64| {
            // `sign` scales the step `h` along (dy, du).
            let mut m = self.clone();
            m.state += dy * (sign * h);
            let inputs = Self::variables()
                .iter()
                .filter(|v| v.causality == Causality::Input);
            for (k, row) in inputs.enumerate() {
                if let Access::Real {
                    get,
                    set: Some(set),
                } = &row.access
                {
                    let x = get(&m, &Default::default());
                    let _ = set(&mut m, x + sign * h * du[k]);
                }
            }
            Self::value(&m, v)
        };
        // Richardson-extrapolated central differences (error O(h^4)).
        let (d1, d2) = ((at(1.0) - at(-1.0)) / 2.0, (at(0.5) - at(-0.5)));
        (4.0 * d2 - d1) / (3.0 * h)
    }
}

// --- What each system switches on ------------------------------------------------------------

/// The vehicles: each track's load reaching zero (lift-off, eqs. 14-15 clamped).
const LIFT_OFF_INDICATORS: &[&str] = &[
    "left track: normal load before the lift-off clamp (lift-off where it falls through 0)",
    "right track: normal load before the lift-off clamp (lift-off where it falls through 0)",
];

impl Switches<N_STATES> for Vehicle {
    const INDICATORS: &'static [&'static str] = LIFT_OFF_INDICATORS;
    fn indicators(&self, y: &SVector<f64, N_STATES>, z: &mut [f64]) {
        (z[0], z[1]) = self.unclamped_loads(y[idx::U], y[idx::V], y[idx::R]);
    }
}

impl Switches<N_TORQUE_STATES> for TorqueVehicle {
    const INDICATORS: &'static [&'static str] = LIFT_OFF_INDICATORS;
    fn indicators(&self, y: &SVector<f64, N_TORQUE_STATES>, z: &mut [f64]) {
        (z[0], z[1]) = self.unclamped_loads(y);
    }
}

/// The drives: each side's controller saturating (`|T_raw|` reaching the torque bound, which
/// also switches `torqueLimited*`) and its bound passing the corner speed (torque limit below,
/// power limit above).
const DRIVE_INDICATORS: &[&str] = &[
    "left drive: torque bound - |unsaturated torque| (saturated below 0)",
    "right drive: torque bound - |unsaturated torque| (saturated below 0)",
    "left drive: powerLimit - torqueLimit |omega| (power-limited below 0)",
    "right drive: powerLimit - torqueLimit |omega| (power-limited below 0)",
];

fn drive_indicators(p: &DriveParams, o: &DriveOutputs, z: &mut [f64]) {
    for (i, s) in o.side.iter().enumerate() {
        z[i] = torque_bound(p, s.omega) - s.raw_torque.abs();
        z[2 + i] = p.power_limit - p.torque_limit * s.omega.abs();
    }
}

impl Switches<N_SPEED_DRIVE_STATES> for SpeedDrive {
    const INDICATORS: &'static [&'static str] = DRIVE_INDICATORS;
    fn indicators(&self, y: &SVector<f64, N_SPEED_DRIVE_STATES>, z: &mut [f64]) {
        drive_indicators(&self.params, &self.outputs(y), z);
    }
}

impl Switches<N_TORQUE_DRIVE_STATES> for TorqueDrive {
    const INDICATORS: &'static [&'static str] = DRIVE_INDICATORS;
    fn indicators(&self, y: &SVector<f64, N_TORQUE_DRIVE_STATES>, z: &mut [f64]) {
        drive_indicators(&self.params, &self.outputs(y), z);
    }
}

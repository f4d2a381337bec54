//! The integration shell's Model Exchange side ([`ContinuousModel`] for every [`Shell`]): the
//! importer integrates the shell's state vector with the system's right-hand side, and locates
//! the events of what each system switches on ([`Switches`](super::Switches)). Directional
//! derivatives (both interfaces) are the system's forward-mode tangent
//! ([`OdeFmu::outputs_tangent`]).

use super::{OdeFmu, Shell};
use crate::fmi::model::{
    Access, Causality, ContinuousModel, EventUpdate, FmuModel, ModelError, Variable,
};
use nalgebra::SVector;

/// The largest number of continuous inputs a table may have (the input seed lives on the stack).
pub const MAX_INPUTS: usize = 8;

impl<S: OdeFmu<N>, const N: usize> Shell<S, N> {
    /// `dy_i/dt` from the outputs (the getter of a `der(x)` row).
    pub fn rate(o: &S::Outputs, i: usize) -> f64 {
        S::state_derivatives(o)[i]
    }

    pub(super) fn row(vr: u32) -> &'static Variable<Self> {
        let vars = Self::variables();
        match vars.get(vr as usize) {
            Some(v) if v.vr == vr => v,
            _ => vars
                .iter()
                .find(|v| v.vr == vr)
                .expect("vr checked by the instance"),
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
        // The instance checked each against its row's bounds, which are all the system needs.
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

    fn enter_event_mode(&mut self, t: f64) {
        self.update_held_conditions(t);
    }

    fn event_update(&mut self, t: f64) -> EventUpdate {
        // No discrete state changes the equations: an event only tells the importer's
        // integrator where the right-hand side bends; the conditions (the discrete outputs)
        // are logged and held until the next event.
        self.update_held_conditions(t);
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
        let inputs = Self::variables()
            .iter()
            .filter(|v| v.causality == Causality::Input);
        let n_inputs = inputs.clone().count();
        for (&vr, &s) in knowns.iter().zip(seed) {
            match Self::row(vr).state {
                Some(i) => dy[i] += s,
                None => match inputs.clone().position(|v| v.vr == vr) {
                    Some(k) => du[k] += s,
                    None => unreachable!("knowns checked by the instance"),
                },
            }
        }
        // Forward mode through the model's own code (exact); the table's getters are linear
        // reads of the outputs, so they read the tangent as well.
        let (_, tangent) = self
            .system
            .outputs_tangent(&self.state, &dy, &du[..n_inputs]);
        let d_rates = S::state_derivatives(&tangent);
        for (slot, &vr) in out.iter_mut().zip(unknowns) {
            let v = Self::row(vr);
            *slot = match (v.state, v.derivative_of, &v.access) {
                (Some(i), _, _) => dy[i],
                (_, Some(i), _) => d_rates[i],
                (_, _, Access::Real { get, .. }) => get(self, &tangent),
                _ => unreachable!("the instance passes Real unknowns only"),
            };
        }
    }
}

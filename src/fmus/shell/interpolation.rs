//! Co-Simulation input and output derivatives of the shell (FMI 2.0.4, section 4.2.1).
//!
//! Each continuous input is a polynomial in time over a step, `u(t) = u0 + du (t - tc) +
//! d2u (t - tc)^2 / 2` from the communication point `tc` on, held within its row's range; the
//! integrator sees it inside its right-hand side, its Jacobian and `df/dt` ([`Moving`]). A
//! step ends with the polynomial expanded about its end, so that the outputs, the logged
//! conditions and the inputs read there are those at the new point and an unset input goes on
//! along its polynomial. A set of an input's value holds it again. With every derivative zero
//! (a master that sets none) the shell steps its system itself, exactly as without this file.
//!
//! Output derivatives are the forward-mode tangent of the outputs along `(dx/dt, du/dt)`:
//! `dy/dt = dy/dx dx/dt + dy/du du/dt`, exact, from the model's own code.

use super::model_exchange::MAX_INPUTS;
use super::{OdeFmu, Shell};
use crate::fmi::model::{Access, Causality, FmuModel, ModelError, SetResult, Variable};
use crate::integrator::{Integrate, OdeSystem, Pose};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use std::marker::PhantomData;

/// The highest input derivative order the shell follows.
pub const INPUT_ORDER: u32 = 2;

/// The first and second time derivatives of each continuous input at the current point, in
/// the order of the table's `input` rows (as [`OdeFmu::input_mut`] counts them).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InputRates {
    rates: [[f64; INPUT_ORDER as usize]; MAX_INPUTS],
}

impl InputRates {
    /// Whether every input is held (all derivatives zero). Asked by every set of an input and
    /// every step: the bits of all rates or'ed (a few vector instructions, where 16 compares
    /// were twice as many), zero but for the sign exactly where each is +-0.
    pub fn held(&self) -> bool {
        self.rates
            .iter()
            .flatten()
            .fold(0u64, |a, d| a | d.to_bits())
            << 1
            == 0
    }

    pub fn all_finite(&self) -> bool {
        self.rates.iter().flatten().all(|d| d.is_finite())
    }

    /// Holds input `k` again; whether it was moving.
    fn hold(&mut self, k: usize) -> bool {
        let moving = self.rates[k] != [0.0; INPUT_ORDER as usize];
        self.rates[k] = [0.0; INPUT_ORDER as usize];
        moving
    }

    /// The first derivatives `du/dt` of the `n` inputs.
    fn first(&self) -> [f64; MAX_INPUTS] {
        self.rates.map(|r| r[0])
    }
}

/// The ranges of the continuous inputs, in table order, and their count.
fn input_ranges<M: FmuModel>() -> ([(f64, f64); MAX_INPUTS], usize) {
    let mut ranges = [(f64::NEG_INFINITY, f64::INFINITY); MAX_INPUTS];
    let mut n = 0;
    for v in inputs::<M>() {
        ranges[n] = (
            v.min.unwrap_or(f64::NEG_INFINITY),
            v.max.unwrap_or(f64::INFINITY),
        );
        n += 1;
    }
    (ranges, n)
}

/// The continuous input rows of a table, in order.
fn inputs<M: FmuModel>() -> impl Iterator<Item = &'static Variable<M>> + Clone {
    M::variables()
        .iter()
        .filter(|v| v.causality == Causality::Input)
}

/// The system with its inputs moving along their polynomials from time `t0` on.
pub struct Moving<'a, S, const N: usize> {
    system: &'a S,
    rates: &'a InputRates,
    t0: f64,
    ranges: [(f64, f64); MAX_INPUTS],
    n: usize,
    _state: PhantomData<SVector<f64, N>>,
}

impl<'a, S: OdeFmu<N>, const N: usize> Moving<'a, S, N> {
    pub fn new(system: &'a S, rates: &'a InputRates, t0: f64) -> Self {
        let (ranges, n) = input_ranges::<Shell<S, N>>();
        Moving {
            system,
            rates,
            t0,
            ranges,
            n,
            _state: PhantomData,
        }
    }

    /// Each input's value and time derivative at `t` (the derivative zero where the range
    /// holds the value).
    fn input(&self, k: usize, u0: f64, t: f64) -> (f64, f64) {
        let dt = t - self.t0;
        let [d1, d2] = self.rates.rates[k];
        let u = u0 + dt * (d1 + 0.5 * dt * d2);
        let (lo, hi) = self.ranges[k];
        if u < lo || u > hi {
            (u.clamp(lo, hi), 0.0)
        } else {
            (u, d1 + dt * d2)
        }
    }

    /// The system with its inputs at `t`, and their time derivatives there.
    fn at(&self, t: f64) -> (S, [f64; MAX_INPUTS]) {
        let mut s = self.system.clone();
        let mut du = [0.0; MAX_INPUTS];
        for (k, d) in du.iter_mut().enumerate().take(self.n) {
            let x = s.input_mut(k);
            (*x, *d) = self.input(k, *x, t);
        }
        (s, du)
    }

    /// The system at the end of a step `h` from `t0`: its inputs and their derivatives
    /// expanded about `t0 + h`.
    fn expanded(&self, h: f64) -> (S, InputRates) {
        let (s, _) = self.at(self.t0 + h);
        let mut rates = *self.rates;
        for r in rates.rates.iter_mut().take(self.n) {
            r[0] += h * r[1];
        }
        (s, rates)
    }
}

impl<S: OdeFmu<N>, const N: usize> OdeSystem<N> for Moving<'_, S, N> {
    const POSE: Option<Pose> = S::POSE;

    fn constant_states(&self) -> u64 {
        self.system.constant_states()
    }

    fn rhs(&self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        self.at(t).0.rhs(t, y, dy);
    }

    fn rhs_dynamics(&self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        self.at(t).0.rhs_dynamics(t, y, dy);
    }

    fn head_rhs<const M: usize>(
        &self,
        t: f64,
        y: &SVector<f64, M>,
        held: &SVector<f64, N>,
        dy: &mut SVector<f64, M>,
    ) {
        self.at(t).0.head_rhs(t, y, held, dy);
    }

    fn head_rhs_dynamics<const M: usize>(
        &self,
        t: f64,
        y: &SVector<f64, M>,
        held: &SVector<f64, N>,
        dy: &mut SVector<f64, M>,
    ) {
        self.at(t).0.head_rhs_dynamics(t, y, held, dy);
    }

    fn jacobian(
        &self,
        t: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
        jac: &mut SMatrix<f64, N, N>,
    ) -> u32 {
        self.at(t).0.jacobian(t, y, f0, jac)
    }

    /// The system's own `df/dt` plus `df/du du/dt`, the latter the forward-mode tangent of
    /// the state derivatives along the inputs' rates (exact).
    fn time_derivative(
        &self,
        t: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
        dfdt: &mut SVector<f64, N>,
    ) -> u32 {
        let (s, du) = self.at(t);
        let spent = s.time_derivative(t, y, f0, dfdt);
        let (_, tangent) = s.outputs_tangent(y, &SVector::zeros(), &du[..self.n]);
        *dfdt += S::state_derivatives(&tangent);
        spent
    }
}

impl<S: OdeFmu<N>, const N: usize> Shell<S, N> {
    /// Ends a step of `h` from `t0` taken with moving inputs: inputs and their derivatives at
    /// the new point.
    pub(super) fn expand_inputs(&mut self, t0: f64, h: f64) {
        let (system, rates) = Moving::<S, N>::new(&self.system, &self.input_rates, t0).expanded(h);
        (self.system, self.input_rates) = (system, rates);
    }

    /// Holds the input named `name` again (a set of its value).
    pub(super) fn hold_input(&mut self, name: &str) {
        if self.input_rates.held() {
            return;
        }
        if let Some(k) = inputs::<Self>().position(|v| v.name == name) {
            if self.input_rates.hold(k) {
                self.integrator.inputs_changed();
            }
        }
    }

    /// [`FmuModel::set_input_derivative`].
    pub(super) fn set_input_rate(&mut self, vr: u32, order: u32, value: f64) -> SetResult {
        let k = inputs::<Self>()
            .position(|v| v.vr == vr)
            .ok_or_else(|| ModelError::new("not a continuous input"))?;
        let slot = &mut self.input_rates.rates[k][order as usize - 1];
        if *slot != value {
            *slot = value;
            // New inputs: the step in flight is dropped, the Jacobian and df/dt are kept (a
            // W-method's order holds with approximate ones: `Solver::inputs_changed`).
            self.integrator.inputs_changed();
        }
        Ok(())
    }

    /// [`FmuModel::output_derivatives`]: the outputs' tangent along `(dx/dt, du/dt)`.
    pub(super) fn output_rates(&self, vrs: &[u32], out: &mut [f64]) {
        let n = inputs::<Self>().count();
        let du = self.input_rates.first();
        let dx = S::state_derivatives(&self.system.outputs(&self.state));
        let (_, tangent) = self.system.outputs_tangent(&self.state, &dx, &du[..n]);
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            let v = Self::row(vr);
            *slot = match (v.state, &v.access) {
                (Some(i), _) => dx[i],
                (_, Access::Real { get, .. }) => get(self, &tangent),
                _ => unreachable!("the instance passes Real outputs only"),
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_are_held_exactly_where_every_rate_compares_equal_to_zero() {
        for x in [
            0.0,
            -0.0,
            5e-324,
            -5e-324,
            1.0,
            f64::MIN_POSITIVE,
            -2.0,
            f64::NAN,
        ] {
            for k in 0..MAX_INPUTS {
                for order in 0..INPUT_ORDER as usize {
                    let mut rates = InputRates::default();
                    rates.rates[k][order] = x;
                    assert_eq!(rates.held(), x == 0.0, "{x:e} at [{k}][{order}]");
                }
            }
        }
        assert!(InputRates::default().held());
    }
}

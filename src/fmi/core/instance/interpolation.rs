//! Co-Simulation input and output derivatives (FMI 2.0.4, section 4.2.1:
//! fmi2SetRealInputDerivatives, fmi2GetRealOutputDerivatives; FMI 3.0.2, section 4.2.1:
//! fmi3GetOutputDerivatives). What the model offers is its
//! [`FmuModel::INPUT_DERIVATIVE_ORDER`] and [`FmuModel::OUTPUT_DERIVATIVE_ORDER`] (the
//! `canInterpolateInputs` and `maxOutputDerivativeOrder` flags say the same); the instance
//! checks every value reference, order and value before calling in.

use super::{fmt_real, Instance};
use crate::fmi::core::calling_sequence::{Func, State, Word};
use crate::fmi::core::logging::{Category, Status};
use crate::fmi::model::{Causality, FmuModel, VarType, Variability};

/// The derivative calls of a Co-Simulation instance. The arrays are `None` where the host
/// passed NULL with a count > 0.
pub trait Interpolation {
    /// Sets the `order[i]`-th time derivative of continuous Real input `vr[i]` to `value[i]`,
    /// from the current communication point on (section 4.2.1: "with respect to the beginning
    /// of a communication time step"). Orders above the model's are ignored with a warning.
    fn set_real_input_derivatives(
        &mut self,
        vr: Option<&[u32]>,
        order: Option<&[i32]>,
        value: Option<&[f64]>,
    ) -> Status;
    /// The `order[i]`-th time derivative of Real output `vr[i]` at the current time.
    fn get_real_output_derivatives(
        &mut self,
        vr: Option<&[u32]>,
        order: Option<&[i32]>,
        out: Option<&mut [f64]>,
    ) -> Status;
}

impl<M: FmuModel> Instance<M> {
    /// The calling sequence and the NULL arrays of a derivative call.
    fn enter_derivatives<'a, T>(
        &mut self,
        f: Func,
        vr: Option<&'a [u32]>,
        order: Option<&'a [i32]>,
        values: Option<T>,
    ) -> Result<(&'a [u32], &'a [i32], T), Status> {
        self.enter(f)?;
        match (vr, order, values) {
            (Some(vr), Some(order), Some(values)) => {
                if self.sim.state == State::IntermediateUpdate {
                    self.check_intermediate(f, vr)?;
                }
                Ok((vr, order, values))
            }
            _ => {
                let vr = self.standard.word(Word::ValueReferences);
                let values = self.standard.word(Word::Values);
                let n = self.standard.word(Word::ValueCount);
                let message = format!("{vr}[], the orders or {values}[] is NULL with {n} > 0");
                Err(self.error(f, &message))
            }
        }
    }

    /// The variable of `vr` if it is a Real of `causality` (continuous, for an input).
    fn derivative_variable(
        &mut self,
        f: Func,
        vr: u32,
        causality: Causality,
    ) -> Result<&'static crate::fmi::model::Variable<M>, Status> {
        let v = self.resolve_one(f, vr, VarType::Real)?;
        let continuous_input =
            causality == Causality::Input && v.variability == Variability::Continuous;
        if v.causality == causality && (causality == Causality::Output || continuous_input) {
            return Ok(v);
        }
        let wanted = match causality {
            Causality::Input => "a continuous input",
            _ => "an output",
        };
        let message = format!(
            "{} (value reference {vr}, causality {}, variability {}) is not {wanted}",
            v.name,
            v.causality.as_str(),
            v.variability.as_str()
        );
        Err(self.error(f, &message))
    }
}

impl<M: FmuModel> Interpolation for Instance<M> {
    fn set_real_input_derivatives(
        &mut self,
        vr: Option<&[u32]>,
        order: Option<&[i32]>,
        value: Option<&[f64]>,
    ) -> Status {
        let f = Func::SetRealInputDerivatives;
        if M::INPUT_DERIVATIVE_ORDER == 0 {
            let why = "canInterpolateInputs is false: inputs are held constant over a step";
            return crate::fmi::core::instance::Slave::unsupported(self, f, why);
        }
        let (vrs, orders, values) = match self.enter_derivatives(f, vr, order, value) {
            Ok(x) => x,
            Err(s) => return s,
        };
        // Check everything first, so that a rejected call changes nothing.
        for ((&vr, &n), &x) in vrs.iter().zip(orders).zip(values) {
            let v = match self.derivative_variable(f, vr, Causality::Input) {
                Ok(v) => v,
                Err(s) => return s,
            };
            let why = if n < 1 {
                Some("the order must be at least 1 (section 4.2.1: 0 is not allowed; set the value with fmi2SetReal)")
            } else if !x.is_finite() {
                Some("not a finite number")
            } else {
                None
            };
            if let Some(why) = why {
                let message = format!(
                    "derivative of order {n} of {} = {} is rejected: {why}",
                    v.name,
                    fmt_real(x)
                );
                return self.error(f, &message);
            }
        }
        let mut status = Status::Ok;
        for ((&vr, &n), &x) in vrs.iter().zip(orders).zip(values) {
            let v = self.var(vr);
            if n as u32 > M::INPUT_DERIVATIVE_ORDER {
                // The standard sets no highest order: the polynomial is truncated.
                let line = format!(
                    "{}: derivative of order {n} of {} = {} ignored: this FMU interpolates its inputs up to order {}",
                    self.name(f),
                    v.name,
                    fmt_real(x),
                    M::INPUT_DERIVATIVE_ORDER
                );
                self.logger
                    .log(Status::Warning, Category::StatusWarning, &line);
                status = Status::Warning;
            } else if let Err(why) = self.sim.model.set_input_derivative(vr, n as u32, x) {
                let message = format!(
                    "derivative of order {n} of {} = {} is rejected: {why}",
                    v.name,
                    fmt_real(x)
                );
                return self.error(f, &message);
            }
        }
        if status == Status::Ok {
            self.trace_values(f, vrs.len());
        }
        status
    }

    fn get_real_output_derivatives(
        &mut self,
        vr: Option<&[u32]>,
        order: Option<&[i32]>,
        out: Option<&mut [f64]>,
    ) -> Status {
        let f = Func::GetRealOutputDerivatives;
        if M::OUTPUT_DERIVATIVE_ORDER == 0 {
            let why = "maxOutputDerivativeOrder is 0";
            return crate::fmi::core::instance::Slave::unsupported(self, f, why);
        }
        let (vrs, orders, out) = match self.enter_derivatives(f, vr, order, out) {
            Ok(x) => x,
            Err(s) => return s,
        };
        for (&vr, &n) in vrs.iter().zip(orders) {
            let v = match self.derivative_variable(f, vr, Causality::Output) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if !(1..=M::OUTPUT_DERIVATIVE_ORDER as i32).contains(&n) {
                let message = format!(
                    "order {n} of {} is rejected: the order must be in 1..={} (maxOutputDerivativeOrder)",
                    v.name,
                    M::OUTPUT_DERIVATIVE_ORDER
                );
                return self.error(f, &message);
            }
        }
        self.sim.model.output_derivatives(vrs, out);
        self.trace_values(f, vrs.len())
    }
}

//! Model Exchange (FMI 2.0.4, chapter 3; FMI 3.0.2, chapter 3): time, continuous states,
//! derivatives, event indicators and event iteration, over the model's [`ContinuousFns`]; and
//! the directional and adjoint derivatives, which both interfaces offer (FMI 2.0.4, section
//! 2.1.9).
//!
//! Every array must have exactly the length the model has (number of states, of event
//! indicators); anything else is an error with one log line, as is a non-finite value in.

use super::{fmt_real, Instance, Slave};
use crate::fmi::core::calling_sequence::{Func, Interface, State, Word};
use crate::fmi::core::logging::Status;
use crate::fmi::model::{
    Causality, ContinuousFns, EventUpdate, FmuModel, VarType, Variability, Variable,
};

/// The Model Exchange calls, and the derivatives (both interfaces).
pub trait ModelExchange {
    fn enter_event_mode(&mut self) -> Status;
    /// One round of event iteration; `info` receives what it found.
    fn new_discrete_states(&mut self, info: Option<&mut EventUpdate>) -> Status;
    fn enter_continuous_time_mode(&mut self) -> Status;
    /// `(enterEventMode, terminateSimulation)` on success.
    fn completed_integrator_step(
        &mut self,
        no_set_fmu_state_prior: bool,
        enter_event_mode: Option<&mut bool>,
        terminate_simulation: Option<&mut bool>,
    ) -> Status;
    fn set_time(&mut self, t: f64) -> Status;
    fn set_continuous_states(&mut self, x: Option<&[f64]>) -> Status;
    fn get_derivatives(&mut self, dx: Option<&mut [f64]>) -> Status;
    fn get_event_indicators(&mut self, z: Option<&mut [f64]>) -> Status;
    fn get_continuous_states(&mut self, x: Option<&mut [f64]>) -> Status;
    fn get_nominals_of_continuous_states(&mut self, x: Option<&mut [f64]>) -> Status;
    fn get_directional_derivative(
        &mut self,
        unknowns: Option<&[u32]>,
        knowns: Option<&[u32]>,
        seed: Option<&[f64]>,
        out: Option<&mut [f64]>,
    ) -> Status;
    /// The adjoint derivative: `out[j] = sum_i seed[i] d unknowns[i] / d knowns[j]`, from the
    /// exact forward columns of the model's directional derivative.
    fn adjoint_derivative(
        &mut self,
        unknowns: Option<&[u32]>,
        knowns: Option<&[u32]>,
        seed: Option<&[f64]>,
        out: Option<&mut [f64]>,
    ) -> Status;
    /// The number of continuous states (`states`) or of event indicators.
    fn number_of(&mut self, states: bool, out: Option<&mut usize>) -> Status;
}

/// What an array argument holds, for the error messages.
#[derive(Clone, Copy)]
enum Count {
    States,
    EventIndicators,
}

impl<M: FmuModel> Instance<M> {
    /// The model's continuous side on entry of `f` (calling sequence checked), or the error.
    fn enter_continuous(&mut self, f: Func) -> Result<&'static ContinuousFns<M>, Status> {
        self.enter(f)?;
        match self.continuous {
            Some(c) => Ok(c),
            // Unreachable through the C API: such a model has no Model Exchange interface.
            None => Err(self.error(f, "this model has no continuous states")),
        }
    }

    /// A call without arguments that succeeded: its trace, and `Ok`.
    fn done(&self, f: Func) -> Status {
        self.trace(f, String::new);
        Status::Ok
    }

    /// Checks an array argument: not NULL, and exactly as long as the model's count.
    fn check_len(
        &mut self,
        f: Func,
        c: &'static ContinuousFns<M>,
        what: Count,
        len: Option<usize>,
    ) -> Result<(), Status> {
        let (name, n, arg, noun) = match what {
            Count::States => ("x[]", c.n_states, "nx", "continuous states"),
            Count::EventIndicators => (
                "eventIndicators[]",
                c.n_event_indicators,
                "ni",
                "event indicators (numberOfEventIndicators)",
            ),
        };
        match len {
            None => Err(self.error(f, &format!("{name} is NULL with {arg} > 0"))),
            Some(k) if k != n => {
                let message = match what {
                    // Where to read them.
                    Count::States => format!(
                        "{arg} = {k}, but this model has {n} {noun} ({} lists them)",
                        self.name(Func::GetNominalsOfContinuousStates)
                    ),
                    Count::EventIndicators => format!("{arg} = {k}, but this model has {n} {noun}"),
                };
                Err(self.error(f, &message))
            }
            Some(_) => Ok(()),
        }
    }

    /// One of the four getters of an array of the model's values.
    fn get_array(
        &mut self,
        f: Func,
        what: Count,
        out: Option<&mut [f64]>,
        read: impl FnOnce(&ContinuousFns<M>, &M, f64, &mut [f64]),
    ) -> Status {
        let c = match self.enter_continuous(f) {
            Ok(c) => c,
            Err(s) => return s,
        };
        let len = out.as_ref().map(|o| o.len());
        if let Err(s) = self.check_len(f, c, what, len) {
            return s;
        }
        let out = out.expect("checked");
        read(c, &self.sim.model, self.sim.time, out);
        if let Some(i) = out.iter().position(|x| !x.is_finite()) {
            // The model keeps every value finite; if it ever does not, say so, not pass it on.
            let message = format!("value [{i}] = {} is not finite", fmt_real(out[i]));
            return self.error(f, &message);
        }
        self.done(f)
    }

    /// Why row `v` cannot be a Known (`known`) or an Unknown of a directional derivative now,
    /// or `None` if it can (FMI 2.0.4, sections 2.1.9 and 3.2.1: in Model Exchange the Knowns
    /// are the states and inputs, the Unknowns derivatives and outputs; in Co-Simulation the
    /// inputs and the outputs, and in Initialization Mode also the states (`initial="exact"`,
    /// Knowns there) and the derivatives among the InitialUnknowns).
    fn not_directional(&self, v: &Variable<M>, known: bool) -> Option<String> {
        let continuous_real =
            v.var_type() == VarType::Real && v.variability == Variability::Continuous;
        let with_states = self.interface == Interface::ModelExchange
            || self.sim.state == State::InitializationMode;
        if !continuous_real {
            return Some("not a continuous Real variable".to_string());
        }
        let initialization = self.standard.state_name(State::InitializationMode);
        let why = if known {
            match (v.causality, v.state) {
                (Causality::Input, _) => return None,
                (_, Some(_)) if with_states => return None,
                (_, Some(_)) => "a state is a Known only in Model Exchange and in",
                _ => {
                    return Some(
                        "a Known must be a continuous input or a continuous state".to_string(),
                    )
                }
            }
        } else {
            match (v.causality, v.derivative_of) {
                (Causality::Output, _) => return None,
                (_, Some(_)) if with_states => return None,
                (_, Some(_)) => "a state derivative is an Unknown only in Model Exchange and in",
                _ => return Some("an Unknown must be an output or a state derivative".to_string()),
            }
        };
        Some(format!("{why} {initialization}"))
    }

    /// The checks a directional (or adjoint) derivative starts with: the calling sequence, a
    /// model with a continuous side (else `why_not`), no NULL array (`out_given`: the output
    /// array is not NULL), Knowns and Unknowns that are such, a finite seed.
    #[allow(clippy::type_complexity)] // the checked arguments, as they came
    fn enter_derivative<'a>(
        &mut self,
        f: Func,
        why_not: &str,
        unknowns: Option<&'a [u32]>,
        knowns: Option<&'a [u32]>,
        seed: Option<&'a [f64]>,
        out_given: bool,
    ) -> Result<(ContinuousFns<M>, &'a [u32], &'a [u32], &'a [f64]), Status> {
        self.enter(f)?;
        let Some(c) = self.continuous else {
            return Err(self.unsupported(f, why_not));
        };
        let [unknowns_arg, knowns_arg, seed_arg, out_arg] =
            [Word::Unknowns, Word::Knowns, Word::Seed, Word::Sensitivity]
                .map(|w| self.standard.word(w));
        let (Some(unknowns), Some(knowns), Some(seed), true) = (unknowns, knowns, seed, out_given)
        else {
            let message = format!("{unknowns_arg}[], {knowns_arg}[], {seed_arg}[] or {out_arg}[] is NULL with a length > 0");
            return Err(self.error(f, &message));
        };
        self.check_directional(f, knowns, true)?;
        self.check_directional(f, unknowns, false)?;
        if let Some(i) = seed.iter().position(|x| !x.is_finite()) {
            let message = format!("{seed_arg}[{i}] = {} is not finite", fmt_real(seed[i]));
            return Err(self.error(f, &message));
        }
        Ok((*c, unknowns, knowns, seed))
    }

    /// A directional or adjoint derivative that succeeded: its trace, and `Ok`.
    fn trace_derivative(&self, f: Func, unknowns: &[u32], knowns: &[u32]) -> Status {
        self.trace(f, || {
            format!("nUnknown={}, nKnown={}", unknowns.len(), knowns.len())
        });
        Status::Ok
    }

    /// Checks the value references of a directional derivative (a NULL array is caught before).
    fn check_directional(&mut self, f: Func, vrs: &[u32], known: bool) -> Result<(), Status> {
        // The argument's name in the caller's standard.
        let arg = self
            .standard
            .word(if known { Word::Knowns } else { Word::Unknowns });
        for (i, &vr) in vrs.iter().enumerate() {
            let why = match self.variable(vr) {
                None => format!("{arg}[{i}] = {vr} is not a value reference of this FMU"),
                Some(v) => match self.not_directional(v, known) {
                    None => continue,
                    Some(why) => format!(
                        "{arg}[{i}] = {vr} is {} (causality {}, variability {}): {why}",
                        v.name,
                        v.causality.as_str(),
                        v.variability.as_str()
                    ),
                },
            };
            return Err(self.error(f, &why));
        }
        Ok(())
    }
}

impl<M: FmuModel> ModelExchange for Instance<M> {
    fn enter_event_mode(&mut self) -> Status {
        let c = match self.enter_continuous(Func::EnterEventMode) {
            Ok(c) => c,
            Err(s) => return s,
        };
        (c.enter_event_mode)(&mut self.sim.model, self.sim.time);
        self.sim.state = State::EventMode;
        self.done(Func::EnterEventMode)
    }

    fn new_discrete_states(&mut self, info: Option<&mut EventUpdate>) -> Status {
        let f = Func::NewDiscreteStates;
        let c = match self.enter_continuous(f) {
            Ok(c) => c,
            Err(s) => return s,
        };
        let Some(info) = info else {
            let message = format!("{} is NULL", self.standard.word(Word::EventInfo));
            return self.error(f, &message);
        };
        *info = (c.event_update)(&mut self.sim.model, self.sim.time);
        self.trace(f, String::new);
        self.outputs_stale = true;
        self.log_events(self.sim.time);
        Status::Ok
    }

    fn enter_continuous_time_mode(&mut self) -> Status {
        if let Err(s) = self.enter_continuous(Func::EnterContinuousTimeMode) {
            return s;
        }
        self.sim.state = State::ContinuousTimeMode;
        self.done(Func::EnterContinuousTimeMode)
    }

    fn completed_integrator_step(
        &mut self,
        no_set_fmu_state_prior: bool,
        enter_event_mode: Option<&mut bool>,
        terminate_simulation: Option<&mut bool>,
    ) -> Status {
        let _ = no_set_fmu_state_prior; // nothing is kept for a rollback either way
        let f = Func::CompletedIntegratorStep;
        if let Err(s) = self.enter_continuous(f) {
            return s;
        }
        let (Some(event), Some(terminate)) = (enter_event_mode, terminate_simulation) else {
            return self.error(f, "enterEventMode or terminateSimulation is NULL");
        };
        // No step events: every switch has its event indicator.
        *event = false;
        *terminate = false;
        self.done(f)
    }

    fn set_time(&mut self, t: f64) -> Status {
        let f = Func::SetTime;
        if let Err(s) = self.enter_continuous(f) {
            return s;
        }
        if !t.is_finite() {
            return self.error(f, &format!("time = {} is not finite", fmt_real(t)));
        }
        self.sim.time = t;
        self.done(f)
    }

    fn set_continuous_states(&mut self, x: Option<&[f64]>) -> Status {
        let f = Func::SetContinuousStates;
        let c = match self.enter_continuous(f) {
            Ok(c) => c,
            Err(s) => return s,
        };
        if let Err(s) = self.check_len(f, c, Count::States, x.map(|x| x.len())) {
            return s;
        }
        let x = x.expect("checked");
        // Each state within its declared bounds (beyond them the forces overflow), give or take
        // an importer's difference quotient: CVODE's dense Jacobian steps a state by sqrt(eps)
        // |x| or more (1e-6 |x| measured through fmpy), so a state that starts at a bound is
        // evaluated beyond it.
        let vars = M::variables();
        let slack = |bound: f64| bound.abs() * 1e-4;
        for (i, (&xi, &row)) in x.iter().zip(&self.state_rows).enumerate() {
            let v = &vars[row as usize];
            let inside = xi.is_finite()
                && v.min.is_none_or(|lo| xi >= lo - slack(lo))
                && v.max.is_none_or(|hi| xi <= hi + slack(hi));
            if !inside {
                let message = format!(
                    "x[{i}] ({}) = {} is rejected: it must be finite and in [{}, {}] (or within 1e-4 of a bound's size beyond it)",
                    v.name,
                    fmt_real(xi),
                    fmt_real(v.min.unwrap_or(f64::NEG_INFINITY)),
                    fmt_real(v.max.unwrap_or(f64::INFINITY))
                );
                return self.error(f, &message);
            }
        }
        match (c.set_states)(&mut self.sim.model, x) {
            Ok(()) => {
                self.outputs_stale = true;
                self.done(f)
            }
            Err(e) => {
                let message = e.to_string();
                self.error(f, &message)
            }
        }
    }

    fn get_derivatives(&mut self, dx: Option<&mut [f64]>) -> Status {
        self.get_array(Func::GetDerivatives, Count::States, dx, |c, m, t, out| {
            (c.derivatives)(m, t, out)
        })
    }

    fn get_event_indicators(&mut self, z: Option<&mut [f64]>) -> Status {
        let f = Func::GetEventIndicators;
        self.get_array(f, Count::EventIndicators, z, |c, m, t, out| {
            (c.event_indicators)(m, t, out)
        })
    }

    fn get_continuous_states(&mut self, x: Option<&mut [f64]>) -> Status {
        self.get_array(
            Func::GetContinuousStates,
            Count::States,
            x,
            |c, m, _, out| (c.states)(m, out),
        )
    }

    fn get_nominals_of_continuous_states(&mut self, x: Option<&mut [f64]>) -> Status {
        let f = Func::GetNominalsOfContinuousStates;
        self.get_array(f, Count::States, x, |c, m, _, out| (c.nominals)(m, out))
    }

    fn get_directional_derivative(
        &mut self,
        unknowns: Option<&[u32]>,
        knowns: Option<&[u32]>,
        seed: Option<&[f64]>,
        out: Option<&mut [f64]>,
    ) -> Status {
        let f = Func::GetDirectionalDerivative;
        let why = "providesDirectionalDerivative is false";
        let (c, unknowns, knowns, seed) =
            match self.enter_derivative(f, why, unknowns, knowns, seed, out.is_some()) {
                Ok(args) => args,
                Err(s) => return s,
            };
        let out = out.expect("checked");
        (c.directional_derivative)(&self.sim.model, unknowns, knowns, seed, out);
        if let Some(i) = out.iter().position(|x| !x.is_finite()) {
            let name = self.variable(unknowns[i]).map_or("?", |v| v.name);
            let message = format!("the derivative of {name} is not finite at this state");
            return self.error(f, &message);
        }
        self.trace_derivative(f, unknowns, knowns)
    }

    fn number_of(&mut self, states: bool, out: Option<&mut usize>) -> Status {
        let f = match states {
            true => Func::GetNumberOfContinuousStates,
            false => Func::GetNumberOfEventIndicators,
        };
        if let Err(s) = self.enter(f) {
            return s;
        }
        let (Some(c), Interface::ModelExchange) = (self.continuous, self.interface) else {
            return self.error(
                f,
                "illegal call sequence: a Model Exchange function, and this instance is Co-Simulation",
            );
        };
        let Some(out) = out else {
            return self.error(f, "the output argument is NULL");
        };
        *out = if states {
            c.n_states
        } else {
            c.n_event_indicators
        };
        Status::Ok
    }

    fn adjoint_derivative(
        &mut self,
        unknowns: Option<&[u32]>,
        knowns: Option<&[u32]>,
        seed: Option<&[f64]>,
        out: Option<&mut [f64]>,
    ) -> Status {
        let f = Func::GetAdjointDerivative;
        let why = "providesAdjointDerivatives is false";
        let (c, unknowns, knowns, seed) =
            match self.enter_derivative(f, why, unknowns, knowns, seed, out.is_some()) {
                Ok(args) => args,
                Err(s) => return s,
            };
        let out = out.expect("checked");
        // Column j of the Jacobian is the directional derivative along known j, taken a
        // chunk of unknowns at a time into a stack buffer (no allocation).
        let mut column = [0.0; 64];
        for (slot, &k) in out.iter_mut().zip(knowns) {
            *slot = 0.0;
            for (rows, seed) in unknowns.chunks(column.len()).zip(seed.chunks(column.len())) {
                let part = &mut column[..rows.len()];
                (c.directional_derivative)(&self.sim.model, rows, &[k], &[1.0], part);
                *slot += part.iter().zip(seed).map(|(d, s)| d * s).sum::<f64>();
            }
        }
        if let Some(j) = out.iter().position(|x| !x.is_finite()) {
            let name = self.variable(knowns[j]).map_or("?", |v| v.name);
            let message = format!("the adjoint derivative for {name} is not finite at this state");
            return self.error(f, &message);
        }
        self.trace_derivative(f, unknowns, knowns)
    }
}

//! A Co-Simulation step in parts, for a host that is called back between communication points
//! (FMI 3.0.2, section 4.2.2, Intermediate Update Mode): after each internal step of the model
//! that ends strictly inside the step, the instance stops in `IntermediateUpdate` and hands
//! the shim a [`Pause`]; the shim calls the host with no borrow of the instance live (the host
//! re-enters it to get outputs and set inputs there), then resumes the step. There, gets, sets
//! and output derivatives are allowed for the required intermediate variables only.

use super::{fmt_real, Instance, Lifecycle};
use crate::fmi::core::calling_sequence::{Func, State};
use crate::fmi::core::logging::{Category, Status};
use crate::fmi::model::FmuModel;
use std::rc::Rc;

/// A host's intermediate-update callback, kept by the instance for the standard's shim that
/// made it (the core knows no signature).
pub trait IntermediateHost {
    /// Calls the host at the model's time `t`, strictly inside the step, after an accepted
    /// internal step.
    fn update(&self, t: f64);
}

/// A step stopped in Intermediate Update Mode at `time`: the shim calls `host`, then
/// [`IntermediateUpdate::resume_step`].
pub struct Pause {
    pub time: f64,
    pub host: Rc<dyn IntermediateHost>,
}

/// Intermediate updates: the host's callback and the variables it may use there.
pub trait IntermediateUpdate {
    /// Keeps `host` for every step, and `required` (each must be an intermediateUpdate
    /// variable). `Err`: why not, naming the value reference.
    fn take_intermediate(
        &mut self,
        host: Rc<dyn IntermediateHost>,
        required: &[u32],
    ) -> Result<(), String>;
    /// DoStep: in parts if a host was taken (`Some(pause)`: call the host, then resume), else
    /// in one.
    fn step_in_parts(&mut self, t: f64, h: f64, no_set_prior: bool) -> (Status, Option<Pause>);
    /// Goes on with the step after the host's callback returned.
    fn resume_step(&mut self) -> (Status, Option<Pause>);
}

/// The host, the required variables (sorted), and the step in parts in flight.
pub(super) struct Hooked {
    host: Rc<dyn IntermediateHost>,
    required: Vec<u32>,
    step: Option<Parts>,
}

/// A step in parts: the host's arguments, the model's time it runs from, and where it stopped.
#[derive(Clone, Copy)]
struct Parts {
    t: f64,
    h: f64,
    from: f64,
    at: Option<f64>,
    no_set_prior: bool,
}

impl<M: FmuModel> Instance<M> {
    /// In Intermediate Update Mode, the error of a value reference in `vrs` that is not a
    /// required intermediate variable.
    #[cold]
    #[inline(never)]
    pub(super) fn check_intermediate(&mut self, f: Func, vrs: &[u32]) -> Result<(), Status> {
        let required = self.hooked.as_ref().map_or(&[][..], |h| &h.required);
        match vrs.iter().find(|vr| required.binary_search(vr).is_err()) {
            None => Ok(()),
            Some(&vr) => {
                let name = self.variable(vr).map_or("no variable", |v| v.name);
                let state = self.standard.state_name(State::IntermediateUpdate);
                let message = format!(
                    "illegal call sequence: value reference {vr} ({name}) is not one of the required intermediate variables given at instantiation, the only ones allowed in {state}"
                );
                Err(self.error(f, &message))
            }
        }
    }

    /// The next part of the step in flight.
    fn part(&mut self, parts: Parts) -> (Status, Option<Pause>) {
        let Parts {
            t,
            h,
            from,
            at,
            no_set_prior,
        } = parts;
        self.outputs_stale = true;
        let stepped = self.sim.model.step_part(from, h, at);
        let Some(hooked) = self.hooked.as_mut() else {
            unreachable!("a step in parts has a host")
        };
        match stepped {
            Ok(Some(t_int)) => {
                hooked.step = Some(Parts {
                    at: Some(t_int),
                    ..parts
                });
                self.sim.state = State::IntermediateUpdate;
                let host = Rc::clone(&hooked.host);
                (Status::Ok, Some(Pause { time: t_int, host }))
            }
            Ok(None) => {
                hooked.step = None;
                if self.logger.wants(Status::Ok, Category::All) {
                    self.trace_step(t, h, no_set_prior);
                }
                self.sim.time = t + h;
                self.sim.clock.advance(h);
                self.sim.last_step_status = Status::Ok;
                self.log_events(t + h);
                (Status::Ok, None)
            }
            Err(failure) => {
                hooked.step = None;
                let status = match at {
                    None => self.step_discarded(t, h, &failure.message),
                    Some(t_int) => {
                        self.stop_at(from, t_int);
                        let message = format!(
                            "{}: step from {} by {} failed after the intermediate update at {}: {}; the state there is kept (the last successful time)",
                            self.name(Func::DoStep),
                            fmt_real(t),
                            fmt_real(h),
                            fmt_real(t_int),
                            failure.message
                        );
                        self.logger
                            .log(Status::Discard, Category::StatusDiscard, &message);
                        Status::Discard
                    }
                };
                (status, None)
            }
        }
    }

    /// The step ends early at `t_int`, where the model stands: the FMU's time and clock move
    /// there (from `from`, the clock's time at the step's start).
    fn stop_at(&mut self, from: f64, t_int: f64) {
        self.sim.clock.advance(t_int - from);
        self.sim.time = t_int;
        self.sim.last_step_status = Status::Ok;
    }
}

impl<M: FmuModel> IntermediateUpdate for Instance<M> {
    fn take_intermediate(
        &mut self,
        host: Rc<dyn IntermediateHost>,
        required: &[u32],
    ) -> Result<(), String> {
        for &vr in required {
            match self.variable(vr) {
                Some(v) if v.intermediate_update() => {}
                Some(v) => {
                    return Err(format!(
                        "value reference {vr} ({}) has intermediateUpdate=\"false\": only continuous Real inputs and outputs may be used between communication points",
                        v.name
                    ))
                }
                None => return Err(format!("value reference {vr} names no variable")),
            }
        }
        let mut required = required.to_vec();
        required.sort_unstable();
        required.dedup();
        self.hooked = Some(Hooked {
            host,
            required,
            step: None,
        });
        Ok(())
    }

    fn step_in_parts(&mut self, t: f64, h: f64, no_set_prior: bool) -> (Status, Option<Pause>) {
        if self.hooked.is_none() || !M::INTERMEDIATE_UPDATE {
            return (self.do_step(t, h, no_set_prior), None);
        }
        if let Err(s) = self.enter_step(t, h) {
            return (s, None);
        }
        let from = self.sim.clock.now();
        if from + h == from {
            // h is below the resolution of t: there is nothing to integrate.
            if self.logger.wants(Status::Ok, Category::All) {
                self.trace_step(t, h, no_set_prior);
            }
            self.sim.last_step_status = Status::Ok;
            return (Status::Ok, None);
        }
        self.part(Parts {
            t,
            h,
            from,
            at: None,
            no_set_prior,
        })
    }

    fn resume_step(&mut self) -> (Status, Option<Pause>) {
        let Some(parts) = self.hooked.as_mut().and_then(|h| h.step.take()) else {
            return (self.error(Func::DoStep, "no step in parts to resume"), None);
        };
        let Some(t_int) = parts.at else {
            unreachable!("a paused step stopped somewhere")
        };
        if self.sim.state != State::IntermediateUpdate {
            // A call in the callback failed and moved the instance to Error (or Fatal); the
            // model stands at t_int.
            self.stop_at(parts.from, t_int);
            let message = format!(
                "stopped at the intermediate update at {}: a call there failed",
                fmt_real(t_int)
            );
            let name = self.name(Func::DoStep);
            self.logger.log(
                Status::Error,
                Category::StatusError,
                &format!("{name}: {message}"),
            );
            let status = match self.sim.state {
                State::Fatal => Status::Fatal,
                _ => Status::Error,
            };
            return (status, None);
        }
        self.sim.state = State::StepComplete;
        self.part(parts)
    }
}

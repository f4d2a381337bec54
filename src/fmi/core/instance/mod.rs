//! One FMU instance of any [`FmuModel`], for any standard, split by concern into files (each
//! implementing one sub-trait of [`Slave`]): `lifecycle` ([`Lifecycle`]: setup,
//! initialization, stepping, termination, reset), `values` ([`Values`]: get/set by value
//! reference), `states` ([`FmuStates`]: FMU state), `model_exchange` ([`ModelExchange`]: the
//! Model Exchange calls and the derivatives), `interpolation` ([`Interpolation`]: Co-Simulation
//! input and output derivatives), `intermediate` ([`IntermediateUpdate`]: a step in parts with
//! the host called back between them), `dependencies` ([`Dependencies`]) and `log` (the
//! rest of [`Slave`]: debug logging, poisoning, the status of the last step). An instance is of
//! one interface, chosen at instantiation; the other interface's functions are refused. It
//! follows the [`Standard`] it was made with: its names in every log line, its calling
//! sequence on entry of every call. No `unsafe` here: the C boundary turns pointers into
//! `Option<&[T]>` (`None` = a NULL array with `n > 0`) and C strings into `&CStr` before
//! calling in.
//!
//! Every error is one log line that names the function, and where there is one the variable and
//! the value, and moves the instance to the `Error` state (FMI 2.0.4, section 2.1.3: "the
//! simulation cannot be continued with this FMU instance"); a reset gives a fresh one. A call
//! that succeeds is traced with its arguments (category logAll) once it has succeeded: each call
//! is one line, with its outcome.

mod dependencies;
mod intermediate;
mod interpolation;
mod lifecycle;
mod log;
mod model_exchange;
mod states;
mod values;

pub use dependencies::Dependencies;
pub use intermediate::{IntermediateHost, IntermediateUpdate, Pause};
pub use interpolation::Interpolation;
pub use lifecycle::Lifecycle;
pub use log::StepStatus;
pub use model_exchange::ModelExchange;
pub use states::{FmuStates, SavedState, StateArg};
pub use values::Values;

use super::calling_sequence::{Func, Interface, Standard, State, Word};
use super::fmu_state::Snapshot;
use super::logging::{Category, Logger, Status};
use super::slots::{RealRead, Slot, Tables};
use crate::fmi::model::{Context, ContinuousFns, FmuModel, Variable};
use std::borrow::Cow;
use std::ffi::{CStr, CString};

/// What the C shims need from an instance, whatever its model and standard: object-safe, so
/// that one set of exported functions serves every model this library contains. The calls are
/// grouped by concern into the supertraits, each implemented in its own file.
pub trait Slave:
    Lifecycle + Values + FmuStates + ModelExchange + Dependencies + Interpolation + IntermediateUpdate
{
    fn logger(&self) -> &Logger;
    fn state(&self) -> State;
    /// The standard the instance follows.
    fn standard(&self) -> &'static Standard;
    /// The time reached (after a discarded step: its start).
    fn time(&self) -> f64;
    /// A panic escaped the model during `f`: log it and make the instance unusable.
    fn poison(&mut self, f: Func, panic_message: &str);
    /// Log an error for `f` and move to the error state (used by the shims for bad pointers).
    fn fail(&mut self, f: Func, message: &str) -> Status;
    fn set_debug_logging(&mut self, on: bool, categories: Option<&[Option<&CStr>]>) -> Status;
    /// A function this FMU does not implement (its capability flag says so): an error, after
    /// the calling-sequence check.
    fn unsupported(&mut self, f: Func, why: &str) -> Status;
    /// `f` is not allowed now: the calling sequence's error, with `note` after it.
    fn refuse_with(&mut self, f: Func, note: &str) -> Status;
    /// The status of the last step and the time reached, on entry of `f` (calling sequence
    /// checked).
    fn step_status(&mut self, f: Func) -> Result<StepStatus, Status>;
    /// A discard of `f` with its one log line (category logStatusDiscard).
    fn discard(&mut self, f: Func, message: &str) -> Status;
    /// Traces a call of `f` that succeeded, with its arguments (category logAll).
    fn trace_call(&self, f: Func, args: &str);
}

/// What an instance is made with.
pub struct Setup {
    pub interface: Interface,
    pub context: Context,
    pub logger: Logger,
    pub standard: &'static Standard,
    /// The model's GUID (FMI 3.0: instantiation token), which its serialized states carry.
    pub guid: Cow<'static, str>,
}

/// An FMU instance of model `M`.
pub struct Instance<M: FmuModel> {
    /// Time, stop time, state-machine state, last step's status and the model: exactly what
    /// an FMU state saves (`clone`) and restores (`clone_from`).
    sim: Snapshot<M>,
    /// Co-Simulation or Model Exchange.
    interface: Interface,
    /// The model's Model Exchange side, if it has one (also its directional derivatives).
    continuous: Option<&'static ContinuousFns<M>>,
    /// The table row of each continuous state, in state order.
    state_rows: Vec<u16>,
    context: Context,
    logger: Logger,
    outputs: M::Outputs,
    outputs_stale: bool,
    /// What each value reference names.
    slots: Vec<Slot<M>>,
    /// The Real variables' getters by value reference.
    reals: Vec<Option<RealRead<M>>>,
    /// The continuous state of each value reference ([`Tables::state_of`]).
    state_of: Vec<u16>,
    /// Storage behind the pointers GetString hands out.
    strings: Vec<CString>,
    /// The standard the host instantiated (names in log lines, the calling sequence).
    standard: &'static Standard,
    guid: Cow<'static, str>,
    /// The host's intermediate-update callback, if it gave one, and the step in parts.
    hooked: Option<intermediate::Hooked>,
}

/// Shortest text that reads back as the same f64.
pub fn fmt_real(x: f64) -> String {
    format!("{x:?}")
}

impl<M: FmuModel> Instance<M> {
    /// An instance of `setup.interface` (`Interface::ModelExchange` needs a model with a
    /// continuous side: see [`FmuModel::continuous`]).
    pub fn new(setup: Setup) -> Self {
        let Setup {
            interface,
            context,
            mut logger,
            standard,
            guid,
        } = setup;
        logger.follow(standard.debug_categories);
        let Tables {
            slots,
            reals,
            state_rows,
            state_of,
        } = Tables::<M>::default();
        let model = M::instantiate(&context);
        Instance {
            sim: Snapshot::start(model),
            interface,
            continuous: M::continuous(),
            state_rows,
            context,
            logger,
            outputs: M::Outputs::default(),
            outputs_stale: true,
            slots,
            reals,
            state_of,
            strings: Vec::new(),
            standard,
            guid,
            hooked: None,
        }
    }

    pub fn model(&self) -> &M {
        &self.sim.model
    }

    fn name(&self, f: Func) -> &'static str {
        self.standard.name(f)
    }

    fn error(&mut self, f: Func, message: &str) -> Status {
        self.logger.log(
            Status::Error,
            Category::StatusError,
            &format!("{}: {message}", self.name(f)),
        );
        if self.sim.state != State::Fatal {
            self.sim.state = State::Error;
        }
        Status::Error
    }

    /// Traces a call that succeeded, with its arguments (category logAll): a test of one flag
    /// inline, the formatting out of line.
    #[inline(always)]
    fn trace(&self, f: Func, args: impl FnOnce() -> String) {
        if self.logger.wants(Status::Ok, Category::All) {
            self.send_trace(f, args);
        }
    }

    #[cold]
    #[inline(never)]
    fn send_trace(&self, f: Func, args: impl FnOnce() -> String) {
        let name = self.name(f);
        self.logger
            .log(Status::Ok, Category::All, &format!("{name}({})", args()));
    }

    pub fn interface(&self) -> Interface {
        self.interface
    }

    /// Checks the calling sequence on entry of `f`. Inlined: `f` is a constant at every call
    /// site, so the interface test folds and the allowed states are one load from the table
    /// (this runs on every DoStep and GetReal); the error path stays out of line.
    #[inline(always)]
    fn enter(&mut self, f: Func) -> Result<(), Status> {
        let interface = f.interface();
        if (interface == Interface::Common || interface == self.interface)
            && self.standard.allows(f, self.sim.state)
        {
            Ok(())
        } else {
            Err(self.refuse(f, None))
        }
    }

    /// Logs why `f` may not be called now (see [`Self::enter`]), with `note` after the reason.
    #[cold]
    #[inline(never)]
    fn refuse(&mut self, f: Func, note: Option<&str>) -> Status {
        let mut message = if f.interface() != Interface::Common && f.interface() != self.interface {
            // What made the instance one interface, in the caller's standard.
            match self.interface {
                Interface::CoSimulation => format!("illegal call sequence: a Model Exchange function, and this instance is Co-Simulation ({})", self.standard.word(Word::CoSimulation)),
                Interface::ModelExchange => format!("illegal call sequence: a Co-Simulation function, and this instance is Model Exchange ({})", self.standard.word(Word::ModelExchange)),
                Interface::Common => unreachable!("an instance has one interface"),
            }
        } else {
            format!(
                "illegal call sequence: not allowed in state {} (allowed in: {})",
                self.standard.state_name(self.sim.state),
                self.standard
                    .state_names_of(self.standard.allowed[f as usize])
            )
        };
        if let Some(note) = note {
            message = format!("{message}; {note}");
        }
        self.error(f, &message)
    }

    /// The table's row of value reference `vr`, if it names one.
    fn variable(&self, vr: u32) -> Option<&'static Variable<M>> {
        match self.slots.get(vr as usize)? {
            Slot::Variable(v) => Some(&M::variables()[v.row as usize]),
            _ => None,
        }
    }

    /// Logs the model's events at time `t` in `logEvents` (formatted only if that is on); with
    /// that off they are drained all the same, through a closure that captures nothing.
    #[inline]
    fn log_events(&mut self, t: f64) {
        if self.logger.wants(Status::Ok, Category::Events) {
            let logger = &self.logger;
            self.sim
                .model
                .take_events(&mut |event| log_event(logger, t, event));
        } else {
            self.sim.model.take_events(&mut |_| {});
        }
    }

    /// The outputs, computed if a step or a set made them stale: once per communication point
    /// at most, and only when a calculated variable is read.
    #[inline(always)]
    fn refresh(&mut self) {
        if self.outputs_stale {
            self.calculate();
        }
    }

    #[inline(never)]
    fn calculate(&mut self) {
        self.outputs = self.sim.model.calculate();
        self.outputs_stale = false;
    }
}

#[cold]
#[inline(never)]
fn log_event(logger: &Logger, t: f64, event: &str) {
    let message = format!("t = {}: {event}", fmt_real(t));
    logger.log(Status::Ok, Category::Events, &message);
}

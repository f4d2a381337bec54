//! Setup, initialization, stepping, termination and reset.

use super::{fmt_real, Instance};
use crate::fmi::core::calling_sequence::{AfterDiscard, Func, Interface, State};
use crate::fmi::core::fmu_state::{Clock, Snapshot};
use crate::fmi::core::logging::{Category, Status};
use crate::fmi::model::{FmuModel, StepFailure};

/// The calls that move an instance through its state machine.
pub trait Lifecycle {
    /// The experiment (tolerance, start and stop time), before initialization.
    fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>)
        -> Status;
    fn enter_initialization_mode(&mut self) -> Status;
    /// The experiment and initialization mode in one call, traced as one (a standard whose
    /// EnterInitializationMode carries the experiment).
    fn enter_initialization_with(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status;
    fn exit_initialization_mode(&mut self) -> Status;
    fn terminate(&mut self) -> Status;
    fn reset(&mut self) -> Status;
    fn do_step(&mut self, t: f64, h: f64, no_set_fmu_state_prior: bool) -> Status;
}

impl<M: FmuModel> Instance<M> {
    /// Enters `f` (calling-sequence check and trace) for a call without arguments that cannot
    /// fail once entered.
    fn enter_plain(&mut self, f: Func) -> Result<(), Status> {
        self.enter(f)?;
        self.trace(f, String::new);
        Ok(())
    }

    /// The tolerance on a communication point: hosts accumulate time and drift by a few ulps;
    /// accept that, but not a skipped step.
    fn time_tolerance(&self, h: f64) -> f64 {
        (1e-9 * (1.0 + self.sim.time.abs()))
            .min(0.5 * h)
            .max(eight_ulp(self.sim.time))
    }

    /// Whether DoStep(t, h) may run, on the path every step takes: `h` finite and > 0, `t`
    /// within 8 ulp of the FMU's time (never more than [`Self::time_tolerance`]; a NaN or
    /// infinite `t` is not, as [`Self::check_step`] refuses it, whatever the time), the step's
    /// end not after the stop time. Compares and branches; what this refuses
    /// [`Self::check_step`] decides with the whole tolerance.
    #[inline(always)]
    fn step_fits(&self, t: f64, h: f64) -> bool {
        // `<= f64::MAX` rather than `is_finite()`: LLVM turns the latter, beside `h > 0.0`, into
        // integer tests of the float's class, twice as long.
        let time = self.sim.time;
        h > 0.0
            && h <= f64::MAX
            && (t - time).abs() <= eight_ulp(time)
            && self.sim.stop_time.is_none_or(|stop| t + h <= stop)
    }

    /// Why DoStep(t, h) may not run, as its error message.
    #[cold]
    #[inline(never)]
    fn check_step(&self, t: f64, h: f64) -> Result<(), String> {
        if !(h.is_finite() && h > 0.0) {
            return Err(format!(
                "communicationStepSize = {} must be finite and > 0",
                fmt_real(h)
            ));
        }
        let tolerance = self.time_tolerance(h);
        if !t.is_finite() || (t - self.sim.time).abs() > tolerance {
            return Err(format!(
                "currentCommunicationPoint = {} does not match the FMU's time {}",
                fmt_real(t),
                fmt_real(self.sim.time)
            ));
        }
        match self.sim.stop_time {
            Some(stop) if t + h > stop + tolerance => Err(format!(
                "a step from {} by {} ends after stopTime = {}",
                fmt_real(t),
                fmt_real(h),
                fmt_real(stop)
            )),
            _ => Ok(()),
        }
    }
}

/// The model's step, called as a function of its own (the compiler would inline it): a profile
/// then shows the FMI layer's instructions apart from the model's and the integrator's, which
/// the callgrind counts of benches/fmu_capi rely on. One indirect call a step.
#[inline(always)]
fn step_model<M: FmuModel>(model: &mut M, t: f64, h: f64) -> Result<(), StepFailure> {
    let step: fn(&mut M, f64, f64) -> Result<(), StepFailure> = M::do_step;
    std::hint::black_box(step)(model, t, h)
}

/// 8 ulp of `t`: the least tolerance on a communication point.
#[inline(always)]
fn eight_ulp(t: f64) -> f64 {
    8.0 * (f64::EPSILON * t.abs().max(f64::MIN_POSITIVE))
}

/// The experiment's arguments as a trace shows them.
fn experiment(tolerance: Option<f64>, start: f64, stop: Option<f64>) -> String {
    format!("tolerance={tolerance:?}, startTime={start:?}, stopTime={stop:?}")
}

impl<M: FmuModel> Instance<M> {
    /// Checks the experiment's arguments and takes them (`f` names the call in the errors).
    fn apply_experiment(
        &mut self,
        f: Func,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        if !start.is_finite() {
            return self.error(f, &format!("startTime = {} is not finite", fmt_real(start)));
        }
        if let Some(tol) = tolerance {
            if !(tol.is_finite() && tol > 0.0) {
                return self.error(
                    f,
                    &format!("tolerance = {} must be finite and > 0", fmt_real(tol)),
                );
            }
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return self.error(
                    f,
                    &format!(
                        "stopTime = {} must be finite and >= startTime = {}",
                        fmt_real(stop),
                        fmt_real(start)
                    ),
                );
            }
        }
        self.sim.time = start;
        self.sim.clock = Clock::at(start);
        self.sim.stop_time = stop;
        self.sim.model.setup_experiment(tolerance);
        Status::Ok
    }
}

impl<M: FmuModel> Lifecycle for Instance<M> {
    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        let f = Func::SetupExperiment;
        if let Err(s) = self.enter(f) {
            return s;
        }
        let status = self.apply_experiment(f, tolerance, start, stop);
        if status == Status::Ok {
            self.trace(f, || experiment(tolerance, start, stop));
        }
        status
    }

    fn enter_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.enter_plain(Func::EnterInitializationMode) {
            return s;
        }
        self.sim.state = State::InitializationMode;
        Status::Ok
    }

    fn enter_initialization_with(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        let f = Func::EnterInitializationMode;
        if let Err(s) = self.enter(f) {
            return s;
        }
        match self.apply_experiment(f, tolerance, start, stop) {
            Status::Ok => {
                self.trace(f, || experiment(tolerance, start, stop));
                self.sim.state = State::InitializationMode;
                Status::Ok
            }
            failed => failed,
        }
    }

    fn exit_initialization_mode(&mut self) -> Status {
        let f = Func::ExitInitializationMode;
        if let Err(s) = self.enter(f) {
            return s;
        }
        if let Err(e) = self.sim.model.exit_initialization() {
            let message = self.describe(&e);
            return self.error(f, &message);
        }
        self.trace(f, String::new);
        self.outputs_stale = true;
        // Model Exchange starts in Event Mode (FMI 2.0.4, section 3.2.3).
        self.sim.state = match self.interface {
            Interface::ModelExchange => State::EventMode,
            _ => State::StepComplete,
        };
        Status::Ok
    }

    fn terminate(&mut self) -> Status {
        if let Err(s) = self.enter_plain(Func::Terminate) {
            return s;
        }
        self.sim.state = State::Terminated;
        Status::Ok
    }

    fn reset(&mut self) -> Status {
        if let Err(s) = self.enter_plain(Func::Reset) {
            return s;
        }
        self.sim = Snapshot::start(M::instantiate(&self.context));
        self.logger.restore();
        self.outputs_stale = true;
        self.strings.clear();
        Status::Ok
    }

    fn do_step(&mut self, t: f64, h: f64, no_set_fmu_state_prior: bool) -> Status {
        if let Err(s) = self.enter_step(t, h) {
            return s;
        }
        // The arguments in registers to an out-of-line call: nothing is spilled for the trace
        // unless it is sent.
        let traced = |s: &Self| {
            if s.logger.wants(Status::Ok, Category::All) {
                s.trace_step(t, h, no_set_fmu_state_prior);
            }
        };
        let end = t + h;
        // From the FMU's own time, which `t` matches within the tolerance (see `Clock`).
        let from = self.sim.clock.now();
        if from + h == from {
            // h is below the resolution of t: there is nothing to integrate.
            traced(self);
            self.sim.last_step_status = Status::Ok;
            return Status::Ok;
        }
        self.outputs_stale = true;
        match step_model(&mut self.sim.model, from, h) {
            Ok(()) => {
                traced(self);
                self.sim.time = end;
                self.sim.clock.advance(h);
                self.sim.last_step_status = Status::Ok;
                self.log_events(end);
                Status::Ok
            }
            Err(failure) => self.step_discarded(t, h, &failure.message),
        }
    }
}

impl<M: FmuModel> Instance<M> {
    /// DoStep's entry: the calling sequence and the arguments ([`Self::step_fits`]).
    #[inline(always)]
    pub(super) fn enter_step(&mut self, t: f64, h: f64) -> Result<(), Status> {
        let f = Func::DoStep;
        self.enter(f)?;
        if !self.step_fits(t, h) {
            if let Err(message) = self.check_step(t, h) {
                return Err(self.error(f, &message));
            }
        }
        Ok(())
    }

    /// The trace of a DoStep that succeeded.
    #[cold]
    #[inline(never)]
    pub(super) fn trace_step(&self, t: f64, h: f64, no_set_fmu_state_prior: bool) {
        self.trace(Func::DoStep, || {
            format!(
                "currentCommunicationPoint={t:?}, communicationStepSize={h:?}, noSetFMUStatePriorToCurrentPoint={no_set_fmu_state_prior}"
            )
        });
    }

    /// A step the model could not take: its log line, and the state the standard says a
    /// discard leaves.
    #[cold]
    #[inline(never)]
    pub(super) fn step_discarded(&mut self, t: f64, h: f64, why: &str) -> Status {
        let message = format!(
            "{}: step from {} by {} failed: {why}; the state at {} is kept (the last successful time)",
            self.name(Func::DoStep),
            fmt_real(t),
            fmt_real(h),
            fmt_real(t)
        );
        self.logger
            .log(Status::Discard, Category::StatusDiscard, &message);
        // The model kept its last good state, at the start of this step (the contract of
        // FmuModel::do_step).
        match self.standard.after_discarded_step {
            AfterDiscard::StepFailed => {
                self.sim.time = t;
                self.sim.last_step_status = Status::Discard;
                self.sim.state = State::StepFailed;
            }
            AfterDiscard::Unchanged => {}
        }
        Status::Discard
    }
}

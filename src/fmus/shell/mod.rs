//! The one integration shell every FMU of this library is: an ODE system with its inputs and
//! parameters inside ([`OdeFmu`]), its state vector, the integrator, the tolerance policy,
//! bounds checks, discrete events (what the system [`Switches`] on), stepping over
//! communication points and the checks of a restored FMU state. An FMU supplies only its system
//! and its variable table; everything here is written once.
//!
//! - this file: what an FMU supplies ([`OdeFmu`], [`Switches`]), the [`Shell`] and its
//!   Co-Simulation side ([`FmuModel`]);
//! - `interpolation.rs`: Co-Simulation input and output derivatives (inputs moving along
//!   polynomials over a step, the outputs' time derivatives);
//! - `model_exchange.rs`: its Model Exchange side
//!   ([`ContinuousModel`](crate::fmi::model::ContinuousModel));
//! - `rows.rs`: the table rows that read and write a shell (the `input!`, `state!`,
//!   `derivative!`, `parameter!` and `param_field!` macros, and `relativeTolerance`).
//!
//! The whole [`Shell`] value is the FMU state: fmi2GetFMUstate clones it, fmi2SetFMUstate
//! clones it back, and serde writes it out.

use crate::fmi::model::{
    Context, ContinuousFns, DefaultExperiment, FmuModel, ModelError, SetResult, StepFailure, Unit,
    Variable,
};
use crate::integrator::{DenseCall, Integrate, IntegratorError, OdeSystem, Options};
use crate::physics::params::Range;
use nalgebra::SVector;
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::fmt::Debug;

mod interpolation;
mod model_exchange;
mod rows;

pub(crate) use rows::{
    derivative, input, param_field, parameter, state, system_getter, with_params,
};
pub use rows::{relative_tolerance, WithParams};

/// The longest integrator step over communication points [s]: 100 communication steps of the
/// default 10 ms. In seconds, not in communication steps, so that a host's shorter
/// communication step does not multiply the steps (straight running at 1 ms takes 46-84 steps,
/// as at 10 ms; a cap of 100 communication steps would take 623). A set of an input, state or
/// parameter drops the step in flight.
pub const STEP_CAP: f64 = 1.0;

/// The relative tolerance a `relativeTolerance` parameter accepts, and the range
/// fmi2SetupExperiment's tolerance is clamped to.
pub const TOLERANCE: Range = Range::new(1e-12, 1e-2);
/// `relativeTolerance`'s start value.
pub const DEFAULT_TOLERANCE: f64 = 1e-6;

/// What an FMU supplies: its ODE system (parameters and held inputs inside), how its state is
/// scaled and bounded, what it outputs and what it switches on.
pub trait OdeFmu<const N: usize>:
    OdeSystem<N> + Switches<N> + Clone + Debug + Default + Serialize + DeserializeOwned + 'static
{
    /// Everything computed from the system at a state (outputs, forces), recomputed lazily.
    type Outputs: Default;
    /// What steps it in Co-Simulation: a [`Solver`](crate::integrator::Solver), or a
    /// [`HeadSolver`](crate::integrator::HeadSolver) for states an option holds constant.
    type Integrator: Integrate<N>;

    const MODEL_IDENTIFIER: &'static str;
    const DESCRIPTION: &'static str;
    const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment {
        start_time: 0.0,
        stop_time: 20.0,
        tolerance: DEFAULT_TOLERANCE,
        step_size: 0.01,
    };
    /// Absolute-tolerance scales: `atol = rtol * scale`.
    const ATOL_SCALE: [f64; N];
    /// The variable table, in the order of `<ModelVariables>`.
    fn variables() -> &'static [Variable<Shell<Self, N>>];
    fn units() -> &'static [Unit] {
        &super::units::SI
    }

    /// Checks parameters and inputs (at the end of initialization and on a restored state).
    fn validate(&self) -> Result<(), String>;
    /// The integrator's work bound for one fmi2DoStep (step attempts).
    fn max_steps(&self) -> u64;
    /// What besides the step size and the tolerance sets the cost of a step attempt, as advice
    /// for the message of a step that ran out of its work bound. Default: nothing.
    fn cost_advice(&self) -> Option<String> {
        None
    }
    /// The `k`-th continuous input (of the table's `input` rows, in table order: `du[k]` of
    /// [`OdeFmu::outputs_tangent`]), for the integrator to move it along its polynomial.
    fn input_mut(&mut self, k: usize) -> &mut f64;
    /// The integrator's relative tolerance, at the end of initialization: for a system that
    /// computes part of its right-hand side to a tolerance (a quadrature). Default: nothing.
    fn set_tolerance(&mut self, _rtol: f64) {}
    fn outputs(&self, y: &SVector<f64, N>) -> Self::Outputs;
    /// The outputs at `y` and their directional derivative along the states' seed `dy` and the
    /// continuous inputs' seed `du` (`du[k]` seeds the k-th `input` row of the FMU's variable
    /// table, in table order; `du.len()` is that count): exact (forward-mode differentiation of
    /// the model's own code), no allocation. The tangent is an `Outputs` whose every field is
    /// the derivative of that field, so the table's (linear, field-reading) getters read it.
    /// The first is [`OdeFmu::outputs`] to the bit.
    fn outputs_tangent(
        &self,
        y: &SVector<f64, N>,
        dy: &SVector<f64, N>,
        du: &[f64],
    ) -> (Self::Outputs, Self::Outputs);
    /// The state derivatives `dy/dt` held in an `Outputs` (so the tangent's are d(dy/dt)).
    fn state_derivatives(o: &Self::Outputs) -> SVector<f64, N>;
}

/// The largest number of event indicators a system may have (they live on the stack).
const MAX_INDICATORS: usize = 8;

/// What a system switches on: event indicators, functions of the state (and the held inputs)
/// that change sign exactly where the right-hand side or a discrete output switches (FMI 2.0.4,
/// section 3.1), for a Model Exchange importer; and the discrete conditions the shell logs in
/// `logEvents` when a step changes them. Default: nothing.
pub trait Switches<const N: usize> {
    /// What each indicator is (the documentation lists them).
    const INDICATORS: &'static [&'static str] = &[];
    /// The indicators at `y`, `z.len() == INDICATORS.len()`; each finite.
    fn indicators(&self, _y: &SVector<f64, N>, _z: &mut [f64]) {}
    /// `(when set, when cleared)` messages of each condition bit.
    const CONDITIONS: &'static [(&'static str, &'static str)] = &[];
    /// The conditions at `y`, one bit each (bit `i` named by `CONDITIONS[i]`).
    fn conditions(&self, _y: &SVector<f64, N>) -> u32 {
        0
    }
}

/// The integrator's tolerance: `relativeTolerance` when set explicitly, else the experiment's
/// (clamped to [`TOLERANCE`]), else the default.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Tolerance {
    pub relative: f64,
    pub set_explicitly: bool,
    pub experiment: Option<f64>,
}

impl Tolerance {
    pub fn effective(&self) -> f64 {
        match (self.set_explicitly, self.experiment) {
            (false, Some(tol)) => tol.clamp(TOLERANCE.min, TOLERANCE.max),
            _ => self.relative,
        }
    }
}

/// One FMU: system, state, integrator and the bookkeeping around them.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Shell<S: OdeFmu<N>, const N: usize> {
    pub system: S,
    pub state: SVector<f64, N>,
    integrator: S::Integrator,
    pub tolerance: Tolerance,
    /// [`Switches::conditions`] at the last communication point or event update.
    conditions: u32,
    /// Whether the discrete outputs read `conditions` rather than the current state: from a
    /// Model Exchange importer's first event update on. Its integrator moves the state between
    /// events, and a discrete variable changes in Event Mode only (FMI 3.0.1's `variability`
    /// attribute; FMI 2.0.4: "constant between external and internal events"), so they are
    /// taken on entering Event Mode and at each event update, and held in between.
    held: bool,
    /// The condition bits that changed since the events were last taken.
    changed: u32,
    /// The inputs' time derivatives (all zero: held over a step).
    input_rates: interpolation::InputRates,
    /// The step in parts in flight ([`FmuModel::step_part`]): begun again by every first part,
    /// so not part of the FMU state (never saved inside a step).
    #[serde(skip)]
    part: Option<DenseCall>,
}

/// Names the system type of an FMU type (for the table rows' macros).
pub trait HasSystem {
    type System;
}

impl<S: OdeFmu<N>, const N: usize> HasSystem for Shell<S, N> {
    type System = S;
}

impl<S: OdeFmu<N>, const N: usize> Shell<S, N> {
    /// The states' absolute-tolerance scales (also their declared `nominal`).
    pub const ATOL_SCALE: [f64; N] = S::ATOL_SCALE;

    /// The integrator's options at relative tolerance `rtol` for a work bound of `max_steps`.
    pub fn options(rtol: f64, max_steps: u64) -> Options<N> {
        Options::new(rtol, SVector::from(S::ATOL_SCALE) * rtol)
            .with_max_steps(max_steps)
            .with_max_step(STEP_CAP)
    }

    /// The system changed: the Jacobian is stale and the work bound may have changed.
    fn system_changed(&mut self) {
        self.integrator.system_changed();
        self.integrator.system_is(self.system.constant_states());
        // Keeps max_steps a function of the system at all times (check_restored relies on it).
        let options = self
            .integrator
            .options()
            .with_max_steps(self.system.max_steps());
        self.integrator.set_options(options);
    }

    /// Sets a parameter of the system after checking `x` against `range`.
    pub fn set_param(
        &mut self,
        range: Range,
        x: f64,
        apply: fn(&mut S, f64),
    ) -> Result<(), ModelError> {
        range.check(x)?;
        apply(&mut self.system, x);
        self.system_changed();
        Ok(())
    }

    /// Sets a Boolean or integer parameter already known to be valid.
    pub fn set_with(&mut self, apply: impl FnOnce(&mut S)) -> Result<(), ModelError> {
        apply(&mut self.system);
        self.system_changed();
        Ok(())
    }

    /// Sets an input after checking `x` against `range`. Hosts set every input before every
    /// step; only a new value drops the step in flight (the Jacobian stays: `inputs_changed`).
    pub fn set_input(
        &mut self,
        name: &str,
        range: Range,
        x: f64,
        get: fn(&S) -> f64,
        apply: fn(&mut S, f64),
    ) -> Result<(), ModelError> {
        range.check(x)?;
        self.hold_input(name);
        if get(&self.system) != x {
            apply(&mut self.system, x);
            self.integrator.inputs_changed();
        }
        Ok(())
    }

    /// Sets state `i` (an initial condition) after checking it against `range`.
    pub fn set_state(&mut self, range: Range, i: usize, x: f64) -> Result<(), ModelError> {
        range.check(x)?;
        self.state[i] = x;
        self.integrator.reset();
        Ok(())
    }

    pub fn set_relative_tolerance(&mut self, x: f64) -> Result<(), ModelError> {
        TOLERANCE.check(x)?;
        self.tolerance.relative = x;
        self.tolerance.set_explicitly = true;
        Ok(())
    }

    /// Why a step failed, and what to change.
    fn failure_message(&self, e: &IntegratorError) -> String {
        match e {
            IntegratorError::TooManySteps { .. } => {
                let advice = match self.system.cost_advice() {
                    Some(a) => {
                        format!("shorter communication steps, a looser relativeTolerance or {a}")
                    }
                    None => "shorter communication steps or a looser relativeTolerance".into(),
                };
                format!("{e} (the work bound of one fmi2DoStep): take {advice}")
            }
            _ => e.to_string(),
        }
    }

    /// A discrete output of the condition bits `mask` (any set): where they are held (see
    /// `held`) the held bits, else `current`, the output's own value at the current state.
    pub fn discrete(&self, mask: u32, current: bool) -> bool {
        if self.held {
            self.conditions & mask != 0
        } else {
            current
        }
    }

    /// The conditions just after an event at the current state, held until the next one. An
    /// indicator exactly at 0 is still in its `z <= 0` domain (FMI 2.0.4, section 3.1), though
    /// an importer may have stopped there to cross it (its solver, restarted on the zero, does
    /// not report the root again): the domain it enters is then read a short way along the flow.
    fn conditions_after_event(&self, t: f64) -> u32 {
        const { assert!(S::INDICATORS.len() <= MAX_INDICATORS) };
        let mut z = [0.0; MAX_INDICATORS];
        let z = &mut z[..S::INDICATORS.len()];
        self.system.indicators(&self.state, z);
        if !z.contains(&0.0) {
            return self.system.conditions(&self.state);
        }
        let mut dy = SVector::zeros();
        self.system.rhs(t, &self.state, &mut dy);
        // The fastest state moves by 1e-9 of its nominal: far below any tolerance, far above
        // the indicators' round-off.
        let rate = (0..N).fold(0.0, |m: f64, i| m.max(dy[i].abs() / S::ATOL_SCALE[i]));
        if !(rate > 0.0 && rate.is_finite()) {
            return self.system.conditions(&self.state);
        }
        self.system.conditions(&(self.state + dy * (1e-9 / rate)))
    }

    /// Model Exchange's Event Mode (entered, or an event update): the conditions after the
    /// event, held from here on.
    pub(super) fn update_held_conditions(&mut self, t: f64) {
        let now = self.conditions_after_event(t);
        if now != self.conditions {
            self.log_condition_changes(now);
        }
        self.held = true;
    }

    fn log_condition_changes(&mut self, now: u32) {
        self.changed |= self.conditions ^ now;
        self.conditions = now;
    }
}

impl<S: OdeFmu<N>, const N: usize> FmuModel for Shell<S, N> {
    type Outputs = S::Outputs;

    const MODEL_IDENTIFIER: &'static str = S::MODEL_IDENTIFIER;
    const DESCRIPTION: &'static str = S::DESCRIPTION;
    const DEFAULT_EXPERIMENT: DefaultExperiment = S::DEFAULT_EXPERIMENT;

    fn variables() -> &'static [Variable<Self>] {
        S::variables()
    }

    fn state_values(&self) -> &[f64] {
        self.state.as_slice()
    }

    fn units() -> &'static [Unit] {
        S::units()
    }

    fn instantiate(_ctx: &Context) -> Self {
        let system = S::default();
        let options = Self::options(DEFAULT_TOLERANCE, system.max_steps());
        let mut integrator = S::Integrator::new(options);
        integrator.system_is(system.constant_states());
        Shell {
            system,
            state: SVector::zeros(),
            integrator,
            tolerance: Tolerance {
                relative: DEFAULT_TOLERANCE,
                set_explicitly: false,
                experiment: None,
            },
            conditions: 0,
            held: false,
            changed: 0,
            input_rates: Default::default(),
            part: None,
        }
    }

    fn setup_experiment(&mut self, tolerance: Option<f64>) {
        self.tolerance.experiment = tolerance;
    }

    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        self.system.validate()?;
        let rtol = self.tolerance.effective();
        self.system.set_tolerance(rtol);
        let options = Self::options(rtol, self.system.max_steps());
        self.integrator.system_is(self.system.constant_states());
        self.integrator.set_options(options);
        self.integrator.reset();
        self.conditions = self.system.conditions(&self.state);
        Ok(())
    }

    fn calculate(&self) -> S::Outputs {
        self.system.outputs(&self.state)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        let mut y = self.state;
        // Steps run over communication points and y(t + h) is interpolated: with unchanged
        // inputs the cost is what the accuracy needs, not one step per point.
        let held = self.input_rates.held();
        let stepped = if held {
            self.integrator
                .advance_dense(&self.system, t, &mut y, t + h)
        } else {
            let moving = interpolation::Moving::new(&self.system, &self.input_rates, t);
            self.integrator.advance_dense(&moving, t, &mut y, t + h)
        };
        stepped.map_err(|e| StepFailure {
            message: self.failure_message(&e),
        })?;
        self.state = y;
        if !held {
            self.expand_inputs(t, h);
        }
        let now = self.system.conditions(&y);
        if now != self.conditions {
            self.log_condition_changes(now);
        }
        Ok(())
    }

    const INTERMEDIATE_UPDATE: bool = true;

    fn step_part(&mut self, t: f64, h: f64, at: Option<f64>) -> Result<Option<f64>, StepFailure> {
        if !self.input_rates.held() {
            // Inputs on polynomials (FMI 2.0's input derivatives, which have no intermediate
            // update): the whole step in one part.
            return self.do_step(t, h).map(|()| None);
        }
        if at.is_none() {
            self.part = None;
        }
        let mut y = self.state;
        let from = at.unwrap_or(t);
        let reached = self
            .integrator
            .advance_dense_part(&self.system, from, &mut y, t + h, &mut self.part)
            .map_err(|e| StepFailure {
                message: self.failure_message(&e),
            })?;
        self.state = y;
        if reached.is_none() {
            let now = self.system.conditions(&y);
            if now != self.conditions {
                self.log_condition_changes(now);
            }
        }
        Ok(reached)
    }

    fn take_events(&mut self, event: &mut dyn FnMut(&str)) {
        // Taken after every step and event update: a bit changes at most once in between.
        for (bit, (set, cleared)) in S::CONDITIONS.iter().enumerate() {
            if self.changed & (1 << bit) != 0 {
                event(if self.conditions & (1 << bit) != 0 {
                    set
                } else {
                    cleared
                });
            }
        }
        self.changed = 0;
    }

    const INPUT_DERIVATIVE_ORDER: u32 = interpolation::INPUT_ORDER;
    const OUTPUT_DERIVATIVE_ORDER: u32 = 1;

    fn set_input_derivative(&mut self, vr: u32, order: u32, value: f64) -> SetResult {
        self.set_input_rate(vr, order, value)
    }

    fn output_derivatives(&self, vrs: &[u32], out: &mut [f64]) {
        self.output_rates(vrs, out);
    }

    fn continuous() -> Option<&'static ContinuousFns<Self>> {
        Some(&<Self as crate::fmi::model::ContinuousModel>::FNS)
    }

    fn check_restored(&self) -> Result<(), ModelError> {
        // The setters keep every parameter and input in range; the integrator never accepts a
        // non-finite state.
        self.system.validate()?;
        if !self.state.iter().all(|x| x.is_finite()) {
            return Err("a state is not finite".into());
        }
        if !self.input_rates.all_finite() {
            return Err("an input derivative is not finite".into());
        }
        let t = &self.tolerance;
        if !TOLERANCE.contains(t.relative)
            || t.experiment.is_some_and(|t| !(t.is_finite() && t > 0.0))
        {
            return Err("a tolerance is out of range".into());
        }
        let constant = self.system.constant_states();
        Ok(self
            .integrator
            .check_restored(self.system.max_steps(), constant)?)
    }
}

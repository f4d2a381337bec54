//! The contract between a model and the generic FMI layer (FMI 2.0 and FMI 3.0, Co-Simulation
//! and Model Exchange).
//!
//! A model is its physics plus one table of variables ([`Variable`]). Everything the FMU says
//! about a variable (name, value reference, type, causality, variability, initial, start, unit,
//! description, min/max, dependencies) comes from that table: `modelDescription.xml`, the
//! documentation and the get/set dispatch are all generated from it, so they cannot drift.
//! Start values are not written twice either: they are read from [`FmuModel::instantiate`]
//! through the variable's getter.
//!
//! The model knows nothing of C, pointers, the calling sequence or logging; the instance layer
//! ([`super::core::instance`]) enforces all of that.

use serde::{de::DeserializeOwned, Serialize};
use std::borrow::Cow;
use std::fmt;
use std::path::PathBuf;

/// `causality` of a variable (FMI 2.0, section 2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    Local,
}

/// `variability` of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// `initial` of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl Causality {
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

impl Variability {
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

impl Initial {
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// Why a model refuses a value, a parameter set or a restored state. The instance turns it into
/// the one log line of the failing call, adding the function (and, for a setter, the variable
/// and the value).
///
/// Model code builds one from text (`Err("must be finite".into())`, `format!(..).into()`, or `?`
/// on a `Result<_, String>`), or with [`ModelError::variable`] when a check of the whole set
/// (fmi2ExitInitializationMode, a restored state) knows which variable is at fault.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModelError {
    /// The variable at fault, by its name in the table, if the model says.
    pub variable: Option<&'static str>,
    /// What is wrong, or what would be accepted ("must be in (0, 1e6]").
    pub reason: Cow<'static, str>,
}

impl ModelError {
    pub fn new(reason: impl Into<Cow<'static, str>>) -> Self {
        ModelError {
            variable: None,
            reason: reason.into(),
        }
    }

    /// An error about one variable of the table.
    pub fn variable(name: &'static str, reason: impl Into<Cow<'static, str>>) -> Self {
        ModelError {
            variable: Some(name),
            reason: reason.into(),
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.variable {
            Some(name) => write!(f, "{name}: {}", self.reason),
            None => f.write_str(&self.reason),
        }
    }
}

impl std::error::Error for ModelError {}

impl From<String> for ModelError {
    fn from(reason: String) -> Self {
        ModelError::new(reason)
    }
}

impl From<&'static str> for ModelError {
    fn from(reason: &'static str) -> Self {
        ModelError::new(reason)
    }
}

/// A model-level rejection of a value (the instance layer names function, variable and value).
pub type SetResult = Result<(), ModelError>;

/// How the instance layer reads and writes a variable; the type of the variable follows.
///
/// Getters see the model and its lazily computed [`FmuModel::Outputs`]; setters see only the
/// model (a setter marks the outputs stale). `set: None` means the variable is never settable.
pub enum Access<M: FmuModel> {
    Real {
        get: fn(&M, &M::Outputs) -> f64,
        set: Option<fn(&mut M, f64) -> SetResult>,
    },
    Integer {
        get: fn(&M, &M::Outputs) -> i32,
        set: Option<fn(&mut M, i32) -> SetResult>,
    },
    Boolean {
        get: fn(&M, &M::Outputs) -> bool,
        set: Option<fn(&mut M, bool) -> SetResult>,
    },
    String {
        get: fn(&M, &M::Outputs) -> String,
        set: Option<fn(&mut M, &str) -> SetResult>,
    },
}

impl<M: FmuModel> Clone for Access<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M: FmuModel> Copy for Access<M> {}

/// The FMI base type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

impl VarType {
    pub fn as_str(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        }
    }
}

impl<M: FmuModel> Access<M> {
    pub fn var_type(&self) -> VarType {
        match self {
            Access::Real { .. } => VarType::Real,
            Access::Integer { .. } => VarType::Integer,
            Access::Boolean { .. } => VarType::Boolean,
            Access::String { .. } => VarType::String,
        }
    }

    pub fn has_setter(&self) -> bool {
        match self {
            Access::Real { set, .. } => set.is_some(),
            Access::Integer { set, .. } => set.is_some(),
            Access::Boolean { set, .. } => set.is_some(),
            Access::String { set, .. } => set.is_some(),
        }
    }
}

/// One row of a model's variable table: the single source of truth for that variable.
pub struct Variable<M: FmuModel> {
    /// Name as in modelDescription.xml (flat naming convention).
    pub name: &'static str,
    /// Value reference; unique over the whole table (not only per type).
    pub vr: u32,
    pub description: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    /// `None` where the standard wants the attribute absent (inputs) or its default (parameters).
    pub initial: Option<Initial>,
    pub unit: Option<&'static str>,
    pub display_unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// `nominal` of a Real (> 0): the magnitude a host scales by (e.g. tolerances on a state).
    pub nominal: Option<f64>,
    /// For outputs: every Known the value depends on, by name. At communication points only the
    /// inputs among them count (`<Outputs>`); in Initialization Mode all of them do
    /// (`<InitialUnknowns>`: inputs, parameters and variables with `initial="exact"`).
    pub depends_on: &'static [&'static str],
    pub access: Access<M>,
    /// `Some(i)`: the variable is continuous state `i` (Model Exchange: fmi2GetContinuousStates
    /// order; its row index is what `derivative=` points to).
    pub state: Option<usize>,
    /// `Some(i)`: the variable is the derivative of continuous state `i` (a `local`, written
    /// with `derivative=` and listed in `<Derivatives>`).
    pub derivative_of: Option<usize>,
}

impl<M: FmuModel> Variable<M> {
    pub fn var_type(&self) -> VarType {
        self.access.var_type()
    }

    /// The effective `initial` (FMI 2.0 table in section 2.2.7) for the rules of fmi2SetXXX.
    pub fn effective_initial(&self) -> Option<Initial> {
        match (self.initial, self.causality) {
            (Some(i), _) => Some(i),
            (None, Causality::Parameter) => Some(Initial::Exact),
            (None, Causality::Output) | (None, Causality::Local) => match self.variability {
                Variability::Constant => Some(Initial::Exact),
                _ => Some(Initial::Calculated),
            },
            (None, Causality::Input) => None,
        }
    }

    /// `intermediateUpdate` (FMI 3.0.2, section 2.4.7.4): a continuous-time Real input or
    /// output may be read or set in Intermediate Update Mode (for a model that stops there,
    /// [`FmuModel::INTERMEDIATE_UPDATE`]).
    pub fn intermediate_update(&self) -> bool {
        M::INTERMEDIATE_UPDATE
            && self.var_type() == VarType::Real
            && self.variability == Variability::Continuous
            && matches!(self.causality, Causality::Input | Causality::Output)
    }

    /// Whether the XML carries a start value for this variable.
    pub fn has_start(&self) -> bool {
        self.causality == Causality::Input
            || matches!(
                self.effective_initial(),
                Some(Initial::Exact) | Some(Initial::Approx)
            )
    }
}

/// A `<DisplayUnit>` of a unit: `display = factor * value + offset`.
#[derive(Clone, Copy, Debug)]
pub struct DisplayUnit {
    pub name: &'static str,
    pub factor: f64,
    pub offset: f64,
}

/// A `<Unit>` with its SI base-unit exponents (kg, m, s, A, K, mol, cd, rad) and display units.
#[derive(Clone, Copy, Debug)]
pub struct Unit {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
    pub display: &'static [DisplayUnit],
}

/// `<DefaultExperiment>`.
#[derive(Clone, Copy, Debug)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub tolerance: f64,
    pub step_size: f64,
}

/// What the instance passes to a model when it is created.
#[derive(Clone, Debug, Default)]
pub struct Context {
    /// The unpacked FMU's `resources` folder, if the host gave a usable location (it may not
    /// exist: this crate's FMUs ship no resources).
    pub resources: Option<PathBuf>,
}

/// Why a step failed. The model's state is unchanged (still the last good one).
#[derive(Clone, Debug, PartialEq)]
pub struct StepFailure {
    pub message: String,
}

impl From<String> for StepFailure {
    fn from(message: String) -> Self {
        StepFailure { message }
    }
}

/// A model behind the generic FMI layer.
///
/// The layer owns the calling sequence, time, logging and value-reference dispatch; a model
/// owns its variables' values and advances itself over one communication step.
///
/// FMU state (fmi2GetFMUstate and friends, [`super::core::fmu_state`]): the model value itself is the
/// saved state, so it must be `Clone` (get/set) and serde (serialize): it has to hold
/// everything that determines its future (parameters, inputs, states, integrator memory) and
/// nothing that cannot be cloned or written out (no pointers, handles, caches that are not
/// rebuilt deterministically).
pub trait FmuModel: Sized + Clone + Serialize + DeserializeOwned + 'static {
    /// Values computed from the model's current values (outputs, forces, ...), recomputed
    /// lazily: after a step or a set, only when a getter needs them.
    type Outputs: Default;

    /// `modelIdentifier` and `modelName` (the shared library's file stem inside the FMU).
    const MODEL_IDENTIFIER: &'static str;
    /// One-line `description` attribute of `<fmiModelDescription>`.
    const DESCRIPTION: &'static str;
    const DEFAULT_EXPERIMENT: DefaultExperiment;

    /// The variable table, in the order of `<ModelVariables>`.
    fn variables() -> &'static [Variable<Self>];
    /// Every unit the table uses.
    fn units() -> &'static [Unit];

    /// A new model holding the start values (also what `fmi2Reset` returns to).
    fn instantiate(ctx: &Context) -> Self;
    /// `fmi2SetupExperiment`'s tolerance (if defined); the model decides how to honour it.
    fn setup_experiment(&mut self, tolerance: Option<f64>);
    /// `fmi2ExitInitializationMode`: validate the parameters and prepare to step.
    fn exit_initialization(&mut self) -> Result<(), ModelError>;
    /// Computes every calculated value from the current values.
    fn calculate(&self) -> Self::Outputs;
    /// Advances from `t` over `h > 0`. On `Err` the model must be unchanged (last good state).
    /// Must bound its own work so that it returns within about a second whatever `h` is.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure>;
    /// One part of the step from `t` over `h`, for an importer that is called back between
    /// communication points (FMI 3.0 Intermediate Update Mode): from `t` (`at = None`, the first
    /// part) or from the last part's end (`at = Some(t_int)`) to the next end of an internal step
    /// strictly inside the step (`Ok(Some(t_int))`: the model stands at `t_int`, its values are
    /// those there, and an input set now holds from `t_int` on), or to `t + h` (`Ok(None)`).
    /// With nothing set between parts the result at `t + h` is [`FmuModel::do_step`]'s to the
    /// bit. On `Err` the model stands where the part began. Default: the whole step in one part.
    fn step_part(&mut self, t: f64, h: f64, at: Option<f64>) -> Result<Option<f64>, StepFailure> {
        debug_assert!(at.is_none(), "a one-part step has no later part");
        self.do_step(t, h).map(|()| None)
    }
    /// Hands `event` each message for the `logEvents` category produced since the last call (a
    /// discrete condition set or cleared) and forgets them; called after each step and event
    /// update, with logging on or off (so it allocates nothing).
    fn take_events(&mut self, event: &mut dyn FnMut(&str)) {
        let _ = event;
    }
    /// Checks a model just read from a serialized FMU state (the blob's checksum already
    /// passed) for what the setters and `do_step` otherwise guarantee: parameters in range,
    /// finite values, a bounded integrator work limit. `Err` names what is wrong; the restore is
    /// then refused and nothing changes.
    fn check_restored(&self) -> Result<(), ModelError> {
        Ok(())
    }
    /// Whether [`FmuModel::step_part`] stops at internal steps (`providesIntermediateUpdate`).
    const INTERMEDIATE_UPDATE: bool = false;
    /// The highest order of time derivative its continuous inputs follow over a Co-Simulation
    /// step (FMI 2.0.4, section 4.2.1, fmi2SetRealInputDerivatives): 0 holds them constant
    /// (`canInterpolateInputs="false"`).
    const INPUT_DERIVATIVE_ORDER: u32 = 0;
    /// `maxOutputDerivativeOrder`: 0, or 1 for a model whose [`FmuModel::output_derivatives`]
    /// gives the first time derivative of every Real output.
    const OUTPUT_DERIVATIVE_ORDER: u32 = 0;
    /// Sets the `order`-th time derivative (`1..=INPUT_DERIVATIVE_ORDER`) of continuous input
    /// `vr` from the current communication point on (the instance checked `vr`, `order` and a
    /// finite `value`). A set of the input's value holds it again.
    fn set_input_derivative(&mut self, vr: u32, order: u32, value: f64) -> SetResult {
        let _ = (vr, order, value);
        Err("inputs are held constant over a step".into())
    }
    /// The first time derivative of each Real output of `vrs` (checked by the instance) at the
    /// current time, into `out` (`out.len() == vrs.len()`): exact, with the inputs' derivatives.
    /// Called only when [`FmuModel::OUTPUT_DERIVATIVE_ORDER`] is 1.
    fn output_derivatives(&self, vrs: &[u32], out: &mut [f64]) {
        let _ = (vrs, out);
    }
    /// The model's Model Exchange side, if it has one: `Some(&Self::FNS)` for a
    /// [`ContinuousModel`]. (Rust has no specialization, so the layer, generic over `FmuModel`,
    /// asks for it.) `None`: Co-Simulation only, no directional derivatives.
    fn continuous() -> Option<&'static ContinuousFns<Self>> {
        None
    }

    /// The continuous states as the model stores them, in state order: what the getter of
    /// each state's row returns (tested on every table: src/fmus/tests.rs), so that a get
    /// reads them without a call. Default: none (every get calls the getter).
    fn state_values(&self) -> &[f64] {
        &[]
    }
}

/// What a model with continuous states offers an importer that integrates it (Model Exchange,
/// FMI 2.0.4 chapter 3; FMI 3.0 has the same needs), and the directional derivatives of both
/// interfaces. Version-free: plain slices and the model's own errors; the instance checks the
/// calling sequence, every length and every value reference before calling in.
pub trait ContinuousModel: FmuModel {
    /// Continuous states, in the order of the table's rows with `state: Some(i)`.
    const N_STATES: usize;
    /// Event indicators: a state event is where one changes sign.
    const N_EVENT_INDICATORS: usize;
    /// What each event indicator is (for the documentation), `N_EVENT_INDICATORS` of them.
    const EVENT_INDICATORS: &'static [&'static str];
    /// This trait's functions as values, for [`FmuModel::continuous`].
    const FNS: ContinuousFns<Self> = ContinuousFns::of();

    /// The states, `x.len() == N_STATES`.
    fn states(&self, x: &mut [f64]);
    /// Sets every state (each finite and within its row's min and max: the instance checked).
    /// `Err` names a value the model cannot take; nothing changes then.
    fn set_states(&mut self, x: &[f64]) -> Result<(), ModelError>;
    /// The states' nominal values (what the declared `nominal` attributes say).
    fn nominals(&self, nominals: &mut [f64]);
    /// `dx/dt` at time `t` and the current states and inputs, `dx.len() == N_STATES`.
    fn derivatives(&self, t: f64, dx: &mut [f64]);
    /// The event indicators, `z.len() == N_EVENT_INDICATORS`; each finite.
    fn event_indicators(&self, t: f64, z: &mut [f64]);
    /// Event Mode entered from Continuous-Time Mode at time `t`: the relations the importer's
    /// integrator held frozen are evaluated again (FMI 2.0.4, section 3.2.2,
    /// fmi2EnterEventMode). Default: nothing is frozen.
    fn enter_event_mode(&mut self, t: f64) {
        let _ = t;
    }
    /// One round of event iteration at time `t` (a state event, a step event, or new inputs in
    /// Event Mode): update the discrete state and say what changed.
    fn event_update(&mut self, t: f64) -> EventUpdate;
    /// The directional derivative of the `unknowns` along `seed` on the `knowns` (value
    /// references the instance has checked: knowns are states or continuous inputs, unknowns
    /// Real outputs, states or derivatives; `seed.len() == knowns.len()`, `out.len() ==
    /// unknowns.len()`), at the current states and inputs.
    fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
    );
}

/// What one round of event iteration found (FMI 2.0's fmi2EventInfo, FMI 3.0's
/// fmi3UpdateDiscreteStates outputs). Default: nothing more to do.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventUpdate {
    /// Another round is needed before continuous time may resume.
    pub discrete_states_need_update: bool,
    pub terminate_simulation: bool,
    pub nominals_changed: bool,
    pub states_changed: bool,
    /// The next time event, if any.
    pub next_event_time: Option<f64>,
}

/// [`ContinuousModel::directional_derivative`] as a value.
pub type DirectionalFn<M> = fn(&M, &[u32], &[u32], &[f64], &mut [f64]);

/// [`ContinuousModel`]'s constants and functions for model `M`, as values (see
/// [`FmuModel::continuous`]).
pub struct ContinuousFns<M> {
    pub n_states: usize,
    pub n_event_indicators: usize,
    pub event_indicators_doc: &'static [&'static str],
    pub states: fn(&M, &mut [f64]),
    pub set_states: fn(&mut M, &[f64]) -> Result<(), ModelError>,
    pub nominals: fn(&M, &mut [f64]),
    pub derivatives: fn(&M, f64, &mut [f64]),
    pub event_indicators: fn(&M, f64, &mut [f64]),
    pub enter_event_mode: fn(&mut M, f64),
    pub event_update: fn(&mut M, f64) -> EventUpdate,
    pub directional_derivative: DirectionalFn<M>,
}

impl<M> Clone for ContinuousFns<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for ContinuousFns<M> {}

impl<M: ContinuousModel> ContinuousFns<M> {
    pub const fn of() -> Self {
        ContinuousFns {
            n_states: M::N_STATES,
            n_event_indicators: M::N_EVENT_INDICATORS,
            event_indicators_doc: M::EVENT_INDICATORS,
            states: M::states,
            set_states: M::set_states,
            nominals: M::nominals,
            derivatives: M::derivatives,
            event_indicators: M::event_indicators,
            enter_event_mode: M::enter_event_mode,
            event_update: M::event_update,
            directional_derivative: M::directional_derivative,
        }
    }
}

//! One slot per value reference, built by each instance at instantiation (owned by it, so that
//! the library keeps no heap memory once the host has freed its instances): what a get or a
//! set needs to know of a value reference without reading the variable table (the
//! variable's access functions, whether reading it needs the outputs, the states in which it
//! may be set). A get or set then resolves a value reference with one bounds check and one
//! load, and each check the standard requires of it (its type, the state it may be set in, FMI
//! 2.0.4 section 4.2.4; FMI 3.0.2 section 2.2.6.2) is a compare and a branch; only a refusal
//! reads the table again, to word its log line.

use super::calling_sequence::{Standard, State, States};
use super::structure::{event_indicator_vr, time_vr};
use crate::fmi::model::{Access, Causality, FmuModel, Initial, Variability, Variable};

/// What a value reference names.
pub enum Slot<M: FmuModel> {
    /// Nothing.
    Unknown,
    /// A variable of the table.
    Variable(Var<M>),
    /// The independent variable, numbered after the table's (a variable only where the
    /// standard says so: [`Standard::time_and_indicators_are_variables`]).
    Time,
    /// Event indicator `i`, numbered after time (the same).
    EventIndicator(usize),
}

/// A variable's slot (copied out by a get or set: the instance stays free to compute its
/// outputs).
pub struct Var<M: FmuModel> {
    /// The table's access functions (copied: one load less on every get).
    pub access: Access<M>,
    /// The variable's row in [`FmuModel::variables`].
    pub row: u16,
    /// Reading it needs the outputs: it has no setter, so it holds no value of its own (a
    /// settable variable reads its stored value, tested on every table: src/fmus/tests.rs).
    pub calculated: bool,
    /// The states in which it may be set ([`settable_states`]).
    pub settable: States,
}

/// A get of a Real variable, flat: fmi2GetReal and fmi3GetFloat64 read one of these per value
/// reference that is no state ([`Tables::state_of`]): a bounds check, a null test and the
/// getter's call, no enum to match.
pub struct RealRead<M: FmuModel> {
    pub get: fn(&M, &M::Outputs) -> f64,
    /// As [`Var::calculated`].
    pub calculated: bool,
}

impl<M: FmuModel> Clone for Var<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M: FmuModel> Copy for Var<M> {}

impl<M: FmuModel> Clone for Slot<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M: FmuModel> Copy for Slot<M> {}

/// The tables of one model.
pub struct Tables<M: FmuModel> {
    /// By value reference; value references past the end name nothing.
    pub slots: Vec<Slot<M>>,
    /// By value reference, the Real variables of the table (`None`: any other value reference,
    /// the independent variable and the event indicators included).
    pub reals: Vec<Option<RealRead<M>>>,
    /// The table row of each continuous state, in state order.
    pub state_rows: Vec<u16>,
    /// By value reference, the index of the continuous state it is in
    /// [`FmuModel::state_values`] ([`NOT_A_STATE`]: any other), so that a get of states is a
    /// bounds check and a load per value.
    pub state_of: Vec<u16>,
}

/// [`Tables::state_of`] of a value reference that is no continuous state.
pub const NOT_A_STATE: u16 = u16::MAX;

impl<M: FmuModel> Default for Tables<M> {
    /// The tables of `M`, from its variable table.
    fn default() -> Tables<M> {
        let vars = M::variables();
        let n_indicators = M::continuous().map_or(0, |c| c.n_event_indicators);
        let mut slots: Vec<Slot<M>> = (0..event_indicator_vr::<M>(n_indicators))
            .map(|_| Slot::Unknown)
            .collect();
        for (row, v) in vars.iter().enumerate() {
            slots[v.vr as usize] = Slot::Variable(Var {
                access: v.access,
                row: row as u16,
                calculated: !v.access.has_setter(),
                settable: settable_states(v),
            });
        }
        slots[time_vr::<M>() as usize] = Slot::Time;
        for i in 0..n_indicators {
            slots[event_indicator_vr::<M>(i) as usize] = Slot::EventIndicator(i);
        }
        let state_rows = (0..M::continuous().map_or(0, |c| c.n_states))
            .map(|i| {
                let row = vars.iter().position(|v| v.state == Some(i));
                row.expect("every state has its row (table_check)") as u16
            })
            .collect();
        let reals = slots
            .iter()
            .map(|slot| match slot {
                Slot::Variable(Var {
                    access: Access::Real { get, .. },
                    calculated,
                    ..
                }) => Some(RealRead {
                    get: *get,
                    calculated: *calculated,
                }),
                _ => None,
            })
            .collect();
        let mut state_of = vec![NOT_A_STATE; slots.len()];
        for v in vars {
            if let (Some(i), Access::Real { .. }) = (v.state, v.access) {
                state_of[v.vr as usize] = i as u16;
            }
        }
        Tables {
            slots,
            reals,
            state_rows,
            state_of,
        }
    }
}

/// Why a variable may not be set in a state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refusal {
    CalculatedOutput,
    NotSettable,
    BeforeInitialization,
    InitializationMode,
    ContinuousTimeMode,
    FixedParameter,
    AfterInitialization,
    OtherState,
}

impl Refusal {
    /// The reason, in the standard's words.
    pub fn message(self, standard: &Standard) -> String {
        let state = |s| standard.state_name(s);
        match self {
            Refusal::CalculatedOutput => "a calculated output is never set".to_string(),
            Refusal::NotSettable => "it is not settable".to_string(),
            Refusal::BeforeInitialization => {
                "only inputs and variables with a start value may be set before initialization"
                    .to_string()
            }
            Refusal::InitializationMode => format!(
                "only inputs and variables with initial=\"exact\" may be set in {}",
                state(State::InitializationMode)
            ),
            Refusal::ContinuousTimeMode => format!(
                "only continuous inputs may be set in {} (tunable parameters and discrete inputs in {})",
                state(State::ContinuousTimeMode),
                state(State::EventMode)
            ),
            Refusal::FixedParameter => format!(
                "a fixed parameter can only be set before {} is left",
                state(State::InitializationMode)
            ),
            Refusal::AfterInitialization => {
                "only inputs and tunable parameters may be set after initialization".to_string()
            }
            Refusal::OtherState => "not in this state".to_string(),
        }
    }
}

/// The states in which `v` may be set (FMI 2.0.4, section 4.2.4, the footnotes on fmi2SetXXX;
/// section 3.2.3 for Continuous-Time Mode).
pub fn settable_states<M: FmuModel>(v: &Variable<M>) -> States {
    if !v.access.has_setter() || v.variability == Variability::Constant {
        return States::NONE;
    }
    let input = v.causality == Causality::Input;
    let initial = v.effective_initial();
    let tunable = v.causality == Causality::Parameter && v.variability == Variability::Tunable;
    let mut states = States::NONE;
    if input || matches!(initial, Some(Initial::Exact) | Some(Initial::Approx)) {
        states = states.with(State::Instantiated);
    }
    if input || initial == Some(Initial::Exact) {
        states = states.with(State::InitializationMode);
    }
    if input && v.variability == Variability::Continuous {
        // Intermediate Update Mode: the instance allows only the required ones.
        states = states
            .with(State::ContinuousTimeMode)
            .with(State::IntermediateUpdate);
    }
    if input || tunable {
        states = states.with(State::StepComplete).with(State::EventMode);
    }
    states
}

/// Why `v` may not be set in `state`, or `None` if it may ([`settable_states`]).
pub fn refusal<M: FmuModel>(v: &Variable<M>, state: State) -> Option<Refusal> {
    if !v.access.has_setter() || v.variability == Variability::Constant {
        return Some(if v.causality == Causality::Output {
            Refusal::CalculatedOutput
        } else {
            Refusal::NotSettable
        });
    }
    if settable_states(v).contains(state) {
        return None;
    }
    Some(match state {
        State::Instantiated => Refusal::BeforeInitialization,
        State::InitializationMode => Refusal::InitializationMode,
        State::ContinuousTimeMode => Refusal::ContinuousTimeMode,
        State::StepComplete | State::EventMode if v.causality == Causality::Parameter => {
            Refusal::FixedParameter
        }
        State::StepComplete | State::EventMode => Refusal::AfterInitialization,
        _ => Refusal::OtherState,
    })
}

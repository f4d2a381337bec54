//! The calling sequence as data, for any standard: the states an instance can be in, the
//! functions it answers, and the table a standard hands the core ([`Standard`]): its name for
//! each function and state, the states each function is allowed in (one bit mask per function,
//! as Reference-FMUs' `MASK_*`), and its rules where the standards differ. An instance checks
//! its table on entry of every call; the core names no standard itself.

use super::logging::Category;
use crate::fmi::model::VarType;

/// A state of an instance, as one bit (the bit is what a serialized FMU state stores). The
/// union of both interfaces' state machines; a standard's table says which it has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u16)]
pub enum State {
    StartAndEnd = 1 << 0,
    Instantiated = 1 << 1,
    InitializationMode = 1 << 2,
    /// Co-Simulation, between steps.
    StepComplete = 1 << 3,
    StepInProgress = 1 << 4,
    /// Co-Simulation after a discarded step, where the table says a discard leads there.
    StepFailed = 1 << 5,
    StepCanceled = 1 << 6,
    Terminated = 1 << 7,
    Error = 1 << 8,
    Fatal = 1 << 9,
    /// Model Exchange.
    EventMode = 1 << 10,
    ContinuousTimeMode = 1 << 11,
    /// Co-Simulation, inside a step, while the host's intermediate-update callback runs.
    IntermediateUpdate = 1 << 12,
}

impl State {
    pub const COUNT: usize = 13;
    pub const ALL: [State; State::COUNT] = [
        State::StartAndEnd,
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepInProgress,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
        State::Fatal,
        State::EventMode,
        State::ContinuousTimeMode,
        State::IntermediateUpdate,
    ];

    /// The position of the state's bit (its index in [`State::ALL`]).
    pub const fn index(self) -> usize {
        (self as u16).trailing_zeros() as usize
    }
}

/// A set of states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct States(u16);

impl States {
    pub const NONE: States = States(0);
    pub const ANY: States = States((1 << State::COUNT) - 1);
    /// The states of the Model Exchange machine (the same in both standards).
    pub const MODEL_EXCHANGE: States = States::ANY.without(States::of(&[
        State::StepComplete,
        State::StepInProgress,
        State::StepFailed,
        State::StepCanceled,
        State::IntermediateUpdate,
    ]));
    /// Every state a Co-Simulation machine can have (a standard's is a subset).
    pub const CO_SIMULATION: States =
        States::ANY.without(States::of(&[State::EventMode, State::ContinuousTimeMode]));

    pub const fn of(states: &[State]) -> States {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i] as u16;
            i += 1;
        }
        States(bits)
    }

    #[inline]
    pub const fn contains(self, s: State) -> bool {
        self.0 & (s as u16) != 0
    }

    pub const fn with(self, s: State) -> States {
        States(self.0 | s as u16)
    }

    pub const fn without(self, other: States) -> States {
        States(self.0 & !other.0)
    }

    pub const fn and(self, other: States) -> States {
        States(self.0 & other.0)
    }

    /// The states in [`State::ALL`] order.
    pub fn iter(self) -> impl Iterator<Item = State> {
        State::ALL.into_iter().filter(move |s| self.contains(*s))
    }
}

/// Which interface a function belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    Common,
    CoSimulation,
    ModelExchange,
}

/// Declares [`Func`] with [`Func::ALL`] and [`Func::COUNT`] from one list of names.
macro_rules! funcs {
    ($($name:ident,)*) => {
        /// Every function an instance answers, in either standard: one identity per
        /// operation, which each standard's table names (an operation both standards have is
        /// one entry: GetReal is fmi2GetReal and fmi3GetFloat64). A standard gives the
        /// functions it lacks no state.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Func {
            $($name,)*
        }

        impl Func {
            pub const COUNT: usize = [$(Func::$name),*].len();
            /// Every function, in declaration order (`Func::ALL[f as usize] == f`).
            pub const ALL: [Func; Func::COUNT] = [$(Func::$name),*];
        }
    };
}

funcs! {
    GetTypesPlatform,
    GetVersion,
    SetDebugLogging,
    Instantiate,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    GetFloat32,
    GetInt8,
    GetUInt8,
    GetInt16,
    GetUInt16,
    GetUInt32,
    GetInt64,
    GetUInt64,
    GetBinary,
    GetClock,
    SetFloat32,
    SetInt8,
    SetUInt8,
    SetInt16,
    SetUInt16,
    SetUInt32,
    SetInt64,
    SetUInt64,
    SetBinary,
    SetClock,
    GetNumberOfVariableDependencies,
    GetVariableDependencies,
    GetAdjointDerivative,
    EnterConfigurationMode,
    ExitConfigurationMode,
    GetIntervalDecimal,
    GetIntervalFraction,
    GetShiftDecimal,
    GetShiftFraction,
    SetIntervalDecimal,
    SetIntervalFraction,
    SetShiftDecimal,
    SetShiftFraction,
    EvaluateDiscreteStates,
    EnterStepMode,
    ActivateModelPartition,
    InstantiateModelExchange,
    GetNumberOfEventIndicators,
    GetNumberOfContinuousStates,
}

impl Func {
    /// The interface the function belongs to: an instance refuses the other one's.
    #[inline]
    pub const fn interface(self) -> Interface {
        use Func::*;
        match self {
            SetRealInputDerivatives
            | GetRealOutputDerivatives
            | DoStep
            | CancelStep
            | GetStatus
            | GetRealStatus
            | GetIntegerStatus
            | GetBooleanStatus
            | GetStringStatus => Interface::CoSimulation,
            EnterEventMode
            | NewDiscreteStates
            | EnterContinuousTimeMode
            | CompletedIntegratorStep
            | SetTime
            | SetContinuousStates
            | GetDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates => Interface::ModelExchange,
            _ => Interface::Common,
        }
    }
}

/// `[g(f) for f in Func::ALL]` as a constant (a `const fn` cannot call a function pointer):
/// how a standard turns its `const fn`s of a [`Func`] into the arrays of its [`Standard`].
macro_rules! per_func {
    ($g:path) => {{
        use $crate::fmi::core::calling_sequence::Func;
        let mut table = [$g(Func::ALL[0]); Func::COUNT];
        let mut i = 0;
        while i < Func::COUNT {
            table[Func::ALL[i] as usize] = $g(Func::ALL[i]);
            i += 1;
        }
        table
    }};
}
pub(crate) use per_func;

/// What a standard hands the core: its names, its calling sequence and its rules where the
/// standards differ, as data. An instance holds its standard's table from instantiation on.
pub struct Standard {
    /// "FMI 2.0", "FMI 3.0".
    pub name: &'static str,
    /// The C name of each function (by `Func as usize`).
    pub function_names: [&'static str; Func::COUNT],
    /// The states in which each function is allowed (by `Func as usize`); [`States::NONE`]
    /// for a function the standard does not have.
    pub allowed: [States; Func::COUNT],
    /// The standard's name of each state (by [`State::index`]).
    pub state_names: [&'static str; State::COUNT],
    /// The states the standard's machines have.
    pub states: States,
    /// Where a discarded step leaves a Co-Simulation instance.
    pub after_discarded_step: AfterDiscard,
    /// The categories that `loggingOn` (at instantiation, and in SetDebugLogging without
    /// categories) switches; the others are on unless switched off by name. Error and Fatal
    /// messages are always sent.
    pub debug_categories: &'static [Category],
    /// Whether the independent variable and the event indicators are variables (readable by
    /// value reference, numbered after the table's, see [`super::structure`]).
    pub time_and_indicators_are_variables: bool,
    /// The standard's names of the variable types, and of the arguments and options log lines
    /// mention (by `Word as usize`).
    pub words: [&'static str; Word::COUNT],
}

/// Where a discarded step leaves a Co-Simulation instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AfterDiscard {
    /// In `StepFailed` at the step's start, the discard remembered for the status queries:
    /// only an earlier FMU state steps on.
    StepFailed,
    /// As it was before the call: the host may call again with other arguments.
    Unchanged,
}

/// A type, argument or option a log line names, in the standard's words.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Word {
    /// The variable types, in [`VarType`] order.
    Real,
    Integer,
    Boolean,
    String,
    /// What made an instance Co-Simulation, and what made it Model Exchange.
    CoSimulation,
    ModelExchange,
    /// The arrays of a get or set: value references, values, and their count.
    ValueReferences,
    Values,
    ValueCount,
    /// The arguments of a directional derivative.
    Unknowns,
    Knowns,
    Seed,
    Sensitivity,
    /// The out-argument of an event update.
    EventInfo,
}

impl Word {
    pub const COUNT: usize = 14;
}

impl Standard {
    /// Whether `f` may be called in state `s` (one load and one test: the hot path of every
    /// call).
    #[inline]
    pub fn allows(&self, f: Func, s: State) -> bool {
        self.allowed[f as usize].contains(s)
    }

    /// The C name of `f`.
    pub fn name(&self, f: Func) -> &'static str {
        self.function_names[f as usize]
    }

    /// The standard's name of state `s`.
    pub fn state_name(&self, s: State) -> &'static str {
        self.state_names[s.index()]
    }

    /// The names of `states`, comma-separated.
    pub fn state_names_of(&self, states: States) -> String {
        let names: Vec<&str> = states.iter().map(|s| self.state_name(s)).collect();
        names.join(", ")
    }

    /// The name of a variable type.
    pub fn type_name(&self, t: VarType) -> &'static str {
        self.words[Word::Real as usize + t as usize]
    }

    /// The standard's word for `w`.
    pub fn word(&self, w: Word) -> &'static str {
        self.words[w as usize]
    }

    /// The states an instance of `interface` can be in: those of the interface's machine that
    /// the standard has.
    pub fn states_of(&self, interface: Interface) -> States {
        let machine = match interface {
            Interface::CoSimulation => States::CO_SIMULATION,
            Interface::ModelExchange => States::MODEL_EXCHANGE,
            Interface::Common => States::ANY,
        };
        self.states.and(machine)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_function_list_is_in_declaration_order() {
        for (i, f) in Func::ALL.iter().enumerate() {
            assert_eq!(*f as usize, i, "{f:?}");
        }
        for (i, s) in State::ALL.iter().enumerate() {
            assert_eq!(s.index(), i, "{s:?}");
        }
        assert_eq!(States::ANY.iter().count(), State::COUNT);
    }
}

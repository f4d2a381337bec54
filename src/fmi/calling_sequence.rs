//! The calling sequences of FMI 2.0.4 as data: Co-Simulation (section 4.2.4) and Model Exchange
//! (section 3.2.3). One set of allowed states per function, checked on entry of every call. The
//! two state machines share their first and last states (instantiated, initializationMode,
//! terminated, error, fatal) and allow the same calls there, so one mask per function serves
//! both; [`Func::interface`] keeps an instance of one interface from the other's functions.
//! An instance follows one [`Standard`]: FMI 3.0's names and state sets are a second table
//! (src/fmi/fmi3/calling_sequence.rs) over the same functions and states.

use std::fmt;

/// A state of the Co-Simulation state machine, as one bit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u16)]
pub enum State {
    StartAndEnd = 1 << 0,
    Instantiated = 1 << 1,
    InitializationMode = 1 << 2,
    StepComplete = 1 << 3,
    StepInProgress = 1 << 4,
    StepFailed = 1 << 5,
    StepCanceled = 1 << 6,
    Terminated = 1 << 7,
    Error = 1 << 8,
    Fatal = 1 << 9,
    /// Model Exchange only (section 3.2.3).
    EventMode = 1 << 10,
    ContinuousTimeMode = 1 << 11,
}

impl State {
    pub const ALL: [State; 12] = [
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
    ];

    /// The standard's name of the state.
    pub fn name(self) -> &'static str {
        match self {
            State::StartAndEnd => "startAndEnd",
            State::Instantiated => "instantiated",
            State::InitializationMode => "initializationMode",
            State::StepComplete => "stepComplete",
            State::StepInProgress => "stepInProgress",
            State::StepFailed => "stepFailed",
            State::StepCanceled => "stepCanceled",
            State::Terminated => "terminated",
            State::Error => "error",
            State::Fatal => "fatal",
            State::EventMode => "eventMode",
            State::ContinuousTimeMode => "continuousTimeMode",
        }
    }
}

impl State {
    /// The state's name in standard `s` (FMI 3.0 calls stepComplete Step Mode).
    pub fn name_in(self, s: Standard) -> &'static str {
        match s {
            Standard::Fmi2 => self.name(),
            Standard::Fmi3 => super::fmi3::calling_sequence::state_name(self),
        }
    }
}

impl fmt::Display for State {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A set of states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct States(u16);

impl States {
    pub const NONE: States = States(0);

    pub const fn of(states: &[State]) -> States {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i] as u16;
            i += 1;
        }
        States(bits)
    }

    pub fn contains(self, s: State) -> bool {
        self.0 & (s as u16) != 0
    }
}

impl States {
    /// The states' names in standard `s`, comma-separated.
    pub fn names_in(self, s: Standard) -> String {
        let names: Vec<&str> = State::ALL
            .iter()
            .filter(|x| self.contains(**x))
            .map(|x| x.name_in(s))
            .collect();
        names.join(", ")
    }
}

impl fmt::Display for States {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.names_in(Standard::Fmi2))
    }
}

/// The standard an instance serves: which names its log lines use and which state sets apply.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Standard {
    #[default]
    Fmi2,
    Fmi3,
}

/// Which interface a function belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    Common,
    CoSimulation,
    ModelExchange,
}

/// Every function of the FMI 2.0 API (common, Co-Simulation, Model Exchange), then those only
/// FMI 3.0 has (an FMI 2.0 function stands for its FMI 3.0 counterpart: GetReal for
/// fmi3GetFloat64).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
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
    // FMI 3.0 only: named, and their states given, by src/fmi/fmi3/calling_sequence.rs.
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

use State::*;

const ANY: States = States::of(&[
    StartAndEnd,
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
    EventMode,
    ContinuousTimeMode,
]);
const SET_DEBUG_LOGGING: States = States::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    EventMode,
    ContinuousTimeMode,
]);
/// fmi2FreeInstance, fmi2Reset and the FMU-state functions.
const INSTANCE_ALIVE: States = States::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    EventMode,
    ContinuousTimeMode,
]);
const GET: States = States::of(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    EventMode,
    ContinuousTimeMode,
]);
const SET: States = States::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    EventMode,
    ContinuousTimeMode,
]);
/// fmi2GetDerivatives (not in initializationMode: section 3.2.3).
const ME_GET: States = States::of(&[EventMode, ContinuousTimeMode, Terminated, Error]);
const OUTPUT_DERIVATIVES: States =
    States::of(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]);
const STATUS: States = States::of(&[StepComplete, StepInProgress, StepFailed, Terminated]);

impl Func {
    pub const ALL: [Func; 44] = [
        Func::GetTypesPlatform,
        Func::GetVersion,
        Func::SetDebugLogging,
        Func::Instantiate,
        Func::FreeInstance,
        Func::SetupExperiment,
        Func::EnterInitializationMode,
        Func::ExitInitializationMode,
        Func::Terminate,
        Func::Reset,
        Func::GetReal,
        Func::GetInteger,
        Func::GetBoolean,
        Func::GetString,
        Func::SetReal,
        Func::SetInteger,
        Func::SetBoolean,
        Func::SetString,
        Func::GetFMUstate,
        Func::SetFMUstate,
        Func::FreeFMUstate,
        Func::SerializedFMUstateSize,
        Func::SerializeFMUstate,
        Func::DeSerializeFMUstate,
        Func::GetDirectionalDerivative,
        Func::SetRealInputDerivatives,
        Func::GetRealOutputDerivatives,
        Func::DoStep,
        Func::CancelStep,
        Func::GetStatus,
        Func::GetRealStatus,
        Func::GetIntegerStatus,
        Func::GetBooleanStatus,
        Func::GetStringStatus,
        Func::EnterEventMode,
        Func::NewDiscreteStates,
        Func::EnterContinuousTimeMode,
        Func::CompletedIntegratorStep,
        Func::SetTime,
        Func::SetContinuousStates,
        Func::GetDerivatives,
        Func::GetEventIndicators,
        Func::GetContinuousStates,
        Func::GetNominalsOfContinuousStates,
    ];

    /// The C name, `fmi2...` (`fmi3...` for a function only FMI 3.0 has).
    pub fn name(self) -> &'static str {
        match super::exports::FMI2_EXPORTS.get(self as usize) {
            Some(name) if !self.fmi3_only() => name,
            _ => super::fmi3::calling_sequence::name(self),
        }
    }

    /// Whether only FMI 3.0 has this function.
    pub fn fmi3_only(self) -> bool {
        self as usize >= Func::GetFloat32 as usize
    }

    /// The C name in standard `s`.
    pub fn name_in(self, s: Standard) -> &'static str {
        match s {
            Standard::Fmi2 => self.name(),
            Standard::Fmi3 => super::fmi3::calling_sequence::name(self),
        }
    }

    /// The states in which standard `s` allows the call.
    #[inline]
    pub fn allowed_in(self, s: Standard) -> States {
        match s {
            Standard::Fmi2 => self.allowed(),
            Standard::Fmi3 => super::fmi3::calling_sequence::allowed(self),
        }
    }

    /// The interface the function belongs to: an instance refuses the other one's.
    #[inline]
    pub fn interface(self) -> Interface {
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

    /// Whether an instance of `interface` may be in `state` when it calls `f` (the states of
    /// the other interface's state machine excluded).
    pub fn admits(self, interface: Interface, state: State) -> bool {
        let other: &[State] = match interface {
            Interface::CoSimulation => &[EventMode, ContinuousTimeMode],
            Interface::ModelExchange => &[StepComplete, StepInProgress, StepFailed, StepCanceled],
            Interface::Common => &[],
        };
        self.allowed().contains(state) && !other.contains(&state)
    }

    /// The states in which the standard allows the call (FMI 2.0.4, the tables of sections
    /// 3.2.3 and 4.2.4); each set is made at compile time (checked on every call).
    #[inline]
    pub fn allowed(self) -> States {
        use Func::*;
        match self {
            GetTypesPlatform | GetVersion => ANY,
            SetDebugLogging => SET_DEBUG_LOGGING,
            Instantiate => const { States::of(&[StartAndEnd]) },
            FreeInstance | Reset => INSTANCE_ALIVE,
            GetFMUstate
            | SetFMUstate
            | FreeFMUstate
            | SerializedFMUstateSize
            | SerializeFMUstate
            | DeSerializeFMUstate => INSTANCE_ALIVE,
            SetupExperiment | EnterInitializationMode => const { States::of(&[Instantiated]) },
            ExitInitializationMode => const { States::of(&[InitializationMode]) },
            Terminate => {
                const { States::of(&[StepComplete, StepFailed, EventMode, ContinuousTimeMode]) }
            }
            GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => GET,
            SetReal | SetInteger | SetBoolean | SetString => SET,
            SetRealInputDerivatives => {
                const { States::of(&[Instantiated, InitializationMode, StepComplete]) }
            }
            GetRealOutputDerivatives => OUTPUT_DERIVATIVES,
            DoStep => const { States::of(&[StepComplete]) },
            CancelStep => const { States::of(&[StepInProgress]) },
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                STATUS
            }
            EnterEventMode | SetTime => const { States::of(&[EventMode, ContinuousTimeMode]) },
            NewDiscreteStates | EnterContinuousTimeMode => const { States::of(&[EventMode]) },
            CompletedIntegratorStep | SetContinuousStates => {
                const { States::of(&[ContinuousTimeMode]) }
            }
            GetDerivatives => ME_GET,
            GetEventIndicators | GetContinuousStates => {
                const {
                    States::of(&[
                        InitializationMode,
                        EventMode,
                        ContinuousTimeMode,
                        Terminated,
                        Error,
                    ])
                }
            }
            GetNominalsOfContinuousStates => {
                const {
                    States::of(&[
                        Instantiated,
                        EventMode,
                        ContinuousTimeMode,
                        Terminated,
                        Error,
                    ])
                }
            }
            _ => States::NONE, // FMI 3.0 only
        }
    }
}

impl fmt::Display for Func {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_export_list() {
        for (i, f) in Func::ALL.iter().enumerate() {
            assert_eq!(*f as usize, i);
            assert_eq!(format!("fmi2{:?}", f), f.name());
        }
    }

    #[test]
    fn table_spot_checks() {
        assert!(Func::DoStep.allowed().contains(StepComplete));
        assert!(!Func::DoStep.allowed().contains(StepFailed));
        assert!(!Func::GetReal.allowed().contains(Instantiated));
        assert!(Func::GetReal.allowed().contains(Error));
        assert!(Func::SetReal.allowed().contains(Instantiated));
        assert!(!Func::SetReal.allowed().contains(Terminated));
        assert!(Func::Reset.allowed().contains(Error));
        assert!(!Func::Reset.allowed().contains(Fatal));
        assert!(!Func::CancelStep.allowed().contains(StepComplete));
        assert!(Func::Terminate.allowed().contains(StepFailed));
        assert!(!Func::Terminate.allowed().contains(Terminated));
        for f in Func::ALL {
            // Nothing but the platform queries is allowed once an instance is fatal.
            let any = matches!(f, Func::GetTypesPlatform | Func::GetVersion);
            assert_eq!(f.allowed().contains(Fatal), any, "{f}");
        }
        assert_eq!(
            Func::Terminate.allowed().to_string(),
            "stepComplete, stepFailed, eventMode, continuousTimeMode"
        );
        assert!(Func::SetContinuousStates
            .allowed()
            .contains(ContinuousTimeMode));
        assert!(!Func::SetContinuousStates.allowed().contains(EventMode));
        assert!(!Func::GetDerivatives.allowed().contains(InitializationMode));
        assert!(Func::GetEventIndicators
            .allowed()
            .contains(InitializationMode));
        assert!(Func::GetNominalsOfContinuousStates
            .allowed()
            .contains(Instantiated));
        assert!(!Func::DoStep.allowed().contains(ContinuousTimeMode));
        assert!(!Func::NewDiscreteStates
            .allowed()
            .contains(ContinuousTimeMode));
        // An ME state never admits a Co-Simulation function, nor a CS state an ME one.
        for f in Func::ALL {
            let (me, cs) = (
                f.allowed().contains(EventMode) || f.allowed().contains(ContinuousTimeMode),
                [StepComplete, StepFailed, StepInProgress, StepCanceled]
                    .iter()
                    .any(|s| f.allowed().contains(*s)),
            );
            match f.interface() {
                Interface::CoSimulation => assert!(!me, "{f}"),
                Interface::ModelExchange => assert!(!cs, "{f}"),
                Interface::Common => {}
            }
        }
    }
}

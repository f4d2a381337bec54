//! FMI 2.0.4's table for the core: each function's C name and the states in which the
//! standard allows it (Co-Simulation, section 4.2.4; Model Exchange, section 3.2.3), the states'
//! names, and FMI 2.0's rules where the standards differ. The two state machines share their
//! first and last states (instantiated, initializationMode, terminated, error, fatal) and allow
//! the same calls there, so one mask per function serves both; the function's interface keeps
//! an instance of one from the other's functions.

use crate::fmi::core::calling_sequence::{per_func, AfterDiscard, Func, Standard, State, States};
use crate::fmi::core::logging::Category;
use State::*;

/// The table an FMI 2.0 instance follows.
pub static FMI2: Standard = Standard {
    name: "FMI 2.0",
    function_names: per_func!(name),
    allowed: per_func!(allowed),
    state_names: [
        "startAndEnd",
        "instantiated",
        "initializationMode",
        "stepComplete",
        "stepInProgress",
        "stepFailed",
        "stepCanceled",
        "terminated",
        "error",
        "fatal",
        "eventMode",
        "continuousTimeMode",
        "(no FMI 2.0 state: intermediate update)",
    ],
    states: States::ANY.without(States::of(&[IntermediateUpdate])),
    // Section 4.2.3: after fmi2Discard the slave is in stepFailed, where only getting values,
    // the status queries, FMU states and fmi2Terminate are left.
    after_discarded_step: AfterDiscard::StepFailed,
    // Section 2.1.5: loggingOn switches debug logging. The status messages are the logger's
    // to show or not (section 2.1.3: for fmi2Warning, fmi2Discard and fmi2Error "function
    // logger was called in the FMU"); a host switches them off by name.
    debug_categories: &[Category::Events, Category::All],
    time_and_indicators_are_variables: false,
    // By `Word`: the types, the fmuTypes, fmi2GetReal's arrays, fmi2GetDirectionalDerivative's
    // arguments, fmi2NewDiscreteStates' out-argument.
    words: [
        "Real",
        "Integer",
        "Boolean",
        "String",
        "fmi2CoSimulation",
        "fmi2ModelExchange",
        "vr",
        "value",
        "nvr",
        "vUnknown_ref",
        "vKnown_ref",
        "dvKnown",
        "dvUnknown",
        "fmi2eventInfo",
    ],
};

/// The FMI 2.0 name of `f`.
const fn name(f: Func) -> &'static str {
    use Func::*;
    match f {
        GetTypesPlatform => "fmi2GetTypesPlatform",
        GetVersion => "fmi2GetVersion",
        SetDebugLogging => "fmi2SetDebugLogging",
        Instantiate => "fmi2Instantiate",
        FreeInstance => "fmi2FreeInstance",
        SetupExperiment => "fmi2SetupExperiment",
        EnterInitializationMode => "fmi2EnterInitializationMode",
        ExitInitializationMode => "fmi2ExitInitializationMode",
        Terminate => "fmi2Terminate",
        Reset => "fmi2Reset",
        GetReal => "fmi2GetReal",
        GetInteger => "fmi2GetInteger",
        GetBoolean => "fmi2GetBoolean",
        GetString => "fmi2GetString",
        SetReal => "fmi2SetReal",
        SetInteger => "fmi2SetInteger",
        SetBoolean => "fmi2SetBoolean",
        SetString => "fmi2SetString",
        GetFMUstate => "fmi2GetFMUstate",
        SetFMUstate => "fmi2SetFMUstate",
        FreeFMUstate => "fmi2FreeFMUstate",
        SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
        SerializeFMUstate => "fmi2SerializeFMUstate",
        DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
        GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
        SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
        GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
        DoStep => "fmi2DoStep",
        CancelStep => "fmi2CancelStep",
        GetStatus => "fmi2GetStatus",
        GetRealStatus => "fmi2GetRealStatus",
        GetIntegerStatus => "fmi2GetIntegerStatus",
        GetBooleanStatus => "fmi2GetBooleanStatus",
        GetStringStatus => "fmi2GetStringStatus",
        EnterEventMode => "fmi2EnterEventMode",
        NewDiscreteStates => "fmi2NewDiscreteStates",
        EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
        CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
        SetTime => "fmi2SetTime",
        SetContinuousStates => "fmi2SetContinuousStates",
        GetDerivatives => "fmi2GetDerivatives",
        GetEventIndicators => "fmi2GetEventIndicators",
        GetContinuousStates => "fmi2GetContinuousStates",
        GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
        // Not FMI 2.0 functions: never called through this table.
        _ => "(not an FMI 2.0 function)",
    }
}

const ANY: States = States::ANY;
const SET_DEBUG_LOGGING: States = States::ANY.without(States::of(&[StartAndEnd, Fatal]));
/// fmi2FreeInstance, fmi2Reset and the FMU-state functions.
const INSTANCE_ALIVE: States = SET_DEBUG_LOGGING.without(States::of(&[StepInProgress]));
const GET: States = INSTANCE_ALIVE.without(States::of(&[Instantiated]));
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

/// The states in which FMI 2.0.4 allows `f` (the tables of sections 3.2.3 and 4.2.4).
const fn allowed(f: Func) -> States {
    use Func::*;
    match f {
        GetTypesPlatform | GetVersion => ANY,
        SetDebugLogging => SET_DEBUG_LOGGING,
        Instantiate => States::of(&[StartAndEnd]),
        FreeInstance | Reset => INSTANCE_ALIVE,
        GetFMUstate
        | SetFMUstate
        | FreeFMUstate
        | SerializedFMUstateSize
        | SerializeFMUstate
        | DeSerializeFMUstate => INSTANCE_ALIVE,
        SetupExperiment | EnterInitializationMode => States::of(&[Instantiated]),
        ExitInitializationMode => States::of(&[InitializationMode]),
        Terminate => States::of(&[StepComplete, StepFailed, EventMode, ContinuousTimeMode]),
        GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => GET,
        SetReal | SetInteger | SetBoolean | SetString => SET,
        SetRealInputDerivatives => States::of(&[Instantiated, InitializationMode, StepComplete]),
        GetRealOutputDerivatives => OUTPUT_DERIVATIVES,
        DoStep => States::of(&[StepComplete]),
        CancelStep => States::of(&[StepInProgress]),
        GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => STATUS,
        EnterEventMode | SetTime => States::of(&[EventMode, ContinuousTimeMode]),
        NewDiscreteStates | EnterContinuousTimeMode => States::of(&[EventMode]),
        CompletedIntegratorStep | SetContinuousStates => States::of(&[ContinuousTimeMode]),
        GetDerivatives => ME_GET,
        GetEventIndicators | GetContinuousStates => States::of(&[
            InitializationMode,
            EventMode,
            ContinuousTimeMode,
            Terminated,
            Error,
        ]),
        GetNominalsOfContinuousStates => States::of(&[
            Instantiated,
            EventMode,
            ContinuousTimeMode,
            Terminated,
            Error,
        ]),
        _ => States::NONE, // not FMI 2.0 functions
    }
}

//! FMI 3.0's table for the core: each function's C name and the states in which FMI 3.0
//! allows it (the Model Exchange state machine of section 3.2, Co-Simulation's of section 4.2,
//! the common functions of section 2.3), the states' names, and FMI 3.0's rules where the
//! standards differ.

use crate::fmi::core::calling_sequence::{per_func, AfterDiscard, Func, Standard, State, States};
use crate::fmi::core::logging::Category;
use State::*;

/// The table an FMI 3.0 instance follows.
pub static FMI3: Standard = Standard {
    name: "FMI 3.0",
    function_names: per_func!(name),
    allowed: per_func!(allowed),
    state_names: [
        "Start and End",
        "Instantiated",
        "Initialization Mode",
        "Step Mode",
        "(no FMI 3.0 state: step in progress)",
        "(no FMI 3.0 state: step failed)",
        "(no FMI 3.0 state: step canceled)",
        "Terminated",
        "Error",
        "Fatal",
        "Event Mode",
        "Continuous-Time Mode",
        "Intermediate Update Mode",
    ],
    // No asynchronous step (FMI 2.0's stepInProgress and stepCanceled), and a discarded step
    // leaves the instance in Step Mode (FMI 2.0's stepFailed).
    states: States::ANY.without(States::of(&[StepInProgress, StepFailed, StepCanceled])),
    // Section 2.2.3, fmi3Discard: "the FMU is in the same state as before the call", and the
    // importer may call the function again "with different arguments".
    after_discarded_step: AfterDiscard::Unchanged,
    // Section 2.2.3: every status message is logged "respecting the current logging settings";
    // section 2.3.1: loggingOn = false disables logging. Errors are still sent (this layer's
    // rule: a refused call always says why).
    debug_categories: &[
        Category::Events,
        Category::StatusWarning,
        Category::StatusDiscard,
        Category::All,
    ],
    // Section 2.4.7: the independent variable and the event indicators are variables.
    time_and_indicators_are_variables: true,
    // By `Word`: the types, the instantiate functions, fmi3GetFloat64's arrays,
    // fmi3GetDirectionalDerivative's arguments, an fmi3UpdateDiscreteStates out-argument.
    words: [
        "Float64",
        "Int32",
        "Boolean",
        "String",
        "fmi3InstantiateCoSimulation",
        "fmi3InstantiateModelExchange",
        "valueReferences",
        "values",
        "nValueReferences",
        "unknowns",
        "knowns",
        "seed",
        "sensitivity",
        "an out-argument",
    ],
};

const ALIVE: States = States::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);
const GET: States = States::of(&[
    InitializationMode,
    StepComplete,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);
/// fmi3SetFloat64: continuous inputs may be set in Continuous-Time Mode too.
const SET_FLOAT64: States = States::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    EventMode,
    ContinuousTimeMode,
]);
const SET: States = States::of(&[Instantiated, InitializationMode, StepComplete, EventMode]);
const DERIVATIVES: States = States::of(&[
    InitializationMode,
    StepComplete,
    EventMode,
    ContinuousTimeMode,
    Terminated,
]);
/// The Model Exchange evaluations (section 3.2.3).
const EVALUATE: States = States::of(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
]);

/// The FMI 3.0 name of `f`.
const fn name(f: Func) -> &'static str {
    use Func::*;
    match f {
        GetVersion => "fmi3GetVersion",
        SetDebugLogging => "fmi3SetDebugLogging",
        Instantiate => "fmi3InstantiateCoSimulation",
        FreeInstance => "fmi3FreeInstance",
        EnterInitializationMode => "fmi3EnterInitializationMode",
        ExitInitializationMode => "fmi3ExitInitializationMode",
        Terminate => "fmi3Terminate",
        Reset => "fmi3Reset",
        GetReal => "fmi3GetFloat64",
        GetInteger => "fmi3GetInt32",
        GetBoolean => "fmi3GetBoolean",
        GetString => "fmi3GetString",
        SetReal => "fmi3SetFloat64",
        SetInteger => "fmi3SetInt32",
        SetBoolean => "fmi3SetBoolean",
        SetString => "fmi3SetString",
        GetFMUstate => "fmi3GetFMUState",
        SetFMUstate => "fmi3SetFMUState",
        FreeFMUstate => "fmi3FreeFMUState",
        SerializedFMUstateSize => "fmi3SerializedFMUStateSize",
        SerializeFMUstate => "fmi3SerializeFMUState",
        DeSerializeFMUstate => "fmi3DeserializeFMUState",
        GetDirectionalDerivative => "fmi3GetDirectionalDerivative",
        GetRealOutputDerivatives => "fmi3GetOutputDerivatives",
        DoStep => "fmi3DoStep",
        GetFloat32 => "fmi3GetFloat32",
        GetInt8 => "fmi3GetInt8",
        GetUInt8 => "fmi3GetUInt8",
        GetInt16 => "fmi3GetInt16",
        GetUInt16 => "fmi3GetUInt16",
        GetUInt32 => "fmi3GetUInt32",
        GetInt64 => "fmi3GetInt64",
        GetUInt64 => "fmi3GetUInt64",
        GetBinary => "fmi3GetBinary",
        GetClock => "fmi3GetClock",
        SetFloat32 => "fmi3SetFloat32",
        SetInt8 => "fmi3SetInt8",
        SetUInt8 => "fmi3SetUInt8",
        SetInt16 => "fmi3SetInt16",
        SetUInt16 => "fmi3SetUInt16",
        SetUInt32 => "fmi3SetUInt32",
        SetInt64 => "fmi3SetInt64",
        SetUInt64 => "fmi3SetUInt64",
        SetBinary => "fmi3SetBinary",
        SetClock => "fmi3SetClock",
        GetNumberOfVariableDependencies => "fmi3GetNumberOfVariableDependencies",
        GetVariableDependencies => "fmi3GetVariableDependencies",
        GetAdjointDerivative => "fmi3GetAdjointDerivative",
        EnterConfigurationMode => "fmi3EnterConfigurationMode",
        ExitConfigurationMode => "fmi3ExitConfigurationMode",
        GetIntervalDecimal => "fmi3GetIntervalDecimal",
        GetIntervalFraction => "fmi3GetIntervalFraction",
        GetShiftDecimal => "fmi3GetShiftDecimal",
        GetShiftFraction => "fmi3GetShiftFraction",
        SetIntervalDecimal => "fmi3SetIntervalDecimal",
        SetIntervalFraction => "fmi3SetIntervalFraction",
        SetShiftDecimal => "fmi3SetShiftDecimal",
        SetShiftFraction => "fmi3SetShiftFraction",
        EvaluateDiscreteStates => "fmi3EvaluateDiscreteStates",
        EnterStepMode => "fmi3EnterStepMode",
        ActivateModelPartition => "fmi3ActivateModelPartition",
        InstantiateModelExchange => "fmi3InstantiateModelExchange",
        EnterEventMode => "fmi3EnterEventMode",
        NewDiscreteStates => "fmi3UpdateDiscreteStates",
        EnterContinuousTimeMode => "fmi3EnterContinuousTimeMode",
        CompletedIntegratorStep => "fmi3CompletedIntegratorStep",
        SetTime => "fmi3SetTime",
        SetContinuousStates => "fmi3SetContinuousStates",
        GetDerivatives => "fmi3GetContinuousStateDerivatives",
        GetEventIndicators => "fmi3GetEventIndicators",
        GetContinuousStates => "fmi3GetContinuousStates",
        GetNominalsOfContinuousStates => "fmi3GetNominalsOfContinuousStates",
        GetNumberOfEventIndicators => "fmi3GetNumberOfEventIndicators",
        GetNumberOfContinuousStates => "fmi3GetNumberOfContinuousStates",
        // Not FMI 3.0 functions: never called through this table.
        GetTypesPlatform
        | SetupExperiment
        | SetRealInputDerivatives
        | CancelStep
        | GetStatus
        | GetRealStatus
        | GetIntegerStatus
        | GetBooleanStatus
        | GetStringStatus => "(not an FMI 3.0 function)",
    }
}

/// The states in which FMI 3.0 allows `f` (FMI 3.0.2, sections 3.2 and 4.2.4). A function this
/// FMU does not provide (its capability flag, or the absence of clocks, says so) is allowed
/// where the standard would allow it and then answers "not supported".
const fn allowed(f: Func) -> States {
    use Func::*;
    match f {
        GetVersion => States::ANY,
        SetDebugLogging => ALIVE,
        Instantiate | InstantiateModelExchange => States::of(&[StartAndEnd]),
        FreeInstance | Reset => ALIVE,
        GetFMUstate
        | SetFMUstate
        | FreeFMUstate
        | SerializedFMUstateSize
        | SerializeFMUstate
        | DeSerializeFMUstate => ALIVE,
        EnterInitializationMode => States::of(&[Instantiated]),
        ExitInitializationMode => States::of(&[InitializationMode]),
        Terminate => States::of(&[StepComplete, EventMode, ContinuousTimeMode]),
        // Intermediate Update Mode (section 4.2.2) allows fmi3Get/SetFloat64 and
        // fmi3GetOutputDerivatives of the required intermediate variables (the instance checks
        // which) and the dependency queries.
        GetReal => GET.with(IntermediateUpdate),
        SetReal => SET_FLOAT64.with(IntermediateUpdate),
        GetInteger | GetBoolean | GetString | GetFloat32 | GetInt8 | GetUInt8 | GetInt16
        | GetUInt16 | GetUInt32 | GetInt64 | GetUInt64 | GetBinary => GET,
        SetFloat32 => SET_FLOAT64,
        SetInteger | SetBoolean | SetString | SetInt8 | SetUInt8 | SetInt16 | SetUInt16
        | SetUInt32 | SetInt64 | SetUInt64 | SetBinary => SET,
        GetDirectionalDerivative | GetAdjointDerivative => DERIVATIVES,
        GetNumberOfVariableDependencies | GetVariableDependencies => ALIVE.with(IntermediateUpdate),
        GetRealOutputDerivatives => {
            States::of(&[StepComplete, Terminated, Error]).with(IntermediateUpdate)
        }
        DoStep => States::of(&[StepComplete]),
        EnterConfigurationMode => States::of(&[Instantiated, StepComplete, EventMode]),
        // Only reachable from Configuration Mode, which this FMU never enters.
        ExitConfigurationMode => States::NONE,
        GetClock
        | SetClock
        | GetIntervalDecimal
        | GetIntervalFraction
        | GetShiftDecimal
        | GetShiftFraction
        | SetIntervalDecimal
        | SetIntervalFraction
        | SetShiftDecimal
        | SetShiftFraction
        | EvaluateDiscreteStates
        | ActivateModelPartition => ALIVE,
        EnterStepMode => States::of(&[InitializationMode]),
        EnterEventMode => States::of(&[ContinuousTimeMode]),
        NewDiscreteStates | EnterContinuousTimeMode => States::of(&[EventMode]),
        CompletedIntegratorStep | SetContinuousStates => States::of(&[ContinuousTimeMode]),
        SetTime => States::of(&[EventMode, ContinuousTimeMode]),
        GetDerivatives
        | GetEventIndicators
        | GetContinuousStates
        | GetNominalsOfContinuousStates => EVALUATE,
        // Constants of the model: allowed wherever an instance exists.
        GetNumberOfEventIndicators | GetNumberOfContinuousStates => ALIVE,
        GetTypesPlatform
        | SetupExperiment
        | SetRealInputDerivatives
        | CancelStep
        | GetStatus
        | GetRealStatus
        | GetIntegerStatus
        | GetBooleanStatus
        | GetStringStatus => States::NONE,
    }
}

//! The two standards' tables side by side: each names exactly the functions it exports, and
//! allows each function where its standard's state machine does.

use super::core::calling_sequence::{Func, Interface, Standard, State, States};
use super::fmi2::{exports::FMI2_EXPORTS, FMI2};
use super::fmi3::{exports::FMI3_EXPORTS, FMI3};
use Func::*;
use State::*;

/// The functions a table names (its prefix), in `Func` order.
fn named(standard: &Standard, prefix: &str) -> Vec<&'static str> {
    Func::ALL
        .iter()
        .map(|f| standard.name(*f))
        .filter(|n| n.starts_with(prefix))
        .collect()
}

#[test]
fn each_table_names_its_exported_functions_and_gives_states_only_to_those() {
    assert_eq!(named(&FMI2, "fmi2"), FMI2_EXPORTS);
    // FMI 3.0 instantiates in three functions and has no Func for Scheduled Execution's.
    let fmi3 = named(&FMI3, "fmi3");
    assert!(fmi3.iter().all(|n| FMI3_EXPORTS.contains(n)), "{fmi3:?}");
    assert_eq!(fmi3.len(), FMI3_EXPORTS.len() - 1);
    for (standard, prefix) in [(&FMI2, "fmi2"), (&FMI3, "fmi3")] {
        for f in Func::ALL {
            // A function the standard lacks is allowed nowhere (FMI 3.0's
            // ExitConfigurationMode is allowed nowhere either: only Configuration Mode, which
            // this FMU never enters, leads to it).
            if !standard.name(f).starts_with(prefix) || f == ExitConfigurationMode {
                assert_eq!(standard.allowed[f as usize], States::NONE, "{f:?}");
            }
        }
    }
}

#[test]
fn the_tables_follow_the_state_machines() {
    // (function, state, allowed by FMI 2.0, allowed by FMI 3.0)
    let cases = [
        (DoStep, StepComplete, true, true),
        (DoStep, StepFailed, false, false),
        (DoStep, ContinuousTimeMode, false, false),
        (GetReal, Instantiated, false, false),
        (GetReal, Error, true, true),
        (SetReal, Instantiated, true, true),
        (SetReal, Terminated, false, false),
        (SetInteger, Terminated, false, false),
        (Reset, Error, true, true),
        (Reset, Fatal, false, false),
        (GetFMUstate, Error, true, true),
        (CancelStep, StepComplete, false, false),
        (CancelStep, StepInProgress, true, false),
        // FMI 3.0 has no stepFailed: a discarded step leaves the instance in Step Mode.
        (Terminate, StepFailed, true, false),
        (GetReal, StepFailed, true, false),
        (Terminate, Terminated, false, false),
        (SetupExperiment, Instantiated, true, false),
        (EnterInitializationMode, Instantiated, true, true),
        (SetContinuousStates, ContinuousTimeMode, true, true),
        (SetContinuousStates, EventMode, false, false),
        (GetDerivatives, InitializationMode, false, true),
        (GetEventIndicators, InitializationMode, true, true),
        (GetNominalsOfContinuousStates, Instantiated, true, false),
        (NewDiscreteStates, ContinuousTimeMode, false, false),
        (GetStatus, StepComplete, true, false),
    ];
    for (f, s, two, three) in cases {
        assert_eq!(FMI2.allows(f, s), two, "FMI 2.0 {f:?} in {s:?}");
        assert_eq!(FMI3.allows(f, s), three, "FMI 3.0 {f:?} in {s:?}");
    }
    assert_eq!(
        FMI2.state_names_of(FMI2.allowed[Terminate as usize]),
        "stepComplete, stepFailed, eventMode, continuousTimeMode"
    );
    for f in Func::ALL {
        // Nothing but the platform queries is allowed once an instance is fatal.
        assert_eq!(
            FMI2.allows(f, Fatal),
            matches!(f, GetTypesPlatform | GetVersion),
            "{f:?}"
        );
        assert_eq!(FMI3.allows(f, Fatal), f == GetVersion, "{f:?}");
        // An ME state never admits a Co-Simulation function, nor a CS state an ME one.
        for standard in [&FMI2, &FMI3] {
            let mask = standard.allowed[f as usize];
            let me = States::MODEL_EXCHANGE.without(States::CO_SIMULATION);
            let cs = States::CO_SIMULATION.without(States::MODEL_EXCHANGE);
            match f.interface() {
                Interface::CoSimulation => assert!(!me.iter().any(|s| mask.contains(s)), "{f:?}"),
                Interface::ModelExchange => assert!(!cs.iter().any(|s| mask.contains(s)), "{f:?}"),
                Interface::Common => {}
            }
        }
    }
}

/// FMI 3.0.2, section 4.2.2: Intermediate Update Mode allows getting and setting Float64 values,
/// the output derivatives and the dependency queries, nothing else (no step, no FMU state, no
/// freeing from inside the callback); FMI 2.0's machines never reach it.
#[test]
fn intermediate_update_mode_allows_only_values_derivatives_and_dependencies() {
    let allowed = [
        GetReal,
        SetReal,
        GetRealOutputDerivatives,
        GetNumberOfVariableDependencies,
        GetVariableDependencies,
        GetVersion,
    ];
    for f in Func::ALL {
        let expected = allowed.contains(&f);
        assert_eq!(FMI3.allows(f, IntermediateUpdate), expected, "{f:?}");
    }
    assert!(!FMI2.states.contains(IntermediateUpdate));
    assert!(States::CO_SIMULATION.contains(IntermediateUpdate));
    assert!(!States::MODEL_EXCHANGE.contains(IntermediateUpdate));
}

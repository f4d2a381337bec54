//! FMI 3.0 Co-Simulation and Model Exchange over the same registry, instances and variable
//! tables as FMI 2.0.
//!
//! What is FMI 3.0's own: the C functions ([`export_fmi3!`], `shims.rs`, with the longer
//! bodies in [`ffi`]), the names and allowed states of each function ([`calling_sequence`]),
//! the [`status`] mapping, and modelDescription.xml ([`xml`], over the same table, with the
//! dependencies of [`structure`]). Everything else is shared: an instance is created by the
//! same registry entry and told its [`Standard`](super::calling_sequence::Standard), which
//! names its functions in log lines and picks the state sets; get/set, stepping, FMU state (the
//! same serialized format) and the panic boundary are FMI 2.0's code. The logger is
//! [`Logger::fmi3`](super::logging::Logger::fmi3): fmi3LogMessageCallback is not variadic.
//!
//! # Behaviour where FMI 3.0 leaves a choice (beyond FMI 2.0's, which carry over)
//!
//! - Co-Simulation has no Event Mode, never returns early and never calls intermediateUpdate
//!   (`hasEventMode`, `mightReturnEarlyFromDoStep`, `providesIntermediateUpdate` false):
//!   fmi3InstantiateCoSimulation refuses `eventModeUsed = true` and required intermediate
//!   variables with a log line; `earlyReturnAllowed` changes nothing.
//! - A discarded fmi3DoStep keeps the state at its start (`lastSuccessfulTime`) and sets
//!   `terminateSimulation`: the FMU cannot step on from there (state "Step Mode after a
//!   discarded step", FMI 2.0's stepFailed), an earlier FMU state can.
//! - FMI 3.0 makes the independent variable and the event indicators variables: `time` and
//!   `eventIndicator<i>` (Float64, value references after the table's, [`structure`]), readable
//!   with fmi3GetFloat64.
//! - `<ModelStructure>` lists the dependencies of both interfaces (an output on inputs and, for
//!   Model Exchange, on states); fmi3GetVariableDependencies answers those of the instance's
//!   interface and mode (every kind `dependent`). Event indicators carry no dependency list
//!   (they may depend on every known).
//! - Directional and adjoint derivatives are provided in both interfaces for a model with a
//!   continuous side; the adjoint is `seed^T J` from the exact forward columns.
//! - Functions of what the FMU does not have (clocks, structural parameters, Scheduled
//!   Execution, output derivatives) are exported and answer fmi3Error with a log line after
//!   the calling-sequence check; fmi3Get/Set of a type without variables (Float32, Int8 ...
//!   UInt64, Binary, Clock) accept nValueReferences = 0 and refuse any value reference.
pub mod calling_sequence;
pub mod exports;
pub mod ffi;
mod shims;
pub mod structure;
pub mod xml;

pub use crate::export_fmi3;
pub use fmi_sys::fmi3 as c;

use super::logging::Status;

/// A [`Status`] as fmi3Status (FMI 3.0 has no pending: nothing here is asynchronous).
pub fn status(s: Status) -> c::fmi3Status {
    match s {
        Status::Ok => c::fmi3Status_fmi3OK,
        Status::Warning => c::fmi3Status_fmi3Warning,
        Status::Discard => c::fmi3Status_fmi3Discard,
        Status::Error | Status::Pending => c::fmi3Status_fmi3Error,
        Status::Fatal => c::fmi3Status_fmi3Fatal,
    }
}

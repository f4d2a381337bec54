//! FMI 3.0 Co-Simulation and Model Exchange over the version-free core.
//!
//! What is FMI 3.0's own: its table for the core ([`FMI3`]: the function and state names and
//! the allowed states of each function, [`calling_sequence`]), the [`status`] mapping, the
//! host's logger ([`logger`]: fmi3LogMessageCallback is not variadic), the C functions
//! (`export_fmi3!`, `shims.rs`, with the longer bodies in [`bodies`]) and modelDescription.xml
//! ([`description`]). It calls nothing of FMI 2.0: an instance is created by the same registry
//! entry with FMI 3.0's table, which names its functions in log lines and picks the state sets;
//! get and set, stepping, FMU state (one serialized format for both standards) and the panic
//! boundary are the core's.
//!
//! # Behaviour where FMI 3.0 leaves a choice (beyond the layer's, in [`crate::fmi`], which hold
//! here too)
//!
//! - Co-Simulation has no Event Mode and never returns early (`hasEventMode`,
//!   `mightReturnEarlyFromDoStep` false): fmi3InstantiateCoSimulation refuses
//!   `eventModeUsed = true` with a log line; `earlyReturnAllowed` changes nothing.
//! - Intermediate update (`providesIntermediateUpdate`, section 4.2.2): with an
//!   `intermediateUpdate` callback, fmi3DoStep calls it after each internal step that ends
//!   inside the communication step ([`crate::fmi::core::instance::IntermediateUpdate`]), never
//!   offering an early return; the continuous Real inputs and outputs have
//!   `intermediateUpdate="true"`, and a required variable without it refuses the
//!   instantiation. A step that fails after an intermediate update is discarded at the last
//!   one, where the FMU's time then is.
//! - A discarded fmi3DoStep leaves the instance as it was before the call (section 2.2.3,
//!   fmi3Discard: "the FMU is in the same state as before the call"): in Step Mode at the
//!   step's start (`lastSuccessfulTime`), its model and FMU state unchanged, and
//!   `terminateSimulation` false. The host may call fmi3DoStep again with a smaller step, or
//!   stop. (FMI 2.0 differs: its stepFailed state allows no further step, section 4.2.3.)
//! - Logging respects the settings (section 2.2.3: each status message is logged "respecting
//!   the current logging settings"; section 2.3.1: `loggingOn = false` disables logging):
//!   warnings, discards, events and the call trace are sent only when `loggingOn` (at
//!   instantiation, or fmi3SetDebugLogging) or their category by name switched them on.
//!   Error and Fatal messages are always sent: every refused call says why in one line, which
//!   an importer needs most when it has logging off.
//! - FMI 3.0 makes the independent variable and the event indicators variables: `time` and
//!   `eventIndicator<i>` (Float64, value references after the table's,
//!   [`crate::fmi::core::structure`]), readable with fmi3GetFloat64.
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
pub mod bodies;
pub mod calling_sequence;
pub mod description;
pub mod exports;
pub mod intermediate;
pub mod logger;
pub(crate) mod shims;

pub use calling_sequence::FMI3;
pub use fmi_sys::fmi3 as c;
pub(crate) use shims::export_fmi3;

use crate::fmi::core::logging::Status;

/// A core status as fmi3Status.
pub fn status(s: Status) -> c::fmi3Status {
    match s {
        Status::Ok => c::fmi3Status_fmi3OK,
        Status::Warning => c::fmi3Status_fmi3Warning,
        Status::Discard => c::fmi3Status_fmi3Discard,
        Status::Error => c::fmi3Status_fmi3Error,
        Status::Fatal => c::fmi3Status_fmi3Fatal,
    }
}

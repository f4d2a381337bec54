//! FMI 3.0 over the same registry, instances and variable tables as FMI 2.0.
//!
//! What is FMI 3.0's own: the C functions ([`export_fmi3!`], `shims.rs`, with the longer
//! bodies in [`ffi`]), the names and allowed states of each function ([`calling_sequence`]),
//! the [`status`] mapping, and modelDescription.xml ([`xml`], over the same table, with the
//! dependencies of [`structure`]). Everything else is shared: an instance is created by the
//! same registry entry and told its [`Standard`](super::calling_sequence::Standard), which
//! names its functions in log lines and picks the state sets; get/set, stepping, FMU state (the
//! same serialized format) and the panic boundary are FMI 2.0's code. The logger is
//! [`Logger::fmi3`](super::logging::Logger::fmi3): fmi3LogMessageCallback is not variadic.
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

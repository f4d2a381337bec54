//! fmi2GetStatus and its typed siblings (FMI 2.0.4, section 4.2.3). This FMU steps
//! synchronously, so only fmi2DoStepStatus, fmi2LastSuccessfulTime and fmi2Terminated exist.

use super::Instance;
use crate::fmi::calling_sequence::Func;
use crate::fmi::logging::{Category, Status};
use crate::fmi::model::FmuModel;
use fmi_sys::fmi2 as c;
use std::ffi::c_char;

/// The status queries of a Co-Simulation slave.
pub trait StatusQueries {
    fn get_status(&mut self, kind: c::fmi2StatusKind, out: Option<&mut c::fmi2Status>) -> Status;
    fn get_real_status(&mut self, kind: c::fmi2StatusKind, out: Option<&mut f64>) -> Status;
    fn get_integer_status(&mut self, kind: c::fmi2StatusKind, out: Option<&mut i32>) -> Status;
    fn get_boolean_status(
        &mut self,
        kind: c::fmi2StatusKind,
        out: Option<&mut c::fmi2Boolean>,
    ) -> Status;
    fn get_string_status(
        &mut self,
        kind: c::fmi2StatusKind,
        out: Option<&mut *const c_char>,
    ) -> Status;
}

fn status_kind_name(kind: c::fmi2StatusKind) -> Option<&'static str> {
    match kind {
        c::fmi2StatusKind_fmi2DoStepStatus => Some("fmi2DoStepStatus"),
        c::fmi2StatusKind_fmi2PendingStatus => Some("fmi2PendingStatus"),
        c::fmi2StatusKind_fmi2LastSuccessfulTime => Some("fmi2LastSuccessfulTime"),
        c::fmi2StatusKind_fmi2Terminated => Some("fmi2Terminated"),
        _ => None,
    }
}

impl<M: FmuModel> Instance<M> {
    /// Answers one status query: `value` gives the answer for the one kind this function
    /// knows (`known`), every other valid kind is fmi2Discard.
    fn status_query<T>(
        &mut self,
        f: Func,
        kind: c::fmi2StatusKind,
        out: Option<&mut T>,
        known: Option<c::fmi2StatusKind>,
        value: impl FnOnce(&Self) -> T,
    ) -> Status {
        if let Err(s) = self.enter(f) {
            return s;
        }
        let Some(out) = out else {
            return self.error(f, "value is NULL");
        };
        let Some(name) = status_kind_name(kind) else {
            return self.error(f, &format!("invalid fmi2StatusKind {kind}"));
        };
        if known == Some(kind) {
            *out = value(self);
            return Status::Ok;
        }
        self.logger.log(
            Status::Discard,
            Category::StatusDiscard,
            &format!("{f}: {name} is not available from this function for this FMU"),
        );
        Status::Discard
    }
}

impl<M: FmuModel> StatusQueries for Instance<M> {
    fn get_status(&mut self, kind: c::fmi2StatusKind, out: Option<&mut c::fmi2Status>) -> Status {
        // Synchronous: the status the last fmi2DoStep returned.
        let known = Some(c::fmi2StatusKind_fmi2DoStepStatus);
        self.status_query(Func::GetStatus, kind, out, known, |i| {
            i.sim.last_step_status.to_c()
        })
    }

    fn get_real_status(&mut self, kind: c::fmi2StatusKind, out: Option<&mut f64>) -> Status {
        let known = Some(c::fmi2StatusKind_fmi2LastSuccessfulTime);
        self.status_query(Func::GetRealStatus, kind, out, known, |i| i.sim.time)
    }

    fn get_integer_status(&mut self, kind: c::fmi2StatusKind, out: Option<&mut i32>) -> Status {
        self.status_query(Func::GetIntegerStatus, kind, out, None, |_| 0)
    }

    fn get_boolean_status(
        &mut self,
        kind: c::fmi2StatusKind,
        out: Option<&mut c::fmi2Boolean>,
    ) -> Status {
        // After a discarded step this FMU cannot go on (only an earlier FMU state can).
        let known = Some(c::fmi2StatusKind_fmi2Terminated);
        self.status_query(Func::GetBooleanStatus, kind, out, known, |i| {
            (i.sim.last_step_status == Status::Discard) as c::fmi2Boolean
        })
    }

    fn get_string_status(
        &mut self,
        kind: c::fmi2StatusKind,
        out: Option<&mut *const c_char>,
    ) -> Status {
        self.status_query(Func::GetStringStatus, kind, out, None, |_| std::ptr::null())
    }
}

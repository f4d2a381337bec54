//! The C ABI: thin `extern "C"` shims over [`Slave`], one panic boundary, and nothing else.
//!
//! The exported functions are not written here: [`crate::export_fmi2`] generates them where the
//! library invokes it with its registry of models (`ffi/shims.rs`), so this layer names no model and
//! exports nothing by itself. What they share lives here: the component handle, the panic
//! boundary ([`call`]) and the pointer conversions; [`bodies`] holds the longer bodies.
//!
//! Ownership: `fmi2Instantiate` returns a `Box<Component>` leaked into the opaque
//! `fmi2Component`; `fmi2FreeInstance` takes it back. A `Component` starts with a magic number
//! that fmi2FreeInstance clears, so a second free or a call on a freed or foreign pointer is
//! refused (fmi2Error) while the memory has not been reused, instead of corrupting the heap. The host owns every pointer it passes
//! (names, callbacks, arrays) and may free them after the call: the instance copies what it
//! keeps. Strings handed out by `fmi2GetString` belong to the instance and live until its next
//! `fmi2GetString` or `fmi2FreeInstance`.
//!
//! Each generated shim checks its signature against `fmi-sys`'s typedef at compile time. A panic never
//! unwinds into the host: it is caught here, logged, and poisons the instance (state `fatal`),
//! after which every call on it is an illegal call sequence (fmi2Error + a log line) and
//! `fmi2FreeInstance` still frees it.
pub mod bodies;
mod shims;

pub use super::calling_sequence::Func;
use super::instance::{SavedState, Slave};
use super::logging::Status;
pub use fmi_sys::fmi2 as c;
use std::collections::HashSet;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

// Every `catch_unwind` below would be useless: a panic would abort the host's process.
#[cfg(panic = "abort")]
compile_error!(
    "the FMI layer needs panic = \"unwind\": a panic must become fmi2Fatal, not abort the host"
);

/// What an `fmi2Component` points to.
#[repr(C)]
pub struct Component {
    magic: u64,
    slave: Box<dyn Slave>,
    states: StateTable,
}

/// The FMU states an instance has handed out (each `fmi2FMUstate` is a leaked
/// `Box<SavedState>`), by address. A handle is dereferenced only after it is found here, so a
/// freed, foreign or made-up `fmi2FMUstate` is refused without reading through it.
/// fmi2FreeInstance frees what the host did not (FMI 2.0.4, section 2.1.5: it "frees all the
/// allocated memory and other resources that have been allocated by the functions of the FMU
/// interface").
#[derive(Default)]
pub struct StateTable {
    live: HashSet<usize>,
}

pub(crate) const NULL_STATE: &str = "FMUstate is NULL";
pub(crate) const UNKNOWN_STATE: &str =
    "*FMUstate is not a live FMU state of this instance (freed, from another instance, or never set; pass NULL for a new one)";

impl StateTable {
    pub(crate) fn insert(&mut self, state: SavedState) -> c::fmi2FMUstate {
        let p = Box::into_raw(Box::new(state));
        self.live.insert(p as usize);
        p as c::fmi2FMUstate
    }

    pub(crate) fn get(&self, p: c::fmi2FMUstate) -> Option<&SavedState> {
        if !self.live.contains(&(p as usize)) {
            return None;
        }
        // SAFETY: `p` is in `live`: it came from Box::into_raw in `insert` and is not freed.
        Some(unsafe { &*(p as *const SavedState) })
    }

    pub(crate) fn get_mut(&mut self, p: c::fmi2FMUstate) -> Option<&mut SavedState> {
        if !self.live.contains(&(p as usize)) {
            return None;
        }
        // SAFETY: as in `get`; `&mut self` makes the reference exclusive.
        Some(unsafe { &mut *(p as *mut SavedState) })
    }

    pub(crate) fn remove(&mut self, p: c::fmi2FMUstate) -> bool {
        if !self.live.remove(&(p as usize)) {
            return false;
        }
        // SAFETY: `p` was live (from Box::into_raw in `insert`); it is out of the table now, so
        // this is the only free.
        drop(unsafe { Box::from_raw(p as *mut SavedState) });
        true
    }
}

impl Drop for StateTable {
    fn drop(&mut self) {
        for p in std::mem::take(&mut self.live) {
            // SAFETY: every address in `live` came from Box::into_raw in `insert`, freed once.
            drop(unsafe { Box::from_raw(p as *mut SavedState) });
        }
    }
}

const MAGIC: u64 = 0x4c43_4948_4556_4b54; // "TKVEHICL"

impl Component {
    /// A component for the host, owned by it until fmi2FreeInstance.
    pub fn into_raw(slave: Box<dyn Slave>) -> c::fmi2Component {
        Box::into_raw(Box::new(Component {
            magic: MAGIC,
            slave,
            states: StateTable::default(),
        })) as c::fmi2Component
    }

    /// The component behind `c`, if it looks like a live one.
    ///
    /// # Safety
    /// `c` is non-null and was returned by [`Component::into_raw`]; if it has been freed, the
    /// check below only helps while the memory has not been reused.
    pub(crate) unsafe fn live<'a>(c: c::fmi2Component) -> Option<&'a mut Component> {
        let p = c as *mut Component;
        // SAFETY: per the contract `p` points to a Component (or its freed memory); a volatile
        // read keeps the check from being optimised away.
        let magic = unsafe { std::ptr::addr_of!((*p).magic).read_volatile() };
        // SAFETY: the magic says this is a live Component; the host serialises calls on an
        // instance, so this is the only reference.
        (magic == MAGIC).then(|| unsafe { &mut *p })
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown payload".to_string()
    }
}

/// The panic boundary for every call on an instance: `c` NULL gives fmi2Error (there is no
/// logger to tell), a panic gives fmi2Fatal and poisons the instance.
///
/// # Safety
/// `c` is NULL or a component returned by `fmi2Instantiate` and not yet freed, and no other
/// call on the same instance runs concurrently (the standard forbids it).
pub unsafe fn call(
    c: c::fmi2Component,
    f: Func,
    body: impl FnOnce(&mut dyn Slave) -> Status,
) -> c::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { call_with_states(c, f, |slave, _| body(slave)) }
}

/// [`call`] for the FMU-state functions, which also see the instance's table of states.
///
/// # Safety
/// As [`call`].
pub unsafe fn call_with_states(
    c: c::fmi2Component,
    f: Func,
    body: impl FnOnce(&mut dyn Slave, &mut StateTable) -> Status,
) -> c::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { call_status(c, f, body) }.to_c()
}

/// The panic boundary as a [`Status`], for either standard's shims (an fmi2Component and an
/// fmi3Instance are the same pointer).
///
/// # Safety
/// As [`call`].
pub unsafe fn call_status(
    c: c::fmi2Component,
    f: Func,
    body: impl FnOnce(&mut dyn Slave, &mut StateTable) -> Status,
) -> Status {
    if c.is_null() {
        return Status::Error;
    }
    // SAFETY: per this function's contract `c` came from Component::into_raw.
    let Some(component) = (unsafe { Component::live(c) }) else {
        return Status::Error; // freed or foreign: no logger to tell
    };
    let slave = &mut component.slave;
    let states = &mut component.states;
    match catch_unwind(AssertUnwindSafe(|| body(slave.as_mut(), states))) {
        Ok(status) => status,
        Err(payload) => {
            let message = panic_message(payload.as_ref());
            let _ = catch_unwind(AssertUnwindSafe(|| slave.poison(f, &message)));
            Status::Fatal
        }
    }
}

/// A host array of `n` elements: `Some(&[])` for `n = 0` whatever the pointer, `None` for NULL
/// (or an impossible length).
///
/// # Safety
/// A non-null `p` points to `n` initialised elements that stay valid and unchanged for `'a`.
pub unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() || n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        None
    } else {
        // SAFETY: non-null, length checked against isize::MAX, validity per the contract.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// Like [`slice()`], for an array the FMU writes.
///
/// # Safety
/// A non-null `p` points to `n` writable elements, not aliased by anything else used during `'a`.
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() || n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        None
    } else {
        // SAFETY: non-null, length checked, exclusive per the contract.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// A host C string, or `None` for NULL.
///
/// # Safety
/// A non-null `p` points to a NUL-terminated string valid for `'a`.
pub unsafe fn c_str<'a>(p: *const c_char) -> Option<&'a CStr> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-null and NUL-terminated per the contract.
        Some(unsafe { CStr::from_ptr(p) })
    }
}

/// A host array of C strings (each may be NULL).
///
/// # Safety
/// As [`slice()`] for the array, and as [`c_str`] for each non-null element.
pub unsafe fn c_str_array<'a>(p: *const c::fmi2String, n: usize) -> Option<Vec<Option<&'a CStr>>> {
    // SAFETY: forwarded contract.
    let items = unsafe { slice(p, n) }?;
    // SAFETY: forwarded contract, element by element.
    Some(items.iter().map(|&s| unsafe { c_str(s) }).collect())
}

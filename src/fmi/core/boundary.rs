//! The C boundary every standard's shims stand on: the instance handle ([`Component`]), the
//! one panic boundary ([`call`]), the pointer conversions, and the bodies that are the same in
//! both standards (freeing, debug logging, FMU-state handles). Handles are `void *`: an
//! fmi2Component and an fmi3Instance, an fmi2FMUstate and an fmi3FMUState are the same
//! pointers to the same things.
//!
//! Ownership: an instantiate function returns a `Box<Component>` leaked into the opaque handle;
//! freeing takes it back. A `Component` starts with a magic number that freeing clears, so a
//! second free or a call on a freed or foreign pointer is refused (an error status) while the
//! memory has not been reused, instead of corrupting the heap. The host owns every pointer it
//! passes (names, callbacks, arrays) and may free them after the call: the instance copies
//! what it keeps. Strings handed out by a GetString belong to the instance and live until its
//! next GetString or its freeing.
//!
//! A panic never unwinds into the host: it is caught here, logged, and poisons the instance
//! (state `Fatal`), after which every call on it is an illegal call sequence (an error and a
//! log line) and freeing still frees it.
#![allow(non_snake_case)] // the arguments keep the standards' names

use super::calling_sequence::{Func, State};
use super::instance::{SavedState, Slave};
use super::logging::Status;
use std::collections::HashSet;
use std::convert::identity;
use std::ffi::{c_char, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

// Every `catch_unwind` below would be useless: a panic would abort the host's process.
#[cfg(panic = "abort")]
compile_error!(
    "the FMI layer needs panic = \"unwind\": a panic must become a Fatal status, not abort the host"
);

/// What an instance handle points to.
#[repr(C)]
pub struct Component {
    magic: u64,
    slave: Box<dyn Slave>,
    states: StateTable,
}

/// The FMU states an instance has handed out (each handle is a leaked `Box<SavedState>`), by
/// address. A handle is dereferenced only after it is found here, so a freed, foreign or
/// made-up one is refused without reading through it. Freeing the instance frees what the host
/// did not (FMI 2.0.4, section 2.1.5: fmi2FreeInstance "frees all the allocated memory and other
/// resources that have been allocated by the functions of the FMU interface").
#[derive(Default)]
pub struct StateTable {
    live: HashSet<usize>,
}

const NULL_STATE: &str = "FMUstate is NULL";
const UNKNOWN_STATE: &str =
    "*FMUstate is not a live FMU state of this instance (freed, from another instance, or never set; pass NULL for a new one)";

impl StateTable {
    fn insert(&mut self, state: SavedState) -> *mut c_void {
        let p = Box::into_raw(Box::new(state));
        self.live.insert(p as usize);
        p as *mut c_void
    }

    fn get(&self, p: *mut c_void) -> Option<&SavedState> {
        if !self.live.contains(&(p as usize)) {
            return None;
        }
        // SAFETY: `p` is in `live`: it came from Box::into_raw in `insert` and is not freed.
        Some(unsafe { &*(p as *const SavedState) })
    }

    fn get_mut(&mut self, p: *mut c_void) -> Option<&mut SavedState> {
        if !self.live.contains(&(p as usize)) {
            return None;
        }
        // SAFETY: as in `get`; `&mut self` makes the reference exclusive.
        Some(unsafe { &mut *(p as *mut SavedState) })
    }

    fn remove(&mut self, p: *mut c_void) -> bool {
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
    /// A component for the host, owned by it until it frees the instance.
    pub fn into_raw(slave: Box<dyn Slave>) -> *mut c_void {
        Box::into_raw(Box::new(Component {
            magic: MAGIC,
            slave,
            states: StateTable::default(),
        })) as *mut c_void
    }

    /// The component behind `c`, if it looks like a live one.
    ///
    /// # Safety
    /// `c` is non-null and was returned by [`Component::into_raw`]; if it has been freed, the
    /// check below only helps while the memory has not been reused.
    unsafe fn live<'a>(c: *mut c_void) -> Option<&'a mut Component> {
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

/// The panic boundary for every call on an instance: `c` NULL (or freed, or foreign) is an
/// error (there is no logger to tell), a panic is Fatal and poisons the instance. `to_c` is the
/// standard's status mapping.
///
/// # Safety
/// `c` is NULL or a handle an instantiate function returned and not yet freed, and no other
/// call on the same instance runs concurrently (the standards forbid it).
pub unsafe fn call<T>(
    c: *mut c_void,
    f: Func,
    to_c: fn(Status) -> T,
    body: impl FnOnce(&mut dyn Slave) -> Status,
) -> T {
    // SAFETY: forwarded contract.
    to_c(unsafe { call_with_states(c, f, |slave, _| body(slave)) })
}

/// [`call`] for the FMU-state functions, which also see the instance's table of states.
///
/// # Safety
/// As [`call`].
pub unsafe fn call_with_states(
    c: *mut c_void,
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
        Err(payload) => poisoned(slave.as_mut(), f, payload),
    }
}

/// After a panic in `f`: the instance logs it and becomes unusable. Out of line, so that the
/// success path of every call keeps only what it needs in registers.
#[cold]
#[inline(never)]
fn poisoned(slave: &mut dyn Slave, f: Func, payload: Box<dyn std::any::Any + Send>) -> Status {
    let message = panic_message(payload.as_ref());
    let _ = catch_unwind(AssertUnwindSafe(|| slave.poison(f, &message)));
    Status::Fatal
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
pub unsafe fn c_str_array<'a>(p: *const *const c_char, n: usize) -> Option<Vec<Option<&'a CStr>>> {
    // SAFETY: forwarded contract.
    let items = unsafe { slice(p, n) }?;
    // SAFETY: forwarded contract, element by element.
    Some(items.iter().map(|&s| unsafe { c_str(s) }).collect())
}

// ---------------------------------------------------------------------------------------------
// The bodies both standards share

/// # Safety
/// `c` is NULL or a live instance handle; it is invalid afterwards.
pub unsafe fn free_instance(c: *mut c_void) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(|| {
        // SAFETY: `c` came from Component::into_raw; `live` refuses one already freed (while
        // its memory is not reused), so it is freed once.
        if let Some(component) = unsafe { Component::live(c) } {
            if component.slave.state() == State::IntermediateUpdate {
                // From the host's callback inside a step, which goes on with the instance
                // when the callback returns.
                component
                    .slave
                    .refuse_with(Func::FreeInstance, "the instance is not freed");
                return;
            }
            // SAFETY: `component` is live and exclusively ours; clearing the magic first makes
            // a second free a no-op.
            unsafe { std::ptr::addr_of_mut!(component.magic).write_volatile(0) };
            // SAFETY: allocated by Box::new in into_raw, not freed before (magic was set).
            drop(unsafe { Box::from_raw(component as *mut Component) });
        }
    });
}

/// # Safety
/// `c` as for every instance function; `categories` NULL or `nCategories` strings.
pub unsafe fn set_debug_logging(
    c: *mut c_void,
    loggingOn: bool,
    nCategories: usize,
    categories: *const *const c_char,
) -> Status {
    // SAFETY: host arrays per the standard; `c` per `call`'s contract.
    unsafe {
        let cats = c_str_array(categories, nCategories);
        call(c, Func::SetDebugLogging, identity, |s| {
            s.set_debug_logging(loggingOn, cats.as_deref())
        })
    }
}

// ---------------------------------------------------------------------------------------------
// FMU state (FMI 2.0.4, section 2.1.8; FMI 3.0.2, section 2.3.6)
//
// An FMU-state handle is a `Box<SavedState>` owned by the instance's StateTable; the host holds
// it until it frees the state or the instance. `*FMUstate` on entry of a get or a deserialize
// is NULL (a new state) or a live state of this instance (overwritten in place: "If on entry
// *FMUstate is not NULL ... the FMU state is overwritten"); on any error it is left as it was.

/// The state at `*p` for overwriting: `Ok(None)` for NULL (make a new one).
///
/// # Safety
/// `p` is NULL or points to a readable handle.
unsafe fn existing_state(
    states: &mut StateTable,
    p: *mut *mut c_void,
) -> Result<Option<&mut SavedState>, &'static str> {
    if p.is_null() {
        return Err(NULL_STATE);
    }
    // SAFETY: non-null and readable per the contract.
    let handle = unsafe { p.read() };
    if handle.is_null() {
        return Ok(None);
    }
    states.get_mut(handle).map(Some).ok_or(UNKNOWN_STATE)
}

/// Writes a new handle to `*p` (checked non-null by [`existing_state`]).
///
/// # Safety
/// `p` is non-null and points to a writable handle.
unsafe fn store_state(states: &mut StateTable, p: *mut *mut c_void, new: Option<SavedState>) {
    if let Some(state) = new {
        let handle = states.insert(state);
        // SAFETY: non-null and writable per the contract.
        unsafe { p.write(handle) };
    }
}

fn given_state(states: &StateTable, handle: *mut c_void) -> Result<&SavedState, &'static str> {
    if handle.is_null() {
        return Err(NULL_STATE);
    }
    states.get(handle).ok_or(
        "FMUstate is not a live FMU state of this instance (freed, from another instance, or never set)",
    )
}

/// # Safety
/// `c` as for every instance function; `FMUstate` NULL (an error) or a readable and writable
/// handle holding NULL or a state of this instance.
pub unsafe fn get_fmu_state(c: *mut c_void, FMUstate: *mut *mut c_void) -> Status {
    // SAFETY: `c` per `call`'s contract; `FMUstate` per this function's.
    unsafe {
        call_with_states(c, Func::GetFMUstate, |s, states| {
            let into = existing_state(states, FMUstate);
            match s.get_fmu_state(into) {
                Ok(new) => {
                    store_state(states, FMUstate, new);
                    Status::Ok
                }
                Err(status) => status,
            }
        })
    }
}

/// # Safety
/// `c` as for every instance function; `FMUstate` is any value (only looked up, never
/// dereferenced unless it is a live state of this instance).
pub unsafe fn set_fmu_state(c: *mut c_void, FMUstate: *mut c_void) -> Status {
    // SAFETY: `c` per `call`'s contract.
    unsafe {
        call_with_states(c, Func::SetFMUstate, |s, states| {
            s.set_fmu_state(given_state(states, FMUstate))
        })
    }
}

/// # Safety
/// `c` as for every instance function; `FMUstate` NULL (an error) or a readable and writable
/// handle. `*FMUstate` NULL is accepted and does nothing (FMI 2.0.4, section 2.1.8);
/// otherwise it must be a live state of this instance, and is set to NULL once freed.
pub unsafe fn free_fmu_state(c: *mut c_void, FMUstate: *mut *mut c_void) -> Status {
    // SAFETY: `c` per `call`'s contract; `FMUstate` per this function's.
    unsafe {
        call_with_states(c, Func::FreeFMUstate, |s, states| {
            let check = if FMUstate.is_null() {
                Err(NULL_STATE)
            } else {
                let handle = FMUstate.read();
                if handle.is_null() || states.get(handle).is_some() {
                    Ok(())
                } else {
                    Err(UNKNOWN_STATE)
                }
            };
            let status = s.free_fmu_state(check);
            if status == Status::Ok {
                let handle = FMUstate.read();
                if !handle.is_null() {
                    states.remove(handle);
                    FMUstate.write(ptr::null_mut());
                }
            }
            status
        })
    }
}

/// # Safety
/// `c` as for every instance function; `size` NULL (an error) or writable; `FMUstate` any value.
pub unsafe fn serialized_fmu_state_size(
    c: *mut c_void,
    FMUstate: *mut c_void,
    size: *mut usize,
) -> Status {
    let f = Func::SerializedFMUstateSize;
    // SAFETY: `c` per `call`'s contract; `size` NULL or writable.
    unsafe {
        call_with_states(c, f, |s, states| {
            match s.serialize_fmu_state(f, given_state(states, FMUstate)) {
                Ok(bytes) => match size.as_mut() {
                    Some(out) => {
                        *out = bytes.len();
                        s.trace_call(f, &format!("{} bytes", bytes.len()));
                        Status::Ok
                    }
                    None => s.fail(f, "size is NULL"),
                },
                Err(status) => status,
            }
        })
    }
}

/// # Safety
/// `c` as for every instance function; `serializedState` NULL (an error) or `size` writable
/// bytes; `FMUstate` any value.
pub unsafe fn serialize_fmu_state(
    c: *mut c_void,
    FMUstate: *mut c_void,
    serializedState: *mut u8,
    size: usize,
) -> Status {
    let f = Func::SerializeFMUstate;
    // SAFETY: `c` per `call`'s contract; the buffer per this function's.
    unsafe {
        let buffer = slice_mut(serializedState, size);
        call_with_states(c, f, |s, states| {
            match s.serialize_fmu_state(f, given_state(states, FMUstate)) {
                Ok(bytes) => match buffer {
                    Some(out) if out.len() >= bytes.len() => {
                        out[..bytes.len()].copy_from_slice(&bytes);
                        out[bytes.len()..].fill(0);
                        s.trace_call(f, &format!("{} bytes", bytes.len()));
                        Status::Ok
                    }
                    Some(out) => s.fail(
                        f,
                        &format!(
                            "size = {} is too small: the serialized state has {} bytes ({})",
                            out.len(),
                            bytes.len(),
                            s.standard().name(Func::SerializedFMUstateSize)
                        ),
                    ),
                    None => s.fail(f, "serializedState is NULL with size > 0"),
                },
                Err(status) => status,
            }
        })
    }
}

/// # Safety
/// `c` as for every instance function; `serializedState` NULL or `size` readable bytes;
/// `FMUstate` as for [`get_fmu_state`].
pub unsafe fn deserialize_fmu_state(
    c: *mut c_void,
    serializedState: *const u8,
    size: usize,
    FMUstate: *mut *mut c_void,
) -> Status {
    // SAFETY: `c` per `call`'s contract; the buffer and `FMUstate` per this function's.
    unsafe {
        let bytes = slice(serializedState, size);
        call_with_states(c, Func::DeSerializeFMUstate, |s, states| {
            let into = existing_state(states, FMUstate);
            match s.deserialize_fmu_state(bytes, into) {
                Ok(new) => {
                    store_state(states, FMUstate, new);
                    Status::Ok
                }
                Err(status) => status,
            }
        })
    }
}

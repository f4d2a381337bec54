//! The C ABI: thin `extern "C"` shims over [`Slave`], one panic boundary, and nothing else.
//!
//! Ownership: `fmi2Instantiate` returns a `Box<Component>` leaked into the opaque
//! `fmi2Component`; `fmi2FreeInstance` takes it back. A `Component` starts with a magic number
//! that fmi2FreeInstance clears, so a second free or a call on a freed or foreign pointer is
//! refused (fmi2Error) while the memory has not been reused, instead of corrupting the heap. The host owns every pointer it passes
//! (names, callbacks, arrays) and may free them after the call: the instance copies what it
//! keeps. Strings handed out by `fmi2GetString` belong to the instance and live until its next
//! `fmi2GetString` or `fmi2FreeInstance`.
//!
//! Each shim checks its signature against `fmi-sys`'s typedef at compile time. A panic never
//! unwinds into the host: it is caught here, logged, and poisons the instance (state `fatal`),
//! after which every call on it is an illegal call sequence (fmi2Error + a log line) and
//! `fmi2FreeInstance` still frees it.
#![allow(non_snake_case)]

use super::calling_sequence::Func;
use super::guid;
use super::instance::{SavedState, Slave};
use super::logging::{log_without_instance, Logger};
use super::model::Context;
use super::resource_location::resource_path;
use fmi_sys::fmi2 as c;
use std::collections::HashSet;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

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
struct StateTable {
    live: HashSet<usize>,
}

const NULL_STATE: &str = "FMUstate is NULL";
const UNKNOWN_STATE: &str =
    "*FMUstate is not a live FMU state of this instance (freed, from another instance, or never set; pass NULL for a new one)";

impl StateTable {
    fn insert(&mut self, state: SavedState) -> c::fmi2FMUstate {
        let p = Box::into_raw(Box::new(state));
        self.live.insert(p as usize);
        p as c::fmi2FMUstate
    }

    fn get(&self, p: c::fmi2FMUstate) -> Option<&SavedState> {
        if !self.live.contains(&(p as usize)) {
            return None;
        }
        // SAFETY: `p` is in `live`: it came from Box::into_raw in `insert` and is not freed.
        Some(unsafe { &*(p as *const SavedState) })
    }

    fn get_mut(&mut self, p: c::fmi2FMUstate) -> Option<&mut SavedState> {
        if !self.live.contains(&(p as usize)) {
            return None;
        }
        // SAFETY: as in `get`; `&mut self` makes the reference exclusive.
        Some(unsafe { &mut *(p as *mut SavedState) })
    }

    fn remove(&mut self, p: c::fmi2FMUstate) -> bool {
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
    unsafe fn live<'a>(c: c::fmi2Component) -> Option<&'a mut Component> {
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
unsafe fn call(
    c: c::fmi2Component,
    f: Func,
    body: impl FnOnce(&mut dyn Slave) -> super::logging::Status,
) -> c::fmi2Status {
    // SAFETY: forwarded contract.
    unsafe { call_with_states(c, f, |slave, _| body(slave)) }
}

/// [`call`] for the FMU-state functions, which also see the instance's table of states.
///
/// # Safety
/// As [`call`].
unsafe fn call_with_states(
    c: c::fmi2Component,
    f: Func,
    body: impl FnOnce(&mut dyn Slave, &mut StateTable) -> super::logging::Status,
) -> c::fmi2Status {
    if c.is_null() {
        return c::fmi2Status_fmi2Error;
    }
    // SAFETY: per this function's contract `c` came from Component::into_raw.
    let Some(component) = (unsafe { Component::live(c) }) else {
        return c::fmi2Status_fmi2Error; // freed or foreign: no logger to tell
    };
    let slave = &mut component.slave;
    let states = &mut component.states;
    match catch_unwind(AssertUnwindSafe(|| body(slave.as_mut(), states))) {
        Ok(status) => status.to_c(),
        Err(payload) => {
            let message = panic_message(payload.as_ref());
            let _ = catch_unwind(AssertUnwindSafe(|| slave.poison(f, &message)));
            c::fmi2Status_fmi2Fatal
        }
    }
}

/// A host array of `n` elements: `Some(&[])` for `n = 0` whatever the pointer, `None` for NULL
/// (or an impossible length).
///
/// # Safety
/// A non-null `p` points to `n` initialised elements that stay valid and unchanged for `'a`.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() || n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        None
    } else {
        // SAFETY: non-null, length checked against isize::MAX, validity per the contract.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// Like [`slice`], for an array the FMU writes.
///
/// # Safety
/// A non-null `p` points to `n` writable elements, not aliased by anything else used during `'a`.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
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
unsafe fn c_str<'a>(p: *const c_char) -> Option<&'a CStr> {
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
/// As [`slice`] for the array, and as [`c_str`] for each non-null element.
unsafe fn c_str_array<'a>(p: *const c::fmi2String, n: usize) -> Option<Vec<Option<&'a CStr>>> {
    // SAFETY: forwarded contract.
    let items = unsafe { slice(p, n) }?;
    // SAFETY: forwarded contract, element by element.
    Some(items.iter().map(|&s| unsafe { c_str(s) }).collect())
}

// ---------------------------------------------------------------------------------------------
// Platform queries

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c::fmi2TypesPlatform.as_ptr() as *const c_char
}
const _: c::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c::fmi2Version.as_ptr() as *const c_char
}
const _: c::fmi2GetVersionTYPE = Some(fmi2GetVersion);

// ---------------------------------------------------------------------------------------------
// Creation and destruction

/// # Safety
/// Arguments as in FMI 2.0.4, section 2.1.5: each string NULL or NUL-terminated, `functions`
/// NULL or a valid callbacks struct (copied here; the host may free it afterwards).
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: c::fmi2String,
    fmuType: c::fmi2Type,
    fmuGUID: c::fmi2String,
    fmuResourceLocation: c::fmi2String,
    functions: *const c::fmi2CallbackFunctions,
    visible: c::fmi2Boolean,
    loggingOn: c::fmi2Boolean,
) -> c::fmi2Component {
    let _ = visible; // no user interface to show
    let result = catch_unwind(|| {
        if functions.is_null() {
            return ptr::null_mut(); // no logger to say why
        }
        // SAFETY: non-null, and points to an fmi2CallbackFunctions per the contract; copied.
        let callbacks: c::fmi2CallbackFunctions = unsafe { *functions };
        let env = callbacks.componentEnvironment;
        let fail = |name: &str, message: &str| {
            log_without_instance(
                callbacks.logger,
                env,
                name,
                &format!("fmi2Instantiate: {message}"),
            );
            ptr::null_mut()
        };
        // SAFETY: NULL or NUL-terminated, per the contract.
        let Some(name) = (unsafe { c_str(instanceName) }) else {
            return fail("", "instanceName is NULL");
        };
        let name = name.to_string_lossy().into_owned();
        if fmuType != c::fmi2Type_fmi2CoSimulation {
            return fail(
                &name,
                &format!("fmuType = {fmuType}: this FMU implements Co-Simulation (fmi2CoSimulation = 1) only"),
            );
        }
        // SAFETY: as above.
        let Some(given) = (unsafe { c_str(fmuGUID) }) else {
            return fail(&name, "fmuGUID is NULL");
        };
        let given = given.to_string_lossy();
        let Some(entry) = crate::fmus::REGISTRY
            .iter()
            .find(|e| guid::guid(e.model_identifier) == given)
        else {
            let expected: Vec<String> = crate::fmus::REGISTRY
                .iter()
                .map(|e| format!("{} {}", e.model_identifier, guid::guid(e.model_identifier)))
                .collect();
            return fail(
                &name,
                &format!(
                    "GUID {given} is not this binary's (it implements {}); modelDescription.xml and binary do not belong together",
                    expected.join(", ")
                ),
            );
        };
        // SAFETY: as above.
        let location =
            unsafe { c_str(fmuResourceLocation) }.map(|s| s.to_string_lossy().into_owned());
        let context = Context {
            resources: resource_path(location.as_deref()),
        };
        let logger = Logger::new(callbacks.logger, env, &name, loggingOn != 0);
        Component::into_raw((entry.create)(context, logger, loggingOn != 0))
    });
    result.unwrap_or(ptr::null_mut())
}
const _: c::fmi2InstantiateTYPE = Some(fmi2Instantiate);

/// # Safety
/// `c` is NULL or a live component from `fmi2Instantiate`; it is invalid afterwards.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: c::fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(|| {
        // SAFETY: `c` came from Component::into_raw; `live` refuses one already freed (while
        // its memory is not reused), so it is freed once.
        if let Some(component) = unsafe { Component::live(c) } {
            // SAFETY: `component` is live and exclusively ours; clearing the magic first makes
            // a second fmi2FreeInstance a no-op.
            unsafe { std::ptr::addr_of_mut!(component.magic).write_volatile(0) };
            // SAFETY: allocated by Box::new in into_raw, not freed before (magic was set).
            drop(unsafe { Box::from_raw(component as *mut Component) });
        }
    });
}
const _: c::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);

/// # Safety
/// `c` as for every instance function; `categories` NULL or `nCategories` strings.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: c::fmi2Component,
    loggingOn: c::fmi2Boolean,
    nCategories: usize,
    categories: *const c::fmi2String,
) -> c::fmi2Status {
    // SAFETY: host arrays per the standard; `c` per `call`'s contract.
    unsafe {
        let cats = c_str_array(categories, nCategories);
        call(c, Func::SetDebugLogging, |s| {
            s.set_debug_logging(loggingOn != 0, cats.as_deref())
        })
    }
}
const _: c::fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);

// ---------------------------------------------------------------------------------------------
// Initialisation, termination, reset

/// # Safety
/// `c` as for every instance function.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: c::fmi2Component,
    toleranceDefined: c::fmi2Boolean,
    tolerance: c::fmi2Real,
    startTime: c::fmi2Real,
    stopTimeDefined: c::fmi2Boolean,
    stopTime: c::fmi2Real,
) -> c::fmi2Status {
    let tol = (toleranceDefined != 0).then_some(tolerance);
    let stop = (stopTimeDefined != 0).then_some(stopTime);
    // SAFETY: `c` per `call`'s contract.
    unsafe {
        call(c, Func::SetupExperiment, |s| {
            s.setup_experiment(tol, startTime, stop)
        })
    }
}
const _: c::fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);

/// # Safety
/// `c` as for every instance function.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: c::fmi2Component) -> c::fmi2Status {
    // SAFETY: `c` per `call`'s contract.
    unsafe {
        call(c, Func::EnterInitializationMode, |s| {
            s.enter_initialization_mode()
        })
    }
}
const _: c::fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);

/// # Safety
/// `c` as for every instance function.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: c::fmi2Component) -> c::fmi2Status {
    // SAFETY: `c` per `call`'s contract.
    unsafe {
        call(c, Func::ExitInitializationMode, |s| {
            s.exit_initialization_mode()
        })
    }
}
const _: c::fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);

/// # Safety
/// `c` as for every instance function.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: c::fmi2Component) -> c::fmi2Status {
    // SAFETY: `c` per `call`'s contract.
    unsafe { call(c, Func::Terminate, |s| s.terminate()) }
}
const _: c::fmi2TerminateTYPE = Some(fmi2Terminate);

/// # Safety
/// `c` as for every instance function.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: c::fmi2Component) -> c::fmi2Status {
    // SAFETY: `c` per `call`'s contract.
    unsafe { call(c, Func::Reset, |s| s.reset()) }
}
const _: c::fmi2ResetTYPE = Some(fmi2Reset);

// ---------------------------------------------------------------------------------------------
// Getting and setting values

/// # Safety
/// `c` as for every instance function; `vr` and `value` NULL or `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: c::fmi2Component,
    vr: *const c::fmi2ValueReference,
    nvr: usize,
    value: *mut c::fmi2Real,
) -> c::fmi2Status {
    // SAFETY: host arrays of nvr elements per the standard; `c` per `call`'s contract.
    unsafe {
        let (vr, out) = (slice(vr, nvr), slice_mut(value, nvr));
        call(c, Func::GetReal, |s| s.get_real(vr, out))
    }
}
const _: c::fmi2GetRealTYPE = Some(fmi2GetReal);

/// # Safety
/// As [`fmi2GetReal`].
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: c::fmi2Component,
    vr: *const c::fmi2ValueReference,
    nvr: usize,
    value: *mut c::fmi2Integer,
) -> c::fmi2Status {
    // SAFETY: as in fmi2GetReal.
    unsafe {
        let (vr, out) = (slice(vr, nvr), slice_mut(value, nvr));
        call(c, Func::GetInteger, |s| s.get_integer(vr, out))
    }
}
const _: c::fmi2GetIntegerTYPE = Some(fmi2GetInteger);

/// # Safety
/// As [`fmi2GetReal`].
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: c::fmi2Component,
    vr: *const c::fmi2ValueReference,
    nvr: usize,
    value: *mut c::fmi2Boolean,
) -> c::fmi2Status {
    // SAFETY: as in fmi2GetReal.
    unsafe {
        let (vr, out) = (slice(vr, nvr), slice_mut(value, nvr));
        call(c, Func::GetBoolean, |s| s.get_boolean(vr, out))
    }
}
const _: c::fmi2GetBooleanTYPE = Some(fmi2GetBoolean);

/// # Safety
/// As [`fmi2GetReal`]; the strings written stay valid until the next fmi2GetString call.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: c::fmi2Component,
    vr: *const c::fmi2ValueReference,
    nvr: usize,
    value: *mut c::fmi2String,
) -> c::fmi2Status {
    // SAFETY: as in fmi2GetReal.
    unsafe {
        let (vr, out) = (slice(vr, nvr), slice_mut(value, nvr));
        call(c, Func::GetString, |s| s.get_string(vr, out))
    }
}
const _: c::fmi2GetStringTYPE = Some(fmi2GetString);

/// # Safety
/// As [`fmi2GetReal`].
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: c::fmi2Component,
    vr: *const c::fmi2ValueReference,
    nvr: usize,
    value: *const c::fmi2Real,
) -> c::fmi2Status {
    // SAFETY: as in fmi2GetReal.
    unsafe {
        let (vr, values) = (slice(vr, nvr), slice(value, nvr));
        call(c, Func::SetReal, |s| s.set_real(vr, values))
    }
}
const _: c::fmi2SetRealTYPE = Some(fmi2SetReal);

/// # Safety
/// As [`fmi2GetReal`].
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: c::fmi2Component,
    vr: *const c::fmi2ValueReference,
    nvr: usize,
    value: *const c::fmi2Integer,
) -> c::fmi2Status {
    // SAFETY: as in fmi2GetReal.
    unsafe {
        let (vr, values) = (slice(vr, nvr), slice(value, nvr));
        call(c, Func::SetInteger, |s| s.set_integer(vr, values))
    }
}
const _: c::fmi2SetIntegerTYPE = Some(fmi2SetInteger);

/// # Safety
/// As [`fmi2GetReal`].
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: c::fmi2Component,
    vr: *const c::fmi2ValueReference,
    nvr: usize,
    value: *const c::fmi2Boolean,
) -> c::fmi2Status {
    // SAFETY: as in fmi2GetReal.
    unsafe {
        let (vr, values) = (slice(vr, nvr), slice(value, nvr));
        call(c, Func::SetBoolean, |s| s.set_boolean(vr, values))
    }
}
const _: c::fmi2SetBooleanTYPE = Some(fmi2SetBoolean);

/// # Safety
/// As [`fmi2GetReal`]; each string NULL (an error) or NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: c::fmi2Component,
    vr: *const c::fmi2ValueReference,
    nvr: usize,
    value: *const c::fmi2String,
) -> c::fmi2Status {
    // SAFETY: as in fmi2GetReal, plus NUL-terminated strings.
    unsafe {
        let (vr, values) = (slice(vr, nvr), c_str_array(value, nvr));
        call(c, Func::SetString, |s| s.set_string(vr, values.as_deref()))
    }
}
const _: c::fmi2SetStringTYPE = Some(fmi2SetString);

// ---------------------------------------------------------------------------------------------
// FMU state (FMI 2.0.4, section 2.1.8)
//
// An `fmi2FMUstate` is a `Box<SavedState>` owned by the instance's StateTable; the host holds
// the handle until fmi2FreeFMUstate or fmi2FreeInstance. `*FMUstate` on entry of
// fmi2GetFMUstate / fmi2DeSerializeFMUstate is NULL (a new state) or a live state of this
// instance (overwritten in place: "If on entry *FMUstate is not NULL ... the FMU state is
// overwritten"); on any error it is left as it was.

/// The state at `*p` for overwriting: `Ok(None)` for NULL (make a new one).
///
/// # Safety
/// `p` is NULL or points to a readable `fmi2FMUstate`.
unsafe fn existing_state(
    states: &mut StateTable,
    p: *mut c::fmi2FMUstate,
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
/// `p` is non-null and points to a writable `fmi2FMUstate`.
unsafe fn store_state(states: &mut StateTable, p: *mut c::fmi2FMUstate, new: Option<SavedState>) {
    if let Some(state) = new {
        let handle = states.insert(state);
        // SAFETY: non-null and writable per the contract.
        unsafe { p.write(handle) };
    }
}

fn given_state(states: &StateTable, handle: c::fmi2FMUstate) -> Result<&SavedState, &'static str> {
    if handle.is_null() {
        return Err(NULL_STATE);
    }
    states.get(handle).ok_or(
        "FMUstate is not a live FMU state of this instance (freed, from another instance, or never set)",
    )
}

/// # Safety
/// `c` as for every instance function; `FMUstate` NULL (an error) or a readable and writable
/// `fmi2FMUstate` holding NULL or a state of this instance.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: c::fmi2Component,
    FMUstate: *mut c::fmi2FMUstate,
) -> c::fmi2Status {
    // SAFETY: `c` per `call`'s contract; `FMUstate` per this function's.
    unsafe {
        call_with_states(c, Func::GetFMUstate, |s, states| {
            let into = existing_state(states, FMUstate);
            match s.get_fmu_state(into) {
                Ok(new) => {
                    store_state(states, FMUstate, new);
                    super::logging::Status::Ok
                }
                Err(status) => status,
            }
        })
    }
}
const _: c::fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);

/// # Safety
/// `c` as for every instance function; `FMUstate` is any value (only looked up, never
/// dereferenced unless it is a live state of this instance).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(
    c: c::fmi2Component,
    FMUstate: c::fmi2FMUstate,
) -> c::fmi2Status {
    // SAFETY: `c` per `call`'s contract.
    unsafe {
        call_with_states(c, Func::SetFMUstate, |s, states| {
            s.set_fmu_state(given_state(states, FMUstate))
        })
    }
}
const _: c::fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);

/// # Safety
/// `c` as for every instance function; `FMUstate` NULL (an error) or a readable and writable
/// `fmi2FMUstate`. `*FMUstate` NULL is accepted and does nothing (FMI 2.0.4, section 2.1.8);
/// otherwise it must be a live state of this instance, and is set to NULL once freed.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: c::fmi2Component,
    FMUstate: *mut c::fmi2FMUstate,
) -> c::fmi2Status {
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
            if status == super::logging::Status::Ok {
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
const _: c::fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);

/// # Safety
/// `c` as for every instance function; `size` NULL (an error) or writable; `FMUstate` any value.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: c::fmi2Component,
    FMUstate: c::fmi2FMUstate,
    size: *mut usize,
) -> c::fmi2Status {
    let f = Func::SerializedFMUstateSize;
    // SAFETY: `c` per `call`'s contract; `size` NULL or writable.
    unsafe {
        call_with_states(c, f, |s, states| {
            match s.serialize_fmu_state(f, given_state(states, FMUstate)) {
                Ok(bytes) => match size.as_mut() {
                    Some(out) => {
                        *out = bytes.len();
                        super::logging::Status::Ok
                    }
                    None => s.fail(f, "size is NULL"),
                },
                Err(status) => status,
            }
        })
    }
}
const _: c::fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);

/// # Safety
/// `c` as for every instance function; `serializedState` NULL (an error) or `size` writable
/// bytes; `FMUstate` any value.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: c::fmi2Component,
    FMUstate: c::fmi2FMUstate,
    serializedState: *mut c::fmi2Byte,
    size: usize,
) -> c::fmi2Status {
    let f = Func::SerializeFMUstate;
    // SAFETY: `c` per `call`'s contract; the buffer per this function's.
    unsafe {
        let buffer = slice_mut(serializedState as *mut u8, size);
        call_with_states(c, f, |s, states| {
            match s.serialize_fmu_state(f, given_state(states, FMUstate)) {
                Ok(bytes) => match buffer {
                    Some(out) if out.len() >= bytes.len() => {
                        out[..bytes.len()].copy_from_slice(&bytes);
                        out[bytes.len()..].fill(0);
                        super::logging::Status::Ok
                    }
                    Some(out) => s.fail(
                        f,
                        &format!(
                            "size = {} is too small: the serialized state has {} bytes (fmi2SerializedFMUstateSize)",
                            out.len(),
                            bytes.len()
                        ),
                    ),
                    None => s.fail(f, "serializedState is NULL with size > 0"),
                },
                Err(status) => status,
            }
        })
    }
}
const _: c::fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);

/// # Safety
/// `c` as for every instance function; `serializedState` NULL or `size` readable bytes;
/// `FMUstate` as for [`fmi2GetFMUstate`].
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: c::fmi2Component,
    serializedState: *const c::fmi2Byte,
    size: usize,
    FMUstate: *mut c::fmi2FMUstate,
) -> c::fmi2Status {
    // SAFETY: `c` per `call`'s contract; the buffer and `FMUstate` per this function's.
    unsafe {
        let bytes = slice(serializedState as *const u8, size);
        call_with_states(c, Func::DeSerializeFMUstate, |s, states| {
            let into = existing_state(states, FMUstate);
            match s.deserialize_fmu_state(bytes, into) {
                Ok(new) => {
                    store_state(states, FMUstate, new);
                    super::logging::Status::Ok
                }
                Err(status) => status,
            }
        })
    }
}
const _: c::fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);

// ---------------------------------------------------------------------------------------------
// Directional derivatives: not supported (providesDirectionalDerivative is false)

/// # Safety
/// `c` as for every instance function (the other arguments are not touched).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: c::fmi2Component,
    _vUnknown_ref: *const c::fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const c::fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const c::fmi2Real,
    _dvUnknown: *mut c::fmi2Real,
) -> c::fmi2Status {
    // SAFETY: `c` per `call`'s contract.
    unsafe {
        call(c, Func::GetDirectionalDerivative, |s| {
            s.unsupported(
                Func::GetDirectionalDerivative,
                "providesDirectionalDerivative is false",
            )
        })
    }
}
const _: c::fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);

// ---------------------------------------------------------------------------------------------
// Co-Simulation

/// # Safety
/// `c` as for every instance function (the other arguments are not touched).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: c::fmi2Component,
    _vr: *const c::fmi2ValueReference,
    _nvr: usize,
    _order: *const c::fmi2Integer,
    _value: *const c::fmi2Real,
) -> c::fmi2Status {
    // SAFETY: `c` per `call`'s contract.
    unsafe {
        call(c, Func::SetRealInputDerivatives, |s| {
            s.unsupported(
                Func::SetRealInputDerivatives,
                "canInterpolateInputs is false: inputs are held constant over a step",
            )
        })
    }
}
const _: c::fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);

/// # Safety
/// `c` as for every instance function (the other arguments are not touched).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: c::fmi2Component,
    _vr: *const c::fmi2ValueReference,
    _nvr: usize,
    _order: *const c::fmi2Integer,
    _value: *mut c::fmi2Real,
) -> c::fmi2Status {
    // SAFETY: `c` per `call`'s contract.
    unsafe {
        call(c, Func::GetRealOutputDerivatives, |s| {
            s.unsupported(
                Func::GetRealOutputDerivatives,
                "maxOutputDerivativeOrder is 0",
            )
        })
    }
}
const _: c::fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);

/// # Safety
/// `c` as for every instance function.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: c::fmi2Component,
    currentCommunicationPoint: c::fmi2Real,
    communicationStepSize: c::fmi2Real,
    noSetFMUStatePriorToCurrentPoint: c::fmi2Boolean,
) -> c::fmi2Status {
    // SAFETY: `c` per `call`'s contract.
    unsafe {
        call(c, Func::DoStep, |s| {
            s.do_step(
                currentCommunicationPoint,
                communicationStepSize,
                noSetFMUStatePriorToCurrentPoint != 0,
            )
        })
    }
}
const _: c::fmi2DoStepTYPE = Some(fmi2DoStep);

/// # Safety
/// `c` as for every instance function.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: c::fmi2Component) -> c::fmi2Status {
    // SAFETY: `c` per `call`'s contract.
    unsafe { call(c, Func::CancelStep, |s| s.cancel_step()) }
}
const _: c::fmi2CancelStepTYPE = Some(fmi2CancelStep);

/// # Safety
/// `c` as for every instance function; `value` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: c::fmi2Component,
    s: c::fmi2StatusKind,
    value: *mut c::fmi2Status,
) -> c::fmi2Status {
    // SAFETY: `value` NULL or a writable fmi2Status per the standard; `c` per `call`.
    unsafe {
        let out = value.as_mut();
        call(c, Func::GetStatus, |i| i.get_status(s, out))
    }
}
const _: c::fmi2GetStatusTYPE = Some(fmi2GetStatus);

/// # Safety
/// As [`fmi2GetStatus`].
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: c::fmi2Component,
    s: c::fmi2StatusKind,
    value: *mut c::fmi2Real,
) -> c::fmi2Status {
    // SAFETY: as in fmi2GetStatus.
    unsafe {
        let out = value.as_mut();
        call(c, Func::GetRealStatus, |i| i.get_real_status(s, out))
    }
}
const _: c::fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);

/// # Safety
/// As [`fmi2GetStatus`].
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: c::fmi2Component,
    s: c::fmi2StatusKind,
    value: *mut c::fmi2Integer,
) -> c::fmi2Status {
    // SAFETY: as in fmi2GetStatus.
    unsafe {
        let out = value.as_mut();
        call(c, Func::GetIntegerStatus, |i| i.get_integer_status(s, out))
    }
}
const _: c::fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);

/// # Safety
/// As [`fmi2GetStatus`].
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: c::fmi2Component,
    s: c::fmi2StatusKind,
    value: *mut c::fmi2Boolean,
) -> c::fmi2Status {
    // SAFETY: as in fmi2GetStatus.
    unsafe {
        let out = value.as_mut();
        call(c, Func::GetBooleanStatus, |i| i.get_boolean_status(s, out))
    }
}
const _: c::fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);

/// # Safety
/// As [`fmi2GetStatus`].
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: c::fmi2Component,
    s: c::fmi2StatusKind,
    value: *mut c::fmi2String,
) -> c::fmi2Status {
    // SAFETY: as in fmi2GetStatus.
    unsafe {
        let out = value.as_mut();
        call(c, Func::GetStringStatus, |i| i.get_string_status(s, out))
    }
}
const _: c::fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);

//! FMI 3.0 Intermediate Update Mode through the C API, as a C host uses it: the host's
//! callback re-enters the instance it is called from (fmi3GetFloat64, fmi3SetFloat64 on the same
//! handle) inside fmi3DoStep, and a call the mode does not allow (fmi3FreeInstance among them) is
//! refused with one line, leaving an instance that a reset makes usable again.
mod common;
mod fmi3_host;

use common::tracked_vehicle;
use fmi3_host::{log_message, Lines, ERROR, OK};
use fmi_sys::fmi3 as c;
use std::cell::{Cell, RefCell};
use std::ffi::{c_void, CString};
use tracked_vehicle::ffi::*;

/// What the host does in its callback.
#[derive(Clone, Copy, PartialEq)]
enum Action {
    /// Gets `u`, and at the first call sets `omegaLeft` to 40.
    GetAndSet,
    /// Frees the instance (not allowed there).
    Free,
}

/// The instance environment: the log lines first (what `log_message` reads through it).
#[repr(C)]
struct Env {
    lines: Lines,
    instance: Cell<c::fmi3Instance>,
    action: Cell<Action>,
    vrs: (u32, u32),
    /// (time, u there, status of the calls there)
    seen: RefCell<Vec<(f64, f64, c::fmi3Status)>>,
}

/// The host's fmi3IntermediateUpdateCallback.
///
/// # Safety
/// `env` is a live `&Env` whose instance is the one calling.
unsafe extern "C" fn intermediate_update(
    env: c::fmi3InstanceEnvironment,
    t: c::fmi3Float64,
    set_requested: c::fmi3Boolean,
    get_allowed: c::fmi3Boolean,
    step_finished: c::fmi3Boolean,
    can_return_early: c::fmi3Boolean,
    _early_return_requested: *mut c::fmi3Boolean,
    _early_return_time: *mut c::fmi3Float64,
) {
    assert!(set_requested && get_allowed && step_finished && !can_return_early);
    // SAFETY: per the contract.
    let env = unsafe { &*(env as *const Env) };
    let instance = env.instance.get();
    let status = match env.action.get() {
        Action::GetAndSet => {
            let mut u = f64::NAN;
            // SAFETY: the instance calling us; arrays of one element.
            let got = unsafe { fmi3GetFloat64(instance, &env.vrs.0, 1, &mut u, 1) };
            let first = env.seen.borrow().is_empty();
            let set = if first {
                // SAFETY: as above.
                unsafe { fmi3SetFloat64(instance, &env.vrs.1, 1, &40.0, 1) }
            } else {
                OK
            };
            env.seen.borrow_mut().push((t, u, got.max(set)));
            return;
        }
        // SAFETY: the instance calling us, which must refuse.
        Action::Free => unsafe {
            fmi3FreeInstance(instance);
            OK
        },
    };
    env.seen.borrow_mut().push((t, f64::NAN, status));
}

/// A TrackedVehicle Co-Simulation instance with the callback, `u` and `omegaLeft` required,
/// started at u = 6 m/s.
fn instantiate(env: &Env) -> c::fmi3Instance {
    let name = CString::new("intermediate").unwrap();
    let token = CString::new(tracked_vehicle().guid.clone()).unwrap();
    let required = [env.vrs.0, env.vrs.1];
    // SAFETY: NUL-terminated strings and an array that outlive the call; `env` outlives the
    // instance.
    let c = unsafe {
        fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            false,
            false,
            required.as_ptr(),
            required.len(),
            env as *const Env as *mut c_void,
            Some(log_message),
            Some(intermediate_update),
        )
    };
    assert!(!c.is_null(), "{:?}", env.lines.lock().unwrap());
    env.instance.set(c);
    initialize(c, env);
    c
}

fn initialize(c: c::fmi3Instance, env: &Env) {
    let u = tracked_vehicle().vr("u");
    // SAFETY: `c` is live; arrays of one element.
    unsafe {
        assert_eq!(
            fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
            OK
        );
        assert_eq!(fmi3SetFloat64(c, &u, 1, &6.0, 1), OK);
        assert_eq!(fmi3ExitInitializationMode(c), OK, "{:?}", env.lines);
    }
}

fn step(c: c::fmi3Instance, t: f64, h: f64) -> (c::fmi3Status, f64) {
    let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
    // SAFETY: `c` is live; writable out-arguments.
    let s = unsafe {
        fmi3DoStep(
            c,
            t,
            h,
            true,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        )
    };
    assert!(!event && !terminate && !early);
    (s, last)
}

fn env(action: Action) -> Env {
    let m = tracked_vehicle();
    Env {
        lines: Lines::default(),
        instance: Cell::new(std::ptr::null_mut()),
        action: Cell::new(action),
        vrs: (m.vr("u"), m.vr("omegaLeft")),
        seen: RefCell::default(),
    }
}

#[test]
fn the_callback_gets_and_sets_through_the_same_handle_inside_the_step() {
    let env = env(Action::GetAndSet);
    let c = instantiate(&env);
    let (status, last) = step(c, 0.0, 1.0);
    assert_eq!(status, OK, "{:?}", env.lines);
    assert_eq!(last, 1.0);
    let seen = env.seen.borrow().clone();
    assert!(seen.len() >= 3, "{seen:?}");
    for (i, &(t, u, s)) in seen.iter().enumerate() {
        assert_eq!(s, OK, "{:?}", env.lines);
        assert!(0.0 < t && t < 1.0 && u.is_finite(), "{seen:?}");
        if i > 0 {
            assert!(t > seen[i - 1].0, "{seen:?}");
        }
    }
    // The input set at the first intermediate point is the instance's from there on.
    let mut omega = f64::NAN;
    // SAFETY: `c` is live; arrays of one element.
    unsafe {
        assert_eq!(fmi3GetFloat64(c, &env.vrs.1, 1, &mut omega, 1), OK);
        fmi3FreeInstance(c);
    }
    assert_eq!(omega, 40.0);
    assert!(env.lines.lock().unwrap().is_empty());
}

#[test]
fn freeing_from_the_callback_is_refused_and_a_reset_makes_the_instance_usable() {
    let env = env(Action::Free);
    let c = instantiate(&env);
    let (status, last) = step(c, 0.0, 1.0);
    assert_eq!(status, ERROR);
    let seen = env.seen.borrow().clone();
    assert_eq!(seen.len(), 1, "{seen:?}");
    // lastSuccessfulTime and the FMU's time: the intermediate point where the error came.
    assert_eq!(last, seen[0].0);
    let lines = std::mem::take(&mut *env.lines.lock().unwrap());
    assert_eq!(lines.len(), 2, "{lines:#?}");
    assert!(lines.iter().all(|l| l.0 == ERROR), "{lines:#?}");
    for part in ["fmi3FreeInstance", "Intermediate Update Mode", "not freed"] {
        assert!(lines[0].2.contains(part), "{part}: {lines:#?}");
    }
    assert!(lines[1].2.contains("fmi3DoStep"), "{lines:#?}");
    env.action.set(Action::GetAndSet);
    // SAFETY: `c` is live (the free was refused).
    unsafe {
        assert_eq!(fmi3Reset(c), OK);
    }
    initialize(c, &env);
    assert_eq!(step(c, 0.0, 0.5).0, OK, "{:?}", env.lines);
    // SAFETY: `c` is live; freed once.
    unsafe { fmi3FreeInstance(c) };
}

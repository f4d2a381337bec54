//! No heap allocation in `fmi2DoStep` (issue 7, point 5).
//!
//! A counting `#[global_allocator]` wraps the system allocator; it counts only on the thread
//! that switched counting on (the test harness allocates on its own threads). Each test
//! instantiates through the exported C functions, called as Rust functions (they are the
//! library's `pub unsafe extern "C"` symbols in `src/fmi/ffi.rs`), takes the first step
//! uncounted, then counts over many communication steps and asserts zero.
//!
//! Allocation is allowed where the FMU has something to say: a lift-off event or a status
//! message is formatted and logged (that path allocates, and is not exercised here), and so is
//! anything with logging switched on (`logAll` formats every call).
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::CString;

use fmi_sys::fmi2 as c;
use tracked_vehicle::ffi::*;
use tracked_vehicle::fmi::model::FmuModel;
use tracked_vehicle::fmus::tracked_vehicle::TrackedVehicle;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

fn note() {
    // try_with: the thread-locals may be gone while a thread shuts down.
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            let _ = COUNT.try_with(|n| n.set(n.get() + 1));
        }
    });
}

// SAFETY: forwards every call to the system allocator unchanged; the counters are
// const-initialised thread-locals without destructors, so touching them never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: same contract as ours.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: same contract as ours.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: same contract as ours.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as ours.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> u64 {
    COUNT.with(|n| n.set(0));
    COUNTING.with(|on| on.set(true));
    f();
    COUNTING.with(|on| on.set(false));
    COUNT.with(|n| n.get())
}

fn vr(name: &str) -> u32 {
    TrackedVehicle::variables()
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("{name} in the variable table"))
        .vr
}

/// A Co-Simulation instance in Step Mode: `u = vn`, the given sprocket speeds and section
/// count, relativeTolerance 1e-6, no logging.
struct Fmu(c::fmi2Component);

impl Fmu {
    fn new(vn: f64, omega: (f64, f64), n_sections: i32) -> Fmu {
        Fmu::with(vn, omega, n_sections, &[])
    }

    /// As [`Fmu::new`], with further Real parameters set before initialisation.
    fn with(vn: f64, omega: (f64, f64), n_sections: i32, reals: &[(&str, f64)]) -> Fmu {
        let guid = CString::new(tracked_vehicle::fmi::guid::guid("TrackedVehicle")).unwrap();
        let callbacks = c::fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        // SAFETY: valid NUL-terminated strings and callbacks (copied by the FMU); every
        // array passed has the length given; the component is freed in Drop.
        unsafe {
            let inst = fmi2Instantiate(
                c"no-alloc".as_ptr(),
                c::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &callbacks,
                0,
                0,
            );
            assert!(!inst.is_null(), "fmi2Instantiate");
            let ok = c::fmi2Status_fmi2OK;
            let fmu = Fmu(inst);
            assert_eq!(fmi2SetupExperiment(inst, 1, 1e-6, 0.0, 0, 0.0), ok);
            let (vrs, vals) = ([vr("u"), vr("relativeTolerance")], [vn, 1e-6]);
            assert_eq!(fmi2SetReal(inst, vrs.as_ptr(), 2, vals.as_ptr()), ok);
            let n = [vr("nSections")];
            assert_eq!(fmi2SetInteger(inst, n.as_ptr(), 1, &n_sections), ok);
            for &(name, x) in reals {
                assert_eq!(fmi2SetReal(inst, &vr(name), 1, &x), ok, "{name}");
            }
            assert_eq!(fmi2EnterInitializationMode(inst), ok);
            fmu.set_inputs(omega);
            assert_eq!(fmi2ExitInitializationMode(inst), ok);
            fmu
        }
    }

    fn set_inputs(&self, (l, r): (f64, f64)) {
        let (vrs, vals) = ([vr("omegaLeft"), vr("omegaRight")], [l, r]);
        // SAFETY: live component, arrays of 2.
        let st = unsafe { fmi2SetReal(self.0, vrs.as_ptr(), 2, vals.as_ptr()) };
        assert_eq!(st, c::fmi2Status_fmi2OK);
    }

    fn step(&self, t: f64, h: f64) {
        // SAFETY: live component.
        let st = unsafe { fmi2DoStep(self.0, t, h, 1) };
        assert_eq!(st, c::fmi2Status_fmi2OK, "fmi2DoStep at t = {t}");
    }

    fn get(&self, vrs: &[u32], out: &mut [f64]) {
        // SAFETY: live component, arrays of vrs.len().
        let st = unsafe { fmi2GetReal(self.0, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        assert_eq!(st, c::fmi2Status_fmi2OK);
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: live component, freed once.
        unsafe {
            fmi2Terminate(self.0);
            fmi2FreeInstance(self.0);
        }
    }
}

/// Eqs. 17-20 with Rs = 0.3 m.
fn sprockets(n: f64, vn: f64) -> (f64, f64) {
    tracked_vehicle::physics::sprocket_speeds(n, vn, 0.3)
}

#[test]
fn do_step_allocates_nothing_through_the_fig_11_transient() {
    // 5.6 m/s, n = 1.69: the large transient, Jacobian refreshes and rejected-step paths.
    for n_sections in [0, 10] {
        let fmu = Fmu::new(5.6, sprockets(1.69, 5.6), n_sections);
        let h = 0.01;
        fmu.step(0.0, h);
        let n = allocations(|| {
            for i in 1..2000 {
                fmu.step(i as f64 * h, h);
            }
        });
        assert_eq!(
            n, 0,
            "{n} allocations in 1999 fmi2DoStep (nSections {n_sections})"
        );
    }
}

#[test]
fn do_step_allocates_nothing_in_straight_running_at_1_ms_steps() {
    let w = 5.0 / 0.3;
    let fmu = Fmu::new(5.0, (w, w), 0);
    let h = 1e-3;
    fmu.step(0.0, h);
    let n = allocations(|| {
        for i in 1..1000 {
            fmu.step(i as f64 * h, h);
        }
    });
    assert_eq!(n, 0, "{n} allocations in 999 fmi2DoStep");
}

#[test]
fn a_master_loop_of_set_inputs_do_step_get_outputs_allocates_nothing() {
    // What a co-simulation master does every step; the inputs change (a steer ramp), so the
    // FMU refreshes its Jacobian each step.
    let fmu = Fmu::new(3.0, sprockets(1.2, 3.0), 0);
    let names = [
        "X",
        "Y",
        "psi",
        "u",
        "v",
        "r",
        "latac",
        "FxLeft",
        "sprocketTorqueRight",
    ];
    let vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
    let mut out = vec![0.0; vrs.len()];
    let h = 0.01;
    fmu.step(0.0, h);
    fmu.get(&vrs, &mut out);
    let n = allocations(|| {
        for i in 1..1000 {
            fmu.set_inputs(sprockets(1.2 + 5e-4 * i as f64, 3.0));
            fmu.step(i as f64 * h, h);
            fmu.get(&vrs, &mut out);
        }
    });
    assert_eq!(n, 0, "{n} allocations in 999 SetReal + DoStep + GetReal");
    assert!(out.iter().all(|x| x.is_finite()) && out[5] > 0.0, "{out:?}");
}

#[test]
fn the_counter_sees_the_allocation_of_a_lift_off_event_inside_do_step() {
    // A high centre of mass lifts the inner track in the Fig. 11 transient: the FMU formats
    // and queues the event (the one allocating path of a successful step). Seeing it proves
    // that allocations inside fmi2DoStep are counted.
    let fmu = Fmu::with(5.6, sprockets(1.69, 5.6), 0, &[("cgHeight", 3.0)]);
    let h = 0.01;
    fmu.step(0.0, h);
    let n = allocations(|| {
        for i in 1..2000 {
            fmu.step(i as f64 * h, h);
        }
    });
    assert!(n > 0, "a lift-off event was expected to allocate");
}

#[test]
fn the_counter_sees_an_allocation() {
    // The test would prove nothing if counting were broken.
    let n = allocations(|| {
        std::hint::black_box(vec![1u8; 64]);
    });
    assert_eq!(n, 1);
}

//! The FMI instance layer and the C shims with a real model (TrackedVehicle): the calling
//! sequence, the set rules, statuses, logging, stepping. The layer's own unit tests (with a toy
//! model) are in src/fmi/tests.rs.

use fmi_sys::fmi2 as c;
use std::ffi::CStr;
use tracked_vehicle::fmi::core::calling_sequence::State;
use tracked_vehicle::fmi::core::instance::*;
use tracked_vehicle::fmi::core::logging::{Record, Status};
use tracked_vehicle::fmi::fmi2::StatusQueries;
use tracked_vehicle::fmi::model::*;
use tracked_vehicle::fmi::testing::{one_error, recorded as new, take, Log};
use tracked_vehicle::fmus::tracked_vehicle::TrackedVehicle;

fn vr(name: &str) -> u32 {
    TrackedVehicle::variables()
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no {name}"))
        .vr
}

fn get(s: &mut dyn Slave, name: &str) -> f64 {
    let mut out = [f64::NAN];
    assert_eq!(s.get_real(Some(&[vr(name)]), Some(&mut out)), Status::Ok);
    out[0]
}

fn initialised(logging_on: bool) -> (Instance<TrackedVehicle>, Log) {
    let (mut s, log) = new::<TrackedVehicle>(logging_on);
    assert_eq!(s.setup_experiment(Some(1e-6), 0.0, None), Status::Ok);
    assert_eq!(s.enter_initialization_mode(), Status::Ok);
    assert_eq!(s.exit_initialization_mode(), Status::Ok);
    (s, log)
}

#[test]
fn wrong_state_is_one_error_naming_function_and_state() {
    let (mut s, log) = new::<TrackedVehicle>(false);
    assert_eq!(s.do_step(0.0, 0.1, true), Status::Error);
    one_error(&log, &["fmi2DoStep", "instantiated", "stepComplete"]);
    assert_eq!(s.state(), State::Error);
    // From error only reset/free/get help; reset gives a fresh instance.
    assert_eq!(s.enter_initialization_mode(), Status::Error);
    one_error(&log, &["fmi2EnterInitializationMode", "state error"]);
    assert_eq!(s.reset(), Status::Ok);
    assert_eq!(s.state(), State::Instantiated);
    assert!(take(&log).is_empty());
}

#[test]
fn get_before_initialisation_is_illegal() {
    let (mut s, log) = new::<TrackedVehicle>(false);
    let mut out = [0.0];
    assert_eq!(s.get_real(Some(&[vr("u")]), Some(&mut out)), Status::Error);
    one_error(&log, &["fmi2GetReal", "instantiated"]);
}

#[test]
fn cancel_step_is_illegal_for_a_synchronous_fmu() {
    let (mut s, log) = initialised(false);
    assert_eq!(s.cancel_step(), Status::Error);
    one_error(&log, &["fmi2CancelStep", "stepComplete", "synchronously"]);
}

#[test]
fn null_arrays_and_empty_calls() {
    let (mut s, log) = initialised(false);
    assert_eq!(s.get_real(Some(&[]), Some(&mut [])), Status::Ok);
    assert_eq!(s.set_real(Some(&[]), Some(&[])), Status::Ok);
    assert!(take(&log).is_empty());
    assert_eq!(s.get_real(None, Some(&mut [0.0])), Status::Error);
    one_error(&log, &["fmi2GetReal", "NULL"]);
}

#[test]
fn unknown_and_mistyped_value_references() {
    let (mut s, log) = initialised(false);
    let mut out = [0.0];
    assert_eq!(s.get_real(Some(&[9999]), Some(&mut out)), Status::Error);
    one_error(&log, &["fmi2GetReal", "unknown Real value reference 9999"]);
    let (mut s, log) = initialised(false);
    assert_eq!(
        s.get_real(Some(&[vr("liftOff")]), Some(&mut out)),
        Status::Error
    );
    one_error(&log, &["fmi2GetReal", "liftOff", "Boolean"]);
}

#[test]
fn set_rules_follow_the_standard() {
    // Before initialisation: parameters, inputs and exact-initial states.
    let (mut s, log) = new::<TrackedVehicle>(false);
    for name in ["mass", "mu", "u", "omegaLeft"] {
        let x = if name == "mass" { 8000.0 } else { 1.0 };
        assert_eq!(
            s.set_real(Some(&[vr(name)]), Some(&[x])),
            Status::Ok,
            "{name}"
        );
    }
    assert_eq!(
        s.set_real(Some(&[vr("FxLeft")]), Some(&[1.0])),
        Status::Error
    );
    one_error(&log, &["fmi2SetReal", "FxLeft", "calculated output"]);

    // After initialisation: inputs and the tunable mu only.
    let (mut s, log) = initialised(false);
    assert_eq!(
        s.set_real(Some(&[vr("omegaLeft"), vr("mu")]), Some(&[2.0, 0.5])),
        Status::Ok
    );
    assert_eq!(get(&mut s, "mu"), 0.5);
    assert_eq!(s.set_real(Some(&[vr("mass")]), Some(&[1.0])), Status::Error);
    one_error(
        &log,
        &["fmi2SetReal", "mass", "fixed parameter", "stepComplete"],
    );

    let (mut s, log) = initialised(false);
    assert_eq!(s.set_real(Some(&[vr("u")]), Some(&[1.0])), Status::Error);
    one_error(&log, &["fmi2SetReal", "u", "stepComplete"]);

    let (mut s, log) = initialised(false);
    assert_eq!(
        s.set_real(Some(&[vr("omegaRight")]), Some(&[f64::NAN])),
        Status::Error
    );
    one_error(&log, &["fmi2SetReal", "omegaRight", "NaN", "finite"]);

    let (mut s, log) = initialised(false);
    assert_eq!(s.set_real(Some(&[vr("mu")]), Some(&[-1.0])), Status::Error);
    one_error(&log, &["fmi2SetReal", "mu = -1.0", "must be"]);

    let (mut s, log) = initialised(false);
    assert_eq!(
        s.set_real(Some(&[vr("omegaLeft")]), Some(&[f64::INFINITY])),
        Status::Error
    );
    one_error(&log, &["omegaLeft", "inf"]);
}

#[test]
fn a_rejected_set_changes_nothing() {
    let (mut s, _log) = initialised(false);
    let ok = s.set_real(Some(&[vr("omegaLeft"), vr("mass")]), Some(&[7.0, 1.0]));
    assert_eq!(ok, Status::Error);
    assert_eq!(s.model().system.vehicle.inputs.omega_left, 0.0);
}

#[test]
fn any_nonzero_boolean_is_true() {
    let (mut s, _log) = new::<TrackedVehicle>(false);
    let wt = vr("weightTransfer");
    assert_eq!(s.set_boolean(Some(&[wt]), Some(&[0])), Status::Ok);
    assert!(!s.model().system.vehicle.params.weight_transfer);
    assert_eq!(s.set_boolean(Some(&[wt]), Some(&[-7])), Status::Ok);
    assert!(s.model().system.vehicle.params.weight_transfer);
    assert_eq!(s.enter_initialization_mode(), Status::Ok);
    let mut out = [5];
    assert_eq!(s.get_boolean(Some(&[wt]), Some(&mut out)), Status::Ok);
    assert_eq!(out[0], 1);
}

#[test]
fn integer_parameter_rejects_negative() {
    let (mut s, log) = new::<TrackedVehicle>(false);
    assert_eq!(
        s.set_integer(Some(&[vr("nSections")]), Some(&[-3])),
        Status::Error
    );
    one_error(&log, &["fmi2SetInteger", "nSections = -3"]);
}

#[test]
fn parameters_are_checked_when_set_and_at_exit_initialisation() {
    // Each parameter's own range is checked at fmi2SetXXX already, naming it ...
    let (mut s, log) = new::<TrackedVehicle>(false);
    assert_eq!(s.set_real(Some(&[vr("mass")]), Some(&[0.0])), Status::Error);
    one_error(&log, &["fmi2SetReal", "mass = 0.0", "[0.001, 1e9]"]);
    // ... and fmi2ExitInitializationMode runs model-core's validate() on the whole set.
    let mut m = TrackedVehicle::instantiate(&Context::default());
    m.system.vehicle.params.contact_length = -1.0;
    let e = m.exit_initialization().unwrap_err().to_string();
    assert!(e.contains("contact_length") && e.contains("-1"), "{e}");
}

#[test]
fn direct_feedthrough_outputs_follow_inputs_without_a_step() {
    let (mut s, _log) = initialised(false);
    assert_eq!(get(&mut s, "FxLeft"), 0.0);
    assert_eq!(
        s.set_real(Some(&[vr("omegaLeft")]), Some(&[10.0])),
        Status::Ok
    );
    let fx = get(&mut s, "FxLeft");
    assert!(fx > 1000.0, "FxLeft = {fx}"); // sprocket drives the track forward: ground pushes forward
    assert!(get(&mut s, "slipLeft") < 0.0);
    assert!(get(&mut s, "sprocketTorqueLeft") > 0.0);
}

#[test]
fn communication_point_tolerance_and_step_checks() {
    let (mut s, log) = initialised(false);
    assert_eq!(s.do_step(0.0, 0.1, true), Status::Ok);
    // A host that accumulates time drifts by ulps: fine, and the FMU follows the host's grid.
    let drifted = f64::from_bits(0.1f64.to_bits() + 2);
    assert_eq!(s.do_step(drifted, 0.1, true), Status::Ok);
    assert_eq!(s.time(), drifted + 0.1);
    assert_eq!(s.do_step(drifted + 0.1 - 1e-15, 0.1, true), Status::Ok);
    assert!(take(&log).is_empty());
    // A skipped step is not drift.
    let now = s.time();
    assert_eq!(s.do_step(now + 0.1, 0.1, true), Status::Error);
    one_error(&log, &["fmi2DoStep", "does not match the FMU's time"]);

    // A step below the resolution of t is a step of nothing.
    let (mut s, log) = initialised(false);
    assert_eq!(s.do_step(0.0, 1e6, true), Status::Ok);
    assert_eq!(s.do_step(1e6, 1e-12, true), Status::Ok);
    assert_eq!(s.time(), 1e6);
    assert!(take(&log).is_empty());

    let (mut s, log) = initialised(false);
    assert_eq!(s.do_step(0.0, 0.0, true), Status::Error);
    one_error(&log, &["communicationStepSize = 0.0"]);
    let (mut s, log) = initialised(false);
    assert_eq!(s.do_step(0.0, -1.0, true), Status::Error);
    one_error(&log, &["communicationStepSize = -1.0"]);
    let (mut s, log) = initialised(false);
    assert_eq!(s.do_step(0.0, f64::NAN, true), Status::Error);
    one_error(&log, &["communicationStepSize = NaN"]);
}

#[test]
fn stop_time_is_enforced() {
    let (mut s, log) = new::<TrackedVehicle>(false);
    assert_eq!(s.setup_experiment(None, 1.0, Some(1.5)), Status::Ok);
    assert_eq!(s.enter_initialization_mode(), Status::Ok);
    assert_eq!(s.exit_initialization_mode(), Status::Ok);
    assert_eq!(s.do_step(1.0, 0.5, true), Status::Ok);
    assert_eq!(s.do_step(1.5, 0.5, true), Status::Error);
    one_error(&log, &["fmi2DoStep", "stopTime = 1.5"]);
}

#[test]
fn setup_experiment_rejects_nonsense() {
    let (mut s, log) = new::<TrackedVehicle>(false);
    assert_eq!(s.setup_experiment(Some(-1.0), 0.0, None), Status::Error);
    one_error(&log, &["fmi2SetupExperiment", "tolerance = -1.0"]);
    let (mut s, log) = new::<TrackedVehicle>(false);
    assert_eq!(s.setup_experiment(None, 2.0, Some(1.0)), Status::Error);
    one_error(&log, &["stopTime = 1.0"]);
}

#[test]
fn debug_logging_categories() {
    let (mut s, log) = initialised(false);
    let all = c"logAll";
    assert_eq!(s.set_debug_logging(true, Some(&[Some(all)])), Status::Ok);
    assert_eq!(s.do_step(0.0, 0.1, true), Status::Ok);
    let records = take(&log);
    assert!(
        records.iter().any(|r| r.message.starts_with("fmi2DoStep(")),
        "{records:?}"
    );
    assert_eq!(s.set_debug_logging(false, Some(&[])), Status::Ok);
    assert_eq!(s.do_step(0.1, 0.1, true), Status::Ok);
    assert!(take(&log).is_empty());
    let bogus: &CStr = c"logEverything";
    assert_eq!(
        s.set_debug_logging(true, Some(&[Some(bogus)])),
        Status::Error
    );
    one_error(&log, &["fmi2SetDebugLogging", "logEverything"]);
    let (mut s, log) = initialised(false);
    assert_eq!(s.set_debug_logging(true, None), Status::Error);
    one_error(&log, &["categories"]);
}

#[test]
fn statuses_of_a_synchronous_fmu() {
    let (mut s, log) = initialised(false);
    assert_eq!(s.do_step(0.0, 0.25, true), Status::Ok);
    let mut t = 0.0;
    assert_eq!(
        s.get_real_status(c::fmi2StatusKind_fmi2LastSuccessfulTime, Some(&mut t)),
        Status::Ok
    );
    assert_eq!(t, 0.25);
    let mut st = 99;
    assert_eq!(
        s.get_status(c::fmi2StatusKind_fmi2DoStepStatus, Some(&mut st)),
        Status::Ok
    );
    assert_eq!(st, c::fmi2Status_fmi2OK);
    let mut b = 7;
    assert_eq!(
        s.get_boolean_status(c::fmi2StatusKind_fmi2Terminated, Some(&mut b)),
        Status::Ok
    );
    assert_eq!(b, 0);
    let mut p = std::ptr::null();
    assert_eq!(
        s.get_string_status(c::fmi2StatusKind_fmi2PendingStatus, Some(&mut p)),
        Status::Discard
    );
    assert_eq!(
        s.get_real_status(c::fmi2StatusKind_fmi2DoStepStatus, Some(&mut t)),
        Status::Discard
    );
    assert_eq!(take(&log).len(), 2); // each discard says why
    assert_eq!(s.get_real_status(17, Some(&mut t)), Status::Error);
    one_error(&log, &["fmi2GetRealStatus", "17"]);
}

#[test]
fn reset_gives_start_values_and_time_zero() {
    let (mut s, _log) = initialised(false);
    assert_eq!(
        s.set_real(
            Some(&[vr("omegaLeft"), vr("omegaRight")]),
            Some(&[10.0, 10.0])
        ),
        Status::Ok
    );
    assert_eq!(s.do_step(0.0, 1.0, true), Status::Ok);
    assert!(get(&mut s, "u") > 1.0);
    assert_eq!(s.terminate(), Status::Ok);
    assert_eq!(s.reset(), Status::Ok);
    assert_eq!(s.time(), 0.0);
    assert_eq!(s.enter_initialization_mode(), Status::Ok);
    assert_eq!(get(&mut s, "u"), 0.0);
    assert_eq!(get(&mut s, "omegaLeft"), 0.0);
}

#[test]
fn left_faster_turns_right() {
    let (mut s, _log) = initialised(false);
    let (wl, wr) = tracked_vehicle::physics::sprocket_speeds(1.69, 1.0, 0.3);
    assert_eq!(
        s.set_real(Some(&[vr("omegaLeft"), vr("omegaRight")]), Some(&[wl, wr])),
        Status::Ok
    );
    let mut t = 0.0;
    for _ in 0..50 {
        assert_eq!(s.do_step(t, 0.1, true), Status::Ok);
        t += 0.1;
    }
    assert!(get(&mut s, "r") > 0.0);
    assert!(get(&mut s, "latac") > 0.0);
}

#[test]
fn c_path_null_arrays() {
    use tracked_vehicle::ffi::*;
    let (s, log) = initialised(false);
    let comp = Component::into_raw(Box::new(s));
    // SAFETY: as above.
    unsafe {
        assert_eq!(
            fmi2GetReal(comp, std::ptr::null(), 0, std::ptr::null_mut()),
            c::fmi2Status_fmi2OK
        );
        assert_eq!(
            fmi2SetReal(comp, std::ptr::null(), 0, std::ptr::null()),
            c::fmi2Status_fmi2OK
        );
        assert!(take(&log).is_empty());
        let vr = [0u32];
        assert_eq!(
            fmi2SetReal(comp, vr.as_ptr(), 1, std::ptr::null()),
            c::fmi2Status_fmi2Error
        );
        one_error(&log, &["fmi2SetReal", "NULL"]);
        fmi2FreeInstance(comp);
    }
}

#[test]
fn instantiate_rejects_what_it_must() {
    use tracked_vehicle::ffi::*;
    let guid = std::ffi::CString::new(
        tracked_vehicle::fmus::REGISTRY
            .iter()
            .find(|e| e.model_identifier == "TrackedVehicle")
            .map(|e| e.guid)
            .unwrap(),
    )
    .unwrap();
    let callbacks = c::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    // SAFETY: valid strings and callbacks; every component made is freed.
    unsafe {
        let name = c"vehicle".as_ptr();
        let cs = c::fmi2Type_fmi2CoSimulation;
        let ok = fmi2Instantiate(name, cs, guid.as_ptr(), std::ptr::null(), &callbacks, 0, 0);
        assert!(!ok.is_null());
        fmi2FreeInstance(ok);
        for loc in [
            c"file:///tmp/x/resources",
            c"file:////tmp/y",
            c"file:/z",
            c"nonsense://",
            c"",
        ] {
            let i = fmi2Instantiate(name, cs, guid.as_ptr(), loc.as_ptr(), &callbacks, 0, 1);
            assert!(!i.is_null());
            fmi2FreeInstance(i);
        }
        // Each refusal: fmuType, GUID (wrong, NULL), instanceName NULL, callbacks NULL.
        let null = std::ptr::null();
        let me = 7; // neither fmi2ModelExchange nor fmi2CoSimulation
        let refused = |name, ty, guid, callbacks| {
            fmi2Instantiate(name, ty, guid, null, callbacks, 0, 0).is_null()
        };
        assert!(refused(name, me, guid.as_ptr(), &callbacks));
        assert!(refused(name, cs, c"{wrong}".as_ptr(), &callbacks));
        assert!(refused(name, cs, null, &callbacks));
        assert!(refused(null, cs, guid.as_ptr(), &callbacks));
        assert!(refused(name, cs, guid.as_ptr(), std::ptr::null()));
        assert_eq!(CStr::from_ptr(fmi2GetVersion()), c"2.0");
        assert_eq!(CStr::from_ptr(fmi2GetTypesPlatform()), c"default");
    }
}

#[test]
fn instances_are_independent_across_threads() {
    let run = |wl: f64| {
        let (mut s, _log) = initialised(false);
        assert_eq!(
            s.set_real(Some(&[vr("omegaLeft"), vr("omegaRight")]), Some(&[wl, 5.0])),
            Status::Ok
        );
        for i in 0..20 {
            assert_eq!(s.do_step(i as f64 * 0.05, 0.05, true), Status::Ok);
        }
        get(&mut s, "r")
    };
    let alone: Vec<f64> = [5.0, 6.0, 7.0, 8.0].iter().map(|&w| run(w)).collect();
    let threaded: Vec<f64> = std::thread::scope(|sc| {
        let hs: Vec<_> = [5.0, 6.0, 7.0, 8.0]
            .iter()
            .map(|&w| sc.spawn(move || run(w)))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(alone, threaded);
}

/// Setup with `tolerance`, initialization, and the sprocket speeds of a steer ratio 1.69 turn at
/// 5.6 m/s.
fn start_turn(s: &mut Instance<TrackedVehicle>, tolerance: Option<f64>) {
    assert_eq!(s.setup_experiment(tolerance, 0.0, None), Status::Ok);
    assert_eq!(s.enter_initialization_mode(), Status::Ok);
    let (wl, wr) = tracked_vehicle::physics::sprocket_speeds(1.69, 5.6, 0.3);
    assert_eq!(
        s.set_real(Some(&[vr("omegaLeft"), vr("omegaRight")]), Some(&[wl, wr])),
        Status::Ok
    );
    assert_eq!(s.exit_initialization_mode(), Status::Ok);
}

#[test]
fn lift_off_is_a_logged_event() {
    let (mut s, log) = new::<TrackedVehicle>(true);
    assert_eq!(
        s.set_real(Some(&[vr("cgHeight"), vr("u")]), Some(&[2.0, 5.6])),
        Status::Ok
    );
    start_turn(&mut s, Some(1e-6));
    let mut lifted = false;
    for i in 0..300 {
        assert_eq!(s.do_step(i as f64 * 0.01, 0.01, true), Status::Ok);
        let mut b = [0];
        assert_eq!(
            s.get_boolean(Some(&[vr("liftOff")]), Some(&mut b)),
            Status::Ok
        );
        lifted |= b[0] != 0;
    }
    assert!(
        lifted,
        "mu H / C = 2.1 > 1 in a 1 m radius turn: the inner track must lift"
    );
    let events: Vec<Record> = take(&log)
        .into_iter()
        .filter(|r| r.category == "logEvents")
        .collect();
    assert!(
        events.iter().any(|r| r.message.contains("track lifts off")),
        "{events:?}"
    );
}

#[test]
fn experiment_tolerance_is_honoured_unless_relative_tolerance_is_set() {
    let run = |tol: Option<f64>, param: Option<f64>| {
        let (mut s, _log) = new::<TrackedVehicle>(false);
        if let Some(p) = param {
            assert_eq!(
                s.set_real(Some(&[vr("relativeTolerance")]), Some(&[p])),
                Status::Ok
            );
        }
        assert_eq!(s.set_real(Some(&[vr("u")]), Some(&[5.6])), Status::Ok);
        start_turn(&mut s, tol);
        let tol_used = s.model().tolerance.effective();
        assert_eq!(s.do_step(0.0, 2.0, true), Status::Ok);
        (tol_used, get(&mut s, "Y"))
    };
    assert_eq!(run(None, None).0, 1e-6);
    assert_eq!(run(Some(1e-3), None).0, 1e-3);
    assert_eq!(run(Some(1e-3), Some(1e-9)).0, 1e-9);
    let (_, fine) = run(Some(1e-10), None);
    let (_, coarse) = run(Some(1e-3), None);
    let (_, default) = run(None, None);
    assert!(
        (coarse - fine).abs() > (default - fine).abs(),
        "{coarse} {default} {fine}"
    );
}

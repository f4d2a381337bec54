//! FMI 3.0 Co-Simulation after fmi3Discard: "the FMU is in the same state as before the call"
//! and the importer may call the function again "with different arguments" (FMI 3.0.2, section
//! 2.2.3). After each way a step can fail (the integrator's work bound, a non-finite state, a
//! step size underflow) the instance stays in Step Mode at the step's start, its FMU state
//! unchanged to the byte, and a smaller step goes on as if the failed call had not been made;
//! FMI 2.0 keeps its stepFailed state (section 4.2.3). And what a discard logs: FMI 3.0 respects
//! the logging settings, FMI 2.0 calls the logger; errors are always sent.
mod common;
mod fmi3_host;

use fmi3_host::{Host3, DISCARD, OK};
use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use tracked_vehicle::ffi::*;
use tracked_vehicle::fmi::core::calling_sequence::{Func, Interface, Standard, State};
use tracked_vehicle::fmi::core::instance::*;
use tracked_vehicle::fmi::core::logging::Status;
use tracked_vehicle::fmi::fmi2::FMI2;
use tracked_vehicle::fmi::fmi3::FMI3;
use tracked_vehicle::fmi::model::*;
use tracked_vehicle::fmi::testing::{recorded_in, take, Log};
use tracked_vehicle::integrator::{OdeSystem, Options, Solver};

// --- A one-state model on the FMUs' integrator, failing in the way its `kind` says ----------

/// `kind` 0: y' = -y with a budget of 3 steps (a long step needs more); 1: y' = 1, not finite
/// after t = 0.5; 2: y' = y^2 from y = 1, which blows up at t = 1.
struct Sys(i32);

impl OdeSystem<1> for Sys {
    fn rhs(&self, t: f64, y: &SVector<f64, 1>, dy: &mut SVector<f64, 1>) {
        dy[0] = match self.0 {
            0 => -y[0],
            1 if t > 0.5 => f64::NAN,
            1 => 1.0,
            _ => y[0] * y[0],
        };
    }
}

#[derive(Clone, Serialize, Deserialize)]
struct Failing {
    y: SVector<f64, 1>,
    kind: i32,
    integrator: Solver<1>,
}

static VARIABLES: [Variable<Failing>; 2] = [
    Variable {
        name: "y",
        vr: 0,
        description: "the state",
        causality: Causality::Output,
        variability: Variability::Continuous,
        initial: None,
        unit: None,
        display_unit: None,
        min: None,
        max: None,
        nominal: None,
        depends_on: &[],
        state: None,
        derivative_of: None,
        access: Access::Real {
            get: |m, _| m.y[0],
            set: None,
        },
    },
    Variable {
        name: "kind",
        vr: 1,
        description: "how a step fails",
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: None,
        unit: None,
        display_unit: None,
        min: None,
        max: None,
        nominal: None,
        depends_on: &[],
        state: None,
        derivative_of: None,
        access: Access::Integer {
            get: |m, _| m.kind,
            set: Some(|m, k| {
                m.kind = k;
                Ok(())
            }),
        },
    },
];

impl FmuModel for Failing {
    type Outputs = ();
    const MODEL_IDENTIFIER: &'static str = "Failing";
    const DESCRIPTION: &'static str = "a step that fails on demand";
    const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment {
        start_time: 0.0,
        stop_time: 1.0,
        tolerance: 1e-6,
        step_size: 0.1,
    };
    fn variables() -> &'static [Variable<Self>] {
        &VARIABLES
    }
    fn units() -> &'static [Unit] {
        &[]
    }
    fn instantiate(_: &Context) -> Self {
        Failing {
            y: SVector::from([1.0]),
            kind: 0,
            integrator: Solver::new(Options::new(1e-6, SVector::from([1e-8])).with_max_step(0.1)),
        }
    }
    fn setup_experiment(&mut self, _: Option<f64>) {}
    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        let max_steps = if self.kind == 0 { 3 } else { 100_000 };
        let options = self.integrator.options().with_max_steps(max_steps);
        self.integrator.set_options(options);
        Ok(())
    }
    fn calculate(&self) {}
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        let mut y = self.y;
        self.integrator
            .advance_dense(&Sys(self.kind), t, &mut y, t + h)
            .map_err(|e| StepFailure {
                message: e.to_string(),
            })?;
        self.y = y;
        Ok(())
    }
}

/// Each kind: what its discard message says, a step it cannot take, a shorter one it can.
const KINDS: [(i32, &str, f64, f64); 3] = [
    (0, "more than 3 steps", 50.0, 0.01),
    (1, "non-finite state", 2.0, 0.25),
    (2, "step size underflow", 2.0, 0.25),
];

/// A Co-Simulation instance of `standard` in Step Mode at t = 0, failing as `kind` says.
fn stepping(standard: &'static Standard, kind: i32, logging_on: bool) -> (Instance<Failing>, Log) {
    let (mut s, log) = recorded_in::<Failing>(standard, Interface::CoSimulation, logging_on);
    assert_eq!(s.set_integer(Some(&[1]), Some(&[kind])), Status::Ok);
    assert_eq!(s.enter_initialization_with(None, 0.0, None), Status::Ok);
    assert_eq!(s.exit_initialization_mode(), Status::Ok);
    take(&log);
    (s, log)
}

/// The instance's FMU state, serialized.
fn serialized(s: &mut Instance<Failing>) -> Vec<u8> {
    let saved = s.get_fmu_state(Ok(None)).unwrap().unwrap();
    s.serialize_fmu_state(Func::SerializeFMUstate, Ok(&saved))
        .unwrap()
}

fn y(s: &mut Instance<Failing>) -> f64 {
    let mut out = [f64::NAN];
    assert_eq!(s.get_real(Some(&[0]), Some(&mut out)), Status::Ok);
    out[0]
}

#[test]
fn after_every_kind_of_discard_fmi3_steps_on_with_a_smaller_step() {
    for (kind, why, long, short) in KINDS {
        let (mut s, log) = stepping(&FMI3, kind, true);
        let before = serialized(&mut s);
        take(&log);
        assert_eq!(s.do_step(0.0, long, true), Status::Discard, "{why}");
        let discards: Vec<_> = take(&log)
            .into_iter()
            .filter(|r| r.status == Status::Discard)
            .collect();
        assert_eq!(discards.len(), 1, "{why}: {discards:?}");
        assert!(discards[0].message.contains(why), "{discards:?}");
        // As before the call: Step Mode, the step's start, the same FMU state to the byte.
        assert_eq!(s.state(), State::StepComplete, "{why}");
        assert_eq!(s.time(), 0.0, "{why}");
        assert_eq!(serialized(&mut s), before, "{why}");
        assert_eq!(s.do_step(0.0, short, true), Status::Ok, "{why}");
        assert_eq!(s.time(), short);
        // The same step of an instance that never failed: the same value, bit for bit.
        let (mut fresh, _) = stepping(&FMI3, kind, false);
        assert_eq!(fresh.do_step(0.0, short, true), Status::Ok, "{why}");
        assert_eq!(y(&mut s).to_bits(), y(&mut fresh).to_bits(), "{why}");
    }
}

#[test]
fn fmi2_keeps_step_failed_after_a_discard() {
    for (kind, why, long, short) in KINDS {
        let (mut s, log) = stepping(&FMI2, kind, false);
        assert_eq!(s.do_step(0.0, long, true), Status::Discard, "{why}");
        assert_eq!(s.state(), State::StepFailed, "{why}");
        take(&log);
        assert_eq!(s.do_step(0.0, short, true), Status::Error, "{why}");
        let lines = take(&log);
        assert!(
            lines.len() == 1 && lines[0].message.contains("stepFailed"),
            "{lines:?}"
        );
    }
}

#[test]
fn a_discard_respects_fmi3_logging_settings_and_errors_are_always_sent() {
    let (_, why, long, _) = KINDS[0];
    let discard_lines = |standard, logging_on, categories: &[&std::ffi::CStr]| {
        let (mut s, log) = stepping(standard, 0, logging_on);
        if !categories.is_empty() {
            let named: Vec<_> = categories.iter().map(|c| Some(*c)).collect();
            assert_eq!(s.set_debug_logging(true, Some(&named)), Status::Ok);
        }
        assert_eq!(s.do_step(0.0, long, true), Status::Discard);
        let lines = take(&log);
        assert!(lines
            .iter()
            .all(|r| r.status != Status::Discard || r.message.contains(why)));
        let discards = lines.iter().filter(|r| r.status == Status::Discard).count();
        // A refused call is told whatever the settings say.
        assert_eq!(s.do_step(7.0, long, true), Status::Error);
        let lines = take(&log);
        assert!(
            lines.len() == 1 && lines[0].status == Status::Error,
            "{lines:?}"
        );
        discards
    };
    // FMI 3.0: sent when loggingOn or the category by name switches it on (sections 2.2.3,
    // 2.3.1).
    assert_eq!(discard_lines(&FMI3, false, &[]), 0);
    assert_eq!(discard_lines(&FMI3, true, &[]), 1);
    assert_eq!(discard_lines(&FMI3, false, &[c"logStatusDiscard"]), 1);
    // FMI 2.0: the logger is called, it decides what to show (section 2.1.3).
    assert_eq!(discard_lines(&FMI2, false, &[]), 1);
    assert_eq!(discard_lines(&FMI2, true, &[]), 1);
}

// --- TrackedVehicle through the C API -------------------------------------------------------

/// TrackedVehicle with 1000 track sections (the declared maximum) at relativeTolerance 1e-12,
/// turning (sprocket speeds 20 and 14 rad/s): its work bound discards a 10^4 s step at t = 0.4 s
/// (steps of at most 1 s, [`STEP_CAP`](tracked_vehicle::fmus::shell::STEP_CAP)).
fn many_sections() -> Host3 {
    let mut h = Host3::cs(common::tracked_vehicle());
    let vr = [h.vr("nSections")];
    let tol = [h.vr("relativeTolerance")];
    // SAFETY: a live instance; arrays of one element.
    unsafe {
        assert_eq!(
            fmi3EnterInitializationMode(h.c, false, 0.0, 0.0, false, 0.0),
            OK
        );
        assert_eq!(fmi3SetInt32(h.c, vr.as_ptr(), 1, &1000, 1), OK);
        assert_eq!(fmi3SetFloat64(h.c, tol.as_ptr(), 1, &1e-12, 1), OK);
        assert_eq!(fmi3ExitInitializationMode(h.c), OK);
    }
    assert_eq!(h.set("omegaLeft", 20.0), OK);
    assert_eq!(h.set("omegaRight", 14.0), OK);
    for _ in 0..4 {
        assert_eq!(h.step(0.1), (OK, false), "{:?}", h.take());
    }
    h
}

#[test]
fn trackedvehicle_retries_a_shorter_step_after_its_work_bound_discarded() {
    let mut h = many_sections();
    let outputs: Vec<u32> = (h.model.of_type(common::Type::Real))
        .filter(|v| v.causality == "output")
        .map(|v| v.vr)
        .collect();
    let saved = h.get_state();
    let before = h.serialize(saved);
    let values = h.get_all(&outputs);
    let (t, hstep, retry) = (h.time, 1e4, 0.01);
    let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
    // SAFETY: a live instance; writable out-arguments.
    let s = unsafe {
        fmi3DoStep(
            h.c,
            t,
            hstep,
            true,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        )
    };
    assert_eq!(s, DISCARD, "{:?}", h.take());
    // Nothing asks the host to stop; nothing moved.
    assert!(!event && !terminate && !early);
    assert_eq!(last, t);
    let now = h.get_state();
    assert_eq!(h.serialize(now), before);
    assert_eq!(h.get_all(&outputs), values);
    // The retry with a shorter step goes on, as an instance restored to t = 0.4 s does.
    assert_eq!(h.step(retry), (OK, false), "{:?}", h.take());
    let mut twin = Host3::cs(common::tracked_vehicle());
    let (status, restored) = twin.deserialize(&before);
    assert_eq!(status, OK, "{:?}", twin.take());
    // SAFETY: the twin's own live state.
    assert_eq!(unsafe { fmi3SetFMUState(twin.c, restored) }, OK);
    twin.time = t;
    assert_eq!(twin.step(retry), (OK, false), "{:?}", twin.take());
    let bits = |v: Vec<f64>| v.into_iter().map(f64::to_bits).collect::<Vec<_>>();
    assert_eq!(bits(h.get_all(&outputs)), bits(twin.get_all(&outputs)));
}

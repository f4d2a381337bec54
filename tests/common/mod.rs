//! A Rust stand-in for a C host: drives an instance of any FMU of this library through the
//! exported C functions (the same symbols the .so exports), with the log lines captured.
//!
//! The FMUs are enumerated from the library's registry, and what the host knows of each (GUID,
//! value references, types, causality, start values, min and max) it reads from that FMU's
//! modelDescription.xml, generated here exactly as the packer writes it: the tests see the
//! interface a real host sees, and a new FMU joins every suite that loops over [`models`].
#![allow(dead_code)]

pub mod xml;

use fmi_sys::fmi2 as c;
use std::sync::{Arc, Mutex, OnceLock};
use tracked_vehicle::ffi::*;
use tracked_vehicle::fmi::core::calling_sequence::Interface;
use tracked_vehicle::fmi::core::logging::{Logger, Record, Status};
use tracked_vehicle::fmi::core::registry::ModelEntry;
use tracked_vehicle::fmi::fmi2::FMI2;
use tracked_vehicle::fmi::model::Context;
pub use xml::{Type, Var};

pub type Log = Arc<Mutex<Vec<Record>>>;
pub const OK: c::fmi2Status = c::fmi2Status_fmi2OK;
pub const DISCARD: c::fmi2Status = c::fmi2Status_fmi2Discard;
pub const ERROR: c::fmi2Status = c::fmi2Status_fmi2Error;

/// One FMU of the library, as its modelDescription.xml describes it.
pub struct Model {
    pub id: &'static str,
    pub guid: String,
    pub xml: String,
    pub vars: Vec<Var>,
    entry: &'static ModelEntry,
}

/// Every FMU in the registry, in registry order.
pub fn models() -> &'static [Model] {
    static MODELS: OnceLock<Vec<Model>> = OnceLock::new();
    MODELS.get_or_init(|| {
        let template = tracked_vehicle::fmi::xml::Template {
            text: include_str!("../../modelDescription.xml.in"),
            version: env!("CARGO_PKG_VERSION"),
            generation_date_and_time: "1970-01-01T00:00:00Z",
        };
        tracked_vehicle::fmus::REGISTRY
            .iter()
            .map(|e| {
                let pack = tracked_vehicle::fmus::PACKAGING
                    .iter()
                    .find(|p| p.model_identifier == e.model_identifier)
                    .expect("every registered FMU is packed");
                let text = (pack.model_description)(&template, pack.guid);
                let md = xml::parse(&text);
                assert_eq!(md.model_identifier, e.model_identifier);
                Model {
                    id: e.model_identifier,
                    guid: md.guid,
                    xml: text,
                    vars: md.vars,
                    entry: e,
                }
            })
            .collect()
    })
}

/// The FMU with this model identifier.
pub fn model(id: &str) -> &'static Model {
    models()
        .iter()
        .find(|m| m.id == id)
        .unwrap_or_else(|| panic!("no FMU {id} in the registry"))
}

/// TrackedVehicle, the FMU of the suites that test its physics.
pub fn tracked_vehicle() -> &'static Model {
    model("TrackedVehicle")
}

impl Model {
    pub fn var(&self, name: &str) -> &Var {
        self.vars
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{}: no variable {name}", self.id))
    }

    pub fn has(&self, name: &str) -> bool {
        self.vars.iter().any(|v| v.name == name)
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.var(name).vr
    }

    /// Every Real variable's value reference, in XML order.
    pub fn real_vrs(&self) -> Vec<u32> {
        self.of_type(Type::Real).map(|v| v.vr).collect()
    }

    pub fn of_type(&self, t: Type) -> impl Iterator<Item = &Var> {
        self.vars.iter().filter(move |v| v.ty == t)
    }

    /// The continuous Real inputs, in XML order.
    pub fn inputs(&self) -> Vec<&Var> {
        self.of_type(Type::Real)
            .filter(|v| v.causality == "input")
            .collect()
    }

    pub fn parameters(&self) -> impl Iterator<Item = &Var> {
        self.vars.iter().filter(|v| v.causality == "parameter")
    }

    /// A tunable Real parameter, if the FMU has one.
    pub fn tunable(&self) -> Option<&Var> {
        self.parameters()
            .find(|v| v.ty == Type::Real && v.variability == "tunable")
    }

    /// Inputs that vary over a run (so that Jacobian reuse and step-size memory matter): each
    /// about a magnitude typical of its unit, the inputs out of phase (a vehicle turns).
    pub fn varying(&self, k: usize) -> Vec<f64> {
        self.inputs()
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let phase = 0.05 * k as f64 + 1.3 * i as f64;
                typical(v) * (1.0 + 0.25 * phase.sin())
            })
            .collect()
    }

    /// Constant inputs of the typical magnitudes, scaled by `1 + 0.2 i` (unequal: a turn).
    pub fn steady(&self) -> Vec<f64> {
        self.inputs()
            .iter()
            .enumerate()
            .map(|(i, v)| typical(v) * (1.0 + 0.2 * i as f64))
            .collect()
    }
}

/// A magnitude an input of this unit takes in an ordinary run (sprocket speeds about 8 rad/s,
/// drive torques of 1.5 kN.m, 3 m/s, a steer ratio of 1.5).
pub fn typical(v: &Var) -> f64 {
    match v.unit.as_deref() {
        Some("rad/s") => 8.0,
        Some("N.m") => 1500.0,
        Some("m/s") => 3.0,
        Some("1") => 1.5,
        _ => 1.0,
    }
}

/// One instance behind the C API; freed on drop.
pub struct Host {
    pub model: &'static Model,
    pub c: c::fmi2Component,
    pub log: Log,
    pub time: f64,
}

impl Host {
    /// A new TrackedVehicle instance in state `instantiated`, its log captured.
    pub fn new() -> Host {
        Host::of(tracked_vehicle())
    }

    /// A new TrackedVehicle instance after setup and initialisation (stepComplete at t = 0).
    pub fn initialised() -> Host {
        Host::initialised_of(tracked_vehicle())
    }

    /// A new instance of `model` in state `instantiated`, its log captured.
    pub fn of(model: &'static Model) -> Host {
        Host::of_interface(model, Interface::CoSimulation)
    }

    /// A new Model Exchange instance of `model` in state `instantiated`, its log captured.
    pub fn me_of(model: &'static Model) -> Host {
        Host::of_interface(model, Interface::ModelExchange)
    }

    pub fn of_interface(model: &'static Model, interface: Interface) -> Host {
        let log: Log = Default::default();
        let logger = Logger::to_records(log.clone(), "host", false);
        let slave = model
            .entry
            .instantiate(interface, Context::default(), logger, &FMI2);
        Host {
            model,
            c: Component::into_raw(slave),
            log,
            time: 0.0,
        }
    }

    pub fn initialised_of(model: &'static Model) -> Host {
        let mut h = Host::of(model);
        h.init(&[]);
        h
    }

    /// Setup (tolerance 1e-6, start 0, no stop time), parameters `params`, initialisation.
    pub fn init(&mut self, params: &[(&str, f64)]) {
        // SAFETY: `self.c` is live.
        unsafe {
            assert_eq!(fmi2SetupExperiment(self.c, 1, 1e-6, 0.0, 0, 0.0), OK);
            for &(name, x) in params {
                assert_eq!(self.set(name, x), OK, "{name} = {x}: {:?}", self.take());
            }
            assert_eq!(fmi2EnterInitializationMode(self.c), OK);
            assert_eq!(fmi2ExitInitializationMode(self.c), OK, "{:?}", self.take());
        }
        self.time = 0.0;
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.model.vr(name)
    }

    pub fn take(&self) -> Vec<Record> {
        std::mem::take(&mut *self.log.lock().unwrap())
    }

    /// Exactly one log line, an error, mentioning each of `parts`.
    pub fn one_error(&self, parts: &[&str]) {
        let records = self.take();
        assert_eq!(records.len(), 1, "{records:#?}");
        assert_eq!(records[0].status, Status::Error, "{records:?}");
        for p in parts {
            assert!(
                records[0].message.contains(p),
                "{:?} lacks {p:?}",
                records[0].message
            );
        }
    }

    pub fn set(&self, name: &str, x: f64) -> c::fmi2Status {
        let r = [self.vr(name)];
        // SAFETY: one vr, one value.
        unsafe { fmi2SetReal(self.c, r.as_ptr(), 1, [x].as_ptr()) }
    }

    pub fn set_integer(&self, name: &str, x: i32) -> c::fmi2Status {
        let r = [self.vr(name)];
        // SAFETY: one vr, one value.
        unsafe { fmi2SetInteger(self.c, r.as_ptr(), 1, [x].as_ptr()) }
    }

    /// Every continuous input, in the model's input order.
    pub fn set_inputs(&self, values: &[f64]) {
        let r: Vec<u32> = self.model.inputs().iter().map(|v| v.vr).collect();
        assert_eq!(
            r.len(),
            values.len(),
            "{}: one value per input",
            self.model.id
        );
        // SAFETY: arrays of equal length.
        let s = unsafe { fmi2SetReal(self.c, r.as_ptr(), r.len(), values.as_ptr()) };
        assert_eq!(s, OK, "{:?}", self.take());
    }

    pub fn get(&self, name: &str) -> f64 {
        let r = [self.vr(name)];
        let mut out = [f64::NAN];
        // SAFETY: one vr, one slot.
        let s = unsafe { fmi2GetReal(self.c, r.as_ptr(), 1, out.as_mut_ptr()) };
        assert_eq!(s, OK, "{:?}", self.take());
        out[0]
    }

    pub fn get_bool(&self, name: &str) -> bool {
        let r = [self.vr(name)];
        let mut out = [0];
        // SAFETY: one vr, one slot.
        let s = unsafe { fmi2GetBoolean(self.c, r.as_ptr(), 1, out.as_mut_ptr()) };
        assert_eq!(s, OK, "{:?}", self.take());
        assert!(out[0] == 0 || out[0] == 1, "{name}: fmi2Boolean {}", out[0]);
        out[0] != 0
    }

    /// Every Real variable, as bits (for bit-identical comparisons).
    pub fn all_reals(&self) -> Vec<u64> {
        let vrs = self.model.real_vrs();
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of equal length.
        let s = unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        assert_eq!(s, OK, "{:?}", self.take());
        out.iter().map(|x| x.to_bits()).collect()
    }

    pub fn step(&mut self, h: f64) -> c::fmi2Status {
        // SAFETY: `self.c` is live.
        let s = unsafe { fmi2DoStep(self.c, self.time, h, 0) };
        if s == OK {
            self.time += h;
        }
        s
    }

    /// `n` steps of `h` with inputs from `input(k)`, all Reals after each step.
    pub fn run<I: Into<Vec<f64>>>(
        &mut self,
        n: usize,
        h: f64,
        input: impl Fn(usize) -> I,
    ) -> Vec<Vec<u64>> {
        (0..n)
            .map(|k| {
                self.set_inputs(&input(k).into());
                assert_eq!(self.step(h), OK, "{}: {:?}", self.model.id, self.take());
                self.all_reals()
            })
            .collect()
    }

    pub fn last_successful_time(&self) -> f64 {
        let mut t = f64::NAN;
        // SAFETY: one writable f64.
        let s =
            unsafe { fmi2GetRealStatus(self.c, c::fmi2StatusKind_fmi2LastSuccessfulTime, &mut t) };
        assert_eq!(s, OK);
        t
    }

    /// The continuous states' value references, in state order (each `der(x)` row names its
    /// state), and the derivatives'.
    pub fn state_vrs(&self) -> (Vec<u32>, Vec<u32>) {
        let states: Vec<u32> = self
            .model
            .vars
            .iter()
            .filter(|v| v.name.starts_with("der("))
            .map(|v| self.vr(&v.name[4..v.name.len() - 1]))
            .collect();
        let ders = states
            .iter()
            .map(|&vr| {
                let name = &self.model.vars.iter().find(|v| v.vr == vr).unwrap().name;
                self.vr(&format!("der({name})"))
            })
            .collect();
        (states, ders)
    }

    /// Model Exchange: fmi2GetDerivatives.
    pub fn derivatives(&self, n: usize) -> Vec<f64> {
        let mut dx = vec![f64::NAN; n];
        // SAFETY: n writable elements.
        let s = unsafe { fmi2GetDerivatives(self.c, dx.as_mut_ptr(), n) };
        assert_eq!(s, OK, "{:?}", self.take());
        dx
    }

    /// Model Exchange: fmi2SetContinuousStates.
    pub fn set_states(&self, x: &[f64]) -> c::fmi2Status {
        // SAFETY: x.len() readable elements.
        unsafe { fmi2SetContinuousStates(self.c, x.as_ptr(), x.len()) }
    }

    /// Model Exchange: fmi2GetContinuousStates.
    pub fn states(&self, n: usize) -> Vec<f64> {
        let mut x = vec![f64::NAN; n];
        // SAFETY: n writable elements.
        let s = unsafe { fmi2GetContinuousStates(self.c, x.as_mut_ptr(), n) };
        assert_eq!(s, OK, "{:?}", self.take());
        x
    }

    /// Model Exchange: fmi2GetEventIndicators.
    pub fn event_indicators(&self, n: usize) -> Vec<f64> {
        let mut z = vec![f64::NAN; n];
        // SAFETY: n writable elements.
        let s = unsafe { fmi2GetEventIndicators(self.c, z.as_mut_ptr(), n) };
        assert_eq!(s, OK, "{:?}", self.take());
        z
    }

    /// fmi2GetDirectionalDerivative of `unknowns` along `seed` on `knowns`.
    pub fn directional(&self, unknowns: &[u32], knowns: &[u32], seed: &[f64]) -> Vec<f64> {
        let mut out = vec![f64::NAN; unknowns.len()];
        // SAFETY: arrays of the lengths passed.
        let s = unsafe {
            fmi2GetDirectionalDerivative(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        assert_eq!(s, OK, "{:?}", self.take());
        out
    }

    /// fmi2GetFMUstate into a new state.
    pub fn get_state(&self) -> c::fmi2FMUstate {
        let mut s: c::fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: a writable handle holding NULL.
        let status = unsafe { fmi2GetFMUstate(self.c, &mut s) };
        assert_eq!(status, OK, "{:?}", self.take());
        assert!(!s.is_null());
        s
    }

    /// fmi2SetFMUstate alone.
    pub fn set_state_only(&self, s: c::fmi2FMUstate) -> c::fmi2Status {
        // SAFETY: any handle value is allowed.
        unsafe { fmi2SetFMUstate(self.c, s) }
    }

    /// fmi2SetFMUstate of a state saved after initialisation, and the host follows the time it
    /// restored (fmi2LastSuccessfulTime).
    pub fn set_state(&mut self, s: c::fmi2FMUstate) -> c::fmi2Status {
        let status = self.set_state_only(s);
        if status == OK {
            self.time = self.last_successful_time();
        }
        status
    }

    pub fn free_state(&self, s: &mut c::fmi2FMUstate) -> c::fmi2Status {
        // SAFETY: a readable and writable handle.
        unsafe { fmi2FreeFMUstate(self.c, s) }
    }

    pub fn serialize(&self, s: c::fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        // SAFETY: writable size, then a buffer of that size.
        unsafe {
            assert_eq!(
                fmi2SerializedFMUstateSize(self.c, s, &mut size),
                OK,
                "{:?}",
                self.take()
            );
            let mut bytes = vec![0u8; size];
            let status =
                fmi2SerializeFMUstate(self.c, s, bytes.as_mut_ptr() as *mut c::fmi2Byte, size);
            assert_eq!(status, OK, "{:?}", self.take());
            bytes
        }
    }

    /// fmi2DeSerializeFMUstate into `*into` (NULL: a new state).
    pub fn deserialize_into(&self, bytes: &[u8], into: &mut c::fmi2FMUstate) -> c::fmi2Status {
        // SAFETY: `bytes.len()` readable bytes, a writable handle.
        unsafe {
            fmi2DeSerializeFMUstate(
                self.c,
                bytes.as_ptr() as *const c::fmi2Byte,
                bytes.len(),
                into,
            )
        }
    }

    pub fn deserialize(&self, bytes: &[u8]) -> c::fmi2FMUstate {
        let mut s: c::fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            self.deserialize_into(bytes, &mut s),
            OK,
            "{:?}",
            self.take()
        );
        s
    }
}

impl Drop for Host {
    fn drop(&mut self) {
        // SAFETY: `self.c` came from Component::into_raw and is freed once, here.
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// The paper's turn manoeuvre for TrackedVehicle: steer ratio 1.69 at about 1.5 m/s.
pub fn turn(_k: usize) -> [f64; 2] {
    [8.45, 5.0]
}

/// A host's callbacks without a logger (for fmi2Instantiate); the FMU copies them.
pub fn no_callbacks() -> c::fmi2CallbackFunctions {
    c::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

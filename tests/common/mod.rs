//! A Rust stand-in for a C host: drives a TrackedVehicle instance through the exported C
//! functions (the same symbols the .so exports), with the log lines captured.
#![allow(dead_code)]

use fmi_sys::fmi2 as c;
use std::sync::{Arc, Mutex};
use tracked_vehicle::ffi::*;
use tracked_vehicle::fmi::instance::Instance;
use tracked_vehicle::fmi::logging::{Logger, Record, Status};
use tracked_vehicle::fmi::model::{Context, FmuModel, VarType};
use tracked_vehicle::fmus::tracked_vehicle::TrackedVehicle;

pub type Log = Arc<Mutex<Vec<Record>>>;
pub const OK: c::fmi2Status = c::fmi2Status_fmi2OK;
pub const DISCARD: c::fmi2Status = c::fmi2Status_fmi2Discard;
pub const ERROR: c::fmi2Status = c::fmi2Status_fmi2Error;

pub fn vr(name: &str) -> u32 {
    TrackedVehicle::variables()
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

/// Every Real variable's value reference, in table order.
pub fn real_vrs() -> Vec<u32> {
    TrackedVehicle::variables()
        .iter()
        .filter(|v| v.var_type() == VarType::Real)
        .map(|v| v.vr)
        .collect()
}

/// One instance behind the C API; freed on drop.
pub struct Host {
    pub c: c::fmi2Component,
    pub log: Log,
    pub time: f64,
}

impl Host {
    /// A new instance in state `instantiated`, its log captured.
    pub fn new() -> Host {
        let log: Log = Default::default();
        let logger = Logger::to_records(log.clone(), "host", false);
        let slave = Box::new(Instance::<TrackedVehicle>::new(
            Context::default(),
            logger,
            false,
        ));
        Host {
            c: Component::into_raw(slave),
            log,
            time: 0.0,
        }
    }

    /// A new instance after setup and initialisation (stepComplete at t = 0).
    pub fn initialised() -> Host {
        let mut h = Host::new();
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
        let r = [vr(name)];
        // SAFETY: one vr, one value.
        unsafe { fmi2SetReal(self.c, r.as_ptr(), 1, [x].as_ptr()) }
    }

    pub fn set_inputs(&self, left: f64, right: f64) {
        let r = [vr("omegaLeft"), vr("omegaRight")];
        // SAFETY: two vrs, two values.
        let s = unsafe { fmi2SetReal(self.c, r.as_ptr(), 2, [left, right].as_ptr()) };
        assert_eq!(s, OK, "{:?}", self.take());
    }

    pub fn get(&self, name: &str) -> f64 {
        let r = [vr(name)];
        let mut out = [f64::NAN];
        // SAFETY: one vr, one slot.
        let s = unsafe { fmi2GetReal(self.c, r.as_ptr(), 1, out.as_mut_ptr()) };
        assert_eq!(s, OK, "{:?}", self.take());
        out[0]
    }

    /// Every Real variable, as bits (for bit-identical comparisons).
    pub fn all_reals(&self) -> Vec<u64> {
        let vrs = real_vrs();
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
    pub fn run(&mut self, n: usize, h: f64, input: impl Fn(usize) -> (f64, f64)) -> Vec<Vec<u64>> {
        (0..n)
            .map(|k| {
                let (l, r) = input(k);
                self.set_inputs(l, r);
                assert_eq!(self.step(h), OK, "{:?}", self.take());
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

/// The paper's turn manoeuvre: steer ratio 1.69 at about 1.5 m/s sprocket speed.
pub fn turn(_k: usize) -> (f64, f64) {
    (8.45, 5.0)
}

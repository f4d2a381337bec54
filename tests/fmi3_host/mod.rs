//! A Rust stand-in for an FMI 3.0 C host: instantiates through fmi3InstantiateCoSimulation /
//! fmi3InstantiateModelExchange with its own fmi3LogMessageCallback (the log lines captured),
//! and drives the instance through the exported fmi3* functions. The models and what the host
//! knows of them come from tests/common (their FMI 2.0 modelDescription.xml: the same table,
//! the same value references; the instantiation token is the GUID).
#![allow(dead_code)]

use crate::common::{self, Model};
use fmi_sys::fmi3 as c;
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;
use tracked_vehicle::ffi::*;

pub const OK: c::fmi3Status = c::fmi3Status_fmi3OK;
pub const DISCARD: c::fmi3Status = c::fmi3Status_fmi3Discard;
pub const ERROR: c::fmi3Status = c::fmi3Status_fmi3Error;

/// One log line: status, category, message.
pub type Line = (c::fmi3Status, String, String);

/// Where the callback writes: the instance environment points to it.
pub type Lines = Mutex<Vec<Line>>;

/// The host's fmi3LogMessageCallback.
///
/// # Safety
/// `env` is a `&Lines` of a live [`Host3`]; the strings are NUL-terminated or NULL.
pub unsafe extern "C" fn log_message(
    env: c::fmi3InstanceEnvironment,
    status: c::fmi3Status,
    category: c::fmi3String,
    message: c::fmi3String,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: NUL-terminated per the contract.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    // SAFETY: `env` points to the host's Lines per the contract.
    let lines = unsafe { &*(env as *const Lines) };
    lines
        .lock()
        .unwrap()
        .push((status, text(category), text(message)));
}

/// An FMI 3.0 instance behind the C API; freed on drop.
pub struct Host3 {
    pub model: &'static Model,
    pub c: c::fmi3Instance,
    pub lines: Box<Lines>,
    pub time: f64,
    pub me: bool,
}

impl Host3 {
    fn instantiate(model: &'static Model, me: bool) -> Host3 {
        let lines: Box<Lines> = Box::default();
        let env = &*lines as *const Lines as *mut c_void;
        let name = CString::new("host3").unwrap();
        let token = CString::new(model.guid.clone()).unwrap();
        // SAFETY: NUL-terminated strings that outlive the call; `env` lives as long as the host.
        let c = unsafe {
            if me {
                fmi3InstantiateModelExchange(
                    name.as_ptr(),
                    token.as_ptr(),
                    std::ptr::null(),
                    false,
                    false,
                    env,
                    Some(log_message),
                )
            } else {
                fmi3InstantiateCoSimulation(
                    name.as_ptr(),
                    token.as_ptr(),
                    std::ptr::null(),
                    false,
                    false,
                    false,
                    false,
                    std::ptr::null(),
                    0,
                    env,
                    Some(log_message),
                    None,
                )
            }
        };
        assert!(!c.is_null(), "{:?}", lines.lock().unwrap());
        Host3 {
            model,
            c,
            lines,
            time: 0.0,
            me,
        }
    }

    pub fn cs(model: &'static Model) -> Host3 {
        Host3::instantiate(model, false)
    }

    pub fn me(model: &'static Model) -> Host3 {
        Host3::instantiate(model, true)
    }

    /// Initialization (tolerance 1e-8, start 0) with `params` set in Initialization Mode; ME
    /// ends in Continuous-Time Mode (through one round of event iteration).
    pub fn init(&mut self, params: &[(&str, f64)]) {
        // SAFETY: `self.c` is live.
        unsafe {
            assert_eq!(
                fmi3EnterInitializationMode(self.c, true, 1e-8, 0.0, false, 0.0),
                OK
            );
            for &(name, x) in params {
                assert_eq!(self.set(name, x), OK, "{name} = {x}: {:?}", self.take());
            }
            assert_eq!(fmi3ExitInitializationMode(self.c), OK, "{:?}", self.take());
            if self.me {
                self.update_discrete_states();
                assert_eq!(fmi3EnterContinuousTimeMode(self.c), OK);
            }
        }
        self.time = 0.0;
    }

    /// One round of fmi3UpdateDiscreteStates; whether another is needed.
    pub fn update_discrete_states(&self) -> bool {
        let (mut again, mut term, mut nom, mut val, mut def) = (true, true, true, true, true);
        let mut next = f64::NAN;
        // SAFETY: writable out-arguments.
        let s = unsafe {
            fmi3UpdateDiscreteStates(
                self.c, &mut again, &mut term, &mut nom, &mut val, &mut def, &mut next,
            )
        };
        assert_eq!(s, OK, "{:?}", self.take());
        assert!(!term && !def);
        again
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.model.vr(name)
    }

    pub fn take(&self) -> Vec<Line> {
        std::mem::take(&mut *self.lines.lock().unwrap())
    }

    /// Exactly one log line since the last call, an fmi3Error, containing each of `parts`.
    pub fn one_error(&self, parts: &[&str]) {
        let lines = self.take();
        assert_eq!(lines.len(), 1, "{lines:#?}");
        assert_eq!(lines[0].0, ERROR, "{lines:?}");
        for p in parts {
            assert!(lines[0].2.contains(p), "{:?} lacks {p:?}", lines[0].2);
        }
    }

    pub fn set(&self, name: &str, x: f64) -> c::fmi3Status {
        let r = [self.vr(name)];
        // SAFETY: arrays of one element.
        unsafe { fmi3SetFloat64(self.c, r.as_ptr(), 1, &x, 1) }
    }

    pub fn get_all(&self, vrs: &[u32]) -> Vec<f64> {
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of vrs.len() elements.
        let s =
            unsafe { fmi3GetFloat64(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len()) };
        assert_eq!(s, OK, "{:?}", self.take());
        out
    }

    pub fn get(&self, name: &str) -> f64 {
        self.get_all(&[self.vr(name)])[0]
    }

    /// fmi3DoStep from the host's time by `h`; the status, `terminateSimulation`.
    pub fn step(&mut self, h: f64) -> (c::fmi3Status, bool) {
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
        // SAFETY: writable out-arguments.
        let s = unsafe {
            fmi3DoStep(
                self.c,
                self.time,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        if s == OK {
            assert!(!event && !early && !terminate);
            assert_eq!(last, self.time + h);
            self.time += h;
        }
        (s, terminate)
    }

    /// The number of continuous states and of event indicators (ME).
    pub fn counts(&self) -> (usize, usize) {
        let (mut nx, mut nz) = (usize::MAX, usize::MAX);
        // SAFETY: writable out-arguments.
        unsafe {
            assert_eq!(fmi3GetNumberOfContinuousStates(self.c, &mut nx), OK);
            assert_eq!(fmi3GetNumberOfEventIndicators(self.c, &mut nz), OK);
        }
        (nx, nz)
    }

    pub fn states(&self) -> Vec<f64> {
        let mut x = vec![f64::NAN; self.counts().0];
        // SAFETY: nx writable elements.
        let s = unsafe { fmi3GetContinuousStates(self.c, x.as_mut_ptr(), x.len()) };
        assert_eq!(s, OK, "{:?}", self.take());
        x
    }

    pub fn set_states(&self, x: &[f64]) -> c::fmi3Status {
        // SAFETY: x.len() elements.
        unsafe { fmi3SetContinuousStates(self.c, x.as_ptr(), x.len()) }
    }

    pub fn derivatives(&self) -> Vec<f64> {
        let mut dx = vec![f64::NAN; self.counts().0];
        // SAFETY: nx writable elements.
        let s = unsafe { fmi3GetContinuousStateDerivatives(self.c, dx.as_mut_ptr(), dx.len()) };
        assert_eq!(s, OK, "{:?}", self.take());
        dx
    }

    pub fn event_indicators(&self) -> Vec<f64> {
        let mut z = vec![f64::NAN; self.counts().1];
        // SAFETY: nz writable elements.
        let s = unsafe { fmi3GetEventIndicators(self.c, z.as_mut_ptr(), z.len()) };
        assert_eq!(s, OK, "{:?}", self.take());
        z
    }

    /// fmi3GetDirectionalDerivative of `unknowns` along `seed` on `knowns`.
    pub fn directional(&self, unknowns: &[u32], knowns: &[u32], seed: &[f64]) -> Vec<f64> {
        self.derivative(
            fmi3GetDirectionalDerivative,
            unknowns,
            knowns,
            seed,
            unknowns.len(),
        )
    }

    /// fmi3GetAdjointDerivative: `seed` on the unknowns, one value per known.
    pub fn adjoint(&self, unknowns: &[u32], knowns: &[u32], seed: &[f64]) -> Vec<f64> {
        self.derivative(
            fmi3GetAdjointDerivative,
            unknowns,
            knowns,
            seed,
            knowns.len(),
        )
    }

    fn derivative(
        &self,
        f: unsafe extern "C" fn(
            c::fmi3Instance,
            *const u32,
            usize,
            *const u32,
            usize,
            *const f64,
            usize,
            *mut f64,
            usize,
        ) -> c::fmi3Status,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        n_out: usize,
    ) -> Vec<f64> {
        let mut out = vec![f64::NAN; n_out];
        // SAFETY: arrays of the lengths passed.
        let s = unsafe {
            f(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                seed.len(),
                out.as_mut_ptr(),
                n_out,
            )
        };
        assert_eq!(s, OK, "{:?}", self.take());
        out
    }

    /// The value references of the states and their derivatives (from the table's rows).
    pub fn state_vrs(&self) -> (Vec<u32>, Vec<u32>) {
        common::Host::of(self.model).state_vrs()
    }

    pub fn get_state(&self) -> c::fmi3FMUState {
        let mut s: c::fmi3FMUState = std::ptr::null_mut();
        // SAFETY: a writable handle holding NULL.
        assert_eq!(
            unsafe { fmi3GetFMUState(self.c, &mut s) },
            OK,
            "{:?}",
            self.take()
        );
        s
    }

    pub fn serialize(&self, s: c::fmi3FMUState) -> Vec<u8> {
        let mut n = 0usize;
        // SAFETY: a writable size; then a buffer of that size.
        unsafe {
            assert_eq!(fmi3SerializedFMUStateSize(self.c, s, &mut n), OK);
            let mut bytes = vec![0u8; n];
            assert_eq!(fmi3SerializeFMUState(self.c, s, bytes.as_mut_ptr(), n), OK);
            bytes
        }
    }

    pub fn deserialize(&self, bytes: &[u8]) -> (c::fmi3Status, c::fmi3FMUState) {
        let mut s: c::fmi3FMUState = std::ptr::null_mut();
        // SAFETY: `bytes.len()` readable bytes, a writable handle holding NULL.
        let status =
            unsafe { fmi3DeserializeFMUState(self.c, bytes.as_ptr(), bytes.len(), &mut s) };
        (status, s)
    }
}

impl Drop for Host3 {
    fn drop(&mut self) {
        // SAFETY: live until here; freed once.
        unsafe { fmi3FreeInstance(self.c) };
    }
}

//! Fuzzing the FMI 3.0 C API of every FMU: random sequences of fmi3* calls, Co-Simulation and
//! Model Exchange, with hostile arguments (unknown value references, NaN, infinities, huge
//! values, NULL arrays and out-arguments, lengths that do not match, any byte as a bool, wrong
//! communication points and modes), FMU states saved, restored, freed, made up and serialized
//! states truncated or flipped; through the exported functions with a real
//! fmi3LogMessageCallback (tests/fmi3_host).
//!
//! After every call: the status is fmi3OK, fmi3Discard or fmi3Error, never fmi3Fatal (a panic
//! caught at the boundary is a bug all the same); every fmi3Error wrote exactly one log line,
//! naming the function; every value read back with fmi3OK is finite.
//!
//! Bounded by time: `TVFMU_FUZZ_SECONDS` (default 10, split between the FMUs), at least 100
//! sequences per FMU, from a fixed seed. A failing sequence is shrunk by proptest and printed.
mod common;
mod fmi3_host;

use common::{models, Model};
use fmi3_host::{Host3, ERROR, OK};
use fmi_sys::fmi3 as c;
use proptest::prelude::*;
use proptest::test_runner::{TestCaseError, TestRunner};
use std::ptr::{null, null_mut};
use std::time::{Duration, Instant};
use tracked_vehicle::ffi::*;

fn value() -> impl Strategy<Value = f64> + Clone {
    prop_oneof![
        prop::sample::select(vec![
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            5e-324,
            1e300,
            -1e300,
            1e-9,
            1.0,
            -1.0,
            10.0,
            1000.0,
        ]),
        -50.0..50.0f64,
    ]
}

/// A value reference: one of the FMU's, one FMI 3.0 adds (time, event indicators), or none.
fn vr(m: &Model) -> impl Strategy<Value = u32> + Clone {
    let n = m.vars.len() as u32;
    prop_oneof![4 => 0..n, 1 => n..n + 4, 1 => Just(u32::MAX)]
}

/// An FMU-state handle: one saved before, NULL, or made up.
#[derive(Clone, Debug)]
enum Handle {
    Saved(usize),
    Null,
    MadeUp(usize),
}

fn handle() -> impl Strategy<Value = Handle> {
    prop_oneof![
        4 => (0..4usize).prop_map(Handle::Saved),
        1 => Just(Handle::Null),
        1 => (1..1000usize).prop_map(|a| Handle::MadeUp(a * 8)),
    ]
}

#[derive(Clone, Debug)]
enum Op {
    EnterInit(Option<f64>, f64, Option<f64>),
    ExitInit,
    Terminate,
    Reset,
    SetFloat64(Vec<u32>, Vec<f64>, usize),
    GetFloat64(Vec<u32>, usize, bool),
    SetInt32(u32, i32),
    GetInt32(u32),
    SetBoolean(u32, u8),
    GetBoolean(u32),
    GetString(u32),
    GetUInt8(u32),
    SetClock(u32),
    DoStep(f64, f64, bool),
    SetTime(f64),
    SetStates(Vec<f64>),
    Derivatives(usize, bool),
    EventIndicators(usize),
    States(usize),
    Nominals(usize),
    EnterEventMode,
    UpdateDiscreteStates(bool),
    EnterContinuousTimeMode,
    CompletedIntegratorStep(bool),
    Directional(Vec<u32>, Vec<u32>, Vec<f64>, usize),
    Adjoint(Vec<u32>, Vec<u32>, Vec<f64>, usize),
    Dependencies(u32, bool),
    GetState(Handle),
    SetState(Handle),
    FreeState(Handle),
    Serialize(Handle, bool),
    Deserialize(usize, Option<usize>),
    DebugLogging(bool, u8),
}

fn op(m: &'static Model) -> impl Strategy<Value = Op> {
    let vrs = prop::collection::vec(vr(m), 0..4);
    let vals = prop::collection::vec(value(), 0..10);
    let len = prop_oneof![8 => Just(usize::MAX), 1 => 0..12usize];
    prop_oneof![
        (
            prop::option::of(value()),
            value(),
            prop::option::of(value())
        )
            .prop_map(|(a, b, c)| Op::EnterInit(a, b, c)),
        Just(Op::ExitInit),
        Just(Op::Terminate),
        Just(Op::Reset),
        (vrs.clone(), vals.clone(), len.clone()).prop_map(|(v, x, n)| Op::SetFloat64(v, x, n)),
        (vrs.clone(), len.clone(), any::<bool>()).prop_map(|(v, n, z)| Op::GetFloat64(v, n, z)),
        (vr(m), any::<i32>()).prop_map(|(v, x)| Op::SetInt32(v, x)),
        vr(m).prop_map(Op::GetInt32),
        (vr(m), any::<u8>()).prop_map(|(v, b)| Op::SetBoolean(v, b)),
        vr(m).prop_map(Op::GetBoolean),
        vr(m).prop_map(Op::GetString),
        vr(m).prop_map(Op::GetUInt8),
        vr(m).prop_map(Op::SetClock),
        step(),
        step(),
        step(),
        value().prop_map(Op::SetTime),
        vals.clone().prop_map(Op::SetStates),
        (len.clone(), any::<bool>()).prop_map(|(n, z)| Op::Derivatives(n, z)),
        len.clone().prop_map(Op::EventIndicators),
        len.clone().prop_map(Op::States),
        len.clone().prop_map(Op::Nominals),
        Just(Op::EnterEventMode),
        any::<bool>().prop_map(Op::UpdateDiscreteStates),
        Just(Op::EnterContinuousTimeMode),
        any::<bool>().prop_map(Op::CompletedIntegratorStep),
        (vrs.clone(), vrs.clone(), vals.clone(), len.clone())
            .prop_map(|(u, k, s, n)| Op::Directional(u, k, s, n)),
        (vrs.clone(), vrs, vals, len).prop_map(|(u, k, s, n)| Op::Adjoint(u, k, s, n)),
        (vr(m), any::<bool>()).prop_map(|(v, z)| Op::Dependencies(v, z)),
        handle().prop_map(Op::GetState),
        handle().prop_map(Op::SetState),
        handle().prop_map(Op::FreeState),
        (handle(), prop::bool::weighted(0.1)).prop_map(|(h, z)| Op::Serialize(h, z)),
        (0..4usize, prop::option::weighted(0.3, 0..400usize))
            .prop_map(|(i, c)| Op::Deserialize(i, c)),
        (any::<bool>(), 0..8u8).prop_map(|(on, k)| Op::DebugLogging(on, k)),
    ]
}

/// fmi3DoStep from the host's time (0.01 stands for it) or another, by 0.01 or another.
fn step() -> impl Strategy<Value = Op> {
    let t = prop_oneof![3 => Just(0.01), 1 => value()];
    // Steps the integrator cannot finish end at its work bound (0.4 s of work in a release
    // build, far more in a debug one): long ones only in release builds.
    let long: &[f64] = if cfg!(debug_assertions) {
        &[]
    } else {
        &[1e300, f64::MAX, 1e4]
    };
    let hostile = [
        0.0,
        -0.0,
        -1.0,
        f64::NAN,
        f64::INFINITY,
        5e-324,
        1e-9,
        1.0,
        10.0,
    ];
    let h = prop_oneof![
        3 => Just(0.01),
        1 => prop::sample::select([&hostile[..], long].concat())
    ];
    (t, h, prop::bool::weighted(0.1)).prop_map(|(t, h, z)| Op::DoStep(t, h, z))
}

/// A sequence that mostly gets somewhere: an initialised instance, then random calls.
fn sequence(m: &'static Model) -> impl Strategy<Value = ((bool, bool), Vec<Op>)> {
    let kind = (any::<bool>(), prop::bool::weighted(0.8));
    (kind, prop::collection::vec(op(m), 1..40)).prop_map(|((me, recover), mut ops)| {
        let start = if me {
            vec![
                Op::EnterInit(Some(1e-6), 0.0, None),
                Op::ExitInit,
                Op::UpdateDiscreteStates(false),
                Op::EnterContinuousTimeMode,
            ]
        } else {
            vec![Op::EnterInit(Some(1e-6), 0.0, None), Op::ExitInit]
        };
        ops.splice(0..0, start);
        ((me, recover), ops)
    })
}

/// The array a call gets: `n` elements of `v` (`usize::MAX`: all of them), NULL for `null`.
fn arr<T: Copy + Default>(v: &[T], n: usize, len: usize) -> (Vec<T>, usize) {
    let k = if n == usize::MAX { len } else { n };
    let mut out = v.to_vec();
    out.resize(k.max(v.len()), T::default());
    (out, k)
}

struct Run {
    h: Host3,
    saved: Vec<c::fmi3FMUState>,
    bytes: Vec<Vec<u8>>,
}

impl Run {
    fn handle(&self, h: &Handle) -> c::fmi3FMUState {
        match h {
            Handle::Saved(_) if self.saved.is_empty() => null_mut(),
            Handle::Saved(i) => self.saved[i % self.saved.len()],
            Handle::Null => null_mut(),
            Handle::MadeUp(a) => *a as c::fmi3FMUState,
        }
    }

    /// One call; its status and what it read (checked finite when OK).
    fn call(&mut self, op: &Op) -> (c::fmi3Status, Vec<f64>, &'static str) {
        let i = self.h.c;
        // The model's sizes (a Co-Simulation instance has none to ask for).
        let (nx, nz) = if self.h.me { self.h.counts() } else { (0, 0) };
        let mut read = Vec::new();
        // SAFETY: every array passed has at least the length passed, or is NULL on purpose;
        // handles are the FMU's, NULL, or made up (which it must refuse without reading).
        let status = unsafe {
            match op {
                Op::EnterInit(tol, start, stop) => fmi3EnterInitializationMode(
                    i,
                    tol.is_some(),
                    tol.unwrap_or(0.0),
                    *start,
                    stop.is_some(),
                    stop.unwrap_or(0.0),
                ),
                Op::ExitInit => fmi3ExitInitializationMode(i),
                Op::Terminate => fmi3Terminate(i),
                Op::Reset => fmi3Reset(i),
                Op::SetFloat64(vrs, x, n) => {
                    let (x, k) = arr(x, *n, vrs.len());
                    fmi3SetFloat64(i, vrs.as_ptr(), vrs.len(), x.as_ptr(), k)
                }
                Op::GetFloat64(vrs, n, null_out) => {
                    let (mut x, k) = arr(&[], *n, vrs.len());
                    let p = if *null_out {
                        null_mut()
                    } else {
                        x.as_mut_ptr()
                    };
                    let s = fmi3GetFloat64(i, vrs.as_ptr(), vrs.len(), p, k);
                    read = x;
                    read.truncate(vrs.len());
                    s
                }
                Op::SetInt32(vr, x) => fmi3SetInt32(i, vr, 1, x, 1),
                Op::GetInt32(vr) => fmi3GetInt32(i, vr, 1, &mut 0, 1),
                Op::SetBoolean(vr, b) => {
                    // Any byte, as a C host may pass it.
                    fmi3SetBoolean(i, vr, 1, (b as *const u8).cast(), 1)
                }
                Op::GetBoolean(vr) => fmi3GetBoolean(i, vr, 1, &mut false, 1),
                Op::GetString(vr) => {
                    let mut s = null();
                    let st = fmi3GetString(i, vr, 1, &mut s, 1);
                    if st == OK {
                        assert!(!s.is_null());
                    }
                    st
                }
                Op::GetUInt8(vr) => fmi3GetUInt8(i, vr, 1, &mut 0, 1),
                Op::SetClock(vr) => fmi3SetClock(i, vr, 1, &true),
                Op::DoStep(t, h, null_out) => {
                    let (mut a, mut b, mut c, mut last) = (false, false, false, 0.0);
                    let t = if *t == 0.01 { self.h.time } else { *t };
                    let p = if *null_out {
                        null_mut()
                    } else {
                        &mut last as *mut f64
                    };
                    let s = fmi3DoStep(i, t, *h, true, &mut a, &mut b, &mut c, p);
                    if s == OK {
                        self.h.time = last;
                        read.push(last);
                    }
                    s
                }
                Op::SetTime(t) => fmi3SetTime(i, *t),
                Op::SetStates(x) => fmi3SetContinuousStates(i, x.as_ptr(), x.len().min(nx + 1)),
                Op::Derivatives(n, null_out) => {
                    let (mut x, k) = arr(&[], *n, nx);
                    let p = if *null_out {
                        null_mut()
                    } else {
                        x.as_mut_ptr()
                    };
                    let s = fmi3GetContinuousStateDerivatives(i, p, k);
                    read = x;
                    s
                }
                Op::EventIndicators(n) => {
                    let (mut x, k) = arr(&[], *n, nz);
                    let s = fmi3GetEventIndicators(i, x.as_mut_ptr(), k);
                    read = x;
                    s
                }
                Op::States(n) => {
                    let (mut x, k) = arr(&[], *n, nx);
                    let s = fmi3GetContinuousStates(i, x.as_mut_ptr(), k);
                    read = x;
                    s
                }
                Op::Nominals(n) => {
                    let (mut x, k) = arr(&[], *n, nx);
                    let s = fmi3GetNominalsOfContinuousStates(i, x.as_mut_ptr(), k);
                    read = x;
                    s
                }
                Op::EnterEventMode => fmi3EnterEventMode(i),
                Op::UpdateDiscreteStates(null_out) => {
                    let mut f = [false; 5];
                    let mut next = 0.0;
                    let p = if *null_out {
                        null_mut()
                    } else {
                        &mut next as *mut f64
                    };
                    let [a, b, c, d, e] = &mut f;
                    fmi3UpdateDiscreteStates(i, a, b, c, d, e, p)
                }
                Op::EnterContinuousTimeMode => fmi3EnterContinuousTimeMode(i),
                Op::CompletedIntegratorStep(null_out) => {
                    let mut a = false;
                    let p = if *null_out {
                        null_mut()
                    } else {
                        &mut a as *mut bool
                    };
                    fmi3CompletedIntegratorStep(i, true, &mut false, p)
                }
                Op::Directional(u, k, seed, n) | Op::Adjoint(u, k, seed, n) => {
                    let forward = matches!(op, Op::Directional(..));
                    let (seed_len, out_len) = if forward {
                        (k.len(), u.len())
                    } else {
                        (u.len(), k.len())
                    };
                    let (seed, ns) = arr(seed, *n, seed_len);
                    let mut out = vec![0.0; out_len.max(ns)];
                    let f = if forward {
                        fmi3GetDirectionalDerivative
                    } else {
                        fmi3GetAdjointDerivative
                    };
                    let s = f(
                        i,
                        u.as_ptr(),
                        u.len(),
                        k.as_ptr(),
                        k.len(),
                        seed.as_ptr(),
                        ns,
                        out.as_mut_ptr(),
                        out_len,
                    );
                    out.truncate(out_len);
                    read = out;
                    s
                }
                Op::Dependencies(vr, null_out) => {
                    let mut n = 0usize;
                    let p = if *null_out {
                        null_mut()
                    } else {
                        &mut n as *mut usize
                    };
                    let s = fmi3GetNumberOfVariableDependencies(i, *vr, p);
                    if s == OK {
                        let (mut a, mut b, mut e, mut k) =
                            (vec![0; n], vec![0; n], vec![0; n], vec![0; n]);
                        let s2 = fmi3GetVariableDependencies(
                            i,
                            *vr,
                            a.as_mut_ptr(),
                            b.as_mut_ptr(),
                            e.as_mut_ptr(),
                            k.as_mut_ptr(),
                            n,
                        );
                        assert_eq!(s2, OK, "{:?}", self.h.take());
                    }
                    s
                }
                Op::GetState(h) => {
                    let mut s = self.handle(h);
                    let st = fmi3GetFMUState(i, &mut s);
                    if st == OK && !self.saved.contains(&s) {
                        self.saved.push(s);
                    }
                    st
                }
                Op::SetState(h) => {
                    let st = fmi3SetFMUState(i, self.handle(h));
                    if st == OK {
                        let mut t = 0.0;
                        // time's value reference is the table's last + 1
                        let vr = self.h.model.vars.iter().map(|v| v.vr).max().unwrap() + 1;
                        if fmi3GetFloat64(i, &vr, 1, &mut t, 1) == OK {
                            self.h.time = t;
                        }
                        self.h.take();
                    }
                    st
                }
                Op::FreeState(h) => {
                    let mut s = self.handle(h);
                    let before = s;
                    let st = fmi3FreeFMUState(i, &mut s);
                    if st == OK {
                        assert!(s.is_null());
                        self.saved.retain(|&x| x != before);
                    }
                    st
                }
                Op::Serialize(h, small) => {
                    let s = self.handle(h);
                    let mut n = 0usize;
                    let st = fmi3SerializedFMUStateSize(i, s, &mut n);
                    if st != OK {
                        return (st, read, "fmi3SerializedFMUStateSize");
                    }
                    let size = if *small { n / 2 } else { n };
                    let mut bytes = vec![0u8; size];
                    let st = fmi3SerializeFMUState(i, s, bytes.as_mut_ptr(), size);
                    if st == OK {
                        self.bytes.push(bytes);
                    }
                    return (st, read, "fmi3SerializeFMUState");
                }
                Op::Deserialize(k, cut) => {
                    let mut bytes = match self.bytes.len() {
                        0 => vec![7; 64],
                        n => self.bytes[k % n].clone(),
                    };
                    if let Some(c) = cut {
                        if *c < bytes.len() {
                            if c % 2 == 0 {
                                bytes.truncate(*c);
                            } else {
                                bytes[*c] ^= 0x10;
                            }
                        }
                    }
                    let mut s = null_mut();
                    let st = fmi3DeserializeFMUState(i, bytes.as_ptr(), bytes.len(), &mut s);
                    if st == OK {
                        self.saved.push(s);
                    }
                    st
                }
                Op::DebugLogging(on, k) => {
                    let names = [c"logEvents", c"logStatusError", c"nonsense", c"logAll"];
                    let cats: Vec<*const i8> = names
                        .iter()
                        .take(*k as usize % 5)
                        .map(|s| s.as_ptr())
                        .collect();
                    fmi3SetDebugLogging(i, *on, cats.len(), cats.as_ptr())
                }
            }
        };
        (status, read, name(op))
    }
}

/// The C function an op calls (what its error line must name).
fn name(op: &Op) -> &'static str {
    match op {
        Op::EnterInit(..) => "fmi3EnterInitializationMode",
        Op::ExitInit => "fmi3ExitInitializationMode",
        Op::Terminate => "fmi3Terminate",
        Op::Reset => "fmi3Reset",
        Op::SetFloat64(..) => "fmi3SetFloat64",
        Op::GetFloat64(..) => "fmi3GetFloat64",
        Op::SetInt32(..) => "fmi3SetInt32",
        Op::GetInt32(..) => "fmi3GetInt32",
        Op::SetBoolean(..) => "fmi3SetBoolean",
        Op::GetBoolean(..) => "fmi3GetBoolean",
        Op::GetString(..) => "fmi3GetString",
        Op::GetUInt8(..) => "fmi3GetUInt8",
        Op::SetClock(..) => "fmi3SetClock",
        Op::DoStep(..) => "fmi3DoStep",
        Op::SetTime(..) => "fmi3SetTime",
        Op::SetStates(..) => "fmi3SetContinuousStates",
        Op::Derivatives(..) => "fmi3GetContinuousStateDerivatives",
        Op::EventIndicators(..) => "fmi3GetEventIndicators",
        Op::States(..) => "fmi3GetContinuousStates",
        Op::Nominals(..) => "fmi3GetNominalsOfContinuousStates",
        Op::EnterEventMode => "fmi3EnterEventMode",
        Op::UpdateDiscreteStates(..) => "fmi3UpdateDiscreteStates",
        Op::EnterContinuousTimeMode => "fmi3EnterContinuousTimeMode",
        Op::CompletedIntegratorStep(..) => "fmi3CompletedIntegratorStep",
        Op::Directional(..) => "fmi3GetDirectionalDerivative",
        Op::Adjoint(..) => "fmi3GetAdjointDerivative",
        Op::Dependencies(..) => "fmi3GetNumberOfVariableDependencies",
        Op::GetState(..) => "fmi3GetFMUState",
        Op::SetState(..) => "fmi3SetFMUState",
        Op::FreeState(..) => "fmi3FreeFMUState",
        Op::Serialize(..) => "fmi3SerializedFMUStateSize",
        Op::Deserialize(..) => "fmi3DeserializeFMUState",
        Op::DebugLogging(..) => "fmi3SetDebugLogging",
    }
}

/// Per function: calls that returned fmi3OK, fmi3Warning, fmi3Discard, fmi3Error (to see that the
/// sequences reach both sides of each function).
static OUTCOMES: std::sync::Mutex<std::collections::BTreeMap<&'static str, [u64; 4]>> =
    std::sync::Mutex::new(std::collections::BTreeMap::new());

fn run_case(
    m: &'static Model,
    (me, recover): (bool, bool),
    ops: &[Op],
) -> Result<(), TestCaseError> {
    let mut run = Run {
        h: if me { Host3::me(m) } else { Host3::cs(m) },
        saved: Vec::new(),
        bytes: Vec::new(),
    };
    for (k, op) in ops.iter().enumerate() {
        let (status, read, function) = run.call(op);
        let lines = run.h.take();
        if let Some(n) = OUTCOMES
            .lock()
            .unwrap()
            .entry(function)
            .or_default()
            .get_mut(status as usize)
        {
            *n += 1;
        }
        let at = || format!("{}: op {k} {op:?}: status {status}, log {lines:?}", m.id);
        prop_assert!(status <= ERROR, "{}", at());
        if status == ERROR {
            // Exactly one line, naming the function (an error's line is never suppressed).
            let errors: Vec<_> = lines.iter().filter(|l| l.0 == ERROR).collect();
            prop_assert_eq!(errors.len(), 1, "{}", at());
            prop_assert!(errors[0].2.starts_with(function), "{}", at());
        }
        if status == OK {
            prop_assert!(
                read.iter().all(|x| x.is_finite()),
                "{}: read {read:?}",
                at()
            );
        }
        if status == ERROR && recover {
            // What a host does next: reset and start again (to explore further than the
            // first error).
            // SAFETY: live instance.
            prop_assert_eq!(unsafe { fmi3Reset(run.h.c) }, OK);
            run.h.init(&[]);
            run.h.take();
        }
    }
    for mut s in run.saved.drain(..) {
        // SAFETY: the instance's own live states.
        unsafe { fmi3FreeFMUState(run.h.c, &mut s) };
    }
    Ok(())
}

/// Sequences per FMU at the least.
const MIN_CASES: u64 = 100;

#[test]
fn random_fmi3_call_sequences_never_crash_and_every_error_is_one_line() {
    let seconds: f64 = std::env::var("TVFMU_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10.0);
    let mut total = 0;
    for m in models() {
        let until = Instant::now() + Duration::from_secs_f64(seconds / models().len() as f64);
        // Deterministic, and at least MIN_CASES sequences whatever the time: the coverage
        // check below does not depend on the machine's speed.
        let mut runner = TestRunner::deterministic();
        let mut cases = 0u64;
        while cases < MIN_CASES || Instant::now() < until {
            let value = sequence(m).new_tree(&mut runner).unwrap();
            let (kind, ops) = proptest::strategy::ValueTree::current(&value);
            cases += 1;
            if let Err(e) = run_case(m, kind, &ops) {
                // Shrink: proptest's runner from the failing tree.
                let result = runner.run_one(value, |(kind, ops)| run_case(m, kind, &ops));
                panic!("{}: {e}\nshrunk: {result:?}", m.id);
            }
        }
        eprintln!("{}: {cases} FMI 3.0 call sequences", m.id);
        total += cases;
    }
    assert!(total > 20, "only {total} sequences ran");
    let outcomes = OUTCOMES.lock().unwrap();
    for (f, [ok, _, discard, error]) in outcomes.iter() {
        eprintln!("{f}: {ok} OK, {discard} Discard, {error} Error");
    }
    // Each function was reached in a state where it works, and refused something.
    for f in [
        "fmi3DoStep",
        "fmi3SetFloat64",
        "fmi3GetFloat64",
        "fmi3GetContinuousStateDerivatives",
        "fmi3SetFMUState",
        "fmi3DeserializeFMUState",
        "fmi3GetDirectionalDerivative",
        "fmi3UpdateDiscreteStates",
    ] {
        let [ok, _, _, error] = outcomes[f];
        assert!(ok > 0 && error > 0, "{f}: {ok} OK, {error} Error");
    }
}

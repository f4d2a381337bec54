//! `cargo bench --bench model_exchange`: the cost of one fmi2GetDerivatives through the C API
//! (a Model Exchange instance made by fmi2Instantiate) against the bare right-hand side
//! (`OdeSystem::rhs` of the same system at the same state), for every FMU; medians of the same
//! run, so the ratio is what to read (the machines here are shared). Also the pair an importer
//! calls per evaluation, fmi2SetContinuousStates + fmi2GetDerivatives, and
//! fmi2GetEventIndicators.
use fmi_sys::fmi2 as c;
use std::ffi::CString;
use std::hint::black_box;
use std::time::Instant;
use tracked_vehicle::ffi::*;
use tracked_vehicle::fmi::model::{Access, Causality, Context, ContinuousModel, FmuModel};
use tracked_vehicle::fmus::shell::{OdeFmu, Shell};
use tracked_vehicle::physics::drive::{SpeedDrive, TorqueDrive};
use tracked_vehicle::physics::final_drive::SpeedVehicle;
use tracked_vehicle::physics::torque_vehicle::TorqueVehicle;

/// Median over `reps` runs of `f` (which makes `n` calls), in ns per call.
fn median_ns(reps: usize, n: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64() / n as f64 * 1e9
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

/// A state and inputs of ordinary magnitudes (every state non-zero: the vehicle slides and
/// turns), set through the table on `m` and returned as (states, input values).
fn operating_point<S: OdeFmu<N>, const N: usize>(m: &mut Shell<S, N>) -> (Vec<f64>, Vec<f64>) {
    let x: Vec<f64> = (0..N).map(|i| 0.5 + 0.3 * i as f64).collect();
    m.state.copy_from_slice(&x);
    let mut inputs = Vec::new();
    for v in Shell::<S, N>::variables() {
        if let (Causality::Input, Access::Real { set: Some(set), .. }) = (v.causality, &v.access) {
            let value = 2.0 + inputs.len() as f64;
            set(m, value).expect("an ordinary input");
            inputs.push(value);
        }
    }
    (x, inputs)
}

fn bench<S: OdeFmu<N>, const N: usize>() {
    let id = <Shell<S, N> as FmuModel>::MODEL_IDENTIFIER;
    let mut bare = Shell::<S, N>::instantiate(&Context::default());
    let (x, u) = operating_point(&mut bare);
    let input_vrs: Vec<u32> = Shell::<S, N>::variables()
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| v.vr)
        .collect();
    let nz = <Shell<S, N> as ContinuousModel>::N_EVENT_INDICATORS;
    let guid = CString::new(tracked_vehicle::fmi::guid::guid::<Shell<S, N>>()).unwrap();
    let callbacks = c::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let ok = c::fmi2Status_fmi2OK;
    let n = 200_000;
    // SAFETY: valid strings and callbacks; every array has the length passed; freed at the end.
    unsafe {
        let inst = fmi2Instantiate(
            c"bench".as_ptr(),
            c::fmi2Type_fmi2ModelExchange,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        );
        assert!(!inst.is_null());
        assert_eq!(fmi2SetupExperiment(inst, 0, 0.0, 0.0, 0, 0.0), ok);
        assert_eq!(fmi2EnterInitializationMode(inst), ok);
        assert_eq!(fmi2ExitInitializationMode(inst), ok);
        let mut info = std::mem::zeroed::<c::fmi2EventInfo>();
        let set = fmi2SetReal(inst, input_vrs.as_ptr(), u.len(), u.as_ptr());
        assert_eq!(set, ok);
        assert_eq!(fmi2NewDiscreteStates(inst, &mut info), ok);
        assert_eq!(fmi2EnterContinuousTimeMode(inst), ok);
        assert_eq!(fmi2SetContinuousStates(inst, x.as_ptr(), N), ok);
        let mut dx = vec![0.0; N];
        let mut z = vec![0.0; nz];
        // The same numbers both ways.
        let mut dy = nalgebra::SVector::<f64, N>::zeros();
        bare.system.rhs(0.0, &bare.state, &mut dy);
        assert_eq!(fmi2GetDerivatives(inst, dx.as_mut_ptr(), N), ok);
        assert_eq!(dx.as_slice(), dy.as_slice(), "{id}");

        let reps = 21;
        let mut rhs = Vec::new();
        let mut get = Vec::new();
        let mut pair = Vec::new();
        let mut indicators = Vec::new();
        // Interleaved, so that a slow phase of the shared machine hits all alike.
        for _ in 0..5 {
            rhs.push(median_ns(reps, n, || {
                for _ in 0..n {
                    bare.system.rhs(0.0, black_box(&bare.state), &mut dy);
                    black_box(&dy);
                }
            }));
            get.push(median_ns(reps, n, || {
                for _ in 0..n {
                    fmi2GetDerivatives(black_box(inst), dx.as_mut_ptr(), N);
                    black_box(&dx);
                }
            }));
            pair.push(median_ns(reps, n, || {
                for _ in 0..n {
                    fmi2SetContinuousStates(black_box(inst), x.as_ptr(), N);
                    fmi2GetDerivatives(inst, dx.as_mut_ptr(), N);
                    black_box(&dx);
                }
            }));
            indicators.push(median_ns(reps, n, || {
                for _ in 0..n {
                    fmi2GetEventIndicators(black_box(inst), z.as_mut_ptr(), nz);
                    black_box(&z);
                }
            }));
        }
        let med = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let (r, g, p, e) = (
            med(&mut rhs),
            med(&mut get),
            med(&mut pair),
            med(&mut indicators),
        );
        println!(
            "{id:<22} rhs {r:8.1} ns   fmi2GetDerivatives {g:8.1} ns ({:.2}x)   +SetContinuousStates {p:8.1} ns ({:.2}x)   fmi2GetEventIndicators {e:8.1} ns",
            g / r,
            p / r
        );
        fmi2FreeInstance(inst);
    }
}

fn main() {
    // cargo nextest lists every target (--list): a bench has no tests to list.
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    println!("one call, median of medians (ratio to the bare right-hand side in the same run)");
    bench::<SpeedVehicle, 10>();
    bench::<TorqueVehicle, 8>();
    bench::<SpeedDrive, 4>();
    bench::<TorqueDrive, 2>();
}

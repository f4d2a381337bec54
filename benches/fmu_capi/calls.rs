//! fmu_capi: the cost of single FMI calls, each timed on its own.
use std::hint::black_box;
use std::time::Instant;

use fmi::fmi2::instance::{CoSimulation, Common};

use super::{Case, Fmu, Refs, RTOL};

/// Per-call costs timed directly, each call on its own (not as a difference of two loops'
/// medians, which is noise), on an instance in the Fig. 11 run: fmi2GetReal of the 9 channels
/// as the first call after a step (the outputs are computed there) and again (cached),
/// fmi2SetReal of both inputs (their current values), and the clock's own cost (an empty
/// interval), which every figure includes. [us]: (median, p25, p75) over 2000 calls each.
pub(super) fn per_call_costs(fmu: &Fmu, refs: &Refs) -> [(f64, f64, f64); 4] {
    const CALLS: usize = 2000;
    let case = Case::fig11(0.01);
    let mut inst = fmu.instantiate();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.set_real(&[refs.u, refs.rtol], &[case.vn, RTOL])
        .unwrap();
    let inputs = [case.omega.0, case.omega.1];
    inst.set_real(&refs.inputs, &inputs).unwrap();
    inst.exit_initialization_mode().unwrap();
    let mut out = [0.0; 9];
    let mut samples = [(); 4].map(|_| Vec::with_capacity(CALLS));
    let timed = |k: usize, samples: &mut [Vec<f64>; 4], f: &mut dyn FnMut()| {
        let start = Instant::now();
        f();
        samples[k].push(start.elapsed().as_secs_f64() * 1e6);
    };
    for i in 0..CALLS {
        inst.do_step(i as f64 * case.h, case.h, true).unwrap();
        timed(0, &mut samples, &mut || {
            inst.get_real(&refs.channels, &mut out).unwrap();
        });
        timed(1, &mut samples, &mut || {
            inst.get_real(&refs.channels, &mut out).unwrap();
        });
        timed(2, &mut samples, &mut || {
            inst.set_real(&refs.inputs, black_box(&inputs)).unwrap();
        });
        timed(3, &mut samples, &mut || {});
        black_box(&out);
    }
    inst.terminate().unwrap();
    samples.map(|mut t| {
        t.sort_by(f64::total_cmp);
        let q = |p: f64| t[((t.len() - 1) as f64 * p).round() as usize];
        (q(0.5), q(0.25), q(0.75))
    })
}

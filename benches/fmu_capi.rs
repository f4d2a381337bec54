//! `cargo bench --bench fmu_capi -- [--quick] [--json FILE] [--fmu FILE] [--no-callgrind]
//! [--callgrind-only | --callgrind-points]` (the last two: all instruction counts, or those of
//! one communication point, alone, printed, no JSON)
//!
//! The FMU's cost through its C API: the built `target/fmu/TrackedVehicle.fmu` is
//! unpacked and its shared library dlopened by the `fmi` crate (a thin Rust host: every call
//! is one call through a function pointer into the FMU), then run the way a co-simulation
//! master runs it. Part of `scripts/bench`, which combines this harness's JSON with the fmpy,
//! dask and SciPy figures of `python -m tvfmu.bench` into one table.
//!
//! Prints medians over repeated runs, and ratios against baselines measured in the same run
//! (machines here are shared and noisy: read figures beside each other, not as absolutes):
//! - ns per right-hand-side evaluation, continuous limit and N sections, at one state (as
//!   `benches/model.rs`) and over the states of the Fig. 11 run;
//! - 60 simulated seconds through the C API, Fig. 11 (5.6 m/s, n = 1.69) and straight running
//!   (5 m/s), at 10 ms and 1 ms communication steps, relativeTolerance 1e-6, in three host
//!   loops: DoStep only; DoStep + GetReal(9 outputs); SetReal(2 inputs) + DoStep + GetReal(9);
//! - the same runs driven through the crate's integrator directly (the baseline: what the FMI
//!   layer adds is the difference), which is also where the step and evaluation counts come
//!   from: the FMU does not expose its integrator statistics, so this harness repeats the
//!   FMU's exact sequence of `Solver::advance_dense` calls and checks that it ends in the FMU's
//!   final state to the last bit (then the counts are the FMU's);
//! - scaling with nSections (0, 1 to 1000) and with simulated time;
//! - with valgrind on PATH: instructions executed inside fmi2DoStep for the Fig. 11 and the
//!   straight runs, and inside each function of one communication point (SetReal of the 2
//!   inputs, DoStep, GetReal of the 6 states) and of one instantiation, through FMI 2.0 and
//!   FMI 3.0 (callgrind; this binary re-runs itself under valgrind), figures the machine's
//!   load does not move.
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;
use tracked_vehicle::fmus::tracked_vehicle::rigid_solver;
use tracked_vehicle::integrator::{OdeSystem, Options, Solver, Stats};
use tracked_vehicle::physics::vehicle::ATOL_SCALE;
use tracked_vehicle::physics::{idx, sprocket_speeds, Inputs, Params, State, Vehicle};

#[path = "fmu_capi/args.rs"]
mod args;
#[path = "fmu_capi/callgrind.rs"]
mod callgrind;
#[path = "fmu_capi/calls.rs"]
mod calls;
#[path = "fmu_capi/point.rs"]
mod point;
use args::{args, Only};
use callgrind::{callgrind_section, point_section};
use calls::per_call_costs;
#[path = "fmu_capi/rhs.rs"]
mod rhs;
#[path = "shared/callgrind.rs"]
mod shared_callgrind;
use rhs::{rhs_ns, rhs_ns_fixed};

/// What a master reads every step (the tvfmu sweeps read the same nine).
const CHANNELS: [&str; 9] = [
    "X",
    "Y",
    "psi",
    "u",
    "v",
    "r",
    "speed",
    "latac",
    "curvature",
];
const STATES: [&str; 6] = ["X", "Y", "psi", "u", "v", "r"];
const RTOL: f64 = 1e-6;

// ---------------------------------------------------------------------------------------------
// Timing

/// Median of `reps` timings of `f`, in seconds.
fn median_secs(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .collect();
    median(&mut t)
}

fn median(t: &mut [f64]) -> f64 {
    t.sort_by(f64::total_cmp);
    let n = t.len();
    if n % 2 == 1 {
        t[n / 2]
    } else {
        0.5 * (t[n / 2 - 1] + t[n / 2])
    }
}

// ---------------------------------------------------------------------------------------------
// The cases

#[derive(Clone, Copy, Debug)]
struct Case {
    name: &'static str,
    /// Initial forward speed u [m/s].
    vn: f64,
    omega: (f64, f64),
    n_sections: u32,
    /// Communication step [s].
    h: f64,
    /// Simulated time [s].
    t_end: f64,
}

impl Case {
    fn fig11(h: f64) -> Case {
        let (l, r) = sprocket_speeds(1.69, 5.6, 0.3);
        Case {
            name: "fig11",
            vn: 5.6,
            omega: (l, r),
            n_sections: 0,
            h,
            t_end: 60.0,
        }
    }

    fn straight(h: f64) -> Case {
        let w = 5.0 / 0.3;
        Case {
            name: "straight",
            vn: 5.0,
            omega: (w, w),
            n_sections: 0,
            h,
            t_end: 60.0,
        }
    }

    fn steps(&self) -> usize {
        (self.t_end / self.h).round() as usize
    }

    fn params(&self) -> Params {
        Params {
            n_sections: self.n_sections,
            ..Params::default()
        }
    }

    fn vehicle(&self) -> Vehicle {
        Vehicle::new(
            self.params(),
            Inputs {
                omega_left: self.omega.0,
                omega_right: self.omega.1,
            },
        )
    }

    fn y0(&self) -> State {
        let mut y = State::zeros();
        y[idx::U] = self.vn;
        y
    }

    fn label(&self) -> String {
        format!(
            "{} N={} h={}ms T={}s",
            self.name,
            self.n_sections,
            self.h * 1e3,
            self.t_end
        )
    }
}

/// The host loop around fmi2DoStep.
#[derive(Clone, Copy, Debug, PartialEq)]
enum HostLoop {
    /// fmi2DoStep only.
    DoStep,
    /// fmi2DoStep, then fmi2GetReal of the 9 channels.
    DoStepGet,
    /// fmi2SetReal of both inputs (same values), fmi2DoStep, fmi2GetReal of the 9 channels.
    SetDoStepGet,
    /// fmi2DoStep, then fmi2GetReal of the 6 states (the CVODE peer's loop; callgrind only).
    DoStepGetStates,
}

impl HostLoop {
    fn name(self) -> &'static str {
        match self {
            HostLoop::DoStep => "dostep",
            HostLoop::DoStepGet => "dostep+get9",
            HostLoop::SetDoStepGet => "set2+dostep+get9",
            HostLoop::DoStepGetStates => "dostep+get6states",
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The integrator driven directly: the FMU's exact sequence of advance() calls

/// Repeats what `TrackedVehicle::do_step` does for each fmi2DoStep: one
/// `advance_dense(t, t + h, STEP_CAP)` with the FMU's tolerances and work bound. (A host that sets the inputs before every step
/// sets them to the values they have: the FMU then keeps its Jacobian, so the sequence is the
/// same for every host loop here; the final-state check would show otherwise.)
#[inline(never)] // callgrind counts the instructions inside it
fn run_direct(case: &Case) -> (State, Stats) {
    let vehicle = case.vehicle();
    let mut solver = rigid_solver(RTOL, case.n_sections);
    let mut y = case.y0();
    for i in 0..case.steps() {
        let t = i as f64 * case.h;
        solver
            .advance_dense(&vehicle, t, &mut y, t + case.h)
            .expect("advance");
    }
    (y, solver.stats().clone())
}

/// The integrator's own cost for the case with no communication points: one `advance` over
/// the whole run (what a co-simulation step could cost at best if the FMU stepped over
/// communication points and interpolated). Returns (median seconds, final state, stats).
fn free_run(case: &Case, reps: usize) -> (f64, State, Stats) {
    let vehicle = case.vehicle();
    let atol = State::from(ATOL_SCALE) * RTOL;
    let mut last = (State::zeros(), Stats::default());
    let secs = median_secs(reps, || {
        let mut solver = Solver::new(Options::new(RTOL, atol).with_max_steps(10_000_000));
        let mut y = case.y0();
        solver
            .advance(&vehicle, 0.0, &mut y, case.t_end)
            .expect("advance");
        last = (y, solver.stats().clone());
    });
    (secs, last.0, last.1)
}

/// States along the run (one per communication point), for rhs timing at realistic states.
fn trajectory(case: &Case) -> Vec<State> {
    let vehicle = case.vehicle();
    let atol = State::from(ATOL_SCALE) * RTOL;
    let mut solver = Solver::new(Options::new(RTOL, atol));
    let mut y = case.y0();
    let mut out = Vec::with_capacity(case.steps());
    for i in 0..case.steps() {
        let t = i as f64 * case.h;
        solver.advance(&vehicle, t, &mut y, t + case.h).unwrap();
        out.push(y);
    }
    out
}

// ---------------------------------------------------------------------------------------------
// The FMU through its C API

struct Fmu {
    import: Fmi2Import,
}

impl Fmu {
    fn load(path: &PathBuf) -> Fmu {
        let import: Fmi2Import = fmi::import::from_path(path)
            .unwrap_or_else(|e| panic!("import {}: {e}", path.display()));
        Fmu { import }
    }

    fn vr(&self, name: &str) -> u32 {
        self.import
            .model_description()
            .model_variable_by_name(name)
            .unwrap_or_else(|_| panic!("{name} in modelDescription.xml"))
            .value_reference
    }

    fn instantiate(&self) -> InstanceCS {
        self.import
            .instantiate_cs("bench", false, false)
            .expect("fmi2Instantiate")
    }
}

/// Value references the loops use, looked up once.
struct Refs {
    inputs: [u32; 2],
    channels: [u32; 9],
    states: [u32; 6],
    u: u32,
    rtol: u32,
    n_sections: u32,
}

impl Refs {
    fn new(fmu: &Fmu) -> Refs {
        Refs {
            inputs: [fmu.vr("omegaLeft"), fmu.vr("omegaRight")],
            channels: CHANNELS.map(|n| fmu.vr(n)),
            states: STATES.map(|n| fmu.vr(n)),
            u: fmu.vr("u"),
            rtol: fmu.vr("relativeTolerance"),
            n_sections: fmu.vr("nSections"),
        }
    }
}

/// One 60 s run on a fresh instance, from fmi2SetupExperiment to the last fmi2DoStep (the
/// timed part; fmi2Instantiate and fmi2FreeInstance are not in it). Returns (seconds, final
/// state).
fn capi_run(fmu: &Fmu, refs: &Refs, case: &Case, host: HostLoop) -> (f64, State) {
    let mut inst = fmu.instantiate();
    let mut out = [0.0; 9];
    let inputs = [case.omega.0, case.omega.1];
    let n = case.steps();
    let h = case.h;
    let start = Instant::now();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.set_real(&[refs.u, refs.rtol], &[case.vn, RTOL])
        .unwrap();
    inst.set_integer(&[refs.n_sections], &[case.n_sections as i32])
        .unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.set_real(&refs.inputs, &inputs).unwrap();
    inst.exit_initialization_mode().unwrap();
    match host {
        HostLoop::DoStep => {
            for i in 0..n {
                inst.do_step(i as f64 * h, h, true).unwrap();
            }
        }
        HostLoop::DoStepGet => {
            for i in 0..n {
                inst.do_step(i as f64 * h, h, true).unwrap();
                inst.get_real(&refs.channels, &mut out).unwrap();
                black_box(&out);
            }
        }
        HostLoop::SetDoStepGet => {
            for i in 0..n {
                inst.set_real(&refs.inputs, &inputs).unwrap();
                inst.do_step(i as f64 * h, h, true).unwrap();
                inst.get_real(&refs.channels, &mut out).unwrap();
                black_box(&out);
            }
        }
        HostLoop::DoStepGetStates => {
            let mut y = [0.0; 6];
            for i in 0..n {
                inst.do_step(i as f64 * h, h, true).unwrap();
                inst.get_real(&refs.states, &mut y).unwrap();
                black_box(&y);
            }
        }
    }
    let secs = start.elapsed().as_secs_f64();
    let mut y = [0.0; 6];
    inst.get_real(&refs.states, &mut y).unwrap();
    inst.terminate().unwrap();
    (secs, State::from(y))
}

/// Median C-API time and median direct-integrator time, measured alternately (so that a
/// change in the machine's load hits both alike), with the final states of each.
fn capi_and_direct(
    fmu: &Fmu,
    refs: &Refs,
    case: &Case,
    host: HostLoop,
    reps: usize,
) -> (f64, f64, State, State, Stats) {
    let (mut tc, mut td) = (Vec::new(), Vec::new());
    let (mut yc, mut yd, mut stats) = (State::zeros(), State::zeros(), Stats::default());
    for _ in 0..reps {
        let (s, y) = capi_run(fmu, refs, case, host);
        tc.push(s);
        yc = y;
        let start = Instant::now();
        let (y, st) = run_direct(case);
        td.push(start.elapsed().as_secs_f64());
        yd = y;
        stats = st;
    }
    (median(&mut tc), median(&mut td), yc, yd, stats)
}

// ---------------------------------------------------------------------------------------------
// Results, printed and as JSON

struct RunResult {
    case: Case,
    host: HostLoop,
    capi_ms: f64,
    direct_ms: f64,
    fmu_final: State,
    stats: Stats,
    /// The direct run ended in the FMU's final state bit for bit.
    verified: bool,
}

impl RunResult {
    fn json(&self) -> String {
        let c = &self.case;
        let s = &self.stats;
        format!(
            "{{\"case\": \"{}\", \"n_sections\": {}, \"h\": {:?}, \"t_end\": {:?}, \"loop\": \"{}\", \
             \"dosteps\": {}, \"capi_ms\": {:?}, \"direct_ms\": {:?}, \"steps\": {}, \"rejected\": {}, \
             \"rhs\": {}, \"jac\": {}, \"lu\": {}, \"stats_verified\": {}, \"final\": {}}}",
            c.name,
            c.n_sections,
            c.h,
            c.t_end,
            self.host.name(),
            c.steps(),
            self.capi_ms,
            self.direct_ms,
            s.n_accepted,
            s.n_rejected,
            s.n_rhs,
            s.n_jac,
            s.n_lu,
            self.verified,
            json_vec(self.fmu_final.as_slice())
        )
    }

    fn print(&self) {
        let c = &self.case;
        let s = &self.stats;
        println!(
            "  {:34} {:17} {:9.3} ms  direct {:8.3} ms  x{:4.2}  {:6} steps {:3} rej {:7} rhs {:4} jac {:4} lu  {}",
            c.label(),
            self.host.name(),
            self.capi_ms,
            self.direct_ms,
            self.capi_ms / self.direct_ms,
            s.n_accepted,
            s.n_rejected,
            s.n_rhs,
            s.n_jac,
            s.n_lu,
            if self.verified { "(counts = FMU's)" } else { "(final state DIFFERS: counts unverified)" }
        );
    }
}

fn json_vec(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

fn measure(fmu: &Fmu, refs: &Refs, case: Case, host: HostLoop, reps: usize) -> RunResult {
    let (capi, direct, yc, yd, stats) = capi_and_direct(fmu, refs, &case, host, reps);
    let r = RunResult {
        case,
        host,
        capi_ms: capi * 1e3,
        direct_ms: direct * 1e3,
        fmu_final: yc,
        stats,
        verified: yc == yd,
    };
    r.print();
    r
}

// ---------------------------------------------------------------------------------------------

fn main() {
    let Some(a) = args() else { return };
    if a.smoke && !a.fmu.exists() {
        println!("SKIPPED: {} not built (scripts/build-fmu)", a.fmu.display());
        return;
    }
    if !a.fmu.exists() {
        eprintln!(
            "fmu_capi: {} not found: run scripts/build-fmu first",
            a.fmu.display()
        );
        std::process::exit(2);
    }
    if a.smoke {
        // `cargo test --all-targets` runs this target unoptimised: check the harness works on
        // a short run, no timing. The counts are only verified if the FMU is up to date.
        let fmu = Fmu::load(&a.fmu);
        let refs = Refs::new(&fmu);
        let mut case = Case::fig11(0.01);
        case.t_end = 2.0;
        let r = measure(&fmu, &refs, case, HostLoop::SetDoStepGet, 1);
        assert!(r.fmu_final.iter().all(|x| x.is_finite()) && r.fmu_final[idx::R] > 0.0);
        point::point_child(&a.fmu, point::Api::Fmi2);
        if point::fmi3_fmu(&a.fmu).exists() {
            point::point_child(&a.fmu, point::Api::Fmi3);
        }
        println!("smoke run done (timings need `cargo bench --bench fmu_capi` / scripts/bench)");
        return;
    }
    if let Some(only) = a.callgrind_only {
        match only {
            Only::All => callgrind_section(&a.fmu),
            Only::Points => point_section(&a.fmu, None),
        };
        return;
    }
    let reps = if a.quick { 5 } else { 15 };
    let reps_long = if a.quick { 3 } else { 7 };
    let n_rhs = if a.quick { 100_000 } else { 300_000 };
    let mut json = String::new();
    let _ = write!(json, "{{\"quick\": {}, ", a.quick);

    // -- rhs evaluations --------------------------------------------------------------------
    println!("right-hand side (ns per evaluation, medians)");
    let fig11_states = trajectory(&Case::fig11(0.01));
    let mut rows = Vec::new();
    let sections: &[u32] = if a.quick {
        &[0, 1, 10, 100, 1000]
    } else {
        &[0, 1, 2, 5, 10, 20, 50, 100, 200, 500, 1000]
    };
    for &n in sections {
        let mut case = Case::fig11(0.01);
        case.n_sections = n;
        let evals = (n_rhs / (1 + n as usize / 10)).max(5000);
        let traj = rhs_ns(&case.vehicle(), &fig11_states, evals, reps);
        let fixed = rhs_ns_fixed(n, evals, reps);
        println!(
            "  N = {n:4}{}: {traj:9.1} ns over the Fig. 11 states, {fixed:9.1} ns at one state (benches/model.rs)",
            if n == 0 { " (continuous)" } else { "" }
        );
        rows.push(format!(
            "{{\"n_sections\": {n}, \"ns_trajectory\": {traj:?}, \"ns_fixed\": {fixed:?}}}"
        ));
    }
    let _ = write!(json, "\"rhs\": [{}], ", rows.join(", "));

    // -- the 60 s runs ------------------------------------------------------------------------
    let fmu = Fmu::load(&a.fmu);
    let refs = Refs::new(&fmu);
    println!(
        "\n60 simulated seconds through the C API ({}), relativeTolerance 1e-6, medians of {reps} (1 ms: {reps_long})",
        a.fmu.display()
    );
    println!("  (direct = the crate's integrator driven alone with the FMU's calls, measured alternately; x = C API / direct)");
    let mut runs = Vec::new();
    for case in [
        Case::fig11(0.01),
        Case::straight(0.01),
        Case::fig11(0.001),
        Case::straight(0.001),
    ] {
        let r = if case.h < 0.005 { reps_long } else { reps };
        for host in [
            HostLoop::DoStep,
            HostLoop::DoStepGet,
            HostLoop::SetDoStepGet,
        ] {
            runs.push(measure(&fmu, &refs, case, host, r));
        }
    }

    let costs = per_call_costs(&fmu, &refs);
    let names = ["get9_first", "get9_again", "set2", "clock"];
    println!("\nper call, each timed on its own (median, quartiles) [us]");
    let mut items = Vec::new();
    for (name, (m, lo, hi)) in names.iter().zip(costs) {
        println!("  {name:11} {m:.3} ({lo:.3}-{hi:.3})");
        items.push(format!("\"{name}\": [{m:?}, {lo:?}, {hi:?}]"));
    }
    let _ = write!(json, "\"per_call_us\": {{{}}}, ", items.join(", "));

    println!("\nthe integrator alone over 60 s with no communication points (one advance call)");
    let mut free = Vec::new();
    for case in [Case::fig11(0.01), Case::straight(0.01)] {
        let (secs, y, s) = free_run(&case, reps);
        println!(
            "  {:10} {:9.3} ms  {:6} steps {:3} rej {:7} rhs {:4} jac {:4} lu",
            case.name,
            secs * 1e3,
            s.n_accepted,
            s.n_rejected,
            s.n_rhs,
            s.n_jac,
            s.n_lu
        );
        free.push(format!(
            "{{\"case\": \"{}\", \"t_end\": {:?}, \"ms\": {:?}, \"steps\": {}, \"rejected\": {}, \"rhs\": {}, \"jac\": {}, \"lu\": {}, \"final\": {}}}",
            case.name,
            case.t_end,
            secs * 1e3,
            s.n_accepted,
            s.n_rejected,
            s.n_rhs,
            s.n_jac,
            s.n_lu,
            json_vec(y.as_slice())
        ));
    }
    let _ = write!(json, "\"free\": [{}], ", free.join(", "));

    // -- scaling ----------------------------------------------------------------------------------
    println!(
        "\nscaling: Fig. 11, 60 s at 10 ms through the C API (fmi2DoStep loop) against nSections"
    );
    for &n in sections.iter().filter(|&&n| n > 0) {
        let mut case = Case::fig11(0.01);
        case.n_sections = n;
        let r = if n >= 200 { reps_long } else { reps };
        runs.push(measure(&fmu, &refs, case, HostLoop::DoStep, r));
    }
    println!("\nscaling: against simulated time (10 ms steps, fmi2DoStep loop)");
    let times: &[f64] = if a.quick {
        &[6.0, 600.0]
    } else {
        &[1.0, 6.0, 600.0]
    };
    for &t in times {
        for mut case in [Case::fig11(0.01), Case::straight(0.01)] {
            case.t_end = t;
            let r = if t > 100.0 { reps_long } else { reps };
            runs.push(measure(&fmu, &refs, case, HostLoop::DoStep, r));
        }
    }
    let items: Vec<String> = runs.iter().map(RunResult::json).collect();
    let _ = write!(json, "\"runs\": [\n  {}\n], ", items.join(",\n  "));

    // -- callgrind --------------------------------------------------------------------------------
    let cg = if !a.callgrind {
        println!("\ncallgrind: skipped (--no-callgrind)");
        "\"callgrind\": []".to_string()
    } else if Command::new("valgrind").arg("--version").output().is_err() {
        println!("\ncallgrind: valgrind not found, skipped");
        "\"callgrind\": []".to_string()
    } else {
        callgrind_section(&a.fmu)
    };
    let _ = write!(json, "{cg}}}");

    if let Some(path) = a.json {
        if let Some(dir) = path.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        std::fs::write(&path, json + "\n").expect("write the JSON");
        println!("\nwrote {}", path.display());
    }
}

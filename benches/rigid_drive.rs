//! `cargo bench --bench rigid_drive`: what the rigid default of the TrackedVehicle FMU (its
//! compliant final drive's four states held constant) costs beside the six-state vehicle it
//! integrates exactly as: Fig. 11, 60 s in 10 ms points, rtol 1e-6, ROS34PW2 and the BDF; medians of
//! interleaved runs, so the ratios are read within one run of a shared machine.
//!
//! - six-state vehicle: a six-state [`Solver`] of [`Vehicle`] in a bare loop (the state
//!   copied in and out, the lift-off conditions after each point): the baseline;
//! - the FMU: `fmi2DoStep`'s work below the C API (the shell and its
//!   [`HeadSolver`](tracked_vehicle::integrator::HeadSolver)), instantiation included. The
//!   shell's own work per call, which a six-state FMU pays as well, is in this row alone, so
//!   its ratio bounds the rigid default's cost from above (main's six-state FMU measured
//!   beside this one through the C API is the exact comparison).
use nalgebra::SVector;
use std::hint::black_box;
use std::time::Instant;
use tracked_vehicle::fmi::model::{Context, FmuModel};
use tracked_vehicle::fmus::shell::STEP_CAP;
use tracked_vehicle::fmus::tracked_vehicle::lift_off::{can_lift_off, lift_flags};
use tracked_vehicle::fmus::tracked_vehicle::max_steps;
use tracked_vehicle::fmus::TrackedVehicle;
use tracked_vehicle::integrator::{Auto, OdeSystem, Options, Solver};
use tracked_vehicle::physics::final_drive::N_SPEED_STATES;
use tracked_vehicle::physics::vehicle::ATOL_SCALE;
use tracked_vehicle::physics::{idx, sprocket_speeds, Inputs, Params, Vehicle};

const POINTS: usize = 6000;
const H: f64 = 0.01;
const RTOL: f64 = 1e-6;
const U0: f64 = 5.6;
const RUNS: usize = 101;

/// 60 s of `sys` by a bare solver from `u = U0`, `after` run on each point's state; the
/// seconds taken and the final state.
fn bare<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    atol: [f64; N],
    after: impl Fn(&SVector<f64, N>) -> u32,
) -> (f64, SVector<f64, N>) {
    let options = Options::new(RTOL, SVector::from(atol) * RTOL)
        .with_max_step(STEP_CAP)
        .with_max_steps(max_steps(0));
    let start = Instant::now();
    let mut solver = Solver::with_method(options, Auto::default());
    let mut state = SVector::<f64, N>::zeros();
    state[idx::U] = U0;
    for i in 0..POINTS {
        let t0 = i as f64 * H;
        let mut y = state;
        solver.advance_dense(sys, t0, &mut y, t0 + H).unwrap();
        state = y;
        black_box(after(&state));
    }
    black_box(&state);
    (start.elapsed().as_secs_f64(), state)
}

/// The vehicle's lift-off conditions at `y`, as the shell takes them after a step.
fn conditions<const N: usize>(v: &Vehicle, y: &SVector<f64, N>) -> u32 {
    if !can_lift_off(&v.params) {
        return 0;
    }
    let (l, r) = lift_flags(&v.forces(y[idx::U], y[idx::V], y[idx::R]));
    l as u32 | (r as u32) << 1
}

/// 60 s of the TrackedVehicle FMU at the sprocket speeds `inputs`, through its do_step.
fn fmu(inputs: Inputs) -> (f64, SVector<f64, N_SPEED_STATES>) {
    let start = Instant::now();
    let mut m = TrackedVehicle::instantiate(&Context::default());
    m.system.vehicle.inputs = inputs;
    m.state[idx::U] = U0;
    m.exit_initialization().unwrap();
    for i in 0..POINTS {
        m.do_step(i as f64 * H, H).unwrap();
    }
    black_box(&m.state);
    (start.elapsed().as_secs_f64(), m.state)
}

fn median(mut t: Vec<f64>) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn main() {
    if std::env::args().any(|a| a == "--help" || a == "-h") {
        println!("cargo bench --bench rigid_drive: the rigid TrackedVehicle FMU's cost beside the six-state vehicle's (medians, ratios)");
        return;
    }
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let p = Params::default();
    let (l, r) = sprocket_speeds(1.69, U0, p.sprocket_radius);
    let inputs = Inputs {
        omega_left: l,
        omega_right: r,
    };
    let vehicle = Vehicle::new(p, inputs);
    let (mut six, mut shell) = (Vec::new(), Vec::new());
    let (mut y6, mut yf) = Default::default();
    for _ in 0..RUNS {
        let (s, y) = bare(&vehicle, ATOL_SCALE, |y| conditions(&vehicle, y));
        six.push(s);
        y6 = y;
        let (s, y) = fmu(inputs);
        shell.push(s);
        yf = y;
    }
    let head_equal = |y: &SVector<f64, N_SPEED_STATES>| {
        y6.iter()
            .zip(y.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits())
    };
    let (s6, sf) = (median(six), median(shell));
    println!("Fig. 11, 60 s, 10 ms points, dense, rtol 1e-6 (medians of {RUNS}, interleaved)");
    println!(
        "  six-state vehicle, bare loop        : {:8.3} ms",
        s6 * 1e3
    );
    println!(
        "  TrackedVehicle FMU (rigid), do_step : {:8.3} ms",
        sf * 1e3
    );
    println!("  ratio FMU / six                     : {:8.3}", sf / s6);
    println!(
        "  final states bit-equal to the six   : {}",
        head_equal(&yf)
    );
}

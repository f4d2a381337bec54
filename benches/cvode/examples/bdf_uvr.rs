//! `cargo run --release -p tvfmu-cvode-peer --example bdf_uvr`
//!
//! An experiment: would a variable-order BDF on `(u, v, r)` alone, with the pose by
//! quadrature of its dense output (as the FMU's Rosenbrock method does), need fewer rhs
//! evaluations than CVODE on all six states at equal accuracy? CVODE itself is that BDF here:
//! once on the six states (the benchmark's peer), once on `(u, v, r)` with `psi, X, Y`
//! integrated from its interpolating polynomial over each step (`r` exactly, `X, Y` by
//! Gauss-Legendre on short panels). The Fig. 11 run (flat ground: nothing depends on the pose),
//! 60 s, the benchmark's error measure against CVODE at rtol 1e-13. Counts are deterministic.
use std::os::raw::{c_int, c_void};

use sundials_sys::*;
use tracked_vehicle::fmus::tracked_vehicle::rigid_solver;
use tracked_vehicle::integrator::OdeSystem;
use tracked_vehicle::physics::vehicle::ATOL_SCALE;
use tracked_vehicle::physics::{idx, sprocket_speeds, Inputs, Params, State, Vehicle, N_STATES};
use tvfmu_cvode_peer::cvode::{self, check, Cvode};
use tvfmu_cvode_peer::{cost_at, error};

const T_END: f64 = 60.0;
/// Where Fig. 11's turn has settled (steps are counted before and after).
const T_SPLIT: f64 = 20.0;

/// `(u, v, r)` as offsets into the state.
const VEL: [usize; 3] = [idx::U, idx::V, idx::R];

struct Run {
    y: State,
    steps: i64,
    rhs: i64,
    steps_before: i64,
    rhs_before: i64,
}

unsafe extern "C" fn rhs3(t: f64, y: N_Vector, ydot: N_Vector, user: *mut c_void) -> c_int {
    let veh = &*(user as *const Vehicle);
    let ys = std::slice::from_raw_parts(N_VGetArrayPointer(y), 3);
    let mut full = State::zeros();
    for (k, &i) in VEL.iter().enumerate() {
        full[i] = ys[k];
    }
    let mut d = State::zeros();
    veh.rhs(t, &full, &mut d);
    let out = std::slice::from_raw_parts_mut(N_VGetArrayPointer(ydot), 3);
    for (k, &i) in VEL.iter().enumerate() {
        out[k] = d[i];
    }
    0
}

/// 8-point Gauss-Legendre on [0, 1]: nodes and weights.
fn gauss8() -> ([f64; 8], [f64; 8]) {
    let x = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    let w = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let (mut n, mut ww) = ([0.0; 8], [0.0; 8]);
    for k in 0..4 {
        n[2 * k] = 0.5 * (1.0 - x[k]);
        n[2 * k + 1] = 0.5 * (1.0 + x[k]);
        ww[2 * k] = 0.5 * w[k];
        ww[2 * k + 1] = 0.5 * w[k];
    }
    (n, ww)
}

/// CVODE (BDF, dense LU, DQ Jacobian) from `y0` over [0, 60 s] at `rtol`, on all six states
/// (`pose_by_quadrature` false) or on `(u, v, r)` with the pose by quadrature.
fn run(veh: &Vehicle, y0: &State, rtol: f64, pose_by_quadrature: bool) -> Run {
    let rows: Vec<usize> = if pose_by_quadrature {
        VEL.to_vec()
    } else {
        (0..N_STATES).collect()
    };
    let (gx, gw) = gauss8();
    let y0s: Vec<f64> = rows.iter().map(|&i| y0[i]).collect();
    let atol: Vec<f64> = rows.iter().map(|&i| rtol * ATOL_SCALE[i]).collect();
    let f = if pose_by_quadrature { rhs3 } else { cvode::rhs };
    // SAFETY: `veh` outlives the instance, and both callbacks read a `Vehicle`.
    let cv = unsafe {
        Cvode::new(
            Some(f),
            veh as *const Vehicle as *mut c_void,
            &y0s,
            rtol,
            &atol,
        )
    };
    let counts = || {
        let c = cv.counters();
        (c.steps, c.rhs)
    };
    let dk = cv.out_values();
    let (mut px, mut py, mut ppsi) = (y0[idx::X], y0[idx::Y], y0[idx::PSI]);
    let (mut t, mut before) = (0.0, None);
    // SAFETY: the calls take this instance's memory and vectors.
    unsafe {
        check("CVodeSetStopTime", CVodeSetStopTime(cv.mem, T_END));
        while t < T_END {
            check("CVode", CVode(cv.mem, T_END, cv.y, &mut t, CV_ONE_STEP));
            if before.is_none() && t >= T_SPLIT {
                before = Some(counts());
            }
            if !pose_by_quadrature {
                continue;
            }
            // The step's interpolating polynomial: derivatives at t of order 0..=q.
            let (mut hu, mut q) = (0.0, 0);
            CVodeGetLastStep(cv.mem, &mut hu);
            CVodeGetLastOrder(cv.mem, &mut q);
            let q = q as usize;
            let mut d = vec![[0.0; 3]; q + 1];
            for (k, dk_row) in d.iter_mut().enumerate() {
                check("CVodeGetDky", CVodeGetDky(cv.mem, t, k as c_int, cv.out));
                dk_row.copy_from_slice(dk);
            }
            let tp = t - hu;
            // Value of component c at s, and the antiderivative of r from t.
            let poly = |c: usize, s: f64| {
                let (mut acc, mut pw, mut fact) = (0.0, 1.0, 1.0);
                for (k, row) in d.iter().enumerate() {
                    if k > 0 {
                        fact *= k as f64;
                    }
                    acc += row[c] * pw / fact;
                    pw *= s - t;
                }
                acc
            };
            // The antiderivative of r from t: sum_k d_k (s - t)^(k+1) / (k+1)!.
            let r_int = |s: f64| {
                let (mut acc, mut pw, mut fact) = (0.0, s - t, 1.0);
                for (k, row) in d.iter().enumerate() {
                    fact *= (k + 1) as f64;
                    acc += row[2] * pw / fact;
                    pw *= s - t;
                }
                acc
            };
            let psi = |s: f64| ppsi + r_int(s) - r_int(tp);
            let turn = (psi(t) - ppsi).abs();
            let panels = (turn / 0.1).ceil().max(4.0) as usize;
            let ph = hu / panels as f64;
            for p in 0..panels {
                for (xg, wg) in gx.iter().zip(&gw) {
                    let s = tp + (p as f64 + xg) * ph;
                    let (sn, cs) = psi(s).sin_cos();
                    let (u, v) = (poly(0, s), poly(1, s));
                    px += wg * ph * (u * cs - v * sn);
                    py += wg * ph * (u * sn + v * cs);
                }
            }
            ppsi = psi(t);
        }
    }
    let (steps, rhs) = counts();
    let (steps_before, rhs_before) = before.unwrap_or((steps, rhs));
    let mut out = *y0;
    for (&i, &v) in rows.iter().zip(cv.y_values()) {
        out[i] = v;
    }
    if pose_by_quadrature {
        (out[idx::X], out[idx::Y], out[idx::PSI]) = (px, py, ppsi);
    }
    Run {
        y: out,
        steps,
        rhs,
        steps_before,
        rhs_before,
    }
}

/// The FMU's integrator (ROS34PW2 and the BDF, the pose by quadrature) as the FMU calls it at
/// 10 ms: final state, accepted steps, rhs evaluations, Jacobians.
fn fmu_run(veh: &Vehicle, y0: &State, rtol: f64) -> (State, u64, u64, u64) {
    let h = 0.01;
    let mut solver = rigid_solver(rtol, 0);
    let mut y = *y0;
    for i in 0..(T_END / h).round() as usize {
        let t = i as f64 * h;
        solver
            .advance_dense(veh, t, &mut y, t + h)
            .expect("advance_dense");
    }
    let s = solver.stats();
    (y, s.n_accepted, s.n_rhs, s.n_jac)
}

fn main() {
    let p = Params::default();
    let (wl, wr) = sprocket_speeds(1.69, 5.6, p.sprocket_radius);
    let veh = Vehicle::new(
        p,
        Inputs {
            omega_left: wl,
            omega_right: wr,
        },
    );
    let mut y0 = State::zeros();
    y0[idx::U] = 5.6;
    // Flat ground: the velocities' derivatives do not depend on the pose.
    let mut y1 = y0;
    (y1[idx::X], y1[idx::Y], y1[idx::PSI]) = (3.0, -2.0, 1.1);
    let (mut d0, mut d1) = (State::zeros(), State::zeros());
    veh.rhs(0.0, &y0, &mut d0);
    veh.rhs(0.0, &y1, &mut d1);
    assert!(VEL.iter().all(|&i| d0[i] == d1[i]), "the pose feeds back");

    let reference = run(&veh, &y0, 1e-13, false).y;
    println!(
        "Fig. 11, 60 s: CVODE on 6 states against CVODE on (u, v, r) with the pose by quadrature"
    );
    println!("counts: steps/rhs (before {T_SPLIT} s / total); error as in the benchmark, against CVODE rtol 1e-13");
    println!("(6: CVODE on the six states; 3: CVODE on (u, v, r) + quadrature; FMU: its integrator at 10 ms, ROS34PW2 then the BDF + quadrature,");
    println!(" steps counting the BDF's pieces, rhs+Jacobians)");
    println!(
        "{:>7}  {:>8} {:>10} {:>10}  {:>8} {:>10} {:>10}  {:>8} {:>6} {:>9}",
        "rtol",
        "6: error",
        "6: steps",
        "6: rhs",
        "3: error",
        "3: steps",
        "3: rhs",
        "FMU: err",
        "steps",
        "rhs+jac"
    );
    let (mut c6, mut c3, mut cf) = (Vec::new(), Vec::new(), Vec::new());
    for rtol in [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11] {
        let a = run(&veh, &y0, rtol, false);
        let b = run(&veh, &y0, rtol, true);
        let (ea, eb) = (error(&a.y, &reference), error(&b.y, &reference));
        let fmu = (1e-10..=1e-4)
            .contains(&rtol)
            .then(|| fmu_run(&veh, &y0, rtol));
        let f = match fmu {
            Some((y, steps, rhs, jac)) => {
                let e = error(&y, &reference);
                cf.push((e, (rhs + jac) as f64));
                format!("{e:>8.1e} {steps:>6} {:>9}", format!("{rhs}+{jac}"))
            }
            None => String::new(),
        };
        println!(
            "{rtol:>7.0e}  {ea:>8.1e} {:>10} {:>10}  {eb:>8.1e} {:>10} {:>10}  {f}",
            format!("{}/{}", a.steps_before, a.steps),
            format!("{}/{}", a.rhs_before, a.rhs),
            format!("{}/{}", b.steps_before, b.steps),
            format!("{}/{}", b.rhs_before, b.rhs),
        );
        c6.push((ea, a.rhs as f64));
        c3.push((eb, b.rhs as f64));
    }
    println!("rhs evaluations at equal error (log-log interpolated on each curve; - outside it):");
    println!(
        "{:>7}  {:>6} {:>6} {:>6}  {:>6} {:>6}",
        "error", "6", "3", "FMU", "6/3", "FMU/3"
    );
    let show = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.0}"));
    for e in [1e-4, 1e-5, 1e-6, 1e-7, 1e-8] {
        let (n6, n3, nf) = (cost_at(&c6, e), cost_at(&c3, e), cost_at(&cf, e));
        let ratio = |a: Option<f64>| match (a, n3) {
            (Some(a), Some(b)) => format!("{:.2}", a / b),
            _ => "-".into(),
        };
        println!(
            "{e:>7.0e}  {:>6} {:>6} {:>6}  {:>6} {:>6}",
            show(n6),
            show(n3),
            show(nf),
            ratio(n6),
            ratio(nf)
        );
    }
}

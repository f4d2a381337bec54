//! The peer: SUNDIALS CVODE (BDF, dense direct solver, difference-quotient Jacobian) on the
//! crate's own right-hand side, called through CVODE's C callback, so only the integrator
//! differs from the FMU.
use std::os::raw::{c_int, c_void};
use std::ptr;

use sundials_sys::*;
use tracked_vehicle::integrator::OdeSystem;
use tracked_vehicle::physics::vehicle::ATOL_SCALE;
use tracked_vehicle::physics::{State, Vehicle, N_STATES};

/// How the host walks the output points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Driver {
    /// `CVode(..., CV_ONE_STEP)` with a stop time at the end, `CVodeGetDky` at each point.
    OneStep,
    /// `CVode(tout, ..., CV_NORMAL)` at each point (CVODE interpolates internally).
    Normal,
}

impl Driver {
    pub fn name(self) -> &'static str {
        match self {
            Driver::OneStep => "CV_ONE_STEP+GetDky",
            Driver::Normal => "CV_NORMAL",
        }
    }
}

/// CVODE's own counters for one run.
#[derive(Clone, Copy, Debug, Default)]
pub struct Counters {
    pub steps: i64,
    /// rhs evaluations, those spent in difference-quotient Jacobians included.
    pub rhs: i64,
    pub jac: i64,
    /// Linear-solver setups (each a dense LU).
    pub lu: i64,
    pub err_fails: i64,
    pub newton_iters: i64,
}

unsafe extern "C" fn rhs(t: f64, y: N_Vector, ydot: N_Vector, user: *mut c_void) -> c_int {
    let veh = &*(user as *const Vehicle);
    let ys = std::slice::from_raw_parts(N_VGetArrayPointer(y), N_STATES);
    let mut d = State::zeros();
    veh.rhs(t, &State::from_column_slice(ys), &mut d);
    std::slice::from_raw_parts_mut(N_VGetArrayPointer(ydot), N_STATES)
        .copy_from_slice(d.as_slice());
    0
}

fn check(what: &str, flag: c_int) {
    assert!(flag >= 0, "{what} returned {flag}");
}

/// One run over `[0, n h]` from `y0`, writing the state at every output point into `sink`
/// (what a host reads). Returns the final state and the counters. Everything CVODE allocates
/// (context, memory, vectors, matrix, solver) is created and freed inside: that is part of the
/// peer's cost, as instance setup is part of the FMU's timed run.
pub fn run(
    veh: &Vehicle,
    y0: &State,
    rtol: f64,
    h: f64,
    n: usize,
    driver: Driver,
    sink: &mut [f64; N_STATES],
) -> (State, Counters) {
    unsafe {
        let mut ctx: SUNContext = ptr::null_mut();
        check(
            "SUNContext_Create",
            SUNContext_Create(SUN_COMM_NULL, &mut ctx),
        );
        let y = N_VNew_Serial(N_STATES as i64, ctx);
        let atol = N_VNew_Serial(N_STATES as i64, ctx);
        let out = N_VNew_Serial(N_STATES as i64, ctx);
        let yp = std::slice::from_raw_parts_mut(N_VGetArrayPointer(y), N_STATES);
        yp.copy_from_slice(y0.as_slice());
        let ap = std::slice::from_raw_parts_mut(N_VGetArrayPointer(atol), N_STATES);
        for (a, s) in ap.iter_mut().zip(ATOL_SCALE) {
            *a = rtol * s;
        }
        let mut mem = CVodeCreate(CV_BDF, ctx);
        assert!(!mem.is_null(), "CVodeCreate");
        check("CVodeInit", CVodeInit(mem, Some(rhs), 0.0, y));
        check(
            "CVodeSetUserData",
            CVodeSetUserData(mem, veh as *const Vehicle as *mut c_void),
        );
        check("CVodeSVtolerances", CVodeSVtolerances(mem, rtol, atol));
        let a = SUNDenseMatrix(N_STATES as i64, N_STATES as i64, ctx);
        let ls = SUNLinSol_Dense(y, a, ctx);
        check("CVodeSetLinearSolver", CVodeSetLinearSolver(mem, ls, a));
        check("CVodeSetMaxNumSteps", CVodeSetMaxNumSteps(mem, 1_000_000));
        let t_end = n as f64 * h;
        let op = std::slice::from_raw_parts(N_VGetArrayPointer(out), N_STATES);
        let mut t = 0.0;
        match driver {
            Driver::OneStep => {
                check("CVodeSetStopTime", CVodeSetStopTime(mem, t_end));
                let mut k = 1;
                while k <= n {
                    // The same output times as the FMU's communication points.
                    let tout = if k == n { t_end } else { k as f64 * h };
                    if tout <= t {
                        check("CVodeGetDky", CVodeGetDky(mem, tout, 0, out));
                        sink.copy_from_slice(op);
                        k += 1;
                    } else {
                        check("CVode", CVode(mem, t_end, y, &mut t, CV_ONE_STEP));
                    }
                }
            }
            Driver::Normal => {
                for k in 1..=n {
                    let tout = if k == n { t_end } else { k as f64 * h };
                    check("CVode", CVode(mem, tout, y, &mut t, CV_NORMAL));
                    sink.copy_from_slice(yp);
                }
            }
        }
        let mut c = Counters::default();
        let (mut nfe, mut nfe_ls) = (0, 0);
        CVodeGetNumSteps(mem, &mut c.steps);
        CVodeGetNumRhsEvals(mem, &mut nfe);
        CVodeGetNumLinRhsEvals(mem, &mut nfe_ls);
        CVodeGetNumJacEvals(mem, &mut c.jac);
        CVodeGetNumLinSolvSetups(mem, &mut c.lu);
        CVodeGetNumErrTestFails(mem, &mut c.err_fails);
        CVodeGetNumNonlinSolvIters(mem, &mut c.newton_iters);
        c.rhs = nfe + nfe_ls;
        let y_final = State::from_column_slice(sink);
        CVodeFree(&mut mem);
        SUNLinSolFree(ls);
        SUNMatDestroy(a);
        N_VDestroy(y);
        N_VDestroy(atol);
        N_VDestroy(out);
        SUNContext_Free(&mut ctx);
        (y_final, c)
    }
}

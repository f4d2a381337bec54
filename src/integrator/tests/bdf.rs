//! The BDF, and the six-state vehicle's method (`Auto`: ROS34PW2 where a step lands after new inputs, the BDF
//! where the solution goes on): accuracy that follows the tolerance at points inside its steps,
//! its cost on smooth and stiff problems, restarts, the saved state, and landings after new
//! inputs that are ROS34PW2's to the bit.
use nalgebra::{SVector, Vector1, Vector2};

use super::problems::*;
use crate::integrator::{Auto, Bdf, Method, OdeSystem, Options, Solver};

fn with<const N: usize, M: Method<N>>(rtol: f64, atol: f64, method: M) -> Solver<N, M> {
    let options = Options::new(rtol, SVector::from_element(atol)).with_max_step(1.0);
    Solver::with_method(options, method)
}

/// Dense calls every `dt` from `t0` for `n` points.
fn dense<const N: usize, M: Method<N>, S: OdeSystem<N>>(
    solver: &mut Solver<N, M>,
    sys: &S,
    y: &mut SVector<f64, N>,
    (t0, dt, n): (f64, f64, usize),
    mut each: impl FnMut(f64, &SVector<f64, N>),
) {
    for k in 0..n {
        let (a, b) = (t0 + k as f64 * dt, t0 + (k + 1) as f64 * dt);
        solver.advance_dense(sys, a, y, b).unwrap();
        each(b, y);
    }
}

/// 500 points (every 10 ms) on the nonlinear problem with an exact solution: the largest error
/// at the points, which lie inside the BDF's steps, is below 10 rtol at rtol 1e-4, 1e-6 and
/// 1e-8, and falls by 10 to 1000 per factor 100 in rtol.
#[test]
fn error_at_points_inside_steps_follows_the_tolerance() {
    let mut errs = vec![];
    for rtol in [1e-4, 1e-6, 1e-8] {
        let mut s = with::<2, _>(rtol, rtol, Bdf::default());
        let mut y = Vector2::new(1.0, 1.0);
        let mut err: f64 = 0.0;
        dense(&mut s, &Quadratic, &mut y, (0.0, 0.01, 500), |t, y| {
            err = err.max((y - quadratic_exact(t)).amax())
        });
        println!("rtol {rtol:e}: error {err:e}, {:?}", s.stats());
        assert!(err < 10.0 * rtol, "rtol {rtol:e}: error {err:e}");
        errs.push(err);
    }
    for w in errs.windows(2) {
        assert!((10.0..=1000.0).contains(&(w[0] / w[1])), "errors {errs:?}");
    }
}

/// The point of a multistep method: at a tight tolerance on a smooth problem (the damped
/// rotation with a forced third state, 20 s) the BDF spends under a third of ROS34PW2's rhs
/// evaluations for an error of the same size (within 10x either way).
#[test]
fn a_smooth_problem_costs_a_fraction_of_the_rosenbrock_steps() {
    fn run<M: Method<3>>(s: &mut Solver<3, M>) -> (f64, u64) {
        let mut y = nalgebra::Vector3::new(1.0, 0.0, 1.0);
        let mut err: f64 = 0.0;
        dense(s, &Linear3, &mut y, (0.0, 0.01, 2000), |t, y| {
            err = err.max((y - linear3_exact(t)).amax())
        });
        (err, s.stats().n_rhs)
    }
    let (e_bdf, rhs_bdf) = run(&mut with(1e-9, 1e-9, Bdf::default()));
    let (e_ros, rhs_ros) = run(&mut with(
        1e-9,
        1e-9,
        crate::integrator::Rosenbrock::default(),
    ));
    println!("BDF {e_bdf:e} in {rhs_bdf} rhs, ROS34PW2 {e_ros:e} in {rhs_ros}");
    assert!(e_bdf < 10.0 * e_ros && e_ros < 10.0 * e_bdf);
    assert!(3 * rhs_bdf < rhs_ros, "BDF {rhs_bdf}, ROS34PW2 {rhs_ros}");
}

/// A stiff problem (Prothero-Robinson, lambda = -1e4, 60 s in points of 0.1 s): the solution is
/// `sin t` to 10 rtol at every point, for a few thousand rhs evaluations (an explicit method
/// needs ~1e6).
#[test]
fn a_stiff_problem_is_cheap() {
    let mut s = with::<1, _>(1e-6, 1e-6, Bdf::default());
    let mut y = Vector1::new(0.0);
    let mut err: f64 = 0.0;
    dense(
        &mut s,
        &ProtheroRobinson,
        &mut y,
        (0.0, 0.1, 600),
        |t, y| err = err.max((y[0] - t.sin()).abs()),
    );
    let stats = s.stats().clone();
    println!("Prothero-Robinson: error {err:e}, {stats:?}");
    assert!(err < 1e-5, "error {err:e}");
    assert!(stats.n_rhs < 5000, "{stats:?}");
}

/// After `reset()` the BDF starts again from the caller's point as a new one does: the same
/// bits as a new solver from there, with the pose.
#[test]
fn a_reset_restarts_as_a_new_solver() {
    let mut a = with::<6, _>(1e-7, 1e-9, Auto::default());
    let mut y = SVector::<f64, 6>::from([0.0, 0.0, 0.0, VL_U, 0.0, 0.0]);
    dense(&mut a, &VehicleLike, &mut y, (0.0, 0.01, 137), |_, _| {});
    a.reset();
    let mut b = with::<6, _>(1e-7, 1e-9, Auto::default());
    let (mut ya, mut yb) = (y, y);
    dense(&mut a, &VehicleLike, &mut ya, (1.37, 0.01, 300), |_, _| {});
    dense(&mut b, &VehicleLike, &mut yb, (1.37, 0.01, 300), |_, _| {});
    assert_eq!(ya.map(f64::to_bits), yb.map(f64::to_bits));
    let exact = vehicle_like_exact(4.37);
    assert!((ya - exact).amax() < 1e-5, "{ya:?} against {exact:?}");
}

/// The saved state: a clone or a serde round trip in the middle of a BDF step (its pieces
/// still to come, the history, the order) continues bit for bit, and passes the restore check.
#[test]
fn a_round_trip_inside_a_step_continues_bit_for_bit() {
    let mut a = with::<6, _>(1e-8, 1e-10, Auto::default());
    let mut y = SVector::<f64, 6>::from([0.0, 0.0, 0.0, VL_U, 0.0, 0.0]);
    dense(&mut a, &VehicleLike, &mut y, (0.0, 0.01, 1234), |_, _| {});
    let bytes = postcard::to_stdvec(&a).unwrap();
    let mut c: Solver<6, Auto<6>> = postcard::from_bytes(&bytes).unwrap();
    assert!(c.check_restored(u64::MAX).is_ok());
    let mut b = a.clone();
    let (mut ya, mut yb, mut yc) = (y, y, y);
    dense(&mut a, &VehicleLike, &mut ya, (12.34, 0.01, 500), |_, _| {});
    dense(&mut b, &VehicleLike, &mut yb, (12.34, 0.01, 500), |_, _| {});
    dense(&mut c, &VehicleLike, &mut yc, (12.34, 0.01, 500), |_, _| {});
    assert_eq!(ya.map(f64::to_bits), yb.map(f64::to_bits));
    assert_eq!(ya.map(f64::to_bits), yc.map(f64::to_bits));
    assert_eq!(a.stats(), c.stats());
    assert_eq!(
        postcard::to_stdvec(&a).unwrap(),
        postcard::to_stdvec(&c).unwrap()
    );
}

/// `y' = -y + a` with an input `a`.
struct Forced(f64);
impl OdeSystem<1> for Forced {
    fn rhs(&self, _t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        dy[0] = -y[0] + self.0;
    }
}

/// New inputs at every point: every step lands on its point from a fresh start, which is
/// ROS34PW2's (and its two-stage first try), so `Auto` gives its bits and its counts; with the
/// inputs held afterwards the BDF takes over, in fewer rhs evaluations.
#[test]
fn landings_after_new_inputs_are_the_rosenbrock_steps() {
    let mut a = with::<1, _>(1e-6, 1e-8, Auto::default());
    let mut r = with::<1, _>(1e-6, 1e-8, crate::integrator::Rosenbrock::default());
    let (mut ya, mut yr) = (Vector1::new(0.0), Vector1::new(0.0));
    for k in 0..300 {
        let (t0, t1) = (k as f64 * 0.01, (k + 1) as f64 * 0.01);
        let sys = Forced((k as f64 * 0.1).sin());
        a.inputs_changed();
        r.inputs_changed();
        a.advance_dense(&sys, t0, &mut ya, t1).unwrap();
        r.advance_dense(&sys, t0, &mut yr, t1).unwrap();
        assert_eq!(ya[0].to_bits(), yr[0].to_bits(), "point {k}");
    }
    assert_eq!(a.stats(), r.stats());
    let held = Forced(1.0);
    a.inputs_changed();
    r.inputs_changed();
    let (rhs_a, rhs_r) = (a.stats().n_rhs, r.stats().n_rhs);
    dense(&mut a, &held, &mut ya, (3.0, 0.01, 1000), |_, _| {});
    dense(&mut r, &held, &mut yr, (3.0, 0.01, 1000), |_, _| {});
    assert!((ya[0] - yr[0]).abs() < 1e-6, "{} against {}", ya[0], yr[0]);
    let (more_a, more_r) = (a.stats().n_rhs - rhs_a, r.stats().n_rhs - rhs_r);
    assert!(
        more_a < more_r,
        "held inputs: BDF {more_a} rhs, ROS34PW2 {more_r}"
    );
}

/// `y' = -y - y^3`, not finite after t = 0.5 (its Jacobian by differences changes with y).
struct DecayUntil;
impl OdeSystem<1> for DecayUntil {
    fn rhs(&self, t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        dy[0] = if t > 0.5 {
            f64::NAN
        } else {
            -y[0] - y[0].powi(3)
        };
    }
}

/// A call that fails after the method accepted steps and re-evaluated `J` (its steps into the
/// non-finite region are rejected) leaves the solver as it was, to the byte: the method puts
/// back its memo and what it copied on the first change (`Method::undo`), and it then goes on
/// as a copy taken before the call does, bit for bit. `Auto` (the BDF's history and `J`) and
/// ROS34PW2 (its `J`).
#[test]
fn a_failed_call_is_undone_after_new_history_and_jacobian() {
    fn check<M: Method<1> + serde::Serialize>(method: M) {
        let mut s = with::<1, _>(1e-6, 1e-8, method);
        let mut y = Vector1::new(1.0);
        dense(&mut s, &DecayUntil, &mut y, (0.0, 0.01, 30), |_, _| {});
        let (before, copy) = (postcard::to_stdvec(&s).unwrap(), s.clone());
        let y0 = y;
        assert!(s.advance_dense(&DecayUntil, 0.3, &mut y, 1.0).is_err());
        assert_eq!((y, postcard::to_stdvec(&s).unwrap()), (y0, before));
        let (mut a, mut b, mut ya, mut yb) = (s, copy, y, y);
        dense(&mut a, &DecayUntil, &mut ya, (0.3, 0.01, 15), |_, _| {});
        dense(&mut b, &DecayUntil, &mut yb, (0.3, 0.01, 15), |_, _| {});
        assert_eq!(ya[0].to_bits(), yb[0].to_bits());
        assert_eq!(a.stats(), b.stats());
    }
    check(Auto::default());
    check(crate::integrator::Rosenbrock::default());
}

//! What carries across calls: the step size (through tiny and cut intervals) and the Jacobian
//! (until the system changes: new inputs keep it); the method's propose/commit pair.
use nalgebra::{SVector, Vector1, Vector2, Vector3};

use super::problems::*;
use crate::integrator::{Method, OdeSystem, Options, Rosenbrock, Stats};

/// The step size carries across calls: a tiny interval (1e-12) is taken in one step and leaves
/// the carried step size untouched; with the carried h larger than the communication step each
/// 10 ms call is a single step; reset() forgets it.
#[test]
fn step_size_carries_over_and_survives_tiny_intervals() {
    let mut integ = solver::<2>(1e-6, 1e-6);
    let mut y = Vector2::new(1.0, 1.0);
    integ.advance(&Quadratic, 0.0, &mut y, 1.0).unwrap();
    let h = integ.next_step_size().unwrap();
    assert!(h > 0.01, "h = {h}");
    let n = integ.stats().n_accepted;
    integ.advance(&Quadratic, 1.0, &mut y, 1.0 + 1e-12).unwrap();
    assert_eq!(integ.stats().n_accepted, n + 1);
    assert_eq!(integ.next_step_size(), Some(h));
    let mut t = 1.0 + 1e-12;
    for _ in 0..10 {
        let n = integ.stats().n_accepted;
        integ.advance(&Quadratic, t, &mut y, t + 0.01).unwrap();
        assert_eq!(integ.stats().n_accepted, n + 1);
        t += 0.01;
    }
    assert!((y - quadratic_exact(t)).amax() < 1e-5);
    integ.reset();
    assert_eq!(integ.next_step_size(), None);
}

/// A carried step a little shorter than the communication step makes a call take two half
/// steps; their error must still be able to grow the step, so later calls take one step each.
#[test]
fn halved_steps_can_grow_the_carried_step() {
    let mut integ = solver::<2>(1e-6, 1e-6);
    let mut y = Vector2::new(1.0, 1.0);
    integ.advance(&Quadratic, 0.0, &mut y, 1.0).unwrap();
    integ.method_mut().set_next_step_size(0.006);
    let n0 = integ.stats().n_accepted;
    integ.advance(&Quadratic, 1.0, &mut y, 1.01).unwrap();
    assert_eq!(integ.stats().n_accepted, n0 + 2);
    assert!(integ.next_step_size().unwrap() > 0.011);
    for k in 1..20 {
        let n = integ.stats().n_accepted;
        integ
            .advance(
                &Quadratic,
                1.0 + k as f64 * 0.01,
                &mut y,
                1.0 + (k + 1) as f64 * 0.01,
            )
            .unwrap();
        assert_eq!(integ.stats().n_accepted, n + 1);
    }
}

/// A tiny first interval at a large time works too (h far below 1e-14 |t| is fine when it is
/// the interval itself, not the result of rejections).
#[test]
fn tiny_interval_at_large_time() {
    let mut integ = solver::<2>(1e-6, 1e-6);
    let mut y = Vector2::new(1.0, 0.0);
    let t0 = 1e6;
    let t1 = t0 + 1e-9; // spacing of f64 near 1e6 is 1.2e-10
    integ.advance(&Oscillator, t0, &mut y, t1).unwrap();
    assert!((y[0] - 1.0).abs() < 1e-15 && (y[1] + (t1 - t0)).abs() < 1e-15);
}

/// system_changed() costs exactly one Jacobian at the next call and nothing else changes in
/// the step pattern; without it, the Jacobian is reused.
#[test]
fn a_system_change_costs_one_jacobian() {
    let mut integ = solver::<6>(1e-6, 1e-8);
    let mut y = SVector::<f64, 6>::from([0.0, 0.0, 0.0, VL_U, 0.0, 0.0]);
    integ.advance(&VehicleLike, 0.0, &mut y, 1.0).unwrap();
    let j0 = integ.stats().n_jac;
    set(&mut integ, |o| o.with_jacobian_max_age(1_000_000));
    integ.advance(&VehicleLike, 1.0, &mut y, 1.01).unwrap();
    assert_eq!(integ.stats().n_jac, j0);
    integ.system_changed();
    integ.advance(&VehicleLike, 1.01, &mut y, 1.02).unwrap();
    assert_eq!(integ.stats().n_jac, j0 + 1);
}

/// The method proposes without committing: two proposals from one point are the same, the
/// carried step size only changes on accept(), and accepting walks the solution correctly.
#[test]
fn the_method_proposes_and_accept_commits() {
    let options = Options::new(1e-6, Vector3::from_element(1e-6));
    let mut method = Rosenbrock::default();
    let mut t = 0.0;
    let mut y = Vector3::new(1.0, 0.0, 1.0);
    let p1 = propose(&mut method, &Linear3, &options, t, &y, 0.5).unwrap();
    let h_before = method.next_step_size();
    let p2 = propose(&mut method, &Linear3, &options, t, &y, 0.5).unwrap();
    assert_eq!(p1, p2);
    assert_eq!(method.next_step_size(), h_before);
    assert!(p1.error <= 1.0 && p1.h <= 0.5);
    while t < 1.0 {
        let p = propose(&mut method, &Linear3, &options, t, &y, 1.0 - t).unwrap();
        method.accept(&options, &p);
        t = if p.h == 1.0 - t { 1.0 } else { p.t_new };
        y = p.y_new;
    }
    assert!(method.next_step_size().is_some());
    assert!((y - linear3_exact(1.0)).amax() < 1e-5);
}

/// A relaxation towards a held input, `y' = -50 (y - w)` (time constant 20 ms), with a new `w`
/// at each of 1000 points 1 ms apart (what a co-simulation master does).
struct HeldInput {
    w: f64,
}
impl OdeSystem<1> for HeldInput {
    fn rhs(&self, _t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        dy[0] = -50.0 * (y[0] - self.w);
    }
}

/// Runs 1000 points with `w = sin(t)` set before each; `changed` is how the solver is told.
/// Returns the largest error against the exact solution and the counts.
fn held_input_run(changed: fn(&mut Ros<1>)) -> (f64, Stats) {
    let (h, lambda) = (1e-3, -50.0);
    let mut integ = solver::<1>(1e-6, 1e-9);
    let mut sys = HeldInput { w: 0.0 };
    let (mut y, mut exact, mut worst) = (Vector1::new(1.0), 1.0, 0.0f64);
    for k in 0..1000 {
        let t = k as f64 * h;
        sys.w = t.sin();
        changed(&mut integ);
        integ.advance_dense(&sys, t, &mut y, t + h).unwrap();
        exact = sys.w + (exact - sys.w) * (lambda * h).exp();
        worst = worst.max((y[0] - exact).abs());
    }
    (worst, integ.stats().clone())
}

/// New inputs keep the Jacobian and its LU (a W-method keeps its order with any `J`): the run
/// is as accurate as one that re-evaluates `J` after every input, with a Jacobian only as it
/// ages (every `jacobian_max_age` steps) instead of one a point.
#[test]
fn new_inputs_keep_the_jacobian_and_the_accuracy() {
    let (err_kept, kept) = held_input_run(Ros::inputs_changed);
    let (err_fresh, fresh) = held_input_run(Ros::system_changed);
    println!("inputs_changed: {err_kept:e} {kept:?}\nsystem_changed: {err_fresh:e} {fresh:?}");
    assert!(fresh.n_jac >= 1000, "{fresh:?}");
    assert!(kept.n_jac <= 60 && kept.n_lu <= 70, "{kept:?}");
    assert!(kept.n_rhs < fresh.n_rhs, "{kept:?} {fresh:?}");
    assert!(
        err_kept < 1e-6 && err_kept <= 2.0 * err_fresh,
        "{err_kept:e} {err_fresh:e}"
    );
}

//! A landing after new inputs at a loose tolerance leaves `f` at its end unevaluated (the next
//! inputs most likely differ); a call that goes on from there evaluates it first.
use nalgebra::SVector;

use super::problems::*;

/// `n` calls of 10 ms from call `k0`, each after new inputs if `new_inputs`.
fn calls(integ: &mut Ros<6>, y: &mut SVector<f64, 6>, k0: usize, n: usize, new_inputs: bool) {
    for k in k0..k0 + n {
        if new_inputs {
            integ.inputs_changed();
        }
        let (t0, t1) = (k as f64 * 0.01, (k + 1) as f64 * 0.01);
        integ.advance_dense(&VehicleLike, t0, y, t1).unwrap();
    }
}

fn start() -> SVector<f64, 6> {
    SVector::<f64, 6>::from([0.0, 0.0, 0.0, VL_U, 0.0, 0.0])
}

/// rhs a call beside the Jacobians (7 rhs each), over `n` calls after new inputs.
fn rhs_per_call(rtol: f64, n: usize) -> f64 {
    let mut integ = solver::<6>(rtol, rtol * 1e-2);
    let mut y = start();
    calls(&mut integ, &mut y, 0, 10, true);
    let before = integ.stats().clone();
    calls(&mut integ, &mut y, 10, n, true);
    let err = (y - vehicle_like_exact((10 + n) as f64 * 0.01)).amax();
    assert!(err < 1e3 * rtol, "rtol {rtol:e}: error {err:e}");
    let s = integ.stats();
    let rhs = (s.n_rhs - before.n_rhs) - 7 * (s.n_jac - before.n_jac);
    rhs as f64 / n as f64
}

#[test]
fn a_landing_after_new_inputs_costs_two_rhs_at_a_loose_tolerance_and_five_at_a_tight_one() {
    // f(t, y) at the start and the two-stage step's one; the end's slope is left.
    let loose = rhs_per_call(1e-3, 1000);
    assert!((2.0..=2.02).contains(&loose), "{loose}");
    // f(t, y), ROS34PW2's three and the end's slope, as before the estimate existed.
    let tight = rhs_per_call(1e-6, 1000);
    assert!((5.0..=5.02).contains(&tight), "{tight}");
}

/// After landings that left their end slope, calls with unchanged inputs evaluate it and step
/// over the points again (the interpolant is judged smooth once the slope is exact).
#[test]
fn going_on_from_an_estimated_end_slope_evaluates_it_and_steps_over_points() {
    let mut integ = solver::<6>(1e-3, 1e-5);
    let mut y = start();
    calls(&mut integ, &mut y, 0, 100, true);
    let before = integ.stats().clone();
    // The first call already steps past its end: the slope made exact is judged smooth.
    calls(&mut integ, &mut y, 100, 1, false);
    assert!(integ.t().unwrap() > 1.01, "{:?}", integ.t());
    calls(&mut integ, &mut y, 101, 499, false);
    let s = integ.stats();
    let steps = s.n_accepted - before.n_accepted;
    assert!(steps < 50, "{steps} steps for 500 points");
    let err = (y - vehicle_like_exact(6.0)).amax();
    assert!(err < 1.0, "error {err:e}");
}

/// A saved state with the end slope left continues bit for bit after a serde round trip,
/// with and without new inputs.
#[test]
fn an_estimated_end_slope_round_trips() {
    for new_inputs in [false, true] {
        let mut a = solver::<6>(1e-3, 1e-5);
        let mut y = start();
        calls(&mut a, &mut y, 0, 37, true);
        let mut c: Ros<6> = postcard::from_bytes(&postcard::to_stdvec(&a).unwrap()).unwrap();
        assert!(c.check_restored(u64::MAX).is_ok());
        let (mut ya, mut yc) = (y, y);
        calls(&mut a, &mut ya, 37, 200, new_inputs);
        calls(&mut c, &mut yc, 37, 200, new_inputs);
        assert_eq!(ya.map(f64::to_bits), yc.map(f64::to_bits));
        assert_eq!(a.stats(), c.stats());
    }
}

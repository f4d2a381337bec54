//! Stiffness and cost: a stiff method's work does not grow with the stiffness, and the FMU's
//! steady case reuses one Jacobian over thousands of calls.
use nalgebra::{SVector, Vector1, Vector2};

use super::problems::*;

/// Prothero-Robinson (lambda = -1e4) over 60 s: a stiff method's cost does not depend on
/// lambda. In one advance() the whole run takes ~1e3 rhs evaluations (an explicit method needs
/// ~|lambda| T / 2.8 ~ 2e5 steps, i.e. ~1e6 evaluations), and the solution is sin t.
#[test]
fn prothero_robinson_is_cheap() {
    let mut integ = solver::<1>(1e-6, 1e-6);
    let mut y = Vector1::new(0.0);
    integ.advance(&ProtheroRobinson, 0.0, &mut y, 60.0).unwrap();
    let s = integ.stats().clone();
    println!("Prothero-Robinson, 1 call over 60 s: {s:?}");
    assert!(
        (y[0] - 60f64.sin()).abs() < 1e-5,
        "y = {}, sin 60 = {}",
        y[0],
        60f64.sin()
    );
    assert!((1500..=4500).contains(&s.n_rhs), "{s:?}");
    assert!(s.n_jac <= 100 && s.n_rejected <= 60, "{s:?}");
}

/// Van der Pol, mu = 1000, over 3000 (almost two relaxation periods, with four sharp
/// transitions where the solution jumps in ~1e-3 of a period): ~3000 steps and ~1.4e4 rhs
/// evaluations (an explicit method: ~1e6 steps), and the state stays on the limit cycle.
#[test]
fn van_der_pol_is_cheap() {
    let mut integ = solver::<2>(1e-6, 1e-6);
    let mut y = Vector2::new(2.0, 0.0);
    let mut y1_max: f64 = 0.0;
    for k in 0..300 {
        integ
            .advance(&VanDerPol, k as f64 * 10.0, &mut y, (k + 1) as f64 * 10.0)
            .unwrap();
        y1_max = y1_max.max(y[0].abs());
    }
    let s = integ.stats().clone();
    println!("Van der Pol mu=1000, 300 calls over 3000: {s:?}");
    assert!(y1_max < 2.1 && y1_max > 1.9);
    assert!((8_000..=20_000).contains(&s.n_rhs), "{s:?}");
    assert!((2_000..=5_000).contains(&s.n_accepted), "{s:?}");
    assert!(s.n_jac <= 500, "{s:?}");
}

/// The FMU's steady case: the 6-state vehicle-shaped problem (stiff modes lambda = -1e4) called
/// as 6000 communication steps of 10 ms. After the start-up each call is one step, and the
/// Jacobian and LU are reused across calls (n_jac, n_lu far below 6000); the state is accurate.
#[test]
fn vehicle_like_reuses_jacobian_across_6000_calls() {
    let mut integ = solver::<6>(1e-6, 1e-8);
    let mut y = SVector::<f64, 6>::from([0.0, 0.0, 0.0, VL_U, 0.0, 0.0]);
    for k in 0..6000 {
        integ
            .advance(&VehicleLike, k as f64 * 0.01, &mut y, (k + 1) as f64 * 0.01)
            .unwrap();
    }
    let s = integ.stats().clone();
    println!("vehicle-like, 6000 x 10 ms: {s:?}");
    let exact = vehicle_like_exact(60.0);
    let err = (y - exact).amax();
    assert!(err < 1e-4, "error {err:e}\n{y}\n{exact}");
    assert!((6000..=6200).contains(&s.n_accepted), "{s:?}");
    assert!(s.n_rejected <= 10, "{s:?}");
    assert!(s.n_jac <= 100, "{s:?}");
    assert!(s.n_lu <= 150, "{s:?}");
    assert!(s.n_rhs <= 4 * s.n_accepted + 8 * s.n_jac + 100, "{s:?}");
}

//! Determinism (the FMU's saved state): a clone or a serde round trip of the solver continues
//! bit for bit, the step in flight included.
use nalgebra::SVector;

use super::problems::*;

fn run_calls(integ: &mut Ros<6>, y: &mut SVector<f64, 6>, k0: usize, n: usize) {
    for k in k0..k0 + n {
        integ
            .advance(&VehicleLike, k as f64 * 0.01, y, (k + 1) as f64 * 0.01)
            .unwrap();
    }
}

/// Cloning the integrator, or serialising and deserialising it (postcard; the cached LU is not
/// serialised and is rebuilt), and repeating the same calls gives bit-identical states and
/// identical statistics.
#[test]
fn clone_and_serde_round_trip_continue_bit_identically() {
    let mut a = solver::<6>(1e-6, 1e-8);
    let mut y = SVector::<f64, 6>::from([0.0, 0.0, 0.0, VL_U, 0.0, 0.0]);
    run_calls(&mut a, &mut y, 0, 137);
    let mut b = a.clone();
    let bytes = postcard::to_stdvec(&a).unwrap();
    let mut c: Ros<6> = postcard::from_bytes(&bytes).unwrap();
    let (mut ya, mut yb, mut yc) = (y, y, y);
    run_calls(&mut a, &mut ya, 137, 300);
    run_calls(&mut b, &mut yb, 137, 300);
    run_calls(&mut c, &mut yc, 137, 300);
    for i in 0..6 {
        assert_eq!(ya[i].to_bits(), yb[i].to_bits());
        assert_eq!(ya[i].to_bits(), yc[i].to_bits());
    }
    assert_eq!(a.stats(), b.stats());
    assert_eq!(a.stats(), c.stats());
    assert_eq!(
        postcard::to_stdvec(&a).unwrap(),
        postcard::to_stdvec(&c).unwrap()
    );
}

/// The step in flight is part of the integrator's saved state: a serde round trip in mid-flight
/// continues bit-identically; `system_changed()` drops it and the caller's `y` is used.
#[test]
fn dense_mode_state_round_trips_and_is_dropped_on_change() {
    let mut a = solver::<6>(1e-6, 1e-8);
    let mut y = SVector::<f64, 6>::from([0.0, 0.0, 0.0, VL_U, 0.0, 0.0]);
    let dense = |i: &mut Ros<6>, y: &mut SVector<f64, 6>, k0: usize, n: usize| {
        for k in k0..k0 + n {
            let (t0, t1) = (k as f64 * 0.01, (k + 1) as f64 * 0.01);
            i.advance_dense(&VehicleLike, t0, y, t1).unwrap();
        }
    };
    dense(&mut a, &mut y, 0, 1234);
    let mut c: Ros<6> = postcard::from_bytes(&postcard::to_stdvec(&a).unwrap()).unwrap();
    assert!(c.check_restored(u64::MAX).is_ok());
    let (mut ya, mut yc) = (y, y);
    dense(&mut a, &mut ya, 1234, 500);
    dense(&mut c, &mut yc, 1234, 500);
    assert_eq!(ya.map(f64::to_bits), yc.map(f64::to_bits));

    // A changed state: without invalidation the flight would ignore it; with it, it counts.
    let (t0, t1) = (1734.0 * 0.01, 1735.0 * 0.01);
    let (mut kept, mut moved) = (ya, ya);
    moved[0] += 1.0;
    let mut b = a.clone();
    b.system_changed();
    b.advance_dense(&VehicleLike, t0, &mut moved, t1).unwrap();
    a.advance_dense(&VehicleLike, t0, &mut kept, t1).unwrap();
    assert!(
        (moved[0] - kept[0] - 1.0).abs() < 1e-6,
        "restarted from the caller's y"
    );
}

//! advance_dense in parts (one accepted step each): the same steps and values as in one call,
//! and a change of inputs between parts restarting at the part's end.
use nalgebra::{SVector, Vector3};

use super::problems::*;

/// Communication steps of 0.5 s over a stiff-then-steady run, each in parts: every part ends
/// strictly inside its step, and y(t_end) and the counters equal one advance_dense call's.
#[test]
fn parts_take_advance_denses_steps_to_the_bit() {
    let (mut whole, mut parts) = (solver::<6>(1e-6, 1e-8), solver::<6>(1e-6, 1e-8));
    let y0 = SVector::<f64, 6>::from([0.0, 0.0, 0.0, VL_U, 0.0, 0.0]);
    let (mut ya, mut yb) = (y0, y0);
    let mut intermediate = 0;
    for k in 0..20 {
        let (t0, t1) = (k as f64 * 0.5, (k + 1) as f64 * 0.5);
        whole.advance_dense(&VehicleLike, t0, &mut ya, t1).unwrap();
        let (mut t, mut call) = (t0, None);
        while let Some(t_int) = parts
            .advance_dense_part(&VehicleLike, t, &mut yb, t1, &mut call)
            .unwrap()
        {
            assert!(t < t_int && t_int < t1, "{t} {t_int} {t1}");
            assert_eq!(parts.y(), Some(&yb));
            (t, intermediate) = (t_int, intermediate + 1);
        }
        assert_eq!(ya, yb, "at {t1}");
    }
    assert!(
        intermediate > 20,
        "{intermediate} parts ended inside a step"
    );
    assert_eq!(whole.stats().n_accepted, parts.stats().n_accepted);
    assert_eq!(whole.stats().n_rhs, parts.stats().n_rhs);
}

/// After `inputs_changed` at a part's end the next part starts from that point (a fresh start:
/// its steps land on the end), and the result is the landing solution from there.
#[test]
fn a_change_between_parts_starts_again_at_the_parts_end() {
    let mut parts = solver::<3>(1e-8, 1e-10);
    let mut y = Vector3::new(1.0, 0.0, 1.0);
    let mut call = None;
    let t_int = parts
        .advance_dense_part(&Linear3, 0.0, &mut y, 1.0, &mut call)
        .unwrap()
        .expect("the first step ends inside [0, 1]");
    parts.inputs_changed();
    let mut t = t_int;
    while let Some(next) = parts
        .advance_dense_part(&Linear3, t, &mut y, 1.0, &mut call)
        .unwrap()
    {
        t = next;
    }
    assert!((y - linear3_exact(1.0)).amax() < 1e-6, "{y}");
    assert_eq!(parts.t(), Some(1.0), "a fresh start lands on the end");
}

/// A part that fails leaves `y` and the solver as at the part's start.
#[test]
fn a_failed_part_leaves_everything_as_at_its_start() {
    let mut integ = solver::<1>(1e-6, 1e-6);
    let mut y = SVector::<f64, 1>::from([1.0]);
    let before = integ.clone();
    let mut call = None;
    assert!(integ
        .advance_dense_part(&AlwaysNan, 2.0, &mut y, 3.0, &mut call)
        .is_err());
    assert_eq!(y[0], 1.0);
    assert_eq!(format!("{integ:?}"), format!("{before:?}"));
}

//! A long straight drive through the C API: the yaw rate left by a short turn decays through the
//! subnormal range to zero, and every output stays finite all the way (it once ended in
//! fmi2Discard "non-finite state or derivative" at t = 1794 s).
mod common;
use common::*;

#[test]
fn a_3000_s_straight_drive_after_a_turn_runs_to_the_end_with_finite_outputs() {
    let mut host = Host::new();
    host.init(&[("u", 5.0)]);
    let omega = 5.0 / 0.3;
    let h = 0.01;
    let steps = 300_000;
    let mut smallest_r = f64::INFINITY;
    for k in 0..steps {
        // 1 s of a gentle right turn (steer ratio 1.04), then both sprockets alike.
        let (l, r) = if k < 100 {
            (omega * 1.02, omega * 0.98)
        } else {
            (omega, omega)
        };
        host.set_inputs(&[l, r]);
        let status = host.step(h);
        assert_eq!(status, OK, "t = {}: {:?}", host.time, host.take());
        if k % 500 == 0 || k == steps - 1 {
            let reals = host.all_reals();
            assert!(
                reals.iter().all(|&b| f64::from_bits(b).is_finite()),
                "t = {}: a non-finite output",
                host.time
            );
            let r = host.get("r").abs();
            if r > 0.0 {
                smallest_r = smallest_r.min(r);
            }
        }
    }
    assert!((host.time - 3000.0).abs() < 1e-6, "ended at {}", host.time);
    assert!((host.get("u") - 5.0).abs() < 1e-6);
    // The drive went through the range that failed: r subnormal (or already exactly zero).
    assert!(
        smallest_r < f64::MIN_POSITIVE || host.get("r") == 0.0,
        "smallest |r| {smallest_r:e}"
    );
    assert!(host.get("curvature").abs() < 1e-300 && host.get("turnRadius").abs() == 1e6);
}

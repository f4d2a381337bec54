//! fmu_capi: nanoseconds per right-hand-side evaluation.
use super::*;

/// ns per `rhs` over `states` (cycled), median of `reps` sweeps of `n` evaluations.
pub(super) fn rhs_ns(vehicle: &Vehicle, states: &[State], n: usize, reps: usize) -> f64 {
    let mut dy = State::zeros();
    median_secs(reps, || {
        for i in 0..n {
            vehicle.rhs(0.0, black_box(&states[i % states.len()]), &mut dy);
            black_box(&dy);
        }
    }) / n as f64
        * 1e9
}

/// As `benches/model.rs`: one state, with u nudged to defeat hoisting.
pub(super) fn rhs_ns_fixed(n_sections: u32, n: usize, reps: usize) -> f64 {
    let vehicle = Vehicle::new(
        Params {
            n_sections,
            ..Params::default()
        },
        Inputs {
            omega_left: 20.0,
            omega_right: 11.0,
        },
    );
    let y = State::new(1.0, 2.0, 0.3, 4.0, -0.3, 0.7);
    let mut dy = State::zeros();
    median_secs(reps, || {
        let mut yy = y;
        for i in 0..n {
            yy[idx::U] = 4.0 + (i & 7) as f64 * 1e-3;
            vehicle.rhs(0.0, black_box(&yy), &mut dy);
            black_box(&dy);
        }
    }) / n as f64
        * 1e9
}

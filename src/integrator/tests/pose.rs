//! The pose by quadrature through the solver: a steady turn is a circle in steps of the heading
//! cap, and a turn from rest is as accurate as the method's own pose in far fewer steps.
use nalgebra::SVector;

use crate::integrator::pose::{max_step, P};
use crate::integrator::{IntegratorError, OdeSystem, Options, Pose, Solver};

/// Body velocities relaxing to `(u, v, r)` with a 1 s time constant, and their pose.
struct Relaxing([f64; 3]);

impl Relaxing {
    fn f(&self, y: &SVector<f64, 6>, dy: &mut SVector<f64, 6>) {
        for k in 0..3 {
            dy[3 + k] = self.0[k] - y[3 + k];
        }
        P.kinematics(y, dy);
    }
}

impl OdeSystem<6> for Relaxing {
    const POSE: Option<Pose> = Some(P);
    fn rhs(&self, _t: f64, y: &SVector<f64, 6>, dy: &mut SVector<f64, 6>) {
        self.f(y, dy);
    }
}

/// The same equations without the declaration: the method integrates the pose.
struct MethodPose(Relaxing);

impl OdeSystem<6> for MethodPose {
    fn rhs(&self, _t: f64, y: &SVector<f64, 6>, dy: &mut SVector<f64, 6>) {
        self.0.f(y, dy);
    }
}

fn run<S: OdeSystem<6>>(sys: &S, y0: SVector<f64, 6>, rtol: f64) -> (SVector<f64, 6>, u64) {
    let atol = SVector::<f64, 6>::new(1.0, 1.0, 1e-2, 1e-2, 1e-2, 1e-3) * rtol;
    let mut integ = Solver::new(Options::new(rtol, atol).with_max_step(1.0));
    let mut y = y0;
    for i in 0..6000 {
        let t = i as f64 * 0.01;
        integ.advance_dense(sys, t, &mut y, t + 0.01).unwrap();
    }
    (y, integ.stats().n_accepted)
}

#[test]
fn a_steady_turn_through_the_integrator_is_a_circle_in_steps_of_the_turn_cap() {
    let (u, v, r) = (5.0, -0.6, 0.85);
    let y0 = SVector::<f64, 6>::new(0.0, 0.0, 0.0, u, v, r);
    let (y, steps) = run(&Relaxing([u, v, r]), y0, 1e-6);
    // Centre of the circle at i (u + iv) / r; the vehicle is back on it after 60 s.
    let (s, c) = (r * 60.0).sin_cos();
    let (gx, gy) = (s / r, (1.0 - c) / r); // (e^{i r t} - 1) / (i r)
    let (want_x, want_y) = (u * gx - v * gy, u * gy + v * gx);
    assert!(
        (y[0] - want_x).abs() < 1e-10 && (y[1] - want_y).abs() < 1e-10,
        "{y}"
    );
    assert!((y[2] - r * 60.0).abs() < 1e-12);
    // The heading cap sets the step: 60 s at max_turn(1e-6) per step of 0.85 rad/s.
    // (At most 1 s, the longest step `run` allows.)
    let cap = (60.0 / max_step(1e-6, r, 0.0).min(1.0)).ceil() as u64;
    assert!(steps >= cap && steps < cap + 20, "{steps} steps, cap {cap}");
}

#[test]
fn a_turn_from_rest_is_within_the_tolerance_s_reach_in_far_fewer_steps() {
    let sys = Relaxing([5.0, -0.6, 0.85]);
    let y0 = SVector::<f64, 6>::zeros();
    let (tight, _) = run(&MethodPose(Relaxing(sys.0)), y0, 1e-11);
    let (quad, quad_steps) = run(&sys, y0, 1e-6);
    let (method, method_steps) = run(&MethodPose(Relaxing(sys.0)), y0, 1e-6);
    let err = |y: &SVector<f64, 6>| (y - tight).amax();
    // Within the tolerance's reach (the method's own pose: about 2e-6 here).
    assert!(
        err(&quad) < 1e-5,
        "{} (method's pose {})",
        err(&quad),
        err(&method)
    );
    assert!(
        3 * quad_steps < method_steps,
        "{quad_steps} vs {method_steps}"
    );
}

/// With new inputs at every call each step lands on the call's end and computes its pose there
/// alone; a time inside the step still gets its pose (the arc, built when asked for) as close
/// to the kinematics of the interpolated velocities as a built arc, and a serde round trip
/// of the solver answers it with the same bits.
#[test]
fn a_landing_after_new_inputs_answers_times_inside_it_from_its_deferred_arc() {
    let rtol = 1e-6;
    let atol = SVector::<f64, 6>::new(1.0, 1.0, 1e-2, 1e-2, 1e-2, 1e-3) * rtol;
    let mut integ = Solver::new(Options::new(rtol, atol).with_max_step(1.0));
    let mut y = SVector::<f64, 6>::new(0.0, 0.0, 0.0, 4.0, 0.0, 0.2);
    let h = 0.05;
    for i in 0..40 {
        let t = i as f64 * h;
        let sys = Relaxing([5.0, -0.3 * (0.4 * t).sin(), 0.9 + 0.5 * (0.7 * t).sin()]);
        integ.inputs_changed();
        integ.advance_dense(&sys, t, &mut y, t + h).unwrap();
    }
    // The last step of the last call (it may have taken more than one).
    let t1 = 40.0 * h;
    let t0 = match integ.interpolate(39.0 * h) {
        Err(IntegratorError::OutsideLastStep { t0, .. }) => t0,
        _ => 39.0 * h,
    };
    let h = t1 - t0;
    let copy: Solver<6> = postcard::from_bytes(&postcard::to_stdvec(&integ).unwrap()).unwrap();
    // The kinematics over the step, by a fine midpoint rule on the interpolated velocities.
    let start = integ.interpolate(t0).unwrap();
    let n = 20_000;
    let dt = h / n as f64;
    let (mut x, mut yy, mut psi, mut len, mut worst) = (0.0f64, 0.0f64, start[2], 0.0f64, 0.0f64);
    for k in 0..n {
        let mid = integ.interpolate(t0 + (k as f64 + 0.5) * dt).unwrap();
        let (s, c) = (psi + 0.5 * mid[5] * dt).sin_cos();
        x += (mid[3] * c - mid[4] * s) * dt;
        yy += (mid[3] * s + mid[4] * c) * dt;
        psi += mid[5] * dt;
        len += mid[3].hypot(mid[4]) * dt;
        if (k + 1) % (n / 10) == 0 {
            let at = integ.interpolate(t0 + (k + 1) as f64 * dt).unwrap();
            worst = worst.max((at[0] - start[0] - x).hypot(at[1] - start[1] - yy));
            let again = copy.interpolate(t0 + (k + 1) as f64 * dt).unwrap();
            assert_eq!(at.map(f64::to_bits), again.map(f64::to_bits));
        }
    }
    // The midpoint rule, with the heading advanced by its own midpoint, is good to ~1e-9 here.
    assert!(worst / len < 1e-8, "{:e}", worst / len);
    assert_eq!(integ.interpolate(t1).unwrap(), y);
}

//! `OdeFmu::outputs_tangent` of every FMU against central differences (extrapolated to fourth
//! order) of what its variable table reads: every Real output row and the state derivatives,
//! along random seeds of the states and the continuous inputs, at random states and where the
//! model is awkward (r = 0, u_s = 0, v = 0, near lift-off, saturated drives), in the continuous
//! limit and with sections, with weight transfer on and off.
use super::shell::{OdeFmu, Shell};
use crate::fmi::model::{Access, Causality, Context, FmuModel, Initial};
use crate::physics::derivative_tests::{drive_cases, drive_params, param_sets, xorshift, COMMAND};
use crate::physics::drive::{SpeedDrive, TorqueDrive};
use crate::physics::final_drive::{FinalDrive, SpeedVehicle, N_SPEED_STATES};
use crate::physics::torque_vehicle::TorqueVehicle;
use crate::physics::{Inputs, Params, Vehicle};
use nalgebra::SVector;

/// The unit of each reading: where its terms cancel (a track's moment at r = 0 is rounding
/// of sums of `x Fy` terms), its rounding is that of the largest reading of the same unit.
fn units<S: OdeFmu<N>, const N: usize>() -> Vec<&'static str> {
    let mut u: Vec<&str> = S::variables()
        .iter()
        .filter(|v| {
            v.causality == Causality::Output && v.effective_initial() == Some(Initial::Calculated)
        })
        .filter(|v| matches!(v.access, Access::Real { .. }))
        .map(|v| v.unit.unwrap_or(""))
        .collect();
    u.extend(["d/dt"; N]);
    u
}

/// What the table reads from an `Outputs` (every calculated Real output), then `dy/dt`.
fn readings<S: OdeFmu<N>, const N: usize>(m: &Shell<S, N>, o: &S::Outputs) -> Vec<f64> {
    let mut r: Vec<f64> = S::variables()
        .iter()
        .filter(|v| {
            v.causality == Causality::Output && v.effective_initial() == Some(Initial::Calculated)
        })
        .filter_map(|v| match &v.access {
            Access::Real { get, .. } => Some(get(m, o)),
            _ => None,
        })
        .collect();
    r.extend(S::state_derivatives(o).iter());
    r
}

/// The continuous inputs' setters, in table order.
fn input_setters<S: OdeFmu<N>, const N: usize>() -> Vec<(Getter<S, N>, Setter<S, N>)> {
    S::variables()
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| match &v.access {
            Access::Real {
                get,
                set: Some(set),
            } => (*get, *set),
            _ => panic!("{}: not a Real input", v.name),
        })
        .collect()
}

type Getter<S, const N: usize> = fn(&Shell<S, N>, &<S as OdeFmu<N>>::Outputs) -> f64;
type Setter<S, const N: usize> = fn(&mut Shell<S, N>, f64) -> crate::fmi::model::SetResult;

/// The tangent of `sys` at `y` along `(dy, du)` against the reference with step `h` (in the
/// seed's parameter), each reading within 1e-6 of itself or of 1e-3 of its gradient's size
/// along the seed (the sum of the magnitudes of its parts along each seed component), plus
/// the reference's rounding (10 eps / h times the largest reading of the same unit).
fn check_tangent<S: OdeFmu<N>, const N: usize>(
    sys: S,
    y: SVector<f64, N>,
    dy: SVector<f64, N>,
    du: &[f64],
    h: f64,
    what: &str,
) {
    let (worst, message) = worst_error(sys, y, dy, dy, du, h);
    assert!(worst <= 1.0, "{what}: {message}");
}

/// The largest error of the tangent along `dy` against the reference along `reference_dy`,
/// in units of its tolerance, and where.
fn worst_error<S: OdeFmu<N>, const N: usize>(
    sys: S,
    y: SVector<f64, N>,
    dy: SVector<f64, N>,
    reference_dy: SVector<f64, N>,
    du: &[f64],
    h: f64,
) -> (f64, String) {
    let mut m = Shell::<S, N>::instantiate(&Context::default());
    m.system = sys;
    m.state = y;
    let inputs = input_setters::<S, N>();
    assert_eq!(inputs.len(), du.len(), "one seed per input");
    let base = m.system.outputs(&y);
    let values: Vec<f64> = inputs.iter().map(|(get, _)| get(&m, &base)).collect();

    let (o, t) = m.system.outputs_tangent(&y, &dy, du);
    let (exact_o, exact_t) = (readings(&m, &o), readings(&m, &t));
    // The values are the outputs' to the bit, and dy/dt is the rhs's.
    let plain = readings(&m, &base);
    assert!(
        exact_o
            .iter()
            .zip(&plain)
            .all(|(a, b)| a.to_bits() == b.to_bits()),
        "values {exact_o:?} vs {plain:?}"
    );
    let mut f = SVector::zeros();
    m.system.rhs(0.0, &y, &mut f);
    assert_eq!(S::state_derivatives(&o), f);

    // The gradient's size along the seed: the tangents along each seed component alone.
    let mut size = vec![0.0; exact_t.len()];
    for j in 0..N + du.len() {
        let (mut dy1, mut du1) = (SVector::zeros(), vec![0.0; du.len()]);
        if j < N {
            dy1[j] = dy[j];
        } else {
            du1[j - N] = du[j - N];
        }
        let part = readings(&m, &m.system.outputs_tangent(&y, &dy1, &du1).1);
        for (s, p) in size.iter_mut().zip(part) {
            *s += p.abs();
        }
    }

    let at = |tau: f64| {
        let mut p = m.clone();
        for ((_, set), (x, d)) in inputs.iter().zip(values.iter().zip(du)) {
            set(&mut p, x + tau * d).unwrap();
        }
        p.state = y + reference_dy * tau;
        let o = p.system.outputs(&p.state);
        readings(&p, &o)
    };
    let d = |h: f64| -> Vec<f64> {
        let (p, q) = (at(h), at(-h));
        p.iter().zip(&q).map(|(a, b)| (a - b) / (2.0 * h)).collect()
    };
    let (a, b) = (d(h), d(0.5 * h));
    let units = units::<S, N>();
    let terms = |i: usize| {
        (0..units.len())
            .filter(|&k| units[k] == units[i])
            .map(|k| exact_o[k].abs())
            .fold(0.0, f64::max)
    };
    let mut worst = (0.0, String::new());
    for i in 0..exact_t.len() {
        let reference = (4.0 * b[i] - a[i]) / 3.0;
        let rounding = 10.0 * f64::EPSILON * terms(i) / h;
        let tol = 1e-6 * exact_t[i].abs().max(1e-3 * size[i]) + rounding;
        let err = (exact_t[i] - reference).abs();
        let ratio = if err == 0.0 { 0.0 } else { err / tol };
        if ratio.is_nan() || ratio > worst.0 {
            worst = (
                ratio,
                format!(
                    "reading {i}: tangent {:e}, central differences {reference:e} (size {:e}) at {y:?} along {dy:?} {du:?}",
                    exact_t[i], size[i]
                ),
            );
        }
    }
    worst
}

/// Random numbers in `[-1, 1)`.
fn signed(rnd: &mut impl FnMut() -> f64) -> f64 {
    2.0 * rnd() - 1.0
}

/// `(u, v, r)`: random, r = 0, v = 0, u_s = 0 on the left track (to rounding), slip within
/// the regularisation. Speed is never 0 (where the sideslip has no limit).
fn body_states(p: &Params, omega_l: f64, rnd: &mut impl FnMut() -> f64) -> Vec<(f64, f64, f64)> {
    let mut s: Vec<_> = (0..5)
        .map(|_| (8.0 * signed(rnd), 3.0 * signed(rnd), 2.0 * signed(rnd)))
        .collect();
    let r = 0.6;
    s.extend([
        (3.0, -0.4, 0.0),
        (4.0, 0.0, 0.6),
        (omega_l * p.sprocket_radius - r * p.half_gauge(), 0.3, r),
        (omega_l * p.sprocket_radius + 2e-4, 1e-4, 5e-5),
    ]);
    s
}

/// A seed for `[X, Y, psi, u, v, r]`. In `r` at most `10 |r|`: the turn radius `speed / r`
/// bends on the scale of `r`, which the reference's steps must resolve; so none where `r = 0`
/// (the turn radius jumps from -1e6 to 1e6 there: a discontinuity, not a derivative).
fn body_seed(r: f64, rnd: &mut impl FnMut() -> f64) -> [f64; 6] {
    let dr = signed(rnd) * (10.0 * r.abs()).min(1.0);
    [
        signed(rnd),
        signed(rnd),
        signed(rnd),
        signed(rnd),
        signed(rnd),
        dr,
    ]
}

/// TrackedVehicle's system: `vehicle` through `drive`.
fn speed(vehicle: Vehicle, drive: FinalDrive) -> SpeedVehicle {
    SpeedVehicle { vehicle, drive }
}

/// A TrackedVehicle state: the body's `y` and, behind a compliant drive, sprocket speeds and
/// twists `rest`.
fn speed_state(y: [f64; 6], rest: [f64; 4]) -> SVector<f64, N_SPEED_STATES> {
    SVector::from_iterator(y.into_iter().chain(rest))
}

#[test]
fn the_tracked_vehicle_tangent_is_exact() {
    let mut rnd = xorshift(0x5851_f42d_4c95_7f2d);
    for (p, what) in param_sets() {
        for (ol, or) in [(20.0, 11.0), (-4.0, 9.0)] {
            for (u, v, r) in body_states(&p, ol, &mut rnd) {
                let sys = Vehicle::new(
                    p,
                    Inputs {
                        omega_left: ol,
                        omega_right: or,
                    },
                );
                let y = speed_state([10.0, -3.0, 0.7, u, v, r], [0.0; 4]);
                let dy = speed_state(body_seed(r, &mut rnd), [0.0; 4]);
                let du = [signed(&mut rnd), signed(&mut rnd)];
                check_tangent(speed(sys, FinalDrive::default()), y, dy, &du, 1e-5, what);
            }
        }
    }
}

#[test]
fn the_tracked_vehicle_tangent_is_exact_with_a_compliant_final_drive() {
    // The shaft's states seeded too: the sprocket speeds at the drive's (where body_states
    // keeps the slips off the forces' kinks), the twists loaded.
    let drive = FinalDrive {
        stiffness: 2e5,
        damping: 800.0,
        sprocket_inertia: 1.0,
    };
    let mut rnd = xorshift(0x7c3a_91d2_0b5e_44f1);
    for (p, what) in param_sets() {
        for (ol, or) in [(20.0, 11.0), (-4.0, 9.0)] {
            for (u, v, r) in body_states(&p, ol, &mut rnd) {
                let inputs = Inputs {
                    omega_left: ol,
                    omega_right: or,
                };
                let sys = speed(Vehicle::new(p, inputs), drive);
                let rest = [ol, or, 0.05 * signed(&mut rnd), 0.05 * signed(&mut rnd)];
                let y = speed_state([10.0, -3.0, 0.7, u, v, r], rest);
                let seed = [0.0, 0.0, 0.0, 0.0].map(|_: f64| signed(&mut rnd));
                let dy = speed_state(body_seed(r, &mut rnd), seed);
                let du = [signed(&mut rnd), signed(&mut rnd)];
                check_tangent(sys, y, dy, &du, 1e-5, what);
            }
        }
    }
}

#[test]
fn the_tracked_vehicle_tangent_is_exact_next_to_and_past_lift_off() {
    let p = Params {
        cg_height: 3.0,
        ..Params::default()
    };
    let (ol, or) = crate::physics::sprocket_speeds(1.69, 5.6, p.sprocket_radius);
    let sys = Vehicle::new(
        p,
        Inputs {
            omega_left: ol,
            omega_right: or,
        },
    );
    let w = p.mass * p.gravity;
    let mut rnd = xorshift(0x1405_7b7e_f767_814f);
    // Along the segment from straight running to a tight turn: the right track's load before
    // the clamp goes from W / 2 through 0.
    let at = |s: f64| (1.4, -2.5 * s, 2.8 * s);
    let mut lifted = [false; 2];
    for s in [0.5, 0.8, 0.9, 1.0] {
        let (u, v, r) = at(s);
        let (_, fz_r) = sys.unclamped_loads(u, v, r);
        assert!(
            fz_r.abs() > 1e-4 * w,
            "{s}: too near the clamp for the reference"
        );
        lifted[(fz_r < 0.0) as usize] = true;
        let y = speed_state([0.0, 0.0, 0.0, u, v, r], [0.0; 4]);
        let dy = speed_state(body_seed(r, &mut rnd), [0.0; 4]) * 0.1;
        let sys = speed(sys, FinalDrive::default());
        check_tangent(sys, y, dy, &[0.3, -0.2], 1e-5, "near lift-off");
    }
    assert_eq!(lifted, [true; 2], "both sides of the clamp");
}

#[test]
fn the_torque_vehicle_tangent_is_exact() {
    let mut rnd = xorshift(0x2545_f491_4f6c_dd1d);
    for (p, what) in param_sets() {
        for (ol, or) in [(20.0, 11.0), (-4.0, 9.0)] {
            for (u, v, r) in body_states(&p, ol, &mut rnd) {
                let sys = TorqueVehicle {
                    params: p,
                    drive_torque: (5000.0 * signed(&mut rnd), 5000.0 * signed(&mut rnd)),
                    ..TorqueVehicle::default()
                };
                let y = SVector::from([10.0, -3.0, 0.7, u, v, r, ol, or]);
                let b = body_seed(r, &mut rnd);
                let dy = SVector::from([
                    b[0],
                    b[1],
                    b[2],
                    b[3],
                    b[4],
                    b[5],
                    signed(&mut rnd),
                    signed(&mut rnd),
                ]);
                let du = [1e3 * signed(&mut rnd), 1e3 * signed(&mut rnd)];
                check_tangent(sys, y, dy, &du, 1e-5, what);
            }
        }
    }
}

#[test]
fn the_drivetrain_tangents_are_exact_in_every_regime() {
    let mut rnd = xorshift(0x9e37_79b9_7f4a_7c15);
    let command = COMMAND;
    for params in drive_params() {
        for (omega, integral, _) in drive_cases() {
            let mut du = [0.0; 4];
            du.iter_mut().for_each(|d| *d = signed(&mut rnd));
            let sd = SpeedDrive {
                params,
                command,
                load_torque: [3000.0, -1200.0],
            };
            let y = SVector::from([omega[0], omega[1], integral[0], integral[1]]);
            let dy = SVector::from_fn(|_, _| signed(&mut rnd));
            check_tangent(sd, y, dy, &du, 1e-6, "Drivetrain");
            let td = TorqueDrive {
                params,
                command,
                sprocket_speed: omega,
            };
            let dy = SVector::from_fn(|_, _| signed(&mut rnd));
            check_tangent(
                td,
                SVector::from(integral),
                dy,
                &du,
                1e-6,
                "DrivetrainTorque",
            );
        }
    }
}

#[test]
fn the_check_rejects_a_tangent_off_by_1e_5() {
    let sys = Vehicle::new(
        Params::default(),
        Inputs {
            omega_left: 20.0,
            omega_right: 11.0,
        },
    );
    let sys = speed(sys, FinalDrive::default());
    let y = speed_state([0.0, 0.0, 0.2, 3.0, -0.5, 0.8], [0.0; 4]);
    let dy = speed_state([0.0, 0.0, 0.3, 1.0, -0.4, 0.2], [0.0; 4]);
    let du = [0.5, -0.5];
    assert!(worst_error(sys, y, dy, dy, &du, 1e-5).0 <= 1.0);
    assert!(worst_error(sys, y, dy * (1.0 + 1e-5), dy, &du, 1e-5).0 > 1.0);
}

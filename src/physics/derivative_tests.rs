//! The exact Jacobians of every system against central differences (extrapolated to fourth
//! order, so the reference is good to about 1e-10 of the row even where the forces bend on the
//! slip regularisation's scale), at random states and where the model is awkward: r = 0,
//! u_s = 0 for a track, v = 0, near and past lift-off, the continuous limit and N sections,
//! weight transfer on and off, saturated and unsaturated drives.
use super::drive::{Command, DriveParams, SpeedDrive, TorqueDrive};
use super::monolithic::Monolithic;
use super::torque_vehicle::{TorqueVehicle, N_TORQUE_STATES, OMEGA_L, OMEGA_R};
use super::{Inputs, Params, Vehicle};
use crate::integrator::OdeSystem;
use nalgebra::{SMatrix, SVector};

pub(crate) fn xorshift(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `d/dt g(t)` at 0 by central differences of steps `h` and `h / 2`, extrapolated:
/// `(4 D(h/2) - D(h)) / 3`, error `O(h^4)`.
pub(crate) fn richardson<const M: usize>(g: impl Fn(f64) -> [f64; M], h: f64) -> [f64; M] {
    let d = |h: f64| {
        let (p, m) = (g(h), g(-h));
        std::array::from_fn::<f64, M, _>(|i| (p[i] - m[i]) / (2.0 * h))
    };
    let (a, b) = (d(h), d(0.5 * h));
    std::array::from_fn(|i| (4.0 * b[i] - a[i]) / 3.0)
}

/// An entry agrees within 1e-6 of itself, or of 1e-3 of `scale` (the largest entry of its
/// row) where it is smaller than that, plus what the reference's rounding can be: the
/// function's rounding `|f| eps` over the step `h`, times 10.
pub(crate) fn close(exact: f64, reference: f64, scale: f64, f: f64, h: f64) -> bool {
    let rounding = 10.0 * f64::EPSILON * f.abs() / h;
    (exact - reference).abs() <= 1e-6 * exact.abs().max(1e-3 * scale) + rounding
}

/// `jac` of `sys` at `y` against the reference, column `j` stepped by `steps[j]`: a step well
/// below the scale on which the forces bend (the slip regularisation, 1 mm/s) yet large
/// enough that the rhs's rounding stays below 1e-10 of the row. `terms[i]`: the size of the
/// terms that make up `f_i` (what its rounding is relative to where they cancel).
fn check_jacobian<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    y: &SVector<f64, N>,
    steps: [f64; N],
    terms: [f64; N],
    what: &str,
) {
    let mut f0 = SVector::zeros();
    sys.rhs(0.0, y, &mut f0);
    let mut jac = SMatrix::<f64, N, N>::from_element(f64::NAN);
    assert_eq!(sys.jacobian(0.0, y, &f0, &mut jac), 0, "no rhs evaluation");
    let mut reference = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        let h = steps[j];
        let col = richardson(
            |t| {
                let mut yt = *y;
                yt[j] += t;
                let mut f = SVector::zeros();
                sys.rhs(0.0, &yt, &mut f);
                f.into()
            },
            h,
        );
        reference.set_column(j, &SVector::from(col));
    }
    for i in 0..N {
        let row_max = jac.row(i).amax();
        for j in 0..N {
            assert!(
                close(
                    jac[(i, j)],
                    reference[(i, j)],
                    row_max,
                    f0[i].abs().max(terms[i]),
                    steps[j]
                ),
                "{what}: J[{i},{j}] = {:e}, central differences {:e} (row max {row_max:e}) at {y:?}",
                jac[(i, j)],
                reference[(i, j)]
            );
        }
    }
}

/// Velocities' step [m/s, rad/s]: 1/100 of the slip regularisation.
const VEL_STEP: f64 = 1e-5;

fn vehicle_steps() -> [f64; 6] {
    [1e-3, 1e-3, 1e-5, VEL_STEP, VEL_STEP, VEL_STEP]
}

/// The size of one track's force terms in `du/dt, dv/dt, dr/dt`: `mu g`, `mu g m C / I_z`.
fn vehicle_terms(p: &Params) -> [f64; 6] {
    let a = p.mu * p.gravity;
    [
        0.0,
        0.0,
        0.0,
        a,
        a,
        a * p.mass * (p.half_gauge() + p.half_length()) / p.yaw_inertia,
    ]
}

/// ... and in `domega/dt`: `Rs mu m g / J`.
const SPROCKET_TERM: f64 = 0.3 * 0.9 * 7938.0 * 9.81 / 33.0;

/// Parameter sets: continuous limit and sections, weight transfer on and off, a high centre
/// of mass (lift-off reachable).
pub(crate) fn param_sets() -> Vec<(Params, &'static str)> {
    let p = Params::default();
    vec![
        (p, "continuous"),
        (
            Params {
                n_sections: 10,
                ..p
            },
            "10 sections",
        ),
        (Params { n_sections: 1, ..p }, "1 section"),
        (
            Params {
                weight_transfer: false,
                ..p
            },
            "no weight transfer",
        ),
        (
            Params {
                weight_transfer: false,
                n_sections: 7,
                ..p
            },
            "7 sections, no weight transfer",
        ),
        (
            Params {
                cg_height: 3.0,
                ..p
            },
            "high centre of mass",
        ),
        (every_option(p, 0.25), "every option beyond the paper"),
        (every_option(p, -0.6), "every option, triangular load"),
        (
            Params {
                track_model: 1,
                ..every_option(p, 0.25)
            },
            "every option, shear displacement",
        ),
        (
            Params {
                track_model: 1,
                n_sections: 10,
                ..p
            },
            "shear displacement, 10 sections",
        ),
    ]
}

/// Slope, running resistance, cg offset `a`, longitudinal transfer, split mu (docs/model.md
/// section 10).
fn every_option(p: Params, a: f64) -> Params {
    Params {
        slope_angle: 0.12,
        slope_heading: 0.7,
        rolling_resistance: 0.04,
        cg_offset: a,
        longitudinal_weight_transfer: true,
        mu_right_factor: 0.8,
        ..p
    }
}

/// `(u, r)` near `(Rs omega_l - C r0, r0)` for which the left track's `u_s = u + C r - Rs
/// omega_l` is exactly 0 (found by stepping `u` and `r` by units in the last place).
fn zero_slip(p: &Params, r0: f64, omega_l: f64) -> (f64, f64) {
    let slip = |u: f64, r: f64| u + r * p.half_gauge() - omega_l * p.sprocket_radius;
    let mut r = r0;
    for _ in 0..64 {
        let mut u = omega_l * p.sprocket_radius - r * p.half_gauge();
        for _ in 0..8 {
            u = u.next_down();
        }
        for _ in 0..16 {
            if slip(u, r) == 0.0 {
                return (u, r);
            }
            u = u.next_up();
        }
        r = r.next_up();
    }
    panic!("no u with u_s = 0 near r = {r0}");
}

/// Body states: random ones and the awkward ones.
fn vehicle_states(p: &Params, rnd: &mut impl FnMut() -> f64, omega_l: f64) -> Vec<(f64, f64, f64)> {
    let mut s: Vec<(f64, f64, f64)> = (0..6)
        .map(|_| (16.0 * rnd() - 8.0, 6.0 * rnd() - 3.0, 4.0 * rnd() - 2.0))
        .collect();
    let (u0, r0) = zero_slip(p, 0.7, omega_l);
    let (u1, r1) = zero_slip(p, 0.0, omega_l);
    s.extend([
        (3.0, -0.4, 0.0),                                 // r = 0
        (4.0, 0.0, 0.6),                                  // v = 0
        (u0, 0.3, r0),                                    // u_s = 0 (left)
        (u1, 0.0, r1),                                    // u_s = 0, r = 0, v = 0
        (omega_l * p.sprocket_radius + 2e-4, 1e-4, 5e-5), // slip within eps: straight running
        (0.0, 0.0, 0.0),                                  // at rest
    ]);
    if p.track_model == 1 {
        // Without sliding anywhere the shear law's force is ~ u_s |u_s| (C1, not C2: central
        // differences are off by the second derivative's jump there).
        s.retain(|&x| x != (u1, 0.0, r1));
    }
    s
}

#[test]
fn the_vehicle_jacobian_is_exact() {
    let mut rnd = xorshift(0x9e37_79b9_7f4a_7c15);
    for (p, what) in param_sets() {
        for (ol, or) in [(20.0, 11.0), (10.0, 10.0), (-3.0, 8.0)] {
            let veh = Vehicle::new(
                p,
                Inputs {
                    omega_left: ol,
                    omega_right: or,
                },
            );
            for (u, v, r) in vehicle_states(&p, &mut rnd, ol) {
                let y = SVector::from([50.0 * rnd(), -20.0, 6.0 * rnd() - 3.0, u, v, r]);
                check_jacobian(&veh, &y, vehicle_steps(), vehicle_terms(&p), what);
            }
        }
    }
}

/// A state of `veh` whose right track's unclamped load is `fraction` of the weight: by
/// bisection on the segment from straight running (both loads W / 2) to a tight turn in which
/// the right track has lifted.
fn near_lift_off(veh: &Vehicle, fraction: f64) -> (f64, f64, f64) {
    let w = veh.params.mass * veh.params.gravity;
    let at = |s: f64| (1.4, -2.5 * s, 2.8 * s);
    let load = |s: f64| {
        let (u, v, r) = at(s);
        veh.unclamped_loads(u, v, r).1 / w - fraction
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    assert!(
        load(lo) > 0.0 && load(hi) < 0.0,
        "{} {}",
        load(lo),
        load(hi)
    );
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if load(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    at(lo)
}

#[test]
fn the_vehicle_jacobian_is_exact_next_to_and_past_lift_off() {
    let p = Params {
        cg_height: 3.0,
        ..Params::default()
    };
    for n in [0, 10] {
        let p = Params { n_sections: n, ..p };
        let veh = Vehicle::new(
            p,
            Inputs {
                omega_left: 20.0,
                omega_right: 11.0,
            },
        );
        // Not closer than 1e-4 W: the reference's steps must not cross the clamp.
        for fraction in [1e-3, 1e-4, -1e-4, -0.2] {
            let (u, v, r) = near_lift_off(&veh, fraction);
            let f = veh.forces(u, v, r);
            assert_eq!(f.lift_off, fraction < 0.0);
            let y = SVector::from([0.0, 0.0, 0.3, u, v, r]);
            check_jacobian(
                &veh,
                &y,
                vehicle_steps(),
                vehicle_terms(&p),
                "near lift-off",
            );
        }
    }
}

#[test]
fn the_torque_vehicle_jacobian_is_exact() {
    let mut rnd = xorshift(0x2545_f491_4f6c_dd1d);
    let mut steps = [VEL_STEP; N_TORQUE_STATES];
    steps[..6].copy_from_slice(&vehicle_steps());
    steps[OMEGA_L] = VEL_STEP / 0.3;
    steps[OMEGA_R] = steps[OMEGA_L];
    for (p, what) in param_sets() {
        let tv = TorqueVehicle {
            params: p,
            drive_torque: (4000.0, -2500.0),
            ..TorqueVehicle::default()
        };
        for (ol, or) in [(20.0, 11.0), (10.0, 10.0)] {
            for (u, v, r) in vehicle_states(&p, &mut rnd, ol) {
                let y = SVector::from([1.0, 2.0, 0.4, u, v, r, ol, or]);
                let mut terms = [SPROCKET_TERM; N_TORQUE_STATES];
                terms[..6].copy_from_slice(&vehicle_terms(&p));
                check_jacobian(&tv, &y, steps, terms, what);
            }
        }
    }
}

#[test]
fn the_compliant_speed_vehicle_jacobian_is_exact() {
    use super::final_drive::{FinalDrive, SpeedVehicle, N_SPEED_STATES, TWIST_L, TWIST_R};
    let mut rnd = xorshift(0x61c8_8646_80b5_83eb);
    let mut steps = [VEL_STEP; N_SPEED_STATES];
    steps[..6].copy_from_slice(&vehicle_steps());
    steps[OMEGA_L] = VEL_STEP / 0.3;
    steps[OMEGA_R] = steps[OMEGA_L];
    (steps[TWIST_L], steps[TWIST_R]) = (1e-6, 1e-6);
    let drive = FinalDrive {
        stiffness: 2e5,
        damping: 800.0,
        sprocket_inertia: 1.0,
    };
    for (p, what) in param_sets() {
        for (ol, or) in [(20.0, 11.0), (10.0, 10.0)] {
            let inputs = Inputs {
                omega_left: ol,
                omega_right: or,
            };
            let sv = SpeedVehicle {
                vehicle: Vehicle::new(p, inputs),
                drive,
            };
            for (u, v, r) in vehicle_states(&p, &mut rnd, ol) {
                let rest = [ol - 0.5, or + 0.3, 0.03, -0.01];
                let y = SVector::from_iterator([1.0, 2.0, 0.4, u, v, r].into_iter().chain(rest));
                // The sprocket rows at J_s = 1 kg.m2, not SPROCKET_TERM's 33.
                let mut terms = [33.0 * SPROCKET_TERM; N_SPEED_STATES];
                terms[..6].copy_from_slice(&vehicle_terms(&p));
                (terms[TWIST_L], terms[TWIST_R]) = (ol.abs(), or.abs());
                check_jacobian(&sv, &y, steps, terms, what);
            }
        }
    }
}

/// Drive states that are unsaturated, torque-limited and power-limited (each side).
pub(crate) fn drive_cases() -> Vec<([f64; 2], [f64; 2], &'static str)> {
    vec![
        ([20.5, 12.2], [0.05, 0.02], "unsaturated"),
        ([2.0, 1.0], [3.0, -3.0], "torque limited"),
        ([30.0, -25.0], [5.0, -5.0], "power limited"),
        ([0.0, 0.0], [0.0, 0.0], "at rest"),
    ]
}

pub(crate) const COMMAND: Command = Command {
    speed: 5.0,
    steer_ratio: 1.69,
};

/// The default drive, and one without integral action.
pub(crate) fn drive_params() -> [DriveParams; 2] {
    let p = DriveParams::default();
    [p, DriveParams { ki: 0.0, ..p }]
}

#[test]
fn the_drive_jacobians_are_exact_in_every_regime() {
    let command = COMMAND;
    for params in drive_params() {
        for (omega, integral, what) in drive_cases() {
            let sd = SpeedDrive {
                params,
                command,
                load_torque: [3000.0, -1200.0],
            };
            let y = SVector::from([omega[0], omega[1], integral[0], integral[1]]);
            let o = sd.outputs(&y);
            let limited = o.side.map(|s| s.limited);
            let power = o.side.map(|s| s.torque_bound < params.torque_limit);
            match what {
                "unsaturated" => assert_eq!(limited, [false; 2]),
                "torque limited" => assert!(limited == [true; 2] && power == [false; 2]),
                "power limited" => assert!(limited == [true; 2] && power == [true; 2]),
                _ => {}
            }
            check_jacobian(
                &sd,
                &y,
                [VEL_STEP; 4],
                [SPROCKET_TERM, SPROCKET_TERM, 30.0, 30.0],
                what,
            );
            let td = TorqueDrive {
                params,
                command,
                sprocket_speed: omega,
            };
            check_jacobian(
                &td,
                &SVector::from(integral),
                [VEL_STEP; 2],
                [30.0; 2],
                what,
            );
        }
    }
}

#[test]
fn the_monolithic_jacobian_is_exact() {
    let mut rnd = xorshift(0x1234_5678_9abc_def1);
    let mut steps = [VEL_STEP; 10];
    steps[..6].copy_from_slice(&vehicle_steps());
    for (p, what) in param_sets() {
        let m = Monolithic {
            vehicle: p,
            drive: DriveParams::default(),
            speed_command: 5.6,
            steer_ratio: 1.69,
        };
        for (omega, integral, regime) in drive_cases() {
            for (u, v, r) in vehicle_states(&p, &mut rnd, omega[0]).into_iter().take(8) {
                let y = SVector::from([
                    0.0,
                    0.0,
                    0.1,
                    u,
                    v,
                    r,
                    omega[0],
                    omega[1],
                    integral[0],
                    integral[1],
                ]);
                let mut terms = [SPROCKET_TERM; 10];
                terms[..6].copy_from_slice(&vehicle_terms(&p));
                terms[8..].copy_from_slice(&[30.0; 2]);
                check_jacobian(&m, &y, steps, terms, &format!("{what}, {regime}"));
            }
        }
    }
}

#[test]
fn the_check_rejects_the_old_central_difference_jacobian() {
    // The integrator's former Jacobian (central differences, cbrt(eps) steps) is off by more
    // than 1e-6 in straight running, where the forces bend on the 1 mm/s scale: the check
    // above is not vacuous.
    let p = Params::default();
    let veh = Vehicle::new(
        p,
        Inputs {
            omega_left: 10.0,
            omega_right: 10.0,
        },
    );
    let y = SVector::from([0.0, 0.0, 0.0, 3.0 + 2e-4, 1e-4, 5e-5]);
    let mut f0 = SVector::zeros();
    veh.rhs(0.0, &y, &mut f0);
    let (mut exact, mut old) = (SMatrix::zeros(), SMatrix::zeros());
    veh.jacobian(0.0, &y, &f0, &mut exact);
    let f = |y: &SVector<f64, 6>| veh.derivatives_and_forces(y).0;
    let vars = [3, 4, 5];
    let floor = [1e-1 * p.slip_regularization; 6];
    crate::integrator::jacobian::central_difference(f, &y, &vars, &vars, &floor, &mut old);
    let terms = vehicle_terms(&p);
    let rejected = (3..6).any(|i| {
        let row_max = exact.row(i).amax();
        (3..6).any(|j| !close(exact[(i, j)], old[(i, j)], row_max, terms[i], VEL_STEP))
    });
    assert!(rejected, "{exact} {old}");
}

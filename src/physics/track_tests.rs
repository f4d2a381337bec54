//! Tests of the track models ([`super`]).
use super::*;

const L: f64 = 1.31;
const EPS: f64 = 1e-3;

/// `(u_s, v, r, [x, y, m])` at L = 1.31 m, eps = 1e-3 m/s, made by
/// tests/reference/continuous_limit.py (mpmath): the paper's closed form at 2000 digits,
/// checked against tanh-sinh quadrature of eqs. 8-10 to 40 digits, printed as the nearest
/// f64. Chosen where a closed form cancels or over/underflows: r -> 0, u_s = 0, v >> r L,
/// subnormal and signed-zero kinematics, squares out of range, the sliding reversing at a
/// track end, and either side of the moment's quadrature limit.
#[rustfmt::skip]
#[allow(clippy::excessive_precision)] // the digits as the reference printed them
const REFERENCE: [(f64, f64, f64, [f64; 3]); 26] = [
    (0.0, 0.0, 1e-6, [0.0, 0.0, -0.0005720330388336831]),
    (0.0, 0.0, -2.8, [0.0, 0.0, 0.6549995910310679]),
    (0.01, 0.0, 1e-9, [-0.9950371902099863, 0.0, -5.6919444070645126e-8]),
    (-0.2, 0.4, 0.3, [0.521929801157952, -0.7858874557588544, -0.1503919648183114]),
    (0.0, -7.4, 2.37, [0.0, 0.9999999889186457, -4.215242036455751e-9]),
    (0.5, 1e-7, -0.001, [-0.9999968559497117, -1.9999891356884855e-7, 0.0011440620225635608]),
    (0.0001, -0.003, 0.02, [-0.015067614155754347, 0.11441855653683142, -0.6431021162036904]),
    (2.0, 3.0, -0.5, [-0.5579696893312456, -0.8277614137785198, 0.025008820812251358]),
    (0.0, 0.4, 0.3, [0.0, -0.9999103851207478, -0.00010947309404839056]),
    (-0.001, 0.0057, 0.0012, [0.17411995752214648, -0.9684188072594273, -0.007356706562116699]),
    (0.0, 0.0, 1e-318, [0.0, 0.0, -5.7203262e-316]),
    (0.0001, 3e-320, -4e-319, [-0.09950371902099892, -2.9850784e-317, 2.27678053e-316]),
    (-0.0, -0.0, -0.0, [0.0, 0.0, 0.0]),
    (0.0, -0.0, 5e-324, [0.0, 0.0, -2.826e-321]),
    (5e-324, 0.0, 0.0, [-4.94e-321, 0.0, 0.0]),
    (-3e-310, 0.0, 0.001, [2.4836644286534875e-307, 0.0, -0.41008566103103966]),
    (2.0, 1e-310, 1e-309, [-0.9999998750000234, -4.9999993750003e-311, -2.86016630914593e-310]),
    (1e-200, -1e-170, 1e-160, [-1e-197, 1e-167, -5.720333333333334e-158]),
    (0.0, 1e-300, -1e-300, [0.0, -1e-297, 5.720333333333334e-298]),
    (1e200, -3e199, 2e199, [-0.9503387046107822, 0.27935247524923296, -0.09941910218940207]),
    (-3e170, 1e175, -2e175, [0.00013731195165405917, -0.3816793892836892, 0.5595801516994989]),
    (1e140, -1e300, 1e300, [-2.816334307871165e-158, 0.7633587786259541, -0.27332061068702296]),
    (0.0, -1e300, -1.5e308, [0.0, 5.089058524173028e-9, 0.655]),
    (1.7e308, -1.7e308, 1.7e308, [-0.7173650956777142, 0.56115005882218, -0.2517696838884901]),
    (0.0, -7.72380115657886, 5.90257690964828, [0.0, 0.9988873230442369, -0.0014567291496175457]),
    (0.0, 0.051372353985189516, 0.009700870412697715, [0.0, -0.9997982599561772, -4.41180699592399e-5]),
];

/// Within 1e-14 of `want`, relative; exactly 0 where `want` is; within two units of the
/// smallest subnormal where `want` is subnormal (its own precision).
fn agrees(got: f64, want: f64) -> bool {
    if want == 0.0 {
        got == 0.0
    } else if want.abs() < f64::MIN_POSITIVE {
        (got - want).abs() <= 2.0 * f64::from_bits(1)
    } else {
        ((got - want) / want).abs() < 1e-14
    }
}

fn rel_err(got: f64, want: f64) -> f64 {
    if want == 0.0 {
        got.abs()
    } else {
        ((got - want) / want).abs()
    }
}

#[test]
fn continuous_limit_matches_high_precision_references_where_the_closed_form_cancels() {
    for &(u_s, v, r, want) in &REFERENCE {
        let c = continuous(Sliding { u_s, v, r }, L, EPS);
        for (got, want) in [c.x, c.y, c.m].into_iter().zip(want) {
            assert!(
                agrees(got, want),
                "{u_s:e} {v:e} {r:e}: {got:e} vs {want:e}"
            );
        }
    }
}

#[test]
fn both_tracks_at_once_give_the_bits_of_one_at_a_time() {
    use crate::physics::dual::Dual;
    let vals = [
        0.0, -0.0, 5e-324, 1e-310, -1e-3, 0.02, -0.3, 1.0, -2.8, 7.4, 1e200, -1.7e308,
    ];
    let mut ks: Vec<Sliding> = REFERENCE
        .iter()
        .map(|&(u_s, v, r, _)| Sliding { u_s, v, r })
        .collect();
    for &u_s in &vals {
        for &v in &vals {
            for &r in &vals {
                ks.push(Sliding { u_s, v, r });
            }
        }
    }
    let bits = |c: ForceCoefficients| [c.x, c.y, c.m].map(f64::to_bits);
    let dual = |k: Sliding| Sliding {
        u_s: Dual::<3>::variable(k.u_s, 0),
        v: Dual::variable(k.v, 1),
        r: Dual::variable(k.r, 2),
    };
    // Every state beside a few partners: each branch of the closed form beside each other.
    for (i, &a) in ks.iter().enumerate() {
        for &b in ks.iter().skip(i % 7).step_by(97) {
            let [ca, cb] = continuous_pair([a, b], L, EPS);
            assert_eq!(bits(ca), bits(continuous(a, L, EPS)), "{a:?} beside {b:?}");
            assert_eq!(bits(cb), bits(continuous(b, L, EPS)), "{b:?} beside {a:?}");
            let [da, db] = continuous_pair([dual(a), dual(b)], L, EPS);
            assert_eq!(da, continuous(dual(a), L, EPS), "{a:?} beside {b:?} (dual)");
            assert_eq!(db, continuous(dual(b), L, EPS), "{b:?} beside {a:?} (dual)");
        }
    }
}

#[test]
fn every_finite_sliding_state_gives_bounded_coefficients_in_both_models() {
    // Coulomb bounds the coefficients: |x|, |y| <= 1, |m| <= L / 2 (the moment arm).
    let mags = [
        0.0,
        5e-324,
        1e-310,
        1e-160,
        1e-3,
        1.0,
        1e7,
        1e160,
        1e308,
        f64::MAX,
    ];
    for (l, eps) in [(L, EPS), (50.0, 1e-9), (1e-3, 10.0)] {
        for &a in &mags {
            for &b in &mags {
                for &c in &mags {
                    for (u_s, v, r) in [(a, b, c), (-a, b, -c), (a, -b, c)] {
                        let k = Sliding { u_s, v, r };
                        for n in [0, 3] {
                            let f = coefficients(k, l, n, eps);
                            let ok = f.x.abs() <= 1.0 + 1e-15
                                && f.y.abs() <= 1.0 + 1e-15
                                && f.m.abs() <= 0.5 * l * (1.0 + 1e-15);
                            assert!(ok, "{k:?} L {l} eps {eps} N {n}: {f:?}");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn continuous_limit_at_zero_yaw_rate_is_the_uniform_sliding_limit() {
    // r = 0: every element slides at (u_s, v): Fx = -u_s/|V|, Fy = -v/|V|, Mz = 0.
    for (u_s, v) in [
        (0.0, 0.0),
        (0.3, 0.0),
        (0.0, -0.2),
        (1e-9, 1e-9),
        (-2.0, 0.7),
    ] {
        let c = continuous(Sliding { u_s, v, r: 0.0 }, L, EPS);
        let mag = (u_s * u_s + v * v + EPS * EPS).sqrt();
        assert_eq!(c.m, 0.0);
        assert!(rel_err(c.x, -u_s / mag) < 1e-15 && rel_err(c.y, -v / mag) < 1e-15);
        // ...and r -> 0 approaches it smoothly: Mz ~ -r L^2 A^2 / (3 |V|^3).
        let r = 1e-10;
        let c = continuous(Sliding { u_s, v, r }, L, EPS);
        let a2 = u_s * u_s + EPS * EPS;
        let slope = -L * L * a2 / (3.0 * mag.powi(3));
        assert!(rel_err(c.m / r, slope) < 1e-8, "{} vs {}", c.m / r, slope);
    }
}

#[test]
fn sections_converge_to_the_continuous_limit_at_second_order() {
    // Midpoint rule: error ~ N^-2 where the integrand is smooth on the section scale.
    let k = Sliding {
        u_s: 0.05,
        v: 0.1,
        r: 0.4,
    };
    let exact = continuous(k, L, EPS);
    let err = |n| {
        let s = sections(k, L, n, EPS);
        (s.x - exact.x).abs() + (s.y - exact.y).abs() + (s.m - exact.m).abs()
    };
    let mut rates = Vec::new();
    for n in [40, 80, 160, 320, 640] {
        rates.push((err(n) / err(2 * n)).log2());
    }
    for rate in &rates {
        assert!((1.9..2.1).contains(rate), "observed orders {rates:?}");
    }
    assert!(err(100_000) < 1e-9);
}

#[test]
fn sections_converge_where_the_sliding_direction_reverses() {
    // u_s = 0 and the slip pole on the track: the integrand has a corner of width eps/r;
    // once sections resolve it the error still falls.
    let k = Sliding {
        u_s: 0.0,
        v: 0.05,
        r: 0.5,
    };
    let exact = continuous(k, L, EPS);
    let err = |n| (sections(k, L, n, EPS).m - exact.m).abs();
    assert!(err(100) < 1e-2 && err(100_000) < 1e-7 && err(100_000) < err(1000) * 1e-2);
}

#[test]
fn the_fast_asinh_agrees_with_std() {
    for d in [
        0.0, -0.0, 1e-300, 1e-9, -3e-4, 0.5, -1.0, 7.0, 1e6, -1e149, 1e151,
    ] {
        let (got, want) = (asinh(d), d.asinh());
        assert!(rel_err(got, want) < 4e-16, "{d}: {got} vs {want}");
        assert_eq!(got.is_sign_negative(), d.is_sign_negative());
    }
    // Densely about the switch between the two logarithms and over the range in use.
    let mut worst = 0.0f64;
    for i in 1..=200_000 {
        let d = i as f64 * 5.0e-5 + 1e-9 * (i % 7) as f64;
        worst = worst.max(rel_err(asinh(d), libm::asinh(d)));
    }
    assert!(worst < 4e-16, "{worst:e}");
    // std overflows to infinity here; ln(2) + ln(MAX) is right.
    assert!(rel_err(asinh(f64::MAX), 710.475_860_073_943_9) < 1e-15);
}

#[test]
fn a_resting_track_has_finite_forces_at_the_smallest_regularisation() {
    for n in [0, 3] {
        for r in [0.0, 1e-12] {
            let c = coefficients(
                Sliding {
                    u_s: 0.0,
                    v: 0.0,
                    r,
                },
                L,
                n,
                1e-9,
            );
            assert!(
                c.x.is_finite() && c.y.is_finite() && c.m.is_finite(),
                "{c:?}"
            );
        }
    }
}

#[test]
fn forces_oppose_sliding_in_every_quadrant() {
    for (u_s, v) in [(1.0, 0.5), (-1.0, 0.5), (-1.0, -0.5), (1.0, -0.5)] {
        for n in [0, 7] {
            let c = coefficients(Sliding { u_s, v, r: 0.0 }, L, n, EPS);
            assert!(c.x * u_s < 0.0 && c.y * v < 0.0);
            assert!(
                (c.x.hypot(c.y) - 1.0).abs() < 1e-6,
                "Coulomb magnitude mu Fz"
            );
        }
    }
}

//! Merritt/Steeds/Wormell track-ground model (paper eqs. 1-10, SPEC section 2).
//!
//! Loading is uniform, so every force is proportional to `mu * Fz`: this module returns the
//! force coefficients per unit of `mu * Fz` (they depend on the kinematics alone), which is what
//! makes the weight-transfer loop solvable in closed form.

/// Track forces per unit of `mu * Fz`: `Fx = mu Fz x`, `Fy = mu Fz y`, `Mz = mu Fz m`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceCoefficients {
    /// Longitudinal force coefficient [1].
    pub x: f64,
    /// Lateral force coefficient [1].
    pub y: f64,
    /// Yaw moment about the contact-patch centre per unit load [m].
    pub m: f64,
}

/// Sliding kinematics of one track: longitudinal slip `u_s = u_t - Rs omega` (eq. 1), lateral
/// velocity `v` and yaw rate `r` of the track frame (eq. 2: `v_s(x) = v + x r`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sliding {
    pub u_s: f64,
    pub v: f64,
    pub r: f64,
}

/// `N` equal sections at `x_i = -L + (i + 1/2) 2L/N`, each with `Fz / N` (eqs. 3-10).
pub fn sections(k: Sliding, half_length: f64, n: u32, eps: f64) -> ForceCoefficients {
    let n_f = n as f64;
    let dx = 2.0 * half_length / n_f;
    let eps2 = k.u_s * k.u_s + eps * eps;
    let (mut sx, mut sy, mut sm) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let x = -half_length + (i as f64 + 0.5) * dx;
        let s = k.v + x * k.r;
        // Coulomb: the element force opposes its sliding velocity (eqs. 3-7).
        let inv = 1.0 / (eps2 + s * s).sqrt();
        sx += inv;
        sy += s * inv;
        sm += x * s * inv;
    }
    ForceCoefficients {
        x: -k.u_s * sx / n_f,
        y: -sy / n_f,
        m: -sm / n_f,
    }
}

/// `asinh` to within an ulp or two without `hypot` (std's is several times slower here):
/// `ln1p(|d| + d^2 / (1 + sqrt(1 + d^2)))`, odd, exact at 0; `ln(2|d|)` where `d^2` would overflow.
fn asinh(d: f64) -> f64 {
    let a = d.abs();
    let y = if a < 1e150 {
        (a + a * a / (1.0 + (1.0 + a * a).sqrt())).ln_1p()
    } else {
        std::f64::consts::LN_2 + a.ln()
    };
    y.copysign(d)
}

/// Gauss-Legendre 8-point nodes (positive half, on [-1, 1]) and weights.
const GL8: [(f64, f64); 4] = [
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
];

/// Below this `|r L| / sqrt(A^2 + v^2)` the moment integrand is smooth on the track's scale and
/// 8-point Gauss-Legendre is exact to round-off; above it the closed form has no cancellation.
const MOMENT_QUADRATURE_LIMIT: f64 = 0.25;

/// The continuous limit `N -> infinity` in closed form (SPEC section 2), rearranged so that no
/// term cancels as `r -> 0` or `u_s -> 0`. Against `N = 2e6` sections the coefficients agree to
/// about 1e-12 (the remaining difference is the sections' own error); see the tests.
pub fn continuous(k: Sliding, half_length: f64, eps: f64) -> ForceCoefficients {
    let l = half_length;
    let a2 = k.u_s * k.u_s + eps * eps;
    let (v, r) = (k.v, k.r);
    let h = r * l;
    let (s1, s0) = (v + h, v - h);
    let big_s1 = (a2 + s1 * s1).sqrt();
    let big_s0 = (a2 + s0 * s0).sqrt();

    // Fy: (S1 - S0) / r = 4 L v / (S1 + S0), exact.
    let y = -2.0 * v / (big_s1 + big_s0);

    // Fx: [asinh(s/A)] / r = asinh(D) / r with D = (s1 S0 - s0 S1) / A^2 (asinh difference
    // identity). q = D / r is formed without cancellation in each sign case.
    let q = if s1 * s0 > 0.0 {
        4.0 * l * v / (s1 * big_s0 + s0 * big_s1)
    } else if r != 0.0 {
        (s1 * big_s0 - s0 * big_s1) / (a2 * r)
    } else {
        2.0 * l / a2.sqrt()
    };
    let d = q * r;
    let asinh_d = asinh(d);
    let asinh_d_over_r = if d == 0.0 { q } else { q * (asinh_d / d) };
    let x = -k.u_s * asinh_d_over_r / (2.0 * l);

    // Mz = -(mu w) integral of x s / S over the track.
    let big_sv = (a2 + v * v).sqrt();
    let m = if h.abs() <= MOMENT_QUADRATURE_LIMIT * big_sv {
        -moment_integral_gl8(v, r, l, a2) / (2.0 * l)
    } else if s1 * s0 > 0.0 {
        // Both ends slide the same way: with g = s/S = sign(s) (1 - A^2 / (S (S + |s|))) the
        // unit part integrates to zero exactly, leaving (for s > 0; odd in (v, r))
        // A^2 [ asinh(s/A) / 2 + (v - s/2) / (S + s) ]_{s0}^{s1}.
        let sg = v.signum();
        let (v, s1, s0) = (sg * v, sg * s1, sg * s0);
        let t = |s: f64, big_s: f64| (v - 0.5 * s) / (big_s + s);
        let b = 0.5 * sg * asinh_d + t(s1, big_s1) - t(s0, big_s0);
        sg * a2 * b / (2.0 * l * r * r)
    } else {
        // The sliding direction reverses on the track: [ (s S - A^2 asinh(s/A)) / 2 - v S ] / r^2
        // has no cancellation here (|v| <= |r| L); the S difference is exact.
        let d_big_s = 4.0 * l * r * v / (big_s1 + big_s0);
        let bracket = 0.5 * (s1 * big_s1 - s0 * big_s0) - 0.5 * a2 * asinh_d - v * d_big_s;
        -bracket / (2.0 * l * r * r)
    };
    ForceCoefficients { x, y, m }
}

/// `integral_{-L}^{L} x g(v + x r) dx` with `g(s) = s / sqrt(A^2 + s^2)`, by 8-point
/// Gauss-Legendre on the odd part; `g(a) - g(b)` is formed without cancellation.
fn moment_integral_gl8(v: f64, r: f64, l: f64, a2: f64) -> f64 {
    let mut sum = 0.0;
    for &(t, w) in &GL8 {
        let x = l * t;
        let (a, b) = (v + x * r, v - x * r);
        let (sa, sb) = ((a2 + a * a).sqrt(), (a2 + b * b).sqrt());
        let num = if a * b > 0.0 {
            // a Sb - b Sa = A^2 (a^2 - b^2) / (a Sb + b Sa), a^2 - b^2 = 4 x r v.
            a2 * 4.0 * x * r * v / (a * sb + b * sa)
        } else {
            a * sb - b * sa
        };
        sum += w * x * num / (sa * sb);
    }
    l * sum
}

/// Either model, by section count (`0` = continuous limit).
pub fn coefficients(k: Sliding, half_length: f64, n_sections: u32, eps: f64) -> ForceCoefficients {
    if n_sections == 0 {
        continuous(k, half_length, eps)
    } else {
        sections(k, half_length, n_sections, eps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: f64 = 1.31;
    const EPS: f64 = 1e-3;

    /// `(u_s, v, r, [x, y, m])` from a 40-digit adaptive quadrature of eqs. 8-10 over a
    /// continuously loaded track (mpmath `quad`, split at the sliding-reversal point), L = 1.31 m,
    /// eps = 1e-3 m/s. Chosen where the paper's closed form cancels: r -> 0, u_s = 0, v >> r L.
    #[rustfmt::skip]
    #[allow(clippy::excessive_precision)] // the digits as the quadrature printed them
    const REFERENCE: [(f64, f64, f64, [f64; 3]); 10] = [
        (0.0, 0.0, 1e-6, [0.0, 0.0, -5.7203303883368308e-4]),
        (0.0, 0.0, -2.8, [0.0, 0.0, 6.5499959103106784e-1]),
        (0.01, 0.0, 1e-9, [-9.9503719020998632e-1, 0.0, -5.6919444070645122e-8]),
        (-0.2, 0.4, 0.3, [5.2192980115795194e-1, -7.8588745575885442e-1, -1.5039196481831141e-1]),
        (0.0, -7.4, 2.37, [0.0, 9.9999998891864574e-1, -4.2152420364557503e-9]),
        (0.5, 1e-7, -1e-3, [-9.9999685594971163e-1, -1.9999891356884856e-7, 1.1440620225635607e-3]),
        (1e-4, -0.003, 0.02, [-1.5067614155754347e-2, 1.1441855653683142e-1, -6.4310211620369032e-1]),
        (2.0, 3.0, -0.5, [-5.5796968933124554e-1, -8.2776141377851972e-1, 2.5008820812251354e-2]),
        (0.0, 0.4, 0.3, [0.0, -9.9991038512074786e-1, -1.094730940483909e-4]),
        (-1e-3, 0.0057, 0.0012, [1.741199575221465e-1, -9.6841880725942729e-1, -7.3567065621166997e-3]),
    ];

    fn rel_err(got: f64, want: f64) -> f64 {
        if want == 0.0 {
            got.abs()
        } else {
            ((got - want) / want).abs()
        }
    }

    #[test]
    fn continuous_limit_matches_high_precision_quadrature_where_the_closed_form_cancels() {
        for &(u_s, v, r, want) in &REFERENCE {
            let c = continuous(Sliding { u_s, v, r }, L, EPS);
            for (got, want) in [c.x, c.y, c.m].into_iter().zip(want) {
                assert!(
                    rel_err(got, want) < 1e-13,
                    "{u_s} {v} {r}: {got:e} vs {want:e}"
                );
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
}

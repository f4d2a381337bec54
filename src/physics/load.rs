//! Track forces under a load that is not uniform (docs/model.md section 10):
//! linear along the track, `p(x) = (Fz / 2L) (1 + 3 x_p x / L^2)`, while the centre of pressure
//! `x_p` is within `L / 3` of the patch centre, and triangular over the part still in contact
//! beyond (the light end lifts). Coefficients are per unit of `mu Fz`, about the patch centre,
//! and the sliding `Sliding::v` is the patch centre's.
//!
//! In the linear range the coefficients are `c0 + x_p c1` ([`linear_parts`]): `c0` the uniform
//! load's and `c1` from the first moments of the same integrands, which is what lets the
//! longitudinal load-transfer loop be solved as a quadratic (vehicle.rs).
use super::dual::Real;
use super::track::{
    continuous_pair, continuous_scaled, continuous_scaled_pair, ldexp, moment_by_quadrature,
    velocity_exponent, ForceCoefficients, Scaled, Sliding, GL12,
};

/// `a + b z`, field by field.
pub fn affine<T: Real>(
    a: ForceCoefficients<T>,
    b: ForceCoefficients<T>,
    z: T,
) -> ForceCoefficients<T> {
    ForceCoefficients {
        x: a.x + b.x * z,
        y: a.y + b.y * z,
        m: a.m + b.m * z,
    }
}

/// The first moments of the continuous limit, `t = x / L` on `[-1, 1]`:
/// `x = -(u_s / 2) integral t / S dt`, `y = -(1/2) integral t g dt` (which is `c0.m / L`,
/// `c0 = continuous(k, L, eps)`), `m = -(L / 2) integral t^2 g dt`, with `g = s / S`,
/// `s = v + t r L`, `S = sqrt(u_s^2 + eps^2 + s^2)`.
///
/// Written like [`continuous`]: on scaled velocities; where `|r L| <= 0.35 sqrt(A^2 + v^2)`
/// 12-point Gauss-Legendre on the parts odd and even in `t`, formed so that `v` and `r` factor
/// out (exact at `r = 0`, a subnormal `v` or `r` keeps its digits); beyond, closed forms in which
/// `v` factors out and no term is larger than the result by more than the track's own ratios.
/// `c0` and `sc` are [`super::track::continuous`]'s result and kinematics
/// ([`continuous_scaled`]).
pub(super) fn first_moments<T: Real>(
    k: Sliding<T>,
    half_length: f64,
    c0: &ForceCoefficients<T>,
    sc: &Scaled<T>,
) -> ForceCoefficients<T> {
    let Scaled {
        e,
        l,
        v,
        h,
        a2,
        big_s1,
        big_s0,
        delta,
        ..
    } = *sc;
    let (x, m) = if moment_by_quadrature(v, h, a2) {
        // With a = v + t h, b = v - t h: 1/S(a) - 1/S(b) = -4 v t h / (Sa Sb (Sa + Sb)) and
        // g(a) + g(b) = v ((Sa + Sb)^2 - 4 t^2 h^2) / ((Sa + Sb) Sa Sb) (both exact).
        let (mut qx, mut qm) = (T::cst(0.0), T::cst(0.0));
        for &(t, w) in &GL12 {
            let (a, b) = (v + h * t, v - h * t);
            let (sa, sb) = ((a2 + a * a).sqrt(), (a2 + b * b).sqrt());
            let (s, th) = (sa + sb, h * t);
            let prod = sa * sb * s;
            qx += T::cst(w * t * t) / prod;
            qm += (s * s - th * 4.0 * th) * (w * t * t) / prod;
        }
        // x = 2 u_s v h qx with h = r L; m = -(L/2) v qm.
        let x = (k.u_s * ldexp(v * qx * 2.0, -e)) * (k.r * ldexp(T::cst(l), -e));
        (x, k.v * ldexp(qm, -e) * (-0.5 * l))
    } else {
        // integral t / S dt = ([S] - v delta) / h^2 = v (4 h / T - delta) / h^2, T = S1 + S0.
        let t = big_s1 + big_s0;
        let x = -k.u_s * ldexp(v * (h * 4.0 / t - delta) / (h * h) * 0.5, -e);
        // integral t^2 g dt = v J / h^3 with
        // J = (2 h / 3T) (N / (h^2 + v^2 + S1 S0) - 5 A^2) + A^2 delta,
        // N = 4 h^2 v^2 - A^2 (A^2 + 2 (h^2 + v^2)): the h^4 terms of the antiderivative
        // cancelled by hand (4 (h^2 + v^2 - 2A^2) - T^2 = 2 (h^2 + v^2 - S1 S0 - 5 A^2)).
        let (h2, v2) = (h * h, v * v);
        let n = h2 * v2 * 4.0 - a2 * (a2 + (h2 + v2) * 2.0);
        let j = h * 2.0 / (t * 3.0) * (n / (h2 + v2 + big_s1 * big_s0) - a2 * 5.0) + a2 * delta;
        (x, v * j / (h2 * h) * (-0.5 * l))
    };
    ForceCoefficients {
        x,
        y: c0.m / half_length,
        m,
    }
}

/// Sums over `n` equal sections (centres `x_i`, width `dx`) of the element forces per unit of
/// `mu`, each weighted by `weights(x_i, dx)` (`K` weightings at once): on velocities scaled
/// like [`super::track::sections`].
pub fn weighted_sections<T: Real, const K: usize>(
    k: Sliding<T>,
    half_length: f64,
    n: u32,
    eps: f64,
    weights: impl Fn(f64, f64) -> [T; K],
) -> [ForceCoefficients<T>; K] {
    let e = velocity_exponent(k, half_length, eps);
    let (u, v, r) = (ldexp(k.u_s, -e), ldexp(k.v, -e), ldexp(k.r, -e));
    let a_eps = ldexp(T::cst(eps), -e);
    let eps2 = u * u + a_eps * a_eps;
    let dx = 2.0 * half_length / n as f64;
    let zero = T::cst(0.0);
    // Per weighting: sum w / |V_s| (scaled, and unscaled where eps2 + s^2 underflows), sum w g,
    // sum w g x.
    let mut sums = [[zero; 4]; K];
    for i in 0..n {
        let x = -half_length + (i as f64 + 0.5) * dx;
        let s = v + r * x;
        let d = eps2 + s * s;
        let (inv, inv_unscaled, g) = if d.re() >= f64::MIN_POSITIVE {
            let inv = T::cst(1.0) / d.sqrt();
            (inv, zero, s * inv)
        } else {
            let unscaled = T::cst(1.0) / k.u_s.hypot(T::cst(eps)).hypot(ldexp(s, e));
            (zero, unscaled, s / u.hypot(a_eps).hypot(s))
        };
        for (sum, w) in sums.iter_mut().zip(weights(x, dx)) {
            sum[0] += w * inv;
            sum[1] += w * inv_unscaled;
            sum[2] += w * g;
            sum[3] += w * g * x;
        }
    }
    sums.map(|[inv, inv_unscaled, g, gx]| ForceCoefficients {
        x: -k.u_s * (ldexp(inv, -e) + inv_unscaled),
        y: -g,
        m: -gx,
    })
}

/// `(c0, c1)` with the coefficients `c0 + x_p c1` while `|x_p| <= L / 3` (sections when
/// `n > 0`, else the continuous limit).
pub fn linear_parts<T: Real>(
    k: Sliding<T>,
    half_length: f64,
    n: u32,
    eps: f64,
) -> (ForceCoefficients<T>, ForceCoefficients<T>) {
    let l = half_length;
    if n == 0 {
        let (c0, sc) = continuous_scaled(k, l, eps);
        continuous_linear_parts(k, l, c0, &sc)
    } else {
        // A section carries the integral of the linear density over it: p(x_i) dx.
        let [c0, c1] = weighted_sections(k, l, n, eps, |x, dx| {
            let w = dx / (2.0 * l);
            [T::cst(w), T::cst(w * 3.0 * x / (l * l))]
        });
        (c0, c1)
    }
}

/// [`linear_parts`] of both tracks; in the continuous limit their closed forms interleaved
/// ([`continuous_pair`]: the same bits, in about two thirds of the time).
pub fn linear_parts_pair<T: Real>(
    k: [Sliding<T>; 2],
    half_length: f64,
    n: u32,
    eps: f64,
) -> [(ForceCoefficients<T>, ForceCoefficients<T>); 2] {
    if n != 0 {
        return k.map(|k| linear_parts(k, half_length, n, eps));
    }
    let both = continuous_scaled_pair(k, half_length, eps);
    [0, 1].map(|i| continuous_linear_parts(k[i], half_length, both[i].0, &both[i].1))
}

/// The continuous limit's `(c0, c1)` of [`linear_parts`] from its closed form `(c0, sc)`.
fn continuous_linear_parts<T: Real>(
    k: Sliding<T>,
    l: f64,
    c0: ForceCoefficients<T>,
    sc: &Scaled<T>,
) -> (ForceCoefficients<T>, ForceCoefficients<T>) {
    let f1 = first_moments(k, l, &c0, sc);
    let s = 3.0 / l;
    (
        c0,
        ForceCoefficients {
            x: f1.x * s,
            y: f1.y * s,
            m: f1.m * s,
        },
    )
}

/// [`coefficients`] of both tracks at one centre of pressure `x_p`, the continuous limit's
/// uniform and linear loads by [`continuous_pair`] and [`linear_parts_pair`] (the same bits).
pub fn coefficients_pair<T: Real>(
    k: [Sliding<T>; 2],
    half_length: f64,
    n: u32,
    eps: f64,
    x_p: T,
) -> [ForceCoefficients<T>; 2] {
    let l = half_length;
    if n != 0 {
        return k.map(|k| coefficients(k, l, n, eps, x_p));
    }
    if x_p == T::cst(0.0) {
        return continuous_pair(k, l, eps);
    }
    if x_p.abs().re() <= l / 3.0 {
        return linear_parts_pair(k, l, 0, eps).map(|(c0, c1)| affine(c0, c1, x_p));
    }
    let (front, x0, x1) = triangular_contact(x_p, l);
    let sub = k.map(|k| contact_sliding(k, x0, x1));
    let both = continuous_scaled_pair(sub, 1.0, eps);
    [0, 1].map(|i| triangular_continuous(sub[i], &both[i].0, &both[i].1, front, x0, x1))
}

/// The uniform load's coefficients (`linear_parts(..).0` alone).
fn linear_parts_uniform<T: Real>(
    k: Sliding<T>,
    half_length: f64,
    n: u32,
    eps: f64,
) -> ForceCoefficients<T> {
    if n == 0 {
        continuous_scaled(k, half_length, eps).0
    } else {
        let w = 1.0 / n as f64;
        let [c0] = weighted_sections(k, half_length, n, eps, |_, _| [T::cst(w)]);
        c0
    }
}

/// The coefficients with the centre of pressure at `x_p` (held within the patch): linear load
/// while `|x_p| <= L / 3`, triangular beyond.
pub fn coefficients<T: Real>(
    k: Sliding<T>,
    half_length: f64,
    n: u32,
    eps: f64,
    x_p: T,
) -> ForceCoefficients<T> {
    let l = half_length;
    if x_p == T::cst(0.0) {
        // The uniform load (no offset, no transfer): no first moments needed.
        return linear_parts_uniform(k, l, n, eps);
    }
    if x_p.abs().re() <= l / 3.0 {
        let (c0, c1) = linear_parts(k, l, n, eps);
        return affine(c0, c1, x_p);
    }
    let (front, x0, x1) = triangular_contact(x_p, l);
    if n > 0 {
        // Each section carries the exact integral of the triangular density over it.
        let [c] = weighted_sections(k, l, n, eps, |x, dx| {
            [triangular_section_weight(x, dx, x0, x1, front, l)]
        });
        return c;
    }
    let sub = contact_sliding(k, x0, x1);
    let (c0, sc) = continuous_scaled(sub, 1.0, eps);
    triangular_continuous(sub, &c0, &sc, front, x0, x1)
}

/// The continuous limit on the contact `[x0, x1]` is the linear family at its end
/// (`x_p' = +-l'/3`) in the contact's own coordinate (centre `c`, half-length `l'`), by
/// homogeneity at half-length 1 with `r l'`: the sliding it is evaluated on.
fn contact_sliding<T: Real>(k: Sliding<T>, x0: T, x1: T) -> Sliding<T> {
    let (c, half) = ((x0 + x1) * 0.5, (x1 - x0) * 0.5);
    Sliding {
        u_s: k.u_s,
        v: k.v + k.r * c,
        r: k.r * half,
    }
}

/// The triangular load's coefficients from the closed form `(c0, sc)` on [`contact_sliding`].
fn triangular_continuous<T: Real>(
    sub: Sliding<T>,
    c0: &ForceCoefficients<T>,
    sc: &Scaled<T>,
    front: bool,
    x0: T,
    x1: T,
) -> ForceCoefficients<T> {
    let (c, half) = ((x0 + x1) * 0.5, (x1 - x0) * 0.5);
    let f1 = first_moments(sub, 1.0, c0, sc);
    let side = if front { 1.0 } else { -1.0 };
    let f = affine(*c0, f1, T::cst(side));
    ForceCoefficients {
        x: f.x,
        y: f.y,
        // About the contact's centre, then about the patch centre.
        m: f.m * half + c * f.y,
    }
}

/// Beyond `|x_p| = L / 3`: whether the heavy end is the front, and the contact `[x0, x1]`
/// (zero load at the light end, `3 x_p -+ 2L`).
pub(super) fn triangular_contact<T: Real>(x_p: T, l: f64) -> (bool, T, T) {
    // A point load at the very end has no extent to integrate over: keep a sliver.
    let lim = l * (1.0 - 1e-12);
    let x_p = x_p.clamp(T::cst(-lim), T::cst(lim));
    let front = x_p.re() > 0.0;
    let (x0, x1) = if front {
        (x_p * 3.0 - 2.0 * l, T::cst(l))
    } else {
        (T::cst(-l), x_p * 3.0 + 2.0 * l)
    };
    (front, x0, x1)
}

/// The integral of the triangular load density (contact `[x0, x1]`, zero at the light end,
/// heavy end at `+L` when `front`) over the section of width `dx` centred at `x`.
pub(super) fn triangular_section_weight<T: Real>(
    x: f64,
    dx: f64,
    x0: T,
    x1: T,
    front: bool,
    l: f64,
) -> T {
    let len = x1 - x0;
    let (lo, hi) = (x - 0.5 * dx, x + 0.5 * dx);
    if front {
        if hi <= x0.re() {
            T::cst(0.0)
        } else {
            let lo = if lo > x0.re() {
                T::cst(lo) - x0
            } else {
                T::cst(0.0)
            };
            // The last section ends at L itself: its rounded edge against a short
            // contact would not carry the whole load.
            let hi = if hi < l - 0.25 * dx {
                T::cst(hi) - x0
            } else {
                len
            };
            (hi * hi - lo * lo) / (len * len)
        }
    } else if lo >= x1.re() {
        T::cst(0.0)
    } else {
        let hi = if hi < x1.re() { x1 - hi } else { T::cst(0.0) };
        let lo = if lo > 0.25 * dx - l { x1 - lo } else { len };
        (lo * lo - hi * hi) / (len * len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::track::sections;

    const L: f64 = 1.31;
    const EPS: f64 = 1e-3;

    /// `(u_s, v, r, [x1, m1])` at L = 1.31 m, eps = 1e-3 m/s, made by
    /// tests/reference/first_moments.py (mpmath: closed forms at 2000 digits, checked against
    /// quadrature), printed as the nearest f64.
    #[rustfmt::skip]
    #[allow(clippy::excessive_precision)]
    const REFERENCE: &[(f64, f64, f64, [f64; 2])] = &[
        (0.0, 0.0, 1e-06, [0.0, 0.0]),
        (0.0, 0.0, -2.8, [0.0, 0.0]),
        (0.01, 0.0, 1e-09, [0.0, 0.0]),
        (-0.2, 0.4, 0.3, [-0.1312835351435366, -0.2994734174921166]),
        (0.0, -7.4, 2.37, [0.0, 0.43666666108932406]),
        (0.5, 1e-07, -0.001, [-1.7466453960562043e-10, -8.733261913189292e-08]),
        (0.0001, -0.003, 0.02, [-0.0012885872829610648, 0.001304829477311727]),
        (2.0, 3.0, -0.5, [-0.028070596086560557, -0.359947947320717]),
        (0.0, 0.4, 0.3, [0.0, -0.43656119512537606]),
        (-0.001, 0.0057, 0.0012, [-0.01530849275878356, -0.4221022615380363]),
        (0.0, 0.0, 1e-318, [0.0, 0.0]),
        (0.0001, 3e-320, -4e-319, [-0.0, -1.303484e-317]),
        (-0.0, -0.0, -0.0, [0.0, 0.0]),
        (0.0, -0.0, 5e-324, [0.0, 0.0]),
        (5e-324, 0.0, 0.0, [0.0, 0.0]),
        (-3e-310, 0.0, 0.001, [0.0, 0.0]),
        (2.0, 1e-310, 1e-309, [0.0, -2.183333060417e-311]),
        (1e-200, -1e-170, 1e-160, [-0.0, 4.366666666666667e-168]),
        (0.0, 1e-300, -1e-300, [0.0, -4.3666666666666666e-298]),
        (1e+200, -3e+199, 2e+199, [-0.02194326768702937, 0.1192356953962054]),
        (-3e+170, 1e+175, -2e+175, [4.803876716623989e-05, -0.024279860086046743]),
        (1e+140, -1e+300, 1e+300, [-2.1440463512098513e-158, 0.19423887496843617]),
        (0.0, -1e+300, -1.5e+308, [0.0, 5.755225924990702e-26]),
        (1.7e+308, -1.7e+308, 1.7e+308, [-0.11924811973704896, 0.19640720658494437]),
        (0.0, -7.72380115657886, 5.90257690964828, [0.0, 0.43521080348706714]),
        (0.0, 0.051372353985189516, 0.009700870412697715, [0.0, -0.4365741470075055]),
        (0.3, 0.2, 1e-07, [5.5896067125293495e-08, -0.24221815407850344]),
        (0.01, -0.05, 2.0, [-0.00038286998343462435, 4.96840883130355e-06]),
        (0.001, 0.0001, 1.5, [1.7947209763134846e-07, -2.3935368238966566e-10]),
        (0.05, 0.1, 0.4, [0.036985908986396296, -0.0076175542521131874]),
        (0.0001, 0.5, -3.0, [-2.5757393272640172e-05, -0.0008993406776774748]),
        (0.2, -1e-12, 0.8, [-2.5059856123905377e-13, 6.265120655077119e-14]),
        (0.2, 1e-09, 0.001, [1.0915835829884935e-11, -2.1832217451561366e-09]),
        (-0.7, 0.3, 0.0791, [-0.016219979817400764, -0.169615433676938]),
        (0.0, 1e-06, 300.0, [0.0, -2.7138866561668754e-19]),
        (0.002, -0.4, 0.2, [-0.001503321122733823, 0.43664961333948277]),
    ];

    /// Within `tol` of `want`, relative; 0 where `want` is; within two units of the smallest
    /// subnormal where `want` is subnormal.
    fn agrees(got: f64, want: f64, tol: f64) -> bool {
        if want == 0.0 {
            got == 0.0
        } else if want.abs() < f64::MIN_POSITIVE {
            (got - want).abs() <= 2.0 * f64::from_bits(1)
        } else {
            ((got - want) / want).abs() < tol
        }
    }

    #[test]
    fn first_moments_match_high_precision_references_for_every_yaw_rate() {
        let mut worst = 0.0f64;
        for &(u_s, v, r, [x1, m1]) in REFERENCE {
            let k = Sliding { u_s, v, r };
            let (c0, sc) = continuous_scaled(k, L, EPS);
            let f = first_moments(k, L, &c0, &sc);
            for (got, want) in [(f.x, x1), (f.m, m1)] {
                assert!(
                    agrees(got, want, 1e-13),
                    "{u_s:e} {v:e} {r:e}: {got:e} vs {want:e}"
                );
                if want.abs() >= f64::MIN_POSITIVE {
                    worst = worst.max(((got - want) / want).abs());
                }
            }
            assert_eq!(f.y, c0.m / L);
        }
        eprintln!("first moments: worst relative error {worst:e}");
    }

    #[test]
    fn the_linear_load_converges_from_sections_at_second_order() {
        for (u_s, v, r) in [(0.05, 0.1, 0.4), (-0.3, 0.02, -0.9), (0.2, 0.5, 1e-9)] {
            let k = Sliding { u_s, v, r };
            for x_p in [0.3, -0.2, L / 3.0] {
                let exact = coefficients(k, L, 0, EPS, x_p);
                let err = |n| {
                    let s = coefficients(k, L, n, EPS, x_p);
                    (s.x - exact.x).abs() + (s.y - exact.y).abs() + (s.m - exact.m).abs()
                };
                let (e1, e2) = (err(400), err(800));
                assert!(
                    e2 < 1e-6 && (e1 / e2 > 3.5 || e2 < 1e-13),
                    "{k:?} {x_p}: {e1:e} {e2:e}"
                );
            }
        }
    }

    #[test]
    fn a_uniform_load_gives_the_papers_coefficients() {
        let k = Sliding {
            u_s: 0.05,
            v: 0.1,
            r: 0.4,
        };
        for n in [0, 7] {
            let c = coefficients(k, L, n, EPS, 0.0);
            let paper = crate::physics::track::coefficients(k, L, n, EPS);
            for (a, b) in [(c.x, paper.x), (c.y, paper.y), (c.m, paper.m)] {
                assert!((a - b).abs() < 1e-15, "{n}: {a} vs {b}");
            }
        }
        // And the sections' uniform part is the paper's sections to rounding.
        let (c0, _) = linear_parts(k, L, 9, EPS);
        assert!((c0.m - sections(k, L, 9, EPS).m).abs() < 1e-16);
    }

    #[test]
    fn the_triangular_load_joins_the_linear_one_and_converges_from_sections() {
        for (u_s, v, r) in [(0.05, 0.1, 0.4), (0.0, -0.3, 1.1), (0.4, 0.0, 0.0)] {
            let k = Sliding { u_s, v, r };
            for n in [0, 2000] {
                let at = |x_p: f64| coefficients(k, L, n, EPS, x_p);
                let (lin, tri) = (at(L / 3.0), at((L / 3.0).next_up()));
                let (lin_b, tri_b) = (at(-L / 3.0), at((-L / 3.0).next_down()));
                for (a, b) in [(lin, tri), (lin_b, tri_b)] {
                    assert!((a.x - b.x).abs() + (a.y - b.y).abs() + (a.m - b.m).abs() < 1e-12);
                }
            }
            for x_p in [0.6, -0.9, 1.3] {
                let exact = coefficients(k, L, 0, EPS, x_p);
                let s = coefficients(k, L, 20000, EPS, x_p);
                let e = (s.x - exact.x).abs() + (s.y - exact.y).abs() + (s.m - exact.m).abs();
                assert!(e < 1e-5, "{k:?} {x_p}: {e:e}");
            }
        }
    }

    #[test]
    fn coefficients_stay_bounded_and_finite_for_every_load_and_sliding() {
        let mags = [0.0, 5e-324, 1e-310, 1e-3, 1.0, 1e7, 1e300];
        for &a in &mags {
            for &b in &mags {
                for &c in &mags {
                    for (u_s, v, r) in [(a, b, c), (-a, b, -c), (a, -b, c)] {
                        for x_p in [0.0, 0.2, -0.43, 0.9, -L, L] {
                            for n in [0, 5] {
                                let f = coefficients(Sliding { u_s, v, r }, L, n, EPS, x_p);
                                let ok = f.x.abs() <= 1.0 + 1e-12
                                    && f.y.abs() <= 1.0 + 1e-12
                                    && f.m.abs() <= L * (1.0 + 1e-12);
                                assert!(ok, "{u_s:e} {v:e} {r:e} {x_p} {n}: {f:?}");
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn both_tracks_at_once_give_the_bits_of_one_at_a_time() {
        let vals = [
            0.0, -0.0, 5e-324, 1e-310, -1e-3, 0.3, -1.0, 2.8, 1e200, -1.7e308,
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
        for (i, &a) in ks.iter().enumerate() {
            for &b in ks.iter().skip(i % 5).step_by(61) {
                for n in [0, 4] {
                    let pair = linear_parts_pair([a, b], L, n, EPS);
                    for (got, k) in pair.into_iter().zip([a, b]) {
                        let one = linear_parts(k, L, n, EPS);
                        assert_eq!(bits(got.0), bits(one.0), "{k:?} {n}");
                        assert_eq!(bits(got.1), bits(one.1), "{k:?} {n}");
                    }
                    // Uniform, linear and triangular loads.
                    for x_p in [0.0, 0.25, -0.4, 0.9] {
                        let pair = coefficients_pair([a, b], L, n, EPS, x_p);
                        for (got, k) in pair.into_iter().zip([a, b]) {
                            let one = coefficients(k, L, n, EPS, x_p);
                            assert_eq!(bits(got), bits(one), "{k:?} {n} {x_p}");
                        }
                    }
                }
            }
        }
    }
}

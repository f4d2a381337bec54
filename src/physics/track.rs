//! Merritt/Steeds/Wormell track-ground model (paper eqs. 1-10; docs/model.md, "Track-ground
//! forces").
//!
//! Loading is uniform, so every force is proportional to `mu * Fz`: this module returns the
//! force coefficients per unit of `mu * Fz` (they depend on the kinematics alone), which is what
//! makes the weight-transfer loop solvable in closed form.
//!
//! Written over a scalar [`Real`]: on `f64` the forces, on a [`super::dual::Dual`] their exact
//! derivatives too. Branches and scale exponents come from the value part; the power-of-two
//! scaling scales both parts.
use super::dual::Real;
use super::log1p::{ln_1p, ln_at_least_1};

/// Track forces per unit of `mu * Fz`: `Fx = mu Fz x`, `Fy = mu Fz y`, `Mz = mu Fz m`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceCoefficients<T = f64> {
    /// Longitudinal force coefficient [1].
    pub x: T,
    /// Lateral force coefficient [1].
    pub y: T,
    /// Yaw moment about the contact-patch centre per unit load [m].
    pub m: T,
}

/// Sliding kinematics of one track: longitudinal slip `u_s = u_t - Rs omega` (eq. 1), lateral
/// velocity `v` and yaw rate `r` of the track frame (eq. 2: `v_s(x) = v + x r`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sliding<T = f64> {
    pub u_s: T,
    pub v: T,
    pub r: T,
}

/// `N` equal sections at `x_i = -L + (i + 1/2) 2L/N`, each with `Fz / N` (eqs. 3-10). Evaluated
/// on velocities scaled like [`continuous`] (bit for bit the unscaled sums wherever those
/// neither under- nor overflow).
// Out of line: the f64 code then costs what code written for f64 alone does (callgrind: 1007
// instructions per continuous-limit rhs against 1006; 1420 against 1409 at N = 10).
#[inline(never)]
pub fn sections<T: Real>(
    k: Sliding<T>,
    half_length: f64,
    n: u32,
    eps: f64,
) -> ForceCoefficients<T> {
    let e = velocity_exponent(k, half_length, eps);
    let (u, v, r) = (ldexp(k.u_s, -e), ldexp(k.v, -e), ldexp(k.r, -e));
    let a_eps = ldexp(eps, -e);
    let n_f = n as f64;
    let dx = 2.0 * half_length / n_f;
    let eps2 = u * u + a_eps * a_eps;
    let zero = T::cst(0.0);
    let (mut sx, mut sy, mut sm) = (zero, zero, zero);
    // 1 / |V_s| in m/s of elements sliding below the scale's resolution (eps2 + s^2 underflows:
    // only where eps is some 1e-150 of the largest velocity).
    let mut sx_unscaled = zero;
    for i in 0..n {
        let x = -half_length + (i as f64 + 0.5) * dx;
        let s = v + r * x;
        // Coulomb: the element force opposes its sliding velocity (eqs. 3-7).
        let d = eps2 + s * s;
        // inv = 1 / |V_s| and g = s / |V_s|.
        let (inv, g) = if d.re() >= f64::MIN_POSITIVE {
            let inv = T::cst(1.0) / d.sqrt();
            (inv, s * inv)
        } else {
            sx_unscaled += T::cst(1.0) / k.u_s.hypot(T::cst(eps)).hypot(ldexp(s, e));
            (zero, s / u.hypot(T::cst(a_eps)).hypot(s))
        };
        sx += inv;
        sy += g;
        sm += g * x;
    }
    ForceCoefficients {
        x: -k.u_s * (ldexp(sx, -e) + sx_unscaled) / n_f,
        y: -sy / n_f,
        m: -sm / n_f,
    }
}

/// `asinh` to within an ulp or two without `hypot` (std's is several times slower here):
/// `ln1p(|d| + d^2 / (1 + sqrt(1 + d^2)))` below `|d| = 2`, `ln(|d| + sqrt(1 + d^2))` from there
/// (musl's split), odd, exact at 0; `ln(2|d|)` where `d^2` would overflow. Both logarithms are
/// `log1p`'s, a third of the `libm` crate's latency here.
/// A dual's tangent is `d' / sqrt(1 + d^2)` (`d' / |d|` where `d^2` would overflow).
pub(super) fn asinh<T: Real>(d: T) -> T {
    let x = d.re();
    d.chain(asinh_f64(x), || {
        let a = x.abs();
        if a < 1e150 {
            1.0 / (1.0 + a * a).sqrt()
        } else {
            1.0 / a
        }
    })
}

fn asinh_f64(d: f64) -> f64 {
    let a = d.abs();
    let y = if a < 2.0 {
        ln_1p(a + a * a / (1.0 + (1.0 + a * a).sqrt()))
    } else if a < 1e150 {
        ln_at_least_1(a + (1.0 + a * a).sqrt())
    } else {
        std::f64::consts::LN_2 + a.ln()
    };
    y.copysign(d)
}

/// Gauss-Legendre 12-point nodes (positive half, on [-1, 1]) and weights.
pub(super) const GL12: [(f64, f64); 6] = [
    (0.125_233_408_511_468_9, 0.249_147_045_813_402_77),
    (0.367_831_498_998_180_2, 0.233_492_536_538_354_8),
    (0.587_317_954_286_617_5, 0.203_167_426_723_065_92),
    (0.769_902_674_194_304_7, 0.160_078_328_543_346_22),
    (0.904_117_256_370_474_9, 0.106_939_325_995_318_43),
    (0.981_560_634_246_719_2, 0.047_175_336_386_511_83),
];

/// Below this `|r L| / sqrt(A^2 + v^2)` the moment integrand is smooth on the track's scale and
/// 12-point Gauss-Legendre is exact to round-off (measured: within 3e-15 of a 40-digit
/// reference up to 0.35, where 8 points give 1e-9); above it the closed form loses at most a
/// factor of about 30 to cancellation (within 7e-15 at 0.35).
pub(super) const MOMENT_QUADRATURE_LIMIT: f64 = 0.35;

/// Whether `|h| <= MOMENT_QUADRATURE_LIMIT sqrt(A^2 + v^2)` (scaled velocities, `A^2 = a2`),
/// compared in squares: the square root is not needed beside it.
pub(super) fn moment_by_quadrature<T: Real>(v: T, h: T, a2: T) -> bool {
    let (v, h) = (v.re(), h.re());
    h * h <= MOMENT_QUADRATURE_LIMIT * MOMENT_QUADRATURE_LIMIT * (a2.re() + v * v)
}

/// `x 2^n`, exact unless the result is subnormal; `n` may lie outside the exponent range.
/// Both parts of a dual are scaled.
pub(super) fn ldexp<T: Real>(x: T, n: i32) -> T {
    // 2^k for k in [-1022, 1023], built from its exponent bits.
    let pow2 = |k: i32| f64::from_bits(((k + 1023) as u64) << 52);
    let n = n.clamp(-2044, 2046);
    if (-1022..=1023).contains(&n) {
        x * pow2(n)
    } else {
        x * pow2(n / 2) * pow2(n - n / 2)
    }
}

/// `floor(log2 |x|)` for a normal `x`; -1023 for zero and subnormals (only compared, as a scale).
fn exponent(x: f64) -> i32 {
    ((x.to_bits() >> 52) & 0x7ff) as i32 - 1023
}

/// The exponent `e` of the velocity unit `2^e` that brings the largest of `|u_s|, eps, |v|,
/// |r| L` into [1/2, 2) (`eps > 0`, `L > 0` normal), from the value parts.
pub(super) fn velocity_exponent<T: Real>(k: Sliding<T>, half_length: f64, eps: f64) -> i32 {
    let (u_s, v, r) = (k.u_s.re(), k.v.re(), k.r.re());
    let big = exponent(u_s.abs().max(eps).max(v.abs()));
    if r == 0.0 {
        big
    } else {
        // |r| L < 2^(e_r + e_l + 2).
        big.max(exponent(r) + exponent(half_length) + 1)
    }
}

/// The scaled kinematics of the continuous limit ([`continuous`]): the velocity unit `2^e`,
/// `v`, `h = r L`, `A^2`, the end slidings `s1, s0` and their `S`, and the asinh difference
/// `delta` with `p = delta / h` (the integral of `1 / S` over the track).
#[derive(Clone, Copy)]
pub(super) struct Scaled<T> {
    pub e: i32,
    pub l: f64,
    pub v: T,
    pub h: T,
    pub a2: T,
    pub s1: T,
    pub s0: T,
    pub big_s1: T,
    pub big_s0: T,
    pub same_sign: bool,
    pub delta: T,
    pub p: T,
}

/// [`Scaled`] for sliding `k` on a track of half-length `half_length`.
pub(super) fn scaled<T: Real>(k: Sliding<T>, half_length: f64, eps: f64) -> Scaled<T> {
    with_asinh(k, ends(k, half_length, eps), eps)
}

/// [`Scaled`] without `delta` and `p` (zero): the ends' slidings and their square roots.
#[inline(always)]
fn ends<T: Real>(k: Sliding<T>, half_length: f64, eps: f64) -> Scaled<T> {
    let l = half_length;
    let e = velocity_exponent(k, l, eps);
    // Scaled velocities (the unit is 2^e m/s) and the track's half-length as 1.
    let (u, v) = (ldexp(k.u_s, -e), ldexp(k.v, -e));
    let h = ldexp(k.r, -e) * l;
    let a_eps = ldexp(eps, -e);
    let a2 = u * u + a_eps * a_eps;
    let (mut s1, mut s0) = (v + h, v - h);
    if s1.abs().re().min(s0.abs().re()) < 0.5 * h.abs().re() {
        // The sliding reverses near a track end: v -+ h is exact there (Sterbenz), so add the
        // rounding error of h = r L to keep s1, s0 correct to the last bit.
        let h_err = ldexp(k.r, -e).mul_add(T::cst(l), -h);
        (s1, s0) = (s1 + h_err, s0 - h_err);
    }
    let big_s1 = (a2 + s1 * s1).sqrt();
    let big_s0 = (a2 + s0 * s0).sqrt();
    // Both ends slide the same way (decided by signs: s1 s0 may underflow).
    let (s1r, s0r) = (s1.re(), s0.re());
    let same_sign = (s1r > 0.0 && s0r > 0.0) || (s1r < 0.0 && s0r < 0.0);
    let zero = T::cst(0.0);
    Scaled {
        e,
        l,
        v,
        h,
        a2,
        s1,
        s0,
        big_s1,
        big_s0,
        same_sign,
        delta: zero,
        p: zero,
    }
}

/// [`ends`]' kinematics with the asinh difference `delta` and `p`.
#[inline(always)]
fn with_asinh<T: Real>(k: Sliding<T>, sc: Scaled<T>, eps: f64) -> Scaled<T> {
    let Scaled {
        e,
        v,
        h,
        a2,
        s1,
        s0,
        big_s1,
        big_s0,
        same_sign,
        ..
    } = sc;
    // Fx = -(u_s / 2) p with p = integral of 1 / S over the track = delta / h, delta the
    // asinh difference [asinh(s / A)]_{s0}^{s1} = asinh(D), D = (s1 S0 - s0 S1) / A^2.
    let (delta, p) = if same_sign || h.re() * h.re() <= a2.re() {
        // q = D / h without dividing by h: conjugate (same sign) or factored (reversal, h <= A,
        // cancellation at most a factor 5).
        let q = if same_sign && v.abs().re() >= 1e-150 {
            v * 4.0 / (s1 * big_s0 + s0 * big_s1)
        } else if same_sign {
            // v and h tiny (A dominates): the conjugate's products would be subnormal; with
            // s1 S0 + s0 S1 = v ((S0 + S1)^2 - 4 h^2) / (S0 + S1), v cancels.
            let t = big_s0 + big_s1;
            t * 4.0 / (t * t - h * 4.0 * h)
        } else {
            let t = big_s0 + big_s1;
            (t * t - v * 4.0 * v) / (t * a2)
        };
        let d = q * h;
        let asinh_d = asinh(d);
        (asinh_d, if d.re() == 0.0 { q } else { q * (asinh_d / d) })
    } else {
        // The sliding reverses on the track and h is the largest velocity: s1 S0 and -s0 S1
        // add, and dividing by h costs nothing.
        let delta = asinh_sum(s1.abs(), s0.abs(), big_s1, big_s0, a2, (k.u_s, eps), e);
        let delta = delta.copysign(h);
        (delta, delta / h)
    };
    Scaled { delta, p, ..sc }
}

/// The continuous limit `N -> infinity` in closed form (docs/model.md), for every finite
/// `u_s, v, r` and `eps > 0`.
///
/// `x` and `y` and `m / L` are homogeneous of degree 0 in the velocities `(u_s, eps, v, r L)`,
/// so they are evaluated on the velocities scaled by a power of two (exact) that brings the
/// largest into [1/2, 2): no square under- or overflows and `r L` is never formed out of range.
/// The closed form is rearranged so that no term cancels as `r -> 0`, `u_s -> 0` or where the
/// sliding reverses at a track end, and where the moment is linear in `r` (small `r L`) `r` is
/// factored out, so a subnormal yaw rate keeps its digits. Against a 40-digit reference the
/// coefficients agree to about 2e-15; see the tests.
#[inline(never)]
pub fn continuous<T: Real>(k: Sliding<T>, half_length: f64, eps: f64) -> ForceCoefficients<T> {
    continuous_scaled(k, half_length, eps).0
}

/// [`continuous`] and the [`Scaled`] kinematics it was evaluated on.
pub(super) fn continuous_scaled<T: Real>(
    k: Sliding<T>,
    half_length: f64,
    eps: f64,
) -> (ForceCoefficients<T>, Scaled<T>) {
    let sc = scaled(k, half_length, eps);
    (from_scaled(k, sc), sc)
}

/// [`continuous`] of both tracks, each step of the closed form taken for both before the
/// next: the two chains of dependent operations (square roots, asinh, divisions) then overlap
/// in the processor, where one track's whole chain would fill its window. Same bits as two
/// calls of [`continuous`].
#[inline(never)]
pub fn continuous_pair<T: Real>(
    k: [Sliding<T>; 2],
    half_length: f64,
    eps: f64,
) -> [ForceCoefficients<T>; 2] {
    // Not through continuous_scaled_pair: returning the Scaled as well costs ~90 instructions
    // a rhs here.
    let a = k.map(|k| ends(k, half_length, eps));
    let b = [with_asinh(k[0], a[0], eps), with_asinh(k[1], a[1], eps)];
    [from_scaled(k[0], b[0]), from_scaled(k[1], b[1])]
}

/// [`continuous_scaled`] of both tracks, interleaved as [`continuous_pair`] (the same bits as
/// two calls): what the options' linear load parts start from.
#[inline(always)]
pub(super) fn continuous_scaled_pair<T: Real>(
    k: [Sliding<T>; 2],
    half_length: f64,
    eps: f64,
) -> [(ForceCoefficients<T>, Scaled<T>); 2] {
    let a = k.map(|k| ends(k, half_length, eps));
    let b = [with_asinh(k[0], a[0], eps), with_asinh(k[1], a[1], eps)];
    [
        (from_scaled(k[0], b[0]), b[0]),
        (from_scaled(k[1], b[1]), b[1]),
    ]
}

/// The force coefficients from the scaled kinematics.
#[inline(always)]
fn from_scaled<T: Real>(k: Sliding<T>, sc: Scaled<T>) -> ForceCoefficients<T> {
    let Scaled {
        e,
        l,
        v,
        h,
        a2,
        s1,
        s0,
        big_s1,
        big_s0,
        same_sign,
        delta,
        p,
    } = sc;
    // Fy: (S1 - S0) / h = 4 v / (S1 + S0), exact.
    let y = v * -2.0 / (big_s1 + big_s0);
    let x = -k.u_s * ldexp(p * 0.5, -e);

    // Mz = -(mu w) integral of x s / S over the track: m = -(L / 2) integral_{-1}^{1} t g dt,
    // g(s) = s / S, s = v + t h.
    let m = if moment_by_quadrature(v, h, a2) {
        // Here m is r times a smooth function: m = r L (L 2^-e) (-1/2) (integral / h), r last.
        k.r * (moment_quadrature_over_h(v, h, a2) * -0.5 * l * ldexp(l, -e))
    } else if same_sign {
        // Both ends slide the same way: with g = s/S = sign(s) (1 - A^2 / (S (S + |s|))) the
        // unit part integrates to zero exactly, leaving (for s > 0; odd in (v, r))
        // A^2 [ asinh(s/A) / 2 + (v - s/2) / (S + s) ]_{s0}^{s1}.
        let sg = v.re().signum();
        let (v, s1, s0) = (v * sg, s1 * sg, s0 * sg);
        let t = |s: T, big_s: T| (v - s * 0.5) / (big_s + s);
        let b = delta * (0.5 * sg) + t(s1, big_s1) - t(s0, big_s0);
        a2 * (l * sg) * b / (h * 2.0 * h)
    } else {
        // The sliding reverses on the track (|v| <= |h|; odd in h, so take h > 0: s1 > 0 >= s0).
        // With g = sign(s) (1 - A^2 / (S (S + |s|))), integral_{s0}^{s1} (s - v) g ds is
        // -s1 s0 - A^2 [asinh(s/A)/2 + (v - s/2)/(S + s)] taken over both signs: every term
        // but the asinh one is >= 0, so nothing cancels, not even where s0 -> 0 (the sliding
        // reverses at a track end).
        let negative = h.re() < 0.0;
        let (s1, s0, big_s1, big_s0) = if negative {
            (s0, s1, big_s0, big_s1)
        } else {
            (s1, s0, big_s1, big_s0)
        };
        let delta = delta.abs();
        let a2_part = delta * 0.5 + s0 * 0.5 / (big_s1 + s1) - s1 * 0.5 / (big_s0 - s0);
        let integral = -s1 * s0 - a2 * a2_part;
        let m_for_positive_h = integral * -l / (h * 2.0 * h);
        if negative {
            -m_for_positive_h
        } else {
            m_for_positive_h
        }
    };
    ForceCoefficients { x, y, m }
}

/// `asinh(s1 / A) + asinh(s0 / A)` for `s1, s0 >= 0` (scaled velocities, `A^2 = a2`), given the
/// unscaled `(u_s, eps)` of `A` and the scale exponent `e`: one asinh of the sum identity while
/// `1 / A^2` is finite, else each term alone, by logarithms where `s / A` would overflow.
fn asinh_sum<T: Real>(
    s1: T,
    s0: T,
    big_s1: T,
    big_s0: T,
    a2: T,
    (u_s, eps): (T, f64),
    e: i32,
) -> T {
    if a2.re() > 1e-300 {
        return asinh((s1 * big_s0 + s0 * big_s1) / a2);
    }
    // ln A of the scaled A, from the unscaled one (always normal: A >= eps). Its hypot only
    // here: the common case above does not need it.
    let a_unscaled = u_s.hypot(T::cst(eps));
    let ln_a = a_unscaled.ln() - e as f64 * std::f64::consts::LN_2;
    let a = ldexp(a_unscaled, -e);
    let term = |s: T| {
        if s.re() == 0.0 {
            T::cst(0.0)
        } else if s.re() > 1e150 * a.re() {
            // asinh(z) = ln(2 z) to round-off for z > 1e150.
            s.ln() + std::f64::consts::LN_2 - ln_a
        } else {
            asinh(s / a)
        }
    };
    term(s1) + term(s0)
}

/// `(1 / h) integral_{-1}^{1} t g(v + t h) dt` with `g(s) = s / sqrt(A^2 + s^2)`, by 12-point
/// Gauss-Legendre on the odd part; `(g(a) - g(b)) / h` is formed without cancellation and
/// without dividing by `h` (which may be subnormal or zero).
fn moment_quadrature_over_h<T: Real>(v: T, h: T, a2: T) -> T {
    let mut sum = T::cst(0.0);
    for &(t, w) in &GL12 {
        let (a, b) = (v + h * t, v - h * t);
        let (sa, sb) = ((a2 + a * a).sqrt(), (a2 + b * b).sqrt());
        // (a Sb - b Sa) (a Sb + b Sa) = A^2 (a^2 - b^2) = 4 A^2 t h v and
        // a Sb + b Sa = v ((Sa + Sb)^2 - 4 t^2 h^2) / (Sa + Sb), so v cancels exactly and
        // (a Sb - b Sa) / h = 4 t A^2 (Sa + Sb) / ((Sa + Sb)^2 - 4 t^2 h^2): with
        // |t h| <= 0.35 sqrt(A^2 + v^2) the denominator keeps 7/8 of its first term.
        let (s, th) = (sa + sb, h * t);
        let num = a2 * (4.0 * t) * s / (s * s - th * 4.0 * th);
        sum += num * (w * t) / (sa * sb);
    }
    sum
}

/// Either model for both tracks, by section count (`0` = continuous limit).
pub fn coefficients_pair<T: Real>(
    k: [Sliding<T>; 2],
    half_length: f64,
    n_sections: u32,
    eps: f64,
) -> [ForceCoefficients<T>; 2] {
    if n_sections == 0 {
        continuous_pair(k, half_length, eps)
    } else {
        k.map(|k| sections(k, half_length, n_sections, eps))
    }
}

/// [`coefficients_pair`] of one track: the tests' form (the model evaluates both at once).
#[cfg(test)]
pub(crate) fn coefficients<T: Real>(
    k: Sliding<T>,
    half_length: f64,
    n_sections: u32,
    eps: f64,
) -> ForceCoefficients<T> {
    if n_sections == 0 {
        continuous(k, half_length, eps)
    } else {
        sections(k, half_length, n_sections, eps)
    }
}

#[cfg(test)]
#[path = "track_tests.rs"]
mod tests;

//! Wong and Chiang's shear-displacement law (docs/model.md section 10, trackModel 1): the element
//! at `x` carries `mu dFz (1 - exp(-j / K))` against its sliding, `j(x)` the shear displacement
//! since it entered the patch, `j = (1 / |Rs omega|_reg) integral from x to the entry end of
//! |V_s|`.
//! Coefficients as in [`super::load`]: per unit of `mu Fz`, about the patch centre, `Sliding::v`
//! the patch centre's; the load (linear or triangular) is the same.
//!
//! Sections take `j` at each centre from the closed-form integral of `|V_s|`. The continuous
//! limit is Gauss-Legendre on four panels graded from the contact's ends and the sliding
//! reversal ([`continuous`]), the rule fixed by the tolerance ([`rule_for`]). The reference
//! (python/tvfmu/reference_options.py) grades more finely, with 24 points a panel.
use super::dual::{norm, Real};
use super::elementary::{exp, exp_m1, exp_m1_lanes, ln, ln_lanes};
use super::gauss_legendre::{GL10, GL14, GL16, GL18, GL20, GL24, GL32, GL8};
use super::load::{affine, triangular_contact, triangular_section_weight, weighted_sections};
use super::track::{ForceCoefficients, Sliding, GL12};

/// The rules [`rule_for`] chooses from, coarsest first, each with the least tolerance it is
/// taken for: 20 times its worst error in `tests::the_quadrature_follows_the_tolerance`.
const RULES: [(f64, &[(f64, f64)]); 9] = [
    (1e-2, &GL8),
    (6e-4, &GL10),
    (3e-5, &GL12),
    (3e-6, &GL14),
    (3e-7, &GL16),
    (6e-8, &GL18),
    (3e-8, &GL20),
    (4e-10, &GL24),
    (0.0, &GL32),
];

/// The Gauss-Legendre rule of each of the continuous limit's four graded panels for the
/// integrator's relative tolerance `rtol`: chosen once from the tolerance (not per call, so the
/// right-hand side is one smooth function of the state), with the quadrature's error below
/// `rtol / 10`. Anything else (NaN) takes the finest.
pub fn rule_for(rtol: f64) -> &'static [(f64, f64)] {
    let coarsest = RULES.iter().find(|(least, _)| rtol >= *least);
    coarsest.map_or(RULES[RULES.len() - 1].1, |r| r.1)
}

/// [`norm`] of `(a, b[i])` in every lane: its test once for all lanes (`&`, no branch a lane),
/// the rare lane outside taken again.
#[inline(always)]
fn norm_lanes<T: Real, const N: usize>(a: T, b: &[T; N]) -> [T; N] {
    let (mut h, mut normal) = ([T::cst(0.0); N], true);
    for i in 0..N {
        let q = a * a + b[i] * b[i];
        normal &= (q.re() > 1e-300) & (q.re() < 1e300);
        h[i] = q.sqrt();
    }
    if !normal {
        for i in 0..N {
            h[i] = norm(a, b[i]);
        }
    }
    h
}

/// What one track's law needs beyond its sliding.
///
/// An element enters at the end the belt comes from; `j` counts from there. So that the law
/// stays smooth where a sprocket stops and reverses, `j` also takes the share `minor` of the
/// integral from the other end: `minor = (1 - |Rs omega| / |Rs omega|_reg) / 2`, which is
/// `(eps / 2 Rs omega)^2` in running (the order of the regularisation of `|Rs omega|` itself)
/// and 1/2 at a standing belt (both ends alike: every element fully sheared, Coulomb).
#[derive(Clone, Copy, Debug)]
pub struct Belt<T> {
    /// `hypot(Rs omega, eps)`: the speed at which an element crosses the patch.
    pub speed: T,
    /// `+1.0` when the element enters at `x = +L` (the belt runs forward or stands), else `-1.0`.
    pub entry: f64,
    /// The other end's share of `j`.
    pub minor: T,
    /// `K` [m].
    pub modulus: f64,
    /// The continuous limit's rule ([`rule_for`]).
    pub rule: &'static [(f64, f64)],
}

impl<T: Real> Belt<T> {
    /// `rtol`: the integrator's relative tolerance, which the continuous limit's rule follows.
    pub fn new(rs_omega: T, eps: f64, modulus: f64, rtol: f64) -> Self {
        let speed = rs_omega.hypot(T::cst(eps));
        Self {
            speed,
            entry: if rs_omega.re() >= 0.0 { 1.0 } else { -1.0 },
            // 1 - |Rs omega| / speed without the cancellation.
            minor: T::cst(0.5 * eps * eps) / (speed * (speed + rs_omega.abs())),
            modulus,
            // Below 5 mm the layer at the entry outgrows the rules' measured range: a
            // tolerance tighter by its square.
            rule: rule_for(rtol * (modulus / 5e-3).min(1.0).powi(2)),
        }
    }

    /// `1 - exp(-j(x) / K)` for the track with patch sliding `k`, half-length `l`; `ends` from
    /// [`Belt::ends`].
    #[inline(always)]
    fn factor(&self, k: Sliding<T>, l: f64, ends: &Ends<T>, x: T) -> T {
        self.factors(k, l, ends, [x])[0]
    }

    /// [`Belt::factor`] at `N` points at once: each step (the logarithm, the exponential) in
    /// every lane before the next, so that the points' chains of dependent operations overlap.
    #[inline(always)]
    fn factors<const N: usize>(&self, k: Sliding<T>, l: f64, ends: &Ends<T>, x: [T; N]) -> [T; N] {
        // Loops over the lanes (array::map is not always inlined).
        // int |V_s| from x to the entry end, as speed_integral with the entry's terms kept.
        let a = k.u_s.abs();
        let zero = T::cst(0.0);
        let (mut s, mut sum, mut sum_re) = ([zero; N], [zero; N], [0.0; N]);
        for i in 0..N {
            s[i] = k.v + k.r * x[i];
        }
        let h = norm_lanes(a, &s);
        for i in 0..N {
            sum[i] = s[i].abs() + h[i];
            sum_re[i] = sum[i].re();
        }
        let ln_sum = ln_lanes(sum_re);
        let (mut z, mut z_re) = ([zero; N], [0.0; N]);
        for i in 0..N {
            let (s, h) = (s[i], h[i]);
            let dx = (T::cst(self.entry * l) - x[i]) * self.entry;
            let from_entry = if (k.r * dx).abs().re() <= 1e-4 * (h + ends.h).re() {
                dx * (h + norm(a, (s + ends.s) * 0.5) * 4.0 + ends.h) * (1.0 / 6.0)
            } else {
                let log_sum = sum[i].chain(ln_sum[i], || 1.0 / sum[i].re());
                (ends.f - antiderivative_from(a, log_sum - ends.ln_a, s, h)) * ends.entry_per_r
            };
            // -j / K, with the track's divisions done once in `ends`.
            z[i] = -(from_entry * ends.keep + ends.base);
            z_re[i] = z[i].re();
        }
        // 1 - exp(z) = -expm1(z), to its own size near the entry.
        let m = exp_m1_lanes(z_re);
        let mut f = [zero; N];
        for i in 0..N {
            f[i] = if z_re[i].is_finite() {
                -z[i].chain(m[i], || m[i] + 1.0)
            } else {
                // j beyond every bound (or 0 * inf at an extreme state): fully sheared.
                T::cst(1.0)
            };
        }
        f
    }

    /// What [`Belt::factor`] needs of the whole track, once.
    fn ends(&self, k: Sliding<T>, l: f64) -> Ends<T> {
        let a = k.u_s.abs();
        let s = k.v + k.r * (self.entry * l);
        let h = norm(a, s);
        let ln_a = log(a);
        let total = speed_integral(a, k.v - k.r * l, k.r, T::cst(2.0 * l));
        let per_speed_k = T::cst(1.0) / (self.speed * self.modulus);
        Ends {
            s,
            h,
            f: antiderivative(a, ln_a, s, h),
            ln_a,
            entry_per_r: T::cst(self.entry) / k.r,
            keep: (T::cst(1.0) - self.minor * 2.0) * per_speed_k,
            base: self.minor * total * per_speed_k,
            whole: (T::cst(1.0) - self.minor) * total * per_speed_k,
        }
    }
}

/// At the entry end the sliding `s`, `h = |V_s|` and the antiderivative `f`; and the scales of
/// `j / K`.
struct Ends<T> {
    s: T,
    h: T,
    f: T,
    /// `ln |u_s|`.
    ln_a: T,
    /// `entry / r`, `(1 - 2 minor) / (speed K)` and `minor total / (speed K)`: `j / K` is
    /// `keep * (the integral from the entry) + base`.
    entry_per_r: T,
    keep: T,
    base: T,
    /// `j / K` at the other end.
    whole: T,
}

/// `ln x` ([`super::elementary::ln`]).
#[inline]
fn log<T: Real>(x: T) -> T {
    let v = ln(x.re());
    x.chain(v, || 1.0 / x.re())
}

/// The antiderivative of `hypot(a, s)` in `s`, `h = hypot(a, s)`, `ln_a = ln a`.
fn antiderivative<T: Real>(a: T, ln_a: T, s: T, h: T) -> T {
    antiderivative_from(a, log(s.abs() + h) - ln_a, s, h)
}

/// [`antiderivative`] with `asinh(|s| / a)` given.
#[inline(always)]
fn antiderivative_from<T: Real>(a: T, asinh_abs: T, s: T, h: T) -> T {
    // a^2 asinh(|s| / a) = a^2 ln((|s| + h) / a), one logarithm: to the absolute accuracy of a
    // sum over the contact (ln's 4e-16 (1 + |ln|) of a^2), which is all j needs.
    let asinh = if a.re() > 0.0 {
        (a * a * asinh_abs).copysign(s)
    } else {
        T::cst(0.0)
    };
    (s * h + asinh) * 0.5
}

/// `integral of hypot(a, s) dxi` over a stretch of length `dx >= 0` along which the lateral
/// sliding goes from `s_a` to `s_a + r dx`.
fn speed_integral<T: Real>(a: T, s_a: T, r: T, dx: T) -> T {
    let s_b = s_a + r * dx;
    let (ha, hb) = (norm(a, s_a), norm(a, s_b));
    // Simpson where the integrand is smooth on the stretch's scale (error ~ (r dx / S)^4),
    // else the antiderivative (its difference loses at most a factor 1e4 there).
    if (r * dx).abs().re() <= 1e-4 * (ha + hb).re() {
        return dx * (ha + a.hypot((s_a + s_b) * 0.5) * 4.0 + hb) / 6.0;
    }
    let ln_a = log(a);
    (antiderivative(a, ln_a, s_b, hb) - antiderivative(a, ln_a, s_a, ha)) / r
}

/// Sums over nodes `x` with per-node weights `w(x)` (each already the quadrature's or the
/// section's share of the load) of the element forces per unit of `mu`, sheared: per load
/// density, the sums of `q = w f / |V_s|_reg`, `s q` and `s x q` (`s = v + r x`), which
/// [`Sums::forces`] turns into the coefficients (`-u_s`, `-1`, `-1` times them) once.
struct Sums<T, const K: usize>([ForceCoefficients<T>; K]);

impl<T: Real, const K: usize> Sums<T, K> {
    fn new() -> Self {
        let z = T::cst(0.0);
        Self([ForceCoefficients { x: z, y: z, m: z }; K])
    }

    fn forces(self, u_s: T) -> [ForceCoefficients<T>; K] {
        self.0.map(|c| ForceCoefficients {
            x: -(u_s * c.x),
            y: -c.y,
            m: -c.m,
        })
    }

    /// The panel from `p` to `q` (either way), graded from `p` on the scale `scale`: the
    /// rule on `theta` in `[0, ln(1 + |q - p| / scale)]`, `|x - p| = scale (exp(theta) - 1)`,
    /// so the nodes' spacing grows as `|x - p| + scale`; load densities `dens(x)`. Inlined: so
    /// that [`continuous_avx2`] compiles the nodes for AVX2.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn graded(
        &mut self,
        k: Sliding<T>,
        belt: &Belt<T>,
        l: f64,
        ends: &Ends<T>,
        a_eps: T,
        (p, q, scale): (T, T, T),
        dens: &impl Fn(T) -> [T; K],
    ) {
        let length = (q - p).abs();
        if length.re() == 0.0 {
            return;
        }
        let dir = if q.re() > p.re() { 1.0 } else { -1.0 };
        let ratio = length / scale;
        let half = ratio.ln_1p() * 0.5;
        // The pair of nodes half (1 -+ t) takes one exponential: with A = exp(half) - 1 =
        // ratio / (sqrt(1 + ratio) + 1) and B = exp(half t) - 1, exp(theta) - 1 is
        // A + B + A B and (A - B) / (1 + B), each to its own size (the contact may be
        // shorter than the rounding of 1 + anything; A - B loses at most 1 / (1 - t)).
        let a = ratio.re() / ((ratio.re() + 1.0).sqrt() + 1.0);
        // The nodes at half (1 -+ t) with their weights, B = exp(half t) - 1 given.
        let pair = |(t, w): (f64, f64), b: f64| {
            let (down, up) = ((a - b) / (1.0 + b), a + b + a * b);
            let node = |theta: T, g: f64| {
                let dist = scale * theta.chain(g, || g + 1.0);
                (p + dist * dir, half * (dist + scale) * w)
            };
            [node(half * (1.0 - t), down), node(half * (1.0 + t), up)]
        };
        // Four pairs at a time: eight points' factors at once ([`Belt::factors`]).
        let mut octs = belt.rule.chunks_exact(4);
        for q in &mut octs {
            let b = exp_m1_lanes([0, 1, 2, 3].map(|i| half.re() * q[i].0));
            let ([n0, n1], [n2, n3]) = (pair(q[0], b[0]), pair(q[1], b[1]));
            let ([n4, n5], [n6, n7]) = (pair(q[2], b[2]), pair(q[3], b[3]));
            self.nodes(
                k,
                belt,
                l,
                ends,
                a_eps,
                [n0, n1, n2, n3, n4, n5, n6, n7],
                dens,
            );
        }
        let mut quads = octs.remainder().chunks_exact(2);
        for q in &mut quads {
            let [b0, b1] = exp_m1_lanes([half.re() * q[0].0, half.re() * q[1].0]);
            let ([n0, n1], [n2, n3]) = (pair(q[0], b0), pair(q[1], b1));
            self.nodes(k, belt, l, ends, a_eps, [n0, n1, n2, n3], dens);
        }
        for &(t, w) in quads.remainder() {
            let nodes = pair((t, w), exp_m1(half.re() * t));
            self.nodes(k, belt, l, ends, a_eps, nodes, dens);
        }
    }

    /// The nodes `(x, weight)`, their factors at once.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn nodes<const N: usize>(
        &mut self,
        k: Sliding<T>,
        belt: &Belt<T>,
        l: f64,
        ends: &Ends<T>,
        a_eps: T,
        nodes: [(T, T); N],
        dens: &impl Fn(T) -> [T; K],
    ) {
        let (mut x, mut s) = ([T::cst(0.0); N], [T::cst(0.0); N]);
        for i in 0..N {
            x[i] = nodes[i].0;
            s[i] = k.v + k.r * x[i];
        }
        let f = belt.factors(k, l, ends, x);
        // The force's direction: q = w f / |V_s|_reg.
        let speed = norm_lanes(a_eps, &s);
        for i in 0..N {
            let s = s[i];
            let g = f[i] * nodes[i].1 / speed[i];
            let sx = s * x[i];
            for (c, d) in self.0.iter_mut().zip(dens(x[i])) {
                let q = d * g;
                c.x += q;
                c.y += s * q;
                c.m += sx * q;
            }
        }
    }
}

/// The continuous limit over the contact `[x0, x1]` with `K` load densities `dens(x)`: four
/// panels `[x0, m0]`, `[m0, c]`, `[c, m1]`, `[m1, x1]`, `c` the sliding reversal `-v/r` held
/// in the contact, each graded from its outer point (`x0`, `c`, `c`, `x1`) on that point's
/// scale [`feature_scale`], `m0` and `m1` where the spacings from both sides meet. Every
/// point and scale is a continuous function of the state and the node count is fixed.
fn continuous<T: Real, const K: usize>(
    k: Sliding<T>,
    belt: &Belt<T>,
    l: f64,
    eps: f64,
    contact: (T, T),
    dens: impl Fn(T) -> [T; K],
) -> [ForceCoefficients<T>; K] {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2.
        return unsafe { continuous_avx2(k, belt, l, eps, contact, dens) };
    }
    continuous_on(k, belt, l, eps, contact, dens)
}

/// [`continuous`] compiled for AVX2: the same IEEE operations (no fused ones) on four lanes
/// where SSE2 has two, so the same bits in about 30 % fewer instructions. The FMU's baseline
/// stays x86-64 (any processor loads it); this is taken where the processor has AVX2.
///
/// # Safety
/// The processor must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn continuous_avx2<T: Real, const K: usize>(
    k: Sliding<T>,
    belt: &Belt<T>,
    l: f64,
    eps: f64,
    contact: (T, T),
    dens: impl Fn(T) -> [T; K],
) -> [ForceCoefficients<T>; K] {
    continuous_on(k, belt, l, eps, contact, dens)
}

/// [`continuous`]'s body, inlined into each of its builds.
#[inline(always)]
fn continuous_on<T: Real, const K: usize>(
    k: Sliding<T>,
    belt: &Belt<T>,
    l: f64,
    eps: f64,
    (x0, x1): (T, T),
    dens: impl Fn(T) -> [T; K],
) -> [ForceCoefficients<T>; K] {
    let ends = belt.ends(k, l);
    let a_eps = k.u_s.hypot(T::cst(eps));
    // Where v + r x = 0, on the scale A / |r|; with r = 0, beyond the end it tends to.
    let reversal = match (-(k.v / k.r), a_eps / k.r.abs()) {
        (xs, w) if xs.re().is_finite() && w.re().is_finite() => Some((xs, w)),
        _ => None,
    };
    let c = match reversal {
        Some((xs, _)) => xs.clamp(x0, x1),
        None if k.v.re() * k.r.re() >= 0.0 => x0,
        None => x1,
    };
    let scale = |x: T| feature_scale(k, belt, l, &ends, reversal, x);
    let (s0, sc, s1) = (scale(x0), scale(c), scale(x1));
    // Where |x - p| + scale(p) is the same from both sides.
    let meet = |p: T, q: T, sp: T, sq: T| ((p + q + sq - sp) * 0.5).clamp(p, q);
    let (m0, m1) = (meet(x0, c, s0, sc), meet(c, x1, sc, s1));
    let mut sums = Sums::<T, K>::new();
    for panel in [(x0, m0, s0), (c, m0, sc), (c, m1, sc), (x1, m1, s1)] {
        sums.graded(k, belt, l, &ends, a_eps, panel, &dens);
    }
    sums.forces(k.u_s)
}

/// The length on which the integrand varies at `x`: the harmonic sum of the sliding reversal's
/// distance `hypot(A / |r|, x - xs)` (the integrand's nearest singularities are at
/// `xs +- i A / |r|`) and, for each end, the shear's build-up length there
/// `K |Rs omega|_reg / |V_s(end)|` plus the distance to it, weighted by `exp(-j / K)` there
/// (the shear builds up from the entry on that length, and has where `j` is already large;
/// both ends, which count alike where the belt reverses).
fn feature_scale<T: Real>(
    k: Sliding<T>,
    belt: &Belt<T>,
    l: f64,
    ends: &Ends<T>,
    reversal: Option<(T, T)>,
    x: T,
) -> T {
    // At most twice the contact: finite where nothing slides.
    let mut inv = T::cst(0.25 / l);
    if let Some((xs, w)) = reversal {
        inv += T::cst(1.0) / norm(w, x - xs);
    }
    for end in [-l, l] {
        let j = if end * belt.entry > 0.0 {
            ends.base
        } else {
            ends.whole
        };
        // exp(-j / 5 K): a layer a thousandth as strong still matters at a tight tolerance.
        let e = exp(-0.2 * j.re());
        let weight = (j * -0.2).chain(e, || e);
        let build_up = belt.speed * belt.modulus / norm(k.u_s, k.v + k.r * end);
        inv += weight / (build_up + (T::cst(end) - x).abs());
    }
    T::cst(1.0) / inv
}

/// `(c0, c1)`: the coefficients are `c0 + x_p c1` while `|x_p| <= L / 3` (as
/// [`super::load::linear_parts`]).
pub fn linear_parts<T: Real>(
    k: Sliding<T>,
    belt: &Belt<T>,
    l: f64,
    n: u32,
    eps: f64,
) -> (ForceCoefficients<T>, ForceCoefficients<T>) {
    let [c0, c1] = if n == 0 {
        let contact = (T::cst(-l), T::cst(l));
        continuous(k, belt, l, eps, contact, |x| {
            [T::cst(0.5 / l), x * (1.5 / (l * l * l))]
        })
    } else {
        let ends = belt.ends(k, l);
        weighted_sections(k, l, n, eps, |x, dx| {
            let f = belt.factor(k, l, &ends, T::cst(x));
            let w = dx / (2.0 * l);
            [f * w, f * (w * 3.0 * x / (l * l))]
        })
    };
    (c0, c1)
}

/// The coefficients with the centre of pressure at `x_p` (as [`super::load::coefficients`]).
pub fn coefficients<T: Real>(
    k: Sliding<T>,
    belt: &Belt<T>,
    l: f64,
    n: u32,
    eps: f64,
    x_p: T,
) -> ForceCoefficients<T> {
    if x_p.abs().re() <= l / 3.0 {
        let (c0, c1) = linear_parts(k, belt, l, n, eps);
        return affine(c0, c1, x_p);
    }
    let (front, x0, x1) = triangular_contact(x_p, l);
    let [c] = if n > 0 {
        let ends = belt.ends(k, l);
        weighted_sections(k, l, n, eps, |x, dx| {
            let f = belt.factor(k, l, &ends, T::cst(x));
            [f * triangular_section_weight(x, dx, x0, x1, front, l)]
        })
    } else {
        let len2 = (x1 - x0) * (x1 - x0);
        continuous(k, belt, l, eps, (x0, x1), |x| {
            let d = if front { x - x0 } else { x1 - x };
            [d * 2.0 / len2]
        })
    };
    c
}

#[cfg(test)]
#[path = "shear_tests.rs"]
mod tests;

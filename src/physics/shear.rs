//! Wong and Chiang's shear-displacement law (SPEC section 8, trackModel 1): the element at `x`
//! carries `mu dFz (1 - exp(-j / K))` against its sliding, `j(x)` the shear displacement since
//! it entered the patch, `j = (1 / |Rs omega|_reg) integral from x to the entry end of |V_s|`.
//! Coefficients as in [`super::load`]: per unit of `mu Fz`, about the patch centre, `Sliding::v`
//! the patch centre's; the load (linear or triangular) is the same.
//!
//! Sections take `j` at each centre from the closed-form integral of `|V_s|`. The continuous
//! limit is composite 12-point Gauss-Legendre on panels cut at the contact's ends, at the point
//! where the lateral sliding reverses and geometrically towards it (scale `A / |r|`), and
//! towards the entry end (scale `K |Rs omega| / |V_s|`): the reference's graded rule
//! (python/tvfmu/reference_options.py), with its 24-point rule halved.
use super::dual::Real;
use super::load::{affine, triangular_section_weight, weighted_sections};
use super::track::{ForceCoefficients, Sliding, GL12};

/// Panel cuts towards a boundary layer, at these multiples of its width.
const GRADING: [f64; 9] = [1e-4, 1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3, 1e4];
/// The contact's two ends, the reversal and its grading both ways, the entry's grading.
const MAX_CUTS: usize = 3 + 3 * GRADING.len();

/// What one track's law needs beyond its sliding.
#[derive(Clone, Copy, Debug)]
pub struct Belt<T> {
    /// `hypot(Rs omega, eps)`: the speed at which an element crosses the patch.
    pub speed: T,
    /// `+1.0` when the element enters at `x = +L` (the belt runs forward or stands), else `-1.0`.
    pub entry: f64,
    /// `K` [m].
    pub modulus: f64,
}

impl<T: Real> Belt<T> {
    pub fn new(rs_omega: T, eps: f64, modulus: f64) -> Self {
        Self {
            speed: rs_omega.hypot(T::cst(eps)),
            entry: if rs_omega.re() >= 0.0 { 1.0 } else { -1.0 },
            modulus,
        }
    }

    /// `1 - exp(-j(x) / K)` for the track with patch sliding `k`, half-length `l`.
    fn factor(&self, k: Sliding<T>, l: f64, x: T) -> T {
        let end = T::cst(self.entry * l);
        let (lo, hi) = if self.entry > 0.0 { (x, end) } else { (end, x) };
        let j = speed_integral(k.u_s.abs(), k.v + k.r * lo, k.r, hi - lo) / self.speed;
        let z = -(j / self.modulus);
        if !z.re().is_finite() {
            // j beyond every bound (or 0 * inf at an extreme state): fully sheared.
            return T::cst(1.0);
        }
        -z.chain(z.re().exp_m1(), || z.re().exp())
    }
}

/// `integral of hypot(a, s) dxi` over a stretch of length `dx >= 0` along which the lateral
/// sliding goes from `s_a` to `s_a + r dx`.
fn speed_integral<T: Real>(a: T, s_a: T, r: T, dx: T) -> T {
    let s_b = s_a + r * dx;
    let (ha, hb) = (a.hypot(s_a), a.hypot(s_b));
    // Simpson where the integrand is smooth on the stretch's scale (error ~ (r dx / S)^4),
    // else the antiderivative (its difference loses at most a factor 1e4 there).
    if (r * dx).abs().re() <= 1e-4 * (ha + hb).re() {
        return dx * (ha + a.hypot((s_a + s_b) * 0.5) * 4.0 + hb) / 6.0;
    }
    // Antiderivative of hypot(a, s) in s.
    let big_f = |s: T, h: T| {
        let asinh = if a.re() > 0.0 {
            let z = s / a;
            a * a * z.chain(z.re().asinh(), || 1.0 / z.re().hypot(1.0))
        } else {
            T::cst(0.0)
        };
        (s * h + asinh) * 0.5
    };
    (big_f(s_b, hb) - big_f(s_a, ha)) / r
}

/// Sums over nodes `x` with per-node weights `w(x)` (each already the quadrature's or the
/// section's share of the load) of the element forces per unit of `mu`, sheared.
struct Sums<T, const K: usize>([ForceCoefficients<T>; K]);

impl<T: Real, const K: usize> Sums<T, K> {
    fn new() -> Self {
        let z = T::cst(0.0);
        Self([ForceCoefficients { x: z, y: z, m: z }; K])
    }

    fn add(&mut self, k: Sliding<T>, a: T, x: T, f: T, w: [T; K]) {
        let s = k.v + k.r * x;
        let inv = f / a.hypot(s);
        for (c, w) in self.0.iter_mut().zip(w) {
            let wi = w * inv;
            c.x += -(k.u_s * wi);
            c.y += -(s * wi);
            c.m += -(s * wi * x);
        }
    }
}

/// The continuous limit over the contact `[x0, x1]` with `K` load densities `dens(x)`.
fn continuous<T: Real, const K: usize>(
    k: Sliding<T>,
    belt: &Belt<T>,
    l: f64,
    eps: f64,
    (x0, x1): (T, T),
    dens: impl Fn(T) -> [T; K],
) -> [ForceCoefficients<T>; K] {
    let mut cuts = [T::cst(0.0); MAX_CUTS];
    let mut n = 0;
    let mut cut = |c: T| {
        if c.re() > x0.re() && c.re() < x1.re() {
            cuts[n] = c;
            n += 1;
        }
    };
    let a_eps = k.u_s.hypot(T::cst(eps));
    if k.r.re() != 0.0 {
        // Where v + r x = 0, and the integrand's bend on the scale A / |r| about it.
        let xs = -(k.v / k.r);
        let width = a_eps / k.r.abs();
        if width.re().is_finite() {
            cut(xs);
            for g in GRADING {
                cut(xs - width * g);
                cut(xs + width * g);
            }
        }
    }
    // The shear builds up from the entry end over about K |Rs omega| / |V_s(entry)|.
    let end = belt.entry * l;
    let speed = k.u_s.hypot(k.v + k.r * end);
    if speed.re() > 0.0 {
        let width = belt.speed * belt.modulus / speed;
        if width.re().is_finite() {
            for g in GRADING {
                cut(T::cst(end) - width * (belt.entry * g));
            }
        }
    }
    let inner = &mut cuts[..n];
    inner.sort_unstable_by(|p, q| p.re().total_cmp(&q.re()));
    let mut sums = Sums::<T, K>::new();
    let mut lo = x0;
    for hi in inner.iter().copied().chain(std::iter::once(x1)) {
        let (mid, half) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
        if half.re() > 0.0 {
            for &(t, w) in &GL12 {
                for x in [mid - half * t, mid + half * t] {
                    let f = belt.factor(k, l, x);
                    let d = dens(x).map(|d| d * half * w);
                    sums.add(k, a_eps, x, f, d);
                }
            }
        }
        lo = hi;
    }
    sums.0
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
        weighted_sections(k, l, n, eps, |x, dx| {
            let f = belt.factor(k, l, T::cst(x));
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
    let lim = l * (1.0 - 1e-12);
    let x_p = x_p.clamp(T::cst(-lim), T::cst(lim));
    let front = x_p.re() > 0.0;
    let (x0, x1) = if front {
        (x_p * 3.0 - 2.0 * l, T::cst(l))
    } else {
        (T::cst(-l), x_p * 3.0 + 2.0 * l)
    };
    let [c] = if n > 0 {
        weighted_sections(k, l, n, eps, |x, dx| {
            let f = belt.factor(k, l, T::cst(x));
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

//! The scalar the physics is written over ([`Real`]): `f64`, or a forward-mode dual number
//! ([`Dual`]: a value and `K` tangents) that carries exact derivatives through the same code.
//!
//! Why a type of our own and not the `num-dual` crate (measured against 0.16, which does build
//! on our nalgebra 0.35): its `DualNum` trait has no `hypot`, `copysign` or power-of-two
//! scaling, which the careful `f64` code of the track model needs, so an extension trait would
//! be needed anyway; its dual `mul_add` is unfused (`a * b + c`), which would zero the rounding
//! correction of `continuous`; and its vector dual keeps the tangent in an `Option` (a branch
//! per operation). Here the value part of every operation is the very `f64` operation the
//! `f64` path does, so a dual evaluation's values equal the `f64` results bit for bit (and its
//! branches are the same), and its tangents are the exact derivatives of that arithmetic.
//!
//! Branches, exponents and comparisons read the value part ([`Real::re`]); scaling by a power
//! of two scales both parts (exact). Where the derivative does not exist (`|x|` at 0, `hypot`
//! at the origin, the ends of a saturation) the one-sided derivative of the branch taken is
//! returned, always finite.
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// What the model's code needs of a scalar. The `f64` implementation is the plain `f64`
/// arithmetic and functions (the C math functions resolve to `crate::one_libm`'s), so the
/// generic code on `f64` is the model's own `f64` code.
pub trait Real:
    Copy
    + Default
    + std::fmt::Debug
    + PartialEq
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
{
    /// A constant (zero tangent).
    fn cst(x: f64) -> Self;
    /// The value part: what branches and exponents are taken from.
    fn re(self) -> f64;
    fn sqrt(self) -> Self;
    fn ln(self) -> Self;
    fn ln_1p(self) -> Self;
    fn hypot(self, other: Self) -> Self;
    fn abs(self) -> Self;
    /// `|self|` with the sign (bit) of `sign`'s value.
    fn copysign(self, sign: Self) -> Self;
    /// `self * a + b` rounded once.
    fn mul_add(self, a: Self, b: Self) -> Self;
    fn sin_cos(self) -> (Self, Self);
    /// `atan2(self, x)`: the angle of `(x, self)`.
    fn atan2(self, x: Self) -> Self;
    /// `f64::clamp` on the value (`lo <= hi`); the tangent of the bound or of `self`.
    fn clamp(self, lo: Self, hi: Self) -> Self;
    /// `f(self)` from `value = f(self.re())` and, for a dual only, `slope = f'(self.re())`:
    /// how a function with its own `f64` algorithm gets its derivative.
    fn chain(self, value: f64, slope: impl FnOnce() -> f64) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn cst(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn ln(self) -> f64 {
        f64::ln(self)
    }
    #[inline(always)]
    fn ln_1p(self) -> f64 {
        f64::ln_1p(self)
    }
    #[inline(always)]
    fn hypot(self, other: f64) -> f64 {
        f64::hypot(self, other)
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn copysign(self, sign: f64) -> f64 {
        f64::copysign(self, sign)
    }
    #[inline(always)]
    fn mul_add(self, a: f64, b: f64) -> f64 {
        f64::mul_add(self, a, b)
    }
    #[inline(always)]
    fn sin_cos(self) -> (f64, f64) {
        crate::integrator::sin_cos(self)
    }
    #[inline(always)]
    fn atan2(self, x: f64) -> f64 {
        f64::atan2(self, x)
    }
    #[inline(always)]
    fn clamp(self, lo: f64, hi: f64) -> f64 {
        f64::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn chain(self, value: f64, _slope: impl FnOnce() -> f64) -> f64 {
        value
    }
}

/// A value and its derivatives along `K` directions at once (`K` columns of a Jacobian in
/// one pass).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const K: usize> {
    pub re: f64,
    pub eps: [f64; K],
}

impl<const K: usize> Default for Dual<K> {
    fn default() -> Self {
        Dual::constant(0.0)
    }
}

impl<const K: usize> Dual<K> {
    pub const fn constant(re: f64) -> Self {
        Dual { re, eps: [0.0; K] }
    }

    /// The `k`-th of `K` independent variables, at `re`.
    pub fn variable(re: f64, k: usize) -> Self {
        let mut eps = [0.0; K];
        eps[k] = 1.0;
        Dual { re, eps }
    }

    /// `re` with tangent `eps`.
    pub const fn new(re: f64, eps: [f64; K]) -> Self {
        Dual { re, eps }
    }

    #[inline(always)]
    fn with(re: f64, f: impl Fn(usize) -> f64) -> Self {
        Dual {
            re,
            eps: std::array::from_fn(f),
        }
    }

    #[inline(always)]
    fn scaled(self, re: f64, slope: f64) -> Self {
        Dual::with(re, |k| self.eps[k] * slope)
    }
}

impl<const K: usize> Add for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Dual::with(self.re + b.re, |k| self.eps[k] + b.eps[k])
    }
}

impl<const K: usize> Sub for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        Dual::with(self.re - b.re, |k| self.eps[k] - b.eps[k])
    }
}

impl<const K: usize> Mul for Dual<K> {
    type Output = Self;
    #[allow(clippy::suspicious_arithmetic_impl)] // the product rule
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        Dual::with(self.re * b.re, |k| self.eps[k] * b.re + self.re * b.eps[k])
    }
}

impl<const K: usize> Div for Dual<K> {
    type Output = Self;
    /// `(a' - q b') / b` with `q = a / b`: no `b^2` to overflow.
    #[allow(clippy::suspicious_arithmetic_impl)] // the quotient rule
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        let q = self.re / b.re;
        Dual::with(q, |k| (self.eps[k] - q * b.eps[k]) / b.re)
    }
}

impl<const K: usize> Neg for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Dual::with(-self.re, |k| -self.eps[k])
    }
}

impl<const K: usize> Add<f64> for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: f64) -> Self {
        Dual {
            re: self.re + b,
            eps: self.eps,
        }
    }
}

impl<const K: usize> Sub<f64> for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: f64) -> Self {
        Dual {
            re: self.re - b,
            eps: self.eps,
        }
    }
}

impl<const K: usize> Mul<f64> for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, b: f64) -> Self {
        self.scaled(self.re * b, b)
    }
}

impl<const K: usize> Div<f64> for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn div(self, b: f64) -> Self {
        Dual::with(self.re / b, |k| self.eps[k] / b)
    }
}

impl<const K: usize> AddAssign for Dual<K> {
    #[inline(always)]
    fn add_assign(&mut self, b: Self) {
        *self = *self + b;
    }
}

/// `sqrt(a^2 + b^2)`: one square root where the sum of the squares is normal and finite (every
/// ordinary state: then the smaller square's underflow is below its rounding), else `hypot`.
#[inline]
pub fn norm<T: Real>(a: T, b: T) -> T {
    let q = a * a + b * b;
    if q.re() > 1e-300 && q.re() < 1e300 {
        q.sqrt()
    } else {
        a.hypot(b)
    }
}

/// `+1` or `-1` by the sign bit (so `-0` gives `-1`): the slope of `|x|`.
#[inline(always)]
fn sign_bit(x: f64) -> f64 {
    1.0f64.copysign(x)
}

impl<const K: usize> Real for Dual<K> {
    #[inline(always)]
    fn cst(x: f64) -> Self {
        Dual::constant(x)
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self.re
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let s = self.re.sqrt();
        self.scaled(s, 0.5 / s)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        Dual::with(self.re.ln(), |k| self.eps[k] / self.re)
    }
    #[inline(always)]
    fn ln_1p(self) -> Self {
        Dual::with(self.re.ln_1p(), |k| self.eps[k] / (1.0 + self.re))
    }
    /// The derivative `(a a' + b b') / h` as `(a/h) a' + (b/h) b'` (no square to overflow);
    /// 0 at the origin.
    #[inline(always)]
    fn hypot(self, b: Self) -> Self {
        let h = self.re.hypot(b.re);
        let (ca, cb) = if h > 0.0 {
            (self.re / h, b.re / h)
        } else {
            (0.0, 0.0)
        };
        Dual::with(h, |k| ca * self.eps[k] + cb * b.eps[k])
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.scaled(self.re.abs(), sign_bit(self.re))
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        let re = self.re.copysign(sign.re);
        self.scaled(re, sign_bit(re) * sign_bit(self.re))
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        Dual::with(self.re.mul_add(a.re, b.re), |k| {
            self.eps[k] * a.re + self.re * a.eps[k] + b.eps[k]
        })
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = crate::integrator::sin_cos(self.re);
        (self.scaled(s, c), self.scaled(c, -s))
    }
    /// `(x y' - y x') / (x^2 + y^2)`, formed as `((x/h) y' - (y/h) x') / h`; 0 at the origin.
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        let h = self.re.hypot(x.re);
        let (cy, cx) = if h > 0.0 {
            (x.re / h / h, self.re / h / h)
        } else {
            (0.0, 0.0)
        };
        Dual::with(self.re.atan2(x.re), |k| cy * self.eps[k] - cx * x.eps[k])
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        if self.re < lo.re {
            lo
        } else if self.re > hi.re {
            hi
        } else {
            self
        }
    }
    #[inline(always)]
    fn chain(self, value: f64, slope: impl FnOnce() -> f64) -> Self {
        self.scaled(value, slope())
    }
}

/// The point `y` moving along `dy`: each state a dual with its one tangent.
pub fn along<const N: usize>(
    y: &nalgebra::SVector<f64, N>,
    dy: &nalgebra::SVector<f64, N>,
) -> [Dual<1>; N] {
    std::array::from_fn(|i| Dual::new(y[i], [dy[i]]))
}

/// `values` moving along the first `M` entries of `seeds` (a missing seed is 0).
pub fn along_inputs<const M: usize>(values: [f64; M], seeds: &[f64]) -> [Dual<1>; M] {
    debug_assert_eq!(seeds.len(), M, "one seed per continuous input");
    std::array::from_fn(|k| Dual::new(values[k], [seeds.get(k).copied().unwrap_or(0.0)]))
}

/// The state `y` as duals seeded in the states `vars` (`vars[k]` is direction `k`), the
/// others constant.
pub fn seeded<const N: usize, const K: usize>(
    y: &nalgebra::SVector<f64, N>,
    vars: [usize; K],
) -> [Dual<K>; N] {
    let mut d = y.data.0[0].map(Dual::constant);
    for (k, &j) in vars.iter().enumerate() {
        d[j] = Dual::variable(y[j], k);
    }
    d
}

/// Writes the tangents of `dy` (rows `rows`) into the columns `vars` of `jac`.
pub fn tangent_columns<const N: usize, const K: usize>(
    dy: &[Dual<K>; N],
    rows: impl Iterator<Item = usize>,
    vars: [usize; K],
    jac: &mut nalgebra::SMatrix<f64, N, N>,
) {
    for i in rows {
        for (k, &j) in vars.iter().enumerate() {
            jac[(i, j)] = dy[i].eps[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `f` on a dual at `x` against a central difference of `f` on `f64`.
    fn check(name: &str, f: impl Fn(Dual<1>) -> Dual<1>, g: impl Fn(f64) -> f64, x: f64) {
        let d = f(Dual::variable(x, 0));
        assert_eq!(d.re.to_bits(), g(x).to_bits(), "{name}({x}): value");
        let h = 1e-6 * x.abs().max(1e-3);
        let fd = (g(x + h) - g(x - h)) / (2.0 * h);
        assert!(
            (d.eps[0] - fd).abs() <= 1e-7 * fd.abs().max(1.0),
            "{name}({x}): {} vs {fd}",
            d.eps[0]
        );
    }

    #[test]
    fn every_operation_has_the_f64_value_and_the_derivative_of_a_central_difference() {
        let c = Dual::<1>::constant(0.7);
        for x in [0.3, 1.7, -2.2, 40.0] {
            check("add", |d| d + c + 2.0, |x| x + 0.7 + 2.0, x);
            check("sub", |d| c - d - 2.0, |x| 0.7 - x - 2.0, x);
            check("mul", |d| d * d * 3.0, |x| x * x * 3.0, x);
            check("div", |d| (c / d) / 3.0, |x| (0.7 / x) / 3.0, x);
            check("neg", |d| -d, |x| -x, x);
            check("abs", |d| d.abs(), f64::abs, x);
            check(
                "hypot",
                |d| d.hypot(d * 2.0 + 1.0),
                |x| x.hypot(2.0 * x + 1.0),
                x,
            );
            check(
                "copysign",
                |d| d.copysign(-d * d),
                |x| x.copysign(-x * x),
                x,
            );
            check("fma", |d| d.mul_add(d, c), |x| x.mul_add(x, 0.7), x);
            check(
                "sin",
                |d| d.sin_cos().0,
                |x| crate::integrator::sin_cos(x).0,
                x,
            );
            check(
                "cos",
                |d| d.sin_cos().1,
                |x| crate::integrator::sin_cos(x).1,
                x,
            );
            check(
                "atan2",
                |d| (d * d).atan2(d - 1.0),
                |x| (x * x).atan2(x - 1.0),
                x,
            );
            check(
                "chain",
                |d| d.chain(x.asinh(), || 1.0 / (1.0 + x * x).sqrt()),
                f64::asinh,
                x,
            );
            check(
                "clamp",
                |d| d.clamp(c - 1.0, c + 1.0),
                |x| x.clamp(0.7 - 1.0, 0.7 + 1.0),
                x * 0.4,
            );
        }
        for x in [0.3, 1.7, 40.0] {
            check("sqrt", Real::sqrt, f64::sqrt, x);
            check("ln", Real::ln, f64::ln, x);
            check("ln_1p", Real::ln_1p, f64::ln_1p, x);
        }
    }

    #[test]
    fn at_the_kinks_the_derivatives_are_finite_and_one_sided() {
        let zero = Dual::<1>::variable(0.0, 0);
        assert_eq!(zero.hypot(zero).eps, [0.0]);
        assert_eq!(zero.atan2(zero).eps, [0.0]);
        assert_eq!(zero.abs().eps, [1.0]);
        assert_eq!((-zero).abs().eps, [1.0]);
        let x = Dual::<2>::new(5.0, [1.0, 2.0]);
        let (lo, hi) = (Dual::new(-1.0, [3.0, 0.0]), Dual::new(1.0, [0.0, 4.0]));
        assert_eq!(x.clamp(lo, hi), hi);
        assert_eq!((-x).clamp(lo, hi), lo);
    }
}

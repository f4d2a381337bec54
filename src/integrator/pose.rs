//! A planar pose `(X, Y, psi)` integrated from the body velocities `(u, v, r)` by quadrature of
//! their dense output, instead of by the method's step.
//!
//! Why: the pose does not feed back, and in a steady turn `(u, v, r)` are constant while the
//! pose moves on a circle. Integrated by the method, the position error limits the step there;
//! integrated as `psi = psi0 + int r`, `X + iY = Z0 + e^{i psi0} int (u + iv) e^{i (psi - psi0)}`
//! over the cubic Hermite interpolant of `(u, v, r)`, it is exact for constant velocities, and
//! the step is set by the velocities alone (the pose is left out of the error norm). A landing
//! that leaves its end slope to the next call (the solver's `estimate`) integrates the
//! quadratic through both ends and the start's slope instead, of its method's order 2.
//!
//! The integrand is interpolated at 8 Gauss-Legendre nodes (4 on a short arc where they do as
//! well: [`few_nodes_suffice`]) and the interpolant integrated in closed form: at the step's
//! end that is 8-point Gauss-Legendre (exact to degree 15), and every point inside the step
//! costs one polynomial evaluation and no sine. With the heading change per step capped by
//! [`max_turn`] the interpolation error inside a step stays below a hundredth of the relative
//! tolerance, of the distance run; at the step's end the quadrature is exact to round-off for
//! the arcs allowed (so that error does not accumulate; 4-point Gauss-Legendre is within 3e-13
//! of the distance on the turns it is given).
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// Which states form a planar pose driven by body-frame velocities: `dX/dt = u cos psi -
/// v sin psi`, `dY/dt = u sin psi + v cos psi`, `dpsi/dt = r`, where no derivative depends on
/// `X`, `Y` or `psi`. An [`OdeSystem`](super::OdeSystem) that declares it gets its pose by
/// quadrature (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Pose {
    pub x: usize,
    pub y: usize,
    pub psi: usize,
    pub u: usize,
    pub v: usize,
    pub r: usize,
}

impl Pose {
    /// Whether state `i` is one of `X, Y, psi` (left out of the error norm).
    #[inline]
    pub(crate) fn is_pose(&self, i: usize) -> bool {
        i == self.x || i == self.y || i == self.psi
    }

    /// Scales the velocities' error estimate in `e` by [`VELOCITY_TIGHTENING`] (the pose's own
    /// entries are left out of the norm by [`is_pose`](Self::is_pose)).
    pub(crate) fn tighten<const N: usize>(&self, e: &mut SVector<f64, N>) {
        let k = VELOCITY_TIGHTENING;
        e[self.u] *= k;
        e[self.v] *= k;
        e[self.r] *= k;
    }

    /// Writes the pose rows of `f` from `y` (the kinematics above).
    pub(crate) fn kinematics<const N: usize>(&self, y: &SVector<f64, N>, f: &mut SVector<f64, N>) {
        let (sin, cos) = sin_cos(y[self.psi]);
        let (u, v) = (y[self.u], y[self.v]);
        f[self.x] = u * cos - v * sin;
        f[self.y] = u * sin + v * cos;
        f[self.psi] = y[self.r];
    }

    /// Whether every index is a state of an `n`-state system.
    fn fits(&self, n: usize) -> bool {
        [self.x, self.y, self.psi, self.u, self.v, self.r]
            .iter()
            .all(|&i| i < n)
    }
}

/// The pose's error is the time integral of the velocities' errors, which persist for the
/// velocity dynamics' time constant: with the pose out of the error norm, the velocities are
/// held to this factor tighter than the tolerance says. Measured on the Fig. 11 run at rtol
/// 1e-6 (final-state error; the method's pose 4.5e-6 in 3022 steps): 1 gives 1.9e-5 in 855
/// steps, 3 gives 4.3e-6 in 1123, 5 gives 2.1e-6 in 1291; 4 keeps the default tolerance more
/// accurate than integrating the pose by the method, at 2.5x fewer steps.
pub(crate) const VELOCITY_TIGHTENING: f64 = 4.0;

/// Largest heading change over one step [rad] at relative tolerance `rtol`: it bounds the
/// interpolation error inside a step, which grows as the 8th power of the turn (a steady turn:
/// 1.2e-13 of the distance run at 0.5 rad, 3.1e-11 at 1 rad, 7.7e-9 at 2 rad). Where that
/// error is half a hundredth of `rtol`: `(0.005 rtol / 3.1e-11)^(1/8)`, within `[0.5, pi/2]`
/// (0.5 rad from rtol 1e-11 down). Three square roots.
pub(crate) fn max_turn(rtol: f64) -> f64 {
    let turn = (rtol * (0.005 / 3.1e-11)).sqrt().sqrt().sqrt();
    turn.clamp(MIN_TURN, MAX_TURN)
}

/// Whether 4 nodes interpolate the integrand `g = (u + iv) e^{i phi}` of a step within half a
/// hundredth of `rtol` of the distance run, as [`max_turn`] holds 8 nodes: a cubic's
/// interpolant at the nodes misses `g`'s `theta^4` term `g4` by `g4` times the node polynomial,
/// whose integral over `[0, theta]` is at most [`FEW_NODES_ERROR`]; `|g4|` is bounded from the
/// Hermite cubics of `u, v` and the turn's coefficients `a_k` (`e^{i phi}`'s Taylor terms), the
/// larger of `|u|, |v|` at the start (within `sqrt 2` below the speed) taken as the distance's
/// rate. Only for turns up to 0.5 rad, where the higher terms are smaller still. New inputs at
/// every millisecond turn a step some 0.003 rad: half the sines and a quarter of the
/// interpolant's products.
#[inline(always)]
fn few_nodes_suffice(hu: &[f64; 4], hv: &[f64; 4], psi: &[f64; 5], rtol: f64) -> bool {
    let [a1, a2, a3, a4] = [psi[1].abs(), psi[2].abs(), psi[3].abs(), psi[4].abs()];
    if a1 + a2 + a3 + a4 > 0.5 {
        return false;
    }
    // |E_k|, the theta^k coefficients of e^{i phi}, bounded term by term.
    let e1 = a1;
    let e2 = a2 + 0.5 * a1 * a1;
    let e3 = a3 + a1 * a2 + a1 * a1 * a1 / 6.0;
    let e4 = a4 + 0.5 * a2 * a2 + a1 * a3 + 0.5 * a1 * a1 * a2 + a1 * a1 * a1 * a1 / 24.0;
    let w = |j: usize| hu[j].abs() + hv[j].abs();
    let g4 = w(0) * e4 + w(1) * e3 + w(2) * e2 + w(3) * e1;
    g4 * FEW_NODES_ERROR <= 0.005 * rtol * hu[0].abs().max(hv[0].abs())
}

/// `max |int_0^theta prod_k (t - theta_k) dt|` over `[0, 1]` for the 4 nodes `theta_k` (the
/// steady turn's interior error, 2.45e-5 turn^4 of the distance, is this times `turn^4 / 24`).
const FEW_NODES_ERROR: f64 = 5.9e-4;

/// The longest step [s] the pose's interpolation allows from yaw rate `r` and yaw acceleration
/// `dr` at relative tolerance `rtol`: the turn `|r| h` at most [`max_turn`], and the change of
/// the turn rate's share `|dr| h^2 / 2` at most 0.5 rad (a chirp, which costs more accuracy
/// than a steady turn: 9e-9 of the distance at 0.5 rad with `r` from 0.1 to 1.2 rad/s).
pub(crate) fn max_step(rtol: f64, r: f64, dr: f64) -> f64 {
    let mut h = f64::INFINITY;
    if r != 0.0 {
        h = max_turn(rtol) / r.abs();
    }
    if dr != 0.0 {
        h = h.min((2.0 * MAX_CHIRP / dr.abs()).sqrt());
    }
    h
}

/// Bounds of [`max_turn`] [rad].
const MIN_TURN: f64 = 0.5;
const MAX_TURN: f64 = std::f64::consts::FRAC_PI_2;
/// Largest `|dr/dt| h^2 / 2` over one step [rad] (see [`max_step`]).
const MAX_CHIRP: f64 = 0.5;

const M: usize = 8;

/// Gauss-Legendre nodes on [-1, 1].
#[allow(clippy::excessive_precision)]
const NODES: [f64; M] = [
    -0.960_289_856_497_536_3,
    -0.796_666_477_413_626_7,
    -0.525_532_409_916_329,
    -0.183_434_642_495_649_8,
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];

/// `LAGRANGE[j][k]`: coefficient of `s^j` in the Lagrange polynomial of node `k`, i.e. the
/// inverse of the Vandermonde matrix `V[k][j] = s_k^j` (Gauss-Jordan at compile time).
const LAGRANGE: [[f64; M]; M] = vandermonde_inverse(&NODES);

/// The 4 Gauss-Legendre nodes of a short arc ([`few_nodes_suffice`]) and their Lagrange basis.
#[allow(clippy::excessive_precision)]
const NODES4: [f64; 4] = [
    -0.861_136_311_594_052_6,
    -0.339_981_043_584_856_3,
    0.339_981_043_584_856_3,
    0.861_136_311_594_052_6,
];
const LAGRANGE4: [[f64; 4]; 4] = vandermonde_inverse(&NODES4);

const fn vandermonde_inverse<const M: usize>(s: &[f64; M]) -> [[f64; M]; M] {
    let mut a = [[0.0; M]; M];
    let mut inv = [[0.0; M]; M];
    let mut k = 0;
    while k < M {
        let mut p = 1.0;
        let mut j = 0;
        while j < M {
            a[k][j] = p;
            p *= s[k];
            j += 1;
        }
        inv[k][k] = 1.0;
        k += 1;
    }
    // inv = V^-1 by Gauss-Jordan with partial pivoting on V.
    let mut c = 0;
    while c < M {
        let mut piv = c;
        let mut i = c + 1;
        while i < M {
            if a[i][c].abs() > a[piv][c].abs() {
                piv = i;
            }
            i += 1;
        }
        let (ra, ri) = (a[c], inv[c]);
        a[c] = a[piv];
        inv[c] = inv[piv];
        a[piv] = ra;
        inv[piv] = ri;
        let d = a[c][c];
        let mut j = 0;
        while j < M {
            a[c][j] /= d;
            inv[c][j] /= d;
            j += 1;
        }
        let mut i = 0;
        while i < M {
            if i != c {
                let f = a[i][c];
                let mut j = 0;
                while j < M {
                    a[i][j] -= f * a[c][j];
                    inv[i][j] -= f * inv[c][j];
                    j += 1;
                }
            }
            i += 1;
        }
        c += 1;
    }
    // V x = e gives x = V^-1 e: row j of V^-1 holds the s^j coefficients of every l_k.
    inv
}

/// Cubic Hermite coefficients in `theta` on `[0, 1]` from end values and `h`-scaled slopes.
#[inline]
fn hermite(y0: f64, y1: f64, d0: f64, d1: f64) -> [f64; 4] {
    let dy = y1 - y0;
    [y0, d0, 3.0 * dy - 2.0 * d0 - d1, d0 + d1 - 2.0 * dy]
}

#[inline]
fn horner<const K: usize>(c: &[f64; K], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

/// `(sin phi, cos phi)` within 6e-16 absolutely for a heading change `|phi| <= 2` (a step
/// turns at most [`MAX_TURN`] and its Hermite little more), by the Taylor series of the half
/// angle (`|phi / 2| <= 1`, the first term left out below 1e-17) and the double-angle
/// formulas; IEEE arithmetic alone, so the same bits on every platform, in about a third of
/// the `libm` crate's time, without range reduction. Beyond, the `libm` crate's.
#[inline]
fn half_angle_series(phi: f64) -> (f64, f64) {
    if phi.is_nan() || phi.abs() > 2.0 {
        return phi.sin_cos();
    }
    let x = 0.5 * phi;
    let z = x * x;
    let (z2, z4) = (z * z, z * z * (z * z));
    // sin x = x P(z), cos x = Q(z), Estrin's scheme in z, z^2, z^4, z^8.
    const S: [f64; 9] = [
        1.0,
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
        1.0 / 355_687_428_096_000.0,
    ];
    const C: [f64; 10] = [
        1.0,
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
        -1.0 / 6_402_373_705_728_000.0,
    ];
    let pair = |c: &[f64], k: usize| c[k] + z * c[k + 1];
    let p = (pair(&S, 0) + z2 * pair(&S, 2)) + z4 * ((pair(&S, 4) + z2 * pair(&S, 6)) + z4 * S[8]);
    let q = (pair(&C, 0) + z2 * pair(&C, 2))
        + z4 * ((pair(&C, 4) + z2 * pair(&C, 6)) + z4 * pair(&C, 8));
    let (s, c) = (x * p, q);
    // cos 2x = (c - s)(c + s): c - s is exact where it cancels (Sterbenz).
    (2.0 * s * c, (c - s) * (c + s))
}

/// [`half_angle_series`] for the turn inside a step: where `|phi| <= 1/8` (a short step's
/// turn, every node of it) five terms of each half-angle series, the terms left out below
/// 3e-19 of each. The heading's [`sin_cos`] keeps the full series: its reduced angles spread
/// over `[-pi/4, pi/4]`, where this branch would be a coin toss.
#[inline]
fn sin_cos_of_turn(phi: f64) -> (f64, f64) {
    let x = 0.5 * phi;
    let z = x * x;
    if z <= 1.0 / 256.0 {
        const S: [f64; 5] = [1.0, -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362_880.0];
        const C: [f64; 5] = [1.0, -1.0 / 2.0, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40_320.0];
        let p = 1.0 + z * (S[1] + z * (S[2] + z * (S[3] + z * S[4])));
        let q = 1.0 + z * (C[1] + z * (C[2] + z * (C[3] + z * C[4])));
        let s = x * p;
        return (2.0 * s * q, (q - s) * (q + s));
    }
    half_angle_series(phi)
}

/// `(sin x, cos x)` within 5e-16 absolutely for `|x| <= 1e5` (a heading of 16,000 turns): `x`
/// less `k pi/2` in three parts (the first two of 33 bits, so that `k` times each is exact and
/// the first difference too), [`half_angle_series`] of the rest (`|r| <= pi/4`) and the quadrant.
/// IEEE arithmetic alone, so the same bits on every platform, in about half the `libm` crate's
/// time (its general reduction, kernels and call). Beyond, the `libm` crate's.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    use std::f64::consts::FRAC_2_PI;
    // pi/2 = P1 + P2 + P3 (to 2^-119; from 60 digits).
    const P1: f64 = 1.5707963267341256;
    const P2: f64 = 6.077100506303966e-11;
    const P3: f64 = 2.0222662487959506e-21;
    // k = x / (pi/2) rounded: the shifted sum's low bits (its mantissa is 2^51 + k).
    const SHIFT: f64 = 6755399441055744.0;
    if x.is_nan() || x.abs() > 1e5 {
        return x.sin_cos();
    }
    let shifted = x * FRAC_2_PI + SHIFT;
    let k = shifted - SHIFT;
    let r = ((x - k * P1) - k * P2) - k * P3;
    let (s, c) = half_angle_series(r);
    match shifted.to_bits() & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// The coefficients in `s` of the polynomial through the integrand `(u + iv) e^{i phi}` at the
/// nodes `nodes` (real and imaginary parts), from the Hermite cubics of `u`, `v` and the turn
/// polynomial `psi` in `theta`.
#[inline(always)]
fn interpolant<const K: usize>(
    nodes: &[f64; K],
    lagrange: &[[f64; K]; K],
    hu: &[f64; 4],
    hv: &[f64; 4],
    psi: &[f64; 5],
) -> ([f64; K], [f64; K]) {
    let (mut gx, mut gy) = ([0.0; K], [0.0; K]);
    for (k, &s) in nodes.iter().enumerate() {
        let th = 0.5 * (1.0 + s);
        let (u, v) = (horner(hu, th), horner(hv, th));
        let phi = horner(psi, th) - psi[0];
        let (sin, cos) = sin_cos_of_turn(phi);
        let (ax, ay) = (u * cos - v * sin, u * sin + v * cos);
        for j in 0..K {
            gx[j] += lagrange[j][k] * ax;
            gy[j] += lagrange[j][k] * ay;
        }
    }
    (gx, gy)
}

/// The pose over one step `[t0, t0 + h]`, as polynomials in `theta = (t - t0) / h`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct PoseArc {
    /// Which states it writes.
    pose: Pose,
    /// `psi(theta)`, degree 4.
    psi: [f64; 5],
    /// `X + iY = z0 + e^{i psi0} (G_x + i G_y)`; `G(s) = s P(s) + k`, `s = 2 theta - 1`.
    x0: f64,
    y0: f64,
    cos0: f64,
    sin0: f64,
    gx: [f64; M],
    gy: [f64; M],
    kx: f64,
    ky: f64,
}

impl PoseArc {
    /// The arc from `(y0, f0)` to the velocities `y1, f1` over `h`, on 4 nodes where they
    /// interpolate it within relative tolerance `rtol` ([`few_nodes_suffice`]), else on 8.
    pub(crate) fn new<const N: usize>(
        p: &Pose,
        h: f64,
        y0: &SVector<f64, N>,
        f0: &SVector<f64, N>,
        y1: &SVector<f64, N>,
        f1: &SVector<f64, N>,
        rtol: f64,
    ) -> Self {
        let herm = |i: usize| hermite(y0[i], y1[i], h * f0[i], h * f1[i]);
        let (hu, hv, hr) = (herm(p.u), herm(p.v), herm(p.r));
        let psi = [
            y0[p.psi],
            h * hr[0],
            h * hr[1] / 2.0,
            h * hr[2] / 3.0,
            h * hr[3] / 4.0,
        ];
        let (mut gx, mut gy) = ([0.0; M], [0.0; M]);
        if few_nodes_suffice(&hu, &hv, &psi, rtol) {
            let (x4, y4) = interpolant(&NODES4, &LAGRANGE4, &hu, &hv, &psi);
            gx[..4].copy_from_slice(&x4);
            gy[..4].copy_from_slice(&y4);
        } else {
            (gx, gy) = interpolant(&NODES, &LAGRANGE, &hu, &hv, &psi);
        }
        // dt = h/2 ds: the s^j term integrates to (h/2) (s^{j+1} - (-1)^{j+1}) / (j+1).
        let (mut kx, mut ky, mut sign) = (0.0, 0.0, 1.0);
        for j in 0..M {
            let w = 0.5 * h / (j + 1) as f64;
            gx[j] *= w;
            gy[j] *= w;
            kx += sign * gx[j];
            ky += sign * gy[j];
            sign = -sign;
        }
        let (sin0, cos0) = sin_cos(psi[0]);
        PoseArc {
            pose: *p,
            psi,
            x0: y0[p.x],
            y0: y0[p.y],
            cos0,
            sin0,
            gx,
            gy,
            kx,
            ky,
        }
    }

    /// Writes `X, Y, psi` at `theta` into `y`.
    pub(crate) fn write<const N: usize>(&self, theta: f64, y: &mut SVector<f64, N>) {
        let p = &self.pose;
        let s = 2.0 * theta - 1.0;
        let gx = s * horner(&self.gx, s) + self.kx;
        let gy = s * horner(&self.gy, s) + self.ky;
        y[p.x] = self.x0 + self.cos0 * gx - self.sin0 * gy;
        y[p.y] = self.y0 + self.sin0 * gx + self.cos0 * gy;
        y[p.psi] = horner(&self.psi, theta);
    }

    /// Whether it writes states of an `n`-state system, with finite coefficients.
    pub(crate) fn is_valid(&self, n: usize) -> bool {
        let all = |c: &[f64]| c.iter().all(|v| v.is_finite());
        self.pose.fits(n)
            && all(&self.psi)
            && all(&self.gx)
            && all(&self.gy)
            && all(&[self.x0, self.y0, self.cos0, self.sin0, self.kx, self.ky])
    }
}

/// `[X, Y, psi, u, v, r]`: the pose of the tests' six-state systems.
#[cfg(test)]
pub(crate) const P: Pose = Pose {
    x: 0,
    y: 1,
    psi: 2,
    u: 3,
    v: 4,
    r: 5,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::needless_range_loop)] // k names a column of LAGRANGE
    fn lagrange_basis_is_one_at_its_node_and_zero_at_the_others() {
        for k in 0..M {
            for (i, &s) in NODES.iter().enumerate() {
                let col: [f64; M] = std::array::from_fn(|j| LAGRANGE[j][k]);
                let want = if i == k { 1.0 } else { 0.0 };
                assert!((horner(&col, s) - want).abs() < 1e-12, "{k} {i}");
            }
        }
    }

    #[test]
    fn the_turns_sine_and_cosine_agree_with_the_libm_crates() {
        let mut worst = 0.0f64;
        for i in -400_000..=400_000 {
            let phi = i as f64 * 5e-6 + 1e-9 * (i % 7) as f64;
            let (s, c) = sin_cos_of_turn(phi);
            worst = worst
                .max((s - libm::sin(phi)).abs())
                .max((c - libm::cos(phi)).abs());
        }
        assert!(worst <= 6e-16, "{worst:e}");
        // A short step's turn (the short series): the sine to a couple of ulps, relatively.
        let mut worst = 0.0f64;
        for i in 1..=100_000 {
            let phi = i as f64 * 1.25e-6 * (1.0 + 1e-7 * (i % 11) as f64);
            let want = libm::sin(phi);
            worst = worst.max(((sin_cos_of_turn(phi).0 - want) / want).abs());
        }
        assert!(worst <= 4.5e-16, "{worst:e}");
        assert_eq!(sin_cos_of_turn(0.0), (0.0, 1.0));
        assert_eq!(sin_cos_of_turn(-0.0).0.to_bits(), (-0.0f64).to_bits());
        // Beyond 2 rad the library's, bit for bit.
        for phi in [2.0 + 1e-15, -7.5, 1e6, f64::NAN] {
            let (s, c) = sin_cos_of_turn(phi);
            assert_eq!((s.to_bits(), c.to_bits()), {
                let (s, c) = phi.sin_cos();
                (s.to_bits(), c.to_bits())
            });
        }
    }

    #[test]
    fn the_headings_sine_and_cosine_agree_with_the_libm_crates() {
        // Spread over +-1e5, beside multiples of pi/2 (the quadrants' edges, where the
        // reduction cancels most) and at the bound.
        let mut xs: Vec<f64> = (-200_000..=200_000)
            .map(|i| i as f64 * 0.499_999_7 + 1e-7 * (i % 11) as f64)
            .collect();
        for k in -63_000i32..=63_000 {
            let x = k as f64 * std::f64::consts::FRAC_PI_2;
            xs.extend([x, x.next_up(), x.next_down(), x + 1e-9]);
        }
        xs.extend([1e5, -1e5, 5e-324, -5e-324, 1e-300]);
        let mut worst = 0.0f64;
        for &x in &xs {
            let (s, c) = sin_cos(x);
            worst = worst
                .max((s - libm::sin(x)).abs())
                .max((c - libm::cos(x)).abs());
        }
        assert!(worst <= 5e-16, "{worst:e}");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
        // Beyond 1e5 the library's, bit for bit.
        for x in [1e5 + 0.02, -3e7, 1e300, f64::INFINITY, f64::NAN] {
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (ls.to_bits(), lc.to_bits()),
                "{x}"
            );
        }
    }

    #[test]
    fn a_steady_turn_is_a_circle_to_round_off_everywhere_in_the_step() {
        // u, v, r constant: the exact pose is a circular arc (2.9 m long; 1e-12 is round-off).
        let (u, v, r, psi0) = (5.0, -0.6, 0.85, 0.3);
        let y0 = SVector::<f64, 6>::new(10.0, -4.0, psi0, u, v, r);
        let f = SVector::<f64, 6>::new(0.0, 0.0, r, 0.0, 0.0, 0.0);
        let h = MIN_TURN / r;
        let arc = PoseArc::new(&P, h, &y0, &f, &y0, &f, 0.0);
        for th in [0.0, 0.1, 0.37, 0.5, 0.93, 1.0] {
            let t = th * h;
            let (w_re, w_im) = (u, v);
            // int_0^t (u + iv) e^{i r s} ds = (u + iv) (e^{i r t} - 1) / (i r)
            let (s, c) = (r * t).sin_cos();
            let (e_re, e_im) = (c - 1.0, s);
            let (q_re, q_im) = (e_im / r, -e_re / r); // (e^{irt} - 1) / (i r)
            let (g_re, g_im) = (w_re * q_re - w_im * q_im, w_re * q_im + w_im * q_re);
            let (s0, c0) = psi0.sin_cos();
            let want_x = 10.0 + c0 * g_re - s0 * g_im;
            let want_y = -4.0 + s0 * g_re + c0 * g_im;
            let mut y = y0;
            arc.write(th, &mut y);
            assert!(
                (y[0] - want_x).abs() < 1e-12 && (y[1] - want_y).abs() < 1e-12,
                "{th}: {} {}",
                y[0] - want_x,
                y[1] - want_y
            );
            assert!((y[2] - (psi0 + r * t)).abs() < 1e-15);
        }
    }

    #[test]
    fn accelerating_and_turning_harder_matches_a_fine_reference() {
        // r and u linear in time (cubic Hermite is exact for them): compare with a fine
        // midpoint-rule integration of the kinematics.
        let (u0, du, r0, dr, h) = (1.0, 2.0, 0.1, 1.5, 0.4);
        let y0 = SVector::<f64, 6>::new(0.0, 0.0, 0.0, u0, 0.0, r0);
        let y1 = SVector::<f64, 6>::new(0.0, 0.0, 0.0, u0 + du * h, 0.0, r0 + dr * h);
        let f = SVector::<f64, 6>::new(0.0, 0.0, 0.0, du, 0.0, dr);
        let arc = PoseArc::new(&P, h, &y0, &f, &y1, &f, 0.0);
        let n = 200_000;
        let (mut x, mut y) = (0.0, 0.0);
        for i in 0..n {
            let t = (i as f64 + 0.5) * h / n as f64;
            let psi = r0 * t + 0.5 * dr * t * t;
            x += (u0 + du * t) * psi.cos() * h / n as f64;
            y += (u0 + du * t) * psi.sin() * h / n as f64;
        }
        let mut got = y0;
        arc.write(1.0, &mut got);
        assert!(
            (got[0] - x).abs() < 1e-10 && (got[1] - y).abs() < 1e-10,
            "{got}"
        );
        assert!((got[2] - (r0 * h + 0.5 * dr * h * h)).abs() < 1e-15);
    }

    /// The arc over the longest step [`max_step`] allows from `(u0, r0)` with constant rates
    /// `(du, dr)` (the cubic Hermite is exact for them) against a fine midpoint rule, at 40
    /// points inside the step: the largest error over the distance run.
    fn interior_error(rtol: f64, u0: f64, du: f64, r0: f64, dr: f64) -> f64 {
        interior_error_h(max_step(rtol, r0, dr), u0, du, r0, dr, rtol).0
    }

    /// The same over a step of `h`, with the arc.
    fn interior_error_h(h: f64, u0: f64, du: f64, r0: f64, dr: f64, rtol: f64) -> (f64, PoseArc) {
        let v = -0.3 * u0;
        let y0 = SVector::<f64, 6>::new(0.0, 0.0, 0.0, u0, v, r0);
        let y1 = SVector::<f64, 6>::new(0.0, 0.0, 0.0, u0 + du * h, v, r0 + dr * h);
        let f = SVector::<f64, 6>::new(0.0, 0.0, 0.0, du, 0.0, dr);
        let arc = PoseArc::new(&P, h, &y0, &f, &y1, &f, rtol);
        let n = 50_000;
        let (mut x, mut y, mut worst, mut len) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let dt = h / n as f64;
        for i in 0..n {
            let t = (i as f64 + 0.5) * dt;
            let (s, c) = (r0 * t + 0.5 * dr * t * t).sin_cos();
            let u = u0 + du * t;
            x += (u * c - v * s) * dt;
            y += (u * s + v * c) * dt;
            len += u.hypot(v) * dt;
            if (i + 1) % (n / 40) == 0 {
                let mut got = y0;
                arc.write((i + 1) as f64 / n as f64, &mut got);
                worst = worst.max((got[0] - x).hypot(got[1] - y));
            }
        }
        (worst / len, arc)
    }

    #[test]
    fn where_four_nodes_are_taken_the_pose_is_within_a_hundredth_of_the_tolerance() {
        let (mut four, mut eight) = (0, 0);
        for rtol in [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10] {
            for (u0, du, r0, dr) in [
                (5.0, 0.0, 0.85, 0.0),
                (5.0, 0.0, 3.0, 0.0),
                (1.0, 2.0, 0.1, 1.5),
                (6.0, -3.0, 2.0, -1.0),
                (0.2, 8.0, -0.5, 20.0),
            ] {
                for h in [1e-3, 1e-2, 0.03, 0.1, 0.3] {
                    if h > max_step(rtol, r0, dr) {
                        continue;
                    }
                    let (err, arc) = interior_error_h(h, u0, du, r0, dr, rtol);
                    if arc.gx[4..].iter().any(|&c| c != 0.0) {
                        eight += 1; // the test above
                        continue;
                    }
                    four += 1;
                    // The midpoint reference is good to ~1e-11 of the distance.
                    let bar = (0.01 * rtol).max(1e-11);
                    assert!(
                        err < bar,
                        "rtol {rtol}, h {h}, {u0} {du} {r0} {dr}: {err:e}"
                    );
                }
            }
        }
        // Both kinds of arc were built.
        assert!(
            four > 20 && eight > 20,
            "{four} arcs on 4 nodes, {eight} on 8"
        );
    }

    #[test]
    fn inside_the_longest_step_the_pose_is_within_a_hundredth_of_the_tolerance() {
        for rtol in [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-12] {
            let turn = max_turn(rtol);
            assert!((MIN_TURN..=MAX_TURN).contains(&turn), "{rtol}: {turn}");
            // Steady turns: the midpoint reference is good to ~2e-11 of the distance.
            for r0 in [0.05, 0.85, 3.0] {
                let err = interior_error(rtol, 5.0, 0.0, r0, 0.0);
                assert!(
                    err < (0.01 * rtol).max(1e-10),
                    "rtol {rtol}, r {r0}: {err:e}"
                );
            }
            // Accelerating into a tightening turn, braking out of one: the yaw acceleration
            // bounds the step (the turn's chirp at most 0.5 rad).
            for (u0, du, r0, dr) in [(1.0, 2.0, 0.1, 1.5), (6.0, -3.0, 2.0, -1.0)] {
                let err = interior_error(rtol, u0, du, r0, dr);
                assert!(err < 2e-8, "rtol {rtol}, {u0} {du} {r0} {dr}: {err:e}");
            }
        }
    }
}

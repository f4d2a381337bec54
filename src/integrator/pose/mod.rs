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
//!
//! A step that lands on the caller's point (every step, with new inputs at every point) is
//! read only at its end: it computes that end alone, by Gauss-Legendre at the same nodes, or at
//! 2 where they are within a millionth of the tolerance of the distance
//! ([`bounds::two_nodes_suffice`]: a millisecond step), and keeps what its arc is built from
//! ([`ArcSource`]) for a time inside it, should one be asked for.
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

mod bounds;
mod nodes;
mod trig;

use bounds::{few_nodes_suffice, turn_bounds, two_nodes_suffice};
use nodes::{LAGRANGE, LAGRANGE4, M, NODES, NODES2, NODES4, WEIGHTS, WEIGHTS2, WEIGHTS4};
pub use trig::sin_cos;
pub(crate) use trig::sin_cos_of_turn;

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

/// How many nodes a step's end takes ([`ArcSource::write_end`]): 2 where they suffice, else as
/// its arc would.
#[inline(always)]
fn end_nodes(hu: &[f64; 4], hv: &[f64; 4], psi: &[f64; 5], rtol: f64) -> usize {
    match turn_bounds(hu, hv, psi) {
        Some(b) if two_nodes_suffice(&b, rtol) => 2,
        Some(b) if few_nodes_suffice(&b, rtol) => 4,
        _ => M,
    }
}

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

/// The integrand `(u + iv) e^{i phi}` at the nodes `nodes` (real and imaginary parts), from
/// the Hermite cubics of `u`, `v` and the turn polynomial `psi` in `theta`.
#[inline(always)]
fn node_values<const K: usize>(
    nodes: &[f64; K],
    hu: &[f64; 4],
    hv: &[f64; 4],
    psi: &[f64; 5],
) -> ([f64; K], [f64; K]) {
    let (mut ax, mut ay) = ([0.0; K], [0.0; K]);
    for (k, &s) in nodes.iter().enumerate() {
        let th = 0.5 * (1.0 + s);
        let (u, v) = (horner(hu, th), horner(hv, th));
        let phi = horner(psi, th) - psi[0];
        let (sin, cos) = sin_cos_of_turn(phi);
        (ax[k], ay[k]) = (u * cos - v * sin, u * sin + v * cos);
    }
    (ax, ay)
}

/// The coefficients in `s` of the polynomial through the integrand at the nodes (see
/// [`node_values`]).
#[inline(always)]
fn interpolant<const K: usize>(
    nodes: &[f64; K],
    lagrange: &[[f64; K]; K],
    hu: &[f64; 4],
    hv: &[f64; 4],
    psi: &[f64; 5],
) -> ([f64; K], [f64; K]) {
    let (ax, ay) = node_values(nodes, hu, hv, psi);
    let (mut gx, mut gy) = ([0.0; K], [0.0; K]);
    for k in 0..K {
        for j in 0..K {
            gx[j] += lagrange[j][k] * ax[k];
            gy[j] += lagrange[j][k] * ay[k];
        }
    }
    (gx, gy)
}

/// `sum_k weights[k] g(s_k)`: Gauss-Legendre on `[-1, 1]`, the integral of the interpolant
/// at the step's end (see [`node_values`]).
#[inline(always)]
fn quadrature<const K: usize>(
    nodes: &[f64; K],
    weights: &[f64; K],
    hu: &[f64; 4],
    hv: &[f64; 4],
    psi: &[f64; 5],
) -> (f64, f64) {
    let (ax, ay) = node_values(nodes, hu, hv, psi);
    let (mut gx, mut gy) = (0.0, 0.0);
    for k in 0..K {
        gx += weights[k] * ax[k];
        gy += weights[k] * ay[k];
    }
    (gx, gy)
}

/// What a step's pose is made of, beside the step's ends: the velocities' slopes `(u, v, r)`
/// at both ends (a stiff velocity's chord in place of both) and the tolerance that chooses the
/// nodes. A step that lands on the caller's point keeps this instead of its [`PoseArc`]: its
/// end is all a caller reads, [`write_end`](Self::write_end) costs a third of the arc, and
/// a time inside the step, if ever asked for, builds the arc from it, the same bits each time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct ArcSource {
    pose: Pose,
    rtol: f64,
    s0: [f64; 3],
    s1: [f64; 3],
}

impl ArcSource {
    pub(crate) fn new<const N: usize>(
        p: &Pose,
        s0: &SVector<f64, N>,
        s1: &SVector<f64, N>,
        rtol: f64,
    ) -> Self {
        ArcSource {
            pose: *p,
            rtol,
            s0: [s0[p.u], s0[p.v], s0[p.r]],
            s1: [s1[p.u], s1[p.v], s1[p.r]],
        }
    }

    /// The Hermite cubics of `u, v` and the turn `psi(theta)` over the step of `h` from `y0`
    /// to `y1`'s velocities.
    #[inline(always)]
    fn polynomials<const N: usize>(
        &self,
        h: f64,
        y0: &SVector<f64, N>,
        y1: &SVector<f64, N>,
    ) -> ([f64; 4], [f64; 4], [f64; 5]) {
        let p = &self.pose;
        let herm = |k: usize, i: usize| hermite(y0[i], y1[i], h * self.s0[k], h * self.s1[k]);
        let (hu, hv, hr) = (herm(0, p.u), herm(1, p.v), herm(2, p.r));
        let psi = [
            y0[p.psi],
            h * hr[0],
            h * hr[1] / 2.0,
            h * hr[2] / 3.0,
            h * hr[3] / 4.0,
        ];
        (hu, hv, psi)
    }

    /// The arc over the step of `h` from `y0` to `y1`, on 4 nodes where they interpolate it
    /// within the tolerance ([`few_nodes_suffice`]), else on 8.
    #[inline(always)]
    pub(crate) fn arc<const N: usize>(
        &self,
        h: f64,
        y0: &SVector<f64, N>,
        y1: &SVector<f64, N>,
    ) -> PoseArc {
        let (hu, hv, psi) = self.polynomials(h, y0, y1);
        let p = &self.pose;
        let (mut gx, mut gy) = ([0.0; M], [0.0; M]);
        if turn_bounds(&hu, &hv, &psi).is_some_and(|b| few_nodes_suffice(&b, self.rtol)) {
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

    /// Writes the pose at the step's end into `y1` (which holds its velocities): the
    /// quadrature at the nodes [`arc`](Self::arc) would choose, without the interpolant.
    pub(crate) fn write_end<const N: usize>(
        &self,
        h: f64,
        y0: &SVector<f64, N>,
        y1: &mut SVector<f64, N>,
    ) {
        let (hu, hv, psi) = self.polynomials(h, y0, y1);
        let (gx, gy) = match end_nodes(&hu, &hv, &psi, self.rtol) {
            2 => quadrature(&NODES2, &WEIGHTS2, &hu, &hv, &psi),
            4 => quadrature(&NODES4, &WEIGHTS4, &hu, &hv, &psi),
            _ => quadrature(&NODES, &WEIGHTS, &hu, &hv, &psi),
        };
        let (gx, gy) = (0.5 * h * gx, 0.5 * h * gy);
        let (sin0, cos0) = sin_cos(psi[0]);
        let p = &self.pose;
        y1[p.x] = y0[p.x] + cos0 * gx - sin0 * gy;
        y1[p.y] = y0[p.y] + sin0 * gx + cos0 * gy;
        y1[p.psi] = horner(&psi, 1.0);
    }

    /// Whether it is for states of an `n`-state system, with finite slopes and tolerance.
    pub(crate) fn is_valid(&self, n: usize) -> bool {
        self.pose.fits(n)
            && self.rtol.is_finite()
            && self.s0.iter().chain(&self.s1).all(|v| v.is_finite())
    }
}

/// A step's pose: its arc, or what it is built from (a step that lands on the caller's point).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) enum Arc {
    Built(PoseArc),
    Deferred(ArcSource),
}

impl Arc {
    /// Writes `X, Y, psi` at `theta` inside the step of `h` from `y0` to `y1` into `y`.
    pub(crate) fn write<const N: usize>(
        &self,
        h: f64,
        y0: &SVector<f64, N>,
        y1: &SVector<f64, N>,
        theta: f64,
        y: &mut SVector<f64, N>,
    ) {
        match self {
            Arc::Built(arc) => arc.write(theta, y),
            Arc::Deferred(source) => source.arc(h, y0, y1).write(theta, y),
        }
    }

    pub(crate) fn is_valid(&self, n: usize) -> bool {
        match self {
            Arc::Built(arc) => arc.is_valid(n),
            Arc::Deferred(source) => source.is_valid(n),
        }
    }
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
    /// The arc from `(y0, f0)` to the velocities `y1, f1` over `h` ([`ArcSource::arc`]).
    #[cfg(test)]
    pub(crate) fn new<const N: usize>(
        p: &Pose,
        h: f64,
        y0: &SVector<f64, N>,
        f0: &SVector<f64, N>,
        y1: &SVector<f64, N>,
        f1: &SVector<f64, N>,
        rtol: f64,
    ) -> Self {
        ArcSource::new(p, f0, f1, rtol).arc(h, y0, y1)
    }

    /// Writes `X, Y, psi` at `theta` into `y`.
    #[inline(always)]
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
    fn a_steps_end_by_its_quadrature_is_within_a_millionth_of_the_tolerance() {
        // The end alone (write_end) against the arc's end and against the fine midpoint rule,
        // over steps from a millisecond (2 nodes) to the longest allowed (8).
        let mut taken = [0usize; 9];
        for rtol in [1e-3, 1e-5, 1e-7, 1e-9] {
            for (u0, du, r0, dr) in [
                (5.0, 0.0, 0.85, 0.0),
                (1.5, 1.0, 2.8, 0.5),
                (6.0, -3.0, 2.0, -1.0),
                (0.2, 8.0, -0.5, 20.0),
            ] {
                for h in [1e-3, 3e-3, 1e-2, 0.1, max_step(rtol, r0, dr)] {
                    if h > max_step(rtol, r0, dr) {
                        continue;
                    }
                    let v = -0.3 * u0;
                    let y0 = SVector::<f64, 6>::new(1.0, -2.0, 0.4, u0, v, r0);
                    let mut y1 = SVector::<f64, 6>::new(0.0, 0.0, 0.0, u0 + du * h, v, r0 + dr * h);
                    let f = SVector::<f64, 6>::new(0.0, 0.0, 0.0, du, 0.0, dr);
                    let source = ArcSource::new(&P, &f, &f, rtol);
                    let (hu, hv, psi) = source.polynomials(h, &y0, &y1);
                    taken[end_nodes(&hu, &hv, &psi, rtol)] += 1;
                    let mut by_arc = y1;
                    source.arc(h, &y0, &y1).write(1.0, &mut by_arc);
                    source.write_end(h, &y0, &mut y1);
                    let (mut x, mut y, mut len) = (0.0f64, 0.0f64, 0.0f64);
                    let n = 200_000;
                    let dt = h / n as f64;
                    for i in 0..n {
                        let t = (i as f64 + 0.5) * dt;
                        let (s, c) = (0.4 + r0 * t + 0.5 * dr * t * t).sin_cos();
                        let u = u0 + du * t;
                        x += (u * c - v * s) * dt;
                        y += (u * s + v * c) * dt;
                        len += u.hypot(v) * dt;
                    }
                    let case = format!("rtol {rtol}, h {h}, {u0} {du} {r0} {dr}");
                    let to_arc = (y1[0] - by_arc[0]).hypot(y1[1] - by_arc[1]) / len;
                    assert!(to_arc <= 1e-6 * rtol + 1e-14, "{case}: {to_arc:e}");
                    // The midpoint rule is good to ~(dt turn rate)^2 / 24 of the distance.
                    let to_reference = (y1[0] - y0[0] - x).hypot(y1[1] - y0[1] - y) / len;
                    assert!(
                        to_reference <= 1e-6 * rtol + 1e-11,
                        "{case}: {to_reference:e}"
                    );
                    assert_eq!(y1[2], by_arc[2], "{case}");
                }
            }
        }
        // Each rule was taken.
        assert!(taken[2] > 5 && taken[4] > 5 && taken[8] > 5, "{taken:?}");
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

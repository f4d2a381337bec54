//! The dense output of one accepted step, whichever method took it: the solution anywhere in
//! `[t0, t1]` from the step's ends and slopes, and the pose from its quadrature.
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::error::all_finite;
use super::pose::Arc;

/// The last accepted step `(t0, y0, f0) -> (t1, y1, f1)`; the solver stands at its end and
/// answers times inside it by interpolation. A start is the empty step at its point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Segment<const N: usize> {
    pub(crate) t0: f64,
    pub(crate) y0: SVector<f64, N>,
    pub(crate) f0: SVector<f64, N>,
    pub(crate) t1: f64,
    pub(crate) y1: SVector<f64, N>,
    pub(crate) f1: SVector<f64, N>,
    /// The pose over the step, for a system that declares one.
    pub(crate) arc: Option<Arc>,
    /// Whether the interpolant is as good as the step ([`slope_spread`] within the tolerance);
    /// where not, a caller stepping over points lands on the next one instead.
    pub(crate) smooth: bool,
    /// Whether `f1` is the quadratic's estimate of a landing that saved `f(t1, y1)` (the
    /// solver evaluates it before going on from `t1`; then `smooth` is judged).
    pub(crate) end_slope_estimated: bool,
}

impl<const N: usize> Segment<N> {
    /// The empty step at `(t, y)` with `f = f(t, y)`: where a start goes on from.
    pub(crate) fn at_point(t: f64, y: SVector<f64, N>, f: SVector<f64, N>) -> Self {
        Segment {
            t0: t,
            y0: y,
            f0: f,
            t1: t,
            y1: y,
            f1: f,
            arc: None,
            smooth: true,
            end_slope_estimated: false,
        }
    }

    pub(crate) fn contains(&self, t: f64) -> bool {
        self.t0 <= t && t <= self.t1
    }

    /// Cubic Hermite interpolant at `t` in `[t0, t1]` (order 3, as the method; Hairer, Norsett
    /// & Wanner I, II.6); the pose, if any, from its arc.
    pub(crate) fn at(&self, t: f64) -> SVector<f64, N> {
        if t == self.t1 {
            return self.y1;
        }
        let h = self.t1 - self.t0;
        let th = (t - self.t0) / h;
        let dy = self.y1 - self.y0;
        let mut y = self.y0
            + dy * th
            + (dy * (1.0 - 2.0 * th) + self.f0 * ((th - 1.0) * h) + self.f1 * (th * h))
                * (th * (th - 1.0));
        if let Some(arc) = &self.arc {
            arc.write(h, &self.y0, &self.y1, th, &mut y);
        }
        y
    }

    /// Finite ends in order, finite values, and an arc (if any) that writes this system's states.
    pub(crate) fn is_valid(&self) -> bool {
        let ok = self.t0.is_finite() && self.t1.is_finite() && self.t0 <= self.t1;
        ok && [self.y0, self.f0, self.y1, self.f1].iter().all(all_finite)
            && self.arc.is_none_or(|a| a.is_valid(N))
    }
}

/// How far the slopes `f0`, `f1` at the ends of a step of `h` from `y0` to `y1` disagree with
/// its change: the two quadratics through `y0, y1` with slope `f0` at the start or `f1` at the
/// end differ at the midpoint by `(h (f0 + f1) - 2 (y1 - y0)) / 4`, and the cubic Hermite is
/// their mean there. Within the tolerance where the solution is smooth (it is `h^3 y''' / 24`);
/// in a stiff layer (a yaw mode of tiny inertia, a stiff controller) the slopes are those of the
/// fast mode off its slow manifold, `h f` dwarfs the change, and the cubic overshoots by as much.
pub(crate) fn slope_spread<const N: usize>(
    h: f64,
    y0: &SVector<f64, N>,
    y1: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    f1: &SVector<f64, N>,
) -> SVector<f64, N> {
    ((f0 + f1) * h - (y1 - y0) * 2.0) * 0.25
}

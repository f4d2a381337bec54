//! What a step is once the method has proposed it: `f` at its end (evaluated or estimated),
//! the judgement of its interpolant, and the pose's quadrature over it.
use nalgebra::SVector;

use crate::integrator::dense::slope_spread;
use crate::integrator::method::{Point, Step};
use crate::integrator::options::Options;
use crate::integrator::pose::{Arc, ArcSource};
use crate::integrator::stats::Stats;
use crate::integrator::system::{step_rhs, OdeSystem};

/// A step as the solver takes it: the method's proposal, `f` at its end (`estimated` or
/// exact), the pose's arc over it, and whether its interpolant is as good as the step.
pub(super) struct Taken<const N: usize> {
    pub(super) step: Step<N>,
    pub(super) f1: SVector<f64, N>,
    pub(super) arc: Option<Arc>,
    pub(super) smooth: bool,
    pub(super) estimated: bool,
}

impl<const N: usize> Taken<N> {
    /// A slot for a step to be written into.
    pub(super) fn unset() -> Self {
        Taken {
            step: Step {
                t_new: 0.0,
                y_new: SVector::zeros(),
                h: 0.0,
                error: 0.0,
                h_wanted: 0.0,
                after_reject: false,
                slope: None,
            },
            f1: SVector::zeros(),
            arc: None,
            smooth: false,
            estimated: false,
        }
    }
}

/// A step that ends without `f` at its end: the slope there is the quadratic's through `y0`,
/// `f0`, `y1` (`2 (y1 - y0) / h - f0`), and the pose is the quadrature of that quadratic, or
/// the chord for a velocity whose start slope does not fit its change (a stiff layer, where
/// the quadratic would overshoot). Judged not smooth until the solver evaluates `f` there.
pub(super) fn estimate<S: OdeSystem<N>, const N: usize>(
    options: &Options<N>,
    at: Point<'_, N>,
    step: Step<N>,
    defer: bool,
    out: &mut Taken<N>,
) {
    let h = step.t_new - at.t;
    let (y, f0) = (at.y, at.f);
    out.step = step;
    out.f1 = (step.y_new - y) * (2.0 / h) - f0;
    (out.smooth, out.estimated) = (false, true);
    let misfit = (f0 * h - (step.y_new - y)) * 0.25;
    pose_arc::<S, N>(options, at, &misfit, defer, out);
}

/// Evaluates `f` at the end of a proposed `step` (or takes the method's slope there), judges
/// its interpolant ([`judge`]) and, for a system with a pose, replaces the method's pose by the
/// quadrature of the velocities' interpolant.
pub(super) fn finish<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    options: &Options<N>,
    stats: &mut Stats,
    at: Point<'_, N>,
    step: Step<N>,
    defer: bool,
    out: &mut Taken<N>,
) {
    let (f1, spread, smooth) = match step.slope {
        // A method's own slopes are those of its interpolating polynomial, which it sized the
        // step for: no stiff mode's slope in them to overshoot.
        Some(f1) => (f1, SVector::zeros(), true),
        None => {
            stats.n_rhs += 1;
            let mut f1 = SVector::<f64, N>::zeros();
            // With a pose the velocities' derivatives do not depend on it: f1's are final (the
            // pose's X, Y rows as rhs_dynamics leaves them, as at the step's start).
            step_rhs(sys, step.t_new, &step.y_new, &mut f1);
            let h = step.t_new - at.t;
            let (spread, smooth) = judge::<S, N>(options, h, at.y, &step.y_new, at.f, &f1);
            (f1, spread, smooth)
        }
    };
    (out.step, out.f1, out.smooth, out.estimated) = (step, f1, smooth, false);
    // A smooth step's velocities all follow their cubic.
    let misfit = if smooth { SVector::zeros() } else { spread };
    pose_arc::<S, N>(options, at, &misfit, defer, out);
}

/// The interpolant's [`slope_spread`] over a step of `h`, and whether it is within the
/// tolerance (`smooth`: as good as the step).
pub(super) fn judge<S: OdeSystem<N>, const N: usize>(
    options: &Options<N>,
    h: f64,
    y0: &SVector<f64, N>,
    y1: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    f1: &SVector<f64, N>,
) -> (SVector<f64, N>, bool) {
    let spread = slope_spread(h, y0, y1, f0, f1);
    let smooth = options.norm(y0, y1, &spread, S::POSE) <= 1.0;
    (spread, smooth)
}

/// The pose's arc over `out.step` from the slopes `at.f` and `out.f1` (none for a system
/// without a pose), its end written into the step: a velocity whose `misfit` exceeds its error
/// scale (a stiff mode, whose cubic overshoots, and the pose would integrate that) moves along
/// its chord instead. With `defer`, only the end is computed (no time inside the step is asked
/// for). Written into `out.arc` in place: an arc moved through return values is a memcpy of
/// its 264 bytes each time.
#[inline(always)]
fn pose_arc<S: OdeSystem<N>, const N: usize>(
    options: &Options<N>,
    at: Point<'_, N>,
    misfit: &SVector<f64, N>,
    defer: bool,
    out: &mut Taken<N>,
) {
    let Some(p) = &S::POSE else {
        out.arc = None;
        return;
    };
    let (step, f1, arc) = (&mut out.step, &out.f1, &mut out.arc);
    let (h, y) = (step.t_new - at.t, at.y);
    let (mut s0, mut s1) = (*at.f, *f1);
    for i in [p.u, p.v, p.r] {
        if misfit[i].abs() > options.scale(i, y, &step.y_new) {
            let chord = (step.y_new[i] - y[i]) / h;
            (s0[i], s1[i]) = (chord, chord);
        }
    }
    let source = ArcSource::new(p, &s0, &s1, options.rtol());
    if defer {
        source.write_end(h, y, &mut step.y_new);
        *arc = Some(Arc::Deferred(source));
        return;
    }
    *arc = Some(Arc::Built(source.arc(h, y, &step.y_new)));
    if let Some(Arc::Built(built)) = arc {
        built.write(1.0, &mut step.y_new);
    }
}

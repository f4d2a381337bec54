//! The solver: a [`Method`] driven over time, with the state it stands at, the dense output of
//! its last step, the pose's quadrature, the options and the counters.
//!
//! The verbs are diffsol's: [`start`](Solver::start) at a point, [`step`](Solver::step) (one
//! accepted step, returning a [`StopReason`]), [`set_stop_time`](Solver::set_stop_time) (steps
//! land exactly on it), [`interpolate`](Solver::interpolate) (anywhere in the last step). Two
//! drivers serve a caller that holds the state itself: [`advance`](Solver::advance) lands on
//! each time it is given, and [`advance_dense`](Solver::advance_dense) is what an FMU calls at
//! every communication point (steps run over the points and the state there is interpolated).
//! Nothing allocates on the heap; the whole [`Solver`] is one `Clone` + serde value.
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::dense::Segment;
use super::error::{all_finite, IntegratorError};
use super::method::{Bound, Limit, Method, Point, Work};
use super::options::Options;
use super::pose::max_step;
use super::rosenbrock::Rosenbrock;
use super::stats::Stats;
use super::system::{step_rhs, OdeSystem};

mod part;
mod taken;
pub use part::DenseCall;
use taken::{estimate, finish, judge, Taken};

/// Why [`Solver::step`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// A step was taken; the stop time, if any, is still ahead.
    InternalTimestep,
    /// The step landed on the stop time (which is then cleared).
    TstopReached,
}

/// Where the solver stands: its last step (a start is the empty step at its point), and the
/// time steps land on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SolverState<const N: usize> {
    segment: Option<Segment<N>>,
    stop_time: Option<f64>,
}

impl<const N: usize> SolverState<N> {
    /// The time the solver stands at.
    pub fn t(&self) -> Option<f64> {
        self.segment.as_ref().map(|s| s.t1)
    }

    /// The state there.
    pub fn y(&self) -> Option<&SVector<f64, N>> {
        self.segment.as_ref().map(|s| &s.y1)
    }

    pub fn stop_time(&self) -> Option<f64> {
        self.stop_time
    }

    /// Whether the last step's interpolant is as good as the step: its end slopes fit its
    /// change (a step through a stiff layer's fast mode does not); true before any step.
    pub fn smooth(&self) -> bool {
        self.segment.as_ref().is_none_or(|s| s.smooth)
    }

    fn check_restored(&self) -> Result<(), String> {
        if self.segment.as_ref().is_some_and(|s| !s.is_valid()) {
            return Err("integrator step in flight not finite or empty".to_string());
        }
        if self.stop_time.is_some_and(|t| !t.is_finite()) {
            return Err("integrator stop time not finite".to_string());
        }
        Ok(())
    }
}

/// An integration of an `N`-state system by method `M` (ROS34PW2 unless chosen otherwise; the
/// six-state vehicle's by [`Auto`](super::Auto), ROS34PW2 and the BDF).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Solver<const N: usize, M = Rosenbrock<N>> {
    options: Options<N>,
    method: M,
    state: SolverState<N>,
    stats: Stats,
}

impl<const N: usize> Solver<N> {
    /// A ROS34PW2 solver with `options`; not started.
    pub fn new(options: Options<N>) -> Self {
        Self::with_method(options, Rosenbrock::default())
    }
}

impl<const N: usize, M: Method<N>> Solver<N, M> {
    /// A solver of `method` with `options`; not started.
    pub fn with_method(options: Options<N>, method: M) -> Self {
        Solver {
            options,
            method,
            state: SolverState::default(),
            stats: Stats::default(),
        }
    }

    pub fn options(&self) -> &Options<N> {
        &self.options
    }

    /// New options (tolerances change what the last step's error meant): the solver keeps its
    /// step-size memory and Jacobian, and is started again before it steps.
    pub fn set_options(&mut self, options: Options<N>) {
        self.options = options;
        self.state = SolverState::default();
    }

    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    pub fn state(&self) -> &SolverState<N> {
        &self.state
    }

    /// The time the solver stands at, once started.
    pub fn t(&self) -> Option<f64> {
        self.state.t()
    }

    /// The state there.
    pub fn y(&self) -> Option<&SVector<f64, N>> {
        self.state.y()
    }

    /// The (unclipped) step size the method will try next; `None` before the first step or
    /// after `reset()`. For diagnostics and logging.
    pub fn next_step_size(&self) -> Option<f64> {
        self.method.next_step_size()
    }

    #[cfg(test)]
    pub(crate) fn method_mut(&mut self) -> &mut M {
        &mut self.method
    }

    /// The state jumped: forget the point, the step-size history and the Jacobian; keeps the
    /// options and the counters.
    pub fn reset(&mut self) {
        self.method.reset();
        self.state = SolverState::default();
    }

    /// The system changed (new parameters): the Jacobian is stale and the point is dropped
    /// (the caller's state is where it goes on from). Costs one Jacobian (N+1 rhs) at the next
    /// step: call it only on real changes.
    pub fn system_changed(&mut self) {
        self.method.system_changed();
        self.state = SolverState::default();
    }

    /// New input values: the point and the step in flight (made with the old inputs) are
    /// dropped; the method keeps what stays valid (ROS34PW2 its Jacobian and LU, see
    /// [`Method::inputs_changed`]). The step-size history is kept too: the next step starts
    /// from the size the last one wanted, not from an initial-step estimate.
    pub fn inputs_changed(&mut self) {
        self.method.inputs_changed();
        self.state = SolverState::default();
    }

    /// Checks a solver read back from a serialized state (FMU state): finite, in-range options
    /// and memory, and a work limit of at most `max_steps_limit` attempts per call, so that a
    /// restored solver cannot misbehave or run unbounded.
    pub fn check_restored(&self, max_steps_limit: u64) -> Result<(), String> {
        self.options.check(max_steps_limit)?;
        self.method.check_restored()?;
        self.state.check_restored()
    }

    /// Begins at `(t, y)` (one rhs evaluation), with no stop time.
    pub fn start<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Result<(), IntegratorError> {
        if !t.is_finite() {
            return Err(IntegratorError::InvalidInterval { t, t_end: t });
        }
        let f = self.evaluate(sys, t, y)?;
        self.state = SolverState {
            segment: Some(Segment::at_point(t, *y, f)),
            stop_time: None,
        };
        Ok(())
    }

    /// Steps land exactly on `t_stop` (finite, after the current time); [`step`](Self::step)
    /// says when.
    pub fn set_stop_time(&mut self, t_stop: f64) -> Result<(), IntegratorError> {
        let t = self.t().ok_or(IntegratorError::NotStarted)?;
        if !(t_stop.is_finite() && t_stop > t) {
            return Err(IntegratorError::InvalidInterval { t, t_end: t_stop });
        }
        self.state.stop_time = Some(t_stop);
        Ok(())
    }

    /// One accepted step (at most `max_steps` attempts), towards the stop time if one is set,
    /// else at most the options' `max_step`. On `Err` the attempts are counted but the solver
    /// still stands where it stood.
    pub fn step<S: OdeSystem<N>>(&mut self, sys: &S) -> Result<StopReason, IntegratorError> {
        let mut budget = self.options.max_steps();
        self.exact_end_slope(sys)?;
        self.step_within(sys, &mut budget, None, false)
    }

    /// The solution at `t` inside the last step (cubic Hermite; the pose by its quadrature).
    pub fn interpolate(&self, t: f64) -> Result<SVector<f64, N>, IntegratorError> {
        let s = self
            .state
            .segment
            .as_ref()
            .ok_or(IntegratorError::NotStarted)?;
        if !s.contains(t) {
            return Err(IntegratorError::OutsideLastStep {
                t,
                t0: s.t0,
                t1: s.t1,
            });
        }
        let y = s.at(t);
        if all_finite(&y) {
            Ok(y)
        } else {
            Err(IntegratorError::NonFiniteState { t })
        }
    }

    /// Advances `y` from `t` to exactly `t_end` (`t_end > t`), each call from the caller's
    /// `(t, y)`; the step-size memory and the Jacobian carry over, the point does not. On `Err`,
    /// `y` and `self` are left exactly as they were before the call (the last good state), so a
    /// caller can report and retry; the work of the failed call is not in `stats()` either.
    pub fn advance<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &mut SVector<f64, N>,
        t_end: f64,
    ) -> Result<(), IntegratorError> {
        self.unchanged_on_err(|me| me.advance_inner(sys, t, y, t_end).map(|_| ()))
    }

    /// Like [`advance`](Self::advance), but steps need not end on `t_end`: a step may run past
    /// it (by at most the options' `max_step`), `y(t_end)` is interpolated (cubic Hermite, order
    /// 3), and the step stays in flight for the next call, which goes on from `t_end`. A caller
    /// that lands on many close points with unchanged inputs (an FMU's communication points)
    /// then pays for the steps the accuracy needs, not one per point. Call
    /// [`system_changed`](Self::system_changed) or [`reset`](Self::reset) when the system or `y`
    /// changes between calls; that drops the step in flight. On `Err`, `y` and `self` are
    /// unchanged.
    pub fn advance_dense<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &mut SVector<f64, N>,
        t_end: f64,
    ) -> Result<(), IntegratorError> {
        check_interval(t, t_end)?;
        // The common call lands inside the step in flight: an interpolation, nothing changes,
        // so nothing needs saving.
        if let Some(s) = &self.state.segment {
            if s.contains(t) && t_end <= s.t1 {
                let y_end = s.at(t_end);
                if !all_finite(&y_end) {
                    return Err(IntegratorError::NonFiniteState { t: t_end });
                }
                *y = y_end;
                return Ok(());
            }
        }
        // Steps to take: the memo that keeps `self` unchanged on Err is paid once per call that
        // steps, beside 2 to 4 rhs evaluations a step.
        self.unchanged_on_err(|me| me.advance_dense_inner(sys, t, y, t_end))
    }

    /// Runs `f` on `self`; on `Err`, puts `self` back as it was: the step in flight and the
    /// counters by copy, the method by its memo ([`Method::begin`]; it copies its larger parts
    /// only if the call changes them). No heap.
    fn unchanged_on_err<T>(
        &mut self,
        f: impl FnOnce(&mut Self) -> Result<T, IntegratorError>,
    ) -> Result<T, IntegratorError> {
        // After new inputs there is no step in flight: its ~500 bytes are copied only if there is.
        let state = match &self.state.segment {
            Some(_) => self.state,
            None => SolverState {
                segment: None,
                stop_time: self.state.stop_time,
            },
        };
        let saved = (self.method.begin(), state, self.stats.clone());
        f(self).inspect_err(|_| {
            let (memo, state, stats) = saved;
            self.method.undo(memo);
            (self.state, self.stats) = (state, stats);
        })
    }

    /// Does the work of `advance()`; returns the final time (always exactly `t_end`).
    pub(crate) fn advance_inner<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t0: f64,
        y: &mut SVector<f64, N>,
        t_end: f64,
    ) -> Result<f64, IntegratorError> {
        check_interval(t0, t_end)?;
        self.state = SolverState::default();
        let mut t = t0;
        let mut yl = *y;
        let mut budget = self.options.max_steps();
        // Without a pose no step needs f at its end: the next step evaluates it at its start.
        let mut f = None;
        while t < t_end {
            let f0 = match f {
                Some(f) => f,
                None => self.evaluate(sys, t, &yl)?,
            };
            let at = Point { t, y: &yl, f: &f0 };
            let mut step = Taken::unset();
            let needs = Needs {
                slope: EndSlope::IfPose,
                inside: Inside::Never,
            };
            self.take_step(sys, at, Bound::Land(t_end), needs, &mut budget, &mut step)?;
            t = step.step.t_new;
            yl = step.step.y_new;
            f = S::POSE.map(|_| step.f1);
        }
        *y = yl;
        Ok(t)
    }

    fn advance_dense_inner<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &mut SVector<f64, N>,
        t_end: f64,
    ) -> Result<(), IntegratorError> {
        // Go on with the step in flight only if the caller stands inside it, where we left it.
        // A fresh start (after a change of inputs, state or parameters) may begin in a stiff
        // layer, where f(t, y) is huge and a Hermite interpolant would overshoot: those steps
        // land exactly on t_end, and only a smooth continuation (`Segment::smooth`) steps over
        // later ends.
        let fresh = !self.state.segment.as_ref().is_some_and(|s| s.contains(t));
        if fresh {
            self.start(sys, t, y)?;
        }
        let mut budget = self.options.max_steps();
        while self.dense_step(sys, fresh, &mut budget, t_end)? {}
        *y = self.interpolate(t_end)?;
        Ok(())
    }

    /// One step of [`advance_dense`](Self::advance_dense) towards `t_end`, if the step in
    /// flight ends before it; whether it took one. In a stiff layer (or a fresh call) the
    /// interpolant overshoots: steps land on `t_end` there.
    fn dense_step<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        fresh: bool,
        budget: &mut u64,
        t_end: f64,
    ) -> Result<bool, IntegratorError> {
        if !self.state.segment.as_ref().is_some_and(|s| s.t1 < t_end) {
            return Ok(false);
        }
        self.exact_end_slope(sys)?;
        let Some(smooth) = self.state.segment.as_ref().map(|s| s.smooth) else {
            return Err(IntegratorError::NotStarted);
        };
        self.state.stop_time = (fresh || !smooth).then_some(t_end);
        // A fresh call follows new inputs, and the next call most likely brings new ones
        // again: its landing leaves f at its end to be evaluated when a call goes on from it.
        let estimate =
            fresh && self.options.fixed_step().is_none() && self.options.rtol() >= LOOSE_RTOL;
        self.step_within(sys, budget, Some(t_end), estimate)?;
        Ok(true)
    }

    /// Replaces an estimated end slope of the step in flight by `f(t1, y1)` and judges its
    /// interpolant as [`finish`] does (one rhs; nothing to do for an exact one).
    fn exact_end_slope<S: OdeSystem<N>>(&mut self, sys: &S) -> Result<(), IntegratorError> {
        // The segment is read and changed in place: a copy of it is a memcpy of ~600 bytes.
        let estimated = self
            .state
            .segment
            .as_ref()
            .filter(|s| s.end_slope_estimated);
        let Some((t1, y1)) = estimated.map(|s| (s.t1, s.y1)) else {
            return Ok(());
        };
        let f1 = self.evaluate(sys, t1, &y1)?;
        if let Some(s) = self.state.segment.as_mut() {
            (_, s.smooth) = judge::<S, N>(&self.options, s.t1 - s.t0, &s.y0, &s.y1, &s.f0, &f1);
            s.f1 = f1;
            s.end_slope_estimated = false;
        }
        Ok(())
    }

    /// `step()` spending attempts from `budget`; a step past `rough_end` whose interpolant
    /// cannot be trusted is taken again, landing there, and a step that ends there keeps only
    /// its end ([`Inside`]). With `estimate`, a step that lands on
    /// the stop time leaves its end slope estimated ([`estimate`]). The step in flight's end
    /// slope is exact ([`exact_end_slope`](Self::exact_end_slope)).
    fn step_within<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        budget: &mut u64,
        rough_end: Option<f64>,
        estimate: bool,
    ) -> Result<StopReason, IntegratorError> {
        let s = self
            .state
            .segment
            .as_ref()
            .ok_or(IntegratorError::NotStarted)?;
        let (t1, y1, f1_start) = (s.t1, s.y1, s.f1);
        let bound = match self.state.stop_time {
            Some(t_stop) => Bound::Land(t_stop),
            None => Bound::Max(self.options.max_step()),
        };
        let at = Point {
            t: t1,
            y: &y1,
            f: &f1_start,
        };
        let needs = Needs {
            slope: match (estimate, self.state.stop_time) {
                (true, Some(t_stop)) => EndSlope::EstimatedAt(t_stop),
                _ => EndSlope::Exact,
            },
            inside: rough_end.map_or(Inside::Any, Inside::DenseTo),
        };
        let mut taken = Taken::unset();
        self.take_step(sys, at, bound, needs, budget, &mut taken)?;
        let Taken {
            step,
            f1,
            arc,
            smooth,
            estimated,
        } = taken;
        self.state.segment = Some(Segment {
            t0: t1,
            y0: y1,
            f0: f1_start,
            t1: step.t_new,
            y1: step.y_new,
            f1,
            arc,
            smooth,
            end_slope_estimated: estimated,
        });
        match self.state.stop_time {
            Some(t_stop) if step.t_new >= t_stop => {
                self.state.stop_time = None;
                Ok(StopReason::TstopReached)
            }
            _ => Ok(StopReason::InternalTimestep),
        }
    }

    /// One accepted step from `at`: the method's proposal within `bound` (and the pose's
    /// heading cap), `f` at its end as `needs.slope` asks, the pose by quadrature, and the
    /// method's commit. In a dense call ([`Inside::DenseTo`]) a proposal past its point that
    /// is not smooth is replaced by one that lands there: its interpolant cannot be trusted
    /// there.
    fn take_step<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        at: Point<'_, N>,
        bound: Bound,
        needs: Needs,
        budget: &mut u64,
        taken: &mut Taken<N>,
    ) -> Result<(), IntegratorError> {
        if !(all_finite(at.y) && all_finite(at.f)) {
            return Err(IntegratorError::NonFiniteState { t: at.t });
        }
        // The pose's interpolation error is bounded by its heading change per step.
        let h_pose = match S::POSE {
            Some(p) => max_step(self.options.rtol(), at.y[p.r], at.f[p.r]),
            None => f64::INFINITY,
        };
        let limit = Limit { bound, h_pose };
        self.propose(sys, at, limit, needs, budget, taken)?;
        if let Inside::DenseTo(t_end) = needs.inside {
            if taken.step.t_new > t_end && !taken.smooth {
                let bound = Bound::Land(t_end);
                let limit = Limit { bound, h_pose };
                self.propose(sys, at, limit, needs, budget, taken)?;
            }
        }
        self.stats.n_accepted += 1;
        self.method.accept(&self.options, &taken.step);
        Ok(())
    }

    /// The method's proposal from `at`, finished (see [`take_step`](Self::take_step)).
    fn propose<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        at: Point<'_, N>,
        limit: Limit,
        needs: Needs,
        budget: &mut u64,
        taken: &mut Taken<N>,
    ) -> Result<(), IntegratorError> {
        let mut work = Work {
            options: &self.options,
            stats: &mut self.stats,
            budget,
        };
        let step = self.method.propose(sys, &mut work, at, limit)?;
        let defer = match needs.inside {
            Inside::Any => false,
            Inside::DenseTo(t) => step.t_new == t,
            Inside::Never => true,
        };
        // Written in place: a Taken moved through a Result is a memcpy of ~400 bytes.
        // A method's own slope at the end is always taken (`finish`).
        let own_slope = step.slope.is_some();
        match needs.slope {
            EndSlope::EstimatedAt(t) if step.t_new == t && !own_slope => {
                estimate::<S, N>(&self.options, at, step, defer, taken)
            }
            EndSlope::IfPose if S::POSE.is_none() && !own_slope => {
                (taken.step, taken.f1, taken.arc) = (step, SVector::zeros(), None);
                (taken.smooth, taken.estimated) = (true, false);
            }
            _ => finish(sys, &self.options, &mut self.stats, at, step, defer, taken),
        }
        if all_finite(&taken.f1) && all_finite(&taken.step.y_new) {
            Ok(())
        } else {
            Err(IntegratorError::NonFiniteState {
                t: taken.step.t_new,
            })
        }
    }

    /// `f(t, y)` for a point the solver goes on from: both finite. A pose's `X, Y` rows as
    /// [`OdeSystem::rhs_dynamics`] leaves them: the arc replaces the pose and the norm leaves
    /// it out, and what compares `f` with `rhs` completes them
    /// ([`with_pose_rows`](super::system::with_pose_rows)). Their `sin_cos` was 3 % of a point
    /// with new inputs at 1 ms.
    fn evaluate<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, IntegratorError> {
        if !all_finite(y) {
            return Err(IntegratorError::NonFiniteState { t });
        }
        let mut f = SVector::<f64, N>::zeros();
        step_rhs(sys, t, y, &mut f);
        self.stats.n_rhs += 1;
        if all_finite(&f) {
            Ok(f)
        } else {
            Err(IntegratorError::NonFiniteState { t })
        }
    }
}

/// `t` and `t_end` finite, `t_end` after `t`.
fn check_interval(t: f64, t_end: f64) -> Result<(), IntegratorError> {
    if t.is_finite() && t_end.is_finite() && t_end > t {
        Ok(())
    } else {
        Err(IntegratorError::InvalidInterval { t, t_end })
    }
}

/// What a step's caller needs of it: `f` at its end, and times inside it.
#[derive(Clone, Copy)]
struct Needs {
    slope: EndSlope,
    inside: Inside,
}

/// Which `f` a step takes at its end.
#[derive(Clone, Copy, PartialEq)]
enum EndSlope {
    /// `f(t1, y1)`.
    Exact,
    /// Zeros where no pose needs it, else exact.
    IfPose,
    /// Estimated ([`estimate`]) if the step ends at this time, else exact.
    EstimatedAt(f64),
}

/// Which times inside a step its caller may ask for: the pose's arc is built for them, else
/// deferred (`pose::ArcSource`: its end alone is computed).
#[derive(Clone, Copy, PartialEq)]
enum Inside {
    Any,
    /// A dense call's step towards its point: none if the step ends there (the next call goes
    /// on from there), any if it runs past.
    DenseTo(f64),
    /// None: the step is not kept.
    Never,
}

/// Relative tolerances from which a fresh landing estimates its end slope: the quadratic it
/// interpolates is of the two-stage method's order, and its pose error (global `O(h^3)`)
/// stays far below these tolerances.
const LOOSE_RTOL: f64 = 1e-4;

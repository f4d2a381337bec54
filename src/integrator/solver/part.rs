//! [`Solver::advance_dense`] one accepted step at a time, for a caller that does something at
//! each internal step's end (an FMU calling its importer back between communication points).

use super::{check_interval, Segment, Solver};
use crate::integrator::{IntegratorError, Method, OdeSystem};
use nalgebra::SVector;

/// What one call of [`Solver::advance_dense`] carries from one part to the next: whether it
/// began fresh (then every step lands on the end) and the attempts left of its work bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DenseCall {
    fresh: bool,
    budget: u64,
}

impl<const N: usize, M: Method<N>> Solver<N, M> {
    /// [`advance_dense`](Self::advance_dense) from `(t, y)` to `t_end`, at most one accepted
    /// step per call: `Ok(Some(t1))` after a step that ends at `t1 < t_end` (`y` is the state
    /// there), `Ok(None)` at `t_end` (`y` is `y(t_end)`). `call` is `None` on the first part;
    /// each later part goes on from the last part's `(t1, y)`. With nothing changed between
    /// parts, the steps and `y(t_end)` are advance_dense's to the bit; after
    /// [`inputs_changed`](Self::inputs_changed) the next part starts again at `(t1, y)`. On
    /// `Err`, `y` and `self` are as at the start of the part.
    pub fn advance_dense_part<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &mut SVector<f64, N>,
        t_end: f64,
        call: &mut Option<DenseCall>,
    ) -> Result<Option<f64>, IntegratorError> {
        check_interval(t, t_end)?;
        if call.is_none() {
            // The first part inside the step in flight: advance_dense's interpolation.
            let within = |s: &Segment<N>| s.contains(t) && t_end <= s.t1;
            if self.state.segment.as_ref().is_some_and(within) {
                self.advance_dense(sys, t, y, t_end)?;
                return Ok(None);
            }
        }
        self.unchanged_on_err(|me| me.part_inner(sys, t, y, t_end, call))
    }

    fn part_inner<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &mut SVector<f64, N>,
        t_end: f64,
        call: &mut Option<DenseCall>,
    ) -> Result<Option<f64>, IntegratorError> {
        // As advance_dense_inner: a start that is not inside the step in flight is fresh, and
        // so is the rest of the call.
        let inside = self.state.segment.is_some_and(|s| s.contains(t));
        let budget = self.options.max_steps();
        let carried = call.get_or_insert(DenseCall {
            fresh: false,
            budget,
        });
        carried.fresh |= !inside;
        if !inside {
            self.start(sys, t, y)?;
        }
        if self.dense_step(sys, carried.fresh, &mut carried.budget, t_end)? {
            if let Some(s) = self.state.segment.filter(|s| s.t1 < t_end) {
                *y = s.y1;
                return Ok(Some(s.t1));
            }
        }
        *y = self.interpolate(t_end)?;
        Ok(None)
    }
}

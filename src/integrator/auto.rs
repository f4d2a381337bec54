//! The six-state vehicle's method (TrackedVehicle's rigid default): ROS34PW2 for a step that
//! lands on the point it started fresh from (after new inputs, where the next point most likely
//! brings new ones again, and its two-stage first try), the BDF where the solution goes on over
//! points with the inputs held (one implicit solve a step against ROS34PW2's three stages).
//! Each keeps its own memory; the BDF starts from the point where the Rosenbrock steps left off.
use serde::{Deserialize, Serialize};

use super::bdf::{Bdf, BdfMemo};
use super::error::IntegratorError;
use super::method::{Bound, Limit, Method, Point, Step, Work};
use super::options::Options;
use super::rosenbrock::{Rosenbrock, RosenbrockMemo};
use super::system::OdeSystem;

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Auto<const N: usize> {
    rosenbrock: Rosenbrock<N>,
    bdf: Bdf<N>,
    /// Whether the BDF took the last step.
    on_bdf: bool,
}

impl<const N: usize> Method<N> for Auto<N> {
    type Memo = (RosenbrockMemo, BdfMemo<N>, bool);

    fn begin(&mut self) -> Self::Memo {
        (self.rosenbrock.begin(), self.bdf.begin(), self.on_bdf)
    }

    fn undo(&mut self, (rosenbrock, bdf, on_bdf): Self::Memo) {
        self.rosenbrock.undo(rosenbrock);
        self.bdf.undo(bdf);
        self.on_bdf = on_bdf;
    }

    fn propose<Sys: OdeSystem<N>>(
        &mut self,
        sys: &Sys,
        work: &mut Work<'_, N>,
        at: Point<'_, N>,
        limit: Limit,
    ) -> Result<Step<N>, IntegratorError> {
        // Fixed steps are ROS34PW2's (convergence studies of one method).
        self.on_bdf = work.options.fixed_step().is_none()
            && (matches!(limit.bound, Bound::Max(_)) || self.bdf.continues_from(at));
        if self.on_bdf {
            self.bdf.propose(sys, work, at, limit)
        } else {
            self.rosenbrock.propose(sys, work, at, limit)
        }
    }

    fn accept(&mut self, options: &Options<N>, step: &Step<N>) {
        if self.on_bdf {
            self.bdf.accept(options, step);
        } else {
            self.rosenbrock.accept(options, step);
        }
    }

    fn reset(&mut self) {
        self.rosenbrock.reset();
        self.bdf.reset();
    }

    fn system_changed(&mut self) {
        self.rosenbrock.system_changed();
        self.bdf.system_changed();
    }

    fn inputs_changed(&mut self) {
        self.rosenbrock.inputs_changed();
        self.bdf.inputs_changed();
    }

    fn next_step_size(&self) -> Option<f64> {
        if self.on_bdf {
            self.bdf.next_step_size()
        } else {
            self.rosenbrock.next_step_size()
        }
    }

    fn check_restored(&self) -> Result<(), String> {
        self.rosenbrock.check_restored()?;
        self.bdf.check_restored()
    }
}

//! What an integration method is to the [`Solver`](super::Solver): it proposes a step from a
//! point the solver gives it, retrying rejected attempts itself, and commits what the solver
//! accepts; the solver keeps the point, the dense output, the pose's quadrature, the options
//! and the counters. The methods: [`Rosenbrock`](super::Rosenbrock) (ROS34PW2, with a
//! two-stage first try on landings), [`Bdf`](super::Bdf), and [`Auto`](super::Auto), which
//! chooses between the two; a method's memory (step-size history, Jacobian, a multistep
//! history) is its own serde value, part of the solver's.
use nalgebra::SVector;

use super::error::IntegratorError;
use super::options::Options;
use super::stats::Stats;
use super::system::OdeSystem;

/// Where a step starts: `(t, y)` and `f = f(t, y)`, both finite.
#[derive(Clone, Copy, Debug)]
pub struct Point<'a, const N: usize> {
    pub t: f64,
    pub y: &'a SVector<f64, N>,
    pub f: &'a SVector<f64, N>,
}

/// Where a step may end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// At most `h` after the point.
    Max(f64),
    /// Exactly on this time, avoiding a sliver of a last step (or short of it).
    Land(f64),
}

/// How far a proposal may go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limit {
    pub bound: Bound,
    /// The longest step the pose's quadrature allows (infinite without a pose); fixed steps
    /// ignore it.
    pub h_pose: f64,
}

/// What a proposal may use and what it counts: the options, the counters, and the step
/// attempts left in the current call.
#[derive(Debug)]
pub struct Work<'a, const N: usize> {
    pub options: &'a Options<N>,
    pub stats: &'a mut Stats,
    pub budget: &'a mut u64,
}

impl<const N: usize> Work<'_, N> {
    /// Takes one attempt from the call's work bound (an attempt at `t`).
    pub fn spend(&mut self, t: f64) -> Result<(), IntegratorError> {
        if *self.budget == 0 {
            return Err(IntegratorError::TooManySteps {
                t,
                max_steps: self.options.max_steps(),
            });
        }
        *self.budget -= 1;
        Ok(())
    }
}

/// A proposed step; nothing is committed until [`Method::accept`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step<const N: usize> {
    /// End of the step (`t + h`; a landing step ends exactly on the bound's time).
    pub t_new: f64,
    /// The solution at `t_new`.
    pub y_new: SVector<f64, N>,
    /// Step size taken.
    pub h: f64,
    /// Scaled RMS error estimate; `<= 1` for every proposal (except with fixed steps).
    pub error: f64,
    /// The step size the controller wanted; larger than `h` when `h` was cut to land on a
    /// bound. Kept so that landing does not shrink the step carried into the next call.
    pub h_wanted: f64,
    /// Whether this proposal followed rejected attempts (then the next step may not grow).
    pub after_reject: bool,
    /// The method's own slope at `t_new` (a multistep method's interpolating polynomial), which
    /// the solver then takes for the dense output instead of evaluating `f` there; `None`: `f`.
    pub slope: Option<SVector<f64, N>>,
}

/// An integration method the [`Solver`](super::Solver) drives.
pub trait Method<const N: usize>: Clone {
    /// What [`undo`](Self::undo) needs besides what the method copies itself when a call first
    /// changes it (its larger parts: a Jacobian, a multistep history).
    type Memo;

    /// Opens a call of the solver's that must leave the method unchanged if it fails.
    fn begin(&mut self) -> Self::Memo;

    /// Puts the method back as it was at [`begin`](Self::begin): the call failed.
    fn undo(&mut self, memo: Self::Memo);

    /// Proposes one step from `at` within `limit`. Rejected attempts are retried with smaller
    /// steps (counted in `work.stats`; each takes one of `work.budget`), so the proposal
    /// always has `error <= 1`. Proposing twice from the same point without accepting gives
    /// the same proposal.
    fn propose<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        work: &mut Work<'_, N>,
        at: Point<'_, N>,
        limit: Limit,
    ) -> Result<Step<N>, IntegratorError>;

    /// Commits a proposal: the step-size controller's memory and the Jacobian's age.
    fn accept(&mut self, options: &Options<N>, step: &Step<N>);

    /// Forgets the step-size history and the Jacobian (the state jumped).
    fn reset(&mut self);

    /// The system changed (new parameters): what was computed from it is stale.
    fn system_changed(&mut self);

    /// New input values, the same system otherwise. A method that keeps its order with an
    /// approximate Jacobian may keep it (and its factorisation). Default: `system_changed`.
    fn inputs_changed(&mut self) {
        self.system_changed();
    }

    /// The (unclipped) step size the controller will try next; `None` before the first step
    /// or after [`reset`](Self::reset).
    fn next_step_size(&self) -> Option<f64>;

    /// Checks a method read back from a serialized state: finite, in-range memory.
    fn check_restored(&self) -> Result<(), String>;
}

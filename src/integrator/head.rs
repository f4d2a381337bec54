//! What an FMU's shell integrates with ([`Integrate`]): a [`Solver`] of all `N` states, or a
//! [`HeadSolver`] that integrates only the first `M` of them while the system holds the rest
//! constant ([`OdeSystem::constant_states`]). Such a system (an option whose states a Model
//! Exchange interface always declares) then costs what the `M`-state system costs, with the
//! same arithmetic: an `N`-state solver would pay for `N`-sized LUs, products and copies.
use nalgebra::{SMatrix, SVector};
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::fmt::Debug;

use super::auto::Auto;
use super::error::IntegratorError;
use super::method::Method;
use super::options::Options;
use super::pose::Pose;
use super::solver::{DenseCall, Solver};
use super::system::OdeSystem;

/// The solver verbs the FMU shell uses (those of [`Solver`], which it documents).
pub trait Integrate<const N: usize>: Clone + Debug + Serialize + DeserializeOwned {
    fn new(options: Options<N>) -> Self;
    fn options(&self) -> &Options<N>;
    fn set_options(&mut self, options: Options<N>);
    fn reset(&mut self);
    fn system_changed(&mut self);
    fn inputs_changed(&mut self);
    /// The states the system now holds constant ([`OdeSystem::constant_states`]): told at
    /// every change of the system, before it is stepped. Default: nothing.
    fn system_is(&mut self, _constant: u64) {}
    /// [`Solver::check_restored`], for a system that holds `constant` constant.
    fn check_restored(&self, max_steps_limit: u64, constant: u64) -> Result<(), String>;
    fn advance_dense<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &mut SVector<f64, N>,
        t_end: f64,
    ) -> Result<(), IntegratorError>;
    fn advance_dense_part<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &mut SVector<f64, N>,
        t_end: f64,
        call: &mut Option<DenseCall>,
    ) -> Result<Option<f64>, IntegratorError>;
}

impl<const N: usize, Meth> Integrate<N> for Solver<N, Meth>
where
    Meth: Method<N> + Default + Debug + Serialize + DeserializeOwned,
{
    fn new(options: Options<N>) -> Self {
        Solver::with_method(options, Meth::default())
    }
    fn options(&self) -> &Options<N> {
        Solver::options(self)
    }
    fn set_options(&mut self, options: Options<N>) {
        Solver::set_options(self, options)
    }
    fn reset(&mut self) {
        Solver::reset(self)
    }
    fn system_changed(&mut self) {
        Solver::system_changed(self)
    }
    fn inputs_changed(&mut self) {
        Solver::inputs_changed(self)
    }
    fn check_restored(&self, max_steps_limit: u64, _constant: u64) -> Result<(), String> {
        Solver::check_restored(self, max_steps_limit)
    }
    fn advance_dense<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &mut SVector<f64, N>,
        t_end: f64,
    ) -> Result<(), IntegratorError> {
        Solver::advance_dense(self, sys, t, y, t_end)
    }
    fn advance_dense_part<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &mut SVector<f64, N>,
        t_end: f64,
        call: &mut Option<DenseCall>,
    ) -> Result<Option<f64>, IntegratorError> {
        Solver::advance_dense_part(self, sys, t, y, t_end, call)
    }
}

/// An `N`-state solver that steps only the first `M` states (`M <= N`) whenever the system
/// holds states `M..N` constant, and all `N` otherwise: which one is chosen when the system
/// changes ([`Integrate::system_is`]), not at each step; a change starts the new one afresh
/// (as [`Solver::reset`] would).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct HeadSolver<const N: usize, const M: usize> {
    options: Options<N>,
    solver: Which<N, M>,
}

/// The head steps with [`Auto`] (ROS34PW2 and the BDF: the six-state vehicle, whose modes the
/// BDF was measured on), all `N` with ROS34PW2: the compliant final drive's shaft is a lightly
/// damped stiff oscillation, outside the BDF's stability sector at orders 3 to 5 (at
/// `shaftStiffness` 1e9 the default tolerance ended 1e-3 off a tight one).
// Inline, as the solvers are: the instance that holds it is allocated once, and the larger
// variant's extra is its methods' undo copies (`Method::undo`).
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, Serialize, Deserialize)]
enum Which<const N: usize, const M: usize> {
    All(Solver<N>),
    Head(Solver<M, Auto<M>>),
}

impl<const N: usize, const M: usize> HeadSolver<N, M> {
    /// States `M..N`, a bit each.
    const TAIL: u64 = {
        assert!(M <= N && N <= 64);
        let mut m = 0;
        let mut i = M;
        while i < N {
            m |= 1 << i;
            i += 1;
        }
        m
    };

    /// Whether it steps the first `M` states alone.
    fn steps_head(&self) -> bool {
        matches!(self.solver, Which::Head(_))
    }

    /// Whether a system that holds `constant` constant is stepped by its first `M` states.
    fn head_of(constant: u64) -> bool {
        constant & Self::TAIL == Self::TAIL
    }

    /// The solver for `sys` (told by [`Integrate::system_is`]).
    fn solver_for<S: OdeSystem<N>>(&mut self, sys: &S) -> &mut Which<N, M> {
        debug_assert_eq!(Self::head_of(sys.constant_states()), self.steps_head());
        &mut self.solver
    }
}

impl<const N: usize, const M: usize> Integrate<N> for HeadSolver<N, M> {
    fn new(options: Options<N>) -> Self {
        HeadSolver {
            options,
            solver: Which::All(Integrate::new(options)),
        }
    }
    fn options(&self) -> &Options<N> {
        &self.options
    }
    fn set_options(&mut self, options: Options<N>) {
        self.options = options;
        match &mut self.solver {
            Which::All(s) => s.set_options(options),
            Which::Head(s) => s.set_options(options.head()),
        }
    }
    fn reset(&mut self) {
        match &mut self.solver {
            Which::All(s) => s.reset(),
            Which::Head(s) => s.reset(),
        }
    }
    fn system_changed(&mut self) {
        match &mut self.solver {
            Which::All(s) => s.system_changed(),
            Which::Head(s) => s.system_changed(),
        }
    }
    fn inputs_changed(&mut self) {
        match &mut self.solver {
            Which::All(s) => s.inputs_changed(),
            Which::Head(s) => s.inputs_changed(),
        }
    }
    fn system_is(&mut self, constant: u64) {
        let head = Self::head_of(constant);
        if head != self.steps_head() {
            self.solver = if head {
                Which::Head(Integrate::new(self.options.head()))
            } else {
                Which::All(Integrate::new(self.options))
            };
        }
    }
    fn check_restored(&self, max_steps_limit: u64, constant: u64) -> Result<(), String> {
        self.options.check(max_steps_limit)?;
        if Self::head_of(constant) != self.steps_head() {
            return Err("integrator of the wrong size for the model's constant states".to_string());
        }
        match &self.solver {
            Which::All(s) if *s.options() == self.options => s.check_restored(max_steps_limit),
            Which::Head(s) if *s.options() == self.options.head() => {
                s.check_restored(max_steps_limit)
            }
            _ => Err("integrator options differ from the solver's".to_string()),
        }
    }
    fn advance_dense<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &mut SVector<f64, N>,
        t_end: f64,
    ) -> Result<(), IntegratorError> {
        match self.solver_for(sys) {
            Which::All(s) => s.advance_dense(sys, t, y, t_end),
            Which::Head(s) => Head::along(sys, y, |head, yh| s.advance_dense(head, t, yh, t_end)),
        }
    }
    fn advance_dense_part<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &mut SVector<f64, N>,
        t_end: f64,
        call: &mut Option<DenseCall>,
    ) -> Result<Option<f64>, IntegratorError> {
        match self.solver_for(sys) {
            Which::All(s) => s.advance_dense_part(sys, t, y, t_end, call),
            Which::Head(s) => Head::along(sys, y, |head, yh| {
                s.advance_dense_part(head, t, yh, t_end, call)
            }),
        }
    }
}

/// The first `M` states of `sys` with the others held at `y`'s.
struct Head<'a, S, const N: usize> {
    sys: &'a S,
    y: &'a SVector<f64, N>,
}

impl<S: OdeSystem<N>, const N: usize> Head<'_, S, N> {
    /// Runs `f` on the head of `y` and writes what it leaves there back into `y`.
    fn along<const M: usize, T>(
        sys: &S,
        y: &mut SVector<f64, N>,
        f: impl FnOnce(&Head<'_, S, N>, &mut SVector<f64, M>) -> Result<T, IntegratorError>,
    ) -> Result<T, IntegratorError> {
        let mut yh = y.fixed_rows::<M>(0).into_owned();
        let out = f(&Head { sys, y }, &mut yh)?;
        y.fixed_rows_mut::<M>(0).copy_from(&yh);
        Ok(out)
    }

    fn full<const M: usize>(&self, yh: &SVector<f64, M>) -> SVector<f64, N> {
        let mut y = *self.y;
        y.fixed_rows_mut::<M>(0).copy_from(yh);
        y
    }
}

impl<S: OdeSystem<N>, const N: usize, const M: usize> OdeSystem<M> for Head<'_, S, N> {
    /// The pose's states are among the first `M` (a [`Pose`] names them).
    const POSE: Option<Pose> = S::POSE;

    fn rhs(&self, t: f64, y: &SVector<f64, M>, dy: &mut SVector<f64, M>) {
        self.sys.head_rhs(t, y, self.y, dy);
    }

    fn rhs_dynamics(&self, t: f64, y: &SVector<f64, M>, dy: &mut SVector<f64, M>) {
        self.sys.head_rhs_dynamics(t, y, self.y, dy);
    }

    fn jacobian(
        &self,
        t: f64,
        y: &SVector<f64, M>,
        f0: &SVector<f64, M>,
        jac: &mut SMatrix<f64, M, M>,
    ) -> u32 {
        // The held states' derivatives are 0.
        let mut f = SVector::<f64, N>::zeros();
        f.fixed_rows_mut::<M>(0).copy_from(f0);
        let mut j = SMatrix::<f64, N, N>::zeros();
        let spent = self.sys.jacobian(t, &self.full(y), &f, &mut j);
        jac.copy_from(&j.fixed_view::<M, M>(0, 0));
        spent
    }

    fn time_derivative(
        &self,
        t: f64,
        y: &SVector<f64, M>,
        f0: &SVector<f64, M>,
        dfdt: &mut SVector<f64, M>,
    ) -> u32 {
        let mut f = SVector::<f64, N>::zeros();
        f.fixed_rows_mut::<M>(0).copy_from(f0);
        let mut d = SVector::<f64, N>::zeros();
        let spent = self.sys.time_derivative(t, &self.full(y), &f, &mut d);
        dfdt.copy_from(&d.fixed_rows::<M>(0));
        spent
    }
}

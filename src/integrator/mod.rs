//! Stiff ODE integration for the FMUs' systems, in the shape of a Rust ODE crate (diffsol's
//! verbs): a model implements [`OdeSystem`]; a [`Solver`] advances it with a [`Method`],
//! [`Options`] the caller chooses, and [`Stats`] of what it cost.
//!
//! Why the methods: the slip regularisation makes straight running stiff (time constant ~0.1
//! ms), so an explicit method needs ~10^4 rhs evaluations per simulated second. Two implicit
//! methods:
//! - ROS34PW2 (an L-stable Rosenbrock-W method, [`Rosenbrock`]), every FMU's: one step needs no
//!   history, it is linearly implicit (one LU, no Newton iteration), and the W property keeps
//!   order 3 with *any* Jacobian, so one Jacobian and LU serve many steps and points, across
//!   new inputs too;
//! - a variable-order BDF ([`Bdf`], the NDF's coefficients): one implicit solve a step, usually
//!   one rhs evaluation, against ROS34PW2's three stages, at orders up to 5. [`Auto`] steps the
//!   six-state vehicle (TrackedVehicle's rigid default) with it where the solution goes on
//!   over points with the inputs held, and with ROS34PW2 where a step lands after new inputs
//!   (docs/benchmarks.md counts both). It is not A-stable above order 2: a stiff, lightly damped
//!   oscillation (the compliant final drive's shaft) stays with ROS34PW2, and so do the FMUs
//!   that Newton masters iterate through FMU state (torque causality, the drivetrains), where a
//!   step must be a smooth function of its inputs and the BDF's inner iteration is not.
//!
//! | file | job |
//! |---|---|
//! | `system.rs` | [`OdeSystem`]: `f(t, y)`, its Jacobian and `df/dt`, the pose it declares |
//! | `solver.rs` | [`Solver`]: `start`, `step`, `set_stop_time`, `interpolate`; `advance(_dense)` |
//! | `method.rs` | [`Method`]: what a method supplies (`propose`, `accept`); its [`Step`] |
//! | `auto.rs` | [`Auto`], the six-state vehicle's method: ROS34PW2 for a fresh landing, the BDF where the solution goes on |
//! | `bdf.rs` | [`Bdf`]: the NDF's step, its history and its rescaling, the Newton iteration, the pieces it hands the solver |
//! | `rosenbrock/` | ROS34PW2: the stages, its tableau, the step-size controller; ROS2, the two-stage step a landing tries first at loose tolerances |
//! | `iteration_matrix.rs` | `I/(h gamma) - J`: `J`, `df/dt`, their LU and when to reuse them |
//! | `dense.rs` | the dense output of the last step (cubic Hermite), whichever method took it |
//! | `pose.rs` | [`Pose`]: a planar pose by quadrature of the velocities' dense output |
//! | `head.rs` | [`Integrate`], what an FMU steps with: a [`Solver`], or a [`HeadSolver`] of the states a system does not hold constant |
//! | `options.rs` | [`Options`], and the error norm the tolerances define |
//! | `stats.rs`, `error.rs` | [`Stats`], [`IntegratorError`] |
//! | `start.rs`, `lu.rs` | the first step size; the iteration matrix's inverse (Gauss-Jordan) |
//! | `jacobian.rs` | central differences (the exact Jacobians' reference in tests) |
//!
//! The whole [`Solver`] (options, the method's memory, the last step, the counters) is one
//! `Clone` + serde value: it is part of the FMU state, and a copy continues bit for bit.
//! Nothing allocates on the heap.

mod auto;
mod bdf;
mod dense;
mod error;
mod head;
mod iteration_matrix;
pub mod jacobian;
/// Public for the benchmark that compares it with nalgebra's LU (benches/model.rs).
#[doc(hidden)]
pub mod lu;
mod method;
mod options;
mod pose;
mod rosenbrock;
mod solver;
mod start;
mod stats;
mod system;
#[cfg(test)]
mod tests;

pub use auto::Auto;
pub use bdf::Bdf;
pub use error::IntegratorError;
pub use head::{HeadSolver, Integrate};
pub use method::{Bound, Limit, Method, Point, Step, Work};
pub use options::Options;
pub use pose::{sin_cos, Pose};
pub use rosenbrock::Rosenbrock;
pub use solver::{DenseCall, Solver, SolverState, StopReason};
pub use stats::Stats;
pub use system::{of_head, OdeSystem};

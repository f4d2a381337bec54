//! ROS2 (Verwer, Spee, Blom & Hundsdorfer 1999, SIAM J. Sci. Comput. 20:1456), a two-stage
//! L-stable Rosenbrock-W method of order 2 with `gamma = 1 - 1/sqrt 2`, for the step that lands
//! on a communication point after new inputs: there the interval, not the accuracy, bounds the
//! step, and two stages (one rhs evaluation beside `f(t, y)`) often meet the tolerance where
//! ROS34PW2 spends four.
//!
//! ```text
//! W k1 = f(t, y),   W k2 = f(t + h, y + h k1) - 2 k1,   W = I - gamma h J
//! y1 = y + 3/2 h k1 + 1/2 h k2,   error estimate y1 - (y + h k1) = h/2 (k1 + k2)
//! ```
//!
//! Order 2 for any `J` (the `J` terms cancel in the `h^2` term: a W-method), so the `J` kept
//! across input jumps serves as it does for ROS34PW2. The estimate is the first-order
//! solution's error, so it overstates the step's; where it exceeds the tolerance, the solver's
//! ROS34PW2 takes the step from the same `f(t, y)`. Only for autonomous systems (`df/dt = 0`):
//! FMI 2.0's input derivatives keep ROS34PW2; and only at loose tolerances (`TIGHTEST_RTOL`).
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::super::iteration_matrix::IterationMatrix;
use super::super::lu::Lu;
use super::super::method::Point;
use super::super::options::Options;
use super::super::system::{step_rhs, OdeSystem};

pub(crate) const GAMMA: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;

/// The tightest relative tolerance the two-stage step serves. At 1e-5 and 1e-6 its steps let
/// the error of section 12's drivetrain run at 1 ms grow to 2e-5, where ROS34PW2 keeps it
/// below the tolerance (measured, docs/benchmarks.md); at 1e-4 and 1e-3 it stays below.
const TIGHTEST_RTOL: f64 = 1e-4;

/// After this many failed trials in a row, the trial waits `2^MAX_BACKOFF - 1` landings.
const MAX_BACKOFF: u32 = 10;

/// When to try the two-stage step: after a failed trial the next `2^fails - 1` landing steps
/// go straight to ROS34PW2, so a tolerance it cannot meet costs almost nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub(super) struct Trial {
    fails: u32,
    skip: u32,
    /// The proposal just made is a two-stage step (its error is not ROS34PW2's).
    pub(super) taken: bool,
}

impl Trial {
    /// Whether to try a two-stage step now (counts a skipped landing).
    pub(super) fn due<const N: usize>(
        &mut self,
        opts: &Options<N>,
        m: &IterationMatrix<N>,
    ) -> bool {
        if opts.fixed_step().is_some() || opts.rtol() < TIGHTEST_RTOL || !m.autonomous() {
            return false;
        }
        if self.skip > 0 {
            self.skip -= 1;
            return false;
        }
        true
    }

    pub(super) fn passed(&mut self) {
        self.fails = 0;
        self.taken = true;
    }

    pub(super) fn failed(&mut self) {
        self.fails = (self.fails + 1).min(MAX_BACKOFF);
        self.skip = (1 << self.fails) - 1;
    }
}

/// One ROS2 step of `h` from `at` with `lu` = LU of `I/(h GAMMA) - J` (one rhs evaluation):
/// the solution and the scaled error norm (either may be non-finite; the caller checks).
pub(crate) fn step<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    opts: &Options<N>,
    lu: &Lu<N>,
    at: Point<'_, N>,
    h: f64,
) -> (SVector<f64, N>, f64) {
    // With M = I/(h GAMMA) - J = W / (h GAMMA): k = M^-1 v / (h GAMMA).
    let s = 1.0 / (h * GAMMA);
    let mut k1 = *at.f;
    lu.solve_mut(&mut k1);
    k1 *= s;
    let y2 = at.y + k1 * h;
    let mut f2 = SVector::<f64, N>::zeros();
    step_rhs(sys, at.t + h, &y2, &mut f2);
    let mut k2 = f2 - k1 * 2.0;
    lu.solve_mut(&mut k2);
    k2 *= s;
    let y_new = at.y + k1 * (1.5 * h) + k2 * (0.5 * h);
    let e = (k1 + k2) * (0.5 * h);
    let error = opts.error_norm(at.y, &y_new, e, S::POSE);
    (y_new, error)
}

//! ROS34PW2, an L-stable Rosenbrock-W method of order 3 (embedded 2), as a [`Method`]: the
//! stages ([`tableau`]), the step-size controller ([`controller`]) and the reuse of the
//! Jacobian and its LU ([`IterationMatrix`]). A step cut to land on a bound first tries the
//! two-stage ROS2 ([`two_stage`]): after an input jump every communication point is such a step.
//!
//! Reuse policy (why: a Jacobian costs N+1 rhs evaluations, a step 4; the FMU asks for one
//! communication point after another, usually one step each):
//! - The Jacobian `J` and `df/dt` are kept across steps and across calls. A W-method keeps its
//!   order with any `J`, and the error estimate is computed with the `J` actually used, so a
//!   stale `J` costs at worst a rejected step, never silent inaccuracy.
//! - `J` is re-evaluated: on first use; after `system_changed()` / `reset()` (not after
//!   `inputs_changed()`: new inputs are one more reason for a W-method's `J` to be
//!   approximate); after a rejected
//!   step unless `J` was evaluated at that very point; after `jacobian_max_age` accepted steps
//!   (default 20: best on Van der Pol mu = 1000, where 1 and 200 cost 25-40 % more rhs
//!   evaluations). A step whose error estimate is below 0.1 counts a tenth: it shows the old
//!   `J` is harmless. A change of `h` alone never triggers a Jacobian.
//! - The LU of `I/(h_lu gamma) - J` is refactorised only when `J` changes or `h` differs from
//!   `h_lu` by more than 1e-8 relative. Within that band the method runs with the actual `h`
//!   and the old matrix, which is the W-method with `J + (1/(h gamma) - 1/(h_lu gamma)) I` as its
//!   Jacobian approximation: still order 3. This absorbs rounding jitter in `t_end - t` when
//!   every communication step is the same length. The controller also keeps `h` unchanged when
//!   it would grow it by less than 20 %, to keep the LU.
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::error::{all_finite, IntegratorError};
use super::iteration_matrix::{IterationMatrix, MatrixMemo};
use super::method::{Bound, Limit, Method, Point, Step, Work};
use super::options::Options;
use super::start::initial_step;
use super::system::{step_rhs, OdeSystem};
use controller::{Controller, FAC_MIN, SAFETY};
use tableau::{order_root, METHOD, S};

mod controller;
pub(super) mod tableau;
pub(super) mod two_stage;

/// Shrink factor after a step that produced NaN/inf, or met a singular matrix.
const FAC_NONFINITE: f64 = 0.25;
/// Landing: a remainder up to this multiple of the wanted step is taken in one step.
const STRETCH: f64 = 1.1;
/// Accepted steps with an error estimate below this age the Jacobian by a tenth only.
const EASY_ERROR: f64 = 0.1;
/// Step sizes below `H_MIN_REL |t|` (or `H_MIN_ABS`) are not resolvable.
const H_MIN_REL: f64 = 1e-14;
const H_MIN_ABS: f64 = 1e-200;

/// The ROS34PW2 method's memory: the step-size controller, the iteration matrix, and when to
/// try the two-stage step on a landing ([`two_stage`]). All inline (no heap); part of the
/// solver's serde value.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Rosenbrock<const N: usize> {
    controller: Controller,
    matrix: IterationMatrix<N>,
    trial: two_stage::Trial,
}

/// What [`Rosenbrock::undo`](Method::undo) puts back besides the matrix's `J`.
#[derive(Clone, Copy, Debug)]
pub struct RosenbrockMemo {
    controller: Controller,
    trial: two_stage::Trial,
    matrix: MatrixMemo,
}

impl<const N: usize> Method<N> for Rosenbrock<N> {
    type Memo = RosenbrockMemo;

    fn begin(&mut self) -> Self::Memo {
        RosenbrockMemo {
            controller: self.controller,
            trial: self.trial,
            matrix: self.matrix.begin(),
        }
    }

    fn undo(&mut self, memo: Self::Memo) {
        (self.controller, self.trial) = (memo.controller, memo.trial);
        self.matrix.undo(memo.matrix);
    }

    fn propose<Sys: OdeSystem<N>>(
        &mut self,
        sys: &Sys,
        work: &mut Work<'_, N>,
        at: Point<'_, N>,
        limit: Limit,
    ) -> Result<Step<N>, IntegratorError> {
        let (opts, t, y, f0) = (work.options, at.t, at.y, at.f);
        let mut h_ctrl = match (opts.fixed_step(), self.controller.next()) {
            (Some(h), _) | (None, Some(h)) => h,
            (None, None) => {
                let (h, n) = initial_step(sys, opts.rtol(), opts.atol(), t, y, f0, order_root);
                work.stats.n_rhs += n;
                h
            }
        };
        let mut after_reject = false;
        self.trial.taken = false;
        loop {
            let (h, land) = plan(opts, t, h_ctrl, limit);
            if !land && h < h_min(t) {
                return Err(IntegratorError::StepSizeUnderflow { t, h });
            }
            work.spend(t)?;

            if !self.matrix.has_jacobian() {
                self.matrix.evaluate(sys, t, y, f0, work.stats)?;
            }
            let proposal = |y_new, error| Step {
                t_new: match (land, limit.bound) {
                    (true, Bound::Land(t_end)) => t_end,
                    _ => t + h,
                },
                y_new,
                h,
                error,
                h_wanted: h_ctrl,
                after_reject,
                slope: None,
            };
            // A step cut to land on the bound, first try: two stages may meet the tolerance.
            if land && !after_reject && self.trial.due(opts, &self.matrix) {
                if let Some((y_new, error)) = self.two_stage(sys, work, at, h) {
                    return Ok(proposal(y_new, error));
                }
            }
            let outcome = if self.matrix.factorise(h, METHOD.gamma, work.stats) {
                let (y_new, error) = self.stages(sys, opts, at, h);
                work.stats.n_rhs += (S - 1) as u64;
                if all_finite(&y_new) && error.is_finite() {
                    if error <= 1.0 || opts.fixed_step().is_some() {
                        return Ok(proposal(y_new, error));
                    }
                    Some(error)
                } else {
                    None
                }
            } else {
                None // singular iteration matrix: a smaller h moves 1/(h gamma) off J's spectrum
            };
            if opts.fixed_step().is_some() {
                // No shrinking in fixed-step mode: a non-finite or singular step is fatal.
                return Err(IntegratorError::NonFiniteState { t });
            }
            work.stats.n_rejected += 1;
            after_reject = true;
            let fac = match outcome {
                Some(error) => (SAFETY / order_root(error)).clamp(FAC_MIN, 1.0),
                None => FAC_NONFINITE,
            };
            h_ctrl = h * fac;
            self.matrix.refresh_if_old();
        }
    }

    fn accept(&mut self, options: &Options<N>, step: &Step<N>) {
        // A step whose error is far below tolerance shows the stale Jacobian is harmless, so it
        // ages the Jacobian by a tenth of a step only (the FMU's steady case: one short step
        // per communication step, error ~1e-5).
        // A two-stage step passed with this `J` (its order does not depend on it) and leaves
        // ROS34PW2's controller as it was: its error is another method's.
        let two_stage = std::mem::take(&mut self.trial.taken);
        let tenths = if step.error > EASY_ERROR && !two_stage {
            10
        } else {
            1
        };
        self.matrix.age_by(tenths, options.jacobian_max_age());
        if options.fixed_step().is_none() && !two_stage {
            self.controller.update(step, self.matrix.factorised_for());
        }
    }

    fn reset(&mut self) {
        self.controller = Controller::default();
        self.matrix.invalidate();
        self.trial = Default::default();
    }

    fn system_changed(&mut self) {
        self.matrix.invalidate();
        self.trial = Default::default();
    }

    /// A W-method keeps its order with any `J`, and the error estimate uses the `J` it steps
    /// with, so the `J` of the previous inputs serves (a rejected step re-evaluates it): a
    /// master that sets new inputs at every point pays no Jacobian and no LU per point.
    fn inputs_changed(&mut self) {}

    fn next_step_size(&self) -> Option<f64> {
        self.controller.next()
    }

    fn check_restored(&self) -> Result<(), String> {
        let [h_next, h_acc, err_acc] = self.controller.values();
        let [lu_h, short_h] = self.matrix.lu_hs();
        if ![h_next, h_acc, err_acc, lu_h, short_h]
            .into_iter()
            .all(|x| x.is_finite() && x >= 0.0)
        {
            return Err("integrator step-size memory not finite and >= 0".to_string());
        }
        self.matrix.check_restored()
    }
}

impl<const N: usize> Rosenbrock<N> {
    /// Test hook: pretend the controller wants `h` next.
    #[cfg(test)]
    pub(crate) fn set_next_step_size(&mut self, h: f64) {
        self.controller.set_next(h);
    }

    /// A two-stage step of `h` from `at`, if it meets the tolerance (one rhs evaluation, counted,
    /// and a failed trial counted as a rejected attempt).
    fn two_stage<Sys: OdeSystem<N>>(
        &mut self,
        sys: &Sys,
        work: &mut Work<'_, N>,
        at: Point<'_, N>,
        h: f64,
    ) -> Option<(SVector<f64, N>, f64)> {
        let gamma = two_stage::GAMMA;
        if !self.matrix.factorise_short(h, gamma, work.stats) {
            self.trial.failed();
            return None;
        }
        let lu = self.matrix.short_lu()?;
        let (y_new, error) = two_stage::step(sys, work.options, lu, at, h);
        work.stats.n_rhs += 1;
        if all_finite(&y_new) && error <= 1.0 {
            self.trial.passed();
            Some((y_new, error))
        } else {
            work.stats.n_rejected += 1;
            self.trial.failed();
            None
        }
    }

    /// One ROS34PW2 step of size `h` with the current LU (`S - 1` rhs evaluations); returns the
    /// solution and the scaled error norm (either may be non-finite; the caller checks).
    fn stages<Sys: OdeSystem<N>>(
        &self,
        sys: &Sys,
        opts: &Options<N>,
        at: Point<'_, N>,
        h: f64,
    ) -> (SVector<f64, N>, f64) {
        let (t, y) = (at.t, at.y);
        let Some(lu) = self.matrix.lu() else {
            // factorise() succeeded before this call, so this is not reached; be safe anyway.
            return (SVector::from_element(f64::NAN), f64::NAN);
        };
        let m = &METHOD;
        let h_inv = 1.0 / h;
        let dfdt = self.matrix.dfdt();
        let has_dfdt = !self.matrix.autonomous();
        let mut u = [SVector::<f64, N>::zeros(); S];
        let mut y_stage;
        let mut f_stage = *at.f;
        for i in 0..S {
            if i > 0 {
                y_stage = *y;
                for (j, uj) in u.iter().enumerate().take(i) {
                    y_stage += uj * m.a[i][j];
                }
                step_rhs(sys, t + m.alpha_sum[i] * h, &y_stage, &mut f_stage);
            }
            let mut r = f_stage;
            for (j, uj) in u.iter().enumerate().take(i) {
                r += uj * (m.c[i][j] * h_inv);
            }
            if has_dfdt {
                r += dfdt * (h * m.gamma_sum[i]);
            }
            lu.solve_mut(&mut r);
            u[i] = r;
        }
        let mut y_new = *y;
        let mut e = SVector::<f64, N>::zeros();
        for (i, ui) in u.iter().enumerate() {
            y_new += ui * m.m[i];
            e += ui * m.e[i];
        }
        (y_new, opts.error_norm(y, &y_new, e, Sys::POSE))
    }
}

/// The step to try for controller wish `h_ctrl` within `limit`; `true` if it lands exactly on
/// the bound's time.
fn plan<const N: usize>(opts: &Options<N>, t: f64, h_ctrl: f64, limit: Limit) -> (f64, bool) {
    let fixed = opts.fixed_step().is_some();
    let (h, land) = match limit.bound {
        Bound::Max(h_max) => (h_ctrl.min(h_max), false),
        Bound::Land(t_end) => {
            let rem = t_end - t;
            if fixed {
                if rem <= h_ctrl * (1.0 + 1e-9) {
                    (rem, true)
                } else {
                    (h_ctrl, false)
                }
            } else if rem <= STRETCH * h_ctrl {
                (rem, true)
            } else if rem < 2.0 * h_ctrl {
                (0.5 * rem, false)
            } else {
                (h_ctrl, false)
            }
        }
    };
    // The pose's interpolation error is bounded by its heading change per step.
    if h > limit.h_pose && !fixed {
        (limit.h_pose, false)
    } else {
        (h, land)
    }
}

/// Smallest step size resolvable at `t`.
pub(super) fn h_min(t: f64) -> f64 {
    (H_MIN_REL * t.abs()).max(H_MIN_ABS)
}

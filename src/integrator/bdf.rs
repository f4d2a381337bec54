//! A variable-order (1 to 5) BDF with the NDF's coefficients (Shampine & Reichelt's, as in
//! MATLAB's ode15s and SciPy's `BDF`), as a [`Method`]: one implicit solve a step, usually one
//! rhs in its Newton iteration, where ROS34PW2 spends three stages.
//!
//! - The history is the backward differences of the solution at one spacing `h`, up to order
//!   `k + 2`; a new step size rescales them ([`rescale`], exact for the interpolating
//!   polynomial). The step and the order change only after `k + 1` steps of the same size, or
//!   on a rejection.
//! - The Newton iteration is simplified: the LU of `I/c - J`, `c = h / alpha_k`, kept while
//!   `c` holds (the [`IterationMatrix`] rebuilds it otherwise), and `J` re-evaluated only where
//!   the iteration fails to converge with an older one. Its convergence is judged as CVODE
//!   judges it: the correction, discounted by the rate kept from earlier iterations, a tenth of
//!   what the error test allows; so a smooth solution converges in one iteration.
//! - A step is handed to the solver in pieces: the solver's dense output (a cubic Hermite, and
//!   the pose's quadrature over it) is of order 3, and a step of order 5 is longer than it can
//!   interpolate. Each piece ends on the step's interpolating polynomial, as short as the
//!   cubic needs to follow it (its fourth difference says how short), and a piece, not the step,
//!   lands on a bound: the step may run past it.
//! - Started (and restarted after new inputs, states or parameters) at order 1 from one point
//!   and its slope. A proposal from anywhere but the end of the last piece restarts it.
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::error::{all_finite, IntegratorError};
use super::iteration_matrix::{IterationMatrix, MatrixMemo, Undo};
use super::method::{Bound, Limit, Method, Point, Step, Work};
use super::options::Options;
use super::rosenbrock::h_min;
use super::start::initial_step;
use super::system::{step_rhs, OdeSystem};

/// Highest order.
pub(crate) const MAX_ORDER: usize = 5;
/// Differences kept: orders 0 to `MAX_ORDER + 2` (the two above the order judge a change).
const ROWS: usize = MAX_ORDER + 3;
/// The NDF's `kappa` (Shampine & Reichelt 1997, Table 1; 0 at order 5, where it is the BDF).
const KAPPA: [f64; MAX_ORDER + 1] = [0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0];
/// `gamma_k = sum_{j <= k} 1/j`.
const GAMMA: [f64; MAX_ORDER + 1] = gammas();
/// `alpha_k = (1 - kappa_k) gamma_k`, and the error constants `kappa_k gamma_k + 1/(k+1)`.
const ALPHA: [f64; MAX_ORDER + 1] = coefficients().0;
const ERROR_CONST: [f64; MAX_ORDER + 1] = coefficients().1;
/// The local error is held this much below the tolerance: a BDF's global error grows faster
/// than its local error bound (on Fig. 11 at rtol 1e-8, 10x ROS34PW2's at 1 without it).
const TIGHTENING: f64 = 5.0;
/// Newton iterations a step tries before it counts as not converged.
const NEWTON_MAXITER: usize = 4;
/// The converged correction (discounted by the rate) against the error test's allowance.
const NEWTON_TEST: f64 = 0.1;
/// A kept convergence rate decays by at most this factor an iteration (CVODE's `CRDOWN`).
const RATE_DECAY: f64 = 0.3;
/// Bounds on `h_new / h` per change.
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;
/// A piece's interpolation error aimed at, against the tolerance's 1 ([`piece_length`]).
const PIECE_ERROR: f64 = 1.0;
/// A remainder of the step up to this multiple of a piece is one piece.
const STRETCH: f64 = 1.2;

const fn gammas() -> [f64; MAX_ORDER + 1] {
    let mut g = [0.0; MAX_ORDER + 1];
    let mut k = 1;
    while k <= MAX_ORDER {
        g[k] = g[k - 1] + 1.0 / k as f64;
        k += 1;
    }
    g
}

const fn coefficients() -> ([f64; MAX_ORDER + 1], [f64; MAX_ORDER + 1]) {
    let (mut alpha, mut error) = ([0.0; MAX_ORDER + 1], [0.0; MAX_ORDER + 1]);
    let mut k = 0;
    while k <= MAX_ORDER {
        alpha[k] = (1.0 - KAPPA[k]) * GAMMA[k];
        error[k] = KAPPA[k] * GAMMA[k] + 1.0 / (k as f64 + 1.0);
        k += 1;
    }
    (alpha, error)
}

type History<const N: usize> = [SVector<f64, N>; ROWS];

/// What the BDF has taken: its history at the end of its last step, and the next step's size
/// and order. Replaced as a whole when a step is accepted.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct Taken<const N: usize> {
    /// `d[0]` the solution at `t`, `d[j]` its `j`-th backward difference at spacing `h`.
    d: History<N>,
    t: f64,
    h: f64,
    /// The order of the last step (its interpolating polynomial's degree); 0: none.
    order: usize,
    /// The next step's order and size (the history is rescaled to it then).
    order_next: usize,
    h_next: f64,
    /// Steps taken at spacing `h` and order `order_next`.
    n_equal: usize,
    /// The longest piece of the last step ([`piece_length`]).
    piece: f64,
}

/// The BDF's memory: what it has taken, where the solver stands in it (the end of the last
/// piece), the Newton iteration's rate and the iteration matrix. All inline (no heap); part of
/// the solver's serde value.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Bdf<const N: usize> {
    taken: Taken<N>,
    /// The end of the last piece handed out and accepted.
    at_t: f64,
    at_y: SVector<f64, N>,
    /// The Newton iteration's convergence rate, kept across steps (1 after a new `J`).
    rate: f64,
    matrix: IterationMatrix<N>,
    /// A proposed step, until its first piece is accepted.
    #[serde(skip)]
    pending: Option<Taken<N>>,
    /// What it had taken when the current call began, once the call replaces it.
    #[serde(skip)]
    before: Undo<Taken<N>>,
}

/// What [`Bdf::undo`](Method::undo) puts back besides `taken` and the matrix's `J`.
#[derive(Clone, Copy, Debug)]
pub struct BdfMemo<const N: usize> {
    at_t: f64,
    at_y: SVector<f64, N>,
    rate: f64,
    matrix: MatrixMemo,
}

impl<const N: usize> Default for Taken<N> {
    fn default() -> Self {
        Taken {
            d: [SVector::zeros(); ROWS],
            t: 0.0,
            h: 0.0,
            order: 0,
            order_next: 0,
            h_next: 0.0,
            n_equal: 0,
            piece: 0.0,
        }
    }
}

impl<const N: usize> Default for Bdf<N> {
    fn default() -> Self {
        Bdf {
            taken: Taken::default(),
            at_t: 0.0,
            at_y: SVector::zeros(),
            rate: 1.0,
            matrix: IterationMatrix::default(),
            pending: None,
            before: Undo::Idle,
        }
    }
}

impl<const N: usize> Method<N> for Bdf<N> {
    type Memo = BdfMemo<N>;

    fn begin(&mut self) -> Self::Memo {
        self.before.arm();
        BdfMemo {
            at_t: self.at_t,
            at_y: self.at_y,
            rate: self.rate,
            matrix: self.matrix.begin(),
        }
    }

    fn undo(&mut self, memo: Self::Memo) {
        if let Some(taken) = self.before.take() {
            self.taken = taken;
        }
        (self.at_t, self.at_y, self.rate) = (memo.at_t, memo.at_y, memo.rate);
        self.matrix.undo(memo.matrix);
        self.pending = None;
    }

    fn propose<Sys: OdeSystem<N>>(
        &mut self,
        sys: &Sys,
        work: &mut Work<'_, N>,
        at: Point<'_, N>,
        limit: Limit,
    ) -> Result<Step<N>, IntegratorError> {
        self.pending = None;
        if !self.continues_from(at) {
            self.restart(sys, work, at);
        }
        if at.t < self.taken.t {
            // Inside the last step: a piece of it, no rhs (but an attempt of the call's bound).
            work.spend(at.t)?;
            return Ok(piece(&self.taken, at.t, limit, 0.0, false));
        }
        let (taken, error, after_reject) = self.step(sys, work, at)?;
        let step = piece(&taken, at.t, limit, error, after_reject);
        self.pending = Some(taken);
        Ok(step)
    }

    fn accept(&mut self, options: &Options<N>, step: &Step<N>) {
        if let Some(taken) = self.pending.take() {
            self.set_taken(taken);
            self.matrix.age_by(10, options.jacobian_max_age());
        }
        (self.at_t, self.at_y) = (step.t_new, step.y_new);
    }

    fn reset(&mut self) {
        *self = Bdf::default();
    }

    fn system_changed(&mut self) {
        self.taken.order = 0;
        self.matrix.invalidate();
    }

    /// The history holds the old inputs' solution; the Jacobian serves the Newton iteration on.
    fn inputs_changed(&mut self) {
        self.taken.order = 0;
    }

    fn next_step_size(&self) -> Option<f64> {
        (self.taken.h_next > 0.0).then_some(self.taken.h_next)
    }

    fn check_restored(&self) -> Result<(), String> {
        let k = &self.taken;
        let sizes = [k.h, k.h_next, k.piece, self.rate];
        if !(sizes.iter().all(|x| x.is_finite() && *x >= 0.0)
            && k.t.is_finite()
            && self.at_t.is_finite()
            && all_finite(&self.at_y)
            && k.d.iter().all(all_finite))
        {
            return Err("integrator BDF history not finite and >= 0".to_string());
        }
        let orders_ok = k.order <= MAX_ORDER
            && k.order_next <= MAX_ORDER
            && k.n_equal <= MAX_ORDER + 1
            && (k.order == 0 || k.order_next > 0);
        if !orders_ok {
            return Err(format!(
                "integrator BDF order {} (next {}, after {} steps) out of [0, {MAX_ORDER}]",
                k.order, k.order_next, k.n_equal
            ));
        }
        // The solver stands inside the last step (at its end, or between pieces; leniently).
        let inside = k.t - 2.0 * k.h <= self.at_t && self.at_t <= k.t;
        if k.order > 0 && !(k.h > 0.0 && k.h_next > 0.0 && k.piece > 0.0 && inside) {
            return Err(format!(
                "integrator BDF step {} (next {}, piece {}) empty, or t {} outside it",
                k.h, k.h_next, k.piece, self.at_t
            ));
        }
        self.matrix.check_restored()
    }
}

impl<const N: usize> Bdf<N> {
    /// Whether `at` is where the last accepted piece ended (a continuation).
    pub(super) fn continues_from(&self, at: Point<'_, N>) -> bool {
        self.taken.order > 0 && at.t == self.at_t && *at.y == self.at_y
    }

    fn set_taken(&mut self, taken: Taken<N>) {
        self.before.before_change(|| self.taken);
        self.taken = taken;
    }

    /// Order 1 from `at` and its slope, with a first step for order 1 (one rhs).
    fn restart<Sys: OdeSystem<N>>(&mut self, sys: &Sys, work: &mut Work<'_, N>, at: Point<'_, N>) {
        let opts = work.options;
        let (h, n) = initial_step(sys, opts.rtol(), opts.atol(), at.t, at.y, at.f, f64::sqrt);
        work.stats.n_rhs += n;
        let mut d = [SVector::zeros(); ROWS];
        d[0] = *at.y;
        d[1] = at.f * h;
        self.set_taken(Taken {
            d,
            t: at.t,
            h,
            order: 1,
            order_next: 1,
            h_next: h,
            n_equal: 0,
            piece: h,
        });
        (self.at_t, self.at_y) = (at.t, *at.y);
    }

    /// One step from the end of the history (`at`), retrying rejected attempts: the history
    /// it leaves, its error, and whether attempts were rejected.
    fn step<Sys: OdeSystem<N>>(
        &mut self,
        sys: &Sys,
        work: &mut Work<'_, N>,
        at: Point<'_, N>,
    ) -> Result<(Taken<N>, f64, bool), IntegratorError> {
        let (opts, t, y) = (work.options, at.t, at.y);
        let k = &self.taken;
        let order = k.order_next;
        let (mut d, mut h, mut n_equal) = (k.d, k.h, k.n_equal);
        d[0] = *y;
        // The options' longest step bounds the step too, not only its pieces.
        let mut h_want = k.h_next.min(opts.max_step());
        let mut after_reject = false;
        loop {
            if h_want < h_min(t) {
                return Err(IntegratorError::StepSizeUnderflow { t, h: h_want });
            }
            work.spend(t)?;
            if h_want != h {
                rescale(&mut d, order, h_want / h);
                (h, n_equal) = (h_want, 0);
            }
            let t_new = t + h;
            let mut y_pred = d[0];
            let mut psi = SVector::<f64, N>::zeros();
            for j in 1..=order {
                y_pred += d[j];
                psi += d[j] * GAMMA[j];
            }
            psi /= ALPHA[order];
            let c = h / ALPHA[order];
            let predicted = Predicted {
                t: t_new,
                y: y_pred,
                psi,
                c,
                order,
            };
            let Some(Solved {
                y: y_new,
                correction,
                iterations: n_iter,
            }) = self.solve(sys, work, at, &predicted)?
            else {
                work.stats.n_rejected += 1;
                after_reject = true;
                h_want = 0.5 * h;
                continue;
            };
            let safety =
                0.9 * (2 * NEWTON_MAXITER + 1) as f64 / (2 * NEWTON_MAXITER + n_iter) as f64;
            let norm = |e: SVector<f64, N>| opts.error_norm(y, &y_new, e, Sys::POSE);
            let error = norm(correction * weight(order));
            if error.is_nan() || error > 1.0 {
                work.stats.n_rejected += 1;
                after_reject = true;
                let fac = if error.is_finite() {
                    (safety * root(error, order + 1)).max(MIN_FACTOR)
                } else {
                    MIN_FACTOR
                };
                h_want = h * fac.min(0.9);
                // An older `J` may be what failed: the next attempt evaluates one here.
                self.matrix.refresh_if_old();
                continue;
            }
            // The history the step leaves: D^{j+1} y_new = D^j y_new - D^j y_old.
            let mut new = d;
            new[order + 2] = correction - d[order + 1];
            new[order + 1] = correction;
            for i in (0..=order).rev() {
                let above = new[i + 1];
                new[i] += above;
            }
            new[0] = y_new;
            n_equal += 1;
            let (mut order_next, mut h_next) = (order, h);
            if n_equal > order && !after_reject {
                // Order and step from the error estimates one order down, at and one up.
                let down = if order > 1 {
                    root(norm(new[order] * weight(order - 1)), order)
                } else {
                    0.0
                };
                let here = root(error, order + 1);
                let up = if order < MAX_ORDER {
                    root(norm(new[order + 2] * weight(order + 1)), order + 2)
                } else {
                    0.0
                };
                let best = if up > here && up >= down {
                    order_next = order + 1;
                    up
                } else if down > here {
                    order_next = order - 1;
                    down
                } else {
                    here
                };
                h_next = h * (safety * best).min(MAX_FACTOR);
                n_equal = 0;
            }
            let mut taken = Taken {
                d: new,
                t: t_new,
                h,
                order,
                order_next,
                h_next,
                n_equal,
                piece: h,
            };
            taken.piece = piece_length(&taken, opts, Sys::POSE);
            return Ok((taken, error, after_reject));
        }
    }

    /// The implicit solve of one step from its prediction, or `None` if the iteration does not
    /// converge with a fresh Jacobian either.
    fn solve<Sys: OdeSystem<N>>(
        &mut self,
        sys: &Sys,
        work: &mut Work<'_, N>,
        at: Point<'_, N>,
        predicted: &Predicted<N>,
    ) -> Result<Option<Solved<N>>, IntegratorError> {
        loop {
            if !self.matrix.has_jacobian() {
                // `at.f` may be a piece's slope: differences need `f` itself.
                let mut f = SVector::<f64, N>::zeros();
                step_rhs(sys, at.t, at.y, &mut f);
                work.stats.n_rhs += 1;
                self.matrix.evaluate(sys, at.t, at.y, &f, work.stats)?;
                self.rate = 1.0;
            }
            let n_lu = work.stats.n_lu;
            let factorised = self.matrix.factorise(predicted.c, 1.0, work.stats);
            if work.stats.n_lu != n_lu {
                // A new matrix: the rate kept for the old one says nothing (CVODE's rule).
                self.rate = 1.0;
            }
            let outcome = if factorised {
                self.newton(sys, work, predicted)
            } else {
                None
            };
            if outcome.is_some() || self.matrix.is_fresh() {
                return Ok(outcome);
            }
            self.matrix.refresh_if_old();
        }
    }

    /// Simplified Newton iterations from the prediction with the current LU.
    fn newton<Sys: OdeSystem<N>>(
        &mut self,
        sys: &Sys,
        work: &mut Work<'_, N>,
        p: &Predicted<N>,
    ) -> Option<Solved<N>> {
        let lu = self.matrix.lu()?;
        let opts = work.options;
        let mut y = p.y;
        let mut correction = SVector::<f64, N>::zeros();
        let mut last: Option<f64> = None;
        let allowance = NEWTON_TEST / weight(p.order);
        for k in 0..NEWTON_MAXITER {
            let mut f = SVector::<f64, N>::zeros();
            step_rhs(sys, p.t, &y, &mut f);
            work.stats.n_rhs += 1;
            if !all_finite(&f) {
                return None;
            }
            let mut dy = f - (p.psi + correction) / p.c;
            lu.solve_mut(&mut dy);
            let size = opts.error_norm(&p.y, &y, dy, Sys::POSE);
            if let Some(last) = last {
                if size > 2.0 * last {
                    return None;
                }
                self.rate = (RATE_DECAY * self.rate).max(size / last);
            }
            y += dy;
            correction += dy;
            if !all_finite(&y) {
                return None;
            }
            if size == 0.0 || size * self.rate.min(1.0) <= allowance {
                return Some(Solved {
                    y,
                    correction,
                    iterations: k + 1,
                });
            }
            last = Some(size);
        }
        None
    }
}

/// A step's prediction: its end `t`, the predicted `y`, the history's part `psi` of the NDF's
/// equation `c f(t, y) - psi - (y - y_pred) = 0`, `c = h / alpha_k`, and the order `k`.
struct Predicted<const N: usize> {
    t: f64,
    y: SVector<f64, N>,
    psi: SVector<f64, N>,
    c: f64,
    order: usize,
}

/// A converged step: its end, its correction from the prediction, the Newton iterations.
struct Solved<const N: usize> {
    y: SVector<f64, N>,
    correction: SVector<f64, N>,
    iterations: usize,
}

/// What the error test weighs order `k`'s correction by: its error constant, held
/// [`TIGHTENING`] below the tolerance.
fn weight(k: usize) -> f64 {
    ERROR_CONST[k] * TIGHTENING
}

/// The longest piece of `taken`'s step that a cubic Hermite through its ends and slopes
/// interpolates within [`PIECE_ERROR`] of the tolerance: the cubic is exact to degree 3, and
/// misses the polynomial's `d[4] p_4 + d[5] p_5` by about `(tau / h)^4 |d[4] + d[5]| / 384`.
fn piece_length<const N: usize>(
    taken: &Taken<N>,
    options: &Options<N>,
    pose: Option<super::pose::Pose>,
) -> f64 {
    if taken.order < 4 {
        return taken.h;
    }
    let mut high = taken.d[4];
    if taken.order == 5 {
        high += taken.d[5];
    }
    let size = options.error_norm(&taken.d[0], &taken.d[0], high, pose);
    let piece = taken.h * (384.0 * PIECE_ERROR / size).sqrt().sqrt();
    piece.min(taken.h)
}

/// The piece of `taken`'s step from `t` within `limit`: as long as [`piece_length`] allows, the
/// rest of the step if that is not much longer, and landing on `limit`'s time where it falls
/// inside.
fn piece<const N: usize>(
    taken: &Taken<N>,
    t: f64,
    limit: Limit,
    error: f64,
    after_reject: bool,
) -> Step<N> {
    let rest = taken.t - t;
    let mut end = if rest <= STRETCH * taken.piece {
        taken.t
    } else if rest < 2.0 * taken.piece {
        t + 0.5 * rest
    } else {
        t + taken.piece
    };
    match limit.bound {
        Bound::Max(h_max) => end = end.min(t + h_max),
        Bound::Land(t_end) if t_end <= end || t_end - t <= STRETCH * (end - t) => {
            end = t_end.min(taken.t);
        }
        Bound::Land(_) => {}
    }
    end = end.min(t + limit.h_pose);
    let (y_new, slope) = interpolate(taken, end);
    Step {
        t_new: end,
        y_new,
        h: end - t,
        error,
        h_wanted: taken.h_next,
        after_reject,
        slope: Some(slope),
    }
}

/// The step's interpolating polynomial at `s` (in `[t - h, t]`), and its slope: `d[0] + sum_j
/// d[j] p_j(s)` with `p_j = prod_{m < j} (s - t + m h) / ((m + 1) h)`; exactly `d[0]` at `t`.
fn interpolate<const N: usize>(taken: &Taken<N>, s: f64) -> (SVector<f64, N>, SVector<f64, N>) {
    let (t, h) = (taken.t, taken.h);
    let mut y = taken.d[0];
    let mut slope = SVector::<f64, N>::zeros();
    let (mut p, mut dp) = (1.0, 0.0);
    for j in 1..=taken.order {
        let m = (j - 1) as f64;
        let x = (s - t + m * h) / ((m + 1.0) * h);
        dp = dp * x + p / ((m + 1.0) * h);
        p *= x;
        y += taken.d[j] * p;
        slope += taken.d[j] * dp;
    }
    if s == t {
        y = taken.d[0];
    }
    (y, slope)
}

/// `x^(-1/p)`: the step factor an error `x` of order `h^p` asks for (`libm`'s, the same bits
/// everywhere); infinite for `x = 0`.
fn root(x: f64, p: usize) -> f64 {
    if x == 0.0 {
        return f64::INFINITY;
    }
    match p {
        2 => 1.0 / x.sqrt(),
        _ => libm::pow(x, -1.0 / p as f64),
    }
}

/// Rescales the differences of order `0..=order` from spacing `h` to `factor h`: those of the
/// same interpolating polynomial (SciPy's `change_D`: `D <- (R U)^T D`).
fn rescale<const N: usize>(d: &mut History<N>, order: usize, factor: f64) {
    let r = r_matrix(order, factor);
    let u = r_matrix(order, 1.0);
    let mut ru = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
    for i in 0..=order {
        for j in 0..=order {
            ru[i][j] = (0..=order).map(|m| r[i][m] * u[m][j]).sum();
        }
    }
    let old = *d;
    for (j, dj) in d.iter_mut().enumerate().take(order + 1) {
        *dj = SVector::zeros();
        for (i, di) in old.iter().enumerate().take(order + 1) {
            *dj += di * ru[i][j];
        }
    }
}

/// `R_ij = prod_{m=1..=i} (m - 1 - factor j) / m` (row 0 all ones).
fn r_matrix(order: usize, factor: f64) -> [[f64; MAX_ORDER + 1]; MAX_ORDER + 1] {
    let mut r = [[0.0; MAX_ORDER + 1]; MAX_ORDER + 1];
    r[0][..=order].fill(1.0);
    for i in 1..=order {
        let above = r[i - 1];
        for (j, rij) in r[i].iter_mut().enumerate().take(order + 1) {
            *rij = above[j] * ((i - 1) as f64 - factor * j as f64) / i as f64;
        }
    }
    r
}

#[cfg(test)]
mod tests;

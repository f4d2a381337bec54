//! The iteration matrix `I/(h gamma) - J` of a linearly implicit method, with the Jacobian `J`
//! and `df/dt` it is made of, and the bookkeeping that lets both be reused: `J` over many steps
//! (its age, in tenths of a step), a factorisation while `h` stays within a band. There are two
//! factorisations of the one `J`: ROS34PW2's and the two-stage method's (another `gamma`).
//!
//! The LUs themselves are not serialised: `(J, h)` are, and each LU is rebuilt from them on
//! demand, bit for bit, so a cloned or deserialised solver continues identically.
//!
//! A call that fails puts the matrix back ([`begin`](IterationMatrix::begin),
//! [`undo`](IterationMatrix::undo)): its bookkeeping from a small memo, `J` and `df/dt` from
//! a copy taken only when the call re-evaluates them (a copy of both at every call was 8 % of a
//! point with new inputs at 1 ms, with the methods' other memory).
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::error::{all_finite, IntegratorError};
use super::lu::Lu;
use super::stats::Stats;
use super::system::{with_pose_rows, OdeSystem};

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct IterationMatrix<const N: usize> {
    jac: SMatrix<f64, N, N>,
    dfdt: SVector<f64, N>,
    jac_valid: bool,
    /// Age of `jac` in tenths of a step (0: evaluated at the current point).
    jac_age: u32,
    /// `LU(I/(h gamma) - jac)` of ROS34PW2's `gamma`, and of the two-stage method's.
    main: Factor<N>,
    short: Factor<N>,
    /// `(J, df/dt)` as they were when the current call began, once it re-evaluates them.
    #[serde(skip)]
    before: Undo<(SMatrix<f64, N, N>, SVector<f64, N>)>,
}

/// What [`IterationMatrix::undo`] puts back besides `J` and `df/dt`.
#[derive(Clone, Copy, Debug)]
pub struct MatrixMemo {
    jac_valid: bool,
    jac_age: u32,
    factors: [(f64, bool); 2],
}

/// A value as it was when a call began, copied the first time the call changes it.
#[derive(Debug, Default)]
pub(crate) enum Undo<T> {
    /// No call is open (or its first change has been copied).
    #[default]
    Idle,
    /// A call is open and has not changed the value yet.
    Armed,
    Saved(T),
}

impl<T> Undo<T> {
    pub(crate) fn arm(&mut self) {
        *self = Undo::Armed;
    }

    /// Call before changing the value: the first change of a call copies it.
    pub(crate) fn before_change(&mut self, value: impl FnOnce() -> T) {
        if matches!(self, Undo::Armed) {
            *self = Undo::Saved(value());
        }
    }

    /// The copy, if the call changed the value; disarms.
    pub(crate) fn take(&mut self) -> Option<T> {
        match std::mem::take(self) {
            Undo::Saved(v) => Some(v),
            _ => None,
        }
    }
}

/// A copy of a solver is not inside its original's call.
impl<T> Clone for Undo<T> {
    fn clone(&self) -> Self {
        Undo::Idle
    }
}

/// One factorisation of `I/(h gamma) - J`: the `h` it is (logically) for and whether it matches
/// the current `J`; the LU itself is a cache, rebuilt from `(J, h)` when absent.
#[derive(Debug, Default, Serialize, Deserialize)]
struct Factor<const N: usize> {
    h: f64,
    valid: bool,
    #[serde(skip)]
    lu: Option<Lu<N>>,
}

/// A clone leaves the LU behind, as serialisation does (a copy of a solver, an FMU state, need
/// not carry 2 x N^2 values it can rebuild). A clone that goes on rebuilds them from `(J, h)`,
/// bit for bit.
impl<const N: usize> Clone for Factor<N> {
    fn clone(&self) -> Self {
        Factor {
            h: self.h,
            valid: self.valid,
            lu: None,
        }
    }
}

/// Relative `h` mismatch under which an LU is reused as is: it absorbs rounding jitter in
/// `t_end - t` when every communication step is the same length (ROS34PW2's module doc).
const LU_H_TOL: f64 = 1e-8;

impl<const N: usize> Factor<N> {
    /// See [`IterationMatrix::factorise`].
    fn factorise(
        &mut self,
        jac: &SMatrix<f64, N, N>,
        h: f64,
        gamma: f64,
        stats: &mut Stats,
    ) -> bool {
        if !(self.valid && (h - self.h).abs() <= LU_H_TOL * self.h) {
            self.h = h;
            self.valid = true;
            self.lu = None;
            stats.n_lu += 1;
        }
        if self.lu.is_none() {
            // Also the path after deserialisation: same inputs, same bits; not counted again.
            let m = SMatrix::<f64, N, N>::identity() / (self.h * gamma) - jac;
            self.lu = Lu::new(m);
            if self.lu.is_none() {
                self.valid = false;
                return false;
            }
        }
        true
    }

    fn invalidate(&mut self) {
        self.valid = false;
        self.lu = None;
    }
}

impl<const N: usize> Default for IterationMatrix<N> {
    fn default() -> Self {
        IterationMatrix {
            jac: SMatrix::zeros(),
            dfdt: SVector::zeros(),
            jac_valid: false,
            jac_age: 0,
            main: Factor::default(),
            short: Factor::default(),
            before: Undo::Idle,
        }
    }
}

impl<const N: usize> IterationMatrix<N> {
    /// Whether `J` is there to be used (it may be old).
    pub fn has_jacobian(&self) -> bool {
        self.jac_valid
    }

    /// Evaluates `J` and `df/dt` at `(t, y)`, `f0 = f(t, y)`.
    pub fn evaluate<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
        stats: &mut Stats,
    ) -> Result<(), IntegratorError> {
        self.before.before_change(|| (self.jac, self.dfdt));
        // The solver's f leaves a pose's X, Y rows to the system; differences of rhs need them.
        let full = with_pose_rows::<S, N>(y, f0);
        let n = sys.jacobian(t, y, &full, &mut self.jac)
            + sys.time_derivative(t, y, &full, &mut self.dfdt);
        stats.n_rhs += u64::from(n);
        stats.n_jac += 1;
        self.jac_valid = true;
        self.jac_age = 0;
        self.main.invalidate();
        self.short.invalidate();
        if all_finite(&self.jac) && all_finite(&self.dfdt) {
            Ok(())
        } else {
            self.jac_valid = false;
            Err(IntegratorError::NonFiniteState { t })
        }
    }

    /// Makes the main LU factorise `I/(h_lu gamma) - J` for an `h_lu` within [`LU_H_TOL`]
    /// (relative) of `h`; false if that matrix is singular. ROS34PW2's, or the BDF's (its own
    /// matrix, `gamma` 1).
    pub fn factorise(&mut self, h: f64, gamma: f64, stats: &mut Stats) -> bool {
        self.main.factorise(&self.jac, h, gamma, stats)
    }

    /// The same for the two-stage method's LU (its own `gamma`).
    pub fn factorise_short(&mut self, h: f64, gamma: f64, stats: &mut Stats) -> bool {
        self.short.factorise(&self.jac, h, gamma, stats)
    }

    /// The factorisation [`factorise`](Self::factorise) made.
    pub fn lu(&self) -> Option<&Lu<N>> {
        self.main.lu.as_ref()
    }

    /// The factorisation [`factorise_short`](Self::factorise_short) made.
    pub fn short_lu(&self) -> Option<&Lu<N>> {
        self.short.lu.as_ref()
    }

    pub fn dfdt(&self) -> &SVector<f64, N> {
        &self.dfdt
    }

    /// Whether `df/dt` is exactly 0 (the vehicle within a communication step, inputs held).
    pub fn autonomous(&self) -> bool {
        self.dfdt.iter().all(|v| *v == 0.0)
    }

    /// The `h` ROS34PW2's factorisation is for, while it is usable.
    pub fn factorised_for(&self) -> Option<f64> {
        self.main.valid.then_some(self.main.h)
    }

    /// Whether `J` was evaluated at the point the current step starts from.
    pub fn is_fresh(&self) -> bool {
        self.jac_valid && self.jac_age == 0
    }

    /// The system changed: `J`, `df/dt` and the factorisation are all stale.
    pub fn invalidate(&mut self) {
        self.jac_valid = false;
        self.main.invalidate();
        self.short.invalidate();
    }

    /// Ages `J` by `tenths` of a step; at `max_age` steps it is re-evaluated at the next use.
    pub fn age_by(&mut self, tenths: u32, max_age: u32) {
        self.jac_age = self.jac_age.saturating_add(tenths);
        if self.jac_age >= max_age.saturating_mul(10) {
            self.refresh();
        }
    }

    /// After a rejected step: a `J` from an earlier point may be what failed, so it is
    /// re-evaluated here (once: a fresh one is not).
    pub fn refresh_if_old(&mut self) {
        if self.jac_age > 0 {
            self.refresh();
        }
    }

    fn refresh(&mut self) {
        self.jac_valid = false;
        self.main.valid = false;
        self.short.valid = false;
    }

    /// Opens a call that [`undo`](Self::undo) can take back.
    pub fn begin(&mut self) -> MatrixMemo {
        self.before.arm();
        MatrixMemo {
            jac_valid: self.jac_valid,
            jac_age: self.jac_age,
            factors: [&self.main, &self.short].map(|f| (f.h, f.valid)),
        }
    }

    /// Puts the matrix back as it was at [`begin`](Self::begin). The LUs are rebuilt from
    /// `(J, h)` when next used, bit for bit (not counted again).
    pub fn undo(&mut self, memo: MatrixMemo) {
        if let Some((jac, dfdt)) = self.before.take() {
            (self.jac, self.dfdt) = (jac, dfdt);
        }
        (self.jac_valid, self.jac_age) = (memo.jac_valid, memo.jac_age);
        for (f, (h, valid)) in [&mut self.main, &mut self.short]
            .into_iter()
            .zip(memo.factors)
        {
            (f.h, f.valid, f.lu) = (h, valid, None);
        }
    }

    /// The factorisations' `h`, for the check of a restored state's step-size memory.
    pub fn lu_hs(&self) -> [f64; 2] {
        [self.main.h, self.short.h]
    }

    pub fn check_restored(&self) -> Result<(), String> {
        if self.jac_valid && !(all_finite(&self.jac) && all_finite(&self.dfdt)) {
            return Err("integrator Jacobian marked valid but not finite".to_string());
        }
        Ok(())
    }
}

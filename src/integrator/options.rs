//! What the caller chooses for an integration: tolerances, the work bound of a call, fixed
//! steps for convergence studies, the Jacobian's age limit and the longest step over points.
//! Sanitised rather than rejected, because the FMU cannot fail where it sets them.
use super::pose::Pose;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// The solver's options; every method reads the same ones.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Options<const N: usize> {
    rtol: f64,
    atol: SVector<f64, N>,
    max_steps: u64,
    /// `Some(h)`: take steps of exactly `h` (clipped to land), no error-based rejection.
    fixed_step: Option<f64>,
    jacobian_max_age: u32,
    max_step: f64,
}

impl<const N: usize> Options<N> {
    /// Relative tolerance `rtol` and absolute tolerances `atol` (per state); at most 100000 step
    /// attempts per call, adaptive steps, the Jacobian re-evaluated after 20 steps, no longest
    /// step.
    pub fn new(rtol: f64, atol: SVector<f64, N>) -> Self {
        Options {
            rtol: 0.0,
            atol,
            max_steps: 100_000,
            fixed_step: None,
            jacobian_max_age: 20,
            max_step: f64::INFINITY,
        }
        .with_tolerances(rtol, atol)
    }

    /// `rtol` clamped to `[1e-14, 1]` (NaN becomes 1e-6); a negative or NaN `atol_i` becomes 0.
    pub fn with_tolerances(self, rtol: f64, atol: SVector<f64, N>) -> Self {
        Options {
            rtol: if rtol.is_nan() {
                1e-6
            } else {
                rtol.clamp(1e-14, 1.0)
            },
            atol: atol.map(|a| if a >= 0.0 { a } else { 0.0 }),
            ..self
        }
    }

    /// Maximum step attempts (accepted or rejected) per call (`step()`, `advance()`,
    /// `advance_dense()`); at least 1.
    pub fn with_max_steps(self, max_steps: u64) -> Self {
        Options {
            max_steps: max_steps.max(1),
            ..self
        }
    }

    /// `Some(h)`: fixed steps of `h` (the last one clipped to land), no error-based rejection;
    /// for convergence studies. `None` (default): adaptive. Non-positive `h` means `None`.
    pub fn with_fixed_step(self, h: Option<f64>) -> Self {
        Options {
            fixed_step: h.filter(|h| h.is_finite() && *h > 0.0),
            ..self
        }
    }

    /// Accepted steps after which the Jacobian is re-evaluated even without a rejection
    /// (default 20; at least 1).
    pub fn with_jacobian_max_age(self, steps: u32) -> Self {
        Options {
            jacobian_max_age: steps.max(1),
            ..self
        }
    }

    /// The longest step [s] when no stop time is set (steps over the points a caller asks
    /// for); a step towards a stop time is planned from it instead. Not positive (or NaN):
    /// unbounded, the default.
    pub fn with_max_step(self, h: f64) -> Self {
        Options {
            max_step: if h > 0.0 { h } else { f64::INFINITY },
            ..self
        }
    }

    pub fn rtol(&self) -> f64 {
        self.rtol
    }
    pub fn atol(&self) -> &SVector<f64, N> {
        &self.atol
    }
    pub fn max_steps(&self) -> u64 {
        self.max_steps
    }
    pub fn fixed_step(&self) -> Option<f64> {
        self.fixed_step
    }
    pub fn jacobian_max_age(&self) -> u32 {
        self.jacobian_max_age
    }
    pub fn max_step(&self) -> f64 {
        self.max_step
    }

    /// The scale of component `i` over a step from `y` to `y_new`: `atol_i + rtol max(|y_i|,
    /// |y_new_i|)`.
    pub(crate) fn scale(&self, i: usize, y: &SVector<f64, N>, y_new: &SVector<f64, N>) -> f64 {
        (self.atol[i] + self.rtol * y[i].abs().max(y_new[i].abs())).max(f64::MIN_POSITIVE)
    }

    /// Scaled RMS norm of `e` over a step `y -> y_new` ([`scale`](Self::scale)), a pose's own
    /// states left out.
    #[inline(always)]
    pub(crate) fn norm(
        &self,
        y: &SVector<f64, N>,
        y_new: &SVector<f64, N>,
        e: &SVector<f64, N>,
        pose: Option<Pose>,
    ) -> f64 {
        let mut acc = 0.0;
        let mut n = 0;
        for i in 0..N {
            if pose.is_some_and(|p| p.is_pose(i)) {
                continue;
            }
            n += 1;
            let q = e[i] / self.scale(i, y, y_new);
            acc += q * q;
        }
        (acc / n.max(1) as f64).sqrt()
    }

    /// The [`norm`](Self::norm) of a step's error estimate `e`, a pose's velocities held
    /// tighter ([`Pose::tighten`]).
    #[inline(always)]
    pub(crate) fn error_norm(
        &self,
        y: &SVector<f64, N>,
        y_new: &SVector<f64, N>,
        mut e: SVector<f64, N>,
        pose: Option<Pose>,
    ) -> f64 {
        if let Some(p) = pose {
            p.tighten(&mut e);
        }
        self.norm(y, y_new, &e, pose)
    }

    /// Checks options read back from a serialized state: in range, and at most
    /// `max_steps_limit` attempts per call.
    pub(crate) fn check(&self, max_steps_limit: u64) -> Result<(), String> {
        if !(self.rtol >= 1e-14 && self.rtol <= 1.0) {
            return Err(format!("integrator rtol {} out of [1e-14, 1]", self.rtol));
        }
        if !self.atol.iter().all(|&a| a.is_finite() && a >= 0.0) {
            return Err("integrator atol not finite and >= 0".to_string());
        }
        if self.max_steps == 0 || self.max_steps > max_steps_limit {
            return Err(format!(
                "integrator max_steps {} out of [1, {max_steps_limit}]",
                self.max_steps
            ));
        }
        if self.fixed_step.is_some_and(|h| !(h.is_finite() && h > 0.0))
            || self.jacobian_max_age == 0
            || self.max_step.is_nan()
            || self.max_step <= 0.0
        {
            return Err("integrator options invalid".to_string());
        }
        Ok(())
    }

    /// The same options for the first `M` states (`M <= N`).
    pub fn head<const M: usize>(&self) -> Options<M> {
        Options {
            rtol: self.rtol,
            atol: self.atol.fixed_rows::<M>(0).into_owned(),
            max_steps: self.max_steps,
            fixed_step: self.fixed_step,
            jacobian_max_age: self.jacobian_max_age,
            max_step: self.max_step,
        }
    }
}

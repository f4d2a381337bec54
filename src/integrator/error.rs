//! Why an integration could not proceed, and the finiteness check behind most of the reasons.
use nalgebra::SMatrix;

/// Why an integration could not proceed. `t` is always the last good time.
#[derive(Clone, Debug, PartialEq)]
pub enum IntegratorError {
    /// The state, or `f` or its Jacobian at the state, is NaN or infinite.
    NonFiniteState { t: f64 },
    /// Rejections drove the step size `h` below what `t` can resolve (~1e-14 |t|).
    StepSizeUnderflow { t: f64, h: f64 },
    /// More than `max_steps` step attempts in one call.
    TooManySteps { t: f64, max_steps: u64 },
    /// `t_end` is not finite and strictly after `t` (or `t` itself is not finite).
    InvalidInterval { t: f64, t_end: f64 },
    /// A verb that goes on from the solver's own point before [`start`](super::Solver::start)
    /// gave it one (or after a reset, a change of the system or of the options).
    NotStarted,
    /// [`interpolate`](super::Solver::interpolate) at `t` outside the last step `[t0, t1]`.
    OutsideLastStep { t: f64, t0: f64, t1: f64 },
}

impl std::fmt::Display for IntegratorError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            IntegratorError::NonFiniteState { t } => {
                write!(f, "non-finite state or derivative at t = {t:e}")
            }
            IntegratorError::StepSizeUnderflow { t, h } => {
                write!(
                    f,
                    "step size underflow at t = {t:e}: h = {h:e} is too small"
                )
            }
            IntegratorError::TooManySteps { t, max_steps } => {
                write!(
                    f,
                    "more than {max_steps} steps needed; stopped at t = {t:e}"
                )
            }
            IntegratorError::InvalidInterval { t, t_end } => {
                write!(
                    f,
                    "invalid interval: t = {t:e}, t_end = {t_end:e} (need finite t_end > t)"
                )
            }
            IntegratorError::NotStarted => write!(f, "the solver has no state: start it first"),
            IntegratorError::OutsideLastStep { t, t0, t1 } => {
                write!(f, "t = {t:e} is outside the last step [{t0:e}, {t1:e}]")
            }
        }
    }
}

impl std::error::Error for IntegratorError {}

/// Branch-free (checked several times a step): `v - v` is 0 for a finite `v` and NaN for an
/// infinite or NaN one, so the sum is 0 exactly when every entry is finite.
#[inline]
#[allow(clippy::eq_op)] // v - v is the test
pub(crate) fn all_finite<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> bool {
    // Two lanes (one vector register): a single sum is a chain of dependent adds as long as
    // the vector, on every step's path.
    let mut lanes = [0.0; 2];
    for (k, v) in m.iter().enumerate() {
        lanes[k % 2] += v - v;
    }
    lanes[0] + lanes[1] == 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SVector;

    #[test]
    fn all_finite_is_false_exactly_where_an_entry_is_infinite_or_nan() {
        let edge = [
            0.0,
            -0.0,
            5e-324,
            -f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            1.0,
        ];
        assert!(all_finite(&SVector::<f64, 7>::from(edge)));
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, -f64::NAN] {
            for i in 0..7 {
                let mut v = SVector::<f64, 7>::from(edge);
                v[i] = bad;
                assert!(!all_finite(&v), "{bad} at {i}");
            }
        }
    }
}

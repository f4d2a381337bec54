//! What the integration cost.
use serde::{Deserialize, Serialize};

/// Work counters, cumulative over the solver's life (not cleared by `reset()`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// `rhs` evaluations, including those spent in Jacobians and the first-step estimate.
    pub n_rhs: u64,
    /// Jacobian (and `df/dt`) evaluations.
    pub n_jac: u64,
    /// LU factorisations of the iteration matrix `I/(h gamma) - J`.
    pub n_lu: u64,
    /// Accepted steps (of the BDF: the pieces it hands the dense output, see `bdf.rs`).
    pub n_accepted: u64,
    /// Rejected step attempts (error too large, non-finite values, or a singular matrix).
    pub n_rejected: u64,
}

//! The physics of Purdy & Wormell (2003): pure functions of state, inputs and parameters.
//! No FFI, no logging, no I/O.
pub mod drive;
pub mod dual;
mod elementary;
pub mod final_drive;
mod gauss_legendre;
pub mod load;
mod log1p;
pub mod monolithic;
pub mod params;
pub mod shear;
pub mod torque_vehicle;
pub mod track;
pub mod vehicle;

#[cfg(test)]
pub(crate) mod derivative_tests;

pub use params::{ParamError, Params};
pub use vehicle::{idx, Forces, Inputs, Outputs, State, TrackForces, Vehicle, N_STATES};

/// Sprocket speeds `(omega_l, omega_r)` for steer ratio `n` at straight-running speed `vn`
/// (eqs. 17-20). `n > 1` turns right (clockwise).
pub fn sprocket_speeds<T: dual::Real>(n: T, vn: T, sprocket_radius: f64) -> (T, T) {
    let omega_n = vn / sprocket_radius;
    let d_omega = omega_n * (n - 1.0) / (n + 1.0);
    (omega_n + d_omega, omega_n - d_omega)
}

//! The 3-DOF vehicle (eqs. 11-13), lateral weight transfer (eqs. 14-15) and earth-frame
//! kinematics (eq. 21), as a pure function of state, inputs and parameters.
//!
//! The equations are written once over a scalar [`Real`] (the `*_at` functions): on `f64` they
//! are the model, on a [`Dual`](super::dual::Dual) they give its exact derivatives as well (the
//! Jacobian, the directional derivatives of every output).
//!
//! Here: the forces of the paper's model, the accelerations (eqs. 11-13) and the outputs; in
//! `types.rs` the state, inputs, forces and outputs; `kinematics.rs` the sliding velocities and
//! eq. 21; `load_transfer.rs` eqs. 14-15 and lift-off; `options.rs` the forces with the options
//! beyond the paper; `jacobian.rs` the vehicle as the integrator's ODE, with its exact
//! Jacobian.
use super::dual::Real;
use super::params::Path;
use super::track::{coefficients_pair, ForceCoefficients, Sliding};

mod jacobian;
mod kinematics;
mod load_transfer;
mod options;
#[cfg(test)]
mod tests;
mod types;

pub use jacobian::kinematic_jacobian;
pub use kinematics::{
    curvature, position_rates, turn_radius, MAX_CURVATURE, MAX_TURN_RADIUS, POSE,
};
pub use load_transfer::{track_loads, unclamped_track_loads};
pub use types::{idx, Forces, Inputs, Outputs, State, TrackForces, Vehicle, ATOL_SCALE, N_STATES};

impl Vehicle {
    /// Track forces for body velocities `(u, v, r)`.
    pub fn forces(&self, u: f64, v: f64, r: f64) -> Forces {
        self.forces_at(u, v, r, self.inputs.omegas())
    }

    /// Track forces for body velocities `(u, v, r)` and sprocket speeds `omega` (the inputs
    /// are not read).
    pub fn forces_at<T: Real>(&self, u: T, v: T, r: T, omega: [T; 2]) -> Forces<T> {
        self.forces_on(self.params.path(), u, v, r, omega)
    }

    /// [`forces_at`](Self::forces_at) on the path a rhs asked for once, for the forces and
    /// the accelerations.
    #[inline(always)]
    fn forces_on<T: Real>(&self, path: Path, u: T, v: T, r: T, omega: [T; 2]) -> Forces<T> {
        if let Path::Options { slope } = path {
            return self.option_forces(u, v, r, omega, slope.1).0;
        }
        let p = &self.params;
        let l = p.half_length();
        let rs = p.sprocket_radius;
        let [om_l, om_r] = omega;
        let (kin_l, kin_r) = self.sliding(u, v, r, omega);
        let [phi_l, phi_r] =
            coefficients_pair([kin_l, kin_r], l, p.n_sections, p.slip_regularization);

        let weight = p.mass * p.gravity;
        let (fz_l, fz_r, lift_off) = track_loads(weight, p.mu, self.transfer(), phi_l.y, phi_r.y);

        let track = |phi: ForceCoefficients<T>, fz: T, kin: Sliding<T>, omega: T| {
            let load = fz * p.mu;
            let (fx, fy, mz) = (load * phi.x, load * phi.y, load * phi.m);
            TrackForces {
                fx,
                fy,
                mz,
                fz,
                slip: kin.u_s,
                sprocket_torque: fx * rs,
                sprocket_power: fx * rs * omega,
                // -sum(dFx u_s + dFy (v + x r)) = -(Fx u_s + Fy v + Mz r), from eqs. 1-2.
                sliding_power: -(fx * kin.u_s + fy * kin.v + mz * kin.r),
                rolling: T::cst(0.0),
                rolling_power: T::cst(0.0),
                pressure_centre: T::cst(0.0),
            }
        };
        Forces {
            left: track(phi_l, fz_l, kin_l, om_l),
            right: track(phi_r, fz_r, kin_r, om_r),
            lift_off,
        }
    }

    /// `(du/dt, dv/dt, dr/dt)` from the forces (eqs. 11-13), at heading `psi` (on a slope
    /// gravity's components in body axes depend on it).
    fn accelerations<T: Real>(
        &self,
        path: Path,
        (u, v, r, psi): (T, T, T, T),
        f: &Forces<T>,
    ) -> (T, T, T) {
        let p = &self.params;
        if let Path::Options { slope } = path {
            // Running resistance at each track's centre line, gravity at the centre of mass.
            let (sin_t, cos_t) = (psi - p.slope_heading).sin_cos();
            let mgs = p.mass * p.gravity * slope.0;
            let (fgx, fgy) = (-(cos_t * mgs), sin_t * mgs);
            let (l, r_) = (&f.left, &f.right);
            let fx = l.fx + r_.fx + l.rolling + r_.rolling + fgx;
            let du = fx / p.mass + v * r;
            let dv = (l.fy + r_.fy + fgy) / p.mass - u * r;
            let yaw = l.mz + r_.mz + (l.fx - r_.fx + l.rolling - r_.rolling) * p.half_gauge();
            return (du, dv, yaw / p.yaw_inertia);
        }
        let du = (f.left.fx + f.right.fx) / p.mass + v * r;
        let dv = (f.left.fy + f.right.fy) / p.mass - u * r;
        let dr =
            (f.left.mz + f.right.mz + (f.left.fx - f.right.fx) * p.half_gauge()) / p.yaw_inertia;
        (du, dv, dr)
    }

    /// `dy/dt` together with the forces it came from.
    pub fn derivatives_and_forces(&self, y: &State) -> (State, Forces) {
        let (dy, f) = self.derivatives_at(&(*y).into(), self.inputs.omegas());
        (dy.into(), f)
    }

    /// `dy/dt` at state `y` and sprocket speeds `omega`, with the forces it came from.
    pub fn derivatives_at<T: Real>(
        &self,
        y: &[T; N_STATES],
        omega: [T; 2],
    ) -> ([T; N_STATES], Forces<T>) {
        let (mut dy, f) = self.dynamics_at(y, omega);
        (dy[idx::X], dy[idx::Y]) = position_rates(y);
        (dy, f)
    }

    /// [`Vehicle::derivatives_at`] with `dX/dt` and `dY/dt` left zero: what the integrator's
    /// stages need when it integrates the pose by quadrature (those rows cost a `sin_cos`).
    /// Inlined: a caller that drops the forces then does not copy them.
    #[inline(always)]
    pub fn dynamics_at<T: Real>(
        &self,
        y: &[T; N_STATES],
        omega: [T; 2],
    ) -> ([T; N_STATES], Forces<T>) {
        let (psi, u, v, r) = (y[idx::PSI], y[idx::U], y[idx::V], y[idx::R]);
        let path = self.params.path();
        let f = self.forces_on(path, u, v, r, omega);
        let (du, dv, dr) = self.accelerations(path, (u, v, r, psi), &f);
        let zero = T::cst(0.0);
        ([zero, zero, r, du, dv, dr], f)
    }

    /// Every output at state `y` with the current inputs. Each is finite in every state with
    /// finite velocities: the two ratios, `r / speed` and `speed / r`, are saturated.
    pub fn outputs(&self, y: &State) -> Outputs {
        self.outputs_at(&(*y).into(), self.inputs.omegas())
    }

    /// [`Vehicle::outputs`] at state `y` and sprocket speeds `omega`, for a system of `N >= 6`
    /// states whose first six are the vehicle's: the derivatives beyond them are left zero.
    pub fn outputs_at<T: Real, const N: usize>(
        &self,
        y: &[T; N_STATES],
        omega: [T; 2],
    ) -> Outputs<N, T> {
        let p = &self.params;
        let (psi, u, v, r) = (y[idx::PSI], y[idx::U], y[idx::V], y[idx::R]);
        let (dy, forces) = self.derivatives_at(y, omega);
        let speed = u.hypot(v);
        let (sin, cos) = psi.sin_cos();
        let mut derivatives = [T::default(); N];
        derivatives[..N_STATES].copy_from_slice(&dy);
        Outputs {
            speed,
            // At rest the velocity has no direction (atan2(0, -0) would say pi): 0.
            sideslip: if speed.re() > 0.0 {
                v.atan2(u)
            } else {
                T::cst(0.0)
            },
            latac: dy[idx::V] + u * r,
            longac: dy[idx::U] - v * r,
            vx: u * cos - v * sin,
            vy: u * sin + v * cos,
            curvature: curvature(r, speed),
            turn_radius: turn_radius(r, speed),
            sliding_power: forces.left.sliding_power + forces.right.sliding_power,
            forces,
            kinetic_energy: (u * u + v * v) * (0.5 * p.mass) + r * (0.5 * p.yaw_inertia) * r,
            derivatives,
        }
    }
}

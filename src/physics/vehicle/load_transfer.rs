//! Lateral weight transfer (eqs. 14-15): the normal loads of both tracks, their lift-off clamp,
//! and the loads before the clamp (the event indicators of lift-off).
use super::super::dual::Real;
use super::super::params::Path;
use super::super::track::coefficients_pair;
use super::types::Vehicle;

/// Lateral weight transfer (eqs. 14-15) solved exactly: returns `(Fz_l, Fz_r, lifted)`.
///
/// With `Fy = mu (Fz_l phi_l + Fz_r phi_r)` and `Fz_l + Fz_r = W`, eq. 14 is linear in `Fz_l`:
/// `Fz_l (1 - a) = W (1/2 + mu k phi_r)`, `a = mu k (phi_l - phi_r)`, and likewise
/// `Fz_r (1 - a) = W (1/2 - mu k phi_l)` (docs/model.md; the two forms keep left and right
/// mirror images to the last bit). A load below zero is a lift-off: it is held at zero.
pub fn track_loads<T: Real>(weight: f64, mu: f64, k: f64, phi_l: T, phi_r: T) -> (T, T, bool) {
    let (fz_l, fz_r) = unclamped_track_loads(weight, mu, k, phi_l, phi_r);
    if fz_r.re() <= 0.0 {
        (T::cst(weight), T::cst(0.0), true)
    } else if fz_l.re() <= 0.0 {
        (T::cst(0.0), T::cst(weight), true)
    } else {
        (fz_l, fz_r, false)
    }
}

/// The loads of [`track_loads`] before the lift-off clamp: the right track lifts off exactly
/// where `Fz_r <= 0`, else the left exactly where `Fz_l <= 0`, so each is an event indicator
/// of the clamp. Where `1 - a <= 0` (the interior solution unstable: the load runs to the
/// heavier side) they are `(W, -W)` or `(-W, W)`: never zero, and of the sign they have on
/// approaching `a = 1` (the side with the smaller numerator goes to minus infinity).
pub fn unclamped_track_loads<T: Real>(weight: f64, mu: f64, k: f64, phi_l: T, phi_r: T) -> (T, T) {
    let a = (phi_l - phi_r) * (mu * k);
    let (num_l, num_r) = (
        (phi_r * (mu * k) + 0.5) * weight,
        (T::cst(0.5) - phi_l * (mu * k)) * weight,
    );
    let one_minus_a = T::cst(1.0) - a;
    if one_minus_a.re() > 0.0 {
        (num_l / one_minus_a, num_r / one_minus_a)
    } else if num_l.re() > num_r.re() {
        (T::cst(weight), T::cst(-weight))
    } else {
        (T::cst(-weight), T::cst(weight))
    }
}

impl Vehicle {
    /// `k = H / 2C` of eqs. 14-15, 0 without weight transfer.
    pub(super) fn transfer(&self) -> f64 {
        let p = &self.params;
        if p.weight_transfer {
            p.cg_height / p.track_gauge
        } else {
            0.0
        }
    }

    /// Both tracks' normal loads `(Fz_l, Fz_r)` at body velocities `(u, v, r)` before the
    /// lift-off clamp ([`unclamped_track_loads`]): the event indicators of lift-off, by the
    /// same arithmetic as [`Vehicle::forces`]. Without weight transfer both are `W / 2`.
    pub fn unclamped_loads(&self, u: f64, v: f64, r: f64) -> (f64, f64) {
        if let Path::Options { slope } = self.params.path() {
            return self.option_forces(u, v, r, self.inputs.omegas(), slope.1).1;
        }
        let p = &self.params;
        let (kin_l, kin_r) = self.sliding(u, v, r, self.inputs.omegas());
        let [phi_l, phi_r] = coefficients_pair(
            [kin_l, kin_r],
            p.half_length(),
            p.n_sections,
            p.slip_regularization,
        );
        unclamped_track_loads(p.mass * p.gravity, p.mu, self.transfer(), phi_l.y, phi_r.y)
    }
}

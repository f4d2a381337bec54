//! The forces with the options beyond the paper (docs/model.md section 10): slope, running
//! resistance, an offset centre of mass, longitudinal load transfer, split mu and the
//! shear-displacement law.
use super::super::dual::{norm, Real};
use super::super::track::{ForceCoefficients, Sliding};
use super::super::{load, shear};
use super::load_transfer::{track_loads, unclamped_track_loads};
use super::types::{Forces, TrackForces, Vehicle};

impl Vehicle {
    /// The forces with the options beyond the paper (docs/model.md section 10), and the
    /// normal loads before the lift-off clamp. The element at `x` along a track is at `x - a`
    /// from the centre of mass: its lateral sliding is `v + (x - a) r` and `Mz` is about the
    /// point abreast of the centre of mass. Each track's load has its centre of pressure at
    /// `x_p` ([`super::load`]): `a`, or with longitudinal transfer the pitch balance's
    /// `x_p = a - H (Fx + R) / (m g cos theta)` (the longitudinal specific force is that of the
    /// track forces and running resistance; gravity's share acts at the centre of mass).
    /// `slope_cos`: `cos` of the slope angle ([`Path::Options`](super::super::params::Path)).
    pub(super) fn option_forces<T: Real>(
        &self,
        u: T,
        v: T,
        r: T,
        omega: [T; 2],
        slope_cos: f64,
    ) -> (Forces<T>, (T, T)) {
        let p = &self.params;
        let (l, rs, eps, a) = (
            p.half_length(),
            p.sprocket_radius,
            p.slip_regularization,
            p.cg_offset,
        );
        let (kin_l, kin_r) = self.sliding(u, v, r, omega);
        let kin = [kin_l, kin_r];
        let patch = kin.map(|k| Sliding {
            v: k.v - k.r * a,
            ..k
        });
        let (mu_l, mu_r) = p.track_mu();
        let mu = [mu_l, mu_r];
        let weight = p.mass * p.gravity * slope_cos;
        let k = self.transfer();
        // Running resistance per unit load, at each track's forward speed u_t.
        let u_t = [u + r * p.half_gauge(), u - r * p.half_gauge()];
        let rho = u_t.map(|u_t| -(u_t * p.rolling_resistance) / norm(u_t, T::cst(eps)));
        // The belts only where the shear law reads them (each is a hypot and a division).
        let belt = p.is_shear().then(|| {
            omega.map(|w| shear::Belt::new(w * rs, eps, p.shear_modulus, p.shear_tolerance))
        });
        let coeffs = |x_p: T| match &belt {
            Some(belt) => {
                [0, 1].map(|i| shear::coefficients(patch[i], &belt[i], l, p.n_sections, eps, x_p))
            }
            None => load::coefficients_pair(patch, l, p.n_sections, eps, x_p),
        };
        let (x_p, phi) = if p.longitudinal_weight_transfer {
            let parts = match &belt {
                Some(belt) => {
                    [0, 1].map(|i| shear::linear_parts(patch[i], &belt[i], l, p.n_sections, eps))
                }
                None => load::linear_parts_pair(patch, l, p.n_sections, eps),
            };
            self.pitch_balance(parts, mu, rho, k, coeffs)
        } else {
            let x_p = T::cst(a);
            (x_p, coeffs(x_p))
        };
        let (zl, zr) = unclamped_track_loads(weight, 1.0, k, phi[0].y * mu_l, phi[1].y * mu_r);
        let (fz_l, fz_r, lift_off) = track_loads(weight, 1.0, k, phi[0].y * mu_l, phi[1].y * mu_r);
        let track = |i: usize, fz: T| {
            let load = fz * mu[i];
            let (fx, fy) = (load * phi[i].x, load * phi[i].y);
            let mz = load * phi[i].m - fy * a;
            let rolling = fz * rho[i];
            TrackForces {
                fx,
                fy,
                mz,
                fz,
                slip: kin[i].u_s,
                sprocket_torque: fx * rs,
                sprocket_power: fx * rs * omega[i],
                sliding_power: -(fx * kin[i].u_s + fy * kin[i].v + mz * kin[i].r),
                rolling,
                rolling_power: -(rolling * u_t[i]),
                pressure_centre: if fz.re() > 0.0 { x_p } else { T::cst(0.0) },
            }
        };
        let forces = Forces {
            left: track(0, fz_l),
            right: track(1, fz_r),
            lift_off,
        };
        (forces, (zl, zr))
    }

    /// The centre of pressure of the pitch balance, solved (not lagged), and the coefficients
    /// there. While `|x_p| <= L/3` and both tracks are loaded, every coefficient is affine in
    /// `x_p` and the loads of eqs. 14-15 are `W n_i(x_p) / D(x_p)` with `n_i`, `D` affine, so
    /// `(x_p - a) D + H sum n_i X_i = 0` (`X_i` the track's longitudinal force and running
    /// resistance per unit load) is a quadratic: its root nearest `a` (the one that is `a` at
    /// `H = 0`) in the stable form. Beyond (triangular load, a lifted track) the balance is
    /// bracketed (from `+-L/3`, where the residual costs no forces) and solved by the Illinois
    /// method to round-off, and the tangent of a dual `x_p` is then the implicit one,
    /// `-dR / (dR/dx_p)` with the bracket's slope.
    fn pitch_balance<T: Real>(
        &self,
        parts: [(ForceCoefficients<T>, ForceCoefficients<T>); 2],
        mu: [f64; 2],
        rho: [T; 2],
        k: f64,
        coeffs: impl Fn(T) -> [ForceCoefficients<T>; 2],
    ) -> (T, [ForceCoefficients<T>; 2]) {
        let p = &self.params;
        let (l, a, height) = (p.half_length(), p.cg_offset, p.cg_height);
        let (fy0, fy1) = (
            [parts[0].0.y * mu[0], parts[1].0.y * mu[1]],
            [parts[0].1.y * mu[0], parts[1].1.y * mu[1]],
        );
        let (x0, x1) = (
            [parts[0].0.x * mu[0] + rho[0], parts[1].0.x * mu[1] + rho[1]],
            [parts[0].1.x * mu[0], parts[1].1.x * mu[1]],
        );
        let d0 = T::cst(1.0) - (fy0[0] - fy0[1]) * k;
        let d1 = -(fy1[0] - fy1[1]) * k;
        let n0 = [fy0[1] * k + 0.5, T::cst(0.5) - fy0[0] * k];
        let n1 = [fy1[1] * k, -(fy1[0] * k)];
        let q2 = d1 + (n1[0] * x1[0] + n1[1] * x1[1]) * height;
        let q1 =
            d0 - d1 * a + (n0[0] * x1[0] + n1[0] * x0[0] + n0[1] * x1[1] + n1[1] * x0[1]) * height;
        let q0 = -(d0 * a) + (n0[0] * x0[0] + n0[1] * x0[1]) * height;
        let disc = q1 * q1 - q2 * q0 * 4.0;
        if disc.re() >= 0.0 {
            let den = q1 + disc.sqrt().copysign(q1);
            if den.re() != 0.0 {
                let z = q0 * -2.0 / den;
                let (zr, d) = (z.re(), (d0 + d1 * z).re());
                let loaded = (n0[0] + n1[0] * z).re() > 0.0 && (n0[1] + n1[1] * z).re() > 0.0;
                if zr.abs() <= l / 3.0 && d > 0.0 && loaded {
                    let c = [0, 1].map(|i| load::affine(parts[i].0, parts[i].1, z));
                    return (z, c);
                }
            }
        }
        // R(x_p) = x_p - a + H (Fx + R) / W with the loads clamped as the forces clamp them;
        // in the linear range from the parts at hand (the same bits as `coeffs`).
        let b = l / 3.0;
        let at = |z: T| {
            if z.abs().re() <= b {
                [0, 1].map(|i| load::affine(parts[i].0, parts[i].1, z))
            } else {
                coeffs(z)
            }
        };
        let residual = |z: T| {
            let c = at(z);
            let (fz_l, fz_r, _) = track_loads(1.0, 1.0, k, c[0].y * mu[0], c[1].y * mu[1]);
            let fx = fz_l * (c[0].x * mu[0] + rho[0]) + fz_r * (c[1].x * mu[1] + rho[1]);
            (z - a + fx * height, c)
        };
        // Bracketed on the patch: first by the linear range's ends, which cost no forces; a root
        // beyond one is bracketed by it and a trial at twice the linear range's Newton step,
        // then the patch's end.
        let lim = l * (1.0 - 1e-12);
        let mut best = (
            f64::INFINITY,
            0.0,
            T::cst(0.0),
            [ForceCoefficients::default(); 2],
        );
        let mut eval = |z: f64| {
            let (r, c) = residual(T::cst(z));
            if r.re().abs() < best.0 {
                best = (r.re().abs(), z, r, c);
            }
            r.re()
        };
        let (r_b0, r_b1) = (eval(-b), eval(b));
        let mean_slope = (r_b1 - r_b0) / (2.0 * b);
        let mut outward = |edge: f64, r_edge: f64, end: f64| {
            let trial = edge - 2.0 * r_edge / mean_slope;
            let z = if mean_slope > 0.0 && (trial - edge) * (end - trial) > 0.0 {
                trial
            } else {
                end
            };
            let r = eval(z);
            if z == end || (r > 0.0) != (r_edge > 0.0) {
                (edge, r_edge, z, r)
            } else {
                (z, r, end, eval(end))
            }
        };
        let ((mut lo, mut r_lo), (mut hi, mut r_hi)) = if r_b0 >= 0.0 {
            let (near, r_near, far, r_far) = outward(-b, r_b0, -lim);
            ((far, r_far), (near, r_near))
        } else if r_b1 <= 0.0 {
            let (near, r_near, far, r_far) = outward(b, r_b1, lim);
            ((near, r_near), (far, r_far))
        } else {
            ((-b, r_b0), (b, r_b1))
        };
        if r_lo >= 0.0 || r_hi <= 0.0 {
            let z = T::cst(if r_lo >= 0.0 { lo } else { hi });
            return (z, at(z));
        }
        let mut side = 0;
        for _ in 0..200 {
            if hi - lo <= 4.0 * f64::EPSILON * lo.abs().max(hi.abs()) {
                break;
            }
            let mut z = (lo * r_hi - hi * r_lo) / (r_hi - r_lo);
            if !(z > lo && z < hi) {
                z = 0.5 * (lo + hi);
            }
            let r = eval(z);
            if r == 0.0 {
                break;
            } else if r < 0.0 {
                (lo, r_lo) = (z, r);
                if side == -1 {
                    r_hi *= 0.5;
                }
                side = -1;
            } else {
                (hi, r_hi) = (z, r);
                if side == 1 {
                    r_lo *= 0.5;
                }
                side = 1;
            }
        }
        // The evaluated point nearest the root (within the bracket's round-off), as evaluated.
        let (_, z, r, c) = best;
        let dr = r - T::cst(r.re());
        if dr == T::cst(0.0) {
            // f64, or nothing moves x_p.
            return (T::cst(z), c);
        }
        // The implicit tangent -dR / (dR/dx_p), the slope by a central difference.
        let dz = 1e-7 * l;
        let slope =
            (residual(T::cst(z + dz)).0.re() - residual(T::cst(z - dz)).0.re()) / (2.0 * dz);
        let slope = if slope.is_finite() && slope != 0.0 {
            slope
        } else {
            1.0
        };
        let z = T::cst(z) - dr / slope;
        (z, at(z))
    }
}

//! How many Gauss-Legendre nodes a step's pose needs: bounds on the Taylor coefficients of its
//! integrand, from the turn's and the velocities' polynomials.

/// Bounds on the Taylor coefficients in `theta` of a step's integrand `g = (u + iv) e^{i phi}`,
/// for turns up to 0.5 rad (`None` beyond): `w[j] = |u_j| + |v_j|` of the Hermite cubics, `e[k]`
/// bounds `|E_k|`, the `theta^k` coefficient of `e^{i phi}` (`k = 1..4`, term by term from the
/// turn's coefficients `a_k`), `g4` bounds `g`'s `theta^4` coefficient, and `tail5` the sum of
/// `|E_k|` over `k >= 5`: a product of `m` of the `a_k` reaches degree 5 only with one factor
/// of degree at least 3 (`m = 2`) or 2 (`m = 3, 4`), so with `A = sum a_k` and `B_n = sum_{k >=
/// n} a_k` it is at most `B_3 A + B_2 A^2 / 2 + B_2 A^3 / 6 + A^5 e^A / 120`.
pub(super) struct TurnBounds {
    w: [f64; 4],
    e: [f64; 5],
    g4: f64,
    tail5: f64,
    /// The larger of `|u|, |v|` at the start (within `sqrt 2` below the speed): the
    /// distance's rate.
    rate: f64,
}

#[inline(always)]
pub(super) fn turn_bounds(hu: &[f64; 4], hv: &[f64; 4], psi: &[f64; 5]) -> Option<TurnBounds> {
    let [a1, a2, a3, a4] = [psi[1].abs(), psi[2].abs(), psi[3].abs(), psi[4].abs()];
    let a = a1 + a2 + a3 + a4;
    if a > 0.5 {
        return None;
    }
    let e1 = a1;
    let e2 = a2 + 0.5 * a1 * a1;
    let e3 = a3 + a1 * a2 + a1 * a1 * a1 / 6.0;
    let e4 = a4 + 0.5 * a2 * a2 + a1 * a3 + 0.5 * a1 * a1 * a2 + a1 * a1 * a1 * a1 / 24.0;
    let w = [0, 1, 2, 3].map(|j| hu[j].abs() + hv[j].abs());
    let g4 = w[0] * e4 + w[1] * e3 + w[2] * e2 + w[3] * e1;
    let (b3, b2) = (a3 + a4, a2 + a3 + a4);
    // e^A <= 2 for A <= 0.5.
    let tail5 = b3 * a + b2 * a * a * (0.5 + a / 6.0) + a * a * a * a * a / 60.0;
    Some(TurnBounds {
        w,
        e: [1.0, e1, e2, e3, e4],
        g4,
        tail5,
        rate: hu[0].abs().max(hv[0].abs()),
    })
}

/// Whether 4 nodes interpolate the integrand `g` of a step within half a hundredth of `rtol`
/// of the distance run, as [`max_turn`] holds 8 nodes: a cubic's interpolant at the nodes
/// misses `g`'s `theta^4` term by its coefficient ([`TurnBounds`]) times the node polynomial,
/// whose integral over `[0, theta]` is at most [`FEW_NODES_ERROR`]. Only for turns up to 0.5
/// rad, where the higher terms are smaller still. New inputs at every millisecond turn a step
/// some 0.003 rad: half the sines and a quarter of the interpolant's products.
#[inline(always)]
pub(super) fn few_nodes_suffice(b: &TurnBounds, rtol: f64) -> bool {
    b.g4 * FEW_NODES_ERROR <= 0.005 * rtol * b.rate
}

/// Whether 2-point Gauss-Legendre integrates `g` over the whole step within a millionth of
/// `rtol` of the distance run (so that over any number of steps the end's error stays that
/// far below the tolerance). It is exact for cubics, so it misses only `g - (u + iv) =
/// (u + iv) (e^{i phi} - 1)`, from `theta^4` on: `1/180` of that term ([`TurnBounds::g4`]) and at
/// most `1/6` of each higher one (both the rule and the integral of `theta^j` lie in `[0,
/// 1/6]`), whose coefficients the cubics' `w_m` times the tails of `|E_k|` bound. A millisecond
/// step at rtol 1e-3 is within some 1e-12 of its distance.
#[inline(always)]
pub(super) fn two_nodes_suffice(b: &TurnBounds, rtol: f64) -> bool {
    let [_, _, e2, e3, e4] = b.e;
    let t4 = e4 + b.tail5;
    let t3 = e3 + t4;
    let t2 = e2 + t3;
    let higher = b.w[0] * b.tail5 + b.w[1] * t4 + b.w[2] * t3 + b.w[3] * t2;
    b.g4 / 180.0 + higher / 6.0 <= 1e-6 * rtol * b.rate
}

/// `max |int_0^theta prod_k (t - theta_k) dt|` over `[0, 1]` for the 4 nodes `theta_k` (the
/// steady turn's interior error, 2.45e-5 turn^4 of the distance, is this times `turn^4 / 24`).
const FEW_NODES_ERROR: f64 = 5.9e-4;

//! Sine and cosine for the pose's quadrature: IEEE arithmetic alone (the same bits on every
//! platform), without the `libm` crate's general range reduction where the angles allow.

/// `(sin phi, cos phi)` within 6e-16 absolutely for a heading change `|phi| <= 2` (a step
/// turns at most `MAX_TURN` and its Hermite little more), by the Taylor series of the half
/// angle (`|phi / 2| <= 1`, the first term left out below 1e-17) and the double-angle
/// formulas; IEEE arithmetic alone, so the same bits on every platform, in about a third of
/// the `libm` crate's time, without range reduction. Beyond, the `libm` crate's.
#[inline]
fn half_angle_series(phi: f64) -> (f64, f64) {
    if phi.is_nan() || phi.abs() > 2.0 {
        return phi.sin_cos();
    }
    let x = 0.5 * phi;
    let z = x * x;
    let (z2, z4) = (z * z, z * z * (z * z));
    // sin x = x P(z), cos x = Q(z), Estrin's scheme in z, z^2, z^4, z^8.
    const S: [f64; 9] = [
        1.0,
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
        1.0 / 355_687_428_096_000.0,
    ];
    const C: [f64; 10] = [
        1.0,
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
        -1.0 / 6_402_373_705_728_000.0,
    ];
    let pair = |c: &[f64], k: usize| c[k] + z * c[k + 1];
    let p = (pair(&S, 0) + z2 * pair(&S, 2)) + z4 * ((pair(&S, 4) + z2 * pair(&S, 6)) + z4 * S[8]);
    let q = (pair(&C, 0) + z2 * pair(&C, 2))
        + z4 * ((pair(&C, 4) + z2 * pair(&C, 6)) + z4 * pair(&C, 8));
    let (s, c) = (x * p, q);
    // cos 2x = (c - s)(c + s): c - s is exact where it cancels (Sterbenz).
    (2.0 * s * c, (c - s) * (c + s))
}

/// [`half_angle_series`] for the turn inside a step: where `|phi| <= 1/8` (a short step's
/// turn, every node of it) five terms of each half-angle series, the terms left out below
/// 3e-19 of each. The heading's [`sin_cos`] keeps the full series: its reduced angles spread
/// over `[-pi/4, pi/4]`, where this branch would be a coin toss.
#[inline]
pub(crate) fn sin_cos_of_turn(phi: f64) -> (f64, f64) {
    let x = 0.5 * phi;
    let z = x * x;
    if z <= 1.0 / 256.0 {
        const S: [f64; 5] = [1.0, -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362_880.0];
        const C: [f64; 5] = [1.0, -1.0 / 2.0, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40_320.0];
        let p = 1.0 + z * (S[1] + z * (S[2] + z * (S[3] + z * S[4])));
        let q = 1.0 + z * (C[1] + z * (C[2] + z * (C[3] + z * C[4])));
        let s = x * p;
        return (2.0 * s * q, (q - s) * (q + s));
    }
    half_angle_series(phi)
}

/// `(sin x, cos x)` within 5e-16 absolutely for `|x| <= 1e5` (a heading of 16,000 turns): `x`
/// less `k pi/2` in three parts (the first two of 33 bits, so that `k` times each is exact and
/// the first difference too), [`half_angle_series`] of the rest (`|r| <= pi/4`) and the quadrant.
/// IEEE arithmetic alone, so the same bits on every platform, in about half the `libm` crate's
/// time (its general reduction, kernels and call). Beyond, the `libm` crate's.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    use std::f64::consts::FRAC_2_PI;
    // pi/2 = P1 + P2 + P3 (to 2^-119; from 60 digits).
    const P1: f64 = 1.5707963267341256;
    const P2: f64 = 6.077100506303966e-11;
    const P3: f64 = 2.0222662487959506e-21;
    // k = x / (pi/2) rounded: the shifted sum's low bits (its mantissa is 2^51 + k).
    const SHIFT: f64 = 6755399441055744.0;
    if x.is_nan() || x.abs() > 1e5 {
        return x.sin_cos();
    }
    let shifted = x * FRAC_2_PI + SHIFT;
    let k = shifted - SHIFT;
    let r = ((x - k * P1) - k * P2) - k * P3;
    let (s, c) = half_angle_series(r);
    match shifted.to_bits() & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_turns_sine_and_cosine_agree_with_the_libm_crates() {
        let mut worst = 0.0f64;
        for i in -400_000..=400_000 {
            let phi = i as f64 * 5e-6 + 1e-9 * (i % 7) as f64;
            let (s, c) = sin_cos_of_turn(phi);
            worst = worst
                .max((s - libm::sin(phi)).abs())
                .max((c - libm::cos(phi)).abs());
        }
        assert!(worst <= 6e-16, "{worst:e}");
        // A short step's turn (the short series): the sine to a couple of ulps, relatively.
        let mut worst = 0.0f64;
        for i in 1..=100_000 {
            let phi = i as f64 * 1.25e-6 * (1.0 + 1e-7 * (i % 11) as f64);
            let want = libm::sin(phi);
            worst = worst.max(((sin_cos_of_turn(phi).0 - want) / want).abs());
        }
        assert!(worst <= 4.5e-16, "{worst:e}");
        assert_eq!(sin_cos_of_turn(0.0), (0.0, 1.0));
        assert_eq!(sin_cos_of_turn(-0.0).0.to_bits(), (-0.0f64).to_bits());
        // Beyond 2 rad the library's, bit for bit.
        for phi in [2.0 + 1e-15, -7.5, 1e6, f64::NAN] {
            let (s, c) = sin_cos_of_turn(phi);
            assert_eq!((s.to_bits(), c.to_bits()), {
                let (s, c) = phi.sin_cos();
                (s.to_bits(), c.to_bits())
            });
        }
    }

    #[test]
    fn the_headings_sine_and_cosine_agree_with_the_libm_crates() {
        // Spread over +-1e5, beside multiples of pi/2 (the quadrants' edges, where the
        // reduction cancels most) and at the bound.
        let mut xs: Vec<f64> = (-200_000..=200_000)
            .map(|i| i as f64 * 0.499_999_7 + 1e-7 * (i % 11) as f64)
            .collect();
        for k in -63_000i32..=63_000 {
            let x = k as f64 * std::f64::consts::FRAC_PI_2;
            xs.extend([x, x.next_up(), x.next_down(), x + 1e-9]);
        }
        xs.extend([1e5, -1e5, 5e-324, -5e-324, 1e-300]);
        let mut worst = 0.0f64;
        for &x in &xs {
            let (s, c) = sin_cos(x);
            worst = worst
                .max((s - libm::sin(x)).abs())
                .max((c - libm::cos(x)).abs());
        }
        assert!(worst <= 5e-16, "{worst:e}");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
        // Beyond 1e5 the library's, bit for bit.
        for x in [1e5 + 0.02, -3e7, 1e300, f64::INFINITY, f64::NAN] {
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (ls.to_bits(), lc.to_bits()),
                "{x}"
            );
        }
    }
}

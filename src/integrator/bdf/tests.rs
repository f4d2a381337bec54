//! The BDF's formulas: the NDF's equation, the rescaled history, the interpolating polynomial.
use super::*;
use nalgebra::Vector1;

/// The backward differences at spacing `h` (to `order`) of `p` at `t`.
fn differences(p: impl Fn(f64) -> f64, t: f64, h: f64, order: usize) -> History<1> {
    let mut d = [Vector1::zeros(); ROWS];
    let mut column: Vec<f64> = (0..=order).map(|j| p(t - j as f64 * h)).collect();
    for dj in d.iter_mut().take(order + 1) {
        dj[0] = column[0];
        column = column.windows(2).map(|w| w[0] - w[1]).collect();
    }
    d
}

/// A step of order `k` is exact for a polynomial of degree `k`: with the history of `p`, the
/// NDF's equation `c p'(t + h) - psi - (p(t + h) - y_pred) = 0` holds (its `kappa` term
/// vanishes there); and at order 5, where `kappa` is 0, the error constant is the BDF's 1/6.
#[test]
fn a_step_is_exact_for_polynomials_of_its_order() {
    for (order, alpha) in ALPHA.iter().enumerate().skip(1) {
        let p = |t: f64| {
            (0..=order)
                .map(|i| (1.5 - i as f64) * t.powi(i as i32))
                .sum()
        };
        let dp = |t: f64| -> f64 {
            (1..=order)
                .map(|i| (1.5 - i as f64) * i as f64 * t.powi(i as i32 - 1))
                .sum()
        };
        let (t, h) = (0.7, 0.1);
        let d = differences(p, t, h, order);
        let y_pred: f64 = (0..=order).map(|j| d[j][0]).sum();
        let psi: f64 = (1..=order).map(|j| GAMMA[j] * d[j][0]).sum::<f64>() / alpha;
        let c = h / alpha;
        let residual = c * dp(t + h) - psi - (p(t + h) - y_pred);
        assert!(residual.abs() < 1e-12, "order {order}: {residual:e}");
    }
    assert_eq!(ERROR_CONST[MAX_ORDER], 1.0 / 6.0);
}

/// Rescaling the differences of a polynomial of degree `order` from spacing `h` to `f h`
/// gives its differences at `f h` (to rounding), for shrinking and growing factors.
#[test]
fn rescaled_differences_are_those_of_the_same_polynomial() {
    for order in 1..=MAX_ORDER {
        let p = |t: f64| {
            (0..=order)
                .map(|i| (i as f64 + 1.0) * t.powi(i as i32))
                .sum()
        };
        for factor in [0.2, 0.5, 1.7, 10.0] {
            let mut d = differences(p, 1.3, 0.1, order);
            rescale(&mut d, order, factor);
            let want = differences(p, 1.3, 0.1 * factor, order);
            // Against the differences' scale: the largest factors cancel digits.
            let scale = want.iter().map(|w| w[0].abs()).fold(1.0, f64::max);
            for j in 0..=order {
                let err = (d[j][0] - want[j][0]).abs() / scale;
                assert!(err < 1e-9, "order {order} factor {factor} d{j}: {err:e}");
            }
        }
    }
}

/// The interpolating polynomial and its slope reproduce a polynomial of the step's order
/// between the history's points, and its end exactly.
#[test]
fn the_interpolant_reproduces_a_polynomial_of_its_order() {
    for order in 1..=MAX_ORDER {
        let p = |t: f64| {
            (0..=order)
                .map(|i| (0.5 - i as f64) * t.powi(i as i32))
                .sum()
        };
        let dp = |t: f64| {
            (1..=order)
                .map(|i| (0.5 - i as f64) * i as f64 * t.powi(i as i32 - 1))
                .sum::<f64>()
        };
        let (t, h) = (2.0, 0.25);
        let taken = Taken {
            d: differences(p, t, h, order),
            t,
            h,
            order,
            order_next: order,
            h_next: h,
            n_equal: 0,
            piece: h,
        };
        for s in [t - h, t - 0.6 * h, t - 0.1 * h, t] {
            let (y, slope) = interpolate(&taken, s);
            assert!((y[0] - p(s)).abs() < 1e-11, "order {order} y({s})");
            assert!((slope[0] - dp(s)).abs() < 1e-9, "order {order} y'({s})");
        }
        assert_eq!(interpolate(&taken, t).0[0], taken.d[0][0]);
    }
}

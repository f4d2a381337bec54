//! The explicit inverse of a small dense matrix (fixed `N`, on the stack), by Gauss-Jordan
//! elimination with partial pivoting: the iteration matrix's factorisation (counted as an LU,
//! as CVODE counts its own).
//!
//! Why not nalgebra's `LU`: it needs `Const<N>: DimMin<Const<N>>`, a bound that would leak into
//! every generic user of `Solver<N>`. Why the inverse: each step does 4 solves with one
//! factorisation, and for the small N here a mat-vec (independent, vectorised multiply-adds) is
//! several times faster than two triangular solves (a chain of dependent ones); the matrix
//! `I/(h gamma) - J` is well conditioned where it matters (`1/(h gamma)` shifts J's spectrum).
use nalgebra::{SMatrix, SVector};

/// The inverse of a matrix, by Gauss-Jordan elimination with partial pivoting.
#[derive(Clone, Debug)]
pub struct Lu<const N: usize> {
    inv: SMatrix<f64, N, N>,
}

impl<const N: usize> Lu<N> {
    /// Inverts `a`; `None` if it is singular (a zero pivot) or not finite.
    pub fn new(m: SMatrix<f64, N, N>) -> Option<Self> {
        // [A | I] by rows, reduced to [I | A^-1]. Whole-row updates (fixed length N) rather
        // than triangular ones: they vectorise, and a row whose multiplier is 0 (a vehicle's
        // pose columns: most rows at the first pivots) is skipped.
        let mut a = [[0.0; N]; N];
        let mut b = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                a[i][j] = m[(i, j)];
            }
            b[i][i] = 1.0;
        }
        for k in 0..N {
            let mut piv = k;
            let mut best = a[k][k].abs();
            for (i, row) in a.iter().enumerate().skip(k + 1) {
                let v = row[k].abs();
                if v > best {
                    best = v;
                    piv = i;
                }
            }
            if !(best > 0.0 && best.is_finite()) {
                return None;
            }
            a.swap(k, piv);
            b.swap(k, piv);
            let inv = 1.0 / a[k][k];
            let (ak, bk) = (a[k].map(|x| x * inv), b[k].map(|x| x * inv));
            (a[k], b[k]) = (ak, bk);
            for i in 0..N {
                let l = a[i][k];
                if i == k || l == 0.0 {
                    continue;
                }
                for j in 0..N {
                    a[i][j] -= l * ak[j];
                    b[i][j] -= l * bk[j];
                }
            }
        }
        let finite = b.iter().flatten().all(|v| v.is_finite());
        finite.then(|| Lu {
            inv: SMatrix::from_fn(|i, j| b[i][j]),
        })
    }

    /// Overwrites `b` with `A^-1 b`.
    #[inline]
    pub fn solve_mut(&self, b: &mut SVector<f64, N>) {
        *b = self.inv * *b;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A x = b for matrices that need row swaps, have a vehicle-like zero pattern, or are far
    /// from symmetric; singular and non-finite ones are refused.
    #[test]
    fn inverts_what_is_regular_and_refuses_the_rest() {
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for case in 0..200 {
            let mut a = SMatrix::<f64, 6, 6>::from_fn(|_, _| rnd());
            if case % 3 == 0 {
                // The pose columns of I/(h gamma) - J: X and Y only on the diagonal.
                for j in 0..2 {
                    for i in 0..6 {
                        a[(i, j)] = if i == j { 50.0 } else { 0.0 };
                    }
                }
            }
            if case % 3 == 1 {
                a[(0, 0)] = 0.0; // the first pivot must come from another row
            }
            let lu = Lu::new(a).expect("regular");
            let x = SVector::<f64, 6>::from_fn(|_, _| rnd());
            let mut b = a * x;
            lu.solve_mut(&mut b);
            let err = (b - x).amax();
            assert!(
                err < 1e-9 * a.norm() * lu.inv.norm(),
                "case {case}: error {err:e}"
            );
        }
        let mut singular = SMatrix::<f64, 3, 3>::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.0, 0.0, 0.0);
        assert!(Lu::new(singular).is_none());
        singular[(2, 2)] = f64::NAN;
        assert!(Lu::new(singular).is_none());
        // A pivot whose reciprocal overflows.
        assert!(Lu::new(SMatrix::<f64, 2, 2>::new(1e-310, 0.0, 0.0, 1.0)).is_none());
        assert!(Lu::new(SMatrix::<f64, 2, 2>::new(1e-300, 0.0, 0.0, 1.0)).is_some());
    }
}

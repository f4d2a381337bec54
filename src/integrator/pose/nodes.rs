//! The Gauss-Legendre nodes on `[-1, 1]` the pose's quadrature interpolates at (8, 4 and 2),
//! with their Lagrange bases and weights, computed at compile time.

pub(super) const M: usize = 8;

/// Gauss-Legendre nodes on [-1, 1].
#[allow(clippy::excessive_precision)]
pub(super) const NODES: [f64; M] = [
    -0.960_289_856_497_536_3,
    -0.796_666_477_413_626_7,
    -0.525_532_409_916_329,
    -0.183_434_642_495_649_8,
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];

/// `LAGRANGE[j][k]`: coefficient of `s^j` in the Lagrange polynomial of node `k`, i.e. the
/// inverse of the Vandermonde matrix `V[k][j] = s_k^j` (Gauss-Jordan at compile time).
pub(super) const LAGRANGE: [[f64; M]; M] = vandermonde_inverse(&NODES);

/// The 4 Gauss-Legendre nodes of a short arc (`few_nodes_suffice`) and their Lagrange basis.
#[allow(clippy::excessive_precision)]
pub(super) const NODES4: [f64; 4] = [
    -0.861_136_311_594_052_6,
    -0.339_981_043_584_856_3,
    0.339_981_043_584_856_3,
    0.861_136_311_594_052_6,
];
pub(super) const LAGRANGE4: [[f64; 4]; 4] = vandermonde_inverse(&NODES4);

/// The 2 Gauss-Legendre nodes (`-+1/sqrt 3`) of a step's end on a very short arc
/// (`two_nodes_suffice`).
#[allow(clippy::excessive_precision)]
pub(super) const NODES2: [f64; 2] = [-0.577_350_269_189_625_8, 0.577_350_269_189_625_8];
pub(super) const WEIGHTS2: [f64; 2] = [1.0, 1.0];

const fn vandermonde_inverse<const M: usize>(s: &[f64; M]) -> [[f64; M]; M] {
    let mut a = [[0.0; M]; M];
    let mut inv = [[0.0; M]; M];
    let mut k = 0;
    while k < M {
        let mut p = 1.0;
        let mut j = 0;
        while j < M {
            a[k][j] = p;
            p *= s[k];
            j += 1;
        }
        inv[k][k] = 1.0;
        k += 1;
    }
    // inv = V^-1 by Gauss-Jordan with partial pivoting on V.
    let mut c = 0;
    while c < M {
        let mut piv = c;
        let mut i = c + 1;
        while i < M {
            if a[i][c].abs() > a[piv][c].abs() {
                piv = i;
            }
            i += 1;
        }
        let (ra, ri) = (a[c], inv[c]);
        a[c] = a[piv];
        inv[c] = inv[piv];
        a[piv] = ra;
        inv[piv] = ri;
        let d = a[c][c];
        let mut j = 0;
        while j < M {
            a[c][j] /= d;
            inv[c][j] /= d;
            j += 1;
        }
        let mut i = 0;
        while i < M {
            if i != c {
                let f = a[i][c];
                let mut j = 0;
                while j < M {
                    a[i][j] -= f * a[c][j];
                    inv[i][j] -= f * inv[c][j];
                    j += 1;
                }
            }
            i += 1;
        }
        c += 1;
    }
    // V x = e gives x = V^-1 e: row j of V^-1 holds the s^j coefficients of every l_k.
    inv
}

/// The Gauss-Legendre weights of the nodes whose Lagrange basis is `lagrange`: each basis
/// polynomial's integral over `[-1, 1]` (at compile time).
const fn weights<const K: usize>(lagrange: &[[f64; K]; K]) -> [f64; K] {
    let mut w = [0.0; K];
    let mut k = 0;
    while k < K {
        let mut j = 0;
        while j < K {
            w[k] += 2.0 * lagrange[j][k] / (j + 1) as f64;
            j += 2;
        }
        k += 1;
    }
    w
}
pub(super) const WEIGHTS: [f64; M] = weights(&LAGRANGE);
pub(super) const WEIGHTS4: [f64; 4] = weights(&LAGRANGE4);

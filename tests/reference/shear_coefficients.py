"""Prints the shear-displacement coefficients of the reference's graded continuous limit
(python/tvfmu/reference_options.py, 24-point Gauss-Legendre) for src/physics/shear.rs's test:
``(u_s, v, r, Rs omega, x_p, [x, y, m])`` per unit of mu Fz, L = 1.31 m, eps = 1e-3 m/s,
K = 0.025 m. Run: ``python tests/reference/shear_coefficients.py``."""
import numpy as np

from tvfmu import reference as R, reference_options as O


def coefficients(us, v, r, belt, x_p, K=0.025):
    p = R.Params(trackModel=1, shearModulus=K)
    omega = belt / p.sprocketRadius
    x, w = O.nodes(p, x_p, us, v, r, omega)
    s = v + x * r
    f = w * O.shear_factor(p, x, us, v, r, omega) / np.sqrt(us * us + s * s
                                                            + p.slipRegularization**2)
    return tuple(float(-q.sum()) for q in (f * us, f * s, f * s * x))


CASES = [(0.05, 0.1, 0.4, 3.0), (-0.3, 0.02, -0.9, -2.0), (0.2, 0.5, 1e-9, 1.0),
         (0.01, -0.2, 0.8, 0.0), (0.0, 0.0, 1.2, -0.5), (0.4, 0.0, 0.0, 0.4),
         (1e-4, 0.3, -2.0, 0.05), (0.5, -0.01, 0.02, -4.0)]

if __name__ == "__main__":
    for c in CASES:
        for x_p in [0.0, 0.3, -1.31 / 3, 0.8, -1.1]:
            q = coefficients(*c, x_p)
            print(f"({c[0]!r}, {c[1]!r}, {c[2]!r}, {c[3]!r}, {x_p!r}, [{q[0]!r}, {q[1]!r}, {q[2]!r}]),"
                  )

"""Reference values of the continuous-limit track-force coefficients (src/physics/track.rs).

For each (u_s, v, r) below, at L = 1.31 m and eps = 1e-3 m/s (the f64 values, exactly), the
coefficients per unit of mu Fz

    x = -1/(2L) integral_{-L}^{L} u_s / S dx,   y = -1/(2L) integral s / S dx,
    m = -1/(2L) integral x s / S dx,            s = v + x r,  S = sqrt(u_s^2 + eps^2 + s^2),

two ways: the paper's closed form (which cancels badly as r -> 0) at 2000 significant digits,
and tanh-sinh quadrature split at the sliding reversal and at every decade of distance from it, at 60 digits plus the digits needed to
resolve the reversal's neighbourhood. Both must agree to 40 digits; the closed form is printed
as the nearest f64, in the Rust table's order. Run: python3 tests/reference/continuous_limit.py
(needs mpmath).
"""
from mpmath import mp, mpf, asinh, sqrt, quad, log10, fabs

L = mpf(1.31)
EPS = mpf(1e-3)

CASES = [
    # Where the paper's closed form cancels: r -> 0, u_s = 0, v >> r L.
    (0.0, 0.0, 1e-6), (0.0, 0.0, -2.8), (0.01, 0.0, 1e-9), (-0.2, 0.4, 0.3),
    (0.0, -7.4, 2.37), (0.5, 1e-7, -1e-3), (1e-4, -0.003, 0.02), (2.0, 3.0, -0.5),
    (0.0, 0.4, 0.3), (-1e-3, 0.0057, 0.0012),
    # Subnormal and signed-zero kinematics (a long straight drive decays r into subnormals).
    (0.0, 0.0, 1e-318), (1e-4, 3e-320, -4e-319), (-0.0, -0.0, -0.0), (0.0, -0.0, 5e-324),
    (5e-324, 0.0, 0.0), (-3e-310, 0.0, 1e-3), (2.0, 1e-310, 1e-309),
    # Squares that underflow or overflow, and r L beyond the largest f64.
    (1e-200, -1e-170, 1e-160), (0.0, 1e-300, -1e-300), (1e200, -3e199, 2e199),
    (-3e170, 1e175, -2e175), (1e140, -1e300, 1e300), (0.0, -1e300, -1.5e308),
    (1.7e308, -1.7e308, 1.7e308),
    # The sliding reverses near a track end; r L / sqrt(A^2 + v^2) near the quadrature limit.
    (0.0, -7.72380115657886, 5.90257690964828), (0.0, 0.051372353985189516, 0.009700870412697715),
]


def closed(us, v, r):
    us, v, r = mpf(us), mpf(v), mpf(r)
    a2 = us**2 + EPS**2
    a = sqrt(a2)
    if r == 0:
        big_v = sqrt(a2 + v**2)
        return [-us / big_v, -v / big_v, mpf(0)]
    s1, s0 = v + r * L, v - r * L
    big_s = lambda s: sqrt(a2 + s**2)
    w = 1 / (2 * L)
    x = -w * us / r * (asinh(s1 / a) - asinh(s0 / a))
    y = -w / r * (big_s(s1) - big_s(s0))
    f = lambda s: (s * big_s(s) - a2 * asinh(s / a)) / 2 - v * big_s(s)
    m = -w / r**2 * (f(s1) - f(s0))
    return [x, y, m]


def quadrature(us, v, r, scale):
    """Each integrand divided by the magnitude `scale` so that the tolerance is relative."""
    us, v, r = mpf(us), mpf(v), mpf(r)
    a2 = us**2 + EPS**2
    big_s = lambda x: sqrt(a2 + (v + x * r) ** 2)
    pts = [-L, L]
    if r != 0:
        # The reversal x0 and, either side, every decade from its width A / |r| out to 2L.
        x0, width = -v / r, sqrt(a2) / abs(r)
        decades = [width * mpf(10) ** j for j in range(int(log10(2 * L / width)) + 2)] if width < 2 * L else []
        pts += [p for d in [0] + decades for p in (x0 - d, x0 + d) if -L < p < L]
    pts = sorted(set(pts))
    k = [1 / t if t != 0 else 1 for t in scale]
    w = 1 / (2 * L)
    x = -w * quad(lambda x: k[0] * us / big_s(x), pts) / k[0]
    y = -w * quad(lambda x: k[1] * (v + x * r) / big_s(x), pts) / k[1]
    m = -w * quad(lambda x: k[2] * x * (v + x * r) / big_s(x), pts) / k[2]
    return [x, y, m]


def agreement_digits(a, b):
    return 99 if a == b else -log10(fabs(a - b) / max(fabs(a), fabs(b)))


if __name__ == "__main__":
    for us, v, r in CASES:
        mp.dps = 2000
        c = closed(us, v, r)
        a = sqrt(mpf(us) ** 2 + EPS**2)
        mp.dps = 60 + (0 if r == 0 else max(0, int(log10(abs(mpf(r)) * L / a))))
        q = quadrature(us, v, r, [abs(t) for t in c])
        digits = min(agreement_digits(a, b) for a, b in zip(c, q))
        assert digits > 40, (us, v, r, digits)
        print("(%r, %r, %r, [%s])," % (us, v, r, ", ".join(repr(float(t)) for t in c)))

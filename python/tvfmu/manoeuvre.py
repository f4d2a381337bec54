"""Fixed-steer-ratio manoeuvres run to steady state, and how steady state is measured.

A run starts from straight running at the nominal speed (u = Vn, v = r = 0, at X = Y = psi = 0,
set through the FMU's state start values) and applies the sprocket speeds of eqs. 17-20 at t = 0.
It stops when the motion has settled -- the yaw rate and the speed each change by less than
``tol`` (relative) over the last ``window`` seconds -- or at ``t_max``.

The steady radius is speed / r at the end (the radius of curvature of the path of the centre of
mass); the least-squares circle through the X-Y path over the last window is reported beside it
as a check.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from .kinematics import sprocket_speeds
from .slave import DEFAULT_CHANNELS as CHANNELS  # X, Y first (the circle fit)
from .units import PAPER_GRAVITY


@dataclass
class SteadyResult:
    n: float
    Vn: float
    radius: float  # speed / r at the end [m]
    radius_fit: float  # circle fitted to the X-Y path over the last window [m]
    latac: float  # [m/s2]
    speed: float
    u: float
    v: float
    r: float
    t_end: float  # time at which steady state was detected (or t_max)
    steady: bool
    t_run: float = 0.0  # length of the run (>= t_end when t_min asked for more)
    params: dict = field(default_factory=dict)
    history: dict | None = field(default=None, repr=False)

    @property
    def latac_g(self):
        return self.latac / PAPER_GRAVITY  # the paper's g: see tvfmu.units

    def row(self):
        d = asdict(self)
        d.pop("history")
        d.pop("params")
        d["latac_g"] = self.latac_g
        return d


def fit_circle(x, y):
    """Least-squares (Kasa) circle through points; returns (xc, yc, radius)."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    mx, my = x.mean(), y.mean()
    xs, ys = x - mx, y - my
    A = np.column_stack([xs, ys, np.ones_like(xs)])
    b = xs * xs + ys * ys
    (a1, a2, a3), *_ = np.linalg.lstsq(A, b, rcond=None)
    xc, yc = a1 / 2, a2 / 2
    return xc + mx, yc + my, float(np.sqrt(a3 + xc * xc + yc * yc))


def is_steady(r, speed, tol):
    """r and speed arrays over the window: relative spread below tol."""
    return (np.ptp(r) <= tol * abs(r[-1]) + 1e-12) and (np.ptp(speed) <= tol * abs(speed[-1]) + 1e-12)


def run_fixed_steer(slave, n, Vn, params=None, dt=0.01, t_max=300.0, window=2.0, tol=1e-5,
                    record=False, start=None, check_every=0.5, t_min=0.0):
    """Run at steer ratio n from straight running at Vn until steady (see module doc).

    ``t_min``: go on running (and recording) at least this long, e.g. for a plot; the steady
    values are still those at the time steady state was first detected (``t_end``).
    """
    params = dict(params or {})
    Rs = slave.start_value("sprocketRadius", params)
    wl, wr = sprocket_speeds(n, Vn, Rs)
    slave.set_channels(CHANNELS)
    st = {"X": 0.0, "Y": 0.0, "psi": 0.0, "u": Vn, "v": 0.0, "r": 0.0}
    st.update(start or {})
    slave.reset(params=params, start=st, inputs=(wl, wr))
    nmax = int(round(t_max / dt))
    nw = max(2, int(round(window / dt)))
    nck = max(1, int(round(check_every / dt)))
    buf = np.empty((nmax + 1, len(CHANNELS)))
    buf[0] = slave.read()
    iR, iV = CHANNELS.index("r"), CHANNELS.index("speed")
    steady = False
    k = ks = 0
    kmin = int(round(t_min / dt))
    for k in range(1, nmax + 1):
        slave.do_step(dt)
        buf[k] = slave.read()
        if not steady and k >= nw and k % nck == 0:
            w = buf[k - nw:k + 1]
            if is_steady(w[:, iR], w[:, iV], tol):
                steady = True
                ks = k
        if steady and k >= kmin:
            break
    ks = ks if steady else k
    buf = buf[:k + 1]
    last = dict(zip(CHANNELS, buf[ks]))
    w = buf[ks - nw:ks + 1]
    _, _, rfit = fit_circle(w[:, 0], w[:, 1])
    radius = last["speed"] / last["r"] if last["r"] != 0 else np.inf
    hist = None
    if record:
        hist = {c: buf[:, i].copy() for i, c in enumerate(CHANNELS)}
        hist["t"] = dt * np.arange(len(buf))
    return SteadyResult(n=n, Vn=Vn, radius=float(radius), radius_fit=rfit,
                        latac=float(last["latac"]), speed=float(last["speed"]),
                        u=float(last["u"]), v=float(last["v"]), r=float(last["r"]),
                        t_end=ks * dt, steady=steady, t_run=k * dt, params=params, history=hist)

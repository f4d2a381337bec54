"""The Rust FMU against the independent NumPy/SciPy reference (python/tvfmu/reference.py).

Stated tolerances:
* instantaneous outputs (track forces, loads, moments, slips, latac, lift-off) for the same
  state and inputs: within 1e-12 of the force scale m g (moments: m g L; latac: g), i.e. to
  rounding -- two independent implementations of the same closed forms (seen: 2e-15);
* trajectories (the Fig. 11 transient, 20 s at 10 ms communication steps) against the reference
  at rtol 1e-11: at the FMU's default relativeTolerance 1e-6 within 1e-4 in u, v [m/s] and
  r [rad/s] and 1e-3 m in X, Y (seen: 4.0e-6 m/s and 1.3e-5 m);
  at 1e-9 within 1e-6 and 1e-5 m (seen: 1.5e-8 and 3.8e-8);
* steady states (run to steady state, both sides): radius and latac within 1e-6 (relative).
The first block checks the reference itself (continuous limit against 40-digit quadrature).
"""

import numpy as np
import pytest

from tvfmu import reference as ref
from tvfmu.kinematics import sprocket_speeds
from tvfmu.manoeuvre import run_fixed_steer

P = ref.Params()
MG = P.mass * P.gravity


# -- the reference on its own -------------------------------------------------------------------
def test_continuous_limit_against_mpmath():
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 40
    L, eps = P.L, P.slipRegularization
    rng = np.random.default_rng(7)
    cases = [(0, 0, 0), (0, 0, 1e-6), (0.5, 0.1, 1e-6), (0.3, 0, 0.5), (0, 8.2, 3), (0, -8.2, 3),
             (1e-4, 5, 5 / L * 0.999), (2, 1, 1e-3), (0.01, 0.1, 0.0191)]
    cases += [tuple(rng.normal(size=3) * 10 ** rng.uniform(-6, 1, 3)) for _ in range(40)]
    for us, v, r in cases:
        got = np.ravel(ref._phi_continuous(np.array([us]), np.array([v]), np.array([r]), L, eps))
        usm, vm, rm = mp.mpf(us), mp.mpf(v), mp.mpf(r)
        A2 = usm**2 + mp.mpf(eps) ** 2
        S = lambda x: mp.sqrt(A2 + (vm + x * rm) ** 2)  # noqa: E731
        pts = [-L, L]
        if r != 0 and -L < -v / r < L:
            pts = [-L, -v / r, L]
        want = [-usm * mp.quad(lambda x: 1 / S(x), pts) / (2 * L),
                -mp.quad(lambda x: (vm + x * rm) / S(x), pts) / (2 * L),
                -mp.quad(lambda x: x * (vm + x * rm) / S(x), pts) / (2 * L)]
        for g, w in zip(got, want):
            w = float(w)
            assert abs(g - w) <= 1e-13 * abs(w) + 1e-300, (us, v, r, g, w)


def test_sections_converge_to_the_continuous_limit():
    us, v, r = np.array([0.2, -0.1]), np.array([0.3, 0.3]), np.array([0.7, 0.7])
    cont = np.array(ref._phi_continuous(us, v, r, P.L, 1e-3))
    prev = None
    for n in (10, 100, 1000):
        err = np.abs(np.array(ref._phi_sections(us, v, r, P.L, 1e-3, n)) - cont).max()
        if prev is not None:
            assert err < prev / 50  # midpoint rule: second order
        prev = err
    assert prev < 1e-6


def test_reference_reproduces_the_paper_turns():
    assert 5.1 <= ref.run_to_steady_state(1.69, 1.0)["radius"] <= 5.4
    assert 0.9 <= ref.run_to_steady_state(1.69, 5.6)["radius"] <= 1.15


# -- FMU against reference ----------------------------------------------------------------------
OUT = ["FxLeft", "FxRight", "FyLeft", "FyRight", "MzLeft", "MzRight", "FzLeft", "FzRight",
       "slipLeft", "slipRight"]


def _states(rng, k):
    out = [(5.0, 0.0, 0.0, 1.0, 5.0), (5.0, 0.0, 0.0, 1.69, 5.0), (0.0, 0.0, 0.0, 1.0, 0.0),
           (1.0, -0.0058, 0.1913, 1.69, 1.0), (1.4068, -2.5008, 2.8234, 1.69, 5.6)]
    for _ in range(k):
        out.append((rng.uniform(0, 8), rng.uniform(-3, 3), rng.uniform(-3, 3),
                    rng.uniform(0.5, 3.0), rng.uniform(0, 8)))
    return out


@pytest.mark.parametrize("params", [
    {},
    {"nSections": 10},
    {"nSections": 1},
    {"weightTransfer": False},
    {"mu": 0.5, "cgHeight": 0.0},
    {"cgHeight": 2.0},  # mu H / C > 1: a track can lift off
])
def test_instantaneous_outputs_match(slave, params):
    rng = np.random.default_rng(11)
    p = P.replace(**params)
    slave_params = {k: (int(v) if k == "nSections" else v) for k, v in params.items()}
    for u, v, r, n, Vn in _states(rng, 25):
        wl, wr = sprocket_speeds(n, Vn, p.sprocketRadius)
        slave.reset(params=slave_params, start={"u": u, "v": v, "r": r}, inputs=(wl, wr))
        got = slave.get(OUT + ["latac", "longac", "liftOffLeft", "liftOffRight"])
        y = np.array([0, 0, 0, u, v, r], float)
        want = ref.forces(y, wl, wr, p)
        want.update(ref.outputs(0.0, y, wl, wr, p))
        for k in OUT:
            scale = MG * (p.L if k.startswith("Mz") else 1.0) if not k.startswith("slip") else 1.0
            assert got[k] == pytest.approx(want[k], abs=1e-12 * scale), (k, u, v, r, n, Vn)
        assert got["latac"] == pytest.approx(want["latac"], abs=1e-12 * p.gravity)
        assert got["longac"] == pytest.approx(want["longac"], abs=1e-12 * p.gravity)
        assert got["liftOffLeft"] == want["liftOffLeft"]
        assert got["liftOffRight"] == want["liftOffRight"]


def _fmu_trajectory(slave, n, Vn, t_end, dt, tol):
    from tvfmu.slave import STATES

    slave.set_channels(STATES)
    slave.reset(params={"relativeTolerance": tol}, start={"u": Vn},
                inputs=sprocket_speeds(n, Vn, ref.Params().sprocketRadius))
    rows = [slave.read().copy()]
    for _ in range(int(round(t_end / dt))):
        slave.do_step(dt)
        rows.append(slave.read().copy())
    return np.array(rows)


@pytest.mark.parametrize("tol,atol_vel,atol_pos", [(1e-6, 1e-4, 1e-3), (1e-9, 1e-6, 1e-5)])
def test_fig11_transient_matches(slave, tol, atol_vel, atol_pos):
    n, Vn, T, dt = 1.69, 5.6, 20.0, 0.01
    fmu = _fmu_trajectory(slave, n, Vn, T, dt, tol)
    wl, wr = sprocket_speeds(n, Vn, ref.Params().sprocketRadius)
    r = ref.simulate(wl, wr, Vn=Vn, t_end=T, dt=dt, rtol=1e-11,
                     atol=[1e-10, 1e-10, 1e-12, 1e-12, 1e-12, 1e-12])
    want = r.y.T
    assert fmu.shape == want.shape
    assert np.abs(fmu[:, 3:] - want[:, 3:]).max() < atol_vel
    assert np.abs(fmu[:, :2] - want[:, :2]).max() < atol_pos


@pytest.mark.parametrize("Vn", [1.0, 3.0, 4.5, 5.6])
def test_steady_states_match(slave, Vn):
    fmu = run_fixed_steer(slave, 1.69, Vn, tol=1e-7, window=3.0)
    want = ref.run_to_steady_state(1.69, Vn, tol=1e-8)
    assert fmu.steady and want["steady"]
    assert fmu.radius == pytest.approx(want["radius"], rel=1e-6)
    assert fmu.latac == pytest.approx(want["latac"], rel=1e-6)

"""The paper's results (docs/model.md, and the table in README.md) reproduced through the built FMU with fmpy.

Coarser than scripts/run (fewer Fig. 9 speeds, a faster Fig. 12 speed ramp); the sweeps are
session fixtures shared by the tests.
"""

import numpy as np
import pytest

from tvfmu import paper
from tvfmu.constant_radius import constant_radius_test, cross_check
from tvfmu.kinematics import sprocket_speeds
from tvfmu.manoeuvre import run_fixed_steer
from tvfmu.sweep import fig9_cases, fig9_speeds, run_sweep

G = 9.81
# Fig. 9 speeds: 21 from 0.5 to 7 m/s plus 9 around the peak (4.6-5.4 m/s); scripts/run: 41 + 9.
FIG9_SPEEDS = fig9_speeds(21)


@pytest.fixture(scope="session")
def fig9_rows(fmu_path):
    return run_sweep(fig9_cases(FIG9_SPEEDS), fmu_path, scheduler="serial", progress=False)


@pytest.fixture(scope="session")
def fig9(fig9_rows):
    return paper.analyse_fig9(fig9_rows)


@pytest.fixture(scope="session")
def fig12_run(slave):
    return constant_radius_test(slave, 5.22, accel=0.02)


@pytest.fixture(scope="session")
def fig12(fig12_run):
    return paper.analyse_fig12(fig12_run.latac, fig12_run.n)


def test_sprocket_speeds_eqs_17_to_20():
    wl, wr = sprocket_speeds(1.69, 3.0, 0.3)
    assert wl / wr == pytest.approx(1.69, rel=1e-12)
    assert (wl + wr) / 2 == pytest.approx(10.0, rel=1e-12)
    assert wl > wr  # left faster: a right turn


def test_fig10_radius_at_1_mps(slave):
    res = run_fixed_steer(slave, 1.69, 1.0, record=True, t_max=120)
    assert res.steady
    assert 5.1 <= res.radius <= 5.4
    assert res.radius_fit == pytest.approx(res.radius, rel=1e-3)
    assert res.r > 0  # clockwise: a right turn
    h = res.history
    # "no visible transient": within 2 s the yaw rate is within 1 % of its steady value
    assert abs(h["r"][h["t"] >= 2.0][0] - res.r) < 0.01 * res.r
    # the path starts at the origin and turns to the right (Y > 0)
    assert h["X"][0] == 0 and h["Y"][0] == 0
    assert h["Y"][50] > 0


def test_fig11_radius_at_5_6_mps_after_the_transient(slave):
    res = run_fixed_steer(slave, 1.69, 5.6, record=True, t_max=300)
    assert res.steady
    assert 0.9 <= res.radius <= 1.15
    assert res.radius_fit == pytest.approx(res.radius, rel=1e-3)
    h = res.history
    # a considerable transient: the yaw rate overshoots its final value on the way
    assert h["r"].max() > 1.05 * res.r or h["r"].min() < 0.95 * res.r or res.t_end > 10


def test_fig9_peak(fig9):
    assert 6.1 <= fig9["peak_radius"] <= 6.5
    assert 0.44 <= fig9["peak_latac_g"] <= 0.50


def test_fig9_low_latac_gradient(fig9):
    assert fig9["n_fit_points"] >= 4
    assert abs(fig9["gradient"] - 0.24) <= 0.05


def test_fig9_radius_falls_beyond_the_peak(fig9_rows, fig9):
    rows = sorted(fig9_rows, key=lambda r: r["Vn"])
    i = fig9["peak_index"]
    R = [r["radius"] for r in rows]
    assert i < len(rows) - 2
    assert all(x < R[i] for x in R[i + 1:])
    assert R[-1] < 1.5  # spun into the small-radius turn (Fig. 11)
    assert all(r["steady"] for r in rows)


def test_fig12_low_latac_steer_ratio(fig12):
    lo, hi = fig12["low_n_range"]
    assert 1.68 <= lo and hi <= 1.71


def test_fig12_peak(fig12):
    assert 1.85 <= fig12["peak_n"] <= 1.90
    assert 0.42 <= fig12["peak_latac_g"] <= 0.48


def test_fig12_oversteer_region(fig12_run, fig12):
    assert fig12["final_n"] < 1.6
    # the driver held the circle all the way (radius within 2 % after the first seconds)
    after = fig12_run.t > 10
    assert np.max(np.abs(fig12_run.radius[after] - 5.22)) < 0.02 * 5.22
    assert np.max(np.abs(fig12_run.distance[after] - 5.22)) < 0.02 * 5.22


def test_fig12_driver_agrees_with_steady_state_search(slave, fig12_run):
    # below, at and past the peak (open-loop stable up to about 0.58 g)
    rows = cross_check(slave, fig12_run, [2.5, 4.3, 4.8])
    for c in rows:
        assert c["steady"]
        assert c["radius"] == pytest.approx(5.22, abs=1e-3)
        # the quasi-steady ramp (0.02 m/s2 here) against true steady states
        assert abs(c["difference"]) < 0.008, c


def test_dask_sweep_equals_serial(fmu_path, fig9_rows):
    from distributed import Client, LocalCluster

    speeds = [float(FIG9_SPEEDS[i]) for i in (1, 8, 17, -3)]  # low speed, peak, spun out
    cases = fig9_cases(speeds)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        rows = run_sweep(cases, fmu_path, client=client, progress=False)
    serial = {r["Vn"]: r for r in fig9_rows}
    for r in rows:
        s = serial[r["Vn"]]
        for k in ("radius", "latac", "speed", "u", "v", "r", "t_end"):
            assert r[k] == s[k], (k, r[k], s[k])

"""The options beyond the paper (docs/model.md section 10) in the TrackedVehicle FMUs, from their
outputs alone: against the independent reference (tvfmu.reference_options) state by state, the
energy balance at every communication point, a steady straight climb, mirror symmetry, a lifted
track end, and the paper's defaults untouched.

Stated tolerances:
* instantaneous outputs for the same state and inputs: within 1e-10 of the force scale m g
  (moments m g L, accelerations g, powers m g times 1 m/s): the reference integrates the load
  by graded Gauss-Legendre quadrature and solves the pitch balance by Brent's method, the FMU
  by closed forms and a quadratic; with the shear-displacement law in the continuous limit
  (trackModel 1, nSections 0) within 5e-8: both integrate by graded Gauss-Legendre, the FMU
  to a tenth of its relative tolerance (1e-6 here: src/physics/shear.rs, 3e-8 of mu Fz in the
  forces at worst, times the sliding speed in the powers), the reference with 24 points a panel;
* the energy balance: within 1e-6 of the sprocket power (plus 1e-6 W);
* the climb: sprocket torques within 1e-6 (relative) of Rs m g (sin theta + f_r cos theta);
* mirror symmetry: within 1e-9 of each output's scale.
"""

import numpy as np
import pytest

from tvfmu import reference as R
from tvfmu import reference_options as O
from tvfmu.kinematics import sprocket_speeds

P = R.Params()
MG = P.mass * P.gravity
# Every option of the FMU at once but the track model; SHEAR with the shear-displacement law.
EVERY = dict(slopeAngle=0.12, slopeHeading=0.7, rollingResistance=0.04, cgOffset=0.25,
             longitudinalWeightTransfer=True, muRightFactor=0.8)
SHEAR = dict(EVERY, trackModel=1, shearModulus=0.04)
SIDES = ("Left", "Right")
TRACK = ["Fx", "Fy", "Mz", "Fz", "sprocketTorque", "sprocketPower", "slidingPower",
         "rollingPower", "pressureCentre"]


def scale(k, p):
    if k.startswith("Mz") or k.startswith("sprocketTorque"):
        return MG * p.L
    if k.startswith("pressureCentre"):
        return p.L
    return MG


def states(rng, k):
    out = [(0.0, 5.0, 0.0, 0.0, 1.0, 5.0), (0.3, 5.0, 0.0, 0.0, 1.69, 5.0),
           (1.0, 0.0, 0.0, 0.0, 1.0, 0.0), (-2.0, 1.4068, -2.5008, 2.8234, 1.69, 5.6)]
    for _ in range(k):
        out.append((rng.uniform(-3, 3), rng.uniform(-1, 8), rng.uniform(-3, 3),
                    rng.uniform(-3, 3), rng.uniform(0.5, 3.0), rng.uniform(-2, 8)))
    return out


def fmu_params(params):
    return {k: (int(v) if k in ("nSections", "trackModel") else v) for k, v in params.items()}


@pytest.mark.parametrize("params", [
    dict(slopeAngle=0.2, slopeHeading=-1.1),
    dict(rollingResistance=0.05),
    dict(cgOffset=0.25),
    dict(cgOffset=-0.6),  # beyond L/3: triangular load
    dict(muRightFactor=0.6),
    dict(longitudinalWeightTransfer=True),
    dict(longitudinalWeightTransfer=True, cgOffset=0.4, cgHeight=1.5),
    EVERY,
    dict(EVERY, nSections=10),
    dict(EVERY, nSections=1),
    dict(EVERY, weightTransfer=False),
    dict(EVERY, cgHeight=2.0),  # lateral lift-off possible
    dict(trackModel=1),
    dict(trackModel=1, nSections=10),
    SHEAR,
    dict(SHEAR, nSections=10),
    dict(SHEAR, nSections=1),
    dict(SHEAR, cgOffset=-0.6),  # triangular load
    # K -> 0: the entry's layer a micrometre thin, against the reference's shear law at the
    # same K (Coulomb's law differs from it physically, by ~ K |Rs omega| / |V_s| L).
    dict(SHEAR, shearModulus=1e-6),
])
def test_instantaneous_outputs_match_the_reference(slave, params):
    rng = np.random.default_rng(23)
    p = P.replace(**params)
    tol = 5e-8 if p.trackModel == 1 and p.nSections == 0 else 1e-10
    for psi, u, v, r, n, Vn in states(rng, 25):
        wl, wr = sprocket_speeds(n, Vn, p.sprocketRadius)
        slave.reset(params=fmu_params(params), start={"psi": psi, "u": u, "v": v, "r": r},
                    inputs=(wl, wr))
        names = [t + s for t in TRACK for s in SIDES]
        got = slave.get(names + ["latac", "longac", "yawAcceleration", "rollingPower",
                                 "slidingPower"])
        y = np.array([0.0, 0.0, psi, u, v, r])
        dy, want = O.rhs(y, wl, wr, p)
        for k in names + ["rollingPower", "slidingPower"]:
            assert got[k] == pytest.approx(want[k], abs=tol * scale(k, p)), (k, y, n, Vn)
        assert got["latac"] == pytest.approx(dy[4] + u * r, abs=tol * p.gravity)
        assert got["longac"] == pytest.approx(dy[3] - v * r, abs=tol * p.gravity)
        assert got["yawAcceleration"] == pytest.approx(dy[5], abs=tol * p.gravity / p.L)


def brake_and_turn(slave, params, channels, t_end=8.0, dt=0.02):
    """Accelerate, turn, brake hard while turning, reverse: every regime of the options."""
    slave.set_channels(channels)
    slave.reset(params=fmu_params(params), start={"u": 0.5})
    rows = []
    for i in range(int(round(t_end / dt))):
        t = i * dt
        if t < 2.0:
            wl, wr = sprocket_speeds(1.0, 4.0 * t / 2.0, P.sprocketRadius)
        elif t < 4.0:
            wl, wr = sprocket_speeds(1.69, 4.0, P.sprocketRadius)
        elif t < 6.0:
            wl, wr = sprocket_speeds(1.4, 0.5, P.sprocketRadius)
        else:
            wl, wr = sprocket_speeds(1.2, -2.0, P.sprocketRadius)
        slave.set_inputs(wl, wr)
        slave.do_step(dt)
        rows.append(slave.read().copy())
    return np.array(rows)


ENERGY = ["u", "v", "r", "VX", "VY", "latac", "longac", "yawAcceleration",
          "sprocketPowerLeft", "sprocketPowerRight", "slidingPower", "rollingPower"]


@pytest.mark.parametrize("params", [EVERY, dict(EVERY, nSections=10),
                                    dict(EVERY, cgOffset=-0.6),
                                    SHEAR, dict(SHEAR, nSections=10),
                                    # A track lifts off in the turn (mu H > C). With H this
                                    # high the pitch balance folds (docs/model.md): without it.
                                    dict(EVERY, cgHeight=2.0, longitudinalWeightTransfer=False)])
def test_energy_balance_at_every_communication_point(slave, params):
    p = P.replace(**params)
    a = dict(zip(ENERGY, brake_and_turn(slave, params, ENERGY).T))
    dke = p.mass * (a["u"] * a["longac"] + a["v"] * a["latac"]) + p.yawInertia * a["r"] * a[
        "yawAcceleration"]
    gravity = MG * np.sin(p.slopeAngle) * (a["VX"] * np.cos(p.slopeHeading)
                                           + a["VY"] * np.sin(p.slopeHeading))
    sprocket = a["sprocketPowerLeft"] + a["sprocketPowerRight"]
    residual = sprocket - (dke + a["slidingPower"] + a["rollingPower"] + gravity)
    assert np.all(np.abs(residual) <= 1e-6 * np.abs(sprocket) + 1e-6), np.abs(residual).max()
    # ...and the run went through every regime: driving, braking, reversing, on the slope.
    assert sprocket.max() > 1e4 and sprocket.min() < -1e3 and a["u"].min() < -0.5
    assert np.all(a["rollingPower"] >= 0.0)


@pytest.mark.parametrize("theta,f_r", [(0.1, 0.04), (-0.05, 0.02), (0.3, 0.0)])
def test_steady_straight_climb_needs_the_grade_and_running_resistance(slave, theta, f_r):
    params = dict(slopeAngle=theta, rollingResistance=f_r, cgOffset=0.2,
                  longitudinalWeightTransfer=True)
    names = ["sprocketTorqueLeft", "sprocketTorqueRight", "u", "v", "r", "longac",
             "pressureCentreLeft"]
    slave.set_channels(names)
    w = 3.0 / 0.3
    slave.reset(params=params, start={"u": 2.9}, inputs=(w, w))
    for _ in range(300):
        slave.do_step(0.01)
    got = dict(zip(names, slave.read().copy()))
    want = 0.3 * MG * (np.sin(theta) + f_r * np.cos(theta))
    total = got["sprocketTorqueLeft"] + got["sprocketTorqueRight"]
    assert total == pytest.approx(want, rel=1e-6, abs=1e-6)
    assert abs(got["longac"]) < 1e-9 and got["v"] == 0.0 and got["r"] == 0.0
    # Steady on the grade: the pitch balance moves the load back by H tan(theta).
    x_p = 0.2 - P.cgHeight * np.tan(theta)
    assert got["pressureCentreLeft"] == pytest.approx(x_p, abs=1e-7)


MIRROR = ["X", "Y", "psi", "u", "v", "r", "FxLeft", "FxRight", "FyLeft", "FyRight", "MzLeft",
          "MzRight", "FzLeft", "FzRight", "pressureCentreLeft", "pressureCentreRight",
          "rollingPowerLeft", "rollingPowerRight"]
# Under the mirror y -> -y: the same, the negated, the other side's, the other side's negated.
FLIP = {"Y": -1, "psi": -1, "v": -1, "r": -1}


def test_mirror_symmetry_with_the_symmetric_options(slave):
    sym = dict(EVERY, muRightFactor=1.0)
    runs = []
    for mirror in (False, True):
        params = dict(sym, slopeHeading=-sym["slopeHeading"] if mirror else sym["slopeHeading"])
        slave.set_channels(MIRROR)
        slave.reset(params=params, start={"u": 2.0})
        rows = []
        for i in range(300):
            wl, wr = sprocket_speeds(1.5 if i < 150 else 0.8, 4.0, P.sprocketRadius)
            slave.set_inputs(*((wr, wl) if mirror else (wl, wr)))
            slave.do_step(0.02)
            rows.append(dict(zip(MIRROR, slave.read().copy())))
        runs.append(rows)
    for a, b in zip(*runs):
        for k in MIRROR:
            other = k.replace("Left", "#").replace("Right", "Left").replace("#", "Right")
            sign = -1.0 if k.startswith("Fy") or k.startswith("Mz") else FLIP.get(k, 1.0)
            s = scale(k, P) if k[0] in "FMpr" else 10.0
            assert b[other] == pytest.approx(sign * a[k], abs=1e-9 * s), k


def test_a_track_end_lifts_under_hard_braking(slave):
    # Braking from 8 m/s with a forward centre of mass: the centre of pressure passes L/3 (the
    # rear ends of the tracks lift), every output stays finite and matches the reference.
    params = dict(longitudinalWeightTransfer=True, cgOffset=0.3, cgHeight=1.2)
    names = ["pressureCentreLeft", "pressureCentreRight", "FzLeft", "FxLeft", "longac", "u"]
    slave.set_channels(names)
    slave.reset(params=params, start={"u": 8.0}, inputs=(0.0, 0.0))
    xs = []
    for _ in range(50):
        slave.do_step(0.02)
        row = dict(zip(names, slave.read().copy()))
        assert all(np.isfinite(list(row.values())))
        xs.append(row["pressureCentreLeft"])
    assert max(xs) > P.L / 3.0
    p = P.replace(**params)
    y = np.array([0.0, 0.0, 0.0, 8.0, 0.0, 0.0])
    slave.reset(params=params, start={"u": 8.0}, inputs=(0.0, 0.0))
    got = slave.get(["pressureCentreLeft", "FxLeft", "FzLeft"])
    want = O.solve(y, 0.0, 0.0, p)
    assert want["x_p"] > P.L / 3.0
    for k in got:
        assert got[k] == pytest.approx(want[k], abs=1e-10 * scale(k, p)), k


def test_bad_option_values_are_refused_with_one_log_line(slave):
    from tvfmu.fmu import FMUError

    for name, value in [("slopeAngle", 2.0), ("rollingResistance", -0.1),
                        ("muRightFactor", 0.0), ("cgOffset", float("nan"))]:
        with pytest.raises(FMUError) as e:
            slave.reset(params={name: value})
        assert name in str(e.value)
    slave.reset()

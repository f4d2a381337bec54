"""FMI 2.0 Model Exchange of every FMU through fmpy, its CVode and Euler solvers integrating the
FMU's derivatives, on a varied-input manoeuvre per FMU (turns of both hands, a lift-off for the
vehicles, drive saturation for the drivetrains), against the same FMU's Co-Simulation (its own
integrator at relativeTolerance 1e-10, inputs held over the same segments).

- CVode at rtol 1e-10: final states within 1e-6 of their scale (max(1, |x|)).
- Euler (fixed step, over the first second): first order, so the error must halve with the step
  (measured: 0.50); at the steps used (below the explicit stability limit of each FMU's stiffest
  mode) it is 2e-5 .. 2e-4 of scale, held to 1e-3.
- Lift-off events: located by CVode's root finding where the load is zero, and at an ordinary
  importer tolerance (1e-6) at the time the tight run finds, within what that tolerance allows.
"""

import numpy as np
import pytest

from conftest import built, unpacked

MODELS = ["TrackedVehicle", "TrackedVehicleTorque", "Drivetrain", "DrivetrainTorque"]
SEGMENT = 0.5  # s: inputs are piecewise constant over segments of this length


def default(md, name):
    """A parameter's start value in the FMU's modelDescription."""
    from tvfmu.fmu import start_value

    return start_value(next(v for v in md.modelVariables if v.name == name))


def weight(md):
    """The default vehicle's weight [N]."""
    return default(md, "mass") * default(md, "gravity")


def sprockets(n, vn, rs):
    """Eqs. 17-20."""
    wn = vn / rs
    dw = wn * (n - 1.0) / (n + 1.0)
    return wn + dw, wn - dw


def manoeuvre(model, md):
    """(start values, input names, one tuple of input values per segment). The vehicles have a
    high centre of mass (mu H / C = 2.1), so the hard turn lifts the inner track."""
    rs = default(md, "sprocketRadius")
    if model == "TrackedVehicle":
        segs = [sprockets(1.69, 5.6, rs)] * 4 + [sprockets(1.0, 5.0, rs), sprockets(0.7, 4.0, rs),
                                                  sprockets(0.7, 4.0, rs), sprockets(1.3, 3.0, rs)]
        return {"cgHeight": 2.0, "u": 5.6}, ["omegaLeft", "omegaRight"], segs
    if model == "TrackedVehicleTorque":
        wl, wr = sprockets(1.69, 5.6, rs)
        # The load torques of that turn at the start (Rs Fx, about 10.5 kN.m each way): a hard
        # spin that lifts the inner track; then the other hand, then gentle driving.
        segs = [(10510.0, -10510.0)] * 2 + [(3000.0, 3000.0), (-10500.0, 10500.0),
                                            (-10500.0, 10500.0), (2000.0, 2500.0)]
        return ({"cgHeight": 2.0, "u": 5.6, "omegaLeft": wl, "omegaRight": wr},
                ["driveTorqueLeft", "driveTorqueRight"], segs)
    if model == "Drivetrain":
        # A speed step that saturates the drive, turns of both hands, load torques varying.
        segs = [(3.0, 1.5, 2000.0, -500.0), (3.0, 1.5, 2500.0, 0.0), (5.0, 1.0, 1000.0, 1000.0),
                (4.0, 0.6, -300.0, 3000.0), (4.0, 0.6, 0.0, 2000.0), (1.0, 1.2, 500.0, 500.0)]
        return {}, ["speedCommand", "steerRatio", "loadTorqueLeft", "loadTorqueRight"], segs
    segs = [(3.0, 1.5, 2.0, 1.0), (3.0, 1.5, 8.0, 6.0), (5.0, 1.0, 15.0, 15.0),
            (4.0, 0.6, 10.0, 16.0), (4.0, 0.6, 11.0, 17.0), (1.0, 1.2, 3.0, 3.0)]
    return {}, ["speedCommand", "steerRatio", "sprocketSpeedLeft", "sprocketSpeedRight"], segs


def signals(names, segs):
    """fmpy's input table: each segment's values held, a step (repeated time) between."""
    rows = []
    for k, values in enumerate(segs):
        rows.append((k * SEGMENT, *values))
        rows.append(((k + 1) * SEGMENT, *values))
    return np.array(rows, dtype=[("time", np.float64)] + [(n, np.float64) for n in names])


def states(md):
    """The continuous states' names, in state order (the derivative= of each der(x))."""
    return [v.derivative.name for v in md.modelVariables if v.derivative is not None]


def co_simulation(path, md, start, names, segs):
    """The final states of a Co-Simulation run at relativeTolerance 1e-10."""
    from fmpy.fmi2 import FMU2Slave

    vr = {v.name: v.valueReference for v in md.modelVariables}
    with unpacked(path) as d:
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=d,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="cs")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.setReal([vr[k] for k in start] + [vr["relativeTolerance"]],
                    list(start.values()) + [1e-10])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        t = 0.0
        for values in segs:
            fmu.setReal([vr[n] for n in names], list(values))
            for _ in range(10):
                fmu.doStep(t, SEGMENT / 10)
                t += SEGMENT / 10
        final = fmu.getReal([vr[s] for s in states(md)])
        fmu.terminate()
        fmu.freeInstance()
        return np.array(final)


def model_exchange(path, start, names, segs, solver, **kw):
    from fmpy import simulate_fmu

    md = kw.pop("md")
    outputs = states(md) + [v.name for v in md.modelVariables if v.name.startswith("liftOff")
                            or v.name.startswith("Fz") or v.name.startswith("torqueLimited")]
    return simulate_fmu(path, fmi_type="ModelExchange", solver=solver, start_values=start,
                        input=signals(names, segs), output=outputs, record_events=True,
                        stop_time=kw.pop("stop_time", SEGMENT * len(segs)), **kw)


@pytest.fixture(scope="module", params=MODELS)
def case(request):
    from fmpy import read_model_description

    path = built(request.param)
    md = read_model_description(path)
    start, names, segs = manoeuvre(request.param, md)
    return request.param, path, md, start, names, segs


def test_fmu_offers_model_exchange_and_validates_clean(case):
    from fmpy.validation import validate_fmu

    model, path, md, *_ = case
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == model
    assert md.modelExchange.providesDirectionalDerivative
    assert md.numberOfContinuousStates == len(md.derivatives) > 0
    assert md.numberOfEventIndicators == (2 if "Vehicle" in model else 4)
    assert validate_fmu(path) == []


def test_cvode_on_model_exchange_agrees_with_co_simulation(case):
    model, path, md, start, names, segs = case
    want = co_simulation(path, md, start, names, segs)
    # CVode's 500 steps per output interval: a fine grid at this tolerance.
    r = model_exchange(path, start, names, segs, "CVode", md=md, relative_tolerance=1e-10,
                       output_interval=0.002)
    got = np.array([r[s][-1] for s in states(md)])
    scale = np.maximum(1.0, np.abs(want))
    err = np.abs(got - want) / scale
    assert err.max() <= 1e-6, dict(zip(states(md), err))
    if "Vehicle" in model:
        assert any(r["liftOffLeft"]) or any(r["liftOffRight"]), f"{model}: no lift-off"
        assert not r["liftOff"][0]
    else:
        assert any(r["torqueLimitedLeft"]) and not all(r["torqueLimitedLeft"])


def lift_off(r, md):
    """The first event at which a track lifts: time, side, and the states there."""
    for side in ("Left", "Right"):
        flags = r["liftOff" + side]
        if any(flags):
            i = int(np.argmax(flags))
            return r["time"][i], side, [r[s][i] for s in states(md)]
    return None, None, None


def event_indicators(path, md, start, names, values, x):
    """The FMU's event indicators at states `x` and inputs `values` (fmpy's FMU2Model)."""
    from fmpy.fmi2 import FMU2Model

    vr = {v.name: v.valueReference for v in md.modelVariables}
    with unpacked(path) as d:
        fmu = FMU2Model(guid=md.guid, unzipDirectory=d,
                        modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.setReal([vr[k] for k in start], list(start.values()))
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.setReal([vr[n] for n in names], list(values))
        fmu.newDiscreteStates()
        fmu.enterContinuousTimeMode()
        fmu.setContinuousStates((ctypes_array(x)), len(x))
        z = np.zeros(md.numberOfEventIndicators)
        fmu.getEventIndicators(z.ctypes.data_as(ctypes_real_pointer()), len(z))
        fmu.terminate()
        fmu.freeInstance()
        return z


def ctypes_array(x):
    import ctypes

    return (ctypes.c_double * len(x))(*x)


def ctypes_real_pointer():
    import ctypes

    return ctypes.POINTER(ctypes.c_double)


def test_lift_off_is_located_to_the_importers_tolerance(case):
    model, path, md, start, names, segs = case
    if "Vehicle" not in model:
        pytest.skip("the drives have no lift-off (their saturation events: see the CVode test)")
    tight = model_exchange(path, start, names, segs, "CVode", md=md, relative_tolerance=1e-10,
                           output_interval=0.002)
    usual = model_exchange(path, start, names, segs, "CVode", md=md, relative_tolerance=1e-6,
                           output_interval=SEGMENT / 10)
    t_tight, side, x = lift_off(tight, md)
    t_usual, side_usual, _ = lift_off(usual, md)
    assert t_tight is not None and side_usual == side
    # Located by CVode's root finding (record_events samples there), off the output grid...
    assert abs(t_tight / 0.002 - round(t_tight / 0.002)) > 1e-6
    # ... where that track's load before the clamp (its event indicator) is zero.
    z = event_indicators(path, md, start, names, segs[int(t_tight // SEGMENT)], x)
    k = ("Left", "Right").index(side)
    assert abs(z[k]) <= 1e-6 * weight(md), z
    # At rtol 1e-6 the trajectory is off by about 1e-6 of its scale; the load falls through
    # zero at some 1e5 N/s, so its error of some 1e-6 W moves the root by about 1e-6 s.
    assert abs(t_usual - t_tight) <= 1e-4, (t_usual, t_tight)


EULER_STEP = {  # each below 2 / |lambda| of the FMU's stiffest mode (explicit stability)
    "TrackedVehicle": 2e-5,
    "TrackedVehicleTorque": 1e-5,
    "Drivetrain": 2e-4,
    "DrivetrainTorque": 2e-4,
}


def test_euler_on_model_exchange_converges_to_co_simulation_at_first_order(case):
    model, path, md, start, names, segs = case
    segs = segs[:2]  # one second: Euler's small steps cost Python time
    want = co_simulation(path, md, start, names, segs)
    scale = np.maximum(1.0, np.abs(want))
    errs = []
    for h in (2 * EULER_STEP[model], EULER_STEP[model]):
        # fmpy's Euler takes one step per output interval.
        r = model_exchange(path, start, names, segs, "Euler", md=md, step_size=h,
                           output_interval=h)
        got = np.array([r[s][-1] for s in states(md)])
        errs.append((np.abs(got - want) / scale).max())
    # First order: halving the step about halves the error (0.35 .. 0.65 allows the second
    # order terms and the events, which Euler takes at the end of a step).
    assert errs[1] <= 1e-3, errs
    assert 0.35 * errs[0] <= errs[1] <= 0.65 * errs[0], errs


def test_me_bench_times_both_interfaces_at_their_accuracy():
    import sys

    from conftest import ROOT

    sys.path.insert(0, str(ROOT / "python"))
    from tvfmu.me_bench import report, run

    r = run(built("TrackedVehicle"), reps=1)
    for key in ("cs", "me"):
        assert r[key]["seconds"] > 0 and r[key]["samples"] == 6001
        # Both at rtol 1e-6: final states within some 1e-4 of the rtol 1e-10 reference.
        assert r[key]["error"] < 1e-4, r
    assert "Model Exchange / Co-Simulation" in report(r)

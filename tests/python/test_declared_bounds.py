"""Declared bounds give the right answer (FMI 2.0.4, section 2.2.7: min and max are "the region
in which the FMU is designed to operate").

For every parameter of every FMU and every state's start value, at its declared min and at its
declared max (a Boolean at both values), a Co-Simulation run at the default tolerance gives what
the same run at relativeTolerance 1e-10 gives: every state within 1e-3 of its scale (the largest
|x| of the tight run, at least the state's nominal) at every communication point of 1 s in
10 ms steps, and neither run discards a step. The states are what the tolerance controls; what
is derived from them (accelerations, forces) can be as sensitive to them as the dynamics are
stiff, and is not compared. Where the model supports less than a float holds, the range is
narrowed and the variable's description says why.

Model Exchange from each state's declared min and max: fmpy's CVode runs 0.2 s without an FMU
error. Its difference-quotient Jacobian steps a state at its bound just beyond it; the torques
are 0 there, so that every state moves inward from its bound (a load torque can drive a
sprocket out of its range, and the FMU rightly refuses a state out of range).

The inputs are a turn (the paper's Fig. 11: steer ratio 1.69 at 5.6 m/s, where the vehicles
start), read by unit from each FMU's modelDescription.
"""

import numpy as np
import pytest

from conftest import built, unpacked

MODELS = ["TrackedVehicle", "TrackedVehicleTorque", "Drivetrain", "DrivetrainTorque"]
STEP, DURATION, TIGHT, AGREE = 0.01, 1.0, 1e-10, 1e-3
FIG11 = (1.69, 5.6)  # steer ratio, speed [m/s]


def start(md, name):
    v = next(v for v in md.modelVariables if v.name == name)
    return float(v.start)


def turn(md):
    """Fig. 11's inputs by unit: sprocket speeds for its steer ratio and speed, drive or load
    torques of a turn, the commanded speed and steer ratio."""
    from tvfmu.kinematics import sprocket_speeds

    n, vn = FIG11
    rs = start(md, "sprocketRadius")
    speeds = iter(sprocket_speeds(n, vn, rs))
    torques = iter([1500.0, 1000.0])
    values = {}
    for v in md.modelVariables:
        if v.causality != "input":
            continue
        values[v.name] = {"rad/s": lambda: next(speeds), "N.m": lambda: next(torques),
                          "m/s": lambda: vn, "1": lambda: n}[v.unit]()
    return values


def states(md):
    return [v.derivative for v in md.modelVariables if v.derivative is not None]


# The parameters a bound is consistent only with (TrackedVehicle's compliant final drive: a stiff
# shaft needs a sprocket inertia, damping and inertia need a shaft).
COMPANIONS = {
    "shaftStiffness": {"sprocketInertia": 1.0},
    "shaftDamping": {"shaftStiffness": 2e5, "sprocketInertia": 1.0},
    "sprocketInertia": {"shaftStiffness": 2e5},
}


def companions(md, name, x):
    names = {v.name for v in md.modelVariables}
    c = COMPANIONS.get(name, {}) if x != 0 else {}
    return c if "shaftStiffness" in names else {}


def bounds(md):
    """(name, value) for every parameter and state at its declared min and max."""
    out = []
    for v in md.modelVariables:
        if v.name == "relativeTolerance":
            continue
        if v.causality == "parameter" or v in states(md):
            if v.type == "Boolean":
                out += [(v.name, False), (v.name, True)]
            out += [(v.name, float(b)) for b in (v.min, v.max) if b is not None]
    return out


def run(path, md, settings, tolerance):
    """The states after each step (fewer rows if a step is discarded) and how the run ended."""
    from fmpy.fmi2 import FMU2Slave

    var = {v.name: v for v in md.modelVariables}
    with unpacked(path) as d:
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=d,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bounds")
        return _run(fmu, var, md, settings, tolerance)


def _run(fmu, var, md, settings, tolerance):
    from fmpy.fmi1 import FMICallException

    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    if "u" in var:
        fmu.setReal([var["u"].valueReference], [FIG11[1]])
    if tolerance is not None:
        fmu.setReal([var["relativeTolerance"].valueReference], [tolerance])
    for name, x in settings.items():
        v = var[name]
        {"Real": fmu.setReal, "Integer": fmu.setInteger, "Boolean": fmu.setBoolean}[v.type](
            [v.valueReference], [{"Integer": int, "Boolean": bool}.get(v.type, float)(x)])
    fmu.enterInitializationMode()
    inputs = turn(md)
    fmu.setReal([var[k].valueReference for k in inputs], list(inputs.values()))
    fmu.exitInitializationMode()
    x = [v.valueReference for v in states(md)]
    rows, ended = [], "ok"
    for i in range(round(DURATION / STEP)):
        try:
            fmu.doStep(i * STEP, STEP)
        except FMICallException as e:
            ended = f"status {e.status} at t = {i * STEP:.2f}"
            break
        rows.append(fmu.getReal(x))
    fmu.freeInstance()
    return np.array(rows), ended


@pytest.mark.parametrize("model", MODELS)
def test_default_tolerance_agrees_with_a_tight_one_at_every_declared_bound(model):
    from fmpy import read_model_description

    path = built(model)
    md = read_model_description(path)
    nominal = np.array([float(v.nominal or 0.0) for v in states(md)])
    wrong = []
    for name, x in bounds(md):
        settings = {**companions(md, name, x), name: x}
        default, ended = run(path, md, settings, None)
        tight, ended_tight = run(path, md, settings, TIGHT)
        if (ended, ended_tight) != ("ok", "ok"):
            wrong.append(f"{name} = {x}: default {ended}, tight {ended_tight}")
            continue
        scale = np.maximum(np.abs(tight).max(axis=0), nominal)
        error = (np.abs(default - tight).max(axis=0) / scale)
        k = int(np.argmax(error))
        if error[k] > AGREE:
            wrong.append(f"{name} = {x}: {states(md)[k].name} off by {error[k]:.1e} of its scale")
    assert not wrong, f"{model}:\n" + "\n".join(wrong)


@pytest.mark.parametrize("model", MODELS)
def test_model_exchange_starts_at_every_declared_state_bound(model):
    from fmpy import read_model_description, simulate_fmu

    path = built(model)
    md = read_model_description(path)
    var = {v.name: v for v in md.modelVariables}
    wrong = []
    for v in states(md):
        for x in (float(v.min), float(v.max)):
            lines = []

            def logger(_env, _name, status, _category, message, lines=lines):
                if status > 1:
                    lines.append(message.decode(errors="replace"))

            values = dict(turn(md), **{v.name: x})
            values.update({k: 0.0 for k in values if var[k].unit == "N.m"})
            result = simulate_fmu(path, fmi_type="ModelExchange", stop_time=0.2,
                                  output_interval=0.01, start_values=values, logger=logger)
            if lines or abs(result["time"][-1] - 0.2) > 1e-9:
                wrong.append(f"{v.name} = {x}: {lines[:2]} (reached t = {result['time'][-1]})")
    assert not wrong, f"{model}:\n" + "\n".join(wrong)

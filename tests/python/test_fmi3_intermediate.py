"""FMI 3.0 Intermediate Update Mode (FMI 3.0.2, section 4.2.2) through fmpy's FMU3Slave with a
ctypes callback: where fmi3DoStep calls the host back, what the host may get and set there, what
a set there does to the step, and what is refused; and that a callback that sets nothing changes
no bit of the results."""

import math
import shutil
import zipfile
from xml.etree import ElementTree

import numpy as np
import pytest

from test_fmi3 import MODELS, fmi3_path

OUTPUTS = ["u", "v", "r", "X", "Y", "psi"]


class Instance:
    """An FMU3Slave of `model` in Step Mode (after `start` values), with its log lines and,
    if `callback` is given, intermediate updates of `required` (names)."""

    def __init__(self, model, callback=None, required=(), start=None, logging=False):
        from fmpy import extract, read_model_description
        from fmpy.fmi3 import FMU3Slave
        path = fmi3_path(model)
        self.md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.unzipped = extract(path)
        self.lines = []
        self.fmu = FMU3Slave(guid=self.md.instantiationToken, unzipDirectory=self.unzipped,
                             modelIdentifier=model, instanceName="intermediate")
        self.fmu.instantiate(loggingOn=logging, logMessage=self.log, intermediateUpdate=callback,
                             requiredIntermediateVariables=[self.vr[n] for n in required])
        self.fmu.enterInitializationMode()
        for name, value in (start or {}).items():
            self.set(name, value)
        self.fmu.exitInitializationMode()

    def log(self, env, status, category, message):
        self.lines.append((status, message.decode()))

    def get(self, *names):
        return self.fmu.getFloat64([self.vr[n] for n in names])

    def set(self, name, value):
        if self.md.modelVariables[[v.name for v in self.md.modelVariables].index(name)].type \
                == "Int32":
            self.fmu.setInt32([self.vr[name]], [int(value)])
        else:
            self.fmu.setFloat64([self.vr[name]], [float(value)])

    def close(self):
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipped, ignore_errors=True)


def callback_type():
    from fmpy.fmi3 import fmi3IntermediateUpdateCallback
    return fmi3IntermediateUpdateCallback


def recorder(holder, body):
    """A callback that records its times and runs `body(t)` (errors recorded, not raised: a
    ctypes callback cannot raise into the FMU)."""
    holder.setdefault("times", [])
    holder.setdefault("errors", [])

    def update(env, t, set_requested, get_allowed, step_finished, can_return_early,
               early_requested, early_time):
        holder["times"].append(t)
        holder.setdefault("flags", (set_requested, get_allowed, step_finished, can_return_early))
        try:
            body(t)
        except Exception as e:  # noqa: BLE001  (any refusal of the FMU is recorded)
            holder["errors"].append(e)
    return update


TURN = {"u": 6.0}


def test_the_description_marks_the_continuous_real_inputs_and_outputs():
    for model in MODELS:
        with zipfile.ZipFile(fmi3_path(model)) as z:
            root = ElementTree.fromstring(z.read("modelDescription.xml"))
        assert root.find("CoSimulation").attrib["providesIntermediateUpdate"] == "true"
        assert root.find("CoSimulation").attrib["canReturnEarlyAfterIntermediateUpdate"] == "false"
        marked = 0
        for v in root.find("ModelVariables"):
            expected = (v.tag == "Float64" and v.get("variability") == "continuous"
                        and v.get("causality") in ("input", "output"))
            assert (v.get("intermediateUpdate") == "true") == expected, (model, v.get("name"))
            marked += expected
        assert marked >= 4, model


def test_the_callback_comes_inside_the_step_with_the_outputs_there():
    seen = {}
    holder = {}

    def body(t):
        inst = holder["inst"]
        values = inst.get(*OUTPUTS)
        rates = inst.fmu.getOutputDerivatives([inst.vr[n] for n in OUTPUTS], [1] * len(OUTPUTS))
        seen[t] = (list(values), list(rates))

    callback = callback_type()(recorder(holder, body))
    inst = Instance("TrackedVehicle", callback, OUTPUTS, TURN)
    holder["inst"] = inst
    try:
        inst.set("omegaLeft", 30.0)
        inst.set("omegaRight", 14.0)
        inst.fmu.doStep(0.0, 1.0)
        times = holder["times"]
        assert holder["errors"] == [] and len(times) >= 3, holder
        assert holder["flags"] == (True, True, True, False)
        assert all(0.0 < a < b < 1.0 for a, b in zip(times, times[1:])), times
        for t, (values, rates) in seen.items():
            assert all(math.isfinite(x) for x in values + rates), (t, values, rates)
        # The values at t_int are the solution there: a run that lands on t_int agrees.
        t_mid = times[len(times) // 2]
        other = Instance("TrackedVehicle", start=TURN)
        other.set("omegaLeft", 30.0)
        other.set("omegaRight", 14.0)
        other.fmu.doStep(0.0, t_mid)
        there = other.get(*OUTPUTS)
        other.close()
        scale = np.maximum(np.abs(there), 1.0)
        assert np.all(np.abs(np.array(seen[t_mid][0]) - there) < 1e-4 * scale), \
            (seen[t_mid][0], there)
        # The heading moves inside the step: the values are not those of one instant.
        assert len({v[0][5] for v in seen.values()}) == len(seen)
    finally:
        inst.close()


def manoeuvre(inst, steps, h):
    """Inputs changed at t = 0, 1, 4; the outputs after each step, as float bits."""
    rows = {0: (20.0, 20.0), 100: (30.0, 14.0), 400: (14.0, 30.0)}
    out = []
    for k in range(steps):
        if k in rows:
            inst.set("omegaLeft", rows[k][0])
            inst.set("omegaRight", rows[k][1])
        inst.fmu.doStep(k * h, h)
        out.append(np.array(inst.get(*OUTPUTS)).view(np.uint64))
    return np.array(out)


def test_a_callback_that_sets_nothing_changes_no_bit():
    holder = {}
    callback = callback_type()(recorder(holder, lambda t: None))
    hooked = Instance("TrackedVehicle", callback, ["omegaLeft", "u"], TURN)
    plain = Instance("TrackedVehicle", start=TURN)
    try:
        a, b = manoeuvre(hooked, 600, 0.01), manoeuvre(plain, 600, 0.01)
        assert len(holder["times"]) > 20 and holder["errors"] == []
        assert np.array_equal(a, b)
    finally:
        hooked.close()
        plain.close()


def test_an_input_set_at_an_intermediate_point_holds_from_there():
    h, old, new = 0.5, (20.0, 20.0), (30.0, 14.0)

    def end_of_step(inputs, callback=None, required=()):
        inst = Instance("TrackedVehicle", callback, required, TURN)
        holder["inst"] = inst
        inst.set("omegaLeft", inputs[0])
        inst.set("omegaRight", inputs[1])
        inst.fmu.doStep(0.0, h)
        end = np.array(inst.get(*OUTPUTS))
        inst.close()
        return end

    holder = {}

    def body(t):
        if len(holder["times"]) == 1:
            inst = holder["inst"]
            inst.fmu.setFloat64([inst.vr["omegaLeft"], inst.vr["omegaRight"]], list(new))

    callback = callback_type()(recorder(holder, body))
    switched = end_of_step(old, callback, ["omegaLeft", "omegaRight"])
    assert holder["errors"] == [] and len(holder["times"]) >= 2, holder
    t_set = holder["times"][0]
    before, after = end_of_step(old), end_of_step(new)
    # Heading and lateral position at the end lie strictly between holding the old input and
    # the new one over the whole step.
    for i in (OUTPUTS.index("psi"), OUTPUTS.index("Y")):
        lo, hi = sorted((before[i], after[i]))
        assert lo < switched[i] < hi, (OUTPUTS[i], before[i], switched[i], after[i])
    # And equal the run that stops at t_set and sets the new input there.
    inst = Instance("TrackedVehicle", start=TURN)
    inst.set("omegaLeft", old[0])
    inst.set("omegaRight", old[1])
    inst.fmu.doStep(0.0, t_set)
    inst.set("omegaLeft", new[0])
    inst.set("omegaRight", new[1])
    inst.fmu.doStep(t_set, h - t_set)
    reference = np.array(inst.get(*OUTPUTS))
    inst.close()
    scale = np.maximum(np.abs(reference), 1.0)
    assert np.all(np.abs(switched - reference) < 1e-5 * scale), (switched, reference)


@pytest.mark.parametrize("illegal", ["not required", "parameter", "fmi3DoStep",
                                     "fmi3GetFMUState", "fmi3SetFloat64 of an output"])
def test_a_refused_call_in_the_callback_is_an_error_and_the_instance_stays_usable(illegal):
    from fmpy.fmi1 import FMICallException
    holder = {"counts": []}

    def body(t):
        if len(holder["times"]) != 1:
            return
        inst = holder["inst"]
        before = len(inst.lines)
        try:
            if illegal == "not required":
                inst.get("v")
            elif illegal == "parameter":
                inst.fmu.setFloat64([inst.vr["mu"]], [0.5])
            elif illegal == "fmi3DoStep":
                inst.fmu.doStep(t, 0.01)
            elif illegal == "fmi3GetFMUState":
                inst.fmu.getFMUState()
            else:
                inst.fmu.setFloat64([inst.vr["u"]], [1.0])
        finally:
            holder["counts"].append(inst.lines[before:])

    callback = callback_type()(recorder(holder, body))
    inst = Instance("TrackedVehicle", callback, ["omegaLeft", "u"], TURN)
    holder["inst"] = inst
    try:
        inst.set("omegaLeft", 30.0)
        with pytest.raises(FMICallException) as refused:
            inst.fmu.doStep(0.0, 1.0)
        assert refused.value.status == 3  # fmi3Error
        assert len(holder["errors"]) == 1, holder
        (lines,) = holder["counts"]
        assert len(lines) == 1 and lines[0][0] == 3, lines
        expected = {"not required": ["fmi3GetFloat64", str(inst.vr["v"]), "v"],
                    "parameter": ["fmi3SetFloat64", "mu"],
                    "fmi3DoStep": ["fmi3DoStep", "Intermediate Update Mode"],
                    "fmi3GetFMUState": ["fmi3GetFMUState", "Intermediate Update Mode"],
                    "fmi3SetFloat64 of an output": ["fmi3SetFloat64", "u"]}[illegal]
        for word in expected:
            assert word in lines[0][1], (word, lines)
        # After the error the instance is in Error (section 2.2.3): reset gives a fresh one.
        (t_stop,) = inst.fmu.getFloat64([inst.vr["time"]])
        assert t_stop == holder["times"][0]
        inst.fmu.reset()
        inst.fmu.enterInitializationMode()
        inst.fmu.exitInitializationMode()
        inst.fmu.doStep(0.0, 0.5)
        assert all(math.isfinite(x) for x in inst.get(*OUTPUTS))
    finally:
        inst.close()


def test_required_variables_must_have_intermediate_update():
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave
    path = fmi3_path("TrackedVehicle")
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(path)
    lines = []
    callback = callback_type()(lambda *args: None)
    try:
        for name in ("mu", "nSections"):
            lines.clear()
            fmu = FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzipped,
                            modelIdentifier="TrackedVehicle", instanceName="required")
            with pytest.raises(Exception):
                fmu.instantiate(logMessage=lambda env, s, c, m: lines.append(m.decode()),
                                intermediateUpdate=callback,
                                requiredIntermediateVariables=[vr["omegaLeft"], vr[name]])
            assert len(lines) == 1, lines
            assert "requiredIntermediateVariables" in lines[0] and name in lines[0], lines
            assert str(vr[name]) in lines[0], lines
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)


def test_a_step_that_fails_after_intermediate_points_stops_at_the_last():
    from fmpy.fmi1 import FMICallException
    holder = {}
    callback = callback_type()(recorder(holder, lambda t: None))
    # The most sections make the work bound the smallest (a few thousand steps); 10^4 s of
    # turning needs more (the heading's change per step bounds the step).
    inst = Instance("TrackedVehicle", callback, ["u"], dict(TURN, nSections=1000), logging=True)
    try:
        inst.set("omegaLeft", 30.0)
        inst.set("omegaRight", 14.0)
        with pytest.raises(FMICallException) as failed:
            inst.fmu.doStep(0.0, 1e4)
        assert failed.value.status == 2  # fmi3Discard
        times = holder["times"]
        assert len(times) > 100
        (t_stop,) = inst.fmu.getFloat64([inst.vr["time"]])
        assert t_stop == times[-1]
        assert any("failed after the intermediate update" in m for _, m in inst.lines), inst.lines
        # The host goes on from the last successful time.
        inst.fmu.doStep(t_stop, 0.01)
        (t_next,) = inst.fmu.getFloat64([inst.vr["time"]])
        assert t_next == t_stop + 0.01
        assert all(math.isfinite(x) for x in inst.get(*OUTPUTS))
    finally:
        inst.close()

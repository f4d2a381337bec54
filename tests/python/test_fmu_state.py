"""FMU state through fmpy on the built FMU (FMI 2.0.4, section 2.1.8): flags, save/restore and
repeat bit-identical, a state serialized here continued bit-identically in another process, a
discarded step rolled back, and bad bytes refused with one log line."""

import json
import subprocess
import sys
import textwrap
from ctypes import byref, c_size_t, create_string_buffer

import pytest

from conftest import Captured, vr

OUTPUTS = ["X", "Y", "psi", "u", "v", "r", "latac", "longac", "FxLeft", "FyRight",
           "sprocketTorqueLeft", "slidingPower"]


def instance(md, unzipped, init=True, inputs=(8.45, 5.0)):
    from fmpy.fmi2 import FMU2Slave

    log = Captured("state")
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipped),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=log.name)
    fmu.instantiate(callbacks=log.callbacks)
    if init:
        fmu.setupExperiment(tolerance=1e-6, startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr(md, "omegaLeft"), vr(md, "omegaRight")], list(inputs))
        fmu.exitInitializationMode()
    return fmu, log


def run(fmu, md, t, n, h, inputs):
    """n steps of h from t with inputs(k); every output's value after each step."""
    vrs = [vr(md, o) for o in OUTPUTS]
    rows = []
    for k in range(n):
        fmu.setReal([vr(md, "omegaLeft"), vr(md, "omegaRight")], list(inputs(k)))
        fmu.doStep(t, h)
        t += h
        rows.append(fmu.getReal(vrs))
    return t, rows


def status_of(fn, *args):
    from fmpy.fmi1 import FMICallException

    try:
        r = fn(*args)
        return 0 if r is None else r
    except FMICallException as e:
        return e.status


def varying(k):
    return (8.0 + 0.02 * k, 5.0 - 0.01 * k)


def test_capability_flags_say_fmu_state(md):
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate


def test_restore_and_repeat_is_bit_identical(md, unzipped):
    fmu, log = instance(md, unzipped)
    t, _ = run(fmu, md, 0.0, 50, 0.01, varying)
    state = fmu.getFMUstate()
    _, first = run(fmu, md, t, 50, 0.01, lambda k: varying(k + 50))
    fmu.setReal([vr(md, "mu")], [0.4])
    fmu.setFMUstate(state)
    assert fmu.getReal([vr(md, "mu")]) == [0.9]
    _, again = run(fmu, md, t, 50, 0.01, lambda k: varying(k + 50))
    assert first == again
    fmu.freeFMUstate(state)
    assert log.take() == []
    fmu.terminate()
    fmu.freeInstance()


CONTINUE = textwrap.dedent("""
    import json, sys
    from fmpy.fmi2 import FMU2Slave
    args = json.loads(sys.argv[1])
    fmu = FMU2Slave(guid=args["guid"], unzipDirectory=args["dir"],
                    modelIdentifier="TrackedVehicle", instanceName="other-process")
    fmu.instantiate()
    state = fmu.deSerializeFMUstate(bytes.fromhex(args["state"]))
    fmu.setFMUstate(state)
    fmu.freeFMUstate(state)
    t, rows = args["t"], []
    for k in range(args["n"]):
        fmu.setReal([0, 1], [8.0 + 0.02 * (k + 50), 5.0 - 0.01 * (k + 50)])
        fmu.doStep(t, 0.01)
        t += 0.01
        rows.append([x.hex() for x in fmu.getReal(args["vrs"])])
    fmu.terminate()
    fmu.freeInstance()
    print(json.dumps(rows))
""")


def test_serialized_state_continues_bit_identically_in_another_process(md, unzipped):
    assert vr(md, "omegaLeft") == 0 and vr(md, "omegaRight") == 1  # as the script assumes
    fmu, log = instance(md, unzipped)
    t, _ = run(fmu, md, 0.0, 50, 0.01, varying)
    state = fmu.getFMUstate()
    blob = fmu.serializeFMUstate(state)
    assert blob[:8] == b"RSFMI2ST"
    _, here = run(fmu, md, t, 60, 0.01, lambda k: varying(k + 50))
    args = {"guid": md.guid, "dir": str(unzipped), "state": bytes(blob).hex(), "t": t, "n": 60,
            "vrs": [vr(md, o) for o in OUTPUTS]}
    out = subprocess.run([sys.executable, "-c", CONTINUE, json.dumps(args)], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    there = [[float.fromhex(x) for x in row] for row in json.loads(out.stdout)]
    assert there == here
    fmu.freeFMUstate(state)
    fmu.terminate()
    fmu.freeInstance()


def test_a_discarded_step_is_rolled_back(md, unzipped):
    """fmi2Discard leaves the instance in stepFailed; a master restores the state it saved and
    goes on with a smaller step, and that equals a run that never tried the big one."""
    def started():
        fmu, log = instance(md, unzipped, init=False)
        fmu.setReal([vr(md, "u")], [3.0])
        fmu.setupExperiment(tolerance=1e-6, startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr(md, "omegaLeft"), vr(md, "omegaRight")], [1000.0, -1000.0])
        fmu.exitInitializationMode()
        return fmu, log

    fmu, log = started()
    state = fmu.getFMUstate()
    assert status_of(fmu.doStep, 0.0, 1e300) == 2  # fmi2Discard
    assert [s for s, _, _ in log.take()] == [2]
    assert status_of(fmu.doStep, 0.0, 0.01) == 3  # stepFailed: no step without a restore
    log.take()
    fmu.setFMUstate(state)
    assert fmu.getRealStatus(2) == 0.0  # fmi2LastSuccessfulTime
    _, after = run(fmu, md, 0.0, 5, 0.01, lambda k: (1000.0, -1000.0))
    fresh, _ = started()
    _, expected = run(fresh, md, 0.0, 5, 0.01, lambda k: (1000.0, -1000.0))
    assert after == expected
    fmu.freeFMUstate(state)
    for f in (fmu, fresh):
        f.terminate()
        f.freeInstance()


@pytest.mark.parametrize("case", ["empty", "truncated", "flipped", "foreign", "trailing"])
def test_bad_bytes_are_one_error_and_change_nothing(md, unzipped, case):
    from fmpy.fmi2 import fmi2FMUstate

    fmu, log = instance(md, unzipped)
    run(fmu, md, 0.0, 10, 0.01, varying)
    state = fmu.getFMUstate()
    blob = bytes(fmu.serializeFMUstate(state))
    before = fmu.getReal([vr(md, o) for o in OUTPUTS])
    bad = {
        "empty": b"",
        "truncated": blob[:-1],
        "flipped": blob[:40] + bytes([blob[40] ^ 0x10]) + blob[41:],
        "foreign": b"\x89PNG\r\n\x1a\n" + blob[8:],
        "trailing": blob + b"\x01",
    }[case]
    target = fmi2FMUstate()
    buffer = create_string_buffer(bad, size=max(len(bad), 1))
    status = status_of(fmu.fmi2DeSerializeFMUstate, fmu.component, buffer, c_size_t(len(bad)),
                       byref(target))
    assert status == 3  # fmi2Error
    lines = log.take()
    assert len(lines) == 1 and lines[0][0] == 3 and "fmi2DeSerializeFMUstate" in lines[0][2], lines
    assert not target.value  # no state made
    assert fmu.getReal([vr(md, o) for o in OUTPUTS]) == before
    fmu.setFMUstate(state)  # a good state brings the instance back from `error`
    fmu.doStep(0.1, 0.01)
    fmu.freeFMUstate(state)
    fmu.terminate()
    fmu.freeInstance()

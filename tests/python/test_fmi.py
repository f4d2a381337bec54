"""The TrackedVehicle FMU as an FMI 2.0 Co-Simulation FMU: validity, behaviour through fmpy,
and each misuse giving an error and exactly one log line."""

import math
import os
import re
import shutil
import subprocess
import sys
import zipfile
from ctypes import POINTER, byref, c_double, c_int, c_uint
from pathlib import Path

import pytest

from conftest import ROOT, Captured, fmi2_functions, fmi3_functions, vr

VENV_BIN = Path(sys.executable).parent


def slave(md, unzipped, guid=None, logging_on=False):
    from fmpy.fmi2 import FMU2Slave

    cap = Captured("misuse")
    fmu = FMU2Slave(guid=guid or md.guid, unzipDirectory=str(unzipped),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=cap.name)
    fmu.instantiate(callbacks=cap.callbacks, loggingOn=logging_on)
    return fmu, cap


def initialised(md, unzipped, start=None, inputs=(0.0, 0.0)):
    fmu, cap = slave(md, unzipped)
    for name, value in (start or {}).items():
        fmu.setReal([vr(md, name)], [value])
    fmu.setupExperiment(tolerance=1e-6, startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([vr(md, "omegaLeft"), vr(md, "omegaRight")], list(inputs))
    fmu.exitInitializationMode()
    return fmu, cap


# -- validity -------------------------------------------------------------------------------

def test_fmpy_validate_finds_no_problem(fmu_path):
    from fmpy.validation import validate_fmu

    assert validate_fmu(fmu_path) == []


def test_fmutool_check_passes(fmu_path):
    exe = VENV_BIN / "fmutool"
    if not exe.exists():
        exe = shutil.which("fmutool")
    assert exe, "fmutool (fmu-manipulation-toolbox) is not installed"
    p = subprocess.run([str(exe), "-input", fmu_path, "-check"], capture_output=True, text=True)
    out = p.stdout + p.stderr
    assert p.returncode == 0, out
    assert "compliant with FMI-2.0" in out, out
    assert "No semantic error" in out, out
    assert "ERROR" not in out, out


def test_archive_layout(fmu_path):
    with zipfile.ZipFile(fmu_path) as z:
        names = z.namelist()
        assert names == sorted(names)
        assert {"modelDescription.xml", "binaries/linux64/TrackedVehicle.so",
                "documentation/index.html"} <= set(names)
        # One timestamp for every member: SOURCE_DATE_EPOCH's, as generationDateAndTime says (ZIP
        # holds even seconds from 1980 on).
        md = z.read("modelDescription.xml").decode()
        date = re.search(r'generationDateAndTime="([^"]+)"', md).group(1)
        y, mo, d, h, mi, sec = (int(x) for x in re.split(r"[-T:Z]", date)[:6])
        want = (1980, 1, 1, 0, 0, 0) if y < 1980 else (y, mo, d, h, mi, sec - sec % 2)
        assert all(i.date_time == want for i in z.infolist()), (want, date)
        # Deflated: the library is what makes an .fmu large.
        lib = z.getinfo("binaries/linux64/TrackedVehicle.so")
        assert lib.compress_type == zipfile.ZIP_DEFLATED and lib.compress_size < lib.file_size / 2
        doc = z.read("documentation/index.html").decode()
        assert "Purdy" in doc and "<code>sprocketTorqueLeft</code>" in doc
    # The documentation lists every declared bound (min, max, nominal) as modelDescription does.
    from fmpy import read_model_description

    assert "<th>Min</th><th>Max</th><th>Nominal</th>" in doc
    for v in read_model_description(fmu_path).modelVariables:
        row = next(line for line in doc.splitlines() if f"<tr><td><code>{v.name}</code>" in line)
        for bound in (v.min, v.max, v.nominal):
            if bound is not None:
                assert f"<td>{bound}</td>" in row, (v.name, bound, row)


def test_model_description_matches_spec(md):
    cs = md.coSimulation
    assert md.fmiVersion == "2.0" and cs.modelIdentifier == "TrackedVehicle"
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canInterpolateInputs and cs.maxOutputDerivativeOrder == 1
    by = {v.name: v for v in md.modelVariables}
    for s in ["X", "Y", "psi", "u", "v", "r"]:
        assert by[s].causality == "output" and by[s].initial == "exact" and float(by[s].start) == 0
    for i in ["omegaLeft", "omegaRight"]:
        assert by[i].causality == "input" and by[i].unit == "rad/s" and float(by[i].start) == 0
    assert by["mu"].variability == "tunable"
    assert by["mass"].variability == "fixed" and float(by["mass"].start) == 7938
    assert by["nSections"].type == "Integer" and by["weightTransfer"].type == "Boolean"
    assert by["psi"].displayUnit == "deg" and by["latac"].displayUnit == "g"
    assert by["speed"].displayUnit == "km/h" and by["r"].displayUnit == "deg/s"
    assert {c.name for c in md.logCategories} == {"logEvents", "logStatusWarning", "logStatusDiscard",
                                            "logStatusError", "logStatusFatal", "logAll"}
    de = md.defaultExperiment
    assert float(de.stopTime) == 20.0 and float(de.stepSize) == 0.01
    # Direct feedthrough: latac depends on both inputs, slipLeft on omegaLeft only, states on none;
    # the Knowns of <Outputs> are the inputs and (Model Exchange) the continuous states. On a
    # slope gravity acts by the heading, so latac depends on psi too; with the compliant final drive
    # the forces are those at the sprocket-speed states.
    deps = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    assert deps["latac"] == {"omegaLeft", "omegaRight", "psi", "u", "v", "r", "sprocketSpeedLeft",
                             "sprocketSpeedRight"}
    assert deps["slipLeft"] == {"omegaLeft", "u", "r", "sprocketSpeedLeft"}
    assert deps["X"] == {"X"} and deps["speed"] == {"u", "v"}


def test_exported_symbols_are_exactly_the_fmi2_cs_api(md, unzipped):
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm (binutils) is not installed")
    so = unzipped / "binaries" / "linux64" / "TrackedVehicle.so"
    out = subprocess.run([nm, "-D", "--defined-only", str(so)], capture_output=True, text=True,
                         check=True).stdout
    symbols = sorted(line.split()[-1] for line in out.splitlines() if line.strip())
    # The standard's own list (its header), for the interfaces modelDescription.xml declares.
    interfaces = [name for name, declared in (("Co-Simulation", md.coSimulation),
                                              ("Model Exchange", md.modelExchange)) if declared]
    fmi2 = [s for s in symbols if s.startswith("fmi2")]
    assert fmi2 == sorted(fmi2_functions(*interfaces))
    # Besides them the FMI 3.0 API (tests/python/test_fmi3.py), and nothing else.
    assert sorted(set(symbols) - set(fmi2)) == sorted(fmi3_functions())


def test_packing_is_reproducible(fmu_path, tmp_path):
    """The packer writes the same bytes again from the same library and sources."""
    packer = ROOT / "target" / "release" / "pack-fmu"
    if not packer.exists():
        pytest.skip("no target/release/pack-fmu")
    with zipfile.ZipFile(fmu_path) as z:
        md = z.read("modelDescription.xml").decode()
        so = z.read("binaries/linux64/TrackedVehicle.so")
    date = re.search(r'generationDateAndTime="([^"]+)"', md).group(1)
    import datetime as dt

    epoch = int(dt.datetime.strptime(date, "%Y-%m-%dT%H:%M:%SZ")
                .replace(tzinfo=dt.timezone.utc).timestamp())
    lib = tmp_path / "lib.so"
    lib.write_bytes(so)
    subprocess.run([str(packer), str(lib), str(tmp_path / "out"), str(ROOT / "fmu")], check=True,
                   env={**os.environ, "SOURCE_DATE_EPOCH": str(epoch)}, capture_output=True)
    out = tmp_path / "out" / "TrackedVehicle.fmu"
    with zipfile.ZipFile(fmu_path) as z:
        if "binaries/win64/TrackedVehicle.dll" in z.namelist():  # added as scripts/build-fmu does
            (tmp_path / "lib.dll").write_bytes(z.read("binaries/win64/TrackedVehicle.dll"))
            subprocess.run(["python3", str(ROOT / "scripts/fmu-binaries"), "win64",
                            str(tmp_path / "lib.dll"), str(out)], check=True, capture_output=True)
    assert out.read_bytes() == Path(fmu_path).read_bytes()


# -- behaviour ------------------------------------------------------------------------------

def test_simulate_default_experiment(fmu_path):
    from fmpy import simulate_fmu

    r = simulate_fmu(fmu_path, output=["X", "u", "latac", "liftOff"])
    assert r["time"][0] == 0.0 and r["time"][-1] == pytest.approx(20.0)
    assert all(math.isfinite(x) for x in r["u"])


def test_straight_run_is_straight(fmu_path):
    from fmpy import simulate_fmu

    r = simulate_fmu(fmu_path, stop_time=5.0, start_values={"omegaLeft": 10.0, "omegaRight": 10.0},
                     output=["X", "Y", "psi", "u", "r", "slipLeft"])
    assert r["u"][-1] == pytest.approx(3.0, abs=1e-3)  # Rs omega = 0.3 m * 10 rad/s
    assert abs(r["r"][-1]) < 1e-9 and abs(r["Y"][-1]) < 1e-9 and abs(r["psi"][-1]) < 1e-9
    assert r["X"][-1] > 10.0


def test_left_faster_turns_right(fmu_path):
    from fmpy import simulate_fmu

    # steer ratio 1.69 at 1 m/s (eqs. 17-20)
    wn = 1.0 / 0.3
    dw = wn * 0.69 / 2.69
    r = simulate_fmu(fmu_path, stop_time=10.0,
                     start_values={"omegaLeft": wn + dw, "omegaRight": wn - dw},
                     output=["psi", "r", "latac", "turnRadius", "Y"])
    assert r["r"][-1] > 0 and r["psi"][-1] > 0 and r["latac"][-1] > 0
    assert 4.5 < r["turnRadius"][-1] < 6.0  # Fig. 10: just over 5 m
    # and the mirror image turns left
    m = simulate_fmu(fmu_path, stop_time=10.0,
                     start_values={"omegaLeft": wn - dw, "omegaRight": wn + dw},
                     output=["psi", "r", "turnRadius"])
    assert m["r"][-1] == pytest.approx(-r["r"][-1], rel=1e-6)


def test_inputs_reach_direct_feedthrough_outputs_before_the_step(md, unzipped):
    fmu, cap = initialised(md, unzipped, start={"u": 3.0})
    before = fmu.getReal([vr(md, "FxLeft"), vr(md, "latac")])
    fmu.setReal([vr(md, "omegaLeft")], [20.0])
    after = fmu.getReal([vr(md, "FxLeft"), vr(md, "latac")])
    assert after[0] > before[0] + 1000.0
    assert fmu.getReal([vr(md, "u")]) == [3.0]  # states do not move without a step
    fmu.terminate()
    fmu.freeInstance()


def test_mu_is_tunable_between_steps(md, unzipped):
    fmu, cap = initialised(md, unzipped, start={"u": 3.0})
    fmu.doStep(0.0, 0.01)
    f1 = fmu.getReal([vr(md, "FxLeft")])[0]
    fmu.setReal([vr(md, "mu")], [0.45])
    f2 = fmu.getReal([vr(md, "FxLeft")])[0]
    assert f2 == pytest.approx(0.5 * f1, rel=1e-9)
    fmu.doStep(0.01, 0.01)
    fmu.terminate()
    fmu.freeInstance()
    assert cap.take() == []


def test_wrong_guid_fails_instantiation_with_one_line(md, unzipped):
    with pytest.raises(Exception, match="instantiate"):
        slave(md, unzipped, guid="{00000000-0000-0000-0000-000000000000}")


def test_wrong_guid_logs_why(md, unzipped):
    from fmpy.fmi2 import FMU2Slave

    cap = Captured("wrong")
    fmu = FMU2Slave(guid="{not-this-one}", unzipDirectory=str(unzipped),
                    modelIdentifier="TrackedVehicle", instanceName=cap.name)
    with pytest.raises(Exception):
        fmu.instantiate(callbacks=cap.callbacks)
    msgs = cap.take()
    assert len(msgs) == 1 and msgs[0][0] == 3 and "GUID" in msgs[0][2], msgs
    assert md.guid in msgs[0][2]


def test_resource_locations_hosts_send(md, unzipped):
    """Every form of fmuResourceLocation instantiates (the FMU needs no resources)."""
    from fmpy.fmi2 import FMU2Slave

    res = Path(unzipped) / "resources"
    for loc in [res.as_uri(), "file:////" + str(res).lstrip("/"), "file:" + str(res),
                "file:///no%20such%20folder", None]:
        cap = Captured("loc")
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipped),
                        modelIdentifier="TrackedVehicle", instanceName=cap.name)
        c = fmu.fmi2Instantiate(cap.name.encode(), 1, md.guid.encode(), None if loc is None else loc.encode(),
                                byref(cap.callbacks), 0, 0)
        assert c, loc
        fmu.component = c
        fmu.freeInstance()
        assert cap.take() == []


# -- misuse: an error and exactly one log line each -----------------------------------------

def _status(fn, *args):
    from fmpy.fmi1 import FMICallException

    try:
        r = fn(*args)
        return 0 if r is None else r
    except FMICallException as e:
        return e.status


MISUSE = {
    "doStep before initialisation": (
        "fresh", lambda f, md: f.doStep(0.0, 0.1), "fmi2DoStep", "instantiated"),
    "getReal before initialisation": (
        "fresh", lambda f, md: f.getReal([vr(md, "u")]), "fmi2GetReal", "instantiated"),
    "set an output": (
        "init", lambda f, md: f.setReal([vr(md, "FxLeft")], [1.0]), "fmi2SetReal", "FxLeft"),
    "set a fixed parameter after initialisation": (
        "init", lambda f, md: f.setReal([vr(md, "mass")], [5000.0]), "fmi2SetReal", "mass"),
    "set a state after initialisation": (
        "init", lambda f, md: f.setReal([vr(md, "u")], [1.0]), "fmi2SetReal", "u"),
    "unknown value reference": (
        "init", lambda f, md: f.setReal([12345], [1.0]), "fmi2SetReal", "12345"),
    "non-finite input": (
        "init", lambda f, md: f.setReal([vr(md, "omegaLeft")], [float("nan")]), "fmi2SetReal",
        "omegaLeft"),
    "infinite mu": (
        "init", lambda f, md: f.setReal([vr(md, "mu")], [float("inf")]), "fmi2SetReal", "mu"),
    "invalid parameter value": (
        "fresh", lambda f, md: f.setReal([vr(md, "contactLength")], [-2.0]), "fmi2SetReal",
        "contactLength"),
    "negative nSections": (
        "fresh", lambda f, md: f.setInteger([vr(md, "nSections")], [-1]), "fmi2SetInteger",
        "nSections"),
    "wrong communication point": (
        "init", lambda f, md: f.doStep(1.0, 0.1), "fmi2DoStep", "currentCommunicationPoint"),
    "zero step size": (
        "init", lambda f, md: f.doStep(0.0, 0.0), "fmi2DoStep", "communicationStepSize"),
    "unknown log category": (
        "init", lambda f, md: f.setDebugLogging(True, ["logEverything"]), "fmi2SetDebugLogging",
        "logEverything"),
    "FMU state pointer NULL": (
        "init", lambda f, md: f.fmi2GetFMUstate(f.component, None), "fmi2GetFMUstate", "NULL"),
    "cancel a synchronous step": (
        "init", lambda f, md: f.fmi2CancelStep(f.component), "fmi2CancelStep", "stepComplete"),
    "input derivative of order 0": (
        "init", lambda f, md: f.fmi2SetRealInputDerivatives(
            f.component, (c_uint * 1)(vr(md, "omegaLeft")), 1, (c_int * 1)(0), (c_double * 1)(1.0)),
        "fmi2SetRealInputDerivatives", "order 0"),
    "NULL value array with nvr > 0": (
        "init", lambda f, md: f.fmi2GetReal(f.component, (c_uint * 1)(0), 1, None), "fmi2GetReal",
        "NULL"),
    "terminate twice": (
        "init", lambda f, md: (f.terminate(), f.terminate()), "fmi2Terminate", "terminated"),
    "exit initialisation twice": (
        "init", lambda f, md: f.exitInitializationMode(), "fmi2ExitInitializationMode",
        "stepComplete"),
    "a % in the message is not a format": (
        "init", lambda f, md: f.setDebugLogging(True, ["%s%n%s"]), "fmi2SetDebugLogging", "%s%n%s"),
}


@pytest.mark.parametrize("case", sorted(MISUSE))
def test_misuse_is_an_error_with_one_log_line(md, unzipped, case):
    where, call, function, detail = MISUSE[case]
    fmu, cap = slave(md, unzipped) if where == "fresh" else initialised(md, unzipped)
    cap.take()
    status = _status(call, fmu, md)
    msgs = cap.take()
    assert status == 3, (case, status, msgs)  # fmi2Error
    assert len(msgs) == 1, msgs
    st, category, text = msgs[0]
    assert st == 3 and category == "logStatusError"
    assert function in text and detail in text, text
    # the instance is in the error state now; fmi2Reset makes it usable again
    assert fmu.fmi2Reset(fmu.component) == 0
    fmu.freeInstance()


def test_free_instance_tolerates_null(md, unzipped):
    fmu, cap = slave(md, unzipped)
    fmu.fmi2FreeInstance(None)
    fmu.freeInstance()


def test_debug_logging_traces_calls_and_errors_always_reach_the_logger(md, unzipped):
    fmu, cap = slave(md, unzipped, logging_on=True)
    fmu.setupExperiment(startTime=0.0)
    msgs = cap.take()
    assert any(m[1] == "logAll" and m[2].startswith("fmi2SetupExperiment(") for m in msgs), msgs
    fmu.setDebugLogging(False, [])
    fmu.enterInitializationMode()
    assert cap.take() == []
    assert _status(fmu.setReal, [54321], [1.0]) == 3
    assert len(cap.take()) == 1
    fmu.freeInstance()


@pytest.mark.parametrize("sections", ["none", "most"])
def test_do_step_bounds_its_work(md, unzipped, sections):
    """A step the integrator cannot finish ends in fmi2Discard after a bounded number of step
    attempts (src/fmus/tracked_vehicle/mod.rs `max_steps`: about 0.15 s of work on this machine),
    keeps the last good state, and says in one line why and what to change."""
    import re
    import time

    n_sections = 0 if sections == "none" else int(
        next(v.max for v in md.modelVariables if v.name == "nSections"))
    fmu, cap = slave(md, unzipped)
    fmu.setInteger([vr(md, "nSections")], [n_sections])
    fmu.setReal([vr(md, "u")], [3.0])
    fmu.setupExperiment(tolerance=1e-6, startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([vr(md, "omegaLeft"), vr(md, "omegaRight")], [1000.0, -1000.0])
    fmu.exitInitializationMode()
    t0 = time.perf_counter()
    status = _status(fmu.doStep, 0.0, 1e300)
    elapsed = time.perf_counter() - t0
    # A hang guard, not a speed target (the machine is shared): the bound is the step count.
    assert status == 2 and elapsed < 30.0, (status, elapsed)
    msgs = cap.take()
    assert len(msgs) == 1 and msgs[0][0] == 2 and msgs[0][1] == "logStatusDiscard", msgs
    budget = re.search(r"more than (\d+) steps", msgs[0][2])
    assert budget and 20 <= int(budget.group(1)) <= 10**7, msgs
    assert "take shorter communication steps" in msgs[0][2], msgs
    if n_sections:
        # Fewer attempts for costlier ones (the continuous limit's bound is over 10^5), and
        # fewer sections are advised.
        assert int(budget.group(1)) < 10**4, msgs
        assert f"fewer sections (nSections = {n_sections}" in msgs[0][2], msgs
    assert fmu.getRealStatus(2) == 0.0  # fmi2LastSuccessfulTime
    assert fmu.getReal([vr(md, "u")]) == [3.0]
    assert fmu.getBooleanStatus(3)  # fmi2Terminated: the FMU cannot go on
    fmu.terminate()
    fmu.freeInstance()

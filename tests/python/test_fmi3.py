"""The FMI 3.0 FMUs (target/fmu/fmi3/<Model>.fmu) through fmpy: validation, layout and exports,
Co-Simulation and Model Exchange agreeing with FMI 2.0 Co-Simulation on a varied-input
manoeuvre (turns, and for TrackedVehicle a lift-off), lift-off events located by the importer,
and bad input refused with fmi3Error and one log line."""

import shutil
import subprocess
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

from conftest import ROOT, built, fmi3_functions

MODELS = ["TrackedVehicle", "TrackedVehicleTorque", "Drivetrain", "DrivetrainTorque"]

# Per model: start values and the inputs as steps, (time, value per input) rows; the same signal
# reaches CS (held over each communication step) and ME (a time event at each step).
MANOEUVRES = {
    # Right turn, left turn, straight; mu H / C > 1 (cgHeight 2 m) so the inner track lifts off.
    "TrackedVehicle": ({"u": 6.0, "cgHeight": 2.0}, ["omegaLeft", "omegaRight"],
                       [(0, 20, 20), (1, 30, 14), (4, 14, 30), (7, 20, 20)]),
    "TrackedVehicleTorque": ({"u": 3.0, "omegaLeft": 10.0, "omegaRight": 10.0},
                             ["driveTorqueLeft", "driveTorqueRight"],
                             [(0, 2000, 2000), (1, 20000, -5000), (4, -5000, 20000),
                              (7, 1500, 1500)]),
    "Drivetrain": ({}, ["speedCommand", "steerRatio", "loadTorqueLeft", "loadTorqueRight"],
                   [(0, 4, 1, 500, 500), (1, 5, 1.6, 1500, -500), (4, 3, 0.6, -500, 1500),
                    (7, 4, 1, 0, 0)]),
    "DrivetrainTorque": ({}, ["speedCommand", "steerRatio", "sprocketSpeedLeft",
                              "sprocketSpeedRight"],
                         [(0, 4, 1, 10, 10), (1, 5, 1.6, 14, 8), (4, 3, 0.6, 8, 14),
                          (7, 4, 1, 12, 12)]),
}
STOP = 10.0


def fmi3_path(model):
    """target/fmu/fmi3/<model>.fmu (beside the FMI 2.0 FMU; scripts/build-fmu writes both)."""
    fmi2 = Path(built(model))
    return str(fmi2.parent / "fmi3" / f"{model}.fmu")


def input_signal(names, rows):
    """fmpy's input array: a step at each row's time (the time repeated)."""
    dtype = [("time", float)] + [(n, float) for n in names]
    points = []
    for i, row in enumerate(rows):
        if i > 0:
            points.append((row[0],) + tuple(rows[i - 1][1:]))
        points.append(tuple(row))
    points.append((STOP,) + tuple(rows[-1][1:]))
    return np.array(points, dtype=dtype)


def states(model):
    """The continuous states: continuous outputs and locals with initial="exact"."""
    from fmpy import read_model_description
    md = read_model_description(fmi3_path(model))
    return [v.name for v in md.modelVariables if v.causality in ("output", "local")
            and v.variability == "continuous" and v.initial == "exact"]


def run(model, path, fmi_type, **kw):
    from fmpy import simulate_fmu
    start, names, rows = MANOEUVRES[model]
    start = dict(start, **kw.pop("extra_start", {}))
    return simulate_fmu(path, fmi_type=fmi_type, stop_time=STOP, start_values=start,
                        input=input_signal(names, rows), **kw)


@pytest.fixture(scope="module", params=MODELS)
def runs(request):
    """One model's manoeuvre through FMI 2.0 CS, FMI 3.0 CS (both with a tight integrator
    tolerance inside the FMU) and FMI 3.0 ME (fmpy's CVode at rtol 1e-9, 1 ms output grid)."""
    model = request.param
    out = states(model)
    tight = {"extra_start": {"relativeTolerance": 1e-11}, "output_interval": 0.01, "output": out}
    cs2 = run(model, built(model), "CoSimulation", **tight)
    cs3 = run(model, fmi3_path(model), "CoSimulation", **tight)
    me3 = run(model, fmi3_path(model), "ModelExchange", relative_tolerance=1e-9,
              output_interval=0.001, output=out)
    return model, out, cs2, cs3, me3


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_validation_is_clean(model):
    from fmpy.validation import validate_fmu
    assert validate_fmu(fmi3_path(model)) == []


@pytest.mark.parametrize("model", MODELS)
def test_model_description_is_fmi3_from_the_same_table(model):
    from fmpy import read_model_description
    md2 = read_model_description(built(model))
    md3 = read_model_description(fmi3_path(model))
    assert md3.fmiVersion == "3.0" and md3.instantiationToken == md2.guid
    assert md3.coSimulation is not None and md3.modelExchange is not None
    with zipfile.ZipFile(fmi3_path(model)) as z:
        root = ElementTree.fromstring(z.read("modelDescription.xml"))
    for element in ("CoSimulation", "ModelExchange"):
        flags = root.find(element).attrib
        for flag in ("canGetAndSetFMUState", "canSerializeFMUState",
                     "providesDirectionalDerivatives", "providesAdjointDerivatives"):
            assert flags[flag] == "true", (element, flag)
    cs = root.find("CoSimulation").attrib
    for flag in ("hasEventMode", "mightReturnEarlyFromDoStep",
                 "canReturnEarlyAfterIntermediateUpdate"):
        assert cs[flag] == "false", flag
    assert cs["providesIntermediateUpdate"] == "true"
    # Every FMI 2.0 variable, with its value reference, causality, unit and display unit.
    by_name = {v.name: v for v in md3.modelVariables}
    for v in md2.modelVariables:
        w = by_name[v.name]
        assert (w.valueReference, w.causality, w.variability) == \
            (v.valueReference, v.causality, v.variability), v.name
        assert (w.unit, w.displayUnit) == (v.unit, v.displayUnit), v.name
        assert w.type == {"Real": "Float64", "Integer": "Int32"}.get(v.type, v.type), v.name
    # The same outputs with the same dependencies (FMI 2.0 indices, FMI 3.0 value references).
    deps2 = {u.variable.name: {d.name for d in u.dependencies} for u in md2.outputs}
    deps3 = {u.variable.name: {d.name for d in u.dependencies} for u in md3.outputs}
    assert deps3 == deps2
    assert len(md3.derivatives) == len(md2.derivatives) == len(states(model))
    assert len(md3.eventIndicators) == md2.numberOfEventIndicators


@pytest.mark.parametrize("model", MODELS)
def test_archive_has_the_fmi3_platform_folders(model):
    with zipfile.ZipFile(fmi3_path(model)) as z:
        names = set(z.namelist())
    with zipfile.ZipFile(built(model)) as z:
        fmi2 = set(z.namelist())
    assert f"binaries/x86_64-linux/{model}.so" in names
    assert "documentation/index.html" in names and "modelDescription.xml" in names
    assert not any(n.startswith("binaries/linux64") for n in names)
    if f"binaries/win64/{model}.dll" in fmi2:  # the full build: every platform
        assert f"binaries/x86_64-windows/{model}.dll" in names
        assert f"binaries/aarch64-linux/{model}.so" in names


def test_the_library_exports_exactly_the_fmi3_api(tmp_path):
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm (binutils) is not installed")
    with zipfile.ZipFile(fmi3_path("TrackedVehicle")) as z:
        so = z.extract("binaries/x86_64-linux/TrackedVehicle.so", tmp_path)
    out = subprocess.run([nm, "-D", "--defined-only", so], capture_output=True, text=True,
                         check=True).stdout
    symbols = sorted(line.split()[-1] for line in out.splitlines() if line.strip())
    assert [s for s in symbols if s.startswith("fmi3")] == sorted(fmi3_functions())
    assert all(s.startswith(("fmi2", "fmi3")) for s in symbols), symbols


def test_cs_and_me_agree_with_fmi2_cs(runs):
    model, out, cs2, cs3, me3 = runs
    for name in out:
        scale = max(1e-3, float(np.abs(np.asarray(cs2[name])).max()))
        # The same code behind both standards: the same numbers.
        a, b, c = float(cs2[name][-1]), float(cs3[name][-1]), float(me3[name][-1])
        assert abs(b - a) <= 1e-12 * scale, (model, name, b, a)
        # fmpy integrating the FMU itself: the same solution to 1e-6 of the variable's scale.
        assert abs(c - a) <= 1e-6 * scale, (model, name, c, a, scale)
        assert np.all(np.isfinite(me3[name]))
    # The manoeuvre turns both ways (TrackedVehicle and TrackedVehicleTorque: r changes sign).
    if "r" in out:
        r = np.asarray(cs2["r"])
        assert r.max() > 0.05 and r.min() < -0.05


def test_lift_off_events_are_located(tmp_path):
    """fmpy's CVode finds the lift-off (the event indicator, the load before the clamp, through
    zero) and the FMU's lift-off flag switches there; the load there is zero to the importer's
    tolerance."""
    model = "TrackedVehicle"
    names = ["liftOffLeft", "liftOffRight", "eventIndicator0", "eventIndicator1", "FzLeft",
             "FzRight"]
    me = run(model, fmi3_path(model), "ModelExchange", relative_tolerance=1e-9,
             output_interval=0.01, output=names, record_events=True)
    me = np.asarray(me)
    t = me["time"]
    # fmpy records each event twice (before and after the event update), at the same time.
    events = set(t[1:][t[1:] == t[:-1]])
    flips = 0
    for side, z in (("liftOffLeft", "eventIndicator0"), ("liftOffRight", "eventIndicator1")):
        flag = me[side].astype(bool)
        scale = float(np.abs(me[z]).max())
        for i in np.nonzero(flag[1:] != flag[:-1])[0] + 1:
            flips += 1
            # The flag switches at an event, not between two output points, where the
            # indicator is at its zero.
            assert t[i] in events, (side, t[i])
            assert abs(me[z][i]) <= 1e-6 * scale, (side, t[i], me[z][i])
    assert flips >= 4, "the manoeuvre lifts each track off and puts it down again"
    # Co-Simulation sees the same lift-off (its flag, at communication points).
    cs = run(model, built(model), "CoSimulation", output_interval=0.01, output=["liftOffRight"])
    assert np.asarray(cs["liftOffRight"]).any()


def test_bad_input_is_fmi3_error_with_one_log_line():
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave
    path = fmi3_path("TrackedVehicle")
    md = read_model_description(path)
    unzipped = extract(path)
    lines = []

    def log(env, status, category, message):
        lines.append((status, message.decode()))

    fmu = FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzipped,
                    modelIdentifier="TrackedVehicle", instanceName="bad")
    fmu.instantiate(logMessage=log)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    try:
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        cases = [
            (lambda: fmu.setFloat64([vr["latac"]], [1.0]), ["fmi3SetFloat64", "latac", "1.0"]),
            (lambda: fmu.setFloat64([vr["omegaLeft"]], [float("nan")]),
             ["fmi3SetFloat64", "omegaLeft", "NaN"]),
            (lambda: fmu.getFloat64([999]), ["fmi3GetFloat64", "999"]),
            (lambda: fmu.setInt32([vr["nSections"]], [3]), ["fmi3SetInt32", "nSections", "3"]),
            (lambda: fmu.doStep(1.0, 0.01), ["fmi3DoStep", "currentCommunicationPoint", "1.0"]),
        ]
        for call, parts in cases:
            lines.clear()
            with pytest.raises(Exception):
                call()
            assert len(lines) == 1, lines
            status, message = lines[0]
            assert status == 3, lines  # fmi3Error
            for p in parts:
                assert p in message, (p, message)
            fmu.reset()
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
    finally:
        fmu.terminate()
        fmu.freeInstance()
        shutil.rmtree(unzipped, ignore_errors=True)


def test_fmu_binaries_names_fmi3_platform_folders(tmp_path):
    """scripts/fmu-binaries (build-fmu's cross and merge modes): an FMI 2.0 platform name given
    for an FMI 3.0 archive lands in FMI 3.0's folder; an FMI 3.0 name for an FMI 2.0 archive is
    refused."""
    import sys
    src = fmi3_path("TrackedVehicle")
    bare = tmp_path / "TrackedVehicle.fmu"
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(bare, "w") as out:
        for info in z.infolist():
            if not info.filename.startswith("binaries/x86_64-linux"):
                out.writestr(info, z.read(info))
    lib = tmp_path / "lib.so"
    lib.write_bytes(b"\x7fELF a library")
    tool = [sys.executable, str(ROOT / "scripts" / "fmu-binaries")]
    subprocess.run(tool + ["--new", "linux64", str(lib), str(bare)], check=True, capture_output=True)
    with zipfile.ZipFile(bare) as z:
        assert z.read("binaries/x86_64-linux/TrackedVehicle.so") == lib.read_bytes()
        assert not any(n.startswith("binaries/linux64") for n in z.namelist())
    p = subprocess.run(tool + ["aarch64-linux", str(lib), built("TrackedVehicle"),
                               str(tmp_path / "out.fmu")], capture_output=True, text=True)
    assert p.returncode != 0 and "FMI 3.0 platform name" in p.stderr

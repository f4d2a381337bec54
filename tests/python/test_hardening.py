"""Hardening checks on the built FMU (release): the C host under AddressSanitizer, and
fmi2DoStep's work bound at the extremes (every call returns, never NaN)."""

import math
import re
import shutil
import subprocess
import time
import zipfile
from pathlib import Path

import pytest

from conftest import ROOT, Captured, fmi2_headers, vr


@pytest.fixture(scope="module")
def library(tmp_path_factory, fmu_path):
    d = tmp_path_factory.mktemp("hard")
    with zipfile.ZipFile(fmu_path) as z:
        z.extract("binaries/linux64/TrackedVehicle.so", d)
        guid = re.search(r'guid="([^"]+)"', z.read("modelDescription.xml").decode()).group(1)
    return d, d / "binaries/linux64/TrackedVehicle.so", guid


def test_c_host_under_address_sanitizer(library):
    """tests/c/host.c built with -fsanitize=address (the host, and every heap block the FMU
    allocates through malloc, are checked; the Rust library itself is not instrumented: stable
    Rust has no -Zsanitizer)."""
    cc = shutil.which("gcc") or shutil.which("cc")
    headers = fmi2_headers()
    if cc is None or headers is None:
        pytest.skip("needs a C compiler and fmi-sys's headers")
    d, so, guid = library
    exe = d / "host_asan"
    build = subprocess.run([cc, "-fsanitize=address", "-fno-omit-frame-pointer", "-g", "-O1",
                            "-o", str(exe), str(ROOT / "tests/c/host.c"), f"-I{headers}", "-ldl",
                            "-lm"], capture_output=True, text=True)
    if build.returncode != 0 and "asan" in build.stderr.lower():
        pytest.skip("this toolchain has no AddressSanitizer runtime: " + build.stderr[-300:])
    assert build.returncode == 0, build.stderr
    p = subprocess.run([str(exe), str(so), guid], capture_output=True, text=True, timeout=120,
                       env={"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0:exitcode=23",
                            "PATH": "/usr/bin:/bin"})
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-5000:]
    assert "OK: 0 failures" in p.stdout
    assert "AddressSanitizer" not in p.stderr and "LeakSanitizer" not in p.stderr, p.stderr[-5000:]


@pytest.mark.parametrize("omega", [(1000.0, -1000.0), (1000.0, 1000.0), (-1000.0, 200.0)])
@pytest.mark.parametrize("h", [1e-9, 1e-3, 1.0, 100.0, 1e300])
def test_every_step_returns_and_is_never_nan(md, fmu_path, library, omega, h):
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    d, _, _ = library
    log = Captured("extreme")
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(d), modelIdentifier="TrackedVehicle",
                    instanceName=log.name)
    fmu.instantiate(callbacks=log.callbacks)
    fmu.setReal([vr(md, "u")], [3.0])
    fmu.setupExperiment(tolerance=1e-6, startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([vr(md, "omegaLeft"), vr(md, "omegaRight")], list(omega))
    fmu.exitInitializationMode()
    outputs = [v.valueReference for v in md.modelVariables if v.type == "Real"]
    t = 0.0
    for _ in range(3):
        t0 = time.perf_counter()
        try:
            status = fmu.doStep(t, h) or 0
        except FMICallException as e:
            status = e.status
        elapsed = time.perf_counter() - t0
        # A hang guard, not a speed target (the machine is shared): the work of a step is
        # bounded by its step count (test_fmi.py::test_do_step_bounds_its_work).
        assert elapsed < 30.0, (h, omega, elapsed)
        assert status in (0, 2), status  # fmi2OK or fmi2Discard, never an error or worse
        values = fmu.getReal(outputs)
        assert all(math.isfinite(x) for x in values), values
        if status == 2:
            assert [s for s, _, _ in log.take()] == [2]  # the discard says why, in one line
            break
        t += h
    fmu.freeInstance()

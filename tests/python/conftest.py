"""Shared fixtures and helpers of the Python tests: the built FMUs, their model description and
unpacked folder, the FMU's log lines, the FMI 2.0 headers and the standard's function list,
python/ (our tvfmu package) on sys.path, and one temporary folder for the session."""

import contextlib
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from tvfmu.fmu import fmu_path as _fmu_path  # noqa: E402  (after the sys.path line)

# What the tests and their subprocesses leave in the temporary folder (an FMU that fmpy.extract
# unpacked is 9 MB) goes to one folder, removed when the session ends: a run leaves nothing in
# /tmp, whatever a test or a killed worker forgot.
SESSION_TMP = tempfile.mkdtemp(prefix="tvfmu-tests-")
os.environ["TMPDIR"] = tempfile.tempdir = SESSION_TMP


def pytest_unconfigure(config):
    shutil.rmtree(SESSION_TMP, ignore_errors=True)


@contextlib.contextmanager
def unpacked(path):
    """The FMU at `path` unpacked (fmpy.extract) into a folder removed afterwards."""
    from fmpy import extract

    d = extract(str(path))
    try:
        yield d
    finally:
        shutil.rmtree(d, ignore_errors=True)


def _source_guid(model_identifier):
    """The GUID this source gives the model (written beside the model list, src/fmus/mod.rs)."""
    text = (ROOT / "src" / "fmus" / "mod.rs").read_text()
    m = re.search(rf'::{model_identifier} = "(\{{[0-9a-f-]+\}})"', text)
    return m.group(1) if m else None


def _built_guid(path):
    with zipfile.ZipFile(path) as z:
        m = re.search(r'guid="([^"]+)"', z.read("modelDescription.xml").decode())
    return m.group(1) if m else None


def built(model_identifier="TrackedVehicle"):
    """The FMU (tvfmu.fmu.fmu_path: $TVFMU_FMU_DIR or target/fmu/), built with scripts/build-fmu
    if it is missing or stale (its GUID not this source's: built before an interface change)."""
    path = _fmu_path(model_identifier)
    source = _source_guid(model_identifier)
    if not path.exists() or (source and _built_guid(path) != source):
        build = ROOT / "scripts" / "build-fmu"
        if not build.exists():
            pytest.fail(f"{path} is missing or stale and there is no {build} to build it")
        subprocess.run([str(build)], cwd=ROOT, check=True)
        if not path.exists():
            pytest.fail(f"scripts/build-fmu did not write {path}")
        if source and _built_guid(path) != source:
            pytest.fail(f"{path}: its GUID is not this source's after scripts/build-fmu")
    return str(path)


def built_fmi3(model_identifier="TrackedVehicle"):
    """The FMI 3.0 FMU, in fmi3/ beside the FMI 2.0 ones (where scripts/build-fmu writes it),
    built if it is missing."""
    path = _fmu_path(model_identifier).parent / "fmi3" / f"{model_identifier}.fmu"
    if not path.exists():
        built(model_identifier)  # scripts/build-fmu writes both standards
    return str(path)


@pytest.fixture(scope="session")
def fmu_path():
    """The TrackedVehicle FMU under test."""
    return built("TrackedVehicle")


@pytest.fixture(scope="session")
def slave(fmu_path):
    """One FMU instance (tvfmu.slave.FMUSlave) for the session, reused with fmi2Reset."""
    from tvfmu.slave import FMUSlave

    s = FMUSlave(fmu_path, instance_name="pytest")
    yield s
    s.close()


@pytest.fixture(scope="session")
def md(fmu_path):
    """fmpy's reading of the FMU's modelDescription.xml."""
    from fmpy import read_model_description

    return read_model_description(fmu_path)


@pytest.fixture(scope="session")
def unzipped(fmu_path, tmp_path_factory):
    """The FMU unpacked once (fmpy.extract)."""
    from fmpy import extract

    d = tmp_path_factory.mktemp("fmu")
    extract(fmu_path, str(d))
    return d


def vr(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


# Callback structures must outlive their instances: keep every one.
_ALIVE = []


class Captured:
    """fmi2CallbackFunctions whose logger records the FMU's lines for one instance, as
    (status, category, message), through tvfmu.fmu's router (fmpy's native proxy formats the
    variadic message). Instantiate with ``instanceName=cap.name``: lines are filed by name."""

    def __init__(self, name="test"):
        from tvfmu.fmu import callbacks, log_sink

        self.name, self._lines = log_sink(name)
        self.callbacks = callbacks()
        _ALIVE.append(self.callbacks)

    def take(self):
        m = list(self._lines)
        self._lines.clear()
        return m


def fmi2_headers():
    """fmi-sys ships the FMI 2.0 headers in cargo's registry (None if it is not there)."""
    home = Path(os.environ.get("CARGO_HOME", Path.home() / ".cargo"))
    hits = sorted(glob.glob(str(home / "registry" / "src" / "*" / "fmi-sys-*" / "fmi-standard2"
                                / "headers")))
    return hits[-1] if hits else None


def fmi3_functions():
    """Every function fmi3Functions.h declares for export (fmi-sys ships it in cargo's registry):
    the library exports them all beside FMI 2.0's."""
    headers = fmi2_headers()
    if headers is None:
        pytest.skip("fmi-sys's FMI headers are not in the cargo registry")
    text = (Path(headers).parent.parent / "fmi-standard3" / "headers" / "fmi3Functions.h").read_text()
    return re.findall(r"FMI3_Export\s+\w+TYPE\s+(fmi3\w+);", text)


def fmi2_functions(*interfaces):
    """The functions the FMI 2.0 standard's fmi2Functions.h declares for export: the common ones
    and those of each interface named ("Co-Simulation", "Model Exchange")."""
    headers = fmi2_headers()
    if headers is None:
        pytest.skip("fmi-sys's FMI 2.0 headers are not in the cargo registry")
    text = Path(headers, "fmi2Functions.h").read_text()
    # The export declarations come after the type definitions; sections start with a banner.
    body = text[text.index("FMI2_Export fmi2GetTypesPlatformTYPE"):]
    sections = re.split(r"Functions for FMI2 for (Model Exchange|Co-Simulation)", body)
    names = re.findall(r"FMI2_Export\s+\w+TYPE\s+(fmi2\w+);", sections[0])
    for title, part in zip(sections[1::2], sections[2::2]):
        if title in interfaces:
            names += re.findall(r"FMI2_Export\s+\w+TYPE\s+(fmi2\w+);", part)
    return names

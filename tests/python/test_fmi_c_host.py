"""A C host (tests/c/host.c) dlopens the FMU's library, simulates, and misuses the API; under
valgrind memcheck too when it is installed."""

import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest

from conftest import ROOT, fmi2_headers


@pytest.fixture(scope="module")
def host(tmp_path_factory, fmu_path):
    cc = shutil.which("cc") or shutil.which("gcc")
    headers = fmi2_headers()
    if cc is None or headers is None:
        pytest.skip("needs a C compiler and fmi-sys's headers in the cargo registry")
    d = tmp_path_factory.mktemp("chost")
    exe = d / "host"
    subprocess.run([cc, "-O1", "-g", "-Wall", "-Werror", "-o", str(exe), str(ROOT / "tests/c/host.c"),
                    f"-I{headers}", "-ldl", "-lm"], check=True)
    with zipfile.ZipFile(fmu_path) as z:
        z.extract("binaries/linux64/TrackedVehicle.so", d)
        import re

        guid = re.search(r'guid="([^"]+)"', z.read("modelDescription.xml").decode()).group(1)
    return exe, d / "binaries/linux64/TrackedVehicle.so", guid


def test_c_host(host):
    exe, so, guid = host
    p = subprocess.run([str(exe), str(so), guid, "--double-free"], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "OK: 0 failures" in p.stdout


def test_c_host_under_valgrind(host):
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind is not installed")
    exe, so, guid = host
    p = subprocess.run([valgrind, "--error-exitcode=9", "--leak-check=full",
                        "--errors-for-leak-kinds=definite", str(exe), str(so), guid],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-5000:]

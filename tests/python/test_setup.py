"""scripts/setup on this (prepared) machine calls no package manager, and where it would have to
install and cannot, it fails with the exact command to run. apt-get, sudo and id are stubs on
PATH that record their calls."""

import glob
import os
import shutil
import stat
import subprocess

import pytest

from conftest import ROOT

SETUP = ROOT / "scripts" / "setup"


def stub(folder, name, body):
    path = folder / name
    path.write_text("#!/bin/sh\n" + f'echo "{name} $*" >> "{folder}/calls"\n' + body + "\n")
    path.chmod(path.stat().st_mode | stat.S_IXUSR)


def run_setup(tmp_path, *args, **env):
    e = {**os.environ, "PATH": f"{tmp_path}:{os.environ['PATH']}", **env}
    p = subprocess.run(["bash", str(SETUP), *args], capture_output=True, text=True, env=e, timeout=600)
    calls = (tmp_path / "calls").read_text().splitlines() if (tmp_path / "calls").exists() else []
    return p, calls


@pytest.fixture
def stubs(tmp_path):
    stub(tmp_path, "apt-get", 'echo "E: Could not get lock /var/lib/dpkg/lock-frontend" >&2; exit 100')
    stub(tmp_path, "apt", "exit 100")
    stub(tmp_path, "sudo", "exit 1")  # a sudo that wants a password
    return tmp_path


def test_a_prepared_machine_calls_no_apt(stubs):
    p, calls = run_setup(stubs)
    assert p.returncode == 0, p.stderr
    assert [c for c in calls if c.split()[0] in ("apt-get", "apt", "sudo")] == [], calls
    assert p.stdout == "" and p.stderr == ""  # quiet on success


def test_a_missing_libclang_with_apt_locked_says_what_to_run(stubs, tmp_path):
    empty = tmp_path / "no-libclang"
    empty.mkdir()
    p, calls = run_setup(stubs, LIBCLANG_PATH=str(empty))
    assert p.returncode != 0
    assert any(c.startswith("apt-get install") for c in calls), calls
    assert "apt-get install -y libclang-dev" in p.stderr, p.stderr
    assert "Could not get lock" in p.stderr, p.stderr  # apt's own reason, shown
    assert "Traceback" not in p.stderr


def test_a_missing_libclang_as_a_user_says_what_to_run_and_calls_no_apt(stubs, tmp_path):
    stub(stubs, "id", '[ "$1" = "-u" ] && echo 1000 || exec /usr/bin/id "$@"')
    empty = tmp_path / "no-libclang"
    empty.mkdir()
    p, calls = run_setup(stubs, LIBCLANG_PATH=str(empty))
    assert p.returncode != 0
    assert not any(c.startswith("apt-get") for c in calls), calls
    assert "sudo apt-get install -y libclang-dev" in p.stderr, p.stderr


def test_libclang_path_naming_the_library_is_enough(stubs):
    libs = sorted(glob.glob("/usr/lib/llvm-*/lib/libclang*.so*") + glob.glob("/usr/lib/*/libclang*.so*"))
    lib = next((p for p in libs if "cpp" not in os.path.basename(p)), None)
    if lib is None:
        pytest.skip("no libclang on this machine")
    p, calls = run_setup(stubs, LIBCLANG_PATH=lib)
    assert p.returncode == 0, p.stderr
    assert not any(c.split()[0] in ("apt-get", "sudo") for c in calls), calls


def test_bench_tools_are_installed_only_when_missing(stubs):
    # scripts/bench calls setup --bench: cmake (SUNDIALS) and valgrind. apt is a failing stub.
    p, calls = run_setup(stubs, "--bench")
    missing = [t for t in ("cmake", "valgrind") if shutil.which(t) is None]
    apt = [c for c in calls if c.split()[0] in ("apt-get", "apt", "sudo")]
    if not missing:
        assert p.returncode == 0, p.stderr
        assert apt == [], calls
    else:
        assert p.returncode != 0
        assert f"apt-get install -y {' '.join(missing)}" in p.stderr, p.stderr


def test_an_unknown_option_is_refused_and_help_is_printed():
    p = subprocess.run(["bash", str(SETUP), "--frobnicate"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "unknown option --frobnicate" in p.stderr, p.stderr
    h = subprocess.run(["bash", str(SETUP), "--help"], capture_output=True, text=True, timeout=60)
    assert h.returncode == 0 and "--bench" in h.stdout, h.stdout

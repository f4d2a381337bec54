"""Every command line of tvfmu answers --help at once (no FMU, no numpy, fmpy or dask) with
what it does and every option, and writes nothing; arguments are checked before any work; a
missing or broken FMU, a misspelt name, a refused value, an unreachable scheduler or an output
path that cannot be written is one line, not a traceback; the runners raise the FMU's own
message; one bad case of a dask sweep spoils no other."""

import importlib
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import ROOT

PYTHON = ROOT / "python"


def entry_points():
    """Every module of tvfmu with a ``__main__`` block, as ``python -m`` names."""
    mods = []
    for f in sorted((PYTHON / "tvfmu").rglob("*.py")):
        if 'if __name__ == "__main__":' in f.read_text():
            mods.append(".".join(f.relative_to(PYTHON).with_suffix("").parts))
    return mods


def run(args, cwd, timeout=300):
    return subprocess.run([sys.executable, "-m", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env={"PYTHONPATH": str(PYTHON), "PATH": "/usr/bin:/bin"})


def snapshot(folder):
    return {p: p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}


def test_the_entry_points_are_found():
    assert {"tvfmu.validate", "tvfmu.sweep", "tvfmu.cosim.stability", "tvfmu.cosim.convergence",
            "tvfmu.cosim.ssp"} <= set(entry_points())


@pytest.mark.parametrize("module", entry_points())
def test_help_answers_at_once_and_writes_nothing(module, tmp_path):
    docs = snapshot(ROOT / "docs")
    p = run([module, "--help"], tmp_path, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith(f"usage: python -m {module}"), p.stdout
    assert "Traceback" not in p.stderr, p.stderr
    assert list(tmp_path.iterdir()) == []  # e.g. no folder named --help
    assert snapshot(ROOT / "docs") == docs


HEAVY = ("numpy", "scipy", "matplotlib", "fmpy", "dask", "distributed", "libcosimpy",
         "fmu_manipulation_toolbox")


@pytest.mark.parametrize("module", entry_points())
def test_help_imports_nothing_heavy(module, tmp_path):
    code = ("import runpy, sys, contextlib, io\n"
            f"sys.argv = [{module!r}, '--help']\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    try:\n"
            f"        runpy.run_module({module!r}, run_name='__main__')\n"
            "    except SystemExit:\n"
            "        pass\n"
            f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))\n")
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                       timeout=60, env={"PYTHONPATH": str(PYTHON), "PATH": "/usr/bin:/bin"})
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "[]", p.stdout


@pytest.mark.parametrize("module", entry_points())
def test_help_says_what_it_does_and_what_every_option_is(module):
    ap = importlib.import_module(module).parser()
    d = ap.description
    assert d and d[0].isupper() and d.endswith(".") and "\n" not in d, d  # a whole sentence
    assert "``" not in d and ":func:" not in d, d
    for action in ap._actions:
        assert action.help and action.help.strip(), (module, action.dest)


def one_line_error(p):
    assert p.returncode != 0
    assert "Traceback" not in p.stderr, p.stderr
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert lines, p.stderr
    return lines[-1]


@pytest.mark.parametrize("args, says", [
    (["nSections", "--values", "4.7"], "not an integer: 4.7"),
    (["fig9", "--values", "3"], "--values belongs to a parameter sweep"),
    (["fig9", "--speeds", "0"], "at least 2"),
    (["fig9", "--n", "0"], "positive"),
    (["mu"], "--values is required"),
    (["Mu", "--values", "0.5"], "did you mean 'mu'"),
])
def test_sweep_refuses_bad_arguments_before_running(fmu_path, tmp_path, args, says):
    p = run(["tvfmu.sweep", *args, "--fmu", fmu_path, "--scheduler", "serial"], tmp_path)
    assert says in one_line_error(p)
    assert p.stdout == ""  # no case ran


@pytest.mark.parametrize("module", ["tvfmu.sweep", "tvfmu.validate"])
def test_a_missing_or_broken_fmu_is_one_line(module, tmp_path):
    (tmp_path / "broken.fmu").write_bytes(b"not a zip")
    extra = ["fig9", "--scheduler", "serial"] if module == "tvfmu.sweep" else ["--out", str(tmp_path / "o")]
    for fmu, says in ((tmp_path / "nope.fmu", "no FMU at"), (tmp_path / "broken.fmu", "not an FMU")):
        p = run([module, *extra, "--fmu", str(fmu)], tmp_path)
        last = one_line_error(p)
        assert says in last and str(fmu) in last, p.stderr
        assert len(p.stderr.strip().splitlines()) == 1, p.stderr


def test_a_parameter_value_outside_the_declared_range_is_one_line_before_any_run(fmu_path, tmp_path):
    p = run(["tvfmu.sweep", "mu", "--values", "0", "--fmu", fmu_path, "--scheduler", "serial"],
            tmp_path)
    assert "mu = 0.0: outside [0.001, 10], the range TrackedVehicle declares" in one_line_error(p)
    assert len(p.stderr.strip().splitlines()) == 1 and p.stdout == ""


def test_a_refusal_every_case_shares_is_said_once(fmu_path):
    from tvfmu.sweep import failure_lines, fig9_speeds, parameter_cases, run_sweep

    cases = parameter_cases("mu", [-1.0], fig9_speeds(5))  # the library does not check ranges
    rows = run_sweep(cases, fmu_path, scheduler="serial", progress=False, errors="row")
    assert all("mu = -1.0 is rejected" in r["error"] for r in rows)
    (line,) = failure_lines(cases, rows)
    assert line.startswith(f"failed, {len(cases)} of {len(cases)} runs (Vn = 0.5 to 7.0 m/s): ")
    assert "mu = -1.0 is rejected" in line and "case n =" not in line


@pytest.mark.parametrize("module", ["tvfmu.sweep", "tvfmu.validate"])
@pytest.mark.parametrize("address, says", [("tcp://127.0.0.1:9", "Connection refused"),
                                           ("tcp://nohost.invalid:8786", ""),
                                           ("no-port", "tcp://host:port")])
def test_an_unreachable_scheduler_is_one_line_at_once(fmu_path, tmp_path, module, address, says):
    extra = ["fig9", "--speeds", "2"] if module == "tvfmu.sweep" else ["--out", str(tmp_path / "o")]
    t0 = time.monotonic()
    p = run([module, *extra, "--fmu", fmu_path, "--scheduler", address], tmp_path, timeout=60)
    line = one_line_error(p)
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert says in line and address in line, line
    assert time.monotonic() - t0 < 20  # a hang guard: dask's own retry loop takes 30 s
    assert p.stdout == "" and not (tmp_path / "o").exists()


def test_an_output_that_cannot_be_written_is_refused_before_any_work(fmu_path, tmp_path):
    (tmp_path / "a-file").write_text("")
    for args in (["tvfmu.sweep", "fig9", "--out", str(tmp_path / "no" / "x.csv")],
                 ["tvfmu.validate", "--out", str(tmp_path / "a-file" / "v")],
                 ["tvfmu.options_figures", "--out", str(tmp_path / "a-file")],
                 ["tvfmu.cosim.ssp", "speed", str(tmp_path)],
                 ["tvfmu.cosim.stability", "--out", str(tmp_path)]):
        p = run([*args, *(["--fmu", fmu_path] if args[0] in ("tvfmu.sweep", "tvfmu.validate") else [])],
                tmp_path, timeout=60)
        line = one_line_error(p)
        assert len(p.stderr.strip().splitlines()) == 1 and str(tmp_path) in line, p.stderr
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a-file"]


def test_a_refused_argument_is_one_line(tmp_path):
    p = run(["tvfmu.sweep", "fig9", "--speeds", "x"], tmp_path, timeout=60)
    assert one_line_error(p).startswith("python -m tvfmu.sweep: argument --speeds")
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr


def test_ssp_refuses_an_unknown_causality(tmp_path):
    p = run(["tvfmu.cosim.ssp", "sped", str(tmp_path / "x.ssp")], tmp_path)
    assert "invalid choice" in one_line_error(p)
    assert not (tmp_path / "x.ssp").exists()


# -- the runners ------------------------------------------------------------------------------
@pytest.fixture
def own_slave(fmu_path):
    from tvfmu.slave import FMUSlave

    s = FMUSlave(fmu_path, instance_name="cli-test")
    yield s
    s.close()


@pytest.mark.parametrize("call, near", [
    (lambda s: s.set_channels(["X", "turnradius"]), "'turnRadius'"),
    (lambda s: s.reset(params={"omegaleft": 1.0}), "'omegaLeft'"),
    (lambda s: s.reset(params={"Mu": 0.5}), "'mu'"),
])
def test_runners_refuse_misspelt_names_with_the_closest(own_slave, call, near):
    from tvfmu.fmu import FMUError

    with pytest.raises(FMUError, match=re.escape(near)):
        call(own_slave)
    own_slave.reset(inputs=(1.0, 1.0))  # and the slave still works
    own_slave.do_step(0.01)


def test_a_refused_value_raises_the_fmus_message(own_slave):
    from tvfmu.fmu import FMUError

    with pytest.raises(FMUError, match=r"mu = -1.0 .*rejected"):
        own_slave.reset(params={"mu": -1.0})


def test_a_step_the_fmu_discards_raises_its_message_and_the_next_run_is_clean(own_slave):
    from tvfmu.fmu import FMUError

    own_slave.reset(start={"u": 3.0}, inputs=(10.0, 5.0))
    with pytest.raises(FMUError, match=r"fmi2DoStep.*Discard: fmi2DoStep: step from 0.0 by 10000000.0"):
        own_slave.do_step(1e7)  # beyond the work bound even where the pose sets the step
    own_slave.reset(start={"u": 3.0}, inputs=(10.0, 5.0))
    own_slave.do_step(0.01)
    assert own_slave.read()[3] == pytest.approx(3.0, rel=0.05)


def test_cosim_system_refuses_a_misspelt_parameter():
    from tvfmu.cosim import System

    with pytest.raises(ValueError, match="'driveInertia'"):
        System("speed", {"driveInertai": 33.0})


# -- a bad case on a dask worker ----------------------------------------------------------------
def test_a_bad_case_on_a_dask_worker_spoils_no_other(fmu_path):
    """One worker runs all cases: the refused one first, then good ones on the same worker."""
    from distributed import Client, LocalCluster

    from tvfmu.fmu import FMUError
    from tvfmu.sweep import fig9_cases, run_sweep

    bad = fig9_cases([1.0], params={"mu": -1.0})
    good = fig9_cases([1.0, 3.0])
    serial = run_sweep(good, fmu_path, scheduler="serial", progress=False)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as c, \
            Client(c) as client:
        rows = run_sweep(bad + good + bad + good, fmu_path, client=client, progress=False, errors="row")
        with pytest.raises(FMUError, match=r"case n = 1.69, Vn = 1.0, mu = -1.0: .*mu = -1.0"):
            run_sweep(bad + good, fmu_path, client=client, progress=False)
    for i in (0, 3):
        assert "mu = -1.0" in rows[i]["error"] and "illegal call sequence" not in rows[i]["error"]
    assert rows[1:3] == serial and rows[4:6] == serial


def test_a_sweep_on_forked_dask_workers_leaves_no_unpacked_fmu(fmu_path):
    """A forked worker exits without running atexit: what it unpacked goes with its folder."""
    import tempfile

    import dask
    from distributed import Client, LocalCluster

    from tvfmu.sweep import fig9_cases, run_sweep

    tmp = Path(tempfile.gettempdir())
    before = set(tmp.iterdir())
    with dask.config.set({"distributed.worker.multiprocessing-method": "fork"}), \
            LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as c, \
            Client(c) as client:
        rows = run_sweep(fig9_cases([1.0]), fmu_path, client=client, progress=False)
    assert len(rows) == 1 and rows[0]["steady"]
    left = [p for p in set(tmp.iterdir()) - before if (p / "modelDescription.xml").exists()]
    assert not left, left


@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_scripts_run_help_comes_before_set_up_and_build(tmp_path, flag):
    """cargo, python3 -m venv and apt-get are stubs that fail: help must not need them."""
    import os

    for tool in ("cargo", "apt-get", "pip"):
        (tmp_path / tool).write_text("#!/bin/sh\necho called >> \"$(dirname \"$0\")/called\"\nexit 1\n")
        (tmp_path / tool).chmod(0o755)
    env = {**os.environ, "PATH": f"{tmp_path}:/usr/bin:/bin"}
    p = subprocess.run([str(ROOT / "scripts" / "run"), flag], capture_output=True, text=True,
                       env=env, timeout=60)
    assert p.returncode == 0, p.stderr
    assert "usage: python -m tvfmu.validate" in p.stdout and "--out OUT" in p.stdout
    assert "folder for the plots" in p.stdout  # --out has its help text
    assert not (tmp_path / "called").exists()

"""tvfmu checks every FMU it is given against its modelDescription.xml before any run: the
vehicle runners need the TrackedVehicle FMU (sprocket speeds in), the benchmark FMI 2.0.
Anything else is refused in one line; FMI 3.0 Co-Simulation runs, and gives the FMI 2.0 FMU's
numbers to the bit (tests/python/test_cosim.py: the same for the co-simulation systems)."""

import subprocess
import sys
import zipfile
from types import SimpleNamespace

import numpy as np
import pytest

from conftest import ROOT, built, built_fmi3

PYTHON = ROOT / "python"
WRONG = ["TrackedVehicleTorque", "Drivetrain", "DrivetrainTorque"]


def run(args, cwd, timeout=300, env=None):
    return subprocess.run([sys.executable, "-m", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout,
                          env={"PYTHONPATH": str(PYTHON), "PATH": "/usr/bin:/bin", **(env or {})})


def one_line(p):
    assert p.returncode != 0 and "Traceback" not in p.stderr, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    return lines[0]


def fmi3(model="TrackedVehicle"):
    return built_fmi3(model)


# -- the vehicle runners -----------------------------------------------------------------------
@pytest.mark.parametrize("model", WRONG)
@pytest.mark.parametrize("cmd", [
    ["tvfmu.sweep", "fig9", "--speeds", "2", "--scheduler", "serial"],
    ["tvfmu.validate", "--scheduler", "serial"],
    ["tvfmu.options_figures"],
    ["tvfmu.me_bench", "--reps", "1"],
])
def test_every_runner_refuses_an_fmu_without_sprocket_speed_inputs(tmp_path, model, cmd):
    out = ["--out", str(tmp_path / "out")]
    p = run([*cmd, *out, "--fmu", built(model)] if cmd[0] != "tvfmu.me_bench"
            else [*cmd, "--fmu", built(model)], tmp_path)
    line = one_line(p)
    assert "omegaLeft and omegaRight" in line and model in line, line
    assert p.stdout == "" and not (tmp_path / "out").exists()


def test_the_slave_refuses_before_any_instance():
    from tvfmu.fmu import FMUError
    from tvfmu.slave import FMUSlave

    with pytest.raises(FMUError, match="has the inputs driveTorqueLeft, driveTorqueRight"):
        FMUSlave(built("TrackedVehicleTorque"))


def test_a_version_or_interface_tvfmu_does_not_run_is_named():
    from tvfmu.fmu import FMUError, co_simulation

    cs = SimpleNamespace(modelIdentifier="M")
    with pytest.raises(FMUError, match=r"x.fmu is an FMI 1.0 FMU; this needs FMI 2.0 or 3.0"):
        co_simulation(SimpleNamespace(fmiVersion="1.0", coSimulation=cs), "x.fmu")
    with pytest.raises(FMUError, match="no Co-Simulation interface"):
        co_simulation(SimpleNamespace(fmiVersion="2.0", coSimulation=None), "x.fmu")


def test_an_fmu_without_a_binary_for_this_platform_is_one_line(tmp_path):
    from tvfmu.fmu import FMU, FMUError

    bare = tmp_path / "TrackedVehicle.fmu"
    with zipfile.ZipFile(built("TrackedVehicle")) as src, zipfile.ZipFile(bare, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/"):
                dst.writestr(item, src.read(item))
    with pytest.raises(FMUError, match="Cannot find shared library") as e:
        FMU(bare)
    assert "\n" not in str(e.value)


def test_the_benchmark_refuses_fmi3_and_missing_inputs_in_one_line(tmp_path):
    capi = tmp_path / "capi.json"
    p = run(["tvfmu.bench", "--capi", str(capi)], tmp_path)
    assert "cannot read the C-API timings" in one_line(p)
    capi.write_text('{"runs": [], "rhs": []}')
    p = run(["tvfmu.bench", "--capi", str(capi), "--fmu", fmi3()], tmp_path)
    assert "FMI 3.0" in one_line(p)
    p = run(["tvfmu.bench", "--capi", str(capi), "--options", str(tmp_path / "nope.txt")], tmp_path)
    assert "nope.txt" in one_line(p)
    capi.write_text("[1, 2]")
    p = run(["tvfmu.bench", "--capi", str(capi)], tmp_path)
    assert "is not the JSON of cargo bench" in one_line(p)


# -- FMI 3.0 -------------------------------------------------------------------------------------
def test_fmi3_runs_give_the_fmi2_numbers_to_the_bit(fmu_path):
    from tvfmu.fmu import FMUError
    from tvfmu.manoeuvre import run_fixed_steer
    from tvfmu.slave import FMUSlave

    runs = {}
    for path in (fmu_path, fmi3()):
        s = FMUSlave(path, instance_name="fit")
        try:
            res = run_fixed_steer(s, 1.69, 4.0, params={"nSections": 4, "weightTransfer": False},
                                  record=True, t_max=20.0)
            got = s.get(["nSections", "weightTransfer", "liftOff", "trackModel"])
            with pytest.raises(FMUError, match="mu = -1.0 is rejected"):
                s.reset(params={"mu": -1.0})
            s.reset(start={"u": 2.0}, inputs=(10.0, 5.0))  # a new instance after the refusal
            s.do_step(0.1)
            runs[s.f.api] = (res, got, s.read().copy())
        finally:
            s.close()
    (a, ga, ra), (b, gb, rb) = runs["fmi2"], runs["fmi3"]
    assert ga == gb == {"nSections": 4, "weightTransfer": False, "liftOff": False, "trackModel": 0}
    assert all(np.array_equal(a.history[k], b.history[k]) for k in a.history)
    assert a.radius == b.radius and np.array_equal(ra, rb)


def test_the_sweep_command_line_runs_fmi3(fmu_path, tmp_path):
    csv = {}
    for name, path in (("fmi2", fmu_path), ("fmi3", fmi3())):
        p = run(["tvfmu.sweep", "fig9", "--speeds", "2", "--scheduler", "serial", "--fmu", path,
                 "--out", str(tmp_path / f"{name}.csv")], tmp_path)
        assert p.returncode == 0, p.stderr
        csv[name] = (tmp_path / f"{name}.csv").read_text()
    assert csv["fmi2"] == csv["fmi3"] and len(csv["fmi2"].splitlines()) == 12


def test_fmi3_state_round_trip_through_the_fmu_class():
    from tvfmu.fmu import FMU

    f = FMU(fmi3(), "fit-state")
    try:
        f.set("u", 3.0)
        f.setup(None, 0.0)
        f.set_reals([f.vr("omegaLeft"), f.vr("omegaRight")], [12.0, 8.0])
        f.exit_initialization()
        f.step(0.0, 0.5)
        saved = f.get_state()
        f.step(0.5, 0.5)
        after = f.get(["X", "psi", "r"])
        f.set_state(saved)
        f.step(0.5, 0.5)
        assert f.get(["X", "psi", "r"]) == after
        f.free_state(saved)
    finally:
        f.close(terminate=True)

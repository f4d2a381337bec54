"""Drivetrain + vehicle co-simulation: our fmpy master against the monolithic reference.

The manoeuvre: from rest, commanded speed 3 m/s (the drives start on their torque limit), at
t = 4 s steer ratio 1.69 (the paper's low-speed turn, R ~ 5.6 m); 8 s. The reference is the same
equations as one ODE (target/release/drivetrain-monolithic, rtol 1e-9). The coupling error is
the largest deviation of u, r, omegaLeft, omegaRight over the run, relative to each channel's
largest magnitude (tvfmu.cosim.systems.coupling_error). Tolerances are ~3x the measured errors
(docs/cosim.md). Before a run, each system checks its FMUs (every connected, commanded and
recorded variable by name and causality; FMI 2.0 where the tool needs it) and refuses in one
line; our master runs FMI 3.0 too, with the FMI 2.0 numbers to the bit.
"""

import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, built, built_fmi3

SCHEDULE = [(0.0, 3.0, 1.0), (4.0, 3.0, 1.69)]
T_END = 8.0


@pytest.fixture(scope="module")
def cosim():
    from tvfmu import cosim
    from tvfmu.cosim import systems

    needed = [systems.fmu_path(m) for m in ("Drivetrain", "DrivetrainTorque", "TrackedVehicle",
                                            "TrackedVehicleTorque")]
    if not all(p.exists() for p in needed) or not systems.monolithic_binary().exists():
        subprocess.run([str(ROOT / "scripts" / "build-fmu")], cwd=ROOT, check=True)
    return cosim


@pytest.fixture(scope="module")
def reference(cosim):
    return cosim.monolithic(T_END, 0.001, SCHEDULE)


def variables(model_identifier):
    from fmpy import read_model_description

    from tvfmu.cosim.systems import fmu_path

    return {v.name: v for v in read_model_description(str(fmu_path(model_identifier))).modelVariables}


@pytest.mark.parametrize("causality", ["speed", "torque"])
def test_each_drive_fits_its_own_vehicle_only(cosim, causality):
    """The model identifiers carry the causality: each connection joins an output to an input
    of the right FMU pair, and a drive coupled to the other vehicle leaves inputs unconnected."""
    system = cosim.System(causality)
    mine = {"drive": variables(system.drive_id), "vehicle": variables(system.vehicle_id)}
    for c in system.connections:
        assert mine[c.src][c.src_var].causality == "output", c
        assert mine[c.dst][c.dst_var].causality == "input", c
    for name in ("speedCommand", "steerRatio"):
        assert mine["drive"][name].causality == "input"
    assert "torqueCausality" not in mine["drive"]
    other = cosim.System("torque" if causality == "speed" else "speed")
    wrong_vehicle = variables(other.vehicle_id)
    feeds = {c.src_var for c in system.connections if c.src == "drive"}
    assert not any(wrong_vehicle.get(n) is not None and wrong_vehicle[n].causality == "input"
                   for n in feeds), feeds


def test_monolithic_reference_turns_at_the_papers_low_speed_radius(reference):
    # Steady turn at n = 1.69, ~3 m/s: radius just over 5 m (Fig. 10 has 5.2 m at 1 m/s).
    radius = reference["turnRadius"][-1]
    assert 5.0 < radius < 6.0, radius
    # The drives started on their torque limit (10 kN.m).
    assert reference["driveTorqueLeft"][0] == pytest.approx(1e4)


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_torque_causality_is_stable_at_10_ms(cosim, reference, algorithm):
    from tvfmu.cosim import fmpy_master

    r = fmpy_master.run(cosim.System("torque"), T_END, 0.01, SCHEDULE, algorithm=algorithm)
    err, per = cosim.coupling_error(r, reference)
    # Measured 1.5e-2 for both.
    assert err < 4e-2, per
    # No growing oscillation: the last second is as steady as the reference's.
    last = r["time"] > T_END - 1.0
    assert np.ptp(r["r"][last]) < 1e-3 and np.ptp(r["driveTorqueLeft"][last]) < 50.0


def test_fmpy_master_matches_the_monolithic_solution_at_1_ms_in_torque_causality(cosim, reference):
    from tvfmu.cosim import fmpy_master

    r = fmpy_master.run(cosim.System("torque"), T_END, 0.001, SCHEDULE)
    err, per = cosim.coupling_error(r, reference)
    assert err < 1e-2, per  # measured 2.9e-3
    assert r["r"][-1] == pytest.approx(reference["r"][-1], rel=1e-4)


def test_the_derivative_master_is_second_order_where_the_signals_are_smooth(cosim, reference):
    """Gauss-Seidel passing first derivatives (fmi2SetRealInputDerivatives from
    fmi2GetRealOutputDerivatives) against zero-order hold at 1 ms, torque causality: the
    forward speed, which the steering step at 4 s does not jolt, comes out far closer."""
    from tvfmu.cosim import fmpy_master

    def u_error(derivatives):
        r = fmpy_master.run(cosim.System("torque"), T_END, 0.001, SCHEDULE,
                            derivatives=derivatives)
        return cosim.coupling_error(r, reference, names=("u",))[0]

    held, moving = u_error(False), u_error(True)
    assert moving < held / 10, (held, moving)


def test_the_derivative_master_at_10_ms_beats_zero_order_hold_tenfold(cosim, reference):
    """At 10 ms the drive follows the chord of the sprocket speeds over the vehicle's step:
    measured 7.7e-4 against holding's 1.5e-2 (the issue's target: 2e-3). Passing it the
    vehicle's derivative at the step's end instead oscillates (7.7e-2)."""
    from tvfmu.cosim import fmpy_master

    def error(**kw):
        r = fmpy_master.run(cosim.System("torque"), T_END, 0.01, SCHEDULE, **kw)
        return cosim.coupling_error(r, reference)[0]

    held, moving = error(), error(derivatives=True)
    assert moving < 2e-3 and moving < held / 10, (held, moving)


def test_the_derivative_master_needs_fmi2_fmus_that_declare_both_flags(cosim, monkeypatch):
    from tvfmu.cosim import fmpy_master
    from tvfmu.cosim.systems import fmu_path

    for m in ("Drivetrain", "DrivetrainTorque", "TrackedVehicle", "TrackedVehicleTorque"):
        assert fmpy_master.can_interpolate(fmu_path(m))
        # FMI 3.0 Co-Simulation has no input derivatives.
        assert not fmpy_master.can_interpolate(fmu_path(m).parent / "fmi3" / f"{m}.fmu")
    monkeypatch.setattr(fmpy_master, "can_interpolate", lambda path: False)
    with pytest.raises(RuntimeError, match="canInterpolateInputs"):
        fmpy_master.run(cosim.System("torque"), 0.1, 0.01, SCHEDULE, derivatives=True)


def test_speed_causality_converges_but_slowly(cosim, reference):
    """Explicit speed coupling: within a step the vehicle FMU sees the sprocket speed held, so
    the ground's reaction to it (stiff, 1/eps) is felt by the drive only a step later. It is
    stable at these steps but ~10x less accurate than torque causality (docs/cosim.md)."""
    from tvfmu.cosim import fmpy_master

    errs = {}
    for h in (0.01, 0.001):
        r = fmpy_master.run(cosim.System("speed"), T_END, h, SCHEDULE)
        errs[h] = cosim.coupling_error(r, reference)[0]
    assert errs[0.001] < errs[0.01] / 3, errs  # measured 0.34 -> 0.076
    assert errs[0.001] < 0.2, errs


def test_rollback_is_refused_without_fmu_state_support(cosim):
    from tvfmu.cosim import fmpy_master
    from tvfmu.cosim.systems import fmu_path

    if fmpy_master.can_roll_back(fmu_path("DrivetrainTorque")) and fmpy_master.can_roll_back(
            fmu_path("TrackedVehicleTorque")):
        r = fmpy_master.run(cosim.System("torque"), 1.0, 0.01, SCHEDULE, iterations=2)
        assert np.all(np.isfinite(r["u"]))
    else:
        with pytest.raises(RuntimeError, match="canGetAndSetFMUstate"):
            fmpy_master.run(cosim.System("torque"), 1.0, 0.01, SCHEDULE, iterations=2)


def test_libcosim_runs_in_a_subprocess_and_matches_monolithic_and_our_master(cosim, reference):
    """libcosim (OSP system structure file, fixed-step = Jacobi) in a child process."""
    from tvfmu.cosim import fmpy_master, libcosim_master

    r = libcosim_master.run(cosim.System("torque"), T_END, 0.01, SCHEDULE)
    err, per = cosim.coupling_error(r, reference)
    assert err < 4e-2, per  # measured 1.5e-2
    ours = fmpy_master.run(cosim.System("torque"), T_END, 0.01, SCHEDULE, algorithm="jacobi")
    t = r["time"]
    assert np.max(np.abs(r["u"] - np.interp(t, ours["time"], ours["u"]))) < 1e-6


def test_libcosim_load_failure_is_an_error_not_a_crash(cosim, tmp_path, monkeypatch):
    """The FMUs' descriptions fit, their binaries do not load: the child fails, not this process."""
    import zipfile

    from tvfmu.cosim import libcosim_master
    from tvfmu.cosim.systems import fmu_path

    system = cosim.System("torque")
    for mid in (system.drive_id, system.vehicle_id):
        with zipfile.ZipFile(fmu_path(mid)) as src, zipfile.ZipFile(tmp_path / f"{mid}.fmu", "w") as dst:
            for item in src.infolist():
                data = src.read(item)
                dst.writestr(item, b"not a library" if item.filename.startswith("binaries/") else data)
    monkeypatch.setenv("TVFMU_FMU_DIR", str(tmp_path))
    with pytest.raises(RuntimeError, match="libcosim run failed"):
        libcosim_master.run(system, 0.1, 0.01, SCHEDULE, timeout=60)


def test_missing_fmus_are_refused_before_libcosim_starts(cosim, tmp_path, monkeypatch):
    from tvfmu.cosim import libcosim_master
    from tvfmu.fmu import FMUError

    monkeypatch.setenv("TVFMU_FMU_DIR", str(tmp_path))  # no FMUs there
    with pytest.raises(FMUError, match="no FMU at"):
        libcosim_master.run(cosim.System("torque"), 0.1, 0.01, SCHEDULE, timeout=60)


def test_every_recorded_channel_is_an_output_of_its_fmu(cosim):
    """One list of what the masters record (tvfmu.cosim.systems), held against the FMUs."""
    for causality in ("speed", "torque"):
        system = cosim.System(causality)
        mine = {"drive": variables(system.drive_id), "vehicle": variables(system.vehicle_id)}
        assert system.recorded and len(system.columns) == len(set(system.columns))
        for key, var, _ in system.recorded:
            assert mine[key][var].causality == "output", (causality, key, var)


@pytest.mark.parametrize("sequential", [False, True])
def test_fmucontainer_matches_monolithic_and_our_master(cosim, reference, sequential):
    """The container's Jacobi mode equals our Jacobi, its sequential mode our Gauss-Seidel."""
    from tvfmu.cosim import container, fmpy_master

    r = container.run(cosim.System("torque"), T_END, 0.01, SCHEDULE, sequential=sequential)
    err, per = cosim.coupling_error(r, reference)
    assert err < 4e-2, per  # measured 1.5e-2
    ours = fmpy_master.run(cosim.System("torque"), T_END, 0.01, SCHEDULE,
                           algorithm="gauss-seidel" if sequential else "jacobi")
    assert np.max(np.abs(r["u"] - ours["u"])) < 1e-6


@pytest.mark.parametrize("causality", ["speed", "torque"])
def test_the_ssp_description_is_valid_ssp_1_0(cosim, tmp_path, causality):
    """The .ssp validates against the SSP 1.0 schemas (fmpy ships them) and names both FMUs,
    their connections, the system's two command inputs and the parameters our masters use."""
    import zipfile

    from fmpy.ssp.ssd import read_ssd
    from tvfmu.cosim.ssp import write_ssp

    system = cosim.System(causality, {"mu": 0.8, "nSections": 4, "speedGain": 2500.0})
    path = write_ssp(system, tmp_path / f"{causality}.ssp")
    ssd = read_ssd(str(path), validate=True)
    assert [e.name for e in ssd.system.elements] == ["drive", "vehicle"]
    assert [(c.name, c.kind) for c in ssd.system.connectors] == [("speedCommand", "input"),
                                                                ("steerRatio", "input")]
    pairs = {(c.startElement, c.startConnector, c.endElement, c.endConnector)
             for c in ssd.system.connections}
    assert pairs == {(c.src, c.src_var, c.dst, c.dst_var) for c in system.connections} | {
        (None, n, "drive", n) for n in ("speedCommand", "steerRatio")}
    with zipfile.ZipFile(path) as z:
        assert {f"resources/{system.drive_id}.fmu", f"resources/{system.vehicle_id}.fmu"} <= set(z.namelist())
    for element, params in zip(ssd.system.elements, (system.drive_params(), system.vehicle_params())):
        bound = {p.name: p.value for b in element.parameterBindings
                 for s in b.parameterValues for p in s.parameters}
        assert set(bound) == set(params) and params, (element.name, bound)


@pytest.mark.parametrize("causality", ["speed", "torque"])
def test_the_ssp_runs_in_an_ssp_importer_with_the_commands_as_its_inputs(cosim, reference, tmp_path,
                                                                           causality):
    """fmpy's SSP master (Jacobi, the FMUs' defaults) runs the .ssp with the two system inputs
    set: the vehicle accelerates and turns as the monolithic reference does."""
    from fmpy.ssp.simulation import simulate_ssp

    from tvfmu.cosim.ssp import write_ssp
    from tvfmu.cosim.systems import schedule_at

    path = write_ssp(cosim.System(causality), tmp_path / f"{causality}.ssp")
    r = simulate_ssp(str(path), stop_time=T_END, step_size=0.01,
                     input={"speedCommand": lambda t: schedule_at(SCHEDULE, t)[0],
                            "steerRatio": lambda t: schedule_at(SCHEDULE, t)[1]})
    # The steady turn at the end: measured within 2e-6 (torque) and 9e-4 (speed) of the reference.
    assert r["vehicle.u"][-1] == pytest.approx(reference["u"][-1], rel=3e-3)
    assert r["vehicle.r"][-1] == pytest.approx(reference["r"][-1], rel=3e-3)


def run_module(args, cwd, env):
    return subprocess.run([sys.executable, "-m", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300, env={"PYTHONPATH": str(ROOT / "python"),
                                            "PATH": "/usr/bin:/bin", **env})


def one_line(p):
    assert p.returncode != 0 and "Traceback" not in p.stderr, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    return lines[0]


def fmi3_dir():
    """Where scripts/build-fmu writes the FMI 3.0 FMUs: fmi3/ beside the FMI 2.0 ones."""
    from tvfmu.fmu import fmu_path

    return fmu_path("TrackedVehicle").parent / "fmi3"


def fmi3(model):
    return built_fmi3(model)


# -- what the systems check before a run ---------------------------------------------------------
def swapped_fmus(folder):
    """The four FMUs with the two vehicles swapped: each drive meets the other causality's."""
    names = {"Drivetrain": "Drivetrain", "DrivetrainTorque": "DrivetrainTorque",
             "TrackedVehicle": "TrackedVehicleTorque", "TrackedVehicleTorque": "TrackedVehicle"}
    for dst, src in names.items():
        shutil.copy(built(src), folder / f"{dst}.fmu")
    return folder


def test_a_system_names_the_variable_its_fmus_lack(tmp_path, monkeypatch):
    from tvfmu.cosim import System, fmpy_master
    from tvfmu.fmu import FMUError

    monkeypatch.setenv("TVFMU_FMU_DIR", str(swapped_fmus(tmp_path)))
    with pytest.raises(FMUError, match=r"needs the input omegaLeft of TrackedVehicle; this FMU "
                                       r"has it as a output"):
        fmpy_master.run(System("speed"), 0.1, 0.01, [(0.0, 1.0, 1.0)])


@pytest.mark.parametrize("cmd", [["tvfmu.cosim.stability"], ["tvfmu.cosim.convergence"],
                                 ["tvfmu.cosim.ssp", "speed"]])
def test_the_cosim_commands_refuse_unfit_or_missing_fmus_in_one_line(tmp_path, cmd):
    out = str(tmp_path / ("x.ssp" if cmd[-1] == "speed" else "out"))
    args = [*cmd, "--out", out] if cmd[0].endswith("stability") else [*cmd, out]
    empty = tmp_path / "empty"
    empty.mkdir()
    p = run_module(args, tmp_path, {"TVFMU_FMU_DIR": str(empty)})
    assert "no FMU at" in one_line(p)
    (tmp_path / "swapped").mkdir()
    swapped = swapped_fmus(tmp_path / "swapped")
    p = run_module(args, tmp_path, {"TVFMU_FMU_DIR": str(swapped)})
    assert "-causality system needs the" in one_line(p)
    assert not (tmp_path / "out").exists() and not (tmp_path / "x.ssp").exists()


def test_fmpy_master_runs_fmi3_fmus_and_gives_the_fmi2_numbers(monkeypatch):
    from tvfmu.cosim import System, fmpy_master

    for m in ("Drivetrain", "TrackedVehicle"):
        fmi3(m)
    r2 = fmpy_master.run(System("speed"), 0.5, 0.01, [(0.0, 3.0, 1.2)])
    monkeypatch.setenv("TVFMU_FMU_DIR", str(fmi3_dir()))
    r3 = fmpy_master.run(System("speed"), 0.5, 0.01, [(0.0, 3.0, 1.2)])
    assert r2.keys() == r3.keys() and all(np.array_equal(r2[k], r3[k]) for k in r2)


def test_the_fmi2_only_tools_refuse_fmi3_in_one_line(tmp_path, monkeypatch):
    from tvfmu.cosim import System, container, libcosim_master, ssp
    from tvfmu.fmu import FMUError

    for m in ("DrivetrainTorque", "TrackedVehicleTorque"):
        fmi3(m)
    monkeypatch.setenv("TVFMU_FMU_DIR", str(fmi3_dir()))
    for call in (lambda: ssp.write_ssp(System("torque"), tmp_path / "x.ssp"),
                 lambda: libcosim_master.write_osp(System("torque"), 0.01, tmp_path),
                 lambda: container.make_container(System("torque"), 0.01, tmp_path)):
        with pytest.raises(FMUError, match="is an FMI 3.0 FMU; this needs FMI 2.0 Co-Simulation"):
            call()


def test_the_libcosim_child_refuses_what_it_cannot_use_in_one_line(tmp_path):
    base = ["tvfmu.cosim.libcosim_master", str(tmp_path / "osp.xml"), str(tmp_path / "r.npz"),
            "--t-end", "1", "--h", "0.01", "--causality", "speed"]
    p = run_module([*base, "--schedule", "[[0, 3]]"], tmp_path, {})
    assert "not a JSON list of [t, speedCommand, steerRatio]" in one_line(p)
    p = run_module([*base, "--schedule", "[[0, 3, 1]]"], tmp_path, {})
    assert "no OSP system structure file at" in one_line(p)


def test_a_missing_monolithic_binary_is_one_line(tmp_path, monkeypatch):
    from tvfmu.cosim import monolithic
    from tvfmu.fmu import TvfmuError

    monkeypatch.setenv("CARGO_TARGET_DIR", str(tmp_path))
    with pytest.raises(TvfmuError, match="drivetrain-monolithic is missing: run scripts/build-fmu"):
        monolithic(1.0, 0.01, [(0.0, 1.0, 1.0)])

"""Drivetrain + vehicle co-simulation (issue 6): our fmpy master against the monolithic reference.

The manoeuvre: from rest, commanded speed 3 m/s (the drives start on their torque limit), at
t = 4 s steer ratio 1.69 (the paper's low-speed turn, R ~ 5.6 m); 8 s. The reference is the same
equations as one ODE (target/release/drivetrain-monolithic, rtol 1e-9). The coupling error is
the largest deviation of u, r, omegaLeft, omegaRight over the run, relative to each channel's
largest magnitude (tvfmu.cosim.systems.coupling_error). Tolerances are ~3x the measured errors
(docs/cosim.md).
"""

import subprocess

import numpy as np
import pytest

from conftest import ROOT

SCHEDULE = [(0.0, 3.0, 1.0), (4.0, 3.0, 1.69)]
T_END = 8.0


@pytest.fixture(scope="module")
def cosim():
    from tvfmu import cosim
    from tvfmu.cosim import systems

    needed = [systems.fmu_path(m) for m in ("Drivetrain", "TrackedVehicle", "TrackedVehicleTorque")]
    if not all(p.exists() for p in needed) or not systems.monolithic_binary().exists():
        subprocess.run([str(ROOT / "scripts" / "build-fmu")], cwd=ROOT, check=True)
    return cosim


@pytest.fixture(scope="module")
def reference(cosim):
    return cosim.monolithic(T_END, 0.001, SCHEDULE)


def test_the_fmus_have_the_coupling_interface(cosim):
    from fmpy import read_model_description

    from tvfmu.cosim.systems import SPEED_CONNECTIONS, TORQUE_CONNECTIONS, fmu_path

    drive = {v.name: v for v in read_model_description(str(fmu_path("Drivetrain"))).modelVariables}
    for caus, vehicle_id, conns in (("speed", "TrackedVehicle", SPEED_CONNECTIONS),
                                    ("torque", "TrackedVehicleTorque", TORQUE_CONNECTIONS)):
        veh = {v.name: v for v in read_model_description(str(fmu_path(vehicle_id))).modelVariables}
        side = {"drive": drive, "vehicle": veh}
        for c in conns:
            assert side[c.src][c.src_var].causality == "output", (caus, c)
            assert side[c.dst][c.dst_var].causality == "input", (caus, c)
    assert drive["torqueCausality"].causality == "parameter"
    for name in ("speedCommand", "steerRatio"):
        assert drive[name].causality == "input"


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

    if fmpy_master.can_roll_back(fmu_path("Drivetrain")) and fmpy_master.can_roll_back(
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
    from tvfmu.cosim import libcosim_master

    monkeypatch.setenv("TVFMU_FMU_DIR", str(tmp_path))  # no FMUs there
    with pytest.raises(RuntimeError, match="libcosim run failed"):
        libcosim_master.run(cosim.System("torque"), 0.1, 0.01, SCHEDULE, timeout=60)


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
    their connections and the parameters our masters use."""
    import zipfile

    from fmpy.ssp.ssd import read_ssd
    from tvfmu.cosim.ssp import write_ssp
    from tvfmu.cosim.systems import System

    system = System(causality)
    path = write_ssp(system, tmp_path / f"{causality}.ssp")
    ssd = read_ssd(str(path), validate=True)
    assert [e.name for e in ssd.system.elements] == ["drive", "vehicle"]
    pairs = {(c.startElement, c.startConnector, c.endElement, c.endConnector)
             for c in ssd.system.connections}
    assert pairs == {(c.src, c.src_var, c.dst, c.dst_var) for c in system.connections}
    with zipfile.ZipFile(path) as z:
        assert {"resources/Drivetrain.fmu", f"resources/{system.vehicle_id}.fmu"} <= set(z.namelist())
    for element, params in zip(ssd.system.elements, (system.drive_params(), system.vehicle_params())):
        bound = {p.name: p.value for b in element.parameterBindings
                 for s in b.parameterValues for p in s.parameters}
        assert set(bound) == set(params)
    assert bound_causality(ssd) == (causality == "torque")


def bound_causality(ssd):
    drive = ssd.system.elements[0]
    (value,) = [p.value for b in drive.parameterBindings for s in b.parameterValues
                for p in s.parameters if p.name == "torqueCausality"]
    return value in (True, "true", 1)

"""TrackedVehicle's compliant final drive through the FMU (FMI 2.0 and 3.0): it runs, it moves the
coupling torque to the shaft, FMU state continues it, inconsistent parameters are refused with one
log line, and with it a plain Gauss-Seidel master is stable where the rigid vehicle chatters."""
import math

import pytest

from conftest import built

DRIVE = {"shaftStiffness": 2e5, "shaftDamping": 300.0, "sprocketInertia": 1.0}
READ = ["u", "sprocketTorqueLeft", "sprocketSpeedLeft", "shaftTwistLeft"]


def _open(fmi3=False):
    from tvfmu.fmu import FMU
    from pathlib import Path

    path = Path(built("TrackedVehicle"))
    if fmi3:
        path = path.parent / "fmi3" / path.name
    return FMU(path, "final-drive")


def _read(f):
    d = f.get(READ)
    return [float(d[n]) for n in READ]


def _run(params, fmi3=False, steps=200, h=0.01, state_at=None):
    f = _open(fmi3)
    try:
        f.setup()
        for k, v in params.items():
            f.set(k, v)
        f.exit_initialization()
        rows, saved = [], None
        for i in range(steps):
            f.set("omegaLeft", 10.0 * min(1.0, i * h))
            f.set("omegaRight", 10.0 * min(1.0, i * h))
            f.step(i * h, h)
            rows.append(_read(f))
            if i == state_at:
                saved = f.get_state()
        if saved is not None:
            f.set_state(saved)
            f.step((state_at + 1) * h, h)
            again = _read(f)
            assert again == rows[state_at + 1]
        return rows
    finally:
        f.close(terminate=True)


@pytest.mark.parametrize("fmi3", [False, True])
def test_the_compliant_drive_winds_up_and_carries_the_torque(fmi3):
    rows = _run(DRIVE, fmi3, steps=300, state_at=120)
    u, torque, omega_s, twist = rows[-1]
    # Near 3 m/s straight the sprocket follows the drive (the lightly damped shaft still rings a
    # little: the vehicle's speed is held, no drive controller damps it), and the output is the
    # shaft's torque k theta + c (omega_in - omega_s), what the drive feels.
    assert abs(u - 3.0) < 0.1 and abs(omega_s - 10.0) < 0.3
    shaft = DRIVE["shaftStiffness"] * twist + DRIVE["shaftDamping"] * (10.0 - omega_s)
    assert torque == pytest.approx(shaft, rel=1e-9, abs=1e-6)
    # While accelerating the shaft was loaded.
    assert max(abs(r[3]) for r in rows[:100]) > 1e-3
    assert all(math.isfinite(x) for r in rows for x in r)


def test_rigid_leaves_the_compliant_states_at_rest():
    rows = _run({}, steps=50)
    assert all(r[2] == 0.0 and r[3] == 0.0 for r in rows)


@pytest.mark.parametrize("params, name, value", [
    ({"shaftStiffness": 2e5}, "sprocketInertia", "0"),
    ({"shaftDamping": 300.0}, "shaftDamping", "300"),
    ({"sprocketInertia": 1.0}, "sprocketInertia", "1"),
])
def test_inconsistent_parameters_are_refused_with_one_line(params, name, value):
    from tvfmu.fmu import FMUError

    f = _open()
    try:
        f.setup()
        for k, v in params.items():
            f.set(k, v)
        with pytest.raises(FMUError) as e:
            f.exit_initialization()
        lines = [m for m in str(e.value).splitlines() if "fmi2ExitInitializationMode" in m]
        assert len(lines) == 1 and f"{name} = {value}" in lines[0], str(e.value)
    finally:
        f.close()


@pytest.mark.parametrize("name, value", [("shaftStiffness", -1.0), ("shaftDamping", -1.0),
                                         ("sprocketInertia", 2e6)])
def test_values_beyond_the_declared_range_are_refused(name, value):
    from tvfmu.fmu import FMUError

    f = _open()
    try:
        f.setup()
        with pytest.raises(FMUError, match=name):
            f.set(name, value)
    finally:
        f.close()


def test_a_plain_gauss_seidel_master_is_stable_with_the_compliant_drive():
    from tvfmu.cosim import stability

    built("Drivetrain")
    for h in (1e-3, 1e-2, 2e-2):
        c = stability.classify(h, 1e-3, 33.0, stability.COMPLIANT)
        assert c["stable"], (h, c.get("ptp"), c.get("why"))
    assert not stability.classify(1e-2, 1e-3, 33.0)["stable"], "the rigid vehicle chatters"


def test_model_exchange_with_the_compliant_drive_agrees_with_co_simulation():
    # fmpy's CVode integrating all ten states against the FMU's own integrator.
    import numpy as np
    from fmpy import simulate_fmu

    path = built("TrackedVehicle")
    sig = np.array([(0.0, 20.0, 14.0), (3.0, 20.0, 14.0)],
                   dtype=[("time", float), ("omegaLeft", float), ("omegaRight", float)])
    out = ["u", "v", "r", "sprocketTorqueLeft"]
    runs = [simulate_fmu(path, fmi_type=t, stop_time=3.0, output_interval=0.01, input=sig,
                         output=out, start_values=DRIVE) for t in ("ModelExchange", "CoSimulation")]
    me, cs = (np.array([r[k] for k in out]).T for r in runs)
    assert np.max(np.abs(me - cs).max(axis=0) / np.abs(cs).max(axis=0)) < 1e-4
    assert cs[-1, 2] > 0.3, "the vehicle turned"

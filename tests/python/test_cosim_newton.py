"""The Newton master (interface values at the step end solved through FMU state, inputs as lines
over the step), the command timing, the Model Exchange reference, and a plain master that
gives today's results, against the monolithic reference (tests/python/test_cosim.py's
manoeuvre; docs/cosim.md has the measured numbers)."""

import numpy as np
import pytest

from test_cosim import SCHEDULE, T_END, cosim, reference  # noqa: F401  (fixtures)


def test_newton_converges_in_few_passes_and_beats_zero_order_hold_at_10_ms(cosim, reference):
    from tvfmu.cosim import fmpy_master

    held = fmpy_master.run(cosim.System("torque"), T_END, 0.01, SCHEDULE)
    solved = fmpy_master.run(cosim.System("torque"), T_END, 0.01, SCHEDULE, newton=True)
    e_held = cosim.coupling_error(held, reference)[0]
    e_newton, per = cosim.coupling_error(solved, reference)
    # Measured 1.5e-2 and 9.0e-5; 2.0 passes per step on average.
    assert e_newton < 3e-4 and e_newton < e_held / 30, (e_held, per)
    passes = solved["passes"]
    assert len(passes) == 800 and passes.mean() < 3 and passes.max() < 20, passes.max()


def test_steps_split_after_a_command_change_follow_the_transient_it_starts(cosim, reference):
    """The steering step at 4 s starts a transient faster than 10 ms: with that macro step taken
    in ten communication steps the yaw rate's error after it halves (measured 9.0e-5 ->
    4.4e-5); the record stays on the 10 ms grid."""
    from tvfmu.cosim import fmpy_master

    def run(refine):
        return fmpy_master.run(cosim.System("torque"), T_END, 0.01, SCHEDULE, newton=True,
                               refine=refine)

    coarse, fine = run(1), run(10)
    assert np.array_equal(coarse["time"], fine["time"])
    assert len(fine["passes"]) == len(coarse["passes"]) + 2 * 9
    e = [cosim.coupling_error(r, reference, names=("r",))[0] for r in (coarse, fine)]
    assert e[1] < 0.7 * e[0], e


def test_newton_converges_in_speed_causality_where_the_fixed_point_iteration_does_not(cosim):
    """The fixed-point map's gain is h Rs^2 mu Fz / (eps J) >> 1: iterating it makes the step
    worse. Newton with the step's sensitivity (halved where a full step would raise the
    residual) converges in every step once the FMUs integrate to 1e-9 (at 1e-6 the ground's
    stiffness turns the hull speed's integration error into load-torque noise above Newton's
    tolerance): measured 0.31 (hold), 0.36 (3 fixed-point passes), 0.12 (Newton, 3.4 passes
    per step, at most 14)."""
    from tvfmu.cosim import fmpy_master

    schedule = [(0.0, 3.0, 1.0), (1.0, 3.0, 1.69)]
    ref = cosim.monolithic(2.0, 0.001, schedule)

    def run(**kw):
        r = fmpy_master.run(cosim.System("speed"), 2.0, 0.01, schedule, tolerance=1e-9, **kw)
        return r, cosim.coupling_error(r, ref)[0]

    (_, held), (_, fixed), (solved, e_newton) = run(), run(iterations=3), run(newton=True)
    assert e_newton < held / 2 and e_newton < fixed / 2, (held, fixed, e_newton)
    assert solved["passes"].max() < 20  # the pass limit: every step converged


@pytest.mark.parametrize("flag, jacobian, message", [
    ("can_roll_back", "step", "canGetAndSetFMUstate"),
    ("can_differentiate", "partial", "providesDirectionalDerivative"),
    ("can_interpolate", "step", "canInterpolateInputs"),
])
def test_newton_is_refused_without_what_it_uses(cosim, monkeypatch, flag, jacobian, message):
    from tvfmu.cosim import fmpy_master

    monkeypatch.setattr(fmpy_master, flag, lambda path: False)
    with pytest.raises(RuntimeError, match=message) as e:
        fmpy_master.run(cosim.System("torque"), 0.1, 0.01, SCHEDULE, newton=True,
                        jacobian=jacobian)
    assert "\n" not in str(e.value)


def test_a_command_step_reaches_the_vehicle_when_it_happens(cosim, reference):
    """Passing the drive's outputs on again after the command is set: the yaw rate's error from
    the steering step at 4 s falls (measured 1.5e-2 -> 4.1e-3 at 10 ms)."""
    from tvfmu.cosim import fmpy_master

    def r_error(feedthrough):
        r = fmpy_master.run(cosim.System("torque"), T_END, 0.01, SCHEDULE,
                            command_feedthrough=feedthrough)
        return cosim.coupling_error(r, reference, names=("r",))[0]

    late, on_time = r_error(False), r_error(True)
    assert on_time < late / 2, (late, on_time)


def test_the_plain_master_is_gauss_seidel_with_the_commands_of_the_step_start(cosim, tmp_path):
    """Without derivatives, Newton or command feedthrough the master is what it is in every
    importer: the same as a bare fmpy loop, bit for bit."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from tvfmu.cosim import fmpy_master
    from tvfmu.cosim.systems import fmu_path, schedule_at

    system, h, n = cosim.System("torque"), 0.01, 150
    ours = fmpy_master.run(system, n * h, h, SCHEDULE)
    f, vr = {}, {}
    for key, mid in (("drive", system.drive_id), ("vehicle", system.vehicle_id)):
        md = read_model_description(str(fmu_path(mid)))
        unzipped = extract(str(fmu_path(mid)), str(tmp_path / key))
        f[key] = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=mid,
                           instanceName=key)
        f[key].instantiate()
        f[key].setupExperiment(tolerance=1e-6, startTime=0.0, stopTime=n * h)
        f[key].enterInitializationMode()
        vr[key] = {v.name: v.valueReference for v in md.modelVariables}

    def command(t):
        f["drive"].setReal([vr["drive"]["speedCommand"], vr["drive"]["steerRatio"]],
                           list(schedule_at(SCHEDULE, t)))

    def pass_on(src):
        for c in system.connections:
            if c.src == src:
                f[c.dst].setReal([vr[c.dst][c.dst_var]], f[src].getReal([vr[src][c.src_var]]))

    command(0.0)
    for src in ("drive", "vehicle", "drive"):
        pass_on(src)
    for x in f.values():
        x.exitInitializationMode()
    u = [f["vehicle"].getReal([vr["vehicle"]["u"]])[0]]
    for k in range(n):
        command(k * h)
        f["vehicle"].doStep(k * h, h)
        pass_on("vehicle")
        f["drive"].doStep(k * h, h)
        pass_on("drive")
        u.append(f["vehicle"].getReal([vr["vehicle"]["u"]])[0])
    for x in f.values():
        x.terminate()
        x.freeInstance()
    assert np.array_equal(ours["u"], np.array(u))


def test_the_model_exchange_pair_agrees_with_the_monolithic_reference(cosim):
    """Both FMUs' Model Exchange interfaces as one ODE (fmpy's CVode, event iteration of both)
    against drivetrain-monolithic, through a drive saturation and a command step."""
    from tvfmu.cosim import model_exchange

    schedule = [(0.0, 3.0, 1.0), (0.6, 3.0, 1.4)]
    ref = cosim.monolithic(1.0, 0.001, schedule)
    me = model_exchange.run(cosim.System("torque"), 1.0, 0.001, schedule, rtol=1e-7)
    err, per = cosim.coupling_error(me, ref)
    assert err < 1e-5, per

"""A co-simulation master of our own, on fmpy: fixed communication step, Gauss-Seidel or Jacobi.

Gauss-Seidel steps first the FMU whose coupling outputs are states (no direct feedthrough:
the drive in speed causality, the vehicle in torque causality), passes its new outputs on, then
steps the other with them. Jacobi steps both with the values of the start of the step.

Optional step iteration with rollback (``iterations > 1``: repeat each macro step from the saved
FMU states, holding the interface values the previous pass ended with, i.e. those at ``t + h``:
a fixed-point iteration of the implicit coupling) needs ``canGetAndSetFMUstate`` in
both FMUs' modelDescription.xml; :func:`can_roll_back` reads it, and :func:`run` refuses to
iterate without it instead of silently not iterating.

With ``derivatives=True`` (second order; FMI 2.0 FMUs with ``canInterpolateInputs`` and
``maxOutputDerivativeOrder >= 1``, which :func:`can_interpolate` reads) each coupling signal
passes with its first time derivative, so that an input is a line over the step instead of a
constant: the FMU stepped first extrapolates the other's outputs from the start of the step
(``y(t) + y'(t) (s - t)``, ``y'`` from ``fmi2GetRealOutputDerivatives``); in Gauss-Seidel the one
stepped second interpolates the first's, along the chord from their values at the start to those
at the end (``y(t) + (y(t + h) - y(t)) (s - t) / h``). The chord is what makes the 10 ms step
stable in torque causality: the vehicle's derivative at the end of its step is that of its own
extrapolated input, and passed on it sets the drive's torque slope off by a term that grows from
step to step. The extrapolation stays explicit: where a loop through both FMUs is faster than
the step (20 ms; speed causality, the load torque's stiffness), it oscillates where holding
does not.

With ``newton=True`` each macro step is solved for the interface values at its end by Newton's
method through FMU state, the inputs lines between the start and the iterated end values
(:mod:`tvfmu.cosim.newton`: interface-Jacobian-based co-simulation, implicit and second order);
it needs rollback, input and output derivatives, and with ``jacobian="partial"`` directional
derivatives. The result then has ``passes``, the number of passes of each macro step.

The commands are the system's external inputs, piecewise constant: with
``command_feedthrough`` (the default with derivatives or Newton) the drive's outputs are passed on
again after a command is set, so that a command's step reaches the vehicle at the communication
point where it happens, as in the monolithic reference (the drive torque answers the command
directly). Without it, as in libcosim and fmucontainer, the vehicle sees the drive's outputs of
before the change for one more step. With ``refine > 1`` the first macro step, and the one
that starts at each command change, is taken in ``refine`` equal communication steps: a
command's step starts a transient of the sprockets against the ground that is faster than a
coarse step, which no line over the step follows (recording stays on the grid of ``h``; with
Newton, ``passes`` has one entry per communication step).

FMI 2.0 and FMI 3.0 FMUs both run (tvfmu.fmu.FMU speaks either).
"""

from __future__ import annotations

import numpy as np

from ..fmu import FMU, read_model_description
from . import newton as _newton
from .systems import COMMANDS, System, fmu_path, schedule_at


def can_roll_back(path) -> bool:
    cs = read_model_description(path).coSimulation
    return bool(cs.canGetAndSetFMUstate) if cs is not None else False


def can_interpolate(path) -> bool:
    md = read_model_description(path)
    cs = md.coSimulation
    return (md.fmiVersion == "2.0" and cs is not None and bool(cs.canInterpolateInputs)
            and int(cs.maxOutputDerivativeOrder or 0) >= 1)


def can_differentiate(path) -> bool:
    cs = read_model_description(path).coSimulation
    return bool(cs.providesDirectionalDerivative) if cs is not None else False


def run(system: System, t_end, h, schedule, algorithm="gauss-seidel", iterations=1,
        tolerance=1e-6, record_every=1, derivatives=False, newton=False, jacobian="step",
        newton_tolerance=1e-8, max_passes=20, command_feedthrough=None, refine=1):
    """Runs the coupled system from rest to ``t_end`` with communication step ``h`` (with
    ``derivatives``, passing the coupling signals' first derivatives too; with ``newton``,
    solving each step's interface values to ``newton_tolerance`` in at most ``max_passes``
    passes, the Jacobian ``"step"`` or ``"partial"``; the module's text says the rest). Returns
    a dict of numpy arrays: ``time``, the vehicle's channels, the drive's, ``omegaLeft/Right``
    (from whichever FMU owns them) and ``controllerIntegralLeft/Right``; with ``newton`` also
    ``passes``, per communication step."""
    if algorithm not in ("gauss-seidel", "jacobi"):
        raise ValueError(f"unknown algorithm {algorithm!r}")
    system.check_fmus()
    paths = {"drive": fmu_path(system.drive_id), "vehicle": fmu_path(system.vehicle_id)}
    if newton and iterations > 1:
        raise ValueError("newton and iterations > 1 are two ways of iterating a step: choose one")
    if newton and jacobian not in _newton.JACOBIANS:
        raise ValueError(f"unknown jacobian {jacobian!r} (one of {', '.join(_newton.JACOBIANS)})")
    if (iterations > 1 or newton) and not all(can_roll_back(p) for p in paths.values()):
        raise RuntimeError("step iteration needs canGetAndSetFMUstate = true in both FMUs")
    if newton and jacobian == "partial" and not all(can_differentiate(p) for p in paths.values()):
        raise RuntimeError("the partial Jacobian needs providesDirectionalDerivative = true in "
                           "both FMUs")
    if (derivatives or newton) and not all(can_interpolate(p) for p in paths.values()):
        raise RuntimeError("derivatives need FMI 2.0 FMUs with canInterpolateInputs = true and "
                           "maxOutputDerivativeOrder >= 1")
    inst = {k: FMU(p, f"{k}-{system.causality}") for k, p in paths.items()}
    if command_feedthrough is None:
        command_feedthrough = derivatives or newton
    newton = dict(jacobian=jacobian, tolerance=newton_tolerance, max_passes=max_passes) if newton \
        else None
    try:
        return _run(system, inst, t_end, h, schedule, algorithm, iterations, tolerance,
                    record_every, derivatives or bool(newton), newton, command_feedthrough, refine)
    finally:
        for i in inst.values():
            i.close(terminate=True)


def _run(system, inst, t_end, h, schedule, algorithm, iterations, tolerance, record_every,
         derivatives, newton, command_feedthrough, refine):
    drive, veh = inst["drive"], inst["vehicle"]
    for k, v in system.drive_params().items():
        drive.set(k, v)
    for k, v in system.vehicle_params().items():
        veh.set(k, v)
    n_steps = int(round(t_end / h))
    for i in inst.values():
        i.setup(tolerance, 0.0, n_steps * h)
    conns = [(inst[c.src], inst[c.src].vr(c.src_var), inst[c.dst], inst[c.dst].vr(c.dst_var),
              c.src) for c in system.connections]
    cmd_vr = [drive.vr(n) for n in COMMANDS]

    latest = {}  # (destination, value reference) -> (value, derivative) last passed on

    def propagate(src_key, rates=True):
        """Passes `src_key`'s outputs on; with derivatives (not in Initialization Mode, where
        the standard has none), with their time derivatives."""
        for s, svr, d, dvr, key in conns:
            if key == src_key:
                x = s.get_reals([svr])
                dx = s.get_output_derivatives([svr]) if derivatives and rates else None
                pass_on(d, dvr, x, dx, 0.0)
                latest[(d, dvr)] = (x, dx, 0.0)

    def chord(start, h):
        """Passes the first FMU's outputs on as the line from their values `start` at the
        step's start to their values now, at its end."""
        for (s, svr, d, dvr, _), x0 in zip(firsts, start):
            x = s.get_reals([svr])
            dx = [(x[0] - x0) / h]
            pass_on(d, dvr, x, dx, h)
            latest[(d, dvr)] = (x, dx, h)

    def pass_on(d, dvr, x, dx, back):
        """Sets `d`'s input to `x`, with `dx` to the line through `x` whose value `back`
        before its time is what `d` starts its step from."""
        if dx is None:
            d.set_reals([dvr], x)
            return
        d.set_reals([dvr], [x[0] - back * dx[0]])
        d.set_input_derivatives([dvr], dx)

    def command(t):
        vn, n = schedule_at(schedule, t)
        drive.set_reals(cmd_vr, [vn, n])

    command(0.0)
    propagate("drive", rates=False)
    propagate("vehicle", rates=False)
    propagate("drive", rates=False)
    for i in inst.values():
        i.exit_initialization()
    if derivatives:
        propagate("drive")
        propagate("vehicle")

    # One read per FMU and run of consecutive channels of that FMU, in the columns' order.
    reads = []
    for key, var, _ in system.recorded:
        if reads and reads[-1][0] is inst[key]:
            reads[-1][1].append(inst[key].vr(var))
        else:
            reads.append((inst[key], [inst[key].vr(var)]))
    rows = []

    def record(t):
        row = [t]
        for i, vrs in reads:
            row += i.get_reals(vrs)
        rows.append(row)

    record(0.0)
    first, second = ("drive", "vehicle") if system.causality == "speed" else ("vehicle", "drive")
    firsts = [c for c in conns if c[4] == first]
    if newton:
        iface = _newton.Interface([(s, svr, d, dvr) for s, svr, d, dvr, _ in conns],
                                  [_newton.scale(s.var(c.src_var)) for (s, *_), c in
                                   zip(conns, system.connections)])
        passes = []
    def advance(t, h):
        saved = None
        if iterations > 1 or newton:
            saved = {key: i.get_state() for key, i in inst.items()}
        if newton:
            by_fmu = {inst[key]: state for key, state in saved.items()}
            passes.append(_newton.step(iface, by_fmu, t, h, **newton)[0])
        for it in range(iterations if not newton else 0):
            if it > 0:
                # The FMU state holds the inputs too: restore, then pass on the interface
                # values of the previous pass (those at t + h) and the command again.
                for key, i in inst.items():
                    i.set_state(saved[key])
                for (d, dvr), (x, dx, back) in latest.items():
                    pass_on(d, dvr, x, dx, back)
                command(t)
            if algorithm == "gauss-seidel":
                start = [c[0].get_reals([c[1]])[0] for c in firsts] if derivatives else None
                inst[first].step(t, h)
                if derivatives:
                    chord(start, h)
                else:
                    propagate(first)
                inst[second].step(t, h)
                propagate(second)
            else:
                for i in inst.values():
                    i.step(t, h)
                propagate("drive")
                propagate("vehicle")
        if saved:
            for key, i in inst.items():
                i.free_state(saved[key])

    changes = {0} | {int(round(ts / h)) for ts, *_ in schedule if 0 < ts < n_steps * h}
    for k in range(n_steps):
        t = k * h
        command(t)
        if command_feedthrough:
            propagate("drive")
        if refine > 1 and k in changes:
            points = [t + j * (h / refine) for j in range(refine)] + [(k + 1) * h]
            for a, b in zip(points, points[1:]):
                advance(a, b - a)
        else:
            advance(t, h)
        if (k + 1) % record_every == 0 or k + 1 == n_steps:
            record((k + 1) * h)
    data = np.array(rows)
    result = {n: data[:, j] for j, n in enumerate(system.columns)}
    if newton:
        result["passes"] = np.array(passes)
    return result

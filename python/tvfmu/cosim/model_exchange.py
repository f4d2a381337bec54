"""A second reference beside ``drivetrain-monolithic``: the same two FMUs' Model Exchange
interfaces (FMI 2.0) integrated as one ODE by fmpy's CVode (BDF, dense Newton), each right-hand
side evaluation passing the coupling through as one model would: first the FMU whose coupled
outputs are states, then its partner (no algebraic loop in either causality). State events of
either FMU (the drives' saturation and power-limit switches, lift-off) stop the integration for
event iteration of both; a command step is a time event at its schedule time.
"""

from __future__ import annotations

import shutil

import numpy as np

from .systems import COMMANDS, System, fmu_path, schedule_at


class _Model:
    def __init__(self, key, path):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Model

        self.md = read_model_description(str(path))
        if self.md.fmiVersion != "2.0" or self.md.modelExchange is None:
            raise RuntimeError(f"{path}: the Model Exchange reference needs an FMI 2.0 Model "
                               "Exchange FMU")
        self.dir = extract(str(path))
        self.fmu = FMU2Model(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.modelExchange.modelIdentifier,
                             instanceName=key)
        self.fmu.instantiate()
        self.vars = {v.name: v.valueReference for v in self.md.modelVariables}
        self.nx = len(self.md.derivatives)
        self.nz = self.md.numberOfEventIndicators

    def vr(self, name):
        return self.vars[name]

    def close(self):
        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.dir, ignore_errors=True)


def run(system: System, t_end, dt, schedule, rtol=1e-9):
    """The coupled system from rest to ``t_end``, sampled every ``dt``; a dict of numpy arrays
    with the columns of :func:`tvfmu.cosim.fmpy_master.run` (``time``, the vehicle's channels,
    the drive's, ``omegaLeft/Right``)."""
    import ctypes

    from fmpy.sundials import CVodeSolver

    m = {k: _Model(k, fmu_path(mid)) for k, mid in (("drive", system.drive_id),
                                                    ("vehicle", system.vehicle_id))}
    try:
        drive, veh = m["drive"], m["vehicle"]
        for k, v in system.drive_params().items():
            drive.fmu.setReal([drive.vr(k)], [float(v)])
        for k, v in system.vehicle_params().items():
            veh.fmu.setReal([veh.vr(k)], [float(v)])
        first = "drive" if system.causality == "speed" else "vehicle"
        order = [(c.src, m[c.src].vr(c.src_var), m[c.dst], m[c.dst].vr(c.dst_var))
                 for c in sorted(system.connections, key=lambda c: c.src != first)]
        cmd = [drive.vr(n) for n in COMMANDS]

        def couple():
            for src, svr, d, dvr in order:
                d.fmu.setReal([dvr], m[src].fmu.getReal([svr]))

        def command(t):
            drive.fmu.setReal(cmd, list(map(float, schedule_at(schedule, t))))

        for x in m.values():
            x.fmu.setupExperiment(tolerance=rtol, startTime=0.0, stopTime=t_end)
            x.fmu.enterInitializationMode()
        command(0.0)
        for _ in range(2):
            couple()
        for x in m.values():
            x.fmu.exitInitializationMode()

        def event_iteration():
            for x in m.values():
                x.fmu.enterEventMode()
            again = True
            while again:
                couple()
                again = False
                for x in m.values():
                    again |= x.fmu.newDiscreteStates()[0]
            for x in m.values():
                x.fmu.enterContinuousTimeMode()

        event_iteration()
        parts, nx, nz = [], 0, 0  # (model, its first state, its first event indicator)
        for x in m.values():
            parts.append((x, nx, nz))
            nx, nz = nx + x.nx, nz + x.nz
        P = ctypes.POINTER(ctypes.c_double)

        def view(p, n):
            return np.ctypeslib.as_array(p, (n,))

        def each(fn):
            def call(p, n):
                a = view(p, n)
                for x, ox, oz in parts:
                    off, k = (oz, x.nz) if fn == "getEventIndicators" else (ox, x.nx)
                    buf = (ctypes.c_double * max(k, 1))()
                    if fn in ("setContinuousStates",):
                        buf[:k] = a[off:off + k]
                        getattr(x.fmu, fn)(ctypes.cast(buf, P), k)
                    elif k:
                        getattr(x.fmu, fn)(ctypes.cast(buf, P), k)
                        a[off:off + k] = buf[:k]
                if fn == "setContinuousStates":
                    couple()
            return call

        def set_time(t):
            for x in m.values():
                x.fmu.setTime(t)

        class _NoInput:
            def apply(self, t, *a, **k):
                pass

        solver = CVodeSolver(nx=nx, nz=nz, get_x=each("getContinuousStates"),
                             set_x=each("setContinuousStates"), get_dx=each("getDerivatives"),
                             get_z=each("getEventIndicators"),
                             get_nominals=each("getNominalsOfContinuousStates"),
                             set_time=set_time, input=_NoInput(), startTime=0.0, maxStep=dt,
                             relativeTolerance=rtol, maxNumSteps=100000)
        recorded = [(m[k], m[k].vr(v)) for k, v, _ in system.recorded]
        rows = [[0.0] + [x.fmu.getReal([vr])[0] for x, vr in recorded]]
        changes = sorted({ts for ts, *_ in schedule if 0.0 < ts < t_end})
        n = int(round(t_end / dt))
        t = 0.0
        for k in range(1, n + 1):
            target = k * dt
            while t < target - 1e-12:
                event, _, t = solver.step(t, target)
                set_time(t)
                for x in m.values():
                    x.fmu.completedIntegratorStep()
                at_change = any(abs(t - c) < 1e-9 for c in changes)
                if at_change:
                    command(t)
                if event or at_change:
                    event_iteration()
                    solver.reset(t)
            rows.append([t] + [x.fmu.getReal([vr])[0] for x, vr in recorded])
        data = np.array(rows)
        return {name: data[:, j] for j, name in enumerate(system.columns)}
    finally:
        for x in m.values():
            x.close()

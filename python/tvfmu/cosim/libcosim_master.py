"""The coupled system in libcosim (libcosimpy), from an OSP system structure file.

libcosim's fixed-step algorithm steps all simulators from the same communication point and
then transfers the outputs (Jacobi). The run always happens in a child process
(``python -m tvfmu.cosim.libcosim_master``): libcosim can take the whole process down with a
segmentation fault when an FMU fails to load, and a test must see that as a failure, not die.

:func:`write_osp` writes ``OspSystemStructure.xml`` (the parameters as initial values, the
connections, the step size); :func:`run` runs it in a subprocess and returns the recorded
channels like :func:`tvfmu.cosim.fmpy_master.run`.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from .systems import DRIVE_CHANNELS, VEHICLE_CHANNELS, System, fmu_path, schedule_at

OSP_NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"


def _initial_value(name, value):
    if isinstance(value, bool):
        inner = f'<Boolean value="{str(value).lower()}"/>'
    elif isinstance(value, int) and name == "nSections":
        inner = f'<Integer value="{value}"/>'
    else:
        inner = f'<Real value="{float(value)!r}"/>'
    return f'        <InitialValue variable={quoteattr(name)}>{inner}</InitialValue>'


def write_osp(system: System, h, directory, schedule=((0.0, 0.0, 1.0),)) -> Path:
    """Writes ``directory/OspSystemStructure.xml`` for ``system`` at communication step ``h``;
    the FMUs are referenced by relative path. The schedule's value at t = 0 goes in as the
    drive's initial inputs."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    vn, n = schedule_at(schedule, 0.0)
    sims = []
    for name, model_id, params in (
            ("drive", system.drive_id, {**system.drive_params(), "speedCommand": vn, "steerRatio": n}),
            ("vehicle", system.vehicle_id, system.vehicle_params())):
        src = os.path.relpath(fmu_path(model_id), directory)
        values = "\n".join(_initial_value(k, v) for k, v in params.items())
        sims.append(f'    <Simulator name="{name}" source={quoteattr(src)} stepSize="{h!r}">\n'
                    f'      <InitialValues>\n{values}\n      </InitialValues>\n    </Simulator>')
    conns = "\n".join(
        f'    <VariableConnection>\n      <Variable simulator="{c.src}" name="{c.src_var}"/>\n'
        f'      <Variable simulator="{c.dst}" name="{c.dst_var}"/>\n    </VariableConnection>'
        for c in system.connections)
    xml = (f'<?xml version="1.0" encoding="UTF-8"?>\n'
           f'<OspSystemStructure xmlns="{OSP_NS}" version="0.1">\n'
           f'  <StartTime>0.0</StartTime>\n  <BaseStepSize>{h!r}</BaseStepSize>\n'
           f'  <Algorithm>fixedStep</Algorithm>\n'
           f'  <Simulators>\n' + "\n".join(sims) + '\n  </Simulators>\n'
           f'  <Connections>\n{conns}\n  </Connections>\n</OspSystemStructure>\n')
    path = directory / "OspSystemStructure.xml"
    path.write_text(xml)
    return path


def run(system: System, t_end, h, schedule, timeout=300):
    """Runs the system in libcosim in a child process; returns a dict of numpy arrays."""
    with tempfile.TemporaryDirectory(prefix="tv-libcosim-") as d:
        osp = write_osp(system, h, d, schedule)
        out = Path(d) / "result.npz"
        cmd = [sys.executable, "-m", "tvfmu.cosim.libcosim_master", str(osp), str(out),
               "--t-end", repr(t_end), "--h", repr(h), "--causality", system.causality,
               "--schedule", json.dumps(list(map(list, schedule)))]
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(
            [str(Path(__file__).resolve().parents[2]), env.get("PYTHONPATH", "")])
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
        if p.returncode != 0:
            raise RuntimeError(f"libcosim run failed (exit code {p.returncode}, a negative one is "
                               f"a signal):\n{p.stdout}\n{p.stderr}")
        data = np.load(out)
        return {k: data[k] for k in data.files}


def _child(osp, out, t_end, h, causality, schedule):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    ex = CosimExecution.from_osp_config_file(str(osp))
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    vrs = {name: {v.name.decode(): v.reference for v in ex.slave_variables(i)}
           for name, i in index.items()}
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    manip = CosimManipulator.create_override()
    ex.add_manipulator(manip)
    own = "drive" if causality == "speed" else "vehicle"
    channels = [("vehicle", n) for n in VEHICLE_CHANNELS]
    channels += [("drive", n) for n in (*DRIVE_CHANNELS, "controllerIntegralLeft",
                                        "controllerIntegralRight")]
    channels += [(own, "omegaLeft"), (own, "omegaRight")]
    names = ["time", *VEHICLE_CHANNELS, *DRIVE_CHANNELS, "controllerIntegralLeft",
             "controllerIntegralRight", "omegaLeft", "omegaRight"]
    drive, cmd_vr = index["drive"], [vrs["drive"]["speedCommand"], vrs["drive"]["steerRatio"]]

    def record(t):
        row = [t]
        for sim, n in channels:
            row.append(obs.last_real_values(index[sim], [vrs[sim][n]])[0])
        return row

    n_steps = int(round(t_end / h))
    rows = []
    last_cmd = None
    for k in range(n_steps):
        t = k * h
        cmd = schedule_at(schedule, t)
        if k > 0 and cmd != last_cmd:
            manip.slave_real_values(drive, cmd_vr, list(cmd))
        last_cmd = cmd
        if not ex.step():
            raise RuntimeError(f"libcosim step failed at t = {t}")
        rows.append(record((k + 1) * h))
    # The last-value observer sees values after each step only: the rows start at t = h.
    data = np.array(rows)
    np.savez(out, **{n: data[:, j] for j, n in enumerate(names)})


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m tvfmu.cosim.libcosim_master",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("osp")
    ap.add_argument("out")
    ap.add_argument("--t-end", type=float, required=True)
    ap.add_argument("--h", type=float, required=True)
    ap.add_argument("--causality", choices=("speed", "torque"), required=True)
    ap.add_argument("--schedule", required=True)
    a = ap.parse_args(argv)
    _child(a.osp, a.out, a.t_end, a.h, a.causality, [tuple(s) for s in json.loads(a.schedule)])


if __name__ == "__main__":
    main()

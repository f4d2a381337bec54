"""Maps the stability of explicit speed-causality coupling, communication step against slip
regularisation eps and drive inertia J (Gauss-Seidel, our fmpy master), into a JSON table.

Manoeuvre: from rest, commanded 3 m/s straight, 3 s: from about 1.5 s the vehicle runs straight
at constant speed, i.e. at zero slip, where the load torque's sensitivity to sprocket speed is
largest (Rs^2 mu Fz / eps). A run counts as unstable when it fails (an FMU error or non-finite
values) or the load torque still oscillates over the last 0.5 s by more than 500 N.m
peak-to-peak (the steady value is ~0).

The same map for the compliant final drive of TrackedVehicle (COMPLIANT: shaft stiffness,
damping and sprocket inertia, docs/cosim.md), at the realistic drive inertia; for each of its
runs also the coupling error against the rigid monolithic reference (``error``) and against
the compliant pair at 0.1 ms (``error_fine``, the coupling error alone: the monolithic
reference has no shaft).

    python -m tvfmu.cosim.stability [--out docs/cosim/stability.json]
"""
import json
import sys
from pathlib import Path

from ..cli import Parser, main_guard, output_file
from ..fmu import ROOT, FMUError

SCHEDULE = [(0.0, 3.0, 1.0)]
T_END = 3.0
STEPS = (1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 2e-2, 3e-2)
# The compliant final drive (docs/cosim.md says where the values come from).
COMPLIANT = {"shaftStiffness": 2e5, "shaftDamping": 300.0, "sprocketInertia": 1.0}
DRIVE_INERTIA = 33.0


def _run(h, params):
    from . import fmpy_master
    from .systems import System

    return fmpy_master.run(System("speed", params), T_END, h, SCHEDULE,
                           record_every=max(1, int(round(0.01 / h))))


def classify(h, eps, inertia, drive=None):
    """Stable or not, and why; with ``drive`` (the compliant final drive's parameters) the run
    itself too, under ``run``."""
    import numpy as np

    try:
        r = _run(h, {"slipRegularization": eps, "driveInertia": inertia, **(drive or {})})
    except FMUError as e:  # an FMU error is an instability too
        return {"stable": False, "why": str(e).splitlines()[0][:120]}
    tq = r["sprocketTorqueLeft"]
    if not np.all(np.isfinite(tq)):
        return {"stable": False, "why": "non-finite"}
    last = r["time"] > T_END - 0.5
    ptp = float(np.ptp(tq[last]))
    out = {"stable": ptp < 500.0, "ptp": ptp, "u_end": float(r["u"][-1])}
    return {**out, "run": r} if drive else out


def compliant_rows(eps_values):
    """The compliant drive's rows, each with its coupling errors (see the module doc)."""
    from .systems import coupling_error, monolithic

    rows = []
    for eps in eps_values:
        ref = monolithic(T_END, 1e-3, SCHEDULE, {"slipRegularization": eps,
                                                 "driveInertia": DRIVE_INERTIA})
        fine = None
        for h in sorted(STEPS):
            c = classify(h, eps, DRIVE_INERTIA, COMPLIANT)
            r = c.pop("run", None)
            if r is not None and c["stable"]:
                c["error"] = coupling_error(r, ref)[0]
                # The finest step's run is the reference of the others (None: itself).
                c["error_fine"] = None if fine is None else coupling_error(r, fine)[0]
                fine = r if fine is None else fine
            rows.append({"eps": eps, "J": DRIVE_INERTIA, "h": h, "drive": COMPLIANT, **c})
            print(rows[-1], flush=True)
    return rows


def parser():
    ap = Parser("python -m tvfmu.cosim.stability", __doc__)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "cosim" / "stability.json",
                    help="the JSON table to write (its folder is created if missing; "
                         "default: %(default)s)")
    return ap


def main(argv=None):
    a = parser().parse_args(argv)
    output_file(a.out, make_folder=True)
    from .systems import System

    System("speed").check_fmus()
    a.out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    for eps in (1e-3, 1e-2, 1e-1):
        for inertia in (3.3, 33.0, 330.0):
            for h in STEPS:
                c = classify(h, eps, inertia)
                rows.append({"eps": eps, "J": inertia, "h": h, **c})
                print(rows[-1], flush=True)
    rows += compliant_rows((1e-3, 1e-2, 1e-1))
    a.out.write_text(json.dumps(rows, indent=1))
    print(f"wrote {a.out}", file=sys.stderr)
    from . import doc
    if a.out.resolve() == (doc.DATA / "stability.json").resolve() and doc.update():
        print(f"wrote {doc.DOC}'s stability table", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main_guard("python -m tvfmu.cosim.stability", main))

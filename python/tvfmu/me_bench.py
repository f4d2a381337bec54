"""The Fig. 11 turn (5.6 m/s, steer ratio 1.69, 60 s, outputs every 10 ms) through fmpy as
Model Exchange (fmpy's CVode integrating the FMU's derivatives) beside Co-Simulation (the FMU's
own integrator), both by ``fmpy.simulate_fmu`` at rtol 1e-6, with the scaled final-state error
of each against a reference run at rtol 1e-10 (Co-Simulation). :func:`run` returns the numbers;
scripts/bench prints them.

    from tvfmu.me_bench import run
    r = run()          # {"cs": {"seconds": ..., "error": ...}, "me": {...}, ...}
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from .kinematics import sprocket_speeds
from .slave import STATES, fmu_default_path

VN, N = 5.6, 1.69
T_END = 60.0
H = 0.01
RTOL = 1e-6
SCALE = np.array([1.0, 1.0, 1e-2, 1e-2, 1e-2, 1e-3])  # the FMU's nominals (its atol scales)


def _simulate(path, fmi_type, rtol):
    from fmpy import simulate_fmu

    wl, wr = sprocket_speeds(N, VN)
    start = {"u": VN, "omegaLeft": wl, "omegaRight": wr}
    if fmi_type == "CoSimulation":
        start["relativeTolerance"] = rtol
    t0 = time.perf_counter()
    r = simulate_fmu(str(path), fmi_type=fmi_type, start_values=start, stop_time=T_END,
                     output_interval=H, relative_tolerance=rtol if fmi_type != "CoSimulation"
                     else None, output=list(STATES))
    seconds = time.perf_counter() - t0
    return seconds, np.array([r[s][-1] for s in STATES]), len(r)


def run(fmu_path=None, reps=3):
    """Median wall time of each interface's run (of ``reps``), its scaled final-state error
    against the rtol 1e-10 Co-Simulation reference, and the ratio ME / CS."""
    path = fmu_path or fmu_default_path()
    _, ref, _ = _simulate(path, "CoSimulation", 1e-10)
    out = {"case": f"Fig. 11: {VN} m/s, n {N}, {T_END:g} s, outputs every {H:g} s, rtol {RTOL:g}"}
    for key, fmi_type in (("cs", "CoSimulation"), ("me", "ModelExchange")):
        runs = [_simulate(path, fmi_type, RTOL) for _ in range(reps)]
        y = runs[-1][1]
        out[key] = {
            "interface": fmi_type + (" (fmpy's CVode)" if key == "me" else " (the FMU's integrator)"),
            "seconds": statistics.median(r[0] for r in runs),
            "error": float(np.max(np.abs(y - ref) / (np.abs(ref) + SCALE))),
            "samples": runs[-1][2],
        }
    out["me_over_cs"] = out["me"]["seconds"] / out["cs"]["seconds"]
    return out


def report(r):
    """The numbers as lines of text."""
    lines = [r["case"]]
    for key in ("cs", "me"):
        x = r[key]
        lines.append(f"  {x['interface']:<44} {x['seconds'] * 1e3:8.1f} ms   "
                     f"final-state error {x['error']:.1e}")
    lines.append(f"  Model Exchange / Co-Simulation time: {r['me_over_cs']:.2f}")
    return "\n".join(lines)


def main(argv=None):
    import argparse

    ap = argparse.ArgumentParser(prog="python -m tvfmu.me_bench", description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu", help="the TrackedVehicle FMU (default: where tvfmu.fmu finds it)")
    ap.add_argument("--reps", type=int, default=3, help="runs per interface (median)")
    args = ap.parse_args(argv)
    if args.reps < 1:
        ap.error(f"--reps {args.reps}: at least 1")
    print(report(run(args.fmu, args.reps)))


if __name__ == "__main__":
    main()

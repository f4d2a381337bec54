"""Measures the coupling error against the communication step, per causality and master (our
fmpy master: Gauss-Seidel and Jacobi with zero-order hold, Gauss-Seidel and Jacobi passing first
derivatives, Newton on the interface through FMU state), with the monolithic solution as
reference, on the tests' manoeuvre and a second one; checks the Model Exchange reference (both
FMUs' ME interfaces as one ODE) against the monolithic one; writes a JSON table and a log-log
plot.

    python -m tvfmu.cosim.convergence [out-dir]     (default docs/cosim)
"""
import json
import sys
from pathlib import Path

from ..cli import Parser, main_guard, output_dir
from ..fmu import ROOT

SCHEDULE = [(0.0, 3.0, 1.0), (4.0, 3.0, 1.69)]
T_END = 8.0
STEPS = (0.02, 0.01, 0.005, 0.002, 0.001)
# A second manoeuvre: faster, a milder turn earlier (run at 10 and 1 ms).
MANOEUVRES = {"tests": SCHEDULE, "second": [(0.0, 4.0, 1.0), (3.0, 4.0, 1.45)]}
SECOND_STEPS = (0.01, 0.001)
# master -> the keywords of fmpy_master.run
MASTERS = {"gauss-seidel": {}, "jacobi": {"algorithm": "jacobi"},
           "derivatives": {"derivatives": True},
           "derivatives-jacobi": {"algorithm": "jacobi", "derivatives": True},
           "newton": {"newton": True, "tolerance": 1e-9}}
# Newton with the macro steps at the start and at each command change split (tests' manoeuvre,
# torque causality, 10 and 1 ms).
REFINED = {**MASTERS["newton"], "refine": 10}
# What the issue asks of the masters (docs/cosim.md states them beside the measured numbers).
TARGETS = {"derivatives_10ms": 2e-3, "order_ratio": 30.0, "best_10ms": 1e-4}
ME_RTOL = 1e-8


def parser():
    ap = Parser("python -m tvfmu.cosim.convergence", __doc__)
    ap.add_argument("out", nargs="?", type=Path, default=ROOT / "docs" / "cosim",
                    help="folder for convergence.json and coupling_error.png (created if missing; "
                         "default: %(default)s)")
    return ap


def main(argv=None):
    out = output_dir(parser().parse_args(argv).out)
    from . import fmpy_master
    from .systems import System, coupling_error, monolithic, monolithic_binary

    for causality in ("speed", "torque"):  # what the runs need, before any of them
        System(causality).check_fmus()
    if not monolithic_binary().exists():
        monolithic(T_END, 0.001, SCHEDULE)  # raises the one line naming the missing binary

    out.mkdir(parents=True, exist_ok=True)
    from . import model_exchange
    rows = []
    for name, schedule in MANOEUVRES.items():
        ref = monolithic(T_END, 0.001, schedule)
        for caus in ("speed", "torque"):
            me = model_exchange.run(System(caus), T_END, 0.001, schedule, rtol=ME_RTOL)
            rows.append({"manoeuvre": name, "causality": caus, "algorithm": "model-exchange",
                         "h": None, "error": coupling_error(me, ref)[0]})
            print(rows[-1], flush=True)
            for alg, kw in MASTERS.items():
                for h in STEPS if name == "tests" else SECOND_STEPS:
                    r = fmpy_master.run(System(caus), T_END, h, schedule, **kw)
                    row = {"manoeuvre": name, "causality": caus, "algorithm": alg, "h": h,
                           "error": coupling_error(r, ref)[0]}
                    if "passes" in r:
                        row |= {"passes": float(r["passes"].mean()),
                                "max_passes": int(r["passes"].max()),
                                "error_vs_me": coupling_error(r, me)[0]}
                    rows.append(row)
                    print(rows[-1], flush=True)
            for h in SECOND_STEPS if name == "tests" and caus == "torque" else ():
                r = fmpy_master.run(System(caus), T_END, h, schedule, **REFINED)
                rows.append({"manoeuvre": name, "causality": caus, "algorithm": "newton-refined",
                             "h": h, "error": coupling_error(r, ref)[0],
                             "refine": REFINED["refine"]})
                print(rows[-1], flush=True)
    (out / "convergence.json").write_text(json.dumps({"targets": TARGETS, "rows": rows},
                                                     indent=1))
    rows = [r for r in rows if r["manoeuvre"] == "tests" and r["h"]
            and r["algorithm"] in MASTERS]
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for caus, color in (("speed", "C3"), ("torque", "C0")):
        for alg, style in (("gauss-seidel", "-o"), ("jacobi", "--s"), ("derivatives", ":^"),
                           ("derivatives-jacobi", ":v"), ("newton", "-.D")):
            pts = [(r["h"], r["error"]) for r in rows
                   if r["causality"] == caus and r["algorithm"] == alg]
            ax.loglog(*zip(*pts), style, color=color, label=f"{caus} causality, {alg}")
    ax.set_xlabel("communication step h [s]")
    ax.set_ylabel("coupling error (max over u, r, omega; relative)")
    ax.set_title("Drivetrain + vehicle: coupling error vs monolithic")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "coupling_error.png", dpi=120)
    print(f"wrote {out / 'convergence.json'} and {out / 'coupling_error.png'}", file=sys.stderr)
    from . import doc
    if out.resolve() == doc.DATA.resolve() and doc.update():
        print(f"wrote {doc.DOC}'s convergence table", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main_guard("python -m tvfmu.cosim.convergence", main))

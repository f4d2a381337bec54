"""Prints the benchmark table: the FMU through its C API, through fmpy and in dask sweeps,
against a NumPy/SciPy implementation of the same equations (tvfmu.reference).

    python -m tvfmu.bench [--quick] [--capi target/bench/fmu_capi.json] [--fmu FILE]
                          [--json FILE] [--no-sweep] [--doc docs/benchmarks.md] ...

``scripts/bench`` is the one command: it builds the FMU, runs the Rust C-API harness
(``cargo bench --bench fmu_capi``, which writes the JSON this module reads: rhs timings, the
60 s runs with their step and evaluation counts, the scaling runs, callgrind counts) and then
this module, which adds fmpy, dask and SciPy and prints one table.

Every figure is a median over repeated runs; every ratio is against a baseline measured in the
same invocation (machines here are shared and noisy: compare figures beside each other).

Accuracy (SciPy peer): the error of a run is that of its final state at 60 s against a
tight-tolerance reference (LSODA, rtol 1e-10, atol 1e-10 * SCALE), measured as
``max_i |y_i - y_ref_i| / (|y_ref_i| + SCALE_i)`` with ``SCALE`` the FMU's absolute-tolerance
scales (1 m, 1 m, 0.01 rad, 0.01 m/s, 0.01 m/s, 0.001 rad/s): the weighting the FMU's error
control uses. The FMU runs at its relativeTolerance 1e-6; SciPy's rtol (atol = rtol * SCALE) is
the loosest of a scan whose error is no larger than the FMU's, so SciPy is at least as accurate.
Where the FMU's error is below the reference's own resolution (how far the FMU at
relativeTolerance 1e-10 is from the reference), the bar is twice that difference instead.
See docs/benchmarks.md. This module is the command line (the standard library until its
arguments are checked); the measurements are in :mod:`tvfmu.bench_runs`, the table in
:mod:`tvfmu.bench_table`.
"""

from __future__ import annotations

import io
import json
import os
import platform
import sys
import time
from pathlib import Path

from .cli import Parser, TvfmuError, main_guard, output_file
from .fmu import fmu_path


def parser():
    ap = Parser("python -m tvfmu.bench", __doc__)
    ap.add_argument("--quick", action="store_true", help="fewer repetitions and cases")
    ap.add_argument("--capi", default="target/bench/fmu_capi.json",
                    help="JSON written by cargo bench --bench fmu_capi (default: %(default)s)")
    ap.add_argument("--fmu", default=str(fmu_path("TrackedVehicle")),
                    help="the TrackedVehicle FMU, FMI 2.0: the C-API figures are FMI 2.0's "
                         "(default: %(default)s)")
    ap.add_argument("--json", default=None, help="also write every figure to this JSON file")
    ap.add_argument("--no-sweep", action="store_true", help="skip the dask sweep")
    ap.add_argument("--peer", default=None,
                    help="stem of the text and JSON written by the CVODE peer, shown as section 8 "
                         "(e.g. target/bench/cvode_peer)")
    ap.add_argument("--model-exchange", default=None,
                    help="text written by cargo bench --bench model_exchange, shown as section 9")
    ap.add_argument("--options", default=None,
                    help="text written by cargo bench --bench options, shown as section 10")
    ap.add_argument("--bdf-uvr", default=None,
                    help="text written by the CVODE peer's bdf_uvr example, shown as section 11")
    ap.add_argument("--cosim", default=None,
                    help="text and JSON stem written by cvode-cosim (target/bench/cosim), section 12")
    ap.add_argument("--doc", default=None,
                    help="write the table into this Markdown file between its generated markers")
    return ap


def _inputs(a):
    """Every file the table needs, read before any measurement: one line for each that is
    missing or unreadable. Returns (the C-API figures, the extra sections' texts)."""
    def read(path, what):
        try:
            return Path(path).read_text()
        except OSError as e:
            raise TvfmuError(f"cannot read {what} {path}: {e.strerror} (scripts/bench writes it)") from None

    text = read(a.capi, "the C-API timings")
    try:
        capi = json.loads(text)
    except ValueError:
        capi = None
    if not isinstance(capi, dict) or not {"runs", "rhs"} <= capi.keys():
        raise TvfmuError(f"{a.capi} is not the JSON of cargo bench --bench fmu_capi")
    extra = {k: read(getattr(a, k), what) for k, what in (
        ("model_exchange", "the Model Exchange bench's text"), ("options", "the options bench's text"),
        ("bdf_uvr", "the bdf_uvr example's text")) if getattr(a, k)}
    for stem, what in ((a.peer, "the CVODE peer's output"), (a.cosim, "cvode-cosim's output")):
        for ext in (".txt", ".json") if stem else ():
            read(stem + ext, what)
    if a.doc:
        from .bench_doc import BEGIN, END

        doc = read(a.doc, "the document")
        if BEGIN not in doc or END not in doc:
            raise TvfmuError(f"{a.doc}: the markers {BEGIN!r} / {END!r} are missing")
    if a.json:
        output_file(a.json)
    return capi, extra


def _cpu_model():
    """The processor's name (Linux's /proc/cpuinfo, else the platform's): absolute times move
    with it, the same-run ratios much less."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown processor"


def main(argv=None):
    a = parser().parse_args(argv)
    capi, extra = _inputs(a)
    from .fmu import read_model_description
    from .slave import check_vehicle

    md = check_vehicle(read_model_description(a.fmu), a.fmu)
    if md.fmiVersion != "2.0":
        raise TvfmuError(f"{a.fmu} is an FMI 3.0 FMU; the benchmark runs fmpy's FMU2Slave beside "
                         "the FMI 2.0 C API: give it the FMI 2.0 TrackedVehicle FMU")
    from . import bench_doc, me_bench
    from .bench_runs import fmpy_section, scipy_rhs_us, scipy_section, sweep_section
    from .bench_table import print_table

    t0 = time.perf_counter()

    def stage(what):
        print(f"tvfmu.bench: [{time.perf_counter() - t0:5.1f} s] {what}", file=sys.stderr, flush=True)

    meta = {"when": time.strftime("%Y-%m-%d %H:%M"), "cpu": _cpu_model(), "cores": os.cpu_count(),
            "quick": a.quick,
            "load_start": "%.1f" % os.getloadavg()[0]}
    sections = [10] if a.quick else [10, 100]
    rhs_sections = sorted(r["n_sections"] for r in capi["rhs"])
    stage("SciPy rhs evaluations")
    rhs_py = scipy_rhs_us(rhs_sections, 3 if a.quick else 5)
    stage("fmpy runs (simulate_fmu, FMU2Slave, tvfmu.FMUSlave)")
    fmpy_rows = fmpy_section(capi, a.fmu, a.quick)
    if not a.no_sweep:
        stage("Fig. 9 sweep, serial and on a dask LocalCluster")
    sweep = None if a.no_sweep else sweep_section(a.fmu, a.quick)
    stage("fmpy Model Exchange (CVode) beside Co-Simulation")
    me = me_bench.run(a.fmu, reps=1 if a.quick else 3)
    stage("SciPy peer (LSODA scan and reference)")
    scipy_rows, cosim = scipy_section(capi, a.fmu, a.quick, sections)
    meta["load_end"] = "%.1f" % os.getloadavg()[0]
    stage("table")
    buf = io.StringIO()
    verdicts = print_table(capi, fmpy_rows, sweep, scipy_rows, cosim, rhs_py, meta, out=buf, me=me)
    table = buf.getvalue()
    if a.model_exchange:
        table += ("-" * 118 + "\n9. Model Exchange through the C API (cargo bench --bench model_exchange): "
                  "one call against the bare right-hand side\n" + extra["model_exchange"])
    if a.options:
        table += ("-" * 118 + "\n10. The options beyond the paper (cargo bench --bench options): "
                  "the right-hand side against the paper's\n" + extra["options"])
    peer = bench_doc.read_peer(a.peer) if a.peer else None
    if peer:
        table += bench_doc.peer_section(peer)
    if a.bdf_uvr:
        table += ("-" * 118 + "\n11. A BDF on (u, v, r) with the pose by quadrature (cvode-peer --example bdf_uvr): "
                  "rhs counts, not times\n" + extra["bdf_uvr"])
    cvode_cosim = bench_doc.read_peer(a.cosim) if a.cosim else None
    if cvode_cosim:
        table += bench_doc.cosim_section(cvode_cosim)
    sys.stdout.write(table)
    if a.doc:
        bench_doc.write_doc(Path(a.doc), table, peer, cvode_cosim)
        stage(f"wrote {a.doc}")
    if a.json:
        Path(a.json).write_text(json.dumps({"meta": meta, "capi": capi, "fmpy": fmpy_rows,
                                            "sweep": sweep, "scipy": scipy_rows, "cosim": cosim,
                                            "rhs_scipy_us": rhs_py, "targets": verdicts,
                                            "model_exchange_fmpy": me,
                                            "cvode_cosim": cvode_cosim["data"] if cvode_cosim else None},
                                           indent=1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main_guard("python -m tvfmu.bench", main))

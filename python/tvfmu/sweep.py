"""Runs sweeps of fixed-steer turns to steady state (Fig. 9's speeds, or an FMU parameter over
values), serially or on dask.distributed, and writes one CSV row per run.

A case is a dict ``{"n": ..., "Vn": ..., "params": {...}}`` (plus optional run options: ``dt``,
``t_max``, ``window``, ``tol``). ``run_sweep`` runs a list of cases

* serially in this process (``scheduler="serial"``),
* on a ``LocalCluster`` of this machine's cores (the default, ``scheduler=None``), or
* on an existing dask cluster (``scheduler="tcp://host:8786"``).

On dask the FMU file's bytes are scattered to every worker once; each worker writes them to its
own local directory and loads the FMU itself, once per worker thread (``slave.cached_slave``),
and reuses it (``fmi2Reset``) for every case it runs. Results come back in case order and equal
the serial ones: every run starts from a reset FMU with its own parameters and start values.
For a remote cluster the ``tvfmu`` package itself is uploaded too (workers need fmpy and numpy).

Command line (``python -m tvfmu.sweep``), e.g.::

    python -m tvfmu.sweep fig9 --speeds 41
    python -m tvfmu.sweep mu --values 0.5 0.7 0.9 --speeds 21 --scheduler tcp://host:8786
    python -m tvfmu.sweep cgHeight --values 0 0.45 0.9 1.35
    python -m tvfmu.sweep nSections --values 0 4 10 40
"""

from __future__ import annotations

import argparse
import hashlib
import math
import os
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from .cli import Parser, TvfmuError, check_scheduler, main_guard, output_file
from .fmu import FMUError, fmu_path, kind, start_value

# numpy, fmpy, dask and the runners are imported where they are used: ``--help`` needs none.
RUN_KEYS = ("dt", "t_max", "window", "tol")


def describe(case):
    p = ", ".join(f"{k} = {v!r}" for k, v in (case.get("params") or {}).items())
    return f"n = {case['n']!r}, Vn = {case['Vn']!r}" + (f", {p}" if p else "")


def run_case(case, fmu_path, unpack_in=None):
    """One fixed-steer run to steady state on this thread's cached FMU (unpacked under
    ``unpack_in``); returns a flat dict. An FMU that refuses the case raises FMUError naming the
    case and the FMU's message; the next case on this slave starts from a new instance
    (FMUSlave.reset)."""
    from .manoeuvre import run_fixed_steer
    from .slave import cached_slave

    slave = cached_slave(fmu_path, unpack_in)
    kw = {k: case[k] for k in RUN_KEYS if k in case}
    try:
        res = run_fixed_steer(slave, case["n"], case["Vn"], params=case.get("params"), **kw)
    except FMUError as e:
        raise FMUError(f"case {describe(case)}: {e}") from None
    row = {**{k: v for k, v in case.items() if k != "params"}, **(case.get("params") or {})}
    row.update(res.row())
    return row


def _worker_folder():
    """This dask worker's own folder (dask removes it with the worker), else the temporary one."""
    try:
        from distributed import get_worker

        return Path(get_worker().local_directory)
    except Exception:  # not on a dask worker
        return Path(tempfile.gettempdir())


def _worker_fmu_file(folder, fmu_bytes, digest):
    """Path of this worker's copy of the FMU in its `folder` (written once per worker process)."""
    path = folder / f"TrackedVehicle-{digest[:16]}.fmu"
    if not path.exists():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_bytes(fmu_bytes)
        os.replace(tmp, path)
    return str(path)


def _run_case_on_worker(case, fmu_bytes, digest):
    # A refused case comes back as a value: dask would log a traceback for a raised one.
    try:
        # Unpacked in the worker's folder too: a forked worker exits without running atexit,
        # which would leave the unpacked FMU in the temporary folder.
        folder = _worker_folder()
        return run_case(case, _worker_fmu_file(folder, fmu_bytes, digest), folder)
    except FMUError as e:
        return FMUError(str(e))


def _package_zip():
    """tvfmu as a zip, for ``Client.upload_file`` on a remote cluster."""
    pkg = Path(__file__).resolve().parent
    fd, name = tempfile.mkstemp(suffix=".zip", prefix="tvfmu-")
    os.close(fd)
    with zipfile.ZipFile(name, "w") as z:
        for f in pkg.glob("*.py"):
            z.write(f, f"tvfmu/{f.name}")
    return name


def make_client(scheduler=None, n_workers=None):
    """(client, cluster or None): a LocalCluster of this machine's cores, or a remote scheduler."""
    import logging

    from distributed import Client, LocalCluster

    if scheduler:
        check_scheduler(scheduler)
        try:
            client = Client(scheduler, timeout=10)
        except OSError as e:  # reachable, but no dask scheduler answers there
            raise TvfmuError(f"no dask scheduler at {scheduler}: {str(e).splitlines()[0]}") from None
        z = _package_zip()
        try:
            client.upload_file(z)
        finally:
            os.unlink(z)
        return client, None
    logging.getLogger("distributed").setLevel(logging.WARNING)
    cluster = LocalCluster(n_workers=n_workers or os.cpu_count(), threads_per_worker=1,
                           processes=True, dashboard_address=None, silence_logs=logging.WARNING)
    return Client(cluster), cluster


def error_row(case, err):
    return {**{k: v for k, v in case.items() if k != "params"}, **(case.get("params") or {}),
            "error": str(err)}


def run_sweep(cases, fmu_path=None, scheduler=None, n_workers=None, progress="auto", client=None,
              desc="sweep", errors="raise"):
    """Run cases serially (scheduler="serial") or on dask; results in case order.

    progress: "auto" (a tqdm bar when stderr is a terminal), True (always) or False.
    errors: "raise" (the first case the FMU refuses raises its FMUError) or "row" (that case's
    row is its parameters and ``error``, the FMU's message; the other cases run on).
    An FMU that is not the TrackedVehicle FMU (slave.check_vehicle) raises before any case.
    """
    from .slave import checked_vehicle, fmu_default_path

    if errors not in ("raise", "row"):
        raise ValueError(f"errors must be 'raise' or 'row', not {errors!r}")

    def settle(case, get):
        try:
            row = get()
        except FMUError as e:
            row = e
        if not isinstance(row, FMUError):
            return row
        if errors == "raise":
            raise row
        return error_row(case, row)

    fmu_path = checked_vehicle(fmu_path or fmu_default_path())
    cases = list(cases)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(cases), desc=desc, unit="run", leave=False,
                   disable=None if progress == "auto" else False, mininterval=0.5)
    try:
        if scheduler == "serial":
            out = []
            for c in cases:
                out.append(settle(c, lambda: run_case(c, fmu_path)))
                if bar:
                    bar.update()
            return out
        from distributed import as_completed

        own = client is None
        cluster = None
        if own:
            client, cluster = make_client(scheduler, n_workers)
        try:
            data = Path(fmu_path).read_bytes()
            digest = hashlib.sha256(data).hexdigest()
            fut_bytes = client.scatter(data, broadcast=True, hash=False)
            futs = client.map(_run_case_on_worker, cases, fmu_bytes=fut_bytes, digest=digest,
                              pure=False)
            index = {f.key: i for i, f in enumerate(futs)}
            out = [None] * len(cases)
            for f in as_completed(futs):
                i = index[f.key]
                out[i] = settle(cases[i], f.result)
                if bar:
                    bar.update()
            return out
        finally:
            if own:
                client.close()
                if cluster is not None:
                    cluster.close()
    finally:
        if bar:
            bar.close()


# -- sweep definitions ----------------------------------------------------------------------------
def fig9_speeds(count=41, vmin=0.5, vmax=7.0):
    """Nominal speeds for Fig. 9: uniform, plus extra points around the peak (4.6-5.4 m/s)."""
    import numpy as np

    base = np.linspace(vmin, vmax, count)
    return np.unique(np.round(np.r_[base, np.linspace(4.6, 5.4, 9)], 6))


def fig9_cases(speeds, n=1.69, params=None, **run):
    params = {"mu": 0.9, **(params or {})}
    return [{"n": n, "Vn": float(v), "params": dict(params), **run} for v in speeds]


def parameter_cases(name, values, speeds, n=1.69, base=None, **run):
    cases = []
    for val in values:
        p = dict(base or {})
        p[name] = val
        cases += fig9_cases(speeds, n=n, params=p, **run)
    return cases


ROW_KEYS = ("n", "Vn", "radius", "radius_fit", "latac", "latac_g", "speed", "u", "v", "r",
            "t_end", "steady")


def write_csv(path, rows, extra=()):
    with open(path, "w") as f:
        write_csv_to(f, rows, extra)


def _fmt(x):
    import numpy as np

    if x is None:
        return ""
    if isinstance(x, str):
        return '"' + x.replace('"', "'") + '"' if ("," in x or '"' in x) else x
    if isinstance(x, (bool, np.bool_)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        return repr(float(x))
    return str(x)


def _count(text):
    n = int(text)
    if n < 2:
        raise argparse.ArgumentTypeError(f"needs at least 2 speeds (0.5 and 7 m/s), not {text}")
    return n


def _positive(text):
    x = float(text)
    if not (x > 0 and math.isfinite(x)):
        raise argparse.ArgumentTypeError(f"must be a positive number, not {text}")
    return x


def parser():
    ap = Parser("python -m tvfmu.sweep", __doc__)
    ap.add_argument("what", help="fig9 (the n = 1.69 speed sweep), or the FMU parameter to vary "
                                 "(mu, cgHeight, nSections, ...) over --values")
    ap.add_argument("--values", nargs="+", type=float,
                    help="values of the parameter, within the range the FMU declares (not for fig9)")
    ap.add_argument("--speeds", type=_count, default=41,
                    help="nominal speeds from 0.5 to 7 m/s, at least 2 (default 41), plus 9 around the peak")
    ap.add_argument("--n", type=_positive, default=1.69,
                    help="steer ratio omega_left / omega_right (default 1.69)")
    ap.add_argument("--fmu", default=str(fmu_path("TrackedVehicle")),
                    help="the TrackedVehicle FMU, FMI 2.0 or 3.0 (default: %(default)s)")
    ap.add_argument("--scheduler", default=None,
                    help="dask scheduler address (tcp://host:8786); 'serial' for no dask; "
                         "default: a LocalCluster of this machine's cores")
    ap.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: cores)")
    ap.add_argument("--out", default=None, help="CSV file (default: stdout)")
    return ap


def _declared(var, bound):
    """The variable's declared min or max (modelDescription.xml) as a number, or None."""
    x = getattr(var, bound, None)
    if x is None and getattr(var, "declaredType", None) is not None:
        x = getattr(var.declaredType, bound, None)
    return None if x is None else float(x)


def parameter_values(md, name, values):
    """``values`` as the FMU parameter ``name`` takes them, each within the range the FMU
    declares; FMUError (one line, before any run) if that cannot be."""
    from .fmu import closest

    params = {v.name: v for v in md.modelVariables if v.causality == "parameter"}
    if name not in params:
        raise closest(name, params, "parameter", md.modelName)
    var = params[name]
    if kind(var) == "boolean":
        bad = [v for v in values if v not in (0.0, 1.0)]
        if bad:
            raise FMUError(f"{name} is a Boolean parameter (0 or 1), not {', '.join(map(repr, bad))}")
        return [bool(v) for v in values]
    lo, hi = _declared(var, "min"), _declared(var, "max")
    bad = [v for v in values if not ((lo is None or v >= lo) and (hi is None or v <= hi))]
    if bad:
        rng = f"[{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}]"
        raise FMUError(f"{name} = {', '.join(map(repr, bad))}: outside {rng}, the range "
                       f"{md.modelName} declares (start value {start_value(var)!r})")
    if kind(var) == "integer":
        bad = [v for v in values if not float(v).is_integer()]
        if bad:
            raise FMUError(f"{name} is an Integer parameter; not an integer: {', '.join(map(repr, bad))}")
        return [int(v) for v in values]
    return list(values)


def failure_lines(cases, rows):
    """One line per distinct refusal of the FMU, with the runs it ended: a value every case
    shares is refused once, not once per case."""
    groups = {}
    for case, row in zip(cases, rows):
        if "error" in row:
            why = row["error"].removeprefix(f"case {describe(case)}: ")
            groups.setdefault(why, []).append(case)
    lines = []
    for why, group in groups.items():
        if len(group) == 1:
            lines.append(f"failed: case {describe(group[0])}: {why}")
        else:
            vn = [c["Vn"] for c in group]
            lines.append(f"failed, {len(group)} of {len(cases)} runs (Vn = {min(vn)!r} to "
                         f"{max(vn)!r} m/s): {why}")
    return lines


def main(argv=None):
    ap = parser()
    a = ap.parse_args(argv)
    if a.workers is not None and a.workers < 1:
        ap.error(f"--workers must be at least 1, not {a.workers}")
    if a.what == "fig9" and a.values:
        ap.error("fig9 sweeps the speed only: --values belongs to a parameter sweep")
    if a.what != "fig9" and not a.values:
        ap.error("--values is required for a parameter sweep")
    if a.out:
        output_file(a.out)
    from .fmu import read_model_description
    from .slave import check_vehicle

    md = check_vehicle(read_model_description(a.fmu), a.fmu)
    speeds = fig9_speeds(a.speeds)
    if a.what == "fig9":
        cases, extra = fig9_cases(speeds, n=a.n), ()
    else:
        vals = parameter_values(md, a.what, a.values)
        cases, extra = parameter_cases(a.what, vals, speeds, n=a.n), (a.what,)
    check_scheduler(a.scheduler)
    t0 = time.perf_counter()
    rows = run_sweep(cases, a.fmu, scheduler=a.scheduler, n_workers=a.workers, desc=a.what,
                     errors="row")
    dt = time.perf_counter() - t0
    failed = failure_lines(cases, rows)
    if failed:
        extra = (*extra, "error")
    if a.out:
        write_csv(a.out, rows, extra)
    else:
        write_csv_to(sys.stdout, rows, extra)
    where = a.scheduler or f"LocalCluster({a.workers or os.cpu_count()} workers)"
    print(f"{len(rows)} runs in {dt:.1f} s on {where}" + (f"; wrote {a.out}" if a.out else ""),
          file=sys.stderr)
    for line in failed:
        print(line, file=sys.stderr)
    return 1 if failed else 0


def write_csv_to(f, rows, extra=()):
    keys = list(extra) + [k for k in ROW_KEYS if k not in extra]
    f.write(",".join(keys) + "\n")
    for r in rows:
        f.write(",".join(_fmt(r.get(k)) for k in keys) + "\n")


if __name__ == "__main__":
    sys.exit(main_guard("python -m tvfmu.sweep", main))

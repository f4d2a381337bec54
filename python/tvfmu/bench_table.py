"""The benchmark table ``python -m tvfmu.bench`` prints: the measurements of
:mod:`tvfmu.bench_runs` and of the Rust C-API harness beside each other, each with its target.
"""

from __future__ import annotations

import sys

import numpy as np

from . import me_bench
from .bench_runs import CASES, capi_run

TARGETS = {
    "rhs_ns": 150.0,  # one evaluation [ns]
    "capi_ms": 5.0,  # 60 s at 10 ms through the C API [ms]
    "scipy_ratio": 20.0,  # faster than the SciPy peer at equal accuracy
    "fmpy_share": 0.20,  # the FMU's share of fmpy's time
    "sweep_s": 3.0,  # 40-run sweep on 2 cores, incl. cluster start [s]
}


# -- the table ------------------------------------------------------------------------------------
def verdict(ok):
    return "MET" if ok else "MISSED"


def fmt_ms(x):
    return "-" if x is None else (f"{x:.3f} ms" if x < 10 else f"{x:.1f} ms")


def print_table(capi, fmpy_rows, sweep, scipy_rows, cosim, rhs_py, meta, out=sys.stdout, me=None):
    w = out.write
    line = "-" * 118 + "\n"
    w(line)
    w(f"TrackedVehicle FMU benchmark   {meta['when']}   {meta.get('cpu', '?')}, {meta['cores']} cores   "
      f"load {meta['load_start']} -> {meta['load_end']}   {'quick' if meta['quick'] else 'full'}\n")
    w("medians over repeated runs; ratios against baselines measured in this same run\n")
    verdicts = {}

    # 1. rhs
    w(line + "1. right-hand side evaluation (ns)      Rust median     SciPy reference.rhs (same states)   "
      "ratio    target      \n")
    rhs = {r["n_sections"]: r for r in capi["rhs"]}
    for n in sorted(rhs):
        r = rhs[n]
        name = "continuous limit (N = 0)" if n == 0 else f"N = {n} sections"
        py = rhs_py.get(n)
        ratio = f"{py * 1e3 / r['ns_trajectory']:7.0f}x" if py else "        "
        tgt = ""
        if n in (0, 10):
            ok = r["ns_trajectory"] <= TARGETS["rhs_ns"]
            verdicts[f"rhs N={n}"] = ok
            tgt = f"<= 150 ns  {verdict(ok)}"
        pys = f"{py:8.1f} us" if py else " " * 11
        w(f"  {name:36} {r['ns_trajectory']:9.1f} ns    {pys:34}  {ratio}  {tgt}\n")
    w(f"  (Rust at one fixed state, as benches/model.rs: N = 0 {rhs[0]['ns_fixed']:.1f} ns"
      + (f", N = 10 {rhs[10]['ns_fixed']:.1f} ns" if 10 in rhs else "") + ")\n")

    # 2. the C API
    w(line + "2. 60 s through the C API, relativeTolerance 1e-6   C API       direct integrator   "
      "ratio   target      steps / rejected / rhs / jac / LU\n")
    for h in (0.01, 0.001):
        for case in CASES:
            for host in ("dostep", "dostep+get9", "set2+dostep+get9"):
                r = capi_run(capi, case, h, host)
                if r is None:
                    continue
                tgt = ""
                if h == 0.01 and host == "dostep":
                    ok = r["capi_ms"] <= TARGETS["capi_ms"]
                    verdicts[f"C API {case} 10 ms"] = ok
                    tgt = f"<= 5 ms {verdict(ok)}"
                counts = (f"{r['steps']}/{r['rejected']}/{r['rhs']}/{r['jac']}/{r['lu']}"
                          + ("" if r["stats_verified"] else " (unverified)"))
                w(f"  {case:8} {h * 1e3:2.0f} ms {host:17} {fmt_ms(r['capi_ms']):>12}  "
                  f"{fmt_ms(r['direct_ms']):>12}       x{r['capi_ms'] / r['direct_ms']:4.2f}  "
                  f"{tgt:14}  {counts}\n")
    for f in capi.get("free", []):
        w(f"  {f['case']:8} integrator alone, no communication points (one advance over 60 s): "
          f"{fmt_ms(f['ms'])}, {f['steps']}/{f['rejected']}/{f['rhs']}/{f['jac']}/{f['lu']}\n")
    w("  counts: from the crate's integrator driven with the FMU's exact advance() calls in the "
      "same harness (the FMU does not\n  expose them), shown only where that run ended in "
      "the FMU's final state to the last bit (else marked unverified).\n")
    d = capi_run(capi, "fig11", 0.01, "dostep")
    pc = capi.get("per_call_us")
    if d and pc:
        # Each call timed on its own (a difference of two loops' medians would be noise).
        q = {k: f"{v[0]:.3f} ({v[1]:.3f}-{v[2]:.3f})" for k, v in pc.items()}
        w(f"  per call (Fig. 11, 10 ms): fmi2DoStep {d['capi_ms'] / 6000 * 1e3:.2f} us "
          f"(integrator alone {d['direct_ms'] / 6000 * 1e3:.2f} us); each call timed on its own, "
          f"median (quartiles) [us]:\n    fmi2GetReal(9) first after a step {q['get9_first']}, "
          f"again {q['get9_again']}; fmi2SetReal(2) {q['set2']}; the clock alone {q['clock']}\n")

    # 3. fmpy
    w(line + "3. the same runs through fmpy                       fmpy        C API dostep+get9   "
      "FMU's share   target\n")
    for r in fmpy_rows:
        for name in ("simulate_fmu", "FMU2Slave", "tvfmu.FMUSlave"):
            share = r["capi_ms"] / r[name] if r["capi_ms"] else None
            tgt = ""
            if name != "tvfmu.FMUSlave":
                ok = share is not None and share <= TARGETS["fmpy_share"]
                verdicts[f"fmpy share {name} {r['case']} {r['h'] * 1e3:.0f} ms"] = ok
                tgt = f"<= 20 % {verdict(ok)}"
            note = " (raw ctypes, not fmpy's API)" if name == "tvfmu.FMUSlave" else ""
            w(f"  {r['case']:8} {r['h'] * 1e3:2.0f} ms {name:17} {fmt_ms(r[name]):>12}  "
              f"{fmt_ms(r['capi_ms']):>12}       {share * 100:6.1f} %     {tgt}{note}\n")
    same = all(np.array_equal(r["FMU2Slave_final"], r["tvfmu.FMUSlave_final"]) for r in fmpy_rows)
    w(f"  final states: FMU2Slave loop and tvfmu loop identical: {same}; simulate_fmu's time grid "
      "(t = k h) differs in the last bits\n")
    if me:
        w("  Model Exchange beside Co-Simulation, both by fmpy.simulate_fmu (tvfmu.me_bench): "
          + me_bench.report(me).replace("\n", "\n  ") + "\n")

    # 4. sweep
    if sweep:
        w(line + "4. Fig. 9 sweep: 40 speeds x 60 s at 10 ms (240000 fmi2DoStep), n 1.69      "
          "wall        ratio         target\n")
        w(f"  serial, one process (tvfmu.sweep.run_sweep scheduler='serial')            "
          f"{sweep['serial_s']:8.2f} s\n")
        ok = sweep["dask_s"] <= TARGETS["sweep_s"]
        verdicts["sweep 2 cores"] = ok
        w(f"  dask LocalCluster, 2 worker processes, incl. cluster start and close      "
          f"{sweep['dask_s']:8.2f} s    x{sweep['dask_s'] / sweep['serial_s']:4.2f} serial   "
          f"<= 3 s {verdict(ok)}\n")
        w(f"    parts: cluster start {sweep['cluster_start_s']:.2f} s; first sweep on the new "
          f"cluster (workers load fmpy and the FMU) {sweep['dask_first_s']:.2f} s; a second sweep "
          f"{sweep['dask_warm_s']:.2f} s\n    (speed-up over serial x{sweep['serial_s'] / sweep['dask_warm_s']:.2f}); "
          f"results equal to serial: {sweep['same_results']}\n")
        if "dask_fork_s" in sweep:
            w(f"  the same with forked (not spawned) worker processes, incl. start and close   "
              f"{sweep['dask_fork_s']:8.2f} s    x{sweep['dask_fork_s'] / sweep['serial_s']:4.2f} serial   "
              f"(not tvfmu.sweep's default)\n")
        c = capi_run(capi, "fig11", 0.01, "dostep+get9")
        if c:
            w(f"    the FMU's own share: ~{40 * c['capi_ms'] / 1e3:.2f} s of the serial time "
              f"(40 x the C-API Fig. 11 run); the rest is Python per step\n")

    # 5. scaling
    w(line + "5. scaling (C API, Fig. 11, 10 ms, fmi2DoStep loop)\n")
    w("  nSections      rhs [ns]   x N=0    60 s run    x N=0   rhs evals  steps   SciPy rhs [us]  "
      "SciPy/Rust rhs\n")
    base = capi_run(capi, "fig11", 0.01, "dostep", 0)
    for n in sorted(rhs):
        r = capi_run(capi, "fig11", 0.01, "dostep", n)
        if r is None:
            continue
        py = rhs_py.get(n)
        pys = f"{py:10.1f}       {py * 1e3 / rhs[n]['ns_trajectory']:6.0f}x" if py else ""
        w(f"  {n:9}  {rhs[n]['ns_trajectory']:11.1f}  {rhs[n]['ns_trajectory'] / rhs[0]['ns_trajectory']:6.1f}"
          f"  {fmt_ms(r['capi_ms']):>11}  {r['capi_ms'] / base['capi_ms']:6.1f}  {r['rhs']:9}  "
          f"{r['steps']:6}   {pys}\n")
    w("  simulated time   fig11 run      per simulated s    straight run   per simulated s\n")
    for t in sorted({r["t_end"] for r in capi["runs"]}):
        a = capi_run(capi, "fig11", 0.01, "dostep", 0, t)
        b = capi_run(capi, "straight", 0.01, "dostep", 0, t)
        if a and b:
            w(f"  {t:10.0f} s   {fmt_ms(a['capi_ms']):>11}   {a['capi_ms'] / t * 1e3:10.1f} us   "
              f"{fmt_ms(b['capi_ms']):>11}   {b['capi_ms'] / t * 1e3:10.1f} us\n")

    # 6. SciPy peer
    w(line + "6. SciPy peer (solve_ivp LSODA, vectorised over sections), equal accuracy "
      "(error of the final state vs LSODA rtol 1e-10)\n")
    w("  case               FMU err   FMU C API   SciPy rtol  SciPy err  SciPy nfev  SciPy time   "
      "ratio   target\n")
    for r in scipy_rows:
        ratio = r["scipy_ms"] / r["fmu_ms"]
        ok = ratio >= TARGETS["scipy_ratio"]
        if r["n_sections"] == 0:  # the targets' cases; N > 0 rows are for information
            verdicts[f"SciPy {r['case']} {r['h'] * 1e3:.0f} ms"] = ok
        flag = "" if r["matched"] else " (SciPy's tightest scanned rtol did not reach it)"
        if r["matched"] and r["bar"] > r["fmu_err"]:
            flag = " (FMU error below the reference's resolution: bar 2x that)"
        name = f"{r['case']} {r['h'] * 1e3:.0f} ms N={r['n_sections']}"
        tgt = f">= 20x {verdict(ok)}" if r["n_sections"] == 0 else "(information)"
        w(f"  {name:18} {r['fmu_err']:8.1e}  {fmt_ms(r['fmu_ms']):>10}   {r['scipy_rtol']:8.0e}   "
          f"{r['scipy_err']:8.1e}  {r['scipy_nfev']:9}  {fmt_ms(r['scipy_ms']):>10}  "
          f"{ratio:6.1f}x  {tgt}{flag}\n")
    checks = sorted({(r["case"], r["n_sections"], r["ref_check"]) for r in scipy_rows})
    w("  reference check, FMU at relativeTolerance 1e-10 vs the SciPy reference: "
      + ", ".join(f"{c} N={n} {e:.1e}" for c, n, e in checks) + "\n")
    if cosim:
        r0 = next((r for r in scipy_rows if r["case"] == "fig11" and r["h"] == 0.01
                   and r["n_sections"] == 0), None)
        if r0:
            w(f"  SciPy as a co-simulation slave (solve_ivp restarted every 10 ms, rtol "
              f"{cosim['rtol']:.0e}; 6 s measured, x 10): {cosim['ms_60s'] / 1e3:.1f} s for 60 s, "
              f"{cosim['ms_60s'] / r0['fmu_ms']:.0f}x the FMU\n")

    # 7. callgrind
    w(line + "7. instructions (valgrind --tool=callgrind, inside fmi2DoStep; load-independent)\n")
    if capi.get("callgrind"):
        for c in capi["callgrind"]:
            extra = ""
            if c.get("ir_direct"):
                extra = (f"   direct integrator {c['ir_direct'] / c['dosteps']:6.0f}: the FMI layer "
                         f"adds {(c['ir'] - c['ir_direct']) / c['dosteps']:4.0f} "
                         f"({(c['ir'] / c['ir_direct'] - 1) * 100:5.1f} %)")
            if c.get("ir_get"):
                extra += f"   fmi2GetReal(6 states) {c['ir_get'] / c['dosteps']:4.0f}"
            w(f"  {c['case']:8} {c['h'] * 1e3:2.0f} ms, 60 s: {c['ir']:12,d} Ir   "
              f"{c['ir'] / c['dosteps']:6.0f} Ir per fmi2DoStep{extra}\n")
    else:
        w("  (valgrind not available or skipped)\n")
    for p in capi.get("callgrind_point", []):
        fi, fs, fd, fg = p["functions"]
        own = p["fmi_layer"]
        w(f"  one point, {p['case']} {p['h'] * 1e3:.0f} ms, per call (FMI layer's own): "
          f"{fs}(2) {p['set2']:.0f} ({own['set2']:.0f})  {fd} {p['dostep']:.0f} ({own['dostep']:.0f})  "
          f"{fg}(6) {p['get6']:.0f} ({own['get6']:.0f});  {fd} + {fg}(6), FMI layer: "
          f"{own['dostep'] + own['get6']:.0f};  {fi} {p['instantiate']:.0f}\n")

    # targets
    w(line + "targets (performance targets of the C API, fmpy, sweeps and SciPy)\n")
    groups = [("rhs", "one evaluation <= 150 ns"), ("C API", "60 s at 10 ms <= 5 ms (C API)"),
              ("fmpy", "FMU's share of fmpy's time <= 20 %"),
              ("sweep", "40-run sweep <= 3 s on 2 cores"),
              ("SciPy", ">= 20x faster than SciPy at equal accuracy")]
    for prefix, what in groups:
        items = [(k, ok) for k, ok in verdicts.items() if k.startswith(prefix)]
        if not items:
            continue
        met = [k for k, ok in items if ok]
        missed = [k[len(prefix):].strip() for k, ok in items if not ok]
        w(f"  {what:44} {len(met)}/{len(items)} met"
          + (f"; missed: {', '.join(missed)}" if missed else "") + "\n")
    w(line)
    return verdicts

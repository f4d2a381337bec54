"""The validation figures (matplotlib, Agg): Figs. 9-12 of the paper from our runs."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .paper import PAPER  # noqa: E402
from .units import PAPER_GRAVITY as G  # noqa: E402  (the paper's g: tvfmu.units)


def _g_axis(ax):
    sec = ax.secondary_xaxis("top", functions=(lambda a: a / G, lambda g: g * G))
    sec.set_xlabel("latac [g]")


def _branches(x, y, jump=2.0):
    """Split a curve where y jumps (a different steady branch, not a continuous curve)."""
    cut = np.flatnonzero(np.abs(np.diff(y)) > jump) + 1
    return np.split(np.arange(len(x)), cut)


def fig9(rows, analysis, path):
    rows = sorted(rows, key=lambda r: r["Vn"])
    ay = np.array([r["latac"] for r in rows])
    R = np.array([r["radius"] for r in rows])
    fig, ax = plt.subplots(figsize=(7.5, 5))
    for j, idx in enumerate(_branches(ay, R)):
        ax.plot(ay[idx], R[idx], "o-", ms=3.5, color="C0",
                label="FMU, steady state (n = 1.69, mu = 0.9)" if j == 0 else None)
    xl = np.linspace(0, 5.0, 2)
    ax.plot(xl, PAPER["fig7_intercept"] + PAPER["fig7_gradient"] * xl, "k--", lw=1.2,
            label="paper: measured best fit R = 5.22 + 0.24 latac (Fig. 7)")
    ax.plot([PAPER["fig9_peak_latac_g"] * G], [PAPER["fig9_peak_radius"]], "r*", ms=12,
            label="paper: simulated peak, 6.3 m at 0.47 g")
    ax.plot([analysis["peak_latac"]], [analysis["peak_radius"]], "C1D", ms=7,
            label=f"ours: peak {analysis['peak_radius']:.2f} m at {analysis['peak_latac_g']:.3f} g")
    small = R < 0.5 * analysis["peak_radius"]
    if small.any():
        j = int(np.flatnonzero(small)[0])
        ax.annotate("past Vn ~ 5.4 m/s no large-radius steady turn:\nthe vehicle spins into a "
                    "~1 m turn (Fig. 11)", (ay[j], R[j]), textcoords="offset points",
                    xytext=(10, 25), fontsize=8, color="0.3",
                    arrowprops=dict(arrowstyle="->", color="0.5"))
    for i in (0, analysis["peak_index"], len(rows) - 1):
        ax.annotate(f"Vn={rows[i]['Vn']:.2f}", (ay[i], R[i]), textcoords="offset points",
                    xytext=(5, -12), fontsize=7, color="0.35")
    ax.set_xlabel("latac [m/s$^2$]")
    ax.set_ylabel("steady radius of turn [m]")
    ax.set_title("Fig. 9: radius of turn against latac, n = 1.69 (nominal speeds 0.5-7 m/s)",
                 fontsize=10)
    _g_axis(ax)
    ax.set_ylim(0, 7.5)
    ax.set_xlim(0, 6.5)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left", bbox_to_anchor=(0.0, 0.3))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def turn_response(res, path, title):
    """Figs. 10/11: X-Y path (X up, Y right: clockwise on the page = clockwise from above) and
    time histories of u, v, r and latac."""
    h = res.history
    fig = plt.figure(figsize=(10, 5.2))
    gs = fig.add_gridspec(4, 2, width_ratios=[1.05, 1])
    ax = fig.add_subplot(gs[:, 0])
    ax.plot(h["Y"], h["X"], "C0", lw=1.2)
    ax.plot([0], [0], "ko", ms=4)
    ax.annotate("start (X = Y = 0)", (0, 0), textcoords="offset points", xytext=(6, -10), fontsize=8)
    k = min(len(h["X"]) - 1, max(1, len(h["X"]) // 40))
    ax.annotate("", xy=(h["Y"][k], h["X"][k]), xytext=(h["Y"][0], h["X"][0]),
                arrowprops=dict(arrowstyle="->", color="C3"))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("Y [m] (to the right)")
    ax.set_ylabel("X [m] (forward at start)")
    ax.set_title("path: X up, Y right, so clockwise on the page\nis clockwise seen from above",
                 fontsize=9)
    ax.grid(alpha=0.3)
    t = h["t"]
    for i, (key, lab) in enumerate([("u", "u [m/s]"), ("v", "v [m/s]"), ("r", "r [rad/s]"),
                                    ("latac", "latac [m/s$^2$]")]):
        a = fig.add_subplot(gs[i, 1])
        a.plot(t, h[key], "C0", lw=1.1)
        a.axvline(res.t_end, color="0.6", ls=":", lw=0.8)
        a.set_ylabel(lab, fontsize=8)
        a.grid(alpha=0.3)
        a.tick_params(labelsize=8)
        if i < 3:
            a.tick_params(labelbottom=False)
    a.set_xlabel("t [s]")
    fig.suptitle(f"{title}: steady radius {res.radius:.3f} m, latac {res.latac:.2f} m/s$^2$ "
                 f"({res.latac_g:.3f} g), steady (dotted) at t = {res.t_end:.1f} s", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def fig12(cr, analysis, checks, path, reference_curve=None):
    fig, ax = plt.subplots(figsize=(7.5, 5))
    ax.plot(cr.latac, cr.n, "C0", lw=1.3, label="FMU, closed-loop driver, slow speed ramp")
    if reference_curve is not None:
        ax.plot(reference_curve[0], reference_curve[1], "k:", lw=1.2,
                label="SciPy reference model, exact steady states")
    if checks:
        ax.plot([c["latac"] for c in checks], [c["n_secant"] for c in checks], "C3s", ms=6,
                mfc="none", mew=1.5, label="FMU, steady-state search (secant on n)")
    ax.plot([0.2, PAPER["fig12_peak_latac_g"] * G], [PAPER["fig12_low_n"], PAPER["fig12_peak_n"]],
            "r*", ms=11, label="paper: 1.69 at low latac, peak 1.87 at 0.45 g")
    ax.axhline(PAPER["fig12_final_n"], color="r", ls="--", lw=0.8,
               label="paper: falls to about 1.55")
    ax.plot([analysis["peak_latac"]], [analysis["peak_n"]], "C1D", ms=7,
            label=f"ours: peak {analysis['peak_n']:.3f} at {analysis['peak_latac_g']:.3f} g")
    ax.set_xlabel("latac [m/s$^2$]")
    ax.set_ylabel("steer ratio n = omega_l / omega_r")
    ax.set_title("Fig. 12: constant-radius test (5.22 m), steer ratio against latac", fontsize=10)
    _g_axis(ax)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)

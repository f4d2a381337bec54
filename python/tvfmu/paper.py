"""The paper's numbers (the paper's Figs. 9-12) and how ours are extracted from the runs."""

from __future__ import annotations

import numpy as np

from .units import PAPER_GRAVITY as G  # latac in g as in the paper (tvfmu.units)

# Purdy & Wormell (2003), CVR(T), mu = 0.9, n = 1.69 unless said.
PAPER = {
    "fig7_intercept": 5.22,  # m, measured best-fit line (Fig. 7)
    "fig7_gradient": 0.24,  # m/(m/s2)
    "eq16_n": 1.69,  # low-speed steer ratio for the 5.22 m radius
    "fig10_radius": 5.2,  # "just over 5 m" at Vn = 1.0 m/s
    "fig11_radius": 1.0,  # "about 1 m" at Vn = 5.6 m/s
    "fig9_peak_radius": 6.3,  # m
    "fig9_peak_latac_g": 0.47,  # (4.6 m/s2)
    "fig12_low_n": 1.69,
    "fig12_peak_n": 1.87,
    "fig12_peak_latac_g": 0.45,  # (4.4 m/s2)
    "fig12_final_n": 1.55,  # "falls to about 1.55"
}

# The bands the tests hold us to (tests/python/test_paper.py, and the table's last column).
BANDS = {
    "fig10_radius": (5.1, 5.4),
    "fig11_radius": (0.9, 1.15),
    "fig9_peak_radius": (6.1, 6.5),
    "fig9_peak_latac_g": (0.44, 0.50),
    "fig9_gradient": (0.19, 0.29),
    "fig12_low_n": (1.68, 1.71),
    "fig12_peak_n": (1.85, 1.90),
    "fig12_peak_latac_g": (0.42, 0.48),
    "fig12_final_n": (-np.inf, 1.6),
}

# Latac range of the least-squares line compared with the paper's measured one: the trial's
# fixed-steer turns, which the paper plots up to about 0.3 g (Figs. 7, 9).
GRADIENT_LATAC_MAX_G = 0.3


def peak_vertex(x, y, i):
    """Vertex of the parabola through points i-1, i, i+1 (the discrete maximum i)."""
    if i <= 0 or i >= len(x) - 1:
        return float(x[i]), float(y[i])
    c = np.polyfit(x[i - 1:i + 2], y[i - 1:i + 2], 2)
    if c[0] >= 0:
        return float(x[i]), float(y[i])
    xv = -c[1] / (2 * c[0])
    return float(xv), float(np.polyval(c, xv))


def analyse_fig9(rows):
    """Peak, low-latac line and post-peak behaviour of a radius-latac sweep (rows sorted by Vn)."""
    rows = sorted(rows, key=lambda r: r["Vn"])
    R = np.array([r["radius"] for r in rows])
    ay = np.array([r["latac"] for r in rows])
    i = int(np.argmax(R))
    ay_pk, R_pk = peak_vertex(ay, R, i)
    low = (ay <= GRADIENT_LATAC_MAX_G * G) & (np.arange(len(R)) < i)
    grad, icpt = np.polyfit(ay[low], R[low], 1)
    after = R[i + 1:]
    return {
        "peak_radius": R_pk,
        "peak_latac": ay_pk,
        "peak_latac_g": ay_pk / G,
        "peak_index": i,
        "gradient": float(grad),
        "intercept": float(icpt),
        "n_fit_points": int(low.sum()),
        "after_peak_radius": after,
        "radius_falls_after_peak": bool(len(after) > 0 and np.all(after < R[i])
                                        and after[-1] < 0.5 * R[i]),
        "min_radius_after_peak": float(after.min()) if len(after) else float("nan"),
    }


def analyse_fig12(latac, n, low_latac_g=0.05):
    """Low-latac steer ratio (mean below low_latac_g), the peak (vertex of a parabola fitted to
    the points within 0.3 m/s2 of the discrete maximum) and n at the highest latac reached."""
    latac = np.asarray(latac)
    n = np.asarray(n)
    low = latac <= low_latac_g * G
    i = int(np.argmax(n))
    sel = np.abs(latac - latac[i]) <= 0.3
    if sel.sum() >= 5:
        c = np.polyfit(latac[sel], n[sel], 2)
        if c[0] < 0:
            xv = -c[1] / (2 * c[0])
            pk_ay, pk_n = float(xv), float(np.polyval(c, xv))
        else:
            pk_ay, pk_n = float(latac[i]), float(n[i])
    else:
        pk_ay, pk_n = float(latac[i]), float(n[i])
    after = np.flatnonzero((np.arange(len(n)) > i) & (n <= PAPER["fig12_final_n"]))
    ay155 = float("nan")
    if len(after):
        j = after[0]
        ay155 = float(np.interp(PAPER["fig12_final_n"], [n[j], n[j - 1]], [latac[j], latac[j - 1]]))
    return {
        "latac_g_at_final_n": ay155 / G,
        "low_n": float(np.mean(n[low])) if low.any() else float(n[0]),
        "low_n_range": (float(n[low].min()), float(n[low].max())) if low.any() else None,
        "peak_n": pk_n,
        "peak_latac": pk_ay,
        "peak_latac_g": pk_ay / G,
        "final_n": float(n[int(np.argmax(latac))]),  # at the highest latac reached
        "max_latac_g": float(latac.max() / G),
    }

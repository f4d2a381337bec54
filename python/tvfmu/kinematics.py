"""Steer ratio, nominal speed and sprocket speeds (paper eqs. 16-20, docs/model.md section 7)."""

from __future__ import annotations

BETA_SLIP_RADIUS = 0.37  # the paper's non-dimensional slip radius (eq. 16)


def sprocket_speeds(n, Vn, Rs=0.3):
    """Eqs. 17-20: (omega_left, omega_right) [rad/s] for steer ratio n at nominal speed Vn.

    omega_n = Vn / Rs, d_omega = omega_n (n - 1) / (n + 1), left = omega_n + d_omega,
    right = omega_n - d_omega. n > 1: left faster, a right (clockwise) turn, r > 0.
    """
    wn = Vn / Rs
    dw = wn * (n - 1.0) / (n + 1.0)
    return wn + dw, wn - dw


def steer_ratio(omega_left, omega_right):
    """n = omega_l / omega_r (right turn)."""
    return omega_left / omega_right


def low_speed_radius(n, C=0.858, L=1.31, beta=BETA_SLIP_RADIUS):
    """Eq. 16: R = L (n + 1) / (n - 1) (C / L + beta)."""
    return L * (n + 1.0) / (n - 1.0) * (C / L + beta)


def low_speed_steer_ratio(R, C=0.858, L=1.31, beta=BETA_SLIP_RADIUS):
    """Eq. 16 solved for n: the low-speed steer ratio for a turn of radius R."""
    k = C / L + beta
    q = R / L
    return (q + k) / (q - k)

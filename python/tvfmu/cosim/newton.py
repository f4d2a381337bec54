"""One macro step of interface-Jacobian-based co-simulation: the coupling solved for the
interface values at the end of the step by Newton's method, each pass a rollback through FMU
state.

The unknowns ``z`` are the coupled outputs at ``t + h`` (one per connection). Over the step each
coupled input is the line from its partner's output at ``t`` to the iterated end value (value at
``t`` and ``fmi2SetRealInputDerivatives`` of order 1): an implicit, trapezoid-like coupling,
second order in ``h``. One pass restores both FMUs to ``t``, gives them these lines, steps both
and reads the outputs ``F(z)``; the residual is ``R(z) = z - F(z)``, and Newton's step solves
``(I - dF/dz) dz = -R``. The first guess extrapolates with the outputs' derivatives at ``t``.

``dF/dz``, where each block is how one FMU's outputs at the step end answer the end values of
its inputs, comes from one of:

- ``"step"`` (the default): the step's own sensitivity, by forward differences through FMU state
  (each FMU restored to ``t`` and stepped once more per input with that input's end value moved).
  It costs one extra FMU step per coupled input and macro step; Newton then converges in about
  two passes in torque causality, and in speed causality in a few if the FMUs integrate
  tightly (``relativeTolerance`` 1e-9: at 1e-6 the ground's stiffness turns the hull speed's
  integration error into load-torque noise above ``tolerance``, and some steps end on
  ``max_passes``).
- ``"partial"``: the FMUs' directional derivatives (``fmi2GetDirectionalDerivative`` at ``t``),
  which in Co-Simulation are the instantaneous partials of outputs on inputs, not the step's
  sensitivity: zero where an output is a state (no direct feedthrough) and, for the vehicle in
  speed causality, the ground's instantaneous stiffness (``Rs^2 mu Fz / eps``), which over a
  step the hull's motion relaxes by orders of magnitude. A quasi-Newton on them is cheap (no
  extra steps) and converges where the missing blocks are small (torque causality).
"""

from __future__ import annotations

import numpy as np

JACOBIANS = ("step", "partial")


class Interface:
    """The connections of a system as vectors: ``conns[i] = (src FMU, src vr, dst FMU, dst vr)``
    and the unknowns' scales (for the tolerance and the difference steps)."""

    def __init__(self, conns, scales):
        self.conns = conns
        self.scales = np.asarray(scales, float)
        self.fmus = []
        for s, _, d, _ in conns:
            for f in (s, d):
                if all(f is not g for g in self.fmus):
                    self.fmus.append(f)

    def outputs(self):
        return np.array([s.get_reals([svr])[0] for s, svr, _, _ in self.conns])

    def output_rates(self):
        return np.array([s.get_output_derivatives([svr])[0] for s, svr, _, _ in self.conns])

    def give(self, fmu, z0, z, h):
        """The lines from ``z0`` to ``z`` over the step to ``fmu``'s coupled inputs."""
        for i, (_, _, d, dvr) in enumerate(self.conns):
            if d is fmu:
                d.set_reals([dvr], [z0[i]])
                d.set_input_derivatives([dvr], [(z[i] - z0[i]) / h])

    def read(self, fmu, into):
        for i, (s, svr, _, _) in enumerate(self.conns):
            if s is fmu:
                into[i] = s.get_reals([svr])[0]


def step(iface, saved, t, h, jacobian="step", tolerance=1e-8, max_passes=20):
    """Solves the macro step ``[t, t + h]`` from the FMU states ``saved`` (by FMU; the FMUs are
    at ``t``) and leaves both at ``t + h`` with the last pass's inputs. A Newton step that does
    not lower the residual is halved (down to 1/16): near zero slip the vehicle's load torque is
    a steep, saturating function of the sprocket speed, where full steps can cycle. Returns
    ``(passes, residual)``: the passes that stepped both FMUs and the last scaled residual
    (``max |R_i| / scale_i``; below ``tolerance`` unless ``max_passes`` ran out)."""
    z0 = iface.outputs()
    passes = 0

    def pass_(z):
        nonlocal passes
        F = np.empty_like(z)
        for f in iface.fmus:
            if passes:
                f.set_state(saved[f])
            iface.give(f, z0, z, h)
            f.step(t, h)
            iface.read(f, F)
        passes += 1
        return F, float(np.max(np.abs(z - F) / iface.scales))

    z = z0 + h * iface.output_rates()
    partial = _partials(iface) if jacobian == "partial" else None
    F, residual = pass_(z)
    while residual > tolerance and passes < max_passes:
        M = partial if partial is not None else _step_sensitivity(iface, saved, t, h, z0, z, F)
        dz = -np.linalg.solve(np.eye(len(z)) - M, z - F)
        lam = 1.0
        while True:
            Ft, rt = pass_(z + lam * dz)
            if rt < residual or lam <= 1 / 16 or passes >= max_passes:
                break
            lam /= 2
        z, F, residual = z + lam * dz, Ft, rt
    return passes, residual


def _partials(iface):
    """dF_i/dz_j from the directional derivatives at the current point (inputs on their start
    values): output i's partial on the input that connection j feeds, where both are one FMU's."""
    n = len(iface.conns)
    M = np.zeros((n, n))
    for j, (_, _, d, dvr) in enumerate(iface.conns):
        rows = [i for i, (s, _, _, _) in enumerate(iface.conns) if s is d]
        if rows:
            col = d.directional_derivative([iface.conns[i][1] for i in rows], [dvr], [1.0])
            M[rows, j] = col
    return M


def _step_sensitivity(iface, saved, t, h, z0, z, F):
    """dF_i/dz_j by forward differences: per coupled input, its FMU restored, the line's end
    value moved by a small fraction of its scale, stepped again."""
    n = len(z)
    M = np.zeros((n, n))
    Fp = np.empty(n)
    for j, (_, _, d, _) in enumerate(iface.conns):
        dz = 1e-6 * max(abs(z[j]), iface.scales[j])
        zp = z.copy()
        zp[j] += dz
        d.set_state(saved[d])
        iface.give(d, z0, zp, h)
        d.step(t, h)
        Fp[:] = F
        iface.read(d, Fp)
        M[:, j] = (Fp - F) / dz
    return M


# The unknowns' scales by unit: a torque of 1 kN.m weighs as a speed of 1 rad/s.
UNIT_SCALES = {"N.m": 1e3, "rad/s": 1.0}


def scale(variable):
    return UNIT_SCALES.get(variable.unit, 1.0)

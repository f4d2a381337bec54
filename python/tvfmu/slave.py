"""Co-simulation slaves: the TrackedVehicle FMU through fmpy, and the SciPy reference model.

Both have the same small interface so every manoeuvre, driver and sweep runs on either:

    s.reset(params={...}, start={"u": 5.0, ...})   # back to t = 0, initialised
    s.set_inputs(omega_left, omega_right)
    s.do_step(h)
    s.read()                                      # np.ndarray of s.channels at s.time
    s.get(["latac", ...])                         # any variables by name

``FMUSlave`` loads the FMU once (``read_model_description``, ``extract``, fmpy's ``FMU2Slave``
or ``FMU3Slave``), instantiates once, and starts every further run with ``fmi2Reset`` /
``fmi3Reset``. The per-step calls go straight to the ctypes functions with preallocated
buffers (fmpy's convenience wrappers allocate on every call), so the Python side costs a few
microseconds per step.
"""

from __future__ import annotations

import functools
import os
import threading

import numpy as np

from .fmu import FMU, FMUError, co_simulation, fmu_path, kind, read_model_description

# What a slave raises for a run it cannot do, the FMU and the reference model alike: a runner
# catches one type.
SlaveError = FMUError
# The six states (settable start values), the inputs (the sprocket speeds of eqs. 17-20, rad/s)
# and what the manoeuvres record: the states, then speed, lateral acceleration and path curvature.
STATES = ("X", "Y", "psi", "u", "v", "r")
INPUTS = ("omegaLeft", "omegaRight")
DEFAULT_CHANNELS = (*STATES, "speed", "latac", "curvature")


def check_vehicle(md, path):
    """``md`` if it describes the FMU the runners drive: FMI 2.0 or 3.0 Co-Simulation, the
    sprocket speeds ``omegaLeft`` and ``omegaRight`` as Real inputs, the six states settable as
    start values and the outputs the manoeuvres record; else FMUError naming what it needs."""
    co_simulation(md, path)
    v = {x.name: x for x in md.modelVariables}
    model = md.coSimulation.modelIdentifier
    if any(n not in v or v[n].causality != "input" or kind(v[n]) != "real" for n in INPUTS):
        has = [n for n, x in v.items() if x.causality == "input"]
        raise FMUError(f"{path}: {model} has the inputs {', '.join(has) or '(none)'}; tvfmu's "
                       f"runners need the sprocket speeds {' and '.join(INPUTS)} [rad/s] as its "
                       "inputs (the TrackedVehicle FMU)")
    lacks = [n for n in STATES if n not in v or v[n].initial != "exact"]
    lacks += [n for n in DEFAULT_CHANNELS[len(STATES):] if n not in v or v[n].causality != "output"]
    if lacks:
        raise FMUError(f"{path}: {model} lacks {', '.join(lacks)}: tvfmu's runners need the states "
                       f"{', '.join(STATES)} with start values and the outputs "
                       f"{', '.join(DEFAULT_CHANNELS[len(STATES):])}")
    return md


@functools.lru_cache(maxsize=None)
def _checked(path, mtime_ns):
    check_vehicle(read_model_description(path), path)


def checked_vehicle(path):
    """:func:`check_vehicle` of the FMU file at ``path`` (read once per file version); returns
    the path as a string."""
    p = str(path)
    if not os.path.isfile(p):
        read_model_description(p)  # the one line for a missing FMU
    _checked(p, os.stat(p).st_mtime_ns)
    return p


class FMUSlave:
    """The TrackedVehicle FMU (sprocket speeds in) reused across runs via Reset.

    FMI 2.0 or 3.0 Co-Simulation (:func:`check_vehicle` says what it must have, before any
    instance is made). A run that fails (a refused parameter, a Discard) leaves the instance
    unusable, so the next :meth:`reset` starts from a new instance: one bad run never spoils the
    next.
    """

    def __init__(self, fmu_path, instance_name="tvfmu", channels=DEFAULT_CHANNELS, logging=False,
                 unpack_in=None):
        self.path = str(fmu_path)
        check_vehicle(read_model_description(self.path), self.path)
        self.inputs = INPUTS
        self._name, self._logging, self._unpack_in = instance_name, logging, unpack_in
        self.channels = tuple(channels)
        self._open()

    def _open(self):
        self.f = FMU(self.path, self._name, self._logging, self._unpack_in)
        self.md, self.variables = self.f.md, self.f.variables
        self._step = self.f.raw_step()
        self._in_vr, self._in_val = self.f.real_buffer(self.inputs)
        self._set_in = self.f.raw_reals("Set", self._in_vr, self._in_val)
        self.set_channels(self.channels)
        self._state = "instantiated"
        self.time = 0.0

    # -- variables --------------------------------------------------------------------------
    def vr(self, name):
        return self.f.vr(name)

    def start_value(self, name, params=None):
        """``params[name]`` if given, else the FMU's start value (modelDescription.xml)."""
        return (params or {}).get(name, self.f.start(name))

    def set_channels(self, names):
        names = tuple(names)
        self._ch_vr, self._ch_val = self.f.real_buffer(names)  # refuses a misspelt name
        self._get_ch = self.f.raw_reals("Get", self._ch_vr, self._ch_val)
        self.channels = names
        self._ch_np = np.frombuffer(self._ch_val, dtype=np.float64, count=len(names))

    def get(self, names):
        """Values of any variables (Real, Integer, Boolean) by name, as a dict."""
        return self.f.get(names)

    # -- run control ----------------------------------------------------------------------------
    def reset(self, params=None, start=None, inputs=(0.0, 0.0), tolerance=None):
        """Return to t = 0 with the given parameters and state start values; initialise."""
        if self._state == "failed":
            self.f.close()
            self._open()
        try:
            if self._state != "instantiated":
                if self._state == "stepping":
                    self.f.terminate()
                self.f.reset()
                self._state = "instantiated"
            for k, v in (params or {}).items():
                self.f.set(k, v)
            for k, v in (start or {}).items():
                if k not in STATES:
                    raise FMUError(f"{k!r} is not a state of {self.f.model} (states: {', '.join(STATES)})")
                self.f.set(k, v)
            self.f.setup(tolerance, 0.0)
            self._state = "init"
            self.set_inputs(*inputs)
            self.f.exit_initialization()
        except Exception:
            self._state = "failed"
            raise
        self._state = "stepping"
        self.time = 0.0

    def set_inputs(self, omega_left, omega_right):
        self._in_val[0] = omega_left
        self._in_val[1] = omega_right
        st = self._set_in()
        if st > 1:
            self._state = "failed"
            self.f.check(f"{self.f.api}Set{self.f.real}({self.inputs[0]} = {omega_left!r}, "
                         f"{self.inputs[1]} = {omega_right!r})", st)

    def do_step(self, h):
        st = self._step(self.time, h)
        if st > 1:
            self._state = "failed"
            self.f.check(f"{self.f.api}DoStep at t = {self.time!r} s, h = {h!r} s", st)
        self.time += h

    def read(self):
        """Current values of ``self.channels`` (a view: copy before keeping)."""
        st = self._get_ch()
        if st > 1:
            self._state = "failed"
            self.f.check(f"{self.f.api}Get{self.f.real}", st)
        return self._ch_np

    def close(self):
        try:
            self.f.close(terminate=self._state == "stepping")
        finally:
            self._state = "closed"


class ReferenceSlave:
    """The SciPy reference model behind the same interface (each step: one LSODA solve).

    Slow (about 1 ms a step): for cross-checks and development, not for sweeps.
    """

    def __init__(self, params=None, channels=DEFAULT_CHANNELS, rtol=1e-9):
        from . import reference as ref

        self._ref = ref
        self.base = ref.Params() if params is None else params
        self.rtol = rtol
        self.set_channels(channels)
        self.reset()

    def set_channels(self, names):
        self.channels = tuple(names)

    def start_value(self, name, params=None):
        """``params[name]`` if given, else the reference model's default."""
        return (params or {}).get(name, getattr(self.base, name))

    def reset(self, params=None, start=None, inputs=(0.0, 0.0), tolerance=None):
        self.p = self.base.replace(**{k: v for k, v in (params or {}).items()
                                      if k not in ("relativeTolerance",)})
        y = dict.fromkeys(STATES, 0.0)
        y.update(start or {})
        self.y = np.array([y[k] for k in STATES], dtype=float)
        self.time = 0.0
        self.set_inputs(*inputs)

    def set_inputs(self, omega_left, omega_right):
        self.w = (float(omega_left), float(omega_right))

    def do_step(self, h):
        from scipy.integrate import solve_ivp

        sol = solve_ivp(self._ref.rhs, (self.time, self.time + h), self.y, method="LSODA",
                        args=(*self.w, self.p), rtol=self.rtol,
                        atol=[1e-8, 1e-8, 1e-10, 1e-11, 1e-11, 1e-11])
        if not sol.success:
            raise SlaveError(sol.message)
        self.y = sol.y[:, -1]
        self.time += h

    def all_values(self):
        ref = self._ref
        vals = dict(zip(STATES, self.y))
        vals.update(ref.outputs(self.time, self.y, *self.w, self.p))
        vals.update(ref.forces(self.y, *self.w, self.p))
        vals["omegaLeft"], vals["omegaRight"] = self.w
        return vals

    def read(self):
        v = self.all_values()
        return np.array([v[c] for c in self.channels], dtype=float)

    def get(self, names):
        v = self.all_values()
        return {n: v[n] for n in names}

    def close(self):
        pass


# -- a cache: one slave per (FMU file, process, thread) ----------------------------------------
_cache: dict = {}
_cache_lock = threading.Lock()


def cached_slave(fmu_path, unpack_in=None) -> FMUSlave:
    """The FMUSlave for this file in this thread, created on first use (keyed by mtime too),
    unpacked under ``unpack_in`` (:class:`tvfmu.fmu.FMU`)."""
    p = os.path.abspath(str(fmu_path))
    try:
        key = (p, os.stat(p).st_mtime_ns, threading.get_ident())
    except FileNotFoundError:
        raise FMUError(f"no FMU at {p}") from None
    with _cache_lock:
        s = _cache.get(key)
        if s is None:
            s = FMUSlave(p, instance_name=f"tvfmu-{os.getpid()}-{threading.get_ident()}",
                         unpack_in=unpack_in)
            _cache[key] = s
    return s


def fmu_default_path():
    """The TrackedVehicle FMU where :func:`tvfmu.fmu.fmu_path` says it is."""
    return fmu_path("TrackedVehicle")

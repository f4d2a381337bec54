"""Where the FMUs are, and one FMU instance through fmpy, addressed by variable name.

    path = fmu_path("TrackedVehicle")      # $TVFMU_FMU_DIR/TrackedVehicle.fmu, else target/fmu/
    f = FMU(path, "me")                    # read, unpacked, instantiated; errors in one line
    f.vr("turnradius")                     # FMUError: ... did you mean 'turnRadius'?
    f.start("sprocketRadius")              # 0.3, the start value in modelDescription.xml

FMI 2.0 and FMI 3.0 Co-Simulation FMUs both work: :class:`FMU` speaks the standard the
modelDescription names, behind the same methods. Every call that the FMU answers with Discard,
Error or Fatal raises :class:`FMUError` with the FMU's own log lines for that instance (the FMU
logs them whatever ``loggingOn`` says). fmpy is imported only when an FMU is opened, so this
module is cheap to import (command-line ``--help``).
"""

from __future__ import annotations

import atexit
import collections
import ctypes
import difflib
import functools
import itertools
import os
import shutil
import sys
import tempfile
import threading
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FMU_DIR_ENV = "TVFMU_FMU_DIR"
STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")
FMI_VERSIONS = ("2.0", "3.0")
# fmpy's type names of numbers: FMI 2.0's, then FMI 3.0's.
REAL_TYPES = ("Real", "Float64", "Float32")
INTEGER_TYPES = ("Integer", "Enumeration", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32",
                 "Int64", "UInt64")


class TvfmuError(RuntimeError):
    """Something a tvfmu command line cannot use (an FMU, a scheduler, a path): one line."""


class FMUError(TvfmuError):
    """A missing or unreadable FMU, an unknown variable, or a call the FMU refused."""


def target_dir() -> Path:
    """cargo's target folder: $CARGO_TARGET_DIR, else target/ of this repository."""
    return Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target")


def fmu_path(model_identifier: str = "TrackedVehicle") -> Path:
    """The one location rule: ``$TVFMU_FMU_DIR/<id>.fmu``, else ``target/fmu/<id>.fmu`` (where
    scripts/build-fmu writes every FMU of the library)."""
    d = os.environ.get(FMU_DIR_ENV)
    return (Path(d) if d else target_dir() / "fmu") / f"{model_identifier}.fmu"


def read_model_description(path):
    """fmpy's reading of modelDescription.xml, with one clear line for a missing or broken file."""
    p = Path(path)
    if not p.is_file():
        raise FMUError(f"no FMU at {p}" + (" (build it with scripts/build-fmu)"
                                           if p.parent == target_dir() / "fmu" else ""))
    from fmpy import read_model_description as read

    try:
        return read(str(p))
    except zipfile.BadZipFile:
        raise FMUError(f"{p} is not an FMU (not a zip archive)") from None
    except Exception as e:  # fmpy raises plain exceptions for a missing or invalid XML
        why = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise FMUError(f"{p} is not a readable FMU: {why}") from None


def co_simulation(md, path, versions=FMI_VERSIONS):
    """``md`` if it is a Co-Simulation FMU of one of ``versions``, else FMUError naming both."""
    if md.fmiVersion not in versions:
        raise FMUError(f"{path} is an FMI {md.fmiVersion} FMU; this needs FMI "
                       f"{' or '.join(versions)} Co-Simulation")
    if md.coSimulation is None:
        raise FMUError(f"{path} has no Co-Simulation interface (FMI {md.fmiVersion} Model Exchange only)")
    return md


def kind(var):
    """"real", "integer", "boolean" or "string": how a variable's value is passed."""
    if var.type in REAL_TYPES:
        return "real"
    if var.type in INTEGER_TYPES:
        return "integer"
    return var.type.lower()


def start_value(var):
    """A variable's start value in modelDescription.xml, as a Python number or bool (None if
    it has none)."""
    if var.start is None:
        return None
    k = kind(var)
    if k == "real":
        return float(var.start)
    if k == "boolean":
        return var.start in (True, "true", "1", 1)
    if k == "integer":
        return int(var.start)
    return var.start


def main_guard(prog, main, argv=None):
    """Runs a command line's ``main``: a :class:`TvfmuError` (a missing or broken FMU, a
    misspelt name, a refused value, an unreachable scheduler) ends it with one line on stderr
    and exit code 1."""
    try:
        return main(argv)
    except TvfmuError as e:
        print(f"{prog}: {e}", file=sys.stderr)
        return 1


def closest(name, names, what="variable", where=""):
    """FMUError for an unknown name, naming the closest real ones (difflib)."""
    names = list(names)
    same_but_case = [n for n in names if n.lower() == name.lower()]
    near = same_but_case + [n for n in difflib.get_close_matches(name, names, n=3, cutoff=0.6)
                            if n not in same_but_case]
    hint = f"; did you mean {', '.join(repr(n) for n in near)}?" if near else ""
    return FMUError(f"no {what} {name!r}{(' in ' + where) if where else ''}{hint}")


# -- the FMU's log lines, routed by instance name ------------------------------------------------
# FMI 2.0: fmpy's native proxy formats the FMU's variadic message and calls one Python logger,
# held in a single native global. We install one router there (again whenever an instance is
# created, in case someone else replaced it) and file each line under its instance's name.
# FMI 3.0's logger takes a finished message, so each instance has its own (FMU._log3).
_lines: dict = {}
_router = None
_router_lock = threading.Lock()
_names = itertools.count()


def _file(sink, status, category, text):
    label = STATUS[status].upper() if 0 <= status < len(STATUS) else str(status)
    if sink is None:  # not one of ours: what fmpy's default logger does
        print(f"[{label}] {text}")
        return
    sink.append((status, category, text))
    if status == 1:  # a warning raises nothing: say it (errors go into the exception)
        print(f"[{label}] {text}", file=sys.stderr)


def _decode(b):
    return b.decode(errors="replace") if b else ""


def _on_log(env, name, status, category, message):
    _file(_lines.get(_decode(name)), status, _decode(category), _decode(message))


def callbacks():
    """fmi2CallbackFunctions whose logger is the router (the router installed as fmpy's proxy
    target). The structure must outlive the instance: keep it."""
    global _router
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
    from fmpy.logging import addLoggerProxy

    with _router_lock:
        if _router is None:
            _router = fmi2CallbackLoggerTYPE(_on_log)  # alive for the process: the proxy calls it
        cb = fmi2CallbackFunctions()
        cb.logger = _router
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(cb))  # cb.logger points to the native proxy -> _router
    return cb


def log_sink(name):
    """A fresh, unique instance name based on ``name`` and the list its log lines go to."""
    unique = f"{name}#{next(_names)}"
    _lines[unique] = collections.deque(maxlen=50)
    return unique, _lines[unique]


class FMU:
    """One co-simulation instance of an FMI 2.0 or 3.0 FMU, addressed by variable name.

    ``fmu`` is fmpy's ``FMU2Slave`` or ``FMU3Slave`` (its calls raise on Discard/Error,
    :meth:`call` adds the FMU's message); ``api`` is ``"fmi2"`` or ``"fmi3"``, the prefix of the
    C functions; :meth:`raw_reals` and :meth:`raw_step` are ctypes calls for loops where
    fmpy's wrappers cost too much.
    """

    def __init__(self, path, instance_name="tvfmu", logging=False, unpack_in=None):
        """``unpack_in``: the folder the FMU is unpacked under (default: the temporary folder).
        A dask worker gives its own, which dask removes where the worker's exit skips atexit
        (forked workers)."""
        from fmpy import extract

        self.path = str(path)
        self.md = co_simulation(read_model_description(self.path), self.path)
        self.fmi3 = self.md.fmiVersion == "3.0"
        self.api = "fmi3" if self.fmi3 else "fmi2"
        self.real = "Float64" if self.fmi3 else "Real"  # fmi2GetReal, fmi3GetFloat64
        self.model = self.md.coSimulation.modelIdentifier
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.unzipdir = extract(self.path, tempfile.mkdtemp(dir=unpack_in))
        atexit.register(shutil.rmtree, self.unzipdir, True)
        self.name, self.log = log_sink(instance_name)
        kw = dict(guid=self.md.guid, unzipDirectory=self.unzipdir, modelIdentifier=self.model,
                  instanceName=self.name)
        try:
            if self.fmi3:
                from fmpy.fmi3 import FMU3Slave

                self.fmu = FMU3Slave(**kw)
            else:
                from fmpy.fmi2 import FMU2Slave

                self.fmu = FMU2Slave(**kw)
        except Exception as e:  # fmpy: no binary for this platform, or one that does not load
            shutil.rmtree(self.unzipdir, ignore_errors=True)
            raise FMUError(f"{self.path}: {str(e).splitlines()[0]}") from None
        try:
            if self.fmi3:
                self.fmu.instantiate(loggingOn=logging, logMessage=self._log3)
            else:
                self._callbacks = callbacks()
                self.fmu.instantiate(callbacks=self._callbacks, loggingOn=logging)
        except Exception as e:
            raise FMUError(f"{self.model}: {self.api}Instantiate failed{self.messages(': ')}") from e
        self.raw = self.fmu._functions
        self.component = self.fmu.component
        self.time = 0.0

    def _log3(self, env, status, category, message):
        _file(self.log, status, _decode(category), _decode(message))

    # -- names -----------------------------------------------------------------------------------
    def var(self, name, causality=None):
        v = self.variables.get(name)
        if v is None or (causality and v.causality not in causality):
            pool = [n for n, x in self.variables.items() if not causality or x.causality in causality]
            what = "/".join(causality) if causality else "variable"
            raise closest(name, pool, what, self.model)
        return v

    def vr(self, name, causality=None):
        return self.var(name, causality).valueReference

    def names(self, *causality):
        return [n for n, v in self.variables.items() if v.causality in causality]

    def start(self, name):
        """The start value in modelDescription.xml, as a Python number or bool."""
        value = start_value(self.var(name))
        if value is None:
            raise FMUError(f"{self.model}: {name} has no start value")
        return value

    # -- calls -----------------------------------------------------------------------------------
    def messages(self, prefix=""):
        """The FMU's log lines since the last call of this (joined), prefixed if there are any."""
        lines = [m for _, _, m in self.log]
        self.log.clear()
        return prefix + " / ".join(lines) if lines else ""

    def call(self, what, fn, *args):
        """fn(*args), an FMI call through fmpy; a refusal raises with the FMU's message."""
        self.log.clear()
        try:
            return fn(*args)
        except Exception as e:
            why = self.messages()  # the FMU's line names the function, variable and value
            raise FMUError(f"{self.model}: {why}" if why else f"{self.model}: {what}: {e}") from None

    def check(self, what, status):
        """A raw call's status: Discard or worse raises with the FMU's message."""
        if status > 1:
            raise FMUError(f"{self.model}: {what} returned "
                           f"{STATUS[status] if status < len(STATUS) else status}{self.messages(': ')}")
        return status

    def _typed(self, verb, v):
        """fmpy's method (``setReal``, ``getFloat64``, ...) for variable ``v``, and the C name."""
        k = kind(v)
        if self.fmi3:
            t = "Int64" if v.type == "Enumeration" else v.type
        else:
            t = {"real": "Real", "integer": "Integer", "boolean": "Boolean", "string": "String"}[k]
        return getattr(self.fmu, verb + t), f"{self.api}{verb.title()}{t}"

    def set(self, name, value):
        v = self.var(name)
        settable_start = v.causality == "output" and v.initial == "exact"  # a state's start
        if v.causality not in ("parameter", "input") and not settable_start:
            raise FMUError(f"{self.model}: {name} is a {v.causality} and cannot be set")
        fn, c_name = self._typed("set", v)
        k = kind(v)
        if k == "real":
            value = float(value)
        elif k == "integer":
            if int(value) != value:
                raise FMUError(f"{self.model}: {name} is an Integer, not {value!r}")
            value = int(value)
        elif k == "boolean":
            value = bool(value)
        else:
            value = str(value)
        self.call(f"{c_name}({name} = {value!r})", fn, [v.valueReference], [value])

    def get(self, names):
        """Values of any variables by name, as a dict."""
        out = {}
        for name in names:
            v = self.var(name)
            fn, c_name = self._typed("get", v)
            x = self.call(c_name, fn, [v.valueReference])[0]
            out[name] = bool(x) if kind(v) == "boolean" else x
        return out

    def real_buffer(self, names):
        """(value references, values) ctypes arrays for repeated get/set of Real ``names``."""
        vrs = [self.vr(n) for n in names]
        return (ctypes.c_uint * len(vrs))(*vrs), (ctypes.c_double * len(vrs))()

    def raw_reals(self, verb, vrs, values):
        """A ctypes call, no arguments, that gets (``verb`` "Get") or sets ("Set") the Real
        variables ``vrs`` from or into ``values`` (the arrays of :meth:`real_buffer`); it
        returns the FMI status."""
        f, n = self.raw[f"{self.api}{verb}{self.real}"], len(vrs)
        if self.fmi3:
            return functools.partial(f, self.component, vrs, n, values, n)
        return functools.partial(f, self.component, vrs, n, values)

    def raw_step(self):
        """A ctypes call ``(t, h)`` of fmi2DoStep / fmi3DoStep; it returns the FMI status."""
        f, c = self.raw[f"{self.api}DoStep"], self.component
        if not self.fmi3:
            return lambda t, h: f(c, t, h, 1)
        # The FMU neither returns early nor asks for event mode (hasEventMode="false"): the
        # flags are written and not read.
        flags = [ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double()]
        refs = [ctypes.byref(x) for x in flags]
        return lambda t, h: f(c, t, h, 1, *refs)

    def get_reals(self, vrs):
        return self.call(f"{self.api}Get{self.real}", getattr(self.fmu, f"get{self.real}"), vrs)

    def set_reals(self, vrs, values):
        self.call(f"{self.api}Set{self.real}", getattr(self.fmu, f"set{self.real}"), vrs, values)

    def get_output_derivatives(self, vrs):
        """The first time derivatives of Real outputs ``vrs`` (fmi2GetRealOutputDerivatives,
        fmi3GetOutputDerivatives; the FMU must declare maxOutputDerivativeOrder >= 1)."""
        if self.fmi3:
            return self.call("fmi3GetOutputDerivatives", self.fmu.getOutputDerivatives, vrs,
                             [1] * len(vrs))
        return self.call("fmi2GetRealOutputDerivatives", self.fmu.getRealOutputDerivatives, vrs,
                         [1] * len(vrs))

    def set_input_derivatives(self, vrs, values):
        """The first time derivatives of continuous inputs ``vrs`` from the current
        communication point on (fmi2SetRealInputDerivatives: FMI 2.0 only, for an FMU with
        canInterpolateInputs)."""
        if self.fmi3:
            raise FMUError(f"{self.model}: FMI 3.0 Co-Simulation has no input derivatives")
        self.call("fmi2SetRealInputDerivatives", self.fmu.setRealInputDerivatives, vrs,
                  [1] * len(vrs), values)

    def directional_derivative(self, unknowns, knowns, seed):
        """The partial derivatives of Real outputs ``unknowns`` along ``seed`` on the inputs
        ``knowns`` at the current point (fmi2GetDirectionalDerivative,
        fmi3GetDirectionalDerivative; in Co-Simulation the knowns are inputs only)."""
        f = self.fmu.getDirectionalDerivative
        return self.call(f"{self.api}GetDirectionalDerivative", f, unknowns, knowns, seed)

    def setup(self, tolerance=None, start_time=0.0, stop_time=None):
        """Into Initialization Mode: fmi2SetupExperiment and fmi2EnterInitializationMode, or
        fmi3EnterInitializationMode (which takes the experiment's times)."""
        if self.fmi3:
            self.call("fmi3EnterInitializationMode", self.fmu.enterInitializationMode, tolerance,
                      start_time, stop_time)
            return
        self.call("fmi2SetupExperiment", self.fmu.setupExperiment, tolerance, start_time, stop_time)
        self.call("fmi2EnterInitializationMode", self.fmu.enterInitializationMode)

    def exit_initialization(self):
        self.call(f"{self.api}ExitInitializationMode", self.fmu.exitInitializationMode)

    def step(self, t, h):
        self.call(f"{self.api}DoStep(t = {t!r}, h = {h!r})", self.fmu.doStep, t, h)

    def terminate(self):
        self.call(f"{self.api}Terminate", self.fmu.terminate)

    def reset(self):
        self.call(f"{self.api}Reset", self.fmu.reset)

    def get_state(self):
        get = self.fmu.getFMUState if self.fmi3 else self.fmu.getFMUstate
        return self.call(f"{self.api}GetFMUState", get)

    def set_state(self, state):
        put = self.fmu.setFMUState if self.fmi3 else self.fmu.setFMUstate
        self.call(f"{self.api}SetFMUState", put, state)

    def free_state(self, state):
        free = self.fmu.freeFMUState if self.fmi3 else self.fmu.freeFMUstate
        self.call(f"{self.api}FreeFMUState", free, state)

    def close(self, terminate=False):
        """Terminate (if asked; an instance in the error state cannot) and FreeInstance."""
        if terminate:
            try:
                self.fmu.terminate()
            except Exception:
                pass
        try:
            self.fmu.freeInstance()
        finally:
            _lines.pop(self.name, None)
            shutil.rmtree(self.unzipdir, ignore_errors=True)


"""Where the FMUs are, and one FMU instance through fmpy, addressed by variable name.

    path = fmu_path("TrackedVehicle")      # $TVFMU_FMU_DIR/TrackedVehicle.fmu, else target/fmu/
    f = FMU(path, "me")                    # read, unpacked, instantiated; errors in one line
    f.vr("turnradius")                     # FMUError: ... did you mean 'turnRadius'?
    f.start("sprocketRadius")              # 0.3, the start value in modelDescription.xml

Every call that the FMU answers with Discard, Error or Fatal raises :class:`FMUError` with the
FMU's own log lines for that instance (the FMU logs them whatever ``loggingOn`` says). fmpy is
imported only when an FMU is opened, so this module is cheap to import (command-line ``--help``).
"""

from __future__ import annotations

import atexit
import collections
import ctypes
import difflib
import itertools
import os
import shutil
import sys
import threading
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FMU_DIR_ENV = "TVFMU_FMU_DIR"
STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


class FMUError(RuntimeError):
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


def main_guard(prog, main, argv=None):
    """Runs a command line's ``main``: an :class:`FMUError` (a missing or broken FMU, a
    misspelt name, a refused value) ends it with one line on stderr and exit code 1."""
    try:
        return main(argv)
    except FMUError as e:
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
# fmpy's native proxy formats the FMU's variadic message and calls one Python logger, held in a
# single native global. We install one router there (again whenever an instance is created, in
# case someone else replaced it) and file each line under its instance's name.
_lines: dict = {}
_router = None
_router_lock = threading.Lock()
_names = itertools.count()


def _on_log(env, name, status, category, message):
    name = name.decode(errors="replace") if name else ""
    text = message.decode(errors="replace") if message else ""
    label = STATUS[status].upper() if 0 <= status < len(STATUS) else str(status)
    sink = _lines.get(name)
    if sink is None:  # not one of ours: what fmpy's default logger does
        print(f"[{label}] {text}")
        return
    sink.append((status, category.decode(errors="replace") if category else "", text))
    if status == 1:  # a warning raises nothing: say it (errors go into the exception)
        print(f"[{label}] {text}", file=sys.stderr)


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
        addLoggerProxy(ctypes.byref(cb))  # cb.logger is now the native proxy -> _router
    return cb


def log_sink(name):
    """A fresh, unique instance name based on ``name`` and the list its log lines go to."""
    unique = f"{name}#{next(_names)}"
    _lines[unique] = collections.deque(maxlen=50)
    return unique, _lines[unique]


class FMU:
    """One co-simulation instance of an FMU, addressed by variable name.

    ``fmu`` is fmpy's ``FMU2Slave`` (its calls raise on Discard/Error, :meth:`call` adds the FMU's
    message); ``raw`` the ctypes functions, for loops where fmpy's wrappers cost too much.
    """

    def __init__(self, path, instance_name="tvfmu", logging=False):
        from fmpy import extract
        from fmpy.fmi2 import FMU2Slave

        self.path = str(path)
        self.md = read_model_description(self.path)
        if self.md.coSimulation is None:
            raise FMUError(f"{self.path} has no Co-Simulation interface")
        self.model = self.md.coSimulation.modelIdentifier
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.unzipdir = extract(self.path)
        atexit.register(shutil.rmtree, self.unzipdir, True)
        self.name, self.log = log_sink(instance_name)
        self._callbacks = callbacks()
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=self.model, instanceName=self.name)
        try:
            self.fmu.instantiate(callbacks=self._callbacks, loggingOn=logging)
        except Exception as e:
            raise FMUError(f"{self.model}: fmi2Instantiate failed{self.messages(': ')}") from e
        self.raw = self.fmu._functions
        self.component = self.fmu.component
        self.time = 0.0

    # -- names -----------------------------------------------------------------------------------
    def var(self, name, causality=None):
        v = self.variables.get(name)
        if v is None or (causality and v.causality not in causality):
            pool = [n for n, x in self.variables.items() if not causality or x.causality in causality]
            kind = "/".join(causality) if causality else "variable"
            raise closest(name, pool, kind, self.model)
        return v

    def vr(self, name, causality=None):
        return self.var(name, causality).valueReference

    def names(self, *causality):
        return [n for n, v in self.variables.items() if v.causality in causality]

    def start(self, name):
        """The start value in modelDescription.xml, as a Python number or bool."""
        v = self.var(name)
        if v.start is None:
            raise FMUError(f"{self.model}: {name} has no start value")
        if v.type == "Real":
            return float(v.start)
        if v.type == "Boolean":
            return v.start in (True, "true", "1", 1)
        if v.type in ("Integer", "Enumeration"):
            return int(v.start)
        return v.start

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

    def set(self, name, value):
        v = self.var(name)
        settable_start = v.causality == "output" and v.initial == "exact"  # a state's start
        if v.causality not in ("parameter", "input") and not settable_start:
            raise FMUError(f"{self.model}: {name} is a {v.causality} and cannot be set")
        vr = [v.valueReference]
        if v.type == "Real":
            self.call(f"fmi2SetReal({name} = {value!r})", self.fmu.setReal, vr, [float(value)])
        elif v.type in ("Integer", "Enumeration"):
            if int(value) != value:
                raise FMUError(f"{self.model}: {name} is an Integer, not {value!r}")
            self.call(f"fmi2SetInteger({name} = {value!r})", self.fmu.setInteger, vr, [int(value)])
        elif v.type == "Boolean":
            self.call(f"fmi2SetBoolean({name} = {value!r})", self.fmu.setBoolean, vr, [bool(value)])
        else:
            self.call(f"fmi2SetString({name})", self.fmu.setString, vr, [str(value)])

    def get(self, names):
        """Values of any variables by name, as a dict."""
        out = {}
        for name in names:
            v = self.var(name)
            vr = [v.valueReference]
            if v.type == "Real":
                out[name] = self.call("fmi2GetReal", self.fmu.getReal, vr)[0]
            elif v.type == "Boolean":
                out[name] = bool(self.call("fmi2GetBoolean", self.fmu.getBoolean, vr)[0])
            elif v.type == "String":
                out[name] = self.call("fmi2GetString", self.fmu.getString, vr)[0]
            else:
                out[name] = self.call("fmi2GetInteger", self.fmu.getInteger, vr)[0]
        return out

    def real_buffer(self, names):
        """(value references, values) ctypes arrays for repeated fmi2Get/SetReal of ``names``."""
        vrs = [self.vr(n) for n in names]
        return (ctypes.c_uint * len(vrs))(*vrs), (ctypes.c_double * len(vrs))()

    def get_reals(self, vrs):
        return self.call("fmi2GetReal", self.fmu.getReal, vrs)

    def set_reals(self, vrs, values):
        self.call("fmi2SetReal", self.fmu.setReal, vrs, values)

    def setup(self, tolerance=None, start_time=0.0, stop_time=None):
        """fmi2SetupExperiment, then fmi2EnterInitializationMode."""
        self.call("fmi2SetupExperiment", self.fmu.setupExperiment, tolerance, start_time, stop_time)
        self.call("fmi2EnterInitializationMode", self.fmu.enterInitializationMode)

    def exit_initialization(self):
        self.call("fmi2ExitInitializationMode", self.fmu.exitInitializationMode)

    def step(self, t, h):
        self.call(f"fmi2DoStep(t = {t!r}, h = {h!r})", self.fmu.doStep, t, h)

    def close(self, terminate=False):
        """fmi2Terminate (if asked; an instance in the error state cannot) and fmi2FreeInstance."""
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

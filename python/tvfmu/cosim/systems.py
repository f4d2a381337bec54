"""The coupled drivetrain + vehicle systems, in either causality, and their reference.

A *system* names two FMUs, the parameters of each, and the connections between them:

- ``speed`` causality: ``Drivetrain`` (load torques in, integrates the drive inertia, outputs
  sprocket speeds) with ``TrackedVehicle`` (sprocket speeds in, load torques ``sprocketTorque*``
  out);
- ``torque`` causality: ``DrivetrainTorque`` (sprocket speeds in, drive torques out) with
  ``TrackedVehicleTorque`` (drive torques in, integrates the inertia, outputs the sprocket
  speeds).

Each drive FMU fits one vehicle FMU only: the model identifiers say the causality.

Both are the same equations as :func:`monolithic` (the ``drivetrain-monolithic`` binary: one
ODE, one process), which is what a coupled run converges to as the communication step shrinks.

A *schedule* is a list of ``(t, speedCommand, steerRatio)``: piecewise constant, from ``t`` on.
"""

from __future__ import annotations

import functools
import io
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from ..fmu import (FMI_VERSIONS, FMUError, TvfmuError, co_simulation, fmu_path,  # noqa: F401
                   read_model_description, target_dir)  # (fmu_path: re-exported)

# numpy is imported where it is used: a system's description (and --help) needs none.


def monolithic_binary() -> Path:
    return target_dir() / "release" / "drivetrain-monolithic"


@dataclass(frozen=True)
class Connection:
    src: str        # "drive" or "vehicle"
    src_var: str
    dst: str
    dst_var: str


SPEED_CONNECTIONS = (
    Connection("drive", "omegaLeft", "vehicle", "omegaLeft"),
    Connection("drive", "omegaRight", "vehicle", "omegaRight"),
    Connection("vehicle", "sprocketTorqueLeft", "drive", "loadTorqueLeft"),
    Connection("vehicle", "sprocketTorqueRight", "drive", "loadTorqueRight"),
)

TORQUE_CONNECTIONS = (
    Connection("drive", "driveTorqueLeft", "vehicle", "driveTorqueLeft"),
    Connection("drive", "driveTorqueRight", "vehicle", "driveTorqueRight"),
    Connection("vehicle", "omegaLeft", "drive", "sprocketSpeedLeft"),
    Connection("vehicle", "omegaRight", "drive", "sprocketSpeedRight"),
)


@functools.lru_cache(maxsize=None)
def _parameters(path, mtime_ns):
    return tuple(v.name for v in read_model_description(path).modelVariables
                 if v.causality == "parameter")


def parameters(model_identifier):
    """The parameter names of an FMU, from its modelDescription.xml."""
    p = fmu_path(model_identifier)
    return _parameters(str(p), p.stat().st_mtime_ns if p.exists() else 0)


# Channels every run records, by the FMU that has them (System.recorded adds the sprocket speeds
# from whichever FMU owns them); tests/python/test_cosim.py holds them against the FMUs.
VEHICLE_CHANNELS = ("X", "Y", "psi", "u", "v", "r", "sprocketTorqueLeft", "sprocketTorqueRight",
                    "slidingPower", "speed")
DRIVE_CHANNELS = ("driveTorqueLeft", "driveTorqueRight", "omegaCommandLeft", "omegaCommandRight",
                  "controllerIntegralLeft", "controllerIntegralRight")
# The system's own inputs: the drive's commands, nominal speed [m/s] and steer ratio [1].
COMMANDS = ("speedCommand", "steerRatio")


# One drive inertia J, wherever the system integrates it: the drive (speed causality) or the
# vehicle's sprockets (torque causality).
ALIASES = {"driveInertia": "sprocketInertia"}


@dataclass
class System:
    causality: str                       # "speed" or "torque"
    params: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.causality not in ("speed", "torque"):
            raise ValueError(f"causality must be 'speed' or 'torque', not {self.causality!r}")
        if not self.params:
            return
        known = {*parameters(self.vehicle_id), *parameters(self.drive_id), *ALIASES}
        unknown = set(self.params) - known
        if unknown:
            import difflib

            near = {k: difflib.get_close_matches(k, sorted(known), 2) for k in sorted(unknown)}
            raise ValueError("unknown parameters: " + "; ".join(
                f"{k!r}" + (f" (did you mean {', '.join(map(repr, m))}?)" if m else "")
                for k, m in near.items()))

    @property
    def drive_id(self):
        return "Drivetrain" if self.causality == "speed" else "DrivetrainTorque"

    @property
    def vehicle_id(self):
        return "TrackedVehicle" if self.causality == "speed" else "TrackedVehicleTorque"

    @property
    def connections(self):
        return SPEED_CONNECTIONS if self.causality == "speed" else TORQUE_CONNECTIONS

    def _params_of(self, model_identifier):
        if not self.params:
            return {}
        names = parameters(model_identifier)
        p = {k: v for k, v in self.params.items() if k in names}
        for alias, target in ALIASES.items():
            # Only where the drive does not integrate J itself (torque causality): in speed
            # causality the vehicle's sprocketInertia is its compliant final drive's own.
            if (alias in self.params and target in names and alias not in names
                    and alias not in parameters(self.drive_id)):
                p[target] = self.params[alias]
        return p

    def vehicle_params(self):
        """The parameters the vehicle FMU declares (e.g. sprocketRadius goes to both FMUs)."""
        return self._params_of(self.vehicle_id)

    def drive_params(self):
        return self._params_of(self.drive_id)

    @property
    def omega_source(self):
        """(instance, variable prefix) where the sprocket speeds are read."""
        return ("drive", "omega") if self.causality == "speed" else ("vehicle", "omega")

    @property
    def recorded(self):
        """(instance, variable, column) of every channel a run records, in the order of its
        result's columns after ``time``."""
        own, prefix = self.omega_source
        return ([("vehicle", n, n) for n in VEHICLE_CHANNELS]
                + [("drive", n, n) for n in DRIVE_CHANNELS]
                + [(own, prefix + "Left", "omegaLeft"), (own, prefix + "Right", "omegaRight")])

    @property
    def columns(self):
        return ("time", *(c for _, _, c in self.recorded))

    def check_fmus(self, versions=FMI_VERSIONS):
        """Both FMUs, each a Co-Simulation FMU of one of ``versions`` with every variable the
        system connects, commands and records (by name and causality); else FMUError naming
        the first that is not. Returns their model descriptions, by instance."""
        mds = {}
        for key, mid in (("drive", self.drive_id), ("vehicle", self.vehicle_id)):
            path = fmu_path(mid)
            mds[key] = co_simulation(read_model_description(path), path, versions)
        need = [(c.src, c.src_var, "output") for c in self.connections]
        need += [(c.dst, c.dst_var, "input") for c in self.connections]
        need += [("drive", n, "input") for n in COMMANDS]
        need += [(k, n, "output") for k, n, _ in self.recorded]
        for key, name, causality in need:
            v = next((x for x in mds[key].modelVariables if x.name == name), None)
            if v is None or v.causality != causality:
                mid = self.drive_id if key == "drive" else self.vehicle_id
                has = f"has it as a {v.causality}" if v is not None else "has no such variable"
                raise FMUError(f"{fmu_path(mid)}: the {self.causality}-causality system needs the "
                               f"{causality} {name} of {mid}; this FMU {has}")
        return mds


def schedule_at(schedule, t):
    vn, n = 0.0, 1.0
    for ts, v, s in schedule:
        if ts <= t + 1e-12:
            vn, n = v, s
    return vn, n


def monolithic(t_end, dt, schedule, params=None, rtol=1e-9):
    """The reference solution: ``drivetrain-monolithic`` on a grid of ``dt``. Returns a dict of
    numpy arrays by column name (``time``, the 10 states, torques, powers, ...)."""
    import numpy as np

    exe = monolithic_binary()
    if not exe.exists():
        raise TvfmuError(f"{exe} is missing: run scripts/build-fmu")
    args = [str(exe), "--t-end", repr(float(t_end)), "--dt", repr(float(dt)), "--rtol", repr(rtol),
            "--schedule", ",".join(f"{t!r}:{v!r}:{n!r}" for t, v, n in schedule)]
    for k, v in (params or {}).items():
        args.append(f"{k}={float(v)!r}")
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != 0:
        raise TvfmuError(f"{exe.name} failed (exit code {p.returncode}): "
                         + (p.stderr.strip().splitlines() or ["no message"])[-1])
    data = np.genfromtxt(io.StringIO(p.stdout), delimiter=",", names=True)
    return {name: np.asarray(data[name]) for name in data.dtype.names}


def interp(result, name, t):
    import numpy as np

    return np.interp(t, result["time"], result[name])


# Scales of the coupling error, per channel: an error is |x - x_ref| / max(max|x_ref|, floor).
ERROR_FLOORS = {"u": 1.0, "r": 0.1, "omegaLeft": 3.0, "omegaRight": 3.0, "X": 1.0, "Y": 1.0,
                "psi": 0.1, "driveTorqueLeft": 1e3, "driveTorqueRight": 1e3}


def coupling_error(result, reference, names=("u", "r", "omegaLeft", "omegaRight")):
    """Largest deviation from the reference over the run, per channel, on the result's grid
    (the reference interpolated linearly), each scaled by the reference's largest magnitude
    (floored by :data:`ERROR_FLOORS`: 1 m/s, 0.1 rad/s, 3 rad/s). Returns
    ``(max over channels, dict by channel)``; a run that diverged gives ``inf``."""
    import numpy as np

    t = result["time"]
    errs = {}
    for n in names:
        ref = interp(reference, n, t)
        scale = max(np.max(np.abs(reference[n])), ERROR_FLOORS.get(n, 1e-9))
        e = np.abs(result[n] - ref)
        errs[n] = float(np.max(e) / scale) if np.all(np.isfinite(e)) else float("inf")
    return max(errs.values()), errs

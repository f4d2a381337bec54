"""Co-simulation of the tracked vehicle with the example drivetrain FMUs, in both causalities.

- :mod:`.systems`: the coupled systems (speed and torque causality) and the monolithic reference;
- :mod:`.fmpy_master`: our own Gauss-Seidel / Jacobi master on fmpy;
- :mod:`.libcosim_master`: the same system in libcosimpy, from an OSP system structure file,
  always in a subprocess (libcosim can crash the process on a bad FMU);
- :mod:`.container`: the same system as one FMU made by fmucontainer;
- :mod:`.ssp`: an SSP 1.0 description (.ssp) of the coupled system.

docs/cosim.md has the results: stability of explicit speed-causality coupling, and the coupling
error against the communication step per causality and master.
"""
from .systems import System, coupling_error, monolithic  # noqa: F401

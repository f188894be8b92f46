"""Generic fixed-step co-simulation master for FMI 2.0 co-simulation FMUs.

The package knows nothing about ships: it couples whatever FMUs a
:class:`~orchestrator.system.System` lists, with the schemes of
:mod:`orchestrator.stepping` run by :mod:`orchestrator.master`, post-processes
signals with :mod:`orchestrator.fit`, and exports a system for other masters
(SSP, OSP-IS) and runs it there.  It depends on numpy, xarray, fmpy (and
lxml, which fmpy brings, for the SSP schemas; libcosimpy for libcosim runs)
and the standard library only.  Conventions: ``docs/conventions.md``.

Modules
-------
system
    The system description (components, connections, scheme, recording).
ssd
    Its SSP 1.0 ``SystemStructure.ssd`` reader/writer.
master
    :func:`run` (the co-simulation: FMU life cycle, time loop, failures).
wiring, stepping, relaxation, units
    The parts of the master: set-up (interface slots, record columns,
    arrays), one communication step of each scheme (input semantics,
    prediction weights), the interface updates of the iterative scheme, one
    FMU with its ctypes exchange buffers.
fastloop
    The time loop of the explicit schemes compiled (C, bit-identical to the Python
    loop), for systems of FMUs that run no Python (not pythonfmu FMUs).
results
    Recording of a run and :func:`write_results` (NetCDF and CSV).
errors
    :class:`MasterError`, :class:`FMUError`, :class:`DivergenceError`.
variables
    Units, signal globs, metadata checks and variables tables of FMUs.
export
    SSP 1.0 package and OSP-IS (libcosim) writers, SSP schema validation,
    opening an export again, the libcosim-safe step.
cosim
    Running an exported system in libcosim, fmpy's SSP runner and the
    orchestrator (Jacobi/hold), and comparing the results.
crosscheck
    FMI Cross-Check artefacts and their check with ``fmpy.simulate_fmu``.
hosting
    Python FMUs in this process: unpacked folders kept, stale modules dropped.
fit
    Harmonic least-squares fits and the steady-amplitude settle test.
"""
from .system import (Component, Connection, Scheme, System, SystemDescriptionError,
                     connect_arrays)
from .ssd import read_ssd, write_ssd
from .errors import DivergenceError, FMUError, MasterError
from .master import run
from .results import write_results
from .fit import HarmonicFit, SteadyAmplitude, harmonic_fit, steady_amplitude

__all__ = [
    "Component", "Connection", "Scheme", "System", "SystemDescriptionError",
    "connect_arrays", "read_ssd", "write_ssd",
    "DivergenceError", "FMUError", "MasterError", "run", "write_results",
    "HarmonicFit", "SteadyAmplitude", "harmonic_fit", "steady_amplitude",
]

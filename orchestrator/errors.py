"""Errors of a co-simulation run (:func:`orchestrator.master.run`).

Configuration problems found before anything runs are
:class:`~orchestrator.system.SystemDescriptionError` s; what fails while the
FMUs run is a :class:`MasterError`: an :class:`FMUError` (an FMI call failed)
or a :class:`DivergenceError` (a signal became non-finite or too large).  Both
carry the results recorded before as ``.results``.
"""
from __future__ import annotations

import xarray as xr


class MasterError(RuntimeError):
    """A co-simulation run failed; ``.results`` holds what was recorded."""

    def __init__(self, message: str, results: xr.Dataset | None = None):
        super().__init__(message)
        self.results = results


class FMUError(MasterError):
    """An FMI call of one component failed.

    Attributes
    ----------
    component : str
    call : str
        FMI function without the ``fmi2`` prefix, e.g. ``"doStep"``.
    time : float
        Communication time of the call (start of the step for ``doStep``).
    step : int
        Number of the step in progress (1-based; 0 during initialization).
    status : int or None
        FMI status returned (3 error, 4 fatal), None if fmpy raised otherwise.
    fmu_log : list of str
        The last messages the FMU logged.
    results : xarray.Dataset
    """

    def __init__(self, message, *, component, call, time, step, status=None,
                 fmu_log=(), results=None):
        super().__init__(message, results)
        self.component = component
        self.call = call
        self.time = time
        self.step = step
        self.status = status
        self.fmu_log = list(fmu_log)


class DivergenceError(MasterError):
    """An interface value or recorded output became non-finite or too large.

    Attributes
    ----------
    scheme : str
    step : int
        Number of the step (1-based) at whose end the value appeared.
    time : float
        Time of the value (end of that step).
    signal : str
        ``"component.variable"``.
    value : float
    results : xarray.Dataset
    """

    def __init__(self, message, *, scheme, step, time, signal, value, results=None):
        super().__init__(message, results)
        self.scheme = scheme
        self.step = step
        self.time = time
        self.signal = signal
        self.value = value

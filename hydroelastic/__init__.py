"""Time-domain hydroelastic analysis of ships as FMI 2.0 co-simulation units.

The front door of the toolkit.  The pipeline is

    case -> BEM database -> FMUs -> master -> results

- :func:`load_case`: a built-in case name or a TOML file -> :class:`Case`;
- :func:`run`: one regular-wave co-simulation of a structure FMU and the
  Hydro FMU, with its steady amplitudes and the frequency-domain reference;
  its main result ``run(...).dataset`` is the xarray Dataset of the run's
  NetCDF file (time, x, units);
- :func:`rao`: the response amplitude operators over lambda/L (co-simulation
  and frequency domain, in parallel processes), the Dataset of ``rao.nc``;
- :func:`reference`: the frequency-domain solution alone (seconds), a Dataset
  over omega (ascending), dof and x.

Complex amplitudes and phases, in the API and in every file:
y(t) = Re(Y e^{+i omega t}) = |Y| cos(omega t + phase), phase = arg Y, the
wave crest at midship at t = 0 (``docs/conventions.md`` section 2).

Packages: :mod:`fmus` is the FMU runtime and builder, :mod:`orchestrator` the
ship-agnostic co-simulation master, this package the application (cases,
pre-processing, studies, exports, plots, CLI).  Conventions (axes, phases,
scales, FMU interface): ``docs/conventions.md``.
"""
from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from .case import Case, CaseError, builtin_cases, structures
from .case import resolve as load_case
from .version import __version__

if TYPE_CHECKING:               # the heavy imports only for type checkers
    import xarray

    from .studies.runs import WaveRun

__all__ = ["Case", "CaseError", "builtin_cases", "load_case", "run", "rao", "rao_rows",
           "reference", "structures", "__version__"]


def run(case: str | os.PathLike | Case = "paper_barge", structure: str = "modal",
        lambda_over_L: float = 1.0, **options: Any) -> WaveRun:
    """One regular head-wave co-simulation: :func:`hydroelastic.studies.runs.wave_run`.

    Parameters
    ----------
    case : str, path or Case
        A built-in case name, a TOML file or a :class:`Case`.
    structure : {"modal", "fem"}
    lambda_over_L : float
        Wave length / hull length (one number; a sweep: :func:`rao`).
    **options
        ``dt``, ``periods``, ``scheme`` (a name of :data:`hydroelastic.schemes.SCHEMES`
        or an :class:`orchestrator.system.Scheme`), ``out_dir``, ``hydro_parameters``,
        ``structure_parameters`` (FMU parameters; those the run sets itself, e.g.
        ``wave_frequency``, are refused unless equal:
        :func:`~hydroelastic.studies.runs.check_run_parameters`), ``amplitude`` (m) or
        ``steepness`` (H/lambda), ``froude_krylov`` ("linear" or "nonlinear",
        docs/nonlinear-loads.md), ``deflection_x`` (extra deflection points, m),
        ``allow_short`` (a record too short for the amplitude fit is run and kept,
        without amplitudes, instead of refused).

    Returns
    -------
    WaveRun
        Its main result is ``.dataset``: the xarray Dataset the run's NetCDF file holds
        (:func:`hydroelastic.results.run_dataset`: ``bending_moment(time, x)``,
        ``shear_force(time, x)``, ``deflection(time, x_deflection)`` (total),
        ``heave``, ``pitch``, ``wave_elevation(time)``, the steady amplitudes and phases
        and their ``_fd`` reference, units in the attributes); ``amplitudes``,
        ``reference``, ``phases`` are the same numbers as dicts.
    """
    from .studies.runs import wave_run
    return wave_run(load_case(case), structure, lambda_over_L, **options)


def rao(case: str | os.PathLike | Case = "paper_barge", structure: str = "both",
        lambda_over_L: float | Sequence[float] | None = None,
        **options: Any) -> xarray.Dataset:
    """The RAOs over lambda/L, co-simulation and frequency domain: the Dataset of
    ``rao.nc`` (:func:`hydroelastic.results.rao_dataset` of
    :func:`hydroelastic.studies.sweeps.rao_sweep`).

    Parameters
    ----------
    case : str, path or Case
    structure : {"modal", "fem", "both"}
    lambda_over_L : float or sequence of float, optional
        Default: the case's ``[waves] lambda_over_L``.
    **options
        ``dt``, ``periods``, ``processes``, ``scheduler``, ``radiation``, ``amplitude`` or
        ``steepness``, ``froude_krylov``, ``deflection_x``.

    Returns
    -------
    xarray.Dataset
        Over (structure, lambda_over_L, x / x_deflection): ``bending_moment_rao``,
        ``shear_force_rao``, ``deflection_rao``, ``heave_rao``, ``pitch_rao``, their
        ``_phase`` (degree) and ``_fd`` values, nondimensional (docs/conventions.md
        section 6); the rows of ``rao.csv`` are :func:`rao_rows`.
    """
    from .results import rao_dataset
    from .studies.sweeps import at_case_amplitude
    case, rows = _rao_rows(case, structure, lambda_over_L, options)
    return rao_dataset(case, at_case_amplitude(case, rows))


def rao_rows(case: str | os.PathLike | Case = "paper_barge", structure: str = "both",
             lambda_over_L: float | Sequence[float] | None = None,
             **options: Any) -> list[dict]:
    """The rows of ``rao.csv`` (:func:`hydroelastic.studies.sweeps.rao_table`), arguments
    as :func:`rao`."""
    from .studies.sweeps import rao_table
    case, rows = _rao_rows(case, structure, lambda_over_L, options)
    return rao_table(case, rows)


def _rao_rows(case, structure, lambda_over_L, options):
    from .studies.runs import lambda_values
    from .studies.sweeps import rao_sweep
    case = load_case(case)
    if lambda_over_L is None:
        lambda_over_L = _case_lambdas(case)
    return case, rao_sweep(case, structures(structure), lambda_values(lambda_over_L),
                           **options)


def _case_lambdas(case) -> list[float]:
    from .studies.sweeps import case_sweep
    return case_sweep(case)


def reference(case: str | os.PathLike | Case = "paper_barge", structure: str = "modal",
              lambda_over_L: float | Sequence[float] | None = (1.0,), *,
              coarse: bool = False, deflection_x: Sequence[float] | None = None,
              **options: Any) -> xarray.Dataset:
    """The frequency-domain response alone (seconds):
    :func:`hydroelastic.frequency_domain.reference_dataset` on the case's database.

    Parameters
    ----------
    case : str, path or Case
    structure : {"modal", "fem"}
    lambda_over_L : float or sequence of float, optional
        None: the case's ``[waves] lambda_over_L``.
    coarse : bool
        The coarse database variant.
    deflection_x : sequence of float, optional
        Deflection points (m) besides the output sections (any number, up to
        :data:`hydroelastic.results.MAX_DEFLECTION_POINTS`).
    **options
        ``amplitude`` (m), ``radiation`` ("irf" or "bem"), ``memory_time``, ``heading``.

    Returns
    -------
    xarray.Dataset
        Coordinates ``omega`` (rad/s, ascending) with ``lambda_over_L`` on it, ``dof``,
        ``x``, ``x_deflection``; complex amplitudes Y (y = |Y| cos(omega t + arg Y)) with
        ``_amplitude`` and ``_phase`` (degree, the files' phases).
    """
    from .case import basis_of
    from .frequency_domain import reference_dataset
    from .hydrodynamics.database import load_database
    from .studies.database_range import check_waves
    from .studies.runs import lambda_values
    case = load_case(case)
    lols = lambda_values(_case_lambdas(case) if lambda_over_L is None else lambda_over_L)
    check_waves(case, [structure], lols, "lambda_over_L", coarse=coarse)
    omegas = [case.wave_frequency(x) for x in lols]
    return reference_dataset(case, structure,
                             load_database(case, basis_of(structure), coarse=coarse), omegas,
                             x_deflection=deflection_x, **options)

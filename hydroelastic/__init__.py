"""Time-domain hydroelastic analysis of ships as FMI 2.0 co-simulation units.

The front door of the toolkit.  The pipeline is

    case -> BEM database -> FMUs -> master -> results

- :func:`load_case`: a built-in case name or a TOML file -> :class:`Case`;
- :func:`run`: one regular-wave co-simulation of a structure FMU and the
  Hydro FMU, with its steady amplitudes and the frequency-domain reference;
- :func:`rao`: the response amplitude operators over lambda/L (co-simulation
  and frequency domain, in parallel processes);
- :func:`reference`: the frequency-domain solution alone (seconds).

Packages: :mod:`fmus` is the FMU runtime and builder, :mod:`orchestrator` the
ship-agnostic co-simulation master, this package the application (cases,
pre-processing, studies, exports, plots, CLI).  Conventions (axes, phases,
scales, FMU interface): ``docs/conventions.md``.
"""
from __future__ import annotations

from .case import Case, CaseError, builtin_cases, structures
from .case import resolve as load_case
from .version import __version__

__all__ = ["Case", "CaseError", "builtin_cases", "load_case", "run", "rao", "reference",
           "structures", "__version__"]


def run(case="paper_barge", structure: str = "modal", lambda_over_L: float = 1.0, **options):
    """One regular head-wave co-simulation: :func:`hydroelastic.studies.runs.wave_run`.

    Returns a :class:`~hydroelastic.studies.runs.WaveRun` (``amplitudes``,
    ``reference``, ``results`` as an xarray Dataset).  ``options``: ``dt``,
    ``periods``, ``scheme`` (a name of :data:`hydroelastic.schemes.SCHEMES` or an
    :class:`orchestrator.system.Scheme`), ``out_dir``, ``hydro_parameters``,
    ``structure_parameters``, ``amplitude`` (m) or ``steepness`` (H/lambda),
    ``froude_krylov`` ("linear" or "nonlinear", docs/nonlinear-loads.md),
    ``deflection_x`` (extra deflection points, m), ``allow_short`` (a record too short
    for the amplitude fit is run and kept, without amplitudes, instead of refused).
    """
    from .studies.runs import wave_run
    return wave_run(load_case(case), structure, lambda_over_L, **options)


def rao(case="paper_barge", structure: str = "both", lambda_over_L=None, **options) -> list:
    """RAO rows (``rao.csv``'s columns) over lambda/L: :func:`hydroelastic.studies.sweeps.rao_sweep`
    then :func:`~hydroelastic.studies.sweeps.rao_table`.

    ``lambda_over_L``: a list (default: the case's ``[waves] lambda_over_L``);
    ``options``: ``dt``, ``periods``, ``processes``, ``scheduler``, ``radiation``,
    ``amplitude`` or ``steepness``, ``froude_krylov``, ``deflection_x``.
    """
    import numpy as np

    from .studies.sweeps import rao_sweep, rao_table
    case = load_case(case)
    if lambda_over_L is None:
        a, b, n = case.lambda_over_L
        lambda_over_L = np.linspace(a, b, int(n))
    return rao_table(case, rao_sweep(case, structures(structure), list(lambda_over_L),
                                     **options))


def reference(case="paper_barge", structure: str = "modal", lambda_over_L=(1.0,), **options):
    """Frequency-domain response (complex amplitudes over omega, an xarray Dataset):
    :func:`hydroelastic.frequency_domain.response` on the case's database."""
    from .case import basis_of
    from .frequency_domain import response
    from .hydrodynamics.database import load_database
    case = load_case(case)
    omegas = [case.wave_frequency(float(x)) for x in lambda_over_L]
    return response(case, structure, load_database(case, basis_of(structure)), omegas,
                    **options)

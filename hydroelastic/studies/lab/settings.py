"""Settings of the coupling-scheme laboratory: schemes, variants, grid, run lengths.

The names every other module of :mod:`hydroelastic.studies.lab` reads: the
laboratory's coupling schemes (presets of the one catalogue,
:mod:`hydroelastic.schemes`), where A_inf sits (``VARIANTS``), how the mass
ratio is swept (``RATIO_BY``), the default grid of the study and the length
and limits of one run.  The values are discussed in ``docs/coupling-lab.md``.

Notes
-----
:data:`DEFLECTION_LIMIT` is read at call time by
:func:`hydroelastic.studies.lab.cells.run_cell`: a test (or a user) can change
it here, ``lab.settings.DEFLECTION_LIMIT = ...``.
"""
from __future__ import annotations

from orchestrator.system import Scheme

from ...schemes import scheme as preset

#: the coupling schemes of the laboratory (presets of hydroelastic.schemes)
LAB_SCHEMES = ("jacobi-linear", "gs-hold", "gs-linear", "gs-quadratic", "constant", "aitken",
               "iqn-ils")
VARIANTS = ("structure", "hydro")
RATIO_BY = ("added-mass", "mass")
#: default grid: every scheme x variant x dt x scale cell
DEFAULT_SCHEMES = ("gs-hold", "gs-linear", "gs-quadratic", "aitken", "iqn-ils")
DEFAULT_STEPS = (25, 50, 100, 300)
#: added-mass scales: paper_barge heave A_inf/M = 3.2 -> 0.096 ... 9.6
DEFAULT_SCALES = (0.03, 0.06, 0.15, 0.4, 1.0, 3.0)
#: simulated time of a cell, wave periods (3 of them the start ramp)
PERIODS = 8
RAMP_PERIODS = 3
#: |w| limit of the structure FMU in study runs (m): a diverging run stops there
DEFLECTION_LIMIT = 100.0
#: steps per period of the extra threshold measurement (all dry modes resolved)
FINE_STEPS = 600
#: steps per period of the threshold bisections (below T/300 the explicit hydro-side
#: coupling is unstable for every ratio, see the docs)
THRESHOLD_STEPS = (300, FINE_STEPS)
#: growth that counts as "diverged within a run" in the linear prediction
DETECTABLE_GROWTH = 1e8


def lab_scheme(name: str, **changes) -> Scheme:
    """A copy of the laboratory preset ``name`` with fields changed."""
    if name not in LAB_SCHEMES:
        raise ValueError(f"scheme {name!r}; allowed: {', '.join(LAB_SCHEMES)}")
    return preset(name, **changes)

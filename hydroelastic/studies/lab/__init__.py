r"""Coupling-scheme laboratory: added-mass stability, extrapolation, Aitken and IQN-ILS.

Two ways to look at one question -- which coupling of a structure FMU and the
Hydro FMU is stable and accurate, for which structure/fluid mass ratio and
step -- side by side:

* the *linear stability analysis* of the exact update the master runs
  (:func:`amplification_matrix`, :mod:`.linear`): the structure's own
  stepping code, the Hydro FMU's instantaneous terms ``F = -A_inf a - C w``
  and the master's input rules (``docs/conventions.md`` section 8, coupling
  and input semantics) make one step a linear map of the state; its spectral
  radius decides stability.  :func:`sdof_critical_ratio` is the same analysis
  for a single rigid dof, the classical added-mass result;
* *co-simulations* of the real FMUs (:func:`run_cell`, :mod:`.cells`),
  regular head waves at lambda/L = 1 for a fixed simulated time, recording
  stable or diverged, the midship VBM error against the frequency-domain
  reference of the *same* (scaled) model, iterations and wall time, and a
  bisection for the measured stability threshold (:func:`measure_threshold`).

:func:`coupling_study` (:mod:`.study`) runs the grid scheme x variant x dt x
mass-ratio scale on the project's pool and writes ``study.csv``,
``thresholds.csv``, one heat map per metric and ``verdict.txt``
(:mod:`.report`); ``hydroelastic coupling-study`` is its command and
``hydroelastic coupling-run`` runs one cell (:mod:`hydroelastic.cli.lab`).
Results and the derivation: ``docs/coupling-lab.md``.

Modules, each importing only the ones above it:

========== ==============================================================
settings   schemes, variants, default grid, run lengths and limits
ratios     mass ratios A_inf / M of the scaled model (:func:`mass_ratios`)
linear     amplification matrix, spectral radius, predictions
report     CSV fields, :func:`write_study`, :func:`heatmap`
cells      :func:`run_cell`, :func:`measure_threshold`, :func:`reference_vbm`
study      :func:`coupling_study`, :func:`observed_orders`, :func:`verdict`
========== ==============================================================

Mass ratio
----------
The ratio is swept with a factor on A_inf on the side that carries it (the
Hydro FMU's ``added_mass_scale`` for the hydro-side variant, the structure
FMU's for the structure side; ``ratio_by="added-mass"``, default), or with the
structure FMU's ``mass_scale`` (``ratio_by="mass"``).  The default keeps the
structure -- and so its dry natural frequencies, which decide a second kind
of instability, see the docs -- unchanged.  :func:`mass_ratios` reports the
ratios of the database's A_inf to the structure's generalised mass: heave
``A_33 / M_33``, first elastic mode, and the largest eigenvalue of
``M^-1 A_inf`` (the one that governs the added-mass instability).

Notes
-----
The settings are re-exported here as values: to change
``DEFLECTION_LIMIT`` for the runs, set it on :mod:`.settings`
(``lab.settings.DEFLECTION_LIMIT``), where :func:`run_cell` reads it.
"""
from __future__ import annotations

from . import settings
from .cells import cell_parameters, measure_threshold, reference_vbm, run_cell
from .linear import (PointMass, amplification_matrix, memory_weights, predicted_rho,
                     predicted_threshold, sdof_critical_ratio, spectral_radius)
from .ratios import mass_ratios
from .report import CSV_FIELDS, LEGENDS, METRICS, THRESHOLD_FIELDS, heatmap, write_study
from .settings import (DEFAULT_SCALES, DEFAULT_SCHEMES, DEFAULT_STEPS, DEFLECTION_LIMIT,
                       DETECTABLE_GROWTH, FINE_STEPS, LAB_SCHEMES, PERIODS, RAMP_PERIODS,
                       RATIO_BY, THRESHOLD_STEPS, VARIANTS, lab_scheme)
from .study import coupling_study, observed_orders, stable_limits, verdict

__all__ = [
    "CSV_FIELDS", "DEFAULT_SCALES", "DEFAULT_SCHEMES", "DEFAULT_STEPS", "DEFLECTION_LIMIT",
    "DETECTABLE_GROWTH", "FINE_STEPS", "LAB_SCHEMES", "LEGENDS", "METRICS", "PERIODS",
    "PointMass", "RAMP_PERIODS", "RATIO_BY", "THRESHOLD_FIELDS", "THRESHOLD_STEPS",
    "VARIANTS", "amplification_matrix", "cell_parameters", "coupling_study", "heatmap",
    "lab_scheme", "mass_ratios", "measure_threshold", "memory_weights", "observed_orders",
    "predicted_rho", "predicted_threshold", "reference_vbm", "run_cell", "sdof_critical_ratio",
    "settings", "spectral_radius", "stable_limits", "verdict", "write_study",
]

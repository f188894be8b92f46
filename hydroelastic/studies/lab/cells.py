"""Co-simulation cells of the laboratory: one run of the real FMUs, one threshold.

:func:`run_cell` couples a structure FMU and the Hydro FMU in regular head
waves (lambda/L = 1 by default) for a fixed simulated time and records stable
or diverged (with the time), the midship VBM error against the
frequency-domain reference of the *same* scaled model
(:func:`reference_vbm`), iterations and wall time; a diverged run is a result,
not an error.  :func:`measure_threshold` bisects for the measured stability
threshold of the hydro-side variant.  :func:`cell_parameters` sets the mass
ratio of a cell on the FMU that carries it.  See ``docs/coupling-lab.md``.
"""
from __future__ import annotations

import math
import time

import numpy as np

from orchestrator.master import FMUError, DivergenceError, MasterError
from orchestrator.system import Scheme

from . import settings
from .ratios import _matrix
from .settings import PERIODS, RAMP_PERIODS, VARIANTS, lab_scheme


def reference_vbm(case, structure, database, omega, variant, scale, ratio_by="added-mass"):
    """Frequency-domain midship VBM amplitude of the same scaled model (N m)."""
    from hydroelastic.frequency_domain import response
    from hydroelastic.structure import structure_from_case
    sa, ms = (scale, 1.0) if ratio_by == "added-mass" else (1.0, scale)
    db = database
    if sa != 1.0:
        db = database.copy()
        db["added_mass_inf"] = database["added_mass_inf"] * sa
    on_structure = variant == "structure"
    A = _matrix(db, "added_mass_inf")
    model = structure_from_case(case, structure, database.attrs.get("basis_kind"),
                                mass_scale=ms, added_mass_inf=A if on_structure else None)
    fd = response(case, structure, db, [omega], structure_model=model,
                  added_mass_on_structure=on_structure)
    j = case.midship_section
    return float(abs(fd["bending_moment"].values[0, j]))


def cell_parameters(variant, scale, ratio_by):
    """(structure parameters, hydro parameters) that set the variant's ratio."""
    sp = {"deflection_limit": settings.DEFLECTION_LIMIT}
    hp = {}
    if ratio_by == "added-mass":
        (hp if variant == "hydro" else sp)["added_mass_scale"] = float(scale)
    else:
        sp["mass_scale"] = float(scale)
    return sp, hp


def _row(variant, scheme, steps_per_period, dt, scale, ratio_by, n_steps, **changes):
    row = dict(variant=variant, scheme=scheme, steps_per_period=steps_per_period, dt=dt,
               scale=scale, ratio_by=ratio_by, n_steps=n_steps, status="stable",
               t_diverged=math.nan, failure="", vbm=math.nan, vbm_reference=math.nan,
               vbm_error=math.nan, settled=False, mean_iterations=1.0, max_iterations=1,
               wall_time=math.nan)
    row.update(changes)
    return row


def fit_window(periods: int) -> int:
    """Whole periods of the amplitude fit window of a cell (and of the window before it
    that the settle test compares with)."""
    return max(1, min(4, int(periods) // 2))


def amplitude_window_clear(periods) -> bool:
    """Whether a cell of ``periods`` wave periods has its amplitude window after the
    start ramp."""
    return periods - fit_window(periods) >= RAMP_PERIODS


def check_periods(periods) -> None:
    """Refuse a record whose amplitude window would overlap the start ramp (the
    ``coupling-run`` and ``coupling-study`` commands, which report amplitudes)."""
    if isinstance(periods, bool) or int(periods) != periods or periods < 1:
        raise ValueError(f"periods = {periods!r} must be a whole number of wave periods >= 1")
    if not amplitude_window_clear(periods):
        least = next(n for n in range(1, 100) if amplitude_window_clear(n))
        raise ValueError(f"--periods {periods}: the {fit_window(periods)}-period amplitude "
                         f"window would overlap the {RAMP_PERIODS}-period start ramp; use "
                         f"--periods >= {least}")


def run_cell(structure_fmu, hydro_fmu, case, *, variant: str, scheme: str | Scheme,
             steps_per_period: int, scale: float, ratio_by: str = "added-mass",
             periods: int = PERIODS, lambda_over_L: float = 1.0, reference=None,
             out_dir=None) -> dict:
    """One co-simulation of the laboratory; a diverged run is a result, not an error.

    Returns a row: ``status`` ("stable", "diverged" or "failed"), ``t_diverged``
    (s), ``failure``, ``vbm`` and ``vbm_error`` (against ``reference`` when
    given), ``mean_iterations``, ``max_iterations``, ``wall_time`` (s),
    ``n_steps``, ``settled``.
    """
    from hydroelastic.case import resolve
    from hydroelastic.coupling import coupled_system
    from orchestrator.fit import steady_amplitude
    from orchestrator.master import run as run_master
    case = resolve(case)
    if variant not in VARIANTS:
        raise ValueError(f"variant = {variant!r}; allowed: {', '.join(VARIANTS)}")
    sch = lab_scheme(scheme) if isinstance(scheme, str) else scheme
    name = scheme if isinstance(scheme, str) else (
        f"iterative-{sch.relaxation}" if sch.kind == "iterative"
        else f"{sch.kind}-{sch.extrapolation}")
    omega = case.wave_frequency(lambda_over_L)
    T = 2 * math.pi / omega
    h = T / steps_per_period
    n_steps = int(round(periods * steps_per_period))
    sp, hp = cell_parameters(variant, scale, ratio_by)
    hp.update(wave_frequency=omega, wave_amplitude=case.wave_amplitude,
              ramp_time=RAMP_PERIODS * T)
    j = case.midship_section
    system = coupled_system(structure_fmu, hydro_fmu, step_size=h, stop_time=n_steps * h,
                            scheme=sch, hydro_side=variant == "hydro",
                            structure_parameters=sp, hydro_parameters=hp,
                            record=[f"structure.M[{j + 1}]"],
                            name=f"{case.name}_{variant}_{name}")
    row = _row(variant, name, steps_per_period, h, scale, ratio_by, n_steps)
    t0 = time.perf_counter()
    try:
        ds = run_master(system, out_dir=out_dir, stem=system.name)
    except DivergenceError as err:
        ds = err.results
        row.update(status="diverged", t_diverged=err.time,
                   failure=f"{err.signal} = {err.value:.3g}")
    except FMUError as err:
        ds = err.results
        text = str(err)
        diverged = "deflection" in text or "non-finite" in text
        row.update(status="diverged" if diverged else "failed",
                   t_diverged=err.time + h if diverged else math.nan,
                   failure=(f"structure deflection_limit {settings.DEFLECTION_LIMIT:g} m" if
                            "deflection" in text else text.splitlines()[0])[:200])
    except MasterError as err:          # pragma: no cover - other master failures
        ds = err.results
        row.update(status="failed", failure=str(err).splitlines()[0][:200])
    row["wall_time"] = time.perf_counter() - t0
    if ds is not None and "iterations" in ds and ds.sizes.get("time", 0) > 1:
        it = ds["iterations"].values[1:]
        it = it[it > 0]
        if it.size:
            row["mean_iterations"] = float(np.mean(it))
            row["max_iterations"] = int(np.max(it))
    if row["status"] == "stable" and not amplitude_window_clear(periods):
        # stable, but the record is too short for an amplitude after the start ramp:
        # no VBM rather than the ramp's (status, iterations and wall time stand)
        row["failure"] = (f"no amplitude: {periods} periods do not leave a fit window "
                          f"after the {RAMP_PERIODS}-period ramp")
    elif row["status"] == "stable":
        t = ds["time"].values
        sig = ds[f"structure.M[{j + 1}]"].values
        fit = steady_amplitude(t, sig, omega, window_periods=fit_window(periods))
        row["vbm"], row["settled"] = fit.amplitude, fit.settled
        if reference is not None:
            row["vbm_reference"] = float(reference)
            row["vbm_error"] = fit.amplitude / reference - 1
    return row


def measure_threshold(structure_fmu, hydro_fmu, case, *, scheme: str | Scheme,
                      steps_per_period: int, guess: float, ratio_by: str = "added-mass",
                      periods: int = PERIODS, rel: float = 0.03, span: float = 1.3,
                      max_runs: int = 12) -> dict:
    """Bisection (in log scale) for the scale above which the hydro-side run diverges.

    Starts from ``[guess / span, guess * span]`` (widened if needed).  For
    ``ratio_by = "mass"`` the ratio falls as the scale grows, so the bracket is
    on ``1 / mass_scale``.  Returns ``{"threshold", "stable", "diverged",
    "runs"}`` with the largest stable and the smallest diverged scale found
    (``threshold`` their geometric mean; nan if no bracket).
    """
    to_scale = (lambda x: x) if ratio_by == "added-mass" else (lambda x: 1 / x)
    runs = []

    def diverges(x):
        r = run_cell(structure_fmu, hydro_fmu, case, variant="hydro", scheme=scheme,
                     steps_per_period=steps_per_period, scale=to_scale(x), ratio_by=ratio_by,
                     periods=periods)
        runs.append((to_scale(x), r["status"], r["t_diverged"]))
        return r["status"] != "stable"

    x = guess if ratio_by == "added-mass" else 1 / guess
    lo, hi = x / span, x * span
    while diverges(lo) and len(runs) < max_runs:
        hi, lo = lo, lo / span
    if runs[-1][1] != "stable":
        return dict(threshold=math.nan, stable=math.nan, diverged=to_scale(hi), runs=runs)
    while not diverges(hi) and len(runs) < max_runs:
        lo, hi = hi, hi * span
    if runs[-1][1] == "stable":
        return dict(threshold=math.nan, stable=to_scale(lo), diverged=math.nan, runs=runs)
    while hi / lo > 1 + rel and len(runs) < max_runs:
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if diverges(mid) else (mid, hi)
    return dict(threshold=to_scale(math.sqrt(lo * hi)), stable=to_scale(lo),
                diverged=to_scale(hi), runs=runs)

"""Sweeps of a case: RAOs over lambda/L and the scheme x step convergence table.

``hydroelastic rao`` and ``hydroelastic convergence``.  The co-simulations of a
sweep run on the one pool (:func:`hydroelastic.studies.pool.run_jobs`, local
processes or a dask cluster); every worker prepares the case once
(:func:`hydroelastic.studies.prepare.prepare`, cached per process) and the
frequency-domain reference is computed once per structure for all frequencies in
the parent.
"""
from __future__ import annotations

import logging
import math
import os
import time
from dataclasses import replace

import numpy as np

from ..native import for_run
from orchestrator.master import MasterError, run as run_master

from ..case import basis_of, resolve
from ..structure import wet_structure
from ..frequency_domain import response
from ..results import deflection_points, section_tag
from ..schemes import RUN_SCHEMES, scheme
from .checks import check_interpolation, check_run
from .journal import point_key
from .pool import one_blas_thread, run_jobs
from .prepare import prepare
from .database_range import check_waves
from ..operation import steps_per_period
from .runs import (PERIODS, STEPS_PER_PERIOD, reference_amplitudes, steady_amplitudes,
                   whipping_amplitudes,
                   wave_amplitude, wave_run, wave_system, with_froude_krylov)

LOG = logging.getLogger(__name__)


RADIATION = {"convolution": 0, "state-space": 1, "state_space": 1}


def _rao_job(job):
    """One RAO point: the co-simulation and its amplitude fits (no FD reference)."""
    t0 = time.perf_counter()
    case, structure, lol, dt, periods, radiation, build_dir, coarse, amp, xw = job
    p = prepare(case, structure, build_dir, coarse=coarse)
    case = p.case
    hp = {"radiation_model": RADIATION[radiation]} if radiation != "convolution" else None
    A = wave_amplitude(case, lol, **amp)
    system, p, omega = wave_system(case, structure, lol, dt=dt, periods=periods, prepared=p,
                                   hydro_parameters=hp, amplitude=A)
    ds = run_master(for_run(system))
    amps, phases, settled = steady_amplitudes(ds, case, p.basis, omega, xw)
    amps["M_hf"] = whipping_amplitudes(ds, case, structure, p.database, omega)
    return dict(structure=structure, lambda_over_L=lol, omega=omega, wave_amplitude=A,
                step_size=system.step_size, settled=settled, x_deflection=list(xw),
                amplitudes={k: v.tolist() for k, v in amps.items()},
                phases={k: v.tolist() for k, v in phases.items()},
                seconds=time.perf_counter() - t0, pid=os.getpid())


def rao_sweep(case, structures, lambdas, *, dt=None, periods=None, processes: int = 2,
              scheduler=None, radiation: str = "convolution", build_dir=None,
              progress=None, journal=None, coarse: bool = False, amplitude=None,
              steepness=None, froude_krylov=None, deflection_x=()) -> list:
    """RAO points over lambda/L: the co-simulations on the pool, the FD reference beside.

    Returns one dict per (structure, lambda/L): ``structure``, ``lambda_over_L``,
    ``omega``, ``step_size``, ``settled``, ``amplitudes`` and ``reference``
    (``M``, ``V`` per section, ``w`` per point of ``x_deflection``, ``heave``,
    ``pitch``; the reference also ``w_line`` on
    :func:`hydroelastic.results.deflection_line_x`), ``x_deflection``, ``seconds``,
    ``pid``; :func:`rao_table` turns them into the rows of ``rao.csv``.

    Parameters
    ----------
    radiation : {"convolution", "state-space"}
        The Hydro FMU's ``radiation_model``.
    scheduler : str or dask.distributed.Client, optional
        Run on a dask cluster instead of the local process pool.
    journal : hydroelastic.studies.journal.Journal, optional
        Every finished point is appended to it at once; points already in it
        are not run again (``hydroelastic rao --resume``).
    amplitude, steepness : float, optional
        The wave amplitude A (m), or the steepness H / lambda (A = steepness lambda /
        2 at each point); default the case's (row ``wave_amplitude``; the amplitudes
        of a row are at its A, the reference is the linear response to it).
    froude_krylov : {"linear", "nonlinear"}, optional
        The Hydro FMU's Froude-Krylov model (default the case's
        ``hydro.froude_krylov``; docs/nonlinear-loads.md).
    deflection_x : sequence of float
        Points (m) where the deflection is output besides the output sections
        (:func:`hydroelastic.results.deflection_points`).
    """
    if radiation not in RADIATION:
        raise ValueError(f"radiation = {radiation!r}; allowed: convolution, state-space")
    case = with_froude_krylov(case, froude_krylov)
    xw = deflection_points(case, deflection_x)        # bad points fail before any run
    amp = dict(amplitude=amplitude, steepness=steepness)
    for lol in lambdas:
        wave_amplitude(case, float(lol), **amp)        # a bad amplitude fails before any run
    check_waves(case, structures, lambdas, "lambdas", coarse=coarse)   # before any solve
    per_unit = None if amplitude is None and steepness is None else 1.0
    periods = PERIODS if periods is None else periods
    lambdas = [float(v) for v in lambdas]
    omegas = [case.wave_frequency(lol) for lol in lambdas]
    prepared = {}
    for s in structures:          # build once in the parent; forked workers inherit it
        prepared[s] = p = prepare(case, s, build_dir, coarse=coarse)
        wet_structure(case, s, p.database)    # its eigenproblem with the process's BLAS
    with one_blas_thread():       # the rest multiplies small matrices
        return _rao_points(case, structures, lambdas, omegas, prepared, dt, periods,
                           processes, scheduler, radiation, build_dir, progress, journal,
                           coarse, amp, per_unit, xw)


def _rao_points(case, structures, lambdas, omegas, prepared, dt, periods, processes,
                scheduler, radiation, build_dir, progress, journal, coarse, amp, per_unit,
                xw) -> list:
    """The checks, the FD reference, the co-simulations on the pool and the rows of
    :func:`rao_sweep` (the wet structures built)."""
    refs = {}
    for s in structures:
        p = prepared[s]
        check_run(case, s, p.database, omegas, dt, periods, "gauss-seidel")
        fd = response(case, s, p.database, omegas,
                      amplitude=case.wave_amplitude if per_unit is None else 1.0,
                      structure_model=wet_structure(case, s, p.database),
                      cubic_excitation=True)
        check_interpolation(case, fd, p.database, f"{s}: ")
        refs[s] = fd
    jobs = [(case, s, lol, dt, periods, radiation, build_dir, coarse, amp, xw)
            for s in structures for lol in lambdas]
    weight = {"fem": 4.0}

    def key(j):
        """The point's settings as they are run: the step taken (T / 50 or dt), the wave
        amplitude (of the case, of --amplitude or of --steepness), the deflection
        points (the sections or --deflection-x)."""
        T = 2 * math.pi / case.encounter_frequency(case.wave_frequency(j[2]))
        return point_key(study="rao", case=case.key(), structure=j[1], lambda_over_L=j[2],
                         dt=T / steps_per_period(case, STEPS_PER_PERIOD) if j[3] is None
                         else float(j[3]),
                         periods=j[4], radiation=j[5], coarse=j[7],
                         wave_amplitude=wave_amplitude(case, j[2], **j[8]),
                         deflection_x=list(j[9]))

    rows = run_jobs(_rao_job, jobs, scheduler=scheduler, processes=processes,
                    progress=progress, journal=journal, key=key,
                    cost=lambda j: weight.get(j[1], 1.0) / math.sqrt(j[2]))
    for row in rows:
        fd = refs[row["structure"]]
        k = lambdas.index(row["lambda_over_L"])
        amp, ph = reference_amplitudes(fd, case, basis_of(row["structure"]), k, xw)
        row.setdefault("x_deflection", list(xw))     # a row of a journal from before them
        A = row.setdefault("wave_amplitude", case.wave_amplitude)
        if per_unit is not None:                  # linear: the response to A = 1, times A
            amp = {key: v * A for key, v in amp.items()}
        row["reference"] = {key: v.tolist() for key, v in amp.items()}
        row["reference_phases"] = {key: v.tolist() for key, v in ph.items()}
    return rows


def even_sweep(first: float, last: float, count: int) -> list[float]:
    """``count`` evenly spaced lambda / L from ``first`` to ``last`` (inclusive), rounded
    to 12 decimals so that a file writes 0.4, not 0.39999999999999997 (the one place:
    the case's sweep and ``--lambda-over-L first:last:count``)."""
    return [round(float(v), 12) for v in np.linspace(float(first), float(last), int(count))]


def case_sweep(case) -> list[float]:
    """The case's ``[waves] lambda_over_L`` sweep (first, last, count): :func:`even_sweep`."""
    return even_sweep(*case.lambda_over_L)


def at_case_amplitude(case, rows) -> list[dict]:
    """The rows with their amplitudes scaled to the case's ``waves.amplitude`` (what
    :func:`hydroelastic.results.rao_dataset` normalises by): the same nondimensional RAOs
    (response / A of each row)."""
    out = []
    for r in rows:
        f = case.wave_amplitude / r.get("wave_amplitude", case.wave_amplitude)
        if f == 1:
            out.append(r)
            continue
        out.append(dict(r, **{k: {q: (np.asarray(v) * f).tolist() for q, v in r[k].items()}
                              for k in ("amplitudes", "reference") if k in r}))
    return out


def rao_table(case, rows, reference_only: bool = False) -> list[dict]:
    """Rows of ``rao.csv``: per structure and lambda/L the co-simulation and its
    frequency-domain reference (suffix ``_fd``), nondimensional (docs/conventions.md
    section 6) with phases in degrees relative to the wave crest at midship
    (section 2): ``heave`` (heave / A), ``pitch`` (pitch / (A k)), and at each output
    section (tag x/L with 3 decimals) ``M_nd@x/L`` = VBM / (rho g A L^2 B),
    ``V_nd@x/L`` = VSF / (rho g A L B), ``w_nd@x/L`` = deflection / A (at each point of
    the row's ``x_deflection``, default the output sections) and the phases
    ``M_phase@x/L``, ``V_phase@x/L``, ``w_phase@x/L``; ``M_hf_nd@x/L`` = the VBM's
    high-frequency part (whipping, springing: :func:`whipping_amplitudes`) / (rho g A
    L^2 B), co-simulation only.  :func:`rao_units` gives each column's unit.  ``reference_only``: rows with the reference alone (``reference.csv``,
    no suffix)."""
    table = []
    amplitudes = any(r.get("wave_amplitude", case.wave_amplitude) != case.wave_amplitude
                     for r in rows)
    for r in rows:
        d = dict(structure=r["structure"], lambda_over_L=r["lambda_over_L"], omega=r["omega"])
        if case.forward_speed:       # the frequency the ship meets (docs/forward-speed.md)
            d["omega_e"] = case.encounter_frequency(r["omega"])
        if amplitudes:        # a run at another amplitude: its A, and its scales
            d["wave_amplitude"] = r["wave_amplitude"]
        case_r = replace(case, wave_amplitude=r.get("wave_amplitude", case.wave_amplitude))
        xw = r.get("x_deflection", case.x_sections)
        if reference_only:
            _rao_columns(case_r, d, r["omega"], r["reference"], r["reference_phases"], "", xw)
        else:
            d.update(step_size=r["step_size"], settled=r["settled"])
            _rao_columns(case_r, d, r["omega"], r["amplitudes"], r.get("phases", {}), "", xw)
            _rao_columns(case_r, d, r["omega"], r["reference"], r.get("reference_phases", {}),
                         "_fd", xw)
        table.append(d)
    return _ordered(table)


def _rao_columns(case, d, omega, amp, ph, suffix, x_deflection) -> None:
    sc = dict(case.scales(), w=case.wave_amplitude)
    d["heave" + suffix] = amp["heave"][0] / case.wave_amplitude
    d["pitch" + suffix] = amp["pitch"][0] / (case.wave_amplitude * case.wave_number(omega))
    for key in ("heave", "pitch"):
        if key in ph:
            d[f"{key}_phase{suffix}"] = ph[key][0]
    sc["M_hf"] = sc["M"]
    for key in ("M", "V", "w", "M_hf"):
        if key not in amp:
            continue
        for j, x in enumerate(x_deflection if key == "w" else case.x_sections):
            tag = section_tag(x, case.length)
            d[f"{key}_nd@{tag}{suffix}"] = amp[key][j] / sc[key]
            if key in ph:
                d[f"{key}_phase@{tag}{suffix}"] = ph[key][j]


def _ordered(table):
    """Each co-simulation column followed by its reference (``_fd``) column."""
    if not table or not any(k.endswith("_fd") for k in table[0]):
        return table
    keys = [k for k in table[0] if not k.endswith("_fd")]
    order = []
    for k in keys:
        order.append(k)
        if k + "_fd" in table[0]:
            order.append(k + "_fd")
    return [{k: d[k] for k in order} for d in table]


def rao_units(column: str) -> str:
    """The unit of a column of :func:`rao_table`."""
    if column in ("structure", "settled"):
        return ""
    if column in ("omega", "omega_e"):
        return "rad/s"
    if column == "step_size":
        return "s"
    if column == "wave_amplitude":
        return "m"
    return "deg" if "_phase" in column else "-"


def convergence_units(column: str) -> str:
    """The CSV unit of a column of :func:`convergence_table` ("" for a text column)."""
    return {"scheme": "", "failure": "", "dt": "s"}.get(column, "-")


def _convergence_point(case, structure, lambda_over_L, name, n, extrapolation, periods,
                       prepared) -> dict:
    """One row of the convergence table without its order: error, iterations, failure."""
    T = 2 * math.pi / case.wave_frequency(lambda_over_L)
    try:
        r = wave_run(case, structure, lambda_over_L, dt=T / n, periods=periods,
                     prepared=prepared, scheme=scheme(name, extrapolation=extrapolation))
    except MasterError as exc:
        LOG.warning("%s at T/%d: %s", name, n, str(exc).splitlines()[0])
        return dict(scheme=name, steps_per_period=n, dt=T / n, error=math.inf,
                    mean_iterations=float("nan"), failure=str(exc).splitlines()[0])
    iters = r.results["iterations"].values if "iterations" in r.results else None
    return dict(scheme=name, steps_per_period=n, dt=T / n,
                error=abs(r.error("M", case.midship_section)),
                mean_iterations=float(np.mean(iters)) if iters is not None else float("nan"),
                failure="")


def convergence_table(case, structure="modal", lambda_over_L=1.0,
                      steps_per_period=(10, 20, 40, 80), schemes=RUN_SCHEMES,
                      extrapolation="linear", periods=PERIODS, journal=None) -> list[dict]:
    """Midship VBM error against the frequency domain, per scheme and step, with the
    observed order log2(e(h) / e(h/2)); each row goes to ``journal`` as it is done."""
    case = resolve(case)
    p = prepare(case, structure)
    rows = []
    for name in schemes:
        scheme(name)                  # an unknown name fails before any run
    for name in schemes:
        prev = None
        for n in steps_per_period:
            key = point_key(study="convergence", case=case.key(), structure=structure,
                            lambda_over_L=lambda_over_L, scheme=name, steps_per_period=n,
                            extrapolation=extrapolation, periods=periods)
            row = journal.get(key) if journal is not None else None
            if row is None:
                row = _convergence_point(case, structure, lambda_over_L, name, n,
                                         extrapolation, periods, p)
                if journal is not None:
                    journal.append(key, row)
            err = row["error"]
            ok = not row["failure"]
            order = math.log2(prev / err) if (prev and ok) else float("nan")
            rows.append(dict(row, order=order))
            prev = err if ok else None
    return [{k: r[k] for k in ("scheme", "steps_per_period", "dt", "error", "order",
                               "mean_iterations", "failure")} for r in rows]

"""The coupling study: the grid scheme x variant x dt x mass ratio, thresholds, verdict.

:func:`coupling_study` maps one job per cell (:func:`run_cell` plus the
linear prediction) and one per threshold bisection on the project's pool
(:func:`hydroelastic.studies.pool.run_jobs`; every worker takes its case from
the one prepared-case cache, :func:`hydroelastic.studies.prepare.prepare`),
then adds the mass ratios, the observed orders of the VBM error
(:func:`observed_orders`), the stable limits (:func:`stable_limits`) and the
text report (:func:`verdict`), and writes the files
(:func:`hydroelastic.studies.lab.report.write_study`).  The default study and
its verdict are in ``docs/coupling-lab.md``.
"""
from __future__ import annotations

import logging
import math
import time
from pathlib import Path

import numpy as np

from ..journal import Journal, point_key
from ..pool import run_jobs
from ..prepare import prepare
from .cells import _row, check_periods, measure_threshold, reference_vbm, run_cell
from .linear import predicted_rho, predicted_threshold, sdof_critical_ratio
from .ratios import mass_ratios
from .report import write_study
from .settings import (DEFAULT_SCALES, DEFAULT_SCHEMES, DEFAULT_STEPS, PERIODS, RATIO_BY,
                       THRESHOLD_STEPS, VARIANTS, lab_scheme)

LOG = logging.getLogger(__name__)


def _cell_job(job):
    p = prepare(job["case"], job["structure"], job["build_dir"])
    try:
        row = run_cell(p.structure_fmu, p.hydro_fmu, p.case, variant=job["variant"],
                       scheme=job["scheme"], steps_per_period=job["steps"], scale=job["scale"],
                       ratio_by=job["ratio_by"], periods=job["periods"],
                       reference=job["reference"])
    except Exception as exc:          # a broken cell must not stop the study
        LOG.exception("cell %s failed", job)
        T = 2 * math.pi / p.case.wave_frequency(1.0)
        row = _row(job["variant"], job["scheme"], job["steps"], T / job["steps"], job["scale"],
                   job["ratio_by"], job["steps"] * job["periods"], status="failed",
                   failure=f"{type(exc).__name__}: {exc}"[:200], mean_iterations=math.nan,
                   max_iterations=0)
    try:
        T = 2 * math.pi / p.case.wave_frequency(1.0)
        row["rho_linear"] = predicted_rho(p.case, job["structure"], p.database,
                                          job["variant"], lab_scheme(job["scheme"]),
                                          T / job["steps"], job["scale"], job["ratio_by"])
    except Exception as exc:          # pragma: no cover
        LOG.warning("linear analysis of %s failed: %s", job, exc)
        row["rho_linear"] = math.nan
    return row


def _threshold_job(job):
    p = prepare(job["case"], job["structure"], job["build_dir"])
    T = 2 * math.pi / p.case.wave_frequency(1.0)
    n_steps = int(job["periods"] * job["steps"])
    sch = lab_scheme(job["scheme"])
    pred = predicted_threshold(p.case, job["structure"], p.database, sch,
                               T / job["steps"], n_steps=n_steps, ratio_by=job["ratio_by"])
    guess = pred if 0 < pred < math.inf else job["sdof_scale"]
    m = measure_threshold(p.structure_fmu, p.hydro_fmu, p.case, scheme=sch,
                          steps_per_period=job["steps"], guess=guess, ratio_by=job["ratio_by"],
                          periods=job["periods"])
    return dict(scheme=job["scheme"], steps_per_period=job["steps"], dt=T / job["steps"],
                sdof_ratio=job["sdof_ratio"], sdof_scale=job["sdof_scale"],
                linear_scale=pred, measured_scale=m["threshold"],
                measured_stable=m["stable"], measured_diverged=m["diverged"],
                runs=len(m["runs"]))


def _job(job):
    return _cell_job(job) if job["kind"] == "cell" else _threshold_job(job)


def _cost(job):
    """Rough cost (doStep passes) to start the longest jobs first."""
    if job["kind"] == "threshold":
        return job["steps"] * job["periods"] * 6
    it = {"aitken": 10, "constant": 25, "iqn-ils": 3}.get(job["scheme"], 1)
    return job["steps"] * job["periods"] * it * (1.5 if job["variant"] == "hydro" else 1.0)


def coupling_study(case, structure="modal", out_dir=None, *, schemes=DEFAULT_SCHEMES,
                   variants=VARIANTS, steps=DEFAULT_STEPS, scales=DEFAULT_SCALES,
                   ratio_by="added-mass", periods=PERIODS, processes=2, build_dir=None,
                   thresholds=True, threshold_schemes=("gs-hold", "gs-linear", "gs-quadratic"),
                   threshold_steps=None, progress=None, resume: bool = False) -> dict:
    """The grid scheme x variant x dt x scale, the stability thresholds, files.

    Returns ``{"rows", "thresholds", "ratios", "orders", "files", "wall_time",
    "verdict"}``; with ``out_dir`` writes ``study.csv``, ``thresholds.csv``,
    ``heatmap_<metric>.png`` and ``verdict.txt`` there, and every finished cell at
    once to the journal ``study.jsonl`` (``resume``: the cells already there are not
    run again).
    """
    from hydroelastic.case import resolve
    t_start = time.perf_counter()
    case = resolve(case)
    for name in schemes:
        lab_scheme(name)
    check_periods(periods)
    if ratio_by not in RATIO_BY:
        raise ValueError(f"ratio_by = {ratio_by!r}; allowed: {', '.join(RATIO_BY)}")
    p = prepare(case, structure, build_dir)
    build_dir = str(Path(p.structure_fmu).parent)
    db = p.database
    omega = case.wave_frequency(1.0)
    ratios = {s: mass_ratios(case, structure, db, scale=s, ratio_by=ratio_by) for s in scales}
    refs = {(v, s): reference_vbm(case, structure, db, omega, v, s, ratio_by)
            for v in variants for s in scales}
    jobs = [dict(case=case, structure=structure, build_dir=build_dir, variant=v, scheme=sc, steps=n,
                 scale=s, ratio_by=ratio_by, periods=periods, reference=refs[(v, s)])
            for v in variants for sc in schemes for n in steps for s in scales]
    tjobs = []
    if thresholds and "hydro" in variants:
        base = mass_ratios(case, structure, db, scale=1.0, ratio_by=ratio_by)["max"]
        tsteps = tuple(threshold_steps) if threshold_steps else THRESHOLD_STEPS
        for sc in threshold_schemes:
            r_c = sdof_critical_ratio(lab_scheme(sc))
            s_c = r_c / base if ratio_by == "added-mass" else base / r_c
            for n in tsteps:
                tjobs.append(dict(case=case, structure=structure, build_dir=build_dir, scheme=sc,
                                  steps=n, ratio_by=ratio_by, periods=periods,
                                  sdof_ratio=r_c, sdof_scale=s_c))
    journal = None if out_dir is None else Journal(Path(out_dir) / "study.jsonl", resume)
    done = run_jobs(_job, [dict(job, kind="cell") for job in jobs]
                    + [dict(job, kind="threshold") for job in tjobs], processes=processes,
                    progress=progress, cost=_cost, journal=journal,
                    key=lambda j: point_key(study="coupling", case=case.key(), **{
                        k: v for k, v in j.items() if k not in ("case", "build_dir")}))
    rows, trows = done[:len(jobs)], done[len(jobs):]
    for r in rows:
        rr = ratios[r["scale"]]
        r["heave_ratio"], r["elastic1_ratio"], r["max_ratio"] = (
            rr["heave"], rr["elastic_1"], rr["max"])
    for t in trows:
        for key in ("linear", "measured"):
            s = t[f"{key}_scale"]
            t[f"{key}_ratio"] = (mass_ratios(case, structure, db, scale=s, ratio_by=ratio_by)
                                 ["max"] if s and math.isfinite(s) else math.nan)
        t["measured_vs_sdof"] = t["measured_ratio"] / t["sdof_ratio"] - 1
        t["measured_vs_linear"] = t["measured_ratio"] / t["linear_ratio"] - 1 \
            if t["linear_ratio"] and math.isfinite(t["linear_ratio"]) else math.nan
    orders = observed_orders(rows)
    wall = time.perf_counter() - t_start
    result = dict(rows=rows, thresholds=trows, ratios=ratios, orders=orders, wall_time=wall,
                  files=[], case=case.name, structure=structure, ratio_by=ratio_by,
                  periods=periods, processes=processes)
    result["verdict"] = verdict(result)
    if out_dir is not None:
        result["files"] = write_study(result, out_dir)
    return result


def observed_orders(rows, variant="structure", scale=1.0,
                    schemes=("gs-hold", "gs-linear", "gs-quadratic")) -> list[dict]:
    """Observed order of the midship VBM error in dt per scheme (stable cells, one scale).

    ``order`` is the least-squares slope of log|error| against log dt over the
    stable steps; ``pairwise`` the slopes between neighbouring steps.
    """
    out = []
    for sc in schemes:
        cells = sorted((r for r in rows if r["variant"] == variant and r["scheme"] == sc
                        and r.get("scale") == scale and r.get("status") == "stable"
                        and math.isfinite(r.get("vbm_error", math.nan))),
                       key=lambda r: r["dt"])
        if len(cells) < 2:
            continue
        dt = np.array([r["dt"] for r in cells])
        e = np.abs(np.array([r["vbm_error"] for r in cells]))
        slope = float(np.polyfit(np.log(dt), np.log(e), 1)[0])
        pair = [float(np.log(e[k + 1] / e[k]) / np.log(dt[k + 1] / dt[k]))
                for k in range(len(dt) - 1)]
        out.append(dict(variant=variant, scheme=sc, scale=scale,
                        steps_per_period=[r["steps_per_period"] for r in cells],
                        errors=e.tolist(), order=slope, pairwise=pair))
    return out


def stable_limits(rows) -> dict:
    """(variant, scheme, steps) -> largest scale below which every cell is stable."""
    out = {}
    keys = sorted({(r["variant"], r["scheme"], r["steps_per_period"]) for r in rows},
                  key=lambda k: (k[0], k[1], k[2]))
    for key in keys:
        cells = sorted((r for r in rows if (r["variant"], r["scheme"], r["steps_per_period"])
                        == key), key=lambda r: r.get("max_ratio", r["scale"]))
        last = None
        for r in cells:
            if r["status"] != "stable":
                break
            last = r
        out[key] = (last, all(r["status"] == "stable" for r in cells), cells)
    return out


def verdict(result) -> str:
    """The short text report (also ``verdict.txt``)."""
    rows = result["rows"]
    lines = [f"coupling study: {result['case']}, {result['structure']} structure, "
             f"lambda/L = 1, {result['periods']} wave periods per cell, ratio swept by "
             f"{result['ratio_by']}; {len(rows)} cells in {result['wall_time']:.0f} s "
             f"on {result['processes']} processes"]
    scales = sorted(result["ratios"])
    lines.append("mass ratios A_inf/M (heave / elastic_1 / largest eigenvalue of M^-1 A_inf) "
                 "per scale:")
    for s in scales:
        r = result["ratios"][s]
        lines.append(f"  scale {s:g}: {r['heave']:.3g} / {r['elastic_1']:.3g} / {r['max']:.3g}")
    lines += _verdict_limits(rows)
    lines += _verdict_top(result, rows, scales)
    if result["orders"]:
        lines += _verdict_orders(result["orders"])
    if result["thresholds"]:
        lines += _verdict_thresholds(result["thresholds"])
    return "\n".join(lines)


def _verdict_limits(rows) -> list[str]:
    """The table of stable limits: variant x scheme x step."""
    steps = sorted({r["steps_per_period"] for r in rows})
    lines = [""]
    lines.append("stable up to heave ratio (all cells at or below it stable; 'all' = whole "
                 "grid, '-' = none):")
    lines.append(f"{'variant':>9} {'scheme':>13} " + " ".join(f"{'T/' + str(n):>9}"
                                                              for n in steps))
    lim = stable_limits(rows)
    for v in VARIANTS:
        for sc in dict.fromkeys(r["scheme"] for r in rows):
            cells = []
            for n in steps:
                if (v, sc, n) not in lim:
                    cells.append(f"{'':>9}")
                    continue
                last, every, _ = lim[(v, sc, n)]
                cells.append(f"{'all' if every else ('-' if last is None else format(last['heave_ratio'], '.3g')):>9}")
            if any(c.strip() for c in cells):
                lines.append(f"{v:>9} {sc:>13} " + " ".join(cells))
    return lines


def _verdict_top(result, rows, scales) -> list[str]:
    """VBM accuracy and iterations at the highest ratio, hydro side."""
    top = max(scales, key=lambda s: result["ratios"][s]["max"])
    lines = [""]
    lines.append(f"at the highest ratio (scale {top:g}, heave ratio "
                 f"{result['ratios'][top]['heave']:.3g}), hydro side:")
    for r in sorted((r for r in rows if r["scale"] == top and r["variant"] == "hydro"),
                    key=lambda r: (r["scheme"], r["steps_per_period"])):
        if r["status"] == "stable":
            lines.append(f"  {r['scheme']:>13} T/{r['steps_per_period']:<4d} stable, VBM error "
                         f"{r['vbm_error']:+.2e}, iterations mean {r['mean_iterations']:.2f} "
                         f"max {r['max_iterations']}, {r['wall_time']:.1f} s")
        else:
            lines.append(f"  {r['scheme']:>13} T/{r['steps_per_period']:<4d} {r['status']} at "
                         f"t = {r.get('t_diverged', math.nan):.1f} s "
                         f"(rho_linear {r.get('rho_linear', math.nan):.3f})")
    return lines


def _verdict_orders(orders) -> list[str]:
    """The observed orders of the VBM error (:func:`observed_orders`)."""
    lines = [""]
    lines.append("observed order of the midship VBM error in dt (structure side, scale 1):")
    for o in orders:
        lines.append(f"  {o['scheme']:>13}: {o['order']:.2f} (pairwise "
                     + ", ".join(f"{x:.2f}" for x in o["pairwise"]) + "; errors "
                     + ", ".join(f"{e:.2e}" for e in o["errors"]) + " at T/"
                     + ", T/".join(str(n) for n in o["steps_per_period"]) + ")")
    return lines


def _verdict_thresholds(thresholds) -> list[str]:
    """Single-dof, linear and measured hydro-side thresholds."""
    lines = [""]
    lines.append("hydro-side explicit stability threshold, as largest eigenvalue of "
                 "M^-1 A_inf (critical m_a/m):")
    lines.append(f"{'scheme':>13} {'T/dt':>6} {'single dof':>10} {'linear':>8} "
                 f"{'measured':>9} {'vs sdof':>8} {'vs linear':>9}")
    for t in thresholds:
        lines.append(f"{t['scheme']:>13} {t['steps_per_period']:>6} {t['sdof_ratio']:10.4f} "
                     f"{t['linear_ratio']:8.4f} {t['measured_ratio']:9.4f} "
                     f"{t['measured_vs_sdof']:+8.1%} {t['measured_vs_linear']:+9.1%}")
    return lines

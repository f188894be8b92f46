"""Irregular sea states of a scatter file: midship VBM statistics and series.

A scatter file is a CSV with the columns ``Hs`` (m), ``Tp`` (s), ``heading_deg``
(180 = head seas), ``duration_s`` and optionally ``gamma`` (default 3.3),
``spectrum`` (``jonswap``/``pm``), ``seed`` (default: the row number) and
``name``.  Each sea state is one irregular-sea co-simulation (the Hydro FMU's
``wave_kind`` 1 or 2) with a fixed step ``Tp / 50`` (or ``dt``), ramp ``2 Tp``;
statistics of the midship VBM over ``t >= 2 ramp``: standard deviation, maximum,
minimum, largest magnitude, and the series itself (CSV and NetCDF, with its
turning points, the input of a rainflow count).  The sea states run on the one
pool (:func:`hydroelastic.studies.pool.run_jobs`).
"""
from __future__ import annotations

import csv
import math
import time
from pathlib import Path

import numpy as np

from orchestrator.files import atomic_path
from orchestrator.master import run as run_master

from ..case import resolve
from ..coupling import coupled_system

from .journal import Journal, point_key
from .pool import run_jobs
from .prepare import prepare
from .sweeps import RADIATION


def read_scatter(path) -> list[dict]:
    """Sea states of a scatter CSV (see the module docstring)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"scatter file {str(path)!r} does not exist")
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    need = ("Hs", "Tp", "heading_deg", "duration_s")
    if not rows:
        raise ValueError(f"scatter file {path} holds no sea state")
    missing = [c for c in need if c not in rows[0]]
    if missing:
        raise ValueError(f"scatter file {path}: missing column(s) {', '.join(missing)} "
                         f"(needed: {', '.join(need)}; optional gamma, spectrum, seed, name)")
    out = []
    for k, r in enumerate(rows):
        extra = len(r.get(None) or [])
        missing = sum(v is None for c, v in r.items() if c is not None)
        if extra or missing:
            n_head = len([c for c in r if c is not None])
            raise ValueError(f"scatter file {path}, row {k + 2} has {n_head + extra - missing} "
                             f"fields; the header has {n_head}")
        try:
            s = dict(Hs=float(r["Hs"]), Tp=float(r["Tp"]), heading_deg=float(r["heading_deg"]),
                     duration_s=float(r["duration_s"]),
                     gamma=float(r.get("gamma") or 3.3),
                     spectrum=(r.get("spectrum") or "jonswap").strip().lower(),
                     seed=int(r.get("seed") or k),
                     name=(r.get("name") or f"ss{k + 1:03d}").strip())
        except ValueError as err:
            raise ValueError(f"scatter file {path}, row {k + 2}: {err}") from None
        if s["spectrum"] not in ("jonswap", "pm"):
            raise ValueError(f"scatter file {path}, row {k + 2}: spectrum {s['spectrum']!r}; "
                             f"allowed jonswap, pm")
        for c in ("Hs", "Tp", "duration_s", "gamma"):
            if not (s[c] > 0 and math.isfinite(s[c])):
                raise ValueError(f"scatter file {path}, row {k + 2}: {c} = {s[c]} must be a "
                                 f"finite number > 0")
        if not math.isfinite(s["heading_deg"]):
            raise ValueError(f"scatter file {path}, row {k + 2}: heading_deg = "
                             f"{s['heading_deg']} must be a finite angle (180 = head seas)")
        s["row"] = f"row {k + 2} of {path.name}"
        out.append(s)
    names = [s["name"] for s in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"scatter file {path}: sea-state name(s) {', '.join(dup)} used twice "
                         f"(each names its output files)")
    return out


#: irregular waves have components from 0.5 to 3 omega_p (fmus.hydro.waves.irregular_wave)
COMPONENT_RANGE = (0.5, 3.0)


def check_states(case, states, database, dt=None) -> None:
    """Every sea state of a batch checked before the first one runs: a ValueError names
    the first bad one (its row), the value and what the database allows."""
    om = database["omega"].values
    heads = np.degrees(np.atleast_1d(database["wave_direction"].values))
    for k, s in enumerate(states):
        where = f"sea state {s.get('name', k + 1)!r} ({s.get('row', f'entry {k + 1}')})"
        wp = 2 * math.pi / s["Tp"]
        lo, hi = COMPONENT_RANGE[0] * wp, COMPONENT_RANGE[1] * wp
        if lo < om.min() - 1e-9 or hi > om.max() + 1e-9:
            tp_lo = 2 * math.pi * COMPONENT_RANGE[1] / om.max()
            tp_hi = 2 * math.pi * COMPONENT_RANGE[0] / om.min()
            raise ValueError(f"{where}: Tp = {s['Tp']} s puts wave components at "
                             f"{lo:.3g}-{hi:.3g} rad/s, outside the database's "
                             f"{om.min():.3g}-{om.max():.3g} rad/s; allowed Tp "
                             f"{tp_lo:.3g}-{tp_hi:.3g} s for case {case.name!r}")
        d = np.abs((heads - s["heading_deg"] + 180.0) % 360.0 - 180.0)
        if d.min() > 1e-6:
            raise ValueError(f"{where}: heading_deg = {s['heading_deg']} is not in the "
                             f"database; available: "
                             f"{', '.join(f'{h:g}' for h in heads)} deg")
        h = s["Tp"] / 50 if dt is None else float(dt)
        if not h > 0 or s["duration_s"] < 4 * 2 * s["Tp"] + 10 * h:
            raise ValueError(f"{where}: duration_s = {s['duration_s']} s is shorter than the "
                             f"start ramp and the statistics window need (at least "
                             f"{8 * s['Tp'] + 10 * h:.4g} s: the statistics start at twice "
                             f"the 2 Tp ramp)")


def turning_points(y) -> np.ndarray:
    """Indices of the reversals (local extrema, plateaus collapsed) of a series, with its
    first and last sample: the input of a rainflow count."""
    y = np.asarray(y, float)
    if y.size < 3:
        return np.arange(y.size)
    d = np.diff(y)
    keep = np.nonzero(d)[0]
    if keep.size == 0:
        return np.array([0, y.size - 1])
    s = np.sign(d[keep])
    change = keep[1:][s[1:] != s[:-1]]          # index where the slope sign flips
    return np.unique(np.concatenate([[0], change, [y.size - 1]]))


def _sea_state_job(job):
    t0 = time.perf_counter()
    case, structure, s, dt, radiation, build_dir = job
    p = prepare(case, structure, build_dir)
    case = p.case
    h = s["Tp"] / 50 if dt is None else float(dt)
    n = int(math.ceil(s["duration_s"] / h - 1e-9))
    ramp = 2 * s["Tp"]
    xs = list(case.x_sections)
    j = case.midship_section
    hp = dict(wave_kind=1 if s["spectrum"] == "jonswap" else 2, Hs=s["Hs"], Tp=s["Tp"],
              gamma=s["gamma"], seed=int(s["seed"]), wave_duration=n * h,
              wave_heading=math.radians(s["heading_deg"]), ramp_time=ramp,
              radiation_model=RADIATION[radiation])
    system = coupled_system(p.structure_fmu, p.hydro_fmu, step_size=h, stop_time=n * h,
                            hydro_parameters=hp, record=[f"structure.M[{j + 1}]", "hydro.eta"],
                            name=f"{case.name}_{structure}_{s['name']}")
    ds = run_master(system)
    t = ds["time"].values
    M = ds[f"structure.M[{j + 1}]"].values
    sel = t >= 2 * ramp
    Ms = M[sel]
    return dict(s, structure=structure, dt=h, n_steps=n, x_section=xs[j],
                t_stats_start=2 * ramp, std_M=float(np.std(Ms)), max_M=float(np.max(Ms)),
                min_M=float(np.min(Ms)), max_abs_M=float(np.max(np.abs(Ms))),
                n_samples=int(Ms.size), time=t, M=M, eta=ds["hydro.eta"].values,
                seconds=time.perf_counter() - t0)


SUMMARY_COLUMNS = ("name", "Hs", "Tp", "heading_deg", "duration_s", "gamma", "spectrum", "seed",
                   "structure", "dt", "x_section", "t_stats_start", "n_samples", "std_M",
                   "max_M", "min_M", "max_abs_M")


SERIES = ("time", "M", "eta")


def sea_states(case, scatter, *, structure: str = "modal", dt=None, processes: int = 2,
               scheduler=None, radiation: str = "convolution", build_dir=None,
               out_dir=None, progress=None, resume: bool = False) -> list[dict]:
    """Run the sea states of a scatter (a CSV path or a list of dicts).

    Returns one dict per sea state (the summary columns plus the series ``time``,
    ``M``, ``eta``).  With ``out_dir`` each sea state's ``vbm_<name>.csv`` (time,
    eta, M) and ``vbm_<name>.nc`` (the same, the turning points and the statistics
    as attributes) are written as soon as it finishes, its summary goes to the
    journal ``sea_states.jsonl``, and ``sea_states.csv`` is written at the end;
    ``resume`` skips the sea states already in the journal (their series are read
    back from their ``.nc``).
    """
    if radiation not in RADIATION:
        raise ValueError(f"radiation = {radiation!r}; allowed: convolution, state-space")
    case = resolve(case)
    states = read_scatter(scatter) if isinstance(scatter, (str, Path)) else list(scatter)
    check_states(case, states, prepare(case, structure, build_dir).database, dt)
    jobs = [(case, structure, s, dt, radiation, build_dir) for s in states]
    out = None if out_dir is None else Path(out_dir)
    journal = None if out is None else Journal(out / "sea_states.jsonl", resume=resume)
    rows = run_jobs(_sea_state_job, jobs, scheduler=scheduler, processes=processes,
                    progress=progress, cost=lambda j: j[2]["duration_s"] / j[2]["Tp"],
                    on_result=None if out is None else (
                        lambda k, row: write_series(row, out)),
                    journal=journal, key=lambda j: point_key(
                        study="sea-state", case=case.key(), structure=j[1], state=j[2],
                        dt=j[3], radiation=j[4]),
                    to_journal=lambda row: {k: v for k, v in row.items() if k not in SERIES})
    for row in rows:
        if "time" not in row:            # resumed: the series is in its file
            row.update(read_series(row, out))
    if out is not None:
        write_summary(rows, out)
    return rows


def write_summary(rows, out_dir) -> Path:
    """``sea_states.csv``: one row of :data:`SUMMARY_COLUMNS` per sea state."""
    path = Path(out_dir) / "sea_states.csv"
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(SUMMARY_COLUMNS)
        for r in rows:
            w.writerow([repr(r[c]) if isinstance(r[c], float) else r[c] for c in SUMMARY_COLUMNS])
    return path


def write_series(r, out_dir) -> Path:
    """``vbm_<name>.csv`` and ``vbm_<name>.nc`` of one sea state."""
    import xarray as xr
    out = Path(out_dir)
    stem = f"vbm_{r['name']}"
    with atomic_path(out / f"{stem}.csv") as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", "eta", "M_mid"])
        w.writerows(zip(map(repr, r["time"].tolist()), map(repr, r["eta"].tolist()),
                        map(repr, r["M"].tolist())))
    sel = r["time"] >= r["t_stats_start"]
    tp = turning_points(r["M"][sel])
    attrs = {c: r[c] for c in SUMMARY_COLUMNS}
    ds = xr.Dataset(
        {"M_mid": ("time", r["M"], {"unit": "N.m", "description": "midship vertical "
                                                               "bending moment"}),
         "eta": ("time", r["eta"], {"unit": "m", "description": "wave elevation, midship"}),
         "M_reversals": ("reversal", r["M"][sel][tp], {
             "unit": "N.m", "description": f"turning points of M_mid for t >= "
                                           f"{r['t_stats_start']} s (rainflow input)"}),
         "t_reversals": ("reversal", r["time"][sel][tp], {"unit": "s"})},
        coords={"time": ("time", r["time"], {"unit": "s"})}, attrs=attrs)
    with atomic_path(out / f"{stem}.nc") as tmp:
        ds.to_netcdf(tmp)
    return out / f"{stem}.nc"


def read_series(r, out_dir) -> dict:
    """The series of a finished sea state from its ``vbm_<name>.nc``."""
    import xarray as xr
    with xr.open_dataset(Path(out_dir) / f"vbm_{r['name']}.nc") as ds:
        return dict(time=ds["time"].values.copy(), M=ds["M_mid"].values.copy(),
                    eta=ds["eta"].values.copy())


def write_sea_states(rows, out_dir) -> Path:
    """Every file of a finished batch: the summary and each sea state's series."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for r in rows:
        write_series(r, out)
    write_summary(rows, out)
    return out

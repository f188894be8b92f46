"""RAO sweeps and sea-state batches on a local process pool or a dask.distributed cluster.

``hydroelastic rao [--scheduler ADDRESS] [--radiation convolution|state-space]`` and
``hydroelastic sea-states --case C --scatter FILE [--scheduler ADDRESS]``; ``hydroelastic
bench`` runs ``benchmarks/run.py``.  :func:`register` adds them to the command line.

Executors
---------
Without a scheduler the jobs run on a local :class:`~concurrent.futures.ProcessPoolExecutor`
(fork start: the workers inherit the loaded databases and FMU paths, no start-up
imports; OpenBLAS is set to one thread per worker, since two workers with two BLAS
threads each on two cores spin against each other).  With ``scheduler`` (an
address ``tcp://host:8786`` or a ``dask.distributed.Client``) the same job
functions are mapped on the cluster; every worker prepares the case once (builds
the FMUs into its own build folder if they are missing there) and keeps it.  The
results are the same numbers either way (same code, same inputs; tested).

What a RAO point costs (paper_barge, 2000 steps) and what this module saves
against :func:`hydroelastic.studies.runs.rao_sweep`: the case preparation (database
read, IRF recomputed for the stations basis, FMU build-key checks) once per
worker instead of once per point, and the frequency-domain reference once per
structure for all frequencies in the parent instead of once per point (it
rebuilt the structure model, an eigenproblem, each time).  Rows are identical
to :func:`hydroelastic.studies.runs.rao_sweep`'s.

Sea states
----------
A scatter file is a CSV with the columns ``Hs`` (m), ``Tp`` (s), ``heading_deg``
(180 = head seas), ``duration_s`` and optionally ``gamma`` (default 3.3),
``spectrum`` (``jonswap``/``pm``), ``seed`` (default: the row number) and
``name``.  Each sea state is one irregular-sea co-simulation (the Hydro FMU's
``wave_kind`` 1 or 2) with a fixed step ``Tp / 50`` (or ``dt``), ramp ``2 Tp``;
statistics of the midship VBM over ``t >= 2 ramp``: standard deviation, maximum,
minimum, largest magnitude, and the series itself (CSV and NetCDF, with its
turning points, the input of a rainflow count).
"""
from __future__ import annotations

import csv
import ctypes
import logging
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

LOG = logging.getLogger(__name__)

#: per-process cache of prepared cases: (case key, structure, build dir) -> prepare() dict
_PREPARED: dict = {}


# --------------------------------------------------------------------------
# executors
# --------------------------------------------------------------------------
def single_thread_blas() -> bool:
    """Set the loaded OpenBLAS to one thread (process-level parallelism); True if done."""
    done = False
    try:
        with open("/proc/self/maps") as fh:
            libs = {parts[-1] for parts in (line.split() for line in fh)
                    if len(parts) >= 6 and "openblas" in parts[-1].lower() and ".so" in parts[-1]}
    except OSError:
        return False
    for path in libs:
        if not path.startswith("/"):
            continue
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for name in ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
                     "openblas_set_num_threads64_", "openblas_set_num_threads"):
            f = getattr(lib, name, None)
            if f is not None:
                f(ctypes.c_int(1))
                done = True
                break
    return done


def _init_worker():
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    single_thread_blas()


def _client(scheduler):
    if scheduler is None:
        return None
    try:
        from dask.distributed import Client
    except ImportError as err:   # pragma: no cover - dask is an optional dependency
        raise RuntimeError("--scheduler needs dask.distributed: pip install "
                           "'hydroelastic[cluster]'") from err
    if isinstance(scheduler, Client):
        return scheduler
    return Client(scheduler)


def run_jobs(fn, jobs, *, scheduler=None, processes: int = 2, progress=None,
             cost=None) -> list:
    """``[fn(job) for job in jobs]`` on a local process pool or a dask cluster.

    ``cost(job)`` (optional) orders the submission, most expensive first (better
    load balance); the results are returned in the order of ``jobs``.
    """
    jobs = list(jobs)
    order = sorted(range(len(jobs)), key=lambda k: -cost(jobs[k])) if cost else list(
        range(len(jobs)))
    out = [None] * len(jobs)
    done = 0
    client = _client(scheduler)
    if client is not None:
        from dask.distributed import as_completed
        own = not hasattr(scheduler, "submit")
        try:
            futures = {client.submit(fn, jobs[k], pure=False): k for k in order}
            for fut in as_completed(list(futures)):
                out[futures[fut]] = fut.result()
                done += 1
                if progress:
                    progress(done / len(jobs))
        finally:
            if own:
                client.close()
        return out
    if processes > 1 and len(jobs) > 1:
        import multiprocessing as mp
        ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
        with ProcessPoolExecutor(max_workers=min(processes, len(jobs)), mp_context=ctx,
                                 initializer=_init_worker) as ex:
            futures = {ex.submit(fn, jobs[k]): k for k in order}
            from concurrent.futures import as_completed
            for fut in as_completed(futures):
                out[futures[fut]] = fut.result()
                done += 1
                if progress:
                    progress(done / len(jobs))
        return out
    for k in order:
        out[k] = fn(jobs[k])
        done += 1
        if progress:
            progress(done / len(jobs))
    return out


def prepared(case, structure: str, build_dir=None) -> dict:
    """:func:`hydroelastic.studies.runs.prepare`, once per process."""
    from hydroelastic.case import resolve
    from hydroelastic.studies.runs import prepare
    case = resolve(case)
    key = (case.key(), structure, str(build_dir))
    p = _PREPARED.get(key)
    if p is None:
        p = _PREPARED[key] = prepare(case, structure, build_dir)
    return p


# --------------------------------------------------------------------------
# RAO sweep
# --------------------------------------------------------------------------
RADIATION = {"convolution": 0, "state-space": 1, "state_space": 1}


def _rao_job(job):
    """One RAO point: the co-simulation and its amplitude fits (no FD reference)."""
    import time as _t
    from orchestrator.master import run as run_master
    from hydroelastic.studies.runs import steady_amplitudes, wave_system
    t0 = _t.perf_counter()
    case, structure, lol, dt, periods, radiation, build_dir = job
    p = prepared(case, structure, build_dir)
    case = p["case"]
    hp = {"radiation_model": RADIATION[radiation]} if radiation != "convolution" else None
    system, p, omega = wave_system(case, structure, lol, dt=dt, periods=periods, prepared=p,
                                   hydro_parameters=hp)
    ds = run_master(system)
    amps, settled = steady_amplitudes(ds, len(case.x_sections), omega)
    return dict(structure=structure, lambda_over_L=lol, omega=omega,
                step_size=system.step_size, settled=settled,
                amplitudes={k: v.tolist() for k, v in amps.items()},
                seconds=_t.perf_counter() - t0, pid=os.getpid())


def rao_sweep(case, structures, lambdas, *, dt=None, periods=None, processes: int = 2,
              scheduler=None, radiation: str = "convolution", build_dir=None,
              progress=None) -> list:
    """RAO points over lambda/L, rows as :func:`hydroelastic.studies.runs.rao_sweep` returns them.

    Parameters
    ----------
    radiation : {"convolution", "state-space"}
        The Hydro FMU's ``radiation_model``.
    scheduler : str or dask.distributed.Client, optional
        Run on a dask cluster instead of the local process pool.
    """
    from hydroelastic.case import resolve
    from hydroelastic.frequency_domain import response
    from hydroelastic.studies.runs import PERIODS
    if radiation not in RADIATION:
        raise ValueError(f"radiation = {radiation!r}; allowed: convolution, state-space")
    case = resolve(case)
    periods = PERIODS if periods is None else periods
    lambdas = [float(v) for v in lambdas]
    refs = {}
    for s in structures:          # build once in the parent; forked workers inherit it
        p = prepared(case, s, build_dir)
        omegas = [case.wave_frequency(lol) for lol in lambdas]
        fd = response(case, s, p["database"], omegas)
        refs[s] = fd
    jobs = [(case, s, lol, dt, periods, radiation, build_dir) for s in structures
            for lol in lambdas]
    weight = {"fem": 4.0}
    rows = run_jobs(_rao_job, jobs, scheduler=scheduler, processes=processes,
                    progress=progress,
                    cost=lambda j: weight.get(j[1], 1.0) / math.sqrt(j[2]))
    for row in rows:
        fd = refs[row["structure"]]
        k = lambdas.index(row["lambda_over_L"])
        row["reference"] = dict(M=np.abs(fd["bending_moment"].values[k]).tolist(),
                                V=np.abs(fd["shear_force"].values[k]).tolist(),
                                heave=[float(np.abs(fd["heave"].values[k]))],
                                pitch=[float(np.abs(fd["pitch"].values[k]))])
    return rows


# --------------------------------------------------------------------------
# sea states
# --------------------------------------------------------------------------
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
        for c in ("Hs", "Tp", "duration_s"):
            if not (s[c] > 0 and math.isfinite(s[c])):
                raise ValueError(f"scatter file {path}, row {k + 2}: {c} = {s[c]} must be > 0")
        out.append(s)
    return out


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
    from hydroelastic.coupling import coupled_system
    from orchestrator.master import run as run_master
    t0 = time.perf_counter()
    case, structure, s, dt, radiation, build_dir = job
    p = prepared(case, structure, build_dir)
    case = p["case"]
    h = s["Tp"] / 50 if dt is None else float(dt)
    n = int(math.ceil(s["duration_s"] / h - 1e-9))
    ramp = 2 * s["Tp"]
    xs = list(case.x_sections)
    j = case.midship_section
    hp = dict(wave_kind=1 if s["spectrum"] == "jonswap" else 2, Hs=s["Hs"], Tp=s["Tp"],
              gamma=s["gamma"], seed=int(s["seed"]), wave_duration=n * h,
              wave_heading=math.radians(s["heading_deg"]), ramp_time=ramp,
              radiation_model=RADIATION[radiation])
    system = coupled_system(p["structure_fmu"], p["hydro_fmu"], step_size=h, stop_time=n * h,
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


def sea_states(case, scatter, *, structure: str = "modal", dt=None, processes: int = 2,
               scheduler=None, radiation: str = "convolution", build_dir=None,
               out_dir=None, progress=None) -> list[dict]:
    """Run the sea states of a scatter (a CSV path or a list of dicts).

    Returns one dict per sea state (the summary columns plus the series ``time``,
    ``M``, ``eta``); with ``out_dir`` writes ``sea_states.csv`` and, per sea
    state, ``vbm_<name>.csv`` (time, eta, M) and ``vbm_<name>.nc`` (the same, the
    turning points and the statistics as attributes).
    """
    from hydroelastic.case import resolve
    if radiation not in RADIATION:
        raise ValueError(f"radiation = {radiation!r}; allowed: convolution, state-space")
    case = resolve(case)
    states = read_scatter(scatter) if isinstance(scatter, (str, Path)) else list(scatter)
    prepared(case, structure, build_dir)
    jobs = [(case, structure, s, dt, radiation, build_dir) for s in states]
    rows = run_jobs(_sea_state_job, jobs, scheduler=scheduler, processes=processes,
                    progress=progress, cost=lambda j: j[2]["duration_s"] / j[2]["Tp"])
    if out_dir is not None:
        write_sea_states(rows, out_dir)
    return rows


def write_sea_states(rows, out_dir) -> Path:
    import xarray as xr
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with (out / "sea_states.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(SUMMARY_COLUMNS)
        for r in rows:
            w.writerow([repr(r[c]) if isinstance(r[c], float) else r[c] for c in SUMMARY_COLUMNS])
    for r in rows:
        stem = f"vbm_{r['name']}"
        with (out / f"{stem}.csv").open("w", newline="") as fh:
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
        ds.to_netcdf(out / f"{stem}.nc")
    return out


# --------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------
def cmd_rao(args) -> int:
    """RAO sweep (local processes or a dask cluster), rao.csv and figures 5 and 8."""
    from hydroelastic.case import resolve
    from hydroelastic import plots
    from hydroelastic.cli import _Bar, _lambdas, _write_csv
    from hydroelastic.studies.runs import rao_table
    case = resolve(args.case)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    kinds = ("modal", "fem") if args.structure == "both" else (args.structure,)
    t0 = time.perf_counter()
    bar = _Bar("RAO sweep")
    try:
        rows = rao_sweep(case, kinds, _lambdas(args.lambda_over_L), dt=args.dt,
                         processes=args.processes, scheduler=args.scheduler,
                         radiation=args.radiation, progress=bar)
    finally:
        bar.close()
    table = rao_table(case, rows)
    _write_csv(out / "rao.csv", table)
    xs = list(case.x_sections)
    j = case.midship_section
    jq = case.section_index(case.length / 4)
    tm, tv = f"{xs[j] / case.length:.3f}", f"{xs[jq] / case.length:.3f}"
    plots.rao_figure(table, f"M_nd@{tm}", r"VBM / $\rho g A L^2 B$",
                     f"{case.name}: VBM RAO at x/L = {tm}", out / "fig5_vbm_rao.png")
    plots.rao_figure(table, f"V_nd@{tv}", r"VSF / $\rho g A L B$",
                     f"{case.name}: VSF RAO at x/L = {tv}", out / "fig8_vsf_rao.png")
    worst = max(abs(r[f"M_nd@{tm}"] / r[f"M_nd@{tm}_fd"] - 1) for r in table)
    peak = max(table, key=lambda r: r[f"M_nd@{tm}_fd"])
    where = f"dask scheduler {args.scheduler}" if args.scheduler else \
        f"{args.processes} local processes"
    print(f"{len(table)} points in {time.perf_counter() - t0:.1f} s ({where}, radiation "
          f"{args.radiation}); midship VBM: largest co-simulation vs FD difference {worst:.2e}, "
          f"FD peak {peak[f'M_nd@{tm}_fd']:.4f} at lambda/L = {peak['lambda_over_L']:.3f}")
    print(f"wrote {out}/rao.csv, fig5_vbm_rao.png, fig8_vsf_rao.png")
    return 0


def cmd_sea_states(args) -> int:
    """Irregular sea states of a scatter file: VBM statistics and series."""
    from hydroelastic.cli import _Bar
    t0 = time.perf_counter()
    bar = _Bar("sea states")
    try:
        rows = sea_states(args.case, args.scatter, structure=args.structure, dt=args.dt,
                          processes=args.processes, scheduler=args.scheduler,
                          radiation=args.radiation, out_dir=args.out, progress=bar)
    finally:
        bar.close()
    print(f"{len(rows)} sea states in {time.perf_counter() - t0:.1f} s "
          f"({'dask scheduler ' + args.scheduler if args.scheduler else str(args.processes) + ' local processes'})")
    print(f"{'name':>8} {'Hs':>5} {'Tp':>5} {'head':>5} {'dur':>7} {'std M (N m)':>12} "
          f"{'max M':>12} {'min M':>12}")
    for r in rows:
        print(f"{r['name']:>8} {r['Hs']:5.2f} {r['Tp']:5.2f} {r['heading_deg']:5.0f} "
              f"{r['duration_s']:7.0f} {r['std_M']:12.4e} {r['max_M']:12.4e} {r['min_M']:12.4e}")
    print(f"wrote {args.out}/sea_states.csv and vbm_<name>.csv / .nc per sea state")
    return 0


def cmd_bench(args) -> int:
    """benchmarks/run.py of the source tree."""
    import importlib.util
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "run.py"
    if not path.is_file():
        print(f"error: {path} not found (the benchmark lives in the source tree)")
        return 2
    spec = importlib.util.spec_from_file_location("hydroelastic_benchmarks_run", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.main(args.bench_args)


def register(sub) -> None:
    """Add ``bench`` and ``sea-states``, and ``--scheduler`` / ``--radiation`` to ``rao``."""
    from hydroelastic.cli import _add_case
    rao = sub.choices.get("rao")
    if rao is not None:
        rao.add_argument("--scheduler", default=None,
                         help="dask.distributed scheduler address (default: local processes)")
        rao.add_argument("--radiation", choices=["convolution", "state-space"],
                         default="convolution", help="Hydro FMU radiation_model")
        rao.set_defaults(func=cmd_rao)

    s = sub.add_parser("sea-states", help="irregular sea states of a scatter file: VBM "
                                          "statistics and series")
    _add_case(s)
    s.add_argument("--scatter", required=True,
                   help="CSV with Hs, Tp, heading_deg, duration_s (optional gamma, spectrum, "
                        "seed, name)")
    s.add_argument("--structure", choices=["modal", "fem"], default="modal")
    s.add_argument("--dt", type=float, default=None, help="step (s), default Tp/50")
    s.add_argument("--radiation", choices=["convolution", "state-space"],
                   default="convolution")
    s.add_argument("--processes", type=int, default=2)
    s.add_argument("--scheduler", default=None,
                   help="dask.distributed scheduler address (default: local processes)")
    s.add_argument("--out", default="results/sea_states")
    s.set_defaults(func=cmd_sea_states)

    s = sub.add_parser("bench", help="performance benchmark (benchmarks/run.py)")
    s.add_argument("bench_args", nargs="*", help="arguments of benchmarks/run.py "
                                                 "(after --, e.g. -- --quick)")
    s.set_defaults(func=cmd_bench)

"""The cost of a nonlinear 3-hour sea state on issc_6750teu (issue 23, section 5).

    python benchmarks/nonlinear_sea_state.py [--quick] [--slice S] [--out FILE]
    python benchmarks/run.py --nonlinear          (the same, an entry of the benchmark)

The sea state: JONSWAP Hs 8 m, Tp 12 s, gamma 3.3, head seas, 3 hours (10 800 s: 2 250
components, ``irregular_wave``'s resolution 2 pi / duration), the case's hull to the deck
(29 478 triangles), OpenBLAS one thread.

1. **loads**: one :class:`~fmus.hydro.froude_krylov.FroudeKrylovLoads` evaluation (what
   the Hydro FMU does per step) with the case's own panels and modal basis, hull at rest,
   successive steps of Tp/50: a regular head wave lambda = L, H/lambda 5.2 % (summed
   exactly), the 3-hour sea from the per-step wave table, and the same sea summed
   exactly over the components (the path before the table; 2 evaluations). Median of
   5 runs of ``n`` steps. Beside each: the operations of a step (table products,
   points x stencil reads, the geometry's passes) over the machine's measured rates
   (a matrix product's flop/s, numpy's gathered elements/s): the estimated limit.
2. **co-simulation**: the modal structure (coarse database), the default scheme,
   started from the still-water equilibrium, with the Slamming FMU (the case's
   ``[slamming]`` defaults), through fmpy: a slice of ``--slice`` s (default 600 s) of
   the 3-hour sea at dt = Tp/50 and at dt = 0.05 s (fine enough for the wet 2-node mode,
   ~16 rad/s); the stepping timed from the master's progress callback after the first
   10 % of the slice; the 3 hours extrapolated as set-up + marginal step x steps
   (**measured on a slice, extrapolated**, said so in the results).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

CASE = "issc_6750teu"
HS, TP, GAMMA, DURATION = 8.0, 12.0, 3.3, 10800.0
STEEPNESS = 0.052
WARM_UP = 0.1


def _case():
    from hydroelastic.case import resolve
    from hydroelastic.studies.runs import with_froude_krylov
    return with_froude_krylov(resolve(CASE), "nonlinear")


def _sea(case, ramp):
    from fmus.hydro.waves import irregular_wave
    return irregular_wave(HS, TP, duration=DURATION, seed=0, gamma=GAMMA, heading=math.pi,
                          ramp_time=ramp)


def machine_rates() -> dict:
    """The rates of the limit estimate: a (2000 x 64) @ (64 x 200) matrix product (flop/s)
    and numpy's gather of 40 000 sorted indices from a 4 MB table (elements/s)."""
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(2000, 64)), rng.normal(size=(64, 200))
    V = rng.normal(size=500_000)
    idx = np.sort(rng.integers(0, V.size - 4, 40_000))

    def best(f, n):
        f()
        out = []
        for _ in range(5):
            t0 = time.process_time()
            for _ in range(n):
                f()
            out.append((time.process_time() - t0) / n)
        return min(out)

    t_mm = best(lambda: a @ b, 20)
    t_g = best(lambda: V[idx], 200)
    return dict(flops=2 * 2000 * 64 * 200 / t_mm, gathers=40_000 / t_g)


def _operations(loads, table) -> dict:
    """The least work of one evaluation as this method does it: the flops of the table's
    matrix products, and the elements read or written per point (a wet point: 16 table
    reads (a regular wave summed exactly: its 2 phase terms and the exponential, 3; an
    irregular sea summed exactly: 3 per component), its 5 fixed values, 2 of the
    displacement, 4 of the gathering on the grid; a vertex 3; a candidate triangle 3),
    from the last step's sizes."""
    n_tri, n_vert, n_wet, n_cut = (int(c) for c in loads.counts)
    out = dict(wet_points=n_wet, vertices=n_vert, cut_triangles=n_cut, triangles=n_tri)
    flops, per_point = 0.0, 3.0 * loads._waves.n_c
    if table is not None:
        d = table.describe()
        nc, nj, M = d["n_components"], d["n_xi_terms"], d["n_zeta_terms"]
        nz_used = table.zeta.n - table._col0
        flops = 2.0 * (nj * nc * (M + 1) + d["n_xi"] * nj * (M + 1) + d["n_xi"] * M * nz_used
                       + loads._tv[0].size)
        per_point = 16.0
        out.update(table=d, zeta_rows_used=int(nz_used))
    elements = n_wet * (per_point + 11) + 3 * n_vert + 3 * n_tri
    out.update(flops=flops, elements=float(elements))
    return out


def loads_timing(n: int = 50, reps: int = 5) -> dict:
    """Per-step cost of the loads (module docstring, 1)."""
    from fmus.hydro.froude_krylov import FroudeKrylovLoads
    from fmus.hydro.waves import regular_wave
    from hydroelastic.build import froude_krylov_data
    from hydroelastic.hydrodynamics.database import load_database
    case = _case()
    db = load_database(case, "modal", coarse=True)
    cfg, d = froude_krylov_data(case, "modal", db, [str(x) for x in db["radiating_dof"].values])
    rates = machine_rates()
    lam = case.length
    omega = math.sqrt(case.g * 2 * math.pi / lam)
    waves = {"regular": (regular_wave(STEEPNESS * lam / 2, omega, ramp_time=2 * TP), "auto"),
             "irregular, table": (_sea(case, 2 * TP), "auto"),
             "irregular, exact": (_sea(case, 2 * TP), "exact")}
    out = {}
    for name, (wave, field) in waves.items():
        t0 = time.perf_counter()
        L = FroudeKrylovLoads(d["fk_triangles"], d["fk_basis_x"], d["fk_basis"], wave,
                              rho=cfg["rho"], g=cfg["g"], x_ref=cfg["x_ref"],
                              wave_field=field,
                              still_water_load=d["fk_weight"] + d["fk_buoyancy"])
        setup = time.perf_counter() - t0
        w = np.zeros(L.n_dof)
        h = TP / 50
        k = 2 if field == "exact" else n
        runs, cpus = [], []
        for rep in range(1 if field == "exact" else reps):
            start = 300.0 + rep * 1000.0
            L.loads(start - h, w)
            t0, c0 = time.perf_counter(), time.process_time()
            for i in range(k):
                L.loads(start + i * h, w)
            runs.append((time.perf_counter() - t0) / k)
            cpus.append((time.process_time() - c0) / k)
        ops = _operations(L, L._table)
        limit = ops["flops"] / rates["flops"] + ops["elements"] / rates["gathers"]
        out[name] = dict(ms_per_step=1e3 * float(np.median(runs)), runs_ms=[1e3 * r for r in runs],
                         cpu_ms_per_step=1e3 * float(np.median(cpus)),
                         setup_s=setup, limit_ms=1e3 * limit, **ops)
    return dict(loads=out, rates=rates, n_triangles=int(d["fk_triangles"].shape[0]))


#: the co-simulation rows: (dt, the Hydro FMU's froude_krylov_every)
ROWS = ((TP / 50, 1), (0.05, 1), (0.05, "auto"))


def cosim_timing(slice_s: float = 600.0, rows=ROWS, slamming: bool = True,
                 whole: bool = False) -> dict:
    """The co-simulation slices (module docstring, 2); ``whole``: the last row over the
    whole 3 hours (measured, not extrapolated)."""
    from hydroelastic.coupling import froude_krylov_interval
    from hydroelastic.coupling import coupled_system
    from hydroelastic.native import for_run
    from hydroelastic.slamming import slamming_unit
    from hydroelastic.studies.prepare import prepare
    from hydroelastic.studies.runs import still_water_start
    from orchestrator.master import _Master
    case = _case()
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        p = prepare(case, "modal", Path(tmp), coarse=True)
        sp = still_water_start(p)
        extra = slamming_unit(p, slamming=slamming)
        build = time.perf_counter() - t0
        series = {}
        for row, (h, every) in enumerate(rows):
            span = DURATION if (whole and row == len(rows) - 1) else slice_s
            n = int(round(span / h))
            ramp = 2 * TP
            hp = dict(wave_kind=1, Hs=HS, Tp=TP, gamma=GAMMA, seed=0, wave_duration=DURATION,
                      wave_heading=math.pi, ramp_time=ramp,
                      froude_krylov_every=froude_krylov_interval(every))
            system = coupled_system(p.structure_fmu, p.hydro_fmu, step_size=h, stop_time=n * h,
                                    hydro_parameters=hp, structure_parameters=sp or None,
                                    froude_krylov=True,
                                    record=["structure.M[*]", "hydro.eta",
                                            "hydro.fk_prediction_error"],
                                    name=f"{case.name}_bench", **extra)
            marks = []

            def clock(fraction, marks=marks):
                marks.append((fraction, time.perf_counter(), time.process_time()))

            t0, cpu0 = time.perf_counter(), time.process_time()
            ds = _Master(for_run(system), progress=clock).run()
            wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
            after = [m for m in marks if m[0] >= WARM_UP]
            (f0, t_a, c_a), (f1, t_b, c_b) = after[0], after[-1]
            step = (t_b - t_a) / ((f1 - f0) * n)
            step_cpu = (c_b - c_a) / ((f1 - f0) * n)        # the FMUs run in this process
            setup = wall - step * n
            steps_3h = int(math.ceil(DURATION / h - 1e-9))
            M = np.array([ds[k].values for k in ds.data_vars if k.startswith("structure.M[")])
            series[row] = (ds["time"].values, M)
            out.append(dict(dt=h, froude_krylov_every=every,
                            fk_prediction_error=float(
                                ds["hydro.fk_prediction_error"].values[-1]),
                            slice_s=n * h, n_steps=n, wall_s=wall, cpu_s=cpu,
                            step_ms=1e3 * step,
                            step_cpu_ms=1e3 * step_cpu, setup_s=setup, steps_3h=steps_3h,
                            wall_3h_extrapolated_s=setup + step * steps_3h,
                            cpu_3h_extrapolated_s=setup + step_cpu * steps_3h,
                            eta_std=float(np.std(ds["hydro.eta"].values[n // 5:])),
                            slamming=bool(extra)))
    # the predicted loads against the evaluated ones at the same dt, over the common span
    # after the ramp: the VBM's std, max and min at every section
    for row, r in enumerate(out):
        ref = next((k for k, q in enumerate(out) if q["dt"] == r["dt"]
                    and q["froude_krylov_every"] == 1), None)
        if r["froude_krylov_every"] == 1 or ref is None:
            continue
        (t, M), (t0, M0) = series[row], series[ref]
        m = min(t.size, t0.size)
        keep = slice(int(np.searchsorted(t0[:m], 4 * TP)), m)
        a, b = M0[:, keep], M[:, keep]
        d = a - a.mean(axis=1, keepdims=True)
        r["against_every_1"] = dict(
            span_s=float(t0[m - 1] - t0[keep.start]),
            std_ratio_minus_1=[float(x) for x in np.std(b, axis=1) / np.std(a, axis=1) - 1],
            max_ratio_minus_1=[float(x) for x in b.max(axis=1) / a.max(axis=1) - 1],
            min_ratio_minus_1=[float(x) for x in b.min(axis=1) / a.min(axis=1) - 1],
            max_difference_over_range=[float(x) for x in
                                       np.abs(b - a).max(axis=1) / np.abs(d).max(axis=1)])
    return dict(build_s=build, runs=out)


def timing(quick: bool = False, slice_s: float = 600.0, whole: bool = False) -> dict:
    res = dict(case=CASE, sea=dict(Hs=HS, Tp=TP, gamma=GAMMA, duration=DURATION),
               loadavg_start=list(os.getloadavg()), started=time.strftime("%Y-%m-%d %H:%M:%S"))
    res.update(loads_timing(n=20 if quick else 50, reps=3 if quick else 5))
    res["cosim"] = cosim_timing(slice_s=120.0 if quick else slice_s, whole=whole)
    res["loadavg_end"] = list(os.getloadavg())
    return res


def table(res: dict) -> str:
    lines = [f"nonlinear loads, {res['case']} hull to the deck ({res['n_triangles']} "
             f"triangles), one evaluation per step (median), beside the estimated limit "
             f"(operations / measured rates: {res['rates']['flops'] / 1e9:.2f} Gflop/s, "
             f"{res['rates']['gathers'] / 1e6:.0f} M gathered elements/s):"]
    for name, r in res["loads"].items():
        lines.append(f"  {name:18} {r['ms_per_step']:9.2f} ms (CPU {r['cpu_ms_per_step']:.2f})  "
                     f"limit {r['limit_ms']:6.2f} ms  "
                     f"({r['wet_points']} wet points, {r['vertices']} vertices)")
    lines.append(f"3-hour JONSWAP Hs {res['sea']['Hs']} m Tp {res['sea']['Tp']} s, modal, "
                 f"nonlinear, slamming (build {res['cosim']['build_s']:.0f} s):")
    for r in res["cosim"]["runs"]:
        lines.append(f"  dt {r['dt']:.3g} s, froude_krylov_every "
                     f"{r['froude_krylov_every']} (prediction error "
                     f"{r['fk_prediction_error']:.2%}): {r['step_ms']:.2f} ms per step (CPU "
                     f"{r['step_cpu_ms']:.2f} ms) over a {r['slice_s']:.0f} s slice -> 3 hours "
                     f"({r['steps_3h']} steps) {r['wall_3h_extrapolated_s']:.0f} s wall, "
                     f"{r['cpu_3h_extrapolated_s']:.0f} s CPU, "
                     + ("measured" if r["slice_s"] >= DURATION - 1 else "extrapolated"))
        if "against_every_1" in r:
            c = r["against_every_1"]
            lines.append(f"    against every 1 over {c['span_s']:.0f} s, worst section: std "
                         f"{max(c['std_ratio_minus_1'], key=abs):+.2%}, max "
                         f"{max(c['max_ratio_minus_1'], key=abs):+.2%}, min "
                         f"{max(c['min_ratio_minus_1'], key=abs):+.2%}")
    lines.append(f"load average {res['loadavg_start'][0]:.2f} (start) / "
                 f"{res['loadavg_end'][0]:.2f} (end)")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="benchmarks/nonlinear_sea_state.py",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer steps, a 120 s slice")
    ap.add_argument("--slice", type=float, default=600.0, help="simulated seconds per slice")
    ap.add_argument("--whole", action="store_true",
                    help="run the last row (dt 0.05 s, froude_krylov_every auto) over the "
                         "whole 3 hours")
    ap.add_argument("--out", default=None, help="write the results (JSON) there")
    args = ap.parse_args(argv)
    res = timing(args.quick, args.slice, args.whole)
    if args.out:
        from orchestrator import files
        files.write_text(Path(args.out), json.dumps(res, indent=1))
    print(table(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())

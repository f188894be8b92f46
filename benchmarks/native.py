"""Native FMUs in the benchmark (docs/native-fmus.md; README, Performance).

    python benchmarks/native.py [--quick] [--out benchmarks/native_results.json]
    python benchmarks/run.py --native          (the same, into results.json "native")

* **one FMU step** of paper_barge (dt = 0.05 s, 120 s memory: the benchmark's
  configuration of benchmarks/run.py): each native FMU alone in a C program
  (``native_step.c``: set the inputs, doStep, read an output, 5 rounds, median and
  fastest round), beside the estimated physical limit: the floating-point operations of
  its STEP program (:func:`fmus.native.program.step_operations`) over the machine's rate
  of the runtime's dense product measured in the same process (``flops_per_ns``);
* **co-simulation / plain numpy script**: the project's master running the native FMUs
  (defaults, and ``record_every = 10``) against ``benchmarks.plain`` (modal) and
  ``benchmarks.plain_fe`` (FE), steps per second; the master's share (the co-simulation
  step minus the two FMU steps) is reported, with the compiled loop
  (:mod:`orchestrator.fastloop`, the default for native FMUs) and with the Python loop;
* the **28-point RAO sweep** of both structures with ``--fmus native`` (first run: the
  native FMUs built; second run: from the cache), and one **3-hour JONSWAP sea state**
  (modal, default dt), wall and CPU seconds;
* **memory** of the native Hydro FMU of the stations basis: the resident memory its
  instantiation adds (C program) against the size of its operators (constants and
  registers of native.bin).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.run import (CASE, DT, LOL, MEMORY, WARM_UP, _Clock,  # noqa: E402
                            _maxrss_mb, machine)

STEP_PROGRAM = HERE / "native_step.c"


def _systems(structure: str, radiation: str, n_steps: int, out: Path, record_every=1):
    """The benchmark's coupled system (as benchmarks/run.py cosimulation) and its native one."""
    from hydroelastic.case import resolve
    from hydroelastic.coupling import coupled_system
    from hydroelastic.native import native_system
    from hydroelastic.studies.prepare import prepare
    case = resolve(CASE)
    p = prepare(case, structure)
    omega = case.wave_frequency(LOL)
    T = 2 * math.pi / omega
    hp = dict(wave_frequency=omega, wave_amplitude=case.wave_amplitude, ramp_time=3 * T,
              radiation_model=1 if radiation == "state_space" else 0, memory_time=MEMORY)
    system = coupled_system(p.structure_fmu, p.hydro_fmu, step_size=DT,
                            stop_time=n_steps * DT, hydro_parameters=hp,
                            record_every=record_every, name=f"{case.name}_{structure}")
    return system, native_system(system, out)


def _step_program(tmp: Path) -> Path:
    from fmus.native.toolchain import CFLAGS, fmi_headers
    exe = tmp / "native_step"
    if not exe.exists():
        flags = [f for f in CFLAGS if f not in ("-shared", "-fPIC", "-fvisibility=default")]
        subprocess.run(["cc", *flags, "-I", str(fmi_headers()), str(STEP_PROGRAM), "-o",
                        str(exe), "-ldl", "-lm"], check=True)
    return exe


def fmu_step(fmu: Path, tmp: Path, n_steps: int = 20000) -> dict:
    """One native FMU stepped alone by the C program; the STEP program's operations."""
    from fmpy import extract, read_model_description
    from fmus.native.program import read_header, step_operations
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    inp = "F" if "F[1]" in vr and md.modelName.startswith("Structure") else "v"
    n_in = sum(1 for k in vr if k.startswith(inp + "["))
    out = "M[1]" if inp == "F" else "F[1]"
    d = extract(str(fmu), str(tmp / fmu.stem))
    res = subprocess.run([str(_step_program(tmp)), d, str(n_steps),
                          repr(float(md.defaultExperiment.stepSize)), str(n_in),
                          str(vr[f"{inp}[1]"]), str(vr[out])], capture_output=True,
                         text=True, check=True)
    r = json.loads(res.stdout.strip().splitlines()[-1])
    blob = zipfile.ZipFile(fmu).read("resources/native.bin")
    hdr = read_header(blob)
    ops = step_operations(blob)
    rate = 2.0 * r["macs_per_ns"]              # flops per ns of the runtime's product
    return dict(model=md.modelName, us_per_step=r["ns_per_step"] / 1e3,
                us_per_step_fastest=r["ns_per_step_min"] / 1e3, flops_per_step=ops,
                flops_per_ns=rate, limit_us=ops / rate / 1e3,
                operators_mb=8 * (hdr["n_constants"] + hdr["n_registers"]) / 1e6,
                instantiation_rss_mb=(r["rss_kb_instantiated"] - r["rss_kb_before"]) / 1e3,
                rss_after_steps_mb=(r["rss_kb_after_steps"] - r["rss_kb_before"]) / 1e3)


def cosim(system, n_steps: int, loop=None) -> dict:
    """Steps per second of the master on ``system`` (``loop``: orchestrator.fastloop's
    choice, default auto: the compiled loop for native FMUs)."""
    from orchestrator.master import _Master
    clock = _Clock(n_steps)
    t0 = time.perf_counter()
    m = _Master(system, progress=clock, loop=loop)
    ds = m.run()
    return dict(steps_per_s=1.0 / clock.step_seconds(), wall_s=time.perf_counter() - t0,
                record_every=system.record_every, loop=m.loop_used), ds


def configuration(structure: str, radiation: str, n_steps: int, reps: int, tmp: Path) -> dict:
    """Step times of the two native FMUs, the co-simulation and the plain script."""
    from benchmarks.plain import run_plain
    from benchmarks.plain_fe import run_plain_fe
    plain_fn = run_plain if structure == "modal" else run_plain_fe
    system, nat = _systems(structure, radiation, n_steps, tmp / "fmus")
    fast = _systems(structure, radiation, n_steps, tmp / "fmus", record_every=10)[1]
    units = {c.name: fmu_step(Path(c.fmu_path), tmp) for c in nat.components}
    plains, cos, fasts, pys = [], [], [], []
    for _ in range(reps):
        sec, _M = plain_fn(n_steps, dt=DT, memory=MEMORY, lol=LOL)
        plains.append(n_steps / sec)
        c = cosim(nat, n_steps)[0]
        loop = c["loop"]
        cos.append(c["steps_per_s"])
        fasts.append(cosim(fast, n_steps)[0]["steps_per_s"])
        pys.append(cosim(nat, n_steps, loop="python")[0]["steps_per_s"])
    plain, co, fa, py = (float(np.median(x)) for x in (plains, cos, fasts, pys))
    fmu_us = sum(u["us_per_step"] for u in units.values())
    return dict(structure=structure, radiation=radiation, steps=n_steps, reps=reps,
                fmus=units, plain_steps_per_s=plain, cosim_steps_per_s=co,
                cosim_fastest_steps_per_s=fa, ratio_cosim_over_plain=co / plain,
                ratio_fastest_over_plain=fa / plain,
                master_us_per_step=1e6 / co - fmu_us, loop=loop,
                python_loop_steps_per_s=py, python_loop_master_us_per_step=1e6 / py - fmu_us,
                ratio_rounds=[c / p for c, p in zip(cos, plains)])


def _with_native(fn, *args, **kw):
    from hydroelastic.native import FMUS_VARIABLE
    old = os.environ.get(FMUS_VARIABLE)
    os.environ[FMUS_VARIABLE] = "native"
    try:
        return fn(*args, **kw)
    finally:
        if old is None:
            os.environ.pop(FMUS_VARIABLE, None)
        else:
            os.environ[FMUS_VARIABLE] = old


def _timed(fn, *args, **kw):
    c0, t0 = os.times(), time.perf_counter()
    out = fn(*args, **kw)
    c1 = os.times()
    cpu = sum(getattr(c1, k) - getattr(c0, k)
              for k in ("user", "system", "children_user", "children_system"))
    return out, time.perf_counter() - t0, cpu


def rao_sweep(n_points: int = 28, runs: int = 1) -> dict:
    """The sweep with the native builds, then ``runs`` times from the cache (median and
    range of those, the load average before each)."""
    from benchmarks.run import rao_sweep_timing
    first, w1, c1 = _timed(_with_native, rao_sweep_timing, "sweeps.rao_sweep native")
    walls, cpus, loads = [], [], []
    for _ in range(runs):
        loads.append(os.getloadavg()[0])
        second, w2, c2 = _timed(_with_native, rao_sweep_timing, "sweeps.rao_sweep native")
        walls.append(w2)
        cpus.append(c2)
    return dict(points=first["points"], first_wall_s=w1, first_cpu_s=c1,
                wall_s=float(np.median(walls)), cpu_s=float(np.median(cpus)),
                wall_range_s=[min(walls), max(walls)], cpu_range_s=[min(cpus), max(cpus)],
                walls_s=walls, cpus_s=cpus,
                loadavg_1min=loads, measured=time.strftime("%Y-%m-%d %H:%M:%S"),
                midship_vbm_max_rel_diff_vs_fd=second["midship_vbm_max_rel_diff_vs_fd"])


def sea_state() -> dict:
    from benchmarks.run import sea_state_timing
    first = _with_native(sea_state_timing)
    again = _with_native(sea_state_timing)
    return dict(first_wall_s=first["wall_s"], wall_s=again["wall_s"], cpu_s=again["cpu_s"],
                n_steps=again["n_steps"], dt=again["dt"], std_M=again["std_M"],
                peak_rss_mb=_maxrss_mb())


def stations_memory(tmp: Path) -> dict:
    """The native Hydro FMU of the stations basis (FE configuration, convolution)."""
    _, nat = _systems("fem", "convolution", 1000, tmp / "fmus")
    hydro = next(Path(c.fmu_path) for c in nat.components if c.name == "hydro")
    r = fmu_step(hydro, tmp, n_steps=2000)
    return dict(operators_mb=r["operators_mb"], instantiation_rss_mb=r["instantiation_rss_mb"],
                rss_after_steps_mb=r["rss_after_steps_mb"],
                ratio=r["rss_after_steps_mb"] / r["operators_mb"])


def measure(quick: bool = False, sweep: bool = True, save=None) -> dict:
    """The parts in turn; ``save(res)`` after each (a partial result is kept)."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    save = save or (lambda r: None)
    res = dict(machine=machine(), case=CASE, dt=DT, memory=MEMORY, warm_up=WARM_UP,
               configurations=[])
    # the FE plain script runs ~500 steps/s: fewer steps and one round for the FE rows
    plan = {"modal": (4000, 1) if quick else (20000, 3), "fem": (2000, 1) if quick else
            (4000, 1)}
    with tempfile.TemporaryDirectory(prefix="hydroelastic_native_bench_") as tmp:
        tmp = Path(tmp)
        for s in ("modal", "fem"):
            for r in ("convolution", "state_space"):
                res["configurations"].append(configuration(s, r, *plan[s], tmp))
                save(res)
        res["stations_memory"] = stations_memory(tmp)
        save(res)
    if sweep:
        res["rao_sweep"] = rao_sweep()
        save(res)
        res["sea_state"] = sea_state()
    res["loadavg_end"] = list(os.getloadavg())
    save(res)
    return res


def table(res: dict) -> str:
    lines = ["| configuration | FMU | step (us) | fastest round | ops / step | limit (us) |",
             "|---|---|---|---|---|---|"]
    for c in res["configurations"]:
        for name, u in c["fmus"].items():
            lines.append(f"| {c['structure']} {c['radiation']} | {name} | "
                         f"{u['us_per_step']:.2f} | {u['us_per_step_fastest']:.2f} | "
                         f"{u['flops_per_step']:.0f} | {u['limit_us']:.2f} |")
    lines += ["", "| configuration | plain (steps/s) | co-sim native | ratio | "
              "record_every 10 | ratio | master (us/step) | Python loop: steps/s, master us |",
              "|---|---|---|---|---|---|---|---|"]
    for c in res["configurations"]:
        lines.append(f"| {c['structure']} {c['radiation']} | {c['plain_steps_per_s']:.0f} | "
                     f"{c['cosim_steps_per_s']:.0f} | {c['ratio_cosim_over_plain']:.2f} | "
                     f"{c['cosim_fastest_steps_per_s']:.0f} | "
                     f"{c['ratio_fastest_over_plain']:.2f} | {c['master_us_per_step']:.1f} | "
                     f"{c['python_loop_steps_per_s']:.0f}, "
                     f"{c['python_loop_master_us_per_step']:.1f} |")
    m = res["stations_memory"]
    lines.append(f"\nstations Hydro FMU: operators {m['operators_mb']:.2f} MB, resident "
                 f"after instantiation and steps {m['rss_after_steps_mb']:.2f} MB "
                 f"({m['ratio']:.2f} x)")
    if "rao_sweep" in res:
        r, s = res["rao_sweep"], res["sea_state"]
        lines.append(f"RAO sweep ({r['points']} points, both structures): {r['wall_s']:.1f} s "
                     f"wall ({r['first_wall_s']:.1f} s with the native builds)")
        lines.append(f"3-hour sea state ({s['n_steps']} steps of {s['dt']} s): "
                     f"{s['wall_s']:.1f} s wall ({s['first_wall_s']:.1f} s with the builds)")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-sweep", action="store_true")
    ap.add_argument("--sweep-only", type=int, metavar="RUNS", default=0,
                    help="re-measure only the RAO sweep (RUNS runs from the cache) into the "
                         "results file, the other figures kept")
    ap.add_argument("--out", default=str(HERE / "native_results.json"))
    args = ap.parse_args(argv)
    from orchestrator import files
    if args.sweep_only:
        out = Path(args.out)
        res = json.loads(out.read_text()) if out.is_file() else {}
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
        res["rao_sweep"] = rao_sweep(runs=args.sweep_only)
        files.write_text(out, json.dumps(res, indent=1))
        r = res["rao_sweep"]
        print(f"RAO sweep ({r['points']} points, both structures): {r['wall_s']:.1f} s wall "
              f"({r['wall_range_s'][0]:.1f}-{r['wall_range_s'][1]:.1f}), {r['cpu_s']:.1f} s "
              f"CPU, load {min(r['loadavg_1min']):.1f}-{max(r['loadavg_1min']):.1f}")
        return 0
    res = measure(args.quick, not args.no_sweep,
                  save=lambda r: files.write_text(Path(args.out), json.dumps(r, indent=1)))
    print(table(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())

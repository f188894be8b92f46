"""Performance benchmark: monolithic solver vs FMU co-simulation, radiation models, RAO sweep.

    python benchmarks/run.py [--quick] [--no-sweep] [--out benchmarks/results.json]
    hydroelastic bench [-- --quick ...]

For each configuration (structure modal | fem, radiation convolution | state space,
memory time 60 s | 200 s; paper_barge, regular head wave lambda/L = 1, dt = T/50),
in a subprocess of its own (``--one``):

* **monolithic**: the physics cores stepped directly, no FMI
  (``structure_from_case`` + ``HydroModel``), in the co-simulation default's
  order: Gauss-Seidel hydro then structure, the hydro gets the step mean of the
  linearly extrapolated structure velocity (u_n + (u_n - u_n-1)/2, hold at the
  first step), the structure the new hydro force at the step end with the load
  ramped from the previous one (``force_interpolation = 1``).  Timers around
  the hydro and structure calls give their cost per step; the rest is the
  loop's own (extrapolation) cost.
* **co-simulation**: the same model through the FMUs and the fmpy master
  (``orchestrator.master.run``); the stepping phase is timed from the master's
  progress callback (first to last call), so instantiation and initialisation
  are left out; FMI + master overhead per step = co-simulation step - hydro -
  structure (the same cores run inside the FMUs).  A cProfile pass splits that
  overhead into the slave side of the exchange (pythonfmu / fmu_support
  get/set and doStep wrapper), fmpy's ctypes calls and the master's Python
  (fractions of the profiled run applied to the unprofiled step time).
* the midship VBM of both, whose largest difference shows the monolithic
  solver is the same model (round-off);
* peak memory: ``ru_maxrss`` of the subprocess.

Then peak memory of a default ``wave_run`` per structure (one subprocess each) and
the wall and CPU time of the 28-point RAO sweep of both structures:
``hydroelastic.studies.runs.rao_sweep`` (the ``hydroelastic rao`` path until this
benchmark) and ``hydroelastic.studies.sweeps.rao_sweep`` with convolution and with state
space.  The machine (CPU model, cores, load average before/after) goes in the JSON:
on a shared machine the wall times are upper bounds.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

CASE = "paper_barge"
LOL = 1.0


def machine() -> dict:
    cpu = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return dict(cpu=cpu, cores=os.cpu_count(), python=platform.python_version(),
                platform=platform.platform(), loadavg=list(os.getloadavg()))


def _maxrss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


# --------------------------------------------------------------------------
# databases and FMUs with a given IRF length
# --------------------------------------------------------------------------
def database_with_memory(case, basis: str, memory: float):
    """The shipped database with its IRF recomputed over [0, memory] (same dt) and
    its state-space realisation (cached)."""
    from hydroelastic.hydrodynamics.database import load_database
    from hydroelastic.hydrodynamics.irf import add_irf
    from hydroelastic.hydrodynamics.state_space import ensure_state_space
    ds = load_database(case, basis, build=False).copy(deep=True)
    if abs(float(ds["time"].values[-1]) - memory) > 1e-9:
        for v in ("ss_A", "ss_B", "ss_C"):
            if v in ds:
                del ds[v]
        ds = ds.drop_vars(["irf", "time"])
        n = int(ds.attrs.get("irf_tail_exponent", -1))
        add_irf(ds, float(ds.attrs["irf_dt"]), memory, tail=str(ds.attrs.get("irf_tail", "power")),
                tail_exponent=n if n > 0 else None)
    ensure_state_space(ds)
    return ds


def fmus_with_memory(case, structure: str, memory: float):
    from hydroelastic.studies.prepare import PreparedCase
    from hydroelastic.build import build_structure_fmu
    from hydroelastic.build import build_hydro_fmu
    from hydroelastic.case import resolve
    from hydroelastic.case import basis_of
    case = resolve(case)
    basis = basis_of(structure)
    ds = database_with_memory(case, basis, memory)
    out = HERE / "build" / f"mem{int(memory)}"
    return PreparedCase(case=case, structure=structure, basis=basis, database=ds,
                        structure_fmu=build_structure_fmu(case, structure, out, basis, ds),
                        hydro_fmu=build_hydro_fmu(case, basis, out, ds), build_dir=out)


# --------------------------------------------------------------------------
# one configuration
# --------------------------------------------------------------------------
def monolithic(case, structure, ds, omega, h, n_steps, radiation, memory_time):
    """Cores stepped in the co-simulation default's order; returns timings and M_mid."""
    from fmus.hydro.radiation import HydroModel
    from hydroelastic.hydrodynamics.database import coefficients
    from fmus.hydro.waves import regular_wave
    from hydroelastic.structure import structure_from_case
    T = 2 * math.pi / omega
    A_inf = np.asarray(ds["added_mass_inf"].values, float)
    st = structure_from_case(case, structure, added_mass_inf=A_inf)
    wave = regular_wave(case.wave_amplitude, omega, float(case.headings[0]), 0.0, 3 * T)
    hy = HydroModel(coefficients(ds), wave, memory_time=memory_time, radiation=radiation)
    xs = list(case.x_sections)
    j = case.midship_section
    F_prev = hy.outputs()["F"]
    st.set_force(F_prev)
    out = st.outputs()
    v_n = out["v"].copy()
    v_nm1 = v_n.copy()
    M = np.empty(n_steps + 1)
    M[0] = out["M"][j]
    t_h = t_s = 0.0
    pc = time.perf_counter
    t0 = pc()
    for n in range(n_steps):
        vin = v_n if n == 0 else 1.5 * v_n - 0.5 * v_nm1
        a = pc()
        F_new = hy.step(vin, h)["F"]
        b = pc()
        st.step(F_prev, h, F_end=F_new)
        out = st.outputs()
        c = pc()
        t_h += b - a
        t_s += c - b
        v_nm1, v_n = v_n, out["v"]
        F_prev = F_new
        M[n + 1] = out["M"][j]
    total = pc() - t0
    return dict(seconds=total, steps_per_s=n_steps / total, hydro_ms=1e3 * t_h / n_steps,
                structure_ms=1e3 * t_s / n_steps,
                loop_ms=1e3 * (total - t_h - t_s) / n_steps), M


class _Clock:
    """Progress callback: times the master's stepping phase (first to last call)."""

    def __init__(self, n_steps):
        self.first = self.last = None
        self.f_first = None
        self.n = n_steps

    def __call__(self, fraction):
        now = time.perf_counter()
        if self.first is None:
            self.first, self.f_first = now, fraction
        self.last = now

    def step_seconds(self):
        steps = (1.0 - self.f_first) * self.n
        return (self.last - self.first) / steps


def cosimulation(p, structure, omega, h, n_steps, radiation, memory_time, profile=False):
    from hydroelastic.coupling import coupled_system
    from orchestrator.master import run as run_master
    case = p.case
    T = 2 * math.pi / omega
    hp = dict(wave_frequency=omega, wave_amplitude=case.wave_amplitude, ramp_time=3 * T,
              radiation_model=1 if radiation == "state_space" else 0,
              memory_time=float(memory_time))
    system = coupled_system(p.structure_fmu, p.hydro_fmu, step_size=h,
                            stop_time=n_steps * h, hydro_parameters=hp,
                            name=f"{case.name}_{structure}")
    clock = _Clock(n_steps)
    prof = None
    if profile:
        import cProfile
        prof = cProfile.Profile()
        prof.enable()
    t0 = time.perf_counter()
    ds = run_master(system, progress=clock)
    wall = time.perf_counter() - t0
    if prof is not None:
        prof.disable()
    step = clock.step_seconds()
    xs = list(case.x_sections)
    j = case.midship_section
    return dict(seconds_total=wall, step_ms=1e3 * step, steps_per_s=1.0 / step), \
        ds[f"structure.M[{j + 1}]"].values, prof


def profile_split(prof) -> dict:
    """Fractions of the profiled stepping time: hydro core, structure core, slave-side
    exchange (adapter), fmpy/ctypes, master."""
    import pstats
    st = pstats.Stats(prof)
    cum = {}
    for (fname, line, func), (cc, nc, tt, ct, callers) in st.stats.items():
        cum.setdefault((Path(fname).name, func, "/fmpy/" in fname, "/pythonfmu/" in fname), 0.0)
        cum[(Path(fname).name, func, "/fmpy/" in fname, "/pythonfmu/" in fname)] += ct

    def get(name, func, fmpy=False, pfmu=False):
        return sum(v for (n, f, fm, pf), v in cum.items()
                   if n == name and f == func and (not fmpy or fm) and (not pfmu or pf))

    simulate = get("master.py", "_simulate")
    calls = get("fmi1.py", "_call", fmpy=True)
    do_step = get("fmu_support.py", "do_step")
    hydro_core = _hydro_model_step(st)
    struct_core = get("models.py", "step") + get("models.py", "outputs")
    get_set = (get("fmu_support.py", "get_real") + get("fmu_support.py", "set_real"))
    adapter = do_step - hydro_core - struct_core + get_set
    fmpy_only = calls - do_step - get_set
    master = simulate - calls
    tot = max(simulate, 1e-12)
    return dict(hydro=hydro_core / tot, structure=struct_core / tot, fmu_adapter=adapter / tot,
                fmpy_ctypes=fmpy_only / tot, master=master / tot, profiled_seconds=simulate)


def _hydro_model_step(st) -> float:
    """Cumulative time of HydroModel.step (not RadiationMemory.step, which it calls)."""
    best = 0.0
    for (fname, line, func), (cc, nc, tt, ct, callers) in st.stats.items():
        if Path(fname).name == "radiation.py" and func == "step":
            best = max(best, ct)         # the outer one (HydroModel.step) has the larger time
    return best


def run_one(cfg: dict) -> dict:
    from hydroelastic.case import resolve
    case = resolve(CASE)
    structure, radiation, memory = cfg["structure"], cfg["radiation"], float(cfg["memory"])
    n_steps = int(cfg["steps"])
    p = fmus_with_memory(case, structure, memory)
    omega = case.wave_frequency(LOL)
    h = 2 * math.pi / omega / 50
    mono, M_mono = monolithic(case, structure, p.database, omega, h, n_steps, radiation,
                              memory)
    co, M_co, _ = cosimulation(p, structure, omega, h, n_steps, radiation, memory)
    _, _, prof = cosimulation(p, structure, omega, h, n_steps, radiation, memory, profile=True)
    split = profile_split(prof)
    hydro, struct = mono["hydro_ms"], mono["structure_ms"]
    overhead = co["step_ms"] - hydro - struct
    prof_over = split["fmu_adapter"] + split["fmpy_ctypes"] + split["master"]
    scale = co["step_ms"] / max(split["hydro"] + split["structure"] + prof_over, 1e-12)
    diff = float(np.max(np.abs(M_co - M_mono)) / np.max(np.abs(M_co)))
    order = None
    if radiation == "state_space":
        order = int(p.database.attrs.get("ss_order", -1))
    return dict(cfg, dt=h, monolithic=mono, cosim=co,
                ratio_cosim_over_monolithic=co["steps_per_s"] / mono["steps_per_s"],
                split_ms=dict(hydro=hydro, structure=struct, fmi_and_master=overhead,
                              profile_fmu_adapter=split["fmu_adapter"] * scale,
                              profile_fmpy_ctypes=split["fmpy_ctypes"] * scale,
                              profile_master=split["master"] * scale),
                profile_fractions=split, vbm_max_rel_diff_cosim_vs_monolithic=diff,
                state_space_order=order, peak_rss_mb=_maxrss_mb())


def run_default_memory(structure: str) -> dict:
    from hydroelastic.studies.runs import wave_run
    t0 = time.perf_counter()
    r = wave_run(CASE, structure, LOL)
    return dict(structure=structure, seconds=time.perf_counter() - t0, peak_rss_mb=_maxrss_mb(),
                settled=r.settled)


def _subprocess(args: list[str]) -> dict:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONPATH=str(ROOT))
    res = subprocess.run([sys.executable, str(Path(__file__).resolve())] + args,
                         capture_output=True, text=True, env=env)
    if res.returncode != 0:
        raise RuntimeError(f"benchmark subprocess {args} failed:\n{res.stderr[-3000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


# --------------------------------------------------------------------------
# RAO sweep
# --------------------------------------------------------------------------
def rao_sweep_timing(which: str, n_points: int = 28) -> dict:
    lambdas = list(np.linspace(0.3, 3.0, n_points))
    c0 = os.times()
    t0 = time.perf_counter()
    from hydroelastic.studies import sweeps
    rad = "state-space" if which.endswith("state_space") else "convolution"
    rows = sweeps.rao_sweep(CASE, ["modal", "fem"], lambdas, processes=2, radiation=rad)
    wall = time.perf_counter() - t0
    c1 = os.times()
    cpu = (c1.user - c0.user) + (c1.system - c0.system) + (c1.children_user - c0.children_user) \
        + (c1.children_system - c0.children_system)
    from hydroelastic.case import resolve
    case = resolve(CASE)
    j = case.midship_section
    worst = max(abs(r["amplitudes"]["M"][j] / r["reference"]["M"][j] - 1) for r in rows)
    per_point = [r.get("seconds") for r in rows if r.get("seconds") is not None]
    return dict(which=which, points=len(rows), wall_s=wall, cpu_s=cpu,
                midship_vbm_max_rel_diff_vs_fd=worst,
                mean_point_s=float(np.mean(per_point)) if per_point else None,
                M_mid=[r["amplitudes"]["M"][j] for r in rows])


# --------------------------------------------------------------------------
# report
# --------------------------------------------------------------------------
def table(res: dict) -> str:
    lines = [f"machine: {res['machine']['cpu']}, {res['machine']['cores']} cores, load average "
             f"{res['machine']['loadavg'][0]:.1f} (start) / {res['loadavg_end'][0]:.1f} (end)",
             "",
             f"{'structure':9} {'radiation':11} {'mem':>4} {'mono st/s':>9} {'cosim st/s':>10} "
             f"{'ratio':>5} {'hydro':>6} {'struct':>6} {'FMI+mst':>7} {'adapt':>6} {'fmpy':>6} "
             f"{'master':>6} {'order':>5} {'dVBM':>8} {'RSS MB':>6}"]
    for c in res["configurations"]:
        s = c["split_ms"]
        lines.append(
            f"{c['structure']:9} {c['radiation']:11} {c['memory']:4.0f} "
            f"{c['monolithic']['steps_per_s']:9.0f} {c['cosim']['steps_per_s']:10.0f} "
            f"{c['ratio_cosim_over_monolithic']:5.2f} {s['hydro']:6.3f} {s['structure']:6.3f} "
            f"{s['fmi_and_master']:7.3f} {s['profile_fmu_adapter']:6.3f} "
            f"{s['profile_fmpy_ctypes']:6.3f} {s['profile_master']:6.3f} "
            f"{c['state_space_order'] if c['state_space_order'] else '-':>5} "
            f"{c['vbm_max_rel_diff_cosim_vs_monolithic']:8.1e} {c['peak_rss_mb']:6.0f}")
    lines.append("(times per step in ms; adapt/fmpy/master: cProfile split of the FMI+master "
                 "overhead scaled to the unprofiled step; dVBM: max |M_cosim - M_mono| / max |M|)")
    if res.get("default_runs"):
        lines.append("")
        for d in res["default_runs"]:
            lines.append(f"default wave_run {d['structure']}: {d['seconds']:.1f} s, peak RSS "
                         f"{d['peak_rss_mb']:.0f} MB")
    if res.get("rao_sweeps"):
        lines.append("")
        lines.append(f"{'28-point RAO sweep, both structures':40} {'wall s':>7} {'CPU s':>7} "
                     f"{'max VBM vs FD':>13}")
        for r in res["rao_sweeps"]:
            lines.append(f"{r['which']:40} {r['wall_s']:7.1f} {r['cpu_s']:7.1f} "
                         f"{r['midship_vbm_max_rel_diff_vs_fd']:13.2e}")
        ref = res["rao_sweeps"][0]["M_mid"]
        for r in res["rao_sweeps"][1:]:
            d = max(abs(a / b - 1) for a, b in zip(r["M_mid"], ref))
            lines.append(f"  {r['which']}: max |VBM / runs.rao_sweep VBM - 1| = {d:.1e}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="benchmarks/run.py", description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="500 steps per run, no RAO sweeps")
    ap.add_argument("--no-sweep", action="store_true", help="skip the RAO sweep timings")
    ap.add_argument("--structures", default="modal,fem")
    ap.add_argument("--out", default=str(HERE / "results.json"))
    ap.add_argument("--one", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--default-run", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--sweep", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(run_one(json.loads(args.one))))
        return 0
    if args.default_run:
        print(json.dumps(run_default_memory(args.default_run)))
        return 0
    if args.sweep:
        print(json.dumps(rao_sweep_timing(args.sweep)))
        return 0
    res = dict(machine=machine(), case=CASE, lambda_over_L=LOL, configurations=[],
               default_runs=[], rao_sweeps=[],
               started=time.strftime("%Y-%m-%d %H:%M:%S"))
    steps = 500 if args.quick else 2000
    for structure in args.structures.split(","):
        for radiation in ("convolution", "state_space"):
            for memory in (60.0, 200.0):
                cfg = dict(structure=structure, radiation=radiation, memory=memory, steps=steps)
                print(f"[bench] {cfg}", file=sys.stderr, flush=True)
                res["configurations"].append(_subprocess(["--one", json.dumps(cfg)]))
    for structure in args.structures.split(","):
        res["default_runs"].append(_subprocess(["--default-run", structure]))
    if not (args.quick or args.no_sweep):
        for which in ("sweeps.rao_sweep", "sweeps.rao_sweep state_space"):
            print(f"[bench] RAO sweep {which}", file=sys.stderr, flush=True)
            res["rao_sweeps"].append(_subprocess(["--sweep", which]))
    res["loadavg_end"] = list(os.getloadavg())
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=1))
    print(table(res))
    print(f"\nwrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

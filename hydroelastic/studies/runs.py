"""Regular-wave runs and RAO sweeps of a case: FMUs through the master, FD beside them.

This is the application layer behind ``hydroelastic run | rao | reference``:
it builds (or reuses) the case's FMUs, couples them with
:mod:`hydroelastic.coupling`, runs :func:`orchestrator.master.run`, fits the
steady amplitudes over whole periods (:mod:`orchestrator.fit`) and puts the
frequency-domain reference of the same model beside them.  The master itself
never sees any of the physics used here.
"""
from __future__ import annotations

import logging
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hydroelastic.case import basis_of
from hydroelastic.coupling import coupled_system
from orchestrator.fit import steady_amplitude
from orchestrator.master import MasterError, run as run_master
from orchestrator.system import Scheme

LOG = logging.getLogger(__name__)

#: default step: wave period / STEPS_PER_PERIOD (convergence table in docs/coupling.md)
STEPS_PER_PERIOD = 50
#: default run length in wave periods (after it the settle test decides)
PERIODS = 40


def prepare(case, structure: str, build_dir=None, force: bool = False,
            coarse: bool = False) -> dict:
    """Database and FMUs of a case for one structure (built once, then reused).

    ``coarse`` takes the coarse database variant (fewer frequencies; the one
    shipped for ``issc_6750teu``)."""
    from hydroelastic.build import build_structure_fmu
    from hydroelastic.case import resolve
    from hydroelastic.build import build_hydro_fmu
    from hydroelastic.hydrodynamics.database import load_database
    case = resolve(case)
    basis = basis_of(structure)
    db = load_database(case, basis, progress=False, coarse=coarse)
    out = Path(build_dir or Path("build") / case.name)
    return dict(case=case, database=db, basis=basis,
                structure_fmu=build_structure_fmu(case, structure, out, basis, db, force),
                hydro_fmu=build_hydro_fmu(case, basis, out, db, force))


@dataclass
class WaveRun:
    """One regular-wave co-simulation and its steady amplitudes."""

    case_name: str
    structure: str
    lambda_over_L: float
    omega: float
    step_size: float
    results: object                    # xarray Dataset of the master
    x_section: np.ndarray
    amplitudes: dict = field(default_factory=dict)   # name -> TD amplitude array
    reference: dict = field(default_factory=dict)    # name -> FD amplitude array
    settled: bool = True

    def error(self, name, j):
        return self.amplitudes[name][j] / self.reference[name][j] - 1


def _section_amplitudes(ds, prefix, n, t, omega):
    amps, settled = [], True
    for j in range(n):
        s = steady_amplitude(t, ds[f"structure.{prefix}[{j + 1}]"].values, omega)
        amps.append(s.amplitude)
        settled &= s.settled
    return np.array(amps), settled


def wave_system(case, structure: str, lambda_over_L: float, *, dt=None, periods=PERIODS,
                n_steps=None, scheme: Scheme | None = None, prepared=None,
                hydro_parameters=None, structure_parameters=None):
    """The coupled System of a regular head wave of length lambda_over_L * L.

    Returns ``(system, prepared, omega)``; ``n_steps`` (if given) overrides
    ``periods``.  :func:`wave_run` runs this system; ``hydroelastic.export``
    writes it for other simulators.
    """
    p = prepared or prepare(case, structure)
    case = p["case"]
    omega = case.wave_frequency(lambda_over_L)
    T = 2 * math.pi / omega
    h = T / STEPS_PER_PERIOD if dt is None else float(dt)
    if n_steps is None:
        n_steps = int(math.ceil(periods * T / h))
    hp = dict(wave_frequency=omega, wave_amplitude=case.wave_amplitude, ramp_time=3 * T)
    hp.update(hydro_parameters or {})
    system = coupled_system(p["structure_fmu"], p["hydro_fmu"], step_size=h,
                            stop_time=int(n_steps) * h, scheme=scheme, hydro_parameters=hp,
                            structure_parameters=structure_parameters,
                            name=f"{case.name}_{structure}")
    return system, p, omega


def steady_amplitudes(ds, n_sections: int, omega: float):
    """Steady amplitudes of M[j], V[j], heave (q[1]) and pitch (q[2]) of a run, and
    whether all of them passed the settle test."""
    t = ds["time"].values
    M, ok_m = _section_amplitudes(ds, "M", n_sections, t, omega)
    V, ok_v = _section_amplitudes(ds, "V", n_sections, t, omega)
    heave = steady_amplitude(t, ds["structure.q[1]"].values, omega)
    pitch = steady_amplitude(t, ds["structure.q[2]"].values, omega)
    return (dict(M=M, V=V, heave=np.array([heave.amplitude]), pitch=np.array([pitch.amplitude])),
            bool(ok_m and ok_v and heave.settled))


def wave_run(case, structure: str, lambda_over_L: float, *, dt=None, periods=PERIODS,
             scheme: Scheme | None = None, prepared=None, out_dir=None, progress=None,
             hydro_parameters=None, structure_parameters=None) -> WaveRun:
    """Regular head wave of length lambda_over_L * L, amplitude from the case."""
    from hydroelastic.frequency_domain import response
    system, p, omega = wave_system(case, structure, lambda_over_L, dt=dt, periods=periods,
                                   scheme=scheme, prepared=prepared,
                                   hydro_parameters=hydro_parameters,
                                   structure_parameters=structure_parameters)
    case = p["case"]
    h = system.step_size
    ds = run_master(system, progress=progress, out_dir=out_dir,
                    stem=f"{case.name}_{structure}_lol{lambda_over_L:.3f}")
    xs = np.asarray(case.x_sections)
    amplitudes, settled = steady_amplitudes(ds, len(xs), omega)
    fd = response(case, structure, p["database"], [omega])
    run = WaveRun(case.name, structure, lambda_over_L, omega, h, ds, xs,
                  amplitudes=amplitudes,
                  reference=dict(M=np.abs(fd["bending_moment"].values[0]),
                                 V=np.abs(fd["shear_force"].values[0]),
                                 heave=np.abs(fd["heave"].values),
                                 pitch=np.abs(fd["pitch"].values)),
                  settled=settled)
    if not run.settled:
        LOG.warning("%s %s lambda/L %.3f: amplitudes not settled after %d periods",
                    case.name, structure, lambda_over_L, periods)
    return run


def _rao_point(args):
    case, structure, lol, dt, periods = args
    r = wave_run(case, structure, lol, dt=dt, periods=periods)
    return dict(structure=structure, lambda_over_L=lol, omega=r.omega, step_size=r.step_size,
                settled=r.settled, amplitudes={k: v.tolist() for k, v in r.amplitudes.items()},
                reference={k: v.tolist() for k, v in r.reference.items()})


def rao_sweep(case, structures, lambdas, *, dt=None, periods=PERIODS, processes=2,
              progress=None) -> list:
    """RAO points (time domain and frequency domain) over lambda/L, in parallel processes."""
    from hydroelastic.case import resolve
    case = resolve(case)
    for s in structures:           # build once, before the workers start
        prepare(case, s)
    jobs = [(case, s, float(l), dt, periods) for s in structures for l in lambdas]
    rows = []
    if processes > 1:
        with ProcessPoolExecutor(max_workers=processes) as ex:
            for row in ex.map(_rao_point, jobs):
                rows.append(row)
                if progress:
                    progress(len(rows) / len(jobs))
    else:
        for job in jobs:
            rows.append(_rao_point(job))
            if progress:
                progress(len(rows) / len(jobs))
    return rows


def rao_table(case, rows) -> list[dict]:
    """Rows of rao.csv: lambda_over_L, omega, heave, pitch, M_nd@x/L, V_nd@x/L (+ _fd)."""
    sc = case.scales()
    k_of = lambda om: om**2 / case.g
    table = []
    for r in rows:
        d = dict(structure=r["structure"], lambda_over_L=r["lambda_over_L"], omega=r["omega"],
                 step_size=r["step_size"], settled=r["settled"])
        for src, suffix in ((r["amplitudes"], ""), (r["reference"], "_fd")):
            d["heave" + suffix] = src["heave"][0] / case.wave_amplitude
            d["pitch" + suffix] = src["pitch"][0] / (case.wave_amplitude * k_of(r["omega"]))
        for j, x in enumerate(case.x_sections):
            tag = f"{x / case.length:.3f}"
            d[f"M_nd@{tag}"] = r["amplitudes"]["M"][j] / sc["M"]
            d[f"M_nd@{tag}_fd"] = r["reference"]["M"][j] / sc["M"]
        for j, x in enumerate(case.x_sections):
            tag = f"{x / case.length:.3f}"
            d[f"V_nd@{tag}"] = r["amplitudes"]["V"][j] / sc["V"]
            d[f"V_nd@{tag}_fd"] = r["reference"]["V"][j] / sc["V"]
        table.append(d)
    return table


SCHEMES = {
    "jacobi": lambda ext: Scheme(kind="jacobi", order=["hydro", "structure"], extrapolation=ext),
    "gauss-seidel": lambda ext: Scheme(kind="gauss-seidel", order=["hydro", "structure"],
                                       extrapolation=ext),
    "gauss-seidel-reverse": lambda ext: Scheme(kind="gauss-seidel", order=["structure", "hydro"],
                                               extrapolation=ext),
    "iterative": lambda ext: Scheme(kind="iterative", order=["hydro", "structure"],
                                    extrapolation="linear", relaxation="aitken",
                                    iteration="gauss-seidel", tolerance=1e-8,
                                    max_iterations=30),
}


def convergence_table(case, structure="modal", lambda_over_L=1.0,
                      steps_per_period=(10, 20, 40, 80), schemes=tuple(SCHEMES),
                      extrapolation="linear", periods=PERIODS) -> list[dict]:
    """Midship VBM error against the frequency domain, per scheme and step, with the
    observed order log2(e(h) / e(h/2))."""
    from hydroelastic.case import resolve
    case = resolve(case)
    p = prepare(case, structure)
    omega = case.wave_frequency(lambda_over_L)
    T = 2 * math.pi / omega
    j = case.midship_section
    rows = []
    for name in schemes:
        prev = None
        for n in steps_per_period:
            try:
                r = wave_run(case, structure, lambda_over_L, dt=T / n, periods=periods,
                             prepared=p, scheme=SCHEMES[name](extrapolation))
            except MasterError as exc:
                LOG.warning("%s at T/%d: %s", name, n, str(exc).splitlines()[0])
                rows.append(dict(scheme=name, steps_per_period=n, dt=T / n, error=math.inf,
                                 order=float("nan"), mean_iterations=float("nan"),
                                 failure=str(exc).splitlines()[0]))
                prev = None
                continue
            err = abs(r.error("M", j))
            iters = r.results["iterations"].values if "iterations" in r.results else None
            rows.append(dict(scheme=name, steps_per_period=n, dt=T / n, error=err,
                             order=math.log2(prev / err) if prev else float("nan"),
                             mean_iterations=float(np.mean(iters)) if iters is not None
                             else float("nan"), failure=""))
            prev = err
    return rows

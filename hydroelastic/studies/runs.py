"""Regular-wave runs of a case: FMUs through the master, the FD reference beside them.

This is the application layer behind ``hydroelastic run``: it prepares the
case's FMUs (:func:`~hydroelastic.studies.prepare.prepare`), couples them with
:mod:`hydroelastic.coupling`, runs :func:`orchestrator.master.run`, fits the
steady amplitudes over whole periods (:mod:`orchestrator.fit`) and puts the
frequency-domain reference of the same model beside them.  The master itself
never sees any of the physics used here.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

from ..coupling import coupled_system
from ..frequency_domain import response
from ..schemes import scheme as named_scheme, scheme_name
from .checks import check_run
from .prepare import prepare
from orchestrator.fit import steady_amplitude
from orchestrator.master import run as run_master
from orchestrator.system import Scheme

LOG = logging.getLogger(__name__)

#: default step: wave period / STEPS_PER_PERIOD (convergence table in docs/coupling.md)
STEPS_PER_PERIOD = 50
#: default run length in wave periods (after it the settle test decides)
PERIODS = 40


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
                n_steps=None, scheme: Scheme | str | None = None, prepared=None,
                hydro_parameters=None, structure_parameters=None):
    """The coupled System of a regular head wave of length lambda_over_L * L.

    Returns ``(system, prepared, omega)``; ``n_steps`` (if given) overrides
    ``periods``.  :func:`wave_run` runs this system; ``hydroelastic.export``
    writes it for other simulators.
    """
    p = prepared or prepare(case, structure)
    case = p.case
    omega = case.wave_frequency(lambda_over_L)
    T = 2 * math.pi / omega
    h = T / STEPS_PER_PERIOD if dt is None else float(dt)
    if n_steps is None:
        n_steps = int(math.ceil(periods * T / h))
    hp = dict(wave_frequency=omega, wave_amplitude=case.wave_amplitude, ramp_time=3 * T)
    hp.update(hydro_parameters or {})
    system = coupled_system(p.structure_fmu, p.hydro_fmu, step_size=h,
                            stop_time=int(n_steps) * h, scheme=named_scheme(scheme),
                            hydro_parameters=hp,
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
             scheme: Scheme | str | None = None, prepared=None, out_dir=None, progress=None,
             hydro_parameters=None, structure_parameters=None) -> WaveRun:
    """Regular head wave of length lambda_over_L * L, amplitude from the case."""
    p = prepared or prepare(case, structure)
    omega = p.case.wave_frequency(lambda_over_L)
    check_run(p.case, structure, p.database, [omega], dt, periods,
              scheme_name(named_scheme(scheme)))
    system, p, omega = wave_system(case, structure, lambda_over_L, dt=dt, periods=periods,
                                   scheme=scheme, prepared=p,
                                   hydro_parameters=hydro_parameters,
                                   structure_parameters=structure_parameters)
    case = p.case
    h = system.step_size
    ds = run_master(system, progress=progress, out_dir=out_dir,
                    stem=f"{case.name}_{structure}_lol{lambda_over_L:.3f}")
    xs = np.asarray(case.x_sections)
    amplitudes, settled = steady_amplitudes(ds, len(xs), omega)
    fd = response(case, structure, p.database, [omega])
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

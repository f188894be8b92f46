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
from ..results import run_dataset, write_run
from ..schemes import scheme as named_scheme, scheme_name
from .checks import check_run
from .prepare import prepare
from orchestrator.fit import steady_amplitude
from orchestrator.master import MasterError, run as run_master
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
    phases: dict = field(default_factory=dict)       # name -> TD phase (deg, vs the crest)
    reference_phases: dict = field(default_factory=dict)   # name -> FD phase (deg)
    dataset: object = None             # the self-describing Dataset (hydroelastic.results)

    def error(self, name, j):
        return self.amplitudes[name][j] / self.reference[name][j] - 1


def _fit(t, y, omega):
    s = steady_amplitude(t, y, omega)
    return s.amplitude, math.degrees(s.last.phase), s.settled


def _fits(t, Y, omega):
    """Amplitudes, phases (deg) and settle flags of the columns of Y (n_t, n)."""
    a, p, ok = zip(*(_fit(t, Y[:, j], omega) for j in range(Y.shape[1])))
    return np.array(a), np.array(p), all(ok)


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


def steady_amplitudes(ds, case, basis: str, omega: float):
    """Steady amplitudes and phases (deg, relative to the wave crest at midship) of M[j],
    V[j], the deflection at the sections, heave (q[1]) and pitch (q[2]) of a run, and
    whether the section loads and the heave passed the settle test.

    Returns ``(amplitudes, phases, settled)``, dicts of arrays keyed M, V, w, heave, pitch.
    """
    from ..results import recorded_deflection
    t = ds["time"].values
    n = len(case.x_sections)
    amps, phases, ok = {}, {}, True
    for key in ("M", "V"):
        Y = np.stack([ds[f"structure.{key}[{j + 1}]"].values for j in range(n)], axis=1)
        amps[key], phases[key], settled = _fits(t, Y, omega)
        ok &= settled
    amps["w"], phases["w"], _ = _fits(t, recorded_deflection(ds, case, basis), omega)
    for key, q in (("heave", 1), ("pitch", 2)):
        a, p, settled = _fit(t, ds[f"structure.q[{q}]"].values, omega)
        amps[key], phases[key] = np.array([a]), np.array([p])
        if key == "heave":
            ok &= settled
    return amps, phases, bool(ok)


def reference_amplitudes(fd, case, basis: str, k: int = 0):
    """Amplitudes and phases of the frequency-domain response at its k-th frequency, with
    the same keys as :func:`steady_amplitudes`."""
    from ..results import phase_deg, section_basis
    X = dict(M=fd["bending_moment"].values[k], V=fd["shear_force"].values[k],
             w=fd["w"].values[k] @ section_basis(case, basis),
             heave=np.atleast_1d(fd["heave"].values[k]),
             pitch=np.atleast_1d(fd["pitch"].values[k]))
    return ({key: np.abs(v) for key, v in X.items()},
            {key: phase_deg(v) for key, v in X.items()})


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
    stem = f"{case.name}_{structure}_lol{lambda_over_L:.3f}"
    try:
        ds = run_master(system, progress=progress)
    except (MasterError, KeyboardInterrupt) as err:    # keep the record of what ran
        if out_dir is not None and getattr(err, "results", None) is not None:
            status = "interrupted" if isinstance(err, KeyboardInterrupt) else \
                f"failed: {str(err).splitlines()[0]}"
            write_run(run_dataset(case, err.results, p, system, status=status), out_dir, stem)
        raise
    xs = np.asarray(case.x_sections)
    amplitudes, phases, settled = steady_amplitudes(ds, case, p.basis, omega)
    fd = response(case, structure, p.database, [omega])
    reference, reference_phases = reference_amplitudes(fd, case, p.basis)
    run = WaveRun(case.name, structure, lambda_over_L, omega, h, ds, xs,
                  amplitudes=amplitudes, reference=reference, settled=settled,
                  phases=phases, reference_phases=reference_phases)
    run.dataset = run_dataset(case, ds, p, system, run)
    if out_dir is not None:
        write_run(run.dataset, out_dir, stem)
    if not run.settled:
        LOG.warning("%s %s lambda/L %.3f: amplitudes not settled after %d periods",
                    case.name, structure, lambda_over_L, periods)
    return run

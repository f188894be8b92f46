"""FMI adapter of the hydrodynamic model: the Hydro FMU (Cummins equation, waves).

Variables (table :data:`fmus.variables.HYDRO`, listed in
``docs/fmu-variables.md``): inputs ``v[i]`` (and ``w[i]``, ``a[i]`` used by
the hydro-side variant); outputs ``F[i]`` (total), ``F_exc[i]``, ``F_rad[i]``
and ``eta`` (incident wave at midship).  The velocity set before
``doStep(t, h)`` is held over the step (zero-order hold): a master should give
the step mean (or its best estimate) for second-order accuracy
(``docs/conventions.md``, Coupling and input semantics).  The database
is baked into the resources (``data.npz``) at build time, with the state-space
realisation of the IRF (``ss_A``, ``ss_B``, ``ss_C``) when the database has
one; ``radiation_model = 1`` selects it (without it the FMU realises the IRF
when initialisation ends, which takes seconds to a minute).  The model's clock
starts at the ``startTime`` of ``fmi2SetupExperiment`` (the waves are taken at
absolute times) and a ``doStep`` whose communication point is not the FMU's
time is refused (:mod:`fmus.fmu_support`); no parameter is tunable.
"""
from __future__ import annotations

import numpy as np

from ..fmu_support import HydroelasticSlave, ModelError, check_finite
from ..variables import HYDRO
from .coefficients import HydroCoefficients
from .radiation import HydroModel
from .waves import irregular_wave, regular_wave

WAVE_KINDS = {0: "regular", 1: "jonswap", 2: "pm"}
RADIATION_MODELS = {0: "convolution", 1: "state_space"}


class HydroSlave(HydroelasticSlave):
    """Radiation memory (IRF convolution or state space) + wave excitation from a Capytaine
    database."""

    description = ("Linear potential-flow hydrodynamics (Cummins equation): radiation "
                   "memory by IRF convolution and wave excitation from a Capytaine database")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        cfg = self.config
        if not cfg:
            raise ModelError("Hydro FMU resources hold no config.json; build it with "
                             "build_fmus.py")
        self.n = len(cfg["dof_names"])
        self.model = None
        self.register_table(HYDRO, dict(n=self.n))

    def initialise(self):
        cfg = self.config
        coefficients = HydroCoefficients.from_arrays(cfg["dof_names"], self.data,
                                                     cfg.get("state_space"))
        t_irf = float(self.data["time"][-1])
        # the parameters' ranges are checked before (check_parameters, from the table)
        if self.memory_time > t_irf + 1e-9:
            raise ModelError(f"parameter memory_time = {self.memory_time} s exceeds the IRF "
                             f"length of the database ({t_irf} s)")
        radiation = RADIATION_MODELS[int(self.radiation_model)]
        kind = WAVE_KINDS[int(self.wave_kind)]
        try:
            if kind == "regular":
                wave = regular_wave(self.wave_amplitude, self.wave_frequency, self.wave_heading,
                                    self.wave_phase, self.ramp_time)
            else:
                wave = irregular_wave(self.Hs, self.Tp, duration=self.wave_duration,
                                      seed=int(self.seed), spectrum=kind, gamma=self.gamma,
                                      heading=self.wave_heading, ramp_time=self.ramp_time)
            self.model = HydroModel(coefficients, wave, memory_time=self.memory_time,
                                    hydro_side=bool(self.hydro_side), radiation=radiation,
                                    start_time=self._start_time)
        except ValueError as err:
            raise ModelError(str(err)) from err
        if self.hydro_side:
            self.model.A_inf = self.added_mass_scale * self.model.A_inf
        self._publish(self.model.outputs())

    def step(self, current_time, step_size):
        if self.model is None:
            raise ModelError("doStep before initialisation ended")
        v = check_finite("v", self.v)
        w = check_finite("w", self.w) if self.hydro_side else None
        a = check_finite("a", self.a) if self.hydro_side else None
        self._publish(self.model.step(v, step_size, w, a))

    def _publish(self, out):
        for name in ("F", "F_exc", "F_rad"):
            vals = out[name]
            if not np.all(np.isfinite(vals)):
                raise ModelError(f"output {name} became non-finite")
            getattr(self, name)[:] = vals
        self.eta = float(out["eta"])

    def core_state(self):
        if self.model is None:
            return None
        return dict(model=self.model.get_state(),
                    out={k: getattr(self, k).copy() for k in ("F", "F_exc", "F_rad")},
                    eta=self.eta)

    def set_core_state(self, state):
        if state is None or self.model is None:
            return
        self.model.set_state(state["model"])
        for k, v in state["out"].items():
            getattr(self, k)[:] = v
        self.eta = state["eta"]

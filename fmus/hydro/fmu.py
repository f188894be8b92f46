"""FMI adapter of the hydrodynamic model: the Hydro FMU (Cummins equation, waves).

Variables (SPEC section 6): inputs ``v[i]`` (and ``w[i]``, ``a[i]`` used by
the hydro-side variant); outputs ``F[i]`` (total), ``F_exc[i]``, ``F_rad[i]``
and ``eta`` (incident wave at midship).  The velocity set before
``doStep(t, h)`` is held over the step (zero-order hold): a master should give
the step mean (or its best estimate) for second-order accuracy.  The database
is baked into the resources (``data.npz``) at build time, with the state-space
realisation of the IRF (``ss_A``, ``ss_B``, ``ss_C``) when the database has
one; ``radiation_model = 1`` selects it (without it the FMU realises the IRF
when initialisation ends, which takes seconds to a minute).
"""
from __future__ import annotations

import math

import numpy as np
from pythonfmu.enums import Fmi2Causality
from pythonfmu.variables import Boolean, Integer, Real

from ..fmu_support import FMUError, HydroelasticSlave, check_finite
from .coefficients import HydroCoefficients
from .radiation import HydroModel
from .waves import irregular_wave, regular_wave

IN, OUT, PAR = Fmi2Causality.input, Fmi2Causality.output, Fmi2Causality.parameter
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
            raise FMUError("Hydro FMU resources hold no config.json; build it with build_fmus.py")
        self.n = len(cfg["dof_names"])
        for name in ("v", "w", "a", "F", "F_exc", "F_rad"):
            setattr(self, name, np.zeros(self.n))
        self.eta = 0.0
        self.wave_kind = 0
        self.wave_amplitude = float(cfg["wave_amplitude"])
        self.wave_frequency = float(cfg["wave_frequency"])
        self.wave_heading = float(cfg["wave_heading"])
        self.wave_phase = 0.0
        self.Hs = 2.0
        self.Tp = 10.0
        self.gamma = 3.3
        self.seed = 0
        self.wave_duration = 10800.0
        self.ramp_time = float(cfg["ramp_time"])
        self.memory_time = float(cfg["memory_time"])
        self.hydro_side = False
        self.added_mass_scale = 1.0
        self.radiation_model = 0
        self.model = None
        fu, wu = cfg["dof_force_units"], cfg["dof_units"]
        self.register_array("v", "v", self.n, IN, units=[u + "/s" for u in wu],
                            description="interface velocity of dof {i}")
        self.register_array("w", "w", self.n, IN, units=wu,
                            description="interface displacement of dof {i} (hydro-side variant)")
        self.register_array("a", "a", self.n, IN, units=[u + "/s2" for u in wu],
                            description="interface acceleration of dof {i} (hydro-side variant)")
        self.register_array("F", "F", self.n, OUT, units=fu,
                            description="total hydrodynamic force on dof {i} (F_exc + F_rad)")
        self.register_array("F_exc", "F_exc", self.n, OUT, units=fu,
                            description="wave excitation (Froude-Krylov + diffraction), dof {i}")
        self.register_array("F_rad", "F_rad", self.n, OUT, units=fu,
                            description="radiation force on dof {i}: memory (- A_inf a - C w "
                                        "when hydro_side)")
        self.register_scalar("eta", Real, OUT, "m", "incident wave elevation at midship")
        for name, kind, unit, desc in (
                ("wave_kind", Integer, None, "0 regular, 1 JONSWAP, 2 Pierson-Moskowitz"),
                ("wave_amplitude", Real, "m", "regular wave amplitude"),
                ("wave_frequency", Real, "rad/s", "regular wave frequency"),
                ("wave_heading", Real, "rad", "wave heading (pi = head seas)"),
                ("wave_phase", Real, "rad", "regular wave phase at midship"),
                ("Hs", Real, "m", "significant wave height (irregular)"),
                ("Tp", Real, "s", "peak period (irregular)"),
                ("gamma", Real, "1", "JONSWAP peak enhancement"),
                ("seed", Integer, None, "random seed of the irregular phases"),
                ("wave_duration", Real, "s", "irregular: run length, sets the frequency "
                                             "resolution (no repetition before it)"),
                ("ramp_time", Real, "s", "half-cosine start ramp of the waves"),
                ("memory_time", Real, "s", "radiation memory (at most the IRF length)"),
                ("hydro_side", Boolean, None, "A_inf and C on the hydro side (uses w, a)"),
                ("added_mass_scale", Real, "1", "factor on the hydro-side A_inf"),
                ("radiation_model", Integer, None, "radiation memory: 0 IRF convolution, "
                                                   "1 state-space realisation (cost per step "
                                                   "independent of memory_time)")):
            self.register_scalar(name, kind, PAR, unit, desc)

    def initialise(self):
        cfg = self.config
        coefficients = HydroCoefficients.from_arrays(cfg["dof_names"], self.data,
                                                     cfg.get("state_space"))
        t_irf = float(self.data["time"][-1])
        if not (self.memory_time > 0 and math.isfinite(self.memory_time)):
            raise FMUError(f"parameter memory_time = {self.memory_time} s must be > 0")
        if self.memory_time > t_irf + 1e-9:
            raise FMUError(f"parameter memory_time = {self.memory_time} s exceeds the IRF "
                           f"length of the database ({t_irf} s)")
        if not (self.ramp_time >= 0 and math.isfinite(self.ramp_time)):
            raise FMUError(f"parameter ramp_time = {self.ramp_time} s must be >= 0")
        if not self.added_mass_scale >= 0:
            raise FMUError(f"parameter added_mass_scale = {self.added_mass_scale} must be >= 0")
        radiation = RADIATION_MODELS.get(int(self.radiation_model))
        if radiation is None:
            raise FMUError(f"parameter radiation_model = {self.radiation_model}; allowed 0 "
                           f"(IRF convolution), 1 (state space)")
        kind = WAVE_KINDS.get(int(self.wave_kind))
        if kind is None:
            raise FMUError(f"parameter wave_kind = {self.wave_kind}; allowed 0 (regular), "
                           f"1 (JONSWAP), 2 (Pierson-Moskowitz)")
        try:
            if kind == "regular":
                wave = regular_wave(self.wave_amplitude, self.wave_frequency, self.wave_heading,
                                    self.wave_phase, self.ramp_time)
            else:
                wave = irregular_wave(self.Hs, self.Tp, duration=self.wave_duration,
                                      seed=int(self.seed), spectrum=kind, gamma=self.gamma,
                                      heading=self.wave_heading, ramp_time=self.ramp_time)
            self.model = HydroModel(coefficients, wave, memory_time=self.memory_time,
                                    hydro_side=bool(self.hydro_side), radiation=radiation)
        except ValueError as err:
            raise FMUError(str(err)) from err
        if self.hydro_side:
            self.model.A_inf = self.added_mass_scale * self.model.A_inf
        self._publish(self.model.outputs())

    def step(self, current_time, step_size):
        if self.model is None:
            raise FMUError("doStep before initialisation ended")
        v = check_finite("v", self.v)
        w = check_finite("w", self.w) if self.hydro_side else None
        a = check_finite("a", self.a) if self.hydro_side else None
        self._publish(self.model.step(v, step_size, w, a))

    def _publish(self, out):
        for name in ("F", "F_exc", "F_rad"):
            vals = out[name]
            if not np.all(np.isfinite(vals)):
                raise FMUError(f"output {name} became non-finite")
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

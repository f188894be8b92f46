"""FMI adapters of the structural models: the StructureModal and StructureFEM FMUs.

Variables (SPEC section 6): inputs ``F[i]``; outputs ``v[i]``, ``w[i]``,
``a[i]`` per interface dof, ``M[j]``, ``V[j]`` per output section, ``q[k]``
modal amplitudes (heave, pitch, elastic modes).  Parameters are read when
initialisation ends; the core is (re)built then.  Inputs are held constant
over each communication step (zero-order hold).
"""
from __future__ import annotations

import math

import numpy as np
from pythonfmu.enums import Fmi2Causality, Fmi2Variability
from pythonfmu.variables import Boolean, Integer, Real

from ..fmu_support import FMUError, HydroelasticSlave
from .basis import dof_units
from .beam import beam_from_dict
from .models import build_structure

IN, OUT, PAR = Fmi2Causality.input, Fmi2Causality.output, Fmi2Causality.parameter
CALC = Fmi2Causality.calculatedParameter


class _StructureSlave(HydroelasticSlave):
    kind = "modal"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        cfg = self.config or _placeholder_config(self.kind)
        self.n = len(cfg["dof_names"])
        self.n_sections = len(cfg["x_sections"])
        self.n_modes = 2 + int(cfg["n_elastic_modes_output"])
        self.F = np.zeros(self.n)
        self.v = np.zeros(self.n)
        self.w = np.zeros(self.n)
        self.a = np.zeros(self.n)
        self.M = np.zeros(self.n_sections)
        self.V = np.zeros(self.n_sections)
        self.q = np.zeros(self.n_modes)
        self.x_section = np.array(cfg["x_sections"], dtype=float)
        self.q_start = np.zeros(self.n_modes)
        self.x_dof = np.array(cfg.get("x_dof", [math.nan] * self.n), dtype=float)
        self.damping_ratio = float(cfg["damping_ratio"])
        self.mass_scale = 1.0
        self.stiffness_scale = 1.0
        self.added_mass_scale = 1.0
        self.added_mass_on_structure = True
        self.hydrostatics_on_structure = True
        self.deflection_limit = 1.0e3
        self.force_interpolation = 0
        self.F_previous = np.zeros(self.n)
        self.core = None
        units_F = cfg["dof_force_units"]
        units_w = cfg["dof_units"]
        names = cfg["dof_names"]
        self.register_array("F", "F", self.n, IN, units=units_F,
                            description="interface force on dof {i} (consistent nodal force "
                                        "or generalised force)")
        self.register_array("v", "v", self.n, OUT, units=[u + "/s" for u in units_w],
                            description="interface velocity of dof {i}")
        self.register_array("w", "w", self.n, OUT, units=units_w,
                            description="interface displacement of dof {i}")
        self.register_array("a", "a", self.n, OUT, units=[u + "/s2" for u in units_w],
                            description="interface acceleration of dof {i}")
        self.register_array("M", "M", self.n_sections, OUT, unit="N.m",
                            description="vertical bending moment at x_section[{i}] (sagging +)")
        self.register_array("V", "V", self.n_sections, OUT, unit="N",
                            description="vertical shear force at x_section[{i}] (V = dM/dx)")
        self.register_array("q", "q", self.n_modes, OUT,
                            units=dof_units("modal", self.n_modes)[0],
                            description="modal amplitude {i} (1 heave, 2 pitch, 3.. elastic)")
        self.register_array("x_section", "x_section", self.n_sections, PAR, unit="m",
                            description="x of output section {i}, from the aft end / AP")
        self.register_array("q_start", "q_start", self.n_modes, PAR,
                            units=dof_units("modal", self.n_modes)[0],
                            description="initial amplitude of dry mode {i} (free-vibration start)")
        if cfg["basis"] == "stations":
            self.register_array("x_dof", "x_dof", self.n, CALC, unit="m",
                                variability=Fmi2Variability.fixed,
                                description="x of interface station {i}")
        for name, unit, desc in (
                ("damping_ratio", "1", "modal damping ratio of the elastic wet modes"),
                ("mass_scale", "1", "factor on the structural mass m(x)"),
                ("stiffness_scale", "1", "factor on the bending stiffness EI(x)"),
                ("added_mass_scale", "1", "factor on the structure-side A_inf"),
                ("deflection_limit", "m", "error if any |w| exceeds this (divergence guard)")):
            self.register_scalar(name, Real, PAR, unit, desc)
        self.register_scalar("force_interpolation", Integer, PAR,
                             description="0: F held over the step (FMI zero-order hold); "
                                         "1: F is the value at the step end, the load ramps "
                                         "linearly from the previous one (exact Duhamel)")
        self.register_scalar("added_mass_on_structure", Boolean, PAR,
                             description="A_inf on the structure side (stable coupling)")
        self.register_scalar("hydrostatics_on_structure", Boolean, PAR,
                             description="hydrostatic restoring rho g b(x) on the structure side")

    # --- life cycle ----------------------------------------------------------
    def _options(self):
        return {}

    def initialise(self):
        cfg = self.config
        for name in ("damping_ratio", "mass_scale", "stiffness_scale", "added_mass_scale",
                     "deflection_limit"):
            val = float(getattr(self, name))
            if not math.isfinite(val):
                raise FMUError(f"parameter {name} = {val} must be finite")
        if not 0 <= self.damping_ratio < 1:
            raise FMUError(f"parameter damping_ratio = {self.damping_ratio} must be in [0, 1)")
        if not self.mass_scale > 0:
            raise FMUError(f"parameter mass_scale = {self.mass_scale} must be > 0 "
                           f"(it multiplies the mass per length; negative or zero mass)")
        if not self.stiffness_scale > 0:
            raise FMUError(f"parameter stiffness_scale = {self.stiffness_scale} must be > 0 "
                           f"(it multiplies EI; EI <= 0 is not a beam)")
        if not self.added_mass_scale >= 0:
            raise FMUError(f"parameter added_mass_scale = {self.added_mass_scale} must be >= 0")
        if self.force_interpolation not in (0, 1):
            raise FMUError(f"parameter force_interpolation = {self.force_interpolation}; "
                           f"allowed 0 (hold) or 1 (linear ramp to the value set)")
        if not self.deflection_limit > 0:
            raise FMUError(f"parameter deflection_limit = {self.deflection_limit} m must be > 0")
        ref = beam_from_dict(cfg["beam"])
        beam = beam_from_dict(cfg["beam"], self.mass_scale, self.stiffness_scale)
        A_inf = None
        if self.added_mass_on_structure and "added_mass_inf" in self.data:
            A_inf = self.added_mass_scale * self.data["added_mass_inf"]
        try:
            self.core = build_structure(
                beam, cfg["kind"], basis=cfg["basis"], n_elastic_modes=cfg["n_elastic_modes"],
                n_elements=cfg["n_elements"], x_sections=self.x_section,
                damping_ratio=self.damping_ratio, added_mass_inf=A_inf,
                hydrostatics=bool(self.hydrostatics_on_structure), reference_beam=ref,
                **self._options())
        except ValueError as err:
            raise FMUError(str(err)) from err
        self.core.set_force(self.F)
        self.F_previous = self.F.copy()
        if np.any(self.q_start != 0):
            if not np.all(np.isfinite(self.q_start)):
                raise FMUError(f"parameter q_start = {self.q_start.tolist()} must be finite")
            self.core.set_initial_modal(self.q_start)
        self._publish()

    def step(self, current_time, step_size):
        if self.core is None:
            raise FMUError("doStep before initialisation ended")
        if self.force_interpolation == 1:
            self.core.step(self.F_previous, step_size, F_end=self.F)
        else:
            self.core.step(self.F, step_size)
        self.F_previous = self.F.copy()
        self._publish()
        worst = float(np.max(np.abs(self.w))) if self.n else 0.0
        if not worst <= self.deflection_limit:
            raise FMUError(f"deflection |w| = {worst:.6g} m exceeds deflection_limit = "
                           f"{self.deflection_limit} m at t = {current_time + step_size:.6g} s")

    def _publish(self):
        out = self.core.outputs()
        for name in ("v", "w", "a", "M", "V"):
            getattr(self, name)[:] = out[name]
        self.q[:] = out["q"][: self.n_modes]
        for name in ("v", "w", "a", "M", "V", "q"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise FMUError(f"output {name} became non-finite")

    def core_state(self):
        if self.core is None:
            return None
        return dict(core=self.core.get_state(), F_previous=self.F_previous.copy(),
                    out={k: getattr(self, k).copy() for k in ("v", "w", "a", "M", "V", "q")})

    def set_core_state(self, state):
        if state is None or self.core is None:
            return
        self.core.set_state(state["core"])
        self.F_previous = state["F_previous"].copy()
        for k, v in state["out"].items():
            getattr(self, k)[:] = v


class StructureModalSlave(_StructureSlave):
    """Modal beam: analytic (or FE) free-free modes, exact Duhamel per wet mode."""

    kind = "modal"
    description = ("Free-free Euler-Bernoulli beam, modal superposition with exact "
                   "Duhamel integration of the wet modes (paper's IRF method)")


class StructureFEMSlave(_StructureSlave):
    """Hermite FE beam with Newmark integration and Rayleigh-type damping."""

    kind = "fem"
    description = ("Free-free Euler-Bernoulli beam, Hermite finite elements, Newmark "
                   "integration (paper's TD method)")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.newmark_alpha = 0.25
        self.newmark_delta = 0.5
        self.register_scalar("newmark_alpha", Real, PAR, "1",
                             "Newmark alpha (0.25: average acceleration)")
        self.register_scalar("newmark_delta", Real, PAR, "1",
                             "Newmark delta (0.5: no numerical damping)")

    def _options(self):
        return dict(newmark_alpha=float(self.newmark_alpha),
                    newmark_delta=float(self.newmark_delta))


def _placeholder_config(kind):
    raise FMUError(f"structure FMU ({kind}) resources hold no config.json; build it with "
                   f"build_fmus.py")

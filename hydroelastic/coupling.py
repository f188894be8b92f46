"""The hydroelastic system: a structure FMU and a Hydro FMU (and a Slamming FMU), wired by
variable names.

Knows only FMUs and their variables (read from the modelDescription):
structure ``v[i]`` -> hydro ``v[i]`` and hydro ``F[i]`` -> structure ``F[i]``,
plus ``w[i]`` and ``a[i]`` for the hydro-side variant (A_inf and C in the
Hydro FMU), and ``w[i]`` for the nonlinear Froude-Krylov model (the Hydro FMU
integrates the incident-wave and hydrostatic pressure over the hull placed at
w: docs/nonlinear-loads.md; the structure then carries no hydrostatic
restoring, the Hydro FMU the hydrostatics and the weight, and it takes w and a
as step means like v, ``step_means`` set from the scheme).

Default coupling (measured in docs/coupling.md): the structure integrates its
force as a linear ramp to the value set (``force_interpolation = 1``) and
the master gives it the linearly extrapolated force at the step end
(``input_mode = "end"``); the Hydro FMU holds the velocity over the step and
gets its step mean.  With held structural forces the sampling harmonics
2 pi / h +- omega excite lightly damped elastic modes (-5.8 % on the VSF at
lambda/L = 2, dt = T/50 for the modal beam, against -0.007 % with the ramp).
"""
from __future__ import annotations

import dataclasses

from orchestrator.hosting import model_description

from orchestrator.system import Component, Scheme, System, connect_arrays


#: the signals a run records unless told (with slamming: + slamming.F[*])
DEFAULT_RECORD = ["structure.M[*]", "structure.V[*]", "structure.w[*]", "structure.q[*]",
                  "hydro.eta", "hydro.F_exc[*]"]
#: the Hydro FMU's parameters of the incident wave, shared with a Slamming FMU
WAVE_PARAMETERS = ("wave_kind", "wave_amplitude", "wave_frequency", "wave_heading",
                   "wave_phase", "Hs", "Tp", "gamma", "seed", "wave_duration", "ramp_time")


def array_size(fmu_path, name: str) -> int:
    """Number of ``name[i]`` variables of an FMU."""
    md = model_description(fmu_path)
    return sum(1 for v in md.modelVariables if v.name.startswith(name + "["))


def froude_krylov_interval(value) -> int:
    """The Hydro FMU's ``froude_krylov_every`` from n (an integer 1 to 1000) or "auto" (0:
    the FMU evaluates the wetted-hull loads about T / 50 apart, docs/nonlinear-loads.md);
    anything else is refused in one line."""
    if isinstance(value, str) and value.strip().lower() == "auto":
        return 0
    try:
        n = int(value)
        ok = n == float(value) and 1 <= n <= 1000 and not isinstance(value, bool)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"froude_krylov_every = {value!r}: allowed are auto or an integer "
                         "1 to 1000 (the wetted-hull loads evaluated at every n-th step)")
    return n


def step_means(scheme: Scheme) -> int:
    """The Hydro FMU's ``step_means`` for a scheme: 1 (interpolated between the step's ends)
    when the Hydro FMU gets the fresh structure outputs (iterative schemes, Gauss-Seidel
    with the structure first), else 0 (extrapolated from the past steps)."""
    if scheme.kind == "iterative":
        return 1
    if scheme.kind == "gauss-seidel" and list(scheme.order).index("hydro") > 0:
        return 1
    return 0


def coupled_system(structure_fmu, hydro_fmu, *, step_size: float, stop_time: float,
                   scheme: Scheme | None = None, hydro_side: bool = False,
                   froude_krylov: bool = False,
                   structure_parameters: dict | None = None,
                   hydro_parameters: dict | None = None, record=None,
                   record_every: int = 1, name: str = "hydroelastic",
                   slamming_fmu=None, slamming_parameters: dict | None = None) -> System:
    """The structure + hydro System for the master.

    Parameters
    ----------
    structure_fmu, hydro_fmu : path
    step_size, stop_time : float
        s.
    scheme : Scheme, optional
        Default: Gauss-Seidel hydro then structure, linear extrapolation.
    hydro_side : bool
        A_inf and C in the Hydro FMU (the added-mass instability experiment):
        the structure then carries neither.
    froude_krylov : bool
        The Hydro FMU's nonlinear Froude-Krylov and hydrostatic loads
        (``froude_krylov = 1``; an FMU built with the hull panels): structure
        ``w``, ``a`` -> hydro ``w``, ``a``, ``hydrostatics_on_structure = false``,
        ``weight_in_force = true`` (the Hydro FMU's F holds the weight).
    structure_parameters, hydro_parameters : dict
        FMU parameter values (override the defaults set here).
    record : list of str, optional
        Signals ("component.variable", globs allowed).
    slamming_fmu : path, optional
        A third unit with the Slamming FMU's ports (docs/slamming.md): structure ``w``,
        ``v`` -> slamming ``w``, ``v``; slamming ``F`` -> structure ``F_slam``.  It gets
        the Hydro FMU's wave parameters (those of ``hydro_parameters`` it has) and steps
        between the Hydro FMU and the structure in the default scheme.
    slamming_parameters : dict
        Its parameter values (override the wave parameters copied from the hydro's).
    """
    n = array_size(structure_fmu, "F")
    n_h = array_size(hydro_fmu, "v")
    if n != n_h:
        raise ValueError(f"structure FMU {structure_fmu} has {n} interface dofs, hydro FMU "
                         f"{hydro_fmu} has {n_h}: they were built for different bases")
    sp = {"force_interpolation": 1}
    hp = {}
    if hydro_side:
        sp.update(added_mass_on_structure=False, hydrostatics_on_structure=False)
        hp.update(hydro_side=True)
    order = ["hydro", "slamming", "structure"] if slamming_fmu else ["hydro", "structure"]
    scheme = scheme or Scheme(kind="gauss-seidel", order=order, extrapolation="linear")
    if froude_krylov:
        if hydro_side:
            raise ValueError("froude_krylov and hydro_side: the hydrostatic restoring would "
                             "be counted twice")
        sp.update(hydrostatics_on_structure=False, weight_in_force=True)
        hp.update(froude_krylov=1, step_means=step_means(scheme))
    sp.update(structure_parameters or {})
    hp.update(hydro_parameters or {})
    structure_mode = "end" if sp.get("force_interpolation", 0) == 1 else "mean"
    conns = connect_arrays("structure", "v", "hydro", "v", n)
    conns += connect_arrays("hydro", "F", "structure", "F", n)
    if hydro_side or froude_krylov:
        conns += connect_arrays("structure", "w", "hydro", "w", n)
        conns += connect_arrays("structure", "a", "hydro", "a", n)
    default_record = not record
    record = record or list(DEFAULT_RECORD)
    components = [Component("structure", structure_fmu, sp, input_mode=structure_mode),
                  Component("hydro", hydro_fmu, hp,
                            input_mode="end" if hydro_side else "mean")]
    if slamming_fmu is not None:
        if scheme.order and "slamming" not in scheme.order:   # a scheme named for two units
            order = list(scheme.order)
            order.insert(order.index("structure") if "structure" in order else len(order),
                         "slamming")
            scheme = dataclasses.replace(scheme, order=order)
        n_s = array_size(slamming_fmu, "F")
        if n_s != n:
            raise ValueError(f"slamming FMU {slamming_fmu} has {n_s} interface dofs, the "
                             f"structure FMU {structure_fmu} {n}: built for different bases")
        names = {v.name for v in model_description(slamming_fmu).modelVariables}
        slp = {k: v for k, v in hp.items() if k in WAVE_PARAMETERS and k in names}
        slp.update(slamming_parameters or {})
        components.append(Component("slamming", slamming_fmu, slp, input_mode="mean"))
        conns += connect_arrays("structure", "w", "slamming", "w", n)
        conns += connect_arrays("structure", "v", "slamming", "v", n)
        conns += connect_arrays("slamming", "F", "structure", "F_slam", n)
        if default_record:
            record = record + ["slamming.F[*]"]
    if froude_krylov and default_record:
        record = record + ["hydro.fk_prediction_error"]   # 0 unless froude_krylov_every > 1
    return System(
        components=components,
        connections=conns, start_time=0.0, stop_time=stop_time, step_size=step_size,
        scheme=scheme, record=record, record_every=record_every, name=name)

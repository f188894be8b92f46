"""Thin FMI adapter layer shared by the FMU classes (pythonfmu).

What pythonfmu lacks and every FMU here needs:

- the variables registered from the FMU's table of :mod:`fmus.variables`
  (:meth:`HydroelasticSlave.register_table`): array variables as scalars
  ``F[1]`` ... ``F[n]`` bound to numpy arrays, start values, units, and the
  parameters' ranges, checked when initialisation ends
  (:meth:`HydroelasticSlave.check_parameters`) and written as ``min`` /
  ``max`` into the modelDescription (``docs/fmu-variables.md``);
- units and a complete model structure (InitialUnknowns) in the
  modelDescription, and explicit variabilities, so that
  ``fmpy.validation.validate_fmu`` reports no problem;
- an error contract: any exception in a callback (:class:`ModelError` for
  the ones the FMU raises itself) is logged through the FMI logger with its
  message and turned into an fmi2Error status (never a crash, never NaN
  outputs);
- full state save/restore (``fmi2GetFMUstate``) of the physics core, which
  pythonfmu does not know about (it only restores registered variables).

Configuration baked at build time is read from ``<resources>/config.json``
and ``<resources>/data.npz``.
"""
from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Boolean, Integer, Real

from .variables import BOOL, CONFIG, INT, PAR, UNIT_BASE, violation


class ModelError(RuntimeError):
    """An error raised inside an FMU: logged, and returned as an error status.

    Not :class:`orchestrator.FMUError`, the master's report that an FMU
    call failed (which carries this message from the FMU's log)."""


class HydroelasticSlave(Fmi2Slave):
    """Base class: config loading, array variables, units, errors, state."""

    description = ""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.author = "hydroelastic toolkit"
        self.license = "MIT"
        self._units = {}
        self._array_vr = {}          # value reference -> (array attribute, index, settable)
        self._plans = {}             # tuple of value references -> exchange plan
        self._failed = None
        self._limits = {}            # variable name -> (min, max) of modelDescription.xml
        self._parameters = []        # (table row, variable name, array index, unit)
        self._context = {}
        res = Path(self.resources) if self.resources else None
        self.config = {}
        self.data = {}
        if res is not None and (res / "config.json").exists():
            self.config = json.loads((res / "config.json").read_text())
        if res is not None and (res / "data.npz").exists():
            with np.load(res / "data.npz") as z:
                self.data = {k: z[k] for k in z.files}

    # --- variables -----------------------------------------------------------
    def register_table(self, table, context=None):
        """Register the variables of a table of :mod:`fmus.variables`, in its order.

        Sets each variable's attribute to its start value (a ``config:<key>``
        start is read from config.json) and registers it: an array row
        ``x`` of size ``n`` as the scalars ``x[1]`` ... ``x[n]`` bound to the
        numpy array ``self.x``.  ``context`` gives the values of the context
        names the rows use (sizes, per-element units, range ends, conditions);
        ``dof``, ``dof/s``, ``dof/s2`` and ``dof_force`` default to the units
        of config.json.
        """
        ctx = self._unit_context()
        ctx.update(context or {})

        def need(key, row):
            if key not in ctx:
                raise ModelError(f"{self.modelName}: variable {row.name} needs {key!r}, which "
                                 f"the adapter does not give")
            return ctx[key]

        for row in table:
            if row.only and not need(row.only, row):
                continue
            for end in (row.interval() or ())[:2]:
                if isinstance(end, str):
                    need(end, row)
            start = row.start
            if isinstance(start, str):
                start = self.config[start[len(CONFIG):]]
            variability = getattr(Fmi2Variability, row.variability)
            causality = getattr(Fmi2Causality, row.causality)
            limits = row.limits(ctx)
            if row.size:
                n = int(need(row.size, row))
                units = (need(row.unit, row) if row.unit not in UNIT_BASE
                         else [row.unit] * n)
                setattr(self, row.name, np.array(np.broadcast_to(
                    np.asarray(start, dtype=float), (n,))))
                self._register_array(row, n, causality, variability, units, limits)
                continue
            kind = {INT: Integer, BOOL: Boolean}.get(row.type, Real)
            setattr(self, row.name, {INT: int, BOOL: bool}.get(row.type, float)(start))
            self.register_variable(kind(row.name, causality=causality, variability=variability,
                                        description=row.description))
            if row.unit is not None:
                self._units[row.name] = row.unit
            self._declare(row, row.name, None, row.unit, limits)
        self._context.update(ctx)

    def _register_array(self, row, n, causality, variability, units, limits):
        attr = row.name
        settable = causality in (Fmi2Causality.input, Fmi2Causality.parameter)
        for i in range(n):
            vname = f"{attr}[{i + 1}]"
            getter = (lambda i=i: float(getattr(self, attr)[i]))
            setter = (lambda v, i=i: getattr(self, attr).__setitem__(i, v)) if settable else None
            var = Real(vname, causality=causality, variability=variability,
                       description=row.description.format(i=i + 1), getter=getter,
                       setter=setter)
            self.register_variable(var)
            self._array_vr[var.value_reference] = (attr, i, settable)
            self._units[vname] = units[i]
            self._declare(row, vname, i, units[i], limits)

    def _declare(self, row, vname, index, unit, limits):
        if any(x is not None for x in limits):
            self._limits[vname] = limits
        if row.causality == PAR:
            self._parameters.append((row, vname, index, unit))

    def _unit_context(self):
        cfg = self.config
        if "dof_units" not in cfg:
            return {}
        w, f = cfg["dof_units"], cfg["dof_force_units"]
        return {"dof": list(w), "dof/s": [u + "/s" for u in w],
                "dof/s2": [u + "/s2" for u in w], "dof_force": list(f)}

    def check_parameters(self):
        """Raise ModelError for the first parameter out of its table range (or not finite)."""
        for row, vname, index, unit in self._parameters:
            value = getattr(self, row.name)
            if index is not None:
                value = float(value[index])
            msg = violation(row, value, self._context, vname, unit)
            if msg:
                raise ModelError(msg)

    # --- fast exchange -------------------------------------------------------
    # pythonfmu calls get_real / set_real with the list of value references of
    # one fmi2GetReal / fmi2SetReal and loops over them in Python (a lambda and a
    # float() per variable: ~1 us each, 120 variables per step for the FE
    # structure).  For value references that are elements of registered arrays
    # the exchange is done per array with numpy fancy indexing, from a plan
    # cached per value-reference list; anything else takes pythonfmu's path.
    def _plan(self, vrs, setting):
        key = (setting, tuple(vrs))
        plan = self._plans.get(key)
        if plan is None:
            groups, other = {}, []
            for pos, vr in enumerate(key[1]):
                entry = self._array_vr.get(vr)
                if entry is None or (setting and not entry[2]):
                    var = self.vars.get(vr)
                    if var is None or not isinstance(var, Real) or (
                            setting and var.setter is None):
                        plan = False        # pythonfmu's path raises the proper error
                        break
                    other.append((pos, var))
                    continue
                groups.setdefault(entry[0], ([], []))
                groups[entry[0]][0].append(entry[1])
                groups[entry[0]][1].append(pos)
            else:
                plan = ([(attr, np.array(idx, dtype=np.intp), np.array(pos, dtype=np.intp))
                         for attr, (idx, pos) in groups.items()], other)
            if len(self._plans) > 64:
                self._plans.clear()
            self._plans[key] = plan
        return plan

    def get_real(self, vrs):
        plan = self._plan(vrs, False)
        if not plan:
            return super().get_real(vrs)
        arrays, other = plan
        out = np.empty(len(vrs))
        for attr, idx, pos in arrays:
            out[pos] = getattr(self, attr)[idx]
        for pos, var in other:
            out[pos] = float(var.getter())
        return out.tolist()

    def set_real(self, vrs, values):
        plan = self._plan(vrs, True)
        if not plan:
            return super().set_real(vrs, values)
        arrays, other = plan
        vals = np.asarray(values, dtype=float)
        for attr, idx, pos in arrays:
            getattr(self, attr)[idx] = vals[pos]
        for pos, var in other:
            var.setter(float(vals[pos]))

    # --- model description ---------------------------------------------------
    def to_xml(self, model_options=dict()):
        root = super().to_xml(model_options)
        if self.description:
            root.set("description", self.description)
        units = sorted(set(self._units.values()))
        cs = root.find("CoSimulation")
        unit_defs = Element("UnitDefinitions")
        for u in units:
            ue = SubElement(unit_defs, "Unit", dict(name=u))
            SubElement(ue, "BaseUnit", UNIT_BASE.get(u, {}))
        root.insert(list(root).index(cs) + 1, unit_defs)
        variables = root.find("ModelVariables")
        outputs = []
        for idx, sv in enumerate(variables, start=1):
            name = sv.get("name")
            real = sv.find("Real")
            if real is not None and name in self._units:
                real.set("unit", self._units[name])
            typed = real if real is not None else sv.find("Integer")
            if typed is not None and name in self._limits:
                for attr, value in zip(("min", "max"), self._limits[name]):
                    if value is not None:
                        typed.set(attr, f"{value:.16g}" if real is not None else str(value))
            if sv.get("causality") in ("output", "calculatedParameter"):
                outputs.append(idx)
                if sv.get("initial") is None:
                    sv.set("initial", "calculated")
        structure = root.find("ModelStructure")
        if outputs:
            init = SubElement(structure, "InitialUnknowns")
            for idx in outputs:
                SubElement(init, "Unknown", dict(index=str(idx)))
        return root

    # --- error contract ------------------------------------------------------
    def _fail(self, where, err):
        msg = f"{self.modelName} instance {self.instance_name!r}: {where} failed: {err}"
        self._failed = msg
        # one line, bounded: long multi-line messages crash some hosts' loggers
        self.log(" ".join(msg.split())[:400], Fmi2Status.error)
        # pythonfmu turns an exception into fmi2Fatal (instance lost), a False
        # return into fmi2Discard: the step is refused, the instance stays valid
        # (terminate/free work, a saved state can be restored) and every later
        # doStep is refused too, so a careless master cannot run on.
        return False

    def exit_initialization_mode(self):
        try:
            self.check_parameters()
            self.initialise()
        except Exception as err:  # noqa: BLE001 - every failure becomes an error status
            self._fail("exitInitializationMode", err)
            # a False return is ignored here by pythonfmu: raise for an error status
            raise ModelError(self._failed) from None
        return True

    def do_step(self, current_time, step_size):
        if self._failed:
            msg = f"{self.modelName}: doStep refused after an earlier error: {self._failed}"
            self.log(msg, Fmi2Status.error)
            return False
        try:
            if not (step_size > 0 and math.isfinite(step_size)):
                raise ModelError(f"communication step size = {step_size} s must be > 0")
            self.step(current_time, step_size)
        except Exception as err:  # noqa: BLE001
            return self._fail(f"doStep at t = {current_time:.6g} s", err)
        return True

    def initialise(self):  # pragma: no cover - overridden
        pass

    def step(self, current_time, step_size):  # pragma: no cover - overridden
        raise NotImplementedError

    # --- state ---------------------------------------------------------------
    def core_state(self):
        return None

    def set_core_state(self, state):
        pass

    def _get_fmu_state(self):
        state = {}
        for var in self.vars.values():
            if var.setter is not None:
                state[var.name] = var.getter()
        state["__core__"] = copy.deepcopy(self.core_state())
        state["__failed__"] = self._failed
        return state

    def _set_fmu_state(self, state):
        by_name = {v.name: v for v in self.vars.values()}
        for name, value in state.items():
            if name in by_name and by_name[name].setter is not None:
                by_name[name].setter(value)
        self.set_core_state(copy.deepcopy(state["__core__"]))
        self._failed = state.get("__failed__")


def check_finite(name, values):
    """Raise ModelError naming the first non-finite entry of an input array."""
    values = np.asarray(values, dtype=float)
    bad = ~np.isfinite(values)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise ModelError(f"input {name}[{i + 1}] = {values[i]} is not finite")
    return values

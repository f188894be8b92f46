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
- the FMI life cycle (instantiated, initialisation mode, step mode,
  terminated) and a clock: a call out of order, a set of a variable that may
  not be set then (an output, a fixed parameter after initialisation), an
  unknown value reference or a ``doStep`` whose communication point is not
  the FMU's time is *refused* (:meth:`HydroelasticSlave._refuse`): nothing
  changes, a one-line error message goes to the FMI log, and the instance
  stays usable;
- an error contract: a failure of the model (:class:`ModelError`, or any
  exception of the physics core) is logged through the FMI logger with its
  message; in ``exitInitializationMode`` (a parameter out of its range, a
  model that cannot be built) it is a fatal status, in ``doStep`` a discard
  status after which every later step is refused too (never NaN outputs);
- full state save/restore (``fmi2GetFMUstate``) of the physics core and the
  clock, which pythonfmu does not know about (it only restores registered
  variables);
- no reference cycle through the slave (the getters and setters hold it
  weakly), so that ``fmi2FreeInstance`` releases its arrays at once.

Which status a refusal can return is set by pythonfmu 0.7's C++ wrapper: a
Python exception becomes ``fmi2Fatal`` (and the wrapper then drops the Python
instance), and only ``doStep`` has a non-fatal failure (``False``:
``fmi2Discard``); every other call returns ``fmi2OK`` unless it raises.  A
refused ``doStep`` therefore returns fmi2Discard; any other refused call
returns fmi2OK with its error message in the log, and the next ``doStep`` is
refused (fmi2Discard, naming it), so that a master that does not read the log
still stops; the ``doStep`` after that proceeds.

Configuration baked at build time is read from ``<resources>/config.json``
and ``<resources>/data.npz``.
"""
from __future__ import annotations

import copy
import json
import math
import sys
import weakref
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement

import numpy as np
from pythonfmu import DefaultExperiment, Fmi2Slave
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Boolean, Integer, Real

from .variables import BOOL, CONFIG, INT, PAR, UNIT_BASE, violation

#: the FMI 2 co-simulation states of an instance (fmi2Reset makes a new instance)
INSTANTIATED, INITIALISATION, STEPPING, TERMINATED = (
    "instantiated state", "initialisation mode", "step mode", "terminated state")
#: doStep(t, h) is refused unless |t - the FMU's time| <= TIME_TOLERANCE * max(1, |t|)
TIME_TOLERANCE = 1e-9
_KINDS = {"Real": Real, "Integer": Integer, "Boolean": Boolean}
_UNSET = {"Real": math.nan, "Integer": 0, "Boolean": False}
_SETTABLE = (Fmi2Causality.input, Fmi2Causality.parameter)


class ModelError(RuntimeError):
    """An error raised inside an FMU: logged, and returned as an error status.

    Not :class:`orchestrator.FMUError`, the master's report that an FMU
    call failed (which carries this message from the FMU's log)."""


def _weak_accessors(ref, attr, index=None):
    """Getter and setter of ``attr`` (or of its element ``index``) of the object that the
    weak reference ``ref`` points to: no reference cycle through the slave."""
    if index is None:
        return (lambda: getattr(ref(), attr)), (lambda v: setattr(ref(), attr, v))
    return ((lambda: float(getattr(ref(), attr)[index])),
            (lambda v: getattr(ref(), attr).__setitem__(index, v)))


class HydroelasticSlave(Fmi2Slave):
    """Base class: config loading, array variables, units, life cycle, errors, state."""

    description = ""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # set below from config.json (default_stop, default_step): the DefaultExperiment
        # of the modelDescription, so that a host's plain "simulate" runs something
        self.default_experiment = None
        self.author = "hydroelastic toolkit"
        self.license = "MIT"
        self._units = {}
        self._array_vr = {}          # value reference -> (array attribute, index)
        self._plans = {}             # (type, setting, value references) -> exchange plan
        self._failed = None
        self._limits = {}            # variable name -> (min, max) of modelDescription.xml
        self._parameters = []        # (table row, variable name, array index, unit)
        self._rows = {}              # value reference of a parameter -> (row, index, unit)
        self._context = {}
        self._mode = INSTANTIATED
        self._time = 0.0             # the FMU's time: the communication point of the next doStep
        self._start_time = 0.0       # fmi2SetupExperiment's startTime
        self._refused = []           # calls refused since the last doStep (see _refuse)
        res = Path(self.resources) if self.resources else None
        if self.resources:
            # pythonfmu inserts the resources folder into sys.path at every instantiation
            while sys.path.count(self.resources) > 1:
                sys.path.remove(self.resources)
        self.config = {}
        self.data = {}
        if res is not None and (res / "config.json").exists():
            self.config = json.loads((res / "config.json").read_text())
        if res is not None and (res / "data.npz").exists():
            with np.load(res / "data.npz") as z:
                self.data = {k: z[k] for k in z.files}
        if "default_stop" in self.config:
            self.default_experiment = DefaultExperiment(
                start_time=0.0, stop_time=float(self.config["default_stop"]),
                step_size=float(self.config["default_step"]))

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

        ref = weakref.ref(self)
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
                self._register_array(ref, row, n, causality, variability, units, limits)
                continue
            kind = {INT: Integer, BOOL: Boolean}.get(row.type, Real)
            setattr(self, row.name, {INT: int, BOOL: bool}.get(row.type, float)(start))
            getter, setter = _weak_accessors(ref, row.name)
            var = kind(row.name, causality=causality, variability=variability,
                       description=row.description, getter=getter, setter=setter)
            self.register_variable(var)
            if row.unit is not None:
                self._units[row.name] = row.unit
            self._declare(row, var, None, row.unit, limits)
        self._context.update(ctx)

    def _register_array(self, ref, row, n, causality, variability, units, limits):
        attr = row.name
        settable = causality in _SETTABLE
        for i in range(n):
            getter, setter = _weak_accessors(ref, attr, i)
            var = Real(f"{attr}[{i + 1}]", causality=causality, variability=variability,
                       description=row.description.format(i=i + 1), getter=getter,
                       setter=setter if settable else None)
            self.register_variable(var)
            self._array_vr[var.value_reference] = (attr, i)
            self._units[var.name] = units[i]
            self._declare(row, var, i, units[i], limits)

    def _declare(self, row, var, index, unit, limits):
        if any(x is not None for x in limits):
            self._limits[var.name] = limits
        if row.causality == PAR:
            self._parameters.append((row, var.name, index, unit))
            self._rows[var.value_reference] = (row, index, unit)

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

    # --- exchange ------------------------------------------------------------
    # pythonfmu calls get_real / set_real with the list of value references of
    # one fmi2GetReal / fmi2SetReal and loops over them in Python (a lambda and a
    # float() per variable: ~1 us each, 120 variables per step for the FE
    # structure).  For value references that are elements of registered arrays
    # the exchange is done per array, from a plan cached per value-reference list,
    # which also holds what is refused in it (unknown value references, wrong
    # types, variables that cannot be set).  In a plan, the elements of one array
    # that sit side by side in the call and in the array (v[1] ... v[8] asked for in
    # this order, the usual case) form one run, read or written as one slice; the
    # rest go by index arrays.
    def _plan(self, vrs, kind, setting):
        key = (kind, setting, tuple(vrs))
        plan = self._plans.get(key)
        if plan is None:
            if len(self._plans) > 64:
                self._plans.clear()
            plan = self._plans[key] = self._make_plan(key[2], kind, setting)
        return plan

    def _make_plan(self, vrs, kind, setting):
        """(refusal or None, [(array, indices, positions)], [(position, variable)],
        [(position, parameter)], runs) of one get or set of the value references vrs;
        runs: None, or the (attribute, first index, end index, first position, end
        position, None) of each slice of an array and the (None, 0, 0, position,
        position + 1, variable) of each scalar, in the order of vrs (Real only); in a
        get's plan each run is (view of the array slice, None) or (None, variable), views
        that are one block of memory merged; in a set's plan (view or None, first
        position, end position, None or variable) (:meth:`bind_arrays` drops the plans
        when it rebinds an array)."""
        groups, other, params, bad = {}, [], [], []
        for pos, vr in enumerate(vrs):
            var = self.vars.get(vr)
            if var is None:
                bad.append(f"value reference {vr} is not a variable of this FMU (it has "
                           f"0 .. {len(self.vars) - 1})")
                continue
            if not isinstance(var, _KINDS[kind]):
                bad.append(f"{var.name} (value reference {vr}) is not of type {kind}")
                continue
            if setting and var.causality not in _SETTABLE:
                bad.append(f"{var.name} is a{'n' if var.causality.name[0] in 'aeiou' else ''} "
                           f"{var.causality.name}: only inputs and parameters can be set")
                continue
            if setting and var.causality == Fmi2Causality.parameter:
                params.append((pos, var))
            entry = self._array_vr.get(vr)
            if entry is not None and kind == "Real":
                idx, at = groups.setdefault(entry[0], ([], []))
                idx.append(entry[1])
                at.append(pos)
            else:
                other.append((pos, var))
        why = None
        if bad:
            why = bad[0] + (f" (and {len(bad) - 1} more)" if len(bad) > 1 else "")
        arrays = [(attr, np.array(idx, dtype=np.intp), np.array(at, dtype=np.intp))
                  for attr, (idx, at) in groups.items()]
        runs = None
        if not why and kind == "Real" and (arrays or other):
            runs = [(None, 0, 0, pos, pos + 1, var) for pos, var in other]   # scalars
            for attr, (idx, at) in groups.items():
                start = 0
                for k in range(1, len(idx) + 1):
                    if k == len(idx) or idx[k] != idx[k - 1] + 1 or at[k] != at[k - 1] + 1:
                        runs.append((attr, idx[start], idx[k - 1] + 1, at[start], at[k - 1] + 1,
                                     None))
                        start = k
            runs.sort(key=lambda r: r[3])
            if len(runs) > 16:       # scattered: the index arrays are cheaper
                runs = None
            elif setting:            # a set writes each run through its view, made once
                runs = [(None if r[5] is not None else getattr(self, r[0])[r[1]:r[2]],
                         r[3], r[4], r[5]) for r in runs]
            else:                    # a get reads each run through its view, made once
                runs = _merged([(getattr(self, r[0])[r[1]:r[2]], None) if r[5] is None
                                else (None, r[5]) for r in runs])
        return why, arrays, other, params, runs

    def bind_arrays(self, arrays):
        """Make the array variables ``name`` the given float arrays (the model's own output
        arrays, updated in place: nothing to copy per step).  The exchange plans, which
        hold views of the old arrays, are dropped."""
        for name, values in arrays.items():
            old = getattr(self, name)
            if not (isinstance(values, np.ndarray) and values.dtype == np.float64
                    and values.shape == old.shape):
                raise ModelError(f"{self.modelName}: bind_arrays({name}): needs a float array "
                                 f"of shape {old.shape}")
            setattr(self, name, values)
        self._plans.clear()

    def _get(self, vrs, kind):
        why, arrays, other, _, runs = self._plan(vrs, kind, False)
        if runs is not None:
            out = []
            for view, var in runs:
                if var is None:
                    out += view.tolist()
                else:
                    out.append(float(var.getter()))
            return out
        if why:
            self._refuse(f"fmi2Get{kind}", f"{why}; {_UNSET[kind]} returned for it")
        if kind == "Real":
            out = np.full(len(vrs), math.nan) if why else np.empty(len(vrs))
            for attr, idx, pos in arrays:
                out[pos] = getattr(self, attr)[idx]
            for pos, var in other:
                out[pos] = float(var.getter())
            return out.tolist()
        cast = int if kind == "Integer" else bool
        out = [_UNSET[kind]] * len(vrs)
        for pos, var in other:
            out[pos] = cast(var.getter())
        return out

    def _set(self, vrs, values, kind):
        why, arrays, other, params, runs = self._plan(vrs, kind, True)
        if why is None and self._mode == TERMINATED:
            why = "the instance is terminated"
        if why is None and params and self._mode == STEPPING:
            why = self._check_late_parameters(params, values)
        if why:
            return self._refuse(f"fmi2Set{kind}", f"{why}; nothing was set")
        if runs is not None:
            if len(runs) == 1 and runs[0][3] is None:
                runs[0][0][:] = values
            else:
                for view, p0, p1, var in runs:
                    if var is None:
                        view[:] = values[p0:p1]
                    else:
                        var.setter(float(values[p0]))
            return True
        if arrays:
            vals = np.asarray(values, dtype=float)
            for attr, idx, pos in arrays:
                getattr(self, attr)[idx] = vals[pos]
        cast = {"Real": float, "Integer": int, "Boolean": bool}[kind]
        for pos, var in other:
            var.setter(cast(values[pos]))
        return True

    def _check_late_parameters(self, params, values):
        """Why setting these parameters after initialisation is refused (None: it is not)."""
        for pos, var in params:
            if var.variability != Fmi2Variability.tunable:
                tunable = [v.name for v in self.vars.values()
                           if v.variability == Fmi2Variability.tunable]
                return (f"parameter {var.name} is fixed: it can be set only until "
                        f"initialisation ends (it stays {var.getter()}; the tunable "
                        f"parameters of this FMU: {', '.join(tunable) or 'none'})")
            row, index, unit = self._rows[var.value_reference]
            msg = violation(row, values[pos], self._context, var.name, unit)
            if msg:
                return f"{msg} (it stays {var.getter()})"
        return None

    def get_real(self, vrs):
        return self._get(vrs, "Real")

    def get_integer(self, vrs):
        return self._get(vrs, "Integer")

    def get_boolean(self, vrs):
        return self._get(vrs, "Boolean")

    def set_real(self, vrs, values):
        return self._set(vrs, values, "Real")

    def set_integer(self, vrs, values):
        return self._set(vrs, values, "Integer")

    def set_boolean(self, vrs, values):
        return self._set(vrs, values, "Boolean")

    def get_string(self, vrs):
        if vrs:
            self._refuse("fmi2GetString", "this FMU has no String variables; '' returned")
        return [""] * len(vrs)

    def set_string(self, vrs, values):
        if vrs:
            return self._refuse("fmi2SetString", "this FMU has no String variables; "
                                                 "nothing was set")
        return True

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

    # --- life cycle ----------------------------------------------------------
    def _refuse(self, call, why):
        """Refuse an FMI call: nothing changes, one error line goes to the FMI log.  A
        refused doStep returns False (fmi2Discard); any other call returns fmi2OK (the
        only non-fatal status pythonfmu 0.7 gives it) and is remembered, so that the
        next doStep is refused, naming it."""
        line = " ".join(f"{self.modelName} instance {self.instance_name!r}: {call} refused: "
                        f"{why}".split())[:400]
        self.log(line, Fmi2Status.error)
        if call != "fmi2DoStep":
            self._refused.append(f"{call}: {why}")
        return False

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        if self._mode != INSTANTIATED:
            return self._refuse("fmi2SetupExperiment", f"called in {self._mode} (allowed "
                                                       f"after instantiation only)")
        start = float(start_time)
        if not math.isfinite(start):
            return self._refuse("fmi2SetupExperiment", f"startTime = {start} is not finite")
        self._start_time = self._time = start
        return True

    def enter_initialization_mode(self):
        if self._mode != INSTANTIATED:
            return self._refuse("fmi2EnterInitializationMode", f"called in {self._mode}")
        self._mode = INITIALISATION
        return True

    def exit_initialization_mode(self):
        if self._mode != INITIALISATION:
            return self._refuse("fmi2ExitInitializationMode", f"called in {self._mode} "
                                "(allowed after fmi2EnterInitializationMode only)")
        try:
            self.check_parameters()
            self.initialise()
        except Exception as err:  # noqa: BLE001 - every failure becomes an error status
            self._fail("exitInitializationMode", err)
            # pythonfmu ignores a False return here: raise for an error (fatal) status
            raise ModelError(self._failed) from None
        self._mode = STEPPING
        return True

    def terminate(self):
        if self._mode == TERMINATED:
            return self._refuse("fmi2Terminate", "the instance is terminated already")
        self._mode = TERMINATED
        return True

    def do_step(self, current_time, step_size):
        # the hot path first (the body of _take_step inline): nothing is formatted unless
        # the step is refused
        if (self._mode == STEPPING and not self._refused and not self._failed
                and step_size > 0 and math.isfinite(step_size)
                and abs(current_time - self._time) <= TIME_TOLERANCE * max(1.0, abs(current_time))):
            try:
                self.step(current_time, step_size)
            except Exception as err:  # noqa: BLE001
                return self._fail(f"doStep at t = {current_time:.6g}", err)
            self._time += step_size
            return True
        return self._do_step_checked(current_time, step_size)

    def _take_step(self, current_time, step_size):
        """The model's step; a failure makes the FMU refuse every later step."""
        try:
            self.step(current_time, step_size)
        except Exception as err:  # noqa: BLE001
            return self._fail(f"doStep at t = {current_time:.6g} s", err)
        self._time += step_size
        return True

    def _do_step_checked(self, current_time, step_size):
        """doStep when one of the hot path's conditions fails: the same checks, in their
        order, with their messages."""
        where = f"doStep(t = {current_time:.12g} s, h = {step_size:.6g} s)"
        if self._mode != STEPPING:
            after = {INSTANTIATED: "before fmi2EnterInitializationMode",
                     INITIALISATION: "before fmi2ExitInitializationMode"}.get(self._mode, "")
            return self._refuse("fmi2DoStep", f"{where} in {self._mode} {after}")
        if self._refused:
            n, first = len(self._refused), self._refused[0]
            self._refused.clear()
            return self._refuse("fmi2DoStep", f"{where} not taken: {n} call(s) were refused "
                                f"since the last step, the first one: {first}. The next "
                                f"doStep proceeds")
        if self._failed:
            msg = f"{self.modelName}: doStep refused after an earlier error: {self._failed}"
            self.log(msg, Fmi2Status.error)
            return False
        if not (step_size > 0 and math.isfinite(step_size)):
            return self._refuse("fmi2DoStep", f"{where}: the communication step size must "
                                              f"be > 0 and finite")
        if not abs(current_time - self._time) <= TIME_TOLERANCE * max(1.0, abs(current_time)):
            how = "goes back" if current_time < self._time else "jumps ahead"
            return self._refuse("fmi2DoStep", f"{where}: the FMU is at t = {self._time:.12g} s "
                                f"and the communication point {how} (it must be the end of "
                                f"the previous step, or the startTime of "
                                f"fmi2SetupExperiment; fmi2SetFMUstate restores a saved time)")
        return self._take_step(current_time, step_size)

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
        state["__time__"] = self._time
        return state

    def _set_fmu_state(self, state):
        by_name = {v.name: v for v in self.vars.values()}
        for name, value in state.items():
            if name in by_name and by_name[name].setter is not None:
                by_name[name].setter(value)
        self.set_core_state(copy.deepcopy(state["__core__"]))
        self._failed = state.get("__failed__")
        self._time = state.get("__time__", self._time)


def _merged(runs):
    """A get plan's runs with neighbours that are one block of memory (the outputs in place
    are views of one array: v, w, a, M, V, q asked for in that order) read as one view."""
    out = []
    for view, var in runs:
        if out and view is not None and out[-1][0] is not None:
            prev, base = out[-1][0], view.base
            if (isinstance(base, np.ndarray) and prev.base is base
                    and base.dtype == np.float64 and base.flags.c_contiguous
                    and prev.strides == view.strides == (8,)
                    and prev.__array_interface__["data"][0] + 8 * prev.size
                    == view.__array_interface__["data"][0]):
                start = (prev.__array_interface__["data"][0]
                         - base.__array_interface__["data"][0]) // 8
                out[-1] = (base.reshape(-1)[start:start + prev.size + view.size], None)
                continue
        out.append((view, var))
    return out


def check_outputs(slave, names):
    """Raise ModelError naming the first non-finite output array of ``slave``.

    One sum of all of them decides (about 1 us for a step's outputs, against 3 us per
    ``np.all(np.isfinite(...))``); the arrays are looked at one by one only when it is not
    finite (a sum of large finite values that overflows then passes)."""
    total = 0.0
    for name in names:
        total += np.add.reduce(getattr(slave, name))
    if math.isfinite(total):
        return
    for name in names:
        if not np.all(np.isfinite(getattr(slave, name))):
            raise ModelError(f"output {name} became non-finite")


def check_finite(name, values):
    """Raise ModelError naming the first non-finite entry of an input array.

    One sum decides (it is non-finite if an entry is); the entries are looked at only
    then (or when a sum near the largest double overflows)."""
    if not (type(values) is np.ndarray and values.dtype == np.float64):
        values = np.asarray(values, dtype=float)
    if values.ndim == 1 and math.isfinite(np.add.reduce(values)):
        return values
    bad = ~np.isfinite(values)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise ModelError(f"input {name}[{i + 1}] = {values[i]} is not finite")
    return values

"""The exchange of the FMU classes: fmi2Get/Set* done per array, from cached plans.

pythonfmu calls get_real / set_real with the list of value references of one
fmi2GetReal / fmi2SetReal and loops over them in Python (a lambda and a float() per
variable: ~1 us each, 120 variables per step for the FE structure).  For value
references that are elements of registered arrays (``F[1]`` ... ``F[n]`` bound to the
numpy array ``F``) the exchange is done per array, from a plan cached per
value-reference list, which also holds what is refused in it (unknown value
references, wrong types, variables that cannot be set).  In a plan, the elements of
one array that sit side by side in the call and in the array (v[1] ... v[8] asked for
in this order, the usual case) form one run, read or written through a view made
once (neighbouring views of one block of memory, as the outputs in place are, read as
one); the rest go by index arrays.

:class:`ArrayExchange` is a mixin of :class:`fmus.fmu_support.HydroelasticSlave`,
which gives it ``vars``, ``_array_vr`` (value reference -> (array attribute, index)),
``_plans``, ``_refuse`` and ``_set_refusal`` (what the life cycle refuses in a set).
"""
from __future__ import annotations

import math

import numpy as np
from pythonfmu.enums import Fmi2Causality
from pythonfmu.variables import Boolean, Integer, Real

KINDS = {"Real": Real, "Integer": Integer, "Boolean": Boolean}
#: what a refused get returns for a variable
UNSET = {"Real": math.nan, "Integer": 0, "Boolean": False}
#: the causalities a set may address
SETTABLE = (Fmi2Causality.input, Fmi2Causality.parameter)


class ArrayExchange:
    """fmi2Get/Set{Real, Integer, Boolean, String} of the FMU classes (a mixin)."""

    def _plan(self, vrs, kind, setting):
        # the same list as the last call of its kind (what a master asks every step): one
        # comparison of lists instead of a tuple and its hash (0.35 us, not 1.3, for 70)
        last = self._plans.get((kind, setting))
        if last is not None and last[0] == vrs:
            return last[1]
        key = (kind, setting, tuple(vrs))
        plan = self._plans.get(key)
        if plan is None:
            if len(self._plans) > 64:
                self._plans.clear()
            plan = self._plans[key] = self._make_plan(key[2], kind, setting)
        self._plans[(kind, setting)] = (list(vrs), plan)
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
            if not isinstance(var, KINDS[kind]):
                bad.append(f"{var.name} (value reference {vr}) is not of type {kind}")
                continue
            if setting and var.causality not in SETTABLE:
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
            self._refuse(f"fmi2Get{kind}", f"{why}; {UNSET[kind]} returned for it")
        if kind == "Real":
            out = np.full(len(vrs), math.nan) if why else np.empty(len(vrs))
            for attr, idx, pos in arrays:
                out[pos] = getattr(self, attr)[idx]
            for pos, var in other:
                out[pos] = float(var.getter())
            return out.tolist()
        cast = int if kind == "Integer" else bool
        out = [UNSET[kind]] * len(vrs)
        for pos, var in other:
            out[pos] = cast(var.getter())
        return out

    def _set(self, vrs, values, kind):
        why, arrays, other, params, runs = self._plan(vrs, kind, True)
        if why is None:
            why = self._set_refusal(params, values)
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

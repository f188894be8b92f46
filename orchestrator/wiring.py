"""Set-up of a run before any FMU is instantiated: the wiring of the interface.

:class:`_Setup` is the part of the master (:mod:`orchestrator.master`) that
reads the FMUs' model descriptions (:func:`~orchestrator.units.load_unit`),
checks the description against them, numbers the interface values (the
unique connected outputs, grouped by source unit), types the parameter
values, expands the recorded signals into record columns and allocates
every array a step uses.
"""
from __future__ import annotations

import numpy as np

from .relaxation import make_relaxation
from .stepping import _ORDER
from .system import SystemDescriptionError, match_variables, split_signal
from .units import _close, coerce_parameter, load_unit


class _Setup:
    """Set-up of :class:`orchestrator.master._Master` (a mixin): ``_load``, ``_plan``,
    ``_allocate``, in this order, from ``system``, ``scheme`` and ``kind``."""

    def _load(self):
        for comp in self.system.components:
            unit = load_unit(comp, self.kind)
            self.units.append(unit)
            self.by_name[comp.name] = unit

    def _plan(self):
        """Interface slots, input/output lists, parameter values and record columns."""
        self._plan_interface()
        self._plan_parameters()
        self._plan_signals()
        self._plan_columns()

    def _plan_interface(self):
        # interface: unique connected outputs, grouped by source unit
        sources = {u.name: [] for u in self.units}
        for conn in self.system.connections:
            src = self.by_name[conn.from_component]
            dst = self.by_name[conn.to_component]
            src.variable(conn.from_variable, "connected output", ("output",), ("Real",))
            dst.variable(conn.to_variable, "connected input", ("input",), ("Real",))
            if conn.from_variable not in sources[src.name]:
                sources[src.name].append(conn.from_variable)
        self.if_names, slot = [], {}
        for u in self.units:
            a = len(self.if_names)
            for var in sources[u.name]:
                slot[(u.name, var)] = len(self.if_names)
                self.if_names.append(f"{u.name}.{var}")
            u.if_slice = slice(a, len(self.if_names))
            u.out_names = list(sources[u.name])
        self.n_if = len(self.if_names)
        for conn in self.system.connections:
            dst = self.by_name[conn.to_component]
            dst.in_names.append(conn.to_variable)
        for u in self.units:
            u.in_src = np.array(
                [slot[(c.from_component, c.from_variable)] for c in self.system.connections
                 if c.to_component == u.name], dtype=np.intp)

    def _plan_parameters(self):
        # parameters, typed
        for u in self.units:
            u.params = {"Real": ([], []), "Integer": ([], []), "Boolean": ([], []),
                        "String": ([], [])}
            for name, value in u.comp.parameters.items():
                var = u.variable(name, "parameter")
                if var.causality not in ("parameter", "input") or var.variability == "constant":
                    raise SystemDescriptionError(
                        f"{u.where()}: {name!r} is not a settable parameter (causality "
                        f"{var.causality!r}, variability {var.variability!r})")
                kind = "Integer" if var.type == "Enumeration" else var.type
                u.params[kind][0].append(var.valueReference)
                u.params[kind][1].append(coerce_parameter(u, name, var.type, value))

    def _plan_signals(self):
        # recorded signals
        self.signals = []              # (signal name, unit, variable) in output order
        patterns = self.system.record or [
            f"{u.name}.{v.name}" for u in self.units for v in u.md.modelVariables
            if v.causality == "output" and v.type != "String"]
        seen = set()
        for pattern in patterns:
            comp, varpat = split_signal(pattern, "System.record entry")
            u = self.by_name[comp]
            names = list(u.vars)
            wild = "*" in varpat or "?" in varpat
            hits = match_variables(varpat, names) if wild else (
                [varpat] if varpat in u.vars else [])
            if not hits:
                raise SystemDescriptionError(
                    f"System.record entry {pattern!r}: no variable of {u.where()} matches"
                    + _close(varpat, names))
            for name in hits:
                var = u.vars[name]
                if var.type == "String":
                    if not wild:
                        raise SystemDescriptionError(
                            f"System.record entry {pattern!r}: String variables cannot be recorded")
                    continue
                signal = f"{u.name}.{name}"
                if signal not in seen:
                    seen.add(signal)
                    self.signals.append((signal, u, var))

    def _plan_columns(self):
        # record columns: grouped per unit (Real, Integer, Boolean) so that each
        # group is a contiguous slice of a row
        col = 0
        self.col_of = {}
        for u in self.units:
            mine = [(s, v) for s, uu, v in self.signals if uu is u]
            for group, types in ((u.rec_real, ("Real",)), (u.rec_int, ("Integer", "Enumeration")),
                                 (u.rec_bool, ("Boolean",))):
                for signal, var in mine:
                    if var.type in types:
                        group.append(var.name)
                        self.col_of[signal] = col
                        col += 1
            for name in u.rec_real:
                if name not in u.out_names:
                    u.out_names.append(name)
        self.n_cols = col

    # -- arrays ---------------------------------------------------------------
    def _allocate(self):
        n = self.n_if
        # the history u_n, u_n-1, u_n-2 as the rows of one array: a step shifts it down
        # with one copy (self.U_hist[1:] = self.U_hist[:-1])
        self.U_hist = np.zeros((3, n))
        self.U_n, self.U_nm1, self.U_nm2 = self.U_hist
        self.Y = np.zeros(n)                # outputs at t_n+1 (current iterate)
        self.W_mean, self.W_end = np.zeros(n), np.zeros(n)
        self.G = np.zeros(n)                # iterate u^k of the interface at t_n+1
        self.R = np.zeros(n)
        self.Yscale = np.zeros(n)          # running max |y| per interface signal
        self.scratch = np.zeros(n)
        self.prev = np.zeros(n)
        for u in self.units:
            u.build_buffers()
            s = u.if_slice
            u.Y_s, u.Un_s, u.Unm1_s = self.Y[s], self.U_n[s], self.U_nm1[s]
            u.Wm_s, u.We_s, u.tmp_s = self.W_mean[s], self.W_end[s], self.scratch[s]
        self._allocate_record()
        self._plan_sequence()
        self.p_max = _ORDER[self.scheme.extrapolation]
        self.fresh = self.feedback == 0.0    # Gauss-Seidel iteration: values computed fresh
        self.Yprev = np.zeros(n)             # outputs of the previous iteration
        self.Yden = np.zeros(n)
        self.dY = np.zeros(n)
        if self.kind == "iterative":
            self.relax = make_relaxation(self.scheme, n, self.feedback)

    def _allocate_record(self):
        every = self.system.record_every
        self.n_rows = 1 + self.n_steps // every + (1 if self.n_steps % every else 0) + 1
        self.rec = np.full((self.n_rows, self.n_cols), np.nan)
        self.rec_time = np.full(self.n_rows, np.nan)
        self.rec_iter = np.zeros(self.n_rows, dtype=np.int64)
        self.rec_res = np.zeros(self.n_rows)
        for u in self.units:
            cols = [self.col_of[f"{u.name}.{n}"] for n in u.rec_real + u.rec_int + u.rec_bool]
            c0 = cols[0] if cols else 0
            u.rec_cols = (c0, c0 + len(u.rec_real), c0 + len(u.rec_real) + u.n_ri,
                          c0 + len(cols))

    def _plan_sequence(self):
        """Stepping order, and which interface values are fed back (iterated)."""
        n = self.n_if
        self.gs_iteration = self.kind == "iterative" and self.scheme.iteration == "gauss-seidel"
        in_order = self.kind == "gauss-seidel" or self.gs_iteration
        order = self.system.stepping_order if in_order else self.system.component_names
        self.sequence = [self.by_name[name] for name in order]
        # interface values fed to an FMU that steps before their source: the
        # iterated ones of a Gauss-Seidel iteration (all of them for Jacobi)
        position = {u.name: i for i, u in enumerate(self.sequence)}
        owner = np.zeros(n, dtype=np.intp)     # the position of each interface value's source
        for u in self.units:
            owner[u.if_slice] = position[u.name]
        self._xplan = self._explicit_plan(position, owner)
        self.feedback = np.ones(n)
        if self.gs_iteration:
            self.feedback[:] = 0.0
            for u in self.units:
                for s in u.in_src:
                    if owner[s] > position[u.name]:
                        self.feedback[s] = 1.0

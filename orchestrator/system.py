"""System description for the co-simulation master.

A :class:`System` lists the FMU :class:`Component` s with their parameter
values, the :class:`Connection` s from outputs to inputs, the time grid, the
coupling :class:`Scheme` and what to record.  Everything is validated when the
objects are built (and again by :meth:`System.validate`), with
:class:`SystemDescriptionError` messages naming the field, the value and what
is allowed.  Checks that need the FMUs themselves (do the variables exist, are
they inputs/outputs, of which type) are done by :func:`orchestrator.master.run`.

The SSP 1.0 file form (``SystemStructure.ssd``) is read and written by
:mod:`orchestrator.ssd`.  The coupling conventions (input semantics of the
schemes) are in ``docs/conventions.md``, section "Coupling and input
semantics".

Only the standard library is used here.
"""
from __future__ import annotations

import difflib
import math
import numbers
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

SCHEME_KINDS = ("jacobi", "gauss-seidel", "iterative")
EXTRAPOLATIONS = ("hold", "linear", "quadratic")
#: Interface relaxations (updates) of the iterative scheme.
RELAXATIONS = ("constant", "aitken", "iqn-ils")
PLANNED_RELAXATIONS = ()
#: How the FMUs step inside one iteration of the iterative scheme.
ITERATIONS = ("jacobi", "gauss-seidel")
#: How a component reads its inputs over a step, see :class:`Component`.
INPUT_MODES = ("mean", "end")

_INT32 = (-2 ** 31, 2 ** 31 - 1)
_FORBIDDEN_IN_NAMES = set(".*?[]/ \t\n")


class SystemDescriptionError(ValueError):
    """A system description holds a value that cannot be used."""


# --------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------
def _choice(where: str, value, allowed, planned=()) -> str:
    if value in allowed:
        return value
    msg = f"{where} = {value!r} is not allowed; allowed: " + ", ".join(map(repr, allowed))
    if value in planned:
        msg += f" ({value!r} is planned but not implemented yet)"
    raise SystemDescriptionError(msg)


def _real(where: str, value, *, lo=None, hi=None, lo_open=False, allow_inf=False) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise SystemDescriptionError(f"{where} = {value!r} must be a real number")
    value = float(value)
    if math.isnan(value) or (math.isinf(value) and not allow_inf):
        raise SystemDescriptionError(f"{where} = {value!r} must be a finite number")
    if lo is not None and (value < lo or (lo_open and value == lo)):
        raise SystemDescriptionError(
            f"{where} = {value!r} must be {'>' if lo_open else '>='} {lo!r}")
    if hi is not None and value > hi:
        raise SystemDescriptionError(f"{where} = {value!r} must be <= {hi!r}")
    return value


def _integer(where: str, value, *, lo=None) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise SystemDescriptionError(f"{where} = {value!r} must be an integer")
    value = int(value)
    if lo is not None and value < lo:
        raise SystemDescriptionError(f"{where} = {value!r} must be >= {lo}")
    return value


def _name(where: str, value) -> str:
    if not isinstance(value, str) or not value:
        raise SystemDescriptionError(f"{where} = {value!r} must be a non-empty string")
    return value


def _component_name(where: str, value) -> str:
    _name(where, value)
    bad = sorted(set(value) & _FORBIDDEN_IN_NAMES)
    if bad:
        raise SystemDescriptionError(
            f"{where} = {value!r} must not contain {' '.join(map(repr, bad))} "
            "(component names are used in 'component.variable' signal names)")
    return value


def _close(name: str, candidates, n: int = 5) -> str:
    """Return ``"; close matches: a, b"`` for an error message, or ``""``."""
    near = difflib.get_close_matches(name, list(candidates), n=n, cutoff=0.5)
    return ("; close matches: " + ", ".join(map(repr, near))) if near else ""


def _parameter_value(where: str, value):
    """Normalise a parameter value to bool, int, float or str (numpy scalars too)."""
    if isinstance(value, bool) or type(value).__name__ == "bool_":
        return bool(value)
    if isinstance(value, numbers.Integral):
        value = int(value)
        if not _INT32[0] <= value <= _INT32[1]:
            raise SystemDescriptionError(
                f"{where} = {value!r} is outside the FMI Integer (int32) range")
        return value
    if isinstance(value, numbers.Real):
        value = float(value)
        if math.isnan(value):
            raise SystemDescriptionError(f"{where} = nan is not a usable parameter value")
        return value
    if isinstance(value, str):
        return value
    raise SystemDescriptionError(
        f"{where} = {value!r} has type {type(value).__name__}; allowed: float, int, bool, str")


# --------------------------------------------------------------------------
# the description
# --------------------------------------------------------------------------
@dataclass
class Component:
    """One FMU instance of the system.

    Parameters
    ----------
    name : str
        Instance name, unique in the system; no ``.``, ``*``, ``?``, ``[``,
        ``]``, ``/`` or blanks (it prefixes the signal names
        ``"name.variable"``).
    fmu_path : str or Path
        Path of the ``.fmu`` file; a relative path is taken relative to the
        current directory when the system is run.
    parameters : dict
        ``{variable name: value}`` with float, int, bool or str values, set
        before ``enterInitializationMode`` with the type the FMU declares.
    input_mode : {"mean", "end"}
        What the master gives this FMU as (held) input over a step
        ``[t_n, t_n+1]`` when it has more than the value at ``t_n``:
        ``"mean"`` (default) the mean of the input over the step, right for
        FMUs that *integrate* their inputs over the step (a structure driven
        by forces); ``"end"`` the best estimate of the input at ``t_n+1``,
        right for FMUs with *direct feedthrough* whose outputs at ``t_n+1``
        are algebraic functions of the inputs at ``t_n+1`` (a dashpot, an
        added-mass or restoring force computed from the current motion).
        See :mod:`orchestrator.stepping` for the formulas.
    """

    name: str
    fmu_path: Path
    parameters: dict = field(default_factory=dict)
    input_mode: str = "mean"

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Check and normalise the fields; raise :class:`SystemDescriptionError`."""
        _component_name("Component.name", self.name)
        if not isinstance(self.fmu_path, (str, os.PathLike)) or not str(self.fmu_path):
            raise SystemDescriptionError(
                f"Component {self.name!r}: fmu_path = {self.fmu_path!r} must be a path")
        self.fmu_path = Path(self.fmu_path)
        if not isinstance(self.parameters, dict):
            raise SystemDescriptionError(
                f"Component {self.name!r}: parameters = {self.parameters!r} must be a dict")
        params = {}
        for key, value in self.parameters.items():
            _name(f"Component {self.name!r}: parameter name", key)
            params[key] = _parameter_value(
                f"Component {self.name!r}: parameters[{key!r}]", value)
        self.parameters = params
        _choice(f"Component {self.name!r}: input_mode", self.input_mode, INPUT_MODES)


@dataclass
class Connection:
    """Output ``from_component.from_variable`` feeds input ``to_component.to_variable``."""

    from_component: str
    from_variable: str
    to_component: str
    to_variable: str

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Check the fields are non-empty strings; raise :class:`SystemDescriptionError`."""
        for attr in ("from_component", "from_variable", "to_component", "to_variable"):
            _name(f"Connection.{attr}", getattr(self, attr))
        if self.from_component == self.to_component:
            raise SystemDescriptionError(
                f"Connection {self}: from_component and to_component are both "
                f"{self.from_component!r}; a component cannot feed itself")

    def __str__(self) -> str:
        return (f"{self.from_component}.{self.from_variable} -> "
                f"{self.to_component}.{self.to_variable}")


@dataclass
class Scheme:
    """Coupling scheme settings.

    Parameters
    ----------
    kind : {"jacobi", "gauss-seidel", "iterative"}
        Jacobi (all FMUs step in parallel on the outputs at ``t_n``),
        Gauss-Seidel (FMUs step one after the other in ``order``, each using
        the new outputs of those that already stepped) or iterative (strong
        coupling: every step is repeated until the interface converges).
    order : list of str
        Stepping order for Gauss-Seidel (also inside the iterations of the
        iterative scheme with ``iteration="gauss-seidel"``), a permutation of
        all component names; empty means the order of
        :attr:`System.components`.
    extrapolation : {"hold", "linear", "quadratic"}
        Predictor for the inputs of FMUs that step before the FMUs they
        depend on (Jacobi, Gauss-Seidel leaders); for the iterative scheme
        it gives the first guess of the interface values at ``t_n+1``.
    relaxation : {"constant", "aitken", "iqn-ils"}
        Interface update of the iterative scheme: constant relaxation, Aitken's
        dynamic relaxation, or interface quasi-Newton with a least-squares
        inverse Jacobian (IQN-ILS, Degroote et al. 2009), see
        :mod:`orchestrator.relaxation` and :mod:`orchestrator.stepping`.
    omega0 : float
        Constant relaxation factor, or the factor of the first iteration of
        every step for Aitken and IQN-ILS; ``0 < omega0 <= 2``.
    tolerance : float
        Iterations stop when every iterated interface signal's residual (and,
        with ``fresh_residual``, the change of every freshly computed value) is
        at most ``tolerance`` times that signal's running magnitude.
    max_iterations : int
        Iteration cap per step (the step is then accepted with a warning).
    iteration : {"jacobi", "gauss-seidel"}
        Inside an iteration of the iterative scheme, all FMUs step on the
        current guess (``"jacobi"``, default), or they step in ``order`` and
        each takes the fresh outputs of those that stepped before it, so that
        only the values fed back to earlier FMUs are iterated and relaxed
        (``"gauss-seidel"``; this is what makes Aitken effective: a Jacobi
        iteration of two coupled blocks has a complex pair of eigenvalues that
        a scalar relaxation cannot damp).
    reuse : int
        IQN-ILS: number of past time steps whose secant pairs (difference
        columns) are kept for the least-squares model; 0 keeps only those of
        the current step.
    filter_tolerance : float
        IQN-ILS: a difference column is dropped when its part orthogonal to
        the newer columns is below ``filter_tolerance`` times its norm (QR
        filter against nearly dependent columns); ``0 < filter_tolerance <= 1``.
    fresh_residual : bool
        Gauss-Seidel iteration: the values computed fresh in an iteration (fed
        to later FMUs, so not iterated: the forces for the order hydro then
        structure) also enter the convergence test, by their change since the
        previous iteration (from the second iteration on).  Off by default
        (then only the iterated values decide).
    """

    kind: str = "gauss-seidel"
    order: list = field(default_factory=list)
    extrapolation: str = "linear"
    relaxation: str = "aitken"
    omega0: float = 0.5
    tolerance: float = 1e-8
    max_iterations: int = 20
    iteration: str = "jacobi"
    reuse: int = 0
    filter_tolerance: float = 1e-3
    fresh_residual: bool = False

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Check and normalise the fields; raise :class:`SystemDescriptionError`."""
        _choice("Scheme.kind", self.kind, SCHEME_KINDS)
        if isinstance(self.order, str) or not isinstance(self.order, (list, tuple)):
            raise SystemDescriptionError(
                f"Scheme.order = {self.order!r} must be a list of component names")
        self.order = [_name("Scheme.order entry", c) for c in self.order]
        _choice("Scheme.extrapolation", self.extrapolation, EXTRAPOLATIONS)
        _choice("Scheme.relaxation", self.relaxation, RELAXATIONS, PLANNED_RELAXATIONS)
        self.omega0 = _real("Scheme.omega0", self.omega0, lo=0.0, lo_open=True, hi=2.0)
        self.tolerance = _real("Scheme.tolerance", self.tolerance, lo=0.0, lo_open=True)
        self.max_iterations = _integer("Scheme.max_iterations", self.max_iterations, lo=1)
        _choice("Scheme.iteration", self.iteration, ITERATIONS)
        self.reuse = _integer("Scheme.reuse", self.reuse, lo=0)
        self.filter_tolerance = _real("Scheme.filter_tolerance", self.filter_tolerance,
                                      lo=0.0, lo_open=True, hi=1.0)
        if not isinstance(self.fresh_residual, bool):
            raise SystemDescriptionError(
                f"Scheme.fresh_residual = {self.fresh_residual!r} must be True or False")


@dataclass
class System:
    """A co-simulation: FMUs, connections, time grid, scheme and recording.

    Parameters
    ----------
    components : list of Component
    connections : list of Connection
        Every input is fed by at most one connection; an output may feed
        several inputs.
    start_time, stop_time, step_size : float
        The fixed communication grid ``t_n = start_time + n * step_size``;
        ``stop_time - start_time`` must be a whole number of steps.
    scheme : Scheme
    record : list of str
        Signals to record, ``"component.variable"``; the variable part may
        hold the wildcards ``*`` and ``?`` (``[`` and ``]`` are literal, so
        ``"structure.M[*]"`` means every ``M[i]``).  Empty: every output of
        every component.
    record_every : int
        Record every ``record_every``-th step (always the start and the end).
    divergence_bound : float
        A run stops with :class:`~orchestrator.errors.DivergenceError` when an
        interface value or a recorded output is non-finite or exceeds this in
        magnitude.
    name : str
        Name of the system (SSD ``name`` attributes).
    """

    components: list
    connections: list = field(default_factory=list)
    start_time: float = 0.0
    stop_time: float = 1.0
    step_size: float = 0.01
    scheme: Scheme = field(default_factory=Scheme)
    record: list = field(default_factory=list)
    record_every: int = 1
    divergence_bound: float = 1e12
    name: str = "system"

    def __post_init__(self):
        self.validate()

    # ------------------------------------------------------------------
    @property
    def n_steps(self) -> int:
        """Number of communication steps from ``start_time`` to ``stop_time``."""
        return int(round((self.stop_time - self.start_time) / self.step_size))

    def component(self, name: str) -> Component:
        """Return the component called ``name`` (``KeyError`` with close matches)."""
        for comp in self.components:
            if comp.name == name:
                return comp
        raise KeyError(f"no component {name!r}" + _close(name, self.component_names))

    @property
    def component_names(self) -> list:
        """Names of the components, in order."""
        return [c.name for c in self.components]

    @property
    def stepping_order(self) -> list:
        """The Gauss-Seidel order (``scheme.order`` or the component order)."""
        return list(self.scheme.order) if self.scheme.order else self.component_names

    # ------------------------------------------------------------------
    def validate(self) -> None:
        """Check every field and their consistency; raise :class:`SystemDescriptionError`."""
        _name("System.name", self.name)
        names = self._validate_components()
        self._validate_connections(names)
        self._validate_grid()
        self._validate_scheme(names)
        self._validate_record(names)

    def _validate_components(self) -> list:
        if not isinstance(self.components, (list, tuple)) or not self.components:
            raise SystemDescriptionError(
                f"System.components = {self.components!r} must be a non-empty list of Component")
        self.components = list(self.components)
        for comp in self.components:
            if not isinstance(comp, Component):
                raise SystemDescriptionError(
                    f"System.components entry {comp!r} is not a Component")
            comp.validate()
        names = self.component_names
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise SystemDescriptionError(f"System.components: duplicate names {dup}")
        return names

    def _validate_connections(self, names) -> None:
        if not isinstance(self.connections, (list, tuple)):
            raise SystemDescriptionError(
                f"System.connections = {self.connections!r} must be a list of Connection")
        self.connections = list(self.connections)
        fed = {}
        for conn in self.connections:
            if not isinstance(conn, Connection):
                raise SystemDescriptionError(
                    f"System.connections entry {conn!r} is not a Connection")
            conn.validate()
            for attr in ("from_component", "to_component"):
                comp = getattr(conn, attr)
                if comp not in names:
                    raise SystemDescriptionError(
                        f"Connection {conn}: {attr} = {comp!r} is not a component; "
                        f"components: {names}" + _close(comp, names))
            key = (conn.to_component, conn.to_variable)
            if key in fed:
                raise SystemDescriptionError(
                    f"input {conn.to_component}.{conn.to_variable} is fed twice: "
                    f"by {fed[key]} and by {conn}")
            fed[key] = conn

    def _validate_grid(self) -> None:
        self.start_time = _real("System.start_time", self.start_time)
        self.stop_time = _real("System.stop_time", self.stop_time)
        self.step_size = _real("System.step_size", self.step_size, lo=0.0, lo_open=True)
        if self.stop_time <= self.start_time:
            raise SystemDescriptionError(
                f"System.stop_time = {self.stop_time!r} must be > start_time = {self.start_time!r}")
        span = self.stop_time - self.start_time
        steps = span / self.step_size
        n = max(1, round(steps))
        if abs(steps - n) > 1e-9 * max(1.0, steps):
            raise SystemDescriptionError(
                f"System.step_size = {self.step_size!r} does not divide stop_time - start_time = "
                f"{span!r} ({steps:.6g} steps); the master runs on a fixed grid: use step_size = "
                f"{span / n!r} ({n} steps) or stop_time = {self.start_time + n * self.step_size!r}")

    def _validate_scheme(self, names) -> None:
        if not isinstance(self.scheme, Scheme):
            raise SystemDescriptionError(f"System.scheme = {self.scheme!r} is not a Scheme")
        self.scheme.validate()
        if self.scheme.order:
            order = self.scheme.order
            if sorted(order) != sorted(names):
                missing = [n for n in names if n not in order]
                extra = [o for o in order if o not in names]
                twice = sorted({o for o in order if order.count(o) > 1})
                raise SystemDescriptionError(
                    f"Scheme.order = {order!r} must list every component exactly once "
                    f"(components: {names}; missing: {missing}; unknown: {extra}; "
                    f"repeated: {twice})")

    def _validate_record(self, names) -> None:
        if isinstance(self.record, str) or not isinstance(self.record, (list, tuple)):
            raise SystemDescriptionError(
                f"System.record = {self.record!r} must be a list of 'component.variable' strings")
        self.record = list(self.record)
        for pattern in self.record:
            comp, _ = split_signal(pattern, where="System.record entry")
            if comp not in names:
                raise SystemDescriptionError(
                    f"System.record entry {pattern!r}: {comp!r} is not a component; "
                    f"components: {names}" + _close(comp, names))
        self.record_every = _integer("System.record_every", self.record_every, lo=1)
        self.divergence_bound = _real("System.divergence_bound", self.divergence_bound,
                                      lo=0.0, lo_open=True, allow_inf=True)


# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------
def connect_arrays(from_component: str, from_array: str, to_component: str,
                   to_array: str, n: int, start: int = 1) -> list:
    """Connections of the elements of an array output to an array input.

    pythonfmu FMUs have no arrays; vectors are scalars named ``v[1]``,
    ``v[2]`` ... .  ``connect_arrays("structure", "v", "hydro", "v", 3)``
    returns the connections ``structure.v[i] -> hydro.v[i]`` for i = 1..3.

    Parameters
    ----------
    from_component, from_array : str
        Source component and array name (without brackets).
    to_component, to_array : str
        Destination component and array name.
    n : int
        Number of elements, >= 1.
    start : int
        Index of the first element (1 for FMI-style names).

    Returns
    -------
    list of Connection
    """
    n = _integer("connect_arrays n", n, lo=1)
    start = _integer("connect_arrays start", start)
    for where, arr in (("from_array", from_array), ("to_array", to_array)):
        _name(f"connect_arrays {where}", arr)
        if "[" in arr or "]" in arr:
            raise SystemDescriptionError(
                f"connect_arrays {where} = {arr!r}: give the array name without brackets")
    return [Connection(from_component, f"{from_array}[{i}]", to_component, f"{to_array}[{i}]")
            for i in range(start, start + n)]


def split_signal(signal: str, where: str = "signal") -> tuple:
    """Split ``"component.variable"`` at the first dot into ``(component, variable)``."""
    if not isinstance(signal, str) or "." not in signal:
        raise SystemDescriptionError(
            f"{where} {signal!r} must be 'component.variable'")
    comp, var = signal.split(".", 1)
    if not comp or not var:
        raise SystemDescriptionError(f"{where} {signal!r} must be 'component.variable'")
    return comp, var


def glob_regex(pattern: str) -> re.Pattern:
    """Compile a signal glob: ``*`` any run of characters, ``?`` one; the rest literal."""
    parts = []
    for ch in pattern:
        parts.append(".*" if ch == "*" else "." if ch == "?" else re.escape(ch))
    return re.compile("".join(parts) + r"\Z", re.DOTALL)


def match_variables(pattern: str, names) -> list:
    """Names (in their given order) that the variable glob ``pattern`` matches."""
    rx = glob_regex(pattern)
    return [n for n in names if rx.match(n)]

"""Run a system in other masters (libcosim, fmpy's SSP runner) and compare the results.

The same exported system (:mod:`orchestrator.export`) is run by

* :func:`run_jacobi`: the orchestrator's own Jacobi/hold run (what a foreign
  fixed-step master does);
* :func:`run_libcosim`: DNV's libcosim (libcosimpy), from the OSP-IS or the
  SSP loader; :func:`run_fmus_libcosim` runs unconnected FMUs side by side;
* :func:`run_fmpy_ssp`: ``fmpy.ssp.simulate_ssp``.

Each returns ``{"time": (N,), signal: (N,)}`` for steps 1..N (the initial row
is left out, as the other masters do not report it); :func:`compare` gives
the differences of two such dicts.  ``signals`` are ``"component.variable"``
globs of outputs; by default the system's recorded signals (every output when
it records everything).
"""
from __future__ import annotations

import copy
import sys
from pathlib import Path

import numpy as np

from .export import OSP_FILE, Exported
from .hosting import forget_fmu_modules
from .master import run
from .ssd import SSD_NAME
from .system import System, SystemDescriptionError, split_signal
from .variables import expand_signals


def _n_steps(system: System, n_steps):
    return system.n_steps if n_steps is None else int(n_steps)


def _signals(system: System, signals) -> list:
    """The signal globs to record: ``signals``, or what the system records (or every output)."""
    if signals is not None:
        return list(signals)
    return list(system.record) or [f"{c.name}.*" for c in system.components]


def run_jacobi(system: System, signals=None, n_steps=None) -> dict:
    """The orchestrator's run (the exported scheme: Jacobi, hold) of ``system``.

    Returns ``{"time": (N,), signal: (N,)}`` for steps 1..N (the initial row is
    left out, as the other masters do not report it).
    """
    s = copy.deepcopy(system)
    signals = _signals(s, signals)
    n = _n_steps(s, n_steps)
    s.stop_time = s.start_time + n * s.step_size
    s.record = list(signals)
    s.record_every = 1
    if (s.scheme.kind, s.scheme.extrapolation) != ("jacobi", "hold"):
        raise SystemDescriptionError(
            f"{s.name}: scheme {s.scheme.kind}/{s.scheme.extrapolation}; exported systems "
            "are Jacobi/hold (what foreign fixed-step masters do)")
    before = set(sys.modules)
    try:
        ds = run(s)
    finally:
        forget_fmu_modules(before)
    names = expand_signals(s, signals)
    out = {"time": ds["time"].values[1:]}
    out.update({k: ds[k].values[1:] for k in names})
    return out


def _step_libcosim(ex, obs, index: dict, plan: dict, signals, n: int) -> dict:
    """Step a libcosim execution ``n`` times, reading the ``plan`` after each step."""
    from libcosimpy._internal import get_last_error_message
    out = {s: np.empty(n) for s in signals}
    time = np.empty(n)
    for k in range(n):
        if not ex.step(1):
            raise RuntimeError(f"libcosim step {k + 1} failed: {get_last_error_message()}")
        time[k] = ex.status().current_time / 1e9
        for comp, items in plan.items():
            vals = obs.last_real_values(index[comp], [r for _, r in items])
            for (s, _), v in zip(items, vals):
                out[s][k] = v
    out["time"] = time
    return out


def _libcosim_execution(e: Exported, loader: str):
    """The libcosim execution of an opened export, from the OSP-IS or the SSP loader."""
    from libcosimpy.CosimExecution import CosimExecution
    h_ns = round(e.system.step_size * 1e9)
    if loader == "auto":
        loader = "osp" if e.kind == "osp" else "ssp"
    if loader == "osp":
        if not (e.dir / OSP_FILE).is_file():
            raise FileNotFoundError(f"{e.dir} has no {OSP_FILE}")
        return CosimExecution.from_osp_config_file(str(e.dir / OSP_FILE))
    if loader == "ssp":
        src = e.path if e.kind == "ssp" else e.dir / SSD_NAME
        return CosimExecution.from_ssp_file(str(src), step_size=h_ns)
    raise ValueError(f"loader = {loader!r}; allowed 'auto', 'osp', 'ssp'")


def run_libcosim(path, signals=None, n_steps=None, loader: str = "auto",
                 log_level: str = "WARNING") -> dict:
    """Run an exported system in libcosim (libcosimpy), fixed step, and record signals.

    Parameters
    ----------
    path : path
        A ``.ssp`` archive, a folder with ``OspSystemStructure.xml`` and/or
        ``SystemStructure.ssd``, or one of those files.
    signals : list of str, optional
        ``"component.variable"`` globs, recorded after every step with a
        last-value observer; default: the system's recorded signals.
    n_steps : int, optional
        Default: the system's ``(stop - start) / step``.
    loader : {"auto", "osp", "ssp"}
        ``from_osp_config_file`` or ``from_ssp_file`` (with the step in ns);
        "auto": OSP-IS when the folder has it, SSP otherwise.

    Returns
    -------
    dict
        ``{"time": (N,), signal: (N,)}`` for steps 1..N, time in s.
    """
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import get_last_error_message
    log_output_level(getattr(CosimLogLevel, log_level.upper()))
    before = set(sys.modules)
    with Exported(path) as e:
        system = e.system
        n = _n_steps(system, n_steps)
        ex = _libcosim_execution(e, loader)
        obs = CosimObserver.create_last_value()
        if not ex.add_observer(obs):
            raise RuntimeError(f"libcosim: add_observer failed: {get_last_error_message()}")
        names = expand_signals(system, _signals(system, signals))
        index, refs = {}, {}
        for comp in {split_signal(s)[0] for s in names}:
            idx = ex.slave_index_from_instance_name(comp)
            if idx is None:
                raise RuntimeError(f"libcosim execution has no simulator {comp!r}")
            index[comp] = idx
            refs[comp] = {v.name.decode(): v.reference for v in ex.slave_variables(idx)}
        plan = {}
        for s in names:
            comp, var = split_signal(s)
            plan.setdefault(comp, []).append((s, refs[comp][var]))
        out = _step_libcosim(ex, obs, index, plan, names, n)
        del ex, obs
    forget_fmu_modules(before)
    return out


def run_fmus_libcosim(fmus: dict, step_size: float, n_steps: int, signals,
                      initial_values: dict | None = None, log_level: str = "WARNING") -> dict:
    """Run unconnected FMUs side by side in one libcosim execution.

    Parameters
    ----------
    fmus : dict
        ``{instance name: FMU path}``, added with ``CosimLocalSlave``.
    step_size : float
        s (should be a :func:`~orchestrator.export.libcosim_step`).
    signals : list of str
        ``"instance.variable"`` (exact names) recorded after every step.
    initial_values : dict
        ``{instance: {variable: value}}`` (Real, Integer or Boolean), set as
        libcosim initial values (inputs then stay at them).

    Returns ``{"time": (N,), signal: (N,)}``.
    """
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    from libcosimpy._internal import get_last_error_message
    log_output_level(getattr(CosimLogLevel, log_level.upper()))
    before = set(sys.modules)
    ex = CosimExecution.from_step_size(round(step_size * 1e9))
    slaves, index, vrs = [], {}, {}
    for name, path in fmus.items():
        slave = CosimLocalSlave(fmu_path=str(Path(path).resolve()), instance_name=name)
        idx = ex.add_local_slave(slave)
        if idx < 0:
            raise RuntimeError(f"libcosim: cannot add {path}: {get_last_error_message()}")
        slaves.append(slave)
        index[name] = idx
        md = read_model_description(str(path))
        vrs[name] = {v.name: (v.valueReference, v.type) for v in md.modelVariables}
    for name, values in (initial_values or {}).items():
        for var, value in values.items():
            vr, typ = vrs[name][var]
            setter = {"Real": ex.real_initial_value, "Integer": ex.integer_initial_value,
                      "Boolean": ex.boolean_initial_value}[typ]
            if not setter(index[name], vr, value):
                raise RuntimeError(f"libcosim: initial value {name}.{var} = {value!r}: "
                                   f"{get_last_error_message()}")
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    plan = {}
    for s in signals:
        comp, var = split_signal(s)
        plan.setdefault(comp, []).append((s, vrs[comp][var][0]))
    out = _step_libcosim(ex, obs, index, plan, signals, n_steps)
    del ex, obs, slaves
    forget_fmu_modules(before)
    return out


def fmpy_parameter_set(ssp):
    """The SSD's component parameter bindings as the one ``parameter_set`` that
    ``fmpy.ssp.simulate_ssp`` takes (names prefixed ``component.``).

    fmpy's runner ignores the ParameterBindings of the SSD itself; and it
    sets a Boolean as ``value != 0.0``, so the string ``"false"`` would give
    true: Booleans are passed as 0.0 / 1.0.
    """
    from fmpy.ssp.ssd import Parameter, ParameterSet, find_components, read_ssd as fmpy_read
    ssd = fmpy_read(str(ssp))
    params = []
    for comp in find_components(ssd.system):
        for binding in comp.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    value = p.value
                    if p.type == "Boolean":
                        value = 1.0 if str(value).strip() in ("true", "1") else 0.0
                    params.append(Parameter(name=f"{comp.name}.{p.name}", type=p.type,
                                            value=value))
    return ParameterSet(name="exported", parameters=params)


def run_fmpy_ssp(ssp, signals=None, n_steps=None) -> dict:
    """Run an exported ``.ssp`` with ``fmpy.ssp.simulate_ssp`` (its own Jacobi loop).

    What fmpy's SSP runner does (fmpy 0.3.32, ``fmpy/ssp/simulation.py``):
    every connector starts at 0.0 (no initial exchange), all FMUs step on the
    connector values of the previous step (Jacobi, hold), ``step_size`` and
    ``stop_time`` are arguments (the DefaultExperiment is ignored; the
    default step is stop_time / 100), the loop is ``while time < stop_time:
    ... time += step_size`` (accumulated, so it may do one step more), the
    SSD's ParameterBindings are not applied (only a ``parameter_set``
    argument, see :func:`fmpy_parameter_set`), and each result row is
    labelled with the *start* time of the step while holding the outputs at
    its end.  Only connectors are recorded (the export adds output
    connectors for the recorded signals).

    Returns ``{"time": (N,), signal: (N,)}`` for steps 1..N with the end times.
    """
    from fmpy.ssp.simulation import simulate_ssp
    with Exported(ssp) as e:
        system = e.system
        names = expand_signals(system, _signals(system, signals))
    n = _n_steps(system, n_steps)
    h = system.step_size
    before = set(sys.modules)
    try:
        res = simulate_ssp(str(ssp), start_time=system.start_time,
                           stop_time=system.start_time + n * h, step_size=h,
                           parameter_set=fmpy_parameter_set(ssp))
    finally:
        forget_fmu_modules(before)
    if len(res) < n:
        raise RuntimeError(f"fmpy's SSP runner returned {len(res)} rows for {n} steps")
    missing = [s for s in names if s not in res.dtype.names]
    if missing:
        raise RuntimeError(f"fmpy's SSP runner recorded no {missing[:3]} (not connectors)")
    out = {"time": res["time"][:n] + h}
    out.update({s: np.asarray(res[s][:n], float) for s in names})
    out["rows"] = len(res)
    return out


def compare(a: dict, b: dict, signals=None) -> dict:
    """Differences of two run dicts (``b`` is the reference).

    For each signal ``max_n |a_n - b_n| / max_n |b_n|`` (each signal against its
    own magnitude: a pointwise relative difference is meaningless at zero
    crossings) and the number of steps where the two are not bit-identical.

    Returns ``{"max_rel": float, "signal": worst signal, "steps": N,
    "not_identical": int, "per_signal": {signal: rel}, "max_time_diff": float}``.
    """
    signals = signals or [k for k in b if k not in ("time", "rows") and k in a]
    n = min(len(a["time"]), len(b["time"]))
    per, not_identical = {}, 0
    for s in signals:
        x, y = np.asarray(a[s][:n]), np.asarray(b[s][:n])
        scale = max(float(np.max(np.abs(y))), np.finfo(float).tiny)
        per[s] = float(np.max(np.abs(x - y)) / scale)
        not_identical += int(np.count_nonzero(x != y))
    worst = max(per, key=per.get)
    return dict(max_rel=per[worst], signal=worst, steps=n, not_identical=not_identical,
                per_signal=per,
                max_time_diff=float(np.max(np.abs(np.asarray(a["time"][:n])
                                                  - np.asarray(b["time"][:n])))))

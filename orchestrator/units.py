"""One FMU of a run: :class:`_Unit`, an fmpy ``FMU2Slave`` with its exchange buffers.

The master (:mod:`orchestrator.master`) steps the FMUs by calling the shared
library's ``fmi2SetReal``, ``fmi2DoStep`` and ``fmi2GetReal`` (and the Integer and
Boolean getters of the recorder) directly, as ctypes function pointers bound by
:meth:`_Unit.bind` with every argument prebuilt (the component, the preallocated
value-reference and value arrays of :meth:`_Unit.build_buffers`, their lengths):
no fmpy Python wrapper, no argument conversion, nothing allocated per step.  The
status is checked as fmpy does (:func:`check_status`: ``FMICallException`` for
anything worse than a warning).  The calls keep the GIL (the FMUs run Python in
this process; releasing it and taking it back in the FMU costs a round trip
per call); set ``ORCHESTRATOR_RELEASE_GIL=1`` for FMUs that block.  The life
cycle (instantiate, initialise, terminate, free) stays with fmpy.

Here also: reading and checking the model description (:func:`load_unit`),
typing parameter values (:func:`coerce_parameter`), the FMI callbacks whose
logger keeps the last messages of each FMU (:func:`fmi_callbacks`) and the
per-process reuse of an FMU's unpacked folder (:func:`unpacked`).
"""
from __future__ import annotations

import collections
import ctypes
import difflib
import logging
import os
from pathlib import Path

import numpy as np

import fmpy
from fmpy.fmi2 import (FMU2Slave, fmi2Boolean, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE, fmi2Integer, fmi2Real,
                       fmi2ValueReference)

from fmpy.fmi1 import FMICallException

from .hosting import model_description, release_unpacked, unpacked
from .system import SystemDescriptionError

# the messages of a run go to the master's logger, whichever module sends them
LOG = logging.getLogger("orchestrator.master")

_STATUS = {0: "ok", 1: "warning", 2: "discard", 3: "error", 4: "fatal", 5: "pending"}


def _close(name, candidates) -> str:
    near = difflib.get_close_matches(name, list(candidates), n=5, cutoff=0.5)
    return ("; close matches: " + ", ".join(map(repr, near))) if near else "; no close matches"


def _ctypes_array(ctype, values=()):
    values = list(values)
    return (ctype * max(1, len(values)))(*values)


#: calls of the hot path keep the GIL unless this is set (see the module docstring)
_RELEASE_GIL = os.environ.get("ORCHESTRATOR_RELEASE_GIL", "") not in ("", "0")
_PROTO = (ctypes.CFUNCTYPE if _RELEASE_GIL else ctypes.PYFUNCTYPE)(ctypes.c_int)


def raw_function(fmu, name: str):
    """``name`` of the FMU's shared library as a ctypes function pointer without argument
    conversion (the caller passes ctypes objects) returning the fmi2Status as an int."""
    address = ctypes.cast(getattr(fmu.dll, name), ctypes.c_void_p).value
    f = _PROTO(address)
    f.argtypes = None
    return f


def check_status(status: int, function: str) -> None:
    """Raise ``FMICallException`` for a status worse than fmi2Warning, as fmpy does."""
    if status > 1:
        raise FMICallException(function=function, status=status)


def load_unit(comp, kind: str) -> "_Unit":
    """A :class:`_Unit` for ``comp`` after checking its FMU for a run of scheme ``kind``."""
    path = Path(comp.fmu_path).expanduser()
    if not path.is_file():
        raise SystemDescriptionError(
            f"component {comp.name!r}: fmu_path = {str(comp.fmu_path)!r} does not exist")
    try:
        md = model_description(path)
    except Exception as exc:
        raise SystemDescriptionError(
            f"component {comp.name!r}: cannot read the model description of "
            f"{path}: {exc}") from exc
    if md.fmiVersion != "2.0" or md.coSimulation is None:
        raise SystemDescriptionError(
            f"component {comp.name!r}: {path.name} is not an FMI 2.0 co-simulation FMU "
            f"(fmiVersion {md.fmiVersion}, coSimulation "
            f"{'yes' if md.coSimulation else 'no'})")
    if kind == "iterative" and not md.coSimulation.canGetAndSetFMUstate:
        raise SystemDescriptionError(
            f"Scheme.kind = 'iterative' needs FMUs that can get and set their state; "
            f"component {comp.name!r} ({path.name}) has canGetAndSetFMUstate = false")
    return _Unit(comp, md, path)


def coerce_parameter(u, name, ftype, value):
    """``value`` as the Python type of FMI type ``ftype`` (no silent conversions)."""
    bad = SystemDescriptionError(
        f"{u.where()}: parameter {name!r} = {value!r} ({type(value).__name__}) does not fit "
        f"its FMI type {ftype}")
    if ftype == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise bad
        return float(value)
    if ftype in ("Integer", "Enumeration"):
        if isinstance(value, bool):
            raise bad
        if isinstance(value, float) and value.is_integer():
            return int(value)
        if not isinstance(value, int):
            raise bad
        return value
    if ftype == "Boolean":
        if isinstance(value, bool):
            return value
        if isinstance(value, int) and value in (0, 1):
            return bool(value)
        raise bad
    if ftype == "String":
        if not isinstance(value, str):
            raise bad
        return value
    raise SystemDescriptionError(f"{u.where()}: parameter {name!r} has unsupported type {ftype}")


def fmi_callbacks(by_name: dict):
    """FMI 2 callback functions whose logger logs and keeps each unit's messages.

    Returns ``(callbacks, logger)``; the caller keeps both alive while the
    instances live.  ``by_name``: ``{instance name: _Unit}``.
    """
    def logger(env, instance_name, status, category, message):
        try:
            name = instance_name.decode("utf-8", "replace") if instance_name else "?"
            text = message.decode("utf-8", "replace") if message else ""
            level = (logging.DEBUG if status == 0 else
                     logging.WARNING if status in (1, 2) else logging.ERROR)
            LOG.log(level, "FMU %s [%s]: %s", name, _STATUS.get(status, status), text)
            unit = by_name.get(name)
            if unit is not None:
                unit.log.append(f"[{_STATUS.get(status, status)}] {text}")
        except Exception:   # never raise into C
            pass

    logger_c = fmi2CallbackLoggerTYPE(logger)
    cb = fmi2CallbackFunctions()
    cb.logger = logger_c
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
    try:       # formats the variadic message in C (as fmpy does)
        from fmpy.logging import addLoggerProxy
        addLoggerProxy(ctypes.byref(cb))
    except Exception as exc:   # pragma: no cover - platform without the proxy
        LOG.debug("fmpy logger proxy unavailable (%s); FMU messages unformatted", exc)
    return cb, logger_c


class _Unit:
    """An FMU instance with its preallocated exchange buffers."""

    def __init__(self, comp, md, fmu_path: Path):
        self.name = comp.name
        self.comp = comp
        self.md = md
        self.fmu_path = fmu_path
        self.vars = {v.name: v for v in md.modelVariables}
        self.end_mode = comp.input_mode == "end"
        self.fmu = None
        self.unzip_dir = None
        self.state = "none"           # none, instantiated, initializing, initialized, error
        self.log = collections.deque(maxlen=20)
        # filled by the master
        self.in_names, self.in_src = [], np.zeros(0, dtype=np.intp)
        self.out_names, self.if_slice = [], slice(0, 0)
        self.rec_real, self.rec_int, self.rec_bool = [], [], []

    # -- describing -------------------------------------------------------
    def where(self) -> str:
        return f"component {self.name!r} ({self.fmu_path.name})"

    def variable(self, name: str, what: str, causalities=None, types=None):
        var = self.vars.get(name)
        if var is None:
            raise SystemDescriptionError(
                f"{self.where()}: unknown {what} {name!r}" + _close(name, self.vars))
        if causalities is not None and var.causality not in causalities:
            raise SystemDescriptionError(
                f"{self.where()}: {what} {name!r} has causality {var.causality!r}; "
                f"needed: {' or '.join(causalities)}")
        if types is not None and var.type not in types:
            raise SystemDescriptionError(
                f"{self.where()}: {what} {name!r} has type {var.type}; needed: {' or '.join(types)}")
        return var

    # -- buffers ------------------------------------------------------------
    def build_buffers(self):
        """Value-reference arrays, value arrays and numpy views, built once."""
        vr = lambda names: [self.vars[n].valueReference for n in names]
        self.n_in = len(self.in_names)
        self.in_vr = _ctypes_array(fmi2ValueReference, vr(self.in_names))
        self.in_val = _ctypes_array(fmi2Real, [0.0] * self.n_in)
        self.in_np = np.ctypeslib.as_array(self.in_val)[:self.n_in]
        self.n_out = len(self.out_names)
        self.out_vr = _ctypes_array(fmi2ValueReference, vr(self.out_names))
        self.out_val = _ctypes_array(fmi2Real, [0.0] * self.n_out)
        self.out_np = np.ctypeslib.as_array(self.out_val)[:self.n_out]
        self.out_abs = np.zeros(self.n_out)
        n_if = self.if_slice.stop - self.if_slice.start
        self.n_if_out = n_if
        self.out_if = self.out_np[:n_if]
        self.rec_real_pos = np.array([self.out_names.index(n) for n in self.rec_real],
                                     dtype=np.intp)
        self.n_ri, self.n_rb = len(self.rec_int), len(self.rec_bool)
        self.ri_vr = _ctypes_array(fmi2ValueReference, vr(self.rec_int))
        self.ri_val = _ctypes_array(fmi2Integer, [0] * self.n_ri)
        self.ri_np = np.ctypeslib.as_array(self.ri_val)[:self.n_ri]
        self.rb_vr = _ctypes_array(fmi2ValueReference, vr(self.rec_bool))
        self.rb_val = _ctypes_array(fmi2Boolean, [0] * self.n_rb)
        self.rb_np = np.ctypeslib.as_array(self.rb_val)[:self.n_rb]

    # -- life cycle -----------------------------------------------------------
    def instantiate(self, callbacks):
        """Unpack (once per process, :func:`unpacked`), load and instantiate the FMU (with
        logging on)."""
        self.unzip_dir = unpacked(self.fmu_path)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip_dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=self.name)
        self.fmu.instantiate(callbacks=callbacks, loggingOn=True)

    def bind(self):
        """The FMI functions of the hot path as raw ctypes pointers, their arguments
        prebuilt (see the module docstring; the caller checks the status with
        :func:`check_status`)."""
        f = self.fmu
        self.cv = ctypes.c_void_p(f.component)
        self.fmi_set_real = raw_function(f, "fmi2SetReal")
        self.fmi_get_real = raw_function(f, "fmi2GetReal")
        self.fmi_get_integer = raw_function(f, "fmi2GetInteger")
        self.fmi_get_boolean = raw_function(f, "fmi2GetBoolean")
        self.fmi_do_step = raw_function(f, "fmi2DoStep")
        self.c_n_in = ctypes.c_size_t(self.n_in)
        self.c_n_out = ctypes.c_size_t(self.n_out)
        self.c_n_if_out = ctypes.c_size_t(self.n_if_out)
        self.c_n_ri = ctypes.c_size_t(self.n_ri)
        self.c_n_rb = ctypes.c_size_t(self.n_rb)
        self.c_t = ctypes.c_double(0.0)         # doStep's communication point
        self.c_h = ctypes.c_double(0.0)         # and step size
        self.c_flag = (ctypes.c_int(0), ctypes.c_int(1))   # noSetFMUStatePriorToCurrentPoint

    def release(self):
        """Terminate and free the instance as far as its state allows (its unpacked folder
        stays for the next run of the process: :func:`release_unpacked`)."""
        if self.state == "fatal":
            # FMI 2.0: after fmi2Fatal no function of the instance may be called, not
            # even fmi2FreeInstance; the instance is leaked on purpose.  (pythonfmu
            # 0.7.0 would double-free its Python objects in fmi2FreeInstance after a
            # Python exception and crash the process later, in garbage collection.)
            LOG.debug("%s returned fmi2Fatal: instance left allocated", self.name)
            self.fmu = None
        if self.fmu is not None and self.state == "none":    # library loaded, no instance
            try:
                self.fmu.freeLibrary()
            except Exception as exc:
                LOG.debug("freeLibrary of %s failed: %s", self.name, exc)
            self.fmu = None
        if self.fmu is not None:
            if self.state in ("initializing", "initialized"):
                try:
                    self.fmu.terminate()
                except Exception as exc:
                    LOG.debug("terminate of %s failed: %s", self.name, exc)
            try:
                self.fmu.freeInstance()
            except Exception as exc:
                LOG.debug("freeInstance of %s failed: %s", self.name, exc)
            self.fmu = None
        if self.unzip_dir is not None:
            release_unpacked(self.unzip_dir)
            self.unzip_dir = None

"""The compiled time loop of the explicit schemes, for FMUs that run no Python.

With FMUs whose binaries are compiled code (no pythonfmu FMU: they run this process's
interpreter), a co-simulation's time is the Python master's own: about 20 us a step of
ctypes calls and numpy copies around FMU steps of a few microseconds.  ``fastloop.c``
is that loop (:meth:`orchestrator.master._Master._simulate` with
:meth:`~orchestrator.stepping._Stepping._step_explicit`) in C, operation for operation:
the same FMI calls in the same order with the same arguments, the same products and sums
(compiled with ``-ffp-contract=off``), on the master's own arrays and ctypes buffers.
The results are bit-identical to the Python loop's (tested), so the choice is a matter
of speed only.

:func:`plan` decides per run (the master calls it once the FMUs are instantiated):

* the scheme is Jacobi or Gauss-Seidel (the iterative scheme saves and restores FMU
  states and relaxes in numpy: the Python loop);
* no FMU is a Python FMU (``generationTool`` pythonfmu's), unless
  ``ORCHESTRATOR_LOOP=compiled``; ``ORCHESTRATOR_LOOP=python`` never uses it;
* the loop library is compiled: with the system's ``cc`` (``$CC`` if set), once per
  source and flags, cached in ``$ORCHESTRATOR_CACHE`` (default
  ``~/.cache/orchestrator``), written beside and moved in place.  Without a compiler, or
  when the compile or the load fails, the Python loop runs (logged once per process).

The loop runs in chunks that end where the Python loop reports progress (every
``n_steps // 200`` steps) and at most every :data:`CHUNK` steps; between chunks the
progress is reported and a pending Ctrl-C / SIGTERM is raised
(:mod:`orchestrator.interrupt`), with the records consistent, as after a Python step.
An FMI status worse than warning, or a divergence, stops the chunk at the step and the
master raises the same :class:`~orchestrator.errors.FMUError` or
:class:`~orchestrator.errors.DivergenceError` as from its own loop.
"""
from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

# the messages of a run go to the master's logger, whichever module sends them
LOG = logging.getLogger("orchestrator.master")

SOURCE = Path(__file__).with_name("fastloop.c")
#: optimised, no FMA contraction (the rounding of numpy's separate multiply and add)
CFLAGS = ["-O2", "-std=c99", "-ffp-contract=off", "-fPIC", "-shared"]
#: the environment variable that chooses the loop: auto (default), python, compiled
LOOP_VARIABLE = "ORCHESTRATOR_LOOP"
LOOPS = ("auto", "python", "compiled")
#: the longest chunk of steps between two returns to Python (signals, progress)
CHUNK = 4096
#: the call names of fastloop.c's CALL_* codes (as fmpy names them in its exceptions)
CALLS = ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean")
DONE, FMI_FAILED, DIVERGED = 0, 1, 2

_i64, _dbl, _p = ctypes.c_int64, ctypes.c_double, ctypes.c_void_p


class _UnitC(ctypes.Structure):
    _fields_ = [("component", _p), ("set_real", _p), ("get_real", _p),
                ("get_integer", _p), ("get_boolean", _p), ("do_step", _p),
                ("n_in", _i64), ("in_vr", _p), ("in_val", _p), ("in_src", _p),
                ("end_mode", _i64), ("n_out", _i64), ("n_if_out", _i64), ("out_vr", _p),
                ("out_val", _p), ("if_start", _i64), ("end_fresh", _i64),
                ("mean_fresh", _i64), ("c0", _i64), ("c1", _i64), ("c2", _i64),
                ("c3", _i64), ("rec_real_pos", _p), ("n_ri", _i64), ("n_rb", _i64),
                ("ri_vr", _p), ("ri_val", _p), ("rb_vr", _p), ("rb_val", _p)]


class _LoopC(ctypes.Structure):
    _fields_ = [("n_units", _i64), ("units", _p), ("sequence", _p), ("gauss_seidel", _i64),
                ("n_if", _i64), ("U_hist", _p), ("Y", _p), ("W_mean", _p), ("W_end", _p),
                ("scratch", _p), ("mean_weights", _p), ("end_weights", _p),
                ("follower_weights", _p), ("p_max", _i64), ("pred_mean", _i64),
                ("pred_end", _i64), ("t0", _dbl), ("h", _dbl), ("n_steps", _i64),
                ("every", _i64), ("bound", _dbl), ("rec", _p), ("n_cols", _i64),
                ("rec_time", _p), ("rec_iter", _p), ("rec_res", _p), ("row", _i64),
                ("recording", _i64), ("fail_unit", _i64), ("fail_call", _i64),
                ("fail_status", _i64), ("fail_step", _i64)]


# --------------------------------------------------------------------------
# the library: compiled once, cached
# --------------------------------------------------------------------------
_LIBRARY = None            # the loaded function, False once it failed in this process
_SUFFIX = ".dll" if sys.platform == "win32" else ".dylib" if sys.platform == "darwin" else ".so"


def cache_dir() -> Path:
    """``$ORCHESTRATOR_CACHE``, else ``$XDG_CACHE_HOME/orchestrator`` (``~/.cache``)."""
    root = os.environ.get("ORCHESTRATOR_CACHE")
    if root:
        return Path(root)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "orchestrator"


def _compiler():
    cc = os.environ.get("CC") or "cc"
    return shutil.which(cc)


def _compile() -> Path:
    """The loop library, compiled with the system's C compiler unless cached (raises
    ``RuntimeError`` naming what failed)."""
    cc = _compiler()
    if cc is None:
        raise RuntimeError(f"no C compiler ({os.environ.get('CC') or 'cc'} not on PATH)")
    key = hashlib.sha256(SOURCE.read_bytes() + " ".join([cc] + CFLAGS).encode()).hexdigest()
    out = cache_dir() / f"fastloop_{key[:12]}{_SUFFIX}"
    if out.is_file():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(f".{out.name}.{os.getpid()}")
    cmd = [cc, *CFLAGS, str(SOURCE), "-o", str(partial), "-lm"]
    LOG.debug("compiling the master's loop: %s", " ".join(cmd))
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0 or not partial.is_file():
        partial.unlink(missing_ok=True)
        first = (res.stderr or res.stdout).strip().splitlines()
        raise RuntimeError(f"{' '.join(cmd[:1])} failed: {first[0] if first else 'no output'}")
    os.replace(partial, out)
    return out


def library():
    """``fastloop_run`` of the loop library, or None (no compiler, a failed compile or
    load: logged once per process, and the Python loop runs)."""
    global _LIBRARY
    if _LIBRARY is None:
        try:
            lib = ctypes.CDLL(str(_compile()))
            f = lib.fastloop_run
            f.argtypes = [ctypes.POINTER(_LoopC), _i64, _i64]
            f.restype = ctypes.c_int
            _LIBRARY = (lib, f)
        except Exception as exc:
            LOG.info("the master's compiled loop is not available (%s): the Python loop "
                     "runs (same results)", exc)
            _LIBRARY = False
    return _LIBRARY[1] if _LIBRARY else None


def choice(loop=None) -> str:
    """``loop``, or ``$ORCHESTRATOR_LOOP`` (default "auto"), checked."""
    if loop is None:
        value = os.environ.get(LOOP_VARIABLE, "auto") or "auto"
        if value not in LOOPS:
            raise ValueError(f"{LOOP_VARIABLE} = {value!r}; allowed: {', '.join(LOOPS)}")
        return value
    if loop not in LOOPS:
        raise ValueError(f"loop = {loop!r}; allowed: {', '.join(LOOPS)}")
    return loop


def is_python_fmu(md) -> bool:
    """A pythonfmu FMU (its code runs in this process's interpreter)."""
    return (md.generationTool or "").lower().startswith("pythonfmu")


def plan(master, loop: str):
    """A :class:`CompiledLoop` for ``master``'s run, or None for the Python loop.

    ``loop``: "auto", "python" or "compiled" (:func:`choice`)."""
    if loop == "python":
        return None
    if master.kind not in ("jacobi", "gauss-seidel"):
        LOG.debug("the %s scheme runs the Python loop (FMU states, relaxation)", master.kind)
        return None
    python = [u.name for u in master.units if is_python_fmu(u.md)]
    if python and loop == "auto":
        return None
    f = library()
    if f is None:
        return None
    return CompiledLoop(master, f)


def _address(obj) -> int:
    if isinstance(obj, np.ndarray):
        return obj.ctypes.data
    return ctypes.addressof(obj)


class CompiledLoop:
    """fastloop.c bound to one master's arrays, buffers and FMU functions."""

    def __init__(self, master, function):
        m = self.master = master
        self.function = function
        self.keep = []                   # arrays the C structs point into
        index = {u.name: i for i, u in enumerate(m.units)}
        fresh = {u.name: (e, mf) for u, e, mf in m._xplan[2]}
        units = (_UnitC * max(1, len(m.units)))()
        for i, u in enumerate(m.units):
            c = units[i]
            fn = lambda name: ctypes.cast(getattr(u.fmu.dll, name), _p).value
            c.component = u.fmu.component
            c.set_real, c.get_real = fn("fmi2SetReal"), fn("fmi2GetReal")
            c.get_integer, c.get_boolean = fn("fmi2GetInteger"), fn("fmi2GetBoolean")
            c.do_step = fn("fmi2DoStep")
            src = np.ascontiguousarray(u.in_src, dtype=np.int64)
            pos = np.ascontiguousarray(u.rec_real_pos, dtype=np.int64)
            self.keep += [src, pos]
            c.n_in, c.in_vr, c.in_val, c.in_src = (u.n_in, _address(u.in_vr),
                                                   _address(u.in_val), _address(src))
            c.end_mode = int(u.end_mode)
            c.n_out, c.n_if_out = u.n_out, u.n_if_out
            c.out_vr, c.out_val = _address(u.out_vr), _address(u.out_val)
            c.if_start = u.if_slice.start
            c.end_fresh, c.mean_fresh = (int(x) for x in fresh[u.name])
            c.c0, c.c1, c.c2, c.c3 = u.rec_cols
            c.rec_real_pos = _address(pos)
            c.n_ri, c.n_rb = u.n_ri, u.n_rb
            c.ri_vr, c.ri_val = _address(u.ri_vr), _address(u.ri_val)
            c.rb_vr, c.rb_val = _address(u.rb_vr), _address(u.rb_val)
        from .stepping import END_WEIGHTS, FOLLOWER_MEAN_WEIGHTS, MEAN_WEIGHTS
        table = lambda weights: np.array([list(weights[p]) + [0.0] * (2 - p)
                                          for p in range(3)], dtype=float)
        sequence = np.array([index[u.name] for u in m.sequence], dtype=np.int64)
        mw, ew = table(MEAN_WEIGHTS), table(END_WEIGHTS)
        fw = np.array(FOLLOWER_MEAN_WEIGHTS[1], dtype=float)
        self.keep += [units, sequence, mw, ew, fw]
        for a in (m.U_hist, m.Y, m.W_mean, m.W_end, m.scratch, m.rec, m.rec_time,
                  m.rec_iter, m.rec_res):
            if not (a.flags.c_contiguous and a.dtype in (np.float64, np.int64)):
                raise RuntimeError("master arrays not contiguous float64/int64")
        pred_mean, pred_end, _ = m._xplan
        L = self.loop = _LoopC()
        L.n_units, L.units, L.sequence = len(m.units), ctypes.addressof(units), _address(sequence)
        L.gauss_seidel = int(m.kind == "gauss-seidel")
        L.n_if = m.n_if
        L.U_hist, L.Y, L.W_mean, L.W_end, L.scratch = (
            _address(a) for a in (m.U_hist, m.Y, m.W_mean, m.W_end, m.scratch))
        L.mean_weights, L.end_weights, L.follower_weights = (_address(a) for a in (mw, ew, fw))
        L.p_max, L.pred_mean, L.pred_end = m.p_max, int(pred_mean), int(pred_end)
        L.t0, L.h, L.n_steps = m.t0, m.h, m.n_steps
        L.every, L.bound = m.system.record_every, m.bound
        L.rec, L.n_cols = _address(m.rec), m.rec.shape[1]
        L.rec_time, L.rec_iter, L.rec_res = (_address(a) for a in
                                             (m.rec_time, m.rec_iter, m.rec_res))

    def run(self, n_begin: int, n_end: int) -> int:
        """Steps ``n_begin .. n_end - 1``; the master's ``row``, ``step``, ``time`` and
        ``recording`` as its own loop leaves them.  Returns DONE, FMI_FAILED or DIVERGED
        (then :attr:`failed_unit`, :attr:`failed_call`, :attr:`failed_status`)."""
        m, L = self.master, self.loop
        L.row = m.row
        r = self.function(ctypes.byref(L), n_begin, n_end)
        m.row = L.row
        n = L.fail_step if r != DONE else n_end - 1
        m.step, m.time = n, m.t0 + n * m.h
        m.recording = bool(L.recording)
        if r != DONE:
            m.current = self.failed_unit = m.units[L.fail_unit]
            self.failed_call = CALLS[L.fail_call] if r == FMI_FAILED else None
            self.failed_status = int(L.fail_status)
        return r

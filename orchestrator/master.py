r"""Fixed-step co-simulation master for FMI 2.0 co-simulation FMUs (fmpy).

:func:`run` couples the FMUs of a :class:`~orchestrator.system.System` on the
grid :math:`t_n = t_0 + n h` and returns the recorded signals as an
:class:`xarray.Dataset`; :func:`~orchestrator.results.write_results` stores a
Dataset as NetCDF and CSV.  The master knows no physics.

The master of one run, :class:`_Master`, is put together from parts by job:

* :mod:`orchestrator.wiring` (``_Setup``): model descriptions, interface
  slots, parameters, record columns and arrays, before any FMU runs;
* :mod:`orchestrator.stepping` (``_Stepping``): one communication step of the
  Jacobi, Gauss-Seidel and iterative schemes, with the input semantics and
  the prediction weights (documented there; the conventions are in
  ``docs/conventions.md``, section "Coupling and input semantics");
* :mod:`orchestrator.relaxation`: the interface updates of the iterative scheme;
* :mod:`orchestrator.results` (``_Recording``): the recorded rows and the Dataset;
* :mod:`orchestrator.units`: one FMU instance and its ctypes exchange buffers;
* here: the FMU life cycle (instantiate, initialize, release), the exchange
  calls, the time loop, the failures and :func:`run`.

Initialization: parameters are set (with the type the FMU declares) before
``enterInitializationMode``; in initialization mode outputs are copied to
inputs in sweeps until they stop changing (at most one sweep per FMU plus
one); after ``exitInitializationMode`` the outputs at :math:`t_0` are
recorded.

Failures
--------
* :class:`DivergenceError` if an interface value or a recorded Real output is
  non-finite or exceeds ``System.divergence_bound``; the message names the
  scheme, the step, the time and the signal ``component.variable``.
* :class:`FMUError` if an FMI call fails (fmpy raises
  ``fmpy.fmi1.FMICallException`` for every status worse than warning;
  pythonfmu turns a Python exception in ``do_step`` into status fatal and
  logs its text, which the message quotes); the message names the
  component, the call (e.g. ``doStep``) and the time.
* Both carry the Dataset of what was recorded before as ``.results``
  (a divergence adds the row at which it was detected); instances are
  always terminated and freed.  With ``out_dir`` given, :func:`run` writes
  the results also when it fails.

Configuration problems that need the FMUs (unknown variables, wrong
causality or type) raise :class:`~orchestrator.system.SystemDescriptionError`
before any FMU is instantiated.
"""
from __future__ import annotations

import logging
import math

import numpy as np
import xarray as xr

from fmpy.fmi1 import FMICallException

from . import fastloop, interrupt
from .errors import DivergenceError, FMUError, MasterError
from .results import _Recording, write_results
from .stepping import _Stepping
from .system import System
from .units import check_status, fmi_callbacks
from .wiring import _Setup

# importable from here as before the split (the studies and the tests use them)
from .relaxation import (_AitkenRelaxation, _ConstantRelaxation,  # noqa: F401
                         _IQNILSRelaxation)
from .stepping import END_WEIGHTS, FOLLOWER_MEAN_WEIGHTS, MEAN_WEIGHTS  # noqa: F401

LOG = logging.getLogger(__name__)


class _Progress:
    """Report the fraction done to a callable or a tqdm-like object."""

    def __init__(self, progress, n_steps: int):
        self.n_steps = n_steps
        self.stride = max(1, n_steps // 200)
        self.target = None
        self.call = None
        self.sent = 0
        self.scale = 1.0
        if progress is None:
            return
        if hasattr(progress, "update"):
            self.target = progress
            total = getattr(progress, "total", None)
            if total is None:
                try:
                    progress.total = n_steps
                    if hasattr(progress, "refresh"):
                        progress.refresh()
                    total = n_steps
                except AttributeError:
                    total = n_steps
            self.scale = float(total) / n_steps
        elif callable(progress):
            self.call = progress
        else:
            raise TypeError(f"progress = {progress!r} must be a callable(fraction) or have "
                            ".update(n) like a tqdm bar")

    def __call__(self, done: int) -> None:
        if self.call is not None:
            self.call(done / self.n_steps)
        elif self.target is not None:
            value = done if self.scale == 1.0 else done * self.scale
            self.target.update(value - self.sent)
            self.sent = value


# --------------------------------------------------------------------------
# the master
# --------------------------------------------------------------------------
class _Master(_Setup, _Stepping, _Recording):
    """State of one run (use :func:`run`)."""

    def __init__(self, system: System, progress=None, loop=None):
        system.validate()
        self.loop = fastloop.choice(loop)   # auto, python, compiled (orchestrator.fastloop)
        self.loop_used = None
        self.system = system
        self.scheme = system.scheme
        self.kind = system.scheme.kind
        self.t0 = system.start_time
        self.h = system.step_size
        self.n_steps = system.n_steps
        self.bound = min(system.divergence_bound, float(np.finfo(float).max))
        # sum of squares <= bound^2 proves every |value| <= bound (one dot product); only
        # when it fails are the values looked at one by one
        self.bound2 = self.bound * self.bound if self.bound < 1e150 else -1.0
        self.recording = True          # does the step in progress end on a recorded row?
        self.progress = _Progress(progress, self.n_steps)
        self.units = []
        self.by_name = {}
        self.step = 0                  # index of the step in progress
        self.time = self.t0            # communication time of the current call
        self.row = 0
        self.status = "running"
        self.iter_total = 0
        self.not_converged = 0
        self._load()
        self._plan()
        self._allocate()

    # -- FMU life cycle -----------------------------------------------------
    def _instantiate(self):
        self.callbacks, self._logger_c = fmi_callbacks(self.by_name)
        for u in self.units:
            self.current = u
            try:
                u.instantiate(self.callbacks)
            except FMICallException:
                raise
            except Exception as exc:
                raise self._fmu_error(exc, u, "instantiate") from exc
            u.state = "instantiated"
            u.bind()
            u.c_h.value = self.h                # the step size: the same for the whole run

    def _initialize(self):
        sys_ = self.system
        for u in self.units:
            self.current = u
            u.fmu.setupExperiment(startTime=sys_.start_time, stopTime=sys_.stop_time)
            for kind, (vrs, values) in u.params.items():
                if vrs:
                    getattr(u.fmu, "set" + kind)(vrs, values)
        for u in self.units:
            self.current = u
            u.fmu.enterInitializationMode()
            u.state = "initializing"
        # copy outputs to inputs until nothing changes
        for sweep in range(len(self.units) + 1):
            self._read_all(check=False)
            if sweep and np.array_equal(self.Y, self.prev):
                break
            self.prev[:] = self.Y
            for u in self.units:
                self._set_inputs(u, self.Y)
        else:
            LOG.debug("initial exchange did not settle in %d sweeps (algebraic loop?)",
                      len(self.units) + 1)
        for u in self.units:
            self.current = u
            u.fmu.exitInitializationMode()
            u.state = "initialized"
        self._read_all(check=True)
        self.U_hist[:] = self.Y
        self._record(self.t0, 0, 0.0)

    def _release(self):
        for u in self.units:
            u.release()

    # -- exchange -------------------------------------------------------------
    # The FMI calls go to the FMUs' raw functions with prebuilt arguments
    # (orchestrator.units); outputs that only feed the recorder are read on the steps
    # that end on a recorded row only (the interface values on every step).
    def _set_inputs(self, u, source):
        if u.n_in:
            self.current = u
            source.take(u.in_src, out=u.in_np)
            st = u.fmi_set_real(u.cv, u.in_vr, u.c_n_in, u.in_val)
            if st > 1:
                check_status(st, "fmi2SetReal")

    def _read(self, u, check=True):
        """getReal of the unit's outputs into ``Y`` (and its buffer); divergence check.
        Off the recorded steps, only the interface values are read (and checked)."""
        if not u.n_out:
            return
        self.current = u
        if self.recording:
            st = u.fmi_get_real(u.cv, u.out_vr, u.c_n_out, u.out_val)
            x = u.out_np
        else:
            if not u.n_if_out:
                return
            st = u.fmi_get_real(u.cv, u.out_vr, u.c_n_if_out, u.out_val)
            x = u.out_if
        if st > 1:
            check_status(st, "fmi2GetReal")
        u.Y_s[...] = u.out_if
        if check and not x @ x <= self.bound2:
            np.abs(x, out=u.out_abs[:x.size])
            if not u.out_abs[:x.size].max() <= self.bound:
                self._diverged(u)

    def _read_all(self, check=True):
        for u in self.units:
            self._read(u, check)

    def _do_step(self, u, t, flag):
        self.current = u
        u.c_t.value = t
        st = u.fmi_do_step(u.cv, u.c_t, u.c_h, u.c_flag[flag])
        if st > 1:
            check_status(st, "fmi2DoStep")

    def _simulate(self):
        fast = fastloop.plan(self, self.loop)
        self.loop_used = "python" if fast is None else "compiled"
        if fast is not None:
            return self._simulate_compiled(fast)
        kind = self.kind
        step = self._step_iterative if kind == "iterative" else self._step_explicit
        every, N = self.system.record_every, self.n_steps
        U_hist, U_n, Y = self.U_hist, self.U_n, self.Y
        stride = self.progress.stride
        it_max, res_max = 0, 0.0
        t0, h = self.t0, self.h
        for n in range(N):
            t = t0 + n * h
            self.step, self.time = n, t
            done = n + 1
            rec = done % every == 0 or done == N
            self.recording = rec
            iters, res = step(n, t)
            U_hist[1:] = U_hist[:-1]         # u_n-2 <- u_n-1, u_n-1 <- u_n (overlap-safe)
            U_n[:] = Y
            if iters > it_max:
                it_max = iters
            if res > res_max:
                res_max = res
            if rec:
                self._record(t0 + done * h, it_max, res_max)
                it_max, res_max = 0, 0.0
            if done % stride == 0 or done == N:
                self.progress(done)
            if interrupt.pending is not None:
                interrupt.check()
        self.status = "completed"
        if self.not_converged:
            LOG.warning("iterative scheme: %d of %d steps did not converge to tolerance %.3e "
                        "within %d iterations (see the 'residual' variable)", self.not_converged,
                        N, self.scheme.tolerance, self.scheme.max_iterations)

    def _simulate_compiled(self, fast):
        """The time loop of the explicit schemes in C (:mod:`orchestrator.fastloop`: the
        same steps, bit-identical), in chunks that end where ``_simulate`` reports
        progress; a pending signal is raised between chunks."""
        N, stride = self.n_steps, self.progress.stride
        n = 0
        while n < N:
            end = min(N, n + fastloop.CHUNK, (n // stride + 1) * stride)
            r = fast.run(n, end)
            if r == fastloop.FMI_FAILED:
                raise FMICallException(function=fast.failed_call, status=fast.failed_status)
            if r == fastloop.DIVERGED:
                self._diverged(fast.failed_unit)
            if end % stride == 0 or end == N:
                self.progress(end)
            if interrupt.pending is not None:
                interrupt.check()
            n = end
        self.status = "completed"

    # -- failures ---------------------------------------------------------------
    def _fmu_error(self, exc, u, call=None):
        status = getattr(exc, "status", None)
        function = getattr(exc, "function", None)
        if call is None:
            call = function or "?"
            if call.startswith("fmi2"):
                call = call[4].lower() + call[5:]      # fmi2DoStep -> doStep
        if u is not None:
            u.state = ("fatal" if status is not None and status >= 4 else
                       "error" if status is None or status == 3 else u.state)
        name = u.name if u is not None else "?"
        if self.status == "initializing":
            step, phase = 0, "initialization"
        else:
            step = self.step + 1
            phase = (f"step {step} of {self.n_steps}, t = {self.time:.6g} -> "
                     f"{self.time + self.h:.6g}")
        if self.iteration:
            phase += f", iteration {self.iteration}"
        msg = (f"FMU {name!r} failed in {call} at t = {self.time:.6g} ({phase}, "
               f"{self.kind} scheme): {exc}")
        log = list(u.log) if u is not None else []
        errors = [m for m in log if not m.startswith("[ok]")]
        if errors:
            msg += "\nFMU log:\n  " + "\n  ".join(errors[-5:])
        return FMUError(msg, component=name, call=call, time=self.time, step=step,
                        status=status, fmu_log=log)

    def _diverged(self, u):
        if not self.recording:     # the recorded outputs of the row below, fresh
            self.recording = True
            try:
                for w in self.units:
                    if w is not u and w.n_out:
                        w.fmi_get_real(w.cv, w.out_vr, w.c_n_out, w.out_val)
                u.fmi_get_real(u.cv, u.out_vr, u.c_n_out, u.out_val)
            except Exception:
                pass
        vals = u.out_np
        bad = [i for i in range(u.n_out)
               if not (math.isfinite(vals[i]) and abs(vals[i]) <= self.bound)]
        i = bad[0]
        signal, value = f"{u.name}.{u.out_names[i]}", float(vals[i])
        role = "interface value" if i < u.out_if.size else "recorded output"
        if self.status == "initializing":
            step, t, where = 0, self.t0, "after initialization"
        else:
            step, t = self.step + 1, self.t0 + (self.step + 1) * self.h
            where = f"at step {step} of {self.n_steps} (t = {t:.6g})"
        if self.iteration:
            where += f", iteration {self.iteration}"
        msg = (f"{self.kind} scheme diverged {where}: {role} {signal} = {value!r} "
               f"({'non-finite' if not math.isfinite(value) else 'exceeds divergence_bound'} "
               f"= {self.system.divergence_bound:g}; step_size = {self.h:g})")
        self.status = f"diverged: {signal} at t = {t:.6g}"
        try:   # the row at which the divergence was seen, for diagnosis
            self._record(t, 0, float("nan"))
        except Exception:
            pass
        raise DivergenceError(msg, scheme=self.kind, step=step, time=t, signal=signal,
                              value=value)

    # -- driver -------------------------------------------------------------------
    def run(self) -> xr.Dataset:
        self.current = None
        self.iteration = None
        try:
            with interrupt.deferred():    # signals land between steps, never in an FMU
                self.status = "initializing"
                self._instantiate()
                self._initialize()
                interrupt.check()
                self.status = "running"
                self._simulate()
            interrupt.check()             # a signal during the last step
        except FMICallException as exc:
            err = self._fmu_error(exc, self.current)
            self.status = f"failed: {err.component}.{err.call} at t = {err.time:.6g}"
            err.results = self.dataset()
            raise err from exc
        except FMUError as err:
            self.status = f"failed: {err.component}.{err.call} at t = {err.time:.6g}"
            err.results = self.dataset()
            raise
        except DivergenceError as err:
            err.results = self.dataset()
            raise
        except KeyboardInterrupt as exc:
            self.status = f"interrupted at t = {self.time:.6g}"
            exc.results = self.dataset()
            raise
        finally:
            self._release()
        return self.dataset()


# --------------------------------------------------------------------------
# public API
# --------------------------------------------------------------------------
def run(system: System, progress=None, out_dir=None, stem: str = "results") -> xr.Dataset:
    """Run a fixed-step co-simulation of ``system``.

    Parameters
    ----------
    system : System
        The validated description (see :mod:`orchestrator.system`).
    progress : callable or tqdm-like, optional
        ``progress(fraction)`` is called, or ``progress.update(n)`` with its
        ``total`` (set to the number of steps when None), about 200 times per
        run and at the end.  The master prints nothing.
    out_dir : str or Path, optional
        If given, :func:`write_results` writes ``stem.nc`` and ``stem.csv``
        there, also when the run fails (with what was recorded before).
    stem : str
        File name stem for ``out_dir``.

    Returns
    -------
    xarray.Dataset
        Dim ``time`` (start, every ``record_every``-th step, the end), one
        variable per recorded signal ``"component.variable"`` with attributes
        ``unit`` and ``description`` when the modelDescription has them, plus
        ``iterations`` and ``residual`` for the iterative scheme; the scheme
        settings are in the attributes.

    Raises
    ------
    SystemDescriptionError
        The description does not fit the FMUs (before anything runs).
    FMUError
        An FMI call failed; ``.results`` holds the rows recorded before.
    DivergenceError
        A signal became non-finite or exceeded ``divergence_bound``;
        ``.results`` holds the rows recorded before and the offending one.
    KeyboardInterrupt
        Re-raised with ``.results`` attached (and written with ``out_dir``).
    """
    master = _Master(system, progress)
    try:
        ds = master.run()
    except (MasterError, KeyboardInterrupt) as err:
        if out_dir is not None and getattr(err, "results", None) is not None:
            try:
                write_results(err.results, out_dir, stem)
            except Exception as exc:  # keep the original error
                LOG.error("could not write the partial results to %s: %s", out_dir, exc)
        raise
    if out_dir is not None:
        write_results(ds, out_dir, stem)
    LOG.info("%s run of %s: %d steps of %g s done", system.scheme.kind, system.name,
             master.n_steps, system.step_size)
    return ds

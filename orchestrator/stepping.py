r"""The coupling schemes of :mod:`orchestrator.master`: what the FMUs get, and how they step.

:class:`_Stepping` is the part of the master that does one communication step
(``_step_explicit`` for Jacobi and Gauss-Seidel, ``_step_iterative`` for the
strong coupling); the conventions are summed up in ``docs/conventions.md``,
section "Coupling and input semantics".

Input semantics
---------------
Every FMU holds the inputs set before ``doStep(t_n, h)`` constant over
:math:`[t_n, t_{n+1}]` (zero-order hold, standard FMI 2.0).  The *interface
values* :math:`u` are the connected outputs; :math:`u_n` is their value at
:math:`t_n`.  What an input receives depends on the scheme, on
``Scheme.extrapolation`` and on the receiving component's
``Component.input_mode``:

``input_mode = "mean"`` (default)
    the mean over the step of the predicted input, which is what an FMU that
    integrates its input over the step (a structure driven by forces) needs
    for second-order accuracy;
``input_mode = "end"``
    the predicted value at :math:`t_{n+1}`, which is what an FMU with direct
    feedthrough needs (its output at :math:`t_{n+1}` is computed from the
    held input, e.g. a dashpot :math:`F = -c v`, an added-mass or restoring
    force).  Giving a feedthrough FMU the step mean makes its output lag by
    half a step, and every scheme falls to first order (shown in the tests).

Predictions from the past values :math:`u_n, u_{n-1}, u_{n-2}` (used by
Jacobi, by Gauss-Seidel for inputs whose source has not stepped yet, and as
the first guess of the iterative scheme), with ``s = (t - t_n)/h``:

==============  =================================================  ===========================
extrapolation   mean over the step (``"mean"``)                    value at t_n+1 (``"end"``)
==============  =================================================  ===========================
hold            :math:`u_n`                                        :math:`u_n`
linear          :math:`u_n + (u_n - u_{n-1})/2`                    :math:`2u_n - u_{n-1}`
quadratic       :math:`u_n + (11u_n - 16u_{n-1} + 5u_{n-2})/12`    :math:`3u_n - 3u_{n-1} + u_{n-2}`
==============  =================================================  ===========================

The quadratic mean is the integral over ``s`` in [0, 1] of the Newton
backward polynomial :math:`u_n + s\nabla u_n + s(s+1)/2\,\nabla^2 u_n`, i.e.
:math:`u_n + \nabla u_n/2 + 5\nabla^2 u_n/12 = (23u_n - 16u_{n-1} + 5u_{n-2})/12`
(the Adams-Bashforth-3 weights; the linear one is Adams-Bashforth-2).  At the
first steps the order drops to what the history allows (hold at n = 0,
linear at n = 1).

Schemes
-------
``jacobi``
    every FMU gets the predictions above and all step in parallel; outputs
    are read after all have stepped.
``gauss-seidel``
    FMUs step one after the other in ``Scheme.order``; the first one gets
    the predictions; each next one takes, for sources that already stepped,
    the new value :math:`u_{n+1}`: as is for ``"end"`` inputs and for
    ``hold``; for ``"mean"`` inputs with ``linear`` or ``quadratic`` the step
    mean of the linear interpolation :math:`(u_n + u_{n+1})/2`.  (The
    quadratic interpolation mean :math:`(5u_{n+1} + 8u_n - u_{n-1})/12` was
    tried: no gain, as the cold start limits every scheme to second order,
    see below.)
``iterative`` (strong coupling)
    all FMU states are saved (``getFMUstate``); from the first guess
    :math:`u^0_{n+1}` (the ``"end"`` prediction) the master repeats: restore
    the states, give ``"mean"`` inputs the trapezoidal step mean
    :math:`(u_n + u^k_{n+1})/2` and ``"end"`` inputs :math:`u^k_{n+1}`, step
    all FMUs, read the outputs :math:`y^k` at :math:`t_{n+1}`, form the
    residual :math:`r^k = y^k - u^k` over all interface values and update
    :math:`u^{k+1} = u^k + \omega_k r^k` with a constant :math:`\omega` or
    Aitken's dynamic relaxation (Irons-Tuck, Kuettler-Wall)
    :math:`\omega_k = -\omega_{k-1}\, r^{k-1}\cdot(r^k - r^{k-1}) / \|r^k - r^{k-1}\|^2`
    on the stacked interface vector (restarting from ``omega0`` at every
    step), or the interface quasi-Newton update IQN-ILS (``"iqn-ils"``, Degroote,
    Bathe & Vierendeels 2009: :math:`u^{k+1} = y^k + W c`, :math:`c` the least-squares
    solution of :math:`V c = -r^k` over the difference columns :math:`\Delta r`,
    :math:`\Delta y` of this step and of the ``Scheme.reuse`` previous steps, rows
    scaled by each signal's magnitude, nearly dependent columns removed by a QR
    filter with ``Scheme.filter_tolerance``; the first update of every step is
    :math:`u^k + \omega_0 r^k`), until :math:`\max_i |r_i| / s_i \le \mathrm{tol}`
    with :math:`s_i` the larger of the running maximum of the accepted
    :math:`|y_i|` and the current :math:`|y_i|` (each signal against its own
    magnitude; an iterate that blows up does not inflate the scale of later
    steps), or ``max_iterations`` (then a warning is logged and the step
    accepted).  The accepted interface values are :math:`y^k`.  The states are
    freed after the step.  The dataset holds ``iterations`` (doStep passes) and
    ``residual`` (that scaled maximum) per recorded step.  Aitken's inner
    products use the plain stacked vector.
    With ``Scheme.iteration = "gauss-seidel"`` the FMUs step in
    ``Scheme.order`` inside each iteration and each takes the fresh outputs
    :math:`y^k` of those that stepped before it (as ``"mean"`` input
    :math:`(u_n + y^k)/2`); those values have zero residual by construction,
    so only the values fed back to earlier FMUs are iterated and relaxed (with
    the structure first, the forces: the residual that decides convergence is
    then the interface force residual).  With ``Scheme.fresh_residual`` the
    freshly computed values also enter the test, by their change since the
    previous iteration (from the second iteration on).
    The default ``"jacobi"`` steps all FMUs on the guess.  A Jacobi iteration
    of two coupled blocks has eigenvalues :math:`\pm\sqrt{\lambda_1\lambda_2}`,
    a complex pair when the coupling is dissipative or of added-mass type,
    which no scalar relaxation damps well; the Gauss-Seidel iteration has
    the real :math:`\lambda_1\lambda_2` that Aitken removes in a few
    iterations.

With a cold start (hold at the first step) the explicit schemes are at best second
order globally: the first step's O(h) input error leaves an O(h^2) state
error that is never recovered.  ``quadratic`` therefore lowers the error
constant of the explicit schemes, not the order.
"""
from __future__ import annotations

import logging
import sys

import numpy as np

from fmpy.fmi1 import FMICallException

from .relaxation import TINY, _IQNILSRelaxation

# the messages of a run go to the master's logger, whichever module sends them
LOG = logging.getLogger("orchestrator.master")

#: Weights on (u_n, u_n-1, u_n-2) of the step mean of the extrapolation, by order.
MEAN_WEIGHTS = {0: (1.0,), 1: (1.5, -0.5), 2: (23.0 / 12.0, -16.0 / 12.0, 5.0 / 12.0)}
#: Weights on (u_n, u_n-1, u_n-2) of the extrapolated value at t_n+1, by order.
END_WEIGHTS = {0: (1.0,), 1: (2.0, -1.0), 2: (3.0, -3.0, 1.0)}
#: Weights on (u_n+1, u_n) of a Gauss-Seidel follower's step mean: 0 hold, 1 interpolation.
FOLLOWER_MEAN_WEIGHTS = {0: (1.0,), 1: (0.5, 0.5)}
_ORDER = {"hold": 0, "linear": 1, "quadratic": 2}
_MAX_WARNINGS = 5          # per run, for steps that did not converge


def _combine(out: np.ndarray, weights, arrays, scratch: np.ndarray) -> None:
    """``out = sum(w * a)`` without temporaries (``out`` must not alias ``arrays[1:]``)."""
    np.multiply(arrays[0], weights[0], out=out)
    for w, a in zip(weights[1:], arrays[1:]):
        np.multiply(a, w, out=scratch)
        out += scratch


class _Stepping:
    """One communication step of :class:`orchestrator.master._Master` (a mixin).

    Uses the master's interface arrays (``U_hist``, whose rows are ``U_n``, ``U_nm1``,
    ``U_nm2``; ``Y``, ``W_mean``, ``W_end``, ``G``, ``R`` ...), its units in ``sequence`` and its
    exchange methods ``_set_inputs``, ``_read``, ``_read_all`` and ``_do_step``.
    """

    def _predict(self, p, mean, end):
        if mean:
            _combine(self.W_mean, MEAN_WEIGHTS[p], self.U_hist, self.scratch)
        if end:
            _combine(self.W_end, END_WEIGHTS[p], self.U_hist, self.scratch)

    def _explicit_plan(self, position, owner):
        """What an explicit step needs to compute, from the wiring (made once with it:
        ``position`` of each unit in ``sequence``, ``owner`` the position of each interface
        value's source): whether any input takes a predicted step mean / end value, and
        for Gauss-Seidel which units' fresh outputs a later unit takes as end value / step
        mean.  Values nobody reads are not computed (the inputs are the same)."""
        gs = self.kind == "gauss-seidel"
        pred_mean = pred_end = False
        fresh = {u.name: [False, False] for u in self.units}     # (end, mean) of followers
        for u in self.units:
            for k in u.in_src:
                src = self.sequence[owner[int(k)]]
                if gs and owner[int(k)] < position[u.name]:
                    fresh[src.name][0 if u.end_mode else 1] = True
                elif u.end_mode:
                    pred_end = True
                else:
                    pred_mean = True
        return (pred_mean, pred_end,
                [(u, fresh[u.name][0], fresh[u.name][1]) for u in self.sequence])

    def _step_explicit(self, n, t):
        pred_mean, pred_end, sequence = self._xplan
        p = min(self.p_max, n)
        self._predict(p, pred_mean, pred_end)
        gs = self.kind == "gauss-seidel"
        q = min(self.p_max, 1)           # follower: new value (hold) or (u_n + u_n+1)/2
        fw = FOLLOWER_MEAN_WEIGHTS[q]
        for u, end_fresh, mean_fresh in sequence:
            self._set_inputs(u, self.W_end if u.end_mode else self.W_mean)
            self._do_step(u, t, 1)
            if gs:
                self._read(u)
                if end_fresh:
                    u.We_s[...] = u.Y_s
                if mean_fresh:
                    if q == 0:
                        u.Wm_s[...] = u.Y_s
                    else:
                        _combine(u.Wm_s, fw, (u.Y_s, u.Un_s), u.tmp_s)
        if not gs:
            self._read_all()
        return 1, 0.0

    # -- the iterative scheme ------------------------------------------------
    def _step_iterative(self, n, t):
        p = min(self.p_max, n)
        states = []
        try:
            for u in self.units:
                self.current = u
                states.append(u.fmu.getFMUstate())
            _combine(self.G, END_WEIGHTS[p], self.U_hist, self.scratch)
            self.relax.reset()
            k, rel = self._iterate(n, t, states)
            np.maximum(self.Yscale, np.abs(self.Y), out=self.Yscale)
            if isinstance(self.relax, _IQNILSRelaxation):
                self.relax.accept()
        finally:
            self._free_states(states, sys.exc_info()[1])
        self.iteration = None
        self.iter_total += k
        return k, rel

    def _iterate(self, n, t, states):
        """Iterate step ``n`` from the guess ``G`` until converged or ``max_iterations``."""
        units = self.units
        tol, kmax = self.scheme.tolerance, self.scheme.max_iterations
        check_fresh = self.gs_iteration and self.scheme.fresh_residual and bool(self.fresh.any())
        for k in range(1, kmax + 1):
            self.iteration = k
            if k > 1:
                for u, s in zip(units, states):
                    self.current = u
                    u.fmu.setFMUstate(s)
            self._iteration_pass(t)
            rel = self._residual(k, check_fresh)
            if rel <= tol:
                break
            if k == kmax:
                self.not_converged += 1
                LOG.log(logging.WARNING if self.not_converged <= _MAX_WARNINGS else
                        logging.DEBUG,
                        "iterative scheme: step %d (t = %.6g -> %.6g) not converged after "
                        "%d iterations: residual %.3e > tolerance %.3e%s", n + 1, t,
                        t + self.h, k, rel, tol,
                        " (further ones are logged at debug level)"
                        if self.not_converged == _MAX_WARNINGS else "")
                break
            if isinstance(self.relax, _IQNILSRelaxation):
                self.relax.update(self.G, self.R, self.Yden)
            else:
                self.relax.update(self.G, self.R)
        return k, rel

    def _iteration_pass(self, t):
        """Step every FMU once on the iterate ``G``; outputs into ``Y``."""
        np.add(self.U_n, self.G, out=self.W_mean)
        self.W_mean *= 0.5
        if self.gs_iteration:
            self.W_end[:] = self.G
            for u in self.sequence:
                self._set_inputs(u, self.W_end if u.end_mode else self.W_mean)
                self._do_step(u, t, 0)
                self._read(u)
                u.We_s[...] = u.Y_s
                np.add(u.Un_s, u.Y_s, out=u.Wm_s)
                u.Wm_s *= 0.5
        else:
            for u in self.units:
                self._set_inputs(u, self.G if u.end_mode else self.W_mean)
                self._do_step(u, t, 0)
            self._read_all()

    def _residual(self, k, check_fresh) -> float:
        """``R = Y - G`` and the largest residual relative to each signal's magnitude."""
        np.subtract(self.Y, self.G, out=self.R)
        if self.gs_iteration:
            self.R *= self.feedback           # fresh values have no residual
        # each signal against its own magnitude (the running maximum of its
        # accepted values, or this iterate if larger): forces (1e8 N) and
        # velocities (0.1 m/s) then count alike
        np.abs(self.Y, out=self.Yden)
        np.maximum(self.Yden, self.Yscale, out=self.Yden)
        np.maximum(self.Yden, TINY, out=self.Yden)
        rel = float(np.max(np.abs(self.R) / self.Yden))
        if check_fresh and k > 1:
            # the values computed fresh (the forces for hydro -> structure) enter
            # the convergence test by their change since the previous iteration
            np.subtract(self.Y, self.Yprev, out=self.dY)
            np.abs(self.dY, out=self.dY)
            self.dY /= self.Yden
            rel = max(rel, float(np.max(self.dY[self.fresh])))
        self.Yprev[:] = self.Y
        return rel

    def _free_states(self, states, exc):
        """Free the saved FMU states (not those of an FMU whose call failed: ``exc``)."""
        failed = self.current if isinstance(exc, FMICallException) else None
        for u, s in zip(self.units, states):
            if u is failed:         # in error/fatal state: no further calls
                continue
            try:
                u.fmu.freeFMUstate(s)
            except Exception as err:
                LOG.debug("freeFMUstate of %s failed: %s", u.name, err)

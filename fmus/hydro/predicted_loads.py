"""The wetted-hull loads evaluated every n-th communication step, predicted in between.

A whipping-resolving step (a tenth of the wet 2-node period) is much shorter than the
wave's: the pressure integration over the instantaneous wetted hull
(:class:`fmus.hydro.froude_krylov.FroudeKrylovLoads`, milliseconds a step on a ship's
mesh) then dominates a run while the loads it gives vary at the wave's frequencies.
This wrapper evaluates it at every ``every``-th communication point t_k and predicts
it in between (a multirate split, documented in docs/nonlinear-loads.md, "Whipping at
the cost of the waves"):

    G(t) = [F_fk(t, w) - F_lin(t),  F_hs(t, w) + C w],

C the calm-water hydrostatic stiffness of the hull at rest
(:meth:`FroudeKrylovLoads.stiffness`) and F_lin the linear Froude-Krylov force on the
calm wetted hull (:meth:`FroudeKrylovLoads.linear_transfer`, the same quadrature), is
what remains of the loads once their linear parts are taken out: the nonlinear part,
smooth at the wave's frequencies even when w carries the hull girder's vibration and
the sea short waves. Between the evaluations, with both linear parts taken at every
step,

    F_fk(t) ~ Lagrange_p[G_fk(t_k), ...](t) + F_lin(t),
    F_hs(t) ~ Lagrange_p[G_hs(t_k), ...](t) - C w(t),

the polynomial of degree p (``order``, default 2) through the last p + 1 evaluations
extrapolated to t (fewer at the start, when the ramp keeps the waves small). The
error of the prediction is O((omega Delta)^(p + 1)) of the nonlinear part for a
component of frequency omega, Delta the interval between evaluations; it is measured
as the run goes: at each evaluation (once p + 1 are stored) the prediction for that
instant (the farthest extrapolation) is compared with the evaluated loads, and
:attr:`PredictedLoads.prediction_error` is the root mean square of the difference over
the largest wave-induced load (F_fk + F_hs minus its value at the first evaluation, the
still-water state), the worst dof (:attr:`~PredictedLoads.largest_prediction_error` the
largest difference: one instant, e.g. a flat bottom leaving the water, which the
structure's response smooths).
"""
from __future__ import annotations

import numpy as np

from .panels import FroudeKrylovError

#: the largest allowed degree of the prediction polynomial (its weights grow with it)
MAX_ORDER = 3


class PredictedLoads:
    """(F_fk, F_hs) of a :class:`~fmus.hydro.froude_krylov.FroudeKrylovLoads` evaluated at
    every ``every``-th call of :meth:`loads` and predicted in between (module docstring).

    Parameters
    ----------
    loads : FroudeKrylovLoads
        The wetted-hull loads.
    every : int or None
        Evaluate at calls 0, every, 2 every, ... (1: at every call, the plain loads);
        None: chosen by :meth:`choose` from the step (before the second call).
    order : int
        Degree p of the prediction polynomial, 0 (held) to 3.
    """

    def __init__(self, loads, every: int, order: int = 2):
        if every is not None and (int(every) != every or every < 1):
            raise FroudeKrylovError(f"every = {every!r} must be an integer >= 1 (or None: "
                                    "chosen from the first step, :meth:`choose`)")
        if int(order) != order or not 0 <= order <= MAX_ORDER:
            raise FroudeKrylovError(f"order = {order!r} must be an integer in [0, {MAX_ORDER}]")
        self.model, self.order = loads, int(order)
        self.every = None if every is None else int(every)
        self.n_dof = loads.n_dof
        self.C = np.zeros((self.n_dof, self.n_dof))
        self._f, self._linear_done, self._pending = None, False, None
        self._floor = np.zeros(self.n_dof)      # the least load scale (_scales)
        if self.every is not None and self.every > 1:
            self._linear_parts()
        self._calls = 0
        self._times: list[float] = []
        self._values: list[np.ndarray] = []     # [F_fk, F_hs + C w] (2, n_dof) per evaluation
        self._first = None                      # F_fk + F_hs of the first evaluation
        self._error = np.zeros(self.n_dof)      # largest |predicted - evaluated| per dof
        self._squares = np.zeros(self.n_dof)    # and the sum of its squares
        self._compared = 0
        self._scale = np.zeros(self.n_dof)      # largest |F_fk + F_hs - first| per dof
        self.evaluations = 0

    def _scales(self) -> np.ndarray:
        """Each dof's wave-induced load scale: the largest |F_fk + F_hs - first| so far, at
        least 1 % of the hydrostatic restoring of a motion that lifts the hull by the waves'
        sqrt(sum a_k^2) (C_ii a_ref / max |phi_i|): a dof the waves hardly load (a box's heave
        at lambda = L) is not judged on its round-off."""
        return np.maximum(self._scale, self._floor)

    @property
    def prediction_error(self) -> float:
        """The root mean square of the prediction error at the evaluations over the largest
        wave-induced load (worst dof); 0 until an evaluation has been compared (and always
        with ``every = 1``)."""
        scale = self._scales()
        ok = scale > 0
        if not ok.any() or self._compared == 0:
            return 0.0
        rms = np.sqrt(self._squares[ok] / self._compared)
        return float((rms / scale[ok]).max())

    @property
    def largest_prediction_error(self) -> float:
        """The largest prediction error at an evaluation over the largest wave-induced load
        (worst dof): one instant, e.g. a flat bottom leaving the water."""
        scale = self._scales()
        ok = scale > 0
        if not ok.any():
            return 0.0
        return float((self._error[ok] / scale[ok]).max())

    def _linear_parts(self) -> None:
        """C and the linear Froude-Krylov transfer f (the second: with waves), once."""
        if self._linear_done:
            return
        self._linear_done = True
        loads = self.model
        self.C = loads.stiffness()
        waves = self._waves = loads._waves
        if waves is not None:
            a_ref = float(np.sqrt(np.sum(waves.amplitudes ** 2)))
            phi = np.abs(loads.grid.phi).max(axis=1)
            self._floor = 0.01 * np.abs(np.diag(self.C)) * a_ref / np.where(phi > 0, phi, np.inf)
            self._f = loads.linear_transfer()
            self._af = (waves.amplitudes * np.exp(1j * waves.phases))[:, None] * self._f

    def choose(self, h: float, per_period: int = 50) -> int:
        """Set ``every`` (when None) so that the evaluations are at most T / ``per_period``
        apart, T = 2 pi / omega of the waves' largest component (a regular wave's period,
        about Tp of a sea); steps of h already that long keep every = 1."""
        if self.every is None:
            waves = self.model._waves
            if waves is None:
                self.every = 1
            else:
                omega = float(waves.omegas[int(np.argmax(waves.amplitudes))])
                self.every = max(1, int(2 * np.pi / omega / (per_period * h) + 1e-9))
            if self.every > 1:
                self._linear_parts()
                if self._pending is not None:
                    self._record(*self._pending)
            self._pending = None
        return self.every

    def linear(self, t: float) -> np.ndarray:
        """F_lin(t) (n_dof,): the linear Froude-Krylov force on the calm wetted hull."""
        if self._f is None:
            return np.zeros(self.n_dof)
        e = np.exp(1j * self._waves.omegas * t)
        return self._waves.ramp(t) * (e @ self._af).real

    def _predict(self, t: float) -> np.ndarray:
        """The Lagrange polynomial through the stored evaluations, at t."""
        ts = self._times
        out = np.zeros((2, self.n_dof))
        for j, (tj, vj) in enumerate(zip(ts, self._values)):
            lj = 1.0
            for m, tm in enumerate(ts):
                if m != j:
                    lj *= (t - tm) / (tj - tm)
            out += lj * vj
        return out

    def loads(self, t: float, w) -> tuple[np.ndarray, np.ndarray]:
        """(F_fk, F_hs) at time t with the hull at w: evaluated at every ``every``-th call,
        else predicted (module docstring)."""
        w, t = np.asarray(w, dtype=float), float(t)
        if self.every is None and self._calls > 0:
            raise FroudeKrylovError("PredictedLoads: every not chosen (call choose(h) "
                                    "after the first evaluation)")
        evaluate = self.every is None or self._calls % self.every == 0
        self._calls += 1
        if self.every == 1:
            return self.model.loads(t, w)
        if not evaluate:
            p = self._predict(t)
            return p[0] + self.linear(t), p[1] - self.C @ w
        F_fk, F_hs = self.model.loads(t, w)
        if self.every is None:          # the first evaluation: kept until choose()
            self._pending = (t, w.copy(), F_fk.copy(), F_hs.copy())
        else:
            self._record(t, w, F_fk, F_hs)
        return F_fk, F_hs

    def _record(self, t, w, F_fk, F_hs) -> None:
        """Store an evaluation; compare it with its prediction (the error estimate)."""
        self.evaluations += 1
        value = np.stack([F_fk - self.linear(t), F_hs + self.C @ w])
        total = F_fk + F_hs
        if self._first is None:
            self._first = total.copy()
        if len(self._times) == self.order + 1:
            p = self._predict(t)
            e = np.abs(p[0] + p[1] - value[0] - value[1])
            np.maximum(self._error, e, out=self._error)
            self._squares += e * e
            self._compared += 1
        np.maximum(self._scale, np.abs(total - self._first), out=self._scale)
        self._times.append(t)
        self._values.append(value)
        if len(self._times) > self.order + 1:
            del self._times[0], self._values[0]

    # the FMU's state (get/set FMU state, the iterative schemes' rollback)
    def get_state(self) -> dict:
        return dict(every=self.every, pending=self._pending, calls=self._calls,
                    times=list(self._times),
                    values=[v.copy() for v in self._values],
                    first=None if self._first is None else self._first.copy(),
                    error=self._error.copy(), squares=self._squares.copy(),
                    compared=self._compared, scale=self._scale.copy(),
                    evaluations=self.evaluations)

    def set_state(self, state: dict) -> None:
        self.every, self._pending = state["every"], state["pending"]
        self._calls = int(state["calls"])
        self._times = list(state["times"])
        self._values = [np.array(v, dtype=float) for v in state["values"]]
        self._first = None if state["first"] is None else np.array(state["first"], dtype=float)
        self._error = np.array(state["error"], dtype=float)
        self._squares = np.array(state["squares"], dtype=float)
        self._compared = int(state["compared"])
        self._scale = np.array(state["scale"], dtype=float)
        self.evaluations = int(state["evaluations"])

"""Radiation memory force by convolution, and the hydrodynamic model of the Hydro FMU.

Cummins' memory term (docs/conventions.md section 4):

    F_mem(t) = - int_0^T_mem K(tau) v(t - tau) d tau,

with K the database's impulse response (index order [i, j]: force on dof i
from the velocity of dof j) and v the generalised velocities.  The velocity
history is a zero-order hold: :meth:`RadiationMemory.step` appends an
interval of length dt over which the velocity was v, so

    F_mem(t_n) = - sum_m  [ Kc(tau_m+1) - Kc(tau_m) ] v_m,
    Kc(tau) = int_0^tau K(s) ds,

where the m-th most recent interval spans tau in [tau_m, tau_m+1]
(truncated at T_mem).  Kc is integrated exactly for K piecewise linear on
its time grid, so the step need not be a multiple of the IRF step, and
steps may vary.  The error is that of the hold itself: with v the mean
velocity over each step (e.g. (w_n+1 - w_n) / dt) or its midpoint value
it is second order, O((omega dt)^2); with the end-of-step value it is a
time shift of dt / 2 (relative error ~ omega dt / 2).

:class:`HydroModel` combines the excitation of a wave field with the memory
force, and optionally (``hydro_side=True``) the infinite-frequency added mass
and hydrostatic terms:

    F_rad = F_mem [ - A_inf a - C w ],    F = F_exc + F_rad.
"""
from __future__ import annotations

import logging
import math

import numpy as np

from .state_space import StateSpaceRadiation, check_step_input  # eager: see state_space
from .waves import ExcitationForce

LOG = logging.getLogger(__name__)

#: largest n * n * m (dofs^2 x history intervals) done as one matrix-vector product
_GEMV_MAX = 100_000
#: radiation models of HydroModel
RADIATION_MODELS = ("convolution", "state_space")


class RadiationError(ValueError):
    """Invalid radiation-model input."""


class RadiationMemory:
    """Convolution of the radiation impulse response with a held-velocity history.

    Parameters
    ----------
    time : array (n_t,)
        Uniform IRF time grid, time[0] = 0 (s).
    K : array (n_t, n, n)
        K[t, i, j].
    memory_time : float, optional
        T_mem (s), at most time[-1] (default: time[-1]).
    """

    def __init__(self, time, K, memory_time: float | None = None):
        t = np.asarray(time, dtype=float)
        K = np.asarray(K, dtype=float)
        if t.ndim != 1 or t.size < 2 or t[0] != 0:
            raise RadiationError("IRF time grid must start at 0 and hold at least 2 points")
        h = t[1] - t[0]
        if not np.allclose(np.diff(t), h, rtol=1e-9, atol=1e-12):
            raise RadiationError("IRF time grid must be uniform")
        if K.ndim != 3 or K.shape[0] != t.size or K.shape[1] != K.shape[2]:
            raise RadiationError(f"IRF K has shape {K.shape}; expected ({t.size}, n, n)")
        T = float(t[-1]) if memory_time is None else float(memory_time)
        if not (T > 0 and math.isfinite(T)):
            raise RadiationError(f"memory_time = {memory_time!r} s must be > 0")
        if T > t[-1] * (1 + 1e-12):
            raise RadiationError(f"memory_time = {T} s exceeds the IRF length {t[-1]} s "
                                 f"(the database's IRF); use memory_time <= {t[-1]} s or rebuild "
                                 f"the database with a longer case memory_time")
        self.time, self.K, self.h, self.memory_time = t, K, float(h), T
        self.n = K.shape[1]
        # cumulative integral at the nodes (exact for piecewise-linear K)
        self.Kc = np.concatenate([np.zeros((1, self.n, self.n)),
                                  np.cumsum(0.5 * h * (K[1:] + K[:-1]), axis=0)])
        self._weights_cache = {}
        self._wmat_cache = {}
        self.reset()

    @classmethod
    def from_coefficients(cls, coefficients, memory_time: float | None = None
                          ) -> "RadiationMemory":
        return cls(coefficients.time, coefficients.irf, memory_time)

    # --- state ---------------------------------------------------------------
    def reset(self) -> None:
        """Forget the velocity history (rest)."""
        cap = 64
        self._V = np.zeros((cap, self.n))
        self._D = np.zeros(cap)
        self._start = 0
        self._end = 0
        self.elapsed = 0.0
        self._force = None

    def get_state(self) -> dict:
        """Deep copy of the history (for iterative coupling: restore with :meth:`set_state`)."""
        return {"V": self._V[self._start:self._end].copy(),
                "D": self._D[self._start:self._end].copy(), "elapsed": self.elapsed}

    def set_state(self, state: dict) -> None:
        V = np.array(state["V"], dtype=float, copy=True)
        D = np.array(state["D"], dtype=float, copy=True)
        if V.ndim != 2 or V.shape[1] != self.n or D.shape != (V.shape[0],):
            raise RadiationError("set_state: state does not belong to this model "
                                 f"({self.n} dofs)")
        cap = max(64, 2 * V.shape[0])
        self._V = np.zeros((cap, self.n))
        self._D = np.zeros(cap)
        self._V[:V.shape[0]] = V
        self._D[:V.shape[0]] = D
        self._start, self._end = 0, V.shape[0]
        self.elapsed = float(state["elapsed"])
        self._force = None

    # --- stepping ------------------------------------------------------------
    def step(self, v, dt: float) -> np.ndarray:
        """Append an interval of length dt (s) with the held velocity v; return F_mem at its end."""
        v, dt = check_step_input(v, dt, self.n, RadiationError)
        if self._end == self._V.shape[0]:
            m = self._end - self._start
            if m > self._V.shape[0] // 2:
                newV = np.zeros((2 * self._V.shape[0], self.n))
                newD = np.zeros(2 * self._V.shape[0])
            else:
                newV, newD = self._V, self._D
            newV[:m] = self._V[self._start:self._end]
            newD[:m] = self._D[self._start:self._end]
            self._V, self._D, self._start, self._end = newV, newD, 0, m
        self._force = None
        self._V[self._end] = v
        self._D[self._end] = dt
        self._end += 1
        self.elapsed += dt
        # drop intervals that lie entirely beyond the memory time
        span = float(np.sum(self._D[self._start + 1:self._end]))
        while self._end - self._start > 1 and span >= self.memory_time:
            self._start += 1
            span -= self._D[self._start]
        return self.force()

    def _kc(self, tau):
        """Kc at tau (any shape), exact for piecewise-linear K."""
        tau = np.minimum(np.asarray(tau, dtype=float), self.memory_time)
        k = np.clip((tau / self.h).astype(int), 0, self.time.size - 2)
        s = (tau - self.time[k])[:, None, None]
        return (self.Kc[k] + self.K[k] * s
                + (self.K[k + 1] - self.K[k]) * s ** 2 / (2 * self.h))

    def _constant_weights(self, dt: float, m: int):
        W = self._weights_cache.get(dt)
        if W is None or W.shape[0] < m:
            M = max(m, int(math.ceil(self.memory_time / dt)) + 1)
            edges = dt * np.arange(M + 1)
            W = np.diff(self._kc(edges), axis=0)
            if len(self._weights_cache) > 4:
                self._weights_cache.clear()
            self._weights_cache[dt] = W
        return W[:m]

    def _weight_matrix(self, dt: float, m: int):
        """W of the constant step as one (n, M n) matrix on the chronological history:
        column block s holds W[M - 1 - s] (None if m exceeds M)."""
        cached = self._wmat_cache.get(dt)
        if cached is None or cached.shape[1] < m * self.n:
            self._constant_weights(dt, m)
            W = self._weights_cache[dt]
            M = W.shape[0]
            cached = np.ascontiguousarray(W[::-1].transpose(1, 0, 2)).reshape(self.n, M * self.n)
            if len(self._wmat_cache) > 4:
                self._wmat_cache.clear()
            self._wmat_cache[dt] = cached
        return cached if cached.shape[1] >= m * self.n else None

    def force(self) -> np.ndarray:
        """F_mem (n,) at the end of the last interval (0 before any step)."""
        if self._force is None:
            self._force = self._compute_force()
        return self._force.copy()

    def _compute_force(self) -> np.ndarray:
        m = self._end - self._start
        if m == 0:
            return np.zeros(self.n)
        V = self._V[self._start:self._end][::-1]          # most recent first
        D = self._D[self._start:self._end][::-1]
        if np.ptp(D) <= 1e-12 * D[0]:
            dt = float(D[0])
            if self.n * self.n * m <= _GEMV_MAX:
                # one (n, m n) @ (m n,) product on the chronological history (a view):
                # small enough to stay single-threaded in BLAS, 5-10 times faster than
                # the batched einsum for the modal basis
                Wm = self._weight_matrix(dt, m)
                if Wm is not None:
                    Vc = self._V[self._start:self._end]
                    return -(Wm[:, Wm.shape[1] - m * self.n:] @ Vc.reshape(-1))
            W = self._constant_weights(dt, m)
        else:
            edges = np.concatenate([[0.0], np.cumsum(D)])
            W = np.diff(self._kc(edges), axis=0)
        # batched (n x n) @ (n,) products summed over the history: no copy of W
        # (tensordot would transpose and copy the whole (m, n, n) weight array per call)
        return -np.einsum("mij,mj->i", W, V, optimize=False)


class HydroModel:
    """Excitation + radiation memory (+ optionally A_inf and C): what the Hydro FMU wraps.

    Parameters
    ----------
    coefficients : fmus.hydro.coefficients.HydroCoefficients
        Hydrodynamic coefficients (from a database:
        :func:`hydroelastic.hydrodynamics.database.coefficients`).
    wave : fmus.hydro.waves.WaveField, optional
        Incident waves (None: calm water, F_exc = 0, eta = 0).
    memory_time : float, optional
        Radiation memory (s), at most the database's IRF length.
    hydro_side : bool
        Also return - A_inf a - C w in F_rad (then :meth:`step` needs w and a).
    radiation : {"convolution", "state_space"}
        Memory force by the IRF convolution (:class:`RadiationMemory`) or by
        the state-space realisation of the coefficients (``ss_A``, ``ss_B``,
        ``ss_C``, realised from the IRF if missing;
        :class:`fmus.hydro.state_space.StateSpaceRadiation`, whose cost per
        step does not depend on the memory time; ``memory_time`` does not
        apply to it).
    start_time : float
        The model's time at the start (and after :meth:`reset`), s: the wave
        field is taken at absolute times from there on (the Hydro FMU: the
        ``startTime`` of ``fmi2SetupExperiment``).

    Notes
    -----
    :meth:`step` ``(v, dt, w, a)`` advances the time by dt with the velocity
    v held over the step (see :mod:`fmus.hydro.radiation` on the hold) and
    returns the outputs at the end of the step; w and a (hydro-side variant)
    are used as given for that output (explicit coupling).
    """

    def __init__(self, coefficients, wave=None, *, memory_time: float | None = None,
                 hydro_side: bool = False, radiation: str = "convolution",
                 start_time: float = 0.0):
        c = coefficients
        self.start_time = float(start_time)
        if not math.isfinite(self.start_time):
            raise RadiationError(f"start_time = {start_time!r} s must be finite")
        self.dofs = list(c.dofs)
        self.n = len(self.dofs)
        if radiation not in RADIATION_MODELS:
            raise RadiationError(f"radiation = {radiation!r}; allowed: "
                                 f"{', '.join(map(repr, RADIATION_MODELS))}")
        self.radiation = radiation
        if radiation == "state_space":
            if memory_time is not None and memory_time > c.irf_duration * (1 + 1e-12):
                raise RadiationError(f"memory_time = {memory_time} s exceeds the IRF length "
                                     f"{c.irf_duration} s")
            self.memory = StateSpaceRadiation.from_coefficients(c, memory_time)
        else:
            self.memory = RadiationMemory.from_coefficients(c, memory_time)
        self.excitation = None if wave is None else ExcitationForce(c, wave)
        self.wave = wave
        self.hydro_side = bool(hydro_side)
        self.A_inf = c.added_mass_inf.copy()
        self.C = c.hydrostatic_stiffness.copy()
        self.reset()

    def reset(self) -> None:
        """Back to rest at the start time."""
        self.time = self.start_time
        self.memory.reset()
        self._w = np.zeros(self.n)
        self._a = np.zeros(self.n)

    def get_state(self) -> dict:
        return {"time": self.time, "memory": self.memory.get_state(),
                "w": self._w.copy(), "a": self._a.copy()}

    def set_state(self, state: dict) -> None:
        self.time = float(state["time"])
        self.memory.set_state(state["memory"])
        self._w = np.array(state["w"], dtype=float, copy=True)
        self._a = np.array(state["a"], dtype=float, copy=True)

    def _vec(self, name, x):
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.size != self.n:
            raise RadiationError(f"{name} has {x.size} entries; the model has {self.n} dofs")
        return x

    def step(self, v, dt: float, w=None, a=None) -> dict:
        """Advance by dt with velocity v held; return :meth:`outputs` at the end of the step."""
        if self.hydro_side:
            if w is None or a is None:
                raise RadiationError("hydro_side model: step() needs the displacements w and "
                                     "accelerations a as well as v")
        if w is not None:
            self._w = self._vec("w", w)
        if a is not None:
            self._a = self._vec("a", a)
        self.memory.step(self._vec("v", v), dt)
        self.time += float(dt)
        return self.outputs()

    def outputs(self) -> dict:
        """F, F_exc, F_rad (n,), eta (m at midship) and time at the current time."""
        F_exc = np.zeros(self.n) if self.excitation is None else self.excitation(self.time)
        F_rad = self.memory.force()
        if self.hydro_side:
            F_rad = F_rad - self.A_inf @ self._a - self.C @ self._w
        eta = 0.0 if self.wave is None else self.wave.elevation(self.time)
        return {"time": self.time, "F": F_exc + F_rad, "F_exc": F_exc, "F_rad": F_rad,
                "eta": eta}

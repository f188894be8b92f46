r"""Interface updates (relaxations) of the iterative scheme of :mod:`orchestrator.master`.

Each works in place on the stacked interface vector: ``update(u, r)`` turns the
iterate :math:`u^k` into :math:`u^{k+1}` from the residual :math:`r^k = y^k - u^k`
(the outputs :math:`y^k` for the inputs :math:`u^k`); ``reset()`` starts a step.

``constant``
    :math:`u^{k+1} = u^k + \omega_0 r^k`.
``aitken``
    Aitken's dynamic relaxation (Irons-Tuck, Kuettler-Wall)
    :math:`\omega_k = -\omega_{k-1}\, r^{k-1}\cdot(r^k - r^{k-1}) / \|r^k - r^{k-1}\|^2`
    on the plain stacked vector, restarting from ``omega0`` at every step.
``iqn-ils``
    Interface quasi-Newton with a least-squares inverse Jacobian (Degroote,
    Bathe & Vierendeels 2009), see :class:`_IQNILSRelaxation`.
"""
from __future__ import annotations

import collections
import math

import numpy as np

TINY = float(np.finfo(float).tiny)


class _ConstantRelaxation:
    """``u <- u + omega0 r``."""

    def __init__(self, omega0: float, n: int):
        self.omega0 = self.omega = omega0
        self.scratch = np.zeros(n)

    def reset(self):
        self.omega = self.omega0

    def update(self, u: np.ndarray, r: np.ndarray) -> None:
        np.multiply(r, self.omega, out=self.scratch)
        u += self.scratch


class _AitkenRelaxation(_ConstantRelaxation):
    """Aitken's dynamic relaxation on the stacked interface vector (Kuettler & Wall 2008)."""

    def __init__(self, omega0: float, n: int):
        super().__init__(omega0, n)
        self.r_prev = np.zeros(n)
        self.dr = np.zeros(n)
        self.first = True

    def reset(self):
        self.omega = self.omega0
        self.first = True

    def update(self, u, r):
        if not self.first:
            np.subtract(r, self.r_prev, out=self.dr)
            den = float(self.dr @ self.dr)
            if den > 0.0:
                omega = -self.omega * float(self.r_prev @ self.dr) / den
                self.omega = omega if math.isfinite(omega) and omega != 0.0 else self.omega0
        self.first = False
        self.r_prev[:] = r
        super().update(u, r)


class _IQNILSRelaxation:
    r"""Interface quasi-Newton with an inverse Jacobian from a least-squares model (IQN-ILS).

    Degroote, Bathe & Vierendeels (2009); Haelterman et al. (2016) for the filter.  On
    the iterated interface values (the ``mask``): with the residual :math:`r^k = \tilde
    x^k - x^k` (:math:`\tilde x^k` the outputs for the input :math:`x^k`) and the
    difference columns :math:`\Delta r^i = r^{i+1} - r^i`, :math:`\Delta\tilde x^i =
    \tilde x^{i+1} - \tilde x^i` of this step (newest first) and of the ``reuse``
    previous steps, the update is :math:`x^{k+1} = \tilde x^k + W c` with :math:`c`
    the least-squares solution of :math:`V c \approx -r^k`.  Every row is divided by
    the signal's running magnitude (``scale``) before the least squares, so that forces
    and motions count alike; columns whose part orthogonal to the newer ones is below
    ``eps`` times their norm are dropped (QR filter, modified Gram-Schmidt, newest
    first), as are columns beyond the number of iterated values.  The first update of
    every step is the constant relaxation :math:`x^{k+1} = x^k + \omega_0 r^k`.
    """

    def __init__(self, omega0: float, n: int, mask=None, reuse: int = 0, eps: float = 1e-3):
        self.omega0 = self.omega = omega0
        self.idx = np.arange(n) if mask is None else np.flatnonzero(np.asarray(mask) > 0)
        self.reuse = int(reuse)
        self.eps = float(eps)
        self.past = collections.deque(maxlen=max(self.reuse, 1))
        self.V, self.W = [], []
        self.r_prev = self.x_prev = None
        self.columns_used = 0           # after filtering, at the last update
        self.columns_dropped = 0        # by the filter, over the run

    def reset(self):
        self.V, self.W = [], []
        self.r_prev = self.x_prev = None

    def accept(self):
        """The step converged: keep its columns for the next ``reuse`` steps."""
        if self.reuse > 0 and self.V:
            self.past.appendleft((self.V, self.W))
        self.V, self.W = [], []

    def _columns(self):
        V = list(reversed(self.V))
        W = list(reversed(self.W))
        if self.reuse > 0:
            for pv, pw in self.past:
                V.extend(reversed(pv))
                W.extend(reversed(pw))
        return V, W

    def update(self, u, r, scale=None):
        idx = self.idx
        ri = r[idx]
        xt = u[idx] + ri
        first = self.r_prev is None
        if not first:
            self.V.append(ri - self.r_prev)
            self.W.append(xt - self.x_prev)
        self.r_prev, self.x_prev = ri.copy(), xt.copy()
        if first:
            u[idx] += self.omega0 * ri
            self.columns_used = 0
            return
        V, W = self._columns()
        m = idx.size
        d = np.ones(m) if scale is None else 1.0 / np.maximum(scale[idx], TINY)
        # QR filter (modified Gram-Schmidt, newest column first): a column is kept when
        # its part orthogonal to the kept newer ones is at least eps times its norm;
        # at most as many columns as iterated values
        Q = np.zeros((m, m))
        kept = []
        for j, col in enumerate(V):
            v = col * d
            norm = float(np.sqrt(v @ v))
            if not norm > 0.0:
                self.columns_dropped += 1
                continue
            q = v
            if kept:
                Qk = Q[:, :len(kept)]
                q = q - Qk @ (Qk.T @ q)
                q -= Qk @ (Qk.T @ q)            # twice is enough (Giraud et al. 2005)
            nq = float(np.sqrt(q @ q))
            if nq < self.eps * norm:
                self.columns_dropped += 1
                continue
            Q[:, len(kept)] = q / nq
            kept.append(j)
            if len(kept) == m:
                break
        self.columns_used = len(kept)
        if not kept:
            u[idx] += self.omega0 * ri
            return
        Vk = np.array([V[j] for j in kept]).T * d[:, None]
        c, *_ = np.linalg.lstsq(Vk, -ri * d, rcond=None)
        u[idx] = xt + np.array([W[j] for j in kept]).T @ c


_RELAXATIONS = {"constant": _ConstantRelaxation, "aitken": _AitkenRelaxation,
                "iqn-ils": _IQNILSRelaxation}


def make_relaxation(scheme, n: int, feedback):
    """The relaxation of ``scheme`` (a :class:`~orchestrator.system.Scheme`) on ``n`` values.

    ``feedback`` marks the iterated values (1) among the interface values; IQN-ILS
    works on those only (the others have no residual by construction).
    """
    if scheme.relaxation == "iqn-ils":
        return _IQNILSRelaxation(scheme.omega0, n, feedback, scheme.reuse,
                                 scheme.filter_tolerance)
    return _RELAXATIONS[scheme.relaxation](scheme.omega0, n)

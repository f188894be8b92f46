"""Time steppers: exact Duhamel recurrence per mode (paper eq. 7) and Newmark (eqs. 12-14).

Duhamel: for each decoupled mode  eta'' + 2 zeta w eta' + w^2 eta = p(t)  with
p piecewise linear over a step, p(t_n + s) = p_n + (p_{n+1} - p_n) s / h, the
Duhamel integral (eq. 7) over the step has a closed form.  It is evaluated
here as the exact exponential of the 2x2 modal system augmented with the
linear load (Van Loan), which is the same recurrence to machine precision
and stays valid for w = 0 (an unrestrained rigid mode) and any damping.

Newmark: average acceleration (alpha = 1/4, delta = 1/2) by default, in the
paper's displacement form (eq. 12) with the effective stiffness factorised
once per step size.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla


def duhamel_coefficients(omega, zeta, h):
    """Per-mode recurrence matrices for one step h.

    Returns Phi (n, 2, 2), G0 (n, 2), G1 (n, 2) such that
    [eta, eta']_{n+1} = Phi [eta, eta']_n + G0 p_n + G1 p_{n+1}.
    """
    omega = np.asarray(omega, dtype=float)
    zeta = np.asarray(zeta, dtype=float) * np.ones_like(omega)
    n = omega.size
    Phi = np.empty((n, 2, 2))
    G0 = np.empty((n, 2))
    G1 = np.empty((n, 2))
    for k in range(n):
        # states [eta, eta', p, p'] with p' = (p1 - p0)/h constant over the step
        A = np.zeros((4, 4))
        A[0, 1] = 1.0
        A[1, 0] = -omega[k] ** 2
        A[1, 1] = -2 * zeta[k] * omega[k]
        A[1, 2] = 1.0
        A[2, 3] = 1.0
        E = sla.expm(A * h)
        Phi[k] = E[:2, :2]
        # p0 enters as state 2, slope (p1 - p0)/h as state 3
        G0[k] = E[:2, 2] - E[:2, 3] / h
        G1[k] = E[:2, 3] / h
    return Phi, G0, G1


class DuhamelStepper:
    """Steps a set of decoupled damped modes exactly for piecewise-linear load.

    The state [eta, eta'] is one vector ``s`` (``eta`` and ``eta_dot`` are views of
    it); a step is one matrix-vector product on [eta, eta', p_n, p_n+1]
    (:meth:`matrix`: the per-mode recurrence of :func:`duhamel_coefficients` laid out
    block by block), into preallocated arrays.
    """

    def __init__(self, omega, zeta):
        self.omega = np.asarray(omega, dtype=float)
        self.zeta = np.asarray(zeta, dtype=float) * np.ones_like(self.omega)
        n = self.omega.size
        self._cache = {}
        self._mats = {}
        self._x = np.zeros(4 * n)          # [eta, eta', p0, p1]: the step's input
        self.s = self._x[:2 * n]            # the state [eta, eta'] (a view)
        self._sn = np.zeros(2 * n)
        self._damp = 2 * self.zeta * self.omega
        self._stiff = self.omega ** 2

    @property
    def eta(self):
        return self.s[:self.omega.size]

    @eta.setter
    def eta(self, value):
        self.s[:self.omega.size] = value

    @property
    def eta_dot(self):
        return self.s[self.omega.size:]

    @eta_dot.setter
    def eta_dot(self, value):
        self.s[self.omega.size:] = value

    def coefficients(self, h):
        key = round(h, 12)
        if key not in self._cache:
            if len(self._cache) > 8:
                self._cache.clear()
            self._cache[key] = duhamel_coefficients(self.omega, self.zeta, h)
        return self._cache[key]

    def matrix(self, h):
        """S (2n, 4n) with [eta, eta']_n+1 = S [eta, eta', p_n, p_n+1] (cached per step)."""
        S = self._mats.get(h)
        if S is None:
            Phi, G0, G1 = self.coefficients(h)
            n = self.omega.size
            S = np.zeros((2 * n, 4 * n))
            k = np.arange(n)
            for r in range(2):
                S[r * n + k, k] = Phi[:, r, 0]
                S[r * n + k, n + k] = Phi[:, r, 1]
                S[r * n + k, 2 * n + k] = G0[:, r]
                S[r * n + k, 3 * n + k] = G1[:, r]
            if len(self._mats) > 8:
                self._mats.clear()
            self._mats[h] = S
        return S

    def step(self, p0, p1, h):
        n = self.omega.size
        x = self._x
        x[2 * n:3 * n] = p0
        x[3 * n:] = p1
        self.advance(h)

    def advance(self, h):
        """One step on the loads already in place (``load_slots``), in place."""
        np.dot(self.matrix(h), self._x, out=self._sn)
        self.s[:] = self._sn

    def load_slots(self):
        """Views (p0, p1) of the step's input where the loads of the next step go."""
        n = self.omega.size
        return self._x[2 * n:3 * n], self._x[3 * n:]

    def acceleration(self, p):
        """eta'' = p - 2 zeta omega eta' - omega^2 eta under the load p now."""
        return p - self._damp * self.eta_dot - self._stiff * self.eta

    def get_state(self):
        return (self.eta.copy(), self.eta_dot.copy())

    def set_state(self, state):
        self.eta, self.eta_dot = state[0], state[1]


class NewmarkStepper:
    """Newmark-beta integration of M a + C v + K d = F (paper eqs. 12-14).

    Parameters
    ----------
    M, C, K : (n, n) arrays
    alpha, delta : float
        Newmark parameters (1/4, 1/2: average acceleration, unconditionally
        stable, no numerical damping).
    """

    def __init__(self, M, C, K, alpha=0.25, delta=0.5):
        if not (alpha > 0 and np.isfinite(alpha)):
            raise ValueError(f"newmark_alpha = {alpha} must be > 0 (0.25: average acceleration)")
        if not (delta >= 0.5 and np.isfinite(delta)):
            raise ValueError(f"newmark_delta = {delta} must be >= 0.5 (0.5: no numerical damping)")
        if not (alpha >= 0.25 * (0.5 + delta) ** 2 - 1e-12):
            raise ValueError(f"newmark_alpha = {alpha} with newmark_delta = {delta} is only "
                             f"conditionally stable; use alpha >= (0.5 + delta)^2 / 4")
        self.M, self.C, self.K = M, C, K
        self.alpha, self.delta = float(alpha), float(delta)
        n = M.shape[0]
        self._x = np.zeros(3 * n)            # the state [d, v, a]; d, v, a are views
        self._M_lu = sla.cho_factor(M)
        self._cache = {}
        # the LAPACK solvers behind cho_solve / lu_solve, called directly (same results,
        # without the wrappers' per-call checks)
        self._potrs, self._getrs = sla.get_lapack_funcs(("potrs", "getrs"), (M,))
        self._b = [np.zeros(n) for _ in range(6)]               # work vectors of a step

    @property
    def d(self):
        return self._x[:self._x.size // 3]

    @d.setter
    def d(self, value):
        self._x[:self._x.size // 3] = value

    @property
    def v(self):
        n = self._x.size // 3
        return self._x[n:2 * n]

    @v.setter
    def v(self, value):
        n = self._x.size // 3
        self._x[n:2 * n] = value

    @property
    def a(self):
        return self._x[2 * (self._x.size // 3):]

    @a.setter
    def a(self, value):
        self._x[2 * (self._x.size // 3):] = value

    def _effective(self, h):
        key = round(h, 12)
        if key not in self._cache:
            if len(self._cache) > 8:
                self._cache.clear()
            al, de = self.alpha, self.delta
            Keff = self.M / (al * h * h) + de / (al * h) * self.C + self.K
            self._cache[key] = sla.lu_factor(Keff)
        return self._cache[key]

    def consistent_acceleration(self, F, out=None):
        """a = M^-1 (F - C v - K d): the acceleration that goes with load F now."""
        t = self._b[5]
        r = np.dot(self.C, self.v, out=t)
        r = np.subtract(F, r, out=np.empty_like(t) if out is None else out)
        r -= np.dot(self.K, self.d, out=t)
        c, lower = self._M_lu
        x, info = self._potrs(c, r, lower=lower, overwrite_b=True)
        if info != 0:
            raise ValueError(f"illegal value in {-info}th argument of internal potrs")
        return x

    def step(self, F0, F1, h):
        """Advance one step; the load goes linearly from F0 (start) to F1 (end).

        The start acceleration is made consistent with F0 first, so a load
        that jumps at a communication point (zero-order hold) is integrated
        without lag.  (The arithmetic of eqs. 12-14 term by term, into work vectors,
        with the LAPACK solves behind ``cho_solve`` / ``lu_solve`` called directly.)
        """
        al, de = self.alpha, self.delta
        n = self._x.size // 3
        x = self._x
        d0, v0, a0 = x[:n], x[n:2 * n], x[2 * n:]
        b1, b2, b3, b4, t, _ = self._b
        a0[:] = self.consistent_acceleration(F0, out=b4)
        # rhs = F1 + M (d0 / (al h^2) + v0 / (al h) + (0.5 / al - 1) a0)
        #          + C (de / (al h) d0 + (de / al - 1) v0 + 0.5 h (de / al - 2) a0)
        np.divide(d0, al * h * h, out=b1)
        b1 += np.divide(v0, al * h, out=t)
        b1 += np.multiply(a0, 0.5 / al - 1, out=t)
        np.multiply(d0, de / (al * h), out=b2)
        b2 += np.multiply(v0, de / al - 1, out=t)
        b2 += np.multiply(a0, 0.5 * h * (de / al - 2), out=t)
        rhs = np.add(F1, np.dot(self.M, b1, out=b3), out=b4)
        rhs += np.dot(self.C, b2, out=t)
        lu, piv = self._effective(h)
        d1, info = self._getrs(lu, piv, rhs, trans=0, overwrite_b=True)
        if info != 0:
            raise ValueError(f"illegal value in {-info}th argument of internal getrs")
        # a1 = (d1 - d0) / (al h^2) - v0 / (al h) - (0.5 / al - 1) a0
        a1 = np.subtract(d1, d0, out=b1)
        a1 /= al * h * h
        a1 -= np.divide(v0, al * h, out=t)
        a1 -= np.multiply(a0, 0.5 / al - 1, out=t)
        # v1 = v0 + h ((1 - de) a0 + de a1)
        np.multiply(a0, 1 - de, out=t)
        t += np.multiply(a1, de, out=b2)
        t *= h
        v0 += t
        d0[:] = d1
        a0[:] = a1

    def get_state(self):
        return (self.d.copy(), self.v.copy(), self.a.copy())

    def set_state(self, state):
        self.d, self.v, self.a = state

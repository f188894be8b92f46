"""Time steppers: exact Duhamel recurrence per mode (paper eq. 7) and Newmark (eqs. 12-14).

Duhamel: for each decoupled mode  eta'' + 2 zeta w eta' + w^2 eta = p(t)  with
p piecewise linear over a step, p(t_n + s) = p_n + (p_{n+1} - p_n) s / h, the
Duhamel integral (eq. 7) over the step has a closed form.  It is evaluated
here as the exact exponential of the 2x2 modal system augmented with the
linear load (Van Loan), which is the same recurrence to machine precision
and stays valid for w = 0 (an unrestrained rigid mode) and any damping.

Newmark: average acceleration (alpha = 1/4, delta = 1/2) by default, in the
paper's displacement form (eq. 12), one step one matrix (built once per step
size from the factorised mass and effective stiffness).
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
    """Newmark-beta integration of M a + C v + K d = L f (paper eqs. 12-14).

    One step is one linear map (:meth:`matrix`), [d, v, a]_n+1 = S [d, v, f_n, f_n+1],
    with the start acceleration made consistent with f_n first (a_n = M^-1 (L f_n -
    C v_n - K d_n)), so a load that jumps at a communication point (zero-order hold) is
    integrated without lag.  S comes from eqs. 12-14 as matrix algebra, M and the
    effective stiffness M / (alpha h^2) + delta / (alpha h) C + K factorised by LU
    (the same M in both: a mass matrix that is not exactly symmetric, e.g. the added
    mass of a BEM, is used as given).  The stepper works in whatever coordinates its
    matrices are written in: :class:`~.fe_model.FEStructure` gives it the wet-mode
    coordinates, where the step is well conditioned (docs/structure.md, "Newmark").

    Parameters
    ----------
    M, C, K : (n, n) arrays
    alpha, delta : float
        Newmark parameters (1/4, 1/2: average acceleration, unconditionally
        stable, no numerical damping).
    load : (n, m) array, optional
        L: the generalised forces of the step's load vectors f (default: the identity,
        f the forces on the n coordinates).
    """

    def __init__(self, M, C, K, alpha=0.25, delta=0.5, load=None):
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
        self.load = np.eye(n) if load is None else np.asarray(load, dtype=float)
        m = self.load.shape[1]
        self._x = np.zeros(3 * n)            # the state [d, v, a]; d, v, a are views
        self._u = np.zeros(2 * n + 2 * m)    # a step's input [d, v, f_n, f_n+1]
        self._M_lu = sla.lu_factor(M)
        self._mats = {}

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

    def matrix(self, h):
        """S (3n, 2n + 2m) with [d, v, a]_n+1 = S [d, v, f_n, f_n+1] (cached per step):
        eqs. 12-14 with the consistent start acceleration, each block a matrix,

            a_n = M^-1 (L f_n - C v_n - K d_n),
            d_n+1 = Keff^-1 (L f_n+1 + M (d_n / (al h^2) + v_n / (al h) + (1/(2 al) - 1) a_n)
                             + C (de/(al h) d_n + (de/al - 1) v_n + h/2 (de/al - 2) a_n)),
            a_n+1 = (d_n+1 - d_n) / (al h^2) - v_n / (al h) - (1/(2 al) - 1) a_n,
            v_n+1 = v_n + h ((1 - de) a_n + de a_n+1).
        """
        S = self._mats.get(h)
        if S is None:
            al, de = self.alpha, self.delta
            M, C, K, L = self.M, self.C, self.K, self.load
            n, m = L.shape
            cols = 2 * n + 2 * m
            Dd, Vv = np.eye(n, cols), np.eye(n, cols, n)           # d_n, v_n
            A0 = np.zeros((n, cols))
            A0[:, :n], A0[:, n:2 * n], A0[:, 2 * n:2 * n + m] = -K, -C, L
            A0 = sla.lu_solve(self._M_lu, A0)
            b1 = Dd / (al * h * h) + Vv / (al * h) + (0.5 / al - 1) * A0
            b2 = de / (al * h) * Dd + (de / al - 1) * Vv + 0.5 * h * (de / al - 2) * A0
            rhs = M @ b1 + C @ b2
            rhs[:, 2 * n + m:] += L
            D1 = sla.lu_solve(sla.lu_factor(M / (al * h * h) + de / (al * h) * C + K), rhs)
            A1 = (D1 - Dd) / (al * h * h) - Vv / (al * h) - (0.5 / al - 1) * A0
            S = np.vstack([D1, Vv + h * ((1 - de) * A0 + de * A1), A1])
            if len(self._mats) > 8:
                self._mats.clear()
            self._mats[h] = S
        return S

    def consistent_acceleration(self, f):
        """a = M^-1 (L f - C v - K d): the acceleration that goes with load f now."""
        return sla.lu_solve(self._M_lu, self.load @ f - self.C @ self.v - self.K @ self.d)

    def step(self, f0, f1, h):
        """Advance one step; the load goes linearly from f0 (start) to f1 (end): one
        product with :meth:`matrix`, into the state."""
        n2, m = 2 * (self._x.size // 3), self.load.shape[1]
        u = self._u
        u[:n2] = self._x[:n2]
        u[n2:n2 + m] = f0
        u[n2 + m:] = f1
        np.dot(self.matrix(h), u, out=self._x)

    def get_state(self):
        return (self.d.copy(), self.v.copy(), self.a.copy())

    def set_state(self, state):
        self.d, self.v, self.a = state

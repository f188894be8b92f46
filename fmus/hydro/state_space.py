r"""State-space radiation: a realisation of the impulse response K(t) and its exact stepper.

Cummins' memory force F_mem(t) = - int_0^inf K(tau) v(t - tau) d tau is
replaced by one MIMO linear system (all dofs share the poles)

    x' = A x + B v,      F_mem = - C x,      K(t) ~ C exp(A t) B,

so that a step costs O(r^2 + r n) (r states, n dofs) whatever the memory time,
against O(n^2 T_mem / dt) for the convolution of :mod:`fmus.hydro.radiation`.

Realisation (:func:`realise`)
-----------------------------
1. K is scaled entry-wise, K_ij / (d_i d_j) with d_i = sqrt(max_t |K_ii|), so that
   every dof counts alike (the error measure of the Ogilvie check).
2. The eigensystem realisation algorithm (ERA, Kung / Juang-Pappa) on the IRF
   sampled every ``sample_dt`` (default: pi / (3 omega_c), omega_c the
   frequency below which 1 - 1e-6 of the spectral energy of the diagonal
   entries lies, a multiple of the IRF step): block Hankel matrices H0, H1 of
   the samples over the window where |K| exceeds tol / 2; SVD of H0 (exact for
   small ones, randomised with two power iterations otherwise); for an order r
   A_d = S^-1/2 U^T H1 V S^-1/2, B = S^1/2 V^T[:, :n].
3. Poles p = log(lambda(A_d)) / sample_dt.  Stable by construction: discrete
   eigenvalues on the negative real axis (no continuous equivalent, Nyquist
   artefacts) are dropped, and any pole with Re p > -1 / (2 T) (T the IRF
   length) is reflected to Re p = -max(|Re p|, 1 / (2 T)).
4. With the poles and B fixed, C is refitted by linear least squares on the
   IRF at full resolution over [0, T] (then B with C fixed, then C again):
   this repairs the reflected poles and the sampling.
5. The order is the smallest of a ladder (8, 12, ..., 400) whose realisation
   meets ``tol`` on the **frequency-domain** error, max over entries and over
   omega in the check band of |K^_ss(omega) - K^(omega)| / sqrt(max|K^_ii| max|K^_jj|)
   with K^(omega) = int_0^T K(t) e^{i omega t} dt of the (truncated, piecewise-
   linear) IRF the convolution uses, i.e. the error of the memory force of a
   harmonic motion; the time-domain error max |K_ss - K| / (d_i d_j) is reported.
6. Returned in real block-diagonal form: one 2x2 block [[s, -w], [w, s]] per
   complex pole pair s +- i w, one 1x1 block per real pole.

Stepping (:class:`StateSpaceRadiation`)
---------------------------------------
With the velocity held over the step (the Hydro FMU's input semantics), the
zero-order-hold discretisation is exact:

    x_n+1 = Phi x_n + Gamma v,    [Phi Gamma; 0 I] = expm([[A, B], [0, 0]] dt),

cached per step size.  Same interface as :class:`~fmus.hydro.radiation.RadiationMemory`.
The realisation covers K over the IRF's whole length; ``memory_time`` (a
convolution setting) does not apply to it.

Database storage
----------------
``ss_A (ss_state, ss_state_from)``, ``ss_B (ss_state, radiating_dof)``,
``ss_C (influenced_dof, ss_state)`` with attributes ``ss_order``,
``ss_tolerance``, ``ss_error_frequency``, ``ss_error_time``,
``ss_sample_dt``, ``ss_hankel_duration``, ``ss_max_real_pole``,
``ss_irf_hash``; :func:`hydroelastic.hydrodynamics.state_space.ensure_state_space`
adds them to a database, reading them from the cache folder
(``state_space_<hash>.nc``) or computing and caching them.  This module is
part of the FMU runtime (numpy and scipy only): a Hydro FMU built without a
realisation computes one with :func:`realise` when its initialisation ends.
"""
from __future__ import annotations

import logging
import math
import os
import time as _time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

# eager (not lazy) imports: inside an FMU the vendored package's folder may be gone by the
# time a lazy import runs (a previous instance's extraction removed)
from .quadrature import trig_weights

LOG = logging.getLogger(__name__)

#: bump when the algorithm changes (part of the cache key)
ALGORITHM_VERSION = 1
#: default frequency-domain tolerance of the realisation
DEFAULT_TOL = 1e-3
#: the largest frequency-domain error of a realisation that is run with (paper_barge
#: ~1e-3; the coarse ISSC database plateaus at 4.5e-2; the flat plate of vlfs_plate at
#: 1.02: its slowly decaying heave IRF defeats the realisation): above it, refused
MAX_ERROR = 0.1
ORDERS = (8, 12, 16, 20, 24, 32, 40, 48, 56, 64, 80, 96, 112, 128, 160, 192, 224, 256, 320, 400)


def check_step_input(v, dt, n: int, error=ValueError):
    """The held velocity (n,) and the step of a radiation-model step, checked.

    The finiteness test is one sum (a non-finite entry makes it non-finite; only then,
    or on an overflow of a sum near the largest double, are the entries looked at)."""
    if not (type(v) is np.ndarray and v.ndim == 1 and v.dtype == np.float64):
        v = np.asarray(v, dtype=float).reshape(-1)
    if v.size != n:
        raise error(f"velocity has {v.size} entries; the model has {n} dofs")
    if not math.isfinite(np.add.reduce(v)) and not np.all(np.isfinite(v)):
        raise error(f"velocity holds NaN or inf: {v}")
    dt = float(dt)
    if not (dt > 0 and math.isfinite(dt)):
        raise error(f"step dt = {dt} s must be > 0")
    return v, dt


class StateSpaceError(ValueError):
    """A realisation or state-space model that cannot be used."""


@dataclass
class Realisation:
    """K(t) ~ C exp(A t) B (real, block-diagonal A)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def order(self) -> int:
        return self.A.shape[0]

    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.A)

    def impulse_response(self, t) -> np.ndarray:
        """C exp(A t) B at the times t: (len(t), n, n)."""
        lam, V = np.linalg.eig(self.A)
        Bm = np.linalg.solve(V, self.B)
        Cm = self.C @ V
        E = np.exp(np.outer(np.asarray(t, float), lam))
        return np.einsum("ik,tk,kj->tij", Cm, E, Bm).real

    def frequency_response(self, omega) -> np.ndarray:
        """K^(omega) = int_0^inf K(t) e^{i omega t} dt = -C (A + i omega)^-1 B: (n_omega, n, n)."""
        lam, V = np.linalg.eig(self.A)
        Bm = np.linalg.solve(V, self.B)
        Cm = self.C @ V
        om = np.atleast_1d(np.asarray(omega, float))
        G = -1.0 / (lam[None, :] + 1j * om[:, None])
        return np.einsum("ik,wk,kj->wij", Cm, G, Bm)


# --------------------------------------------------------------------------
# realisation
# --------------------------------------------------------------------------
def _scales(K):
    diag = np.abs(np.einsum("tii->ti", K)).max(axis=0)
    full = np.abs(K).max(axis=(0, 2))
    d = np.where(diag > 0, diag, np.where(full > 0, full, 1.0))
    return np.sqrt(d)


def _cutoff_frequency(t, K, energy=1e-6):
    """omega below which 1 - energy of the spectral energy of the diagonal entries lies."""
    h = t[1] - t[0]
    diag = np.einsum("tii->it", K)
    nfft = 1 << int(math.ceil(math.log2(4 * t.size)))
    S = (np.abs(np.fft.rfft(diag, nfft, axis=1)) ** 2).sum(axis=0)
    w = 2 * math.pi * np.fft.rfftfreq(nfft, h)
    c = np.cumsum(S)
    k = int(np.searchsorted(c, (1 - energy) * c[-1]))
    return float(w[min(k, w.size - 1)])


def _top_svd(H, r, seed=0, n_iter=2):
    """Leading r singular triplets (exact for small matrices, randomised otherwise)."""
    if H.shape[0] <= 1200 or r >= 0.5 * min(H.shape):
        U, s, Vt = np.linalg.svd(H, full_matrices=False)
        return U[:, :r], s[:r], Vt[:r]
    rng = np.random.default_rng(seed)
    k = min(min(H.shape), r + 20)
    Q, _ = np.linalg.qr(H @ rng.standard_normal((H.shape[1], k)))
    for _ in range(n_iter):
        Q, _ = np.linalg.qr(H.T @ Q)
        Q, _ = np.linalg.qr(H @ Q)
    Ub, s, Vt = np.linalg.svd(Q.T @ H, full_matrices=False)
    return (Q @ Ub)[:, :r], s[:r], Vt[:r]


def _conj_closed(p, b):
    """Poles and rows made exactly closed under conjugation: real poles, and each
    upper-half-plane pole followed by its conjugate."""
    tol = 1e-9 * np.maximum(1.0, np.abs(p))
    real = np.abs(p.imag) <= tol
    up = p.imag > tol
    pr, br = p[real].real.astype(complex), b[real].real.astype(complex)
    pu, bu = p[up], b[up]
    P = np.concatenate([pr, np.ravel(np.column_stack([pu, pu.conj()]))])
    Bm = np.concatenate([br, np.stack([bu, bu.conj()], axis=1).reshape(-1, b.shape[1])])
    return P, Bm, pr.size


def _ls_rows(E, Y, Kf, other, side):
    """Least-squares refit of C (side "C") or B (side "B") given the other factor.

    Model: Kf[m, i, j] = sum_k C[i, k] E[m, k] B[k, j].
    """
    G = E.conj().T @ E                                   # (r, r)
    if side == "C":
        G = G * (other.conj() @ other.T)                 # other = B (r, n)
        EK = np.einsum("tk,tij->kij", E.conj(), Kf)
        R = np.einsum("kij,kj->ik", EK, other.conj())    # (n, r)
    else:
        G = G * (other.conj().T @ other)                 # other = C (n, r)
        EK = np.einsum("tk,tij->kij", E.conj(), Kf)
        R = np.einsum("kij,ik->jk", EK, other.conj())    # (n, r) -> B^T rows
    G = 0.5 * (G + G.conj().T)
    reg = 1e-13 * np.trace(G).real / G.shape[0]
    X = sla.solve(G + reg * np.eye(G.shape[0]), R.T, assume_a="her")
    return X.T if side == "C" else X                      # C (n, r) or B (r, n)


def _symmetrise_pairs(X, n_real, axis):
    """Enforce exact conjugate symmetry of the complex pairs (round-off of the LS)."""
    X = np.moveaxis(X, axis, 0).copy()
    X[:n_real] = X[:n_real].real
    a, b = X[n_real::2], X[n_real + 1::2]
    m = 0.5 * (a + b.conj())
    X[n_real::2], X[n_real + 1::2] = m, m.conj()
    return np.moveaxis(X, 0, axis)


def _to_real(P, Bm, Cm, n_real):
    """Complex diagonal (conjugate-closed) -> real block-diagonal form."""
    r = P.size
    A = np.zeros((r, r))
    B = np.zeros((r, Bm.shape[1]))
    C = np.zeros((Cm.shape[0], r))
    A[np.arange(n_real), np.arange(n_real)] = P[:n_real].real
    B[:n_real] = Bm[:n_real].real
    C[:, :n_real] = Cm[:, :n_real].real
    for k in range(n_real, r, 2):
        s, w = P[k].real, P[k].imag
        A[k:k + 2, k:k + 2] = [[s, -w], [w, s]]
        B[k], B[k + 1] = Bm[k].real, Bm[k].imag
        C[:, k], C[:, k + 1] = 2 * Cm[:, k].real, -2 * Cm[:, k].imag
    return A, B, C


def _freq_reference(t, K, omega):
    Kf = K.reshape(t.size, -1)
    X = trig_weights(t, omega, "cos") @ Kf + 1j * (trig_weights(t, omega, "sin") @ Kf)
    return X.reshape((omega.size,) + K.shape[1:])


def realise(time, K, *, tol: float = DEFAULT_TOL, omega_max: float | None = None,
            sample_dt: float | None = None, omega_check=None, max_order: int | None = None,
            seed: int = 0) -> Realisation:
    """State-space realisation of a sampled IRF (see the module docstring).

    Parameters
    ----------
    time : array (n_t,)
        Uniform grid from 0 (s).
    K : array (n_t, n, n)
        K[t, i, j]: force on dof i from the velocity of dof j.
    tol : float
        Frequency-domain error tolerance (relative, per entry, see above).
    omega_max : float, optional
        Highest frequency (rad/s) the realisation must represent: the top of
        the error check band and of the ERA sampling (pi / (3 omega_max)).
        Default: the database's highest frequency when called through
        :func:`ensure_state_space`, else where the diagonal spectral
        energy reaches 1 - 1e-4.
    sample_dt : float, optional
        ERA sampling step (a multiple of the IRF step; default pi / (3 omega_max)).
    omega_check : array, optional
        Frequencies (rad/s) of the error check (default: 200 points from
        2 pi / T to omega_max).
    max_order : int, optional
        Largest order tried (default 400).
    """
    t0 = _time.perf_counter()
    t = np.asarray(time, float)
    K = np.asarray(K, float)
    if t.ndim != 1 or t.size < 8 or t[0] != 0:
        raise StateSpaceError("IRF time grid must start at 0 and hold at least 8 points")
    h = t[1] - t[0]
    if K.shape[0] != t.size or K.ndim != 3 or K.shape[1] != K.shape[2]:
        raise StateSpaceError(f"IRF K has shape {K.shape}; expected ({t.size}, n, n)")
    if not (tol > 0 and math.isfinite(tol)):
        raise StateSpaceError(f"tolerance {tol} must be > 0")
    n = K.shape[1]
    T = float(t[-1])
    d = _scales(K)
    Kn = K / np.outer(d, d)
    omega_c = float(omega_max) if omega_max else _cutoff_frequency(t, K, 1e-4)
    if sample_dt is None:
        step = max(1, int(math.floor(math.pi / (3 * omega_c) / h + 1e-9)))
    else:
        step = max(1, int(round(float(sample_dt) / h)))
    ds = step * h
    # Hankel window: up to where the scaled IRF stays below tol / 2
    above = np.nonzero(np.abs(Kn).max(axis=(1, 2)) > 0.5 * tol)[0]
    T_h = min(T, max(20 * ds, float(t[above[-1]]) if above.size else 20 * ds))
    Ks = Kn[::step]
    nb = max(4, min(int(math.ceil(T_h / (2 * ds))), (Ks.shape[0] - 1) // 2))
    idx = np.arange(nb)[:, None] + np.arange(nb)[None, :]
    H0 = Ks[idx].transpose(0, 2, 1, 3).reshape(nb * n, nb * n)
    H1 = Ks[idx + 1].transpose(0, 2, 1, 3).reshape(nb * n, nb * n)
    r_max = min(max_order or ORDERS[-1], nb * n - 1)
    U, s, Vt = _top_svd(H0, r_max, seed)
    if omega_check is None:
        omega_check = np.linspace(2 * math.pi / T, omega_c, 200)
    omega_check = np.atleast_1d(np.asarray(omega_check, float))
    Kw = _freq_reference(t, Kn, omega_check)
    den = np.sqrt(np.abs(np.einsum("wii->wi", Kw)).max(axis=0))
    den = np.outer(den, den)
    den[den == 0] = 1.0
    # LS on the IRF at (up to) 600 samples over [0, T]
    fit_step = max(1, int(math.ceil(t.size / 600)))
    tf, Kf = t[::fit_step], Kn[::fit_step]
    margin = 1.0 / (2 * T)
    best = None
    stale = 0
    rank = int(np.sum(s > 1e-12 * s[0]))
    ladder = [o for o in ORDERS if o <= min(r_max, rank)]
    if rank <= r_max and rank not in ladder:
        ladder.append(rank)
    for r in ladder or [min(r_max, rank)]:
        S = np.sqrt(s[:r])
        Ad = (U[:, :r].T @ H1 @ Vt[:r].T) / S[:, None] / S[None, :]
        Be = S[:, None] * Vt[:r, :n]
        lam, V = np.linalg.eig(Ad)
        keep = ~((np.abs(lam.imag) <= 1e-12 * np.abs(lam)) & (lam.real <= 0)) & (np.abs(lam) > 0)
        p = np.log(lam[keep].astype(complex)) / ds
        n_reflected = int(np.sum(p.real > -margin))
        p = np.where(p.real > -margin, -np.maximum(np.abs(p.real), margin) + 1j * p.imag, p)
        b = np.linalg.solve(V, Be)[keep]
        P, Bm, n_real = _conj_closed(p, b)
        if P.size == 0:
            continue
        E = np.exp(np.outer(tf, P))
        Cm = _symmetrise_pairs(_ls_rows(E, None, Kf, Bm, "C"), n_real, 1)
        Bm = _symmetrise_pairs(_ls_rows(E, None, Kf, Cm, "B"), n_real, 0)
        Cm = _symmetrise_pairs(_ls_rows(E, None, Kf, Bm, "C"), n_real, 1)
        G = -1.0 / (P[None, :] + 1j * omega_check[:, None])
        Kw_ss = np.einsum("ik,wk,kj->wij", Cm, G, Bm)
        err_f = float(np.max(np.abs(Kw_ss - Kw) / den))
        cand = dict(r=P.size, P=P, Bm=Bm, Cm=Cm, n_real=n_real, err_f=err_f,
                    n_reflected=n_reflected, n_dropped=int(np.sum(~keep)))
        LOG.debug("state-space realisation: order %d, frequency error %.3e", P.size, err_f)
        if err_f <= tol:
            best = cand
            break
        if best is None or err_f < best["err_f"]:
            best, stale = cand, 0
        else:
            stale += 1
            if stale >= 3:          # no progress over three orders: the plateau
                break
    if best is None:
        raise StateSpaceError("no state-space realisation found (IRF identically zero?)")
    if best["err_f"] > tol:
        LOG.warning("state-space realisation: tolerance %.2e not met up to order %d; best "
                    "%.3e at order %d", tol, r_max, best["err_f"], best["r"])
    A, Bs, Cs = _to_real(best["P"], best["Bm"], best["Cm"], best["n_real"])
    B = Bs * d[None, :]
    C = Cs * d[:, None]
    real = Realisation(A, B, C)
    err_t = float(np.max(np.abs(real.impulse_response(t) - K) / np.outer(d, d)))
    real.info = dict(order=int(A.shape[0]), tolerance=float(tol),
                     error_frequency=best["err_f"], error_time=err_t,
                     sample_dt=float(ds), hankel_duration=float(2 * nb * ds),
                     omega_cutoff=omega_c, max_real_pole=float(np.max(best["P"].real)),
                     reflected_poles=best["n_reflected"], dropped_poles=best["n_dropped"],
                     irf_duration=T, seconds=_time.perf_counter() - t0,
                     algorithm_version=ALGORITHM_VERSION)
    LOG.info("state-space realisation of a %d-dof IRF: order %d, frequency error %.2e, time "
             "error %.2e (%.1f s)", n, real.order, best["err_f"], err_t, real.info["seconds"])
    return real


# --------------------------------------------------------------------------
# stepping
# --------------------------------------------------------------------------
class StateSpaceRadiation:
    """Memory force of a state-space realisation; interface of ``RadiationMemory``.

    Parameters
    ----------
    A : (r, r), B : (r, n), C : (n, r)
        x' = A x + B v, F_mem = -C x.
    """

    def __init__(self, A, B, C, info=None):
        A, B, C = (np.asarray(M, dtype=float) for M in (A, B, C))
        r = A.shape[0]
        if A.shape != (r, r) or B.shape[0] != r or C.shape != (B.shape[1], r):
            raise StateSpaceError(f"state-space shapes A {A.shape}, B {B.shape}, C {C.shape} "
                                  f"do not fit (r, r), (r, n), (n, r)")
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B)) and np.all(np.isfinite(C))):
            raise StateSpaceError("state-space matrices hold NaN or inf")
        lam = np.linalg.eigvals(A) if r else np.zeros(0)
        if r and np.max(lam.real) >= 0:
            raise StateSpaceError(f"state-space model is not stable: max Re(pole) = "
                                  f"{np.max(lam.real):.3g} 1/s")
        self.A, self.B, self.C = A, B, C
        self._minus_C = -C                  # F_mem = (-C) x: the same numbers as -(C x)
        self.n, self.order = B.shape[1], r
        self.info = dict(info or {})
        self._disc = {}
        self.reset()

    @classmethod
    def from_coefficients(cls, coefficients, memory_time: float | None = None
                          ) -> "StateSpaceRadiation":
        """From the realisation of :class:`~fmus.hydro.coefficients.HydroCoefficients`
        (``ss_A``, ``ss_B``, ``ss_C``), or realised from its IRF when it has none.

        ``memory_time`` is accepted for interface compatibility; the
        realisation covers the IRF's whole length."""
        c = coefficients
        if c.ss_A is None:
            real = realise(c.time, c.irf, tol=DEFAULT_TOL, omega_max=float(np.max(c.omega)))
            A, B, C, info = real.A, real.B, real.C, real.info
        else:
            A, B, C, info = c.ss_A, c.ss_B, c.ss_C, c.ss_info
        error = float((info or {}).get("error_frequency", 0.0))
        if not error <= MAX_ERROR:
            raise StateSpaceError(
                f"radiation_model = state space: the realisation (order {A.shape[0]}) "
                f"reproduces the radiation IRF only to {error:.3g} (relative, frequency "
                f"domain; at most {MAX_ERROR} is run with); use the convolution "
                f"(radiation_model = 0)")
        return cls(A, B, C, info)

    def discretise(self, dt: float):
        """(Phi, Gamma) of the zero-order hold over dt (cached)."""
        key = float(dt)
        D = self._disc.get(key)
        if D is None:
            r, n = self.order, self.n
            M = np.zeros((r + n, r + n))
            M[:r, :r] = self.A * dt
            M[:r, r:] = self.B * dt
            E = sla.expm(M)
            Phi = np.ascontiguousarray(E[:r, :r])
            if r > 1:
                banded = np.diag(np.diag(Phi)) + np.diag(np.diag(Phi, 1), 1) + np.diag(
                    np.diag(Phi, -1), -1)
                if np.max(np.abs(Phi - banded)) <= 1e-13 * max(1.0, np.max(np.abs(Phi))):
                    # the block-diagonal form: O(r) instead of O(r^2) per step
                    Phi = (np.diag(Phi).copy(), np.diag(Phi, 1).copy(), np.diag(Phi, -1).copy())
            D = (Phi, np.ascontiguousarray(E[:r, r:]))
            if len(self._disc) > 8:
                self._disc.clear()
            self._disc[key] = D
        return D

    # --- state ---------------------------------------------------------------
    def reset(self) -> None:
        self.x = np.zeros(self.order)
        self.elapsed = 0.0
        self._force = np.zeros(self.n)
        self._buffers()

    def _buffers(self):
        """Work arrays of :meth:`step` (a step allocates nothing but its returned copy)."""
        r = self.order
        self._xn = np.zeros(r)              # the new state, swapped with x after the step
        self._t = np.zeros(max(r - 1, 0))   # band products
        self._g = np.zeros(r)               # Gamma v
        # the band views of the two state arrays (they swap every step): x -> (x[1:], x[:-1])
        self._bands = {id(a): (a[1:], a[:-1]) for a in (self.x, self._xn)}

    def get_state(self) -> dict:
        return {"x": self.x.copy(), "elapsed": self.elapsed}

    def set_state(self, state: dict) -> None:
        x = np.array(state["x"], dtype=float, copy=True)
        if x.shape != (self.order,):
            raise StateSpaceError(f"set_state: state has shape {x.shape}; this model has "
                                  f"{self.order} states")
        self.x = x
        self.elapsed = float(state["elapsed"])
        self._force = -(self.C @ self.x)
        self._buffers()

    # --- stepping ------------------------------------------------------------
    def step(self, v, dt: float) -> np.ndarray:
        """Advance dt with the velocity v held; return F_mem at the end of the step."""
        v, dt = check_step_input(v, dt, self.n, StateSpaceError)
        self.advance(v, dt)
        return self._force.copy()

    def advance(self, v, dt: float) -> None:
        """:meth:`step` without the checks and the returned copy (v: float (n,), dt > 0):
        the same arithmetic, in place."""
        D = self._disc.get(dt)
        if D is None:
            D = self.discretise(dt)
        Phi, Gam = D
        x, xn = self.x, self._xn
        if isinstance(Phi, tuple):          # block-diagonal: three bands
            d0, up, lo = Phi
            t = self._t
            x_next, x_prev = self._bands[id(x)]          # x[1:], x[:-1]
            xn_next, xn_prev = self._bands[id(xn)]
            np.multiply(d0, x, out=xn)
            np.multiply(up, x_next, out=t)               # xn[:-1] += up x[1:]
            xn_prev += t
            np.multiply(lo, x_prev, out=t)               # xn[1:] += lo x[:-1]
            xn_next += t
        else:
            np.dot(Phi, x, out=xn)
        np.dot(Gam, v, out=self._g)
        xn += self._g
        self.x, self._xn = xn, x
        self.elapsed += dt
        np.dot(self._minus_C, xn, out=self._force)

    def force(self) -> np.ndarray:
        return self._force.copy()

    def force_view(self) -> np.ndarray:
        """:meth:`force` without the copy (the model's own array: read, do not keep)."""
        return self._force

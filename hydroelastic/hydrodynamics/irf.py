"""Radiation impulse response functions and Ogilvie's relations.

Cummins' retardation function (docs/conventions.md section 4):

    K(t) = (2 / pi) int_0^inf B(omega) cos(omega t) d omega,

entry (i, j) being the force on influenced dof i per unit impulse of
velocity of radiating dof j (the same index order as ``radiation_damping``).

Numerical treatment
-------------------
- Quadrature: B is taken piecewise linear in omega between the BEM
  frequencies, with B(0) = 0 added (radiation damping vanishes at zero
  frequency), and the cosine integral of each linear piece is evaluated
  exactly (a Filon-type rule): no error from cos(omega t) oscillating
  between frequencies, whatever t.  A plain trapezoidal rule is only
  accurate for t << pi / d_omega.
- High-frequency tail: beyond the last frequency omega_N,
  B_ij(omega) = B_ij(omega_N) (omega_N / omega)^n with one integer exponent
  n for the database, fitted (least squares in log-log) on the upper
  quarter of the frequency range of the diagonal entries and clipped to
  [2, 8]; the tail integral int_{omega_N}^inf omega^-n cos(omega t) d omega
  is evaluated analytically (a generalised exponential integral,
  Re{omega_N^(1-n) E_n(-i omega_N t)}).  ``tail="none"`` truncates at omega_N instead.
- Truncation time: K is tabulated on t = 0, dt, ..., T (the case's
  ``irf_dt`` and ``memory_time``); the memory integral of the radiation
  force is truncated at T (see :mod:`fmus.hydro.radiation`).

Ogilvie's relations, with the same truncation T:

    A(omega) = A_inf - (1 / omega) int_0^T K(t) sin(omega t) dt,
    B(omega) = int_0^T K(t) cos(omega t) dt,

evaluated exactly for K piecewise linear in t.  :func:`ogilvie_check`
compares them with the BEM values over the wave range.
"""
from __future__ import annotations

import logging
import math

import numpy as np
import xarray as xr
from scipy.special import sici

from fmus.hydro.quadrature import trig_weights

LOG = logging.getLogger(__name__)

TAIL_EXPONENT_RANGE = (2, 8)


def _expn_cf(n: int, z: np.ndarray, tol: float = 1e-15, maxit: int = 5000) -> np.ndarray:
    """Generalised exponential integral E_n(z) by its continued fraction (|z| >= 1, modified Lentz)."""
    tiny = 1e-300
    b = z + n
    c = np.full(z.shape, 1 / tiny, dtype=complex)
    d = 1 / b
    h = d.copy()
    done = np.zeros(z.shape, bool)
    for i in range(1, maxit):
        an = -i * (n - 1 + i)
        b = b + 2
        d = 1 / (an * d + b)
        c = b + an / c
        delta = c * d
        h = np.where(done, h, h * delta)
        done |= np.abs(delta - 1) < tol
        if done.all():
            break
    return h * np.exp(-z)


def power_tail_cosine(a: float, n: int, t) -> np.ndarray:
    """I_n(a, t) = int_a^inf omega^-n cos(omega t) d omega, integer n >= 2, t >= 0.

    I_n = Re{ a^(1-n) E_n(-i a t) } (substitute omega = a s), with E_n the
    generalised exponential integral: its continued fraction for a t >= 1
    (stable for large a t, where the upward recursion loses (a t)^(n-1) digits),
    and for a t < 1 the recursion I_n = a^(1-n) cos(a t)/(n-1) - t J_{n-1}/(n-1),
    J_n = a^(1-n) sin(a t)/(n-1) + t I_{n-1}/(n-1) from I_1 = -Ci(a t),
    J_1 = pi/2 - Si(a t).
    """
    if int(n) != n or n < 2:
        raise ValueError(f"tail exponent n = {n} must be an integer >= 2")
    n = int(n)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    out = np.empty(t.size)
    zero = t == 0
    out[zero] = a ** (1 - n) / (n - 1)
    small = ~zero & (a * t < 1.0)
    tp = t[small]
    si, ci = sici(a * tp)
    I, J = -ci, np.pi / 2 - si
    for m in range(2, n + 1):
        I, J = (a ** (1 - m) * np.cos(a * tp) / (m - 1) - tp * J / (m - 1),
                a ** (1 - m) * np.sin(a * tp) / (m - 1) + tp * I / (m - 1))
    out[small] = I
    big = ~zero & ~small
    if big.any():
        out[big] = np.real(a ** (1 - n) * _expn_cf(n, -1j * a * t[big]))
    return out


def fit_tail_exponent(omega, B) -> int:
    """Integer n of B ~ omega^-n over the upper quarter of the grid (diagonal entries).

    Parameters
    ----------
    omega : array (n_omega,)
    B : array (n_omega, n, n)
    """
    omega = np.asarray(omega, float)
    lo, hi = TAIL_EXPONENT_RANGE
    if omega.size < 3:
        LOG.info("%d frequencies: tail exponent not fitted, n = %d", omega.size, lo)
        return lo
    sel = omega >= omega[-1] - 0.25 * (omega[-1] - omega[0])
    if sel.sum() < 3:
        sel = np.arange(omega.size) >= omega.size - 3
    slopes, weights = [], []
    for i in range(B.shape[1]):
        b = B[sel, i, i]
        if np.all(b > 0):
            p = np.polyfit(np.log(omega[sel]), np.log(b), 1)
            slopes.append(-p[0])
            weights.append(float(b[-1]))
    if not slopes:
        LOG.warning("no positive diagonal damping at the top of the grid: tail exponent %d", lo)
        return lo
    n = float(np.average(slopes, weights=weights))
    return int(np.clip(round(n), lo, hi))


def impulse_response(omega, B, t, tail: str = "power", tail_exponent: int | None = None):
    """K(t) = (2/pi) int_0^inf B(omega) cos(omega t) d omega (see the module docstring).

    Parameters
    ----------
    omega : array (n_omega,)
        Increasing frequencies (rad/s), > 0.
    B : array (n_omega, ...)
        Radiation damping at ``omega``.
    t : array (n_t,)
        Times (s), >= 0.
    tail : {"power", "none"}
    tail_exponent : int, optional
        n of the power-law tail (fitted by :func:`fit_tail_exponent` by default).

    Returns
    -------
    K : array (n_t, ...)
    n : int or None
        The tail exponent used.
    """
    omega = np.asarray(omega, dtype=float)
    B = np.asarray(B, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if omega[0] <= 0:
        raise ValueError(f"omega[0] = {omega[0]} must be > 0 (B(0) = 0 is added)")
    w = np.concatenate([[0.0], omega])
    Bz = np.concatenate([np.zeros((1,) + B.shape[1:]), B])
    W = trig_weights(w, t, "cos")
    K = (W @ Bz.reshape(len(w), -1)).reshape((t.size,) + B.shape[1:])
    n = None
    if tail == "power":
        n = tail_exponent if tail_exponent is not None else (
            fit_tail_exponent(omega, B) if B.ndim == 3 else TAIL_EXPONENT_RANGE[0])
        wN = omega[-1]
        It = power_tail_cosine(wN, n, t) * wN ** n
        K = K + It.reshape((-1,) + (1,) * (B.ndim - 1)) * B[-1][None]
    elif tail != "none":
        raise ValueError(f"tail = {tail!r}; allowed: 'power', 'none'")
    return 2 / np.pi * K, n


def ogilvie(t, K, A_inf, omega):
    """A(omega), B(omega) rebuilt from K on [0, T] (T = t[-1]) by Ogilvie's relations.

    Parameters
    ----------
    t : array (n_t,)
    K : array (n_t, ...)
    A_inf : array (...)
    omega : array (n_omega,), > 0

    Returns
    -------
    A, B : arrays (n_omega, ...)
    """
    t = np.asarray(t, float)
    omega = np.atleast_1d(np.asarray(omega, float))
    K = np.asarray(K, float)
    Kf = K.reshape(len(t), -1)
    Wc = trig_weights(t, omega, "cos")
    Ws = trig_weights(t, omega, "sin")
    shape = (omega.size,) + K.shape[1:]
    B = (Wc @ Kf).reshape(shape)
    A = np.asarray(A_inf)[None] - ((Ws @ Kf) / omega[:, None]).reshape(shape)
    return A, B


def fitted_added_mass_inf(ds: xr.Dataset, omega_range=(0.25, 0.9)) -> np.ndarray:
    """A_inf that makes Ogilvie's added-mass relation hold best over ``omega_range`` (diagnostic).

    mean over the database frequencies in the range of A(omega) + (1/omega) int_0^T K sin;
    its difference from the BEM omega = inf value measures how consistent the
    BEM added mass, damping and A_inf are (Kramers-Kronig).
    """
    w = ds["omega"].values
    sel = (w >= omega_range[0]) & (w <= omega_range[1])
    t = ds["time"].values
    K = ds["irf"].transpose("time", "influenced_dof", "radiating_dof").values
    A = ds["added_mass"].transpose("omega", "influenced_dof", "radiating_dof").values[sel]
    Ar, _ = ogilvie(t, K, np.zeros(K.shape[1:]), w[sel])
    return np.mean(A - Ar, axis=0)


def irf_time_grid(dt: float, duration: float) -> np.ndarray:
    """t = 0, dt, ..., >= duration (s)."""
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"irf_dt = {dt} s must be > 0")
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"IRF duration (memory_time) = {duration} s must be > 0")
    n = int(math.ceil(duration / dt - 1e-9))
    return dt * np.arange(n + 1)


def add_irf(ds: xr.Dataset, dt: float, duration: float, tail: str = "power",
            tail_exponent: int | None = None, omega_max: float | None = None) -> xr.Dataset:
    """Add ``irf(time, influenced_dof, radiating_dof)`` to a database (in place, returned).

    ``omega_max``: the frequencies above it do not feed the IRF (damping noise,
    :func:`hydroelastic.hydrodynamics.quality.damping_noise`): the quadrature stops at
    the last frequency <= omega_max and the power-law tail, fitted below it, starts
    there; recorded as the attribute ``irf_omega_max``.  None: every frequency.
    """
    t = irf_time_grid(dt, duration)
    B = ds["radiation_damping"].transpose("omega", "influenced_dof", "radiating_dof").values
    omega = ds["omega"].values
    if omega_max is not None:
        keep = omega <= float(omega_max) * (1 + 1e-12)
        if keep.sum() < 1:
            raise ValueError(f"omega_max = {omega_max} rad/s keeps {keep.sum()} of the "
                             f"database frequencies ({omega.min():.4g}-{omega.max():.4g} rad/s)")
        omega, B = omega[keep], B[keep]
    K, n = impulse_response(omega, B, t, tail=tail, tail_exponent=tail_exponent)
    ds["irf"] = xr.DataArray(K, dims=("time", "influenced_dof", "radiating_dof"),
                             coords={"time": t})
    ds["irf"].attrs.update({
        "long_name": "radiation impulse response function K(t)",
        "units": "same as radiation_damping per second",
        "index_order": "K[t, i, j]: force on influenced_dof i from the velocity of "
                       "radiating_dof j",
        "definition": "K(t) = 2/pi int_0^inf B(omega) cos(omega t) domega",
        "quadrature": "piecewise-linear B with B(0) = 0, exact cosine integral (Filon-type)",
        "tail": (f"B(omega) = B(omega_N) (omega_N/omega)^{n} beyond omega_N = "
                 f"{float(omega[-1])} rad/s, integrated analytically"
                 if tail == "power" else "none (truncated at the last frequency)"),
    })
    ds.attrs["irf_dt"] = float(dt)
    ds.attrs["irf_duration"] = float(t[-1])
    ds.attrs["irf_tail"] = tail
    ds.attrs["irf_tail_exponent"] = -1 if n is None else int(n)
    if omega_max is not None:
        ds.attrs["irf_omega_max"] = float(omega[-1])
    else:
        ds.attrs.pop("irf_omega_max", None)
    return ds


def ogilvie_check(ds: xr.Dataset, omega_range=(0.25, 0.9), memory_time: float | None = None,
                  store: bool = True) -> dict:
    """Max error of A and B rebuilt from the IRF (Ogilvie) over a frequency range.

    Each entry (i, j) is compared with the BEM values at the database
    frequencies inside ``omega_range``; its error is normalised by
    sqrt(max|X_ii| max|X_jj|) over that range (X = A or B), and the
    maximum over entries and frequencies is returned.

    Parameters
    ----------
    ds : xarray.Dataset
        A database with ``irf``, ``added_mass``, ``radiation_damping``, ``added_mass_inf``.
    omega_range : (float, float)
        Frequencies compared (rad/s).
    memory_time : float, optional
        Truncation time T of the rebuild (default: the whole stored IRF).
    store : bool
        Write ``ogilvie_error_added_mass`` / ``ogilvie_error_damping`` (and the range) in ``ds.attrs``.

    Returns
    -------
    dict
        {"added_mass": err_A, "damping": err_B, "omega_range": ..., "memory_time": T}
    """
    w = ds["omega"].values
    sel = (w >= omega_range[0] - 1e-12) & (w <= omega_range[1] + 1e-12)
    if sel.sum() == 0:
        raise ValueError(f"omega_range = {omega_range} holds no database frequency "
                         f"(grid {w.min():.4g}-{w.max():.4g} rad/s)")
    t = ds["time"].values
    K = ds["irf"].transpose("time", "influenced_dof", "radiating_dof").values
    if memory_time is not None:
        if memory_time > t[-1] + 1e-9:
            raise ValueError(f"memory_time = {memory_time} s exceeds the IRF length "
                             f"{t[-1]} s")
        keep = t <= memory_time + 1e-9
        t, K = t[keep], K[keep]
    Ainf = ds["added_mass_inf"].transpose("influenced_dof", "radiating_dof").values
    Ar, Br = ogilvie(t, K, Ainf, w[sel])
    A = ds["added_mass"].transpose("omega", "influenced_dof", "radiating_dof").values[sel]
    B = ds["radiation_damping"].transpose("omega", "influenced_dof", "radiating_dof").values[sel]

    def err(X, Xr):
        d = np.sqrt(np.max(np.abs(np.diagonal(X, axis1=1, axis2=2)), axis=0))
        scale = np.outer(d, d)
        scale = np.where(scale > 0, scale, np.inf)
        return float(np.max(np.abs(Xr - X) / scale[None]))
    out = {"added_mass": err(A, Ar), "damping": err(B, Br),
           "omega_range": tuple(float(v) for v in omega_range), "memory_time": float(t[-1])}
    if store:
        ds.attrs["ogilvie_error_added_mass"] = out["added_mass"]
        ds.attrs["ogilvie_error_damping"] = out["damping"]
        ds.attrs["ogilvie_omega_range"] = list(out["omega_range"])
        ds.attrs["ogilvie_memory_time"] = out["memory_time"]
    LOG.info("Ogilvie check over %.3g-%.3g rad/s, T = %.4g s: added mass %.3g %%, damping %.3g %%",
             omega_range[0], omega_range[1], t[-1], 100 * out["added_mass"],
             100 * out["damping"])
    return out

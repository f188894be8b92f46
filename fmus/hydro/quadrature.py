"""Exact quadrature of a piecewise-linear function against cos and sin.

Used by the state-space realisation (the frequency response of an IRF) and,
offline, by the IRF and Ogilvie transforms of
:mod:`hydroelastic.hydrodynamics.irf`.
"""
from __future__ import annotations

import numpy as np


def _g(x):
    """(sin x - x cos x) / x**2, with its series near 0."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < 1e-2
    xs = np.where(small, 1.0, x)
    big = (np.sin(xs) - xs * np.cos(xs)) / xs ** 2
    x2 = x * x
    ser = x / 3 * (1 - x2 / 10 * (1 - x2 / 28))
    return np.where(small, ser, big)
def _sinc(x):
    """sin(x) / x (numpy's sinc is sin(pi x)/(pi x))."""
    return np.sinc(np.asarray(x, dtype=float) / np.pi)


def trig_weights(x, t, kind: str = "cos") -> np.ndarray:
    """Weights W (len(t), len(x)) with int y(x) cos|sin(t x) dx = W @ y for y piecewise linear.

    Parameters
    ----------
    x : array_like
        Strictly increasing abscissae (nodes of the piecewise-linear y).
    t : array_like
        Conjugate variable(s).
    kind : {"cos", "sin"}

    Notes
    -----
    On [x_k, x_k+1] (centre c, half-width a), y = m + s (x - c) and

        int cos(t x) = 2a m sinc(a t) cos(c t) - 2 s a^2 g(a t) sin(c t),
        int sin(t x) = 2a m sinc(a t) sin(c t) + 2 s a^2 g(a t) cos(c t),

    with g(u) = (sin u - u cos u) / u^2; m and s are linear in the nodal values.
    """
    x = np.asarray(x, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if np.any(np.diff(x) <= 0):
        raise ValueError("trig_weights: abscissae x must be strictly increasing")
    c = 0.5 * (x[1:] + x[:-1])
    a = 0.5 * np.diff(x)
    at = t[:, None] * a[None, :]
    ct = t[:, None] * c[None, :]
    even = 2 * a * _sinc(at)                      # multiplies m = (y_k + y_k+1) / 2
    odd = 2 * a ** 2 * _g(at)                     # multiplies s = (y_k+1 - y_k) / (2a)
    if kind == "cos":
        wm, ws = even * np.cos(ct), -odd * np.sin(ct)
    elif kind == "sin":
        wm, ws = even * np.sin(ct), odd * np.cos(ct)
    else:
        raise ValueError(f"kind = {kind!r}; allowed: 'cos', 'sin'")
    ws = ws / (2 * a)
    W = np.zeros((t.size, x.size))
    W[:, :-1] += 0.5 * wm - ws
    W[:, 1:] += 0.5 * wm + ws
    return W

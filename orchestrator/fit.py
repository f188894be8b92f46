"""Harmonic least-squares fits of time signals, and the steady-amplitude settle test.

Used to read the response amplitude of a regular-wave run: :func:`harmonic_fit`
fits ``y = c + a cos(wt) + b sin(wt)`` over the last whole number of periods
of a record; :func:`steady_amplitude` fits the last two windows of a few
periods each and says whether the amplitude has settled (the transient has
died out).

Phase convention: ``y = mean + amplitude * cos(omega * t + phase)``, phase
in ``(-pi, pi]``.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class HarmonicFit:
    """Result of :func:`harmonic_fit`.

    Attributes
    ----------
    amplitude : float
        ``hypot(a, b)``, >= 0.
    phase : float
        Radians, ``y = mean + amplitude * cos(omega t + phase)``.
    mean : float
        The constant ``c``.
    rms_residual : float
        Root mean square of ``y - fit`` over the window.
    n_periods : int
        Whole periods in the window.
    t_start, t_end : float
        The window.
    n_samples : int
        Samples used.
    """

    amplitude: float
    phase: float
    mean: float
    rms_residual: float
    n_periods: int
    t_start: float
    t_end: float
    n_samples: int


@dataclass(frozen=True)
class SteadyAmplitude:
    """Result of :func:`steady_amplitude`.

    Attributes
    ----------
    amplitude : float
        Amplitude fitted over the last window.
    settled : bool
        ``rel_diff <= rtol``.
    rel_diff : float
        ``|A_last - A_previous| / max(A_last, tiny)``.
    last, previous : HarmonicFit
        The fits of the last window and of the one before it.
    """

    amplitude: float
    settled: bool
    rel_diff: float
    last: HarmonicFit
    previous: HarmonicFit


def _check(t, y, omega):
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.shape != t.shape:
        raise ValueError(f"t and y must be 1-D arrays of the same length; got shapes "
                         f"{t.shape} and {y.shape}")
    if t.size < 3:
        raise ValueError(f"need at least 3 samples, got {t.size}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t and y must be finite")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    if isinstance(omega, bool) or not isinstance(omega, (int, float, np.floating, np.integer)) \
            or not math.isfinite(omega) or omega <= 0:
        raise ValueError(f"omega = {omega!r} must be a finite number > 0 (rad/s)")
    return t, y, float(omega)


def _window(t, omega, t_start, t_end):
    """The samples of ``[t_start, t_end]`` and the basis [1, cos wt, sin wt] on them."""
    period = 2.0 * math.pi / omega
    eps = 1e-9 * period
    sel = (t >= t_start - eps) & (t <= t_end + eps)
    ts = t[sel]
    if ts.size < 3:
        raise ValueError(f"only {ts.size} samples in the fit window [{t_start:.6g}, {t_end:.6g}]"
                         f"; sample more densely (need >= 3)")
    wt = omega * ts
    return sel, np.column_stack([np.ones_like(ts), np.cos(wt), np.sin(wt)])


def _fit_in(window, y, t_start, t_end, n_periods) -> HarmonicFit:
    sel, basis = window
    ys = y[sel]
    coef, *_ = np.linalg.lstsq(basis, ys, rcond=None)
    c, a, b = (float(v) for v in coef)
    resid = ys - basis @ coef
    return HarmonicFit(amplitude=math.hypot(a, b), phase=math.atan2(-b, a), mean=c,
                       rms_residual=float(np.sqrt(np.mean(resid ** 2))), n_periods=n_periods,
                       t_start=float(t_start), t_end=float(t_end), n_samples=int(basis.shape[0]))


def _fit_window(t, y, omega, t_start, t_end, n_periods) -> HarmonicFit:
    return _fit_in(_window(t, omega, t_start, t_end), y, t_start, t_end, n_periods)


def harmonic_fit(t, y, omega, n_periods=None) -> HarmonicFit:
    """Least-squares fit of ``y = c + a cos(wt) + b sin(wt)`` over whole periods at the end.

    Parameters
    ----------
    t, y : array_like
        Samples, ``t`` strictly increasing.
    omega : float
        Angular frequency (rad/s), > 0.
    n_periods : int, optional
        Number of whole periods ``2 pi / omega`` ending at ``t[-1]`` to fit
        over; default every whole period the record holds.

    Returns
    -------
    HarmonicFit
        ``amplitude``, ``phase`` (``y = mean + amplitude cos(omega t +
        phase)``), ``mean``, ``rms_residual`` and the window.

    Raises
    ------
    ValueError
        Record shorter than one period (or than ``n_periods``), too few
        samples, non-finite or non-increasing data.
    """
    t, y, omega = _check(t, y, omega)
    period = 2.0 * math.pi / omega
    available = int(math.floor((t[-1] - t[0]) / period * (1.0 + 1e-12)))
    if n_periods is None:
        n_periods = available
    elif isinstance(n_periods, bool) or not isinstance(n_periods, (int, np.integer)) \
            or n_periods < 1:
        raise ValueError(f"n_periods = {n_periods!r} must be an integer >= 1")
    if available < 1 or n_periods > available:
        raise ValueError(
            f"the record spans {t[-1] - t[0]:.6g} s = {(t[-1] - t[0]) / period:.3f} periods of "
            f"{period:.6g} s; need {max(int(n_periods), 1)} whole period(s)")
    t_end = float(t[-1])
    return _fit_window(t, y, omega, t_end - n_periods * period, t_end, int(n_periods))


def steady_amplitude(t, y, omega, window_periods=4, rtol=1e-3) -> SteadyAmplitude:
    """Amplitude over the last window and whether it has settled.

    Fits the last ``window_periods`` whole periods and the ``window_periods``
    before them; the signal is settled when the two amplitudes agree to
    ``rtol`` (relative to the last one).

    Parameters
    ----------
    t, y : array_like
    omega : float
        Angular frequency (rad/s), > 0.
    window_periods : int
        Whole periods per window, >= 1.
    rtol : float
        Settle tolerance on the relative amplitude difference.

    Returns
    -------
    SteadyAmplitude

    Raises
    ------
    ValueError
        The record is shorter than two windows, or bad input.
    """
    t, y, omega = _check(t, y, omega)
    return steady_amplitudes(t, y[:, None], omega, window_periods, rtol)[0]


def steady_amplitudes(t, Y, omega, window_periods=4, rtol=1e-3) -> list:
    """:func:`steady_amplitude` of each column of ``Y`` (n_t, n) on the same ``t``: the
    windows and their bases made once (the same numbers as column by column)."""
    Y = np.asarray(Y, dtype=float)
    if Y.ndim != 2:
        raise ValueError(f"Y must be a 2-D array (n_t, n); got shape {Y.shape}")
    t, _, omega = _check(t, Y[:, 0] if Y.shape[1] else np.zeros(np.shape(t)), omega)
    if not np.all(np.isfinite(Y)):
        raise ValueError("t and y must be finite")
    if isinstance(window_periods, bool) or not isinstance(window_periods, (int, np.integer)) \
            or window_periods < 1:
        raise ValueError(f"window_periods = {window_periods!r} must be an integer >= 1")
    if not (isinstance(rtol, (int, float)) and math.isfinite(rtol) and rtol > 0):
        raise ValueError(f"rtol = {rtol!r} must be a finite number > 0")
    period = 2.0 * math.pi / omega
    span = t[-1] - t[0]
    need = 2 * window_periods * period
    if span < need * (1.0 - 1e-12):
        raise ValueError(
            f"steady_amplitude needs two windows of {window_periods} periods "
            f"({need:.6g} s at omega = {omega:.6g} rad/s); the record spans only {span:.6g} s: "
            "run longer or use fewer window_periods")
    t_end = float(t[-1])
    w = window_periods * period
    n = int(window_periods)
    windows = ((t_end - w, t_end), (t_end - 2 * w, t_end - w))
    last_w, prev_w = (_window(t, omega, a, b) for a, b in windows)
    out = []
    for j in range(Y.shape[1]):
        y = Y[:, j]
        last = _fit_in(last_w, y, *windows[0], n)
        previous = _fit_in(prev_w, y, *windows[1], n)
        rel = abs(last.amplitude - previous.amplitude) / max(last.amplitude,
                                                             np.finfo(float).tiny)
        settled = bool(rel <= rtol)
        if not settled:
            LOG.debug("amplitude not settled: %.6g vs %.6g (rel. diff %.3e > %.3e)",
                      last.amplitude, previous.amplitude, rel, rtol)
        out.append(SteadyAmplitude(amplitude=last.amplitude, settled=settled,
                                   rel_diff=float(rel), last=last, previous=previous))
    return out

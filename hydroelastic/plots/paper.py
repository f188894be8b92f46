"""Figures in the style of the reference paper's results (figs. 5-10): RAOs, time signals
and distributions of the section loads, and the deflection along the hull, co-simulation
beside the frequency domain."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..results import deflection_line_x
from .common import COLORS, STYLE, _finish, save


def rao_figure(table, column, ylabel, title, path):
    """RAO vs lambda/L: time-domain markers, frequency-domain lines, per structure."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for s in ("modal", "fem"):
        rows = sorted((r for r in table if r["structure"] == s), key=lambda r: r["lambda_over_L"])
        if not rows:
            continue
        x = [r["lambda_over_L"] for r in rows]
        ax.plot(x, [r[column + "_fd"] for r in rows], "-", color=STYLE[s]["color"], lw=1.2,
                label=STYLE[s]["label"] + ", frequency domain")
        ax.plot(x, [r[column] for r in rows], "o", color=STYLE[s]["color"], ms=4,
                mfc="none", label=STYLE[s]["label"] + ", co-simulation")
    return _finish(fig, ax, r"$\lambda / L$", ylabel, title, path)


def time_signal_figure(runs, var, scale, ylabel, title, path, periods=4):
    """Last few periods of a section signal of each run (paper figs. 6 and 9)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for r in runs:
        ds = r.results
        t = ds["time"].values
        T = 2 * np.pi / r.omega
        sel = t >= t[-1] - periods * T
        ax.plot(t[sel] - t[sel][0], ds[var].values[sel] / scale, color=STYLE[r.structure]["color"],
                label=STYLE[r.structure]["label"])
    return _finish(fig, ax, "t (s)", ylabel, title, path)


def distribution_figure(runs, name, scale, length, ylabel, title, path):
    """Amplitude along the hull (paper figs. 7 and 10): co-simulation and FD."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for r in runs:
        x = r.x_section / length
        c = STYLE[r.structure]["color"]
        ax.plot(x, r.reference[name] / scale, "-", color=c, lw=1.2,
                label=STYLE[r.structure]["label"] + ", frequency domain")
        ax.plot(x, r.amplitudes[name] / scale, "o", color=c, mfc="none", ms=5,
                label=STYLE[r.structure]["label"] + ", co-simulation")
    ax.set_xlim(0, 1)
    return _finish(fig, ax, "x / L (from the aft end)", ylabel, title, path)


#: at most this many wavelengths in :func:`deflection_figure` (evenly spread over a sweep)
MAX_DEFLECTION_CURVES = 6


def deflection_figure(case, rows, title, path, max_curves: int = MAX_DEFLECTION_CURVES):
    """Deflection amplitude along the hull, |w(x)| / A against x / L: one panel per
    structure, one colour per wavelength, frequency-domain lines (on
    :func:`hydroelastic.results.deflection_line_x`) under co-simulation markers (at the
    output sections and the requested points).

    Parameters
    ----------
    case : hydroelastic.case.Case
    rows : list of dict
        Rows of :func:`hydroelastic.studies.sweeps.rao_sweep` (or of one run): keys
        ``structure``, ``lambda_over_L``, ``wave_amplitude``, ``x_deflection``,
        ``amplitudes`` (``w``) and ``reference`` (``w``, ``w_line``).
    title : str
    path : path
        The PNG file.
    max_curves : int
        At most this many wavelengths per panel, evenly spread over the sorted lambda/L
        of the rows (a 28-point sweep shows 6).

    Returns
    -------
    pathlib.Path
    """
    kinds = [s for s in ("modal", "fem") if any(r["structure"] == s for r in rows)]
    lols = sorted({float(r["lambda_over_L"]) for r in rows})
    pick = np.unique(np.round(np.linspace(0, len(lols) - 1, min(len(lols), max_curves))))
    shown = [lols[int(i)] for i in pick]
    x_line = deflection_line_x(case) / case.length
    fig, axes = plt.subplots(1, len(kinds), figsize=(4.8 * len(kinds) + 1.6, 3.9), sharey=True,
                             squeeze=False)
    for ax, s in zip(axes[0], kinds):
        for c, lol in enumerate(shown):
            r = next(r for r in rows if r["structure"] == s and float(r["lambda_over_L"]) == lol)
            A = float(r.get("wave_amplitude", case.wave_amplitude))
            color = COLORS[c % len(COLORS)]
            ax.plot(x_line, np.asarray(r["reference"]["w_line"]) / A, "-", color=color,
                    lw=1.2, label=rf"$\lambda/L$ = {lol:.3g}")
            ax.plot(np.asarray(r["x_deflection"]) / case.length,
                    np.asarray(r["amplitudes"]["w"]) / A, "o", color=color, mfc="none", ms=5)
        ax.set_xlim(x_line[0], x_line[-1])       # the beam: beyond [0, 1] for a mesh hull
        ax.set_ylim(bottom=0)
        ax.set_xlabel("x / L (from the aft end or the AP)")
        ax.set_title(STYLE[s]["label"], fontsize=9)
        ax.grid(alpha=0.3)
    ax = axes[0][0]
    ax.set_ylabel(r"$|w| / A$")
    ax.plot([], [], "-", color="0.3", lw=1.2, label="frequency domain")
    ax.plot([], [], "o", color="0.3", mfc="none", ms=5, label="co-simulation")
    fig.legend(*ax.get_legend_handles_labels(), loc="center right", fontsize=7.5)
    more = f" ({len(shown)} of {len(lols)} wavelengths)" if len(shown) < len(lols) else ""
    fig.suptitle(title + more, fontsize=10)
    fig.tight_layout(rect=(0, 0, 1 - 1.6 / fig.get_figwidth(), 1))
    return save(fig, path)

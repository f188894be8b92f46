"""Figures in the style of the reference paper's results (figs. 5-10): RAOs, time signals
and distributions of the section loads, co-simulation beside the frequency domain."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .common import STYLE, _finish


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

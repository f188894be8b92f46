"""Figures in the style of the reference paper's results (figs. 5-10): RAOs, time signals
and distributions of the section loads, and the deflection along the hull, co-simulation
beside the frequency domain."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..results import deflection_line_x
from .common import COLORS, STYLE, _finish, save


def rao_figure(table, column, ylabel, title, path, factor: float = 1.0, lines=None):
    """RAO vs lambda/L: time-domain markers, frequency-domain lines, per structure;
    ``factor`` multiplies the table's nondimensional values (physical units on request:
    the scale over A, e.g. rho g L^2 B for the VBM per m of wave amplitude); ``lines``:
    structure -> (lambda/L, nondimensional RAO) of a dense frequency-domain curve (else
    the curve joins the sweep's points)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for s in ("modal", "fem"):
        rows = sorted((r for r in table if r["structure"] == s), key=lambda r: r["lambda_over_L"])
        if not rows:
            continue
        x = [r["lambda_over_L"] for r in rows]
        xl, yl = lines[s] if lines and s in lines else (x, [r[column + "_fd"] for r in rows])
        ax.plot(xl, np.asarray(yl) * factor, "-", color=STYLE[s]["color"],
                lw=1.2, label=STYLE[s]["label"] + ", frequency domain")
        ax.plot(x, [r[column] * factor for r in rows], ls="none", color=STYLE[s]["color"],
                mfc="none", label=STYLE[s]["label"] + ", co-simulation",
                **MARKS.get(s, dict(marker="o", ms=4)))
    return _finish(fig, ax, r"$\lambda / L$", ylabel, title, path)


#: how each structure is drawn in the time signals, so that both show where they overlap
#: (the co-simulations of the two structures agree to fractions of a percent)
TRACE = {"modal": dict(ls="-", lw=2.6, alpha=0.55), "fem": dict(ls="--", lw=1.2, alpha=1.0)}
#: the co-simulation markers of each structure (a large circle around a small square)
MARKS = {"modal": dict(marker="o", ms=8), "fem": dict(marker="s", ms=4)}


def time_signal_figure(runs, var, scale, ylabel, title, path, periods=4, unit=None):
    """Last few periods of a section signal of each run (paper figs. 6 and 9) under the
    incident wave elevation at midship (the phase reference, docs/conventions.md section
    2): the modal structure a broad pale line, the FE structure dashed on top, so that
    both are seen where they coincide.

    Parameters
    ----------
    runs : list of WaveRun
    var : str
        The recorded signal (``structure.M[6]``).
    scale : float
        The response is divided by it (a nondimensional axis ``ylabel``).
    unit : str, optional
        Physical units on request: the signal in ``unit`` (``scale`` 1, e.g. "N m") and
        the wave in m; default the nondimensional axes (eta / A).
    """
    waves = [r for r in runs if "hydro.eta" in r.results]
    fig, axes = plt.subplots(2 if waves else 1, 1, figsize=(6.4, 5.0 if waves else 3.8),
                             sharex=True, squeeze=False, height_ratios=[1, 2] if waves else [1])
    ax = axes[-1][0]
    for r in runs:
        ds = r.results
        t = ds["time"].values
        T = 2 * np.pi / r.omega
        sel = t >= t[-1] - periods * T
        ax.plot(t[sel] - t[sel][0], ds[var].values[sel] / (1.0 if unit else scale),
                color=STYLE[r.structure]["color"], label=STYLE[r.structure]["label"],
                **TRACE.get(r.structure, {}))
    if waves:
        r = waves[0]
        t = r.results["time"].values
        sel = t >= t[-1] - periods * 2 * np.pi / r.omega
        A = 1.0 if unit else float(getattr(r, "wave_amplitude", 1.0) or 1.0)
        w = axes[0][0]
        w.plot(t[sel] - t[sel][0], r.results["hydro.eta"].values[sel] / A, color="0.25", lw=1)
        w.set_ylabel("wave at midship (m)" if unit else r"$\eta / A$ at midship")
        w.set_title(title, fontsize=10)
        w.grid(alpha=0.3)
        title = ""
    if unit:
        ylabel = f"{ylabel.split(' /')[0]} ({unit})"
    ax.set_xlabel("t (s, the last periods of the record)")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return save(fig, path)


def distribution_figure(runs, name, scale, length, ylabel, title, path, lines=None,
                        unit=None, x_aft=0.0):
    """Amplitude along the hull (paper figs. 7 and 10): co-simulation markers at the
    output sections, the frequency-domain curve on ``lines`` (many x: the reference is
    exact at any x, :func:`hydroelastic.frequency_domain.reference_dataset`), else
    through the output sections.

    Parameters
    ----------
    lines : dict, optional
        structure -> (x in m, amplitude in the signal's unit) of the FD curve.
    unit : str, optional
        Physical units on request (the amplitude in ``unit``, x in m).
    """
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    f = 1.0 if unit else scale
    xs = (lambda x: np.asarray(x)) if unit else (lambda x: (np.asarray(x) - x_aft) / length)
    for r in runs:
        c = STYLE[r.structure]["color"]
        if lines and r.structure in lines:
            x_line, amp = lines[r.structure]
            ax.plot(xs(x_line), np.asarray(amp) / f, "-", color=c, lw=1.2,
                    label=STYLE[r.structure]["label"] + ", frequency domain")
        else:
            ax.plot(xs(r.x_section), r.reference[name] / f, "-", color=c, lw=1.2,
                    label=STYLE[r.structure]["label"] + ", frequency domain")
        ax.plot(xs(r.x_section), r.amplitudes[name] / f, ls="none", color=c, mfc="none",
                label=STYLE[r.structure]["label"] + ", co-simulation",
                **MARKS.get(r.structure, dict(marker="o", ms=5)))
    if unit:
        ax.set_xlim(x_aft, x_aft + length)
        ylabel = f"{ylabel.split(' /')[0]} amplitude ({unit})"
        xlabel = "x (m, from the aft end or the AP)"
    else:
        ax.set_xlim(0, 1)
        xlabel = "x / L (from the aft end)"
    return _finish(fig, ax, xlabel, ylabel, title, path)


#: at most this many wavelengths in :func:`deflection_figure` (evenly spread over a sweep)
MAX_DEFLECTION_CURVES = 6


def deflection_figure(case, rows, title, path, max_curves: int = MAX_DEFLECTION_CURVES,
                      physical: bool = False):
    """Total deflection amplitude along the hull (rigid motion included: the ``deflection``
    of the run and RAO files), |w(x)| / A against x / L (``physical``: |w| in m against
    x in m): one panel per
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
    fx = case.length if physical else 1.0
    fig, axes = plt.subplots(1, len(kinds), figsize=(4.8 * len(kinds) + 1.6, 3.9), sharey=True,
                             squeeze=False)
    for ax, s in zip(axes[0], kinds):
        for c, lol in enumerate(shown):
            r = next(r for r in rows if r["structure"] == s and float(r["lambda_over_L"]) == lol)
            A = 1.0 if physical else float(r.get("wave_amplitude", case.wave_amplitude))
            color = COLORS[c % len(COLORS)]
            ax.plot(x_line * fx, np.asarray(r["reference"]["w_line"]) / A, "-", color=color,
                    lw=1.2, label=rf"$\lambda/L$ = {lol:.3g}")
            ax.plot(np.asarray(r["x_deflection"]) / case.length * fx,
                    np.asarray(r["amplitudes"]["w"]) / A, "o", color=color, mfc="none", ms=5)
        ax.set_xlim(x_line[0] * fx, x_line[-1] * fx)   # the beam: beyond [0, 1] for a mesh
        ax.set_ylim(bottom=0)
        ax.set_xlabel("x (m, from the aft end or the AP)" if physical else
                      "x / L (from the aft end or the AP)")
        ax.set_title(STYLE[s]["label"], fontsize=9)
        ax.grid(alpha=0.3)
    ax = axes[0][0]
    ax.set_ylabel("total deflection |w| (m)" if physical else
                  r"total deflection $|w| / A$")
    ax.plot([], [], "-", color="0.3", lw=1.2, label="frequency domain")
    ax.plot([], [], "o", color="0.3", mfc="none", ms=5, label="co-simulation")
    fig.legend(*ax.get_legend_handles_labels(), loc="center right", fontsize=7.5)
    more = f" ({len(shown)} of {len(lols)} wavelengths)" if len(shown) < len(lols) else ""
    fig.suptitle(title + more, fontsize=10)
    fig.tight_layout(rect=(0, 0, 1 - 1.6 / fig.get_figwidth(), 1))
    return save(fig, path)


def speed_rao_figure(tables: dict, path, title: str):
    """Heave |z| / A and pitch |theta| / (k A) against lambda/L at several Froude numbers
    (docs/forward-speed.md): ``tables`` maps Fn to the rows of ``rao.csv`` (a rao sweep of
    the modal structure at that speed); co-simulation markers, frequency-domain lines."""
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.0))
    for k, (fn, table) in enumerate(sorted(tables.items())):
        rows = sorted(table, key=lambda r: r["lambda_over_L"])
        x = [r["lambda_over_L"] for r in rows]
        for ax, key in zip(axes, ("heave", "pitch")):
            ax.plot(x, [r[key + "_fd"] for r in rows], "-", color=f"C{k}", lw=1.2,
                    label=f"Fn {fn:g}, frequency domain")
            ax.plot(x, [r[key] for r in rows], "o", color=f"C{k}", mfc="none", ms=5,
                    label=f"Fn {fn:g}, co-simulation")
    for ax, lab in zip(axes, (r"heave $|z| / A$", r"pitch $|\theta| / (k A)$")):
        ax.set_xlabel(r"$\lambda / L$")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return save(fig, path)


def springing_figure(curves: dict, omega_2: float, path, title: str, points=None):
    """The midship VBM per m of wave amplitude against the encounter frequency at several
    Froude numbers, the wet 2-node frequency marked (docs/forward-speed.md, issc_6750teu at
    speed): ``curves`` maps Fn to (omega_e, |M| / A) of the frequency domain, ``points``
    Fn to (omega_e, |M| / A) of co-simulations (the ``rao`` sweep's), a top axis the wave
    frequency at the largest Fn."""
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    for k, (fn, (we, m)) in enumerate(sorted(curves.items())):
        ax.plot(we, m, "-", color=f"C{k}", lw=1.2, label=f"Fn {fn:g}, frequency domain")
        if points and fn in points:
            ax.plot(*points[fn], "o", color=f"C{k}", mfc="none", ms=5,
                    label=f"Fn {fn:g}, co-simulation (rao)")
    ax.axvline(omega_2, color="k", ls="--", lw=0.8)
    ax.text(omega_2, ax.get_ylim()[1] * 0.95, " wet 2-node", fontsize=8, va="top")
    ax.set_xlabel(r"encounter frequency $\omega_e$ (rad/s)")
    ax.set_ylabel(r"midship VBM $|M| / A$ (N m / m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return save(fig, path)

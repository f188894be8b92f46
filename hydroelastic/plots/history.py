"""The full time history of a run: wave elevation with the start ramp, section loads,
rigid motions, and the two windows the steady amplitude is fitted over."""
from __future__ import annotations

import logging
import math

import matplotlib.pyplot as plt
import numpy as np

from .common import DPI, case_title, note, save

LOG = logging.getLogger(__name__)

#: the start ramp of a regular-wave run, in wave periods (hydroelastic.studies.runs)
RAMP_PERIODS = 3
#: whole periods per fit window (orchestrator.fit.steady_amplitude's default)
WINDOW_PERIODS = 4


def wave_frequency_of(t, eta) -> float:
    """Frequency (rad/s) of a regular wave record: mean period of the up-crossings of its
    second half."""
    t, eta = np.asarray(t, float), np.asarray(eta, float)
    h = t.size // 2
    y = eta[h:] - np.mean(eta[h:])
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    if up.size < 2:
        raise ValueError("the wave elevation has fewer than two up-crossings in the second "
                         "half of the record: give omega")
    tt = t[h:]
    tc = tt[up] - y[up] * (tt[up + 1] - tt[up]) / (y[up + 1] - y[up])
    return 2 * math.pi / float(np.mean(np.diff(tc)))


def ramp(t, ramp_time: float) -> np.ndarray:
    """The half-cosine start ramp r(t) (docs/conventions.md section 2)."""
    t = np.asarray(t, float)
    return np.where(t < ramp_time, 0.5 * (1 - np.cos(np.pi * t / ramp_time)), 1.0)


def _unpack(run):
    """(results Dataset, case name or None, structure or None, omega or None, lambda/L)."""
    if hasattr(run, "results"):
        return run.results, run.case_name, run.structure, run.omega, run.lambda_over_L
    name, structure = None, None
    system = str(run.attrs.get("system", ""))
    if "_" in system:
        name, structure = system.rsplit("_", 1)
    return run, name, structure, None, None


def _fit_windows(ax, ds, var, omega):
    from orchestrator.fit import steady_amplitude
    s = steady_amplitude(ds["time"].values, ds[var].values, omega, WINDOW_PERIODS)
    for fit, c in ((s.previous, "tab:green"), (s.last, "tab:olive")):
        ax.axvspan(fit.t_start, fit.t_end, color=c, alpha=0.15, zorder=0)
    ax.plot([], [], color="tab:green", alpha=0.4, lw=6,
            label=f"fit windows: previous, last ({WINDOW_PERIODS} periods each)")
    return s


def _headroom(ax, share=0.5):
    """Raise the top of the y axis for the legend and notes."""
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + share * (hi - lo))


def _history_axes(axes, ds, case, omega, ramp_time, j_m, j_v):
    t = ds["time"].values
    eta = ds["hydro.eta"].values
    A = float(np.max(np.abs(eta[t >= ramp_time]))) if np.any(t >= ramp_time) else 1.0
    ax = axes[0]
    ax.plot(t, eta, color="tab:blue", lw=0.8, label=r"$\eta$ at midship")
    ax.plot(t, A * ramp(t, ramp_time), color="k", ls="--", lw=0.9,
            label=f"ramp envelope A r(t), A = {A:.3g} m")
    ax.set_ylabel(r"$\eta$ (m)")
    rows = [(axes[1], f"structure.M[{j_m + 1}]", 1e6, "VBM (MN m)", j_m),
            (axes[2], f"structure.V[{j_v + 1}]", 1e6, "VSF (MN)", j_v)]
    for ax, var, scale, label, j in rows:
        if var not in ds:
            continue
        x = "" if case is None else f" at x/L = {case.x_sections[j] / case.length:.3g}"
        ax.plot(t, ds[var].values / scale, color="tab:red", lw=0.8, label=label + x)
        ax.set_ylabel(label)
        s = _fit_windows(ax, ds, var, omega)
        _headroom(ax)
        note(ax, f"steady amplitude {s.amplitude / scale:.4g} {label.split('(')[1][:-1]}; "
                 f"the two windows differ by {s.rel_diff:.1e} "
                 f"({'settled' if s.settled else 'NOT settled'})", loc="upper left",
             color="black" if s.settled else "red")
    ax = axes[3]
    if "structure.q[1]" in ds:
        ax.plot(t, ds["structure.q[1]"].values, color="tab:purple", lw=0.8,
                label="heave at $x_G$ (m)")
    if "structure.q[2]" in ds:
        ax.plot(t, np.degrees(ds["structure.q[2]"].values), color="tab:orange", lw=0.8,
                label="pitch (deg, bow up)")
    ax.set_ylabel("heave (m), pitch (deg)")
    for ax in (axes[0], axes[3]):
        _headroom(ax, 0.35)
    for ax in axes:
        ax.axvline(ramp_time, color="0.3", ls=":", lw=1.0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right", ncol=3)
    axes[0].text(ramp_time, axes[0].get_ylim()[0], f" end of the ramp ({ramp_time:.3g} s)",
                 fontsize=7, va="bottom")
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_xlim(t[0], t[-1])


def run_history_figure(run, path, case=None, omega=None, ramp_time=None, dpi: int = DPI):
    """The whole record of a regular-wave run: wave elevation with the start ramp, the
    midship VBM, the VSF at L/4, heave and pitch, with the two steady-amplitude fit windows.

    Parameters
    ----------
    run : hydroelastic.studies.runs.WaveRun or xarray.Dataset
        The run or the master's results of it (``time``, ``hydro.eta``,
        ``structure.M[j]``, ``structure.V[j]``, ``structure.q[k]``).
    path : path of the PNG
    case : Case or str, optional
        For the section positions and the title (default: the run's case).
    omega : float, optional
        Wave frequency (rad/s); default the run's, or from the wave record's up-crossings.
    ramp_time : float, optional
        Start ramp (s); default three wave periods, as :func:`~hydroelastic.studies.runs.wave_run`.
    dpi : int

    Returns
    -------
    pathlib.Path
    """
    from ..case import CaseError, resolve
    ds, name, structure, w_run, lol = _unpack(run)
    if case is not None:
        case = resolve(case)
    elif name:
        try:
            case = resolve(name)
        except CaseError:           # a case file: its name alone does not find it
            LOG.info("case %r of the run not found: sections unlabelled", name)
    omega = omega or w_run or wave_frequency_of(ds["time"].values, ds["hydro.eta"].values)
    T = 2 * math.pi / omega
    ramp_time = RAMP_PERIODS * T if ramp_time is None else float(ramp_time)
    j_m = case.midship_section if case else 0
    j_v = case.section_index(case.length / 4) if case else 0
    fig, axes = plt.subplots(4, 1, figsize=(11, 9.0), sharex=True)
    _history_axes(axes, ds, case, omega, ramp_time, j_m, j_v)
    dt = float(ds["time"].values[1] - ds["time"].values[0])
    note(axes[0], f"omega = {omega:.4g} rad/s, T = {T:.4g} s, dt = {dt:.4g} s = T/{T / dt:.0f}, "
                  f"{ds.sizes['time'] - 1} steps, scheme {ds.attrs.get('scheme', '?')}",
         loc="upper left")
    what = "time history" + (f" of the {structure} structure" if structure else "")
    what += f", lambda/L = {lol:g}" if lol else ""
    fig.suptitle(case_title(case, what) if case else what, fontsize=11)
    fig.tight_layout()
    return save(fig, path, dpi)

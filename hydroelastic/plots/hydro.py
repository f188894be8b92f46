"""The hydrodynamic database of a case (paper fig. 4 and its diagnostics): radiation
impulse response functions with the memory time, A(omega), B(omega), |X(omega)| with
A_inf, and the state-space realisation against the IRF.  The numbers printed on the
figures come from :mod:`hydroelastic.diagnostics`."""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from .common import COLORS, DPI, case_title, note, save

#: dof -> (label, unit of K, of A, of B, of X per unit wave amplitude), modal basis
UNITS = {"heave": ("heave", "N/m", "kg", "N s/m", "N/m"),
         "pitch": ("pitch", "N m/rad", "kg m$^2$", "N m s", "N"),
         "elastic": ("elastic", "N/m", "kg", "N s/m", "N/m")}


def _dofs(ds):
    return [str(d) for d in ds["radiating_dof"].values]


def _diag(ds, name, lead):
    X = ds[name].transpose(lead, "influenced_dof", "radiating_dof").values
    return np.einsum("tii->ti", X)


def _units(dof):
    return UNITS["elastic" if dof.startswith("elastic") else dof]


def _label(dof):
    if dof.startswith("elastic"):
        k = int(dof.split("_")[1])
        return f"elastic {k} (mode {6 + k})"
    return dof


def _settle_time(t, K, level=0.01) -> float:
    """Time after which every |K_ii(t)| stays below ``level`` of its peak (s)."""
    a = np.abs(K) / np.max(np.abs(K), axis=0)
    above = np.nonzero((a > level).any(axis=1))[0]
    return float(t[above[-1]]) if above.size else float(t[-1])


def _irf_lines(ax, t, K, idx, dofs, scale, unit, t_show, ls="-"):
    for c, i in enumerate(idx):
        ax.plot(t, K[:, i] / scale, color=COLORS[c % len(COLORS)], lw=1.2, ls=ls,
                label=_label(dofs[i]))
    ax.axhline(0.0, color="0.5", lw=0.5)
    ax.set_xlim(0, t_show)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"$K_{{ii}}(t)$ ({unit})")
    ax.grid(alpha=0.3)


def _decay_panel(ax, t, K, t_ext, K_ext, dofs, check, cut):
    """What a memory time t leaves out: max over s >= t of |K_ii(s)| / max |K_ii| (log)."""
    peak = np.max(np.abs(K), axis=0)
    tt = np.concatenate([t, t_ext[1:]])
    KK = np.abs(np.concatenate([K, K_ext[1:]])) / peak
    env = np.maximum.accumulate(KK[::-1], axis=0)[::-1]
    for i, d in enumerate(dofs):
        ax.semilogy(tt, env[:, i], color=COLORS[i % len(COLORS)], lw=1.0, label=_label(d))
    T = t[-1]
    ax.set_xlim(0, tt[-1])
    ax.set_ylim(max(1e-7, 0.3 * float(env[-1].min())), 1.5)
    ax.axvline(T, color="k", ls="--", lw=1.0)
    ax.axvspan(T, tt[-1], color="0.9", zorder=0)
    if check.t_resolved < T - 1e-9:
        ax.axvline(check.t_resolved, color="0.4", ls="-.", lw=0.8)
        ax.text(check.t_resolved, 0.9 * ax.get_ylim()[1],
                r"grid resolves K to $\pi/\Delta\omega$ ", fontsize=7, rotation=90, va="top",
                ha="right")
    ax.text(T, ax.get_ylim()[0], f"memory time {T:g} s ", fontsize=7.5, rotation=90,
            ha="right", va="bottom")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"$\max_{s \geq t} |K_{ii}(s)|\, /\, \max |K_{ii}|$")
    ax.set_title("what a memory time t leaves out (shaded: beyond the case's)", fontsize=9)
    ax.grid(alpha=0.3, which="major")
    ax.legend(fontsize=6.5, ncol=2, loc="lower left")
    note(ax, f"left out at {T:g} s: max |K| = {cut:.1e}\nof the peak (all entries)",
         loc="upper right")


def _align_zero(ax, other):
    """Limits of a twin axes such that both zeros are at the same height."""
    lo, hi = ax.get_ylim()
    lo2, hi2 = other.get_ylim()
    if not (lo < 0 < hi and lo2 < 0 < hi2):
        return
    f = lo / hi
    hi2 = max(hi2, lo2 / f)
    other.set_ylim(f * hi2, hi2)


def _irf_note(ax, ds, check):
    tail = check.tail_share
    note(ax, "stored K(t) against $(2/\\pi)\\int B(\\omega)\\cos\\omega t\\,d\\omega$ "
             f"(grid + tail), t <= {check.t_resolved:.3g} s:\n"
             f"max error {check.error:.1e} (tolerance: the Ogilvie damping error "
             f"{check.tolerance:.1e}): {'met' if check.ok else 'NOT MET'}\n"
             f"tail beyond {float(ds['omega'].values[-1]):.3g} rad/s "
             f"(B ~ $\\omega^{{-{int(ds.attrs.get('irf_tail_exponent', 0))}}}$): "
             f"{100 * tail.min():.2g}-{100 * tail.max():.2g} % of $K_{{ii}}(0)$",
         loc="upper right", color="black" if check.ok else "red")


def irf_figure(ds, path, case, check=None, dpi: int = DPI):
    """Radiation IRFs K_ii(t) of the first six flexible modes, heave and pitch (paper fig. 4).

    Top and bottom left: K(t) over its decay (to 1.3 times the time after which every
    |K_ii| stays below 1 % of its peak); bottom right: what a memory time t would leave
    out, max over s >= t of |K_ii(s)| relative to the peak, on a log scale up to 1.25
    times the case's memory time (beyond it, K continued from B by the same transform).  Printed: the IRF against (2/pi) int B cos
    (:func:`hydroelastic.diagnostics.irf_check`), the share of the high-frequency tail
    and what is cut (:func:`hydroelastic.diagnostics.irf_beyond_memory`).

    Parameters
    ----------
    ds : xarray.Dataset
        The modal database of the case.
    path : path of the PNG
    case : hydroelastic.case.Case
    check : IrfCheck, optional
        :func:`~hydroelastic.diagnostics.irf_check` of ``ds``, if already computed.
    dpi : int

    Returns
    -------
    pathlib.Path
    """
    from ..diagnostics import irf_beyond_memory, irf_check
    check = check or irf_check(ds)
    dofs = _dofs(ds)
    t = ds["time"].values
    K = _diag(ds, "irf", "time")
    t_ext, K_ext_full, cut = irf_beyond_memory(ds)
    K_ext = np.einsum("tii->ti", K_ext_full)
    t_show = min(t[-1], 10 * np.ceil(0.13 * _settle_time(t, K)))
    el = [i for i, d in enumerate(dofs) if d.startswith("elastic")][:6]
    fig = plt.figure(figsize=(11, 7.8))
    gs = fig.add_gridspec(2, 2, height_ratios=(1.1, 1.0))
    ax = fig.add_subplot(gs[0, :])
    _irf_lines(ax, t, K, el, dofs, 1e6, "MN/m", t_show)
    ax.set_title(f"first {len(el)} flexible modes", fontsize=9)
    ax.legend(fontsize=7.5, loc="center right")
    _irf_note(ax, ds, check)
    ax = fig.add_subplot(gs[1, 0])
    rigid = [("heave", 1e6, "MN/m", "tab:purple"), ("pitch", 1e9, "GN m/rad", "tab:brown")]
    axes = [ax, ax.twinx()]
    for a, (name, scale, unit, col) in zip(axes, rigid):
        if name in dofs:
            i = dofs.index(name)
            a.plot(t, K[:, i] / scale, color=col, lw=1.2, label=f"{name} ({unit})")
            a.set_ylabel(f"$K_{{{name}}}(t)$ ({unit})", color=col)
    ax.axhline(0.0, color="0.5", lw=0.5)
    _align_zero(*axes)
    ax.set(xlim=(0, t_show), xlabel="t (s)")
    ax.set_title("rigid heave (left axis) and pitch (right axis)", fontsize=9)
    ax.grid(alpha=0.3)
    h = [ln for a in axes for ln in a.get_lines() if not ln.get_label().startswith("_")]
    ax.legend(h, [ln.get_label() for ln in h], fontsize=7.5, loc="upper right")
    _decay_panel(fig.add_subplot(gs[1, 1]), t, K, t_ext, K_ext, dofs, check, cut)
    fig.suptitle(case_title(case, "radiation impulse response functions (diagonal "
                            "entries, modal basis)", ds), fontsize=11)
    fig.tight_layout()
    return save(fig, path, dpi)


def _band(ax, band):
    ax.axvspan(band[0], band[1], color="0.93", zorder=0)


def _coef_column(axes, ds, idx, A, B, X, A_inf, band):
    dofs = _dofs(ds)
    w = ds["omega"].values
    u = _units(dofs[idx[0]])
    mk = dict(marker=".", ms=4) if w.size < 30 else {}     # a coarse grid: show its points
    for c, i in enumerate(idx):
        col = COLORS[c % len(COLORS)]
        axes[0].plot(w, A[:, i], color=col, lw=1.2, label=_label(dofs[i]), **mk)
        axes[0].axhline(A_inf[i], color=col, lw=0.9, ls="--")
        axes[1].plot(w, B[:, i], color=col, lw=1.2, **mk)
        axes[2].plot(w, np.abs(X[:, i]), color=col, lw=1.2, **mk)
    axes[0].plot([], [], color="0.3", ls="--", lw=0.9, label=r"$A_\infty$")
    for ax, q, unit in zip(axes, ("A", "B", "|X|"), u[2:]):
        _band(ax, band)
        ax.set_ylabel(f"{q} ({unit})")
        ax.grid(alpha=0.3)
        ax.set_xlim(0, w[-1])
    axes[0].legend(fontsize=7, loc="best")
    axes[0].set_title(u[0] if len(idx) == 1 else "elastic modes", fontsize=9)
    axes[2].set_xlabel(r"$\omega$ (rad/s)")


def coefficients_figure(ds, path, case, n_elastic: int = 4, dpi: int = DPI):
    """Added mass A(omega) with A_inf, damping B(omega) and head-sea excitation |X(omega)|
    (per unit wave amplitude) of heave, pitch and the first elastic modes (diagonal
    entries); the case's wave band (its lambda/L sweep) shaded.

    Parameters
    ----------
    ds : xarray.Dataset
        The modal database of the case.
    path : path of the PNG
    case : hydroelastic.case.Case
    n_elastic : int
        Elastic modes shown.
    dpi : int

    Returns
    -------
    pathlib.Path
    """
    from ..hydrodynamics.database import wave_band
    dofs = _dofs(ds)
    A = _diag(ds, "added_mass", "omega")
    B = _diag(ds, "radiation_damping", "omega")
    A_inf = np.diag(ds["added_mass_inf"].transpose("influenced_dof", "radiating_dof").values)
    heads = np.atleast_1d(ds["wave_direction"].values)
    h = int(np.argmin(np.abs(np.cos(heads) + 1)))                     # head seas
    X = ds["excitation_force"].isel(wave_direction=h).transpose(
        "omega", "influenced_dof").sel(influenced_dof=ds["radiating_dof"].values).values
    band = wave_band(case)
    groups = [[dofs.index(d)] for d in ("heave", "pitch") if d in dofs]
    el = [i for i, d in enumerate(dofs) if d.startswith("elastic")][:n_elastic]
    groups += [el] if el else []
    fig, axes = plt.subplots(3, len(groups), figsize=(4.0 * len(groups), 8.2), sharex=True,
                             squeeze=False)
    for c, idx in enumerate(groups):
        _coef_column(axes[:, c], ds, idx, A, B, X, A_inf, band)
    note(axes[2, 0], f"shaded: the case's waves,\n{band[0]:.3g}-{band[1]:.3g} rad/s "
                     f"(lambda/L {case.lambda_over_L[1]:g}-{case.lambda_over_L[0]:g})",
         loc="upper right")
    fig.suptitle(case_title(case, f"hydrodynamic coefficients ({ds.sizes['omega']} "
                            f"frequencies, heading {np.degrees(heads[h]):.0f} deg)", ds),
                 fontsize=11)
    fig.tight_layout()
    return save(fig, path, dpi)


def state_space_figure(ds, path, case, check=None, dpi: int = DPI):
    """The state-space realisation C exp(A t) B against the IRF, in time and frequency.

    Normalised diagonal entries of heave, pitch and the first two elastic modes; the
    error by frequency (max over all entries, relative per entry) against the database's
    ``ss_tolerance`` (:func:`hydroelastic.diagnostics.state_space_check`).

    Parameters
    ----------
    ds : xarray.Dataset
        The modal database of the case (a realisation is added if it has none).
    path : path of the PNG
    case : hydroelastic.case.Case
    check : StateSpaceCheck, optional
        :func:`~hydroelastic.diagnostics.state_space_check` of ``ds``, if already computed.
    dpi : int

    Returns
    -------
    pathlib.Path
    """
    from ..diagnostics import state_space_check
    check = check or state_space_check(ds)
    dofs = _dofs(ds)
    idx = [i for i, d in enumerate(dofs) if d in ("heave", "pitch", "elastic_1", "elastic_2")]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.4))
    Kd = np.einsum("tii->ti", check.irf)
    Sd = np.einsum("tii->ti", check.ss_impulse)
    Wd = np.einsum("wii->wi", check.irf_response)
    Vd = np.einsum("wii->wi", check.ss_response)
    for c, i in enumerate(idx):
        col = COLORS[c]
        s = np.max(np.abs(Kd[:, i]))
        axes[0].plot(check.time, Kd[:, i] / s, color=col, lw=1.3, label=_label(dofs[i]))
        axes[0].plot(check.time, Sd[:, i] / s, color="k", lw=0.8, ls="--")
        s = np.max(np.abs(Wd[:, i]))
        axes[1].plot(check.omega, np.abs(Wd[:, i]) / s, color=col, lw=1.3)
        axes[1].plot(check.omega, np.abs(Vd[:, i]) / s, color="k", lw=0.8, ls="--")
    axes[0].plot([], [], color="k", ls="--", lw=0.8, label="state space")
    t_show = min(check.time[-1], 10 * np.ceil(0.13 * _settle_time(check.time, Kd)))
    axes[0].set(xlabel="t (s)", ylabel=r"$K_{ii}(t)\, /\, \max |K_{ii}|$",
                title="impulse response: IRF (colour) and state space", xlim=(0, t_show))
    axes[0].legend(fontsize=7.5)
    axes[1].set(xlabel=r"$\omega$ (rad/s)",
                ylabel=r"$|\hat K_{ii}(\omega)|\, /\, \max |\hat K_{ii}|$",
                title=r"frequency response $\hat K(\omega) = \int_0^T K e^{i\omega t} dt$")
    e = check.error_by_frequency()
    axes[2].semilogy(check.omega, e, color="tab:blue", lw=1.2, label="max over the entries")
    axes[2].axhline(check.tolerance, color="tab:red", ls="--", lw=1.0,
                    label=f"ss_tolerance {check.tolerance:.1e}")
    axes[2].set(xlabel=r"$\omega$ (rad/s)", ylabel="relative error (per entry)",
                title="state space vs IRF, frequency domain",
                ylim=(0.5 * float(e.min()), 30 * max(check.tolerance, float(e.max()))))
    axes[2].legend(fontsize=7.5, loc="lower right")
    verdict = "met" if check.ok else "NOT MET"
    note(axes[2], f"order {check.order}\nfrequency-domain error "
                  f"{check.error_frequency:.2e}\n(tolerance {check.tolerance:.1e}: {verdict})\n"
                  f"time-domain error {check.error_time:.2e}", loc="upper right",
         color="black" if check.ok else "red")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.title.set_fontsize(9)
    fig.suptitle(case_title(case, "state-space radiation model against the IRF "
                            f"({ds.attrs.get('basis_kind', 'modal')} basis)", ds), fontsize=11)
    fig.tight_layout()
    return save(fig, path, dpi)

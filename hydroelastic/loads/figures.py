"""Design-load figures (PNG, matplotlib Agg, written atomically).

- :func:`spectrum_figure`: a response spectrum with the wave spectrum (twin axes);
- :func:`peaks_figure`: exceedance of the time-domain cycle maxima against Rayleigh
  (frequency-domain std) and the Weibull fit;
- :func:`long_term_figure`: long-term exceedance per cycle with the return values;
- :func:`damage_heatmap`: damage (or any value) per scatter cell as a heat map.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from orchestrator.files import atomic_path  # noqa: E402


def _save(fig, path) -> Path:
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)
    plt.close(fig)
    return Path(path)


def spectrum_figure(omega, S_wave, S_resp, title, path, split_omega=None,
                    two_node=None, unit="N m") -> Path:
    """|H|^2 S (left axis) and S (right axis) against omega."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(omega, S_resp, color="tab:blue", lw=1.3, label="response $|H|^2 S$")
    ax.set_xlabel(r"$\omega$ (rad/s)")
    ax.set_ylabel(f"response spectrum ({unit}$^2$ s/rad, log)")
    top = float(np.max(S_resp)) if np.size(S_resp) else 1.0
    if top > 0:
        ax.set_yscale("log")
        ax.set_ylim(top * 1e-5, top * 3)
    ax2 = ax.twinx()
    ax2.plot(omega, S_wave, color="tab:gray", lw=1.0, ls="--", label="wave $S(\\omega)$")
    ax2.set_ylabel(r"wave spectrum (m$^2$ s/rad)")
    for w, lab, c in ((split_omega, "WF/HF split", "tab:green"),
                      (two_node, "2-node wet", "tab:red")):
        if w is not None and np.isfinite(w) and omega[0] <= w <= omega[-1]:
            ax.axvline(w, color=c, lw=0.8, ls=":", label=lab)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=8)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def peaks_figure(peaks, troughs, sigma_fd, weibull_pos, weibull_neg, title, path,
                 unit="N m") -> Path:
    """Exceedance of cycle maxima (sagging) and minima (hogging) vs Rayleigh and Weibull."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    top = 0.0
    for data, (k, lam), c, lab in ((peaks, weibull_pos, "tab:blue", "maxima (+)"),
                                   (troughs, weibull_neg, "tab:red", "minima (-)")):
        v = np.sort(np.asarray(data, float))[::-1]
        if v.size == 0:
            continue
        q = np.arange(1, v.size + 1) / (v.size + 1.0)
        ax.semilogy(v, q, ".", ms=3, color=c, label=f"time domain {lab}")
        x = np.linspace(0, v.max() * 1.1, 200)
        if np.isfinite(k) and np.isfinite(lam):
            ax.semilogy(x, np.exp(-(x / lam) ** k), "-", color=c, lw=1,
                        label=f"Weibull fit {lab}: k = {k:.2f}")
        top = max(top, v.max() * 1.1)
    x = np.linspace(0, top, 200)
    ax.semilogy(x, np.exp(-x ** 2 / (2 * sigma_fd ** 2)), "k--", lw=1.2,
                label=r"Rayleigh, $\sigma$ from $\sqrt{m_0}$")
    ax.set_ylim(bottom=max(1e-4, 0.5 / max(len(peaks), 1)))
    ax.set_xlabel(f"cycle maximum ({unit})")
    ax.set_ylabel("exceedance probability")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    return _save(fig, path)


def long_term_figure(x, q, marks, title, path, unit="N m", anchors=None) -> Path:
    """Q_LT(x) on a log axis; ``marks`` [(label, q, x)] the return values."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.semilogy(x, q, color="tab:blue", lw=1.4, label="long term (spectral)")
    for lab, qq, xx in marks:
        ax.plot([xx], [qq], "o", ms=5, label=f"{lab}: {xx:.3g} {unit}")
        ax.axhline(qq, color="gray", lw=0.5, ls=":")
    for lab, xx in (anchors or []):
        ax.axvline(xx, color="tab:red", lw=0.8, ls="--", label=f"{lab}: {xx:.3g} {unit}")
    ax.set_xlabel(f"cycle maximum ({unit})")
    ax.set_ylabel("exceedance probability per cycle")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    return _save(fig, path)


def damage_heatmap(hs, tp, values, title, path, label="share of the damage",
                   period="Tp") -> Path:
    """Values per (Hs, T) cell as a heat map (cells summed over headings)."""
    hs, tp, values = (np.asarray(a, float) for a in (hs, tp, values))
    H, T = np.unique(hs), np.unique(tp)
    grid = np.full((H.size, T.size), np.nan)
    for h, t, v in zip(hs, tp, values):
        i, j = np.searchsorted(H, h), np.searchsorted(T, t)
        grid[i, j] = v if np.isnan(grid[i, j]) else grid[i, j] + v
    fig, ax = plt.subplots(figsize=(6.8, 4.6))
    edges = lambda c: np.concatenate([[c[0] - (c[1] - c[0]) / 2 if c.size > 1 else c[0] - 0.5],
                                      (c[1:] + c[:-1]) / 2,
                                      [c[-1] + (c[-1] - c[-2]) / 2 if c.size > 1 else c[-1] + 0.5]])
    im = ax.pcolormesh(edges(T), edges(H), np.ma.masked_invalid(grid), cmap="viridis",
                       shading="flat")
    fig.colorbar(im, ax=ax, label=label)
    ax.set_xlabel(f"{period} (s)")
    ax.set_ylabel("Hs (m)")
    ax.set_title(title, fontsize=10)
    return _save(fig, path)

"""Files of the coupling study: ``study.csv``, ``thresholds.csv``, heat maps, verdict.

:func:`write_study` writes the rows and thresholds of a study result as CSV
(:data:`CSV_FIELDS`, :data:`THRESHOLD_FIELDS`), its verdict text and one
heat map per metric of :data:`METRICS` (:func:`heatmap`: a panel per variant
and step, schemes against mass ratio).  The figures of the default study are
in ``docs/coupling-lab/`` and discussed in ``docs/coupling-lab.md``.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from orchestrator.files import atomic_path, write_text

from .settings import LAB_SCHEMES, VARIANTS, lab_scheme

CSV_FIELDS = ["variant", "scheme", "steps_per_period", "dt", "ratio_by", "scale", "heave_ratio",
              "elastic1_ratio", "max_ratio", "status", "t_diverged", "failure", "rho_linear",
              "vbm", "vbm_reference", "vbm_error", "settled", "mean_iterations",
              "max_iterations", "wall_time", "n_steps"]
THRESHOLD_FIELDS = ["scheme", "steps_per_period", "dt", "sdof_ratio", "linear_ratio",
                    "measured_ratio", "measured_vs_sdof", "measured_vs_linear", "sdof_scale",
                    "linear_scale", "measured_scale", "measured_stable", "measured_diverged",
                    "runs"]

#: metric -> (title, colour-bar label, log colour scale)
METRICS = {
    "stability": ("stable or diverged (colour: time of divergence)", "time of divergence (s)",
                  False),
    "vbm_error": ("midship VBM error against the frequency domain",
                  "|VBM / VBM_FD - 1| (%)", True),
    "mean_iterations": ("mean iterations per step", "doStep passes per step", False),
    "max_iterations": ("max iterations per step", "doStep passes per step", False),
    "wall_time": ("wall time of the cell", "wall time (s)", True),
}


#: metric -> the line under the title of its heat map
LEGENDS = {"stability": "green 'ok' = stable to the end; coloured 'div' = diverged, with "
                        "the time (s) of divergence",
           "vbm_error": "value in %; grey 'div' = diverged (no amplitude)",
           "mean_iterations": "grey 'div' = diverged; '-' = explicit scheme (1 pass)",
           "max_iterations": "grey 'div' = diverged; '-' = explicit scheme (1 pass)",
           "wall_time": "seconds per cell (2 processes in parallel); diverged cells stop "
                        "early"}


#: the CSV units of the study's columns (text columns: None, named alone)
CSV_UNITS = {"variant": None, "scheme": None, "ratio_by": None, "status": None,
             "failure": None, "dt": "s", "t_diverged": "s", "wall_time": "s",
             "vbm": "N m", "vbm_reference": "N m"}


def _write_csv(path, rows, fields):
    """A study table with headers ``name [unit]`` (:data:`CSV_UNITS`, else ``[-]``)."""
    from ...results import csv_header
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([csv_header(f, CSV_UNITS.get(f, "-")) for f in fields])
        w.writerows([r.get(f, "") for f in fields] for r in rows)
    return path


def write_study(result, out_dir) -> list:
    """study.csv, thresholds.csv, verdict.txt and the heat maps."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = [_write_csv(out / "study.csv", result["rows"], CSV_FIELDS)]
    if result["thresholds"]:
        files.append(_write_csv(out / "thresholds.csv", result["thresholds"], THRESHOLD_FIELDS))
    write_text(out / "verdict.txt", result["verdict"] + "\n")
    files.append(out / "verdict.txt")
    for metric in METRICS:
        files.append(heatmap(result, metric, out / f"heatmap_{metric}.png"))
    return files


def heatmap(result, metric, path):
    """One figure: a panel per (variant, dt), schemes x mass ratio, coloured by metric."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm, Normalize
    rows = result["rows"]
    title, label, log = METRICS[metric]
    variants = [v for v in VARIANTS if any(r["variant"] == v for r in rows)]
    steps = sorted({r["steps_per_period"] for r in rows})
    schemes = list(dict.fromkeys(r["scheme"] for r in rows))
    scales = sorted(result["ratios"], key=lambda s: result["ratios"][s]["max"])
    cell = {(r["variant"], r["steps_per_period"], r["scheme"], r["scale"]): r for r in rows}
    vals = [_value(metric, cell.get((v, n, sc, s))) for v in variants for n in steps
            for sc in schemes for s in scales]
    finite = [x for x in vals if math.isfinite(x) and (x > 0 or not log)]
    vmin, vmax = (min(finite), max(finite)) if finite else (1e-3, 1.0)
    if log and vmin == vmax:
        vmin, vmax = vmin / 2, vmax * 2
    norm = LogNorm(vmin, vmax) if log else Normalize(vmin, vmax if vmax > vmin else vmin + 1)
    cmap = plt.get_cmap("viridis" if metric != "stability" else "autumn").copy()
    fig, axes = plt.subplots(len(variants), len(steps), squeeze=False,
                             figsize=(2.0 + 2.3 * len(steps) * max(1, len(scales)) / 5,
                                      1.2 + 0.42 * len(schemes) * len(variants) + 0.9))
    im = None
    for i, v in enumerate(variants):
        for k, n in enumerate(steps):
            ax = axes[i][k]
            Z = np.array([[_value(metric, cell.get((v, n, sc, s))) for s in scales]
                          for sc in schemes])
            masked = np.ma.masked_invalid(Z if not log else np.where(Z > 0, Z, np.nan))
            im = ax.imshow(masked, cmap=cmap, norm=norm, aspect="auto")
            for a, sc in enumerate(schemes):
                for b, s in enumerate(scales):
                    r = cell.get((v, n, sc, s))
                    txt, colour = _cell_text(metric, r, Z[a, b])
                    ink = "black"
                    if r is not None and not math.isfinite(Z[a, b]):
                        ax.add_patch(plt.Rectangle((b - 0.5, a - 0.5), 1, 1, color=colour,
                                                   zorder=0))
                    elif math.isfinite(Z[a, b]) and (Z[a, b] > 0 or not log):
                        rgb = cmap(norm(Z[a, b]))[:3]
                        if 0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2] < 0.45:
                            ink = "white"
                    ax.text(b, a, txt, ha="center", va="center", fontsize=6.5, color=ink)
            ax.set_xticks(range(len(scales)))
            ax.set_xticklabels([f"{result['ratios'][s]['heave']:.2g}" for s in scales],
                               fontsize=7)
            ax.set_yticks(range(len(schemes)))
            ax.set_yticklabels(schemes if k == 0 else [], fontsize=7)
            ax.set_title(f"{'A_inf on ' + v}, dt = T/{n}", fontsize=8)
            if i == len(variants) - 1:
                ax.set_xlabel("heave A_inf / M", fontsize=7)
            ax.set_facecolor("white")
    fig.suptitle(f"{result['case']} ({result['structure']} structure), lambda/L = 1, "
                 f"{result['periods']} wave periods per cell: {title}\n{LEGENDS[metric]}",
                 fontsize=8.5)
    if im is not None:
        cb = fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.9, pad=0.02)
        cb.set_label(label, fontsize=8)
        cb.ax.tick_params(labelsize=7)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return Path(path)


def _value(metric, r) -> float:
    """The colour value of the cell ``r`` (a study row or None) for ``metric``."""
    if r is None:
        return math.nan
    if metric == "stability":
        return r["t_diverged"] if r["status"] != "stable" else math.nan
    if r["status"] != "stable" and metric != "wall_time":
        return math.nan
    if metric in ("mean_iterations", "max_iterations") and not _iterative(r):
        return math.nan
    v = r.get(metric, math.nan)
    if metric == "vbm_error":
        v = 100 * abs(v)
    return float(v) if v is not None else math.nan


def _iterative(row) -> bool:
    """Whether the row's scheme iterates (a laboratory preset, else its iteration count)."""
    sch = lab_scheme(row["scheme"]) if row["scheme"] in LAB_SCHEMES else None
    return sch.kind == "iterative" if sch is not None else row.get("mean_iterations", 1) > 1


def _cell_text(metric, r, z):
    """(text, background colour when the cell has no colour value)."""
    if r is None:
        return "", "white"
    div = r["status"] != "stable"
    if metric == "stability":
        if div:
            return f"div\n{r['t_diverged']:.0f} s" if math.isfinite(r["t_diverged"]) else \
                "fail", "#dddddd"
        return "ok", "#c8e6c9"
    if div and metric != "wall_time":
        return "div", "#dddddd"
    if metric in ("mean_iterations", "max_iterations") and not _iterative(r):
        return "-", "white"
    if not math.isfinite(z):
        return "", "white"
    if metric == "vbm_error":
        return f"{z:.2g}", "white"
    if metric == "mean_iterations":
        return f"{z:.1f}", "white"
    if metric == "max_iterations":
        return f"{z:.0f}", "white"
    return f"{z:.2g}", "white"

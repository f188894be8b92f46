"""What every figure shares: matplotlib (Agg), the structure styles, atomic PNG writing."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from orchestrator.files import atomic_path  # noqa: E402

#: resolution of the PNG files (dots per inch)
DPI = 120

STYLE = {"modal": dict(color="tab:blue", label="IRF (modal)"),
         "fem": dict(color="tab:red", label="TD (FE)")}

#: colours of a family of curves (modes, dofs)
COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
          "tab:pink", "tab:gray")

#: a text box in the corner of an axes (numbers printed on a figure)
BOX = dict(boxstyle="round,pad=0.3", facecolor="white", edgecolor="0.7", alpha=0.9)


def save(fig, path, dpi: int = DPI) -> Path:
    """Write a figure to a PNG file atomically and close it."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi)
    plt.close(fig)
    return Path(path)


def _finish(fig, ax, xlabel, ylabel, title, path, dpi: int = DPI):
    """Label a one-axes figure (grid, legend), lay it out and write it."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return save(fig, path, dpi)


def note(ax, text, loc="upper right", color="black", fontsize=7.5):
    """Print ``text`` in a box in a corner of ``ax`` (``loc``: upper/lower right/left)."""
    v, h = loc.split()
    x = 0.98 if h == "right" else 0.02
    y = 0.97 if v == "upper" else 0.03
    ax.text(x, y, text, transform=ax.transAxes, ha=h, va="top" if v == "upper" else "bottom",
            fontsize=fontsize, color=color, bbox=BOX)


def case_title(case, what: str, database=None) -> str:
    """``<case>: <what>`` with ``(coarse database)`` when the database is the coarse one."""
    coarse = database is not None and int(database.attrs.get("coarse", 0)) == 1
    return f"{case.name}: {what}" + (" (coarse database)" if coarse else "")

"""What every command-line module shares: the case option, lists, progress, CSV files."""
from __future__ import annotations

import csv
import os
import sys
from pathlib import Path

import numpy as np

from ..case import STRUCTURES


def add_case(p) -> None:
    p.add_argument("--case", default="paper_barge",
                   help="built-in case (paper_barge, issc_6750teu) or a case TOML file")


def add_structure(p, both: bool = True, default: str | None = None) -> None:
    choices = list(STRUCTURES) + (["both"] if both else [])
    p.add_argument("--structure", choices=choices,
                   default=default or ("both" if both else STRUCTURES[0]))


def lambdas(text) -> list:
    """``first:last:count`` (inclusive) or a comma list ``a,b,c``."""
    try:
        a, b, n = (float(v) for v in text.split(":"))
        return list(np.linspace(a, b, int(n)))
    except ValueError:
        try:
            return [float(v) for v in text.split(",")]
        except ValueError:
            raise ValueError(f"lambda/L list {text!r}: give first:last:count or a,b,c "
                             f"(numbers)") from None


def floats(text) -> tuple:
    return tuple(float(v) for v in text.split(","))


def ints(text) -> tuple:
    return tuple(int(v) for v in text.split(","))


class Bar:
    """A tqdm progress bar driven by fractions."""

    def __init__(self, desc):
        from tqdm import tqdm
        self.bar = tqdm(total=1000, desc=desc, leave=False, file=sys.stderr,
                        bar_format="{l_bar}{bar}| {elapsed}<{remaining}")

    def __call__(self, fraction):
        n = int(1000 * min(max(fraction, 0.0), 1.0))
        self.bar.update(n - self.bar.n)

    def close(self):
        self.bar.close()


def write_csv(path, rows) -> Path:
    """Write dict rows to a CSV file, atomically (a temporary file moved into place)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.partial")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)
    return path

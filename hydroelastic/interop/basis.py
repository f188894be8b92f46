"""Interface fields phi_i(x) from (and to) a basis CSV.

Format (docs/interop.md, "Basis CSV"): a header row, then one row per station::

    x [m],heave,pitch,elastic_1
    0.0,1.0,-143.3,2.0
    ...

- the first column is ``x`` (m, in the case frame: from the aft end / AP to the
  bow; a bracketed unit such as ``x [m]`` is allowed), strictly increasing and
  spanning the case's beam [x_aft, x_fore] (to 1e-6 of its length);
- then one column per dof, named (the database's dof names), giving the
  vertical displacement field phi_i(x) (m per unit dof: heave 1, pitch
  x - x_G bow up, elastic modes as normalised);
- at least 2 rows, every value a finite number.  Between the rows phi is
  interpolated linearly (a field sampled at the database's 257 ``x_basis``
  points, as :func:`write_basis_csv` writes it, is reproduced exactly).
"""
from __future__ import annotations

import csv
import hashlib
import logging
import math
import re
from pathlib import Path

import numpy as np

from fmus.structure.basis import InterfaceBasis

LOG = logging.getLogger(__name__)

#: largest basis CSV accepted (bytes)
MAX_CSV_BYTES = 20_000_000
#: relative tolerance of "the CSV basis is the case's modal basis"
SAME_BASIS_TOL = 1e-9


class InteropError(ValueError):
    """A file or option of an import or export that cannot be used (one line)."""


class TabulatedModes:
    """phi_i(x) tabulated at stations, linear in between (a modal basis's ``modes``)."""

    def __init__(self, x, values, names):
        self.x = np.asarray(x, dtype=float)
        self.values = np.asarray(values, dtype=float)
        self.names = list(names)

    def __call__(self, x, deriv: int = 0) -> np.ndarray:
        if deriv:
            raise InteropError("a basis CSV gives the fields phi_i(x) only, not their "
                               "derivatives (the structure models use the case's own basis)")
        x = np.atleast_1d(np.asarray(x, dtype=float))
        return np.vstack([np.interp(x, self.x, v) for v in self.values])


def _header_name(text: str) -> str:
    """``'pitch [m/rad]'`` -> ``'pitch'`` (a bracketed unit is dropped)."""
    return re.sub(r"\s*\[[^\]]*\]\s*$", "", text.strip())


def _rows(path: Path) -> list[list[str]]:
    if not path.exists():
        raise FileNotFoundError(f"basis CSV {str(path)!r} does not exist")
    if not path.is_file():
        raise InteropError(f"basis CSV {str(path)!r} is not a regular file")
    if path.stat().st_size > MAX_CSV_BYTES:
        raise InteropError(f"basis CSV {str(path)!r} is larger than {MAX_CSV_BYTES // 10**6} "
                           f"MB")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise InteropError(f"basis CSV {str(path)!r} is not UTF-8 text") from None
    return [r for r in csv.reader(text.splitlines()) if any(c.strip() for c in r)]


def read_basis_csv(path, case=None):
    """Read a basis CSV (format in the module docstring).

    Parameters
    ----------
    path : path
    case : hydroelastic.case.Case, optional
        When given, x must span its beam [x_aft, x_fore].

    Returns
    -------
    x : array (n_x,)
    values : array (n_dof, n_x)
    names : list of str
    """
    path = Path(path)
    rows = _rows(path)
    name = path.name
    if not rows:
        raise InteropError(f"basis CSV {name} is empty; expected a header 'x,<dof>,...' and "
                           f"one row per station")
    header = [_header_name(h) for h in rows[0]]
    if header[0].lower() != "x":
        raise InteropError(f"basis CSV {name}: the first column is {rows[0][0]!r}; it must be "
                           f"'x' (m), then one column per dof")
    names = header[1:]
    if not names:
        raise InteropError(f"basis CSV {name} has no dof column; expected 'x' and one column "
                           f"per dof")
    bad = [n for n in names if not n]
    dup = sorted({n for n in names if names.count(n) > 1})
    if bad or dup:
        raise InteropError(f"basis CSV {name}: dof column names must be non-empty and distinct "
                           f"(got {', '.join(repr(n) for n in names)})")
    data = np.empty((len(rows) - 1, len(header)))
    for r, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise InteropError(f"basis CSV {name}: row {r} has {len(row)} fields; the header "
                               f"has {len(header)} ({', '.join(header)})")
        for c, cell in enumerate(row):
            try:
                data[r - 2, c] = float(cell)
            except ValueError:
                raise InteropError(f"basis CSV {name}: row {r}, column {header[c]!r}: "
                                   f"{cell.strip()!r} is not a number") from None
            if not math.isfinite(data[r - 2, c]):
                raise InteropError(f"basis CSV {name}: row {r}, column {header[c]!r}: "
                                   f"{cell.strip()} is not finite")
    if data.shape[0] < 2:
        raise InteropError(f"basis CSV {name} has {data.shape[0]} row(s) of stations; at least "
                           f"2 are needed")
    x = data[:, 0]
    dx = np.diff(x)
    if np.any(dx <= 0):
        i = int(np.argmax(dx <= 0))
        raise InteropError(f"basis CSV {name}: x must be strictly increasing; row {i + 3} has "
                           f"x = {x[i + 1]:.6g} after {x[i]:.6g}")
    if case is not None:
        tol = 1e-6 * (case.x_fore - case.x_aft)
        if x[0] > case.x_aft + tol or x[-1] < case.x_fore - tol:
            raise InteropError(f"basis CSV {name}: x spans [{x[0]:.6g}, {x[-1]:.6g}] m; it must "
                               f"span the beam of case {case.name!r}, [{case.x_aft:.6g}, "
                               f"{case.x_fore:.6g}] m (case frame: x from the aft end to the "
                               f"bow)")
    return x, data[:, 1:].T.copy(), names


def write_basis_csv(path, ds) -> Path:
    """Write a database's ``basis_shape`` as a basis CSV (shortest round-trip floats)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = [str(n) for n in ds["radiating_dof"].values]
    phi = ds["basis_shape"].sel(radiating_dof=names).transpose("radiating_dof", "x_basis")
    x = ds["x_basis"].values
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["x [m]"] + names)
        for k in range(x.size):
            w.writerow([repr(float(x[k]))] + [repr(float(v)) for v in phi.values[:, k]])
    return path


def import_basis(case, path):
    """The interface basis of an import: the case's modal basis if the CSV reproduces it
    (same names, fields within 1e-9), else a tabulated ``modal`` basis of the CSV.

    Returns
    -------
    basis : InterfaceBasis
    info : dict
        ``basis_source`` ("case" or "csv"), ``basis_csv`` (path), ``basis_csv_sha256``.
    """
    from ..structure import basis_from_case
    path = Path(path)
    x, values, names = read_basis_csv(path, case)
    custom = InterfaceBasis("modal", case.x_aft, case.x_fore,
                            modes=TabulatedModes(x, values, names), names=names)
    info = {"basis_csv": str(path),
            "basis_csv_sha256": hashlib.sha256(path.read_bytes()).hexdigest()}
    try:
        own = basis_from_case(case, "modal")
    except Exception as err:  # noqa: BLE001 - a case without a modal basis: keep the CSV's
        LOG.info("case %s has no modal basis to compare with (%s)", case.name, err)
        own = None
    if own is not None and own.names == names:
        xs = np.linspace(case.x_aft, case.x_fore, 257)
        a, b = custom(xs), own(xs)
        scale = np.maximum(np.max(np.abs(b), axis=1, keepdims=True), 1e-300)
        diff = float(np.max(np.abs(a - b) / scale))
        if diff <= SAME_BASIS_TOL:
            LOG.info("basis CSV %s is the modal basis of case %s (max difference %.1e)",
                     path.name, case.name, diff)
            return own, dict(info, basis_source="case")
        LOG.warning("basis CSV %s has the dof names of case %s but differs from its modal basis "
                    "by %.2g (relative): the case's structure FMUs will refuse this database "
                    "(basis signature); the Hydro FMU runs on it", path.name, case.name, diff)
    else:
        LOG.info("basis CSV %s (dofs %s) is not the modal basis of case %s: tabulated basis",
                 path.name, ", ".join(names), case.name)
    return custom, dict(info, basis_source="csv")


def check_headings(case, headings, source) -> None:
    """Every heading of the case must be in the source (a run takes the excitation at the
    case's heading: no interpolation between headings)."""
    have = np.atleast_1d(np.asarray(headings, dtype=float))
    missing = [h for h in case.headings
               if not np.any(np.abs(np.angle(np.exp(1j * (have - h)))) <= 1e-6)]
    if missing:
        def deg(hs):
            return ", ".join(f"{math.degrees(h):g}" for h in hs)
        raise InteropError(
            f"imported database {source}: headings {deg(have)} deg do not include the case's "
            f"{deg(missing)} deg (hydro.headings_deg of case {case.name}); allowed: a source "
            f"solved at every heading of the case")

"""A database file (imported, or built for another run) as the database of a case.

The case key ``hydro.database = "file.nc"`` (relative to the case file) or the
``--database FILE`` option of the commands puts a file in the place of the database
the case would build: :func:`hydroelastic.hydrodynamics.database.load_database`
returns :func:`database_for_case`, so that run, rao, reference, sea-states,
long-term, fatigue, build and export-system all use it.  What the file must be
for the case (each refused with a one-line :class:`DatabaseError` naming the file,
what it holds and what is allowed):

- a database in our layout (``import-database`` writes one);
- the interface basis the structure exchanges: modal for the modal structure,
  stations for the FEM one;
- on the case's fields: the same dof names and fields phi_i(x) as the case's
  basis (a rigid-only file, heave and pitch, has no elastic dofs: refused with
  what to import instead);
- the case's water (rho, g, depth) and every heading of the case;
- the checks of a database read from a file
  (:func:`hydroelastic.hydrodynamics.quality.check_database`).
"""
from __future__ import annotations

import dataclasses
import logging
import math
from pathlib import Path

import numpy as np

LOG = logging.getLogger(__name__)
#: what a file that is not a database of ours wants
IMPORT_HINT = ("a WAMIT or Capytaine file is imported first (hydroelastic import-database "
               "--wamit PREFIX | --capytaine FILE)")


def with_database(case, path):
    """``case`` (a Case or what :func:`hydroelastic.case.resolve` takes) with its
    database file set to ``path`` (the ``--database`` option)."""
    from ..case import resolve
    case = resolve(case)
    p = Path(path).expanduser()
    if not p.is_file():
        what = "is a folder" if p.is_dir() else "does not exist"
        raise FileNotFoundError(f"--database {str(path)!r} {what} (a database file "
                                f"written by import-database or database)")
    return dataclasses.replace(case, database=str(p.resolve()))


def _same_depth(a, b) -> bool:
    if math.isinf(a) or math.isinf(b):
        return math.isinf(a) and math.isinf(b)
    return abs(a - b) <= 1e-9 * max(abs(a), abs(b))


def database_for_case(case, basis_kind: str):
    """The database file ``case.database`` checked for the case and ``basis_kind``.

    Parameters
    ----------
    case : hydroelastic.case.Case
        With ``database`` set (an absolute path).
    basis_kind : {"modal", "stations"}

    Returns
    -------
    xarray.Dataset
    """
    from ..hydrodynamics.quality import DatabaseError
    from ..hydrodynamics.storage import basis_matches, read_database
    from ..structure import basis_from_case
    from .basis import check_headings
    from .basis import InteropError
    path = Path(case.database)
    where = f"database {path.name}"
    try:
        ds = read_database(path)
    except DatabaseError as err:
        raise DatabaseError(f"{err}; {IMPORT_HINT}") from None
    a = ds.attrs
    kind = str(a.get("basis_kind"))
    if kind != basis_kind:
        need = {"modal": "modal", "stations": "fem"}.get(basis_kind, basis_kind)
        raise DatabaseError(
            f"{where} has a {kind} interface basis; the {need} structure exchanges a "
            f"{basis_kind} one: run the {'modal' if kind == 'modal' else 'fem'} structure "
            f"(--structure {'modal' if kind == 'modal' else 'fem'}) or give a {basis_kind} "
            f"database")
    basis = basis_from_case(case, basis_kind)
    if not basis_matches(ds, basis):
        have = [str(n) for n in ds["radiating_dof"].values]
        rigid = not set(have) - {"heave", "pitch"}
        why = (f"it has rigid dofs only ({', '.join(have)}): import the elastic modes as "
               f"generalised dofs too (WAMIT modes 7+, Capytaine dofs of other names) with "
               f"the case's basis CSV (export-database --format wamit writes it)" if rigid else
               f"its dofs {', '.join(have)} or their fields phi_i(x) are not the case's: "
               f"import it with the case's basis CSV (export-database --format wamit writes "
               f"it), or a case whose structure gives these fields")
        raise DatabaseError(f"{where} does not hold the {basis_kind} basis of case "
                            f"{case.name} ({', '.join(basis.names)}): {why}")
    for name, mine in (("rho", case.rho), ("g", case.g)):
        theirs = float(a.get(name, math.nan))
        if not abs(theirs - mine) <= 1e-9 * mine:
            raise DatabaseError(f"{where} was made with {name} = {theirs:g}, case {case.name} "
                                f"has {name} = {mine:g}; allowed: the case's water")
    depth = float(a.get("depth", math.nan))
    if not _same_depth(depth, case.depth):
        raise DatabaseError(f"{where} was made in depth {depth:g} m, case {case.name} has "
                            f"{case.depth:g} m; allowed: the case's water")
    try:
        check_headings(case, np.atleast_1d(ds["wave_direction"].values), path.name)
    except InteropError as err:
        raise DatabaseError(str(err)) from None
    if str(a.get("case_key")) != case.key() and str(a.get("case_name")) != case.name:
        LOG.warning("%s was made for case %s, used for case %s (the same basis and water)",
                    where, a.get("case_name"), case.name)
    LOG.info("%s: %s, %s basis (%s)", case.name, path, basis_kind,
             a.get("import_format", "built"))
    return ds


def frequency_range(case) -> tuple[float, float, str]:
    """(omega_lo, omega_hi, what) of ``case.database`` without reading its variables."""
    import xarray as xr
    from ..hydrodynamics.quality import DatabaseError
    from ..hydrodynamics.storage import _engine
    path = Path(case.database)
    try:
        with xr.open_dataset(path, engine=_engine()) as f:
            om = f["omega"].values
    except Exception as err:  # noqa: BLE001 - one line naming the file
        raise DatabaseError(f"database file {str(path)!r} could not be read: "
                            f"{str(err).splitlines()[0] if str(err) else type(err).__name__}"
                            f"; {IMPORT_HINT}") from None
    return float(np.min(om)), float(np.max(om)), f"the database {path.name}"

"""The frequency range of the database a run will use, known before any BEM solve.

A wave outside the database's frequencies stops a run (no extrapolation); this module
refuses it before anything is solved or simulated, named by lambda/L: the range is the
stored database's grid when one matches the case, else the grid a build would make
(:func:`hydroelastic.hydrodynamics.database.frequency_grid`: hydro.omega_min to
hydro.omega_max, for a box capped where its panels stop resolving the waves).
"""
from __future__ import annotations

import functools
import logging
import math
from pathlib import Path

import xarray as xr

from ..case import basis_of
from ..case_checks import CaseError

LOG = logging.getLogger(__name__)


def _lambda_of(case, omega: float) -> float:
    from ..dispersion import wavelength_from_frequency
    return wavelength_from_frequency(omega, case.g, case.depth) / case.length


def check_wave_lengths(case, lambdas, name: str = "lambda_over_L", omega_range=None,
                       grid: str = "the BEM grid") -> None:
    """Waves of lengths ``lambdas`` (lambda / L) must lie inside the database's frequency
    range ``omega_range`` (default [hydro.omega_min, hydro.omega_max]): refused before
    any solve, named by lambda/L, with the lambda/L range that is allowed.  ``name`` is
    the option or key the user wrote, ``grid`` what the range is."""
    lo, hi = (case.omega_min, case.omega_max) if omega_range is None else omega_range
    tol = 1e-9
    bad = [(float(v), case.wave_frequency(float(v))) for v in lambdas]
    bad = [(v, w) for v, w in bad if not lo * (1 - tol) <= w <= hi * (1 + tol)]
    if not bad:
        return
    longest, shortest = _lambda_of(case, lo), _lambda_of(case, hi)
    first = math.ceil(shortest * 1e4 * (1 + 1e-12)) / 1e4     # rounded inward
    last = math.floor(longest * 1e4 * (1 - 1e-12)) / 1e4
    shown = ", ".join(f"{v:.4g} ({w:.4g} rad/s)" for v, w in bad[:3]) + \
        (f" and {len(bad) - 3} more" if len(bad) > 3 else "")
    top = (f"hydro.omega_max = {hi:.4g}" if hi >= case.omega_max * (1 - tol) else
           f"{hi:.4g}, where the panels stop resolving the waves (hydro.omega_max = "
           f"{case.omega_max:g})")
    raise CaseError(f"{name}: lambda/L = {shown} outside {grid} of case {case.name}, "
                    f"hydro.omega_min = {lo:.4g} to {top} rad/s; allowed: lambda/L from "
                    f"{first:g} to {last:g}, or widen hydro.omega_min / hydro.omega_max")


def database_range(case, basis_kind: str, coarse: bool = False) -> tuple[float, float, str]:
    """(omega_lo, omega_hi, what): the frequency range (rad/s) of the database of a case
    and basis, without solving: the stored database's grid, else the predicted one."""
    from ..hydrodynamics.database import (build_plan, database_key, default_cache_dir,
                                          shipped_path)
    from ..structure import basis_from_case
    if getattr(case, "database", None):     # hydro.database / --database: that file's grid
        from ..interop.use import frequency_range
        return frequency_range(case)
    basis = basis_from_case(case, basis_kind)
    key = database_key(case, basis, coarse=coarse)
    for path in (shipped_path(case.name, basis_kind, round(case.froude_number, 6),
                              case.speed_model),
                 default_cache_dir() / f"{case.name}_{basis_kind}_{key}.nc"):
        version = _version(path)
        attrs = _stored_attrs(*version) if version else {}
        sig = attrs.get("basis_signature")
        if str(attrs.get("database_key")) == key or (sig and str(attrs.get(
                "database_key")) == database_key(case, basis, coarse=coarse,
                                                 signature=str(sig))):
            try:          # (another signature: load_database compares the fields)
                lo, hi = _stored_range(*version)
                return lo, hi, f"the database {path.name}"
            except Exception:       # noqa: BLE001 - unreadable: the load says why
                break
    plan = build_plan(case, coarse=coarse)
    top = plan.omega_top
    if case.mesh_file is not None:    # the grid stops where the mesh's panels stop resolving
        from ..hydrodynamics.hull_geometry import _stamp
        from ..hydrodynamics.mesh import MeshError
        try:
            top = min(top, _mesh_top(case.mesh_file, case.mesh_format, case.mesh_scale,
                                     _stamp(case.mesh_file), case.g))
        except MeshError:             # the build's own checks say why
            pass
    return float(case.omega_min), float(top), "the frequency grid of the database"


def _version(path):
    """(path, size, mtime ns) of a file, None if there is none."""
    try:
        st = path.stat()
    except OSError:
        return None
    return (str(path), st.st_size, st.st_mtime_ns) if path.is_file() else None


@functools.lru_cache(maxsize=32)
def _stored_attrs(path: str, size: int, mtime_ns: int) -> dict:
    """The global attributes of a database file, read once per process and version of the
    file (a sweep checks its waves every time: two files opened, ~0.1 s)."""
    from ..hydrodynamics.storage import _attrs_of
    return _attrs_of(Path(path))


@functools.lru_cache(maxsize=32)
def _stored_range(path: str, size: int, mtime_ns: int) -> tuple[float, float]:
    """(omega min, omega max) of a database file, per process and version of the file."""
    from ..hydrodynamics.storage import _engine
    with xr.open_dataset(path, engine=_engine()) as f:
        om = f["omega"].values
    return float(om.min()), float(om.max())


@functools.lru_cache(maxsize=8)
def _mesh_top(mesh_file, mesh_format, scale, stamp, g) -> float:
    """The highest frequency the panels of a mesh file resolve (rad/s; as a build's
    :func:`~hydroelastic.hydrodynamics.database.resolved_omega`), per version of the file."""
    from ..case_checks import quiet_mesh_reader
    from ..hydrodynamics.database import resolved_omega
    from ..hydrodynamics.mesh import load_hull_mesh
    with quiet_mesh_reader():
        hull = load_hull_mesh(mesh_file, mesh_format, scale, lid=False, symmetrize=False)
    return resolved_omega(hull, g)


def check_waves(case, structures, lambdas, name: str = "lambda_over_L",
                coarse: bool = False) -> None:
    """Refuse (CaseError) waves of lengths ``lambdas`` outside the database range of any
    of the ``structures``' bases, before any solve; ``name``: the option the user wrote."""
    for basis in dict.fromkeys(basis_of(s) for s in structures):
        lo, hi, what = database_range(case, basis, coarse)
        check_wave_lengths(case, lambdas, name, omega_range=(lo, hi), grid=what)
        if case.forward_speed:        # the radiation is tabulated at the encounter frequency
            bad = [float(v) for v in lambdas
                   if case.encounter_frequency(case.wave_frequency(float(v))) > hi * (1 + 1e-9)]
            if bad:
                raise CaseError(
                    f"{name}: lambda/L = {bad[0]:.4g} met at Fn {case.froude_number:.3g} "
                    f"has the encounter frequency "
                    f"{case.encounter_frequency(case.wave_frequency(bad[0])):.4g} rad/s above "
                    f"{what} of case {case.name} (top {hi:.4g} rad/s); allowed: longer "
                    f"waves, or a finer mesh reaching higher")

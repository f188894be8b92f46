"""The frequency range of the database a run will use, known before any BEM solve.

A wave outside the database's frequencies stops a run (no extrapolation); this module
refuses it before anything is solved or simulated, named by lambda/L: the range is the
stored database's grid when one matches the case, else the grid a build would make
(:func:`hydroelastic.hydrodynamics.database.frequency_grid`: hydro.omega_min to
hydro.omega_max, for a box capped where its panels stop resolving the waves).
"""
from __future__ import annotations

import logging

import xarray as xr

from ..case import basis_of
from ..case_checks import check_wave_lengths

LOG = logging.getLogger(__name__)


def database_range(case, basis_kind: str, coarse: bool = False) -> tuple[float, float, str]:
    """(omega_lo, omega_hi, what): the frequency range (rad/s) of the database of a case
    and basis, without solving: the stored database's grid, else the predicted one."""
    from ..hydrodynamics.database import (build_plan, database_key, default_cache_dir,
                                          shipped_path)
    from ..hydrodynamics.storage import _attrs_of, _engine
    from ..structure import basis_from_case
    if getattr(case, "database", None):     # hydro.database / --database: that file's grid
        from ..interop.use import frequency_range
        return frequency_range(case)
    key = database_key(case, basis_from_case(case, basis_kind), coarse=coarse)
    for path in (shipped_path(case.name, basis_kind),
                 default_cache_dir() / f"{case.name}_{basis_kind}_{key}.nc"):
        if path.is_file() and str(_attrs_of(path).get("database_key")) == key:
            try:
                with xr.open_dataset(path, engine=_engine()) as f:
                    om = f["omega"].values
                return float(om.min()), float(om.max()), f"the database {path.name}"
            except Exception:       # noqa: BLE001 - unreadable: the load says why
                break
    top = build_plan(case, coarse=coarse).omega_top
    return float(case.omega_min), float(top), "the frequency grid of the database"


def check_waves(case, structures, lambdas, name: str = "lambda_over_L",
                coarse: bool = False) -> None:
    """Refuse (CaseError) waves of lengths ``lambdas`` outside the database range of any
    of the ``structures``' bases, before any solve; ``name``: the option the user wrote."""
    for basis in dict.fromkeys(basis_of(s) for s in structures):
        lo, hi, what = database_range(case, basis, coarse)
        check_wave_lengths(case, lambdas, name, omega_range=(lo, hi), grid=what)

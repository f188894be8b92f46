"""Database files: NetCDF storage of a database and the arrays an FMU carries.

Split from :mod:`hydroelastic.hydrodynamics.database` (which re-exports every name
here).  Complex variables are split into real and imaginary parts (a ``complex``
dimension re/im, the layout of Capytaine's ``separate_complex_values``) and merged
back on load; an IRF with more than :data:`MAX_IRF_VALUES_ON_DISK` values is left
out of the file and recomputed on load from the stored damping with the stored
parameters (``irf_dt``, ``irf_duration``, the tail exponent and ``irf_omega_max``).
Reading needs xarray and netCDF4 only, not Capytaine.
"""
from __future__ import annotations

import logging
import os
from pathlib import Path

import numpy as np
import xarray as xr

from fmus.hydro.coefficients import HydroCoefficients

from .quality import DatabaseError, check_database

LOG = logging.getLogger(__name__)

#: Version of the database layout; part of the key.
DB_FORMAT = 1
#: IRFs with more values than this are recomputed on load rather than stored.
MAX_IRF_VALUES_ON_DISK = 500_000

REQUIRED = ("added_mass", "radiation_damping", "excitation_force", "added_mass_inf",
            "hydrostatic_stiffness")


def _engine() -> str:
    """NetCDF engine: netCDF4, else h5netcdf (needs h5py)."""
    import importlib.util
    if importlib.util.find_spec("netCDF4") is not None:
        return "netcdf4"
    if importlib.util.find_spec("h5netcdf") is not None and \
            importlib.util.find_spec("h5py") is not None:
        return "h5netcdf"
    raise DatabaseError("reading or writing a database needs the netCDF4 package "
                        "(or h5netcdf with h5py)")


def separate_complex_values(ds: xr.Dataset) -> xr.Dataset:
    """Complex variables (...) -> real (complex=[re, im], ...), as Capytaine's helper of that name."""
    ds = ds.copy()
    for name in list(ds.data_vars):
        da = ds[name]
        if np.iscomplexobj(da.values):
            ds[name] = xr.DataArray(np.stack([da.values.real, da.values.imag]),
                                    dims=("complex",) + da.dims, attrs=da.attrs)
            ds.coords["complex"] = ["re", "im"]
    return ds


def merge_complex_values(ds: xr.Dataset) -> xr.Dataset:
    """Inverse of :func:`separate_complex_values` (reads Capytaine's files too)."""
    if "complex" not in ds.coords:
        return ds
    ds = ds.copy()
    for name in list(ds.data_vars):
        da = ds[name]
        if "complex" in da.dims:
            ds[name] = xr.DataArray(da.sel(complex="re").values + 1j * da.sel(complex="im").values,
                                    dims=[d for d in da.dims if d != "complex"], attrs=da.attrs)
    return ds.drop_vars("complex")


def save_database(ds: xr.Dataset, path) -> Path:
    """Write a database to NetCDF (complex split into re/im; large IRFs left out)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = ds.copy()
    if "irf" in out and out["irf"].size > MAX_IRF_VALUES_ON_DISK:
        out = out.drop_vars(["irf", "time"])
        out.attrs["irf_on_disk"] = 0
    else:
        out.attrs["irf_on_disk"] = int("irf" in out)
    out = separate_complex_values(out)
    for c in ("radiating_dof", "influenced_dof"):
        out[c] = np.asarray([str(v) for v in out[c].values])
    for k, v in list(out.attrs.items()):
        if isinstance(v, bool):
            out.attrs[k] = int(v)
        elif v is None:
            out.attrs[k] = ""
    tmp = path.with_suffix(path.suffix + f".tmp{os.getpid()}")
    out.to_netcdf(tmp, engine=_engine())
    os.replace(tmp, path)
    LOG.info("database written to %s (%.2f MB)", path, path.stat().st_size / 1e6)
    return path


def read_database(path, *, repair: bool = True, check: bool = True) -> xr.Dataset:
    """Read a database file (merging complex values; recomputing an IRF not on disk).

    Needs xarray and netCDF4 only (not Capytaine), so that an FMU can read its database.
    :func:`~hydroelastic.hydrodynamics.quality.check_database` runs on it: a lid too
    close to the bottom is refused, an A_inf that is not positive definite is replaced
    by a consistent one (``repair``, a warning naming it) or refused.  ``check=False``
    reads a file as it is (e.g. the solve a failed build kept, ``*.unfinished.nc``).
    """
    from .irf import add_irf
    path = Path(path)
    if not path.is_file():
        raise DatabaseError(f"database file {str(path)!r} does not exist")
    try:
        with xr.open_dataset(path, engine=_engine()) as f:
            ds = f.load()
    except Exception as err:
        raise DatabaseError(f"database file {str(path)!r} could not be read as NetCDF: "
                            f"{err}") from err
    missing = [v for v in REQUIRED if v not in ds]
    if missing:
        raise DatabaseError(f"database file {str(path)!r} lacks {', '.join(missing)}: not a "
                            f"hydroelastic database (format {DB_FORMAT})")
    ds = merge_complex_values(ds)
    if "irf" not in ds and "irf_dt" in ds.attrs:
        add_irf(ds, float(ds.attrs["irf_dt"]), float(ds.attrs["irf_duration"]),
                tail=str(ds.attrs.get("irf_tail", "power")),
                tail_exponent=(int(ds.attrs["irf_tail_exponent"])
                               if int(ds.attrs.get("irf_tail_exponent", -1)) > 0 else None),
                omega_max=(float(ds.attrs["irf_omega_max"]) if "irf_omega_max" in ds.attrs
                           else None))
    ds.attrs["file"] = str(path)
    if check:
        check_database(ds, repair=repair, where=f"database file {str(path)!r}")
    try:      # the state-space realisation of the IRF, if stored or cached (never computed here)
        from .state_space import attach_cached
        attach_cached(ds)
    except Exception as err:  # noqa: BLE001 - optional: the convolution needs none of it
        LOG.warning("state-space realisation of %s not attached: %s", path, err)
    return ds


def coefficients(ds: xr.Dataset) -> HydroCoefficients:
    """The arrays a Hydro model runs on (:class:`fmus.hydro.coefficients.HydroCoefficients`),
    in the order of the database's ``radiating_dof``; with the state-space realisation
    (and its ``ss_*`` attributes, prefix dropped) when the database has one."""
    dofs = [str(d) for d in ds["radiating_dof"].values]
    pair = dict(influenced_dof=dofs, radiating_dof=dofs)
    X = ds["excitation_force"].transpose("omega", "wave_direction", "influenced_dof")
    kw = {}
    if "ss_A" in ds:
        kw = dict(ss_A=ds["ss_A"].values,
                  ss_B=ds["ss_B"].transpose("ss_state", "radiating_dof").sel(
                      radiating_dof=dofs).values,
                  ss_C=ds["ss_C"].transpose("influenced_dof", "ss_state").sel(
                      influenced_dof=dofs).values,
                  ss_info={k[3:]: (v.item() if hasattr(v, "item") else v)
                           for k, v in ds.attrs.items() if k.startswith("ss_")})
    return HydroCoefficients(
        dofs=dofs, omega=ds["omega"].values, wave_direction=ds["wave_direction"].values,
        excitation=X.sel(influenced_dof=dofs).values, time=ds["time"].values,
        irf=ds["irf"].transpose("time", "influenced_dof", "radiating_dof").sel(**pair).values,
        added_mass_inf=ds["added_mass_inf"].transpose(
            "influenced_dof", "radiating_dof").sel(**pair).values,
        hydrostatic_stiffness=ds["hydrostatic_stiffness"].transpose(
            "influenced_dof", "radiating_dof").sel(**pair).values, **kw)


def _attrs_of(path: Path) -> dict:
    try:
        with xr.open_dataset(path, engine=_engine()) as f:
            return dict(f.attrs)
    except Exception as err:
        LOG.warning("database %s is unreadable (%s): ignored", path, err)
        return {}

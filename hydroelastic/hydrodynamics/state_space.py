"""State-space realisations of a database's IRF: store, cache, attach.

The realisation itself and its exact stepper are part of the FMU runtime
(:mod:`fmus.hydro.state_space`, numpy and scipy only); this module keeps them
with the NetCDF database: ``ss_A (ss_state, ss_state_from)``,
``ss_B (ss_state, radiating_dof)``, ``ss_C (influenced_dof, ss_state)`` and
the ``ss_*`` attributes, cached in ``<cache>/state_space_<hash>.nc`` under a
hash of the IRF, the tolerance and the algorithm version.
"""
from __future__ import annotations

import hashlib
import logging
import os
from pathlib import Path

import numpy as np
import xarray as xr

from fmus.hydro.state_space import (ALGORITHM_VERSION, DEFAULT_TOL, Realisation,
                                    StateSpaceError, realise)

LOG = logging.getLogger(__name__)


def irf_hash(ds, tol=DEFAULT_TOL) -> str:
    K = np.ascontiguousarray(
        ds["irf"].transpose("time", "influenced_dof", "radiating_dof").values, dtype=float)
    # float32: robust to last-bit differences of an IRF recomputed on load
    h = hashlib.sha256(K.astype(np.float32).tobytes())
    h.update(np.ascontiguousarray(ds["time"].values, dtype=float).tobytes())
    h.update(f"v{ALGORITHM_VERSION} tol {tol!r}".encode())
    return h.hexdigest()[:16]


def add_state_space(ds, real: Realisation, key: str | None = None):
    """Store a realisation in a database (in place, returned)."""
    for v in ("ss_A", "ss_B", "ss_C"):
        if v in ds:
            del ds[v]
    dofs_in = ds["radiating_dof"].values
    dofs_out = ds["influenced_dof"].values
    if real.B.shape[1] != len(dofs_in) or real.C.shape[0] != len(dofs_out):
        raise StateSpaceError(f"realisation has {real.B.shape[1]} inputs and {real.C.shape[0]} "
                              f"outputs; the database {len(dofs_in)} dofs")
    ds["ss_A"] = xr.DataArray(real.A, dims=("ss_state", "ss_state_from"), attrs=dict(
        long_name="state matrix of the radiation state-space model",
        definition="x' = A x + B v, F_mem = -C x, K(t) ~ C exp(A t) B", units="1/s"))
    ds["ss_B"] = xr.DataArray(real.B, dims=("ss_state", "radiating_dof"),
                              coords={"radiating_dof": dofs_in},
                              attrs=dict(long_name="input matrix (velocity of radiating_dof)"))
    ds["ss_C"] = xr.DataArray(real.C, dims=("influenced_dof", "ss_state"),
                              coords={"influenced_dof": dofs_out},
                              attrs=dict(long_name="output matrix (memory force on "
                                                   "influenced_dof)"))
    for k, v in real.info.items():
        ds.attrs[f"ss_{k}"] = v
    ds.attrs["ss_irf_hash"] = key or ""
    return ds


def attach_cached(ds, *, tol: float = DEFAULT_TOL, cache_dir=None):
    """Add a cached realisation to a database if one exists (never computes): what
    :func:`hydroelastic.hydrodynamics.database.read_database` does on load."""
    if "irf" not in ds:
        return ds
    key = irf_hash(ds, tol)
    if "ss_A" in ds and str(ds.attrs.get("ss_irf_hash", "")) == key:
        return ds
    if "ss_A" in ds:
        LOG.info("stored state-space realisation does not match the IRF: dropped")
        for v in ("ss_A", "ss_B", "ss_C"):
            del ds[v]
    d = _cache_dir(cache_dir)
    path = None if d is None else d / f"state_space_{key}.nc"
    if path is not None and path.is_file():
        return ensure_state_space(ds, tol=tol, cache_dir=cache_dir)
    return ds


def realisation_from_database(ds) -> Realisation:
    if "ss_A" not in ds:
        raise StateSpaceError("database has no state-space realisation (ss_A, ss_B, ss_C); "
                              "use fmus.hydro.state_space.ensure_state_space(ds)")
    A = np.asarray(ds["ss_A"].values, float)
    B = np.asarray(ds["ss_B"].transpose("ss_state", "radiating_dof").values, float)
    C = np.asarray(ds["ss_C"].transpose("influenced_dof", "ss_state").values, float)
    info = {k[3:]: v for k, v in ds.attrs.items() if k.startswith("ss_")}
    return Realisation(A, B, C, info)


def _cache_dir(cache_dir):
    if cache_dir is False:
        return None
    if cache_dir is not None:
        return Path(cache_dir)
    env = os.environ.get("HYDROELASTIC_CACHE")       # as hydroelastic.hydrodynamics.database.default_cache_dir
    return Path(env).expanduser() if env else Path.home() / ".cache" / "hydroelastic"


def ensure_state_space(ds, *, tol: float = DEFAULT_TOL, cache_dir=None):
    """Add ss_A, ss_B, ss_C to a database with an IRF unless they match it already.

    Read from ``<cache_dir>/state_space_<hash>.nc`` (hash of the IRF, the
    tolerance and the algorithm version) or computed and written there
    (``cache_dir=False``: no cache).  Returns the database (modified in place).
    """
    if "irf" not in ds:
        raise StateSpaceError("database has no IRF: add it first (hydroelastic.hydrodynamics.irf.add_irf)")
    key = irf_hash(ds, tol)
    if "ss_A" in ds and str(ds.attrs.get("ss_irf_hash", "")) == key:
        return ds
    d = _cache_dir(cache_dir)
    path = None if d is None else d / f"state_space_{key}.nc"
    if path is not None and path.is_file():
        try:
            with xr.open_dataset(path) as f:
                f = f.load()
            real = Realisation(f["A"].values, f["B"].values, f["C"].values,
                               {k: v for k, v in f.attrs.items()})
            if real.B.shape[1] == ds.sizes["radiating_dof"]:
                return add_state_space(ds, real, key)
        except Exception as err:  # noqa: BLE001 - a broken cache file is recomputed
            LOG.warning("state-space cache %s unreadable (%s): recomputing", path, err)
    K = ds["irf"].transpose("time", "influenced_dof", "radiating_dof").values
    real = realise(ds["time"].values, K, tol=tol,
                   omega_max=float(ds["omega"].max()) if "omega" in ds.coords else None)
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            out = xr.Dataset({"A": (("s", "s2"), real.A), "B": (("s", "j"), real.B),
                              "C": (("i", "s"), real.C)}, attrs=real.info)
            tmp = path.with_suffix(f".tmp{os.getpid()}")
            out.to_netcdf(tmp)
            os.replace(tmp, path)
        except OSError as err:
            LOG.warning("could not cache the state-space realisation in %s: %s", path, err)
    return add_state_space(ds, real, key)



"""The series files of a sea state, ``vbm_<name>.nc`` / ``.csv`` read back for a resume
(written by :func:`hydroelastic.studies.sea_states.write_series`)."""
from __future__ import annotations

import logging
from pathlib import Path

from .journal import key_fields

LOG = logging.getLogger("hydroelastic.studies.sea_states")


def series_key(path) -> str | None:
    """The ``journal_key`` of a ``vbm_<name>.nc`` (None: no such file, it does not open,
    or it was written without one)."""
    import xarray as xr
    try:
        with xr.open_dataset(path) as ds:
            return ds.attrs.get("journal_key")
    except (OSError, ValueError, RuntimeError):
        return None


def series_belongs(r, out_dir, key: str) -> bool:
    """Whether the series files of a journal row are there and belong to its ``key``;
    False (the point is run again, with a warning) if a file is missing, does not open
    or holds another run's series."""
    if out_dir is None:
        return True
    out = Path(out_dir)
    stem = f"vbm_{r['name']}"
    if not (out / f"{stem}.csv").is_file():
        why = f"{stem}.csv is missing"
    elif (got := series_key(out / f"{stem}.nc")) is None:
        why = f"{stem}.nc is missing or unreadable"
    elif got != key:
        theirs, ours = key_fields(got), key_fields(key)
        diff = sorted(k for k in set(theirs) | set(ours) if theirs.get(k) != ours.get(k))
        why = f"{stem}.nc holds another run's series (differing: {', '.join(diff)})"
    else:
        return True
    LOG.warning("resume: sea state %r is run again: %s", r["name"], why)
    return False


def read_series(r, out_dir) -> dict:
    """The series of a finished sea state from its ``vbm_<name>.nc``."""
    import xarray as xr
    with xr.open_dataset(Path(out_dir) / f"vbm_{r['name']}.nc") as ds:
        out = dict(time=ds["time"].values.copy(), M=ds["M_mid"].values.copy(),
                   eta=ds["eta"].values.copy())
        if "M" in ds:
            out.update(M_all=ds["M"].values.copy(), V_all=ds["V"].values.copy())
        if "w" in ds:          # files of the versions before the deflection have none
            out.update(w_all=ds["w"].values.copy(), heave=ds["heave"].values.copy(),
                       pitch=ds["pitch"].values.copy())
        return out

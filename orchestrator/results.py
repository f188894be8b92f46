"""Recording of a run and its files: the rows, the :class:`xarray.Dataset`, NetCDF and CSV.

:class:`_Recording` is the part of the master (:mod:`orchestrator.master`) that
stores one row of the recorded signals per recorded step in a preallocated
array and turns the rows into a Dataset; :func:`write_results` writes a
Dataset as ``stem.nc`` and ``stem.csv``.
"""
from __future__ import annotations

import csv
import logging
from pathlib import Path

import numpy as np
import xarray as xr

from .files import atomic_path
from .units import check_status

from .variables import unit_of

# the messages of a run go to the master's logger, whichever module sends them
LOG = logging.getLogger("orchestrator.master")


class _Recording:
    """Recording rows of :class:`orchestrator.master._Master` (a mixin).

    Uses the master's ``rec``, ``rec_time``, ``rec_iter``, ``rec_res`` (allocated
    by the set-up), ``signals``, ``col_of``, its units' record buffers and the
    run's settings.
    """

    def _record(self, t, iters, res):
        row = self.row
        rec_row = self.rec[row]
        for u in self.units:
            c0, c1, c2, c3 = u.rec_cols
            if c1 > c0:
                u.out_np.take(u.rec_real_pos, out=rec_row[c0:c1])
            if u.n_ri:
                self.current = u
                st = u.fmi_get_integer(u.cv, u.ri_vr, u.c_n_ri, u.ri_val)
                if st > 1:
                    check_status(st, "fmi2GetInteger")
                rec_row[c1:c2] = u.ri_np
            if u.n_rb:
                self.current = u
                st = u.fmi_get_boolean(u.cv, u.rb_vr, u.c_n_rb, u.rb_val)
                if st > 1:
                    check_status(st, "fmi2GetBoolean")
                rec_row[c2:c3] = u.rb_np
        self.rec_time[row] = t
        self.rec_iter[row] = iters
        self.rec_res[row] = res
        self.row = row + 1

    def dataset(self) -> xr.Dataset:
        """The recorded rows so far as an :class:`xarray.Dataset`."""
        rows = self.row
        data_vars = {}
        for signal, u, var in self.signals:
            values = self.rec[:rows, self.col_of[signal]].copy()
            if var.type in ("Integer", "Enumeration"):
                values = values.astype(np.int64)
            elif var.type == "Boolean":
                values = values.astype(bool)
            attrs = {"component": u.name, "variable": var.name, "fmi_type": var.type,
                     "causality": var.causality}
            unit = unit_of(var)
            if unit:
                attrs["unit"] = unit
            if var.description:
                attrs["description"] = var.description
            data_vars[signal] = xr.Variable(("time",), values, attrs)
        if self.kind == "iterative":
            data_vars["iterations"] = xr.Variable(("time",), self.rec_iter[:rows].copy(), {
                "description": "doStep passes of the iterative scheme in the step ending at "
                               "this time (max over the steps since the previous row)"})
            data_vars["residual"] = xr.Variable(("time",), self.rec_res[:rows].copy(), {
                "description": "final relative interface residual ||y-u||/max(||y||, tiny) "
                               "(max over the steps since the previous row)"})
        sys_, s = self.system, self.scheme
        attrs = {
            "system": sys_.name, "status": self.status,
            "scheme": s.kind, "scheme_order": ",".join(sys_.stepping_order),
            "extrapolation": s.extrapolation, "relaxation": s.relaxation,
            "omega0": s.omega0, "tolerance": s.tolerance, "max_iterations": s.max_iterations,
            "iteration": s.iteration, "reuse": s.reuse,
            "filter_tolerance": s.filter_tolerance, "fresh_residual": int(s.fresh_residual),
            "start_time": sys_.start_time, "stop_time": sys_.stop_time,
            "step_size": sys_.step_size, "n_steps": self.n_steps,
            "record_every": sys_.record_every, "divergence_bound": sys_.divergence_bound,
            "input_modes": ",".join(f"{c.name}:{c.input_mode}" for c in sys_.components),
            "fmus": ",".join(f"{c.name}:{c.fmu_path}" for c in sys_.components),
        }
        if self.kind == "iterative":
            attrs["iterations_total"] = int(self.iter_total)
            attrs["steps_not_converged"] = int(self.not_converged)
        coords = {"time": xr.Variable(("time",), self.rec_time[:rows].copy(),
                                      {"unit": "s", "description": "communication time"})}
        return xr.Dataset(data_vars, coords=coords, attrs=attrs)


def _to_netcdf(ds: xr.Dataset, path: Path) -> str:
    errors = []
    for engine in ("netcdf4", "h5netcdf"):
        try:
            ds.to_netcdf(path, engine=engine)
            return engine
        except (ImportError, ValueError, ModuleNotFoundError) as exc:
            errors.append(f"{engine}: {exc}")
    raise RuntimeError(f"cannot write {path}: no working NetCDF engine ({'; '.join(errors)})")


def _csv_column(values: np.ndarray) -> list:
    """Column as strings: shortest round-trip floats, integers, booleans as 0/1."""
    values = np.asarray(values)
    if values.dtype.kind in "biu":
        return [str(int(v)) for v in values.tolist()]
    return [repr(v) for v in values.astype(float).tolist()]


def write_results(ds: xr.Dataset, out_dir, stem: str = "results") -> dict:
    """Write a results Dataset as ``stem.nc`` (NetCDF) and ``stem.csv``.

    Variable names such as ``"structure.M[3]"`` are kept in both files.
    The CSV has a header row, the first column is ``time`` and every
    variable on the ``time`` dim follows (others are left out of the CSV);
    floats are written in their shortest exact (round-trip) form, integers
    as such, booleans as 0/1; nan as ``nan``.

    Parameters
    ----------
    ds : xarray.Dataset
        As returned by :func:`run` (or an error's ``.results``).
    out_dir : str or Path
        Created if missing.
    stem : str
        File name without extension.

    Returns
    -------
    dict
        ``{"netcdf": Path, "csv": Path}``.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    nc = out_dir / f"{stem}.nc"
    with atomic_path(nc) as tmp:      # a kill mid-write never leaves a truncated file
        engine = _to_netcdf(ds, tmp)
    names = [name for name, var in ds.data_vars.items() if var.dims == ("time",)]
    skipped = [name for name in ds.data_vars if name not in names]
    if skipped:
        LOG.debug("not in the CSV (not on dim time only): %s", skipped)
    columns = [_csv_column(ds["time"].values)] + [_csv_column(ds[n].values) for n in names]
    path_csv = out_dir / f"{stem}.csv"
    with atomic_path(path_csv) as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(["time"] + names)
        writer.writerows(zip(*columns))
    LOG.info("wrote %s (%s) and %s", nc, engine, path_csv)
    return {"netcdf": nc, "csv": path_csv}

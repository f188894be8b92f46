"""Hydrodynamic databases: one NetCDF file per (case, interface basis).

A database (docs/conventions.md section 4) is an :class:`xarray.Dataset` in Capytaine's own
layout (``cpt.assemble_dataset``: ``added_mass``, ``radiation_damping``
(omega, influenced_dof, radiating_dof), ``excitation_force``,
``Froude_Krylov_force``, ``diffraction_force`` (omega, wave_direction,
influenced_dof), complex), plus

- ``added_mass_inf(influenced_dof, radiating_dof)``: the omega = inf solve;
- ``hydrostatic_stiffness(influenced_dof, radiating_dof)``: rho g int b phi_i phi_j dx;
- ``irf(time, influenced_dof, radiating_dof)``: K(t), see :mod:`hydroelastic.hydrodynamics.irf`;
- ``basis_shape(radiating_dof, x_basis)``: the fields phi_j(x) sampled on
  257 points, ``basis_x_nodes(node)`` for a stations basis;
- attributes: the basis (kind, names, signature), provenance (case name,
  ``case.key()``, the database key, panels, Capytaine version, rho, g,
  depth, creation time, solve time), conventions, Ogilvie errors.

Index order everywhere: entry (i, j) is the force on influenced dof i due to
the motion (velocity, acceleration, displacement) of radiating dof j.
Excitation forces are referenced to a wave crest at midship at t = 0 (see
:mod:`hydroelastic.hydrodynamics.bem`).

Storage.  Complex variables are split into real and imaginary parts
(``cpt.io.xarray.separate_complex_values``; a ``complex`` dimension
re/im) and merged back on load.  The IRF is written to the file when it
holds at most :data:`MAX_IRF_VALUES_ON_DISK` values (modal bases); for
larger bases (stations: 41 x 41 dofs x 2401 times = 32 MB) it is
recomputed on load from the stored damping with the stored parameters
(deterministic, a fraction of a second).

Lookup (:func:`load_database`): the database shipped in
``hydroelastic/hydrodynamics/data/<case>_<basis>.nc`` if its key matches, then the cache
(``$HYDROELASTIC_CACHE`` or ``~/.cache/hydroelastic``), else a build.  The
key hashes what the database depends on and nothing else (:func:`_hydro_fields`):
the hull (length and beam ends; for the box its breadth, draft and panel
size, for a mesh the file's contents, format and scale), the water, the
headings, the memory time and IRF step, the frequency-grid settings
(omega_min, omega_max, n_omega and lambda/L first, the shortest wave, where
the grid turns geometric; none of them with an explicit grid), the basis
signature, the grid options and the Capytaine version.  Not the whole
``case.key()``: the wave amplitude, the rest of the lambda/L sweep, the
structural damping or the output sections do not change a database
(``case.key()`` is stored as provenance).

:func:`check_for_database` checks everything a build needs before any BEM solve.
"""
from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import xarray as xr

from fmus.hydro.coefficients import HydroCoefficients

LOG = logging.getLogger(__name__)

#: Version of the database layout; part of the key.
DB_FORMAT = 1
#: Shipped databases.
DATA_DIR = Path(__file__).parent / "data"
#: IRFs with more values than this are recomputed on load rather than stored.
MAX_IRF_VALUES_ON_DISK = 500_000
#: Frequency range of the Ogilvie check (rad/s).
OGILVIE_RANGE = (0.25, 0.9)
#: Shortest resolved wavelength, in maximal panel radii (Capytaine warns below 8).
RESOLVED_WAVELENGTH_RADII = 4.0

REQUIRED = ("added_mass", "radiation_damping", "excitation_force", "added_mass_inf",
            "hydrostatic_stiffness")


class DatabaseError(ValueError):
    """A hydrodynamic database cannot be found, read or used."""


# --- locations ---------------------------------------------------------------

def default_cache_dir() -> Path:
    """``$HYDROELASTIC_CACHE`` or ``~/.cache/hydroelastic``."""
    env = os.environ.get("HYDROELASTIC_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "hydroelastic"


def shipped_path(case_name: str, basis_kind: str) -> Path:
    return DATA_DIR / f"{case_name}_{basis_kind}.nc"


# --- frequency grid ----------------------------------------------------------

def wave_band(case) -> tuple[float, float]:
    """Frequencies (rad/s) of the case's longest and shortest waves (lambda/L sweep)."""
    lo, hi, _ = case.lambda_over_L
    return case.wave_frequency(hi), case.wave_frequency(lo)


def resolved_omega(hull, g: float) -> float:
    """Highest frequency whose wavelength spans RESOLVED_WAVELENGTH_RADII maximal panel radii."""
    r = float(np.max(hull.mesh.faces_radiuses))
    return math.sqrt(2 * math.pi * g / (RESOLVED_WAVELENGTH_RADII * r))


def frequency_grid(case, omega_top: float | None = None, coarse: bool = False) -> np.ndarray:
    """The BEM frequency grid of a case (rad/s).

    From ``case.omega_min`` to ``omega_top = min(case.omega_max, resolved)``
    (the panels do not resolve shorter waves: the damping there is noise,
    even negative, and is replaced by the IRF's power-law tail).  Three
    quarters of the ``case.n_omega`` points are uniform up to 1.2 times the
    frequency of the shortest wave of the case (where B varies and where the
    excitation is interpolated), the rest geometric above it.  ``coarse``
    keeps a third of the points (at least 12).
    """
    n = case.n_omega if not coarse else max(12, case.n_omega // 3)
    w0 = case.omega_min
    w1 = case.omega_max if omega_top is None else min(case.omega_max, omega_top)
    if w1 <= w0:
        raise DatabaseError(f"frequency grid: top frequency {w1:.4g} rad/s (omega_max or the "
                            f"panel resolution) is not above omega_min = {w0} rad/s")
    wb = 1.2 * wave_band(case)[1]
    if w1 <= 1.05 * wb:
        return np.linspace(w0, w1, n)
    n_lo = max(2, int(round(0.75 * n)))
    lo = np.linspace(w0, wb, n_lo)
    hi = np.geomspace(wb, w1, n - n_lo + 1)[1:]
    return np.concatenate([lo, hi])


# --- keys ----------------------------------------------------------------------

def _hydro_fields(case, explicit_grid: bool = False, explicit_panels: bool = False) -> dict:
    """The case values a database depends on (see the module docstring)."""
    keys = ["length", "x_aft", "x_fore", "rho", "g", "depth", "headings", "memory_time",
            "irf_dt"]
    keys += ["mesh_format", "mesh_scale"] if case.mesh_file else ["breadth", "draft"]
    if not case.mesh_file and not explicit_panels:
        keys.append("panel_size")
    if not explicit_grid:
        keys += ["omega_min", "omega_max", "n_omega"]
    d = {k: getattr(case, k) for k in keys}
    d["depth"] = str(d["depth"])
    if not explicit_grid:     # frequency_grid: the shortest wave sets where it turns geometric
        d["shortest_wave_over_L"] = case.lambda_over_L[0]
    if case.mesh_file:
        d["mesh_sha"] = hashlib.sha256(Path(case.mesh_file).read_bytes()).hexdigest()
    return d


def capytaine_version() -> str | None:
    """Installed Capytaine version (without importing it), None if not installed."""
    from importlib import metadata
    try:
        return metadata.version("capytaine")
    except metadata.PackageNotFoundError:
        return None


def database_key(case, basis, *, coarse=False, omegas=None, panel_size=None,
                 capytaine: str | None = None) -> str:
    """Hash of everything a database depends on (see the module docstring).

    ``capytaine``: the solver version to key on (default: the installed one).
    """
    blob = {"format": DB_FORMAT, "basis": basis.signature(),
            "case": _hydro_fields(case, omegas is not None, panel_size is not None),
            "basis_kind": basis.kind, "coarse": bool(coarse),
            "omegas": None if omegas is None else [round(float(w), 12) for w in omegas],
            "panel_size": None if panel_size is None else float(panel_size),
            "capytaine": capytaine or capytaine_version()}
    return hashlib.sha256(json.dumps(blob, sort_keys=True, default=str).encode()).hexdigest()[:16]


# --- checks before a build -----------------------------------------------------

def check_for_database(case, *, coarse: bool = False, omegas=None, panel_size=None):
    """Check everything a database build needs, before any BEM solve.

    The case again (:func:`hydroelastic.case_checks.check_case`: a Case made
    with ``dataclasses.replace`` skipped :func:`hydroelastic.case.from_dict`),
    an explicit grid or panel size, and the hull mesh, read quietly (a reader's
    message never shows a file's contents) and checked by
    :func:`hydroelastic.case_checks.check_hull`.  Raises ``CaseError``; returns
    the checked :class:`~hydroelastic.hydrodynamics.mesh.HullMesh` (the build's).
    """
    from ..case_checks import (MAX_N_OMEGA, CaseError, check_case, check_hull, mesh_triangles,
                               quiet_mesh_reader)
    from .mesh import MeshError, hull_mesh
    check_case(case)
    if omegas is not None:
        w = np.asarray(omegas, dtype=float).ravel()
        if not 1 <= w.size <= MAX_N_OMEGA or not np.all(np.isfinite(w) & (w > 0)):
            raise CaseError(f"omegas: {w.size} frequencies; allowed: 1 to {MAX_N_OMEGA} finite "
                            f"frequencies > 0 rad/s")
    if panel_size is not None and not (math.isfinite(float(panel_size)) and panel_size > 0):
        raise CaseError(f"panel_size = {panel_size!r}; allowed: a finite length > 0 (m)")
    ps = panel_size
    if ps is None and case.mesh_file is None:
        ps = case.panel_size * (2 if coarse else 1)
    if case.mesh_file is not None:
        mesh_triangles(case)          # a malformed file: CaseError naming the path only
    try:
        with quiet_mesh_reader():
            hull = hull_mesh(case, panel_size=ps)
    except MeshError as err:
        raise CaseError(f"hull: {err}") from None
    w_res = resolved_omega(hull, case.g)
    check_hull(case, hull, w_res, explicit_grid=omegas is not None)
    if omegas is None and w_res < case.omega_max:
        w_short = wave_band(case)[1]
        (LOG.warning if w_res < w_short else LOG.info)(
            "%s: the panels resolve waves up to %.4g rad/s < omega_max = %.4g rad/s: the BEM "
            "grid stops there (the case's shortest wave: %.4g rad/s)", case.name, w_res,
            case.omega_max, w_short)
    return hull


# --- build ---------------------------------------------------------------------

def build_database(case, basis_kind: str, *, coarse: bool = False, cache_dir=None,
                   progress: bool = True, omegas=None, panel_size: float | None = None,
                   basis=None) -> xr.Dataset:
    """Solve the BEM problems of a case and interface basis into a database.

    Parameters
    ----------
    case : hydroelastic.case.Case or str
    basis_kind : {"modal", "stations"}
    coarse : bool
        Coarser grid: a third of the frequencies and, for the parametric
        barge, twice the panel size (for tests and quick looks).
    cache_dir : path, False or None
        Where to save the result (None: :func:`default_cache_dir`, False: do not save).
    progress : bool
        Show Capytaine's progress bar.
    omegas : array_like, optional
        Explicit frequency grid (rad/s) instead of :func:`frequency_grid`.
    panel_size : float, optional
        Panel size (m) instead of ``case.panel_size`` (for a mesh file: the lid's).
    basis : InterfaceBasis, optional
        Use this basis instead of ``basis_from_case(case, basis_kind)``.

    Returns
    -------
    xarray.Dataset
    """
    import capytaine as cpt
    from ..case import resolve
    from ..structure import basis_from_case
    from . import bem
    from .irf import add_irf, fitted_added_mass_inf, ogilvie_check
    case = resolve(case)
    t_start = time.perf_counter()
    hull = check_for_database(case, coarse=coarse, omegas=omegas, panel_size=panel_size)
    basis = basis if basis is not None else basis_from_case(case, basis_kind)
    if basis.kind != basis_kind:
        raise DatabaseError(f"basis_kind = {basis_kind!r} but the basis given is {basis.kind!r}")
    key = database_key(case, basis, coarse=coarse, omegas=omegas, panel_size=panel_size)
    w_res = resolved_omega(hull, case.g)
    if omegas is None:
        grid = frequency_grid(case, omega_top=w_res, coarse=coarse)
    else:
        grid = np.sort(np.asarray(omegas, dtype=float))
    x_ref = case.length / 2
    LOG.info("building %s/%s database (key %s): %d dofs, %d frequencies %.3g-%.3g rad/s",
             case.name, basis_kind, key, basis.n_dof, grid.size, grid[0], grid[-1])
    ds, A_inf, timing = bem.solve(hull, basis, grid, case.headings, rho=case.rho, g=case.g,
                                  depth=case.depth, x_ref=x_ref, progress=progress)
    dims2 = ("influenced_dof", "radiating_dof")
    ds["added_mass_inf"] = A_inf
    ds["added_mass_inf"].attrs["long_name"] = "infinite-frequency added mass (omega = inf solve)"
    C = bem.hydrostatic_stiffness(basis, hull.mesh, case.rho, case.g)
    ds["hydrostatic_stiffness"] = xr.DataArray(C, dims=dims2)
    ds["hydrostatic_stiffness"].attrs.update({
        "long_name": "hydrostatic stiffness of the generalised modes",
        "definition": "C_ij = rho g int b(x) phi_i(x) phi_j(x) dx, b = waterline breadth of "
                      "the BEM panel mesh (exact cuts at Gauss points)"})
    add_irf(ds, case.irf_dt, case.memory_time)
    _add_basis(ds, basis)
    ds.attrs.update({
        "title": f"hydrodynamic database of {case.name} ({basis_kind} basis)",
        "database_format": DB_FORMAT,
        "database_key": key,
        "case_name": case.name,
        "case_key": case.key(),
        "coarse": int(bool(coarse)),
        "mesh_source": hull.source,
        "mesh_panels": hull.nb_faces,
        "lid_panels": hull.nb_lid_faces,
        "panel_size": float(hull.panel_size),
        "max_panel_radius": float(np.max(hull.mesh.faces_radiuses)),
        "mesh_symmetric": int(hull.symmetric),
        "omega_resolved": float(w_res),
        "capytaine_version": cpt.__version__,
        "rho": float(case.rho),
        "g": float(case.g),
        "depth": "inf" if math.isinf(case.depth) else float(case.depth),
        "headings": [float(h) for h in case.headings],
        "phase_reference_x": float(x_ref),
        "conventions": (
            "exp(-i omega t): a complex amplitude X means Re{X exp(-i omega t)}; excitation "
            "per unit wave amplitude, referenced to a wave crest at x = phase_reference_x "
            "(midship) at t = 0, i.e. eta_mid(t) = A cos(omega t); wave_direction pi = head "
            "seas travelling towards -x; matrices [i, j] = force on influenced_dof i from "
            "radiating_dof j; generalised force F_i = int f(x) phi_i(x) dx"),
        "creation_time": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "solve_time_s": float(timing["total_s"]),
    })
    w_in = (grid >= OGILVIE_RANGE[0]) & (grid <= OGILVIE_RANGE[1])
    if w_in.any():
        ogilvie_check(ds, OGILVIE_RANGE)
        A_fit = fitted_added_mass_inf(ds, OGILVIE_RANGE)
    else:
        LOG.warning("no frequency in the Ogilvie range %s rad/s: check not done", OGILVIE_RANGE)
        ds.attrs.update({"ogilvie_error_added_mass": np.nan, "ogilvie_error_damping": np.nan,
                         "ogilvie_omega_range": list(OGILVIE_RANGE),
                         "ogilvie_memory_time": float(ds["time"].values[-1])})
        A_fit = np.full(A_inf.shape, np.nan)
    ds["added_mass_inf_ogilvie"] = xr.DataArray(A_fit, dims=dims2)
    ds["added_mass_inf_ogilvie"].attrs.update({
        "long_name": "diagnostic: A_inf fitted to Ogilvie's relation over ogilvie_omega_range "
                     "(not used; compare with added_mass_inf to judge the BEM's consistency)"})
    d_inf = np.abs(np.diag(ds["added_mass_inf_ogilvie"].values) - np.diag(A_inf.values))
    ds.attrs["added_mass_inf_ogilvie_rel_diff"] = float(np.max(d_inf / np.abs(
        np.diag(A_inf.values))))
    ds.attrs["build_time_s"] = float(time.perf_counter() - t_start)
    LOG.info("database %s/%s built in %.1f s (BEM %.1f s)", case.name, basis_kind,
             ds.attrs["build_time_s"], timing["total_s"])
    if cache_dir is not False:
        d = Path(cache_dir) if cache_dir is not None else default_cache_dir()
        path = d / f"{case.name}_{basis_kind}_{key}.nc"
        try:
            save_database(ds, path)
        except OSError as err:
            LOG.warning("could not write the database cache %s: %s", path, err)
    return ds


def _add_basis(ds: xr.Dataset, basis) -> None:
    names = [str(n) for n in ds["radiating_dof"].values]
    if names != list(basis.names):
        raise DatabaseError(f"database dofs {names} do not match the basis {basis.names}")
    x = np.linspace(basis.x_aft, basis.x_fore, 257)
    ds["basis_shape"] = xr.DataArray(basis(x), dims=("radiating_dof", "x_basis"),
                                     coords={"x_basis": x})
    ds["basis_shape"].attrs["long_name"] = "interface fields phi_j(x) (vertical displacement)"
    if basis.x_nodes is not None:
        ds["basis_x_nodes"] = xr.DataArray(basis.x_nodes, dims=("node",))
    ds.attrs.update({"basis_kind": basis.kind, "basis_signature": basis.signature(),
                     "basis_names": ",".join(basis.names),
                     "basis_x_aft": basis.x_aft, "basis_x_fore": basis.x_fore})


# --- files -----------------------------------------------------------------------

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


def read_database(path) -> xr.Dataset:
    """Read a database file (merging complex values; recomputing an IRF not on disk).

    Needs xarray and netCDF4 only (not Capytaine), so that an FMU can read its database.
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
    if "irf" not in ds:
        add_irf(ds, float(ds.attrs["irf_dt"]), float(ds.attrs["irf_duration"]),
                tail=str(ds.attrs.get("irf_tail", "power")),
                tail_exponent=(int(ds.attrs["irf_tail_exponent"])
                               if int(ds.attrs.get("irf_tail_exponent", -1)) > 0 else None))
    ds.attrs["file"] = str(path)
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


def load_database(case, basis_kind: str, *, cache_dir=None, build: bool = True,
                  progress: bool = True, coarse: bool = False) -> xr.Dataset:
    """The database of a case and basis: shipped, cached, or built (then cached).

    Parameters
    ----------
    case : hydroelastic.case.Case or str
    basis_kind : {"modal", "stations"}
    cache_dir : path, optional
        Cache folder (default :func:`default_cache_dir`).
    build : bool
        Build when neither the shipped file nor the cache matches; if False raise.
    progress : bool
        Progress bar of a build.
    coarse : bool
        The coarse variant (see :func:`build_database`).
    """
    from ..case import resolve
    from ..structure import basis_from_case
    case = resolve(case)
    basis = basis_from_case(case, basis_kind)
    key = database_key(case, basis, coarse=coarse)
    candidates = [shipped_path(case.name, basis_kind)]
    d = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    candidates.append(d / f"{case.name}_{basis_kind}_{key}.nc")
    for path in candidates:
        if not path.is_file():
            continue
        attrs = _attrs_of(path)
        want = key
        if capytaine_version() is None and "capytaine_version" in attrs:
            # no solver here: accept a file built by any Capytaine version
            want = database_key(case, basis, coarse=coarse,
                                capytaine=str(attrs["capytaine_version"]))
        if str(attrs.get("database_key")) == want:
            LOG.info("database %s/%s from %s", case.name, basis_kind, path)
            return read_database(path)
    if not build:
        raise DatabaseError(
            f"no database for case {case.name!r}, basis {basis_kind!r} (key {key}) in "
            f"{', '.join(str(p) for p in candidates)}; build it with build_database()")
    LOG.info("no stored database for %s/%s (key %s): building", case.name, basis_kind, key)
    return build_database(case, basis_kind, coarse=coarse, cache_dir=d, progress=progress,
                          basis=basis)


# --- report --------------------------------------------------------------------

def summary(ds: xr.Dataset) -> str:
    """A human-readable summary of a database (for ``hydroelastic database``)."""
    a = ds.attrs
    w = ds["omega"].values
    names = [str(n) for n in ds["radiating_dof"].values]
    Ainf = np.diag(ds["added_mass_inf"].transpose("influenced_dof", "radiating_dof").values)
    C = np.diag(ds["hydrostatic_stiffness"].transpose("influenced_dof", "radiating_dof").values)
    heads = ", ".join(f"{math.degrees(float(h)):.0f}" for h in np.atleast_1d(
        ds["wave_direction"].values))
    lines = [
        f"hydrodynamic database: case {a.get('case_name')}, basis {a.get('basis_kind')} "
        f"({len(names)} dofs, signature {a.get('basis_signature')})",
        f"  key {a.get('database_key')}, Capytaine {a.get('capytaine_version')}, created "
        f"{a.get('creation_time')}" + (f", file {a['file']}" if "file" in a else ""),
        f"  water: rho {a.get('rho')} kg/m3, g {a.get('g')} m/s2, depth {a.get('depth')} m",
        f"  mesh: {a.get('mesh_panels')} hull panels + {a.get('lid_panels')} lid panels, "
        f"panel size {float(a.get('panel_size', np.nan)):.3g} m "
        f"(resolved up to {float(a.get('omega_resolved', np.nan)):.3g} rad/s), "
        f"source {a.get('mesh_source')}",
        f"  frequencies: {w.size} from {w.min():.4g} to {w.max():.4g} rad/s, + omega = inf; "
        f"headings {heads} deg",
        f"  IRF: dt {a.get('irf_dt')} s up to {a.get('irf_duration')} s, tail "
        f"{a.get('irf_tail')} (n = {a.get('irf_tail_exponent')})",
        f"  Ogilvie check {a.get('ogilvie_omega_range')} rad/s: added mass "
        f"{100 * float(a.get('ogilvie_error_added_mass', np.nan)):.2f} %, damping "
        f"{100 * float(a.get('ogilvie_error_damping', np.nan)):.2f} %",
        f"  A_inf: BEM omega = inf solve; fitted to Ogilvie's relation differs by at most "
        f"{100 * float(a.get('added_mass_inf_ogilvie_rel_diff', np.nan)):.2f} % (diagonal)",
        f"  solve time {float(a.get('solve_time_s', np.nan)):.1f} s",
        "  dof              A_inf (diag)       C (diag)",
    ]
    for n, ai, ci in zip(names, Ainf, C):
        lines.append(f"  {n:<14s} {ai:14.6g} {ci:14.6g}")
    return "\n".join(lines)


def rebuild_shipped(case_name: str = "paper_barge", kinds=("modal", "stations"),
                    progress: bool = True) -> list[Path]:
    """Rebuild the databases shipped in ``hydroelastic/hydrodynamics/data`` (maintainers)."""
    out = []
    for kind in kinds:
        ds = build_database(case_name, kind, cache_dir=False, progress=progress)
        out.append(save_database(ds, shipped_path(case_name, kind)))
        LOG.info("%s", summary(ds))
    return out

"""A NetCDF file written by plain Capytaine -> our database layout.

Input: what ``cpt.assemble_dataset(results)`` makes and ``cpt.export_dataset(path, ds)``
(or ``cpt.io.xarray.separate_complex_values(ds).to_netcdf(path)``) writes:
``added_mass``, ``radiation_damping`` (omega, influenced_dof, radiating_dof),
``excitation_force`` or ``diffraction_force`` + ``Froude_Krylov_force``
(omega, wave_direction, influenced_dof; complex as a ``complex`` = re/im
dimension), optionally ``hydrostatic_stiffness``, coordinates ``rho``, ``g``,
``water_depth``, ``forward_speed``, ``wavenumber`` and ``rotation_center``.

What is converted (docs/interop.md):

- dof names: Capytaine's rigid ``Heave`` and ``Pitch`` (rotation about +y
  through ``rotation_center``: bow down) are written on the basis CSV's fields
  (:mod:`hydroelastic.interop.dofs`); ``Surge``, ``Sway``, ``Roll``, ``Yaw`` are
  dropped (no vertical field phi(x)); any other dof is the CSV column in its
  position.  The database's dofs are the CSV's columns (names and order).
- phase reference: Capytaine's incident wave has its crest at Capytaine's origin,
  x = ``origin_x`` in the case frame; X_mid = X_cpt exp(-i k (x_mid - origin_x) cos beta)
  with Capytaine's (finite-depth) wavenumber.  Time dependence exp(-i omega t), as ours.
- rho: coefficients are proportional to rho (A, B, X / g); a file solved with
  another rho (Capytaine's default is 1000) is rescaled to the case's, with a
  warning.  g and the depth must be the case's.
- omega = inf rows (a radiation problem at infinite frequency) give A_inf; zero
  frequency rows are dropped.  Without them A_inf is fitted to Ogilvie's relation.
"""
from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import numpy as np
import xarray as xr

from .assemble import assemble_database
from .basis import InteropError, import_basis
from .dofs import RIGID_MODES, VERTICAL, dof_map, rigid_field

LOG = logging.getLogger(__name__)

FREQUENCY_DIMS = ("period", "wavelength", "wavenumber", "freq")


def read_capytaine(path) -> xr.Dataset:
    """Open a Capytaine NetCDF file (complex values merged, frequency dimension ``omega``)."""
    from ..hydrodynamics.database import merge_complex_values
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"Capytaine file {str(path)!r} does not exist")
    try:
        with xr.open_dataset(path) as f:
            ds = f.load()
    except Exception as err:
        raise InteropError(f"Capytaine file {path.name} could not be read as NetCDF: "
                           f"{str(err).splitlines()[0] if str(err) else type(err).__name__}"
                           ) from None
    ds = merge_complex_values(ds)
    missing = [v for v in ("added_mass", "radiation_damping") if v not in ds]
    if "excitation_force" not in ds and not {"diffraction_force",
                                             "Froude_Krylov_force"} <= set(ds):
        missing.append("excitation_force (or diffraction_force and Froude_Krylov_force)")
    if missing:
        raise InteropError(f"Capytaine file {path.name} lacks {', '.join(missing)}: not a "
                           f"dataset of cpt.assemble_dataset with radiation and diffraction "
                           f"results")
    if "omega" not in ds.dims:
        dim = next((d for d in FREQUENCY_DIMS if d in ds.dims and "omega" in ds.coords), None)
        if dim is None:
            raise InteropError(f"Capytaine file {path.name} has no frequency dimension "
                               f"(omega, or {', '.join(FREQUENCY_DIMS)} with an omega "
                               f"coordinate)")
        ds = ds.swap_dims({dim: "omega"})
    for c in ("rho", "g", "water_depth", "forward_speed", "wave_direction"):
        if c in ds.dims and c != "wave_direction":
            raise InteropError(f"Capytaine file {path.name} has several values of {c} (a "
                               f"dimension): select one first, e.g. ds.sel({c}=...)")
    return _one_body(ds, path.name)


#: what belongs to the body, not to a frequency (``xr.concat`` of datasets along omega
#: gives each of them an omega dimension)
BODY_VARIABLES = ("hydrostatic_stiffness", "inertia_matrix", "center_of_buoyancy",
                  "center_of_mass", "rotation_center", "draught", "disp_mass")


def _one_body(ds: xr.Dataset, name: str) -> xr.Dataset:
    """A dataset assembled with ``xr.concat`` along omega made one again: the body's
    variables taken once (refused when they differ between the parts: two bodies), a
    frequency solved in two parts (the omega = inf rows of each) kept once (refused when
    its coefficients differ), the frequencies sorted."""
    for v in BODY_VARIABLES:
        if v in ds.variables and "omega" in ds[v].dims:
            vals = ds[v].transpose("omega", ...).values
            if not np.allclose(vals, vals[:1], rtol=1e-9, atol=0, equal_nan=True):
                raise InteropError(f"Capytaine file {name}: {v} differs between its "
                                   f"frequencies (datasets of different bodies joined with "
                                   f"xr.concat?): one body and loading condition per file")
            ds = ds.assign({v: ds[v].isel(omega=0, drop=True)}) if v in ds.data_vars \
                else ds.assign_coords({v: ds[v].isel(omega=0, drop=True)})
    omega = np.asarray(ds["omega"].values, dtype=float)
    _, first = np.unique(omega, return_index=True)
    if first.size < omega.size:
        for w in np.unique(omega[np.isin(np.arange(omega.size), first, invert=True)]):
            rows = np.flatnonzero(omega == w)
            for v in ("added_mass", "radiation_damping"):
                vals = ds[v].transpose("omega", ...).values[rows]
                if not np.allclose(vals, vals[:1], rtol=1e-9, atol=0, equal_nan=True):
                    raise InteropError(f"Capytaine file {name}: omega = {w:g} rad/s appears "
                                       f"{rows.size} times with different {v}: keep one "
                                       f"solve per frequency")
        LOG.info("Capytaine file %s: %d repeated frequencies kept once (parts joined with "
                 "xr.concat)", name, omega.size - first.size)
        ds = ds.isel(omega=np.sort(first))
    return ds.sortby("omega")


def _scalar(ds, name, default):
    if name not in ds.coords and name not in ds:
        return default
    return float(np.asarray(ds[name].values).ravel()[0])


def _check_water(ds, case, name):
    """rho scale factor (case / file); g, depth and forward speed must match."""
    rho = _scalar(ds, "rho", None)
    g = _scalar(ds, "g", None)
    depth = _scalar(ds, "water_depth", math.inf)
    if rho is None or g is None:
        raise InteropError(f"Capytaine file {name} has no rho or g coordinate")
    if abs(_scalar(ds, "forward_speed", 0.0)) > 0:
        raise InteropError(f"Capytaine file {name}: forward_speed = "
                           f"{_scalar(ds, 'forward_speed', 0.0)} m/s; allowed: 0 (zero speed)")
    if abs(g - case.g) > 1e-9 * case.g:
        raise InteropError(f"Capytaine file {name} was solved with g = {g} m/s2, case "
                           f"{case.name!r} has g = {case.g} m/s2: solve again with g={case.g}")
    same = (math.isinf(depth) and math.isinf(case.depth)) or (
        math.isfinite(depth) and math.isfinite(case.depth) and abs(depth - case.depth) <= 1e-9
        * case.depth)
    if not same:
        raise InteropError(f"Capytaine file {name} was solved in water_depth = {depth} m, case "
                           f"{case.name!r} has depth = {case.depth} m")
    if abs(rho - case.rho) > 1e-12 * case.rho:
        LOG.warning("Capytaine file %s was solved with rho = %g kg/m3 (Capytaine's default is "
                    "1000), case %s has rho = %g kg/m3: coefficients rescaled by %.6g", name,
                    rho, case.name, case.rho, case.rho / rho)
    return case.rho / rho, rho


def _dofs(ds, name):
    """(kept dof names, their rigid mode names or None), dropping surge, sway, roll, yaw."""
    rad = [str(d) for d in ds["radiating_dof"].values]
    inf = [str(d) for d in ds["influenced_dof"].values]
    if sorted(rad) != sorted(inf):
        raise InteropError(f"Capytaine file {name}: radiating dofs {rad} and influenced dofs "
                           f"{inf} differ")
    base = {d: d.split("__")[-1].lower() for d in rad}
    dropped = [d for d in rad if base[d] in RIGID_MODES.values() and base[d] not in VERTICAL]
    if dropped:
        LOG.warning("Capytaine file %s: dofs %s dropped (not vertical fields phi(x); kept: "
                    "Heave, Pitch, generalised dofs)", name, ", ".join(dropped))
    kept = [d for d in rad if d not in dropped]
    if not kept:
        raise InteropError(f"Capytaine file {name}: no dof left after dropping surge, sway, "
                           f"roll and yaw (dofs {', '.join(rad)})")
    return kept, [base[d] if base[d] in VERTICAL else None for d in kept]


def _rotation_x(ds, name, has_pitch) -> float:
    if "rotation_center" in ds.coords or "rotation_center" in ds:
        rc = ds["rotation_center"]
        if "space_coordinate" in rc.dims:
            return float(rc.sel(space_coordinate="x").values)
        return float(np.asarray(rc.values).ravel()[0])
    if has_pitch:
        LOG.warning("Capytaine file %s has no rotation_center: Pitch taken about Capytaine's "
                    "origin", name)
    return 0.0


def _coefficients(ds, kept, scale, case) -> dict:
    """The file's coefficients on the kept dofs, rescaled to the case's rho: finite
    frequencies ``omega``, ``A``, ``B``, ``X`` {variable: array or None}, ``A_inf`` (from
    omega = inf rows, or None), ``C`` (or None), ``headings``, wavenumbers ``k``."""
    pair = dict(influenced_dof=kept, radiating_dof=kept)
    omega = np.asarray(ds["omega"].values, dtype=float)
    fin = np.isfinite(omega) & (omega > 0)
    A_all = ds["added_mass"].transpose("omega", "influenced_dof", "radiating_dof").sel(
        **pair).values * scale
    out = dict(omega=omega[fin], A=A_all[fin],
               A_inf=A_all[np.isinf(omega)][0] if np.isinf(omega).any() else None,
               B=ds["radiation_damping"].transpose("omega", "influenced_dof", "radiating_dof")
               .sel(**pair).values[fin] * scale,
               headings=np.atleast_1d(np.asarray(ds["wave_direction"].values, dtype=float)))

    def excitation(var):
        if var == "excitation_force" and var not in ds:
            return excitation("diffraction_force") + excitation("Froude_Krylov_force")
        if var not in ds:
            return None
        X = ds[var]
        X = X if "wave_direction" in X.dims else X.expand_dims("wave_direction")
        return X.transpose("omega", "wave_direction", "influenced_dof").sel(
            influenced_dof=kept).values[fin] * scale
    out["X"] = {v: excitation(v) for v in ("excitation_force", "Froude_Krylov_force",
                                           "diffraction_force")}
    C = None
    if "hydrostatic_stiffness" in ds and set(ds["hydrostatic_stiffness"].dims) == set(pair):
        C = ds["hydrostatic_stiffness"].transpose("influenced_dof", "radiating_dof").sel(
            **pair).values * scale
    out["C"] = C if C is not None and np.all(np.isfinite(C)) else None
    if "wavenumber" in ds.coords and ds["wavenumber"].dims == ("omega",):
        out["k"] = np.asarray(ds["wavenumber"].values, dtype=float)[fin]
    else:
        from ..dispersion import wavenumber
        out["k"] = np.array([wavenumber(w, case.g, case.depth) for w in omega[fin]])
    return out


def _check_origin(ds, case, x_o, name) -> None:
    """Warn when the file's centre of buoyancy, placed with ``origin_x``, is far from x_G."""
    if "center_of_buoyancy" not in ds or "space_coordinate" not in ds["center_of_buoyancy"].dims:
        return
    from ..structure import beam_from_case
    x_b = x_o + float(ds["center_of_buoyancy"].sel(space_coordinate="x").values)
    x_g = beam_from_case(case).x_g()
    if abs(x_b - x_g) > 0.1 * case.length:
        LOG.warning("Capytaine file %s: with the origin at x = %.6g m its centre of buoyancy is "
                    "at x = %.6g m, the beam's centre of gravity at %.6g m: is the origin x "
                    "right? (it sets every excitation phase)", name, x_o, x_b, x_g)


def import_capytaine(path, case, basis_csv, *, origin_x: float | None = None):
    """Import a plain Capytaine NetCDF file into our database layout (module docstring).

    Parameters
    ----------
    path : path
        The NetCDF file.
    case : hydroelastic.case.Case or str
    basis_csv : path
        One column per kept dof, in the file's ``radiating_dof`` order.
    origin_x : float, optional
        x (m, case frame) of Capytaine's origin (its phase reference; the
        ``rotation_center`` is relative to it).  Default midship, case.length / 2
        (a mesh centred there); 0 for a mesh in the case frame (x from the aft end,
        as our own meshes are).  A ``center_of_buoyancy`` in the file more than
        L/10 from the case's x_G is reported (a wrong origin shifts every phase).
    """
    from ..case import resolve
    case = resolve(case)
    path = Path(path)
    x_o = case.length / 2 if origin_x is None else float(origin_x)
    if not math.isfinite(x_o):
        raise InteropError(f"origin x = {origin_x!r}; allowed: a finite x (m, case frame)")
    ds = read_capytaine(path)
    try:
        return _import(ds, path, case, basis_csv, x_o)
    except (TypeError, IndexError, KeyError) as err:     # a layout not foreseen: one line
        raise InteropError(f"Capytaine file {path.name} has a layout this import does not "
                           f"read ({type(err).__name__}: {err}): write it with "
                           f"cpt.export_dataset from one cpt.assemble_dataset") from None


def _import(ds, path: Path, case, basis_csv, x_o: float):
    """The conversion of :func:`import_capytaine` on the file's dataset ``ds``."""
    scale, rho_file = _check_water(ds, case, path.name)
    _check_origin(ds, case, x_o, path.name)
    kept, rigid_names = _dofs(ds, path.name)
    c = _coefficients(ds, kept, scale, case)
    shift = np.exp(-1j * np.outer(c["k"] * (case.length / 2 - x_o),
                                  np.cos(c["headings"])))[:, :, None]
    basis, binfo = import_basis(case, basis_csv)
    xs = np.linspace(case.x_aft, case.x_fore, 257)
    x_rot = x_o + _rotation_x(ds, path.name, "pitch" in rigid_names)
    rigid = {m: rigid_field(r, xs, x_rot) for m, r in enumerate(rigid_names) if r}
    dmap = dof_map(kept, rigid, xs, basis(xs), f"basis CSV {Path(basis_csv).name}")
    ex = {v: dmap.to_ours_vector(X * shift) for v, X in c["X"].items() if X is not None}
    blob = path.read_bytes() + Path(basis_csv).read_bytes() + json.dumps(
        {"format": "capytaine", "origin_x": x_o}).encode()
    attrs = {"import_format": "Capytaine", "import_source": str(path),
             "import_files": path.name, "import_dofs": ",".join(kept),
             "import_origin_x": x_o, "import_rotation_center_x": x_rot,
             "import_rho_file": rho_file, "mesh_source": f"Capytaine {path.name}",
             "capytaine_version": str(ds.attrs.get("capytaine_version", "")), **binfo}
    return assemble_database(
        case, basis, omega=c["omega"], headings=c["headings"],
        added_mass=dmap.to_ours(c["A"]), damping=dmap.to_ours(c["B"]),
        excitation=ex["excitation_force"], froude_krylov=ex.get("Froude_Krylov_force"),
        diffraction=ex.get("diffraction_force"),
        added_mass_inf=None if c["A_inf"] is None else dmap.to_ours(c["A_inf"]),
        hydrostatics=None if c["C"] is None else dmap.to_ours(c["C"]), attrs=attrs,
        key_blob=blob)

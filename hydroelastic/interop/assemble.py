"""Our database (docs/hydro.md, "Database") from coefficients computed elsewhere.

The importers (:mod:`~hydroelastic.interop.wamit`,
:mod:`~hydroelastic.interop.capytaine_import`) convert their source to SI units, our
dofs, exp(-i omega t) and the midship phase reference, then call
:func:`assemble_database`, which adds what our layout has beyond the
coefficients: the IRF (:func:`hydroelastic.hydrodynamics.irf.add_irf` with the
case's ``irf_dt`` and ``memory_time``), the basis fields, A_inf when the source
has no infinite-frequency solve (fitted to Ogilvie's relation), the hydrostatics
when it has none (rho g int b phi_i phi_j dx on the case's beam), the Ogilvie
check and the provenance attributes.
"""
from __future__ import annotations

import hashlib
import logging
import math
from datetime import datetime, timezone

import numpy as np
import xarray as xr

from ..hydrodynamics.database import _add_basis  # one place for the basis variables
from .basis import InteropError

LOG = logging.getLogger(__name__)

CONVENTIONS = (
    "exp(-i omega t): a complex amplitude X means Re{X exp(-i omega t)}; excitation per unit "
    "wave amplitude, referenced to a wave crest at x = phase_reference_x (midship) at t = 0, "
    "i.e. eta_mid(t) = A cos(omega t); wave_direction pi = head seas travelling towards -x; "
    "matrices [i, j] = force on influenced_dof i from radiating_dof j; generalised force "
    "F_i = int f(x) phi_i(x) dx")
DIMS2 = ("influenced_dof", "radiating_dof")


def beam_hydrostatics(case, basis) -> np.ndarray:
    """C_ij = rho g int b(x) phi_i phi_j dx on the case's beam (its quadrature)."""
    from ..structure import beam_from_case
    beam = beam_from_case(case)
    x, w = beam.quadrature()
    phi = basis(x)
    return (phi * (w * beam.k_f(x))) @ phi.T


def _check(name, a, shape):
    a = np.asarray(a)
    if a.shape != shape:
        raise InteropError(f"{name}: shape {a.shape}, expected {shape}")
    if not np.all(np.isfinite(a)):
        raise InteropError(f"{name} has non-finite values")
    return a


def _coords(case, omega, headings, names):
    from ..dispersion import wavenumber
    k = np.array([wavenumber(float(w), case.g, case.depth) for w in omega])
    return {"omega": omega, "period": ("omega", 2 * np.pi / omega),
            "freq": ("omega", omega / (2 * np.pi)), "wavenumber": ("omega", k),
            "wavelength": ("omega", 2 * np.pi / k), "wave_direction": headings,
            "radiating_dof": names, "influenced_dof": names, "rho": float(case.rho),
            "g": float(case.g), "water_depth": float(case.depth), "forward_speed": 0.0}


def database_key(case, blob: bytes) -> str:
    """Key of an imported database: its sources' bytes, the options and the case."""
    h = hashlib.sha256(blob)
    h.update(case.key().encode())
    return h.hexdigest()[:16]


def assemble_database(case, basis, *, omega, headings, added_mass, damping, excitation,
                      added_mass_inf=None, hydrostatics=None, froude_krylov=None,
                      diffraction=None, attrs=None, key_blob=b"") -> xr.Dataset:
    """A database in our layout from SI coefficients on our dofs.

    Parameters
    ----------
    case : hydroelastic.case.Case
    basis : InterfaceBasis
        The dofs' fields (names = the database's dof names).
    omega : array (n_omega,)
        Finite frequencies (rad/s), > 0, distinct (sorted here).
    headings : array (n_beta,)
        Wave directions (rad), pi = head seas.
    added_mass, damping : arrays (n_omega, n, n)
        [omega, influenced, radiating], kg / N s/m (generalised).
    excitation : complex array (n_omega, n_beta, n)
        Per unit wave amplitude, exp(-i omega t), phase reference midship.
    added_mass_inf, hydrostatics : arrays (n, n), optional
        Default: fitted to Ogilvie's relation / the beam's rho g int b phi phi.
    froude_krylov, diffraction : complex arrays like ``excitation``, optional
    attrs : dict
        Provenance attributes (``import_*``).
    key_blob : bytes
        What identifies the source (file contents, options) for ``database_key``.
    """
    from ..hydrodynamics.database import DB_FORMAT
    from ..hydrodynamics.irf import add_irf, fitted_added_mass_inf
    omega = np.asarray(omega, dtype=float)
    if omega.ndim != 1 or omega.size < 1 or not np.all(np.isfinite(omega) & (omega > 0)):
        raise InteropError("frequencies: need at least one finite frequency > 0 rad/s")
    order = np.argsort(omega)
    omega = omega[order]
    if np.any(np.diff(omega) <= 1e-12 * omega[-1]):
        raise InteropError("frequencies: two entries have the same frequency "
                           f"({omega[np.argmin(np.diff(omega))]:.8g} rad/s)")
    names, n = list(basis.names), basis.n_dof
    headings = np.atleast_1d(np.asarray(headings, dtype=float))
    nw, nb = omega.size, headings.size
    mats = {"added_mass": added_mass, "radiation_damping": damping}
    vecs = {"excitation_force": excitation, "Froude_Krylov_force": froude_krylov,
            "diffraction_force": diffraction}
    data = {k: (("omega",) + DIMS2, _check(k, np.asarray(v)[order], (nw, n, n)))
            for k, v in mats.items()}
    data.update({k: (("omega", "wave_direction", "influenced_dof"),
                     _check(k, np.asarray(v)[order], (nw, nb, n)))
                 for k, v in vecs.items() if v is not None})
    ds = xr.Dataset(data, coords=_coords(case, omega, headings, names))
    if hydrostatics is None:
        LOG.warning("no hydrostatics in the source: hydrostatic_stiffness = rho g int b phi_i "
                    "phi_j dx on the beam of case %s", case.name)
        hydrostatics = beam_hydrostatics(case, basis)
    ds["hydrostatic_stiffness"] = (DIMS2, _check("hydrostatic_stiffness", hydrostatics, (n, n)))
    add_irf(ds, case.irf_dt, case.memory_time)
    if added_mass_inf is None:
        LOG.warning("no infinite-frequency added mass in the source: added_mass_inf fitted to "
                    "Ogilvie's relation over %.4g-%.4g rad/s (%d frequencies)", omega[0],
                    omega[-1], nw)
        added_mass_inf = fitted_added_mass_inf(ds, (omega[0], omega[-1]))
    ds["added_mass_inf"] = (DIMS2, _check("added_mass_inf", added_mass_inf, (n, n)))
    _add_basis(ds, basis)
    ds.attrs.update({
        "title": f"hydrodynamic database of {case.name} (imported)",
        "database_format": DB_FORMAT, "database_key": database_key(case, key_blob),
        "case_name": case.name, "case_key": case.key(), "coarse": 0,
        "rho": float(case.rho), "g": float(case.g),
        "depth": "inf" if math.isinf(case.depth) else float(case.depth),
        "headings": [float(h) for h in headings], "phase_reference_x": float(case.length / 2),
        "conventions": CONVENTIONS, "capytaine_version": "",
        "creation_time": datetime.now(timezone.utc).isoformat(timespec="seconds")})
    ds.attrs.update(attrs or {})
    _ogilvie(ds)
    return ds


def _ogilvie(ds) -> None:
    """Ogilvie check (over the database's usual range, else the whole grid) and the fitted
    A_inf diagnostic, as ``build_database`` stores them."""
    from ..hydrodynamics.database import OGILVIE_RANGE
    from ..hydrodynamics.irf import fitted_added_mass_inf, ogilvie_check
    omega = ds["omega"].values
    sel = (omega >= OGILVIE_RANGE[0]) & (omega <= OGILVIE_RANGE[1])
    rng = OGILVIE_RANGE if sel.any() else (omega[0], omega[-1])
    ogilvie_check(ds, rng)
    A_fit = fitted_added_mass_inf(ds, rng)
    ds["added_mass_inf_ogilvie"] = (DIMS2, A_fit)
    d = np.abs(np.diag(A_fit) - np.diag(ds["added_mass_inf"].values))
    ds.attrs["added_mass_inf_ogilvie_rel_diff"] = float(np.max(
        d / np.maximum(np.abs(np.diag(ds["added_mass_inf"].values)), 1e-300)))

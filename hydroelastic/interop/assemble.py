"""Our database (docs/hydro.md, "Database") from coefficients computed elsewhere.

The importers (:mod:`~hydroelastic.interop.wamit`,
:mod:`~hydroelastic.interop.capytaine_import`) convert their source to SI units, our
dofs, exp(-i omega t) and the midship phase reference, then call
:func:`assemble_database`, which adds what our layout has beyond the
coefficients: the IRF (:func:`hydroelastic.hydrodynamics.irf.add_irf` with the
case's ``irf_dt`` and ``memory_time``), the basis fields, A_inf when the source
has no infinite-frequency solve (fitted to Ogilvie's relation), the hydrostatics
when it has none (rho g int b phi_i phi_j dx on the case's beam) and the provenance
attributes, and runs the quality gates of a database we build
(:func:`hydroelastic.hydrodynamics.database.finish_database`: negative damping in the
case's wave band refused, damping noise above it caps the IRF, the Ogilvie check, an
A_inf consistent with A(omega) or refused) and the heading check (every heading of the
case in the source).
"""
from __future__ import annotations

import hashlib
import logging
import math
from datetime import datetime, timezone

import numpy as np
import xarray as xr

from ..hydrodynamics.database import _add_basis  # one place for the basis variables
from .basis import InteropError, check_headings

LOG = logging.getLogger(__name__)

CONVENTIONS = (
    "exp(-i omega t): a complex amplitude X means Re{X exp(-i omega t)}; excitation per unit "
    "wave amplitude, referenced to a wave crest at x = phase_reference_x (midship) at t = 0, "
    "i.e. eta_mid(t) = A cos(omega t); wave_direction pi = head seas travelling towards -x; "
    "matrices [i, j] = force on influenced_dof i from radiating_dof j; generalised force "
    "F_i = int f(x) phi_i(x) dx")
DIMS2 = ("influenced_dof", "radiating_dof")
#: the source's heave restoring and long-wave heave excitation over the case's beam's:
#: refused outside SCALE_LIMITS (a ULEN or rho slip), a warning beyond 1 +- SCALE_WARN
#: (paper_barge WAMIT round trip: 1 and 0.988 at lambda/L = 86)
SCALE_LIMITS = (0.5, 2.0)
SCALE_WARN = 0.10
#: the end of a quality gate's message (the fix in our own build) -> the fix of a source
SOURCE_HINTS = {
    "; the panels do not resolve": "; the source's solve does not resolve the case's waves: "
                                   "solve it again with finer panels (or a lid against "
                                   "irregular frequencies)",
    "; the BEM data are not consistent": "; the source's A(omega) and B(omega) are not "
                                         "consistent (Kramers-Kronig): coefficients of one "
                                         "solve, on a grid reaching higher",
}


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
    from ..hydrodynamics.database import DB_FORMAT, finish_database
    from ..hydrodynamics.irf import add_irf, fitted_added_mass_inf
    from ..hydrodynamics.quality import DatabaseError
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
    source = (attrs or {}).get("import_source", "the source")
    check_headings(case, headings, source)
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
    provenance = {"import_added_mass_inf": "from the source" if added_mass_inf is not None
                  else "fitted to Ogilvie's relation (none in the source)",
                  "import_hydrostatics": "from the source" if hydrostatics is not None
                  else "rho g int b phi_i phi_j dx on the case's beam (none in the source)"}
    check_scales(case, basis, ds, hydrostatics, source)
    if hydrostatics is None:
        LOG.warning("no hydrostatics in the source: hydrostatic_stiffness = rho g int b phi_i "
                    "phi_j dx on the beam of case %s", case.name)
        hydrostatics = beam_hydrostatics(case, basis)
    ds["hydrostatic_stiffness"] = (DIMS2, _check("hydrostatic_stiffness", hydrostatics, (n, n)))
    if added_mass_inf is None:
        add_irf(ds, case.irf_dt, case.memory_time)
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
    ds.attrs.update(provenance)
    ds.attrs.update(attrs or {})
    try:
        # the quality gates of a database we build (docs/hydro.md): negative damping in
        # the wave band refused, damping noise above it caps the IRF, the Ogilvie check,
        # an A_inf consistent with A(omega) (the source's, else a consistent fallback)
        # (M + A_inf judged with the structure's mass when the basis is the case's)
        finish_database(ds, case, basis if ds.attrs.get("basis_source") == "case" else None)
    except DatabaseError as err:
        msg = str(err)
        for cut, hint in SOURCE_HINTS.items():     # the fix is in the source's solver
            if cut in msg:
                msg = msg[:msg.index(cut)] + hint
        raise InteropError(f"imported database {source}: {msg}") from None
    from ..hydrodynamics.database import wave_band
    lo, hi = wave_band(case)
    if omega[0] > lo * (1 + 1e-9) or omega[-1] < hi * (1 - 1e-9):
        LOG.warning("imported database %s holds %.4g-%.4g rad/s; the case's waves "
                    "(waves.lambda_over_L %g-%g) need %.4g-%.4g rad/s: the waves outside are "
                    "refused by the commands", source, omega[0], omega[-1],
                    case.lambda_over_L[0], case.lambda_over_L[1], lo, hi)
    if not set(names) - {"heave", "pitch"} and case.n_elastic_modes > 0:
        LOG.warning("imported database %s has rigid dofs only (%s): the Hydro FMU runs on it, "
                    "but no hydroelastic command of case %s (its structure has %d elastic "
                    "modes); import the elastic modes as generalised dofs for that", source,
                    ", ".join(names), case.name, case.n_elastic_modes)
    return ds


def check_scales(case, basis, ds, hydrostatics, source) -> None:
    """Refuse a source whose units are not the case's (a WAMIT ULEN or rho slip, another
    hull), judged against the case's beam C_b = rho g int b phi_i^2 dx: the source's
    diagonal hydrostatic restoring of every dof but pitch (whose metacentric terms are
    the source's own, docs/interop.md) and the heave excitation of the longest wave
    (lambda >= 10 L: the Froude-Krylov limit rho g int b dx) within
    SCALE_LIMITS of C_b, a warning beyond SCALE_WARN."""
    C_b = np.diag(beam_hydrostatics(case, basis))
    names = list(basis.names)
    hint = ("the source's units are not the case's: WAMIT's ULEN (--ulen), the water "
            "density, or another hull or draft than the case's")

    def judge(what, value, ref):
        r = float(value / ref)
        if not SCALE_LIMITS[0] <= r <= SCALE_LIMITS[1]:
            raise InteropError(f"imported database {source}: {what} is {r:.3g} x the case's "
                               f"beam ({ref:.4g}, rho g int b phi^2 dx); allowed "
                               f"{SCALE_LIMITS[0]:g}-{SCALE_LIMITS[1]:g} x: {hint}")
        if abs(r - 1) > SCALE_WARN:
            LOG.warning("imported database %s: %s is %.3g x the case's beam (%.4g): the "
                        "structure FMUs use the beam's", source, what, r, ref)
    if hydrostatics is not None:
        C = np.diag(np.asarray(hydrostatics, dtype=float))
        for i, name in enumerate(names):
            if name != "pitch" and C_b[i] > 0:
                judge(f"the hydrostatic restoring of {name}", C[i], C_b[i])
    if "heave" in names and C_b[names.index("heave")] > 0:
        k = ds["wavenumber"].values[0]
        if 2 * math.pi / k >= 10 * case.length:
            i = names.index("heave")
            X = np.abs(ds["excitation_force"].values[0, :, i])
            judge(f"the heave excitation at {float(ds['omega'].values[0]):.4g} rad/s "
                  f"(lambda/L = {2 * math.pi / k / case.length:.3g})", float(np.max(X)),
                  C_b[i])


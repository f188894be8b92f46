"""A BEMIO-style HDF5 file (what WEC-Sim's ``readBEMIOH5`` reads) from our database.

Layout (WEC-Sim ``source/functions/BEMIO/writeBEMIOH5.m``; shapes as h5py shows
them, which is the index order WEC-Sim ends up with after its
``reverseDimensionOrder``; vectors as (n, 1), scalars as (1, 1)):

- ``/bem_data/code``: string; ``/simulation_parameters/{scaled, g, rho}`` (1, 1),
  ``{T, w}`` (n_omega, 1) s, rad/s, ``wave_dir`` (n_beta, 1) deg, ``water_depth``
  (1, 1) m or the string 'infinite';
- ``/body1/properties/{name, body_number, cg, cb, disp_vol, dof, dof_start,
  dof_end}`` and the generalised ``{mass, damping, stiffness}`` (n, n);
- under ``/body1/hydro_coeffs/``: ``linear_restoring_stiffness`` (n, n) C / (rho g);
  ``added_mass/all`` (n, n, n_omega) and ``added_mass/inf_freq`` (n, n), A / rho;
  ``radiation_damping/all`` (n, n, n_omega) B / (rho omega);
  ``radiation_damping/impulse_response_fun/{K, t, w}``, K (n, n, n_t) / rho;
  ``radiation_damping/state_space/{A, B, C, K}/all``, ``D/all``, ``it``, ``r2t``,
  ``conv``; ``excitation/{re, im, mag, phase}`` (n, n_beta, n_omega) X / (rho g),
  and the same under ``excitation/froude-krylov/`` and ``excitation/scattering/``.

n = 6 + the generalised modes: dofs in WAMIT's mode order (surge, sway, heave,
roll, pitch, yaw, then our elastic modes 7, 8, ...; the rigid modes we do not
have are zero rows and columns), rotations about the origin = midship on the
waterline, x towards the bow (:func:`hydroelastic.interop.dofs.database_modes`).
The excitation follows WAMIT's exp(+i omega t) (``im`` = -Im of ours), phase
reference the origin.  The state space is per dof pair, as BEMIO's
(``radiationIRFSS``): pair (i, j) is our one MIMO realisation restricted to
input j and output i (A (r, r), B (r, 1), C (1, r) / rho, D = 0), so that
C exp(A t) B = K_ij(t) / rho.  Arrays of more than 1e5 values are stored
compressed (gzip, which MATLAB's h5read reads).
"""
from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np

from .basis import InteropError
from .wamit import database_in_modes

LOG = logging.getLogger(__name__)

#: largest per-pair state space written (n^2 r^2 values of A/all; 80 MB in memory)
MAX_SS_VALUES = 10_000_000


def _put(f, name, values, description, units, compress=False):
    a = np.asarray(values)
    if a.ndim == 0:
        a = a.reshape(1, 1)
    elif a.ndim == 1:
        a = a[:, None]
    big = compress or a.size > 100_000
    kw = dict(compression="gzip", compression_opts=4, shuffle=True) if big else {}
    d = f.create_dataset(name, data=a, **kw)
    d.attrs["description"] = description
    d.attrs["units"] = units


def _text(f, name, text):
    f.create_dataset(name, data=np.bytes_(text))


def _embed(a, idx, n, axes):
    """Place a (.., len(idx), ..) array into n-sized axes at mode positions ``idx``."""
    shape = list(a.shape)
    for ax in axes:
        shape[ax] = n
    out = np.zeros(shape, dtype=a.dtype)
    out[np.ix_(*[idx if ax in axes else np.arange(a.shape[ax]) for ax in range(a.ndim)])] = a
    return out


def _body_properties(f, ds, case, d, idx, n):
    """name, cg, cb, volume, dofs; the generalised mass and stiffness when the case's
    basis is the database's."""
    from ..structure import basis_from_case, beam_from_case
    p = "/body1/properties/"
    _text(f, p + "name", str(ds.attrs.get("case_name", "body")))
    _put(f, p + "body_number", 1, "Number of rigid body from the BEM simulation", "")
    x_ref = float(ds.attrs["phase_reference_x"])
    rho = float(ds.attrs["rho"])
    mass = M = K = None
    if case is not None:
        beam = beam_from_case(case)
        mass, x_g = beam.total_mass(), beam.x_g()
        basis = basis_from_case(case, str(ds.attrs.get("basis_kind", "modal")), beam)
        from ..hydrodynamics.storage import basis_matches
        if basis_matches(ds, basis):
            M, K, _ = beam.generalised_matrices(basis)
            M, K = d["map"].from_ours(M), d["map"].from_ours(K)
        else:
            LOG.warning("the database's basis is not case %s's: no generalised mass and "
                        "stiffness in the BEMIO file", case.name)
    cg = [x_g - x_ref if mass else 0.0, 0.0, 0.0]
    _put(f, p + "cg", cg, "Center of gravity (x; z not known to the beam model: 0)", "m")
    _put(f, p + "cb", cg, "Center of buoyancy (x = x_G at equilibrium; z: 0)", "m")
    _put(f, p + "disp_vol", (mass or 0.0) / rho, "Displaced volume (mass / rho)", "m^3")
    _put(f, p + "dof", n, "Degrees of freedom", "")
    _put(f, p + "dof_start", 1, "Degrees of freedom", "")
    _put(f, p + "dof_end", n, "Degrees of freedom", "")
    if M is not None:
        keep = idx
        for key, val, desc, unit in (("mass", M, "Generalized body modes mass", "kg"),
                                     ("stiffness", K, "Generalized body modes stiffness", "N/m"),
                                     ("damping", np.zeros_like(M), "Generalized body modes "
                                      "damping (hydroelastic: a modal ratio of the wet modes, "
                                      "not a matrix here: zero)", "N-s/m")):
            _put(f, p + key, _embed(val, keep, n, (0, 1)), desc, unit)


def _excitation(f, group, what, X, rg, idx, n):
    xw = np.conj(_embed(np.transpose(X, (2, 1, 0)), idx, n, (0,))) / rg   # (n, beta, omega)
    for key, val, desc, unit in (("re", xw.real, "Real component", "N"),
                                 ("im", xw.imag, "Imaginary component", "N"),
                                 ("mag", np.abs(xw), "Magnitude", "N"),
                                 ("phase", np.angle(xw), "Phase angle", "rad")):
        norm = "" if key == "phase" else " (normalized by rho*g)"
        _put(f, group + key, val, f"{desc} of {what} force{norm}", unit)


def _state_space(f, ds, d, idx, n, rho):
    from ..hydrodynamics.state_space import realisation_from_database
    real = realisation_from_database(ds)
    T = d["map"].T
    Bs, Cs = real.B @ T.T, T @ real.C                  # (r, n_modes), (n_modes, r)
    r = real.order
    t = ds["time"].values
    p = "/body1/hydro_coeffs/radiation_damping/state_space/"
    A4 = np.zeros((n, n, r, r))
    B4, C4 = np.zeros((n, n, r, 1)), np.zeros((n, n, 1, r))
    for a, i in enumerate(idx):
        for b, j in enumerate(idx):
            A4[i, j], B4[i, j, :, 0], C4[i, j, 0, :] = real.A, Bs[:, b], Cs[a] / rho
    Kss = np.transpose(T @ real.impulse_response(t) @ T.T, (1, 2, 0))
    Kir = np.transpose(T @ ds["irf"].transpose(
        "time", "influenced_dof", "radiating_dof").values @ T.T, (1, 2, 0))
    sst = np.sum((Kir - Kir.mean(axis=2, keepdims=True)) ** 2, axis=2)
    r2 = 1 - np.sum((Kir - Kss) ** 2, axis=2) / np.where(sst > 0, sst, np.inf)
    order = np.zeros((n, n))
    order[np.ix_(idx, idx)] = r
    _put(f, p + "A/all", A4, "State Space A Coefficient", "", compress=True)
    _put(f, p + "B/all", B4, "State Space B Coefficient", "", compress=True)
    _put(f, p + "C/all", C4, "State Space C Coefficient (normalized by rho)", "", compress=True)
    _put(f, p + "D/all", np.zeros((n, n)), "State Space D Coefficient", "")
    _put(f, p + "K/all", _embed(Kss, idx, n, (0, 1)) / rho, "State space impulse response "
         "function (normalized by rho)", "")
    _put(f, p + "it", order, "Order of state space realization", "")
    _put(f, p + "r2t", _embed(r2, idx, n, (0, 1)), "State space curve fitting R**2 value", "")
    _put(f, p + "conv", (order > 0).astype(float), "State space conversion status", "")


def export_bemio(ds, path, case=None) -> Path:
    """Write a BEMIO-style HDF5 file of a database (layout in the module docstring).

    ``case`` (the database's) adds the body's mass properties and the generalised
    mass and stiffness of the elastic modes; the state space is written when the
    database has one (:func:`hydroelastic.hydrodynamics.state_space.ensure_state_space`).
    """
    try:
        import h5py
    except ImportError:
        raise InteropError("a BEMIO HDF5 export needs the h5py package (pip install h5py)"
                           ) from None
    if case is not None:
        from ..case import resolve
        case = resolve(case)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    d = database_in_modes(ds)
    idx = [m - 1 for m in d["modes"]]
    n = max(6, max(d["modes"]))
    rho, g = float(ds.attrs["rho"]), float(ds.attrs["g"])
    w, depth = d["omega"], ds.attrs.get("depth", "inf")
    tmp = path.with_name(f".{path.name}.partial")
    with h5py.File(tmp, "w") as f:
        _text(f, "/bem_data/code", "hydroelastic")
        s = "/simulation_parameters/"
        _put(f, s + "scaled", 0, "", "")
        _put(f, s + "g", g, "Gravitational acceleration", "m/s^2")
        _put(f, s + "rho", rho, "Water density", "kg/m^3")
        _put(f, s + "T", 2 * np.pi / w, "Wave periods", "s")
        _put(f, s + "w", w, "Wave frequencies", "rad/s")
        if str(depth) == "inf":
            _text(f, s + "water_depth", "infinite")
        else:
            _put(f, s + "water_depth", float(depth), "Water depth", "m")
        _put(f, s + "wave_dir", np.degrees(d["headings"]), "Wave direction", "deg")
        _body_properties(f, ds, case, d, idx, n)
        h = "/body1/hydro_coeffs/"
        _put(f, h + "linear_restoring_stiffness", _embed(d["C"], idx, n, (0, 1)) / (rho * g),
             "Hydrostatic stiffness matrix (normalized by rho*g)", "N/m")
        _put(f, h + "added_mass/inf_freq", _embed(d["A_inf"], idx, n, (0, 1)) / rho,
             "Infinite frequency added mass (normalized by rho)", "kg")
        _put(f, h + "added_mass/all", _embed(np.transpose(d["A"], (1, 2, 0)), idx, n, (0, 1))
             / rho, "Added mass (normalized by rho)", "kg")
        _put(f, h + "radiation_damping/all", _embed(np.transpose(d["B"] / w[:, None, None],
                                                                 (1, 2, 0)), idx, n, (0, 1))
             / rho, "Radiation damping (normalized by rho*w)", "N-s/m")
        T = d["map"].T
        K = np.transpose(T @ ds["irf"].transpose(
            "time", "influenced_dof", "radiating_dof").values @ T.T, (1, 2, 0))
        irf = h + "radiation_damping/impulse_response_fun/"
        _put(f, irf + "K", _embed(K, idx, n, (0, 1)) / rho, "Impulse response function "
             "(normalized by rho)", "")
        _put(f, irf + "t", ds["time"].values, "Time vector for the impulse resonse function",
             "s")
        _put(f, irf + "w", w, "Frequencies used to compute the impulse response function "
             f"(piecewise-linear B, power-law tail beyond {w[-1]:.4g} rad/s)", "rad/s")
        for key, grp, what in (("X", "", "excitation"), ("SC", "scattering/", "scattering"),
                               ("FK", "froude-krylov/", "Froude-Krylov")):
            if key in d:
                _excitation(f, h + "excitation/" + grp, what, d[key], rho * g, idx, n)
        r = ds.sizes.get("ss_state", 0)
        if r and n * n * r * r > MAX_SS_VALUES:
            LOG.warning("state space not written to the BEMIO file: BEMIO's per-pair layout "
                        "would hold %d x %d pairs of %d states (%.3g values > %.3g); WEC-Sim "
                        "can use the IRF (impulse_response_fun)", n, n, r, n * n * r * r,
                        MAX_SS_VALUES)
        elif r:
            _state_space(f, ds, d, idx, n, rho)
        else:
            LOG.info("database has no state-space realisation: none in the BEMIO file")
    tmp.replace(path)
    LOG.info("BEMIO file %s: %d dofs (modes %s), %d frequencies", path, n,
             ", ".join(map(str, d["modes"])), w.size)
    return path


def read_bemio(path) -> dict:
    """Every dataset of an HDF5 file: {name: (array, attrs)} (strings decoded)."""
    import h5py
    out = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            v = obj[()]
            if isinstance(v, bytes):
                v = v.decode()
            out["/" + name] = (v, {k: (a.decode() if isinstance(a, bytes) else a)
                                   for k, a in obj.attrs.items()})
    with h5py.File(path, "r") as f:
        f.visititems(visit)
    return out


def finite_depth(value) -> float:
    """``water_depth`` of a BEMIO file as a number (``'infinite'`` -> inf)."""
    return math.inf if isinstance(value, str) else float(np.asarray(value).ravel()[0])

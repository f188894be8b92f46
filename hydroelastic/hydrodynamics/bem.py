"""Capytaine solve of the radiation and diffraction problems of an interface basis.

Generalised modes (docs/conventions.md section 4).  Each interface field phi_i(x) is a
vertical displacement field; on the panel of centre (x_c, y_c, z_c) its dof
vector is (0, 0, phi_i(x_c)).  Capytaine's generalised forces are then

    F_i = - iint_S p (dof_i . n) dS = - iint_S p phi_i(x) n_z dS,

i.e. F_i = int f(x) phi_i(x) dx with f the vertical force per unit length:
the same weighting as the structure's generalised force.  ``added_mass``
and ``radiation_damping`` are indexed (omega, influenced_dof, radiating_dof):
entry (i, j) is the force on influenced dof i due to the motion of
radiating dof j.

Phase convention.  Capytaine works with exp(-i omega t): a complex amplitude
X stands for the real signal Re{X e^{-i omega t}}.  Its incident wave of
unit amplitude, direction beta, has the elevation
eta(x, y) = exp(i k (x cos beta + y sin beta)), so its crest is at the mesh
origin at t = 0.  The project's convention (docs/conventions.md section 2) puts the phase
reference at midship, x_ref = case.length / 2 in the case frame (the middle
of the barge; for a mesh hull Lpp / 2 from the AP, the naval midship
section): eta_mid(t) = Re{A e^{-i omega t}} = A cos(omega t).  The stored
excitation forces (``excitation_force``, ``Froude_Krylov_force``,
``diffraction_force``) are re-referenced to that crest:

    X_mid = X_capytaine * exp(-i k (x_ref cos beta + y_ref sin beta)),   y_ref = 0,

with k the (finite-depth) wave number, so that the time-domain force of a
regular wave of amplitude A is F(t) = Re{A X_mid e^{-i omega t}}, and for
head seas (beta = pi, waves travelling towards -x)
eta(x, t) = A cos(omega t + k (x - x_ref)).

Hydrostatic stiffness of the generalised modes (docs/conventions.md section 3):

    C_ij = rho g iint_WP phi_i phi_j dA = rho g int b(x) phi_i(x) phi_j(x) dx,

with b(x) the waterline breadth of the BEM panel mesh itself, cut exactly
at Gauss points (:func:`hydroelastic.hydrodynamics.hull_geometry.section_cuts`); for the
box barge this is rho g B int phi_i phi_j dx, identical to the structure's C.
(For purely vertical dofs Capytaine's generalised formula
-rho g iint_S phi_i phi_j n_z dS is the same quantity with a one-point rule per panel.)
"""
from __future__ import annotations

import logging
import math
import time
import warnings

import numpy as np
import xarray as xr

LOG = logging.getLogger(__name__)


class BEMError(RuntimeError):
    """A BEM solve failed."""


def generalised_dofs(basis, mesh) -> dict:
    """Panel displacement arrays of the fields of an interface basis.

    Parameters
    ----------
    basis : fmus.structure.basis.InterfaceBasis
        ``basis(x)`` -> (n_dof, len(x)) vertical displacement fields.
    mesh : capytaine mesh
        Hull mesh (faces in the order Capytaine uses for the body).

    Returns
    -------
    dict
        name -> array (nb_faces, 3): (0, 0, phi_i(x_face_centre)).
    """
    xc = np.asarray(mesh.faces_centers)[:, 0]
    phi = basis(xc)
    dofs = {}
    for name, p in zip(basis.names, phi):
        d = np.zeros((xc.size, 3))
        d[:, 2] = p
        dofs[name] = d
    return dofs


def waterplane_breadth(mesh):
    """Callable b(x): exact waterline breadth of a (clipped) Capytaine mesh."""
    from .hull_geometry import _triangles, section_cuts
    full = mesh.merged() if hasattr(mesh, "merged") else mesh
    tri = _triangles(np.asarray(full.vertices, float), np.asarray(full.faces))
    x0, x1 = float(tri[:, :, 0].min()), float(tri[:, :, 0].max())
    eps = 1e-9 * (x1 - x0)

    def b(x):
        x = np.asarray(x, dtype=float)
        inside = (x > x0) & (x < x1)
        out = np.zeros(x.shape)
        out[inside] = np.maximum(section_cuts(tri, np.clip(x[inside], x0 + eps, x1 - eps))[0], 0)
        return out
    return b, (x0, x1)


def hydrostatic_stiffness(basis, mesh, rho: float, g: float, n_intervals: int = 400,
                          order: int = 4) -> np.ndarray:
    """C_ij = rho g int b(x) phi_i phi_j dx with b(x) the waterline breadth of ``mesh``.

    Gauss-Legendre (``order`` points) on ``n_intervals`` uniform intervals
    of the waterline, split at the nodes of a stations basis (hat kinks).
    """
    b, (x0, x1) = waterplane_breadth(mesh)
    edges = np.linspace(x0, x1, n_intervals + 1)
    if basis.x_nodes is not None:
        edges = np.unique(np.concatenate([edges, basis.x_nodes[(basis.x_nodes > x0)
                                                               & (basis.x_nodes < x1)]]))
    gx, gw = np.polynomial.legendre.leggauss(order)
    mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
    xq = (mid[:, None] + half[:, None] * gx).ravel()
    wq = (half[:, None] * gw).ravel()
    phi = basis(xq)
    return rho * g * (phi * (wq * b(xq))) @ phi.T


#: in finite depth the frequencies with k h at least this are solved in deep water (and the
#: omega = inf problem in both): the bottom is invisible there (tanh(6) = 1 - 1.2e-5), and
#: Capytaine's finite-depth Green function is not accurate for a net-volume (heave-like)
#: field of a large hull: the 0.5 m plate's heave added mass at 58.5 m is 2.7 % below
#: deep water at k h = 4-6, 4.4 % at 8.6, 18 % at 15, with a jump near 1.8 rad/s that
#: moves with the Green function's tabulation, and -2.6e8 kg (deep: +4.1e8) at omega = inf
DEEP_ABOVE_KH = 6.0


def solve(hull, basis, omegas, headings, *, rho: float, g: float, depth: float,
          x_ref: float, progress: bool = True, n_jobs: int = 1,
          deep_above_kh: float | None = DEEP_ABOVE_KH):
    """Radiation (every dof) and diffraction (every heading) over a frequency grid, and omega = inf.

    Parameters
    ----------
    hull : hydroelastic.hydrodynamics.mesh.HullMesh
    basis : InterfaceBasis
    omegas : array_like
        Finite wave frequencies (rad/s), > 0.
    headings : sequence of float
        Wave directions (rad; pi = head seas travelling towards -x).
    rho, g, depth : float
        Water density, gravity, depth (math.inf for deep water).
    x_ref : float
        Phase reference (m) of the excitation force (midship).
    progress : bool
        Capytaine's progress bar.
    n_jobs : int
        Capytaine's parallel processes (joblib); 1 = sequential (BLAS uses the cores).
    deep_above_kh : float or None
        In finite depth, solve the frequencies with k h >= this in deep water
        (:data:`DEEP_ABOVE_KH`; None: every frequency in the case's depth).

    Returns
    -------
    ds : xarray.Dataset
        Capytaine's layout (``assemble_dataset``): ``added_mass``,
        ``radiation_damping`` (omega, influenced_dof, radiating_dof),
        ``excitation_force``, ``Froude_Krylov_force``, ``diffraction_force``
        (omega, wave_direction, influenced_dof), complex, re-referenced to midship;
        in finite depth also ``solved_depth`` (omega; m, inf where deep water was used)
        and ``added_mass_inf_deep`` (the omega = inf problem in deep water).
    added_mass_inf : xarray.DataArray
        (influenced_dof, radiating_dof), from the problem at omega = inf (in the case's depth).
    timing : dict
        Wall-clock seconds of the solves.
    """
    import capytaine as cpt
    omegas = np.asarray(omegas, dtype=float)
    if omegas.ndim != 1 or omegas.size == 0 or not np.all(np.isfinite(omegas)) \
            or np.any(omegas <= 0):
        raise ValueError(f"omegas = {omegas} must be a non-empty list of finite frequencies > 0")
    headings = [float(h) for h in headings]
    water_depth = np.inf if math.isinf(depth) else float(depth)
    body = hull.body(generalised_dofs(basis, hull.mesh))
    solver = cpt.BEMSolver()
    common = dict(rho=rho, g=g, water_depth=water_depth)
    depths = {}
    for w in np.sort(omegas):
        d = water_depth
        if math.isfinite(water_depth) and deep_above_kh is not None:
            from ..dispersion import wavenumber
            if wavenumber(w, g, water_depth) * water_depth >= deep_above_kh:
                d = np.inf
        depths[float(w)] = d
    problems = []
    for w in np.sort(omegas):
        kw = dict(common, water_depth=depths[float(w)])
        problems += [cpt.RadiationProblem(body=body, radiating_dof=d, omega=w, **kw)
                     for d in body.dofs]
        problems += [cpt.DiffractionProblem(body=body, wave_direction=h, omega=w, **kw)
                     for h in headings]
    n_faces = hull.nb_faces + hull.nb_lid_faces
    LOG.info("BEM: %d dofs, %d frequencies + inf, %d headings: %d problems on %d panels "
             "(%d hull + %d lid, symmetric %s)", len(body.dofs), omegas.size, len(headings),
             len(problems) + len(body.dofs), n_faces, hull.nb_faces, hull.nb_lid_faces,
             hull.symmetric)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        # Capytaine casts its symbolic infinite frequency to float (harmless ComplexWarning)
        warnings.simplefilter("ignore", np.exceptions.ComplexWarning)
        inf_results = [solver.solve(cpt.RadiationProblem(body=body, radiating_dof=d,
                                                         omega=np.inf, **common),
                                    keep_details=False)
                       for d in body.dofs]
        deep_inf = None
        if math.isfinite(water_depth) and deep_above_kh is not None:
            deep_inf = [solver.solve(cpt.RadiationProblem(body=body, radiating_dof=d,
                                                          omega=np.inf, rho=rho, g=g,
                                                          water_depth=np.inf),
                                     keep_details=False)
                        for d in body.dofs]
    t_inf = time.perf_counter() - t0
    names = list(body.dofs)
    A_inf = np.array([[r.added_mass[i] for r in inf_results] for i in names], dtype=float)
    # The panel-resolution check of Capytaine is replaced by our own log line:
    # the high frequencies only feed the tail of the IRF.
    t1 = time.perf_counter()
    results = solver.solve_all(problems, keep_details=False, progress_bar=progress,
                               n_jobs=n_jobs, _check_wavelength=False)
    t_solve = time.perf_counter() - t1
    failed = [r for r in results if not hasattr(r, "forces") or
              any(not np.isfinite(v) for v in np.atleast_1d(list(r.forces.values())))]
    if failed:
        raise BEMError(f"{len(failed)} of {len(results)} BEM problems failed, first: "
                       f"{failed[0].problem if hasattr(failed[0], 'problem') else failed[0]}")
    wl_min = 8 * float(np.max(hull.mesh.faces_radiuses))
    w_res = math.sqrt(2 * math.pi * g / wl_min)
    if np.any(omegas > w_res):
        LOG.info("frequencies above %.3g rad/s (wavelength < 8 panel radii = %.3g m) are "
                 "under-resolved by the panels; they only feed the IRF's high-frequency part",
                 w_res, wl_min)
    groups = sorted(set(depths.values()))
    if len(groups) == 1:
        ds = cpt.assemble_dataset(results, hydrostatics=False)
    else:                        # finite depth below deep_above_kh, deep water above
        parts = [cpt.assemble_dataset([r for r in results if r.problem.water_depth == d],
                                      hydrostatics=False) for d in groups]
        parts = [p.drop_vars("water_depth", errors="ignore") for p in parts]
        ds = xr.concat(parts, dim="omega", data_vars="minimal", coords="minimal",
                       compat="override", combine_attrs="override").sortby("omega")
        ds.coords["water_depth"] = water_depth
    if math.isfinite(water_depth):
        w_sorted = ds["omega"].values
        ds["solved_depth"] = xr.DataArray([depths[float(w)] for w in w_sorted], dims=("omega",))
        ds["solved_depth"].attrs["long_name"] = (
            f"water depth of the BEM problem (m; inf: deep water, used where k h >= "
            f"{deep_above_kh})")
    # phase reference at midship
    k = ds["wavenumber"]
    beta = ds["wave_direction"]
    shift = np.exp(-1j * k * x_ref * np.cos(beta))
    for var in ("excitation_force", "Froude_Krylov_force", "diffraction_force"):
        ds[var] = ds[var] * shift
        ds[var].attrs["phase_reference"] = (f"wave crest at x = {x_ref} m (midship) at t = 0; "
                                            f"signal Re{{A X exp(-i omega t)}}")
    A_inf_da = xr.DataArray(A_inf, dims=("influenced_dof", "radiating_dof"),
                            coords={"influenced_dof": names, "radiating_dof": names})
    if deep_inf is not None:
        ds["added_mass_inf_deep"] = xr.DataArray(
            np.array([[r.added_mass[i] for r in deep_inf] for i in names], dtype=float),
            dims=("influenced_dof", "radiating_dof"),
            coords={"influenced_dof": names, "radiating_dof": names})
        ds["added_mass_inf_deep"].attrs["long_name"] = (
            "infinite-frequency added mass of the omega = inf problem in deep water")
    timing = {"solve_inf_s": t_inf, "solve_s": t_solve, "total_s": time.perf_counter() - t0}
    LOG.info("BEM done in %.1f s (omega = inf: %.1f s, %d finite frequencies: %.1f s, "
             "%.2f s per frequency)", timing["total_s"], t_inf, omegas.size, t_solve,
             t_solve / omegas.size)
    return ds, A_inf_da, timing

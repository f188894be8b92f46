"""Forward speed by the slender-body corrections of strip theory on 3D zero-speed
coefficients (``operation.speed_model = "slender"``, docs/forward-speed.md).

Salvesen, Tuck and Faltinsen (1970), generalised to vertical mode fields phi_i(x): the
radiation potential of field j at speed is Phi_j = Psi[phi_j] + (U / (i omega)) Psi[phi_j']
(Psi[f] the zero-speed potential of the vertical motion f(x) at the encounter frequency
omega, its body condition - i omega f n_z; the second term gives the m-term - U phi_j' n_z),
and the pressure's U d/dx term is integrated by parts along the hull (Tuck's theorem with
the end and waterline terms left out, as strip theory does):

    F_i = G[phi_i](Phi) - (U / (i omega)) G[phi_i'](Phi),
    G[f](Phi) = - iint i omega rho Phi f n_z dS,

so that with Z_ab = omega^2 A_ab + i omega B_ab the zero-speed coefficients of the fields
and their x-derivatives (one BEM solve of 2 n dofs at rest, at the encounter frequencies)

    F_ij(U) = Z_ij + (U / (i omega)) (Z_ij' - Z_i'j) - (U / (i omega))^2 Z_i'j'.

Rigid heave and pitch (phi = 1, x - x_G: pitch' = heave) give the STF relations
A_35 = A_35^0 + U B_33 / omega^2, B_35 = B_35^0 - U A_33, A_55 = A_55^0 + U^2 A_33 / omega^2
(pitch bow up), which keep the Timman-Newman symmetry A_ij(U) = A_ji(-U).  The diffraction
potential is Capytaine's at speed (the incident wave of wave number k met at omega_e), its
force integrated the same way, F_i^D = G_e[phi_i] - (U / (i omega_e)) G_e[phi_i']; the
Froude-Krylov force is that of the incident pressure i omega rho phi_I (the same at any
speed).
"""
from __future__ import annotations

import logging
import math
import time
import warnings

import numpy as np
import xarray as xr

LOG = logging.getLogger(__name__)


def _augmented_dofs(basis, mesh) -> tuple[dict, list, list]:
    """The fields and their x-derivatives as vertical panel motions: (dofs, names,
    derivative names)."""
    xc = np.asarray(mesh.faces_centers)[:, 0]
    phi, dphi = basis(xc), basis(xc, 1)
    dofs, names, dnames = {}, list(basis.names), [f"{n}'" for n in basis.names]
    for group, vals in ((names, phi), (dnames, dphi)):
        for name, p in zip(group, vals):
            d = np.zeros((xc.size, 3))
            d[:, 2] = p
            dofs[name] = d
    return dofs, names, dnames


def diffraction_potentials(solver, problems) -> list:
    """(problem, panel potential) of diffraction problems at speed, without the potential's
    gradient on the panels that Capytaine's solve adds for its pressure (p = i omega_e rho
    phi + rho U d phi / dx, a matrix of Green-function gradients: 9.5 s of the 22 s of a
    solve of issc_6750teu's 5598 panels): the slender model integrates the potential
    alone (its U d/dx term by parts, module docstring).  The equations of
    ``BEMSolver._solve`` (indirect method): K sigma = the body condition, phi = S sigma,
    the matrices at the encounter wave number (cached by the engine)."""
    out = []
    for pb in problems:
        S, K = solver.engine.build_matrices(
            pb.body.mesh_including_lid, pb.body.mesh_including_lid,
            free_surface=pb.free_surface, water_depth=pb.water_depth,
            wavenumber=pb.encounter_wavenumber, adjoint_double_layer=True,
            diagonal_term_in_double_layer=True)
        sources = solver.engine.linear_solver(K, np.asarray(pb.boundary_condition, complex))
        out.append((pb, np.asarray(S @ sources)))
    return out


def solve(hull, basis, omegas, headings, *, U: float, rho: float, g: float, depth: float,
          x_ref: float, progress: bool = True):
    """The database arrays at forward speed U by the slender-body corrections (module
    docstring): Capytaine's layout as :func:`hydroelastic.hydrodynamics.speed.solve`."""
    import capytaine as cpt
    from capytaine.bem.airy_waves import froude_krylov_force
    from .speed import check_headings, encounter
    from .quality import DatabaseError
    if not math.isinf(depth):
        raise DatabaseError(f"environment.depth = {depth:g} m at forward speed: only deep "
                            f"water is handled at speed (docs/forward-speed.md)")
    check_headings(headings, U)
    omegas = np.sort(np.asarray(omegas, dtype=float))
    dofs, names, dnames = _augmented_dofs(basis, hull.mesh)
    body = hull.body(dofs)
    common = dict(rho=rho, g=g, water_depth=np.inf)
    solver = cpt.BEMSolver()
    t0 = time.perf_counter()
    rad = [cpt.RadiationProblem(body=body, radiating_dof=d, omega=w, **common)
           for w in omegas for d in dofs]
    dif = [cpt.DiffractionProblem(body=body, wave_direction=float(h), omega=w,
                                  forward_speed=float(U), **common)
           for w in omegas for h in headings]
    LOG.info("BEM, slender-body speed model at U = %.4g m/s: %d fields and their "
             "derivatives, %d frequencies, %d headings: %d problems", U, len(names),
             omegas.size, len(headings), len(rad) + len(dif))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", np.exceptions.ComplexWarning)
        res_r = solver.solve_all(rad, keep_details=False, progress_bar=progress,
                                 _check_wavelength=False)
        res_d = diffraction_potentials(solver, dif)
    ds = cpt.assemble_dataset(res_r, hydrostatics=False)
    n = len(names)
    allnames = names + dnames
    Am = ds["added_mass"].sel(influenced_dof=allnames, radiating_dof=allnames).transpose(
        "omega", "influenced_dof", "radiating_dof").values
    Bm = ds["radiation_damping"].sel(influenced_dof=allnames, radiating_dof=allnames
                                     ).transpose("omega", "influenced_dof",
                                                 "radiating_dof").values
    w = ds["omega"].values
    Z = w[:, None, None] ** 2 * Am + 1j * w[:, None, None] * Bm
    s = (U / (1j * w))[:, None, None]
    F = (Z[:, :n, :n] + s * (Z[:, :n, n:] - Z[:, n:, :n]) - s ** 2 * Z[:, n:, n:])
    A = np.real(F) / w[:, None, None] ** 2
    B = np.imag(F) / w[:, None, None]
    heads = [float(h) for h in headings]
    X_D = np.zeros((w.size, len(heads), n), complex)
    X_FK = np.zeros_like(X_D)
    enc = np.zeros((w.size, len(heads)))
    for pb, pot in res_d:
        i, j = int(np.argmin(np.abs(w - pb.omega))), heads.index(float(pb.wave_direction))
        we = float(encounter(pb.omega, pb.wavenumber, U, pb.wave_direction))
        enc[i, j] = we
        pot = pot[body.hull_mask]
        G = body.integrate_pressure(1j * we * rho * pot)
        X_D[i, j] = [G[a] - U / (1j * we) * G[b] for a, b in zip(names, dnames)]
        fk = froude_krylov_force(cpt.DiffractionProblem(
            body=body, wave_direction=pb.wave_direction, omega=pb.omega, **common))
        X_FK[i, j] = [fk[a] for a in names]
    k = ds["wavenumber"].values
    shift = np.exp(-1j * k[:, None] * x_ref * np.cos(np.array(heads))[None, :])[:, :, None]
    coords = {c: ds.coords[c] for c in ("omega", "freq", "period", "wavenumber", "wavelength")
              if c in ds.coords}
    coords.update(influenced_dof=names, radiating_dof=names, wave_direction=heads,
                  g=g, rho=rho, water_depth=np.inf)
    out = xr.Dataset(coords=coords)
    dims3 = ("omega", "influenced_dof", "radiating_dof")
    dimsx = ("omega", "wave_direction", "influenced_dof")
    out["added_mass"] = xr.DataArray(A, dims=dims3)
    out["radiation_damping"] = xr.DataArray(B, dims=dims3)
    for var, X in (("Froude_Krylov_force", X_FK * shift), ("diffraction_force", X_D * shift),
                   ("excitation_force", (X_FK + X_D) * shift)):
        out[var] = xr.DataArray(X, dims=dimsx)
        out[var].attrs["phase_reference"] = (
            f"wave crest at x = {x_ref} m (midship, moving with the ship) at t = 0; signal "
            f"Re{{A X exp(-i omega_e t)}}, X at the wave frequency omega")
    for var in ("added_mass", "radiation_damping"):
        out[var].attrs["frequency"] = "encounter frequency (the omega coordinate)"
    out["encounter_omega"] = xr.DataArray(enc, dims=("omega", "wave_direction"))
    out["encounter_omega"].attrs.update(
        long_name="encounter frequency omega - k U cos(beta) of the wave of frequency omega",
        units="rad/s")
    out.attrs["speed_model"] = "slender"
    dt = time.perf_counter() - t0
    LOG.info("BEM (slender-body speed model) done in %.1f s", dt)
    return out, {"solve_inf_s": 0.0, "solve_s": dt, "total_s": dt}

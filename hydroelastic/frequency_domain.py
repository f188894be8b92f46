"""Frequency-domain reference: the exact steady state of the linear coupled problem.

docs/conventions.md section 5 (exp(-i omega t), Capytaine's convention):

    [-omega^2 (M + A(omega)) - i omega (B(omega) + C_s) + K + C] xi = A_w X(omega)

for the modal or FE structure of a case and its hydrodynamic database, with
the section loads computed from xi exactly as in the time domain.  The
radiation coefficients are taken, by default, as the time-domain model sees
them: A(omega) = A_inf - 1/omega int_0^T K sin, B(omega) = int_0^T K cos over
the memory time T (Ogilvie), so that every co-simulation result has this as
its exact limit as the step shrinks; ``radiation="bem"`` interpolates the BEM
values instead.  The excitation X(omega) is interpolated linearly in omega,
as the Hydro FMU does.

At forward speed U (``case.forward_speed``, docs/forward-speed.md) the ship meets the
wave of frequency omega and heading beta at omega_e = omega - k U cos(beta): the
equation above is solved at omega_e, with A, B of the database at omega_e (its radiation
coefficients are functions of the encounter frequency) including the U-terms
(A = A_inf - C_inf / omega_e^2 - ..., B = B_inf + ...) and X at the wave frequency
omega; the complex amplitudes are those of exp(-i omega_e t), relative to the crest at the
moving midship.
"""
from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .case import resolve
from .structure import structure_from_case


def _matrices(ds, name, *dims):
    return ds[name].transpose(*dims).values


def excitation_interpolant(ds: xr.Dataset, heading: float, kind: str = "linear"):
    """omega -> complex excitation X(omega, heading) per influenced dof, linear in omega
    (as the Hydro FMU), or with ``kind="cubic"`` a cubic spline through the database's
    frequencies (``scipy.interpolate.CubicSpline``, not-a-knot; 3 points: the parabola
    through them): the difference of the two estimates the linear interpolation's error
    (:func:`hydroelastic.studies.checks.check_interpolation`).  The table (and the
    spline) are taken once; the call refuses a frequency outside the database."""
    om = ds["omega"].values
    headings = ds["wave_direction"].values
    k = int(np.argmin(np.abs(np.angle(np.exp(1j * (headings - heading))))))
    if abs(np.angle(np.exp(1j * (headings[k] - heading)))) > 1e-6:
        raise ValueError(f"wave heading {heading:.6g} rad is not in the database "
                         f"(headings {np.round(headings, 6).tolist()} rad)")
    X = ds["excitation_force"].isel(wave_direction=k).transpose("omega", "influenced_dof").values
    order = np.argsort(om)
    om, X = om[order], X[order]
    spline = None
    if kind == "cubic" and om.size >= 3:
        from scipy.interpolate import CubicSpline
        spline = CubicSpline(om, X, axis=0)

    def at(omega: float) -> np.ndarray:
        if not (om.min() - 1e-12 <= omega <= om.max() + 1e-12):
            raise ValueError(f"wave frequency {omega:.6g} rad/s is outside the database "
                             f"range [{om.min():.6g}, {om.max():.6g}] rad/s (no extrapolation)")
        if spline is not None:
            return spline(omega)
        return np.array([np.interp(omega, om, X[:, i].real) + 1j * np.interp(
            omega, om, X[:, i].imag) for i in range(X.shape[1])])
    return at


def interpolate_excitation(ds: xr.Dataset, omega: float, heading: float,
                           kind: str = "linear") -> np.ndarray:
    """Complex excitation X(omega, heading) per influenced dof (:func:`excitation_interpolant`)."""
    return excitation_interpolant(ds, heading, kind)(omega)


def check_speed(case, database) -> None:
    """The database must be of the case's forward speed (one database per speed)."""
    have = float(database.attrs.get("forward_speed", 0.0))
    if not math.isclose(have, case.forward_speed, rel_tol=1e-9, abs_tol=1e-12):
        raise ValueError(f"database of forward speed {have:.6g} m/s for case {case.name} at "
                         f"{case.forward_speed:.6g} m/s: one database per speed "
                         f"(load_database of the case at its speed)")


def _irf_terms(ds: xr.Dataset, memory_time: float | None):
    """(t, K (time, influenced, radiating), A_inf) of a database, up to ``memory_time``."""
    t = ds["time"].values
    K = ds["irf"].transpose("time", "influenced_dof", "radiating_dof").values
    if memory_time is not None:
        sel = t <= memory_time + 1e-9
        t, K = t[sel], K[sel]
    return t, K, _matrices(ds, "added_mass_inf", "influenced_dof", "radiating_dof")


def radiation_coefficients(ds: xr.Dataset, omega: float, radiation: str = "irf",
                           memory_time: float | None = None, irf=None):
    """A(omega) and B(omega) as (influenced, radiating) matrices (``irf``: the
    database's :func:`_irf_terms` for ``memory_time``, taken once for many omega)."""
    if radiation == "irf":
        t, K, A_inf = _irf_terms(ds, memory_time) if irf is None else irf
        # trapezoid weights on the IRF grid
        wt = np.full_like(t, t[1] - t[0])
        wt[0] *= 0.5
        wt[-1] *= 0.5
        s, c = np.sin(omega * t) * wt, np.cos(omega * t) * wt
        A = A_inf - np.einsum("t,tij->ij", s, K) / omega
        B = np.einsum("t,tij->ij", c, K)
        if "radiation_damping_inf" in ds:       # a database at speed: the U-terms
            B = B + _matrices(ds, "radiation_damping_inf", "influenced_dof", "radiating_dof")
            A = A - _matrices(ds, "radiation_stiffness_inf", "influenced_dof",
                              "radiating_dof") / omega ** 2
        return A, B
    if radiation != "bem":
        raise ValueError(f"radiation = {radiation!r}; allowed 'irf', 'bem'")
    om = ds["omega"].values
    if not (om.min() <= omega <= om.max()):
        raise ValueError(f"omega = {omega} rad/s outside the database range "
                         f"[{om.min()}, {om.max()}]")
    A = ds["added_mass"].interp(omega=omega).transpose("influenced_dof", "radiating_dof").values
    B = ds["radiation_damping"].interp(omega=omega).transpose(
        "influenced_dof", "radiating_dof").values
    return A, B


def response(case, structure: str, database: xr.Dataset, omegas, *, heading=math.pi,
             amplitude=None, radiation="irf", memory_time=None, structure_model=None,
             added_mass_on_structure=True, cubic_excitation: bool = False) -> xr.Dataset:
    """Steady harmonic response of the coupled system at each wave frequency.

    Returns an xarray Dataset over ``omega`` with complex amplitudes: ``heave``
    (m, at x_G), ``pitch`` (rad), ``w`` (interface dofs), ``bending_moment`` and
    ``shear_force`` (per ``x_section``), plus ``lambda_over_L``; with
    ``cubic_excitation`` also ``bending_moment_cubic``, the VBM with the excitation
    interpolated by a cubic spline (:func:`interpolate_excitation`).
    """
    case = resolve(case)
    amplitude = case.wave_amplitude if amplitude is None else amplitude
    A_inf = _matrices(database, "added_mass_inf", "influenced_dof", "radiating_dof")
    model = structure_model or structure_from_case(
        case, structure, database.attrs.get("basis_kind"),
        added_mass_inf=A_inf if added_mass_on_structure else None)
    if model.n_dof != A_inf.shape[0]:
        raise ValueError(f"database has {A_inf.shape[0]} dofs, the {structure} structure "
                         f"{model.n_dof}: basis mismatch")
    memory_time = case.memory_time if memory_time is None else memory_time
    omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
    check_speed(case, database)
    n_s = len(model.x_sections)
    out = {k: np.zeros((len(omegas),) + s, complex) for k, s in
           (("heave", ()), ("pitch", ()), ("w", (model.n_dof,)),
            ("bending_moment", (n_s,)), ("shear_force", (n_s,)), ("cubic", (n_s,)))}
    # the IRF transposed once for all frequencies (a copy of ~nt n^2 values each)
    irf = _irf_terms(database, memory_time) if radiation == "irf" else None
    excitation = excitation_interpolant(database, heading)       # (the table once)
    cubic = excitation_interpolant(database, heading, "cubic") if cubic_excitation else None
    for k, om in enumerate(omegas):
        om_e = case.encounter_frequency(om, heading)
        if not om_e > 0:
            raise ValueError(f"wave frequency {om:.6g} rad/s at heading "
                             f"{math.degrees(heading):.6g} deg and {case.forward_speed:.4g} "
                             f"m/s: encounter frequency {om_e:.4g} rad/s <= 0 (following "
                             f"seas: not handled, docs/forward-speed.md)")
        A, B = radiation_coefficients(database, om_e, radiation, memory_time, irf)
        if added_mass_on_structure:
            A = A - A_inf
        X = excitation(om)
        r = model.frequency_response(om_e, amplitude * X, added_mass=A, damping=B)
        rigid = model.rigid_motion(r["q"])
        out["heave"][k], out["pitch"][k] = rigid[0], rigid[1]
        out["w"][k] = r["w"]
        out["bending_moment"][k] = r["M"]
        out["shear_force"][k] = r["V"]
        if cubic is not None:
            out["cubic"][k] = model.frequency_response(om_e, amplitude * cubic(om),
                                                       added_mass=A, damping=B)["M"]
    from .dispersion import wavelength_from_frequency
    lol = [wavelength_from_frequency(om, case.g, case.depth) / case.length for om in omegas]
    ds = xr.Dataset(
        {"heave": ("omega", out["heave"]), "pitch": ("omega", out["pitch"]),
         "w": (("omega", "dof"), out["w"]),
         "bending_moment": (("omega", "x_section"), out["bending_moment"]),
         "shear_force": (("omega", "x_section"), out["shear_force"]),
         "lambda_over_L": ("omega", np.array(lol)),
         "encounter_omega": ("omega", np.array([case.encounter_frequency(om, heading)
                                                for om in omegas])),
         **({"bending_moment_cubic": (("omega", "x_section"), out["cubic"])}
            if cubic_excitation else {})},
        coords={"omega": omegas, "x_section": np.asarray(model.x_sections)},
        attrs=dict(case=case.name, structure=structure, wave_amplitude=amplitude,
                   heading=heading, radiation=radiation, memory_time=memory_time,
                   forward_speed=float(case.forward_speed),
                   convention="complex amplitudes, exp(-i omega t), wave crest at midship"))
    return ds


#: the convention of every complex amplitude the API returns (docs/conventions.md section 2)
API_CONVENTION = ("y(t) = Re(Y exp(+i omega t)) = |Y| cos(omega t + phase), phase = arg Y, "
                  "eta_midship = A cos(omega t)")


def reference_dataset(case, structure: str, database: xr.Dataset, omegas, *,
                      x_deflection=None, x_sections=None, amplitude=None,
                      **options) -> xr.Dataset:
    """The frequency-domain reference as an engineer plots it (``hydroelastic.reference``).

    The solve of :func:`response` (exp(-i omega t) internally) turned into the API's and
    the files' convention (docs/conventions.md section 2): Y = conj(X), so that
    y(t) = Re(Y e^{+i omega t}) = |Y| cos(omega t + phase) with phase = arg Y, the
    ``*_phase`` columns of every file (positive leads the crest at midship).

    Parameters
    ----------
    case, structure, database
        As :func:`response`.
    omegas : sequence of float
        Wave frequencies (rad/s), any order; the Dataset holds them ascending.
    x_deflection : sequence of float, optional
        Points (m) of the deflection besides the output sections
        (:func:`hydroelastic.results.deflection_points`); the deflection may be asked at
        any number of points (a matrix product per frequency).
    x_sections : sequence of float, optional
        Points (m, inside the hull) of the section loads instead of the case's output
        sections: the frequency domain gives them exactly at any x (the distributions
        along the hull draw it on :func:`hydroelastic.results.deflection_line_x`).
    amplitude : float, optional
        Wave amplitude A (m), default the case's.

    Returns
    -------
    xarray.Dataset
        Coordinates ``omega`` (rad/s, ascending), ``lambda_over_L`` (on omega), ``dof``
        (the interface dofs' names), ``x`` (m, output sections), ``x_over_L``,
        ``x_deflection`` (m); complex ``heave`` (m), ``pitch`` (rad), ``w`` (omega, dof),
        ``bending_moment`` (N m), ``shear_force`` (N) on x, ``deflection`` (m, total:
        rigid motion included) and ``elastic_deflection`` (m, the girder's: minus the
        rigid line, :mod:`hydroelastic.loads.deflection`) on x_deflection, each with
        ``<name>_amplitude`` and ``<name>_phase`` (degree).
    """
    from .case import basis_of
    from .loads.deflection import girder_deflection
    from .results import deflection, deflection_points, provenance
    import dataclasses
    case = resolve(case)
    if amplitude is not None and not (isinstance(amplitude, (int, float, np.floating)) and
                                      not isinstance(amplitude, bool) and
                                      math.isfinite(amplitude) and amplitude > 0):
        raise ValueError(f"amplitude = {amplitude!r}; allowed: one number > 0 m")
    omegas = np.sort(np.atleast_1d(np.asarray(omegas, dtype=float)))
    if x_sections is not None:
        xs = np.asarray(x_sections, float).ravel()
        if not (xs.size and np.all(np.isfinite(xs)) and xs.min() >= case.x_aft
                and xs.max() <= case.x_fore):
            raise ValueError(f"x_sections: {xs.size} points; allowed: finite x inside the "
                             f"hull [{case.x_aft:g}, {case.x_fore:g}] m")
        case = dataclasses.replace(case, x_sections=tuple(float(v) for v in xs))
    fd = response(case, structure, database, omegas, amplitude=amplitude, **options)
    basis = database.attrs.get("basis_kind") or basis_of(structure)
    xw = np.asarray(deflection_points(case) if x_deflection is None else
                    deflection_points(case, x_deflection), float)
    W = np.conj(fd["w"].values)
    total = deflection(W, case, basis, xw)
    heave, pitch = np.conj(fd["heave"].values), np.conj(fd["pitch"].values)
    elastic = girder_deflection(total, heave, pitch, case, "elastic", xw)
    xs = np.asarray(case.x_sections, float)
    names = [str(d) for d in database["radiating_dof"].values] \
        if "radiating_dof" in database else [f"dof_{i + 1}" for i in range(W.shape[1])]
    values = {
        "heave": ("omega", heave, "m", "heave at the centre of gravity (up +)"),
        "pitch": ("omega", pitch, "rad", "pitch (bow up +)"),
        "bending_moment": (("omega", "x"), np.conj(fd["bending_moment"].values), "N m",
                           "vertical bending moment (sagging positive)"),
        "shear_force": (("omega", "x"), np.conj(fd["shear_force"].values), "N",
                        "vertical shear force"),
        "deflection": (("omega", "x_deflection"), total, "m",
                       "total deflection of the beam axis (rigid motion included, up +)"),
        "elastic_deflection": (("omega", "x_deflection"), elastic, "m",
                               "elastic (girder) deflection: total minus the rigid line "
                               "heave + pitch (x - x_G)"),
    }
    data = {"w": (("omega", "dof"), W, dict(units="1", long_name="complex amplitudes of the "
                                                                  "interface dofs (m, rad, m...)"))}
    for name, (dims, v, units, long) in values.items():
        data[name] = (dims, v, dict(units=units, long_name=f"complex amplitude of the {long}"))
        data[f"{name}_amplitude"] = (dims, np.abs(v), dict(units=units, long_name=long))
        data[f"{name}_phase"] = (dims, np.degrees(np.angle(v)), dict(
            units="degree", long_name=f"phase of the {long.split(' (')[0]} relative to the "
                                      f"wave crest at midship"))
    out = xr.Dataset(data, coords={
        "omega": ("omega", omegas, dict(units="rad/s", long_name="wave frequency")),
        "lambda_over_L": ("omega", np.round(fd["lambda_over_L"].values, 12),
                          dict(units="1", long_name="wave length / L")),
        "encounter_omega": ("omega", fd["encounter_omega"].values,
                            dict(units="rad/s", long_name="encounter frequency")),
        "dof": ("dof", names, dict(long_name="interface dof")),
        "x": ("x", xs, dict(units="m", long_name="x of the output section")),
        "x_over_L": ("x", np.round(xs / case.length, 9), dict(units="1")),
        "x_deflection": ("x_deflection", xw, dict(units="m", long_name="x of the deflection")),
        "x_deflection_over_L": ("x_deflection", np.round(xw / case.length, 9),
                                dict(units="1"))})
    out.attrs.update(provenance(case))
    out.attrs.update(title=f"{case.name}: frequency-domain reference ({structure} structure)",
                     structure=structure, wave_amplitude=float(fd.attrs["wave_amplitude"]),
                     heading=float(fd.attrs["heading"]), radiation=fd.attrs["radiation"],
                     convention=API_CONVENTION)
    return out

"""The estimate of the excitation's interpolation error (hydroelastic.studies.checks.
check_interpolation; docs/hydro.md "Excitation interpolation").

- closed form: a phasor X = exp(-i omega tau) interpolated linearly between two
  frequencies d_omega apart has the length cos(tau d_omega / 2) at the midpoint; the
  cubic spline is within 1 % of that loss of the exact value, so their difference
  estimates the loss;
- issc_6750teu's coarse database (0.107 rad/s apart): the VBM estimate at lambda = L
  against the 3.8 % measured by a database solved at that wave frequency
  (docs/nonlinear-loads.md), and the warning naming it.
"""
import logging
import math

import numpy as np
import pytest
import xarray as xr

from hydroelastic.frequency_domain import interpolate_excitation


def _phasor_database(tau, omegas):
    X = np.exp(-1j * np.asarray(omegas) * tau)[:, None, None] * np.array([1.0, 2.0])
    return xr.Dataset({"excitation_force": (("omega", "wave_direction", "influenced_dof"), X)},
                      coords={"omega": omegas, "wave_direction": [math.pi],
                              "influenced_dof": ["a", "b"]})


def test_linear_interpolation_of_a_rotating_phasor_loses_its_chord():
    tau, dw = 19.0, 0.022                   # paper_barge's phase rate, its grid
    om = 0.5 + dw * np.arange(12)
    ds = _phasor_database(tau, om)
    mid = om[5] + dw / 2
    lin = interpolate_excitation(ds, mid, math.pi)
    cub = interpolate_excitation(ds, mid, math.pi, kind="cubic")
    exact = np.exp(-1j * mid * tau) * np.array([1.0, 2.0])
    loss = 1 - math.cos(tau * dw / 2)
    assert np.abs(lin) / np.array([1.0, 2.0]) == pytest.approx(1 - loss, rel=1e-12)
    assert np.abs(cub - exact).max() / 2 < 0.01 * loss
    assert np.abs(cub - lin).max() / 2 == pytest.approx(loss, rel=0.05)


def test_the_coarse_issc_database_is_warned_at_its_measured_error(caplog):
    from hydroelastic.case import resolve
    from hydroelastic.frequency_domain import response
    from hydroelastic.hydrodynamics.database import load_database
    from hydroelastic.studies.checks import check_interpolation
    case = resolve("issc_6750teu")
    db = load_database(case, "modal", coarse=True, build=False)
    fd = response(case, "modal", db, [case.wave_frequency(1.0)], cubic_excitation=True)
    with caplog.at_level(logging.WARNING):
        est, omega = check_interpolation(case, fd, db)
    assert 0.038 / 1.5 < est < 0.038 * 1.5          # measured: 3.8 % (solved at omega)
    assert "interpolated linearly" in caplog.text and "3.8%" in caplog.text
    fine = response(case, "modal", db, [float(db.omega.values[5])], cubic_excitation=True)
    assert check_interpolation(case, fine, db)[0] < 1e-9    # on a database frequency

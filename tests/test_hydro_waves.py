"""Waves and excitation forces (fmus.hydro.waves), phase conventions."""
import math

import numpy as np
import pytest

from hydroelastic.hydrodynamics.database import coefficients
from scipy.signal import welch

from hydroelastic.case import resolve
from hydroelastic.hydrodynamics.database import load_database
from fmus.hydro.waves import (ExcitationForce, WaveError, irregular_wave, jonswap,
                              regular_wave)


@pytest.fixture(scope="module")
def modal(tmp_path_factory):
    return load_database("paper_barge", "modal", build=False,
                         cache_dir=tmp_path_factory.mktemp("cache"))


def interp_X(ds, var, w, i):
    om = ds["omega"].values
    X = ds[var].isel(wave_direction=0).values[:, i]
    return np.interp(w, om, X.real) + 1j * np.interp(w, om, X.imag)


def test_regular_excitation_equals_formula(modal):
    """Acceptance: F_exc = Re{A X e^{-i w t}} within 0.1 % over a period."""
    A, w = 2.5, 0.7
    wave = regular_wave(A, w)
    exc = ExcitationForce(coefficients(modal), wave)
    t = np.linspace(0, 2 * math.pi / w, 400)
    F = exc(t)
    for i in range(exc.n_dof):
        X = interp_X(modal, "excitation_force", w, i)
        ref = np.real(A * X * np.exp(-1j * w * t))
        assert np.max(np.abs(F[:, i] - ref)) <= 1e-3 * np.max(np.abs(ref))
    assert np.allclose(wave.elevation(t), A * np.cos(w * t))


def test_phase_convention_heave_head_seas(modal):
    """FK heave in phase with eta at midship (0 deg); total ~11 deg off (lambda/L = 3)."""
    case = resolve("paper_barge")
    w = case.wave_frequency(3.0)
    FK = interp_X(modal, "Froude_Krylov_force", w, 0)
    X = interp_X(modal, "excitation_force", w, 0)
    assert abs(math.degrees(np.angle(FK))) < 0.5           # measured 0.0 deg
    # measured -10.8 deg: F = |X| cos(w t + 10.8 deg), the force leads the crest
    assert 8 < abs(math.degrees(np.angle(X))) < 14
    assert FK.real > 0                                       # upward force under the crest
    # pitch (bow up positive): the crest moves aft, the bow falls into the trough
    FKp = interp_X(modal, "Froude_Krylov_force", w, 1)
    assert math.degrees(np.angle(FKp)) == pytest.approx(-90.0, abs=0.5)
    # time domain: the FK heave force peaks with the crest at midship (t = 0 mod T),
    # the total force arg(X) / omega = -0.70 s before it
    P = 2 * math.pi / w
    t = np.linspace(0.0, P, 4001)
    exc = ExcitationForce(coefficients(modal), regular_wave(1.0, w))
    t_peak = t[np.argmax(exc(t)[:, 0])]
    assert abs(t_peak - (np.angle(X) / w) % P) < 2 * (t[1] - t[0])
    assert t_peak == pytest.approx(P - 0.70, abs=0.02)


def test_zero_frequency_limit_of_heave_excitation(modal):
    case = resolve("paper_barge")
    kwp = case.rho * case.g * case.length * case.breadth
    FK0 = modal["Froude_Krylov_force"].isel(omega=0, wave_direction=0).values[0]
    assert abs(FK0) == pytest.approx(kwp, rel=5e-3)          # measured -0.17 %


def test_irregular_wave_statistics_and_seed():
    """Acceptance: 3-h record Hs within 3 %, peak at Tp within one bin; seeds."""
    hs, tp, T = 4.0, 10.0, 3 * 3600.0
    wave = irregular_wave(hs, tp, duration=T, seed=7, gamma=3.3)
    dt = 0.5
    t = np.arange(0, T, dt)
    eta = wave.elevation(t)
    # measured +0.8 % (seed 7); over seeds 0-5: -2.7 % ... +0.4 %, std 1.1 %: the
    # sampling variability of a 3-h record; the components hold Hs = 3.980 m (the
    # default range 0.5-3 omega_p leaves out 1 % of the energy)
    assert 4 * np.std(eta) == pytest.approx(hs, rel=0.03)
    # Welch estimate with 256-s segments (84 averages): bin 0.0039 Hz = 4 % of 1/Tp
    f, S = welch(eta, fs=1 / dt, nperseg=512)
    fp = f[np.argmax(S)]
    assert abs(fp - 1 / tp) <= f[1] - f[0]
    again = irregular_wave(hs, tp, duration=T, seed=7, gamma=3.3)
    assert np.array_equal(again.elevation(t[:2000]), eta[:2000])
    other = irregular_wave(hs, tp, duration=T, seed=8, gamma=3.3)
    assert not np.allclose(other.elevation(t[:2000]), eta[:2000])
    # frequency resolution of the run, no repetition period shorter than it
    assert wave.info["d_omega"] <= 2 * math.pi / T * (1 + 1e-12)
    assert np.all(np.diff(wave.omegas) > 0)


def test_jonswap_normalisation():
    w = np.linspace(0.05, 8, 40001)
    for g in (1.0, 3.3, 7.0):
        m0 = np.trapezoid(jonswap(w, 3.0, 9.0, g), w)
        assert 4 * math.sqrt(m0) == pytest.approx(3.0, rel=1e-4)
    # DNV's A_gamma = 1 - 0.287 ln(gamma) is the same within 1 %
    x = np.linspace(0.05, 8, 40001)
    pm = 5 / 16 * 9.0 * (2 * np.pi / 9) ** 4 * x ** -5.0 * np.exp(-1.25 * (2 * np.pi / 9 / x) ** 4)
    assert np.allclose(jonswap(x, 3.0, 9.0, 1.0), pm, rtol=1e-4, atol=1e-12)


def test_ramp_is_half_cosine():
    wave = regular_wave(1.0, 1.0, ramp_time=10.0)
    assert wave.elevation(0.0) == 0.0
    assert wave.elevation(5.0) == pytest.approx(0.5 * math.cos(5.0))
    assert wave.elevation(12.0) == pytest.approx(math.cos(12.0))


def test_bad_wave_inputs(modal):
    w_max = float(modal["omega"].values.max())
    with pytest.raises(WaveError, match=rf"wave frequency 3 rad/s .*outside the database range "
                                        rf"0.05-{w_max:.6g} rad/s"):
        ExcitationForce(coefficients(modal), regular_wave(1.0, 3.0))
    with pytest.raises(WaveError, match="outside the database range"):
        ExcitationForce(coefficients(modal), regular_wave(1.0, 0.01))
    with pytest.raises(WaveError, match="heading"):
        ExcitationForce(coefficients(modal), regular_wave(1.0, 0.5, heading=0.0))
    with pytest.raises(WaveError, match="wave_frequency"):
        regular_wave(1.0, -0.5)
    with pytest.raises(WaveError, match="outside the database range"):
        ExcitationForce(coefficients(modal), irregular_wave(3.0, 6.0, duration=600, seed=1))

"""State-space radiation (fmus/hydro/state_space.py) against the IRF convolution."""
import math

import numpy as np
import pytest

from hydroelastic.hydrodynamics.database import coefficients

from fmus.hydro.radiation import HydroModel, RadiationMemory
from fmus.hydro.state_space import Realisation, StateSpaceError, StateSpaceRadiation, realise
from hydroelastic.hydrodynamics.state_space import ensure_state_space


@pytest.fixture(scope="module")
def modal_db(shipped_databases):
    ds = shipped_databases["modal"]
    ensure_state_space(ds)
    return ds


def test_realisation_is_stable_and_stored(modal_db, shipped_databases):
    for ds in (modal_db, ensure_state_space(shipped_databases["stations"])):
        A = ds["ss_A"].values
        assert A.shape[0] == ds.attrs["ss_order"] > 0
        poles = np.linalg.eigvals(A)
        assert np.max(poles.real) < 0
        assert ds["ss_B"].dims == ("ss_state", "radiating_dof")
        assert ds["ss_C"].dims == ("influenced_dof", "ss_state")
        print(f"\n{ds.attrs['basis_kind']}: order {ds.attrs['ss_order']}, frequency error "
              f"{ds.attrs['ss_error_frequency']:.2e}, time error {ds.attrs['ss_error_time']:.2e}, "
              f"max Re(pole) {np.max(poles.real):.2e} 1/s")
    assert modal_db.attrs["ss_error_frequency"] <= 1e-3


def test_unstable_model_is_refused():
    with pytest.raises(StateSpaceError, match="not stable"):
        StateSpaceRadiation(np.array([[0.1]]), np.ones((1, 1)), np.ones((1, 1)))


def test_realise_recovers_a_known_system():
    t = np.arange(0, 60.0001, 0.05)
    K = np.zeros((t.size, 2, 2))
    K[:, 0, 0] = 3 * np.exp(-0.3 * t) * np.cos(1.1 * t) + np.exp(-0.8 * t)
    K[:, 1, 1] = 2 * np.exp(-0.2 * t) * np.cos(0.7 * t + 0.3)
    K[:, 0, 1] = K[:, 1, 0] = 0.5 * np.exp(-0.3 * t) * np.sin(1.1 * t)
    r = realise(t, K, tol=1e-3, omega_max=3.0)
    assert r.order <= 12        # exact order 5
    assert np.max(r.poles().real) < 0
    # the reference transform is that of the piecewise-linear IRF: O((omega dt)^2) off
    assert r.info["error_frequency"] <= 1e-3
    assert np.max(np.abs(r.impulse_response(t) - K)) < 1e-3 * np.max(np.abs(K))


@pytest.mark.parametrize("omega", [0.4, 0.8, 1.2])
def test_harmonic_force_matches_convolution(modal_db, omega):
    """Heave + pitch + first elastic mode driven harmonically: steady memory force."""
    dt = 0.1
    n = modal_db.sizes["radiating_dof"]
    conv = RadiationMemory.from_coefficients(coefficients(modal_db))
    ss = StateSpaceRadiation.from_coefficients(coefficients(modal_db))
    amp = np.zeros(n)
    amp[:3] = [1.0, 0.02, 0.05]
    steps = int(300 / dt)
    Fc, Fs = [], []
    for k in range(steps):
        # step mean of v = amp cos(omega t)
        v = amp * (math.sin(omega * (k + 1) * dt) - math.sin(omega * k * dt)) / (omega * dt)
        Fc.append(conv.step(v, dt))
        Fs.append(ss.step(v, dt))
    Fc, Fs = np.array(Fc)[-int(60 / dt):], np.array(Fs)[-int(60 / dt):]
    for i in range(3):
        scale = np.max(np.abs(Fc[:, i]))
        err = np.max(np.abs(Fs[:, i] - Fc[:, i])) / scale
        print(f"\nomega {omega}: dof {i}: max |F_ss - F_conv| / max |F_conv| = {err:.2e}")
        assert err < 5e-3


def test_state_round_trip_and_hydro_model(modal_db):
    from fmus.hydro.waves import regular_wave
    m = HydroModel(coefficients(modal_db), regular_wave(1.0, 0.6, ramp_time=10.0), radiation="state_space")
    v = np.linspace(0.1, 0.2, m.n)
    for _ in range(5):
        m.step(v, 0.2)
    s = m.get_state()
    a = m.step(v, 0.2)["F"]
    m.set_state(s)
    b = m.step(v, 0.2)["F"]
    assert np.array_equal(a, b)
    with pytest.raises(ValueError, match="radiation"):
        HydroModel(coefficients(modal_db), radiation="fft")


def test_rao_state_space_matches_convolution():
    """Co-simulation through the FMUs, midship VBM, paper_barge modal."""
    from hydroelastic.case import resolve
    from hydroelastic.studies.prepare import prepare
    from hydroelastic.studies.runs import wave_run
    case = resolve("paper_barge")
    mid = list(case.x_sections).index(case.length / 2)
    p = prepare(case, "modal")
    for lol in (0.5, 1.0, 2.0):
        rc = wave_run(case, "modal", lol, prepared=p)
        rs = wave_run(case, "modal", lol, prepared=p, hydro_parameters={"radiation_model": 1})
        d = rs.amplitudes["M"][mid] / rc.amplitudes["M"][mid] - 1
        print(f"\nlambda/L {lol}: midship VBM state space / convolution - 1 = {d:+.2e}")
        assert abs(d) < 5e-3

"""Impulse response functions and Ogilvie's relations (hydroelastic.hydrodynamics.irf)."""
import numpy as np
import pytest
from scipy.integrate import quad

from hydroelastic.hydrodynamics import irf
from hydroelastic.hydrodynamics.database import load_database


@pytest.fixture(scope="module")
def modal(tmp_path_factory):
    return load_database("paper_barge", "modal", build=False,
                         cache_dir=tmp_path_factory.mktemp("cache"))


@pytest.fixture(scope="module")
def stations(tmp_path_factory):
    return load_database("paper_barge", "stations", build=False,
                         cache_dir=tmp_path_factory.mktemp("cache"))


def test_trig_weights_exact_for_piecewise_linear():
    x = np.array([0.0, 0.3, 1.0, 1.7, 3.0])
    y = np.array([0.0, 2.0, -1.0, 0.5, 0.2])
    t = np.array([0.0, 1e-4, 0.7, 5.0, 40.0])
    f = lambda s: np.interp(s, x, y)
    for kind, fn in (("cos", np.cos), ("sin", np.sin)):
        W = irf.trig_weights(x, t, kind)
        for k, tk in enumerate(t):
            ref = sum(quad(lambda s: f(s) * fn(tk * s), a, b, limit=200, epsabs=1e-13)[0]
                      for a, b in zip(x[:-1], x[1:]))
            assert W[k] @ y == pytest.approx(ref, abs=1e-10)


@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
def test_power_tail_matches_quadrature():
    a = 2.0
    for n in (2, 3, 4, 6, 8):
        for t in (0.0, 0.3, 0.49, 0.51, 2.0, 25.0, 120.0):
            if t == 0:
                ref = a ** (1 - n) / (n - 1)
            else:
                ref = quad(lambda w: w ** -n, a, np.inf, weight="cos", wvar=t, epsabs=1e-14,
                           limlst=200)[0]
            scale = a ** (1 - n) / (n - 1)
            assert irf.power_tail_cosine(a, n, t)[0] == pytest.approx(ref, abs=1e-10 * scale)


def test_impulse_response_of_known_pair():
    # B = w^2 exp(-w^2): K = (2/pi) int B cos = (sqrt(pi)/4)(2/pi)(1 - t^2/2) exp(-t^2/4)
    w = np.linspace(0.02, 6.0, 600)
    B = w ** 2 * np.exp(-w ** 2)
    t = np.linspace(0, 20, 201)
    K, _ = irf.impulse_response(w, B, t, tail="none")
    ref = 2 / np.pi * np.sqrt(np.pi) / 4 * (1 - t ** 2 / 2) * np.exp(-t ** 2 / 4)
    assert np.max(np.abs(K - ref)) < 1e-4 * np.max(np.abs(ref))


def test_ogilvie_rebuild_paper_barge_modal_within_2_percent(modal):
    """Acceptance: A and B rebuilt from K(t) and A_inf within 2 % over 0.25-0.9 rad/s."""
    err = irf.ogilvie_check(modal, (0.25, 0.9), store=False)
    # measured: added mass 0.51 %, damping 0.61 % (T = 120 s)
    assert err["added_mass"] < 0.02
    assert err["damping"] < 0.02
    assert err["memory_time"] == pytest.approx(120.0)
    assert modal.attrs["ogilvie_error_added_mass"] == pytest.approx(err["added_mass"], rel=1e-6)
    assert modal.attrs["ogilvie_error_damping"] == pytest.approx(err["damping"], rel=1e-6)


def test_ogilvie_rebuild_paper_barge_stations(stations):
    err = irf.ogilvie_check(stations, (0.25, 0.9), store=False)
    # measured: added mass 1.05 %, damping 0.31 %
    assert err["added_mass"] < 0.02 and err["damping"] < 0.02


def test_memory_time_convergence_of_rebuild(modal):
    e30 = irf.ogilvie_check(modal, memory_time=30.0, store=False)
    e120 = irf.ogilvie_check(modal, memory_time=120.0, store=False)
    assert e30["damping"] > 5 * e120["damping"]      # 5.3 % vs 0.61 %


def test_irf_index_order_and_symmetry(modal):
    K = modal["irf"]
    assert K.dims == ("time", "influenced_dof", "radiating_dof")
    assert "influenced_dof i" in K.attrs["index_order"]
    Kv = K.values
    assert np.max(np.abs(Kv - Kv.transpose(0, 2, 1))) < 1e-3 * np.max(np.abs(Kv))


def test_memory_time_longer_than_irf_is_an_error(modal):
    with pytest.raises(ValueError, match="exceeds the IRF length"):
        irf.ogilvie_check(modal, memory_time=500.0, store=False)

"""Radiation memory convolution and the hydro model (fmus.hydro.radiation)."""
import math

import numpy as np
import pytest

from hydroelastic.hydrodynamics.database import coefficients

from hydroelastic.case import resolve
from hydroelastic.hydrodynamics.database import load_database
from hydroelastic.hydrodynamics.irf import ogilvie
from fmus.hydro.radiation import HydroModel, RadiationError, RadiationMemory
from fmus.hydro.waves import ExcitationForce, regular_wave


@pytest.fixture(scope="module")
def modal(tmp_path_factory):
    return load_database("paper_barge", "modal", build=False,
                         cache_dir=tmp_path_factory.mktemp("cache"))


def steady_memory_force(ds, iw, j, dt, hold="mean"):
    """Drive dof j with v = cos(w t) (held per step), return (t, F) over the last period."""
    w = float(ds["omega"].values[iw])
    rm = RadiationMemory.from_coefficients(coefficients(ds))
    P = 2 * math.pi / w
    n_steps = int(math.ceil((rm.memory_time + 1.5 * P) / dt))
    F = np.zeros((n_steps, rm.n))
    t = dt * np.arange(1, n_steps + 1)
    v = np.zeros(rm.n)
    for k in range(n_steps):
        t1, t0 = t[k], t[k] - dt
        v[j] = ((math.sin(w * t1) - math.sin(w * t0)) / (w * dt) if hold == "mean"
                else math.cos(w * t1))
        F[k] = rm.step(v, dt)
    sel = t > t[-1] - P
    return w, t[sel], F[sel]


def rel_err(F, Fref):
    return np.max(np.abs(F - Fref)) / np.max(np.abs(Fref))


@pytest.mark.parametrize("lol", [3.0, 2.0, 1.0])
@pytest.mark.parametrize("j", [0, 1])
@pytest.mark.parametrize("dt_factor", [1, 2])
def test_harmonic_memory_force_matches_frequency_domain(modal, lol, j, dt_factor):
    """Acceptance: steady F_mem within 1 % of -(A - A_inf) a - B v (heave, pitch).

    At wave frequencies lambda/L = 3, 2, 1 (grid points nearest), with the IRF step
    (0.05 s) and twice it.  Measured max error over the period, relative to the
    force amplitude, dt = 0.05 s: heave 0.24 / 0.41 / 0.75 %, pitch 0.46 / 0.28 /
    0.58 % (dt = 0.1 s: 0.23 / 0.40 / 0.74 %, 0.45 / 0.26 / 0.56 %; at lambda/L = 0.5:
    1.3 % and 1.1 %).  The remainder is the BEM's own Kramers-Kronig inconsistency,
    not the convolution (see the next test: 0.02 / 0.07 / 0.12 % for dt = 0.05 /
    0.1 / 0.13 s).
    """
    case = resolve("paper_barge")
    om = modal["omega"].values
    iw = int(np.argmin(np.abs(om - case.wave_frequency(lol))))
    dt = dt_factor * modal.attrs["irf_dt"]
    w, t, F = steady_memory_force(modal, iw, j, dt)
    A = modal["added_mass"].values[iw]
    B = modal["radiation_damping"].values[iw]
    Ainf = modal["added_mass_inf"].values
    v, a = np.cos(w * t), -w * np.sin(w * t)
    Fref = -np.outer(a, A[:, j] - Ainf[:, j]) - np.outer(v, B[:, j])
    assert rel_err(F, Fref) < 0.01


@pytest.mark.parametrize("dt", [0.05, 0.1, 0.13])
def test_convolution_is_exact_transform_of_the_irf(modal, dt):
    """The memory force equals the IRF's own frequency response (any step, all dofs)."""
    om = modal["omega"].values
    iw = int(np.argmin(np.abs(om - 0.6)))
    t_irf = modal["time"].values
    K = modal["irf"].values
    Ainf = modal["added_mass_inf"].values
    for j in (0, 4, 7):
        w, t, F = steady_memory_force(modal, iw, j, dt)
        Ar, Br = ogilvie(t_irf, K, Ainf, [w])
        v, a = np.cos(w * t), -w * np.sin(w * t)
        Fref = -np.outer(a, Ar[0][:, j] - Ainf[:, j]) - np.outer(v, Br[0][:, j])
        # zero-order hold of the step-mean velocity: O((w dt)^2) ~ 1e-4
        assert rel_err(F, Fref) < 2e-3


def test_end_of_step_hold_is_first_order(modal):
    om = modal["omega"].values
    iw = int(np.argmin(np.abs(om - 0.6)))
    w, t, F_mean = steady_memory_force(modal, iw, 0, 0.2, "mean")
    _, _, F_end = steady_memory_force(modal, iw, 0, 0.2, "end")
    shift = rel_err(F_end, F_mean)
    assert shift == pytest.approx(w * 0.2 / 2, rel=0.2)    # a dt/2 time shift


def test_variable_steps_equal_constant_steps(modal):
    rng = np.random.default_rng(1)
    rm1 = RadiationMemory.from_coefficients(coefficients(modal), 30.0)
    rm2 = RadiationMemory.from_coefficients(coefficients(modal), 30.0)
    v = rng.normal(size=(400, rm1.n))
    for k in range(400):
        f1 = rm1.step(v[k], 0.1)
        rm2.step(v[k], 0.05)
        f2 = rm2.step(v[k], 0.05)          # same history, split in two
    assert np.allclose(f1, f2, rtol=1e-10, atol=1e-6 * np.abs(f1).max())
    rm3 = RadiationMemory.from_coefficients(coefficients(modal), 30.0)
    for k in range(400):                   # irregular steps of the same velocity
        f3 = rm3.step(v[k], 0.03)
        f3 = rm3.step(v[k], 0.07)
    assert np.allclose(f1, f3, rtol=1e-10, atol=1e-6 * np.abs(f1).max())


def test_state_save_restore_is_a_deep_copy(modal):
    rm = RadiationMemory.from_coefficients(coefficients(modal), 20.0)
    rng = np.random.default_rng(2)
    for _ in range(100):
        rm.step(rng.normal(size=rm.n), 0.05)
    s = rm.get_state()
    f_a = rm.step(np.ones(rm.n), 0.05)
    rm.set_state(s)
    f_b = rm.step(np.ones(rm.n), 0.05)
    assert np.array_equal(f_a, f_b)
    s2 = rm.get_state()
    s2["V"][:] = 1e9                               # mutating a saved state ...
    assert np.array_equal(rm.get_state()["V"][-1], np.ones(rm.n))   # ... leaves the model alone
    rm.reset()
    assert np.array_equal(rm.force(), np.zeros(rm.n))


def test_memory_time_and_input_errors(modal):
    T = float(modal["time"].values[-1])
    with pytest.raises(RadiationError, match=r"memory_time = 200.0 s exceeds the IRF length "
                                             r"120.0 s"):
        RadiationMemory.from_coefficients(coefficients(modal), 200.0)
    rm = RadiationMemory.from_coefficients(coefficients(modal), T)
    with pytest.raises(RadiationError, match="dofs"):
        rm.step(np.zeros(3), 0.05)
    with pytest.raises(RadiationError, match="dt"):
        rm.step(np.zeros(rm.n), 0.0)


def test_hydro_model_outputs(modal):
    wave = regular_wave(1.0, 0.5, ramp_time=20.0)
    hm = HydroModel(coefficients(modal), wave, memory_time=60.0)
    exc = ExcitationForce(coefficients(modal), wave)
    out = hm.outputs()
    assert out["eta"] == 0.0 and np.all(out["F"] == 0)
    for _ in range(600):
        out = hm.step(np.zeros(hm.n), 0.05)
    assert out["time"] == pytest.approx(30.0)
    assert np.allclose(out["F_exc"], exc(30.0))
    assert np.allclose(out["F_rad"], 0.0)
    assert out["eta"] == pytest.approx(math.cos(0.5 * 30.0))
    state = hm.get_state()
    o1 = hm.step(np.ones(hm.n), 0.05)
    hm.set_state(state)
    o2 = hm.step(np.ones(hm.n), 0.05)
    assert np.array_equal(o1["F"], o2["F"])
    side = HydroModel(coefficients(modal), None, hydro_side=True)
    with pytest.raises(RadiationError, match="needs the displacements"):
        side.step(np.zeros(side.n), 0.05)
    w = np.zeros(side.n)
    w[0] = 1.0
    o = side.step(np.zeros(side.n), 0.05, w=w, a=np.zeros(side.n))
    assert np.allclose(o["F_rad"], -modal["hydrostatic_stiffness"].values[:, 0])

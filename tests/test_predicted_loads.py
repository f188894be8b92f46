"""The wetted-hull loads evaluated every n-th step and predicted in between
(fmus.hydro.predicted_loads; docs/nonlinear-loads.md, "Whipping at the cost of the waves"):
the linear part it takes out against the panel integral, the prediction's error against
the loads evaluated at every step (its order in the interval, the run's own estimate),
its state, and the Hydro FMU's parameter through the master.
"""
import math

import numpy as np
import pytest

from test_topsides import RHO, _flared_prism

G = 9.81
LENGTH = 60.0


def _loads(tri, wave, n_x=121):
    """FroudeKrylovLoads of the prism with heave, pitch and a 2-node-like field."""
    from fmus.hydro.froude_krylov import FroudeKrylovLoads
    x = np.linspace(0.0, LENGTH, n_x)
    u = x / LENGTH - 0.5
    basis = np.array([np.ones_like(x), x - 0.5 * LENGTH, 24 * u ** 2 - 2.0])
    return FroudeKrylovLoads(tri, x, basis, wave, rho=RHO, g=G, x_ref=0.5 * LENGTH,
                             wave_field="exact")


def _sea():
    from fmus.hydro.waves import WaveField
    om = np.array([0.9, 1.2, 1.6])
    return WaveField(amplitudes=np.array([0.6, 0.3, 0.1]), omegas=om,
                     phases=np.array([0.3, 2.0, -1.0]), heading=math.pi, ramp_time=0.0)


def test_the_linear_part_is_the_panel_integral_of_a_wall_sided_hull_at_rest():
    """A wall-sided prism at rest: its Froude-Krylov load is linear in the wave (the wet
    surface changes only on vertical walls, where n_z = 0), so F_lin(t) equals the
    panel integral to round-off."""
    from fmus.hydro.predicted_loads import PredictedLoads
    fk = _loads(_flared_prism(length=LENGTH, slope=0.0), _sea())
    pred = PredictedLoads(fk, every=4)
    w = np.zeros(3)
    for t in (0.0, 1.3, 7.7):
        want = fk.loads(t, w)[0]
        got = pred.linear(t)
        assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max(), (t, got, want)


def _track(every, order, h=0.02, n=400, slope=0.4):
    """Max |predicted - evaluated| of F_fk + F_hs over the largest wave-induced load (worst
    dof) on a flared prism heaving, pitching and vibrating in the sea, and the run's own
    estimate."""
    from fmus.hydro.predicted_loads import PredictedLoads
    tri = _flared_prism(length=LENGTH, slope=slope)
    exact, pred = _loads(tri, _sea()), PredictedLoads(_loads(tri, _sea()), every, order)

    def w(t):
        return np.array([0.5 * math.sin(1.1 * t), 0.01 * math.sin(0.8 * t + 1.0),
                         0.02 * math.sin(14.0 * t)])

    ref = np.array([np.sum(exact.loads(i * h, w(i * h)), axis=0) for i in range(n)])
    got = np.array([np.sum(pred.loads(i * h, w(i * h)), axis=0) for i in range(n)])
    scale = np.abs(ref - ref[0]).max(axis=0)
    return float((np.abs(got - ref).max(axis=0) / scale).max()), pred, ref, got


def test_every_step_is_the_plain_loads_and_the_evaluations_are_exact():
    err, pred, ref, got = _track(1, 2)
    assert err == 0.0 and pred.prediction_error == 0.0
    err, pred, ref, got = _track(5, 2)
    assert np.array_equal(got[::5], ref[::5])         # at the evaluations: the loads
    assert pred.evaluations == 80
    assert 0 < err < 0.1


def test_the_prediction_converges_with_its_interval_and_its_estimate_tells_the_error():
    """Quadratic prediction: the error falls at least as the interval squared (the
    loads are once continuously differentiable in time: a triangle's wet area is
    quadratic in its vertex's height near the cut) and the run's estimate is within a
    factor 2 of the error it measures."""
    errs = {}
    for every in (8, 4, 2):
        err, pred, _, _ = _track(every, 2)
        errs[every] = err
        print(f"\nevery {every}: max error {err:.3e}, the run's estimate "
              f"{pred.prediction_error:.3e}")
        assert 0.5 * err <= pred.prediction_error <= 2.0 * err
    assert errs[4] < errs[8] / 4 and errs[2] < errs[4] / 4, errs


def test_the_state_round_trip_repeats_a_step_exactly():
    from fmus.hydro.predicted_loads import PredictedLoads
    tri = _flared_prism(length=LENGTH, slope=0.4)
    pred = PredictedLoads(_loads(tri, _sea()), every=3)
    w = np.array([0.1, 0.001, 0.002])
    for i in range(7):
        pred.loads(0.1 * i, w)
    state = pred.get_state()
    first = [np.concatenate(pred.loads(0.1 * i, w)) for i in range(7, 12)]
    pred.set_state(state)
    again = [np.concatenate(pred.loads(0.1 * i, w)) for i in range(7, 12)]
    assert all(np.array_equal(a, b) for a, b in zip(first, again))


@pytest.mark.parametrize("every, order", [(0, 2), (2.5, 2), (2, 4), (2, -1)])
def test_bad_settings_are_refused(every, order):
    from fmus.hydro.froude_krylov import FroudeKrylovError
    from fmus.hydro.predicted_loads import PredictedLoads
    fk = _loads(_flared_prism(length=LENGTH), _sea())
    with pytest.raises(FroudeKrylovError, match="every|order"):
        PredictedLoads(fk, every, order)

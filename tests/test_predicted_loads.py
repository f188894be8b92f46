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
        print(f"\nevery {every}: max error {err:.3e}, the run's estimate: largest "
              f"{pred.largest_prediction_error:.3e}, rms {pred.prediction_error:.3e}")
        assert 0.5 * err <= pred.largest_prediction_error <= 2.0 * err
        assert 0 < pred.prediction_error <= pred.largest_prediction_error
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


def test_the_interval_chosen_from_the_step_is_a_fiftieth_of_the_wave_period():
    from fmus.hydro.predicted_loads import PredictedLoads
    fk = _loads(_flared_prism(length=LENGTH), _sea())      # largest component 0.9 rad/s
    T = 2 * math.pi / 0.9
    for h, want in ((T / 50, 1), (T / 200, 4), (T / 230, 4), (T / 50.5, 1), (T / 49, 1)):
        pred = PredictedLoads(fk, None)
        pred.loads(0.0, np.zeros(3))
        assert pred.choose(h) == want, (h, want)
    pred = PredictedLoads(fk, None)
    pred.loads(0.0, np.zeros(3))
    with pytest.raises(Exception, match="not chosen"):
        pred.loads(0.1, np.zeros(3))


def test_an_interval_chosen_at_the_first_step_predicts_like_one_given():
    from fmus.hydro.predicted_loads import PredictedLoads
    tri = _flared_prism(length=LENGTH, slope=0.4)
    T, w = 2 * math.pi / 0.9, np.array([0.1, 0.002, 0.003])
    h = T / 200
    given, chosen = PredictedLoads(_loads(tri, _sea()), 4), PredictedLoads(_loads(tri, _sea()), None)
    a = [np.concatenate(given.loads(i * h, w)) for i in range(20)]
    b = [np.concatenate(chosen.loads(0.0, w))]
    chosen.choose(h)
    b += [np.concatenate(chosen.loads(i * h, w)) for i in range(1, 20)]
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


@pytest.fixture(scope="module")
def barge(tmp_path_factory):
    from hydroelastic.case import resolve
    from hydroelastic.studies.prepare import prepare
    from hydroelastic.studies.runs import with_froude_krylov
    case = with_froude_krylov(resolve("paper_barge"), "nonlinear")
    return case, prepare(case, "modal", tmp_path_factory.mktemp("predicted"))


def test_the_hydro_fmu_predicting_between_evaluations_gives_the_same_sag_and_hog(barge):
    """paper_barge, lambda = L, H / lambda 3 %, dt = T / 100: the loads evaluated every
    2nd step (chosen by the FMU: T / 50 apart) against every step: the first harmonic,
    sag and hog of the midship VBM within 0.3 %, and the FMU's own estimate of its
    prediction error reported (2.2 %, above the 1 % of the warning; it is that of the
    loads at the evaluations, the VBM's is far smaller)."""
    from hydroelastic.studies.runs import wave_run
    case, p = barge
    T = 2 * math.pi / case.wave_frequency(1.0)
    runs = {}
    for every in (1, 0):
        runs[every] = wave_run(case, "modal", 1.0, prepared=p, dt=T / 100, periods=12,
                               steepness=0.03, froude_krylov="nonlinear",
                               hydro_parameters=dict(froude_krylov_every=every))
    j = 2 + case.midship_section
    a, b = runs[1].harmonics[j], runs[0].harmonics[j]
    rel = {k: b[k] / a[k] - 1 for k in ("h1_nd", "sag_nd", "hog_nd")}
    est = runs[0].dataset.attrs["froude_krylov_prediction_error"]
    print("\nevery 2 / every 1 - 1: " + ", ".join(f"{k} {v:+.2e}" for k, v in
                                                         rel.items()) + f"; estimate {est}")
    assert all(abs(v) < 3e-3 for v in rel.values()), rel
    # the estimate (rms at the evaluations, worst dof): the flat bottom leaving the water
    # at the ends makes it 2.2 % (the runs warn above 1 %)
    assert 0 < est < 0.05 and runs[1].dataset.attrs["froude_krylov_prediction_error"] == 0

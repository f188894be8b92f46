"""Structure FMUs driven through fmpy: validation, free vibration, harmonic response,
modal vs FE, isolation of instances, error statuses."""
import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from fmu_helpers import Runner, drive, harmonic_amplitude
from hydroelastic.case import CaseError, from_dict
from fmus.structure.basis import hat_functions
from hydroelastic.structure import structure_from_case


def test_fmus_validate(structure_fmus):
    for path in structure_fmus.values():
        assert validate_fmu(str(path)) == []


def _peaks(t, y):
    i = np.nonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:]) & (y[1:-1] > 0))[0] + 1
    # parabolic refinement
    a, b, c = y[i - 1], y[i], y[i + 1]
    off = 0.5 * (a - c) / (a - 2 * b + c)
    h = t[1] - t[0]
    return t[i] + off * h, b - 0.25 * (a - c) * off


@pytest.mark.parametrize("kind", ["modal", "fem"])
def test_free_vibration_period_and_damping(structure_fmus, paper_case, kind):
    core = structure_from_case(paper_case, kind)
    elastic = [j for j in range(len(core.wet_omega)) if j not in set(
        getattr(core, "wet_rigid", [0, 1]))]
    omega = core.wet_omega[elastic[0]]
    T = 2 * math.pi / omega
    h = T / 50
    n = int(30 * T / h)
    t, rec = drive(structure_fmus[kind], lambda t: np.zeros(core.n_dof), h, n,
                   outputs=("q",), parameters={"q_start[3]": 0.1})
    tp, yp = _peaks(t, rec["q"][:, 2])
    period = np.mean(np.diff(tp))
    delta = np.mean(np.log(yp[:-1] / yp[1:]))
    zeta = delta / math.sqrt(4 * math.pi**2 + delta**2)
    damped = T / math.sqrt(1 - paper_case.damping_ratio**2)
    print(f"\n{kind}: period {period:.5f} s vs {damped:.5f} s "
          f"({period / damped - 1:+.2e}), zeta {zeta:.5f}")
    assert abs(period / damped - 1) < 0.005
    assert abs(zeta - paper_case.damping_ratio) < 0.002


def _undamped_frequencies(core, h):
    """Free oscillations that never decay (rigid wet modes), as the stepper sees them."""
    w = core.wet_omega[:2]
    if core.kind == "fem":      # trapezoidal rule: omega_discrete = 2/h atan(omega h / 2)
        w = 2 / h * np.arctan(w * h / 2)
    return tuple(np.unique(np.round(w, 9)))


@pytest.mark.parametrize("kind,basis,dof", [("modal", "modal", 2), ("modal", "stations", 20),
                                            ("fem", "stations", 20)])
def test_harmonic_force_matches_frequency_domain(structure_fmus, paper_case, kind, basis, dof):
    core = structure_from_case(paper_case, kind, basis)
    fmu = structure_fmus["modal_stations" if (kind, basis) == ("modal", "stations") else kind]
    omega, F0 = 0.6, 1.0e6     # a wave frequency (lambda/L ~ 0.6)
    h = 2 * math.pi / omega / 40
    e = np.zeros(core.n_dof)
    e[dof] = F0
    n = int(700 / h)
    # linear force interpolation: the load is the exact piecewise-linear interpolant of
    # the samples (a held staircase excites the lightly damped high modes at the
    # sampling harmonics 40 omega +- omega, which alias onto omega: see docs/structure.md)
    t, rec = drive(fmu, lambda t: e * math.cos(omega * t), h, n, outputs=("w", "M"),
                   parameters={"force_interpolation": 1}, at_step_end=True)
    fd = core.frequency_response(omega, e)
    j = int(np.argmin(np.abs(core.x_sections - paper_case.length / 2)))
    extra = _undamped_frequencies(core, h)
    aw, _ = harmonic_amplitude(t, rec["w"][:, dof], omega, extra, t_from=350)
    aM, _ = harmonic_amplitude(t, rec["M"][:, j], omega, extra, t_from=350)
    print(f"\n{kind}/{basis}: w {aw / abs(fd['w'][dof]) - 1:+.2e}, "
          f"M {aM / abs(fd['M'][j]) - 1:+.2e}")
    assert aw == pytest.approx(abs(fd["w"][dof]), rel=5e-3)
    assert aM == pytest.approx(abs(fd["M"][j]), rel=5e-3)


def test_modal_and_fe_agree_on_a_wave_like_load(structure_fmus, paper_case):
    L = paper_case.length
    omega = math.sqrt(9.81 * 2 * math.pi / L)            # lambda / L = 1
    phi, f0 = 0.3, 1.0e4
    modal = structure_from_case(paper_case, "modal")
    fem = structure_from_case(paper_case, "fem")
    xq = np.linspace(0, L, 8001)
    f = f0 * np.cos(2 * math.pi * xq / L + phi)
    Q = np.trapezoid(modal.modes(xq) * f, xq, axis=1)                   # generalised forces
    F = np.trapezoid(hat_functions(fem.fe.x_nodes, xq) * f, xq, axis=1)  # nodal forces
    h = 2 * math.pi / omega / 40
    n = int(800 / h)
    j = int(np.argmin(np.abs(modal.x_sections - L / 2)))
    amps = {}
    for kind, load, core in (("modal", Q, modal), ("fem", F, fem)):
        t, rec = drive(structure_fmus[kind], lambda t, load=load: load * math.cos(omega * t),
                       h, n, outputs=("M",))
        amps[kind], _ = harmonic_amplitude(t, rec["M"][:, j], omega,
                                           _undamped_frequencies(core, h), t_from=400)
    print(f"\nmidship VBM modal {amps['modal']:.5e} fem {amps['fem']:.5e} "
          f"({amps['modal'] / amps['fem'] - 1:+.2e})")
    assert amps["modal"] == pytest.approx(amps["fem"], rel=0.02)


def test_instances_do_not_interfere(structure_fmus):
    h, n = 0.1, 200
    loads = {"a": lambda t: np.full(8, 1e5 * math.sin(t)),
             "b": lambda t: np.full(8, -3e5 * math.cos(0.7 * t))}
    single = {k: drive(structure_fmus["modal"], f, h, n, ("w", "M"))[1] for k, f in loads.items()}
    fe_single = drive(structure_fmus["fem"], lambda t: np.full(41, 1e4 * math.sin(t)), h, n,
                      ("w",))[1]
    runners = [Runner(structure_fmus["modal"], "a"), Runner(structure_fmus["modal"], "b"),
               Runner(structure_fmus["fem"], "c")]
    try:
        fins = [r.refs("F") for r in runners]
        w_refs = [r.refs("w") for r in runners]
        M_refs = [r.refs("M") for r in runners]
        got = {k: [] for k in "abc"}
        got_M = {k: [] for k in "ab"}
        for k in range(n):
            t = k * h
            runners[0].fmu.setReal(fins[0], list(loads["a"](t)))
            runners[1].fmu.setReal(fins[1], list(loads["b"](t)))
            runners[2].fmu.setReal(fins[2], list(np.full(41, 1e4 * math.sin(t))))
            for r in runners:
                r.step(h)
            for name, r, wr in zip("abc", runners, w_refs):
                got[name].append(r.get(wr))
            for name, r, mr in zip("ab", runners, M_refs):
                got_M[name].append(r.get(mr))
    finally:
        for r in runners:
            r.close()
    assert np.array_equal(np.array(got["a"]), single["a"]["w"][1:])
    assert np.array_equal(np.array(got["b"]), single["b"]["w"][1:])
    assert np.array_equal(np.array(got_M["b"]), single["b"]["M"][1:])
    assert np.array_equal(np.array(got["c"]), fe_single["w"][1:])


@pytest.mark.parametrize("param,value,words", [
    ("stiffness_scale", -1.0, "stiffness_scale = -1.0"),
    ("stiffness_scale", 0.0, "stiffness_scale = 0.0"),
    ("mass_scale", -2.0, "mass_scale = -2.0"),
    ("damping_ratio", 1.5, "damping_ratio = 1.5"),
    ("x_section[1]", 1e4, "x_section[1] = 10000.0"),
])
def test_bad_parameters_give_an_error_status(structure_fmus, param, value, words):
    from fmpy.fmi1 import FMICallException
    for kind in ("modal", "fem"):
        messages = []
        with pytest.raises(FMICallException, match="ExitInitializationMode"):
            Runner(structure_fmus[kind], "bad", {param: value}, messages=messages)
        assert any(words in m for m in messages), messages


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_force_is_refused_without_nan_outputs(structure_fmus, bad):
    from fmpy.fmi1 import FMICallException
    for kind in ("modal", "fem"):
        messages = []
        r = Runner(structure_fmus[kind], "nan", messages=messages)
        try:
            fin = r.refs("F")
            r.fmu.setReal(fin, [1e5] * len(fin))
            r.step(0.1)
            before = r.get(r.refs("w") + r.refs("M"))
            r.fmu.setReal(fin[:1], [bad])
            with pytest.raises(FMICallException, match="DoStep"):
                r.step(0.1)
            after = r.get(r.refs("w") + r.refs("M"))
            assert np.all(np.isfinite(after)) and np.array_equal(before, after)
            assert any("F[1]" in m and "not finite" in m for m in messages), messages
            with pytest.raises(FMICallException):     # no silent continuation
                r.fmu.setReal(fin[:1], [0.0])
                r.step(0.1)
        finally:
            r.close()


@pytest.mark.parametrize("change,words", [
    ({"stiffness": {"EI": -1.0}}, "stiffness.EI = -1.0 must be > 0"),
    ({"stiffness": {"EI": 0.0}}, "stiffness.EI = 0.0 must be > 0"),
    ({"hull": {"length": 0.0, "breadth": 40.0, "draft": 5.0}}, "hull.length = 0.0 must be > 0"),
    ({"mass": {"kind": "uniform", "per_length": -5.0}}, "mass.per_length = -5.0 must be > 0"),
    ({"structure": {"n_elastic_modes": 0}}, "structure.n_elastic_modes = 0 must be >= 1"),
    ({"structure": {"n_elements": 1}}, "structure.n_elements = 1 must be >= 2"),
    ({"mass": {"kind": "table", "x": [0, 100, 50, 286.6], "per_length": [1, 2, 3, 4]}},
     "x[1] = 100.0 is followed by x[2] = 50.0"),
    ({"stiffness": {"EI": {"x": [0, 200, 200], "value": [1e13, 1e13, 1e13]}}},
     "stiffness.EI.x must be strictly increasing"),
])
def test_bad_case_values_are_named(change, words):
    base = {"hull": {"length": 286.6, "breadth": 40.0, "draft": 5.732},
            "stiffness": {"EI": 3e13}}
    base.update(change)
    with pytest.raises(CaseError) as info:
        from_dict(base)
    assert words in str(info.value)


def test_build_is_skipped_when_inputs_are_unchanged(tmp_path, paper_case):
    import time
    from hydroelastic.build import build_structure_fmu
    from hydroelastic.case import from_dict
    p = build_structure_fmu(paper_case, "modal", tmp_path, "modal")
    stamp = p.stat().st_mtime_ns
    time.sleep(0.01)
    assert build_structure_fmu(paper_case, "modal", tmp_path, "modal") == p
    assert p.stat().st_mtime_ns == stamp                     # up to date: not rebuilt
    stiffer = from_dict({"name": "paper_barge", "hull": {"length": 286.6, "breadth": 40.0,
                                                         "draft": 5.732},
                         "stiffness": {"EI": 6.0e13}})
    build_structure_fmu(stiffer, "modal", tmp_path, "modal")
    assert p.stat().st_mtime_ns != stamp                     # the case changed: rebuilt

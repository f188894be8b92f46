"""Tests of orchestrator.master with real pythonfmu FMUs run by fmpy.

Toy system with a closed-form answer: ``structure`` (tests/toy_fmus/
toy_mass_spring_hydroelastic.py) holds two undamped oscillators
``m x_i'' + k i^2 x_i = F_i`` integrated exactly for a held force; ``fluid``
(toy_dashpot_hydroelastic.py) outputs ``F_i = -c v_i``.  Coupled, each is the
damped oscillator ``m x'' + c x' + k_i x = 0``.  Every error is then a
coupling error, and the observed order of each scheme is measured as h
halves.

How pythonfmu 0.7.0 reports a Python exception in ``do_step`` (checked
here): its C wrapper catches it, logs ``"Fatal py exception encountered:
[doStep] PyObject_CallMethod\\nRuntimeError('...')"`` through the FMI logger
with status fmi2Fatal -- only if the instance was created with
``loggingOn=True``, otherwise the text is lost -- and returns fmi2Fatal.
fmpy's ``_call`` turns every status > fmi2Warning into
``fmpy.fmi1.FMICallException(function="fmi2DoStep", status=4)``.  The same
happens for a TypeError raised by pythonfmu itself, e.g. ``setReal`` on an
Integer variable.  After that every further call on the instance fails too.
Worse, pythonfmu's exception handler already releases the slave's Python
objects (``cleanPyObject``) and ``fmi2FreeInstance`` releases them again: a
master that frees an instance after fmi2Fatal corrupts reference counts and
the process segfaults later, in garbage collection.  FMI 2.0 forbids any call
after fmi2Fatal anyway, so the master leaves such an instance allocated (the
parametrised FMU-error test below crashed pytest before that rule).

State handling: with ``canGetAndSetFMUstate=True`` pythonfmu saves only the
registered variables (through their getters, restoring them through their
setters), so the toy FMUs override ``_get_fmu_state``/``_set_fmu_state`` to
copy their numpy state; the ``steps`` counters check that the iterative
scheme restores it (a broken restore would count every iteration).
"""
import csv
import logging
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from orchestrator.master import (END_WEIGHTS, FOLLOWER_MEAN_WEIGHTS, MEAN_WEIGHTS,
                                 DivergenceError, FMUError, run, write_results)
from orchestrator.ssd import read_ssd, write_ssd
from orchestrator.system import (Component, Connection, Scheme, System,
                                 SystemDescriptionError, connect_arrays)

pythonfmu = pytest.importorskip("pythonfmu")

TOY_DIR = Path(__file__).parent / "toy_fmus"
M, K, C, X0 = 1.0, 4.0, 0.5, 1.0
N_OSC = 2


@pytest.fixture(scope="session")
def toy_fmus(tmp_path_factory):
    """Build the toy FMUs once per session (unique script module names!)."""
    from pythonfmu import FmuBuilder
    dest = tmp_path_factory.mktemp("toy_fmus")
    paths = {}
    for key, script in (("structure", "toy_mass_spring_hydroelastic.py"),
                        ("fluid", "toy_dashpot_hydroelastic.py")):
        paths[key] = FmuBuilder.build_FMU(TOY_DIR / script, dest=dest, project_files=[],
                                          canGetAndSetFMUstate=True)
    return paths


def exact_x(t, i, c=C, k=K, m=M, x0=X0, v0=0.0):
    """Closed form of m x'' + c x' + k i^2 x = 0, x(0) = x0 / i, x'(0) = v0 (underdamped)."""
    ki = k * i * i
    a = c / (2 * m)
    wd = math.sqrt(ki / m - a * a)
    xi = x0 / i
    return np.exp(-a * t) * (xi * np.cos(wd * t) + (v0 + a * xi) / wd * np.sin(wd * t))


def make_system(toy_fmus, kind="jacobi", h=0.01, extrapolation="hold", order=(), fluid_mode="end",
                stop=4.0, structure=None, fluid=None, record=("structure.x[*]",), **scheme):
    structure_p = {"m": M, "k": K, "x0": X0}
    structure_p.update(structure or {})
    fluid_p = {"c": C}
    fluid_p.update(fluid or {})
    comps = [Component("structure", toy_fmus["structure"], structure_p),
             Component("fluid", toy_fmus["fluid"], fluid_p, input_mode=fluid_mode)]
    conns = (connect_arrays("structure", "v", "fluid", "v", N_OSC)
             + connect_arrays("fluid", "F", "structure", "F", N_OSC))
    return System(comps, conns, 0.0, stop, h,
                  Scheme(kind, list(order), extrapolation, **scheme), record=list(record))


def max_error(ds, **exact_kw):
    t = ds["time"].values
    return max(np.abs(ds[f"structure.x[{i}]"].values - exact_x(t, i, **exact_kw)).max()
               for i in range(1, N_OSC + 1))


# --------------------------------------------------------------------------
# prediction weights
# --------------------------------------------------------------------------
def test_prediction_weights_are_exact_for_polynomials():
    """Step mean / end value of the extrapolation through u_n, u_n-1, u_n-2 (s = (t-t_n)/h)."""
    for p in (0, 1, 2):
        for degree in range(p + 1):
            past = [(-j) ** degree for j in range(p + 1)]          # u at s = 0, -1, -2
            mean = 1.0 / (degree + 1)                              # integral of s^d over [0, 1]
            assert np.dot(MEAN_WEIGHTS[p], past) == pytest.approx(mean, abs=1e-14)
            assert np.dot(END_WEIGHTS[p], past) == pytest.approx(1.0, abs=1e-14)
    # the quadratic mean is u_n + (11 u_n - 16 u_n-1 + 5 u_n-2)/12 ...
    u = np.array([0.3, -1.1, 2.5])
    assert np.dot(MEAN_WEIGHTS[2], u) == pytest.approx(u[0] + (11 * u[0] - 16 * u[1] + 5 * u[2]) / 12)
    # ... and not u_n + (5 u_n - 8 u_n-1 + 3 u_n-2)/12, which misses a linear ramp:
    ramp = np.array([0.0, -1.0, -2.0])                            # u = s, step mean 1/2
    assert ramp[0] + (5 * ramp[0] - 8 * ramp[1] + 3 * ramp[2]) / 12 == pytest.approx(1 / 6)
    assert np.dot(MEAN_WEIGHTS[2], ramp) == pytest.approx(0.5)
    # follower: (u_n+1 + u_n)/2 is the step mean of the linear interpolation
    assert np.dot(FOLLOWER_MEAN_WEIGHTS[1], [1.0, 0.0]) == 0.5


# --------------------------------------------------------------------------
# convergence to the closed form
# --------------------------------------------------------------------------
STEPS = (0.02, 0.01, 0.005)

CASES = [
    # kind, extrapolation, order, fluid input mode, expected order
    ("jacobi", "hold", (), "end", 1.0),
    ("jacobi", "linear", (), "end", 2.0),
    ("jacobi", "quadratic", (), "end", 2.0),          # cold start (hold at n = 0) caps it at 2
    ("gauss-seidel", "hold", ("structure", "fluid"), "end", 1.0),
    ("gauss-seidel", "hold", ("fluid", "structure"), "end", 1.0),
    ("gauss-seidel", "linear", ("structure", "fluid"), "end", 2.0),
    ("gauss-seidel", "linear", ("fluid", "structure"), "end", 2.0),
    ("iterative", "linear", (), "end", 2.0),
    ("iterative", "linear", ("structure", "fluid"), "end", 2.0),   # Gauss-Seidel iteration
    # a direct-feedthrough FMU given step means lags half a step: first order
    ("jacobi", "linear", (), "mean", 1.0),
    ("gauss-seidel", "linear", ("structure", "fluid"), "mean", 1.0),
    ("iterative", "linear", (), "mean", 1.0),
]


@pytest.mark.parametrize("kind, extrapolation, order, mode, expected", CASES,
                         ids=["-".join([c[0], c[1], *c[2], c[3]]) for c in CASES])
def test_observed_order(toy_fmus, kind, extrapolation, order, mode, expected):
    extra = {"iteration": "gauss-seidel"} if kind == "iterative" and order else {}
    errors = []
    for h in STEPS:
        ds = run(make_system(toy_fmus, kind, h, extrapolation, order, mode, **extra))
        errors.append(max_error(ds))
    errors = np.array(errors)
    observed = np.log2(errors[:-1] / errors[1:])
    assert np.all(np.abs(observed - expected) <= 0.3), (errors, observed)
    assert errors[-1] < (1e-2 if expected == 1.0 else 3e-4)


def test_iterative_aitken_converges_in_a_handful_of_iterations(toy_fmus):
    system = make_system(toy_fmus, "iterative", 0.01, "linear", ("structure", "fluid"),
                         relaxation="aitken", omega0=0.5, tolerance=1e-10,
                         iteration="gauss-seidel",
                         record=("structure.x[*]", "structure.steps", "fluid.steps"))
    ds = run(system)
    it = ds["iterations"].values
    assert it[0] == 0 and ds["residual"].values[0] == 0.0          # the t = start row
    assert 2 <= it[1:].min() and it[1:].max() <= 5 and it[1:].mean() <= 3.5
    assert np.all(ds["residual"].values <= 1e-10)
    assert ds.attrs["steps_not_converged"] == 0
    assert ds.attrs["iterations_total"] == it.sum()
    assert ds["iterations"].dtype == np.int64
    # states are restored: one accepted doStep per step in each FMU
    assert ds["structure.steps"].values[-1] == system.n_steps
    assert ds["fluid.steps"].values[-1] == system.n_steps
    assert ds["structure.steps"].dtype == np.int64
    # the Jacobi iteration needs more (Aitken cannot damp its complex eigenvalue pair);
    # both reach the same fixed point
    jac = run(make_system(toy_fmus, "iterative", 0.01, "linear", relaxation="aitken",
                          omega0=0.5, tolerance=1e-10))
    assert it.sum() < jac["iterations"].values.sum() < 5 * it.sum()
    assert jac["iterations"].values.max() <= 15
    assert max_error(jac) == pytest.approx(max_error(ds), rel=1e-4)


def test_strong_coupling_needs_gauss_seidel_iteration_with_aitken(toy_fmus):
    """c h / (2 m) = 1.5: the plain fixed point has |eigenvalue| > 1."""
    def system(iteration, relaxation, omega0):
        return make_system(toy_fmus, "iterative", 0.01, "linear", ("structure", "fluid"),
                           fluid={"c": 300.0}, stop=1.0, relaxation=relaxation,
                           omega0=omega0, tolerance=1e-10, iteration=iteration,
                           max_iterations=30)
    ds = run(system("gauss-seidel", "aitken", 0.5))
    assert ds.attrs["steps_not_converged"] == 0
    assert ds["iterations"].values.max() <= 6
    for iteration, relaxation in (("jacobi", "aitken"), ("gauss-seidel", "constant")):
        with pytest.raises(DivergenceError, match="iterative scheme diverged"):
            run(system(iteration, relaxation, 1.0))


def test_iterative_not_converged_warns_and_records_residual(toy_fmus, caplog):
    system = make_system(toy_fmus, "iterative", 0.05, "hold", stop=1.0, max_iterations=2,
                         tolerance=1e-14, relaxation="constant", omega0=1.0)
    with caplog.at_level(logging.WARNING, logger="orchestrator.master"):
        ds = run(system)
    assert ds.attrs["steps_not_converged"] == system.n_steps
    assert np.all(ds["iterations"].values[1:] == 2)
    assert np.all(ds["residual"].values[1:] > 1e-14)
    messages = [r.getMessage() for r in caplog.records]
    assert any("not converged after 2 iterations" in m for m in messages)
    assert any("20 of 20 steps did not converge" in m for m in messages)
    assert sum("not converged after" in m for m in messages) <= 5      # throttled


# --------------------------------------------------------------------------
# failures
# --------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["jacobi", "iterative"])
def test_fmu_error_names_component_call_time_and_keeps_results(toy_fmus, tmp_path, kind):
    system = make_system(toy_fmus, kind, 0.01, "linear", fluid={"fail_time": 0.5}, stop=1.0)
    with pytest.raises(FMUError) as info:
        run(system, out_dir=tmp_path, stem="failed")
    err = info.value
    msg = str(err)
    assert "'fluid'" in msg and "doStep" in msg and "t = 0.5" in msg and kind in msg
    assert "RuntimeError('toy dashpot failure at t=0.5')" in msg      # from the FMU log
    assert (err.component, err.call, err.time, err.step, err.status) == ("fluid", "doStep",
                                                                          0.5, 51, 4)
    if kind == "iterative":
        assert "iteration 1" in msg
    # the results hold every step before the failure
    t = err.results["time"].values
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.5) and len(t) == 51
    assert err.results.attrs["status"].startswith("failed: fluid.doStep")
    on_disk = xr.load_dataset(tmp_path / "failed.nc")
    np.testing.assert_array_equal(on_disk["structure.x[1]"].values,
                                  err.results["structure.x[1]"].values)
    assert (tmp_path / "failed.csv").exists()


def test_divergence_error_names_scheme_step_and_signal(toy_fmus, tmp_path):
    # a stiff dashpot (c h / m = 5) with explicit Jacobi and hold: the lagged damping explodes
    system = make_system(toy_fmus, "jacobi", 0.1, "hold", fluid={"c": 50.0}, stop=20.0,
                         record=("structure.x[*]", "fluid.F[*]"))
    with pytest.raises(DivergenceError) as info:
        run(system, out_dir=tmp_path)
    err = info.value
    msg = str(err)
    assert "jacobi scheme diverged at step" in msg
    assert f"step {err.step} of 200" in msg and f"t = {err.time:.6g}" in msg
    assert err.signal.startswith("fluid.F[") and err.signal in msg
    assert abs(err.value) > 1e12
    assert 10 < err.step < 200 and err.time == pytest.approx(err.step * 0.1)
    ds = err.results
    assert len(ds["time"]) == err.step + 1                 # t = 0 ... the divergent row
    assert np.abs(ds[err.signal].values[-1]) > 1e12
    assert np.all(np.abs(ds[err.signal].values[:-1]) <= 1e12)
    assert ds.attrs["status"].startswith("diverged")
    assert len(xr.load_dataset(tmp_path / "results.nc")["time"]) == err.step + 1


def test_divergence_bound_is_configurable(toy_fmus):
    system = make_system(toy_fmus, "jacobi", 0.1, "hold", fluid={"c": 50.0}, stop=20.0)
    system.divergence_bound = 100.0
    with pytest.raises(DivergenceError) as info:
        run(system)
    assert "divergence_bound = 100" in str(info.value)
    assert info.value.step < 15


# --------------------------------------------------------------------------
# parameters, recording, initialization
# --------------------------------------------------------------------------
def test_parameters_of_every_type(toy_fmus):
    # Boolean active = False: no damping at all
    ds = run(make_system(toy_fmus, "gauss-seidel", 0.01, "linear", ("structure", "fluid"),
                         fluid={"active": False, "label": "off"}, stop=2.0))
    assert max_error(ds, c=0.0) < 1e-12
    # Integer scale_exponent = 1: c is 10 times larger (c = 0.05 * 10)
    ds = run(make_system(toy_fmus, "iterative", 0.005, "linear", fluid={"c": 0.05,
                                                                   "scale_exponent": 1},
                         stop=2.0))
    assert max_error(ds, c=0.5) < 1e-4
    # an integral float is accepted for an Integer, a 0/1 int for a Boolean
    run(make_system(toy_fmus, stop=0.1, fluid={"scale_exponent": 0.0, "active": 1}))


@pytest.mark.parametrize("fluid, words", [
    ({"cc": 1.0}, ["component 'fluid'", "unknown parameter 'cc'", "close matches: 'c'"]),
    ({"c": "big"}, ["'fluid'", "parameter 'c' = 'big'", "Real"]),
    ({"active": 2}, ["parameter 'active' = 2", "Boolean"]),
    ({"scale_exponent": 1.5}, ["parameter 'scale_exponent' = 1.5", "Integer"]),
    ({"F[1]": 1.0}, ["'F[1]' is not a settable parameter", "output"]),
])
def test_bad_parameters(toy_fmus, fluid, words):
    with pytest.raises(SystemDescriptionError) as info:
        run(make_system(toy_fmus, fluid=fluid, stop=0.1))
    for word in words:
        assert word in str(info.value), str(info.value)


def test_bad_connections_and_records(toy_fmus):
    system = make_system(toy_fmus, stop=0.1)
    system.connections[0] = Connection("structure", "vv[1]", "fluid", "v[1]")
    with pytest.raises(SystemDescriptionError, match=r"unknown connected output 'vv\[1\]'.*'v\[1\]'"):
        run(system)
    system = make_system(toy_fmus, stop=0.1)
    system.connections[0] = Connection("structure", "F[1]", "fluid", "v[1]")
    with pytest.raises(SystemDescriptionError, match=r"'F\[1\]' has causality 'input'; needed: output"):
        run(system)
    with pytest.raises(SystemDescriptionError, match=r"'structure.y\*': no variable"):
        run(make_system(toy_fmus, stop=0.1, record=("structure.y*",)))
    with pytest.raises(SystemDescriptionError, match="String variables cannot be recorded"):
        run(make_system(toy_fmus, stop=0.1, record=("fluid.label",)))
    system = make_system(toy_fmus, stop=0.1)
    system.components[0].fmu_path = Path("/nonexistent/x.fmu")
    with pytest.raises(SystemDescriptionError, match="does not exist"):
        run(system)


def test_recording_glob_default_every_and_attributes(toy_fmus):
    ds = run(make_system(toy_fmus, h=0.01, stop=1.0, record=("structure.x[*]", "fluid.F[2]")))
    assert list(ds.data_vars) == ["structure.x[1]", "structure.x[2]", "fluid.F[2]"]
    var = ds["structure.x[2]"]
    assert var.attrs["description"] == "displacement of oscillator 2"
    assert "unit" not in var.attrs                  # pythonfmu writes no units
    assert ds.attrs["scheme"] == "jacobi" and ds.attrs["extrapolation"] == "hold"
    assert ds.attrs["input_modes"] == "structure:mean,fluid:end"
    # default: every output of every component (Integer ones too)
    ds = run(make_system(toy_fmus, h=0.01, stop=1.0, record=()))
    assert set(ds.data_vars) == {"structure.x[1]", "structure.x[2]", "structure.v[1]",
                                 "structure.v[2]", "structure.steps", "fluid.F[1]",
                                 "fluid.F[2]", "fluid.steps"}
    # record_every keeps the start and the end
    system = make_system(toy_fmus, h=0.01, stop=1.0)
    system.record_every = 7
    ds = run(system)
    np.testing.assert_allclose(ds["time"].values, [0.01 * n for n in list(range(0, 100, 7)) + [100]],
                               atol=1e-12)


def test_units_come_from_the_variable_or_its_declared_type():
    from types import SimpleNamespace as NS
    from orchestrator.variables import unit_of as _unit_of
    assert _unit_of(NS(unit="m", declaredType=None)) == "m"
    assert _unit_of(NS(unit=None, declaredType=NS(unit="N"))) == "N"
    assert _unit_of(NS(unit=None, declaredType=None)) is None


def test_initialization_exchange(toy_fmus):
    """After initialization the feedthrough output already reflects the initial input."""
    ds = run(make_system(toy_fmus, stop=0.1, structure={"v0": 0.3}, record=("fluid.F[*]",)))
    assert ds["fluid.F[1]"].values[0] == pytest.approx(-C * 0.3)
    assert ds["fluid.F[2]"].values[0] == pytest.approx(-C * 0.3)


def test_progress_callable_and_tqdm_like(toy_fmus):
    fractions = []
    run(make_system(toy_fmus, stop=1.0), progress=fractions.append)
    assert fractions[-1] == 1.0 and fractions == sorted(fractions) and len(fractions) <= 201

    class Bar:                           # the part of tqdm the master uses
        total = None
        n = 0.0

        def update(self, k):
            self.n += k

    bar = Bar()
    run(make_system(toy_fmus, stop=1.0), progress=bar)
    assert bar.total == 100 and bar.n == pytest.approx(100)


# --------------------------------------------------------------------------
# files
# --------------------------------------------------------------------------
def test_results_netcdf_and_csv_round_trip(toy_fmus, tmp_path):
    ds = run(make_system(toy_fmus, "iterative", 0.01, "linear", stop=0.5,
                         record=("structure.x[*]", "fluid.steps")))
    paths = write_results(ds, tmp_path / "res", "toy")
    back = xr.load_dataset(paths["netcdf"])
    assert list(back.data_vars) == list(ds.data_vars)          # names with [ ] and . survive
    for name in ds.data_vars:
        np.testing.assert_array_equal(back[name].values, ds[name].values)
        assert back[name].attrs == ds[name].attrs
    assert back.attrs["scheme"] == "iterative"
    with open(paths["csv"], newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["time", "structure.x[1]", "structure.x[2]", "fluid.steps",
                       "iterations", "residual"]
    table = np.array(rows[1:], dtype=float)
    np.testing.assert_array_equal(table[:, 0], ds["time"].values)
    np.testing.assert_array_equal(table[:, 1], ds["structure.x[1]"].values)   # exact round trip
    assert rows[-1][3] == str(int(ds["fluid.steps"].values[-1]))             # integers as such


def test_run_a_system_read_from_ssd(toy_fmus, tmp_path):
    system = make_system(toy_fmus, "gauss-seidel", 0.01, "linear", ("fluid", "structure"), stop=1.0)
    direct = run(system)
    from_ssd = run(read_ssd(write_ssd(system, tmp_path / "case")))
    np.testing.assert_array_equal(direct["structure.x[1]"].values,
                                  from_ssd["structure.x[1]"].values)

"""The master's compiled loop (orchestrator/fastloop.py): bit-identical to the Python loop.

paper_barge's native FMUs (docs/native-fmus.md) through fmpy, the same system run by the
Python loop and by the compiled one: every recorded value equal (==, not within a
tolerance), both explicit schemes, modal and FE, regular and JONSWAP waves; the same
FMUError (an FMU's status discard), the same DivergenceError, the same partial results
after an interruption; without a C compiler the Python loop runs, with the same results.
"""
import copy
import logging
import shutil

import numpy as np
import pytest

from orchestrator import fastloop, interrupt
from orchestrator.errors import DivergenceError, FMUError
from orchestrator.master import _Master
from orchestrator.system import Scheme

pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")

N = 300


@pytest.fixture(scope="module")
def native(coupled_fmus, tmp_path_factory):
    """{(structure, wave kind): native System} of paper_barge, N steps of T/50."""
    from test_native import _system
    from hydroelastic.native import native_system
    out = tmp_path_factory.mktemp("fastloop")
    return {(s, w): native_system(_system(coupled_fmus, s, 0, w, n=N), out, ["linux64"])
            for s in ("modal", "fem") for w in (0, 1)}


def _copy(system, **fields):
    s = copy.deepcopy(system)
    for k, v in fields.items():
        setattr(s, k, v)
    return s


def _both(system, **kw):
    """The system run by the Python loop and by the compiled loop: (result, master) each;
    a result is the Dataset, or the exception raised (with its .results)."""
    out = []
    for loop in ("python", "compiled"):
        m = _Master(system, loop=loop, **kw)
        try:
            res = m.run()
        except (FMUError, DivergenceError, KeyboardInterrupt) as exc:
            res = exc
        assert m.loop_used == loop
        out.append((res, m))
    return out


def _identical(a, b):
    assert list(a.data_vars) == list(b.data_vars)
    assert np.array_equal(a["time"].values, b["time"].values)
    for k in a.data_vars:
        assert np.array_equal(a[k].values, b[k].values, equal_nan=True), k
    assert a.attrs == b.attrs


@pytest.mark.parametrize("structure,wave,kind,extrapolation,every", [
    ("modal", 0, "gauss-seidel", "linear", 1),
    ("modal", 1, "jacobi", "quadratic", 7),
    ("fem", 1, "gauss-seidel", "hold", 4),
    ("fem", 0, "jacobi", "linear", 1)])
def test_compiled_loop_is_bit_identical_to_the_python_loop(native, structure, wave, kind,
                                                           extrapolation, every):
    system = _copy(native[(structure, wave)], record_every=every,
                   scheme=Scheme(kind=kind, extrapolation=extrapolation))
    (a, _), (b, _) = _both(system)
    _identical(a, b)
    assert a.sizes["time"] == 1 + -(-N // every)
    assert np.max(np.abs(a["structure.M[6]"].values)) > 1e5          # a real response


def test_fmu_failure_divergence_and_interruption_are_the_python_loops(native):
    """An FMU's discard (the deflection guard), a divergence on a step that records no
    row, and a Ctrl-C noted half-way: the same error, message and partial results."""
    base = _copy(native[("modal", 0)], scheme=Scheme())
    failing = _copy(base, record_every=3)
    failing.components[0].parameters["deflection_limit"] = 0.05
    (e1, _), (e2, _) = _both(failing)
    assert isinstance(e1, FMUError) and isinstance(e2, FMUError)
    assert str(e1) == str(e2) and e1.call == e2.call == "doStep" and e1.step == e2.step > 1
    _identical(e1.results, e2.results)

    diverging = _copy(base, record_every=5, divergence_bound=3e6)
    (d1, _), (d2, _) = _both(diverging)
    assert isinstance(d1, DivergenceError) and str(d1) == str(d2)
    assert d1.step % 5 and d1.step == d2.step
    _identical(d1.results, d2.results)

    def half_way(fraction):
        if fraction >= 0.5:
            interrupt.pending = KeyboardInterrupt
    (i1, m1), (i2, m2) = _both(base, progress=half_way)
    assert isinstance(i1, KeyboardInterrupt) and isinstance(i2, KeyboardInterrupt)
    _identical(i1.results, i2.results)
    assert i1.results.sizes["time"] == N // 2 + 1 and m1.status == m2.status


def test_without_a_compiler_the_python_loop_runs_with_the_same_results(
        native, monkeypatch, caplog, coupled_fmus):
    system = _copy(native[("modal", 1)], scheme=Scheme(), record_every=1)
    compiled = _Master(system, loop="compiled")
    ref = compiled.run()
    monkeypatch.setenv("CC", "no-such-compiler-cc")
    monkeypatch.setattr(fastloop, "_LIBRARY", None)
    with caplog.at_level(logging.INFO, logger="orchestrator.master"):
        for _ in range(2):
            m = _Master(system)
            _identical(ref, m.run())
            assert m.loop_used == "python"
    said = [r.message for r in caplog.records if "compiled loop is not available" in r.message]
    assert len(said) == 1 and "no-such-compiler-cc" in said[0]
    with pytest.raises(ValueError, match="loop = 'fast'; allowed: auto, python, compiled"):
        _Master(system, loop="fast")
    # the Python FMUs (pythonfmu) keep the Python loop
    from test_native import _system
    m = _Master(_system(coupled_fmus, "modal", 0, 0, n=20))
    m.run()
    assert m.loop_used == "python"

"""Drop-in FMUs: the exported systems run unchanged in libcosim (DNV OSP) and in
fmpy's SSP runner and give the orchestrator's Jacobi/hold result bit for bit.

The exported system is the one the orchestrator runs (``hydroelastic.studies.runs.wave_system``)
with ``force_interpolation = 0`` and the Jacobi/hold scheme; its step is a
multiple of 2**-9 s so that libcosim's nanosecond clock and the doubles of
the other masters give the FMUs the same (t_n, h) (see
``hydroelastic.export.libcosim_step``).
"""
import numpy as np
import pytest

pytest.importorskip("libcosimpy")

from hydroelastic import export as X# noqa: E402
from orchestrator.ssd import read_ssd                     # noqa: E402

N_STEPS = 200


@pytest.fixture(scope="module")
def build_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("export_build")


@pytest.fixture(scope="module")
def exports(tmp_path_factory, build_dir):
    out = tmp_path_factory.mktemp("exports")
    return {kind: X.export_system("paper_barge", kind, "both", out / kind, lambda_over_L=1.0,
                                  n_steps=N_STEPS, build_dir=build_dir)
            for kind in ("modal", "fem")}


@pytest.fixture(scope="module")
def jacobi(exports):
    """The orchestrator's Jacobi/hold run of each exported system (from the SSD read back)."""
    out = {}
    for kind, w in exports.items():
        out[kind] = X.run_jacobi(read_ssd(w["osp"].parent), n_steps=N_STEPS)
    return out


def _assert_same(c, what):
    print(f"\n{what}: {c['steps']} steps, max rel {c['max_rel']:.3e} ({c['signal']}), "
          f"{c['not_identical']} values not bit-identical")
    assert c["steps"] == N_STEPS
    assert c["max_rel"] <= 1e-9, c
    # measured: bit-identical (a non-dyadic step gave ~1e-13, see libcosim_step)
    assert c["not_identical"] == 0, c
    assert c["max_time_diff"] == 0.0


def test_exported_system_is_the_orchestrators_with_hold(exports):
    for kind, w in exports.items():
        s = w["system"]
        assert (s.scheme.kind, s.scheme.extrapolation) == ("jacobi", "hold")
        st = s.component("structure")
        assert st.parameters == {"force_interpolation": 0} and st.input_mode == "mean"
        hp = s.component("hydro").parameters
        assert set(hp) == {"wave_frequency", "wave_amplitude", "ramp_time"}
        assert s.step_size * 512 == round(s.step_size * 512)
        assert s.n_steps == N_STEPS
        n = X.expand_signals(s, ["hydro.F[*]"])
        assert len(s.connections) == 2 * len(n)
        # what the files say is what was exported
        for path in (w["osp"].parent, ):
            back = read_ssd(path)
            assert [(c.name, c.parameters) for c in back.components] == \
                [(c.name, c.parameters) for c in s.components]
            assert [str(c) for c in back.connections] == [str(c) for c in s.connections]
            assert (back.step_size, back.stop_time, back.scheme.kind) == \
                (s.step_size, s.stop_time, "jacobi")


def test_libcosim_step_is_exact_on_the_nanosecond_clock():
    for dt in (0.271097144, 0.1, 1e-3, 0.383):
        h = X.libcosim_step(dt)
        k = round(h * 1e9)
        assert abs(h - dt) <= 2 ** -10 + 1e-15
        assert int(h * 1e9) == k                 # libcosim's double -> ns truncation
        n = np.arange(100000, dtype=np.int64)
        t = (n * k) / 1e9                        # libcosim's double time points
        assert np.all(np.diff(t) == h)           # its communicationStepSize
        assert np.all(t == n * h)                # fmpy's / the master's t_n


@pytest.mark.parametrize("kind", ["modal", "fem"])
def test_libcosim_equals_orchestrator_jacobi(exports, jacobi, kind):
    w = exports[kind]
    ref = jacobi[kind]
    _assert_same(X.compare(X.run_libcosim(w["osp"].parent, loader="osp"), ref),
                 f"{kind}: libcosim OspSystemStructure.xml")
    _assert_same(X.compare(X.run_libcosim(w["ssp"], loader="ssp"), ref),
                 f"{kind}: libcosim .ssp")


@pytest.mark.parametrize("kind", ["modal", "fem"])
def test_fmpy_ssp_runner_equals_orchestrator_jacobi(exports, jacobi, kind):
    r = X.run_fmpy_ssp(exports[kind]["ssp"])
    assert r["rows"] == N_STEPS            # 'while time < stop_time' is exact with this step
    _assert_same(X.compare(r, jacobi[kind]), f"{kind}: fmpy.ssp.simulate_ssp")


def test_first_step_uses_the_initial_outputs(build_dir, tmp_path):
    """With outputs that are not zero after initialisation (no wave ramp), libcosim
    still equals the orchestrator (both feed the outputs after exitInitializationMode to
    the first step); fmpy's SSP runner starts every connector at 0.0."""
    s, _ = X.exported_system("paper_barge", "modal", n_steps=5, build_dir=build_dir,
                             hydro_parameters={"ramp_time": 0.0})
    ssp = X.write_ssp(s, tmp_path)
    osp = X.write_osp(s, tmp_path / "osp")
    sig = ["structure.v[1]", "hydro.F[1]"]
    ref = X.run_jacobi(s, sig)
    assert ref["structure.v[1]"][0] != 0.0
    c = X.compare(X.run_libcosim(osp.parent, sig), ref)
    assert c["not_identical"] == 0, c
    f = X.run_fmpy_ssp(ssp, sig)
    assert f["structure.v[1]"][0] == 0.0          # F = 0 held over the first step
    assert f["hydro.F[1]"][0] == ref["hydro.F[1]"][0]   # v(0) = 0 in both
    assert X.compare(f, ref)["max_rel"] > 1e-3


def test_exported_ssp_validates_and_its_fmus_pass(exports):
    from fmpy.ssp.ssd import read_ssd as fmpy_read_ssd
    for kind, w in exports.items():
        X.validate_ssd(w["ssp"])                         # SSP 1.0 schemas (fmpy's)
        X.validate_ssd(w["osp"].parent / "SystemStructure.ssd")
        ssd = fmpy_read_ssd(str(w["ssp"]), validate=True)
        assert {c.name for c in ssd.system.elements} == {"structure", "hydro"}
        with X.Exported(w["ssp"]) as e:
            for comp in e.system.components:
                assert X.variable_problems(comp.fmu_path) == [], comp.fmu_path
            units = X.expand_signals(e.system, ["structure.M[*]"])
            assert units
        text = (w["osp"]).read_text()
        assert 'xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure"' in text
        assert '<InitialValue variable="force_interpolation">' in text


def test_two_hydro_fmus_of_different_cases_in_one_execution(build_dir, tmp_path):
    """paper_barge's and a shorter barge's Hydro FMU (same code: they share the vendored
    modules) side by side in one libcosim execution give what each gives alone."""
    from hydroelastic.case import resolve
    from hydroelastic.build import build_hydro_fmu
    from hydroelastic.hydrodynamics.database import load_database
    from hydroelastic.studies.prepare import prepare
    toml = tmp_path / "short_barge.toml"
    toml.write_text('name = "short_barge"\n'
                    'description = "shorter barge for the two-case libcosim test"\n'
                    "hull = {length = 200.0, breadth = 30.0, draft = 4.0}\n"
                    "stiffness = {EI = 1e13}\n")
    case2 = resolve(str(toml))
    db2 = load_database(case2, "modal", coarse=True, progress=False)
    f2 = build_hydro_fmu(case2, "modal", tmp_path / "build", db2)
    f1 = prepare("paper_barge", "modal", build_dir=build_dir).hydro_fmu
    h, n = X.libcosim_step(0.25), 80
    iv = {"v[1]": 0.1, "v[3]": 0.02, "wave_frequency": 0.6, "ramp_time": 5.0}
    sig = lambda name: [f"{name}.F[{i}]" for i in range(1, 9)] + [f"{name}.eta"]
    alone_a = X.run_fmus_libcosim({"a": f1}, h, n, sig("a"), {"a": iv})
    alone_b = X.run_fmus_libcosim({"b": f2}, h, n, sig("b"), {"b": iv})
    both = X.run_fmus_libcosim({"a": f1, "b": f2}, h, n, sig("a") + sig("b"),
                               {"a": iv, "b": iv})
    for s in sig("a"):
        assert np.array_equal(both[s], alone_a[s]), s
    for s in sig("b"):
        assert np.array_equal(both[s], alone_b[s]), s
    # and they are different ships
    assert np.max(np.abs(alone_a["a.F[1]"] - alone_b["b.F[1]"])) > 0.1 * np.max(
        np.abs(alone_a["a.F[1]"]))

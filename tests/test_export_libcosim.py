"""Drop-in FMUs: the exported systems run unchanged in libcosim (DNV OSP) and in
fmpy's SSP runner and give the orchestrator's Jacobi/hold result bit for bit.

The exported system is the one the orchestrator runs (``hydroelastic.studies.runs.wave_system``)
with ``force_interpolation = 0`` and the Jacobi/hold scheme; its step is a
multiple of 2**-9 s so that libcosim's nanosecond clock and the doubles of
the other masters give the FMUs the same (t_n, h) (see
``hydroelastic.export.libcosim_step``).  The OSP-IS folder connects the interface by
port: an ``<modelName>_OspModelDescription.xml`` per FMU (a mechanical port per dof) and a
``VariableGroupConnection`` per dof in ``OspSystemStructure.xml``.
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
    """libcosim runs the OspSystemStructure.xml (the interface connected by port, see the
    OSP-IS tests below) and the .ssp bit-identically to the Jacobi run."""
    w = exports[kind]
    ref = jacobi[kind]
    r = X.run_libcosim(w["osp"].parent, loader="osp")
    diff = max(float(np.max(np.abs(r[k] - ref[k]))) for k in ref if k != "time")
    print(f"\n{kind}: port-connected libcosim vs Jacobi: max |difference| = {diff:.3e} "
          f"over {len(r['time'])} steps, {len(ref) - 1} signals")
    assert "VariableGroupConnection" in w["osp"].read_text()
    assert np.max(np.abs(r["structure.M[6]"])) > 0      # the coupling is real
    _assert_same(X.compare(r, ref), f"{kind}: libcosim OspSystemStructure.xml (ports)")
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


# --------------------------------------------------------------------------
# OSP-IS: an OspModelDescription per FMU, the interface connected by port
# --------------------------------------------------------------------------
OSP_MD = "{https://open-simulation-platform.com/OspModelDescription/1.0.0}"


def _ports(path):
    """{port name: (port tag, [(group tag, variable ref, unit)])} of an OSP model description."""
    from lxml import etree
    root = etree.parse(str(path)).getroot()
    assert root.tag == f"{OSP_MD}OspModelDescription" and root.get("version") == "1.0"
    out = {}
    for p in root.find(f"{OSP_MD}VariableGroups"):
        out[p.get("name")] = (p.tag[len(OSP_MD):], [
            (g.tag[len(OSP_MD):], v.get("ref"), v.get("unit"))
            for g in p for v in g.findall(f"{OSP_MD}Variable")])
    units = {u.get("name"): {k: int(u.find(f"{OSP_MD}BaseUnit").get(k))
                             for k in ("kg", "m", "s", "rad")}
             for u in root.iter(f"{OSP_MD}Unit")}
    return out, units


@pytest.mark.parametrize("kind", ["modal", "fem"])
def test_osp_model_descriptions_name_the_fmus_variables(exports, kind):
    """Each FMU has its <modelName>_OspModelDescription.xml beside it: a port per interface
    dof named after the FMU's dof names, F[i] with v[i], Hydro's force an output and the
    structure's an input (velocities the other way), the units the modelDescription's."""
    from fmpy import read_model_description
    osp = exports[kind]["osp"].parent
    expected_names = {"modal": ["heave", "pitch"] + [f"elastic_{k}" for k in range(1, 7)]}
    mds = {}
    for comp in ("hydro", "structure"):
        fmu = next(c.fmu_path for c in read_ssd(osp).components if c.name == comp)
        md = read_model_description(str(fmu))
        path = osp / f"{md.modelName}_OspModelDescription.xml"
        assert path.is_file()
        assert X.model_description_problems(path, fmu) == []
        names = X.dof_names(fmu)
        if kind in expected_names:
            assert names == expected_names[kind]
        else:
            assert names == [f"node_{k}" for k in range(1, len(names) + 1)]
        ports, units = _ports(path)
        assert list(ports) == [f"dof_{n}" for n in names if n != "pitch"] + (
            ["dof_pitch"] if "pitch" in names else [])        # linear ports first
        variables = {v.name: v for v in md.modelVariables}
        udefs = {u.name: u.baseUnit for u in md.unitDefinitions}
        for i, n in enumerate(names, start=1):
            tag, groups = ports[f"dof_{n}"]
            angular = n == "pitch"
            assert tag == ("AngularMechanicalPort" if angular else "LinearMechanicalPort")
            assert [g[:2] for g in groups] == [
                ("Torque" if angular else "Force", f"F[{i}]"),
                ("AngularVelocity" if angular else "LinearVelocity", f"v[{i}]")]
            (_, f, f_unit), (_, v, v_unit) = groups
            force_out = comp == "hydro"
            assert variables[f].causality == ("output" if force_out else "input")
            assert variables[v].causality == ("input" if force_out else "output")
            assert (f_unit, v_unit) == (variables[f].unit, variables[v].unit)
            assert (f_unit, v_unit) == (("N.m", "rad/s") if angular else ("N", "m/s"))
        for u, base in units.items():
            assert base == {k: getattr(udefs[u], k) for k in base}, u
        mds[comp] = md
    # the system structure connects the ports, and nothing else
    from lxml import etree
    root = etree.parse(str(exports[kind]["osp"])).getroot()
    ns = "{http://opensimulationplatform.com/MSMI/OSPSystemStructure}"
    assert root.findall(f"{ns}Connections/{ns}VariableConnection") == []
    vgcs = [[(e.get("simulator"), e.get("name")) for e in c]
            for c in root.iterfind(f"{ns}Connections/{ns}VariableGroupConnection")]
    assert vgcs == [[("hydro", f"dof_{n}"), ("structure", f"dof_{n}")]
                    for n in X.dof_names(next(c.fmu_path for c in read_ssd(osp).components))]
    assert X.osp_problems(exports[kind]["osp"]) == []


@pytest.mark.parametrize("kind", ["modal", "fem"])
def test_scalar_osp_export_equals_orchestrator_jacobi(exports, jacobi, kind, tmp_path):
    """``write_osp`` without ports (what ``osp_connections = "variables"`` writes: scalar
    VariableConnections, no OSP model descriptions) still runs bit-identically."""
    s = exports[kind]["system"]
    osp = X.write_osp(s, tmp_path / "osp")
    assert not list(osp.parent.glob("*_OspModelDescription.xml"))
    assert "VariableGroupConnection" not in osp.read_text()
    assert X.osp_problems(osp) == []
    r = X.run_libcosim(osp.parent, loader="osp")
    ref = jacobi[kind]
    print(f"\n{kind}: max |libcosim - Jacobi| = "
          f"{max(np.max(np.abs(r[k] - ref[k])) for k in ref if k != 'time'):.3e}")
    _assert_same(X.compare(r, ref), f"{kind}: libcosim OspSystemStructure.xml, scalar")


def _libcosim_refuses(osp):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)
    with pytest.raises(AssertionError) as e:          # libcosimpy 0.0.6's way to fail
        CosimExecution.from_osp_config_file(str(osp))
    return str(e.value)


def test_osp_check_fails_on_a_wrong_model_description(exports, tmp_path):
    """The checks can fail: a port naming a variable the FMU lacks, a unit that is not the
    FMU's, swapped causalities; and a port connected on top of its scalar connections
    (libcosim refuses the first and the last as well)."""
    import shutil
    src = exports["modal"]["osp"].parent
    osp = tmp_path / "bad"
    shutil.copytree(src, osp)
    hydro_md = osp / "Hydro_OspModelDescription.xml"
    hydro_fmu = next(c.fmu_path for c in read_ssd(osp).components if c.name == "hydro")
    good = hydro_md.read_text()
    hydro_md.write_text(good.replace('ref="F[1]"', 'ref="F[99]"'))
    probs = X.model_description_problems(hydro_md, hydro_fmu)
    assert len(probs) == 1 and "'F[99]'" in probs[0] and "does not have" in probs[0], probs
    assert any("F[99]" in p for p in X.osp_problems(osp / "OspSystemStructure.xml"))
    assert "No such variable: hydro:F[99]" in _libcosim_refuses(osp / "OspSystemStructure.xml")

    hydro_md.write_text(good.replace('<Variable ref="F[3]" unit="N"',
                                     '<Variable ref="F[3]" unit="kN"'))
    probs = X.model_description_problems(hydro_md, hydro_fmu)
    assert probs and "unit 'kN'" in probs[0], probs

    swapped = good.replace('ref="F[3]"', 'ref="@"').replace('ref="v[3]"', 'ref="F[3]"') \
        .replace('ref="@"', 'ref="v[3]"')
    hydro_md.write_text(swapped)
    probs = X.model_description_problems(hydro_md, hydro_fmu)
    assert any("not a Force" in p for p in probs) and any("not a LinearVelocity" in p
                                                          for p in probs), probs

    # scalar connections and the port connections together: each input twice
    hydro_md.write_text(good)
    s = read_ssd(osp)
    tree = X.osp_tree(s, osp)
    conns = tree.getroot().find("Connections")
    conns.extend(X.osp_tree(s, osp, X.interface_ports(s)).getroot().find("Connections"))
    tree.write(osp / "OspSystemStructure.xml", encoding="UTF-8", xml_declaration=True)
    probs = X.osp_problems(osp / "OspSystemStructure.xml")
    assert any("input structure.F[1] is already connected" in p for p in probs), probs
    assert "already connected" in _libcosim_refuses(osp / "OspSystemStructure.xml")

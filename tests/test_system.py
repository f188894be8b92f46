"""Tests of orchestrator.system: validation, connect_arrays and the SSP 1.0 SSD form.

The written ``SystemStructure.ssd`` is validated against the SSP 1.0 XML
schemas shipped with fmpy (``fmpy/ssp/schema``) using lxml (a dependency of
fmpy), and read back to the same System.  No FMU is needed here; running a
system read from an SSD is tested in test_master.py.
"""
import math
import zipfile
from pathlib import Path

import fmpy
import pytest

from orchestrator.ssd import NS, read_ssd, write_ssd
from orchestrator.system import (Component, Connection, Scheme, System,
                                 SystemDescriptionError, connect_arrays,
                                 match_variables)

etree = pytest.importorskip("lxml.etree")
SCHEMA_DIR = Path(fmpy.__file__).parent / "ssp" / "schema"


def toy_system(root: Path, **kw) -> System:
    """A system with two components, array connections and every parameter type."""
    comps = [
        Component("structure", root / "fmus" / "my structure.fmu",
                  {"m": 1.5, "k": 4, "x0": -0.25, "flag": True,
                   "label": 'a <b> & "c" \u00e9', "big": 1e300, "tiny": 5e-324}),
        Component("fluid", root / "fluid.fmu",
                  {"c": 0.5, "fail_time": math.inf, "n": -3, "on": False}, input_mode="end"),
    ]
    conns = (connect_arrays("structure", "v", "fluid", "v", 3)
             + connect_arrays("fluid", "F", "structure", "F", 3))
    args = dict(components=comps, connections=conns, start_time=0.0, stop_time=4.0,
                step_size=0.01,
                scheme=Scheme("iterative", ["fluid", "structure"], "quadratic", "constant",
                              0.7, 1e-9, 7, iteration="gauss-seidel"),
                record=["structure.M[*]", "fluid.F[1]", "structure.x?"], record_every=3,
                divergence_bound=1e9, name="toy")
    args.update(kw)
    return System(**args)


def good_components():
    return [Component("a", "a.fmu"), Component("b", "b.fmu")]


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, words", [
    (dict(kind="gauss"), ["Scheme.kind", "'gauss'", "'jacobi'", "'gauss-seidel'", "'iterative'"]),
    (dict(extrapolation="cubic"), ["Scheme.extrapolation", "'cubic'", "'hold'", "'quadratic'"]),
    (dict(relaxation="broyden"), ["Scheme.relaxation", "'broyden'", "'aitken'", "'iqn-ils'"]),
    (dict(reuse=-1), ["Scheme.reuse", "-1", ">= 0"]),
    (dict(filter_tolerance=0.0), ["Scheme.filter_tolerance", "0.0", "> 0.0"]),
    (dict(omega0=0.0), ["Scheme.omega0", "0.0", "> 0.0"]),
    (dict(omega0=2.5), ["Scheme.omega0", "2.5", "<= 2.0"]),
    (dict(tolerance=-1.0), ["Scheme.tolerance", "-1.0"]),
    (dict(max_iterations=0), ["Scheme.max_iterations", "0", ">= 1"]),
    (dict(max_iterations=2.5), ["Scheme.max_iterations", "2.5", "integer"]),
    (dict(order="ab"), ["Scheme.order", "'ab'", "list"]),
    (dict(iteration="newton"), ["Scheme.iteration", "'newton'", "'jacobi'", "'gauss-seidel'"]),
])
def test_scheme_validation_names_field_value_and_allowed(kwargs, words):
    with pytest.raises(SystemDescriptionError) as info:
        Scheme(**kwargs)
    for word in words:
        assert word in str(info.value)


@pytest.mark.parametrize("kwargs, words", [
    (dict(step_size=0.03), ["step_size = 0.03", "1.0", "33.3333", "0.030303", "33 steps"]),
    (dict(step_size=0.0), ["System.step_size", "> 0.0"]),
    (dict(stop_time=0.0), ["System.stop_time", "start_time"]),
    (dict(start_time=math.nan), ["System.start_time", "finite"]),
    (dict(record_every=0), ["System.record_every", ">= 1"]),
    (dict(divergence_bound=-1.0), ["System.divergence_bound", "-1.0"]),
    (dict(record=["a.x", "c.y"]), ["System.record entry 'c.y'", "'c'", "not a component"]),
    (dict(record=["novariable"]), ["System.record entry", "'novariable'", "component.variable"]),
    (dict(record="a.x"), ["System.record", "list"]),
    (dict(scheme=Scheme(order=["a"])), ["Scheme.order", "missing: ['b']"]),
    (dict(scheme=Scheme(order=["a", "b", "c"])), ["Scheme.order", "unknown: ['c']"]),
    (dict(connections=[Connection("a", "y", "x", "u")]), ["to_component = 'x'", "not a component"]),
    (dict(connections=[Connection("a", "y", "b", "u"), Connection("a", "z", "b", "u")]),
     ["b.u is fed twice", "a.y -> b.u", "a.z -> b.u"]),
    (dict(components=[Component("a", "a.fmu"), Component("a", "b.fmu")]), ["duplicate", "'a'"]),
    (dict(components=[]), ["System.components", "non-empty"]),
])
def test_system_validation_names_field_value_and_allowed(kwargs, words):
    args = dict(components=good_components(), stop_time=1.0, step_size=0.01)
    args.update(kwargs)
    with pytest.raises(SystemDescriptionError) as info:
        System(**args)
    for word in words:
        assert word in str(info.value), str(info.value)


@pytest.mark.parametrize("args, words", [
    (("a.b", "x.fmu"), ["Component.name", "'a.b'", "'.'"]),
    (("a", "x.fmu", {"p": [1, 2]}), ["parameters['p']", "list", "float, int, bool, str"]),
    (("a", "x.fmu", {"p": math.nan}), ["parameters['p']", "nan"]),
    (("a", "x.fmu", {"p": 2 ** 40}), ["parameters['p']", "int32"]),
    (("a", "x.fmu", {}, "middle"), ["input_mode", "'middle'", "'mean'", "'end'"]),
    (("a", 3.0), ["fmu_path", "3.0"]),
])
def test_component_validation(args, words):
    with pytest.raises(SystemDescriptionError) as info:
        Component(*args)
    for word in words:
        assert word in str(info.value), str(info.value)


def test_connection_to_itself_is_refused():
    with pytest.raises(SystemDescriptionError, match="cannot feed itself"):
        Connection("a", "y", "a", "u")


def test_valid_system_normalises_numbers():
    sys_ = System(good_components(), start_time=0, stop_time=2, step_size=0.5)
    assert isinstance(sys_.start_time, float) and sys_.n_steps == 4
    assert sys_.stepping_order == ["a", "b"]
    comp = Component("c", "c.fmu", {"i": __import__("numpy").int64(3)})
    assert comp.parameters == {"i": 3} and type(comp.parameters["i"]) is int


def test_connect_arrays():
    conns = connect_arrays("structure", "v", "hydro", "v", 3)
    assert [str(c) for c in conns] == ["structure.v[1] -> hydro.v[1]",
                                       "structure.v[2] -> hydro.v[2]",
                                       "structure.v[3] -> hydro.v[3]"]
    assert connect_arrays("a", "y", "b", "u", 2, start=0)[1] == Connection("a", "y[1]", "b", "u[1]")
    with pytest.raises(SystemDescriptionError, match="n = 0"):
        connect_arrays("a", "y", "b", "u", 0)
    with pytest.raises(SystemDescriptionError, match="without brackets"):
        connect_arrays("a", "y[1]", "b", "u", 2)


def test_signal_glob_brackets_are_literal():
    names = ["M[1]", "M[2]", "M[10]", "Mx", "M", "N[1]", "M[1].a"]
    assert match_variables("M[*]", names) == ["M[1]", "M[2]", "M[10]"]
    assert match_variables("M[?]", names) == ["M[1]", "M[2]"]
    assert match_variables("*[1]", names) == ["M[1]", "N[1]"]
    assert match_variables("M", names) == ["M"]


# --------------------------------------------------------------------------
# SSD
# --------------------------------------------------------------------------
def _schema(name):
    return etree.XMLSchema(etree.parse(str(SCHEMA_DIR / name)))


def test_ssd_validates_against_the_ssp_schemas(tmp_path):
    path = write_ssd(toy_system(tmp_path), tmp_path / "out")
    assert path == tmp_path / "out" / "SystemStructure.ssd"
    doc = etree.parse(str(path))
    ssd_schema = _schema("SystemStructureDescription.xsd")
    assert ssd_schema.validate(doc), ssd_schema.error_log
    # ParameterValues hold xs:any (processContents="lax"): validate the inline
    # ssv:ParameterSet elements against their own schema as well
    ssv_schema = _schema("SystemStructureParameterValues.xsd")
    psets = doc.findall(".//{%s}ParameterSet" % NS["ssv"])
    assert len(psets) == 2
    for pset in psets:
        assert ssv_schema.validate(etree.ElementTree(pset)), ssv_schema.error_log


def test_ssd_structure(tmp_path):
    path = write_ssd(toy_system(tmp_path), tmp_path / "out" / "toy.ssd")
    doc = etree.parse(str(path))
    ns = {k: v for k, v in NS.items()}
    comps = doc.findall("ssd:System/ssd:Elements/ssd:Component", ns)
    assert [c.get("name") for c in comps] == ["structure", "fluid"]
    assert comps[0].get("type") == "application/x-fmu-sharedlibrary"
    assert comps[0].get("source") == "../fmus/my%20structure.fmu"   # relative, URI-escaped
    assert comps[1].get("source") == "../fluid.fmu"
    kinds = {(c.get("name"), c.get("kind")) for c in comps[0].findall("ssd:Connectors/ssd:Connector", ns)}
    assert kinds == {("v[1]", "output"), ("v[2]", "output"), ("v[3]", "output"),
                     ("F[1]", "input"), ("F[2]", "input"), ("F[3]", "input")}
    assert comps[0].find("ssd:Connectors/ssd:Connector/ssc:Real", ns) is not None
    assert len(doc.findall("ssd:System/ssd:Connections/ssd:Connection", ns)) == 6
    exp = doc.find("ssd:DefaultExperiment", ns)
    assert (exp.get("startTime"), exp.get("stopTime")) == ("0.0", "4.0")
    ann = exp.find("ssd:Annotations/ssc:Annotation", ns)
    assert ann.get("type") == "org.hydroelastic.master"
    master = ann.find("hm:Master", ns)
    assert master.get("stepSize") == "0.01"
    assert master.find("hm:Scheme", ns).get("kind") == "iterative"
    assert [r.get("signal") for r in master.findall("hm:Record", ns)] == [
        "structure.M[*]", "fluid.F[1]", "structure.x?"]
    real = doc.find(".//ssv:Parameter[@name='fail_time']/ssv:Real", ns)
    assert real.get("value") == "INF"


def test_ssd_round_trip(tmp_path):
    system = toy_system(tmp_path.resolve())
    back = read_ssd(write_ssd(system, tmp_path / "out"))
    assert back == system
    # types survive (bool is not int, int is not float)
    assert type(back.components[0].parameters["flag"]) is bool
    assert type(back.components[0].parameters["k"]) is int
    assert back.components[0].parameters["tiny"] == 5e-324
    assert back.components[1].parameters["fail_time"] == math.inf
    # reading the folder works too
    assert read_ssd(tmp_path / "out") == system


def test_ssd_round_trip_defaults(tmp_path):
    system = System([Component("a", tmp_path / "a.fmu"), Component("b", tmp_path / "b.fmu")],
                    stop_time=1.0, step_size=0.25)
    assert read_ssd(write_ssd(system, tmp_path)) == system


def test_fmpy_reads_the_ssd(tmp_path):
    """fmpy's own SSP reader (which validates too) understands the file."""
    from fmpy.ssp.ssd import read_ssd as fmpy_read_ssd
    path = write_ssd(toy_system(tmp_path), tmp_path / "SystemStructure.ssd")
    ssp = tmp_path / "toy.ssp"
    with zipfile.ZipFile(ssp, "w") as zf:
        zf.write(path, "SystemStructure.ssd")
    ssd = fmpy_read_ssd(str(ssp))
    assert [e.name for e in ssd.system.elements] == ["structure", "fluid"]
    assert len(ssd.system.connections) == 6
    # (fmpy 0.3.32 does not parse ssd:DefaultExperiment: nothing to compare there)


def test_read_ssd_errors(tmp_path):
    path = write_ssd(toy_system(tmp_path), tmp_path)
    text = path.read_text(encoding="utf-8")
    bad = tmp_path / "bad" / "SystemStructure.ssd"
    bad.parent.mkdir()
    bad.write_text(text.replace('kind="iterative"', 'kind="explicit"'), encoding="utf-8")
    with pytest.raises(SystemDescriptionError, match="Scheme.kind = 'explicit'"):
        read_ssd(bad)
    start = text.index("<ssd:Annotations>", text.index("<ssd:DefaultExperiment"))
    end = text.index("</ssd:Annotations>", start) + len("</ssd:Annotations>")
    bad.write_text(text[:start] + text[end:], encoding="utf-8")
    with pytest.raises(SystemDescriptionError, match="stepSize"):
        read_ssd(bad)
    with pytest.raises(SystemDescriptionError, match="cannot read"):
        read_ssd(tmp_path / "missing.ssd")

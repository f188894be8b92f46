"""FMI Cross-Check artefacts, the variables/units table and the export commands."""
import numpy as np
import pytest

from hydroelastic import export as X
from hydroelastic.cli import main


@pytest.fixture(scope="module")
def build_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("artefact_build")


def test_cross_check_command_writes_what_fmpy_reproduces(build_dir, tmp_path):
    """``hydroelastic cross-check`` writes the Cross-Check layout for the three FMUs and
    re-simulates each with fmpy.simulate_fmu from its _in.csv / _ref.opt (exit code 0
    only if every _ref.csv is reproduced and the FMU has no metadata problem)."""
    from fmpy.util import read_csv, read_ref_opt_file
    out = tmp_path / "xc"
    assert main(["cross-check", "--out", str(out), "--steps", "120",
                 "--build-dir", str(build_dir)]) == 0
    root = out / "fmus" / "2.0" / "cs" / "linux64" / "hydroelastic"
    (version,) = [p.name for p in root.iterdir()]
    for model in X.CROSS_CHECK_MODELS:
        d = root / version / model
        for suffix in (".fmu", "_ref.csv", "_in.csv", "_ref.opt"):
            assert (d / f"{model}{suffix}").is_file()
        assert (d / "ReadMe.md").is_file()
        opts = read_ref_opt_file(str(d / f"{model}_ref.opt"))
        ref, inp = read_csv(str(d / f"{model}_ref.csv")), read_csv(str(d / f"{model}_in.csv"))
        assert len(ref) == len(inp) == 121
        assert np.isclose(ref["time"][-1], opts["StopTime"])
        assert opts["StepSize"] * 512 == round(opts["StepSize"] * 512)
        names = set(ref.dtype.names)
        assert ("M[6]" in names) if model.startswith("Structure") else ("F[1]" in names)
        assert np.max(np.abs(ref["M[6]" if model.startswith("Structure") else "F[1]"])) > 0
        c = X.check_cross_check(d)
        assert c["ok"] and c["rows"] == 121 and c["max_time_diff"] < 1e-12, c


def test_fmu_table_lists_every_variable_with_its_unit(build_dir):
    from fmpy import read_model_description
    fmus = X.default_fmus("paper_barge", build_dir)
    text = X.fmu_table(fmus)
    for title, fmu in fmus.items():
        assert X.variable_problems(fmu) == [], fmu
        rows = X.variable_rows(fmu)
        md = read_model_description(str(fmu))
        # every variable is in exactly one row (arrays grouped)
        count = 0
        for r in rows:
            count += int(r["name"].split("..")[1].rstrip("]")) if ".." in r["name"] else 1
            if r["type"] == "Real":
                assert r["unit"] != "-", r
            assert r["description"], r
        assert count == len(md.modelVariables)
        assert f"### {title}" in text
    assert "| `F[1..8]` | input | continuous | Real | N; N.m at [2] |" in text
    assert "| `M[1..11]` | output | continuous | Real | N.m |" in text


def test_export_system_and_cosim_commands(build_dir, tmp_path, capsys):
    pytest.importorskip("libcosimpy")
    out = tmp_path / "exp"
    assert main(["export-system", "--case", "paper_barge", "--structure", "modal",
                 "--format", "both", "--out", str(out), "--t-end", "10",
                 "--build-dir", str(build_dir)]) == 0
    (ssp,) = out.glob("*.ssp")
    (osp,) = out.glob("*_osp/OspSystemStructure.xml")
    assert sorted(p.name for p in osp.parent.glob("*_OspModelDescription.xml")) == [
        "Hydro_OspModelDescription.xml", "StructureModal_OspModelDescription.xml"]
    assert X.osp_problems(osp) == []
    scalar = tmp_path / "exp_scalar"
    assert main(["export-system", "--case", "paper_barge", "--structure", "modal",
                 "--format", "osp", "--osp-connections", "variables", "--out", str(scalar),
                 "--t-end", "10", "--build-dir", str(build_dir)]) == 0
    (osp_s,) = scalar.glob("*_osp/OspSystemStructure.xml")
    assert not list(osp_s.parent.glob("*_OspModelDescription.xml"))
    assert "VariableGroupConnection" not in osp_s.read_text()
    assert main(["cosim", "--system", str(ssp), "--compare", "--out",
                 str(tmp_path / "cosim.csv")]) == 0
    assert main(["cosim", "--system", str(osp.parent), "--steps", "5"]) == 0
    text = capsys.readouterr().out
    assert "74 steps of 0.134765625 s" in text          # the default T/100
    assert "libcosim vs orchestrator Jacobi/hold: 74 steps, max relative difference " \
           "0.000e+00" in text
    assert "fmpy SSP runner vs orchestrator Jacobi/hold: 74 steps, max relative " \
           "difference 0.000e+00" in text
    assert (tmp_path / "cosim.csv").read_text().startswith('"time","structure.M[1]"')

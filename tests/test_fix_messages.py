"""Messages that say what to fix (issue 22, section 4), through the real command line: a
range printed as allowed is the range accepted, the scatter file's fields checked before
the batch, the key the user wrote named, no figure names printed without figures."""
import shutil
from pathlib import Path

import pytest

from test_os_faults import _check, _clean, _main, _scatter

ROOT = Path(__file__).resolve().parents[1]


def test_printed_tp_bound_is_accepted(capsys, tmp_path):
    """The lower Tp bound printed is itself accepted, and --no-figures names no figure."""
    out = tmp_path / "o"
    line = _check(["sea-states", "--structure", "modal", "--scatter",
                   _scatter(tmp_path, "1.0,9.0,180,120,a\n"), "--out", str(out)], capsys, 2,
                  "allowed Tp ")
    tp = line.split("allowed Tp ")[1].split("-")[0]
    assert float(tp) > 9.0
    code, o, err = _main(["sea-states", "--structure", "modal", "--no-figures", "--scatter",
                          _scatter(tmp_path, f"1.0,{tp},180,120,a\n"), "--out", str(out)],
                         capsys)
    assert code == 0, err[-1500:]
    _clean(o + err)
    assert ".png" not in o and not list(out.glob("*.png"))


@pytest.mark.parametrize("seed, n_seeds, needle", [
    ("-1", "1", "seed = '-1'; allowed an integer 0-2147483647"),
    ("2147483648", "1", "seed = '2147483648'; allowed an integer 0-2147483647"),
    ("1.5", "1", "seed = '1.5'; allowed an integer"),
    ("2147483647", "2", "runs seeds up to 2147483648; allowed: at most 2147483647"),
])
def test_seeds_checked_before_the_batch(capsys, tmp_path, seed, n_seeds, needle):
    out = tmp_path / "o"
    f = _scatter(tmp_path, f"1.0,10,180,120,a,1\n1.0,10,180,120,b,{seed}\n".replace(
        ",1\n", ",1,1\n", 1).replace(f",{seed}\n", f",{seed},{n_seeds}\n"),
        head="Hs,Tp,heading_deg,duration_s,name,seed,n_seeds")
    _check(["sea-states", "--structure", "modal", "--scatter", f, "--out", str(out)], capsys,
           2, "row 3", needle)
    assert not list(out.glob("vbm_*")) and not (out / "sea_states.jsonl").exists()


@pytest.mark.parametrize("where, needle", [("folder", "is a folder"),
                                           ("/dev/null", "is not a regular file")])
def test_scatter_that_is_not_a_file(capsys, tmp_path, where, needle):
    path = tmp_path if where == "folder" else where
    _check(["sea-states", "--structure", "modal", "--scatter", str(path), "--out",
            str(tmp_path / "o")], capsys, 2, "scatter file", needle, "give a CSV file")


def test_a_record_too_long_is_refused_before_the_batch(capsys, tmp_path):
    out = tmp_path / "o"
    f = _scatter(tmp_path, "1.0,10,180,120,a\n1.0,10,180,1e9,b\n")
    _check(["sea-states", "--structure", "modal", "--scatter", f, "--out", str(out)], capsys,
           2, "sea state 'b' (row 3", "5e+09 steps", "allowed: duration_s <= 1e+06 s")
    assert not list(out.glob("vbm_*"))


def test_mass_table_names_per_length(capsys, tmp_path):
    text = (ROOT / "hydroelastic/cases/paper_barge.toml").read_text().replace(
        'kind = "displacement" # m(x) = rho B T: floats level at the draft',
        'kind = "table"\nx = [0.0, 143.3, 286.6]\nper_length = [1.2e5, 0.0, 1.2e5]')
    (tmp_path / "c.toml").write_text(text)
    line = _check(["modes", "--case", str(tmp_path / "c.toml")], capsys, 2,
                  "mass.per_length[1] = 0.0 must be > 0")
    assert "value" not in line


def _issc(tmp_path, mesh_scale=1.0):
    """The ISSC case beside its data, the mesh's coordinates x ``mesh_scale``."""
    src = ROOT / "hydroelastic/cases"
    shutil.copytree(src / "data", tmp_path / "data")
    if mesh_scale != 1.0:
        hst = tmp_path / "data/issc2021_6750teu/hull_model_scale.hst"
        lines, coords = [], False
        for ln in hst.read_text().splitlines():
            parts = ln.split()
            if parts and parts[0].isalpha():
                coords = parts[0].upper().startswith("COORD")
            elif coords and len(parts) == 4:
                ln = " ".join([parts[0]] + [repr(float(v) * mesh_scale) for v in parts[1:]])
            lines.append(ln)
        hst.write_text("\n".join(lines) + "\n")
    return (src / "issc_6750teu.toml").read_text()


@pytest.mark.parametrize("units", ["model-scale metres", "millimetres"])
def test_full_scale_beam_end_on_a_model_mesh(capsys, tmp_path, units):
    text = _issc(tmp_path, 1.0 if units == "model-scale metres" else 1000.0)
    if units == "millimetres":                       # a mm mesh: ends in mm, scale 0.065
        text = text.replace("scale = 65.0", "scale = 0.065").replace(
            "x_aft = -0.0891312", "x_aft = -89.1312")
    text = text.replace("x_fore = 4.539", "x_fore = 295.0")      # full-scale metres
    (tmp_path / "c.toml").write_text(text)
    line = _check(["modes", "--case", str(tmp_path / "c.toml")], capsys, 2,
                  "hull.x_fore = 295", "full-scale metres?", "x_fore = ")
    assert "output section" not in line and "trim" not in line

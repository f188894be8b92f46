"""Numbers the project produced before its packages were rearranged (commit 557c4c1).

The midship VBM of the default runs is pinned in test_coupled.py and the libcosim
bit-identity in test_export_libcosim.py; here: three cells of the coupling study,
and the FMU build key that must not move when only the application changes.
"""
import hashlib
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def prepared():
    from hydroelastic.studies.prepare import prepare
    return prepare("paper_barge", "modal")


# the stable cell's vbm: 741740764.4479226 before the force-summation section loads (issue 21,
# +1.08e-4: the modal damping's internal moment, tests/test_coupled.py PINNED_REL)
@pytest.mark.parametrize("variant, scheme, scale, pinned", [
    ("hydro", "gs-linear", 0.4, dict(status="diverged", t_diverged=4.877485918999556,
                                     mean_iterations=1.0, max_iterations=1)),
    ("hydro", "aitken", 1.0, dict(status="diverged", t_diverged=10.83885759777679,
                                  mean_iterations=25.58974358974359, max_iterations=50)),
    ("structure", "gs-linear", 1.0, dict(status="stable", vbm=741820697.1435169,
                                         mean_iterations=1.0, max_iterations=1)),
])
def test_coupling_study_cell_is_what_it_was(prepared, variant, scheme, scale, pinned):
    from hydroelastic.studies import lab
    p = prepared
    row = lab.run_cell(p.structure_fmu, p.hydro_fmu, p.case, variant=variant, scheme=scheme,
                       steps_per_period=50, scale=scale)
    for key, value in pinned.items():
        if isinstance(value, float):
            assert row[key] == pytest.approx(value, rel=1e-12, abs=0), key
        else:
            assert row[key] == value, key
    if pinned["status"] == "diverged":
        assert math.isnan(row["vbm"])


def _sha(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


_BUILD = """
import sys, logging
logging.basicConfig(level=logging.INFO, format="%(message)s")
from hydroelastic.build import build_hydro_fmu
from hydroelastic.hydrodynamics.database import load_database
db = load_database("paper_barge", "modal", build=False)
print(build_hydro_fmu("paper_barge", "modal", sys.argv[1], db))
"""


def _build_in(src: Path, out: Path) -> str:
    env = dict(os.environ, PYTHONPATH=str(src))
    r = subprocess.run([sys.executable, "-c", _BUILD, str(out)], cwd=src, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stderr


def test_an_edit_to_the_bem_code_rebuilds_no_fmu(tmp_path):
    """The Hydro FMU of a source tree whose BEM module changed is byte-identical (not even
    rebuilt); an edit to the radiation runtime rebuilds it (so the check can fail)."""
    src = tmp_path / "src"
    for pkg in ("fmus", "orchestrator", "hydroelastic"):
        shutil.copytree(ROOT / pkg, src / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    out = tmp_path / "build"
    log = _build_in(src, out)
    fmu = out / "paper_barge_hydro_modal.fmu"
    assert "built" in log
    before, mtime = _sha(fmu), fmu.stat().st_mtime_ns
    with (src / "hydroelastic" / "hydrodynamics" / "bem.py").open("a") as fh:
        fh.write("\n# an edit to the BEM code\nBEM_EDIT = 1\n")
    log = _build_in(src, out)
    assert "up to date" in log and _sha(fmu) == before and fmu.stat().st_mtime_ns == mtime
    with (src / "fmus" / "hydro" / "radiation.py").open("a") as fh:
        fh.write("\n# an edit to the runtime\n")
    log = _build_in(src, out)
    assert "built" in log and _sha(fmu) != before


def test_fmus_vendor_the_runtime_only(tmp_path):
    import zipfile
    from fmus.build import runtime_files
    from hydroelastic.build import build_structure_fmu
    fmu = build_structure_fmu("paper_barge", "modal", tmp_path)
    with zipfile.ZipFile(fmu) as z:
        vendored = sorted(Path(*Path(n).parts[2:]).as_posix() for n in z.namelist()
                          if n.startswith("resources/hecore_") and n.endswith(".py"))
    assert vendored == sorted(p.as_posix() for p in runtime_files())
    assert not any(v.startswith(("hydroelastic", "orchestrator")) or "build.py" in v
                   for v in vendored)

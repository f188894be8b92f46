"""The worked examples run as a user runs them and print what they promise."""
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _run(name, *args, cwd):
    r = subprocess.run([sys.executable, str(EXAMPLES / name), *args], cwd=cwd,
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    return r.stdout


def test_quick_run(tmp_path):
    out = _run("quick_run.py", cwd=tmp_path)
    assert "midship VBM 7.418" in out and "(FD 7.4" in out


def test_sea_state(tmp_path):
    out = _run("sea_state.py", str(tmp_path / "ss"), cwd=tmp_path)
    assert "hs3_tp10: midship VBM std" in out
    assert (tmp_path / "ss" / "sea_states.csv").is_file()


def test_own_ship(tmp_path):
    out = _run("own_ship.py", str(tmp_path / "own"), cwd=tmp_path)
    assert "case small_barge" in out and "midship VBM" in out
    assert list((tmp_path / "own").glob("*.nc"))


def test_api_reference_builds_without_warnings(tmp_path):
    """docs/build_api.py: every module's docstrings through pdoc, warnings as errors."""
    r = subprocess.run([sys.executable, str(EXAMPLES.parent / "docs" / "build_api.py"),
                        str(tmp_path / "api")], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    for page in ("hydroelastic/studies/sweeps.html", "orchestrator/master.html",
                 "fmus/hydro/radiation.html"):
        assert (tmp_path / "api" / page).stat().st_size > 2000, page

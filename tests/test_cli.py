"""The command line as a user runs it (subprocesses of the installed entry point)."""
import subprocess
import sys

import pytest


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "hydroelastic", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


def test_demo_writes_the_six_figures(tmp_path):
    r = _cli("demo", "--lambdas", "0.8:1.2:3", "--out", str(tmp_path / "demo"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    for name in ("fig5_vbm_rao", "fig6_vbm_time", "fig7_vbm_along", "fig8_vsf_rao",
                 "fig9_vsf_time", "fig10_vsf_along"):
        assert (tmp_path / "demo" / f"{name}.png").stat().st_size > 10_000
    assert "midship VBM" in r.stdout and "rao.csv" in r.stdout
    import csv
    rows = list(csv.DictReader((tmp_path / "demo" / "rao.csv").open()))
    assert len(rows) == 6 and {"lambda_over_L [-]", "omega [rad/s]", "heave [-]", "pitch [-]",
                               "M_nd@0.500 [-]", "V_nd@0.250 [-]", "M_nd@0.500_fd [-]",
                               "M_phase@0.500 [deg]", "M_phase@0.500_fd [deg]",
                               "w_nd@0.500 [-]"} <= set(rows[0])


def test_modes_command_and_bad_case(tmp_path):
    r = _cli("modes", "--out", str(tmp_path / "modes.csv"), cwd=tmp_path)
    assert r.returncode == 0 and "analytic" in r.stdout
    assert len((tmp_path / "modes.csv").read_text().splitlines()) == 7
    bad = tmp_path / "bad.toml"
    bad.write_text('[hull]\nlength = 100.0\nbreadth = 10.0\ndraft = 2.0\n[stiffness]\nEI = -1.0\n')
    r = _cli("modes", "--case", str(bad), cwd=tmp_path)
    assert r.returncode == 2 and "stiffness.EI = -1.0 must be > 0" in r.stderr

"""A ship of our own through the whole chain from its case file (issue 21, acceptance).

The feeder of tests/data/feeder (not a built-in: a mass table with jumps, an EI with
kinks, its own coarse BEM database) as a naval architect runs it, through the command line:
database, rao on the case's own sweep, run, sea-states, long-term, fatigue, export-system
and the exported SSP in plain ``fmpy.ssp.simulate_ssp``.  Each step is checked with
numbers: the modal and FE section loads agree (issue 21 section 1's bounds), the
co-simulation agrees with its frequency-domain reference, the short-term statistics with
the spectral ones, the SSP run with the project's run.
"""
import csv
import math
from pathlib import Path

import numpy as np
import pytest

from hydroelastic.cli import main

FEEDER = Path(__file__).parent / "data" / "feeder" / "feeder.toml"


@pytest.fixture(scope="module")
def case_file(tmp_path_factory):
    """The feeder with a three-wave sweep in its case file (the chain's rao runs the case's
    sweep, not the CLI default)."""
    d = tmp_path_factory.mktemp("feeder")
    f = d / "feeder.toml"
    f.write_text(FEEDER.read_text().replace("lambda_over_L = [0.5, 2.0, 7]",
                                            "lambda_over_L = [0.5, 2.0, 3]"))
    return f


def _cli(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 0, err[-2000:]
    assert "Traceback" not in out + err and "internal error" not in out + err
    return out


def _rows(path):
    """The rows of a CSV file, keyed by column name without its ``[unit]``."""
    return [{k.split(" [")[0]: v for k, v in r.items()}
            for r in csv.DictReader(path.open(encoding="utf-8"))]


def _col(row, name):
    """The value of the column ``name [unit]`` (or plain ``name``) of a CSV row."""
    for k, v in row.items():
        if k == name or k.split(" [")[0] == name:
            return v
    raise KeyError(name)


def test_the_whole_chain(case_file, tmp_path, capsys):
    case_arg = ["--case", str(case_file)]
    out = _cli(["database", *case_arg, "--basis", "modal"], capsys)
    assert "feeder" in out
    _cli(["database", *case_arg, "--basis", "stations"], capsys)

    # rao: the case's sweep (3 waves), both structures; TD vs FD and modal vs FE
    rao = tmp_path / "rao"
    _cli(["rao", *case_arg, "--structure", "both", "--out", str(rao)], capsys)
    rows = _rows(rao / "rao.csv")
    lol = sorted({float(_col(r, "lambda_over_L")) for r in rows})
    assert lol == pytest.approx([0.5, 1.25, 2.0], rel=1e-12)
    by = {(r["structure"], float(_col(r, "lambda_over_L"))): r for r in rows}
    vsf = [k for k in rows[0] if k.startswith("V_nd@") and not k.endswith("_fd")]
    vbm = [k for k in rows[0] if k.startswith("M_nd@") and not k.endswith("_fd")]
    assert vsf and vbm
    for l in lol:
        m, f = by["modal", l], by["fem", l]
        for cols, bound in ((vsf, 0.03), (vbm, 0.02)):
            peak = max(float(f[c]) for c in cols)
            worst = max(abs(float(m[c]) - float(f[c])) for c in cols)
            assert worst < bound * peak, (l, cols[0], worst / peak)
            for r in (m, f):          # each co-simulation beside its FD reference
                assert max(abs(float(r[c]) - float(r[c + "_fd"])) for c in cols) \
                    < 0.01 * peak, (r["structure"], l)

    # run: one wave, both structures, result files with the FD beside
    run = tmp_path / "run"
    _cli(["run", *case_arg, "--structure", "both", "--lambda-over-L", "1.0", "--out", str(run)],
         capsys)
    import xarray as xr
    nc = sorted(run.glob("*.nc"))
    assert nc
    with xr.open_dataset(nc[0]) as ds:
        assert ds["bending_moment"].attrs.get("unit", ds["bending_moment"].attrs.get("units"))
        assert np.all(np.isfinite(ds["bending_moment"].values))

    # sea-states, long-term, fatigue on a two-state scatter
    scatter = tmp_path / "scatter.csv"
    scatter.write_text("Hs [m],Tp [s],heading_deg,duration_s,seed,name,occurrences\n"
                       "2.0,10.0,180,600,1,moderate,30\n4.0,12.0,180,600,2,rough,10\n")
    ss = tmp_path / "ss"
    _cli(["sea-states", *case_arg, "--scatter", str(scatter), "--structure", "modal",
          "--out", str(ss), "--section-modulus", "8", "--no-figures"], capsys)
    st = _rows(ss / "short_term.csv")
    mid = [r for r in st if r["name"] == "rough" and _col(r, "quantity") == "M"]
    assert mid
    for r in mid:                  # the record's std against the spectral one
        td, fd = float(_col(r, "td_std")), float(_col(r, "fd_std"))
        assert td == pytest.approx(fd, rel=0.25), r
    diagram = tmp_path / "diagram.csv"          # long-term and fatigue: a scatter diagram
    diagram.write_text("Hs [m],Tp [s],occurrences\n2.0,10.0,30\n4.0,12.0,10\n")
    lt = tmp_path / "lt"
    _cli(["long-term", *case_arg, "--scatter", str(diagram), "--out", str(lt),
          "--probability", "1e-4"], capsys)
    rv = _rows(lt / "return_values.csv")
    assert rv and all(float(_col(r, "value")) > 0 for r in rv)
    fat = tmp_path / "fat"
    _cli(["fatigue", *case_arg, "--scatter", str(diagram), "--section-modulus", "8",
          "--out", str(fat)], capsys)
    life = _rows(fat / "fatigue_life.csv")
    for r in life:
        d = [float(_col(r, k)) for k in ("damage_range_counting", "damage_dirlik",
                                         "damage_narrow_band")]
        assert 0 < d[0] <= d[1] * 1.05 and d[1] <= d[2] * 1.05

    # export-system and plain fmpy: the exported SSP is the project's run
    from fmpy.ssp.simulation import simulate_ssp
    from hydroelastic import export as X
    from orchestrator.cosim import compare
    ex = tmp_path / "export"
    _cli(["export-system", *case_arg, "--structure", "modal", "--format", "ssp",
          "--lambda-over-L", "0.8", "--out", str(ex)], capsys)
    ssp = next(ex.glob("*.ssp"))
    w = X.export_system(str(case_file), "modal", "ssp", tmp_path / "export_api",
                        lambda_over_L=0.8, n_steps=300)
    s = w["system"]
    h, n = s.step_size, s.n_steps
    ref = X.run_jacobi(s, n_steps=n)
    res = simulate_ssp(str(ssp), stop_time=n * h, step_size=h)
    got = {"time": res["time"][:n] + h}
    got.update({k: np.asarray(res[k][:n], float) for k in res.dtype.names if k != "time"})
    c = compare(got, ref)
    assert c["steps"] == n and c["max_rel"] <= 1e-9, c
    assert np.max(np.abs(ref["structure.M[5]"])) > 1e6
    assert math.isfinite(c["max_rel"])


def test_a_database_too_narrow_for_any_sea_state_says_so(tmp_path, capsys):
    """A frequency grid narrower than a spectrum's components (factor 6) leaves no Tp: the
    message says so and what to widen (it printed 'allowed Tp 11.79-10.47 s')."""
    f = tmp_path / "narrow.toml"
    f.write_text(FEEDER.read_text().replace("omega_min = 0.25", "omega_min = 0.35")
                 .replace("omega_max = 2.0", "omega_max = 1.6"))
    scatter = tmp_path / "s.csv"
    scatter.write_text("Hs,Tp,heading_deg,duration_s\n2.0,10.0,180,600\n")
    code = main(["sea-states", "--case", str(f), "--scatter", str(scatter),
                 "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code != 0 and "Traceback" not in err
    assert "no Tp fits" in err and "widen hydro.omega_min / omega_max" in err, err[-600:]


def test_no_figures_writes_no_png_and_names_none(case_file, tmp_path, capsys):
    """--no-figures on run, rao, long-term and fatigue (as on sea-states): the result files,
    no PNG, and no figure name in what the command prints."""
    c = ["--case", str(case_file)]
    diagram = tmp_path / "d.csv"
    diagram.write_text("Hs,Tp,occurrences\n2.0,10.0,30\n4.0,12.0,10\n")
    for name, argv, files in (
            ("run", ["run", *c, "--structure", "modal", "--lambda-over-L", "1.0"],
             ("amplitudes.csv", "harmonics.csv")),
            ("rao", ["rao", *c, "--structure", "modal", "--lambda-over-L", "1.0,1.5",
                     "--processes", "1"], ("rao.csv", "rao.nc")),
            ("lt", ["long-term", *c, "--scatter", str(diagram), "--probability", "1e-4"],
             ("return_values.csv",)),
            ("fat", ["fatigue", *c, "--scatter", str(diagram), "--section-modulus", "8"],
             ("fatigue_life.csv",))):
        out = tmp_path / name
        text = _cli([*argv, "--no-figures", "--out", str(out)], capsys)
        assert all((out / f).is_file() for f in files), name
        assert not list(out.glob("*.png")) and ".png" not in text, (name, text[-400:])

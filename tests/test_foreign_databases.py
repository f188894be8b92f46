"""Databases from elsewhere (WAMIT, Capytaine): checked like ours, usable everywhere.

An imported database runs the quality gates of a database we build
(``finish_database``: negative damping in the wave band, an A_inf consistent
with A(omega) by Ogilvie's relation), duplicate or missing WAMIT entries are
refused, the headings must cover the case's, the summary says what is in the
file; an imported file drives the commands through ``hydro.database`` (or
``--database``) and a rigid-only file is refused by them with the reason.

The hostile files are edits of the paper_barge database written as WAMIT files
(``export_wamit``) or as a plain-Capytaine NetCDF file (the same coefficients;
generalised dof names, so the file's fields are the basis CSV's columns).
"""
import logging
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from hydroelastic.interop import InteropError


@pytest.fixture(scope="module")
def case():
    from hydroelastic.case import resolve
    return resolve("paper_barge")


@pytest.fixture(scope="module")
def db(case):
    from hydroelastic.hydrodynamics.database import load_database
    return load_database(case, "modal", build=False)


@pytest.fixture(scope="module")
def wamit(db, tmp_path_factory):
    from hydroelastic.interop.basis import write_basis_csv
    from hydroelastic.interop.wamit import export_wamit
    d = tmp_path_factory.mktemp("wamit")
    export_wamit(db, d / "pb")
    write_basis_csv(d / "pb_basis.csv", db)
    return d


def variant(wamit, tmp_path, edit=None, suffix=".1"):
    for s in (".1", ".3", ".hst"):
        shutil.copy(wamit / f"pb{s}", tmp_path / f"pb{s}")
    if edit is not None:
        f = tmp_path / f"pb{suffix}"
        rows = [ln.split() for ln in f.read_text().splitlines()]
        f.write_text("\n".join(" ".join(r) for r in edit(rows)) + "\n")
    return tmp_path / "pb"


def capytaine_file(db, path, scale_damping=1.0, with_inf=True, dofs=None):
    """The database's coefficients as plain Capytaine writes them (cpt.export_dataset)."""
    from hydroelastic.hydrodynamics.database import separate_complex_values
    keep = list(range(db.sizes["radiating_dof"])) if dofs is None else dofs
    names = [f"g{i + 1}" for i in keep]
    d3 = ("omega", "influenced_dof", "radiating_dof")
    pick = dict(influenced_dof=keep, radiating_dof=keep)
    om = db["omega"].values
    A = db["added_mass"].transpose(*d3).isel(**pick).values
    B = db["radiation_damping"].transpose(*d3).isel(**pick).values * scale_damping
    X = db["excitation_force"].transpose("omega", "wave_direction", "influenced_dof").isel(
        influenced_dof=keep).values
    if with_inf:
        om = np.append(om, np.inf)
        A = np.concatenate([A, db["added_mass_inf"].isel(**pick).values[None]])
        B = np.concatenate([B, np.zeros_like(B[:1])])
        X = np.concatenate([X, np.full_like(X[:1], np.nan)])
    ds = xr.Dataset({"added_mass": (d3, A), "radiation_damping": (d3, B),
                     "excitation_force": (("omega", "wave_direction", "influenced_dof"), X),
                     "hydrostatic_stiffness": (d3[1:], db["hydrostatic_stiffness"].isel(
                         **pick).values)},
                    coords={"omega": om, "radiating_dof": names, "influenced_dof": names,
                            "wave_direction": db["wave_direction"].values, "rho": 1025.0,
                            "g": 9.81, "water_depth": np.inf, "forward_speed": 0.0})
    separate_complex_values(ds).to_netcdf(path)
    return path


# --- the quality gates of our own databases ----------------------------------------------------
def test_clean_imports_pass_and_keep_the_numbers(case, db, wamit, tmp_path):
    from hydroelastic.interop.capytaine_import import import_capytaine
    from hydroelastic.interop.wamit import import_wamit
    csv = wamit / "pb_basis.csv"
    for ds in (import_wamit(wamit / "pb", case, csv),
               import_capytaine(capytaine_file(db, tmp_path / "c.nc"), case, csv)):
        A = ds["added_mass"].values
        assert np.max(np.abs(A - db["added_mass"].values)) <= 1e-7 * np.max(np.abs(A))
        # measured: Ogilvie added-mass error 0.51 %, A_inf of the source (error 1.2 %)
        assert ds.attrs["ogilvie_error_added_mass"] < 0.01
        assert ds.attrs["added_mass_inf_source"] == "omega_inf_solve"
        assert ds.attrs["wave_band_top"] > 0 and "damping_noise" in ds.attrs


def test_negative_damping_in_the_wave_band_is_refused(case, wamit, tmp_path):
    """Before: accepted with exit 0 (the IRF took the negative heave damping in)."""
    from hydroelastic.interop.wamit import import_wamit

    def negative_heave(rows):
        for r in rows:
            if r[1:3] == ["3", "3"] and float(r[0]) > 0:
                r[4] = repr(-abs(float(r[4])))
        return rows
    with pytest.raises(InteropError, match=r"imported database .*pb: radiation damping of heave "
                                           r"is -.* rad/s, inside the wave band .*negative.*"
                                           r"solve it again with finer panels"):
        import_wamit(variant(wamit, tmp_path, negative_heave), case, wamit / "pb_basis.csv")


def test_ogilvie_inconsistent_capytaine_file_is_refused(case, db, wamit, tmp_path):
    """Damping x 3 (A and B of different solves): Ogilvie error 86 % with the file's A_inf,
    95 % with the fitted one; before: accepted with exit 0."""
    from hydroelastic.interop.capytaine_import import import_capytaine
    path = capytaine_file(db, tmp_path / "bad.nc", scale_damping=3.0)
    with pytest.raises(InteropError, match=r"imported database .*bad.nc: no physical "
                                           r"infinite-frequency added mass.*Ogilvie error "
                                           r".*not consistent \(Kramers-Kronig\)"):
        import_capytaine(path, case, wamit / "pb_basis.csv")


def test_inconsistent_a_inf_of_the_source_is_replaced(case, db, wamit, tmp_path, caplog):
    """An A_inf of the source that disagrees with A(omega) is repaired as ours is (the
    consistent Ogilvie fit, a warning), not used."""
    from hydroelastic.interop.wamit import import_wamit

    def a_inf_x3(rows):
        for r in rows:
            if float(r[0]) == 0:
                r[3] = repr(3 * float(r[3]))
        return rows
    with caplog.at_level(logging.WARNING):
        ds = import_wamit(variant(wamit, tmp_path, a_inf_x3), case, wamit / "pb_basis.csv")
    assert ds.attrs["added_mass_inf_source"] != "omega_inf_solve"
    assert ds.attrs["added_mass_inf_error"] <= 0.10
    ref = np.diag(db["added_mass_inf"].values)
    assert np.allclose(np.diag(ds["added_mass_inf"].values), ref, rtol=0.05)
    assert "A_inf:" in caplog.text


def test_duplicate_wamit_entries_are_refused(case, wamit, tmp_path):
    """Before: the last duplicate won (a 7e4 x heave added mass at one period)."""
    from hydroelastic.interop.wamit import import_wamit
    csv = wamit / "pb_basis.csv"

    def dup_1(rows):
        r = list([r for r in rows if r[1:3] == ["3", "3"] and float(r[0]) > 0][5])
        r[3] = repr(7e4 * float(r[3]))
        return rows + [r]
    with pytest.raises(InteropError, match=r"pb.1 line \d+: a second entry for pair I J = 3 3 "
                                           r"at period .* s \(first at line \d+\) with other "
                                           r"values"):
        import_wamit(variant(wamit, tmp_path, dup_1), case, csv)

    def dup_3(rows):
        r = list(rows[10])
        r[5] = repr(2 * float(r[5]) + 1)
        return rows + [r]
    with pytest.raises(InteropError, match=r"pb.3 line \d+: a second entry for mode \d+ at "
                                           r"period .* heading 180"):
        import_wamit(variant(wamit, tmp_path, dup_3, ".3"), case, csv)

    def dup_hst(rows):
        return rows + [["3", "3", "1.0"]]
    with pytest.raises(InteropError, match=r"pb.hst line \d+: a second entry for pair I J = 3 3"):
        import_wamit(variant(wamit, tmp_path, dup_hst, ".hst"), case, csv)
    # an identical repeat (a file written twice) is no ambiguity
    ds = import_wamit(variant(wamit, tmp_path, lambda rows: rows + rows[:20]), case, csv)
    assert ds.sizes["radiating_dof"] == 8


def test_missing_hst_diagonal_is_refused(case, wamit, tmp_path):
    """Before: a missing heave restoring became 0 (the off-diagonal 3 5 was there)."""
    from hydroelastic.interop.wamit import import_wamit
    with pytest.raises(InteropError, match=r"pb.hst has no diagonal entry \(I = J\) for "
                                           r"mode\(s\) 3 .*a missing restoring is not zero"):
        import_wamit(variant(wamit, tmp_path, lambda rows: [r for r in rows
                                                            if r[:2] != ["3", "3"]], ".hst"),
                     case, wamit / "pb_basis.csv")


def test_headings_must_cover_the_case(case, db, wamit, tmp_path):
    from hydroelastic.interop.wamit import import_wamit

    def to_150(rows):
        for r in rows:
            r[1] = "150.0"
        return rows
    with pytest.raises(InteropError, match=r"headings 150 deg do not include the case's 180 "
                                           r"deg \(hydro.headings_deg of case paper_barge\)"):
        import_wamit(variant(wamit, tmp_path, to_150, ".3"), case, wamit / "pb_basis.csv")


def test_frequencies_for_periods_are_refused(case, wamit, tmp_path):
    """WAMIT's IPEROUT = 2 (frequencies in the first column) read as periods: the
    coefficients sit at the wrong frequencies and fail Ogilvie's relation (77 %)."""
    import math

    from hydroelastic.interop.wamit import import_wamit

    def as_frequency(rows):
        for r in rows:
            if float(r[0]) > 0:
                r[0] = repr(2 * math.pi / float(r[0]))
        return rows
    p = variant(wamit, tmp_path, as_frequency)
    rows = [r.split() for r in (tmp_path / "pb.3").read_text().splitlines()]
    (tmp_path / "pb.3").write_text("\n".join(" ".join(r) for r in as_frequency(rows)) + "\n")
    with pytest.raises(InteropError, match=r"pb: no physical infinite-frequency added mass.*"
                                           r"Ogilvie error 77"):
        import_wamit(p, case, wamit / "pb_basis.csv")


def test_unit_slips_are_refused(case, db, wamit, tmp_path):
    """Files written with ULEN = 10 read with ULEN = 1 (A 1e-3 x, C 1e-2 x, X 1e-2 x, all
    consistent with each other): before accepted; judged against the case's beam."""
    from hydroelastic.interop.wamit import export_wamit, import_wamit
    export_wamit(db, tmp_path / "pb", ulen=10.0)
    with pytest.raises(InteropError, match=r"the hydrostatic restoring of heave is 0.01 x the "
                                           r"case's beam .*allowed 0.5-2 x: .*ULEN \(--ulen\)"):
        import_wamit(tmp_path / "pb", case, wamit / "pb_basis.csv")
    (tmp_path / "pb.hst").unlink()          # no hydrostatics: the long-wave excitation
    with pytest.raises(InteropError, match=r"the heave excitation at 0.05 rad/s \(lambda/L = "
                                           r"86\) is 0.00988 x the case's beam"):
        import_wamit(tmp_path / "pb", case, wamit / "pb_basis.csv")
    assert import_wamit(tmp_path / "pb", case, wamit / "pb_basis.csv", ulen=10.0).sizes[
        "radiating_dof"] == 8


def test_summary_says_what_is_in_the_file(case, db, wamit, tmp_path):
    """Before: 'None hull panels + None lid panels, panel size nan', a lid line, a
    Capytaine version of a WAMIT file, 'solve time nan s', '+ omega = inf' without one."""
    from hydroelastic.hydrodynamics.database import summary
    from hydroelastic.interop.capytaine_import import import_capytaine
    from hydroelastic.interop.wamit import import_wamit
    text = summary(import_wamit(wamit / "pb", case, wamit / "pb_basis.csv"))
    assert "imported from WAMIT" in text and "mesh: not in the file (solved by WAMIT" in text
    assert "A_inf from the source, hydrostatics from the source" in text
    assert "  A_inf: the source's omega = inf (" in text
    for bad in ("None", "nan", "lid:", "Capytaine", "+ omega = inf", "solve time"):
        assert bad not in text, (bad, text)
    text = summary(import_capytaine(capytaine_file(db, tmp_path / "n.nc", with_inf=False), case,
                                    wamit / "pb_basis.csv"))
    assert "A_inf fitted to Ogilvie's relation (none in the source)" in text
    assert "  A_inf: fitted to Ogilvie's relation (none in the source) (" in text
    assert "None" not in text and "nan" not in text


def test_cli_import_refusal_is_one_line(wamit, tmp_path, capsys):
    from hydroelastic.cli import main

    def negative_heave(rows):
        for r in rows:
            if r[1:3] == ["3", "3"] and float(r[0]) > 0:
                r[4] = repr(-abs(float(r[4])))
        return rows
    p = variant(wamit, tmp_path, negative_heave)
    code = main(["import-database", "--wamit", str(p), "--case", "paper_barge", "--basis-csv",
                 str(wamit / "pb_basis.csv"), "--out", str(tmp_path / "x.nc")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error: imported database")
    assert not (tmp_path / "x.nc").exists()


# --- an imported database drives the commands -------------------------------------------------
@pytest.fixture(scope="module")
def my_case(case, wamit, tmp_path_factory):
    """A case file of our own (the paper barge renamed) with hydro.database = the import."""
    from hydroelastic.hydrodynamics.database import save_database
    from hydroelastic.interop.wamit import import_wamit
    d = tmp_path_factory.mktemp("my_case")
    save_database(import_wamit(wamit / "pb", case, wamit / "pb_basis.csv"), d / "pb.nc")
    text = Path(case.source).read_text().replace('name = "paper_barge"', 'name = "my_barge"')
    (d / "my.toml").write_text(text.replace("[hydro]\n", '[hydro]\ndatabase = "pb.nc"\n'))
    return d


def _csv(path):
    import csv
    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_case_key_hydro_database_drives_reference_and_run(my_case, tmp_path, capsys):
    from hydroelastic.case import resolve
    from hydroelastic.cli import main
    from hydroelastic.hydrodynamics.database import load_database
    mine = resolve(my_case / "my.toml")
    assert mine.database == str((my_case / "pb.nc").resolve())
    assert load_database(mine, "modal").attrs["import_format"] == "WAMIT"
    assert mine.key() != resolve("paper_barge").key()
    for c, out in ((str(my_case / "my.toml"), "a"), ("paper_barge", "b")):
        assert main(["reference", "--case", c, "--structure", "modal", "--lambda-over-L",
                     "0.5,1,2", "--out", str(tmp_path / out)]) == 0
    a, b = _csv(tmp_path / "a" / "reference.csv"), _csv(tmp_path / "b" / "reference.csv")
    assert len(a) == len(b) == 3
    worst = 0.0
    for ra, rb in zip(a, b):
        for k, v in rb.items():
            try:
                x, y = float(ra[k]), float(v)
            except ValueError:
                continue
            worst = max(worst, abs(x - y) / max(abs(y), 1e-12))
    print(f"\nreference on the imported database vs the built one: max rel {worst:.2e}")
    assert worst <= 1e-6          # the WAMIT round trip (%.8E) and the CSV's digits
    # run: --database on the built-in case gives the run of the case file
    for args, out in ((["--case", "paper_barge", "--database", str(my_case / "pb.nc")], "r1"),
                      (["--case", "paper_barge"], "r2")):
        assert main(["run", *args, "--structure", "modal", "--lambda-over-L", "1",
                     "--out", str(tmp_path / out)]) == 0
    r1, r2 = _csv(tmp_path / "r1" / "amplitudes.csv"), _csv(tmp_path / "r2" / "amplitudes.csv")
    num = [k for k in r2[0] if k not in ("structure", "quantity", "x [m]", "x")]
    # each column to its largest value over the rows (a near-zero shear force or phase
    # would make a plain relative difference of round-off look large: 3e-5 once)
    diff = 0.0
    for k in num:
        rows = [(float(p[k]), float(q[k])) for p, q in zip(r1, r2)
                if q[k] not in ("", "nan")]
        scale = max((abs(y) for _, y in rows), default=0.0)
        if scale > 0:
            diff = max(diff, max(abs(x - y) for x, y in rows) / scale)
    print(f"run on the imported database vs the built one: max rel to the column's peak "
          f"{diff:.2e}")
    assert diff <= 1e-6


def test_export_system_takes_the_database(my_case, tmp_path):
    from hydroelastic.cli import main
    assert main(["export-system", "--case", "paper_barge", "--database", str(my_case / "pb.nc"),
                 "--structure", "modal", "--format", "ssp", "--t-end", "5",
                 "--out", str(tmp_path)]) == 0
    assert len(list(tmp_path.glob("*.ssp"))) == 1


def test_databases_that_do_not_fit_the_case_are_refused(case, db, my_case, wamit, tmp_path,
                                                        capsys):
    from hydroelastic.case import CaseError, resolve
    from hydroelastic.cli import main
    from hydroelastic.hydrodynamics.database import load_database, save_database
    from hydroelastic.hydrodynamics.quality import DatabaseError
    from hydroelastic.interop.capytaine_import import import_capytaine
    from hydroelastic.interop.use import with_database
    # rigid only (heave and pitch of a plain Capytaine solve): no elastic dofs
    with (tmp_path / "rigid.csv").open("w") as fh:
        fh.write("x [m],heave,pitch\n")
        for x in np.linspace(0, case.length, 11):
            fh.write(f"{float(x)!r},1.0,{float(x) - case.length / 2!r}\n")
    rigid = import_capytaine(capytaine_file(db, tmp_path / "r.nc", dofs=[0, 1]), case,
                             tmp_path / "rigid.csv")
    save_database(rigid, tmp_path / "rigid.nc")
    with pytest.raises(DatabaseError, match=r"database rigid.nc does not hold the modal basis "
                                            r"of case paper_barge \(heave, pitch, elastic_1.*"
                                            r"rigid dofs only \(heave, pitch\): import the "
                                            r"elastic modes as generalised dofs"):
        load_database(with_database(case, tmp_path / "rigid.nc"), "modal")
    # a modal database for the FEM structure
    with pytest.raises(DatabaseError, match=r"database pb.nc has a modal interface basis; the "
                                            r"fem structure exchanges a stations one"):
        load_database(resolve(my_case / "my.toml"), "stations")
    # another water
    text = (my_case / "my.toml").read_text().replace("rho = 1025.0", "rho = 1000.0")
    (my_case / "fresh.toml").write_text(text)
    with pytest.raises(DatabaseError, match=r"database pb.nc was made with rho = 1025, case "
                                            r"my_barge has rho = 1000"):
        load_database(resolve(my_case / "fresh.toml"), "modal")
    # a file that is not there: the case key and the option, one line, exit 2
    (tmp_path / "gone.toml").write_text(text.replace('database = "pb.nc"',
                                                     'database = "gone.nc"'))
    with pytest.raises(CaseError, match=r"hydro.database = 'gone.nc': .*gone.nc' does not "
                                        r"exist \(a path relative to the case file's folder"):
        resolve(tmp_path / "gone.toml")
    capsys.readouterr()
    code = main(["rao", "--database", str(tmp_path / "none.nc"), "--structure", "modal",
                 "--out", str(tmp_path / "rao")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and err == [f"error: --database {str(tmp_path / 'none.nc')!r} does not "
                                 f"exist (a database file written by import-database or "
                                 f"database)"]



def test_a_grid_short_of_the_case_waves_is_named(case, wamit, tmp_path, caplog):
    from hydroelastic.interop.wamit import import_wamit
    import math
    top = 2 * math.pi / 0.7       # up to 0.7 rad/s; lambda/L = 0.3 is at 0.846 rad/s

    def long_only(rows):
        return [r for r in rows if float(r[0]) == 0 or float(r[0]) >= top]
    p = variant(wamit, tmp_path, long_only)
    variant_3 = [r.split() for r in (tmp_path / "pb.3").read_text().splitlines()]
    (tmp_path / "pb.3").write_text("\n".join(" ".join(r) for r in long_only(variant_3)) + "\n")
    with caplog.at_level(logging.WARNING):
        import_wamit(p, case, wamit / "pb_basis.csv")
    assert "the case's waves (waves.lambda_over_L 0.3-3) need" in caplog.text


def test_files_that_are_not_our_databases(db, wamit, tmp_path, capsys):
    """A WAMIT file, a folder, a plain Capytaine file given to --database: one line each,
    exit 2, naming what to do (import it first)."""
    from hydroelastic.cli import main
    cpt = capytaine_file(db, tmp_path / "plain.nc")
    for path, needle in ((wamit / "pb.1", "could not be read: "),
                         (wamit, "is a folder (a database file"),
                         (cpt, "lacks added_mass_inf: not a hydroelastic database")):
        code = main(["reference", "--structure", "modal", "--database", str(path),
                     "--out", str(tmp_path / "o")])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and needle in err[0], err
        if path != wamit:
            assert err[0].endswith("a WAMIT or Capytaine file is imported first (hydroelastic "
                                   "import-database --wamit PREFIX | --capytaine FILE)")


def test_own_case_with_imported_database_exports_to_plain_fmpy(my_case, tmp_path):
    """The chain from a case file of our own with an imported database to a third-party
    host: export-system, then plain fmpy.ssp.simulate_ssp equals the project's run."""
    from fmpy.ssp.simulation import simulate_ssp

    from hydroelastic import export as X
    from orchestrator.cosim import compare
    w = X.export_system(my_case / "my.toml", "modal", "ssp", tmp_path, lambda_over_L=0.8,
                        n_steps=300)
    s = w["system"]
    assert s.name.startswith("my_barge_modal")
    h, n = s.step_size, s.n_steps
    res = simulate_ssp(str(w["ssp"]), stop_time=n * h, step_size=h)
    got = {"time": res["time"][:n] + h}
    got.update({k: np.asarray(res[k][:n], float) for k in res.dtype.names if k != "time"})
    c = compare(got, X.run_jacobi(s, n_steps=n))
    print(f"\nmy_barge (imported database) plain simulate_ssp vs project: {c['max_rel']:.3e}")
    assert c["max_rel"] <= 1e-9, c


def test_long_term_and_fatigue_take_the_database(my_case, tmp_path, capsys):
    """long-term and fatigue on --database give what the built database gives (measured
    6e-10 relative: the WAMIT round trip)."""
    import csv

    from hydroelastic.cli import main
    one = tmp_path / "one.csv"
    one.write_text("Hs,Tp,occurrences\n4.0,12.0,7\n")
    db = ["--database", str(my_case / "pb.nc")]
    for extra, out in ((db, "a"), ([], "b")):
        assert main(["long-term", "--scatter", str(one), "--probability", "1e-3", "--years",
                     "1", "--out", str(tmp_path / f"lt_{out}"), *extra]) == 0
        assert main(["fatigue", "--scatter", str(one), "--section-modulus", "30",
                     "--out", str(tmp_path / f"f_{out}"), *extra]) == 0
    capsys.readouterr()

    def numbers(path):
        with open(path) as fh:
            return [float(v) for row in csv.reader(fh) for v in row
                    if v.replace(".", "", 1).replace("e-", "").replace("e+", "").isdigit()]
    for a, b in (("lt_a/return_values.csv", "lt_b/return_values.csv"),
                 ("f_a/fatigue_life.csv", "f_b/fatigue_life.csv")):
        x, y = numbers(tmp_path / a), numbers(tmp_path / b)
        assert len(x) == len(y) > 0
        assert np.allclose(x, y, rtol=1e-7, atol=0), (a, max(abs(p - q) / abs(q) for p, q in
                                                            zip(x, y) if q))

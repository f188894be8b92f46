"""The API returns what an engineer plots and the files a spreadsheet takes (issue 21,
sections 6 and 7): the run's Dataset is its NetCDF file, ``rao`` the Dataset of rao.nc
(heave and pitch included), ``reference`` a Dataset over ascending omega with the files'
phase convention; options that contradict the run are refused; every CSV header the
commands write is ``name [unit]``; the long-term and fatigue commands refuse a database
that misses the wave energy of a sea state."""
from __future__ import annotations

import csv
import re

import numpy as np
import pytest
import xarray as xr

import hydroelastic

CASE = "paper_barge"


@pytest.fixture(scope="module")
def run_and_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    r = hydroelastic.run(CASE, "modal", lambda_over_L=1.0, out_dir=out)
    (nc,) = out.glob("*.nc")
    with xr.open_dataset(nc) as ds:
        return r, ds.load(), out


def test_run_dataset_is_its_netcdf(run_and_file):
    r, ds, _ = run_and_file
    xr.testing.assert_allclose(r.dataset, ds)
    assert ds["time"].attrs["units"] == "s" and ds["x"].attrs["units"] == "m"
    assert ds["bending_moment"].dims == ("time", "x")
    assert ds["bending_moment"].attrs["units"] == "N m"
    assert "wave_elevation" in ds
    # the total and the girder's deflection named apart: elastic = total - rigid line
    from hydroelastic.structure import beam_from_case
    x = ds["x_deflection"].values
    rigid = ds["heave"].values[:, None] + ds["pitch"].values[:, None] * (
        x - beam_from_case(hydroelastic.load_case(CASE)).x_g())
    np.testing.assert_allclose(ds["elastic_deflection"].values,
                               ds["deflection"].values - rigid, atol=1e-12)
    assert ds["deflection"].attrs["long_name"].startswith("total")
    # its steady amplitude beside the FD's (paper_barge lambda/L = 1, T/50: within 1 %)
    np.testing.assert_allclose(ds["elastic_deflection_amplitude"].values,
                               ds["elastic_deflection_amplitude_fd"].values, rtol=1e-2)


def test_reference_is_sorted_and_has_the_files_phases(run_and_file):
    """The reference's complex amplitudes Y: y = |Y| cos(omega t + arg Y), so arg Y in
    degrees is the file's phase (midship VBM of paper_barge at lambda/L = 1: -165.3 deg),
    within 1e-9 deg of the run file's FD phase; omega ascending, dof named."""
    r, ds, _ = run_and_file
    ref = hydroelastic.reference(CASE, "modal", [2.0, 1.0, 0.5])
    om = ref["omega"].values
    assert np.all(np.diff(om) > 0)
    assert list(ref["lambda_over_L"].values) == [2.0, 1.0, 0.5]
    assert list(ref["dof"].values[:2]) == ["heave", "pitch"]
    j = hydroelastic.load_case(CASE).midship_section
    Y = ref["bending_moment"].sel(omega=r.omega, method="nearest").values
    phase = np.degrees(np.angle(Y))
    np.testing.assert_allclose(phase, ds["bending_moment_phase_fd"].values, atol=1e-9)
    np.testing.assert_allclose(np.abs(Y), ds["bending_moment_amplitude_fd"].values,
                               rtol=1e-12)
    assert -166 < phase[j] < -165
    # the co-simulation's phase is the same convention (within 0.1 deg at T/50)
    assert abs(ds["bending_moment_phase"].values[j] - phase[j]) < 0.1
    # the phase variable is arg Y, and the time signal it stands for is |Y| cos(wt + phase)
    np.testing.assert_allclose(ref["bending_moment_phase"].values,
                               np.degrees(np.angle(ref["bending_moment"].values)))
    assert ref.attrs["convention"].startswith("y(t) = Re(Y exp(+i omega t))")


def test_reference_deflection_at_many_points():
    """The deflection of the reference at any points: total and elastic named apart."""
    case = hydroelastic.load_case(CASE)
    xs = np.linspace(case.x_aft, case.x_fore, 101)
    ref = hydroelastic.reference(CASE, "modal", 1.0, deflection_x=xs)
    assert ref.sizes["x_deflection"] >= 101
    from hydroelastic.structure import beam_from_case
    x = ref["x_deflection"].values
    rigid = ref["heave"].values[:, None] + ref["pitch"].values[:, None] * (
        x - beam_from_case(case).x_g())
    np.testing.assert_allclose(ref["elastic_deflection"].values,
                               ref["deflection"].values - rigid, atol=1e-12)
    # paper_barge at lambda/L = 1: total 1.0 m, elastic 0.115 m per m of wave amplitude
    assert 0.9 < float(ref["deflection_amplitude"].max()) < 1.1
    assert 0.05 < float(ref["elastic_deflection_amplitude"].max()) < 0.2
    # at the output sections it is the deflection of the sections' own evaluation
    sec = ref["deflection"].sel(x_deflection=ref["x"].values, method="nearest").values
    coarse = hydroelastic.reference(CASE, "modal", 1.0)["deflection"].values
    np.testing.assert_allclose(sec, coarse, rtol=1e-12)


def test_contradicting_options_are_refused():
    with pytest.raises(ValueError, match=r"hydro_parameters\['wave_frequency'\] = 0.5 "
                                         r"contradicts the run.*lambda_over_L"):
        hydroelastic.run(CASE, "modal", 1.0, hydro_parameters={"wave_frequency": 0.5})
    with pytest.raises(ValueError, match="wave_amplitude.*amplitude= or steepness="):
        hydroelastic.run(CASE, "modal", 1.0, hydro_parameters={"wave_amplitude": 2.0})
    with pytest.raises(ValueError, match="damping_ratio"):
        hydroelastic.run(CASE, "modal", 1.0, structure_parameters={"damping_ratio": 0.05})
    with pytest.raises(ValueError, match=r"ramp_time'\] = 10000 s: the record holds 40 wave "
                                         r"periods .* allowed: a shorter ramp or more periods"):
        hydroelastic.run(CASE, "modal", 1.0, hydro_parameters={"ramp_time": 1e4})
    with pytest.raises(ValueError, match=r"ramp_time'\] = 'x'; allowed: a finite number"):
        hydroelastic.run(CASE, "modal", 1.0, hydro_parameters={"ramp_time": "x"})
    for bad, what in (("1.0", "is str"), ([1.0, 2.0], "is a sequence"), (True, "is bool"),
                      (float("nan"), "finite"), (-1.0, "> 0")):
        with pytest.raises(ValueError, match=f"lambda_over_L = .*{re.escape(what)}") as info:
            hydroelastic.run(CASE, "modal", bad)
        assert "\n" not in str(info.value)
    with pytest.raises(ValueError, match=r"lambda_over_L\[1\] = 'x'"):
        hydroelastic.reference(CASE, "modal", [1.0, "x"])
    with pytest.raises(ValueError, match="lambda_over_L = 'abc' is str"):
        hydroelastic.rao(CASE, "modal", "abc")
    with pytest.raises(ValueError, match=r"lambda_over_L\[0\] = \[1.0\] is a sequence"):
        hydroelastic.reference(CASE, "modal", [[1.0]])


@pytest.mark.parametrize("options, needle", [
    (dict(amplitude="1"), "amplitude = '1' is str; allowed: one number > 0 m"),
    (dict(steepness=[0.05]), "steepness = [0.05] is list"),
    (dict(periods="40"), "periods = '40' is str"),
    (dict(dt=True), "dt = True is bool"),
    (dict(dt=-0.1), "dt = -0.1; allowed: a finite number > 0 s"),
    (dict(deflection_x="100"), "deflection points '100' is a string"),
    (dict(deflection_x=[100.0, "x"]), "deflection point 'x'; allowed: a number x (m)"),
])
def test_wrong_types_of_options_are_one_line(options, needle):
    """Another member of the class: a string where a number is meant ("100" as
    deflection points would have been the points 1, 0, 0 m)."""
    with pytest.raises(ValueError) as info:
        hydroelastic.run(CASE, "modal", 1.0, **options)
    assert needle in str(info.value) and "\n" not in str(info.value)


def test_reference_options_are_checked():
    with pytest.raises(ValueError, match="amplitude = -1.0; allowed: one number > 0 m"):
        hydroelastic.reference(CASE, "modal", 1.0, amplitude=-1.0)
    ref = hydroelastic.reference(CASE, "modal", 1.0, deflection_x=143.3)   # one number
    assert 143.3 in ref["x_deflection"].values


def test_equal_values_are_not_contradictions(run_and_file):
    """The run's own wave frequency, or parameters it does not set, pass."""
    from hydroelastic.studies.runs import check_run_parameters
    r, _, _ = run_and_file
    case = hydroelastic.load_case(CASE)
    check_run_parameters(case, r.omega, 1.0, {"wave_frequency": r.omega, "ramp_time": 0.0,
                                              "radiation_model": 1},
                         {"deflection_limit": 0.05})


HEADER = re.compile(r"^[^\[\]]+ \[[^\[\]]*\]$")


def headers(path):
    with open(path, newline="", encoding="utf-8") as fh:
        return next(csv.reader(fh))


def bad_headers(path):
    """Columns of a CSV file whose header is not ``name [unit]`` and not a text column
    (named alone)."""
    return [h for h in headers(path) if not HEADER.match(h) and h not in TEXT_COLUMNS]


#: columns of text (no unit): named alone
TEXT_COLUMNS = {"structure", "name", "group", "quantity", "signal", "scheme", "failure",
                "settled", "status", "spectrum", "unit", "kind", "level", "detail",
                "sn_curve", "period"}


def test_run_files_have_unit_headers(run_and_file):
    _, _, out = run_and_file
    for f in out.glob("*.csv"):
        assert not bad_headers(f), (f.name, bad_headers(f))


def _main(argv, capsys):
    from hydroelastic.cli import main
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def design_files(tmp_path_factory):
    """A short sea-states run (one sea state, 300 s), a long term and a fatigue of one
    cell: every CSV they write."""
    from hydroelastic.cli import main
    d = tmp_path_factory.mktemp("design")
    sc = d / "scatter.csv"
    # the tool's own headers: name [unit]
    sc.write_text("Hs [m],Tp [s],heading_deg [deg],duration_s [s],name,occurrences\n"
                  "3.0,9.2,180,300,s1,1\n")
    assert main(["sea-states", "--scatter", str(sc), "--structure", "modal", "--out",
                 str(d / "ss"), "--section-modulus", "30", "--processes", "1"]) == 0
    one = d / "one.csv"
    one.write_text("Hs [m],Tp [s],occurrences [-]\n4.0,12.0,7\n")
    assert main(["long-term", "--scatter", str(one), "--out", str(d / "lt"),
                 "--sea-states", str(d / "ss"), "--years", "1"]) == 0
    assert main(["fatigue", "--scatter", str(one), "--section-modulus", "30",
                 "--out", str(d / "fat")]) == 0
    assert main(["modes", "--out", str(d / "modes.csv")]) == 0
    return d


def test_design_load_csv_headers_are_name_unit(design_files):
    files = sorted(design_files.rglob("*.csv"))
    names = {f.name for f in files}
    for need in ("sea_states.csv", "vbm_s1.csv", "short_term.csv", "loads_s1.csv",
                 "fatigue.csv", "long_term.csv", "long_term_cells.csv", "return_values.csv",
                 "return_values_td.csv", "fatigue_cells.csv", "fatigue_life.csv",
                 "modes.csv"):
        assert need in names, need
    for f in files:
        if f.name in ("scatter.csv", "one.csv"):
            continue
        assert not bad_headers(f), (f.name, bad_headers(f))
        assert "N.m" not in " ".join(headers(f)) and "[1]" not in " ".join(headers(f))
    assert headers(design_files / "ss" / "vbm_s1.csv") == ["time [s]", "eta [m]",
                                                           "M_mid [N m]"]
    h = headers(design_files / "lt" / "long_term.csv")
    assert h == ["value [N m]", "exceedance_per_cycle [-]"]
    st = headers(design_files / "ss" / "short_term.csv")
    assert "td_std [unit]" in st and "fd_m0 [unit2]" in st and "x_section [m]" in st
    from hydroelastic.loads.report import design_unit
    assert design_unit("fd_m0", "N m") == "N2 m2"


def test_design_load_netcdf_has_cf_units(design_files):
    for name in ("vbm_s1.nc", "loads_s1.nc"):
        with xr.open_dataset(design_files / "ss" / name) as ds:
            for k, v in ds.variables.items():
                if "unit" in v.attrs:
                    assert v.attrs["units"] == v.attrs["unit"], (name, k)
            assert "N.m" not in str([v.attrs for v in ds.variables.values()])
    with xr.open_dataset(design_files / "ss" / "vbm_s1.nc") as ds:
        assert ds["M"].attrs["units"] == "N m"


def test_the_tools_own_tables_read_back(design_files):
    """short_term.csv with its units reads by names (results.read_csv_rows) and the long
    term of the sea-states folder used it (return_values_td.csv is there, above)."""
    from hydroelastic.results import read_csv_rows
    rows = read_csv_rows(design_files / "ss" / "short_term.csv")
    m = [r for r in rows if r["quantity"] == "M"]
    assert m and all(r["unit"] == "N m" for r in m) and float(m[0]["td_std"]) > 0
    td = read_csv_rows(design_files / "lt" / "return_values_td.csv")
    assert float(td[0]["value_pos"]) > 0


def test_long_term_and_fatigue_refuse_a_database_missing_wave_energy(tmp_path, capsys):
    """paper_barge's database stops at 2.09 rad/s: a Tp = 2 s sea state (omega_p 3.1
    rad/s) lies mostly outside; refused in one line unless --partial-spectra."""
    from hydroelastic.loads import long_term, scatter, spectral
    sc = tmp_path / "short.csv"
    sc.write_text("Hs,Tp,occurrences\n4.0,12.0,7\n0.5,2.0,1\n")
    cells = scatter.read_diagram(str(sc))
    frac = long_term.database_energy_fractions(cells, (0.05, 2.0938224))
    assert 0.99 < frac[0] < 1.0 and frac[1] < 0.2          # 99.7 % and 11 %
    for cmd in (["long-term"], ["fatigue", "--section-modulus", "30"]):
        code, out, err = _main(cmd + ["--scatter", str(sc), "--out",
                                      str(tmp_path / cmd[0])], capsys)
        assert code == 2, (out, err)
        assert "1 of 2 sea states (probability 0.125) have less than 99% of their wave " \
               "energy inside the database's frequencies" in err
        assert "--partial-spectra" in err and err.strip().count("\n") == 0
        code, out, err = _main(cmd + ["--scatter", str(sc), "--partial-spectra", "--out",
                                      str(tmp_path / (cmd[0] + "2"))], capsys)
        assert code == 0, err
    # a whole spectrum inside: the fraction is 1 within the JONSWAP normalisation
    c = dict(Hs=4.0, Tp=12.0, gamma=3.3, spectrum="jonswap", heading_deg=180.0)
    om = np.linspace(0.01, 20, 200001)
    assert np.trapezoid(spectral.wave_spectrum(c)(om), om) / 1.0 == pytest.approx(1.0,
                                                                                  rel=2e-3)


def test_springing_split_warns_below_the_two_node_frequency(caplog):
    from types import SimpleNamespace

    from hydroelastic.loads import spectral
    db = xr.Dataset(coords={"omega": np.linspace(0.1, 2.0, 5)})
    with caplog.at_level("WARNING"):
        assert not spectral.check_springing_range(db, SimpleNamespace(two_node_omega=2.5),
                                                  0.75)
    assert "below the wet 2-node frequency 2.5 rad/s" in caplog.text
    assert spectral.check_springing_range(db, SimpleNamespace(two_node_omega=1.5), 0.75)


def test_database_variables_carry_units():
    from hydroelastic.hydrodynamics.database import load_database
    from hydroelastic.hydrodynamics.storage import database_units
    db = load_database(hydroelastic.load_case(CASE), "modal")
    want = {"added_mass": "kg", "radiation_damping": "N s/m", "hydrostatic_stiffness": "N/m",
            "excitation_force": "N/m", "added_mass_inf": "kg", "irf": "N/m", "omega": "rad/s"}
    for name, unit in want.items():
        assert db[name].attrs["units"] == unit, name
    assert "exp(-i omega t)" in db["excitation_force"].attrs["complex_convention"]
    # K in N/m: B(omega) = int K cos(omega t) dt (N s/m)
    assert database_units(xr.Dataset({"irf": ("t", [0.0], {"units": "same as x"})}))[
        "irf"].attrs["units"] == "N/m"


def test_figures_show_the_wave_both_structures_and_a_dense_fd_curve(run_and_file,
                                                                      monkeypatch, tmp_path):
    """fig. 6: the wave elevation above the response, in physical units on request; the
    distribution along the hull: the FD curve on 121 points (reference_dataset at any x)
    through the co-simulation markers."""
    import dataclasses

    from hydroelastic.cli.runs import _reference_lines
    from hydroelastic.plots import paper
    r, _, _ = run_and_file
    case = hydroelastic.load_case(CASE)
    figs = []
    from hydroelastic.plots import common
    for mod in (paper, common):
        monkeypatch.setattr(mod, "save", lambda fig, path, dpi=None: figs.append(fig))
    j = case.midship_section
    other = dataclasses.replace(r, structure="fem")       # a second structure, same record
    paper.time_signal_figure([r, other], f"structure.M[{j + 1}]", 1.0, "VBM / x", "t",
                             tmp_path / "a.png", unit="N m")
    wave, resp = figs[-1].axes[:2]
    assert wave.get_ylabel() == "wave at midship (m)" and resp.get_ylabel() == "VBM (N m)"
    eta = wave.lines[0].get_ydata()
    assert 0.99 < eta.max() < 1.01                          # A = 1 m, in m
    styles = {(ln.get_linestyle(), ln.get_linewidth()) for ln in resp.lines}
    assert len(styles) == 2                                  # both structures seen
    lines = _reference_lines(case, [r])
    x, amp = lines["M"]["modal"]
    assert len(x) == 121
    np.testing.assert_allclose(np.interp(r.x_section, x, amp), r.reference["M"], rtol=2e-3)
    paper.distribution_figure([r], "M", case.scales()["M"], case.length, "VBM / s", "t",
                              tmp_path / "b.png", lines=lines["M"])
    ax = figs[-1].axes[0]
    assert max(len(ln.get_xdata()) for ln in ax.lines) == 121
    assert ax.get_xlabel().startswith("x / L")
    paper.distribution_figure([r], "M", case.scales()["M"], case.length, "VBM / s", "t",
                              tmp_path / "c.png", lines=lines["M"], unit="N m")
    assert figs[-1].axes[0].get_xlabel().startswith("x (m")


def test_rao_is_the_dataset_of_rao_nc_with_heave_and_pitch(run_and_file):
    """hydroelastic.rao: rao.nc's Dataset; heave and pitch RAOs beside the section loads,
    co-simulation and FD, the FD heave / A equal to the reference's |heave| / A."""
    r, ds, _ = run_and_file
    rao = hydroelastic.rao(CASE, "modal", [1.0], processes=1)
    assert isinstance(rao, xr.Dataset)
    for name in ("heave_rao", "heave_rao_fd", "pitch_rao", "pitch_phase_fd",
                 "bending_moment_rao", "deflection_rao_fd"):
        assert name in rao, name
    assert rao["heave_rao"].dims == ("structure", "lambda_over_L")
    ref = hydroelastic.reference(CASE, "modal", 1.0)
    A = hydroelastic.load_case(CASE).wave_amplitude
    assert float(rao["heave_rao_fd"][0, 0]) == pytest.approx(
        float(ref["heave_amplitude"][0]) / A, rel=1e-12)
    assert float(rao["pitch_phase_fd"][0, 0]) == pytest.approx(
        float(ref["pitch_phase"][0]), abs=1e-9)
    # co-simulation at T/50: heave (small at lambda/L = 1, 0.083 A) within 0.4 %
    assert float(rao["heave_rao"][0, 0]) == pytest.approx(float(rao["heave_rao_fd"][0, 0]),
                                                          rel=1e-2)
    j = hydroelastic.load_case(CASE).midship_section
    assert float(rao["bending_moment_phase_fd"][0, 0, j]) == pytest.approx(
        float(ds["bending_moment_phase_fd"][j]), abs=1e-9)


def test_case_sweep_has_no_float_noise():
    from hydroelastic.studies.sweeps import case_sweep
    lols = case_sweep(hydroelastic.load_case(CASE))
    assert all(repr(v) == repr(round(v, 12)) and len(repr(v)) <= 6 for v in lols), lols


def test_cli_sweep_has_no_float_noise():
    from hydroelastic.cli.common import lambdas
    assert lambdas("0.3:3.0:28")[1] == 0.4 and repr(lambdas("0.3:3.0:28")[1]) == "0.4"


def test_rao_figure_dense_curve_and_physical_units(monkeypatch, tmp_path):
    from hydroelastic.cli.sweeps import _dense_raos
    from hydroelastic.plots import common, paper
    figs = []
    for mod in (paper, common):
        monkeypatch.setattr(mod, "save", lambda fig, path, dpi=None: figs.append(fig))
    case = hydroelastic.load_case(CASE)
    j = case.midship_section
    dense = _dense_raos(case, ("modal",), [0.6, 1.8], j, j, False)
    lol, rao = dense["M"]["modal"]
    assert len(lol) == 100 and 0.6 - 1e-9 <= lol.min() and lol.max() <= 1.8 + 1e-9
    table = [dict(structure="modal", lambda_over_L=v, M=float(np.interp(v, lol[::-1],
                                                                        rao[::-1])),
                  M_fd=float(np.interp(v, lol[::-1], rao[::-1]))) for v in (0.6, 1.2, 1.8)]
    f = case.scales()["M"] / case.wave_amplitude
    paper.rao_figure(table, "M", "VBM / A (N m/m)", "t", tmp_path / "r.png", factor=f,
                     lines=dense["M"])
    line = figs[-1].axes[0].lines[0]
    assert len(line.get_xdata()) == 100
    np.testing.assert_allclose(line.get_ydata(), rao * f)
    assert 1e8 < max(line.get_ydata()) < 1e9            # paper_barge: 7.4e8 N m per m


def test_run_and_reference_commands_write_unit_headers(tmp_path, capsys):
    """The CLI's run files (amplitudes.csv, harmonics.csv, the time series) and
    reference.csv: name [unit], text columns alone, no float noise in lambda/L."""
    code, out, err = _main(["run", "--structure", "modal", "--lambda-over-L", "1.0",
                            "--out", str(tmp_path / "run")], capsys)
    assert code == 0, err
    code, out, err = _main(["reference", "--lambda-over-L", "0.3:3.0:28", "--out",
                            str(tmp_path / "ref")], capsys)
    assert code == 0, err
    files = sorted(tmp_path.rglob("*.csv"))
    assert {"amplitudes.csv", "harmonics.csv", "reference.csv"} <= {f.name for f in files}
    for f in files:
        assert not bad_headers(f), (f.name, bad_headers(f))
    amp = headers(tmp_path / "run" / "amplitudes.csv")
    assert "deflection [m]" in amp and "elastic_deflection [m]" in amp
    assert "elastic_deflection phase FD [deg]" in amp
    h = headers(tmp_path / "run" / "harmonics.csv")
    assert h[:4] == ["structure", "signal", "unit", "lambda_over_L [-]"] and "h1 [unit]" in h
    from hydroelastic.results import read_csv_rows
    rows = read_csv_rows(tmp_path / "ref" / "reference.csv")
    assert rows[1]["lambda_over_L"] == "0.4"
    series = headers(next((tmp_path / "run").glob("*_modal_*.csv")))
    assert "wave_elevation [m]" in series and any(c.startswith("elastic_deflection@x=")
                                                   for c in series)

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
    """Columns of a CSV file whose header is not ``name [unit]`` (a text column such as
    ``structure`` has the unit ``[-]``? no: text columns are named alone)."""
    return [h for h in headers(path) if not HEADER.match(h) and h not in TEXT_COLUMNS]


#: columns of text (no unit): named alone
TEXT_COLUMNS = {"structure", "name", "group", "quantity", "signal", "scheme", "failure",
                "settled", "status", "spectrum", "unit", "kind", "level", "detail"}


def test_run_files_have_unit_headers(run_and_file):
    _, _, out = run_and_file
    for f in out.glob("*.csv"):
        assert not bad_headers(f), (f.name, bad_headers(f))

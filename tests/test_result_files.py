"""Result files a user can open without reading our code: dimensions, units, provenance,
phases against the frequency domain, CSV headers with units."""
import csv
import math

import numpy as np
import pytest
import xarray as xr

from hydroelastic.cli import main


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    assert main(["run", "--structure", "both", "--out", str(out)]) == 0
    return out


def test_run_netcdf_has_dimensions_units_and_provenance(run_folder):
    files = sorted(run_folder.glob("*.nc"))
    assert [f.name for f in files] == ["paper_barge_fem_lol1.000.nc",
                                       "paper_barge_modal_lol1.000.nc"]
    with xr.open_dataset(files[1]) as ds:
        assert ds["bending_moment"].dims == ("time", "x")
        assert ds["bending_moment"].attrs["units"] == "N m"
        assert ds["deflection"].attrs["units"] == "m"
        assert ds["x"].attrs["units"] == "m" and ds["time"].attrs["units"] == "s"
        assert list(ds["x_over_L"].values[:2]) == [0.1, 0.2]      # no float noise
        assert ds.attrs["Conventions"] == "CF-1.8"
        assert "[hull]" in ds.attrs["case_file_text"]
        assert len(ds.attrs["hydro_fmu_sha256"]) == 64 and ds.attrs["database_key"]
        assert ds.attrs["source"].startswith("hydroelastic ")
        assert '"kind": "gauss-seidel"' in ds.attrs["scheme"]
        assert ds["wave_elevation"].attrs["standard_name"] == \
            "sea_surface_height_above_mean_sea_level"
        mid = ds["bending_moment"].sel(x=143.3, method="nearest")
        assert mid.attrs["units"] == "N m" and mid.sizes["time"] > 1000


def test_run_phases_and_deflection_agree_with_the_frequency_domain(run_folder):
    with xr.open_dataset(run_folder / "paper_barge_modal_lol1.000.nc") as ds:
        for name in ("bending_moment", "deflection"):
            a, a_fd = ds[f"{name}_amplitude"].values, ds[f"{name}_amplitude_fd"].values
            p, p_fd = ds[f"{name}_phase"].values, ds[f"{name}_phase_fd"].values
            big = a_fd > 0.2 * a_fd.max()
            assert np.all(np.abs(a[big] / a_fd[big] - 1) < 0.01), name
            dphi = (p - p_fd + 180) % 360 - 180
            assert np.all(np.abs(dphi[big]) < 1.0), (name, dphi[big])
        # the phase is measured against the crest at midship: the recorded elevation
        # at midship is A cos(omega t) after the ramp
        t, eta = ds["time"].values, ds["wave_elevation"].values
        w = ds.attrs["omega"]
        late = t > t[-1] - 2 * math.pi / w
        assert np.allclose(eta[late], np.cos(w * t[late]), atol=1e-6)


def test_csv_headers_carry_units(run_folder):
    with open(run_folder / "paper_barge_modal_lol1.000.csv") as fh:
        head = next(csv.reader(fh))
    assert head[:4] == ["time [s]", "wave_elevation [m]", "heave [m]", "pitch [rad]"]
    assert "bending_moment@x=143.3m [N m]" in head and "deflection@x=28.66m [m]" in head
    rows = list(csv.DictReader((run_folder / "amplitudes.csv").open()))
    assert {"x [m]", "bending_moment [N m]", "bending_moment FD [N m]",
            "bending_moment phase [deg]", "deflection [m]"} <= set(rows[0])
    assert rows[0]["x [m]"] == "28.66"


def test_rao_netcdf_carries_its_normalisation(tmp_path):
    out = tmp_path / "rao"
    assert main(["rao", "--structure", "modal", "--lambda-over-L", "0.8,1.0",
                 "--processes", "1", "--out", str(out)]) == 0
    with xr.open_dataset(out / "rao.nc") as ds:
        assert ds["bending_moment_rao"].dims == ("structure", "lambda_over_L", "x")
        assert ds["bending_moment_rao"].attrs["normalisation"] == "VBM / (rho g A L^2 B)"
        assert "rho g A L^2 B" in ds.attrs["normalisation"]
        r = ds["bending_moment_rao"].sel(structure="modal", x=143.3, method="nearest")
        r_fd = ds["bending_moment_rao_fd"].sel(structure="modal", x=143.3, method="nearest")
        assert np.allclose(r, r_fd, rtol=0.01)
    rows = list(csv.DictReader((out / "rao.csv").open()))
    assert float(rows[1]["M_nd@0.500 [-]"]) == pytest.approx(
        float(rows[1]["M_nd@0.500_fd [-]"]), rel=0.01)
    assert abs(float(rows[1]["M_phase@0.500 [deg]"])
               - float(rows[1]["M_phase@0.500_fd [deg]"])) < 1.0


def test_fmus_carry_a_default_experiment_that_runs(tmp_path):
    """fmpy.simulate_fmu(fmu) with no arguments runs something meaningful: the Hydro FMU
    40 wave periods of the case's wave (its excitation and elevation), a structure FMU 20
    periods of its first elastic dry mode."""
    import fmpy
    from hydroelastic.build import build_hydro_fmu, build_structure_fmu
    from hydroelastic.case import resolve
    from hydroelastic.hydrodynamics.database import load_database
    case = resolve("paper_barge")
    db = load_database(case, "modal", build=False)
    hydro = build_hydro_fmu(case, "modal", tmp_path, db)
    structure = build_structure_fmu(case, "modal", tmp_path, "modal", db)
    T = 2 * math.pi / case.wave_frequency(1.0)
    de = fmpy.read_model_description(str(hydro)).defaultExperiment
    assert float(de.stopTime) == pytest.approx(40 * T, rel=1e-6)
    assert float(de.stepSize) == pytest.approx(T / 50, rel=1e-6)
    r = fmpy.simulate_fmu(str(hydro))
    late = r["time"] > 10 * T
    assert np.max(np.abs(r["eta"][late])) == pytest.approx(case.wave_amplitude, rel=1e-3)
    de = fmpy.read_model_description(str(structure)).defaultExperiment
    assert float(de.stepSize) == pytest.approx(2 * math.pi / 3.0775 / 50, rel=1e-3)
    r = fmpy.simulate_fmu(str(structure), start_values={"q_start[3]": 0.01})
    assert np.max(np.abs(r["q[3]"])) == pytest.approx(0.01, rel=0.05)

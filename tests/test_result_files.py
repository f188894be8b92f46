"""Result files a user can open without reading our code: dimensions, units, provenance,
phases against the frequency domain, CSV headers with units."""
import csv
import math

import numpy as np
import pytest
import xarray as xr

from hydroelastic.cli import main


#: deflection points besides the output sections (m) of the run and RAO tests
POINTS = (150.5, 280.0)


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    assert main(["run", "--structure", "both", "--deflection-x",
                 ",".join(map(str, POINTS)), "--out", str(out)]) == 0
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


def test_run_deflection_at_the_sections_and_the_requested_points(run_folder):
    """deflection(time, x_deflection): the output sections and --deflection-x, in m, its
    steady amplitude and phase beside the FD ones; midship TD = FD within the 1 % of the
    VBM (measured 2.6e-3 modal, 2e-5 FE at lambda/L = 1)."""
    for structure in ("modal", "fem"):
        with xr.open_dataset(run_folder / f"paper_barge_{structure}_lol1.000.nc") as ds:
            xw = ds["x_deflection"].values
            assert set(ds["x"].values) | set(POINTS) == set(xw) and np.all(np.diff(xw) > 0)
            assert ds["deflection"].dims == ("time", "x_deflection")
            assert ds["x_deflection"].attrs["units"] == "m"
            assert ds["x_deflection_over_L"].values[list(xw).index(280.0)] == \
                pytest.approx(280.0 / 286.6)
            for name in ("deflection", "deflection_amplitude", "deflection_amplitude_fd"):
                assert ds[name].attrs["units"] == "m" and ds[name].attrs["long_name"]
            assert ds["deflection_phase_fd"].attrs["units"] == "degree"
            a = ds["deflection_amplitude"].sel(x_deflection=143.3)
            a_fd = ds["deflection_amplitude_fd"].sel(x_deflection=143.3)
            assert abs(float(a / a_fd) - 1) < 0.01, (structure, float(a), float(a_fd))
            # the steady amplitude is that of the recorded series at the point
            late = ds["time"].values > ds["time"].values[-1] - 2 * math.pi / ds.attrs["omega"]
            w = ds["deflection"].sel(x_deflection=150.5).values[late]
            assert (w.max() - w.min()) / 2 == pytest.approx(
                float(ds["deflection_amplitude"].sel(x_deflection=150.5)), rel=0.01)
    rows = list(csv.DictReader((run_folder / "amplitudes.csv").open()))
    at = {(r["structure"], r["x [m]"]): r for r in rows}
    assert len(rows) == 2 * len(xw)
    extra = at["modal", "150.5"]
    assert math.isnan(float(extra["bending_moment [N m]"]))      # not an output section
    assert float(extra["deflection [m]"]) == pytest.approx(float(extra["deflection FD [m]"]),
                                                           rel=0.01)
    mid = at["fem", "143.3"]
    assert float(mid["deflection [m]"]) == pytest.approx(float(mid["deflection FD [m]"]),
                                                         rel=0.01)
    assert float(mid["deflection/A [-]"]) == float(mid["deflection [m]"]) / 1.0   # A = 1 m
    with open(run_folder / "paper_barge_fem_lol1.000.csv") as fh:
        head = next(csv.reader(fh))
    assert "deflection@x=150.5m [m]" in head and "deflection@x=280m [m]" in head
    assert (run_folder / "deflection_along.png").stat().st_size > 10_000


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
                 "--deflection-x", "150.5", "--processes", "1", "--out", str(out)]) == 0
    with xr.open_dataset(out / "rao.nc") as ds:
        assert ds["bending_moment_rao"].dims == ("structure", "lambda_over_L", "x")
        assert ds["bending_moment_rao"].attrs["normalisation"] == "VBM / (rho g A L^2 B)"
        assert "rho g A L^2 B" in ds.attrs["normalisation"]
        r = ds["bending_moment_rao"].sel(structure="modal", x=143.3, method="nearest")
        r_fd = ds["bending_moment_rao_fd"].sel(structure="modal", x=143.3, method="nearest")
        assert np.allclose(r, r_fd, rtol=0.01)
        w = ds["deflection_rao"]
        assert w.dims == ("structure", "lambda_over_L", "x_deflection")
        assert w.attrs["normalisation"] == "w / A" and w.attrs["units"] == "1"
        assert 150.5 in ds["x_deflection"].values and ds["x_deflection"].attrs["units"] == "m"
        assert np.allclose(w, ds["deflection_rao_fd"], rtol=0.01)
    rows = list(csv.DictReader((out / "rao.csv").open()))
    assert float(rows[1]["M_nd@0.500 [-]"]) == pytest.approx(
        float(rows[1]["M_nd@0.500_fd [-]"]), rel=0.01)
    assert abs(float(rows[1]["M_phase@0.500 [deg]"])
               - float(rows[1]["M_phase@0.500_fd [deg]"])) < 1.0
    for r in rows:         # midship deflection RAO: TD = FD within the VBM's 1 %
        assert float(r["w_nd@0.500 [-]"]) == pytest.approx(float(r["w_nd@0.500_fd [-]"]),
                                                           rel=0.01)
        assert abs(float(r["w_phase@0.500 [deg]"]) - float(r["w_phase@0.500_fd [deg]"])) < 1.0
        assert float(r["w_nd@0.525 [-]"]) > 0 and float(r["w_nd@0.525_fd [-]"]) > 0
    assert (out / "deflection_rao_along.png").stat().st_size > 10_000


def test_rao_and_reference_take_the_coarse_database(tmp_path):
    """``--coarse`` on ``rao`` and ``reference`` is the coarse database variant, as on
    ``run``: issc_6750teu ships only the coarse one (without --coarse the command would
    build the full one by a BEM solve)."""
    from hydroelastic.case import resolve
    from hydroelastic.frequency_domain import response
    from hydroelastic.hydrodynamics.database import load_database
    from hydroelastic.studies.runs import reference_amplitudes
    case = resolve("issc_6750teu")
    assert main(["rao", "--case", "issc_6750teu", "--coarse", "--structure", "modal",
                 "--lambda-over-L", "1.0", "--processes", "1", "--out",
                 str(tmp_path / "rao")]) == 0
    assert main(["reference", "--case", "issc_6750teu", "--coarse", "--structure", "modal",
                 "--lambda-over-L", "1.0", "--out", str(tmp_path / "ref")]) == 0
    db = load_database(case, "modal", coarse=True, build=False, progress=False)
    omega = case.wave_frequency(1.0)
    amp, _ = reference_amplitudes(response(case, "modal", db, [omega]), case, "modal")
    j = case.midship_section
    tag = f"{case.x_sections[j] / case.length:.3f}"
    rao = next(csv.DictReader((tmp_path / "rao" / "rao.csv").open()))
    ref = next(csv.DictReader((tmp_path / "ref" / "reference.csv").open()))
    for key, scale in (("M", case.scales()["M"]), ("w", case.wave_amplitude)):
        fd = amp[key][j] / scale
        assert float(rao[f"{key}_nd@{tag}_fd [-]"]) == pytest.approx(fd, rel=1e-9)
        assert float(ref[f"{key}_nd@{tag} [-]"]) == pytest.approx(fd, rel=1e-9)
        assert float(rao[f"{key}_nd@{tag} [-]"]) == pytest.approx(fd, rel=0.01)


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

"""Hydrodynamic databases: layout, shipped files, box-barge physics, depth, errors, real hull."""
import dataclasses
import math

import numpy as np
import pytest

from hydroelastic.case import resolve
from hydroelastic.hydrodynamics import database as db
from hydroelastic.hydrodynamics.database import (DatabaseError, build_database, load_database, read_database, save_database, summary)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(scope="module")
def modal(cache):
    return load_database("paper_barge", "modal", build=False, cache_dir=cache)


@pytest.fixture(scope="module")
def stations(cache):
    return load_database("paper_barge", "stations", build=False, cache_dir=cache)


def test_shipped_databases_match_the_case(modal, stations):
    from hydroelastic.structure import basis_from_case
    case = resolve("paper_barge")
    for ds, kind in ((modal, "modal"), (stations, "stations")):
        basis = basis_from_case(case, kind)
        assert ds.attrs["basis_signature"] == basis.signature()
        assert ds.attrs["database_key"] == db.database_key(case, basis)
        assert ds.attrs["file"].endswith(f"paper_barge_{kind}.nc")
        assert db.shipped_path("paper_barge", kind).stat().st_size < 5e6
        assert [str(n) for n in ds["radiating_dof"].values] == basis.names


def test_layout_is_capytaine_plus_extras(stations):
    ds = stations
    n = ds.sizes["radiating_dof"]
    assert ds["added_mass"].dims == ("omega", "influenced_dof", "radiating_dof")
    assert ds["radiation_damping"].dims == ("omega", "influenced_dof", "radiating_dof")
    for v in ("excitation_force", "Froude_Krylov_force", "diffraction_force"):
        assert ds[v].dims == ("omega", "wave_direction", "influenced_dof")
        assert np.iscomplexobj(ds[v].values)
    assert np.allclose(ds["excitation_force"], ds["Froude_Krylov_force"] + ds["diffraction_force"])
    assert ds["added_mass_inf"].shape == (n, n)
    assert ds["hydrostatic_stiffness"].dims == ("influenced_dof", "radiating_dof")
    assert ds["irf"].dims == ("time", "influenced_dof", "radiating_dof")
    assert ds["basis_shape"].dims == ("radiating_dof", "x_basis")
    assert ds["basis_x_nodes"].size == n
    assert ds.attrs["irf_on_disk"] == 0                # recomputed on load (41 x 41 dofs)
    for key in ("case_name", "case_key", "capytaine_version", "rho", "g", "depth",
                "creation_time", "solve_time_s", "mesh_panels", "panel_size",
                "ogilvie_error_added_mass", "ogilvie_error_damping", "phase_reference_x"):
        assert key in ds.attrs, key
    text = summary(ds)
    assert "Ogilvie" in text and "41 dofs" in text and "node_1" in text


def test_save_load_roundtrip(modal, tmp_path):
    p = save_database(modal, tmp_path / "x.nc")
    back = read_database(p)
    for v in ("added_mass", "excitation_force", "irf", "hydrostatic_stiffness"):
        assert np.array_equal(back[v].values, modal[v].values), v


def test_irf_recomputed_on_load_equals_built(stations):
    from hydroelastic.hydrodynamics.irf import add_irf
    fresh = add_irf(stations.drop_vars(["irf", "time"]).copy(), stations.attrs["irf_dt"],
                    stations.attrs["irf_duration"],
                    tail_exponent=int(stations.attrs["irf_tail_exponent"]))
    assert np.array_equal(fresh["irf"].values, stations["irf"].values)


def test_box_barge_physics(modal, stations):
    """Acceptance: C_heave = rho g L B; A(omega_min) > 0; diagonal B >= 0 everywhere."""
    case = resolve("paper_barge")
    kwp = case.rho * case.g * case.length * case.breadth
    assert modal["hydrostatic_stiffness"].values[0, 0] == pytest.approx(kwp, rel=5e-3)
    # stations: the consistent nodal matrix sums to rho g L B
    assert stations["hydrostatic_stiffness"].values.sum() == pytest.approx(kwp, rel=5e-3)
    for ds in (modal, stations):
        A0 = np.diagonal(ds["added_mass"].isel(omega=0).values)
        assert np.all(A0 > 0)
        Bd = np.diagonal(ds["radiation_damping"].values, axis1=1, axis2=2)
        # non-negative up to round-off: the smallest value is -1.3e-5 of its maximum
        # (elastic_6 at 0.23 rad/s, where that mode hardly radiates); no irregular-
        # frequency dips (the lid removes them)
        assert np.all(Bd >= -1e-4 * Bd.max(axis=0)), f"min diagonal damping {Bd.min()}"
        assert np.all(np.diag(ds["added_mass_inf"].values) > 0)


def test_hydrostatic_stiffness_matches_structure(modal):
    from hydroelastic.structure import basis_from_case
    from hydroelastic.structure import beam_from_case
    case = resolve("paper_barge")
    beam = beam_from_case(case)
    _, _, C = beam.generalised_matrices(basis_from_case(case, "modal").modes)
    Cd = modal["hydrostatic_stiffness"].values
    assert np.max(np.abs(Cd - C)) < 1e-6 * np.max(np.abs(C))


@pytest.fixture(scope="module")
def coarse_modal():
    return build_database("paper_barge", "modal", coarse=True, cache_dir=False, progress=False)


def test_coarse_rebuild_agrees_with_shipped(modal, coarse_modal):
    """Coarse rebuild (10 m panels, 20 frequencies) vs the shipped database (5 m, 60).

    Heave and pitch, at 15 wave frequencies 0.27-1.33 rad/s (lambda/L 3-0.3),
    difference relative to the maximum over that range.  Measured: added mass
    1.0 / 1.1 %, damping 2.9 / 3.2 %, |excitation| 3.2 / 5.3 % (the elastic modes,
    not tested, differ by up to 1.5 % (A), 10 % (B), 14 % (|X|): 10 m panels are
    too coarse for them).
    """
    case = resolve("paper_barge")
    lo, hi = db.wave_band(case)
    w = np.linspace(lo, hi, 15)

    def diag(ds, var, i):
        v = ds[var].values
        return v[:, 0, i] if var == "excitation_force" else v[:, i, i]

    for var, tol in (("added_mass", 0.02), ("radiation_damping", 0.04),
                     ("excitation_force", 0.06)):
        for i in (0, 1):
            a = np.interp(w, modal["omega"].values, np.abs(diag(modal, var, i)))
            b = np.interp(w, coarse_modal["omega"].values, np.abs(diag(coarse_modal, var, i)))
            assert np.max(np.abs(a - b)) < tol * np.max(np.abs(a)), (var, i)
    # measured 2.8 % (A) and 2.2 % (B) on the coarse grid
    assert coarse_modal.attrs["ogilvie_error_added_mass"] < 0.05
    assert coarse_modal.attrs["ogilvie_error_damping"] < 0.05


def test_finite_depth():
    """Depth 2 L agrees with deep water at the wave frequencies; 58.5 m differs."""
    case = resolve("paper_barge")
    om = [0.3, 0.5, 0.8, 1.2]
    res = {}
    for d in (math.inf, 2 * case.length, 58.5):
        c = dataclasses.replace(case, depth=d)
        res[d] = build_database(c, "modal", coarse=True, omegas=om, cache_dir=False,
                                progress=False)
    deep, mid, shallow = res[math.inf], res[2 * case.length], res[58.5]
    assert mid.attrs["depth"] == pytest.approx(2 * case.length)

    def err(a, b, var, dofs=slice(None), freqs=slice(None)):
        X, Y = a[var].values, b[var].values
        if X.ndim == 3 and var == "excitation_force":
            X, Y = X[:, 0, :], Y[:, 0, :]
            return np.max(np.abs(X - Y)[freqs, dofs] / np.abs(X).max(axis=0)[dofs])
        d = np.sqrt(np.abs(np.diagonal(X, axis1=1, axis2=2)).max(axis=0))
        return np.max((np.abs(X - Y) / np.outer(d, d)[None])[freqs][:, dofs, dofs])

    for var in ("added_mass", "radiation_damping", "excitation_force"):
        # pitch and elastic modes (no net volume flux): measured <= 1.3e-4
        assert err(deep, mid, var, slice(1, None)) < 1e-3, var
        # heave at 0.3-0.8 rad/s: measured A 0.27 %, B 0.21 %, X 0.12 %
        assert err(deep, mid, var, slice(0, 1), slice(0, 3)) < 0.01, var
    # heave damping at 1.2 rad/s (k h = 84) differs by 3.4 % of its value (1.24 % of its
    # maximum): Capytaine's finite-depth Green function, error ~ 1/h (4 L: 1.7 %, 10 L: 0.7 %)
    assert err(deep, mid, "radiation_damping", slice(0, 1)) < 0.02
    for var in ("added_mass", "radiation_damping", "excitation_force"):
        assert err(deep, shallow, var) > 0.1, var      # measured 33 %, 38 %, 61 %
    assert not np.allclose(deep["wavenumber"], shallow["wavenumber"])


def test_missing_and_unreadable_database_files(tmp_path):
    with pytest.raises(DatabaseError, match="does not exist"):
        read_database(tmp_path / "none.nc")
    bad = tmp_path / "bad.nc"
    bad.write_bytes(b"not a netcdf file")
    with pytest.raises(DatabaseError, match="could not be read"):
        read_database(bad)
    import xarray as xr
    other = tmp_path / "other.nc"
    xr.Dataset({"a": ("x", [1.0, 2.0])}).to_netcdf(other)
    with pytest.raises(DatabaseError, match="lacks added_mass"):
        read_database(other)
    case = dataclasses.replace(resolve("paper_barge"), n_omega=7)   # key not shipped
    with pytest.raises(DatabaseError, match="no database"):
        load_database(case, "modal", build=False, cache_dir=tmp_path)


def test_cache_roundtrip(tmp_path, monkeypatch):
    monkeypatch.setenv("HYDROELASTIC_CACHE", str(tmp_path))
    case = dataclasses.replace(resolve("paper_barge"), n_omega=12, panel_size=12.0,
                               memory_time=20.0)
    assert db.default_cache_dir() == tmp_path
    with pytest.raises(DatabaseError):
        load_database(case, "modal", build=False)
    built = load_database(case, "modal", progress=False)       # builds and caches
    files = list(tmp_path.glob("paper_barge_modal_*.nc"))
    assert len(files) == 1
    again = load_database(case, "modal", build=False)
    assert np.array_equal(again["added_mass"].values, built["added_mass"].values)


def _check_real_hull(kind):
    from hydroelastic.hydrodynamics.hull_geometry import hull_sections
    from hydroelastic.structure import beam_from_case
    case = resolve("issc_6750teu")
    sec = hull_sections(case)
    assert beam_from_case(case).total_mass() / case.rho == pytest.approx(sec.volume, rel=0.01)
    # hydro.lid = "auto" would leave the lid out of a 0.5 rad/s grid (the first irregular
    # frequency, about 1 rad/s, is above it): ask for it, the lid is what is checked here
    case = dataclasses.replace(case, lid=True)
    ds = build_database(case, kind, omegas=[0.5], cache_dir=False, progress=False)
    assert ds.attrs["mesh_panels"] == 4968 and ds.attrs["mesh_symmetric"] == 1
    assert ds.attrs["lid_panels"] > 0
    C = ds["hydrostatic_stiffness"].values
    if kind == "stations":
        assert C.sum() == pytest.approx(case.rho * case.g * sec.waterplane_area, rel=5e-3)
    assert np.all(np.diag(ds["added_mass_inf"].values) > 0)
    Bd = np.diagonal(ds["radiation_damping"].values, axis1=1, axis2=2)
    assert np.all(Bd >= -1e-4 * Bd.max(axis=0))
    assert np.all(np.isfinite(ds["excitation_force"].values))
    return ds


@pytest.mark.slow
def test_issc_real_hull_stations_database():
    """issc_6750teu: the mesh loads, clips and builds a one-frequency stations database."""
    ds = _check_real_hull("stations")
    assert ds.sizes["radiating_dof"] == 41


@pytest.mark.slow
def test_issc_real_hull_modal_database():
    """The modal variant needs the FE modes of the non-uniform beam (fmus.structure.fem)."""
    fem = pytest.importorskip("fmus.structure.fem")
    if not hasattr(fem, "FEModes"):
        pytest.skip("fmus.structure.fem.FEModes not available yet")
    ds = _check_real_hull("modal")
    assert [str(n) for n in ds["radiating_dof"].values][:2] == ["heave", "pitch"]


def test_a_basis_equal_to_round_off_finds_its_database():
    """The FE-derived modes of issc_6750teu differ by ~4e-9 with the number of BLAS
    threads, and so does their signature (the fields rounded to 1e-9): the shipped database
    is still found (same fields within BASIS_TOLERANCE), a basis that differs more is not."""
    import os
    import subprocess
    import sys
    from hydroelastic.hydrodynamics.database import BASIS_TOLERANCE, basis_matches
    from hydroelastic.structure import basis_from_case
    code = ("from hydroelastic.hydrodynamics.database import load_database;"
            "from hydroelastic.structure import basis_from_case;"
            "from hydroelastic.case import resolve;"
            "ds = load_database('issc_6750teu', 'modal', build=False, coarse=True);"
            "print(ds.attrs['basis_signature'], basis_from_case(resolve('issc_6750teu'), "
            "'modal').signature())")
    for threads in ("1", "2"):
        env = dict(os.environ, OPENBLAS_NUM_THREADS=threads, OMP_NUM_THREADS=threads)
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, timeout=300)
        assert out.returncode == 0, out.stderr[-2000:]
        print(f"\n{threads} BLAS thread(s): stored / case basis signature "
              f"{out.stdout.split()[-2:]}")
    case = resolve("issc_6750teu")
    ds = load_database(case, "modal", build=False, coarse=True)
    basis = basis_from_case(case, "modal")
    assert basis_matches(ds, basis)

    class Shifted:                       # the same basis, one field moved
        def __init__(self, b, by):
            self.b, self.by = b, by
            self.names, self.x_aft, self.x_fore = b.names, b.x_aft, b.x_fore

        def __call__(self, x):
            v = self.b(x).copy()
            v[2] += self.by
            return v

        def signature(self):
            return "other"
    scale = max(1.0, float(np.abs(ds["basis_shape"].values).max()))
    assert basis_matches(ds, Shifted(basis, 0.1 * BASIS_TOLERANCE * scale))
    assert not basis_matches(ds, Shifted(basis, 10 * BASIS_TOLERANCE * scale))

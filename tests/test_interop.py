"""Interop (docs/interop.md): WAMIT and plain-Capytaine imports, WAMIT / BEMIO / HydroDyn
exports, read back and checked; the Hydro FMU on an imported database; hostile inputs.

Tolerances (measured on paper_barge modal, the values written with %.8E):
WAMIT round trip coefficients <= 3e-9 and frequency-domain response <= 2e-9
relative (tested 1e-8); HydroDyn .ss (%.10E) impulse response = our realisation
to 2e-11 (tested 1e-9); Capytaine's own WAMIT export (%12.6e) against our import
of the same solve: 2.4e-7 (tested 2e-6).
"""
import math
import shutil

import numpy as np
import pytest

from hydroelastic.interop import InteropError

L_BOX, B_BOX, T_BOX = 20.0, 4.0, 2.0
BOX_CASE = """name = "tiny_box"
[hull]
length = 20.0
breadth = 4.0
draft = 2.0
[stiffness]
EI = 1.0e9
[structure]
n_elastic_modes = 1
[hydro]
omega_min = 0.2
omega_max = 4.0
memory_time = 60.0
irf_dt = 0.05
[waves]
lambda_over_L = [1.0, 3.0, 3]
"""


@pytest.fixture(scope="module")
def case():
    from hydroelastic.case import resolve
    return resolve("paper_barge")


@pytest.fixture(scope="module")
def db(case):
    from hydroelastic.hydrodynamics.database import load_database
    return load_database(case, "modal", build=False)


@pytest.fixture(scope="module")
def wamit_files(db, tmp_path_factory):
    from hydroelastic.interop.basis import write_basis_csv
    from hydroelastic.interop.wamit import export_wamit
    d = tmp_path_factory.mktemp("wamit")
    out = export_wamit(db, d / "pb")
    write_basis_csv(d / "pb_basis.csv", db)
    return d, out


@pytest.fixture(scope="module")
def imported(case, wamit_files):
    from hydroelastic.interop.wamit import import_wamit
    d, _ = wamit_files
    return import_wamit(d / "pb", case, d / "pb_basis.csv")


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


# --- WAMIT ----------------------------------------------------------------------------------
def test_wamit_files_hold_every_mode_in_wamit_numbering(wamit_files, db):
    d, out = wamit_files
    assert out["modes"] == {3: "heave", 5: "pitch", 7: "elastic_1", 8: "elastic_2",
                            9: "elastic_3", 10: "elastic_4", 11: "elastic_5", 12: "elastic_6"}
    lines = (d / "pb.1").read_text().splitlines()
    assert len(lines) == (1 + db.sizes["omega"]) * 64          # PER = 0 block + every period
    per, i, j, a = lines[0].split()
    assert float(per) == 0 and (i, j) == ("3", "3")
    L, B = 286.6, 40.0
    c33 = next(float(ln.split()[2]) for ln in (d / "pb.hst").read_text().splitlines()
               if ln.split()[:2] == ["3", "3"])
    assert c33 == pytest.approx(L * B, rel=1e-6)                # Cbar33 = waterplane area
    # .3: exp(+i omega t): the FK heave force at the longest wave is real positive, phase 0
    fk = [ln.split() for ln in (d / "pb.3fk").read_text().splitlines()]
    longest = max(float(r[0]) for r in fk)
    heave = next(r for r in fk if float(r[0]) == longest and r[2] == "3")
    assert float(heave[1]) == 180.0 and abs(float(heave[4])) < 1.0
    assert float(heave[3]) == pytest.approx(L * B, rel=0.01)


def test_wamit_round_trip_gives_the_same_database_and_response(case, db, imported):
    from hydroelastic.frequency_domain import response
    assert imported.attrs["basis_signature"] == db.attrs["basis_signature"]
    assert imported.attrs["basis_source"] == "case"
    assert [str(v) for v in imported["radiating_dof"].values] == list(db.attrs["basis_names"]
                                                                      .split(","))
    assert _rel(imported["omega"], db["omega"]) < 1e-14
    for v in ("added_mass", "radiation_damping", "excitation_force", "Froude_Krylov_force",
              "diffraction_force", "added_mass_inf", "hydrostatic_stiffness", "irf"):
        assert _rel(imported[v], db[v].transpose(*imported[v].dims)) < 1e-8, v
    omegas = np.linspace(0.3, 1.5, 7)
    r0, r1 = response(case, "modal", db, omegas), response(case, "modal", imported, omegas)
    for v in ("heave", "pitch", "bending_moment", "shear_force", "w"):
        assert _rel(r1[v].values, r0[v].values) < 1e-8, v


def test_hydro_fmu_runs_on_an_imported_database(case, db, imported, tmp_path):
    from fmu_helpers import Runner

    from hydroelastic.build import build_hydro_fmu
    outs = []
    for name, ds in (("imported", imported), ("own", db)):
        fmu = build_hydro_fmu(case, "modal", tmp_path / name, ds)
        r = Runner(fmu, name=name)
        try:
            refs = r.refs("F") + [r.vr["eta"]]
            r.set("v[1]", 0.1)                      # heave velocity: radiation memory too
            r.set("v[3]", 0.02)
            rows = []
            for _ in range(6):
                r.step(0.4)
                rows.append(r.get(refs))
            outs.append(np.array(rows))
        finally:
            r.close()
    assert np.all(np.isfinite(outs[0])) and np.max(np.abs(outs[0][:, 0])) > 0
    assert _rel(outs[0], outs[1]) < 1e-7


# --- BEMIO ----------------------------------------------------------------------------------
def test_bemio_file_values_shapes_and_units(case, db, tmp_path):
    from hydroelastic.hydrodynamics.state_space import realisation_from_database
    from hydroelastic.interop.bemio import export_bemio, finite_depth, read_bemio
    h = read_bemio(export_bemio(db, tmp_path / "pb.h5", case))
    rho, g = 1025.0, 9.81
    nw, nt = db.sizes["omega"], db.sizes["time"]
    assert h["/bem_data/code"][0] == "hydroelastic"
    assert h["/simulation_parameters/rho"][0].shape == (1, 1)
    assert h["/simulation_parameters/w"][0].shape == (nw, 1)
    assert math.isinf(finite_depth(h["/simulation_parameters/water_depth"][0]))
    assert h["/simulation_parameters/wave_dir"][0][0, 0] == pytest.approx(180.0)
    assert h["/body1/properties/dof"][0][0, 0] == 12
    p = "/body1/hydro_coeffs/"
    A, A_units = h[p + "added_mass/all"][0], h[p + "added_mass/all"][1]["units"]
    assert A.shape == (12, 12, nw) and A_units == "kg"
    assert "normalized by rho" in h[p + "added_mass/all"][1]["description"]
    w = db["omega"].values
    ours = lambda v, i, j: db[v].isel(influenced_dof=i, radiating_dof=j).values  # noqa: E731
    # heave is mode 3 (index 2); pitch mode 5 (index 4) bow down about midship = x_G: sign -1
    assert _rel(A[2, 2] * rho, ours("added_mass", 0, 0)) < 1e-12
    assert _rel(A[4, 4] * rho, ours("added_mass", 1, 1)) < 1e-12
    assert _rel(A[2, 6] * rho, ours("added_mass", 0, 2)) < 1e-12              # heave-elastic_1
    assert _rel(A[4, 6] * rho, -ours("added_mass", 1, 2)) < 1e-12             # pitch sign
    assert np.all(A[[0, 1, 3, 5]] == 0)
    B = h[p + "radiation_damping/all"][0]
    assert _rel(B[2, 2] * rho * w, ours("radiation_damping", 0, 0)) < 1e-12
    X = db["excitation_force"].isel(wave_direction=0).values
    re, im = h[p + "excitation/re"][0], h[p + "excitation/im"][0]
    assert re.shape == (12, 1, nw) and h[p + "excitation/re"][1]["units"] == "N"
    assert _rel((re[2, 0] - 1j * im[2, 0]) * rho * g, X[:, 0]) < 1e-12         # conj: exp(+iwt)
    assert _rel((re[4, 0] - 1j * im[4, 0]) * rho * g, -X[:, 1]) < 1e-12
    C = h[p + "linear_restoring_stiffness"][0]
    assert C[2, 2] * rho * g == pytest.approx(float(db["hydrostatic_stiffness"][0, 0]))
    K = h[p + "radiation_damping/impulse_response_fun/K"][0]
    assert K.shape == (12, 12, nt)
    assert _rel(K[2, 2] * rho, db["irf"].values[:, 0, 0]) < 1e-12
    ss = p + "radiation_damping/state_space/"
    real = realisation_from_database(db)
    r = real.order
    Ass, Bss, Css = h[ss + "A/all"][0], h[ss + "B/all"][0], h[ss + "C/all"][0]
    assert Ass.shape == (12, 12, r, r) and Bss.shape == (12, 12, r, 1)
    assert Css.shape == (12, 12, 1, r) and h[ss + "it"][0][2, 4] == r
    t = db["time"].values[::40]
    lam, V = np.linalg.eig(Ass[2, 4])
    k24 = ((Css[2, 4] @ V) * np.exp(np.outer(t, lam)) @ np.linalg.solve(V, Bss[2, 4])).real
    assert _rel(k24[:, 0] * rho, -real.impulse_response(t)[:, 0, 1]) < 1e-9   # heave <- pitch
    assert np.all(h[ss + "r2t"][0][2, 2] > 0.99)
    M = h["/body1/properties/mass"][0]
    assert M[2, 2] == pytest.approx(1025.0 * 286.6 * 40 * 5.732, rel=1e-9)  # heave mass rho V


# --- HydroDyn -------------------------------------------------------------------------------
def test_hydrodyn_state_space_impulse_response_is_ours(db, tmp_path):
    from hydroelastic.hydrodynamics.state_space import realisation_from_database
    from hydroelastic.interop.hydrodyn import export_hydrodyn, impulse_response, read_ss
    from hydroelastic.interop.wamit import read_1
    out = export_hydrodyn(db, tmp_path / "pb_hydrodyn")
    finite, inf = read_1(tmp_path / "pb_hydrodyn.1")
    assert {i for d in finite.values() for i, _ in d} == {3, 5} and (3, 3) in inf
    ss = read_ss(tmp_path / "pb_hydrodyn.ss")
    real = realisation_from_database(db)
    r = real.order
    assert list(ss["spdof"]) == [0, 0, r, 0, r, 0] and out["states"] == 2 * r
    assert list(ss["enabled"]) == [1] * 6
    t = db["time"].values[::10]
    K_hd = -impulse_response(ss, t)[:, [2, 4]][:, :, [2, 4]]   # y = C x is the memory force
    S = np.diag([1.0, -1.0])                                   # WAMIT pitch is bow down
    K_ours = np.einsum("ik,tkl,jl->tij", S, K_hd, S)
    scale = np.sqrt(np.outer(*[np.max(np.abs(np.einsum("tii->ti", real.impulse_response(t)
                                                                  [:, :2, :2])), axis=0)] * 2))
    assert np.max(np.abs(K_ours - real.impulse_response(t)[:, :2, :2]) / scale) < 1e-9
    K = db["irf"].values[::10, :2, :2]
    assert np.max(np.abs(K_ours - K) / scale) < 3 * float(db.attrs["ss_error_time"])
    assert np.all(ss["B"][:, [0, 1, 3, 5]] == 0) and np.all(ss["C"][[0, 1, 3, 5]] == 0)


# --- plain Capytaine ------------------------------------------------------------------------
def _box_dataset(center_x, rho, omegas=(0.3, 0.9, 1.6)):
    import capytaine as cpt
    mesh = cpt.mesh_parallelepiped(size=(L_BOX, B_BOX, T_BOX), center=(center_x, 0, -T_BOX / 2),
                                   resolution=(10, 2, 2), missing_sides={"top"}, name="box")
    body = cpt.FloatingBody(mesh=mesh, dofs=cpt.rigid_body_dofs(
        only=["Heave", "Pitch"], rotation_center=(center_x, 0, 0)),
        center_of_mass=(center_x, 0, -T_BOX / 2), name="box")
    probs = [cpt.RadiationProblem(body=body, radiating_dof=d, omega=w, rho=rho, g=9.81)
             for d in body.dofs for w in list(omegas) + [np.inf]]
    probs += [cpt.DiffractionProblem(body=body, wave_direction=np.pi, omega=w, rho=rho, g=9.81)
              for w in omegas]
    return cpt.assemble_dataset(cpt.BEMSolver().solve_all(probs, progress_bar=False))


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    import capytaine as cpt
    d = tmp_path_factory.mktemp("box")
    (d / "box.toml").write_text(BOX_CASE)
    with (d / "basis.csv").open("w") as fh:
        fh.write("x [m],heave,pitch\n")
        for x in np.linspace(0, L_BOX, 11):
            fh.write(f"{float(x)!r},1.0,{float(x) - L_BOX / 2!r}\n")
    aft = _box_dataset(L_BOX / 2, 1025.0)           # mesh from x = 0 (aft end) to L
    cpt.export_dataset(d / "aft.nc", aft)
    return d, aft


def test_plain_capytaine_import_follows_our_conventions(box):
    from hydroelastic.interop.capytaine_import import import_capytaine
    d, _ = box
    ds = import_capytaine(d / "aft.nc", d / "box.toml", d / "basis.csv", origin_x=0.0)
    assert [str(v) for v in ds["radiating_dof"].values] == ["heave", "pitch"]
    X = ds["excitation_force"].isel(wave_direction=0).values
    FK = ds["Froude_Krylov_force"].isel(wave_direction=0).values
    rgLB = 1025.0 * 9.81 * L_BOX * B_BOX
    # longest wave (lambda/L = 34): heave excitation real and positive (docs/hydro.md)
    assert abs(np.degrees(np.angle(X[0, 0]))) < 1.0 and 0.9 < abs(X[0, 0]) / rgLB < 1.0
    # re-referenced to midship: FK heave of the fore-aft symmetric box is real at every
    # frequency, the FK pitch moment (bow up) at -90 deg
    assert np.all(np.abs(FK[:, 0].imag) < 1e-6 * np.abs(FK[:, 0]))
    assert np.all(FK[:, 0].real > 0)
    assert np.allclose(np.degrees(np.angle(FK[:, 1])), -90.0, atol=1e-6)
    C = ds["hydrostatic_stiffness"].values
    assert C[0, 0] == pytest.approx(rgLB, rel=1e-9)
    assert ds["added_mass_inf"].values[0, 0] > 0 and ds["added_mass_inf"].values[1, 1] > 0
    assert ds.attrs["import_rotation_center_x"] == L_BOX / 2
    assert ds.sizes["omega"] == 3 and ds["irf"].sizes["time"] == 1201


def test_capytaine_rho_rescaled_and_without_infinite_frequency(box, tmp_path, caplog):
    import capytaine as cpt

    from hydroelastic.interop.capytaine_import import import_capytaine
    d, aft = box
    ref = import_capytaine(d / "aft.nc", d / "box.toml", d / "basis.csv", origin_x=0.0)
    low = aft.copy()
    for v in ("added_mass", "radiation_damping", "excitation_force", "Froude_Krylov_force",
              "diffraction_force", "hydrostatic_stiffness"):
        low[v] = aft[v] * (1000.0 / 1025.0)
    low = low.assign_coords(rho=1000.0)
    cpt.export_dataset(tmp_path / "rho1000.nc", low.sel(omega=[0.3, 0.9, 1.6]))
    caplog.clear()
    ds = import_capytaine(tmp_path / "rho1000.nc", d / "box.toml", d / "basis.csv",
                          origin_x=0.0)
    assert "rho = 1000 kg/m3" in caplog.text and "rescaled by 1.025" in caplog.text
    assert "fitted to Ogilvie" in caplog.text
    for v in ("added_mass", "radiation_damping", "excitation_force"):
        assert _rel(ds[v], ref[v]) < 1e-12
    assert np.all(np.isfinite(ds["added_mass_inf"].values))


def test_capytaine_wamit_export_imports_like_its_netcdf(box, tmp_path):
    """Capytaine's own WAMIT writer (rigid dofs, rotation centre at its origin) read by ours."""
    import capytaine as cpt
    from capytaine.io.wamit import export_to_wamit

    from hydroelastic.interop.capytaine_import import import_capytaine
    from hydroelastic.interop.wamit import import_wamit
    d, _ = box
    mid = _box_dataset(0.0, 1025.0)                 # centred mesh: origin at midship
    cpt.export_dataset(tmp_path / "mid.nc", mid)
    export_to_wamit(mid, str(tmp_path / "mid"), exports=("1", "3"))
    a = import_capytaine(tmp_path / "mid.nc", d / "box.toml", d / "basis.csv")
    b = import_wamit(tmp_path / "mid", d / "box.toml", d / "basis.csv")
    for v in ("added_mass", "radiation_damping", "excitation_force", "added_mass_inf"):
        assert _rel(b[v], a[v]) < 2e-6, v
    ref = import_capytaine(d / "aft.nc", d / "box.toml", d / "basis.csv", origin_x=0.0)
    assert _rel(a["excitation_force"], ref["excitation_force"]) < 1e-6   # frames agree


# --- hostile inputs -------------------------------------------------------------------------
@pytest.mark.parametrize("text, needle", [
    ("", "is empty"),
    ("y,heave\n0,1\n286.6,1\n", "the first column is 'y'"),
    ("x\n0\n286.6\n", "has no dof column"),
    ("x,heave,heave\n0,1,1\n286.6,1,1\n", "must be non-empty and distinct"),
    ("x,heave\n0,1\n", "at least 2 are needed"),
    ("x,heave,pitch\n0,1\n286.6,1,2\n", "row 2 has 2 fields; the header has 3"),
    ("x,heave\n0,one\n286.6,1\n", "row 2, column 'heave': 'one' is not a number"),
    ("x,heave\n0,nan\n286.6,1\n", "is not finite"),
    ("x,heave\n0,1\n200,1\n100,1\n286.6,1\n", "x must be strictly increasing; row 4 has x = 100"),
    ("x,heave\n0,1\n200,1\n", "it must span the beam of case 'paper_barge'"),
])
def test_bad_basis_csv(case, tmp_path, text, needle):
    from hydroelastic.interop.basis import read_basis_csv
    f = tmp_path / "b.csv"
    f.write_text(text)
    with pytest.raises(InteropError) as err:
        read_basis_csv(f, case)
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_basis_csv_with_the_wrong_number_of_columns(case, wamit_files, tmp_path):
    from hydroelastic.interop.wamit import import_wamit
    d, _ = wamit_files
    rows = (d / "pb_basis.csv").read_text().splitlines()
    (tmp_path / "b.csv").write_text("\n".join(",".join(r.split(",")[:4]) for r in rows))
    with pytest.raises(InteropError, match=r"has 3 dof column\(s\); the source has 8 dof\(s\) "
                                           r"\(mode 3 \(heave\), mode 5 \(pitch\), mode 7"):
        import_wamit(d / "pb", case, tmp_path / "b.csv")
    # rigid modes are found among the columns by their fields: pitch first is fine ...
    cols = [r.split(",") for r in rows]
    (tmp_path / "s.csv").write_text("\n".join(",".join([c[0], c[2], c[1]] + c[3:])
                                              for c in cols))
    ds = import_wamit(d / "pb", case, tmp_path / "s.csv")
    assert [str(v) for v in ds["radiating_dof"].values][:3] == ["pitch", "heave", "elastic_1"]
    ref = import_wamit(d / "pb", case, d / "pb_basis.csv")
    assert _rel(ds["added_mass"].sel(influenced_dof="pitch", radiating_dof="elastic_1"),
                ref["added_mass"].sel(influenced_dof="pitch", radiating_dof="elastic_1")) < 1e-12
    # ... but a generalised mode is the column in its position: elastic_1 swapped with heave
    (tmp_path / "e.csv").write_text("\n".join(",".join([c[0], c[3], c[2], c[1]] + c[4:])
                                              for c in cols))
    with pytest.raises(InteropError, match="not independent"):
        import_wamit(d / "pb", case, tmp_path / "e.csv")


def _copy(d, tmp_path, suffixes=(".1", ".3", ".hst")):
    for s in suffixes:
        shutil.copy(d / f"pb{s}", tmp_path / f"pb{s}")
    return tmp_path / "pb"


def _drop(path, keep):
    lines = path.read_text().splitlines()
    path.write_text("\n".join(ln for ln in lines if keep(ln.split())) + "\n")


def test_bad_wamit_files(case, wamit_files, tmp_path):
    from hydroelastic.interop.wamit import import_wamit
    d, _ = wamit_files
    csv = d / "pb_basis.csv"
    with pytest.raises(FileNotFoundError, match=r"pb\.3' does not exist \(an import needs "
                                                r"PREFIX\.1 and PREFIX\.3 or PREFIX\.2"):
        import_wamit(_copy(d, tmp_path, (".1",)), case, csv)
    p = _copy(d, tmp_path)
    _drop(p.with_suffix(".3"), lambda f: f[2] != "9")          # mode 9 missing in .3
    with pytest.raises(InteropError, match="pb.3: no excitation for mode 9 at period"):
        import_wamit(p, case, csv)
    p = _copy(d, tmp_path)
    first = p.with_suffix(".1").read_text().splitlines()[64].split()[0]
    _drop(p.with_suffix(".1"), lambda f: not (f[0] == first and f[1] == f[2] == "7"))
    with pytest.raises(InteropError, match=r"pb.1: period .* s has no entry for mode 7"):
        import_wamit(p, case, csv)
    p = _copy(d, tmp_path)
    _drop(p.with_suffix(".hst"), lambda f: "12" not in f[:2])
    with pytest.raises(InteropError,
                       match=r"pb.hst has no diagonal entry \(I = J\) for mode\(s\) 12"):
        import_wamit(p, case, csv)
    p = _copy(d, tmp_path)
    with p.with_suffix(".1").open("a") as fh:
        fh.write("1.0 3 x 4.0 5.0\n")
    with pytest.raises(InteropError, match=r"pb.1 line \d+: '1.0 3 x 4.0 5.0' is not 'PER I J"):
        import_wamit(p, case, csv)
    p = _copy(d, tmp_path)
    p.with_suffix(".1").write_text("2.0 3 3 1.0\n")
    with pytest.raises(InteropError, match="period 2 s needs 'PER I J A B'"):
        import_wamit(p, case, csv)
    with pytest.raises(InteropError, match="ULEN = 0"):
        import_wamit(_copy(d, tmp_path), case, csv, ulen=0)


def test_wamit_rigid_modes_without_vertical_field_are_dropped(case, wamit_files, tmp_path,
                                                              caplog):
    from hydroelastic.interop.wamit import import_wamit
    d, _ = wamit_files
    p = _copy(d, tmp_path)
    with p.with_suffix(".1").open("a") as fh:       # a surge mode at every period
        for per in sorted({ln.split()[0] for ln in (d / "pb.1").read_text().splitlines()}):
            fh.write(f"{per} 1 1 1.0" + ("" if float(per) == 0 else " 0.5") + "\n")
    ds = import_wamit(p, case, d / "pb_basis.csv")
    assert "rigid modes 1 (surge) dropped" in caplog.text
    assert ds.sizes["radiating_dof"] == 8


def test_bad_capytaine_files(box, tmp_path):
    from hydroelastic.interop.capytaine_import import import_capytaine
    d, aft = box
    csv, case = d / "basis.csv", d / "box.toml"
    with pytest.raises(FileNotFoundError, match="does not exist"):
        import_capytaine(tmp_path / "none.nc", case, csv)
    (tmp_path / "junk.nc").write_text("not a netcdf file")
    with pytest.raises(InteropError, match="junk.nc could not be read as NetCDF"):
        import_capytaine(tmp_path / "junk.nc", case, csv)
    import capytaine as cpt
    cpt.export_dataset(tmp_path / "norad.nc", aft.drop_vars("radiation_damping"))
    with pytest.raises(InteropError, match="norad.nc lacks radiation_damping"):
        import_capytaine(tmp_path / "norad.nc", case, csv)
    cpt.export_dataset(tmp_path / "g.nc", aft.assign_coords(g=9.80665))
    with pytest.raises(InteropError, match="solved with g = 9.80665 m/s2, case 'tiny_box' has "
                                           "g = 9.81"):
        import_capytaine(tmp_path / "g.nc", case, csv)


def test_wrong_origin_is_reported(box, caplog):
    from hydroelastic.interop.capytaine_import import import_capytaine
    d, _ = box
    import_capytaine(d / "aft.nc", d / "box.toml", d / "basis.csv")    # default: midship
    assert "is the origin x right?" in caplog.text


# --- command line ---------------------------------------------------------------------------
def _main(argv, capsys):
    from hydroelastic.cli import main
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_export_then_import(tmp_path, capsys):
    code, out, err = _main(["export-database", "--format", "wamit", "--out",
                            str(tmp_path / "w")], capsys)
    assert code == 0, err
    assert "modes 3 heave, 5 pitch, 7 elastic_1" in out
    code, out, err = _main(["import-database", "--wamit", str(tmp_path / "w" /
                                                              "paper_barge_modal"),
                            "--basis-csv", str(tmp_path / "w" / "paper_barge_modal_basis.csv"),
                            "--out", str(tmp_path / "db.nc")], capsys)
    assert code == 0, err
    assert "imported from WAMIT" in out and (tmp_path / "db.nc").is_file()
    from hydroelastic.hydrodynamics.database import read_database
    ds = read_database(tmp_path / "db.nc")
    assert ds.attrs["import_format"] == "WAMIT" and ds.attrs["basis_source"] == "case"


@pytest.mark.parametrize("argv, needle", [
    (["export-database", "--format", "aqwa", "--out", "o"], "invalid choice: 'aqwa'"),
    (["export-database", "--out", "o"], "the following arguments are required: --format"),
    (["import-database", "--basis-csv", "b.csv", "--out", "o.nc"],
     "one of the arguments --wamit --capytaine is required"),
    (["import-database", "--wamit", "p", "--capytaine", "c.nc", "--basis-csv", "b", "--out",
      "o.nc"], "not allowed with argument"),
    (["import-database", "--wamit", "p", "--basis-csv", "b", "--out", "o.nc", "--ulen", "0"],
     "--ulen: 0 must be a finite number > 0"),
    (["import-database", "--wamit", "p", "--basis-csv", "b", "--out", "o.nc", "--origin-x",
      "inf"], "--origin-x: inf must be a finite number"),
])
def test_cli_bad_options(capsys, argv, needle):
    code, out, err = _main(argv, capsys)
    assert code == 2 and needle in err and "Traceback" not in err


def test_cli_bad_files_one_line(tmp_path, capsys):
    code, out, err = _main(["import-database", "--wamit", str(tmp_path / "none"), "--basis-csv",
                            str(tmp_path / "b.csv"), "--out", str(tmp_path / "o.nc")], capsys)
    assert code == 2 and "none.1' does not exist" in err and err.count("\n") == 1
    code, out, err = _main(["import-database", "--capytaine", str(tmp_path / "c.nc"),
                            "--basis-csv", str(tmp_path / "b.csv"), "--out", str(tmp_path)],
                           capsys)
    assert code == 2 and "is a folder; give a file name ending in .nc" in err
    code, out, err = _main(["export-database", "--database", str(tmp_path / "x.nc"),
                            "--format", "wamit", "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "x.nc' does not exist" in err
    assert not (tmp_path / "o.nc").exists()

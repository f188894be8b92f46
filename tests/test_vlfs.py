"""Thin, very flexible hulls in finite depth: the vlfs_plate case (docs/hydro.md,
"Thin and very flexible structures").

The plate: 300 m x 60 m x 0.5 m draft, 30 750 kg/m, EI = 4.84e11 N m2, 14 elastic modes,
40 elements, 3.75 m panels, depth 58.5 m.  Everything here loads the shipped databases
(build=False); the one BEM solve (a cheap subset of the panel convergence) is `slow`.
"""
import dataclasses
import math

import numpy as np
import pytest

from hydroelastic.case import resolve
from hydroelastic.case_checks import CaseError
from hydroelastic.hydrodynamics import quality
from hydroelastic.hydrodynamics.database import (DatabaseError, check_for_database,
                                                 finish_database, load_database)
from hydroelastic.hydrodynamics.mesh import mesh_plan

LAMBDAS = (0.2, 0.4, 0.6, 0.8, 1.0)


@pytest.fixture(scope="module")
def case():
    return resolve("vlfs_plate")


@pytest.fixture(scope="module")
def dbs(case):
    return {b: load_database(case, b, build=False) for b in ("modal", "stations")}


@pytest.fixture
def no_solve(monkeypatch):
    from hydroelastic.hydrodynamics import bem

    def solve(*args, **kwargs):
        raise AssertionError("a BEM solve was started")
    monkeypatch.setattr(bem, "solve", solve)


# --- the case and its mesh plan -------------------------------------------------------------

def test_case_and_plan(case):
    assert (case.length, case.breadth, case.draft, case.depth) == (300.0, 60.0, 0.5, 58.5)
    assert case.mass == 30750.0 and case.bending_stiffness == 4.84e11
    assert (case.n_elastic_modes, case.n_elements, case.panel_size) == (14, 40, 3.75)
    assert case.lid == "auto"
    plan = mesh_plan(case)
    # first irregular frequency (box formula) 4.43 rad/s, far above the resolved grid
    assert plan.omega_irregular == pytest.approx(4.43, abs=0.01)
    assert not plan.lid and plan.omega_top < 2.5
    # thin: graded edges of the draft and the 2 x 2 quadrature
    assert plan.edge_panel_size == 0.5 and plan.quadrature == "Gauss-Legendre 2"
    # paper_barge and issc keep the uniform panels with a lid (their keys did not move)
    for name in ("paper_barge", "issc_6750teu"):
        assert mesh_plan(resolve(name)).legacy


def test_a_lid_half_a_metre_above_the_bottom_is_refused(case, no_solve):
    with pytest.raises(CaseError, match=r"lid would sit 0.5 m above the bottom panels of "
                                        r"3.75 m .*inflates the damping.*hydro.lid = false"):
        check_for_database(dataclasses.replace(case, lid=True))
    # and a database file that has one is refused on load
    ds = _small(resolve("paper_barge"))
    ds.attrs.update(lid_panels=1280, lid_clearance_ratio=0.5 / 3.75, hull_draft=0.5,
                    panel_size=3.75)
    with pytest.raises(DatabaseError, match=r"lid sits 0.5 m above bottom panels of 3.75 m"
                                            r".*refused.*hydro.lid = \"auto\""):
        quality.check_database(ds)


def test_lid_setting_is_checked():
    from hydroelastic.case import from_dict
    base = {"hull": {"length": 100.0, "breadth": 20.0, "draft": 2.0},
            "stiffness": {"EI": 1e12}}
    for bad in ("yes", 1, 0.0, [True]):
        with pytest.raises(CaseError, match="hydro.lid = .*expected \"auto\", true or false"):
            from_dict(dict(base, hydro={"lid": bad}))
    assert from_dict(dict(base, hydro={"lid": False})).lid is False
    # the key of a case without the key is the key it had
    assert from_dict(base).key() == from_dict(dict(base, hydro={"lid": "auto"})).key()


def _small(case):
    """A cheap database copy to tamper with (paper_barge modal, shipped)."""
    return load_database(case, "modal", build=False).copy(deep=True)


# --- the shipped databases: A_inf, lid, IRF cap ----------------------------------------------

def test_shipped_databases_have_a_physical_A_inf(case, dbs):
    from hydroelastic.hydrodynamics.database import database_key, structure_mass
    from hydroelastic.structure import basis_from_case
    for kind, ds in dbs.items():
        a = ds.attrs
        basis = basis_from_case(case, kind)
        assert a["database_key"] == database_key(case, basis)
        assert a["lid_panels"] == 0 and a["lid"] == 0 and "above the grid" in a["lid_reason"]
        assert a["panel_quadrature"] == "Gauss-Legendre 2" and a["edge_panel_size"] == 0.5
        # the omega = inf solve is kept; it is not consistent with A(omega) ...
        assert a["added_mass_inf_error_bem"] > quality.CONSISTENCY_TOLERANCE
        assert a["added_mass_inf_source"] in ("deep_water_omega_inf", "ogilvie_fit")
        assert "omega_inf_solve" in a["added_mass_inf_reason"]
        assert "not positive definite" in a["added_mass_inf_reason"]
        # ... the one used is, and it and M + A_inf are positive definite
        assert a["added_mass_inf_error"] <= quality.CONSISTENCY_TOLERANCE
        A = ds["added_mass_inf"].transpose("influenced_dof", "radiating_dof").values
        M, T = structure_mass(case, basis)
        lo, hi = quality.eigen_range(A, M, T)
        assert quality.eigen_range(A)[0] > 0 and 1 + lo > 0
        assert a["wet_mass_min_ratio"] == pytest.approx(1 + lo, rel=1e-9)
        assert "irf_omega_max" in a and "damping_noise" in a
    # the heave of the modal solve: negative in 58.5 m
    bem = dbs["modal"]["added_mass_inf_bem"].sel(influenced_dof="heave", radiating_dof="heave")
    assert float(bem) < 0 < float(dbs["modal"]["added_mass_inf"].sel(
        influenced_dof="heave", radiating_dof="heave"))


def test_a_negative_definite_A_inf_is_refused_or_repaired(dbs):
    ds = dbs["modal"].copy(deep=True)
    ds["added_mass_inf"] = ds["added_mass_inf_bem"].copy()
    for k in [k for k in ds.attrs if k.startswith("added_mass_inf_")]:
        del ds.attrs[k]
    with pytest.raises(DatabaseError, match=r"added_mass_inf is not positive definite "
                                            r"\(eigenvalues -.*rebuild it, or read it with "
                                            r"repair"):
        quality.check_database(ds, repair=False, where="test")
    done = quality.check_database(ds, where="test")
    source = dbs["modal"].attrs["added_mass_inf_source"]
    assert len(done) == 1 and f"replaced by {source}" in done[0]
    assert ds.attrs["added_mass_inf_source"] == source
    assert np.allclose(ds["added_mass_inf"].values, dbs["modal"]["added_mass_inf"].values)


def _refinish(ds, case, basis):
    """The database as the build leaves it before finish_database (the BEM A_inf, no IRF)."""
    from hydroelastic.structure import basis_from_case
    raw = ds.drop_vars(["irf", "time", "added_mass_inf_ogilvie"]).copy(deep=True)
    raw["added_mass_inf"] = raw["added_mass_inf_bem"].copy()
    raw = raw.drop_vars("added_mass_inf_bem")
    return finish_database(raw, case, basis_from_case(case, basis))


def test_finishing_the_shipped_solve_gives_the_shipped_database(case, dbs):
    again = _refinish(dbs["modal"], case, "modal")
    for v in ("added_mass_inf", "irf"):
        assert np.array_equal(again[v].values, dbs["modal"][v].values), v
    assert again.attrs["irf_omega_max"] == dbs["modal"].attrs["irf_omega_max"]


def test_a_noisy_top_of_grid_is_left_out_of_the_irf(case, dbs):
    ds = dbs["modal"].copy(deep=True)
    w = ds["omega"].values
    k = w.size - 4                                   # above the wave band
    B = ds["radiation_damping"]
    i = list(ds["radiating_dof"].values).index("elastic_1")
    B[k, i, i] = 10 * float(B[k - 1, i, i]) + 10 * float(B[k + 1, i, i])   # a spike
    B[k + 2, 0, 0] = -float(B[k + 1, 0, 0])                                 # a sign change
    out = _refinish(ds, case, "modal")
    assert out.attrs["irf_omega_max"] == pytest.approx(w[k - 1])
    assert out.attrs["omega_noise"] == pytest.approx(w[k])
    assert "elastic_1" in out.attrs["damping_noise"] and "spike" in out.attrs["damping_noise"]
    assert f"up to {w[k - 1]:.4g} rad/s" in out.attrs["damping_noise"]
    # the IRF is that of the data below the spike, whatever lies above it
    from hydroelastic.hydrodynamics.irf import impulse_response
    Bt = out["radiation_damping"].transpose("omega", "influenced_dof", "radiating_dof").values
    K, _ = impulse_response(w[:k], Bt[:k], out["time"].values)
    assert np.allclose(out["irf"].transpose("time", "influenced_dof", "radiating_dof").values,
                       K, rtol=0, atol=1e-9 * np.abs(K).max())
    # inside the wave band negative damping is an error, not a cap
    bad = dbs["modal"].copy(deep=True)
    bad["radiation_damping"][5, 0, 0] = -5e7
    with pytest.raises(DatabaseError, match=r"radiation damping of heave is -5e\+07 at .* "
                                            r"inside the wave band"):
        _refinish(bad, case, "modal")


# --- FE damping -------------------------------------------------------------------------------

def _fe_damping(case, A_inf, stiffness_scale=1.0):
    from hydroelastic.structure import structure_from_case
    m = structure_from_case(case, "fem", "stations", added_mass_inf=A_inf,
                            stiffness_scale=stiffness_scale)
    el = [j for j in range(len(m.wet_omega)) if j not in set(m.wet_rigid)]
    return m, el


@pytest.mark.parametrize("name", ["paper_barge", "issc_6750teu", "vlfs_plate"])
def test_fe_rayleigh_coefficients_are_never_negative(name):
    c = resolve(name)
    db = load_database(c, "stations", build=False, coarse=name == "issc_6750teu")
    A = db["added_mass_inf"].transpose("influenced_dof", "radiating_dof").values
    EI = c.bending_stiffness if isinstance(c.bending_stiffness, float) else None
    scales = [1.0]
    if name in ("paper_barge", "vlfs_plate"):        # EI from 1e9 to 1e16 N m2
        scales = [ei / EI for ei in (1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16)]
    for s in scales:
        m, el = _fe_damping(c, A, s)
        assert m.a0 >= 0 and m.a1 >= 0, (name, s, m.a0, m.a1)
        assert np.all(m.wet_zeta >= -1e-12), (name, s)
        if m.rayleigh_fit == "exact":
            assert m.wet_zeta[el[:2]] == pytest.approx(c.damping_ratio, rel=1e-6)
    if name == "paper_barge":      # unchanged: the exact fit, as before
        m, _ = _fe_damping(c, A)
        assert m.rayleigh_fit == "exact"
        assert (m.a0, m.a1) == pytest.approx((0.09644, 0.002989), rel=1e-3)


# --- the runs: TD vs FD, modal vs FE ------------------------------------------------------------

X_OVER_L = np.linspace(0.0, 1.0, 41)


def _deflection(case, run, database):
    """|w(x)| of a run (steady amplitude of the interface dofs mapped through the basis) and
    of its frequency-domain reference, at X_OVER_L."""
    from orchestrator.fit import steady_amplitude
    from hydroelastic.case import basis_of
    from hydroelastic.frequency_domain import response
    from hydroelastic.structure import basis_from_case
    phi = basis_from_case(case, basis_of(run.structure))(X_OVER_L * case.length)
    t = run.results["time"].values
    W = np.stack([run.results[f"structure.w[{i + 1}]"].values for i in range(phi.shape[0])])
    td = np.array([steady_amplitude(t, w, run.omega).amplitude for w in phi.T @ W])
    fd = response(case, run.structure, database, [run.omega])["w"].values[0]
    return td, np.abs(phi.T @ fd)


@pytest.fixture(scope="module")
def deflections(case):
    from hydroelastic.studies.prepare import prepare
    from hydroelastic.studies.runs import wave_run
    out = {}
    for structure in ("modal", "fem"):
        p = prepare(case, structure)
        for lol in LAMBDAS:
            run = wave_run(case, structure, lol, prepared=p)
            assert np.all(np.isfinite(run.amplitudes["M"])), (structure, lol)
            out[structure, lol] = _deflection(case, run, p.database)
    return out


@pytest.mark.parametrize("lol", LAMBDAS)
def test_both_structures_run_and_match_the_frequency_domain(deflections, lol):
    """TD vs FD deflection within 1 % of max |w| at every section; modal vs FE within 3 %."""
    fd_modal, fd_fem = deflections["modal", lol][1], deflections["fem", lol][1]
    print(f"\nlambda/L {lol}: max |w| {np.max(fd_fem):.4f} m (FE, FD); TD - FD over max |w|: "
          + ", ".join(f"{s} {np.max(np.abs(np.subtract(*deflections[s, lol]))) / np.max(deflections[s, lol][1]):.2e}"
                      for s in ("modal", "fem"))
          + f"; modal - FE {np.max(np.abs(fd_modal - fd_fem)) / np.max(fd_fem):.2e}")
    for structure in ("modal", "fem"):
        td, fd = deflections[structure, lol]
        assert np.max(np.abs(td - fd)) < 0.01 * np.max(fd), (structure, lol)
    assert np.max(np.abs(fd_modal - fd_fem)) < 0.03 * np.max(fd_fem), lol


def test_the_rayleigh_fit_is_constrained_where_the_exact_one_is_negative(case, dbs):
    """Fitting 1 % to a rigid-like wet mode (what a wrong rigid/elastic split did for the
    plate: a0 = 13.2 1/s, a1 = -7.83 s in the issue) needs a negative a1: the fit is then
    the non-negative least-squares one, and every wet mode keeps a damping >= 0."""
    from fmus.structure.fe_model import rayleigh_fit
    m, el = _fe_damping(case, dbs["stations"]["added_mass_inf"].values)
    assert m.rayleigh_fit == "exact" and m.a0 > 0 and m.a1 > 0     # the right split
    M_el = m.M_struct @ m._P_el
    M_el = 0.5 * (M_el + M_el.T)
    import scipy.linalg as sla
    lam, psi = sla.eigh(m.K_total, m.M_total)
    omega = np.sqrt(np.maximum(lam, 0))
    pair = [int(m.wet_rigid[1]), el[0]]                 # pitch-like and the first elastic
    exact = np.linalg.solve(
        [[psi[:, j] @ M_el @ psi[:, j], psi[:, j] @ m.K_struct @ psi[:, j]] for j in pair],
        2 * case.damping_ratio * omega[pair])
    assert min(exact) < 0
    a0, a1, how = rayleigh_fit(psi, omega, pair, M_el, m.K_struct, case.damping_ratio)
    assert how == "nnls" and a0 >= 0 and a1 >= 0 and a0 + a1 > 0
    zeta = np.einsum("ij,ij->j", psi, (a0 * M_el + a1 * m.K_struct) @ psi) / (2 * omega)
    assert np.all(zeta >= -1e-12)


# --- finite depth, keys -----------------------------------------------------------------------

def test_finite_depth_rules_are_checked_before_any_solve(case, no_solve):
    with pytest.raises(CaseError, match=r"hydro.omega_min = 0.05 rad/s gives k h = 0.122 in "
                                        r"environment.depth = 58.5 m.*omega_min >= 0.0814"):
        check_for_database(dataclasses.replace(case, omega_min=0.05))


def test_keys_of_the_cases_before_did_not_move():
    from hydroelastic.hydrodynamics.database import basis_matches, database_key, load_database
    from hydroelastic.structure import basis_from_case
    for name, coarse in (("paper_barge", False), ("issc_6750teu", True)):
        c = resolve(name)
        for kind in ("modal", "stations"):
            ds = load_database(c, kind, build=False, coarse=coarse)
            basis = basis_from_case(c, kind)      # its signature may differ by round-off
            assert basis_matches(ds, basis)
            assert ds.attrs["database_key"] == database_key(
                c, basis, coarse=coarse, signature=ds.attrs["basis_signature"])
            assert "added_mass_inf_source" not in ds.attrs      # the files as they were


@pytest.mark.slow
def test_panel_convergence_subset(case):
    """Heave damping at 1.0 rad/s on the shipped mesh (graded edges, 2 x 2 quadrature, no
    lid): 1.594e8 N s/m, within 3 % of the 1.875 m mesh's 1.634e8 (docs/hydro.md)."""
    import capytaine as cpt
    from hydroelastic.hydrodynamics.mesh import hull_mesh
    hull = hull_mesh(case)
    assert hull.lid is None and hull.nb_faces == 2816
    xc = hull.mesh.faces_centers[:, 0]
    body = hull.body({"heave": np.tile([0.0, 0.0, 1.0], (xc.size, 1))})
    r = cpt.BEMSolver().solve(cpt.RadiationProblem(body=body, radiating_dof="heave", omega=1.0,
                                                   rho=case.rho, g=case.g, water_depth=case.depth),
                              keep_details=False)
    B = r.radiation_dampings["heave"]
    assert B == pytest.approx(1.594e8, rel=2e-3)
    assert abs(B / 1.634e8 - 1) < 0.03


def test_a_state_space_realisation_that_misses_the_irf_is_refused(case):
    """The plate's state-space realisation misses its IRF by ~100 % (the build warns): the
    Hydro FMU refuses radiation_model = 1 at initialisation, naming the error, instead of
    running with it; the convolution (the default) runs."""
    from fmpy.fmi1 import FMICallException
    from fmu_helpers import Runner
    from hydroelastic.studies.prepare import prepare
    p = prepare(case, "modal")
    messages = []
    with pytest.raises(FMICallException, match="ExitInitializationMode"):
        Runner(p.hydro_fmu, "refused", {"radiation_model": 1}, messages=messages)
    assert any("reproduces the radiation IRF only to" in m and "(radiation_model = 0)" in m
               for m in messages), messages
    Runner(p.hydro_fmu, "convolution", {"radiation_model": 0}).close()


def test_the_cli_error_of_a_refused_state_space_says_why(case, capsys, tmp_path):
    """The one-line error of a run whose FMU refused at initialisation carries the FMU's own
    explanation (not only pythonfmu's generic fatal status)."""
    from hydroelastic.cli import main
    code = main(["-q", "rao", "--case", "vlfs_plate", "--structure", "modal",
                 "--lambda-over-L", "1.0", "--radiation", "state-space", "--processes", "1",
                 "--out", str(tmp_path / "rao")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    line = [m for m in err if m.startswith("error:")]
    assert len(line) == 1 and "reproduces the radiation IRF only to" in line[0], err


def test_a_run_with_a_refused_state_space_ends_in_one_error_line(case, capsys, tmp_path,
                                                                 caplog):
    """``run --radiation state-space``: the FMU's explanation once, in the error line (the
    master's echo of the FMU's error messages is not printed beside it without -v)."""
    from hydroelastic.cli import main
    code = main(["run", "--case", "vlfs_plate", "--structure", "modal", "--radiation",
                 "state-space", "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    line = [m for m in err if m.startswith("error:")]
    assert len(line) == 1 and "reproduces the radiation IRF only to" in line[0], err
    assert not [r for r in caplog.records if r.levelname == "ERROR"
                and r.name == "orchestrator.master"], caplog.text

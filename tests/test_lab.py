"""Coupling-scheme laboratory (hydroelastic.studies.lab, issue 6).

The linear stability analysis of the master's update, IQN-ILS, and the
acceptance numbers with the real paper_barge FMUs (modal structure, modal
basis): the hydro-side added-mass threshold of explicit Gauss-Seidel against
the analysis, the iterative schemes at the highest mass ratio of the default
grid, the structure-side variant over the whole grid, the observed order of
hold vs linear extrapolation, and the ``coupling-study`` command on a small
grid.  The measured numbers are printed (``pytest -s``).
"""
import math

import numpy as np
import pytest

from hydroelastic.studies import lab
from orchestrator.master import _IQNILSRelaxation
from orchestrator.ssd import read_ssd, write_ssd
from orchestrator.system import Scheme


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    from hydroelastic.studies.prepare import prepare
    return prepare("paper_barge", "modal", tmp_path_factory.mktemp("lab_fmus"))


@pytest.fixture(scope="module")
def period(fmus):
    return 2 * math.pi / fmus.case.wave_frequency(1.0)


# --------------------------------------------------------------------------
# the analysis and IQN-ILS, no FMU
# --------------------------------------------------------------------------
def test_single_dof_critical_mass_ratios():
    """a_n+1 = -(m_a/m) sum_j w_j a_n-j: 1 (hold), 1/3 (linear), 1/7 (quadratic)."""
    r = {name: lab.sdof_critical_ratio(lab.lab_scheme(name))
         for name in ("gs-hold", "gs-linear", "gs-quadratic", "jacobi-linear", "iqn-ils")}
    print("\nsingle-dof critical m_a/m:", {k: round(v, 5) for k, v in r.items()})
    assert r["gs-hold"] == pytest.approx(1.0, rel=1e-5)
    assert r["gs-linear"] == pytest.approx(1 / 3, rel=1e-5)
    assert r["gs-quadratic"] == pytest.approx(1 / 7, rel=1e-5)
    assert r["jacobi-linear"] == pytest.approx(2 / math.sqrt(3) - 1, rel=1e-5)
    assert r["iqn-ils"] == math.inf             # the converged (implicit) coupling
    # with held forces (force_interpolation = 0) the structure sees the step mean
    held = lab.sdof_critical_ratio(lab.lab_scheme("gs-linear"), force_interpolation=0)
    assert 0.8 < held < 0.9


def test_point_mass_amplification_matches_the_recurrence():
    """Linear extrapolation: eigenvalues of the step are the roots of z^2 + 2 r z - r."""
    r = 0.5
    M = lab.amplification_matrix(lab.PointMass(), [[r]], [[0.0]], 1.0, lab.lab_scheme("gs-linear"))
    ev = np.linalg.eigvals(M)
    roots = np.roots([1.0, 2 * r, -r])
    for z in roots:
        assert np.min(np.abs(ev - z)) < 1e-8
    assert lab.spectral_radius(M) == pytest.approx(r + math.sqrt(r * r + r), rel=1e-9)


def test_iqn_ils_solves_a_linear_fixed_point_and_reuses_columns():
    """x = J x + b with |eig J| up to 3 (plain iteration diverges): n + 2 updates at most,
    and with reuse the next step (new b, same J) needs one quasi-Newton update."""
    rng = np.random.default_rng(1)
    n = 6
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    J = Q @ np.diag(-np.linspace(0.5, 3.0, n)) @ Q.T
    relax = _IQNILSRelaxation(0.5, n, reuse=2, eps=1e-10)
    counts = []
    for step in range(3):
        b = rng.normal(size=n)
        x = np.zeros(n)
        relax.reset()
        for k in range(1, 30):
            r = J @ x + b - x
            if np.max(np.abs(r)) < 1e-10:
                break
            relax.update(x, r, np.ones(n))
        relax.accept()
        counts.append(k)
        assert np.allclose(x, np.linalg.solve(np.eye(n) - J, b), atol=1e-9)
    print("\nIQN-ILS passes per step (linear, n = 6):", counts)
    assert counts[0] <= n + 3
    assert counts[1] <= 3 and counts[2] <= 3      # first pass, omega0 update, Newton update
    # a column that repeats a kept one is filtered
    relax = _IQNILSRelaxation(0.5, 4, eps=1e-6)
    e = np.eye(4)
    relax.V = [e[0], 2 * e[0], e[1]]             # oldest first; the newest is e[2]
    relax.W = [np.zeros(4)] * 3
    relax.r_prev, relax.x_prev = np.zeros(4), np.zeros(4)
    relax.update(np.zeros(4), e[2])
    assert relax.columns_used == 3 and relax.columns_dropped == 1    # e[0] after 2 e[0]


def test_scheme_iqn_fields_validate_and_round_trip_the_ssd(tmp_path):
    from orchestrator.system import Component, System, SystemDescriptionError
    s = Scheme("iterative", ["a", "b"], "linear", "iqn-ils", 0.4, 1e-7, 9,
               iteration="gauss-seidel", reuse=5, filter_tolerance=1e-5, fresh_residual=True)
    system = System([Component("a", tmp_path / "a.fmu"), Component("b", tmp_path / "b.fmu")],
                    stop_time=1.0, step_size=0.1, scheme=s)
    back = read_ssd(write_ssd(system, tmp_path))
    assert back.scheme == s
    with pytest.raises(SystemDescriptionError, match="Scheme.fresh_residual"):
        Scheme(fresh_residual="yes")


# --------------------------------------------------------------------------
# the real FMUs
# --------------------------------------------------------------------------
def test_mass_ratios_of_the_paper_barge(fmus):
    r = lab.mass_ratios(fmus.case, "modal", fmus.database)
    print(f"\nA_inf/M: heave {r['heave']:.3f}, elastic_1 {r['elastic_1']:.3f}, largest "
          f"eigenvalue {r['max']:.3f}")
    assert 3.0 < r["heave"] < 3.4 and 2.3 < r["elastic_1"] < 2.7 and r["max"] >= r["heave"]
    r3 = lab.mass_ratios(fmus.case, "modal", fmus.database, scale=3.0)
    assert r3["heave"] == pytest.approx(3 * r["heave"])
    rm = lab.mass_ratios(fmus.case, "modal", fmus.database, scale=2.0, ratio_by="mass")
    assert rm["heave"] == pytest.approx(r["heave"] / 2)
    scales = lab.DEFAULT_SCALES
    lo = lab.mass_ratios(fmus.case, "modal", fmus.database, scale=min(scales))
    hi = lab.mass_ratios(fmus.case, "modal", fmus.database, scale=max(scales))
    assert lo["heave"] < 0.11 and lo["elastic_1"] < 0.11      # the grid spans 0.1 ... 10
    assert hi["heave"] > 9 and hi["elastic_1"] > 7


@pytest.mark.parametrize("scheme", ["gs-linear", "gs-hold"])
def test_hydro_side_explicit_threshold_is_where_the_analysis_puts_it(fmus, period, scheme):
    """Gauss-Seidel with A_inf on the hydro side, dt = T/600 (every dry mode resolved,
    omega h < 1.4): stable below, diverged above the measured threshold, which lies
    within 20 % of the single-dof prediction m_a/m = r_c (r_c = 1/3 linear, 1 hold)
    with m_a/m the largest eigenvalue of M^-1 A_inf, and within 5 % of the linear
    analysis of the full system."""
    case, db = fmus.case, fmus.database
    steps, periods = lab.FINE_STEPS, 6
    sch = lab.lab_scheme(scheme)
    mu = lab.mass_ratios(case, "modal", db)["max"]
    r_c = lab.sdof_critical_ratio(sch)
    predicted = lab.predicted_threshold(case, "modal", db, sch, period / steps,
                                        n_steps=steps * periods)
    m = lab.measure_threshold(fmus.structure_fmu, fmus.hydro_fmu, case, scheme=scheme,
                              steps_per_period=steps, guess=predicted, periods=periods)
    measured = m["threshold"] * mu
    print(f"\n{scheme} T/{steps}: critical m_a/m single dof {r_c:.4f}, linear analysis "
          f"{predicted * mu:.4f}, measured {measured:.4f} (stable at {m['stable'] * mu:.4f}, "
          f"diverged at {m['diverged'] * mu:.4f}; {len(m['runs'])} runs)")
    assert m["stable"] < m["diverged"] < 1.1 * m["stable"]
    assert measured == pytest.approx(r_c, rel=0.2)
    assert measured == pytest.approx(predicted * mu, rel=0.05)
    statuses = {round(s, 6): st for s, st, _ in m["runs"]}
    assert statuses[round(m["stable"], 6)] == "stable"
    assert statuses[round(m["diverged"], 6)] == "diverged"


def test_iterative_schemes_at_the_highest_mass_ratio(fmus, period):
    """Hydro-side A_inf at heave ratio 9.6 (scale 3): IQN-ILS and Aitken stay stable,
    IQN-ILS reaches the frequency-domain VBM within 1 % and needs fewer iterations."""
    case, db = fmus.case, fmus.database
    scale, steps = max(lab.DEFAULT_SCALES), 300
    ref = lab.reference_vbm(case, "modal", db, case.wave_frequency(1.0), "hydro", scale)
    full = lab.run_cell(fmus.structure_fmu, fmus.hydro_fmu, case, variant="hydro",
                        scheme="iqn-ils", steps_per_period=steps, scale=scale, reference=ref)
    short = {name: lab.run_cell(fmus.structure_fmu, fmus.hydro_fmu, case, variant="hydro",
                                scheme=name, steps_per_period=steps, scale=scale, periods=2)
             for name in ("iqn-ils", "aitken")}
    print(f"\nhydro side, heave ratio {3 * 3.2078:.2f}, T/{steps}: IQN-ILS VBM error "
          f"{full['vbm_error']:+.2e}, {full['mean_iterations']:.2f} iterations/step (max "
          f"{full['max_iterations']}); first 2 periods: IQN-ILS "
          f"{short['iqn-ils']['mean_iterations']:.2f}, Aitken "
          f"{short['aitken']['mean_iterations']:.2f} (max {short['aitken']['max_iterations']})")
    assert full["status"] == "stable" and abs(full["vbm_error"]) < 0.01
    assert all(r["status"] == "stable" for r in short.values())
    assert short["iqn-ils"]["mean_iterations"] < short["aitken"]["mean_iterations"]
    # the converged coupling is stable here, the explicit one is not
    assert lab.predicted_rho(case, "modal", db, "hydro", lab.lab_scheme("iqn-ils"),
                             period / steps, scale) < 1 + 1e-6
    assert lab.predicted_rho(case, "modal", db, "hydro", lab.lab_scheme("gs-linear"),
                             period / steps, scale) > 10


def test_structure_side_added_mass_is_stable_over_the_whole_grid(fmus, period):
    case = fmus.case
    unstable = []
    for scheme in ("gs-linear", "gs-hold"):
        for steps in (lab.DEFAULT_STEPS if scheme == "gs-linear" else (50,)):
            for scale in lab.DEFAULT_SCALES:
                r = lab.run_cell(fmus.structure_fmu, fmus.hydro_fmu, case,
                                 variant="structure", scheme=scheme, steps_per_period=steps,
                                 scale=scale)
                if r["status"] != "stable":
                    unstable.append((scheme, steps, scale, r["t_diverged"]))
    assert not unstable
    # no instantaneous coupling term is left on the hydro side
    assert lab.predicted_rho(case, "modal", fmus.database, "structure",
                             lab.lab_scheme("gs-linear"), period / 25, 3.0) <= 1 + 1e-9


def test_observed_order_of_hold_and_linear_extrapolation(fmus):
    case, db = fmus.case, fmus.database
    ref = lab.reference_vbm(case, "modal", db, case.wave_frequency(1.0), "structure", 1.0)
    rows = [lab.run_cell(fmus.structure_fmu, fmus.hydro_fmu, case, variant="structure",
                         scheme=s, steps_per_period=n, scale=1.0, reference=ref)
            for s in ("gs-hold", "gs-linear") for n in (25, 50, 100)]
    orders = {o["scheme"]: o for o in lab.observed_orders(rows, schemes=("gs-hold", "gs-linear"))}
    for name, o in orders.items():
        print(f"\n{name}: errors {', '.join(f'{e:.2e}' for e in o['errors'])} at T/100, T/50, "
              f"T/25: order {o['order']:.2f}")
    assert 0.9 < orders["gs-hold"]["order"] < 1.5
    assert 1.7 < orders["gs-linear"]["order"] < 2.3


def test_a_diverged_cell_is_recorded_also_for_an_fmu_error(fmus, monkeypatch):
    case = fmus.case
    r = lab.run_cell(fmus.structure_fmu, fmus.hydro_fmu, case, variant="hydro",
                     scheme="gs-linear", steps_per_period=25, scale=3.0)
    assert r["status"] == "diverged" and 0 < r["t_diverged"] < 30
    monkeypatch.setattr(lab.settings, "DEFLECTION_LIMIT", 0.05)     # bites once the waves build up
    r = lab.run_cell(fmus.structure_fmu, fmus.hydro_fmu, case, variant="structure",
                     scheme="gs-linear", steps_per_period=25, scale=1.0)
    assert r["status"] == "diverged" and "deflection_limit" in r["failure"]
    assert r["t_diverged"] > 0 and math.isnan(r["vbm_error"])


def test_coupling_study_command_writes_csv_heat_maps_and_verdict(fmus, tmp_path, capsys):
    from hydroelastic.cli import main
    build = str(fmus.structure_fmu.parent)
    out = tmp_path / "study"
    rc = main(["coupling-study", "--out", str(out), "--build-dir", build,
               "--schemes", "gs-linear,iqn-ils", "--steps", "25", "--scales", "0.06,3",
               "--processes", "1", "--no-thresholds"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "stable up to heave ratio" in text and "hydro" in text
    from hydroelastic.results import read_csv_rows
    rows = read_csv_rows(out / "study.csv")          # headers name [unit]
    assert "dt [s]" in (out / "study.csv").read_text().splitlines()[0]
    assert len(rows) == 2 * 2 * 1 * 2
    by = {(r["variant"], r["scheme"], float(r["scale"])): r for r in rows}
    assert by[("hydro", "gs-linear", 3.0)]["status"] == "diverged"
    assert float(by[("hydro", "gs-linear", 3.0)]["t_diverged"]) > 0
    assert by[("structure", "gs-linear", 3.0)]["status"] == "stable"
    assert float(by[("structure", "iqn-ils", 0.06)]["mean_iterations"]) > 1
    for metric in lab.METRICS:
        png = out / f"heatmap_{metric}.png"
        assert png.stat().st_size > 20_000
    assert (out / "verdict.txt").read_text().startswith("coupling study")

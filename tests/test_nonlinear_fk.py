"""Weakly nonlinear Froude-Krylov and hydrostatic loads (docs/nonlinear-loads.md).

Real FMUs through fmpy (paper_barge, the case's 5 m panels): the small-amplitude
limit against the linear co-simulation, calm water over 1000 s, the static balance
on a very long wave against the sectional integration, a held wall-sided box (hog
= sag while the bottom is wet and the deck dry), the linear FMU unchanged.
"""
import dataclasses
import math

import numpy as np
import pytest

from fmu_helpers import Runner

LONG = 40.0          # lambda/L of the static-wave test


@pytest.fixture(scope="module")
def case():
    from hydroelastic.case import resolve
    return resolve("paper_barge")


@pytest.fixture(scope="module")
def nl_case(case):
    from hydroelastic.studies.runs import with_froude_krylov
    return with_froude_krylov(case, "nonlinear")


@pytest.fixture(scope="module")
def prepared(tmp_path_factory, case, nl_case):
    """Linear and nonlinear FMUs of both structures, built once in a test folder."""
    from hydroelastic.studies.prepare import prepare
    out = tmp_path_factory.mktemp("nlfk")
    return {(fk, s): prepare(c, s, out / fk) for fk, c in (("linear", case), ("nonlinear", nl_case))
            for s in ("modal", "fem")}


def _grid_lambda(case, database, near=1.0):
    """lambda/L of the database frequency nearest to lambda/L = near: there the linear
    excitation is the BEM value, not an interpolation between frequencies."""
    om = database["omega"].values
    k = int(np.argmin(np.abs(om - case.wave_frequency(near))))
    return 2 * math.pi * case.g / om[k] ** 2 / case.length


@pytest.mark.parametrize("structure", ["modal", "fem"])
def test_small_amplitude_first_harmonics_equal_the_linear_cosimulation(prepared, case,
                                                                        structure):
    from hydroelastic.studies.runs import wave_run
    lin, nl = prepared["linear", structure], prepared["nonlinear", structure]
    lol = _grid_lambda(case, lin.database)
    r_lin = wave_run(case, structure, lol, prepared=lin, periods=20)
    r_nl = wave_run(case, structure, lol, prepared=nl, periods=20, froude_krylov="nonlinear",
                    amplitude=0.01 * case.wave_amplitude)
    j = case.midship_section
    got = {k: r_nl.harmonics[i]["h1_nd"] for i, k in ((0, "heave"), (1, "pitch"),
                                                      (2 + j, "M"))}
    want = {k: r_lin.harmonics[i]["h1_nd"] for i, k in ((0, "heave"), (1, "pitch"),
                                                        (2 + j, "M"))}
    rel = {k: got[k] / want[k] - 1 for k in got}
    print(f"\n{structure} lambda/L {lol:.4f}: nonlinear (A = 1 cm) / linear - 1: "
          + ", ".join(f"{k} {v:+.2e}" for k, v in rel.items()))
    assert all(abs(v) < 5e-3 for v in rel.values()), rel
    # the second harmonic at 1 cm is nothing
    assert r_nl.harmonics[2 + j]["h2_nd"] < 1e-3 * got["M"]


@pytest.mark.parametrize("structure", ["modal", "fem"])
def test_calm_water_the_hull_stays_at_rest_for_1000_s(prepared, case, structure):
    from hydroelastic.coupling import coupled_system
    from orchestrator.master import run as run_master
    p = prepared["nonlinear", structure]
    n_steps, h = 1000, 1.0
    system = coupled_system(p.structure_fmu, p.hydro_fmu, step_size=h, stop_time=n_steps * h,
                            froude_krylov=True,
                            hydro_parameters=dict(wave_amplitude=0.0,
                                                  wave_frequency=case.wave_frequency(1.0)),
                            record=["structure.w[*]", "structure.M[*]", "hydro.F[*]",
                                    "hydro.F_hs[*]"], record_every=10)
    ds = run_master(system)
    worst = {pre: max(float(np.abs(ds[v].values).max()) for v in ds.data_vars
                      if v.startswith(pre)) for pre in ("structure.w", "structure.M", "hydro.F")}
    weight = case.rho * case.g * case.length * case.breadth * case.draft
    print(f"\n{structure} calm water 1000 s: max |w| {worst['structure.w']:.2e} m, max |M| "
          f"{worst['structure.M']:.2e} N m, max |F| {worst['hydro.F']:.2e} N "
          f"(weight {weight:.3e} N)")
    assert worst["hydro.F"] < 1e-14 * weight
    assert worst["structure.w"] < 1e-12
    assert worst["structure.M"] < 1e-14 * weight * case.length


def test_a_released_hull_returns_to_its_draft(prepared, case):
    """Released 0.2 m low (modal), the hull heaves back to its equilibrium draft."""
    from hydroelastic.coupling import coupled_system
    from orchestrator.master import run as run_master
    p = prepared["nonlinear", "modal"]
    system = coupled_system(p.structure_fmu, p.hydro_fmu, step_size=0.5, stop_time=300.0,
                            froude_krylov=True, structure_parameters={"q_start[1]": -0.2},
                            hydro_parameters=dict(wave_amplitude=0.0,
                                                  wave_frequency=case.wave_frequency(1.0)),
                            record=["structure.q[1]", "structure.q[2]"])
    ds = run_master(system)
    heave = ds["structure.q[1]"].values
    late = np.abs(heave[ds["time"].values > 200]).max()
    print(f"\nreleased at -0.2 m: first rebound {heave.max():.3f} m, after 200 s within "
          f"{late:.1e} m of the draft, pitch {np.abs(ds['structure.q[2]'].values).max():.1e}")
    assert 0 < heave.max() < 0.2 and late < 2e-3
    assert np.abs(ds["structure.q[2]"].values).max() < 1e-12


class _Held:
    """The stations Hydro FMU with the hull held (v = a = 0): the loads F_fk + F_hs (and
    F_exc) at the nodes for a rigid position, at a time kept fixed by restoring the FMU
    state (:meth:`loads`) or moved on (:meth:`advance`)."""

    def __init__(self, hydro_fmu, case, lol, A, phase=0.0, stretching=0):
        self.om = case.wave_frequency(lol)
        self.h = 0.5                       # the wave phase is set back by omega h
        self.r = Runner(hydro_fmu, "held", dict(
            froude_krylov=1, wave_amplitude=A, wave_frequency=self.om, ramp_time=0.0,
            wave_phase=phase - self.om * self.h, wave_stretching=stretching))
        self.refs = {k: self.r.refs(k) for k in ("w", "F_fk", "F_hs", "F_exc")}
        self.state = self.r.fmu.getFMUstate()
        self.t0 = 0.0

    def loads(self, w):
        """(F_fk + F_hs, F_exc) with the hull at w, at the kept time."""
        r = self.r
        r.fmu.setFMUstate(self.state)
        r.t = self.t0
        r.fmu.setReal(self.refs["w"], list(w))
        r.step(self.h)
        return r.get(self.refs["F_fk"]) + r.get(self.refs["F_hs"]), r.get(self.refs["F_exc"])

    def advance(self, dt):
        """Keep the time dt later (the wave moves on; the hull at rest)."""
        r = self.r
        r.fmu.setFMUstate(self.state)
        r.t = self.t0
        r.fmu.setReal(self.refs["w"], [0.0] * len(self.refs["w"]))
        r.step(dt)
        r.fmu.freeFMUstate(self.state)
        self.state, self.t0 = r.fmu.getFMUstate(), r.t

    def close(self):
        self.r.fmu.freeFMUstate(self.state)
        self.r.close()


def _sectional_balance(case, eta, profile=None):
    """The classical static balance of the box on the wave elevation eta(x): heave and trim
    such that rho g B (T + eta - w) balances the weight, and the midship VBM (aft free
    body); ``profile(z_bottom)`` scales the wave part at the bottom (Froude-Krylov decay)."""
    L, B, T, rho, g = case.length, case.breadth, case.draft, case.rho, case.g
    x = np.linspace(0, L, 40001)
    wq = np.full_like(x, x[1] - x[0])
    wq[[0, -1]] *= 0.5
    e = eta(x)

    def q(c):
        w = c[0] + c[1] * (x - L / 2)
        decay = 1.0 if profile is None else profile(-T + w)
        return rho * g * B * (T - w + e * decay) - rho * g * B * T
    c = np.zeros(2)
    J = np.array([[-rho * g * B * L, 0], [0, -rho * g * B * L ** 3 / 12]])
    for _ in range(30):
        c = c - np.linalg.solve(J, [wq @ q(c), wq @ (q(c) * (x - L / 2))])
    s = x <= L / 2
    return wq[s] @ ((L / 2 - x[s]) * q(c)[s]), c


def test_static_wave_limit_is_the_classical_static_balance(prepared, case):
    """A hull balanced on a very long wave (lambda = 40 L, A = 3 m): the midship VBM of
    the FMU's loads (balanced in heave and trim by Newton on its own outputs) against the
    sectional static balance, crest (hog) and trough (sag) amidships."""
    p = prepared["nonlinear", "fem"]
    L, B, rho, g = case.length, case.breadth, case.rho, case.g
    A, k = 3.0, case.wave_number(case.wave_frequency(LONG))
    xn = np.linspace(0, L, case.n_elements + 1)
    arm = np.maximum(L / 2 - xn, 0.0)
    J = np.array([[-rho * g * B * L, 0], [0, -rho * g * B * L ** 3 / 12]])
    for phase, name in ((0.0, "hog"), (math.pi, "sag")):
        held = _Held(p.hydro_fmu, case, LONG, A, phase)
        try:
            c = np.zeros(2)
            for _ in range(5):
                F, _ = held.loads(c[0] + c[1] * (xn - L / 2))
                c = c - np.linalg.solve(J, [F.sum(), F @ (xn - L / 2)])
            F, F_exc = held.loads(c[0] + c[1] * (xn - L / 2))
        finally:
            held.close()
        M = arm @ F                     # exact for consistent nodal loads, L/2 a node
        eta = lambda x: A * np.cos(k * (x - L / 2) + phase)  # noqa: E731
        M_classic, c_classic = _sectional_balance(case, eta)
        M_decay, _ = _sectional_balance(case, eta, lambda z: np.exp(k * z))
        print(f"\n{name}: VBM {M:.5e} N m, classical static balance {M_classic:.5e} "
              f"({M / M_classic - 1:+.2e}), with the decay exp(kz) at the bottom "
              f"{M / M_decay - 1:+.2e}; heave {c[0]:.4f} m (classical {c_classic[0]:.4f}), "
              f"net force {F.sum():.1e} N; diffraction VBM {arm @ F_exc / M:.1f} x")
        assert abs(M / M_classic - 1) < 0.01
        assert abs(M / M_decay - 1) < 1e-3
        assert abs(F.sum()) < 1e-6 * rho * g * B * L * A


def test_wall_sided_box_hog_equals_sag_while_bottom_wet_and_deck_dry(prepared, case):
    """The box held still in a wave of its length: the aft-body moment of the loads over a
    period has equal hog and sag peaks while the bottom stays wet and the deck dry (A = 3 m
    < T = freeboard = 5.73 m); a wave that uncovers the bottom and floods the deck
    (A = 6.5 m) makes them differ."""
    p = prepared["nonlinear", "fem"]
    xn = np.linspace(0, case.length, case.n_elements + 1)
    arm = np.maximum(case.length / 2 - xn, 0.0)
    ratio = {}
    for A in (3.0, 6.5):
        held, M = _Held(p.hydro_fmu, case, 1.0, A), []
        try:
            for _ in range(24):                  # a period, the crest amidships at 0 and 12
                F, F_exc = held.loads(np.zeros(xn.size))
                M.append(arm @ (F + F_exc))
                held.advance(2 * math.pi / held.om / 24)
        finally:
            held.close()
        M = np.array(M)
        ratio[A] = M.max() / -M.min() - 1
    print(f"\nheld box, lambda = L: sag / hog - 1 = {ratio[3.0]:+.1e} (A = 3 m), "
          f"{ratio[6.5]:+.3f} (A = 6.5 m: bottom out of the water, deck under it)")
    assert abs(ratio[3.0]) < 1e-9
    assert abs(ratio[6.5]) > 0.05


def test_the_linear_hydro_fmu_is_what_it_was(case, prepared, tmp_path):
    """A linear case's Hydro FMU carries the same data and key as before (no panels), and
    refuses froude_krylov = 1; the nonlinear one is built apart, with them."""
    from fmpy.fmi1 import FMICallException
    from fmus.build import build_key, code_hash
    from fmus.hydro.coefficients import ARRAYS
    from hydroelastic.build import hydro_config
    lin = prepared["linear", "modal"]
    config, data = hydro_config(case, "modal", lin.database)
    assert "froude_krylov" not in config
    assert set(data) <= set(ARRAYS) | {"excitation_real", "excitation_imag", "ss_A", "ss_B",
                                       "ss_C"}
    key = build_key(code_hash(), case.key(), "hydro", "modal", config["database_key"])
    assert lin.hydro_fmu.name == "paper_barge_hydro_modal.fmu"
    assert lin.hydro_fmu.with_suffix(".fmu.key").read_text() == key
    nl = prepared["nonlinear", "modal"]
    assert nl.hydro_fmu.name == "paper_barge_hydro_modal_nlfk.fmu"
    messages = []
    with pytest.raises(FMICallException, match="ExitInitializationMode"):
        Runner(lin.hydro_fmu, "refused", {"froude_krylov": 1}, messages=messages)
    assert any("carries no hull panels" in m for m in messages), messages


def test_panels_and_still_water_balance(case, prepared):
    """The closed hull of the nonlinear FMU: its projected areas cancel, the panels'
    still-water buoyancy and stiffness match the sections' (heave exactly)."""
    from fmus.hydro.froude_krylov import FroudeKrylovLoads, projected_areas
    from hydroelastic.build import froude_krylov_data
    p = prepared["nonlinear", "modal"]
    dofs = [str(d) for d in p.database["radiating_dof"].values]
    cfg, d = froude_krylov_data(dataclasses.replace(case, froude_krylov="nonlinear"), "modal",
                                p.database, dofs)
    area = projected_areas(d["fk_triangles"])
    assert abs(area.sum()) < 1e-9 * cfg["waterplane_area"]
    assert cfg["waterplane_area"] == pytest.approx(case.length * case.breadth, rel=1e-12)
    loads = FroudeKrylovLoads(d["fk_triangles"], d["fk_basis_x"], d["fk_basis"], rho=cfg["rho"],
                              g=cfg["g"], x_ref=cfg["x_ref"])
    weight = case.rho * case.g * case.length * case.breadth * case.draft
    assert loads.still_water_panels[0] == pytest.approx(weight, rel=1e-12)
    assert np.max(np.abs(loads.still_water_panels[1:])) < 1e-5 * weight
    assert np.max(np.abs(d["fk_weight"] + d["fk_buoyancy"])) < 1e-14 * weight
    C = loads.stiffness()
    Cdb = p.database["hydrostatic_stiffness"].transpose("influenced_dof",
                                                        "radiating_dof").values
    assert np.allclose(np.diag(C), np.diag(Cdb), rtol=1e-4)


@pytest.mark.slow
def test_issc_sagging_exceeds_hogging_at_5_percent_steepness(tmp_path):
    """The ISSC 6750-TEU hull (modal, coarse database) at lambda = L, H/lambda = 5 %,
    started from its still-water equilibrium: wave-induced sagging > hogging."""
    from hydroelastic.case import resolve
    from hydroelastic.studies.prepare import prepare
    from hydroelastic.studies.runs import wave_run, with_froude_krylov
    issc = with_froude_krylov(resolve("issc_6750teu"), "nonlinear")
    p = prepare(issc, "modal", tmp_path, coarse=True)
    r = wave_run(issc, "modal", 1.0, prepared=p, steepness=0.05, periods=20)
    h = r.harmonics[2 + issc.midship_section]
    print(f"\nISSC midship VBM: still water {h['still_water']:.4e} N m, sag {h['sag']:.4e}, "
          f"hog {h['hog']:.4e} (sag / hog {h['sag'] / h['hog']:.3f}), first harmonic "
          f"{h['h1']:.4e}, linear {r.reference['M'][issc.midship_section]:.4e}")
    assert h["still_water"] < 0                      # hogging in still water
    assert h["sag"] > 1.05 * h["hog"]

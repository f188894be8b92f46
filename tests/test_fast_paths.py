"""Every fast path of the per-step budget against the slow one it replaces.

Cores: the convolution's ring-buffer BLAS product (and its cached memory span) against
the batched sum over the exact weights of every held interval; the state-space step in
place; the one-time wave sum on cosines and sines against the complex exponential; the
Duhamel step as one product; the modal and FE structures' fused outputs against
``state_vectors`` + ``section_loads``; the FE model's Newmark matrix in wet-mode coordinates
against eqs. 12-14 term by term on the nodal dofs; the dot-product finiteness checks against
``np.isfinite`` (their sum overflowing
included).  Exchange: the FMUs' sliced get/set plans against the index path; the
master's raw FMI calls (status handling) and the recorder-only outputs read on the
recorded steps only; the unpacked FMU folder reused within a process.
"""
import math

import numpy as np
import pytest
import scipy.linalg as sla

from hydroelastic.structure import structure_from_case

REL = 1e-12


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.fixture(scope="module")
def coeffs(shipped_databases):
    from hydroelastic.hydrodynamics.database import coefficients
    return {b: coefficients(ds) for b, ds in shipped_databases.items()}


# --------------------------------------------------------------------------
# radiation
# --------------------------------------------------------------------------
def _slow_force(rm):
    """F_mem by the general path: the exact weights of every kept interval, summed."""
    V = rm._V[rm._start:rm._end][::-1]
    D = rm._D[rm._start:rm._end][::-1]
    edges = np.concatenate([[0.0], np.cumsum(D)])
    W = np.diff(rm._kc(edges), axis=0)
    return -np.einsum("mij,mj->i", W, V)


def _slow_start(D, start, end, T):
    """The drop rule of the history with the span summed every step."""
    span = float(np.sum(D[start + 1:end]))
    while end - start > 1 and span >= T:
        start += 1
        span -= D[start]
    return start


@pytest.mark.parametrize("basis, memory", [("modal", 120.0), ("modal", 7.3), ("stations", 3.0)])
def test_convolution_ring_product_equals_the_exact_sum(coeffs, basis, memory):
    from fmus.hydro.radiation import RadiationMemory
    rm = RadiationMemory.from_coefficients(coeffs[basis], memory)
    rng = np.random.default_rng(1)
    steps = [0.05] * 300 + [0.07] * 5 + [0.05] * 200 + [0.031] * 3 + [0.05] * 200
    worst, checked = 0.0, 0
    for k, dt in enumerate(steps):
        D_ref, D_before = rm._D, rm._D.copy()
        start, end = rm._start, rm._end
        f = rm.step(rng.normal(size=rm.n), dt)
        if rm._D is D_ref and rm._end == end + 1:        # no compaction this step
            D_before[end] = dt
            assert rm._start == _slow_start(D_before, start, end + 1, rm.memory_time)
        if k % 7 == 0 or k in (299, 300, 305, 306, 505, 508, 600):
            worst = max(worst, _rel(f, _slow_force(rm)))
            checked += 1
        if k == 400:         # a restored state gives the same forces
            state = rm.get_state()
            other = RadiationMemory.from_coefficients(coeffs[basis], memory)
            other.set_state(state)
            v = rng.normal(size=rm.n)
            assert _rel(other.step(v, 0.05), rm.step(v, 0.05)) <= REL
    assert checked > 50 and worst <= 1e-11, worst


@pytest.mark.parametrize("basis, change", [("modal", True), ("stations", False)])
def test_convolution_fft_blocks_equal_the_one_product_per_step(coeffs, basis, change,
                                                               monkeypatch):
    """The far parts of each block of forces by one FFT correlation (+ the near part per
    step) against the one (n, C n) product per step, over several blocks, a change of
    step (the general sum until the other step leaves the 30 s memory, then blocks again)
    and a state restored inside a block (it goes on bit for bit)."""
    import fmus.hydro.radiation as radiation
    from fmus.hydro.radiation import BLOCK_STEPS, RadiationMemory
    assert 8 * 8 * round(MEMORY / 0.05) >= radiation.BLOCK_MIN_MACS    # blocked by default
    rng = np.random.default_rng(5)
    steps = [0.05] * (3 * BLOCK_STEPS + 17)
    if change:           # (the general sum of the stations basis is slow: modal only)
        steps += [0.04] * 2 + [0.05] * (600 + 3 * BLOCK_STEPS)
    V = rng.normal(size=(len(steps), coeffs[basis].irf.shape[1]))
    V += np.sin(0.5 * np.arange(len(steps)))[:, None]          # a smooth part, as in a run
    calls = []

    def run(min_macs, restore_at=None):
        monkeypatch.setattr(radiation, "BLOCK_MIN_MACS", min_macs)
        rm = RadiationMemory.from_coefficients(coeffs[basis], MEMORY)
        far = rm._far_parts
        rm._far_parts = lambda *a: calls.append(1) or far(*a)
        out = []
        for k, (dt, v) in enumerate(zip(steps, V)):
            if k == restore_at:
                state = rm.get_state()
                rm = RadiationMemory.from_coefficients(coeffs[basis], MEMORY)
                rm.set_state(state)
            out.append(rm.step(v, dt))
        return np.array(out)

    plain = run(10 ** 18)
    assert not calls
    blocked = run(0)
    assert len(calls) >= (5 if change else 3)      # blocks before and after the change
    calls.clear()
    restored = run(0, restore_at=BLOCK_STEPS + 40)
    scale = np.max(np.abs(plain), axis=0)
    assert np.max(np.abs(blocked - plain) / scale) <= 1e-13
    assert np.array_equal(restored, blocked)         # the block is part of the state
    assert _rel(blocked[-1], _slow_force_of(coeffs[basis], steps, V)) <= 1e-11


MEMORY = 30.0


def _slow_force_of(c, steps, V):
    from fmus.hydro.radiation import RadiationMemory
    rm = RadiationMemory.from_coefficients(c, MEMORY)
    for dt, v in zip(steps, V):
        rm.advance(v, dt)
    return _slow_force(rm)


def test_state_space_step_in_place_equals_the_formula(coeffs):
    from fmus.hydro.state_space import StateSpaceRadiation
    ss = StateSpaceRadiation.from_coefficients(coeffs["modal"])
    rng = np.random.default_rng(2)
    x = np.zeros(ss.order)
    for _ in range(50):
        v = rng.normal(size=ss.n)
        F = ss.step(v, 0.05)
        Phi, Gam = ss.discretise(0.05)
        if isinstance(Phi, tuple):
            d0, up, lo = Phi
            xn = d0 * x
            xn[:-1] += up * x[1:]
            xn[1:] += lo * x[:-1]
        else:
            xn = Phi @ x
        xn += Gam @ v
        x = xn
        assert np.array_equal(F, -(ss.C @ x)) and np.array_equal(ss.x, x)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_dot_product_finiteness_checks_refuse_like_isfinite(bad):
    from fmus.fmu_support import ModelError, check_finite
    from fmus.hydro.state_space import StateSpaceError, check_step_input
    v = np.ones(8)
    v[3] = bad
    with pytest.raises(StateSpaceError, match="NaN or inf"):
        check_step_input(v, 0.1, 8, StateSpaceError)
    with pytest.raises(ModelError, match=r"input v\[4\]"):
        check_finite("v", v)
    huge = np.full(8, 1e308)             # finite, but its sum overflows
    with np.errstate(over="ignore"):
        assert check_step_input(huge, 0.1, 8)[0] is huge
        assert check_finite("v", huge) is huge


# --------------------------------------------------------------------------
# waves
# --------------------------------------------------------------------------
def _complex_sum(wave, t, coef):
    e = np.exp(-1j * (wave.omegas * t + wave.phases))
    return np.real(e @ coef) * wave.ramp(np.array([t]))[0]


@pytest.mark.parametrize("kind", ["regular", "jonswap"])
def test_one_time_wave_sum_equals_the_complex_exponential(coeffs, kind):
    from fmus.hydro.waves import ExcitationForce, irregular_wave, regular_wave
    c = coeffs["modal"]
    if kind == "regular":
        wave = regular_wave(1.0, 0.46, math.pi, 0.3, 20.0)
    else:
        wave = irregular_wave(5.0, 10.0, duration=3600.0, seed=3, ramp_time=20.0)
    exc = ExcitationForce(c, wave)
    for t in (0.0, 3.3, 19.99, 250.0, 3599.5):
        F, eta = exc.with_elevation(t)
        assert _rel(F, _complex_sum(wave, t, exc._coef)) <= 1e-12
        ref_eta = _complex_sum(wave, t, wave.amplitudes.astype(complex))
        assert abs(eta - ref_eta) <= 1e-12 * max(1.0, np.sum(wave.amplitudes))
        assert abs(wave.elevation(t) - eta) <= 1e-13 * max(1.0, abs(eta))
        assert _rel(exc(t), F) <= 1e-13
        assert _rel(exc(np.array([t]))[0], F) <= 1e-12       # the vector path


# --------------------------------------------------------------------------
# structures
# --------------------------------------------------------------------------
def test_duhamel_step_as_one_product_equals_the_recurrence():
    from fmus.structure.steppers import DuhamelStepper, duhamel_coefficients
    omega, zeta = np.array([0.0, 0.5, 3.0, 12.0]), np.array([0.0, 0.0, 0.01, 0.02])
    st = DuhamelStepper(omega, zeta)
    eta, etad = np.zeros(4), np.zeros(4)
    rng = np.random.default_rng(4)
    Phi, G0, G1 = duhamel_coefficients(omega, zeta, 0.05)
    for _ in range(40):
        p0, p1 = rng.normal(size=4), rng.normal(size=4)
        st.step(p0, p1, 0.05)
        eta, etad = (Phi[:, 0, 0] * eta + Phi[:, 0, 1] * etad + G0[:, 0] * p0 + G1[:, 0] * p1,
                     Phi[:, 1, 0] * eta + Phi[:, 1, 1] * etad + G0[:, 1] * p0 + G1[:, 1] * p1)
        assert _rel(st.eta, eta) <= 1e-13 and _rel(st.eta_dot, etad) <= 1e-13
    state = st.get_state()
    st.set_state((np.zeros(4), np.ones(4)))
    assert np.array_equal(st.eta_dot, np.ones(4))
    st.set_state(state)
    assert _rel(st.eta, eta) <= 1e-13


def _structures(case, db):
    from hydroelastic.structure import structure_from_case
    A = {b: np.asarray(ds["added_mass_inf"].values, float) for b, ds in db.items()}
    return {"modal": structure_from_case(case, "modal", added_mass_inf=A["modal"]),
            "fem": structure_from_case(case, "fem", added_mass_inf=A["stations"])}


@pytest.mark.parametrize("kind", ["modal", "fem", "modal_stations", "modal_deformation"])
def test_fused_outputs_equal_state_vectors_and_section_loads(paper_case, shipped_databases,
                                                            kind):
    if kind == "modal_stations":
        st = structure_from_case(paper_case, "modal", "stations", added_mass_inf=np.asarray(
            shipped_databases["stations"]["added_mass_inf"].values, float))
    elif kind == "modal_deformation":
        st = structure_from_case(paper_case, "modal", section_loads="mode-displacement",
                                 added_mass_inf=np.asarray(
                                     shipped_databases["modal"]["added_mass_inf"].values, float))
    else:
        st = _structures(paper_case, shipped_databases)[kind]
    rng = np.random.default_rng(5)
    scale = 1e6
    F_prev = rng.normal(size=st.n_dof) * scale
    st.set_force(F_prev)
    for k in range(30):
        F = rng.normal(size=st.n_dof) * scale
        st.step(F_prev, 0.05, F_end=F)
        F_prev = F
        out = st.outputs()
        q, qd, qdd = st.state_vectors()
        M, V = st.section_loads(q, qd, qdd, F)
        ref = dict(v=st.T @ qd, w=st.T @ q, a=st.T @ qdd, M=M, V=V,
                   q=st.modal_amplitudes() if kind == "fem" else q)
        for name, value in ref.items():
            assert _rel(out[name], value) <= 1e-10, (name, k)
    before = {k: v.copy() for k, v in out.items()}
    st.step(F, 0.05)
    assert all(np.array_equal(before[k], out[k]) for k in out)   # a new array each time


def test_modal_step_equals_the_projection_of_the_force(paper_case, shipped_databases):
    st = _structures(paper_case, shipped_databases)["modal"]
    rng = np.random.default_rng(6)
    F0, F1 = rng.normal(size=st.n_dof) * 1e6, rng.normal(size=st.n_dof) * 1e6
    eta0, etad0 = st.stepper.eta.copy(), st.stepper.eta_dot.copy()
    st.step(F0, 0.05, F_end=F1)
    from fmus.structure.steppers import DuhamelStepper
    ref = DuhamelStepper(st.wet_omega, st.wet_zeta)
    ref.eta, ref.eta_dot = eta0, etad0
    ref.step(st.psi.T @ (st.T.T @ F0), st.psi.T @ (st.T.T @ F1), 0.05)
    assert _rel(st.stepper.eta, ref.eta) <= 1e-12
    assert _rel(st._p, st.psi.T @ (st.T.T @ F1)) <= 1e-13


def test_fe_newmark_matrix_in_wet_modes_equals_eqs_12_14_on_the_nodal_dofs(
        paper_case, shipped_databases):
    """The FE model's step (one matrix, wet-mode coordinates) against eqs. 12-14 term by
    term on the nodal dofs, scipy's LU solves of M_total and of the effective stiffness
    (the same M_total in both: the BEM's A_inf is not exactly symmetric)."""
    st = _structures(paper_case, shipped_databases)["fem"]
    M, C, K, T, h = st.M_total, st.C, st.K_total, st.T, 0.05
    al, de = st.newmark.alpha, st.newmark.delta
    assert np.max(np.abs(M - M.T)) > 1e-4 * np.max(np.abs(M))        # the case in point
    Mlu = sla.lu_factor(M)
    LU = sla.lu_factor(M / (al * h * h) + de / (al * h) * C + K)
    rng = np.random.default_rng(7)
    d, v = np.zeros(M.shape[0]), np.zeros(M.shape[0])
    F0 = np.zeros(st.n_dof)
    st.set_force(F0)
    for _ in range(30):
        F1 = rng.normal(size=st.n_dof) * 1e5
        st.step(F0, h, F_end=F1)
        a0 = sla.lu_solve(Mlu, T.T @ F0 - C @ v - K @ d)
        rhs = (T.T @ F1 + M @ (d / (al * h * h) + v / (al * h) + (0.5 / al - 1) * a0)
               + C @ (de / (al * h) * d + (de / al - 1) * v + 0.5 * h * (de / al - 2) * a0))
        d1 = sla.lu_solve(LU, rhs)
        a1 = (d1 - d) / (al * h * h) - v / (al * h) - (0.5 / al - 1) * a0
        v = v + h * ((1 - de) * a0 + de * a1)
        d, F0 = d1, F1
        q, qd, qdd = st.state_vectors()
        assert _rel(q, d) <= 1e-9 and _rel(qd, v) <= 1e-9 and _rel(qdd, a1) <= 1e-9
    with pytest.raises(ValueError, match="not finite"):
        st.step(np.full(st.n_dof, np.nan), h)


# --------------------------------------------------------------------------
# exchange
# --------------------------------------------------------------------------
def test_sliced_get_and_set_plans_equal_the_index_path(coupled_fmus):
    from fmu_helpers import Runner
    r = Runner(coupled_fmus["modal"]["structure"])
    try:
        F = r.refs("F")
        r.fmu.setReal(F, list(np.arange(1.0, 9.0) * 1e5))
        r.step(0.05)
        outs = r.refs("v") + r.refs("M") + r.refs("V") + r.refs("w") + r.refs("q")
        ordered = r.get(outs)                                  # slices
        perm = np.random.default_rng(8).permutation(len(outs))
        scattered = r.get([outs[k] for k in perm])             # index arrays
        assert np.array_equal(scattered, ordered[perm])
        assert np.array_equal(r.get(outs[:3] + outs[:3]), np.tile(ordered[:3], 2))
        # a set in any order lands where it belongs
        vals = np.arange(1.0, 9.0) * 7e4
        r.fmu.setReal([F[k] for k in (3, 1, 0, 2, 7, 6, 5, 4)],
                      list(vals[[3, 1, 0, 2, 7, 6, 5, 4]]))
        assert np.array_equal(r.get(F), vals)
        r.fmu.setReal(F, list(vals * 2))
        assert np.array_equal(r.get(F), vals * 2)
    finally:
        r.close()


@pytest.mark.parametrize("which", ["structure", "hydro"])
def test_outputs_in_place_are_read_fresh_after_initialisation(coupled_fmus, which):
    """The output variables become views of the core's output array when initialisation
    ends: a get plan made before (in initialisation mode, on the start arrays) is dropped,
    and each get after a step reads that step's values (against the core's own arrays;
    F = F_exc + F_rad and a moving wave / a loaded beam)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    path = coupled_fmus["modal"][which]
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    names = [v.name for v in md.modelVariables if v.causality == "output"]
    refs = [vr[k] for k in names]
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="i")
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        if which == "hydro":
            fmu.setReal([vr["wave_frequency"], vr["ramp_time"]], [0.5, 0.0])
        before = fmu.getReal(refs)                   # a plan on the start arrays
        fmu.exitInitializationMode()
        inp = [vr[f"{'F' if which == 'structure' else 'v'}[{i}]"] for i in range(1, 9)]
        got = []
        for k in range(3):
            fmu.setReal(inp, list(np.arange(1.0, 9.0) * (1e6 if which == "structure"
                                                         else 0.01)))
            fmu.doStep(0.05 * k, 0.05)
            got.append(np.array(fmu.getReal(refs)))
        assert not np.array_equal(got[-1], before) and not np.array_equal(got[-1], got[-2])
        out = dict(zip(names, got[-1]))
        if which == "hydro":
            for i in range(1, 9):
                assert out[f"F[{i}]"] == out[f"F_exc[{i}]"] + out[f"F_rad[{i}]"]
        else:
            assert any(out[f"v[{i}]"] != 0 for i in range(1, 9))
    finally:
        fmu.terminate()
        fmu.freeInstance()


def test_bind_arrays_refuses_an_array_of_another_shape():
    from fmus.fmu_support import HydroelasticSlave, ModelError
    slave = HydroelasticSlave.__new__(HydroelasticSlave)
    slave.modelName, slave.F, slave._plans = "X", np.zeros(4), {("Real", False, (1,)): 0}
    with pytest.raises(ModelError, match=r"bind_arrays\(F\): needs a float array of shape"):
        slave.bind_arrays({"F": np.zeros(3)})
    view = np.zeros(8)[2:6]
    slave.bind_arrays({"F": view})
    assert slave.F is view and not slave._plans


def test_recorder_outputs_read_on_recorded_steps_only(coupled_fmus):
    from hydroelastic.coupling import coupled_system
    from orchestrator.master import run
    fm = coupled_fmus["modal"]
    hp = dict(wave_frequency=0.46, wave_amplitude=1.0, ramp_time=30.0)
    every = coupled_system(fm["structure"], fm["hydro"], step_size=0.05, stop_time=10.0,
                           hydro_parameters=hp, record_every=1)
    tenth = coupled_system(fm["structure"], fm["hydro"], step_size=0.05, stop_time=10.0,
                           hydro_parameters=hp, record_every=10)
    a, b = run(every), run(tenth)
    sel = np.isin(a["time"].values, b["time"].values)
    assert sel.sum() == b["time"].size == 21
    for name in b.data_vars:
        assert np.array_equal(a[name].values[sel], b[name].values), name


def test_raw_fmi_calls_raise_like_fmpy(coupled_fmus):
    from fmpy.fmi1 import FMICallException
    from orchestrator.units import check_status
    check_status(0, "fmi2DoStep")
    check_status(1, "fmi2DoStep")
    for status in (2, 3, 4):
        with pytest.raises(FMICallException) as err:
            check_status(status, "fmi2DoStep")
        assert err.value.status == status and err.value.function == "fmi2DoStep"


def test_an_unpacked_fmu_is_reused_within_the_process(coupled_fmus, tmp_path):
    import os
    import shutil
    from orchestrator.units import release_unpacked, unpacked
    src = tmp_path / "s.fmu"
    shutil.copy(coupled_fmus["modal"]["structure"], src)
    a = unpacked(src)
    release_unpacked(a)
    assert unpacked(src) == a                     # the same folder, not unpacked again
    release_unpacked(a)
    st = src.stat()
    os.utime(src, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))    # a rebuilt FMU
    b = unpacked(src)
    release_unpacked(b)
    assert b != a and os.path.isdir(b) and not os.path.isdir(a)


def test_unused_unpacked_folders_beyond_the_kept_ones_are_removed(coupled_fmus, tmp_path):
    """Of the unpacked folders no instance uses, the most recently used ones of FMUs without
    Python are kept (a native sweep's points each bring new FMUs); a Python FMU's stays."""
    import os
    import shutil
    import zipfile
    from orchestrator import hosting
    from orchestrator.units import release_unpacked, unpacked
    python_fmu = tmp_path / "python.fmu"
    shutil.copy(coupled_fmus["modal"]["structure"], python_fmu)
    kept = unpacked(python_fmu)
    release_unpacked(kept)
    folders = []
    for k in range(hosting._UNPACKED_KEEP + 3):
        src = tmp_path / f"p{k}.fmu"              # an FMU without Python (as a native one)
        with zipfile.ZipFile(src, "w") as zf:
            zf.writestr("resources/native.bin", b"operators %d" % k)
        folders.append(unpacked(src))
        release_unpacked(folders[-1])
    held = unpacked(tmp_path / "p0.fmu")              # in use: never removed
    assert [os.path.isdir(f) for f in folders[1:]] == [False] * 2 + [True] * (
        hosting._UNPACKED_KEEP)
    assert os.path.isdir(held) and os.path.isdir(kept)
    release_unpacked(held)


def _unpack_in_worker(paths):
    from pathlib import Path
    from orchestrator.units import unpacked
    return [unpacked(Path(p)) for p in paths]


def test_a_pool_worker_removes_only_what_it_unpacked(coupled_fmus, tmp_path):
    import multiprocessing
    import os
    import shutil
    from concurrent.futures import ProcessPoolExecutor
    from pathlib import Path
    from orchestrator.units import release_unpacked, unpacked
    mine = unpacked(Path(coupled_fmus["modal"]["structure"]))
    release_unpacked(mine)
    fresh = tmp_path / "fresh.fmu"                   # unpacked by the worker only
    shutil.copy(coupled_fmus["modal"]["hydro"], fresh)
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as ex:
        used, own = ex.submit(_unpack_in_worker, [coupled_fmus["modal"]["structure"],
                                                  fresh]).result()
    assert used == mine and os.path.isdir(mine)      # the parent's folder, reused and kept
    assert not os.path.isdir(own)                    # the worker's own, removed at its exit

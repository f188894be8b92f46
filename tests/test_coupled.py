"""Structure + Hydro FMUs coupled by the master vs the frequency-domain reference."""
import math

import numpy as np
import pytest

from hydroelastic.case import resolve
from hydroelastic.studies.runs import wave_run
from hydroelastic.studies.sweeps import rao_sweep, rao_table

CASE = resolve("paper_barge")
XS = list(CASE.x_sections)
MID = XS.index(CASE.length / 2)
QUARTER = XS.index(CASE.length / 4)


@pytest.fixture(scope="module")
def runs():
    """Both structures at lambda/L = 0.5, 1, 2; dt = T/50, Gauss-Seidel, linear extrapolation."""
    out = {}
    for s in ("modal", "fem"):
        for lol in (0.5, 1.0, 2.0):
            out[s, lol] = wave_run(CASE, s, lol)
    return out


@pytest.mark.parametrize("structure", ["modal", "fem"])
@pytest.mark.parametrize("lol", [0.5, 1.0, 2.0])
def test_cosimulation_matches_frequency_domain(runs, structure, lol):
    r = runs[structure, lol]
    eM, eV = r.error("M", MID), r.error("V", QUARTER)
    print(f"\n{structure} lambda/L {lol}: dt {r.step_size:.4f} s, midship VBM {eM:+.2e}, "
          f"L/4 VSF {eV:+.2e}")
    assert r.settled
    assert abs(eM) < 0.01 and abs(eV) < 0.01


#: midship VBM amplitude (N m) of the default runs (dt = T/50, Gauss-Seidel, linear
#: extrapolation) as the project computed them before the packages were rearranged
#: (commit 557c4c1): a move of code must not move a number
PINNED_VBM = {("modal", 0.5): 131560838.1917778, ("modal", 1.0): 741810116.7761817,
              ("modal", 2.0): 475839941.6447918, ("fem", 0.5): 132644327.87756641,
              ("fem", 1.0): 742843879.6283294, ("fem", 2.0): 476308237.5304377}
#: modal: to round-off; FE: the stations convolution is summed in 16-step blocks by one
#: BLAS matrix product since the speed work (issue 12), which reorders the additions: the
#: FE pins moved by 1.0e-12 and 7.5e-12 (relative); 1e-10 is still far below any change
#: of model, scheme or step
#: modal: the section loads by force summation since issue 21 (they were EI w''): the modal
#: damping's internal moment, which the deformation method left out, moved the pins by
#: -2.78e-3 (lambda/L 0.5), +1.08e-4 (1.0), +1.15e-5 (2.0); with zero damping the two
#: methods agree to 1e-14 on this uniform beam (tests/test_section_loads.py)
#: FE: the Newmark start acceleration solved with the same M_total (LU) as the effective
#: stiffness (it took the Cholesky factor of the upper triangle of the not exactly
#: symmetric M_total: 0.3 % asymmetry of the BEM's A_inf), stepped in wet-mode coordinates
#: (docs/structure.md, "Newmark"): the pins moved by -1.16e-4, +1.01e-5, +2.0e-6; against
#: the frequency domain (the same M_total) the VBM error went +9.0e-4 -> +7.9e-4,
#: +3.41e-4 -> +3.52e-4, +5.92e-4 -> +5.94e-4 (the step's own error)
PINNED_REL = {"modal": 1e-12, "fem": 1e-10}


@pytest.mark.parametrize("structure", ["modal", "fem"])
@pytest.mark.parametrize("lol", [0.5, 1.0, 2.0])
def test_midship_vbm_is_what_it_was(runs, structure, lol):
    got = runs[structure, lol].amplitudes["M"][MID]
    assert got == pytest.approx(PINNED_VBM[structure, lol], rel=PINNED_REL[structure], abs=0)


@pytest.mark.parametrize("lol", [0.5, 1.0, 2.0])
def test_modal_and_fe_agree(runs, lol):
    m, f = runs["modal", lol].amplitudes["M"][MID], runs["fem", lol].amplitudes["M"][MID]
    print(f"\nlambda/L {lol}: midship VBM modal/FE - 1 = {m / f - 1:+.2e}")
    assert m == pytest.approx(f, rel=0.03)


def test_rao_sweep_peaks_near_lambda_over_L_1():
    lambdas = [0.6, 0.8, 1.0, 1.2, 1.5, 2.0]
    table = rao_table(CASE, rao_sweep(CASE, ["modal", "fem"], lambdas, processes=2))
    col = f"M_nd@{0.5:.3f}"
    for s in ("modal", "fem"):
        rows = [r for r in table if r["structure"] == s]
        peak = max(rows, key=lambda r: r[col])
        assert 0.8 <= peak["lambda_over_L"] <= 1.2
        for r in rows:
            assert r[col] == pytest.approx(r[col + "_fd"], rel=0.01)
    assert {"lambda_over_L", "omega", "heave", "pitch", "M_nd@0.500", "V_nd@0.250"} <= set(table[0])


def test_failing_fmu_mid_run_keeps_results(tmp_path):
    """A deflection limit that only bites once the waves have built up."""
    from orchestrator.master import FMUError
    with pytest.raises(FMUError) as info:
        wave_run(CASE, "modal", 1.0, out_dir=tmp_path,
                 structure_parameters={"deflection_limit": 0.05})
    err = info.value
    assert err.component == "structure" and "doStep" in str(err) and err.time > 0
    assert "deflection" in str(err)
    import xarray as xr
    files = list(tmp_path.glob("*.nc"))
    assert files
    with xr.open_dataset(files[0]) as ds:
        t = ds["time"].values
        assert 0 < t[-1] <= err.time + 1e-9 and len(t) > 10
        assert np.all(np.isfinite(ds["bending_moment"].values))
        assert ds.attrs["status"].startswith("failed: ")


def test_every_scheme_converges_to_the_frequency_domain_as_dt_halves():
    from hydroelastic.studies.sweeps import convergence_table
    rows = convergence_table(CASE, "modal", 1.0, (40, 80, 160))
    print("\nscheme x dt: |VBM/VBM_fd - 1| at midship, lambda/L = 1, linear extrapolation")
    for r in rows:
        print(f"  {r['scheme']:>22} T/{r['steps_per_period']:<4d} {r['error']:.3e} "
              f"order {r['order']:.2f} iterations {r['mean_iterations']:.2f}")
    for name in ("jacobi", "gauss-seidel", "gauss-seidel-reverse", "iterative"):
        e = [r["error"] for r in rows if r["scheme"] == name]
        assert e[0] > e[1] > e[2]
        assert math.log2(e[1] / e[2]) > 1.7          # second order with extrapolation
        assert e[2] < 2e-3
    it = [r["mean_iterations"] for r in rows if r["scheme"] == "iterative"]
    assert all(1.5 < i < 10 for i in it)


@pytest.mark.parametrize("structure", ["modal", "fem"])
def test_issc_hull_runs_end_to_end_at_its_cuts(structure):
    """The real hull (coarse shipped databases), output sections at the 8 cuts."""
    from hydroelastic.studies.prepare import prepare
    case = resolve("issc_6750teu")
    cuts = [c * 65.0 for c in (0.62755, 1.03755, 1.44755, 1.90455, 2.36155, 2.77155,
                               3.18155, 3.59155)]
    for c in cuts:
        assert any(abs(x - c) < 1e-6 for x in case.x_sections)
    r = wave_run(case, structure, 1.0, prepared=prepare(case, structure, coarse=True))
    assert r.settled
    err = r.amplitudes["M"] / r.reference["M"] - 1
    print(f"\nissc_6750teu {structure} VBM at the cuts vs FD:",
          " ".join(f"{e:+.1e}" for e in err))
    assert np.all(np.abs(err) < 0.01)

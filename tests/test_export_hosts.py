"""Exports that any host runs right: the run's parameters are the FMUs' own start values.

A host that applies no parameter binding (plain ``fmpy.ssp.simulate_ssp(ssp,
stop_time, step_size)``, fmpy ignores the SSD's ParameterBindings) must run the
exported run, not the FMU's default wave: the exported FMU copies carry the
wave, amplitude, ramp and radiation model in their modelDescription start
values and in ``resources/config.json`` ``start_values``
(:func:`hydroelastic.export.bake_parameters`).  Checked through the built FMUs
with plain fmpy (no ``parameter_set``) and libcosim against the orchestrator's
Jacobi/hold run of the same system (the project's run), and the export's
default step against the accuracy the docs state for Jacobi/hold.
"""
import math
import zipfile

import numpy as np
import pytest

from hydroelastic import export as X
from orchestrator.cosim import compare

N_STEPS = 400
LOL = 0.6


@pytest.fixture(scope="module")
def build_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("hosts_build")


@pytest.fixture(scope="module")
def exported(tmp_path_factory, build_dir):
    out = tmp_path_factory.mktemp("hosts")
    return X.export_system("paper_barge", "modal", "both", out, lambda_over_L=LOL,
                           n_steps=N_STEPS, build_dir=build_dir, amplitude=0.75)


def plain_fmpy(ssp, n, h):
    """``fmpy.ssp.simulate_ssp`` as a user calls it: no parameter set, no helper."""
    from fmpy.ssp.simulation import simulate_ssp
    res = simulate_ssp(str(ssp), stop_time=n * h, step_size=h)
    # fmpy labels a row with the step's start time and holds the outputs at its end
    out = {"time": res["time"][:n] + h}
    out.update({k: np.asarray(res[k][:n], float) for k in res.dtype.names if k != "time"})
    return out


def _md(ssp, fmu_name):
    from fmpy import read_model_description
    with zipfile.ZipFile(ssp) as zf:
        names = [n for n in zf.namelist() if n.startswith("resources/") and fmu_name in n]
        assert len(names) == 1, names
        data = zf.read(names[0])
    import io
    return read_model_description(io.BytesIO(data))


def test_start_values_are_the_runs(exported):
    s = exported["system"]
    hp = s.component("hydro").parameters
    assert math.isclose(hp["wave_amplitude"], 0.75)
    md = _md(exported["ssp"], "hydro")
    starts = {v.name: v.start for v in md.modelVariables}
    for key, value in hp.items():
        assert float(starts[key]) == value, (key, starts[key], value)
    # the exported wave is lambda/L = 0.6, not the FMU's default lambda/L = 1
    from hydroelastic.case import resolve
    case = resolve("paper_barge")
    assert float(starts["wave_frequency"]) == case.wave_frequency(LOL)
    assert float(starts["wave_frequency"]) != case.wave_frequency(1.0)
    st = {v.name: v.start for v in _md(exported["ssp"], "structure").modelVariables}
    assert int(st["force_interpolation"]) == 0


def test_plain_fmpy_ssp_equals_the_projects_run(exported):
    s = exported["system"]
    h, n = s.step_size, s.n_steps
    ref = X.run_jacobi(s, n_steps=n)
    got = plain_fmpy(exported["ssp"], n, h)
    c = compare(got, ref)
    print(f"\nplain simulate_ssp vs orchestrator Jacobi/hold: max rel {c['max_rel']:.3e} "
          f"({c['signal']}), {c['not_identical']} not bit-identical")
    assert c["steps"] == n
    assert c["max_rel"] <= 1e-9, c          # measured: 0 (bit-identical)
    assert np.max(np.abs(ref["structure.M[6]"])) > 1e7   # a real response, not a quiet run


def test_unbaked_ssp_runs_the_wrong_wave(exported, tmp_path):
    """Control: the same system written without baking (what the export did before) runs
    the FMU's default wave in plain fmpy: the difference is of order one."""
    s = exported["system"]
    path = X.write_ssp(s, tmp_path)
    c = compare(plain_fmpy(path, s.n_steps, s.step_size), X.run_jacobi(s, n_steps=s.n_steps))
    print(f"\nunbaked SSP in plain fmpy: max rel {c['max_rel']:.3g}")
    assert c["max_rel"] > 0.1


def test_libcosim_runs_the_osp_folder_as_the_project(exported):
    pytest.importorskip("libcosimpy")
    s = exported["system"]
    ref = X.run_jacobi(s, n_steps=s.n_steps)
    for path in (exported["osp"], exported["ssp"]):
        c = compare(X.run_libcosim(path, n_steps=s.n_steps), ref)
        print(f"\nlibcosim {path.name}: max rel {c['max_rel']:.3e}")
        assert c["max_rel"] <= 1e-9, c


def test_radiation_model_is_baked(build_dir, tmp_path):
    w = X.export_system("paper_barge", "modal", "ssp", tmp_path, lambda_over_L=1.0,
                        n_steps=60, build_dir=build_dir, radiation_model="state_space")
    s = w["system"]
    assert s.component("hydro").parameters["radiation_model"] == 1
    starts = {v.name: v.start for v in _md(w["ssp"], "hydro").modelVariables}
    assert int(starts["radiation_model"]) == 1
    c = compare(plain_fmpy(w["ssp"], s.n_steps, s.step_size),
                X.run_jacobi(s, n_steps=s.n_steps))
    assert c["max_rel"] <= 1e-9, c
    with pytest.raises(ValueError, match="radiation_model = 'ss'; allowed"):
        X.export_system("paper_barge", "modal", "ssp", tmp_path, radiation_model="ss",
                        build_dir=build_dir)


def test_default_step_meets_the_documented_accuracy(build_dir):
    """Jacobi/hold needs dt <= T/100 (docs/fmus-in-other-simulators.md): the default."""
    from hydroelastic.case import resolve
    case = resolve("paper_barge")
    for lol in (0.5, 1.0, 2.0):
        s, _ = X.exported_system(case, "modal", lol, n_steps=1, build_dir=build_dir)
        T = 2 * math.pi / case.wave_frequency(lol)
        assert s.step_size <= T / 100 + X.STEP_QUANTUM / 2, (lol, s.step_size, T / 100)
        assert (s.scheme.kind, s.scheme.extrapolation) == ("jacobi", "hold")


def test_bake_refuses_what_is_not_a_parameter(exported, tmp_path):
    import copy
    s = copy.deepcopy(exported["system"])
    s.component("hydro").parameters["F[1]"] = 1.0
    with pytest.raises(ValueError, match=r"component hydro: 'F\[1\]' is not a parameter"):
        X.bake_parameters(s, tmp_path)
    s = copy.deepcopy(exported["system"])
    s.component("hydro").parameters["radiation_model"] = 0.5
    with pytest.raises(ValueError, match="radiation_model = 0.5: allowed an integer"):
        X.bake_parameters(s, tmp_path)


def _errors(case, lol, dt, build_dir):
    """Worst (M, V) error of an exported system's run (orchestrator Jacobi/hold, 40
    periods) against the frequency domain, each relative to its peak along the hull."""
    from hydroelastic.frequency_domain import response
    from hydroelastic.studies.runs import reference_amplitudes, run_master, steady_amplitudes
    s, p = X.exported_system(case, "modal", lol, dt=dt, build_dir=build_dir)
    omega = case.wave_frequency(lol)
    amps, _, settled = steady_amplitudes(run_master(s), case, p.basis, omega)
    ref, _ = reference_amplitudes(response(case, "modal", p.database, [omega]), case, p.basis)
    assert settled
    return [float(np.max(np.abs(amps[k] - ref[k])) / np.max(ref[k])) for k in ("M", "V")]


def test_default_export_run_is_accurate(build_dir):
    """The default export (Jacobi/hold, T/100) against the frequency domain: measured
    worst VBM / VSF along the hull 0.91 / 0.93 % (lambda/L 0.5), 0.84 / 1.05 % (2);
    T/50 (the old default): VSF 9.0 % at L/4 for lambda/L = 2."""
    from hydroelastic.case import resolve
    case = resolve("paper_barge")
    for lol in (0.5, 2.0):
        eM, eV = _errors(case, lol, None, build_dir)
        print(f"\nexport default, lambda/L {lol}: VBM {100 * eM:.2f} %, VSF {100 * eV:.2f} %")
        assert eM <= 0.015 and eV <= 0.015, (lol, eM, eV)
    T = 2 * math.pi / case.wave_frequency(2.0)
    assert _errors(case, 2.0, T / 50, build_dir)[1] > 0.05


def test_bake_arrays_reals_and_booleans(exported, tmp_path):
    """An array element (the rest of the array keeps its start), a Real and a Boolean
    parameter baked into a structure FMU: plain fmpy.simulate_fmu sees them."""
    import copy

    import fmpy
    s = copy.deepcopy(exported["system"])
    s.component("structure").parameters.update(
        {"q_start[3]": 0.01, "damping_ratio": 0.02, "hydrostatics_on_structure": False})
    fmu = str(X.bake_parameters(s, tmp_path).component("structure").fmu_path)
    starts = {v.name: v.start for v in fmpy.read_model_description(fmu).modelVariables}
    assert (starts["q_start[3]"], starts["q_start[2]"], starts["damping_ratio"],
            starts["hydrostatics_on_structure"]) == ("0.01", "0", "0.02", "false")
    r = fmpy.simulate_fmu(fmu, stop_time=0.2, step_size=0.1,
                          output=["q_start[3]", "q_start[2]", "damping_ratio", "q[3]",
                                  "hydrostatics_on_structure"])
    assert r["q_start[3]"][0] == 0.01 and r["q_start[2]"][0] == 0.0
    assert r["damping_ratio"][0] == 0.02 and not r["hydrostatics_on_structure"][0]
    assert r["q[3]"][0] == pytest.approx(0.01)


def test_plain_fmpy_fem_export_and_valid_fmus(build_dir, tmp_path):
    """The FEM export in plain fmpy, and every baked FMU valid for fmpy's validator."""
    from fmpy.validation import validate_fmu
    w = X.export_system("paper_barge", "fem", "ssp", tmp_path, lambda_over_L=LOL,
                        n_steps=150, build_dir=build_dir)
    s = w["system"]
    c = compare(plain_fmpy(w["ssp"], s.n_steps, s.step_size), X.run_jacobi(s, n_steps=s.n_steps))
    print(f"\nFEM plain simulate_ssp vs orchestrator: max rel {c['max_rel']:.3e}")
    assert c["max_rel"] <= 1e-9, c
    with zipfile.ZipFile(w["ssp"]) as zf:
        for name in (n for n in zf.namelist() if n.endswith(".fmu")):
            zf.extract(name, tmp_path / "x")
            assert validate_fmu(str(tmp_path / "x" / name)) == [], name


def test_wave_outside_the_database_is_not_exported(build_dir, tmp_path):
    """Before: written (lambda/L = 0.01, 4.6 rad/s, above the database's 2.09 rad/s)."""
    from hydroelastic.case import CaseError
    with pytest.raises(CaseError, match=r"lambda/L = 0.01 \(4.638 rad/s\) outside the database"):
        X.export_system("paper_barge", "modal", "ssp", tmp_path / "out", lambda_over_L=0.01,
                        amplitude=0.1, build_dir=build_dir)
    assert not list(tmp_path.rglob("*.ssp"))

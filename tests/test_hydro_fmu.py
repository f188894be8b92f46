"""The Hydro FMU through fmpy: radiation memory, excitation phase, irregular seas, errors."""
import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from fmu_helpers import Runner, harmonic_amplitude


def test_hydro_fmus_validate(coupled_fmus):
    for pair in coupled_fmus.values():
        assert validate_fmu(str(pair["hydro"])) == []
        assert validate_fmu(str(pair["structure"])) == []


@pytest.mark.parametrize("step_factor", [1, 2])
def test_radiation_force_of_imposed_harmonic_heave(coupled_fmus, shipped_databases,
                                                   step_factor):
    db = shipped_databases["modal"]
    omegas = db["omega"].values
    # the grid frequencies nearest the waves of lambda/L = 3, 2, 1
    from hydroelastic.case import resolve
    case = resolve("paper_barge")
    picks = [omegas[np.argmin(np.abs(omegas - case.wave_frequency(l)))] for l in (3.0, 2.0, 1.0)]
    h = step_factor * float(db["time"].values[1] - db["time"].values[0])
    A_inf = db["added_mass_inf"].transpose("influenced_dof", "radiating_dof").values
    results = {}
    for omega in picks:
        r = Runner(coupled_fmus["modal"]["hydro"], "rad",
                   {"wave_amplitude": 0.0, "wave_frequency": 0.5})
        try:
            vin, fout = r.refs("v"), r.refs("F_rad")
            n = int(round(160.0 / h))
            t = np.arange(n + 1) * h
            rec = np.empty((n + 1, len(fout)))
            rec[0] = r.get(fout)
            for k in range(n):
                # heave velocity cos(omega t), its mean over the step (zero-order hold)
                vbar = (math.sin(omega * t[k + 1]) - math.sin(omega * t[k])) / (omega * h)
                v = np.zeros(len(vin))
                v[0] = vbar
                r.fmu.setReal(vin, list(v))
                r.step(h)
                rec[k + 1] = r.get(fout)
        finally:
            r.close()
        sel = db.sel(omega=omega)
        A = sel["added_mass"].transpose("influenced_dof", "radiating_dof").values[:, 0]
        B = sel["radiation_damping"].transpose("influenced_dof", "radiating_dof").values[:, 0]
        # v = Re{e^{-i w t}}, a = -i w v: F = -(A - A_inf) a - B v
        expected = 1j * omega * (A - A_inf[:, 0]) - B
        got = []
        for i in (0, 2):          # heave and the first (symmetric) elastic mode
            amp, ph = harmonic_amplitude(t, rec[:, i], omega,
                                         t_from=t[-1] - 4 * 2 * math.pi / omega)
            got.append(amp * np.exp(-1j * ph))   # y = amp cos(w t + ph) <-> amp e^{-i ph}
        results[omega] = (np.array(got), expected[[0, 2]])
    # error of each entry against its largest force over the three frequencies (as the
    # Ogilvie check of the database does: entries pass through zero with frequency)
    scale = np.max([np.abs(e) for _, e in results.values()], axis=0)
    for omega, (got, exp) in results.items():
        err = np.abs(got - exp) / scale
        print(f"\nomega {omega:.3f} rad/s, dt {h:.3f} s: heave {err[0]:.2e}, elastic_1 {err[1]:.2e}")
        assert np.all(err < 0.01), (omega, err)


def _regular(coupled_fmus, lol, paper_case, steps=4000, h=0.05):
    omega = paper_case.wave_frequency(lol)
    r = Runner(coupled_fmus["modal"]["hydro"], "wave",
               {"wave_frequency": omega, "wave_amplitude": 1.5, "ramp_time": 10.0})
    try:
        refs = r.refs("F_exc") + [r.vr["eta"]]
        rec = np.empty((steps + 1, len(refs)))
        rec[0] = r.get(refs)
        for k in range(steps):
            r.step(h)
            rec[k + 1] = r.get(refs)
    finally:
        r.close()
    return omega, np.arange(steps + 1) * h, rec


def test_excitation_matches_database_and_phase_against_eta(coupled_fmus, shipped_databases,
                                                           paper_case):
    db = shipped_databases["modal"]
    omega, t, rec = _regular(coupled_fmus, 1.0, paper_case)
    from hydroelastic.frequency_domain import interpolate_excitation
    X = interpolate_excitation(db, omega, math.pi)
    sel = t >= t[-1] - 2 * math.pi / omega
    for i in (0, 1, 2):
        expected = np.real(1.5 * X[i] * np.exp(-1j * omega * t[sel]))
        scale = np.max(np.abs(expected))
        assert np.max(np.abs(rec[sel, i] - expected)) < 1e-3 * scale
    # phase of F_exc relative to eta, read from the two time series
    _, ph_eta = harmonic_amplitude(t[sel], rec[sel, -1], omega)
    _, ph_f = harmonic_amplitude(t[sel], rec[sel, 0], omega)
    measured = math.degrees(np.angle(np.exp(1j * (ph_f - ph_eta))))
    # y = a cos(w t + ph) <-> complex amplitude a e^{-i ph} in exp(-i w t): phase(X) = -ph
    expected_phase = -math.degrees(np.angle(X[0]))
    assert abs(measured - expected_phase) < 1.0


def test_heave_excitation_phase_at_long_waves(coupled_fmus, shipped_databases, paper_case):
    """lambda/L = 3: Froude-Krylov heave in phase with eta, the total about 11 deg off."""
    db = shipped_databases["modal"]
    omega = paper_case.wave_frequency(3.0)
    om = db["omega"].values
    fk = db["Froude_Krylov_force"].isel(wave_direction=0).transpose("omega", "influenced_dof")
    fk = np.interp(omega, om, fk.values[:, 0].real) + 1j * np.interp(omega, om,
                                                                      fk.values[:, 0].imag)
    assert abs(math.degrees(np.angle(fk))) < 1.0
    _, t, rec = _regular(coupled_fmus, 3.0, paper_case, steps=3000, h=0.1)
    sel = t >= t[-1] - 2 * 2 * math.pi / omega
    _, ph_eta = harmonic_amplitude(t[sel], rec[sel, -1], omega)
    _, ph_f = harmonic_amplitude(t[sel], rec[sel, 0], omega)
    lag = abs(math.degrees(np.angle(np.exp(1j * (ph_f - ph_eta)))))
    print(f"\nheave excitation vs eta at lambda/L = 3: {lag:.2f} deg")
    assert 8.0 < lag < 14.0


def _irregular(coupled_fmus, seed, hours=3.0, h=1.0, kind=1, run_hours=None):
    r = Runner(coupled_fmus["modal"]["hydro"], f"irr{seed}",
               {"wave_kind": kind, "Hs": 4.0, "Tp": 10.0, "gamma": 3.3, "seed": seed,
                "wave_duration": hours * 3600, "ramp_time": 0.0})
    try:
        n = int((run_hours or hours) * 3600 / h)
        eta = np.empty(n)
        ref = [r.vr["eta"]]
        for k in range(n):
            r.step(h)
            eta[k] = r.get(ref)[0]
    finally:
        r.close()
    return eta


def test_irregular_sea_statistics_and_seeds(coupled_fmus):
    from scipy.signal import welch
    eta = _irregular(coupled_fmus, seed=7)
    hs = 4 * np.std(eta)
    assert hs == pytest.approx(4.0, rel=0.03)
    f, S = welch(eta, fs=1.0, nperseg=256)
    df = f[1] - f[0]
    assert abs(f[np.argmax(S)] - 1 / 10.0) <= df
    again = _irregular(coupled_fmus, seed=7, run_hours=0.2)
    assert np.array_equal(again, eta[: again.size])
    other = _irregular(coupled_fmus, seed=8, run_hours=0.2)
    assert not np.allclose(other, again)


@pytest.mark.parametrize("param,value,words", [
    ("wave_frequency", 9.0, "outside the database range"),
    ("memory_time", 1.0e4, "exceeds the IRF length"),
    ("wave_kind", 7, "wave_kind = 7"),
    ("froude_krylov_every", 4, "applies to the nonlinear loads only"),
])
def test_hydro_bad_parameters(coupled_fmus, param, value, words):
    from fmpy.fmi1 import FMICallException
    messages = []
    with pytest.raises(FMICallException, match="ExitInitializationMode"):
        Runner(coupled_fmus["modal"]["hydro"], "bad", {param: value}, messages=messages)
    assert any(words in m for m in messages), messages


def test_basis_mismatch_is_refused(paper_case, shipped_databases, coupled_fmus, tmp_path):
    from hydroelastic.build import build_structure_fmu
    from hydroelastic.coupling import coupled_system
    with pytest.raises(ValueError, match="does not match"):
        build_structure_fmu(paper_case, "modal", tmp_path, "modal", shipped_databases["stations"])
    with pytest.raises(ValueError, match="different bases"):
        coupled_system(coupled_fmus["modal"]["structure"], coupled_fmus["fem"]["hydro"],
                       step_size=0.1, stop_time=1.0)

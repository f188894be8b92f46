"""Design loads, the long versions of tests/test_loads*.py (minutes, not seconds).

    python benchmarks/design_loads.py [--seeds 20] [--duration 1800] [--structures modal,fem]
                                      [--out benchmarks/design_loads.json]

1. Short term, paper_barge, JONSWAP Hs 4 m Tp 12 s, head seas, n seeds x T s per structure
   (FE with state-space radiation): the mean time-domain std of the midship VBM against
   sqrt(m0), with the standard error of that mean (the seed spread) and the Gaussian-
   process one; the largest deviation of a record's std from the frequency-domain
   response to its own wave components; Kolmogorov-Smirnov of the pooled cycle maxima
   against Rayleigh(sqrt(m0)); the mean Weibull-fit MPM against the Rayleigh MPM; the
   mean record maximum against the Gumbel mean of nu0 T Rayleigh maxima.
2. Rainflow of a synthetic narrow-band Gaussian process against the narrow-band closed
   form, and Dirlik against range counting / narrow band, 8 records of 2^22 samples.
3. Long term: the 1e-8 midship VBM of the built-in cases over the shipped stand-in
   scatter diagram (head seas) beside the IACS UR S11 wave moment of the same L, B, Cb.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

STATE = dict(Hs=4.0, Tp=12.0, heading_deg=180.0, gamma=3.3, spectrum="jonswap", seed=100)


def short_term_study(structure: str, seeds: int, duration: float) -> dict:
    from scipy import stats

    from hydroelastic.case import resolve
    from hydroelastic.loads import short_term as st
    from hydroelastic.loads import spectral
    from hydroelastic.studies import sea_states
    from hydroelastic.studies.prepare import prepare
    case = resolve("paper_barge")
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        recs = sea_states.sea_states(case, [dict(STATE, duration_s=duration, name=structure,
                                                 n_seeds=seeds)], structure=structure,
                                     processes=2, out_dir=tmp, figures=False,
                                     radiation="state-space" if structure == "fem"
                                     else "convolution")
    wall = time.perf_counter() - t0
    j = case.midship_section
    x = case.x_sections[j]
    rows = [next(r for r in rec["short_term"] if r["quantity"] == "M" and r["x_section"] == x)
            for rec in recs]
    tr = spectral.transfer_functions(case, structure, prepare(case, structure).database,
                                     omega_range=spectral.component_range(STATE["Tp"]))
    fd, fd_se1, mpm_r = rows[0]["fd_std"], rows[0]["fd_std_se_gauss"], rows[0]["fd_mpm_rayleigh"]
    td = np.array([r["td_std"] for r in rows])
    own = []
    peaks, maxima = [], []
    for rec in recs:
        sel = rec["time"] >= rec["t_stats_start"]
        wave = spectral.wave_components(rec, rec["wave_duration"], 0.0)
        syn = spectral.synthesize(tr, wave, rec["time"][sel], "M", [j])[:, 0]
        y = rec["M_all"][sel, j]
        own.append(float(np.std(y) / np.std(syn) - 1))
        peaks.append(st.cycle_peaks(y))
        maxima.append(float(y.max()))
    P = np.concatenate(peaks)
    mpm = np.array([r["td_mpm_weibull_pos"] for r in rows])
    n_cyc = rows[0]["fd_upcrossing_rate_hz"] * rows[0]["duration_stats_s"]
    g = st.gumbel_max_moments(fd, n_cyc)
    n = len(rows)
    return dict(structure=structure, seeds=n, duration_s=duration, wall_s=round(wall, 1),
                fd_std=fd, td_std_mean=float(td.mean()), td_over_fd=float(td.mean() / fd),
                se_seeds=float(td.std(ddof=1) / math.sqrt(n) / fd),
                se_gaussian=float(fd_se1 / math.sqrt(n) / fd),
                own_waves_max_abs_deviation=float(np.max(np.abs(own))),
                ks_p_rayleigh=float(stats.kstest(P, "rayleigh", args=(0, fd)).pvalue),
                n_peaks=int(P.size), weibull_shape_pooled=st.weibull_fit(P)[0],
                mpm_weibull_over_rayleigh=float(mpm.mean() / mpm_r),
                mpm_se=float(mpm.std(ddof=1) / math.sqrt(n) / mpm_r),
                max_over_gumbel_mean=float(np.mean(maxima) / g["mean"]),
                max_se=float(np.std(maxima, ddof=1) / math.sqrt(n) / g["mean"]))


def rainflow_study(records: int = 8) -> dict:
    sys.path.insert(0, str(ROOT / "tests"))
    from test_loads_units import OM, band, gaussian_process

    from hydroelastic.loads import fatigue, spectral
    curve = fatigue.parse_curve("D-air")
    out = {}
    for label, S in (("narrow", band(OM, 1.0, 0.05, 40.0)),
                     ("bimodal", band(OM, 0.6, 0.06, 30.0) + band(OM, 2.4, 0.03, 12.0))):
        m = spectral.moments(OM, S)
        dt, n = 0.2, 2 ** 22
        d = fatigue.spectral_damage(m, n * dt, curve)
        rf = np.array([fatigue.rainflow_damage(gaussian_process(OM, S, dt, n, s), curve)
                       for s in range(records)])
        out[label] = dict(alpha2=float(spectral.statistics(m)["alpha2"]),
                          rainflow_over_nb=float(rf.mean() / d["narrow_band"]),
                          rainflow_se=float(rf.std(ddof=1) / math.sqrt(records) / d["narrow_band"]),
                          dirlik_over_nb=d["dirlik"] / d["narrow_band"],
                          range_counting_over_nb=d["range_counting"] / d["narrow_band"],
                          dirlik_over_rainflow=float(d["dirlik"] / rf.mean()))
    return out


def long_term_study() -> list:
    from hydroelastic.case import builtin_cases, resolve
    from hydroelastic.hydrodynamics.database import load_database
    from hydroelastic.loads import long_term, scatter, spectral
    cells = scatter.read_diagram("standin-nns")
    out = []
    for name in builtin_cases():
        try:                              # the shipped (or cached) database only: no BEM
            case = resolve(name)
            try:
                db = load_database(case, "modal", build=False, progress=False)
            except Exception:
                db = load_database(case, "modal", build=False, progress=False, coarse=True)
        except Exception as err:          # a case whose database is not available here
            out.append(dict(case=name, error=f"{type(err).__name__}: "
                                             f"{str(err).split(' (key')[0]}"))
            continue
        tr = spectral.transfer_functions(case, "modal", db)
        lt, mom = long_term.spectral_long_term(tr, cells, "M", case.midship_section)
        cb = long_term.block_coefficient(case)
        s11 = long_term.ur_s11(case.length, case.breadth, cb)
        v8 = lt.value(1e-8)
        out.append(dict(case=name, L=case.length, B=case.breadth, Cb=cb, value_1e8=v8,
                        ur_s11_hog=s11["hog"], ur_s11_sag=s11["sag"],
                        ratio_to_hog=v8 / s11["hog"], ratio_to_sag=v8 / s11["sag"],
                        value_25y=lt.return_value(25.0)))
    return out


def _print_short(r):
    print(f"{r['structure']:>5}: {r['seeds']} x {r['duration_s']:g} s: TD/FD std "
          f"{r['td_over_fd']:.4f} +- {r['se_seeds']:.4f} (Gaussian SE {r['se_gaussian']:.4f});"
          f" own waves max |dev| {r['own_waves_max_abs_deviation']:.2e}; KS p "
          f"{r['ks_p_rayleigh']:.3f} ({r['n_peaks']} peaks, Weibull k "
          f"{r['weibull_shape_pooled']:.3f}); MPM Weibull/Rayleigh "
          f"{r['mpm_weibull_over_rayleigh']:.4f} +- {r['mpm_se']:.4f}; max/Gumbel mean "
          f"{r['max_over_gumbel_mean']:.4f} +- {r['max_se']:.4f}; {r['wall_s']} s", flush=True)


def _print_rest(res):
    for k, r in res.get("rainflow", {}).items():
        print(f"rainflow {k} (alpha2 {r['alpha2']:.4f}): RF/NB {r['rainflow_over_nb']:.4f} +- "
              f"{r['rainflow_se']:.4f}, Dirlik/NB {r['dirlik_over_nb']:.4f}, RC/NB "
              f"{r['range_counting_over_nb']:.4f}, Dirlik/RF {r['dirlik_over_rainflow']:.4f}",
              flush=True)
    for r in res.get("long_term", []):
        if "error" in r:
            print(f"long term {r['case']}: not run ({r['error'][:160]})", flush=True)
            continue
        print(f"long term {r['case']} (L {r['L']:g} B {r['B']:g} Cb {r['Cb']:.3f}): 1e-8 midship"
              f" VBM {r['value_1e8']:.4e} N.m; UR S11 hog {r['ur_s11_hog']:.4e} sag "
              f"{r['ur_s11_sag']:.4e} (ratios {r['ratio_to_hog']:.2f}, {r['ratio_to_sag']:.2f})",
              flush=True)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--duration", type=float, default=1800.0)
    p.add_argument("--structures", default="modal,fem")
    p.add_argument("--rainflow-records", type=int, default=8)
    p.add_argument("--parts", default="long_term,rainflow,short_term")
    p.add_argument("--out", default=str(ROOT / "benchmarks" / "design_loads.json"))
    a = p.parse_args(argv)
    res = {}
    save = lambda: Path(a.out).write_text(json.dumps(res, indent=1, default=float) + "\n")
    parts = a.parts.split(",")
    if "long_term" in parts:
        res["long_term"] = long_term_study()
        _print_rest(dict(long_term=res["long_term"]))
        save()
    if "rainflow" in parts:
        res["rainflow"] = rainflow_study(a.rainflow_records)
        _print_rest(dict(rainflow=res["rainflow"]))
        save()
    if "short_term" in parts:
        res["short_term"] = []
        for s in a.structures.split(","):
            res["short_term"].append(short_term_study(s, a.seeds, a.duration))
            _print_short(res["short_term"][-1])
            save()
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

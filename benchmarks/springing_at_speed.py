"""issc_6750teu at speed: the wet 2-node springing (issue 25 section 4; docs/forward-speed.md,
"issc_6750teu at speed").

    python benchmarks/springing_at_speed.py [--speeds 0,0.05,0.2] [--out benchmarks/springing_at_speed.json]
                                            [--figure docs/figures/issc_6750teu_springing_vbm.png]

Case ``issc_6750teu_springing`` (the issc_6750teu hull with a full-scale girder, EI 3e13 N m2,
at Fn 0.2). The databases of the speeds come from the cache (``$HYDROELASTIC_CACHE``) and
are solved when missing (about 17 min each on two loaded cores: 5598 panels, 17
frequencies). For each speed:

1. the database's cost (its BEM solve time) and its time-domain model's Ogilvie errors;
2. the frequency-domain midship VBM per m of wave amplitude against the encounter
   frequency: its springing peak (omega_e, the wave's omega and lambda/L, |M| / A) beside
   the wet 2-node frequency and the wave-frequency peak;
3. short term: sqrt(m0) of the midship VBM and its wave-frequency (omega_e <= 0.75 x the
   wet 2-node frequency) and high-frequency parts for sea states whose components the
   database holds at that speed (Tp long enough: at Fn 0.2 the waves above 1.16 rad/s are
   met above the database's 2.6 rad/s);
4. fatigue over the shipped stand-in diagram (head seas, Z = 30 m3, D-air, 25 years):
   the ``fatigue`` command's midship Dirlik damage with and without the high-frequency
   part (``--partial-spectra``: the energy met above the database is left out, so the
   springing share is a lower bound), at each speed and with the case's speed per Hs
   (Fn 0.2 below Hs 4 m, Fn 0.05 from 4 m on).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CASE = "issc_6750teu_springing"
#: sea states of the short term per Froude number (Hs m, Tp s): their components [0.5, 3]
#: omega_p met inside the database (0.2-2.6 rad/s of encounter) at that speed
STATES = {0.0: [(3.0, 16.5), (6.0, 17.0), (6.0, 11.0), (3.0, 8.0)],
          0.05: [(3.0, 11.0), (6.0, 12.0)],
          0.2: [(3.0, 16.5), (6.0, 17.0), (9.0, 18.0)]}


def speed_study(fn: float) -> dict:
    from hydroelastic.case import resolve
    from hydroelastic.hydrodynamics.database import load_database
    from hydroelastic.loads import spectral
    from hydroelastic.loads.short_term import SPLIT_FRACTION
    from hydroelastic.operation import with_speed
    case = with_speed(resolve(CASE), fn)
    db = load_database(case, "modal", progress=False)
    tr = spectral.transfer_functions(case, "modal", db, math.pi)
    j = case.midship_section
    om, H = tr.omega, np.abs(tr.H["M"][:, j])
    ome = tr.encounter(om)
    inside = om <= tr.wave_top() + 1e-12
    w2 = tr.two_node_omega
    near = inside & (np.abs(ome - w2) < 0.3)
    out = dict(froude_number=fn, forward_speed_m_s=case.forward_speed,
               speed_kn=case.forward_speed / (1852 / 3600), two_node_wet=w2,
               bem_solve_s=float(db.attrs.get("solve_time_s", math.nan)),
               ogilvie_error_added_mass=float(db.attrs.get("ogilvie_error_added_mass", math.nan)),
               ogilvie_error_damping=float(db.attrs.get("ogilvie_error_damping", math.nan)),
               wave_top=float(tr.wave_top()), curve=(ome[inside].tolist(), H[inside].tolist()))
    if near.any():
        k = int(np.flatnonzero(near)[np.argmax(H[near])])
        out["springing_peak"] = dict(omega_e=float(ome[k]), omega=float(om[k]),
                                     lambda_over_L=2 * math.pi * case.g / om[k] ** 2 / case.length,
                                     M_over_A=float(H[k]))
    wf = inside & (ome < 0.6 * w2)
    k = int(np.flatnonzero(wf)[np.argmax(H[wf])])
    out["wave_peak"] = dict(omega_e=float(ome[k]), omega=float(om[k]), M_over_A=float(H[k]))
    split = SPLIT_FRACTION * w2
    rows = []
    for hs, tp in STATES.get(fn, []):
        st = dict(Hs=hs, Tp=tp, spectrum="jonswap", gamma=3.3)
        lo, hi = spectral.component_range(tp)
        if hi > tr.wave_top() * (1 + 1e-9):
            continue                         # components met above the database
        sp = spectral.state_spectra(tr, st, 10800.0, split)
        held = float(np.trapezoid(sp.S_wave, sp.omega))      # S_e d omega_e = S d omega
        s, w_, h_ = (float(sp.stats["M"]["std"][j]), float(sp.wf["M"]["std"][j]),
                     float(sp.hf["M"]["std"][j]))
        rows.append(dict(Hs=hs, Tp=tp, std=s, std_wf=w_, std_hf=h_, hf_over_wf=h_ / w_,
                         hf_variance_share=h_ ** 2 / s ** 2,
                         wave_energy_fraction=held / (hs ** 2 / 16),
                         nu0_hz=float(sp.stats["M"]["nu0"][j])))
    out["short_term"] = rows
    return out


def fatigue_study(fn: float | None, extra=()) -> dict:
    """The ``fatigue`` command over the stand-in diagram at Fn ``fn`` (None: the case's)."""
    from hydroelastic.cli import main
    from hydroelastic.results import read_csv_rows
    from hydroelastic.case import resolve
    with tempfile.TemporaryDirectory() as tmp:
        argv = ["fatigue", "--case", CASE, "--scatter", "standin-nns", "--section-modulus",
                "30", "--partial-spectra", "--no-figures", "--out", tmp, *extra]
        if fn is not None:
            argv += ["--froude-number", str(fn)]
        assert main(argv) == 0
        from hydroelastic.studies.journal import Journal
        j = resolve(CASE).midship_section
        r = list(read_csv_rows(Path(tmp) / "fatigue_life.csv"))[j]
        cells = [c for c in read_csv_rows(Path(tmp) / "fatigue_cells.csv")
                 if int(c["section"]) == j]
        frac = np.array([row["fraction"] for row in
                         Journal(Path(tmp) / "fatigue.jsonl", resume=True).done.values()])
        p = np.array([float(c["p"]) for c in cells])
        speeds = sorted({round(float(c.get("speed_kn", 0) or 0), 3) for c in cells})
    d, d_wf = float(r["damage_dirlik"]), float(r["damage_dirlik_wf"])
    return dict(froude_number=fn, damage_dirlik=d, damage_dirlik_wf=d_wf,
                springing_share=1 - d_wf / d, life_years=float(r["life_dirlik_years"]),
                wave_energy_held=float(np.sum(p * frac)),
                probability_below_90_percent=float(p[frac < 0.9].sum()), speeds_kn=speeds)


def rao_points(path) -> tuple:
    """(omega_e, |M| / A) at midship of a ``rao.csv`` (M_nd = |M| / (rho g B L^2 A))."""
    from hydroelastic.case import resolve
    from hydroelastic.results import read_csv_rows
    case = resolve(CASE)
    col = f"M_nd@{case.x_sections[case.midship_section] / case.length:.3f}"
    scale = case.rho * case.g * case.breadth * case.length ** 2
    rows = list(read_csv_rows(path))
    return ([float(r["omega_e"]) for r in rows], [float(r[col]) * scale for r in rows])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--speeds", default="0,0.05,0.2")
    p.add_argument("--out", default=str(ROOT / "benchmarks" / "springing_at_speed.json"))
    p.add_argument("--figure", default=str(ROOT / "docs" / "figures" /
                                           "issc_6750teu_springing_vbm.png"))
    p.add_argument("--rao", action="append", default=[], metavar="FN=RAO_CSV",
                   help="co-simulation points of a rao.csv of the case at Fn FN")
    args = p.parse_args(argv)
    speeds = [float(x) for x in args.speeds.split(",")]
    res = {fn: speed_study(fn) for fn in speeds}
    fat = [fatigue_study(fn) for fn in speeds] + [dict(fatigue_study(None), speed_per_hs=True)]
    from hydroelastic.plots.paper import springing_figure
    w2 = res[max(speeds)]["two_node_wet"]
    points = {}
    for item in args.rao:               # Fn=path of a rao.csv of the case at that speed
        fn, path = item.split("=", 1)
        points[float(fn)] = rao_points(path)
    springing_figure({fn: r["curve"] for fn, r in res.items()}, w2, args.figure,
                     f"{CASE}: midship VBM in head seas", points)
    for r in res.values():
        r.pop("curve")
    Path(args.out).write_text(json.dumps(dict(speeds=list(res.values()), fatigue=fat),
                                         indent=1) + "\n")
    print(json.dumps(dict(speeds=list(res.values()), fatigue=fat), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

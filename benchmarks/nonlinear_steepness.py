"""ISSC 6750 TEU in regular head waves of its length, weakly nonlinear Froude-Krylov and
hydrostatic loads (docs/nonlinear-loads.md): the midship VBM against the wave steepness.

    python benchmarks/nonlinear_steepness.py [--steepness 0.01,0.02,0.03,0.04,0.05]
        [--periods 20] [--out results/nonlinear-steepness] [--png PATH] [--replot JSON]

The long version of tests/test_nonlinear_fk.py::
test_issc_sagging_exceeds_hogging_more_at_5_than_at_2_percent_steepness (the same run
settings: modal structure, the shipped coarse database, lambda = L, 20 periods, the
default step T/50 and scheme, started from the still-water equilibrium).  Per steepness
H / lambda (A = H / 2 = steepness lambda / 2) it prints the wave amplitude, the wave-
induced sagging and hogging peaks of the midship VBM (sag = max M - M_still_water, hog =
M_still_water - min M over the last 4 periods, sagging positive), their ratio, the first
harmonic and the linear frequency-domain response to the same A, in N m and over
rho g A L^2 B (docs/conventions.md section 6, ``Case.scales``); writes them to
``steepness.csv`` and ``steepness.json`` in ``--out`` and the figure ``--png`` (default
``<out>/issc_6750teu_nonlinear_steepness.png``): sag and hog / (rho g A L^2 B) against the
steepness, the first harmonic beside them and the linear one as a line (``--replot
<out>/steepness.json`` redraws it without running).
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

COLUMNS = ("steepness", "A", "still_water", "sag", "hog", "sag_over_hog", "h1", "linear",
           "mean", "sag_nd", "hog_nd", "h1_nd", "linear_nd", "wall_s")


def run(steepnesses, periods: int) -> list[dict]:
    from hydroelastic.case import resolve
    from hydroelastic.studies.prepare import prepare
    from hydroelastic.studies.runs import wave_run, with_froude_krylov
    issc = with_froude_krylov(resolve("issc_6750teu"), "nonlinear")
    j = issc.midship_section
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        p = prepare(issc, "modal", tmp, coarse=True)
        for s in steepnesses:
            t0 = time.perf_counter()
            r = wave_run(issc, "modal", 1.0, prepared=p, steepness=s, periods=periods)
            h = r.harmonics[2 + j]
            A = h["wave_amplitude"]
            scale = issc.scales(A)["M"]            # (the harmonics' own, for the linear VBM)
            lin = float(r.reference["M"][j])
            rows.append(dict(steepness=s, A=A, still_water=h["still_water"], sag=h["sag"],
                             hog=h["hog"], sag_over_hog=h["sag"] / h["hog"], h1=h["h1"],
                             linear=lin, mean=h["mean"], sag_nd=h["sag_nd"],
                             hog_nd=h["hog_nd"], h1_nd=h["h1_nd"],
                             linear_nd=lin / scale, wall_s=time.perf_counter() - t0))
            print(_line(rows[-1]), flush=True)
    return rows


def _line(r: dict) -> str:
    return (f"{r['steepness']:9.3f} {r['A']:7.3f} {r['sag']:11.4e} {r['hog']:11.4e} "
            f"{r['sag_over_hog']:8.3f} {r['h1']:11.4e} {r['linear']:11.4e}   "
            f"{r['sag_nd']:.4f} {r['hog_nd']:.4f} {r['h1_nd']:.4f} {r['linear_nd']:.4f}"
            f"  ({r['wall_s']:.0f} s)")


def figure(rows, path) -> Path:
    from hydroelastic.plots.common import BOX, plt, save
    s = [100 * r["steepness"] for r in rows]
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(s, [r["sag_nd"] for r in rows], "o-", color="tab:red", label="sag (wave-induced)")
    ax.plot(s, [r["hog_nd"] for r in rows], "s-", color="tab:blue", label="hog (wave-induced)")
    ax.plot(s, [r["h1_nd"] for r in rows], "^:", color="0.35", label="first harmonic")
    ax.axhline(rows[0]["linear_nd"], color="k", lw=1.0,
               label="linear (frequency domain), first harmonic")
    ax.set_xlabel("steepness H / lambda (%)")
    ax.set_ylabel("midship VBM / (rho g A L^2 B)")
    ax.set_title("issc_6750teu, lambda = L, head seas, weakly nonlinear Froude-Krylov\n"
                 "(modal, coarse database)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    ax.text(0.64, 0.04, "sag / hog\n" + "\n".join(
        f"{100 * r['steepness']:g} %: {r['sag_over_hog']:.3f}" for r in rows),
        transform=ax.transAxes, ha="left", va="bottom", fontsize=7.5, bbox=BOX)
    fig.tight_layout()
    return save(fig, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steepness", default="0.01,0.02,0.03,0.04,0.05",
                    help="comma-separated H / lambda values")
    ap.add_argument("--periods", type=int, default=20)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "nonlinear-steepness")
    ap.add_argument("--png", type=Path, default=None)
    ap.add_argument("--replot", type=Path, default=None,
                    help="draw the figure from a steepness.json of an earlier run, no run")
    a = ap.parse_args(argv)
    if a.replot is not None:
        rows = json.loads(a.replot.read_text())["rows"]
        print(figure(rows, a.png or a.replot.with_name("issc_6750teu_nonlinear_steepness.png")))
        return 0
    steep = [float(v) for v in a.steepness.split(",") if v.strip()]
    print(f"ISSC 6750 TEU, midship VBM (N m; _nd: over rho g A L^2 B), lambda = L, "
          f"{a.periods} periods; load {os.getloadavg()[0]:.1f}, {time.strftime('%Y-%m-%d')}")
    print("H/lambda   A (m)         sag         hog  sag/hog          h1      linear   "
          "sag_nd hog_nd h1_nd  lin_nd")
    t0 = time.perf_counter()
    rows = run(steep, a.periods)
    a.out.mkdir(parents=True, exist_ok=True)
    with open(a.out / "steepness.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    info = dict(date=time.strftime("%Y-%m-%d %H:%M"), load_end=os.getloadavg(),
                wall_s=time.perf_counter() - t0, periods=a.periods, rows=rows)
    (a.out / "steepness.json").write_text(json.dumps(info, indent=1))
    png = figure(rows, a.png or a.out / "issc_6750teu_nonlinear_steepness.png")
    print(f"wall {info['wall_s']:.0f} s, load at the end {info['load_end'][0]:.1f}; "
          f"wrote {a.out / 'steepness.csv'}, {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""A sea state: ten minutes of a JONSWAP sea (Hs 3 m, Tp 10 s, head seas) on the paper's
barge, and the midship bending moment's statistics.

Usage: python examples/sea_state.py [OUT_FOLDER]
"""
import sys
from pathlib import Path

from hydroelastic.studies.sea_states import sea_states

out = Path(sys.argv[1] if len(sys.argv) > 1 else "results/sea_state")
rows = sea_states("paper_barge", [dict(Hs=3.0, Tp=10.0, heading_deg=180.0, duration_s=600.0,
                                       gamma=3.3, spectrum="jonswap", seed=1, name="hs3_tp10")],
                  structure="modal", processes=1, out_dir=out)
r = rows[0]
print(f"{r['name']}: midship VBM std {r['std_M']:.4e} N m, max {r['max_M']:.4e} N m, "
      f"min {r['min_M']:.4e} N m over {r['n_samples']} samples; files in {out}/")

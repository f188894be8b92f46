"""Your own ship: a case file with a mass table, its modes, a BEM database, the FMUs and a
run.  The hull here is a box (the parametric barge, meshed by the toolkit); for a real hull
give `[hull] mesh = "my_hull.hst"` and its `x_aft`, `x_fore` (see docs/cases.md).

Usage: python examples/own_ship.py [OUT_FOLDER]
"""
import sys
from pathlib import Path

import hydroelastic
from hydroelastic.build import build_all

out = Path(sys.argv[1] if len(sys.argv) > 1 else "results/own_ship")
out.mkdir(parents=True, exist_ok=True)
case_file = out / "small_barge.toml"
case_file.write_text('''
name = "small_barge"
description = "A 120 m box barge with a heavier midbody (mass table), for the example"

[hull]
length = 120.0
breadth = 20.0
draft = 3.0

[mass]
kind = "table"
x = [0.0, 40.0, 80.0, 120.0]
per_length = [55000.0, 67500.0, 67500.0, 55000.0]
balance_to_displacement = true

[stiffness]
EI = 2.0e12

[structure]
n_elastic_modes = 4
n_elements = 20

[hydro]
omega_min = 0.3
omega_max = 2.0
n_omega = 8
panel_size = 6.0
memory_time = 40.0
irf_dt = 0.1

[waves]
lambda_over_L = [0.8, 1.5, 3]
''')
case = hydroelastic.load_case(case_file)
print(f"case {case.name}: L = {case.length} m, {case.n_elastic_modes} elastic modes")
fmus = build_all(case, out / "fmus", structures=("modal",))       # BEM database + FMUs
print("FMUs:", ", ".join(p.name for p in fmus.values()))
run = hydroelastic.run(case, "modal", lambda_over_L=1.0, out_dir=out)
mid = case.midship_section
print(f"midship VBM {run.amplitudes['M'][mid]:.4e} N m (FD {run.reference['M'][mid]:.4e})")

"""Panel convergence of vlfs_plate: heave damping at 1.0 rad/s and the deflection |w(x)|
at lambda/L = 0.2 (docs/hydro.md, "Thin and very flexible structures").

The modal basis of the case, the case's mesh plan (graded edges, 2 x 2 quadrature, no
lid) at the given panel size, Capytaine solves at the two frequencies only, and the
frequency-domain response of the modal structure with those coefficients (the
structure carries M, the BEM A(omega) and B(omega) are passed whole).  |w| does not
depend on the phase reference, so the excitation is used as Capytaine returns it.

    python benchmarks/vlfs_panel_convergence.py 3.75 2.5 1.875 [--out DIR]

One JSON per panel size in DIR (default results/vlfs_panel_convergence) and a table.
"""
import argparse
import json
import math
import time
from pathlib import Path

import numpy as np


def solve(case, panel_size: float) -> dict:
    import capytaine as cpt
    from capytaine.bem.airy_waves import froude_krylov_force
    from hydroelastic.hydrodynamics.bem import generalised_dofs
    from hydroelastic.hydrodynamics.mesh import hull_mesh
    from hydroelastic.structure import basis_from_case, structure_from_case
    t0 = time.time()
    basis = basis_from_case(case, "modal")
    hull = hull_mesh(case, panel_size=panel_size)
    body = hull.body(generalised_dofs(basis, hull.mesh))
    solver = cpt.BEMSolver()
    kw = dict(rho=case.rho, g=case.g, water_depth=case.depth)     # rho, g to every problem
    heave = solver.solve(cpt.RadiationProblem(body=body, radiating_dof="heave", omega=1.0,
                                              **kw), keep_details=False)
    omega = case.wave_frequency(0.2)
    names = list(body.dofs)
    rad = [solver.solve(cpt.RadiationProblem(body=body, radiating_dof=d, omega=omega, **kw),
                        keep_details=False) for d in names]
    A = np.array([[r.added_mass[i] for r in rad] for i in names])
    B = np.array([[r.radiation_dampings[i] for r in rad] for i in names])
    dif = solver.solve(cpt.DiffractionProblem(body=body, wave_direction=math.pi, omega=omega,
                                              **kw), keep_details=False)
    fk = froude_krylov_force(dif.problem)
    X = np.array([dif.forces[i] + fk[i] for i in names])
    model = structure_from_case(case, "modal", "modal")
    r = model.frequency_response(omega, case.wave_amplitude * X, added_mass=A, damping=B)
    x = np.linspace(0.0, case.length, 61)
    return dict(panel_size=panel_size, panels=int(hull.nb_faces),
                B_heave_1=float(heave.radiation_dampings["heave"]),
                w_abs=np.abs(basis(x).T @ r["w"]).tolist(), seconds=time.time() - t0)


def main(argv=None) -> int:
    from hydroelastic.case import resolve
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("panel_sizes", nargs="+", type=float)
    p.add_argument("--out", default="results/vlfs_panel_convergence")
    args = p.parse_args(argv)
    case, out = resolve("vlfs_plate"), Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for ps in args.panel_sizes:
        path = out / f"panel_{ps:g}.json"
        if not path.is_file():                   # finished sizes are kept
            tmp = path.with_suffix(".partial")
            tmp.write_text(json.dumps(solve(case, ps)))
            tmp.replace(path)
        rows.append(json.loads(path.read_text()))
    fine = min(rows, key=lambda r: r["panel_size"])
    wf = np.array(fine["w_abs"])
    print("panel (m)  panels  B_heave(1.0)  vs finest  max|w| (m)  max|w - w_f|/max|w_f|")
    for r in rows:
        w = np.array(r["w_abs"])
        print(f"{r['panel_size']:9.3f} {r['panels']:7d} {r['B_heave_1']:13.4e} "
              f"{100 * (r['B_heave_1'] / fine['B_heave_1'] - 1):+9.2f} % {w.max():10.4f} "
              f"{np.abs(w - wf).max() / wf.max():12.2e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
